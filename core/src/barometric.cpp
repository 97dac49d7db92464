#include "regbench/core/barometric.hpp"

#include <cmath>

namespace regbench {
namespace {

constexpr double kP0 = 101325.0;         // Pa
constexpr double kT0 = 288.15;           // K
constexpr double kLapse = 0.0065;        // K/m
constexpr double kG0 = 9.80665;          // m/s²
constexpr double kRAir = 287.05287;      // J/(kg·K)
constexpr double kTropopause = 11000.0;  // m, geopotential
constexpr double kEarthRadius = 6356766.0;
constexpr double kFeet = 0.3048;
constexpr double kExponent = kG0 / (kRAir * kLapse);

// Pressure at geopotential H of the profile with sea-level pressure ps and temperature ts.
double profile_pressure(double h, double ps, double ts) {
  if (h <= kTropopause) return ps * std::pow(1.0 - kLapse * h / ts, kExponent);
  const double t11 = ts - kLapse * kTropopause;
  return profile_pressure(kTropopause, ps, ts) * std::exp(-kG0 * (h - kTropopause) / (kRAir * t11));
}

}  // namespace

double isa_pressure_pa(double hp_m) { return profile_pressure(hp_m, kP0, kT0); }

double geopotential_height_m(double p_pa, const BarometricCorrection& c) {
  const double ps = c.qnh_hpa * 100.0, ts = kT0 + c.isa_deviation_k;
  const double p11 = profile_pressure(kTropopause, ps, ts);
  if (p_pa >= p11) return ts / kLapse * (1.0 - std::pow(p_pa / ps, 1.0 / kExponent));
  const double t11 = ts - kLapse * kTropopause;
  return kTropopause + kRAir * t11 / kG0 * std::log(p11 / p_pa);
}

double height_from_flight_level(double fl, const BarometricCorrection& c) {
  const double h = geopotential_height_m(isa_pressure_pa(fl * 100.0 * kFeet), c);
  return kEarthRadius * h / (kEarthRadius - h) + c.geoid_m;
}

double flight_level_from_height(double height_m, const BarometricCorrection& c) {
  const double h = height_m - c.geoid_m;
  const double geopotential = kEarthRadius * h / (kEarthRadius + h);
  const double p = profile_pressure(geopotential, c.qnh_hpa * 100.0, kT0 + c.isa_deviation_k);
  return geopotential_height_m(p, BarometricCorrection{}) / (100.0 * kFeet);
}

}  // namespace regbench
