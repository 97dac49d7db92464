#pragma once
// The measurement model, written once as templates so that the double-precision objectives, the
// Fisher information and automatic differentiation (Ceres jets) all use the same equations.
//
// bias points to the five components of one sensor in interface units:
//   bias[0] b_r (m), bias[1] b_θ (°), bias[2] b_φ (°), bias[3] g, bias[4] b_t (s).
// A measurement is z = (r, θ, c) with c the sensor's third coordinate (measurement_kind.hpp): the
// elevation φ (°) or the target's height h (m).
//
// Range–azimuth–elevation (the paper's model):
//   Forward (truth → measurement):  r = (1 + g)·ρ + b_r,  θ = θ_true + b_θ,  φ = φ_true + b_φ.
//   Inverse (measurement → corrected): ρ = (r − b_r)/(1 + g),  θ_true = θ − b_θ,  φ_true = φ − b_φ.
//
// Range–azimuth–height (SSR / Mode S with Mode C or ADS-B height): r and θ as above; the height h is
// unbiased (b_φ takes no part) and the elevation follows from the triangle Earth centre – antenna –
// target on a sphere of radius R tangent to the ellipsoid at the site in the direction of the
// azimuth: with R_s = R + h_s (h_s the antenna's height above the ellipsoid), the law of cosines
// (R + h)² = R_s² + ρ² + 2 ρ R_s sin φ gives
//     sin φ = ((R + h)² − R_s² − ρ²) / (2 ρ R_s) = ((h − h_s)(2R + h + h_s) − ρ²) / (2 ρ R_s),
// and the corrected point is the polar point (ρ, θ_true, φ). The forward model is its exact
// inverse: the predicted height of a point l (sensor-local ENU) is its distance from the sphere's
// centre (0, 0, −R_s) minus R,
//     h = h_s + (|l|² + 2 l_z R_s) / (|l − c| + R_s)        (the same, without cancellation).
// R is Euler's radius of curvature of WGS-84 at the site in the azimuth's direction,
//     1/R(θ) = cos²θ / M + sin²θ / N        (M meridional, N prime-vertical radius),
// times the sensor's effective-Earth factor k (default 1: geometric — the slant range of an SSR
// reply is, to within metres, the straight-line distance, and the height is not measured by the
// radar, so the 4/3-Earth refraction model of elevation-to-height conversion does not apply; k is
// an option for data whose range is known to follow a bent ray). The sphere is not the ellipsoid:
// a target's geodetic height and its height above that sphere differ by a fraction of a metre
// within 250 km (test_height_geometry bounds it against GeographicLib). In the flat frame R = ∞:
// sin φ = (h − h_s)/ρ, with h the common frame's up coordinate. |sin φ| is clamped just below 1 (a
// height further from the antenna's than the range: noise on a target overhead).
// In 2-D the elevation is zero and only the horizontal components take part.
#include "regbench/core/eigen_abi.hpp"
#include <cmath>

#include "regbench/core/geometry.hpp"
#include "regbench/core/spline.hpp"
#include "regbench/core/units.hpp"

