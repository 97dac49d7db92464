#include "regbench/scenarios/recorded.hpp"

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

Sensor parse_sensor_fields(FieldReader& r, int dimension, FrameKind frame) {
  if (!r.is_object()) r.fail("expected a sensor object");
  Sensor s;
  {
    FieldReader f = r.at("id");
    s.id = f.as_string();
    if (s.id.empty()) f.fail("is empty");
    if (s.id.find_first_of(",\"\n\r") != std::string::npos)
      f.fail("a sensor id must not contain a comma, a quote or a line break");
  }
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
    s.free = {false, false, false, false, false};
    for (const FieldReader& e : est->items()) {
      BiasComponent c;
      try {
        c = parse_component(e.as_string());
      } catch (const InputError& err) {
        e.fail(err.message());
      }
      if (s.free[static_cast<int>(c)]) e.fail("component '" + e.as_string() + "' listed twice");
      if (c == BiasComponent::kElevation && dimension == 2)
        e.fail("elevation cannot be estimated in 2-D");
      if (c == BiasComponent::kElevation && s.measures_height())
        e.fail("elevation cannot be estimated for a range_azimuth_height sensor: it measures no "
               "elevation, so there is no elevation bias");
      s.free[static_cast<int>(c)] = true;
    }
  }
  if (auto b = r.find("bounds")) {
    if (!b->is_object()) b->fail("expected {\"range\": [lo, hi], …}");
    for (auto it = b->json().begin(); it != b->json().end(); ++it) {
      FieldReader f = b->sibling(it.value(), b->child_path(it.key()));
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
  if (out.sensors.size() < 2) sensors.fail("registration needs at least two sensors");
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

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return std::string(s.substr(a, b - a));
}

// Splits one CSV line; fields may be double-quoted ("" inside quotes is a quote).
std::vector<std::string> split_csv(const std::string& line, const std::string& file, long line_no) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false, was_quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cur += ch;
      }
    } else if (ch == '"') {
      if (!trim(cur).empty()) throw InputError(file, line_no, "", "stray quote inside a field");
      cur.clear();
      quoted = was_quoted = true;
    } else if (ch == ',') {
      out.push_back(was_quoted ? cur : trim(cur));
      cur.clear();
      was_quoted = false;
    } else {
      if (was_quoted && ch != ' ' && ch != '\t' && ch != '\r')
        throw InputError(file, line_no, "", "text after a closing quote");
      if (!was_quoted) cur += ch;
    }
  }
  if (quoted) throw InputError(file, line_no, "", "unterminated quote");
  out.push_back(was_quoted ? cur : trim(cur));
  return out;
}

double parse_double(const std::string& text, const std::string& file, long line, const std::string& field) {
  if (text.empty()) throw InputError(file, line, field, "empty value (expected a number)");
  double v = 0.0;
  const char* first = text.data();
  if (*first == '+') ++first;
  auto res = std::from_chars(first, text.data() + text.size(), v);
  if (res.ec == std::errc::result_out_of_range)
    throw InputError(file, line, field, "number out of range: '" + excerpt(text) + "'");
  if (res.ec != std::errc() || res.ptr != text.data() + text.size())
    throw InputError(file, line, field, "not a number: '" + excerpt(text) + "'");
  if (!std::isfinite(v)) throw InputError(file, line, field, "not a finite number: '" + excerpt(text) + "'");
  return v;
}

bool parse_int_exact(const std::string& text, long& out) {
  if (text.empty()) return false;
  const char* first = text.data();
  auto res = std::from_chars(first, text.data() + text.size(), out);
  return res.ec == std::errc() && res.ptr == text.data() + text.size() &&
         out >= -2147483647L && out <= 2147483647L;
}

// One line, ended by \n, \r\n or a lone \r (old Mac files); false at the end of the input.
bool read_line(std::istream& in, std::string& line) {
  line.clear();
  std::streambuf* sb = in.rdbuf();
  using Traits = std::char_traits<char>;
  int c = sb->sbumpc();
  if (c == Traits::eof()) {
    in.setstate(std::ios::eofbit);
    return false;
  }
  for (; c != Traits::eof(); c = sb->sbumpc()) {
    if (c == '\n') return true;
    if (c == '\r') {
      if (sb->sgetc() == '\n') sb->sbumpc();
      return true;
    }
    line.push_back(static_cast<char>(c));
  }
  return true;
}

const char* const kColumns[] = {"sensor",        "target",       "time_s",           "range_m",     "azimuth_deg",
                                "elevation_deg", "flight_level", "ground_speed_mps", "heading_deg", "height_m"};
