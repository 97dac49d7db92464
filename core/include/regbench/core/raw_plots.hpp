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

// The residual and its analytic Jacobians at one plot. The point Jacobian is kept in its factors,
// ∂e/∂c_{i,k} = −w_i (W^{½}H)_{:,k} (point first_point + i, coordinate k): the products the normal
// equations need follow from small ones (PointProducts).
struct RawPlotLinearisation {
  int rows = 2;                          // the dimension: 2 or 3
  Eigen::Vector3d residual = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, 3, 5> d_bias;    // ∂e/∂(b_r, b_θ, b_φ, g, b_t)
  Eigen::Matrix3d whitened_h;            // W^{½}H, H = ∂h/∂x (row 2 zero in 2-D)
  double weights[4] = {0.0, 0.0, 0.0, 0.0};  // the trajectory's basis weights w_i at the plot's true time
  int first_point = 0;                   // first trajectory point the plot depends on
  int support = 2;                       // how many points it depends on
};

// The products of one plot's point Jacobian F (3 × W, W = support · d, d the trajectory's
// dimension) that the normal equations need, from its factors: with Ŵ = W^{½}H (its first d columns),
//     (FᵀF)_{(i,k),(j,l)} = w_i w_j (ŴᵀŴ)_kl,     (FᵀV)_{(i,k),:} = −w_i (ŴᵀV)_{k,:},
// d²·3 products for ŴᵀŴ and one per entry, instead of W²·3 for F's dense product.
template <int S, int D>
struct PointProducts {
  static constexpr int W = S * D;
  const RawPlotLinearisation& lin;
  Eigen::Matrix<double, D, 3> ht;  // scale · Ŵᵀ

  PointProducts(const RawPlotLinearisation& l, double scale)
      : lin(l), ht(scale * l.whitened_h.template leftCols<D>().transpose()) {}

  // scale · FᵀF (every block; callers that store a triangle read its lower part).
  Eigen::Matrix<double, W, W> information() const {
    const Eigen::Matrix<double, D, D> M = ht.lazyProduct(lin.whitened_h.template leftCols<D>());
    Eigen::Matrix<double, W, W> G;
    for (int i = 0; i < S; ++i)
      for (int j = 0; j < S; ++j) G.template block<D, D>(i * D, j * D) = (lin.weights[i] * lin.weights[j]) * M;
    return G;
  }

  // scale · FᵀV for V of 3 rows (∂e/∂b, or the residual).
  template <class V>
  Eigen::Matrix<double, W, V::ColsAtCompileTime> rows(const V& v) const {
    const Eigen::Matrix<double, D, V::ColsAtCompileTime> N = ht.lazyProduct(v);
    Eigen::Matrix<double, W, V::ColsAtCompileTime> out;
    for (int i = 0; i < S; ++i) out.template middleRows<D>(i * D) = (-lin.weights[i]) * N;
    return out;
  }
};

// Calls f(products) with the PointProducts of the plot's shape: support 2 (CV) or 4 (cubic
// B-spline), dimension 2 or 3, all fixed at compile time.
template <class F>
[[gnu::always_inline]] inline void with_point_products(const RawPlotLinearisation& lin, int d, double scale, F&& f) {
  if (lin.support == 4) {
    if (d == 3) return f(PointProducts<4, 3>(lin, scale));
    return f(PointProducts<4, 2>(lin, scale));
  }
  if (d == 3) return f(PointProducts<2, 3>(lin, scale));
  return f(PointProducts<2, 2>(lin, scale));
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
