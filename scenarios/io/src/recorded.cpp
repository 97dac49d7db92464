#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/io/sensor_id.hpp"

#include <algorithm>
#include <charconv>
#include <limits>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "regbench/core/error.hpp"
#include "regbench/core/plausible.hpp"

namespace regbench::scenarios {

std::string format_number(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

namespace {

Site parse_site(FieldReader r, int dimension, FrameKind frame) {
  Site site;
  if (frame == FrameKind::kFlatEnu) {
    if (!r.json().is_array())
      r.fail("frame is enu: the site must be [x, y] or [x, y, z] in metres, got " + r.shown());
    const auto v = r.as_numbers();
    const auto items = r.items();
    for (std::size_t k = 0; k < items.size() && k < 3; ++k)
      items[k].as_number_in(k < 2 ? plausible::kSiteHorizontal : plausible::kSiteUp);
    if (v.size() == 2 && dimension == 2) {
      site.enu = Vec3(v[0], v[1], 0.0);
    } else if (v.size() == 3) {
      site.enu = Vec3(v[0], v[1], v[2]);
    } else {
      r.fail(dimension == 2 ? "expected [x, y] or [x, y, z]" : "3-D needs [x, y, z]");
    }
  } else {
    if (!r.is_object())
      r.fail("frame is wgs84: the site must be {\"lat_deg\", \"lon_deg\", \"height_m\"}, got " +
             r.shown());
    site.geodetic.lat_deg = r.at("lat_deg").as_number_in(plausible::kLatitude);
    site.geodetic.lon_deg = r.at("lon_deg").as_number_in(plausible::kLongitude);
    if (auto h = r.find("height_m")) site.geodetic.height_m = h->as_number_in(plausible::kSiteUp);
    r.done();
  }
  return site;
}

Geodetic parse_geodetic(FieldReader r) {
  if (!r.is_object()) r.fail("expected {\"lat_deg\", \"lon_deg\", \"height_m\"}");
  Site s = parse_site(r, 3, FrameKind::kWgs84);
  return s.geodetic;
}

}  // namespace

void check_estimable(BiasComponent c, const Sensor& s, int dimension) {
  if (s.reference) throw InputError("a reference sensor is unbiased: it estimates nothing");
  if (c == BiasComponent::kElevation && dimension == 2) throw InputError("elevation cannot be estimated in 2-D");
  if (c == BiasComponent::kElevation && s.measures_height())
    throw InputError("elevation cannot be estimated for a range_azimuth_height sensor: it measures no "
                     "elevation, so there is no elevation bias");
}

std::array<bool, kNumBiasComponents> parse_estimate_field(const FieldReader& est, const Sensor& s, int dimension) {
  std::array<bool, kNumBiasComponents> free = {false, false, false, false, false};
  for (const FieldReader& e : est.items()) {
    BiasComponent c;
    try {
      c = parse_component(e.as_string());
      check_estimable(c, s, dimension);
    } catch (const InputError& err) {
      e.fail(err.message());
    }
    if (free[static_cast<int>(c)]) e.fail("component '" + e.as_string() + "' listed twice");
    free[static_cast<int>(c)] = true;
  }
  return free;
}

void parse_bounds_field(const FieldReader& b, Sensor& s) {
  if (!b.is_object()) b.fail("expected {\"range\": [lo, hi], …}");
  for (auto it = b.json().begin(); it != b.json().end(); ++it) {
    FieldReader f = b.sibling(it.value(), b.child_path(it.key()));
    BiasComponent c;
    try {
      c = parse_component(it.key());
    } catch (const InputError& err) {
      f.fail(err.message());
    }
    const auto [lo, hi] = f.as_interval(true);
    try {
      plausible::require(lo, plausible_bias(c), f.path());
      plausible::require(hi, plausible_bias(c), f.path());
    } catch (const InputError& e) {
      f.fail(e.message());
    }
    s.bounds[static_cast<int>(c)] = {lo, hi};
  }
}

std::string read_sensor_id(const FieldReader& f) {
  std::string id = f.as_string();
  if (id.empty()) f.fail("is empty");
  if (id.find_first_of(std::string_view(",\"\n\r\0", 5)) != std::string::npos)
    f.fail("a sensor id must not contain a comma, a quote, a NUL or a line break");
  return id;
}

Sensor parse_sensor_fields(FieldReader& r, int dimension, FrameKind frame) {
  if (!r.is_object()) r.fail("expected a sensor object");
  Sensor s;
  s.id = read_sensor_id(r.at("id"));
  s.site = parse_site(r.at("site"), dimension, frame);
  if (auto m = r.find("measurement")) {
    try {
      s.measurement = parse_measurement_kind(m->as_string());
    } catch (const InputError& err) {
      m->fail(err.message());
    }
    if (s.measures_height() && dimension != 3)
      m->fail("range_azimuth_height needs dimension 3 (the height is a 3-D coordinate)");
  }
  if (auto k = r.find("earth_radius_factor")) {
    if (!s.measures_height()) k->fail("only a range_azimuth_height sensor has an earth_radius_factor");
    s.earth_radius_factor = k->as_number_in(plausible::kEarthRadiusFactor);
  }
  {
    FieldReader sig = r.at("sigma");
    if (!sig.is_object()) sig.fail("expected {\"range_m\", \"azimuth_deg\", \"elevation_deg\"}");
    auto sigma = [](const FieldReader& f, const plausible::Range& range) {
      f.as_positive();
      return f.as_number_in(range);
    };
    s.sigma.range_m = sigma(sig.at("range_m"), plausible::kSigmaRange);
    s.sigma.azimuth_deg = sigma(sig.at("azimuth_deg"), plausible::kSigmaAngle);
    if (dimension == 3 && !s.measures_height()) {
      s.sigma.elevation_deg = sigma(sig.at("elevation_deg"), plausible::kSigmaAngle);
    } else if (auto e = sig.find("elevation_deg")) {
      s.sigma.elevation_deg = sigma(*e, plausible::kSigmaAngle);
    }
    if (auto h = sig.find("height_m")) {
      if (!s.measures_height()) h->fail("only a range_azimuth_height sensor has a height sigma");
      s.sigma.height_m = sigma(*h, plausible::kSigmaHeight);
    }
    sig.done();
  }
  s.reference = r.value_or("reference", false);
  s.free = {true, true, dimension == 3 && !s.measures_height(), false, false};
  if (auto est = r.find("estimate")) {
    if (s.reference) est->fail("a reference sensor is unbiased: it estimates nothing");
    s.free = parse_estimate_field(*est, s, dimension);
  }
  if (auto b = r.find("bounds")) parse_bounds_field(*b, s);
  return s;
}

nlohmann::json sensor_fields_to_json(const Sensor& s, int dimension, FrameKind frame) {
  nlohmann::json j;
  j["id"] = s.id;
  if (frame == FrameKind::kFlatEnu) {
    j["site"] = {s.site.enu.x(), s.site.enu.y(), s.site.enu.z()};
  } else {
    j["site"] = {{"lat_deg", s.site.geodetic.lat_deg},
                 {"lon_deg", s.site.geodetic.lon_deg},
                 {"height_m", s.site.geodetic.height_m}};
  }
  if (s.measures_height()) {
    j["measurement"] = std::string(measurement_kind_name(s.measurement));
    if (s.earth_radius_factor != 1.0) j["earth_radius_factor"] = s.earth_radius_factor;
  }
  j["sigma"] = {{"range_m", s.sigma.range_m}, {"azimuth_deg", s.sigma.azimuth_deg}};
  if ((dimension == 3 && !s.measures_height()) || s.sigma.elevation_deg != NoiseSigma{}.elevation_deg)
    j["sigma"]["elevation_deg"] = s.sigma.elevation_deg;
  if (s.measures_height()) j["sigma"]["height_m"] = s.sigma.height_m;
  j["reference"] = s.reference;
  if (!s.reference) {
    nlohmann::json est = nlohmann::json::array();
    for (BiasComponent c : kAllBiasComponents)
      if (s.free[static_cast<int>(c)]) est.push_back(std::string(component_name(c)));
    j["estimate"] = est;
  }
  nlohmann::json bounds = nlohmann::json::object();
  for (BiasComponent c : kAllBiasComponents) {
    const Bounds& b = s.bound(c);
    bounds[std::string(component_name(c))] = {b.lower, b.upper};
  }
  j["bounds"] = bounds;
  return j;
}

SensorsFile parse_sensors_json(const nlohmann::json& j, const std::string& file) {
  return parse_sensors_json(FieldReader(j, file));
}

SensorsFile parse_sensors_json(FieldReader root) {
  if (!root.is_object()) root.fail("SENSORS.json must hold an object {\"dimension\", \"frame\", \"sensors\"}");
  SensorsFile out;
  {
    FieldReader f = root.at("dimension");
    out.dimension = f.as_int();
    if (out.dimension != 2 && out.dimension != 3) f.fail("must be 2 or 3");
  }
  {
    FieldReader f = root.at("frame");
    const std::string frame = f.as_string();
    if (frame == "enu") {
      out.frame = FrameKind::kFlatEnu;
    } else if (frame == "wgs84") {
      out.frame = FrameKind::kWgs84;
      if (out.dimension == 2)
        f.fail("WGS-84 sites need dimension 3 (a 2-D problem lives in one flat ENU plane)");
    } else {
      f.fail("must be \"enu\" or \"wgs84\" (got \"" + excerpt(frame) + "\")");
    }
  }
  if (auto o = root.find("origin")) {
    if (out.frame != FrameKind::kWgs84) o->fail("a common origin is only used with frame wgs84");
    out.has_origin = true;
    out.origin = parse_geodetic(*o);
  }
  FieldReader sensors = root.at("sensors");
  std::set<std::string> ids;
  for (FieldReader s : sensors.items()) {
    Sensor sensor = parse_sensor_fields(s, out.dimension, out.frame);
    s.done();
    if (!ids.insert(sensor.id).second)
      s.at("id").fail("duplicate sensor id '" + excerpt(sensor.id) + "'");
    out.sensors.push_back(std::move(sensor));
  }
  root.done();
  // One sensor is accepted: `solve` reports that nothing can be estimated (a degenerate problem).
  if (out.sensors.empty()) sensors.fail("lists no sensor");
  return out;
}

SensorsFile read_sensors_json(const std::string& path) {
  const JsonDocument doc = read_json_document(path);
  SensorsFile out = parse_sensors_json(doc.root());
  out.lines = doc.lines;
  return out;
}

// ---------------------------------------------------------------------------------------------
// PLOTS.csv


namespace {
// "plots[12].range_m" → 12 and "range_m"; false for any other field.
bool split_plot_field(const std::string& field, std::size_t& index, std::string& rest) {
  if (field.rfind("plots[", 0) != 0) return false;
  const auto close = field.find(']');
  if (close == std::string::npos) return false;
  index = std::stoul(field.substr(6, close - 6));
  rest = close + 2 <= field.size() ? field.substr(close + 2) : "";
  return true;
}
}  // namespace

RecordedData read_recorded(const std::string& sensors_json_path, const std::string& plots_csv_path,
                           const PlotsReadOptions& options) {
  SensorsFile sf = read_sensors_json(sensors_json_path);
  PlotsFile pf = read_plots_csv(plots_csv_path, sf.sensors, sf.dimension, options);
  return assemble_recorded(std::move(sf), std::move(pf), sensors_json_path, plots_csv_path);
}

RecordedData assemble_recorded(SensorsFile sf, PlotsFile pf, const std::string& sensors_json_path,
                               const std::string& plots_csv_path) {
  RecordedData out;
  out.dataset.dimension = sf.dimension;
  out.dataset.frame = sf.frame;
  out.dataset.has_common_origin = sf.has_origin;
  out.dataset.common_origin = sf.origin;
  out.dataset.sensors = std::move(sf.sensors);
  out.dataset.plots = std::move(pf.plots);
  out.target_names = std::move(pf.target_names);
  out.implausible = std::move(pf.implausible);
  out.kinematics = std::move(pf.kinematics);
  try {
    out.dataset.validate();
  } catch (const InputError& e) {
    std::size_t k = 0;
    std::string rest;
    if (split_plot_field(e.field(), k, rest))
      throw InputError(plots_csv_path, k < pf.lines.size() ? pf.lines[k] : 0, rest, e.message());
    throw e.at(sensors_json_path, line_of(sf.lines.get(), e.field()));
  }
  const std::vector<std::size_t> without = free_sensors_without_plots(out.dataset);
  if (without.size() > kMaxSensorsWithoutPlots) {
    const std::string field = "sensors[" + std::to_string(without.front()) + "]";
    throw InputError(sensors_json_path, line_of(sf.lines.get(), field), field,
                     std::to_string(without.size()) + " sensors with free components have no plot in " +
                         plots_csv_path + " (the first: '" + excerpt(out.dataset.sensors[without.front()].id) +
                         "'); the data say nothing of them, and each adds its components to every matrix of "
                         "the solve, so at most " + std::to_string(kMaxSensorsWithoutPlots) +
                         " are accepted: remove them from SENSORS.json, or give them \"estimate\": []");
  }
  return out;
}

std::vector<std::size_t> free_sensors_without_plots(const Dataset& data) {
  std::vector<char> seen(data.sensors.size(), 0);
  for (const Plot& p : data.plots) seen[static_cast<std::size_t>(p.sensor)] = 1;
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < data.sensors.size(); ++i) {
    const Sensor& s = data.sensors[i];
    const bool any_free = std::any_of(kAllBiasComponents.begin(), kAllBiasComponents.end(),
                                      [&](BiasComponent c) { return s.is_free(c); });
    if (!seen[i] && any_free) out.push_back(i);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Writers

nlohmann::json sensors_to_json(const Dataset& data) {
  nlohmann::json j;
  j["dimension"] = data.dimension;
  j["frame"] = data.frame == FrameKind::kWgs84 ? "wgs84" : "enu";
  if (data.frame == FrameKind::kWgs84 && data.has_common_origin)
    j["origin"] = {{"lat_deg", data.common_origin.lat_deg},
                   {"lon_deg", data.common_origin.lon_deg},
                   {"height_m", data.common_origin.height_m}};
  j["sensors"] = nlohmann::json::array();
  for (const Sensor& s : data.sensors) j["sensors"].push_back(sensor_fields_to_json(s, data.dimension, data.frame));
  return j;
}

void write_sensors_json(const Dataset& data, const std::string& path) {
  // nlohmann writes doubles in shortest round-trip form.
  write_file_atomically(path, sensors_to_json(data).dump(2) + "\n");
}

namespace {
std::string csv_field(const std::string& s) {
  const bool padded = !s.empty() && (s.front() == ' ' || s.front() == '\t' || s.back() == ' ' || s.back() == '\t');
  if (s.find_first_of(",\"\n\r") == std::string::npos && !padded) return s;
  std::string q = "\"";
  for (char c : s) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
}  // namespace

// Rows are formatted into a buffer with std::to_chars (the shortest round-trip form, as
// format_number) and handed to the stream in large pieces: a day of a network is tens of millions
// of rows.
void write_plots_csv(const Dataset& data, std::ostream& out, const std::map<int, std::string>* target_names) {
  const bool el = data.dimension == 3;
  const bool height = el && std::any_of(data.sensors.begin(), data.sensors.end(),
                                         [](const Sensor& s) { return s.measures_height(); });
  std::string buf = std::string("sensor,target,time_s,range_m,azimuth_deg") + (el ? ",elevation_deg" : "") +
                    (height ? ",height_m" : "") + "\n";
  std::vector<std::string> sensor_ids;
  for (const Sensor& s : data.sensors) sensor_ids.push_back(csv_field(s.id));
  auto number = [&buf](double v) {
    char tmp[64];
    buf.append(tmp, std::to_chars(tmp, tmp + sizeof tmp, v).ptr);
  };
  constexpr std::size_t kFlush = 1 << 20;
  int last_target = 0;
  std::string target;
  for (const Plot& p : data.plots) {
    if (target.empty() || p.target != last_target) {
      last_target = p.target;
      target = std::to_string(p.target);
      if (target_names)
        if (auto it = target_names->find(p.target); it != target_names->end()) target = it->second;
      target = csv_field(target);
    }
    const std::size_t s = static_cast<std::size_t>(p.sensor);
    buf.append(sensor_ids.at(s)).append(1, ',').append(target).append(1, ',');
    number(p.time_s);
    buf.push_back(',');
    number(p.range_m);
    buf.push_back(',');
    number(p.azimuth_deg);
    const bool height_sensor = data.sensors[s].measures_height();
    if (el) {
      buf.push_back(',');
      if (!height_sensor) number(p.elevation_deg);
    }
    if (height) {
      buf.push_back(',');
      if (!std::isnan(p.height_m)) number(p.height_m);
    }
    buf.push_back('\n');
    if (buf.size() >= kFlush) {
      out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
      buf.clear();
    }
  }
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
}

void write_plots_csv(const Dataset& data, const std::string& path, const std::map<int, std::string>* target_names) {
  AtomicFile file(path);
  write_plots_csv(data, file.stream(), target_names);
  file.commit();
}

nlohmann::json biases_to_json(const std::vector<Sensor>& sensors, const Biases& biases) {
  nlohmann::json j = nlohmann::json::object();
  for (std::size_t i = 0; i < sensors.size() && i < biases.size(); ++i) {
    nlohmann::json b;
    for (BiasComponent c : kAllBiasComponents) b[std::string(component_field(c))] = biases[i][c];
    j[sensors[i].id] = b;
  }
  return j;
}

}  // namespace regbench::scenarios
