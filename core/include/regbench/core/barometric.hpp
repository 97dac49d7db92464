#pragma once
// Barometric altitude (Mode C, ADS-B's barometric flight level) → geometric height.
//
// A flight level is a pressure altitude, H_p = 100 ft · FL: the geopotential height at which the
// ICAO standard atmosphere (ISA: sea-level pressure p₀ = 1013.25 hPa and temperature T₀ = 288.15 K,
// lapse rate L = 6.5 K/km up to the tropopause at 11 km geopotential, isothermal above) has the
// aircraft's static pressure p. In the troposphere
//     p = p₀ · (1 − L·H/T₀)^(g₀/(R·L)),   above   p = p₁₁ · exp(−g₀ (H − 11 km) / (R·T₁₁)).
// The local atmosphere is modelled as the same profile with sea-level pressure QNH and every
// temperature offset by ΔT (the ISA deviation): the aircraft's geopotential height is where that
// atmosphere has pressure p, so
//     H = ((T₀+ΔT)/L) · (1 − (p/QNH)^(R·L/g₀))   (troposphere).
// With QNH = 1013.25 hPa and ΔT = 0 this is H_p itself. A higher QNH lifts a pressure level by about
// 8.3 m/hPa near the ground; a warmer atmosphere stretches it by ΔT/T over the column (the familiar
// 4 % per 10 K). Geometric height above mean sea level h = R_E·H/(R_E − H), R_E = 6,356,766 m (the
// ISA's own conversion); above the ellipsoid, + the geoid undulation N.
// Above 20 km the isothermal layer is continued (the ISA warms again there; civil traffic flies
// below FL600 ≈ 18.3 km, and with the defaults the conversion is exact at every level anyway).
// Not modelled: humidity, a lapse rate other than the standard one, horizontal pressure gradients.

namespace regbench {

struct BarometricCorrection {
  double qnh_hpa = 1013.25;     // sea-level pressure of the local atmosphere
  double isa_deviation_k = 0.0;  // temperature offset from the ISA, every level
  double geoid_m = 0.0;          // geoid undulation N: ellipsoidal = orthometric + N
};

// ISA static pressure (Pa) at pressure altitude hp_m (geopotential metres).
double isa_pressure_pa(double hp_m);

// Geopotential height (m) of pressure p_pa in the local atmosphere of `c` (QNH, ΔT).
double geopotential_height_m(double p_pa, const BarometricCorrection& c);

// Height above the ellipsoid (m) of an aircraft reporting flight level fl (hundreds of feet).
double height_from_flight_level(double fl, const BarometricCorrection& c);

// The inverse: the flight level an aircraft at ellipsoidal height height_m reports.
double flight_level_from_height(double height_m, const BarometricCorrection& c);

}  // namespace regbench