namespace regbench {

template <class T>
using Vec3T = Eigen::Matrix<T, 3, 1>;

// R(θ): the (k-scaled) WGS-84 radius of curvature at the site in the direction of azimuth θ (rad).
template <class T>
T earth_radius_along(const SensorPlacement& pl, const T& azimuth_rad) {
  using std::cos;
  using std::sin;
  const T c = cos(azimuth_rad), s = sin(azimuth_rad);
  return T(1.0) / (c * c / T(pl.meridian_radius_m) + s * s / T(pl.normal_radius_m));
}

// sin φ of a target at height h seen at true slant range ρ and azimuth θ (rad) from a
// range–azimuth–height sensor's antenna, clamped to [−1, 1].
template <class T>
T sin_elevation_from_height(const SensorPlacement& pl, const T& rho, const T& azimuth_rad, const T& height_m) {
  const T dh = height_m - T(pl.site_height_m);
  T s;
  if (pl.flat_earth) {
    s = dh / rho;
  } else {
    const T R = earth_radius_along(pl, azimuth_rad);
    const T Rs = R + T(pl.site_height_m);
    s = (dh * (T(2.0) * R + height_m + T(pl.site_height_m)) - rho * rho) / (T(2.0) * rho * Rs);
  }
  // Clamped just inside ±1, as a constant: cos φ = √(1 − s²) then stays positive and its jet finite.
  constexpr double kMax = 1.0 - 1e-12;
  if (s > T(kMax)) s = T(kMax);
  if (s < T(-kMax)) s = T(-kMax);
  return s;
}

// Height of a sensor-local ENU point above the sensor's sphere (flat: the common up coordinate).
template <class T>
T height_of_local(const SensorPlacement& pl, const Vec3T<T>& l) {
  using std::atan2;
  using std::sqrt;
  if (pl.flat_earth) return l[2] + T(pl.site_height_m);
  const T Rs = earth_radius_along(pl, atan2(l[0], l[1])) + T(pl.site_height_m);
  const T zc = l[2] + Rs;
  const T dist = sqrt(l[0] * l[0] + l[1] * l[1] + zc * zc);
  return T(pl.site_height_m) + (l.squaredNorm() + T(2.0) * l[2] * Rs) / (dist + Rs);
}

// Corrected common-frame point from one measurement (direct formula, trigonometry per point).
// `third` is the elevation (°) or, for a range–azimuth–height sensor, the height (m).
template <class T>
Vec3T<T> corrected_point_direct(const SensorPlacement& placement, int dimension, const T& range_m,
                                const T& azimuth_deg, const T& third, const T* bias) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T rho = (range_m - bias[0]) / (T(1.0) + bias[3]);
  const T az = (azimuth_deg - bias[1]) * T(kRadPerDeg);
  Vec3T<T> local;
  if (dimension == 2) {
    local << rho * sin(az), rho * cos(az), T(0.0);
  } else if (placement.measures_height()) {
    const T se = sin_elevation_from_height(placement, rho, az, third);
    const T ce = sqrt(T(1.0) - se * se);
    local << rho * ce * sin(az), rho * ce * cos(az), rho * se;
  } else {
    const T el = (third - bias[2]) * T(kRadPerDeg);
    const T ce = cos(el);
    local << rho * ce * sin(az), rho * ce * cos(az), rho * sin(el);
  }
  if (placement.identity_rotation) return local + placement.origin.cast<T>();
  return placement.rotation.cast<T>() * local + placement.origin.cast<T>();
}

// Predicted (biased) measurement z = (r, θ, φ or h) of a target at common-frame point x.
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
  if (dimension == 2)
    z[2] = T(0.0);
  else if (placement.measures_height())
    z[2] = height_of_local(placement, local);
  else
    z[2] = atan2(local[2], horizontal) * T(kDegPerRad) + bias[2];
}

// The forward model on the truth, as the simulator and the tests' and benchmarks' synthetic data
// apply it. true_polar: the target's true polar coordinates seen by the sensor, local = Rᵀ(x − o)
// (flat in 2-D), azimuth in [0°, 360°) as the truth files record it. biased_polar: the noise-free
// measurement r = (1 + g)·ρ + b_r, θ = θ_true + b_θ, φ = φ_true + b_φ (0 in 2-D), to which the caller
// adds its noise and then wraps θ. predict_measurement above is the same equations for the
// estimators, on any scalar type and from the common point in one step. A range–azimuth–height
// sensor's height is not made here: simulated data take the target's exact height, not this
// model's sphere, so that a registration on them also carries the sphere's error.
inline Polar true_polar(const SensorPlacement& pl, int dimension, const Vec3& x) {
  Vec3 local = pl.identity_rotation ? Vec3(x - pl.origin) : Vec3(pl.rotation.transpose() * (x - pl.origin));
  if (dimension == 2) local.z() = 0.0;
  return enu_to_polar(local);
}

// bias: the sensor's five components, as in corrected_point_direct.
inline Polar biased_polar(const Polar& truth, const double* bias, int dimension) {
  Polar z;
  z.range_m = (1.0 + bias[3]) * truth.range_m + bias[0];
  z.azimuth_deg = truth.azimuth_deg + bias[1];
  z.elevation_deg = dimension == 3 ? truth.elevation_deg + bias[2] : 0.0;
  return z;
}

// Residual of a measured azimuth against a predicted one, wrapped into (−180°, 180°].
template <class T>
T azimuth_difference(const T& measured_deg, const T& predicted_deg) {
  const double raw = scalar_part(measured_deg) - scalar_part(predicted_deg);
  const double turns = std::round(raw / 360.0);
  return measured_deg - predicted_deg - T(turns * 360.0);
}

}  // namespace regbench
