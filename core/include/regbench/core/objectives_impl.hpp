#pragma once
// Template bodies of objectives.hpp.
#include "regbench/core/measurement_model.hpp"

namespace regbench {

// Sensor i's measurement at epoch k, at true time τ_k: its spline at τ_k + b_t when its clock
// offset is free, else the stored sample (exactly the spline at τ_k). z[2] is the sensor's third
// coordinate: elevation, or height for a range–azimuth–height sensor.
template <class T>
void measurement_at(const Problem& problem, int sensor, int epoch, const T& time_bias, T* z) {
  const AlignedData& a = problem.aligned();
  const SensorSamples& s = a.sensors[sensor];
  if (problem.layout().index_of(sensor, BiasComponent::kTime) < 0) {
    z[0] = T(s.range_m[epoch]);
    z[1] = T(s.azimuth_deg[epoch]);
    z[2] = a.dimension == 3 ? T(s.third()[epoch]) : T(0.0);
    return;
  }
  const TrackSplines& sp = a.splines[a.window[epoch]][sensor];
  const T t = T(a.time_s[epoch]) + time_bias;
  z[0] = sp.range_m.evaluate(t);
  z[1] = sp.azimuth_deg.evaluate(t);
  z[2] = a.dimension == 3 ? sp.third().evaluate(t) : T(0.0);
}

template <class T>
void MlResiduals::residual(int sensor, int epoch, const T* x, const T* bias5, T* r) const {
  const Sensor& s = problem_.sensors()[sensor];
  const int dim = problem_.dimension();
  T z[3];
  measurement_at(problem_, sensor, epoch, bias5[4], z);
  T xt[3] = {x[0], x[1], dim == 3 ? x[2] : T(0.0)};
  T h[3];
  predict_measurement(problem_.placements()[sensor], dim, xt, bias5, h);
  using std::sqrt;
  const double w = std::sqrt(problem_.aligned().info_weight[epoch]);
  r[0] = (z[0] - h[0]) * T(w / s.sigma.range_m);
  r[1] = azimuth_difference(z[1], h[1]) * T(w / s.sigma.azimuth_deg);
  if (dim == 3) r[2] = (z[2] - h[2]) * T(w / s.third_sigma());
}

}  // namespace regbench