enum { kSensor, kTarget, kTime, kRange, kAzimuth, kElevation, kFlightLevel, kGroundSpeed, kHeading, kHeight, kNumColumns };

std::vector<int> parse_header(const std::vector<std::string>& fields, const std::string& file, long line_no,
                              int dimension, const std::vector<Sensor>& sensors) {
  std::vector<int> col(kNumColumns, -1);
  for (std::size_t k = 0; k < fields.size(); ++k) {
    int which = -1;
    for (int c = 0; c < kNumColumns; ++c)
      if (fields[k] == kColumns[c]) which = c;
    if (which < 0)
      throw InputError(file, line_no, fields[k].empty() ? "header" : fields[k],
                       "unknown column (expected sensor,target,time_s,range_m,azimuth_deg"
                       "[,elevation_deg][,flight_level,ground_speed_mps,heading_deg][,height_m])");
    if (col[which] >= 0) throw InputError(file, line_no, fields[k], "column appears twice");
    col[which] = static_cast<int>(k);
  }
  for (int c = 0; c < kElevation; ++c)
    if (col[c] < 0) throw InputError(file, line_no, kColumns[c], "missing column in the header");
  const bool any_height = std::any_of(sensors.begin(), sensors.end(), [](const Sensor& s) { return s.measures_height(); });
  const bool any_elevation = std::any_of(sensors.begin(), sensors.end(), [](const Sensor& s) { return !s.measures_height(); });
  if (dimension == 3 && any_elevation && col[kElevation] < 0)
    throw InputError(file, line_no, "elevation_deg", "missing column in the header (the sensors are 3-D)");
  if (dimension == 3 && any_height && col[kHeight] < 0)
    throw InputError(file, line_no, "height_m",
                     "missing column in the header (a sensor measures range, azimuth and height)");
  return col;
}

struct Row {
  long line;
  int sensor;
  std::string target;
  double t, r, az, el;
  double height = std::numeric_limits<double>::quiet_NaN();  // empty cell or no column: none
  PlotKinematics kin;
  bool drop = false;
};

// Checks one number of a row against its plausible range (an error, or gated) and its
// instrumented range (a warning, or gated). Returns false when the row is to be dropped.
bool check_value(double v, const std::string& text, const plausible::Range& hard, const plausible::Range* soft,
                 const char* field, long line, const std::string& file, const PlotsReadOptions& options,
                 std::vector<ImplausibleRow>& out) {
  if (!hard.contains(v)) {
    if (!options.gate_implausible) plausible::require(v, hard, field, file, line, text);
    out.push_back({line, field, excerpt(text), "outside the plausible range " + plausible::describe(hard), true});
    return false;
  }
  if (soft && !soft->contains(v)) {
    out.push_back({line, field, excerpt(text),
                   "outside the instrumented range " + plausible::describe(*soft), options.gate_implausible});
    return !options.gate_implausible;
  }
  return true;
}

