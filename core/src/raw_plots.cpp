#include "regbench/core/raw_plots.hpp"

#include <cmath>

namespace regbench {
namespace {

// ∂h/∂l of height_of_local (measurement_model.hpp): flat (0, 0, 1); on the sphere, with
// c = (0, 0, −R_s), d = |l − c| and h = d − R(θ),
//   ∂h/∂l = (l − c)/d + ((l_z + R_s)/d − 1) · dR/dθ · ∂θ/∂l,   ∂θ/∂l = (l_y, −l_x, 0)/(l_x² + l_y²).
Vec3 height_gradient(const SensorPlacement& pl, const Vec3& l) {
  if (pl.flat_earth) return Vec3(0.0, 0.0, 1.0);
  const double az = std::atan2(l.x(), l.y());
  const double R = earth_radius_along(pl, az);
  const double Rs = R + pl.site_height_m;
  const Vec3 q(l.x(), l.y(), l.z() + Rs);
  const double d = q.norm();
  const double h2 = l.x() * l.x() + l.y() * l.y();
  const double dR_daz = R * R * std::sin(2.0 * az) * (1.0 / pl.meridian_radius_m - 1.0 / pl.normal_radius_m);
  return q / d + (q.z() / d - 1.0) * dR_daz * Vec3(l.y() / h2, -l.x() / h2, 0.0);
}

}  // namespace

Eigen::Matrix3d measurement_jacobian(const SensorPlacement& pl, int dim, const Vec3& x, double gain,
                                     double* rho_out) {
  Vec3 d = x - pl.origin;
  if (dim == 2) d.z() = 0.0;
  const Vec3 l = pl.identity_rotation ? d : Vec3(pl.rotation.transpose() * d);
  const double h2 = l.x() * l.x() + l.y() * l.y();
  const double h = std::sqrt(h2);
  const double rho = dim == 2 ? h : l.norm();
  *rho_out = rho;
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();  // with respect to the local frame
  if (dim == 2) {
    J.row(0) << l.x() / h, l.y() / h, 0.0;
  } else {
    J.row(0) = l.transpose() / rho;
  }
  J.row(0) *= 1.0 + gain;
  J.row(1) << l.y() / h2 * kDegPerRad, -l.x() / h2 * kDegPerRad, 0.0;
  if (dim == 3 && pl.measures_height()) {
    J.row(2) = height_gradient(pl, l).transpose();
  } else if (dim == 3) {
    const double r2 = rho * rho;
    J.row(2) << -l.x() * l.z() / (r2 * h) * kDegPerRad, -l.y() * l.z() / (r2 * h) * kDegPerRad,
        h / r2 * kDegPerRad;
  }
  if (!pl.identity_rotation) J = J * pl.rotation.transpose();
  return J;
}

void raw_plot_bias_jacobian(const SensorPlacement& placement, int dim, const NoiseSigma& sigma,
                            const Vec3& x, const Vec3& v, const double* bias,
                            Eigen::Matrix<double, 3, 5>* d_bias, Eigen::Matrix3d* whitened_h) {
  double rho = 0.0;
  const Eigen::Matrix3d H = measurement_jacobian(placement, dim, x, bias[3], &rho);
  const bool height = placement.measures_height();
  const Vec3 inv_sigma(1.0 / sigma.range_m, 1.0 / sigma.azimuth_deg,
                       dim == 3 ? 1.0 / (height ? sigma.height_m : sigma.elevation_deg) : 0.0);
  // ∂ĥ/∂b, then e = W^{½}(z − ĥ) turns it into −W^{½}·∂ĥ/∂b.
  Eigen::Matrix<double, 3, 5> dh = Eigen::Matrix<double, 3, 5>::Zero();
  dh(0, 0) = 1.0;
  dh(1, 1) = 1.0;
  if (dim == 3 && !height) dh(2, 2) = 1.0;  // a height has no bias of its own
  dh(0, 3) = rho;
  dh.col(4) = -H * v;
  *d_bias = -(inv_sigma.asDiagonal() * dh);
  if (dim == 2) d_bias->row(2).setZero();
  *whitened_h = inv_sigma.asDiagonal() * H;
}

void linearise_raw_plot(const SensorPlacement& placement, int dim, const Plot& plot,
                        const NoiseSigma& sigma, const TrajectoryModel& model, const double* points,
                        const double* bias, RawPlotLinearisation* out) {
  out->rows = dim;
  raw_plot_residual(placement, dim, plot, sigma, model, points, bias, out->residual.data());
  const double tau = plot.time_s - bias[4];
  double w[4], dw[4];
  out->first_point = model.basis(tau, w, dw);
  out->support = model.support();
  Vec3 x, v;
  model.evaluate(points, tau, x.data(), v.data());
  Eigen::Matrix3d WH;
  raw_plot_bias_jacobian(placement, dim, sigma, x, v, bias, &out->d_bias, &WH);
  out->d_points.setZero();
  for (int j = 0; j < out->support; ++j)
    for (int k = 0; k < model.dimension; ++k) out->d_points.col(j * model.dimension + k) = -w[j] * WH.col(k);
}

}  // namespace regbench
