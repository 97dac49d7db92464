// The point Jacobian (see regbench/core/point_jacobian.hpp), in closed form.
#include "regbench/core/point_jacobian.hpp"

#include <cmath>

#include "regbench/core/objectives.hpp"
#include "regbench/core/objectives_impl.hpp"
#include "regbench/core/units.hpp"

namespace regbench {

PointJacobian point_jacobian(const Problem& p, int sensor, int epoch, const double* bias) {
  const AlignedData& a = p.aligned();
  const SensorPlacement& pl = p.placements()[sensor];
  const int dim = p.dimension();
  double z[3];
  measurement_at(p, sensor, epoch, bias[4], z);
  const double ig = 1.0 / (1.0 + bias[3]);
  const double rho = (z[0] - bias[0]) * ig;
  const double az = deg_to_rad(z[1] - bias[1]);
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
  PointJacobian J;
  Vec3 local = rho * u;
  if (dim == 2) local.z() = 0.0;
  J.d_meas.col(0) = d_r;
  J.d_meas.col(1) = d_az;
  J.d_meas.col(2) = d_el;
  J.d_bias.col(0) = -d_r;
  J.d_bias.col(1) = -d_az;
  J.d_bias.col(2) = -d_el;
  J.d_bias.col(3) = -rho * ig * u;
  if (dim == 2) J.d_bias(2, 3) = 0.0;
  J.d_bias.col(4).setZero();
  if (p.layout().index_of(sensor, BiasComponent::kTime) >= 0) {
    const TrackSplines& sp = a.splines[a.window[epoch]][sensor];
    const double t = a.time_s[epoch] + bias[4];
    const Vec3 rate(sp.range_m.derivative(t), sp.azimuth_deg.derivative(t),
                    dim == 3 ? sp.elevation_deg.derivative(t) : 0.0);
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