Row parse_row(const std::vector<std::string>& fields, const std::vector<int>& col, long line_no,
              const std::string& file, const std::map<std::string, int>& sensor_of,
              const std::vector<Sensor>& sensors, const PlotsReadOptions& options,
              std::vector<ImplausibleRow>& implausible) {
  Row row;
  row.line = line_no;
  const std::string& id = fields[col[kSensor]];
  auto it = sensor_of.find(id);
  if (it == sensor_of.end()) {
    std::string known;
    for (const Sensor& s : sensors) known += (known.empty() ? "" : ", ") + s.id;
    throw InputError(file, line_no, "sensor",
                     "unknown sensor id '" + excerpt(id) + "' (known: " + excerpt(known) + ")");
  }
  row.sensor = it->second;
  row.target = fields[col[kTarget]];
  if (row.target.empty()) throw InputError(file, line_no, "target", "empty target id");
  row.t = parse_double(fields[col[kTime]], file, line_no, "time_s");
  row.r = parse_double(fields[col[kRange]], file, line_no, "range_m");
  if (row.r < 0.0) throw InputError(file, line_no, "range_m", "negative range");
  row.az = parse_double(fields[col[kAzimuth]], file, line_no, "azimuth_deg");
  row.el = 0.0;
  // A range–azimuth–height sensor's row may leave the elevation empty; every other row names it.
  const bool height_sensor = sensors[static_cast<std::size_t>(row.sensor)].measures_height();
  const bool has_el = col[kElevation] >= 0 && !(height_sensor && fields[col[kElevation]].empty());
  if (has_el) row.el = parse_double(fields[col[kElevation]], file, line_no, "elevation_deg");
  if (col[kHeight] >= 0 && !fields[col[kHeight]].empty())
    row.height = parse_double(fields[col[kHeight]], file, line_no, "height_m");
  else if (height_sensor)
    throw InputError(file, line_no, "height_m",
                     "empty: sensor '" + excerpt(id) + "' measures range, azimuth and height");
  // Optional kinematic columns: empty where absent.
  auto optional_cell = [&](int c) -> std::optional<double> {
    if (col[c] < 0 || fields[col[c]].empty()) return std::nullopt;
    return parse_double(fields[col[c]], file, line_no, kColumns[c]);
  };
  row.kin.flight_level = optional_cell(kFlightLevel);
  row.kin.ground_speed_mps = optional_cell(kGroundSpeed);
  row.kin.heading_deg = optional_cell(kHeading);
  if (row.kin.ground_speed_mps && *row.kin.ground_speed_mps < 0.0)
    throw InputError(file, line_no, "ground_speed_mps", "negative speed");
  using namespace plausible;
  bool keep = check_value(row.t, fields[col[kTime]], kPlotTime, nullptr, "time_s", line_no, file, options, implausible);
  keep &= check_value(row.r, fields[col[kRange]], kPlotRange, &kInstrumentedRange, "range_m", line_no, file,
                      options, implausible);
  keep &= check_value(row.az, fields[col[kAzimuth]], kPlotAzimuth, nullptr, "azimuth_deg", line_no, file,
                      options, implausible);
  if (has_el)
    keep &= check_value(row.el, fields[col[kElevation]], kPlotElevation, &kInstrumentedElevation,
                        "elevation_deg", line_no, file, options, implausible);
  if (!std::isnan(row.height))
    keep &= check_value(row.height, fields[col[kHeight]], kPlotHeight, &kInstrumentedHeight, "height_m",
                        line_no, file, options, implausible);
  row.drop = !keep;
  return row;
}

// Plots more than kMaxIsolation_s from every other plot of their track (sensor, target): a time
// stamp that jumped. Reported, and dropped when gating.
void flag_isolated(std::vector<Row>& rows, const std::vector<Sensor>& sensors, const PlotsReadOptions& options,
                   std::vector<ImplausibleRow>& implausible) {
  std::map<std::pair<int, std::string>, std::vector<std::size_t>> tracks;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (!rows[i].drop) tracks[{rows[i].sensor, rows[i].target}].push_back(i);
  for (auto& [key, idx] : tracks) {
    if (idx.size() < 2) continue;
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return rows[a].t < rows[b].t; });
    for (std::size_t k = 0; k < idx.size(); ++k) {
      double gap = std::numeric_limits<double>::infinity();
      if (k > 0) gap = std::min(gap, rows[idx[k]].t - rows[idx[k - 1]].t);
      if (k + 1 < idx.size()) gap = std::min(gap, rows[idx[k + 1]].t - rows[idx[k]].t);
      if (!(gap > plausible::kMaxIsolation_s)) continue;
      Row& r = rows[idx[k]];
      implausible.push_back({r.line, "time_s", format_number(r.t),
                             "a time jump: " + format_number(gap) + " s from every other plot of its track (sensor '" +
                                 excerpt(sensors[r.sensor].id) + "', target '" + excerpt(r.target) + "'; at most " +
                                 format_number(plausible::kMaxIsolation_s) + " s)",
                             options.gate_implausible});
    }
  }
  if (options.gate_implausible)
    for (const auto& w : implausible)
      if (w.field == "time_s" && w.gated)
        for (Row& r : rows)
          if (r.line == w.line) r.drop = true;
}

}  // namespace

long PlotsFile::gated() const {
  std::set<long> lines_dropped;
  for (const auto& r : implausible)
    if (r.gated) lines_dropped.insert(r.line);
  return static_cast<long>(lines_dropped.size());
}

