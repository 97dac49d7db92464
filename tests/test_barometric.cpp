// Mode C heights (core/barometric.hpp) against values that do not come from the code: the ISA's
// tabulated pressures, the slope R·T/(g·QNH) of a level against QNH, the exact scaling of a
// tropospheric column with its temperature, the ISA's geopotential-to-geometric conversion, and the
// round trip through the inverse.
#include <gtest/gtest.h>

#include "regbench/core/barometric.hpp"

namespace regbench {
namespace {

constexpr double kFeet = 0.3048;

TEST(Barometric, IsaPressuresAreTheTabulatedOnes) {
  // ICAO Doc 7488 at geopotential 0, 5 km, 11 km and 20 km.
  EXPECT_NEAR(isa_pressure_pa(0.0), 101325.0, 1e-6);
  EXPECT_NEAR(isa_pressure_pa(5000.0), 54019.9, 5.0);
  EXPECT_NEAR(isa_pressure_pa(11000.0), 22632.1, 1.0);
  EXPECT_NEAR(isa_pressure_pa(20000.0), 5474.9, 1.0);
}

TEST(Barometric, StandardSettingsGiveThePressureAltitude) {
  for (double hp = -1000.0; hp <= 30000.0; hp += 250.0)
    EXPECT_NEAR(geopotential_height_m(isa_pressure_pa(hp), {}), hp, 1e-6) << hp;
}

TEST(Barometric, QnhLiftsAPressureLevelByItsSlope) {
  // FL10 (about 305 m). H = (T₀/L)(1 − (p/QNH)^(RL/g)) gives ∂H/∂QNH = R·T(H)/(g·QNH): the
  // level's temperature over the sea-level pressure.
  const double hp = 10 * 100 * kFeet, t = 288.15 - 0.0065 * hp;
  const double slope_m_per_hpa = 287.05287 * t / (9.80665 * 1013.25);
  BarometricCorrection high;
  high.qnh_hpa = 1023.25;
  const double lift = height_from_flight_level(10, high) - height_from_flight_level(10, {});
  EXPECT_NEAR(lift, 10.0 * slope_m_per_hpa, 1.0);  // first order in 10 hPa: 1 % of the lift
  EXPECT_GT(lift, 80.0);
}

TEST(Barometric, AWarmerColumnStretchesByItsTemperatureRatio) {
  // With sea-level pressure standard and every temperature ΔT warmer, the tropospheric profile is
  // the ISA's with T₀ + ΔT: a pressure level's geopotential scales by (T₀ + ΔT)/T₀ exactly.
  BarometricCorrection warm;
  warm.isa_deviation_k = 10.0;
  for (double fl : {50.0, 200.0, 300.0}) {
    const double hp = fl * 100 * kFeet;
    EXPECT_NEAR(geopotential_height_m(isa_pressure_pa(hp), warm), hp * 298.15 / 288.15, 1e-6) << fl;
  }
}

TEST(Barometric, GeometricHeightFollowsTheIsaConversionAndTheGeoid) {
  BarometricCorrection c;
  c.geoid_m = 47.0;
  const double h = 300 * 100 * kFeet, r = 6356766.0;
  EXPECT_NEAR(height_from_flight_level(300, c), r * h / (r - h) + 47.0, 1e-6);
}

TEST(Barometric, InverseRoundTrips) {
  BarometricCorrection c;
  c.qnh_hpa = 998.0;
  c.isa_deviation_k = -15.0;
  c.geoid_m = 52.0;
  for (double fl = -5.0; fl <= 600.0; fl += 12.5)
    EXPECT_NEAR(flight_level_from_height(height_from_flight_level(fl, c), c), fl, 1e-9) << fl;
}

}  // namespace
}  // namespace regbench
