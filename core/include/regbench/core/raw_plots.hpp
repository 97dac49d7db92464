#pragma once
// The raw-plot measurement model: one plot z_j = (r, θ, φ) of sensor s stamped at measured time t_j,
// of a target whose common-frame trajectory is x(τ; θ) (trajectory.hpp), with the sensor's five
// bias components b = (b_r, b_θ, b_φ, g, b_t):
//     τ_j = t_j − b_t                                   (t_meas = t_true + b_t)
//     z_j = h_s(x(τ_j; θ), b) + noise,   noise ~ N(0, diag(σ_r², σ_θ², σ_φ²)),
// h_s as in measurement_model.hpp (predict_measurement). The whitened residual is
//     e_j = ((r_j − ĥ_r)/σ_r, wrap(θ_j − ĥ_θ)/σ_θ, (φ_j − ĥ_φ)/σ_φ)      (2-D: first two rows),
// and the Gaussian log-likelihood is −½ Σ_j ‖e_j‖² + const. Its Jacobians, with H = ∂h/∂x:
//     ∂e/∂b_r = −e_r/σ,  ∂e/∂b_θ = −e_θ/σ,  ∂e/∂b_φ = −e_φ/σ,  ∂e/∂g = −ρ e_r/σ,
//     ∂e/∂b_t = +W^{½} H ẋ(τ)        (the true time moves back by b_t),
//     ∂e/∂c_{i,k} = −W^{½} H_{:,k} w_i(τ)   (position linear in the trajectory's points).
// The bound (raw_plot_bound.hpp) and the estimator ml-track use exactly these functions.
// A range–azimuth–height sensor (measurement_kind.hpp) has the height as third row:
// e_h = (h_j − ĥ(x))/σ_h with ĥ the height above the sensor's sphere (measurement_model.hpp); it
// takes no bias (∂e_h/∂b = 0 but for the clock offset's W^{½}H ẋ).
#include "regbench/core/eigen_abi.hpp"
#include <Eigen/Core>

#include "regbench/core/measurement_model.hpp"
#include "regbench/core/sensor.hpp"
#include "regbench/core/trajectory.hpp"

namespace regbench {

// ∂h/∂x (rows r in m, θ in °, φ in ° or h in m; columns the common frame) of a sensor for a target at x, with
// range gain g; *rho_out receives the true range ρ (horizontal in 2-D). Row 2 is zero in 2-D.
Eigen::Matrix3d measurement_jacobian(const SensorPlacement& placement, int dimension, const Vec3& x,
                                     double gain, double* rho_out);

// The whitened residual of one plot, templated for automatic differentiation. `points` are the
// trajectory's parameters (all of them), `bias` the sensor's five components.
template <class T>
void raw_plot_residual(const SensorPlacement& placement, int dimension, const Plot& plot,
                       const NoiseSigma& sigma, const TrajectoryModel& model, const T* points,
                       const T* bias, T* residual) {
  const T tau = T(plot.time_s) - bias[4];
  T x[3];
  model.evaluate(points, tau, x);
  T z[3];
  predict_measurement(placement, dimension, x, bias, z);
  residual[0] = (T(plot.range_m) - z[0]) / T(sigma.range_m);
  residual[1] = azimuth_difference(T(plot.azimuth_deg), z[1]) / T(sigma.azimuth_deg);
  if (dimension == 3) {
    if (placement.measures_height())
      residual[2] = (T(plot.height_m) - z[2]) / T(sigma.height_m);
    else
      residual[2] = (T(plot.elevation_deg) - z[2]) / T(sigma.elevation_deg);
  }
}

// The residual and its analytic Jacobians at one plot.
struct RawPlotLinearisation {
  int rows = 2;                          // the dimension: 2 or 3
  Eigen::Vector3d residual = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 5> d_bias;    // ∂e/∂(b_r, b_θ, b_φ, g, b_t)
  Eigen::Matrix<double, 3, 12> d_points; // ∂e/∂(point first + j, coordinate k), column j·dim + k
  int first_point = 0;                   // first trajectory point the plot depends on
  int support = 2;                       // how many points it depends on
};

// Calls f with the plot's point Jacobian as a fixed-size 3 × W block of d_points: W = 6 where the
// plot depends on six parameters at most (a CV plot; its other columns are unused), else all 12,
// so that the products a caller forms skip the zero columns. Always inlined: the callers' sums are
// then rounded as they were when each wrote the dispatch out.
template <class F>
[[gnu::always_inline]] inline void with_point_jacobian(const RawPlotLinearisation& lin, int width, F&& f) {
  if (width <= 6)
    f(lin.d_points.template leftCols<6>());
  else
    f(lin.d_points);
}

// The bias Jacobian ∂e/∂b and W^{½}H (so that ∂e/∂x = −W^{½}H) of a plot whose target is at x
// with velocity v at its true time, under any trajectory model.
void raw_plot_bias_jacobian(const SensorPlacement& placement, int dimension, const NoiseSigma& sigma,
                            const Vec3& x, const Vec3& v, const double* bias,
                            Eigen::Matrix<double, 3, 5>* d_bias, Eigen::Matrix3d* whitened_h);

void linearise_raw_plot(const SensorPlacement& placement, int dimension, const Plot& plot,
                        const NoiseSigma& sigma, const TrajectoryModel& model, const double* points,
                        const double* bias, RawPlotLinearisation* out);

}  // namespace regbench
