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

namespace {

// The predicted measurement of a target at local point l and ∂h/∂l (rows r, θ, and φ or h), in one
// pass: the azimuth's cosine and sine are l_y/h and l_x/h, so the sphere's radius R(θ) and dR/dθ
// need no trigonometry; one atan2 for θ and, for an elevation sensor, one for φ.
struct LocalPrediction {
  Vec3 z = Vec3::Zero();                      // ĥ without the biases
  double rho = 0.0;                           // true range
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  // ∂ĥ/∂l at zero gain
};

LocalPrediction predict_local(const SensorPlacement& pl, int dim, const Vec3& l) {
  LocalPrediction out;
  const double h2 = l.x() * l.x() + l.y() * l.y();
  const double h = std::sqrt(h2);
  const double rho = dim == 2 ? h : std::sqrt(h2 + l.z() * l.z());
  out.rho = rho;
  out.z[0] = rho;
  out.z[1] = std::atan2(l.x(), l.y()) * kDegPerRad;
  if (dim == 2)
    out.H.row(0) << l.x() / h, l.y() / h, 0.0;
  else
    out.H.row(0) = l.transpose() / rho;
  out.H.row(1) << l.y() / h2 * kDegPerRad, -l.x() / h2 * kDegPerRad, 0.0;
  if (dim == 2) return out;
  if (!pl.measures_height()) {
    out.z[2] = std::atan2(l.z(), h) * kDegPerRad;
    const double r2 = rho * rho;
    out.H.row(2) << -l.x() * l.z() / (r2 * h) * kDegPerRad, -l.y() * l.z() / (r2 * h) * kDegPerRad, h / r2 * kDegPerRad;
    return out;
  }
  if (pl.flat_earth) {
    out.z[2] = l.z() + pl.site_height_m;
    out.H.row(2) << 0.0, 0.0, 1.0;
    return out;
  }
  // height_of_local and height_gradient (measurement_model.hpp, above) with cos θ = l_y/h,
  // sin θ = l_x/h.
  const double R = h2 / (l.y() * l.y() / pl.meridian_radius_m + l.x() * l.x() / pl.normal_radius_m);
  const double Rs = R + pl.site_height_m;
  const Vec3 q(l.x(), l.y(), l.z() + Rs);
  const double d = q.norm();
  out.z[2] = pl.site_height_m + (l.squaredNorm() + 2.0 * l.z() * Rs) / (d + Rs);
  const double dR_daz = R * R * (2.0 * l.x() * l.y() / h2) * (1.0 / pl.meridian_radius_m - 1.0 / pl.normal_radius_m);
  out.H.row(2) = (q / d + (q.z() / d - 1.0) * dR_daz * Vec3(l.y() / h2, -l.x() / h2, 0.0)).transpose();
  return out;
}

}  // namespace

// The residual and both Jacobians from one evaluation of the trajectory and one of the geometry
// (raw_plot_residual and raw_plot_bias_jacobian give the same numbers, to rounding).
void linearise_raw_plot(const SensorPlacement& placement, int dim, const Plot& plot,
                        const NoiseSigma& sigma, const TrajectoryModel& model, const double* points,
                        const double* bias, RawPlotLinearisation* out) {
  out->rows = dim;
  const double tau = plot.time_s - bias[4];
  double w[4], dw[4];
  out->first_point = model.basis(tau, w, dw);
  out->support = model.support();
  Vec3 x = Vec3::Zero(), v = Vec3::Zero();
  const int d = model.dimension;
  for (int j = 0; j < out->support; ++j)
    for (int k = 0; k < d; ++k) {
      const double c = points[(out->first_point + j) * d + k];
      x[k] += w[j] * c;
      v[k] += dw[j] * c;
    }
  Vec3 delta = x - placement.origin;
  if (dim == 2) delta.z() = 0.0;
  const Vec3 l = placement.identity_rotation ? delta : Vec3(placement.rotation.transpose() * delta);
  LocalPrediction pred = predict_local(placement, dim, l);
  const bool height = placement.measures_height();
  const double gain = bias[3];
  const double z_r = (1.0 + gain) * pred.z[0] + bias[0];
  const double z_a = pred.z[1] + bias[1];
  out->residual[0] = (plot.range_m - z_r) / sigma.range_m;
  out->residual[1] = azimuth_difference(plot.azimuth_deg, z_a) / sigma.azimuth_deg;
  out->residual[2] = 0.0;
  if (dim == 3)
    out->residual[2] = height ? (plot.height_m - pred.z[2]) / sigma.height_m
                              : (plot.elevation_deg - (pred.z[2] + bias[2])) / sigma.elevation_deg;
  pred.H.row(0) *= 1.0 + gain;
  const Eigen::Matrix3d H = placement.identity_rotation ? pred.H : Eigen::Matrix3d(pred.H * placement.rotation.transpose());
  const Vec3 inv_sigma(1.0 / sigma.range_m, 1.0 / sigma.azimuth_deg,
                       dim == 3 ? 1.0 / (height ? sigma.height_m : sigma.elevation_deg) : 0.0);
  Eigen::Matrix<double, 3, 5> dh = Eigen::Matrix<double, 3, 5>::Zero();
  dh(0, 0) = 1.0;
  dh(1, 1) = 1.0;
  if (dim == 3 && !height) dh(2, 2) = 1.0;
  dh(0, 3) = pred.rho;
  dh.col(4) = -H * v;
  out->d_bias = -(inv_sigma.asDiagonal() * dh);
  if (dim == 2) out->d_bias.row(2).setZero();
  out->whitened_h = inv_sigma.asDiagonal() * H;
  for (int j = 0; j < 4; ++j) out->weights[j] = j < out->support ? w[j] : 0.0;
}

}  // namespace regbench
