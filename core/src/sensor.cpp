#include "regbench/core/sensor.hpp"

#include <cmath>
#include <set>

#include "regbench/core/error.hpp"
#include "regbench/core/plausible.hpp"

namespace regbench {

std::string_view component_name(BiasComponent c) {
  switch (c) {
    case BiasComponent::kRange: return "range";
    case BiasComponent::kAzimuth: return "azimuth";
    case BiasComponent::kElevation: return "elevation";
    case BiasComponent::kRangeGain: return "range_gain";
    case BiasComponent::kTime: return "time";
  }
  return "?";
}

std::string_view component_field(BiasComponent c) {
  switch (c) {
    case BiasComponent::kRange: return "range_m";
    case BiasComponent::kAzimuth: return "azimuth_deg";
    case BiasComponent::kElevation: return "elevation_deg";
    case BiasComponent::kRangeGain: return "range_gain";
    case BiasComponent::kTime: return "time_s";
  }
  return "?";
}

std::string_view component_unit(BiasComponent c) {
  switch (c) {
    case BiasComponent::kRange: return "m";
    case BiasComponent::kAzimuth:
    case BiasComponent::kElevation: return "deg";
    case BiasComponent::kRangeGain: return "1";
    case BiasComponent::kTime: return "s";
  }
  return "?";
}

BiasComponent parse_component(std::string_view name) {
  for (BiasComponent c : kAllBiasComponents) {
    if (name == component_name(c) || name == component_field(c)) return c;
  }
  throw InputError("unknown bias component '" + std::string(name) +
                   "' (expected range, azimuth, elevation, range_gain or time)");
}

MeasurementKind parse_measurement_kind(std::string_view name) {
  for (MeasurementKind k : {MeasurementKind::kSlantRangeAzimuthElevation, MeasurementKind::kSlantRangeAzimuthHeight})
    if (name == measurement_kind_name(k)) return k;
  throw InputError("unknown measurement '" + std::string(name) +
                   "' (expected range_azimuth_elevation or range_azimuth_height)");
}

Bounds default_bounds(BiasComponent c) {
  switch (c) {
    case BiasComponent::kRange: return {-500.0, 500.0};
    case BiasComponent::kAzimuth: return {-2.0, 2.0};
    case BiasComponent::kElevation: return {-2.0, 2.0};
    case BiasComponent::kRangeGain: return {-1e-3, 1e-3};
    case BiasComponent::kTime: return {-2.0, 2.0};
  }
  return {0.0, 0.0};
}

double Sensor::sigma_of(BiasComponent c) const {
  switch (c) {
    case BiasComponent::kRange: return sigma.range_m;
    case BiasComponent::kAzimuth: return sigma.azimuth_deg;
    case BiasComponent::kElevation: return sigma.elevation_deg;
    default: return 0.0;
  }
}

Eigen::Vector3d Sensor::measurement_variance(int dimension) const {
  const double third = dimension == 3 ? third_sigma() : 0.0;
  return {sigma.range_m * sigma.range_m, sigma.azimuth_deg * sigma.azimuth_deg, third * third};
}

namespace {
void require_finite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw InputError("", 0, field, "value is not a finite number");
}

void check_site(const Sensor& s, FrameKind frame, const std::string& where) {
  using namespace plausible;
  if (frame == FrameKind::kFlatEnu) {
    for (int k = 0; k < 3; ++k) require_finite(s.site.enu[k], where + ".site");
    for (int k = 0; k < 2; ++k) require(s.site.enu[k], kSiteHorizontal, where + ".site");
    require(s.site.enu.z(), kSiteUp, where + ".site");
  } else {
    const Geodetic& g = s.site.geodetic;
    require_finite(g.lat_deg, where + ".site.lat_deg");
    require_finite(g.lon_deg, where + ".site.lon_deg");
    require_finite(g.height_m, where + ".site.height_m");
    require(g.lat_deg, kLatitude, where + ".site.lat_deg");
    require(g.lon_deg, kLongitude, where + ".site.lon_deg");
    require(g.height_m, kSiteUp, where + ".site.height_m");
  }
}

void check_sigma(const Sensor& s, int dimension, const std::string& where) {
  const double sig[3] = {s.sigma.range_m, s.sigma.azimuth_deg, s.sigma.elevation_deg};
  const char* names[3] = {".sigma.range_m", ".sigma.azimuth_deg", ".sigma.elevation_deg"};
  const bool height = s.measures_height();
  for (int k = 0; k < (dimension == 3 ? 3 : 2); ++k) {
    if (k == 2 && height) continue;
    require_finite(sig[k], where + names[k]);
    if (!(sig[k] > 0.0)) throw InputError("", 0, where + names[k], "noise sigma must be > 0");
    plausible::require(sig[k], k == 0 ? plausible::kSigmaRange : plausible::kSigmaAngle, where + names[k]);
  }
  if (!height) return;
  const std::string f = where + ".sigma.height_m";
  require_finite(s.sigma.height_m, f);
  if (!(s.sigma.height_m > 0.0)) throw InputError("", 0, f, "noise sigma must be > 0");
  plausible::require(s.sigma.height_m, plausible::kSigmaHeight, f);
}

void check_measurement_kind(const Sensor& s, int dimension, const std::string& where) {
  if (!s.measures_height()) return;
  if (dimension != 3)
    throw InputError("", 0, where + ".measurement",
                     "range_azimuth_height needs dimension 3 (the height is a 3-D coordinate)");
  if (s.is_free(BiasComponent::kElevation))
    throw InputError("", 0, where + ".estimate",
                     "elevation cannot be estimated for a range_azimuth_height sensor: it measures "
                     "no elevation, so there is no elevation bias");
  require_finite(s.earth_radius_factor, where + ".earth_radius_factor");
  plausible::require(s.earth_radius_factor, plausible::kEarthRadiusFactor, where + ".earth_radius_factor");
}

void check_bounds(const Sensor& s, const std::string& where) {
  for (BiasComponent c : kAllBiasComponents) {
    const Bounds& b = s.bound(c);
    const std::string f = where + ".bounds." + std::string(component_name(c));
    require_finite(b.lower, f);
    require_finite(b.upper, f);
    plausible::require(b.lower, plausible_bias(c), f);
    plausible::require(b.upper, plausible_bias(c), f);
    if (s.is_free(c) && !(b.lower < b.upper)) throw InputError("", 0, f, "lower bound must be < upper bound");
  }
}

// The field names are built only for an error: a recording holds millions of plots.
void check_plot(const Plot& p, const std::vector<Sensor>& sensors, std::size_t index) {
  using namespace plausible;
  auto field = [&](const char* name) { return "plots[" + std::to_string(index) + "]." + name; };
  auto number = [&](double v, const Range& r, const char* name) {
    if (!std::isfinite(v)) require_finite(v, field(name));
    if (!r.contains(v)) require(v, r, field(name));
  };
  if (p.sensor < 0 || p.sensor >= static_cast<int>(sensors.size()))
    throw InputError("", 0, field("sensor"), "names no known sensor");
  if (sensors[static_cast<std::size_t>(p.sensor)].measures_height()) {
    if (std::isnan(p.height_m))
      throw InputError("", 0, field("height_m"),
                       "missing: sensor '" + sensors[static_cast<std::size_t>(p.sensor)].id +
                           "' measures range, azimuth and height");
    number(p.height_m, kPlotHeight, "height_m");
  } else if (!std::isnan(p.height_m)) {
    number(p.height_m, kPlotHeight, "height_m");
  }
  for (auto [v, name] : {std::pair{p.time_s, "time_s"}, {p.range_m, "range_m"}, {p.azimuth_deg, "azimuth_deg"},
                         {p.elevation_deg, "elevation_deg"}})
    if (!std::isfinite(v)) require_finite(v, field(name));
  if (p.range_m < 0.0) throw InputError("", 0, field("range_m"), "range is negative");
  number(p.time_s, kPlotTime, "time_s");
  number(p.range_m, kPlotRange, "range_m");
  number(p.azimuth_deg, kPlotAzimuth, "azimuth_deg");
  number(p.elevation_deg, kPlotElevation, "elevation_deg");
}
}  // namespace

