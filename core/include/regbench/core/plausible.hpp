#pragma once
// Plausible magnitudes of every input field (scenarios/FORMAT.md, "Plausible ranges").
//
// Two kinds of limit:
//  - hard limits: what no measurement or configuration can hold, and beyond which the arithmetic
//    itself breaks (a coordinate near 1e155 overflows when squared, a σ near 1e-150 underflows
//    when its inverse is squared: the Fisher matrix and every covariance become NaN). Input
//    beyond them is an InputError naming the field, the value and the allowed range.
//  - instrumented limits: what a value can be, but no air-surveillance radar produces (a plot
//    beyond 1,000 km, an elevation below −10°, a plot a day away from the rest of its track).
//    Such rows are reported as warnings, and dropped on request (regbench solve
//    --gate-implausible).
// The hard limits are wide on purpose: they keep the numbers well inside double precision with
// several orders of magnitude to spare, not the physics of any one radar.
#include <charconv>
#include <cmath>
#include <string>

#include "regbench/core/error.hpp"

namespace regbench::plausible {

struct Range {
  double lo;
  double hi;
  const char* unit;  // "m", "deg", "s", "" (dimensionless)
  bool contains(double v) const { return v >= lo && v <= hi; }
};

// ---- plots --------------------------------------------------------------------------------------
inline constexpr Range kPlotTime{-1e10, 1e10, "s"};       // ±317 years about any epoch
inline constexpr Range kPlotRange{0.0, 1e8, "m"};         // 100,000 km (beyond geostationary)
inline constexpr Range kPlotAzimuth{-360.0, 360.0, "deg"};
inline constexpr Range kPlotElevation{-90.0, 90.0, "deg"};
// Target height (m above the ellipsoid, or flat up): from the Dead Sea to beyond geostationary.
inline constexpr Range kPlotHeight{-1e4, 1e8, "m"};
// Instrumented limits (warnings; gated on request).
inline constexpr Range kInstrumentedRange{0.0, 1e6, "m"};          // 1,000 km
inline constexpr Range kInstrumentedElevation{-10.0, 90.0, "deg"};
// Mode C reaches FL1266 (≈ 38.6 km); −1,000 ft is its lowest code. Anything else is not an aircraft.
inline constexpr Range kInstrumentedHeight{-500.0, 40e3, "m"};
inline constexpr double kMaxIsolation_s = 86400.0;  // a plot this far from every other of its track
// The optional kinematic columns: a reported ground speed beyond orbital speed, a heading of
// more than ten turns, a flight level outside kPlotHeight (in hundreds of feet) is no report.
inline constexpr Range kGroundSpeed{0.0, 1e4, "m/s"};
inline constexpr Range kReportedHeading{-3600.0, 3600.0, "deg"};
inline constexpr Range kFlightLevel{-300.0, 3e6, "FL"};

// ---- sensors --------------------------------------------------------------------------------------
inline constexpr Range kSiteHorizontal{-1e7, 1e7, "m"};  // flat ENU x, y: 10,000 km
inline constexpr Range kSiteUp{-1e4, 1e5, "m"};          // flat ENU z and WGS-84 height
inline constexpr Range kLatitude{-90.0, 90.0, "deg"};
inline constexpr Range kLongitude{-180.0, 360.0, "deg"};
inline constexpr Range kSigmaRange{1e-6, 1e5, "m"};
inline constexpr Range kSigmaAngle{1e-9, 10.0, "deg"};   // azimuth and elevation
inline constexpr Range kSigmaHeight{1e-6, 1e5, "m"};
// Effective-Earth factor of a range–azimuth–height sensor (1 geometric, 4/3 standard refraction).
inline constexpr Range kEarthRadiusFactor{0.5, 4.0, ""};
// The geoid's height above the WGS-84 ellipsoid (ASTERIX import --geoid-m): -106 m to +85 m on
// Earth, with room for a local or approximate model.
inline constexpr Range kGeoidHeight{-200.0, 200.0, "m"};
// The ASTERIX import's association and Mode C options (--gate-*, --height-window-s, --qnh-hpa,
// --isa-deviation-k). The gate compares each plot with every plot of its target within the gate
// window, so the window bounds the gate's work: an hour is sixty times the default and covers any
// radar's scan; 0 turns the gate (or the borrowing of heights) off. A gate speed is an aircraft's
// (kGroundSpeed); the distance allowance at most the instrumented range. The atmosphere: below the
// lowest and above the highest sea-level pressure recorded, and ISA ± the hottest and coldest air.
inline constexpr Range kImportWindow{0.0, 3600.0, "s"};
inline constexpr Range kGateDistance{0.0, 1e6, "m"};
inline constexpr Range kSeaLevelPressure{870.0, 1090.0, "hPa"};
inline constexpr Range kIsaDeviation{-80.0, 60.0, "K"};
// Search bounds (and true biases of a scenario), per bias component.
inline constexpr Range kBiasRange{-1e5, 1e5, "m"};
inline constexpr Range kBiasAzimuth{-180.0, 180.0, "deg"};
inline constexpr Range kBiasElevation{-90.0, 90.0, "deg"};
inline constexpr Range kBiasRangeGain{-0.5, 0.5, ""};
inline constexpr Range kBiasTime{-86400.0, 86400.0, "s"};

// ---- scenario specs -------------------------------------------------------------------------------
inline constexpr Range kDuration{1e-3, 1e8, "s"};   // duration_s, alignment.max_gap_s
inline constexpr Range kScenarioTime{0.0, 1e8, "s"};  // start_s, end_s, scan_phase_s
inline constexpr Range kScanPeriod{1e-3, 1e5, "s"};
inline constexpr Range kTargetCount{1.0, 1e6, ""};
inline constexpr Range kSpeed{0.0, 1e4, "m/s"};
inline constexpr Range kHeading{-3600.0, 3600.0, "deg"};
inline constexpr Range kTurnRate{-360.0, 360.0, "deg/s"};
inline constexpr Range kClimb{-1e4, 1e4, "m/s"};
inline constexpr Range kOutlierBox{0.0, 1e7, "m"};

// Shortest round-trip decimal form ("1e+155", "0.02").
inline std::string number_text(double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

// (Built by appending: GCC 12 warns falsely about "literal" + std::string, PR 105651.)
inline std::string describe(const Range& r) {
  std::string s = "[";
  s.append(number_text(r.lo)).append(", ").append(number_text(r.hi)).append("]");
  if (*r.unit) s.append(" ").append(r.unit);
  return s;
}

// Throws InputError(file, line, field, "value V outside the plausible range [lo, hi] unit").
// `text` is the value as written in the input (echoed, cut short), when there is one.
inline void require(double v, const Range& r, const std::string& field, const std::string& file = "",
                    long line = 0, const std::string& text = "") {
  if (r.contains(v)) return;
  std::string what = "value ";
  what.append(text.empty() ? number_text(v) : excerpt(text))
      .append(" outside the plausible range ")
      .append(describe(r))
      .append(" (scenarios/FORMAT.md, \"Plausible ranges\")");
  throw InputError(file, line, field, what);
}

}  // namespace regbench::plausible
