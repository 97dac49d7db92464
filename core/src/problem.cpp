#include "regbench/core/problem.hpp"

#include "regbench/core/objectives.hpp"

namespace regbench {

Problem::Problem(Dataset data, AlignmentOptions options, bool defer_alignment)
    : data_(std::move(data)), options_(options), evaluations_(std::make_unique<std::atomic<long>>(0)) {
  data_.validate();
  placements_ = data_.placements();
  layout_ = BiasLayout(data_.sensors);
  if (!defer_alignment) aligned();
}

Problem::Problem(const Problem& other)
    : data_(other.data_), options_(other.options_), placements_(other.placements_),
      layout_(other.layout_), evaluations_(std::make_unique<std::atomic<long>>(0)) {
  if (other.alignment_built()) {
    aligned_ = other.aligned_;
    std::call_once(*align_once_, [] {});
    aligned_ready_->store(true, std::memory_order_release);
  }
}

const PlotsByTarget& Problem::plots_by_target() const {
  std::call_once(*by_target_once_, [this] { by_target_ = regbench::plots_by_target(data_); });
  return by_target_;
}

const AlignedData& Problem::aligned() const {
  std::call_once(*align_once_, [this] {
    aligned_ = align(data_, options_);
    aligned_ready_->store(true, std::memory_order_release);
  });
  return aligned_;
}

Vec3 Problem::corrected_point(int sensor, int epoch, const SensorBias& b) const {
  double z[3];
  measurement_at(*this, sensor, epoch, b.time_s(), z);
  return corrected_point_direct(placements_[sensor], dimension(), z[0], z[1], z[2], b.value.data());
}

Vec3 Problem::fused_point(int epoch, const Biases& b) const {
  Vec3 sum = Vec3::Zero();
  int n = 0;
  for (int i = 0; i < num_sensors(); ++i) {
    if (aligned().sensors[i].present[epoch] == 0.0) continue;
    sum += corrected_point(i, epoch, b[i]);
    ++n;
  }
  return sum / static_cast<double>(n);
}

}  // namespace regbench
