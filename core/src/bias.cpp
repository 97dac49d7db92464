#include "regbench/core/bias.hpp"

#include <algorithm>

namespace regbench {

BiasLayout::BiasLayout(const std::vector<Sensor>& sensors)
    : num_sensors_(static_cast<int>(sensors.size())), index_(sensors.size()) {
  for (int i = 0; i < num_sensors_; ++i) {
    index_[i].fill(-1);
    for (BiasComponent c : kAllBiasComponents) {
      if (!sensors[i].is_free(c)) continue;
      index_[i][static_cast<int>(c)] = static_cast<int>(params_.size());
      params_.push_back({i, c, sensors[i].bound(c), sensors[i].id + "." + std::string(component_name(c))});
    }
  }
}

int BiasLayout::index_of(int sensor, BiasComponent c) const {
  return index_[sensor][static_cast<int>(c)];
}

bool BiasLayout::any_free(BiasComponent c) const {
  return std::any_of(params_.begin(), params_.end(), [c](const Parameter& p) { return p.component == c; });
}

Biases BiasLayout::to_biases(const double* x) const {
  Biases b(num_sensors_);
  for (std::size_t k = 0; k < params_.size(); ++k) b[params_[k].sensor][params_[k].component] = x[k];
  return b;
}

Biases BiasLayout::to_biases(const std::vector<double>& x) const { return to_biases(x.data()); }

std::vector<double> BiasLayout::to_params(const Biases& b) const {
  std::vector<double> x(params_.size());
  for (std::size_t k = 0; k < params_.size(); ++k) x[k] = b[params_[k].sensor][params_[k].component];
  return x;
}

std::vector<double> BiasLayout::lower() const {
  std::vector<double> v;
  for (const auto& p : params_) v.push_back(p.bounds.lower);
  return v;
}

std::vector<double> BiasLayout::upper() const {
  std::vector<double> v;
  for (const auto& p : params_) v.push_back(p.bounds.upper);
  return v;
}

std::vector<double> BiasLayout::centre() const {
  std::vector<double> v;
  for (const auto& p : params_) v.push_back(0.5 * (p.bounds.lower + p.bounds.upper));
  return v;
}

bool BiasLayout::clamp(std::vector<double>& x) const {
  bool moved = false;
  for (std::size_t k = 0; k < params_.size(); ++k) {
    const double c = std::clamp(x[k], params_[k].bounds.lower, params_[k].bounds.upper);
    moved = moved || c != x[k];
    x[k] = c;
  }
  return moved;
}

bool BiasLayout::within_bounds(const std::vector<double>& x, double tolerance) const {
  if (x.size() != params_.size()) return false;
  for (std::size_t k = 0; k < params_.size(); ++k) {
    if (!(x[k] >= params_[k].bounds.lower - tolerance && x[k] <= params_[k].bounds.upper + tolerance))
      return false;
  }
  return true;
}

}  // namespace regbench
