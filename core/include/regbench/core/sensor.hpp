#pragma once
// Sensors and their plots: the raw input of a registration problem.
#include <array>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "regbench/core/geometry.hpp"
#include "regbench/core/plausible.hpp"

namespace regbench {

// The systematic-error components of one sensor (docs/conventions.md §4), in interface units:
//   kRange      b_r  metres        r_meas = (1 + g)·r_true + b_r
//   kAzimuth    b_θ  degrees       θ_meas = θ_true + b_θ
//   kElevation  b_φ  degrees       φ_meas = φ_true + b_φ
//   kRangeGain  g    dimensionless
//   kTime       b_t  seconds       t_meas = t_true + b_t
// Convention: bias, i.e. measured = true + bias. The paper's Δ is the correction, Δ = −bias.
enum class BiasComponent : int { kRange = 0, kAzimuth = 1, kElevation = 2, kRangeGain = 3, kTime = 4 };
inline constexpr int kNumBiasComponents = 5;
inline constexpr std::array<BiasComponent, kNumBiasComponents> kAllBiasComponents = {
    BiasComponent::kRange, BiasComponent::kAzimuth, BiasComponent::kElevation,
    BiasComponent::kRangeGain, BiasComponent::kTime};

// "range", "azimuth", "elevation", "range_gain", "time" — the names used in files and options.
std::string_view component_name(BiasComponent c);
// "range_m", "azimuth_deg", "elevation_deg", "range_gain", "time_s" — the names of result fields.
std::string_view component_field(BiasComponent c);
std::string_view component_unit(BiasComponent c);
// Parses a component name; throws InputError naming the unknown word.
BiasComponent parse_component(std::string_view name);

// Parses "range_azimuth_elevation" or "range_azimuth_height"; throws InputError naming the word.
MeasurementKind parse_measurement_kind(std::string_view name);

struct Bounds {
  double lower = 0.0;
  double upper = 0.0;
};

// Default search bounds per component: the paper's ±500 m and ±2°, ±2° for elevation, ±1e-3 for the
// range gain (ten times the typical 1e-4 of docs/conventions.md §7), ±2 s for the clock offset.
Bounds default_bounds(BiasComponent c);
// The plausible range of a bias of component c, and of its search bounds (plausible.hpp).
const plausible::Range& plausible_bias(BiasComponent c);

// Noise of the measured coordinates. height_m is that of a range–azimuth–height sensor's height
// (Mode C / Mode S altitude or ADS-B): the default 25 m is the 25 ft quantisation of Mode S
// altitude (uniform, σ = 7.6 m/√12 = 2.2 m) combined with an altimetry system error of σ ≈ 25 m
// (RVSM's 245 ft limit read as a 3σ figure). The flight-level → geometric conversion error of a
// non-standard atmosphere is a slowly varying bias, not white noise, and is not in this σ.
struct NoiseSigma {
  double range_m = 50.0;
  double azimuth_deg = 0.05;
  double elevation_deg = 0.05;
  double height_m = 25.0;
};

struct Sensor {
  std::string id;
  Site site;
  NoiseSigma sigma;
  // What the third coordinate of a plot is (measurement_kind.hpp). A range–azimuth–height sensor's
  // elevation bias is never estimated (validate() refuses free[kElevation] for it).
  MeasurementKind measurement = MeasurementKind::kSlantRangeAzimuthElevation;
  // Range–azimuth–height only: the effective-Earth factor k of the sphere through which range and
  // height give the elevation (measurement_model.hpp); 1 = geometric, 4/3 = standard refraction.
  double earth_radius_factor = 1.0;
  // Which components are estimated; fixed ones are held at zero.
  std::array<bool, kNumBiasComponents> free = {true, true, false, false, false};
  std::array<Bounds, kNumBiasComponents> bounds = {
      default_bounds(BiasComponent::kRange), default_bounds(BiasComponent::kAzimuth),
      default_bounds(BiasComponent::kElevation), default_bounds(BiasComponent::kRangeGain),
      default_bounds(BiasComponent::kTime)};
  // A reference sensor (ADS-B, a surveyed radar) is unbiased: all its components are fixed at zero.
  bool reference = false;

  bool is_free(BiasComponent c) const { return !reference && free[static_cast<int>(c)]; }
  const Bounds& bound(BiasComponent c) const { return bounds[static_cast<int>(c)]; }
  double sigma_of(BiasComponent c) const;  // σ of the measured coordinate c (range, az, el), else 0
  bool measures_height() const { return measurement == MeasurementKind::kSlantRangeAzimuthHeight; }
  // σ of the third measured coordinate: elevation (°) or height (m).
  double third_sigma() const { return measures_height() ? sigma.height_m : sigma.elevation_deg; }
  // Variances of the measured coordinates (r, θ, third); the third is 0 in 2-D.
  Eigen::Vector3d measurement_variance(int dimension) const;
};

// One detection: times in seconds, range in metres, angles in degrees.
struct Plot {
  int sensor = 0;  // index into Dataset::sensors
  int target = 0;  // target id: plots of one target across sensors are associated already
  double time_s = 0.0;
  double range_m = 0.0;
  double azimuth_deg = 0.0;
  double elevation_deg = 0.0;
  // Target height above the ellipsoid (WGS-84) or the flat frame's up coordinate, metres; NaN when
  // the plot has none. The third coordinate of a range–azimuth–height sensor's plot.
  double height_m = std::numeric_limits<double>::quiet_NaN();
};

// The plot's third measured coordinate for a sensor of kind k: elevation (°) or height (m).
inline double third_coordinate(const Plot& p, MeasurementKind k) {
  return k == MeasurementKind::kSlantRangeAzimuthHeight ? p.height_m : p.elevation_deg;
}

// The raw input: sensors, their plots, the frame and the dimension.
struct Dataset {
  int dimension = 2;  // 2: plane (elevation 0, sites' heights ignored), 3: full slant geometry
  FrameKind frame = FrameKind::kFlatEnu;
  bool has_common_origin = false;  // WGS-84 only: use `common_origin` instead of the first site
  Geodetic common_origin;
  std::vector<Sensor> sensors;
  std::vector<Plot> plots;

  // Throws InputError for: <2 sensors, duplicate ids, non-finite values, a value outside its
  // plausible range (plausible.hpp: sites, σ, bounds, plot time, range, azimuth, elevation, height),
  // a plot naming a sensor that does not exist, 2-D with WGS-84, a negative range, bounds with
  // lower > upper, a range–azimuth–height sensor in 2-D, with its elevation free ("sensors[i].estimate")
  // or a plot of it without a height. Fields are named "sensors[i].sigma.range_m", "plots[k].range_m".
  void validate() const;
  std::vector<SensorPlacement> placements() const;
  int sensor_index(std::string_view id) const;  // −1 when absent
};

}  // namespace regbench
