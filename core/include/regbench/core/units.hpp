#pragma once
// Units at every interface are metres, seconds and degrees (docs/conventions.md §1); radians live only inside
// the maths. These helpers are the one place where the conversion is written.
#include <cmath>
#include <numbers>

namespace regbench {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;

constexpr double deg_to_rad(double deg) { return deg * kRadPerDeg; }
constexpr double rad_to_deg(double rad) { return rad * kDegPerRad; }

// Wraps an angle difference in degrees into (-180, 180].
inline double wrap_deg_180(double deg) {
  double w = std::fmod(deg + 180.0, 360.0);
  if (w <= 0.0) w += 360.0;
  return w - 180.0;
}

// Wraps an azimuth in degrees into [0, 360).
inline double wrap_deg_360(double deg) {
  double w = std::fmod(deg, 360.0);
  if (w < 0.0) w += 360.0;
  return w >= 360.0 ? 0.0 : w;
}

}  // namespace regbench
