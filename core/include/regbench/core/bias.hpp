#pragma once
// Biases and the parameter vector.
//
// Every method searches over one vector x of the *free* components. BiasLayout is the one mapping
// between x and per-sensor biases: sensor-major, components in the order range, azimuth, elevation,
// range gain, time (the paper's Eq. 9 concatenates r_i, θ_i, φ_i sensor by sensor). x is in interface
// units (m, °, 1, s); fixed components and every component of a reference sensor are zero.
#include <array>
#include <string>
#include <vector>

#include "regbench/core/sensor.hpp"

namespace regbench {

struct SensorBias {
  std::array<double, kNumBiasComponents> value = {0, 0, 0, 0, 0};

  double& operator[](BiasComponent c) { return value[static_cast<int>(c)]; }
  double operator[](BiasComponent c) const { return value[static_cast<int>(c)]; }
  double range_m() const { return value[0]; }
  double azimuth_deg() const { return value[1]; }
  double elevation_deg() const { return value[2]; }
  double range_gain() const { return value[3]; }
  double time_s() const { return value[4]; }
};

using Biases = std::vector<SensorBias>;  // one per sensor, in Dataset::sensors order

class BiasLayout {
 public:
  struct Parameter {
    int sensor;
    BiasComponent component;
    Bounds bounds;
    std::string name;  // "A.range", "B.azimuth", ...
  };

  BiasLayout() = default;
  explicit BiasLayout(const std::vector<Sensor>& sensors);

  int size() const { return static_cast<int>(params_.size()); }
  int num_sensors() const { return num_sensors_; }
  const std::vector<Parameter>& parameters() const { return params_; }
  const Parameter& parameter(int k) const { return params_[k]; }
  // Index of (sensor, component) in x, or −1 when that component is fixed.
  int index_of(int sensor, BiasComponent c) const;
  bool any_free(BiasComponent c) const;

  Biases to_biases(const std::vector<double>& x) const;
  Biases to_biases(const double* x) const;
  std::vector<double> to_params(const Biases& b) const;

  std::vector<double> lower() const;
  std::vector<double> upper() const;
  // Clamps x into the bounds; returns whether anything moved.
  bool clamp(std::vector<double>& x) const;
  bool within_bounds(const std::vector<double>& x, double tolerance = 0.0) const;
  std::vector<double> centre() const;

 private:
  int num_sensors_ = 0;
  std::vector<Parameter> params_;
  std::vector<std::array<int, kNumBiasComponents>> index_;
};

}  // namespace regbench
