// The point Jacobian (see regbench/core/point_jacobian.hpp), in closed form.
#include "regbench/core/point_jacobian.hpp"

#include <algorithm>
#include <cmath>

#include "regbench/core/objectives.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/objectives_impl.hpp"
#include "regbench/core/units.hpp"

namespace regbench {
namespace {

// Local-frame derivatives of a range–azimuth–height sensor's corrected point l(ρ, θ, h)
// (measurement_model.hpp): with s = sin φ(ρ, θ, h), u = (c sinθ, c cosθ, s), c = √(1 − s²),
//   ∂l/∂ρ = u + w ∂s/∂ρ,   ∂l/∂h = w ∂s/∂h,   ∂l/∂θ = ρ(c cosθ, −c sinθ, 0) + w ∂s/∂R · dR/dθ,
// w = ∂l/∂s = ρ(−(s/c) sinθ, −(s/c) cosθ, 1). On the sphere (A = (h − h_s)(2R + h + h_s)):
//   ∂s/∂ρ = −(A + ρ²)/(2ρ²R_s),  ∂s/∂h = (R + h)/(ρR_s),  ∂s/∂R = (h − h_s)/(ρR_s) − s/R_s,
//   dR/dθ = R² sin 2θ (1/M − 1/N);   flat: ∂s/∂ρ = −s/ρ, ∂s/∂h = 1/ρ.
// Columns: ∂l/∂ρ, ∂l/∂θ (per radian), ∂l/∂h; *local receives l.
Eigen::Matrix3d height_point_derivatives(const SensorPlacement& pl, double rho, double az, double h,
                                         Vec3* local) {
  const double s_raw = sin_elevation_from_height(pl, rho, az, h);
  const bool clamped = std::abs(s_raw) >= 1.0 - 1e-12;
  const double s = s_raw, c = std::sqrt(std::max(0.0, 1.0 - s * s));
  const double sa = std::sin(az), ca = std::cos(az);
  const Vec3 u(c * sa, c * ca, s);
  *local = rho * u;
  double ds_drho = 0.0, ds_dh = 0.0, ds_daz = 0.0;
  if (!clamped) {
    const double dh = h - pl.site_height_m;
    if (pl.flat_earth) {
      ds_drho = -s / rho;
      ds_dh = 1.0 / rho;
    } else {
      const double R = earth_radius_along(pl, az);
      const double Rs = R + pl.site_height_m;
      const double A = dh * (2.0 * R + h + pl.site_height_m);
      ds_drho = -(A + rho * rho) / (2.0 * rho * rho * Rs);
      ds_dh = (R + h) / (rho * Rs);
      const double ds_dR = dh / (rho * Rs) - s / Rs;
      const double dR_daz = R * R * std::sin(2.0 * az) * (1.0 / pl.meridian_radius_m - 1.0 / pl.normal_radius_m);
      ds_daz = ds_dR * dR_daz;
    }
  }
  const double t = c > 0.0 ? s / c : 0.0;
  const Vec3 w(-rho * t * sa, -rho * t * ca, rho);
  Eigen::Matrix3d D;
  D.col(0) = u + w * ds_drho;
  D.col(1) = Vec3(rho * c * ca, -rho * c * sa, 0.0) + w * ds_daz;
  D.col(2) = w * ds_dh;
  return D;
}

}  // namespace

PointJacobian point_jacobian(const Problem& p, int sensor, int epoch, const double* bias) {
  const AlignedData& a = p.aligned();
  const SensorPlacement& pl = p.placements()[sensor];
  const int dim = p.dimension();
  double z[3];
  measurement_at(p, sensor, epoch, bias[4], z);
  const double ig = 1.0 / (1.0 + bias[3]);
  const double rho = (z[0] - bias[0]) * ig;
  const double az = deg_to_rad(z[1] - bias[1]);
  PointJacobian J;
  Vec3 local;
  if (dim == 3 && pl.measures_height()) {
    const Eigen::Matrix3d D = height_point_derivatives(pl, rho, az, z[2], &local);
    J.d_meas.col(0) = D.col(0) * ig;
    J.d_meas.col(1) = D.col(1) * kRadPerDeg;
    J.d_meas.col(2) = D.col(2);
    J.d_bias.col(0) = -J.d_meas.col(0);
    J.d_bias.col(1) = -J.d_meas.col(1);
    J.d_bias.col(2).setZero();  // no elevation bias: the height is unbiased
    J.d_bias.col(3) = -rho * ig * D.col(0);
  } else {
    const double el = dim == 3 ? deg_to_rad(z[2] - bias[2]) : 0.0;
    const double sa = std::sin(az), ca = std::cos(az), se = std::sin(el), ce = std::cos(el);
    const Vec3 u(ce * sa, ce * ca, se);
    Vec3 d_az(rho * ce * ca * kRadPerDeg, -rho * ce * sa * kRadPerDeg, 0.0);  // ∂l/∂θ (per °)
    Vec3 d_el(-rho * se * sa * kRadPerDeg, -rho * se * ca * kRadPerDeg, rho * ce * kRadPerDeg);
    Vec3 d_r = u * ig;
    if (dim == 2) {
      d_el.setZero();
      d_r.z() = 0.0;
    }
    local = rho * u;
    if (dim == 2) local.z() = 0.0;
    J.d_meas.col(0) = d_r;
    J.d_meas.col(1) = d_az;
    J.d_meas.col(2) = d_el;
    J.d_bias.col(0) = -d_r;
    J.d_bias.col(1) = -d_az;
    J.d_bias.col(2) = -d_el;
    J.d_bias.col(3) = -rho * ig * u;
    if (dim == 2) J.d_bias(2, 3) = 0.0;
  }
  J.d_bias.col(4).setZero();
  if (p.layout().index_of(sensor, BiasComponent::kTime) >= 0) {
    const TrackSplines& sp = a.splines[a.window[epoch]][sensor];
    const double t = a.time_s[epoch] + bias[4];
    const Vec3 rate(sp.range_m.derivative(t), sp.azimuth_deg.derivative(t),
                    dim == 3 ? sp.third().derivative(t) : 0.0);
    J.d_bias.col(4) = J.d_meas * rate;
  }
  if (!pl.identity_rotation) {
    J.d_meas = pl.rotation * J.d_meas;
    J.d_bias = pl.rotation * J.d_bias;
    local = pl.rotation * local;
  }
  J.p = local + pl.origin;
  return J;
}

}  // namespace regbench