const plausible::Range& plausible_bias(BiasComponent c) {
  switch (c) {
    case BiasComponent::kRange: return plausible::kBiasRange;
    case BiasComponent::kAzimuth: return plausible::kBiasAzimuth;
    case BiasComponent::kElevation: return plausible::kBiasElevation;
    case BiasComponent::kRangeGain: return plausible::kBiasRangeGain;
    case BiasComponent::kTime: return plausible::kBiasTime;
  }
  return plausible::kBiasRange;
}

void Dataset::validate() const {
  if (dimension != 2 && dimension != 3) throw InputError("", 0, "dimension", "must be 2 or 3");
  if (dimension == 2 && frame == FrameKind::kWgs84)
    throw InputError("", 0, "frame",
                     "WGS-84 sites need dimension 3 (a 2-D problem lives in one flat ENU plane)");
  // One sensor is a degenerate registration (nothing to estimate), not an error: the solve says so.
  if (sensors.empty()) throw InputError("", 0, "sensors", "lists no sensor");
  if (frame == FrameKind::kWgs84 && has_common_origin) {
    plausible::require(common_origin.lat_deg, plausible::kLatitude, "origin.lat_deg");
    plausible::require(common_origin.lon_deg, plausible::kLongitude, "origin.lon_deg");
    plausible::require(common_origin.height_m, plausible::kSiteUp, "origin.height_m");
  }
  std::set<std::string> ids;
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const Sensor& s = sensors[i];
    const std::string where = "sensors[" + std::to_string(i) + "]";
    if (s.id.empty()) throw InputError("", 0, where + ".id", "is empty");
    if (!ids.insert(s.id).second)
      throw InputError("", 0, where + ".id", "duplicate sensor id '" + excerpt(s.id) + "'");
    check_site(s, frame, where);
    check_sigma(s, dimension, where);
    check_bounds(s, where);
    check_measurement_kind(s, dimension, where);
    if (dimension == 2 && s.is_free(BiasComponent::kElevation))
      throw InputError("", 0, where + ".estimate", "elevation cannot be estimated in 2-D");
  }
  for (std::size_t i = 0; i < plots.size(); ++i)
    check_plot(plots[i], sensors, i);
}

std::vector<SensorPlacement> Dataset::placements() const {
  std::vector<Site> sites;
  sites.reserve(sensors.size());
  for (const Sensor& s : sensors) sites.push_back(s.site);
  auto out = place_sensors(frame, sites, has_common_origin ? &common_origin : nullptr);
  for (std::size_t i = 0; i < sensors.size(); ++i)
    if (sensors[i].measures_height())
      place_height_geometry(frame, sensors[i].site, sensors[i].earth_radius_factor, &out[i]);
  if (dimension == 2) {
    for (auto& p : out) {
      p.origin.z() = 0.0;
      p.rotation = Mat3::Identity();
      p.identity_rotation = true;
    }
  }
  return out;
}

int Dataset::sensor_index(std::string_view id) const {
  for (std::size_t i = 0; i < sensors.size(); ++i)
    if (sensors[i].id == id) return static_cast<int>(i);
  return -1;
}

}  // namespace regbench
