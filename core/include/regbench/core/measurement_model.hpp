#pragma once
// The measurement model, written once as templates so that the double-precision objectives, the
// Fisher information and automatic differentiation (Ceres jets) all use the same equations.
//
// bias points to the five components of one sensor in interface units:
//   bias[0] b_r (m), bias[1] b_θ (°), bias[2] b_φ (°), bias[3] g, bias[4] b_t (s).
// Forward (truth → measurement):  r = (1 + g)·ρ + b_r,  θ = θ_true + b_θ,  φ = φ_true + b_φ.
// Inverse (measurement → corrected): ρ = (r − b_r)/(1 + g),  θ_true = θ − b_θ,  φ_true = φ − b_φ.
// In 2-D the elevation is zero and only the horizontal components take part.
#include "regbench/core/eigen_abi.hpp"
#include <cmath>

#include "regbench/core/geometry.hpp"
#include "regbench/core/spline.hpp"
#include "regbench/core/units.hpp"

namespace regbench {

template <class T>
using Vec3T = Eigen::Matrix<T, 3, 1>;

// Corrected common-frame point from one measurement (direct formula, trigonometry per point).
template <class T>
Vec3T<T> corrected_point_direct(const SensorPlacement& placement, int dimension, const T& range_m,
                                const T& azimuth_deg, const T& elevation_deg, const T* bias) {
  using std::cos;
  using std::sin;
  const T rho = (range_m - bias[0]) / (T(1.0) + bias[3]);
  const T az = (azimuth_deg - bias[1]) * T(kRadPerDeg);
  Vec3T<T> local;
  if (dimension == 2) {
    local << rho * sin(az), rho * cos(az), T(0.0);
  } else {
    const T el = (elevation_deg - bias[2]) * T(kRadPerDeg);
    const T ce = cos(el);
    local << rho * ce * sin(az), rho * ce * cos(az), rho * sin(el);
  }
  if (placement.identity_rotation) return local + placement.origin.cast<T>();
  return placement.rotation.cast<T>() * local + placement.origin.cast<T>();
}

// Predicted (biased) measurement z = (r, θ, φ) of a target at common-frame point x.
// θ is returned in [−180°, 180°]; compare with measured_minus_predicted().
template <class T>
void predict_measurement(const SensorPlacement& placement, int dimension, const T* x,
                         const T* bias, T* z) {
  using std::atan2;
  using std::sqrt;
  Vec3T<T> d(x[0] - T(placement.origin[0]), x[1] - T(placement.origin[1]),
             dimension == 2 ? T(0.0) : x[2] - T(placement.origin[2]));
  Vec3T<T> local = placement.identity_rotation ? d : Vec3T<T>(placement.rotation.transpose().cast<T>() * d);
  const T horizontal = sqrt(local[0] * local[0] + local[1] * local[1]);
  const T rho = dimension == 2 ? horizontal : sqrt(horizontal * horizontal + local[2] * local[2]);
  z[0] = (T(1.0) + bias[3]) * rho + bias[0];
  z[1] = atan2(local[0], local[1]) * T(kDegPerRad) + bias[1];
  z[2] = dimension == 2 ? T(0.0) : atan2(local[2], horizontal) * T(kDegPerRad) + bias[2];
}

// Residual of a measured azimuth against a predicted one, wrapped into (−180°, 180°].
template <class T>
T azimuth_difference(const T& measured_deg, const T& predicted_deg) {
  const double raw = scalar_part(measured_deg) - scalar_part(predicted_deg);
  const double turns = std::round(raw / 360.0);
  return measured_deg - predicted_deg - T(turns * 360.0);
}

}  // namespace regbench
