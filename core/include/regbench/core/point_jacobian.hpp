#pragma once
// The corrected common-frame point of one sensor at one aligned epoch and its first derivatives —
// the linearisation every contrast-based objective and method uses (the pairwise least squares of
// objectives.hpp, the linearised classics and the median of methods/linearised.hpp, the bias-only
// Kalman filter).
//
// With z = (r, θ°, φ°) the sensor's measurement at the epoch (its spline at τ + b_t when the clock
// offset is free) and b its five bias components, the corrected point is
//     p = R · f((r − b_r)/(1 + g), θ − b_θ, φ − b_φ) + o
// (f the polar → local ENU map, R the sensor's rotation into the common frame, o its site). Hence
// ∂p/∂(b_r, b_θ, b_φ) = −∂p/∂z, ∂p/∂g = −ρ/(1 + g)·R u (u the unit line of sight), and
// ∂p/∂b_t = ∂p/∂z · ż (the spline's rate; zero unless the sensor's clock offset is free).
// Angles per degree. In 2-D the z row is zero.
//
// A range–azimuth–height sensor (measurement_model.hpp): z = (r, θ°, h) and p = R · l(ρ, θ − b_θ, h) + o
// with the elevation a function of ρ, θ and h, so ∂p/∂r and ∂p/∂g carry the elevation's change with
// ρ, ∂p/∂h (column 2 of d_meas, per metre) propagates the height noise σ_h into the point
// covariance, and ∂p/∂b_φ = 0.
#include "regbench/core/eigen_abi.hpp"
#include <Eigen/Core>

#include "regbench/core/problem.hpp"

namespace regbench {

struct PointJacobian {
  Vec3 p;                              // corrected common-frame point (m)
  Eigen::Matrix<double, 3, 3> d_meas;  // ∂p/∂(r, θ°, φ°) measured
  Eigen::Matrix<double, 3, 5> d_bias;  // ∂p/∂(b_r, b_θ°, b_φ°, g, b_t)
};

// bias: the sensor's five components (b_r, b_θ, b_φ, g, b_t), interface units.
PointJacobian point_jacobian(const Problem& problem, int sensor, int epoch, const double* bias);
inline PointJacobian point_jacobian(const Problem& problem, int sensor, int epoch,
                                    const SensorBias& b) {
  return point_jacobian(problem, sensor, epoch, b.value.data());
}

}  // namespace regbench