PlotsFile parse_plots_csv(std::istream& in, const std::string& file, const std::vector<Sensor>& sensors,
                          int dimension, const PlotsReadOptions& options) {
  std::string line;
  long line_no = 0;
  std::vector<int> col;
  std::size_t num_fields = 0;
  bool have_header = false;
  PlotsFile out;
  std::vector<Row> rows;
  std::map<std::string, int> sensor_of;
  for (std::size_t i = 0; i < sensors.size(); ++i) sensor_of[sensors[i].id] = static_cast<int>(i);

  while (read_line(in, line)) {
    ++line_no;
    if (line_no == 1 && line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
    if (trim(line).empty()) continue;
    std::vector<std::string> fields = split_csv(line, file, line_no);
    if (!have_header) {
      have_header = true;
      num_fields = fields.size();
      col = parse_header(fields, file, line_no, dimension, sensors);
      continue;
    }
    if (fields.size() != num_fields)
      throw InputError(file, line_no, "",
                       "malformed row: expected " + std::to_string(num_fields) + " fields, got " +
                           std::to_string(fields.size()));
    rows.push_back(parse_row(fields, col, line_no, file, sensor_of, sensors, options, out.implausible));
  }
  if (!have_header) throw InputError(file, line_no, "header", "empty file: no header line");
  if (in.bad()) throw InputError(file, line_no, "", "read error");
  flag_isolated(rows, sensors, options, out.implausible);
  std::sort(out.implausible.begin(), out.implausible.end(),
            [](const ImplausibleRow& a, const ImplausibleRow& b) { return a.line < b.line; });

  out.has_elevation = col[kElevation] >= 0;
  out.has_kinematics = col[kFlightLevel] >= 0 || col[kGroundSpeed] >= 0 || col[kHeading] >= 0;
  // Target ids: keep integers when every id is one, else number the strings by first appearance.
  bool all_int = true;
  for (const Row& r : rows) {
    long v;
    if (!parse_int_exact(r.target, v)) {
      all_int = false;
      break;
    }
  }
  std::map<std::string, int> target_of;
  std::map<std::tuple<int, int, double>, long> seen;
  out.plots.reserve(rows.size());
  for (const Row& r : rows) {
    int target;
    if (all_int) {
      long v = 0;
      parse_int_exact(r.target, v);
      target = static_cast<int>(v);
      out.target_names.emplace(target, r.target);  // the first spelling wins ("7" vs "07")
    } else {
      auto [pos, inserted] = target_of.emplace(r.target, static_cast<int>(target_of.size()));
      target = pos->second;
      if (inserted) out.target_names[target] = r.target;
    }
    if (r.drop) continue;
    auto [prev, fresh] = seen.emplace(std::make_tuple(r.sensor, target, r.t), r.line);
    if (!fresh)
      throw InputError(file, r.line, "time_s",
                       "duplicate plot: sensor '" + excerpt(sensors[r.sensor].id) + "', target '" +
                           excerpt(r.target) + "' already has a plot at this time (line " +
                           std::to_string(prev->second) + ")");
    Plot p;
    p.sensor = r.sensor;
    p.target = target;
    p.time_s = r.t;
    p.range_m = r.r;
    p.azimuth_deg = r.az;
    p.elevation_deg = r.el;
    p.height_m = r.height;
    out.plots.push_back(p);
    out.lines.push_back(r.line);
    if (out.has_kinematics) out.kinematics.push_back(r.kin);
  }
  return out;
}

PlotsFile read_plots_csv(const std::string& path, const std::vector<Sensor>& sensors, int dimension,
                         const PlotsReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, "", "cannot open file");
  return parse_plots_csv(in, path, sensors, dimension, options);
}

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
  if (s.find_first_of(",\"\n\r") == std::string::npos && trim(s) == s) return s;
  std::string q = "\"";
  for (char c : s) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
}  // namespace

void write_plots_csv(const Dataset& data, std::ostream& out, const std::map<int, std::string>* target_names) {
  const bool el = data.dimension == 3;
  const bool height = el && std::any_of(data.sensors.begin(), data.sensors.end(),
                                         [](const Sensor& s) { return s.measures_height(); });
  out << "sensor,target,time_s,range_m,azimuth_deg" << (el ? ",elevation_deg" : "")
      << (height ? ",height_m" : "") << "\n";
  for (const Plot& p : data.plots) {
    std::string target = std::to_string(p.target);
    if (target_names) {
      auto it = target_names->find(p.target);
      if (it != target_names->end()) target = it->second;
    }
    out << csv_field(data.sensors.at(p.sensor).id) << ',' << csv_field(target) << ','
        << format_number(p.time_s) << ',' << format_number(p.range_m) << ','
        << format_number(p.azimuth_deg);
    const bool height_sensor = data.sensors.at(p.sensor).measures_height();
    if (el) out << ',' << (height_sensor ? std::string() : format_number(p.elevation_deg));
    if (height) out << ',' << (std::isnan(p.height_m) ? std::string() : format_number(p.height_m));
    out << '\n';
  }
}

void write_plots_csv(const Dataset& data, const std::string& path, const std::map<int, std::string>* target_names) {
  std::ostringstream ss;
  write_plots_csv(data, ss, target_names);
  write_file_atomically(path, ss.str());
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
