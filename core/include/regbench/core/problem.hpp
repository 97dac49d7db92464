#pragma once
// Problem: the model every method sees. It is built once from a Dataset (validated, placed in one
// frame, time-aligned) and owns the parameter layout. Solving is a separate step (method.hpp).
//
// The time alignment (the epochs) serves the methods and figures of the epoch model; methods on
// the raw plots never use it. A Problem built with defer_alignment aligns on the first call that
// needs the epochs (aligned(), num_epochs(), corrected_point(), fused_point()), once, safely from
// any thread; an alignment error then surfaces there instead of in the constructor.
//
// Objective evaluations are counted here, on the problem, so that a method cannot under-report them
// and every searcher is charged the same way.
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>

#include "regbench/core/alignment.hpp"
#include "regbench/core/bias.hpp"
#include "regbench/core/plots_by_target.hpp"

namespace regbench {

class Problem {
 public:
  explicit Problem(Dataset data, AlignmentOptions options = {}, bool defer_alignment = false);
  Problem(const Problem& other);
  Problem& operator=(const Problem&) = delete;

  const Dataset& dataset() const { return data_; }
  const std::vector<Sensor>& sensors() const { return data_.sensors; }
  const std::vector<SensorPlacement>& placements() const { return placements_; }
  const AlignedData& aligned() const;
  bool alignment_built() const { return aligned_ready_->load(std::memory_order_acquire); }
  const BiasLayout& layout() const { return layout_; }
  const AlignmentOptions& alignment_options() const { return options_; }
  int dimension() const { return data_.dimension; }
  int num_sensors() const { return static_cast<int>(data_.sensors.size()); }
  int num_epochs() const { return aligned().num_epochs(); }
  int num_parameters() const { return layout_.size(); }
  // Each target's plots (built at the first call, once, whatever the threads asking).
  const PlotsByTarget& plots_by_target() const;

  // Common-frame position of sensor i's measurement at epoch k corrected by bias b (direct
  // formula; uses the shifted spline when b.time_s() != 0). Requires the sensor present at k.
  Vec3 corrected_point(int sensor, int epoch, const SensorBias& b) const;
  // Mean of the corrected points of the sensors present at epoch k: the target estimate used as
  // linearisation point by the bound and by initialisations.
  Vec3 fused_point(int epoch, const Biases& b) const;

  long evaluations() const { return evaluations_->load(std::memory_order_relaxed); }
  void count_evaluations(long n) const { evaluations_->fetch_add(n, std::memory_order_relaxed); }
  void reset_evaluations() const {
    evaluations_->store(0);
    failed_evaluations_->store(0);
  }
  // Evaluations whose value was not finite: the model cannot be evaluated there (an input value
  // that overflows it). A method none of whose evaluations succeeded has no answer, whatever its
  // search reports (scenarios::run_method).
  long failed_evaluations() const { return failed_evaluations_->load(std::memory_order_relaxed); }
  // `value`, counted as a failed evaluation when it is not finite; an objective returns through it.
  double checked(double value) const {
    if (!std::isfinite(value)) failed_evaluations_->fetch_add(1, std::memory_order_relaxed);
    return value;
  }

 private:
  Dataset data_;
  AlignmentOptions options_;
  std::vector<SensorPlacement> placements_;
  mutable AlignedData aligned_;
  std::unique_ptr<std::once_flag> align_once_ = std::make_unique<std::once_flag>();
  std::unique_ptr<std::atomic<bool>> aligned_ready_ = std::make_unique<std::atomic<bool>>(false);
  mutable PlotsByTarget by_target_;
  std::unique_ptr<std::once_flag> by_target_once_ = std::make_unique<std::once_flag>();
  BiasLayout layout_;
  std::unique_ptr<std::atomic<long>> evaluations_;
  std::unique_ptr<std::atomic<long>> failed_evaluations_ = std::make_unique<std::atomic<long>>(0);
};

}  // namespace regbench
