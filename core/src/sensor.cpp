#include "regbench/core/sensor.hpp"

#include <cmath>
#include <set>

#include "regbench/core/error.hpp"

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

namespace {
void require_finite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw InputError("", 0, field, "value is not a finite number");
}
}  // namespace

void Dataset::validate() const {
  if (dimension != 2 && dimension != 3) throw InputError("", 0, "dimension", "must be 2 or 3");
  if (dimension == 2 && frame == FrameKind::kWgs84)
    throw InputError("", 0, "frame",
                     "WGS-84 sites need dimension 3 (a 2-D problem lives in one flat ENU plane)");
  if (sensors.size() < 2) throw InputError("", 0, "sensors", "registration needs at least two sensors");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < sensors.size(); ++i) {
    const Sensor& s = sensors[i];
    const std::string where = "sensors[" + std::to_string(i) + "]";
    if (s.id.empty()) throw InputError("", 0, where + ".id", "is empty");
    if (!ids.insert(s.id).second) throw InputError("", 0, where + ".id", "duplicate sensor id '" + s.id + "'");
    for (int k = 0; k < 3; ++k) require_finite(s.site.enu[k], where + ".site");
    require_finite(s.site.geodetic.lat_deg, where + ".site.lat_deg");
    require_finite(s.site.geodetic.lon_deg, where + ".site.lon_deg");
    require_finite(s.site.geodetic.height_m, where + ".site.height_m");
    if (frame == FrameKind::kWgs84 && std::abs(s.site.geodetic.lat_deg) > 90.0)
      throw InputError("", 0, where + ".site.lat_deg", "latitude outside [-90, 90]");
    const double sig[3] = {s.sigma.range_m, s.sigma.azimuth_deg, s.sigma.elevation_deg};
    const char* names[3] = {".sigma.range_m", ".sigma.azimuth_deg", ".sigma.elevation_deg"};
    for (int k = 0; k < (dimension == 3 ? 3 : 2); ++k) {
      require_finite(sig[k], where + names[k]);
      if (!(sig[k] > 0.0)) throw InputError("", 0, where + names[k], "noise sigma must be > 0");
    }
    for (BiasComponent c : kAllBiasComponents) {
      const Bounds& b = s.bound(c);
      const std::string f = where + ".bounds." + std::string(component_name(c));
      require_finite(b.lower, f);
      require_finite(b.upper, f);
      if (s.is_free(c) && !(b.lower < b.upper)) throw InputError("", 0, f, "lower bound must be < upper bound");
    }
    if (dimension == 2 && s.is_free(BiasComponent::kElevation))
      throw InputError("", 0, where + ".estimate", "elevation cannot be estimated in 2-D");
  }
  for (std::size_t i = 0; i < plots.size(); ++i) {
    const Plot& p = plots[i];
    const std::string where = "plots[" + std::to_string(i) + "]";
    if (p.sensor < 0 || p.sensor >= static_cast<int>(sensors.size()))
      throw InputError("", 0, where + ".sensor", "names no known sensor");
    require_finite(p.time_s, where + ".time_s");
    require_finite(p.range_m, where + ".range_m");
    require_finite(p.azimuth_deg, where + ".azimuth_deg");
    require_finite(p.elevation_deg, where + ".elevation_deg");
    if (p.range_m < 0.0) throw InputError("", 0, where + ".range_m", "range is negative");
  }
}

std::vector<SensorPlacement> Dataset::placements() const {
  std::vector<Site> sites;
  sites.reserve(sensors.size());
  for (const Sensor& s : sensors) sites.push_back(s.site);
  auto out = place_sensors(frame, sites, has_common_origin ? &common_origin : nullptr);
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
