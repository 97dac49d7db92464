#include "regbench/scenarios/experiment/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <set>

#include "regbench/core/error.hpp"
#include "regbench/core/locations.hpp"
#include "regbench/core/plausible.hpp"
#include "regbench/scenarios/io/input_files.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace regbench::scenarios {

// ---------------------------------------------------------------------------------------------
// Drawn

double Drawn::min_value() const {
  switch (kind) {
    case Kind::kFixed: return value;
    case Kind::kUniform: return lo;
    case Kind::kPlusMinus: return -hi;
  }
  return value;
}

double Drawn::max_value() const {
  switch (kind) {
    case Kind::kFixed: return value;
    case Kind::kUniform: return hi;
    case Kind::kPlusMinus: return hi;
  }
  return value;
}

double Drawn::max_abs() const { return std::max(std::abs(min_value()), std::abs(max_value())); }

void Drawn::scale(double s) {
  value *= s;
  const double f = kind == Kind::kPlusMinus ? std::abs(s) : s;  // ± magnitudes stay >= 0
  lo *= f;
  hi *= f;
  if (lo > hi) std::swap(lo, hi);
}

nlohmann::json Drawn::to_json() const {
  switch (kind) {
    case Kind::kFixed: return value;
    case Kind::kUniform: return {{"uniform", {lo, hi}}};
    case Kind::kPlusMinus:
      if (lo == hi) return {{"plus_minus", hi}};
      return {{"plus_minus", {lo, hi}}};
  }
  return value;
}

std::string_view motion_name(Motion m) {
  switch (m) {
    case Motion::kConstantVelocity: return "constant_velocity";
    case Motion::kCoordinatedTurn: return "coordinated_turn";
    case Motion::kWaypoints: return "waypoints";
    case Motion::kFlight: return "flight";
  }
  return "?";
}

bool SensorSpec::varies() const {
  return std::any_of(variation.begin(), variation.end(), [](const BiasVariationSpec& v) { return v.any(); });
}

bool ScenarioSpec::has_bias_variation() const {
  return std::any_of(sensors.begin(), sensors.end(), [](const SensorSpec& s) { return s.varies(); });
}

int ScenarioSpec::num_targets() const {
  int n = 0;
  for (const auto& g : targets) n += g.count;
  return n;
}

int ScenarioSpec::sensor_index(std::string_view id) const {
  for (std::size_t i = 0; i < sensors.size(); ++i)
    if (sensors[i].sensor.id == id) return static_cast<int>(i);
  return -1;
}

// ---------------------------------------------------------------------------------------------
// Parsing

namespace {

Drawn parse_drawn(FieldReader r) {
  const auto& j = r.json();
  if (j.is_number()) return Drawn::fixed(r.as_number());
  if (j.is_array()) {
    const auto [lo, hi] = r.as_interval(false);
    return Drawn::uniform(lo, hi);
  }
  if (j.is_object() && j.size() == 1) {
    if (auto u = r.find("uniform")) {
      const auto [lo, hi] = u->as_interval(false);
      return Drawn::uniform(lo, hi);
    }
    if (auto pm = r.find("plus_minus")) {
      if (pm->json().is_number()) {
        const double m = pm->as_non_negative();
        return Drawn::plus_minus(m, m);
      }
      const auto [lo, hi] = pm->as_interval(false);
      if (lo < 0.0) pm->fail("the magnitudes of plus_minus must be >= 0");
      return Drawn::plus_minus(lo, hi);
    }
  }
  r.fail("expected a number, [lo, hi], {\"uniform\": [lo, hi]} or {\"plus_minus\": m | [lo, hi]}, got " +
         r.shown());
}

Drawn drawn_or(FieldReader& r, std::string_view key, Drawn fallback) {
  auto f = r.find(key);
  return f ? parse_drawn(*f) : fallback;
}

// One component's "bias_variation" entry (scenario.hpp BiasVariationSpec).
BiasVariationSpec parse_variation(FieldReader r) {
  if (!r.is_object()) r.fail("expected {\"drift_rate\", \"step\": {\"size\", \"time_s\"}, \"daily\": {\"amplitude\", \"phase_deg\", \"period_s\"}}");
  BiasVariationSpec v;
  v.drift_rate = drawn_or(r, "drift_rate", v.drift_rate);
  if (auto st = r.find("step")) {
    if (!st->is_object()) st->fail("expected {\"size\": s, \"time_s\": t}");
    v.step_size = parse_drawn(st->at("size"));
    v.step_time_s = parse_drawn(st->at("time_s"));
    st->done();
  }
  if (auto d = r.find("daily")) {
    if (!d->is_object()) d->fail("expected {\"amplitude\": A, \"phase_deg\": phi, \"period_s\": P}");
    v.daily_amplitude = parse_drawn(d->at("amplitude"));
    v.daily_phase_deg = drawn_or(*d, "phase_deg", v.daily_phase_deg);
    v.daily_period_s = d->value_or("period_s", v.daily_period_s);
    d->done();
  }
  r.done();
  return v;
}

nlohmann::json variation_to_json(const BiasVariationSpec& v) {
  return {{"drift_rate", v.drift_rate.to_json()},
          {"step", {{"size", v.step_size.to_json()}, {"time_s", v.step_time_s.to_json()}}},
          {"daily", {{"amplitude", v.daily_amplitude.to_json()}, {"phase_deg", v.daily_phase_deg.to_json()},
                     {"period_s", v.daily_period_s}}}};
}

SensorSpec parse_sensor_spec(FieldReader r, int dimension, FrameKind frame) {
  SensorSpec s;
  s.sensor = parse_sensor_fields(r, dimension, frame);
  if (auto b = r.find("bias")) {
    if (!b->is_object()) b->fail("expected an object of bias components (range_m, azimuth_deg, …)");
    for (BiasComponent c : kAllBiasComponents)
      if (auto f = b->find(component_field(c))) s.bias_of(c) = parse_drawn(*f);
    b->done();
  }
  if (auto v = r.find("bias_variation")) {
    if (!v->is_object()) v->fail("expected an object of bias components (range_m, azimuth_deg, …)");
    for (BiasComponent c : kAllBiasComponents)
      if (auto f = v->find(component_field(c))) s.variation[static_cast<int>(c)] = parse_variation(*f);
    v->done();
  }
  s.scan_period_s = r.value_or("scan_period_s", s.scan_period_s);
  s.scan_phase_s = drawn_or(r, "scan_phase_s", s.scan_phase_s);
  s.detection_probability = r.value_or("detection_probability", s.detection_probability);
  if (auto o = r.find("outliers")) {
    if (!o->is_object()) o->fail("expected {\"fraction\", \"range_m\", \"azimuth_deg\", \"elevation_deg\"}");
    s.outliers.fraction = o->value_or("fraction", s.outliers.fraction);
    s.outliers.range_m = o->value_or("range_m", s.outliers.range_m);
    s.outliers.azimuth_deg = o->value_or("azimuth_deg", s.outliers.azimuth_deg);
    s.outliers.elevation_deg = o->value_or("elevation_deg", s.outliers.elevation_deg);
    s.outliers.height_m = o->value_or("height_m", s.outliers.height_m);
    o->done();
  }
  s.max_range_m = r.value_or("max_range_m", s.max_range_m);
  r.done();
  return s;
}

Motion parse_motion(FieldReader r) {
  const std::string m = r.as_string();
  for (Motion x : {Motion::kConstantVelocity, Motion::kCoordinatedTurn, Motion::kWaypoints, Motion::kFlight})
    if (m == motion_name(x)) return x;
  r.fail("unknown motion '" + excerpt(m) + "' (expected constant_velocity, coordinated_turn, waypoints or flight)");
}

FlightSpec parse_flight(FieldReader r) {
  if (!r.is_object())
    r.fail("expected {\"duration_s\", \"low_altitude_m\", \"descent_mps\", \"leg_s\", \"turn_deg\"}");
  FlightSpec f;
  f.duration_s = drawn_or(r, "duration_s", f.duration_s);
  f.low_altitude_m = drawn_or(r, "low_altitude_m", f.low_altitude_m);
  f.descent_mps = drawn_or(r, "descent_mps", f.descent_mps);
  f.leg_s = drawn_or(r, "leg_s", f.leg_s);
  f.turn_deg = drawn_or(r, "turn_deg", f.turn_deg);
  r.done();
  return f;
}

// The keys only motion 'flight' reads, and those it does not (its departure is drawn per target).
void parse_flight_keys(FieldReader& r, TargetGroupSpec& g, int dimension) {
  if (g.motion != Motion::kFlight) {
    if (r.has("flight")) r.at("flight").fail("only used by motion 'flight'");
    return;
  }
  if (dimension != 3) r.at("motion").fail("motion 'flight' needs dimension 3 (it climbs and descends)");
  for (const char* k : {"start_s", "end_s"})
    if (r.has(k)) r.at(k).fail("not used by motion 'flight' (each flight draws its departure; see flight.duration_s)");
  if (auto f = r.find("flight")) g.flight = parse_flight(*f);
  g.climb_mps = parse_drawn(r.at("climb_mps"));
}

TargetGroupSpec parse_target_group(FieldReader r, int dimension) {
  if (!r.is_object()) r.fail("expected a target group object");
  TargetGroupSpec g;
  if (auto c = r.find("count")) g.count = c->as_int();
  if (auto m = r.find("motion")) g.motion = parse_motion(*m);
  const bool waypoints = g.motion == Motion::kWaypoints;
  if (waypoints) {
    for (const char* k : {"start", "heading_deg", "turn_rate_deg_s"})
      if (r.has(k)) r.at(k).fail("not used by motion 'waypoints'");
    FieldReader w = r.at("waypoints");
    for (const FieldReader& p : w.items()) {
      const auto v = p.as_numbers();
      if (v.size() != 2 && v.size() != 3) p.fail("a waypoint is [x, y] or [x, y, altitude] in metres");
      g.waypoints.push_back({v[0], v[1], v.size() == 3 ? v[2] : 0.0});
      g.waypoint_has_altitude.push_back(v.size() == 3);
    }
  } else {
    if (r.has("waypoints")) r.at("waypoints").fail("only used by motion 'waypoints'");
    FieldReader st = r.at("start");
    if (!st.is_object()) st.fail("expected {\"x_m\": .., \"y_m\": ..} (numbers or [lo, hi])");
    g.x_m = parse_drawn(st.at("x_m"));
    g.y_m = parse_drawn(st.at("y_m"));
    st.done();
    g.heading_deg = drawn_or(r, "heading_deg", g.heading_deg);
    if (g.motion == Motion::kCoordinatedTurn || g.motion == Motion::kFlight) {
      g.turn_rate_deg_s = parse_drawn(r.at("turn_rate_deg_s"));
    } else if (r.has("turn_rate_deg_s")) {
      r.at("turn_rate_deg_s").fail("only used by motions 'coordinated_turn' and 'flight'");
    }
  }
  g.speed_mps = drawn_or(r, "speed_mps", g.speed_mps);
  if (dimension == 3) {
    const bool all_wp_alt = waypoints && std::all_of(g.waypoint_has_altitude.begin(),
                                                     g.waypoint_has_altitude.end(), [](bool b) { return b; });
    if (all_wp_alt) {
      g.altitude_m = drawn_or(r, "altitude_m", g.altitude_m);
    } else {
      g.altitude_m = parse_drawn(r.at("altitude_m"));
    }
  } else {
    g.altitude_m = drawn_or(r, "altitude_m", g.altitude_m);
  }
  parse_flight_keys(r, g, dimension);
  g.climb_mps = drawn_or(r, "climb_mps", g.climb_mps);
  g.start_s = r.value_or("start_s", g.start_s);
  if (auto e = r.find("end_s")) g.end_s = e->as_number();
  r.done();
  return g;
}

SweepAxis parse_axis(FieldReader r) {
  if (!r.is_object()) r.fail("expected {\"parameter\": .., \"values\": [..]}");
  SweepAxis a;
  {
    FieldReader p = r.at("parameter");
    a.parameter = p.as_string();
    if (a.parameter.empty()) p.fail("is empty");
  }
  FieldReader v = r.at("values");
  if (v.size() == 0) v.fail("needs at least one value");
  for (const FieldReader& e : v.items()) a.values.push_back(e.json());
  r.done();
  return a;
}

SweepSpec parse_sweep(FieldReader r) {
  if (!r.is_object()) r.fail("expected {\"parameter\", \"values\"} or {\"grid\": [..]}");
  SweepSpec s;
  if (r.has("grid")) {
    FieldReader g = r.at("grid");
    if (g.size() == 0) g.fail("needs at least one axis");
    for (FieldReader a : g.items()) s.axes.push_back(parse_axis(a));
    r.done();
  } else {
    s.axes.push_back(parse_axis(r));
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < s.axes.size(); ++i)
    if (!seen.insert(s.axes[i].parameter).second)
      throw InputError(r.file(), 0, r.child_path("grid") + "[" + std::to_string(i) + "].parameter",
                       "parameter '" + s.axes[i].parameter + "' swept twice");
  return s;
}

std::string stem_of(const std::string& file) {
  if (file.empty()) return "";
  return std::filesystem::path(file).stem().string();
}

}  // namespace

ScenarioSpec parse_scenario(const nlohmann::json& j, const std::string& file,
                            std::shared_ptr<const std::map<std::string, long>> lines) {
  FieldReader root(j, file, "", lines);
  if (!root.is_object()) root.fail("a scenario must be a JSON object");
  ScenarioSpec s;
  s.file = file;
  s.lines = lines;
  s.name = root.value_or("name", stem_of(file));
  try {
    require_path_component(s.name, file, "name");  // it names the default run directory
  } catch (const InputError& e) {
    throw e.at(file, line_of(lines.get(), "name"));
  }
  s.description = root.value_or("description", std::string());
  {
    FieldReader f = root.at("dimension");
    s.dimension = f.as_int();
    if (s.dimension != 2 && s.dimension != 3) f.fail("must be 2 or 3");
  }
  if (auto f = root.find("frame")) {
    const std::string frame = f->as_string();
    if (frame == "enu") {
      s.frame = FrameKind::kFlatEnu;
    } else if (frame == "wgs84") {
      s.frame = FrameKind::kWgs84;
      if (s.dimension == 2) f->fail("WGS-84 sites need dimension 3 (a 2-D problem lives in one flat ENU plane)");
    } else {
      f->fail("must be \"enu\" or \"wgs84\" (got \"" + excerpt(frame) + "\")");
    }
  }
  if (auto o = root.find("origin")) {
    if (s.frame != FrameKind::kWgs84) o->fail("a common origin is only used with frame wgs84");
    FieldReader orr = *o;
    if (!orr.is_object()) orr.fail("expected {\"lat_deg\", \"lon_deg\", \"height_m\"}");
    s.has_origin = true;
    s.origin.lat_deg = orr.at("lat_deg").as_number();
    s.origin.lon_deg = orr.at("lon_deg").as_number();
    s.origin.height_m = orr.value_or("height_m", 0.0);
    orr.done();
  }
  s.duration_s = root.at("duration_s").as_positive();
  {
    FieldReader sensors = root.at("sensors");
    for (FieldReader e : sensors.items()) s.sensors.push_back(parse_sensor_spec(e, s.dimension, s.frame));
  }
  {
    FieldReader targets = root.at("targets");
    for (FieldReader e : targets.items()) s.targets.push_back(parse_target_group(e, s.dimension));
  }
  if (auto a = root.find("alignment")) {
    if (!a->is_object()) a->fail("expected {\"max_gap_s\", \"min_nodes\"}");
    s.alignment.max_gap_s = a->value_or("max_gap_s", s.alignment.max_gap_s);
    if (auto m = a->find("min_nodes")) s.alignment.min_nodes = m->as_int();
    a->done();
  }
  if (auto sw = root.find("sweep")) s.sweep = parse_sweep(*sw);
  if (auto run = root.find("run")) {
    if (!run->is_object()) run->fail("expected an object (settings for the Monte Carlo driver)");
    s.run = run->json();
  }
  root.done();
  validate_scenario(s);
  return s;
}

ScenarioSpec load_scenario(const std::string& path) {
  const JsonDocument doc = read_json_document(path);
  return parse_scenario(doc.value, path, doc.lines);
}

// ---------------------------------------------------------------------------------------------
// Validation

namespace {

struct Checker {
  const std::string& file;
  const JsonLines* lines;
  [[noreturn]] void fail(const std::string& field, const std::string& what) const {
    throw InputError(file, line_of(lines, field), field, what);
  }
  void finite(double v, const std::string& field) const {
    if (!std::isfinite(v)) fail(field, "value is not a finite number");
  }
  void plausible(double v, const plausible::Range& r, const std::string& field) const {
    try {
      plausible::require(v, r, field);
    } catch (const InputError& e) {
      fail(field, e.message());
    }
  }
  void drawn_plausible(const Drawn& d, const plausible::Range& r, const std::string& field) const {
    plausible(d.min_value(), r, field);
    plausible(d.max_value(), r, field);
  }
  void drawn_finite(const Drawn& d, const std::string& field) const {
    if (!std::isfinite(d.value) || !std::isfinite(d.lo) || !std::isfinite(d.hi))
      fail(field, "value is not a finite number");
    if (d.kind != Drawn::Kind::kFixed && d.lo > d.hi) fail(field, "interval needs lo <= hi");
    if (d.kind == Drawn::Kind::kPlusMinus && d.lo < 0.0) fail(field, "plus_minus magnitudes must be >= 0");
  }
};

std::string fmt(double v) { return format_number(v); }

// A drawn value whose every draw must be > 0 (≥ 0 with zero_ok) and inside a plausible range.
void drawn_positive(const Checker& ck, const Drawn& d, const plausible::Range& r, const std::string& field,
                    bool zero_ok = false) {
  ck.drawn_finite(d, field);
  if (zero_ok ? d.min_value() < 0.0 : !(d.min_value() > 0.0)) ck.fail(field, zero_ok ? "must be >= 0" : "must be > 0");
  ck.drawn_plausible(d, r, field);
}

void validate_flight(const Checker& ck, const TargetGroupSpec& g, const std::string& at, int dimension) {
  if (dimension != 3) ck.fail(at + ".motion", "motion 'flight' needs dimension 3 (it climbs and descends)");
  if (g.start_s != 0.0 || g.end_s)
    ck.fail(at + (g.end_s ? ".end_s" : ".start_s"), "not used by motion 'flight' (each flight draws its departure)");
  if (!(g.speed_mps.min_value() > 0.0)) ck.fail(at + ".speed_mps", "a flight needs a speed > 0");
  if (!(g.climb_mps.min_value() > 0.0)) ck.fail(at + ".climb_mps", "a flight's climb rate must be > 0");
  const Drawn& w = g.turn_rate_deg_s;
  const bool zero_rate = w.kind == Drawn::Kind::kPlusMinus ? !(w.lo > 0.0) : w.min_value() <= 0.0 && w.max_value() >= 0.0;
  if (zero_rate) ck.fail(at + ".turn_rate_deg_s", "a flight's turns need a rate that cannot be 0");
  const FlightSpec& f = g.flight;
  drawn_positive(ck, f.duration_s, plausible::kDuration, at + ".flight.duration_s");
  ck.drawn_finite(f.low_altitude_m, at + ".flight.low_altitude_m");
  ck.drawn_plausible(f.low_altitude_m, plausible::kSiteUp, at + ".flight.low_altitude_m");
  if (g.altitude_m.min_value() < f.low_altitude_m.max_value())
    ck.fail(at + ".altitude_m", "the cruise altitude can be below flight.low_altitude_m (" +
                                    fmt(g.altitude_m.min_value()) + " < " + fmt(f.low_altitude_m.max_value()) + ")");
  drawn_positive(ck, f.descent_mps, plausible::kClimb, at + ".flight.descent_mps");
  drawn_positive(ck, f.leg_s, plausible::kDuration, at + ".flight.leg_s");
  drawn_positive(ck, f.turn_deg, plausible::kHeading, at + ".flight.turn_deg", true);
}

// One component's variation: finite, a rate >= 0, a step within the scenario, a period > 0 and
// plausible (kDuration), a phase within kHeading; none
// where the component has no bias (reference sensor, elevation in 2-D or of a height sensor); and
// the constant bias with the step and the sinusoid at their largest inside the search bounds (the
// walk is unbounded: a long drift can leave them, which the estimate's bounds then show).
void validate_variation(const Checker& ck, const SensorSpec& ss, BiasComponent c, const std::string& at,
                        const ScenarioSpec& s) {
  const BiasVariationSpec& v = ss.variation_of(c);
  const std::string field = at + ".bias_variation." + std::string(component_field(c));
  for (const auto& [d, name] : {std::pair{&v.drift_rate, ".drift_rate"}, {&v.step_size, ".step.size"},
                                {&v.step_time_s, ".step.time_s"}, {&v.daily_amplitude, ".daily.amplitude"},
                                {&v.daily_phase_deg, ".daily.phase_deg"}})
    ck.drawn_finite(*d, field + name);
  if (!v.any()) return;
  if (ss.sensor.reference) ck.fail(field, "a reference sensor is unbiased by definition: its bias cannot vary");
  if (c == BiasComponent::kElevation && (s.dimension == 2 || ss.sensor.measures_height()))
    ck.fail(field, s.dimension == 2 ? "no elevation in 2-D" : "a range_azimuth_height sensor has no elevation bias");
  if (v.drift_rate.min_value() < 0.0) ck.fail(field + ".drift_rate", "must be >= 0");
  ck.drawn_plausible(v.drift_rate, plausible_bias(c), field + ".drift_rate");  // per √s
  ck.drawn_plausible(v.step_size, plausible_bias(c), field + ".step.size");
  ck.drawn_plausible(v.daily_amplitude, plausible_bias(c), field + ".daily.amplitude");
  if (!v.step_size.is_zero() && (v.step_time_s.min_value() < 0.0 || v.step_time_s.max_value() > s.duration_s))
    ck.fail(field + ".step.time_s", "must be within [0, duration_s = " + fmt(s.duration_s) + "]");
  if (!(std::isfinite(v.daily_period_s) && v.daily_period_s > 0.0)) ck.fail(field + ".daily.period_s", "must be > 0");
  // t / period of 1e-300 s overflows to inf over a long scenario, and sin(inf) is NaN; a phase is an
  // angle of at most ten turns, as a heading.
  ck.plausible(v.daily_period_s, plausible::kDuration, field + ".daily.period_s");
  ck.drawn_plausible(v.daily_phase_deg, plausible::kHeading, field + ".daily.phase_deg");
  const Drawn& b = ss.bias_of(c);
  const double reach = v.step_size.max_abs() + v.daily_amplitude.max_abs();
  const Bounds& bounds = ss.sensor.bound(c);
  if (ss.sensor.is_free(c) && (b.min_value() - reach < bounds.lower || b.max_value() + reach > bounds.upper))
    ck.fail(field, "the bias with its step and sinusoid can take values in [" + fmt(b.min_value() - reach) + ", " +
                       fmt(b.max_value() + reach) + "], outside the search bounds [" + fmt(bounds.lower) + ", " +
                       fmt(bounds.upper) + "] (" + at + ".bounds." + std::string(component_name(c)) + ")");
  if (c == BiasComponent::kRangeGain && b.max_abs() + reach >= 0.5)
    ck.fail(field, "a range gain with its step and sinusoid must stay within (-0.5, 0.5)");
}

// The scenario as a whole: dimension, frame, origin, duration, at least two sensors and a target.
void validate_frame(const Checker& ck, const ScenarioSpec& s) {
  if (s.dimension != 2 && s.dimension != 3) ck.fail("dimension", "must be 2 or 3");
  if (s.dimension == 2 && s.frame == FrameKind::kWgs84)
    ck.fail("frame", "WGS-84 sites need dimension 3 (a 2-D problem lives in one flat ENU plane)");
  if (s.has_origin && s.frame != FrameKind::kWgs84) ck.fail("origin", "a common origin is only used with frame wgs84");
  if (s.has_origin && std::abs(s.origin.lat_deg) > 90.0) ck.fail("origin.lat_deg", "latitude outside [-90, 90]");
  if (!(std::isfinite(s.duration_s) && s.duration_s > 0.0)) ck.fail("duration_s", "must be > 0");
  ck.plausible(s.duration_s, plausible::kDuration, "duration_s");
  if (s.has_origin) {
    ck.plausible(s.origin.lat_deg, plausible::kLatitude, "origin.lat_deg");
    ck.plausible(s.origin.lon_deg, plausible::kLongitude, "origin.lon_deg");
    ck.plausible(s.origin.height_m, plausible::kSiteUp, "origin.height_m");
  }
  if (s.sensors.size() < 2) ck.fail("sensors", "registration needs at least two sensors");
  if (s.targets.empty()) ck.fail("targets", "needs at least one target group");
}

// A sensor's site: finite and plausible, in the frame's coordinates.
void validate_site(const Checker& ck, const Sensor& sn, FrameKind frame, const std::string& at) {
  if (frame == FrameKind::kFlatEnu) {
    for (int k = 0; k < 3; ++k) ck.finite(sn.site.enu[k], at + ".site");
    for (int k = 0; k < 3; ++k)
      ck.plausible(sn.site.enu[k], k < 2 ? plausible::kSiteHorizontal : plausible::kSiteUp,
                   at + ".site[" + std::to_string(k) + "]");
    return;
  }
  ck.finite(sn.site.geodetic.lat_deg, at + ".site.lat_deg");
  ck.finite(sn.site.geodetic.lon_deg, at + ".site.lon_deg");
  ck.finite(sn.site.geodetic.height_m, at + ".site.height_m");
  if (std::abs(sn.site.geodetic.lat_deg) > 90.0) ck.fail(at + ".site.lat_deg", "latitude outside [-90, 90]");
  ck.plausible(sn.site.geodetic.lon_deg, plausible::kLongitude, at + ".site.lon_deg");
  ck.plausible(sn.site.geodetic.height_m, plausible::kSiteUp, at + ".site.height_m");
}

// The noise σ of each measured coordinate (> 0, plausible), and what a range–azimuth–height sensor
// or a 2-D problem cannot have: an elevation bias or estimate, a negative height outlier box.
void validate_noise_and_kind(const Checker& ck, const SensorSpec& ss, int dimension, const std::string& at) {
  const Sensor& sn = ss.sensor;
  const bool height = sn.measures_height();
  const double sig[3] = {sn.sigma.range_m, sn.sigma.azimuth_deg, height ? sn.sigma.height_m : sn.sigma.elevation_deg};
  const char* sig_names[3] = {".sigma.range_m", ".sigma.azimuth_deg", height ? ".sigma.height_m" : ".sigma.elevation_deg"};
  for (int k = 0; k < (dimension == 3 ? 3 : 2); ++k) {
    if (!(std::isfinite(sig[k]) && sig[k] > 0.0)) ck.fail(at + sig_names[k], "noise sigma must be > 0");
    ck.plausible(sig[k], k == 0 || (k == 2 && height) ? plausible::kSigmaRange : plausible::kSigmaAngle,
                 at + sig_names[k]);
  }
  if (height && sn.is_free(BiasComponent::kElevation))
    ck.fail(at + ".estimate", "elevation cannot be estimated for a range_azimuth_height sensor");
  if (height && !ss.bias_of(BiasComponent::kElevation).is_zero())
    ck.fail(at + ".bias.elevation_deg",
            "a range_azimuth_height sensor measures no elevation: it has no elevation bias");
  if (!(std::isfinite(ss.outliers.height_m) && ss.outliers.height_m >= 0.0))
    ck.fail(at + ".outliers.height_m", "must be >= 0");
  ck.plausible(ss.outliers.height_m, plausible::kOutlierBox, at + ".outliers.height_m");
  if (dimension == 2 && sn.is_free(BiasComponent::kElevation))
    ck.fail(at + ".estimate", "elevation cannot be estimated in 2-D");
}

// One bias component: the true bias (finite, plausible, inside the search bounds where estimated,
// zero for a reference sensor and for elevation in 2-D), its bounds, and its variation.
void validate_component(const Checker& ck, const SensorSpec& ss, BiasComponent c, const std::string& at,
                        const ScenarioSpec& s) {
  const Sensor& sn = ss.sensor;
  const std::string bias_field = at + ".bias." + std::string(component_field(c));
  const std::string bound_field = at + ".bounds." + std::string(component_name(c));
  const Drawn& d = ss.bias_of(c);
  ck.drawn_finite(d, bias_field);
  const Bounds& b = sn.bound(c);
  ck.finite(b.lower, bound_field);
  ck.finite(b.upper, bound_field);
  ck.plausible(b.lower, plausible_bias(c), bound_field);
  ck.plausible(b.upper, plausible_bias(c), bound_field);
  ck.drawn_plausible(d, plausible_bias(c), bias_field);
  if (sn.is_free(c) && !(b.lower < b.upper)) ck.fail(bound_field, "lower bound must be < upper bound");
  if (sn.reference && !d.is_zero())
    ck.fail(bias_field, "a reference sensor is unbiased by definition (remove the bias or the reference flag)");
  if (s.dimension == 2 && c == BiasComponent::kElevation && !d.is_zero())
    ck.fail(bias_field, "no elevation in 2-D");
  if (sn.is_free(c) && (d.min_value() < b.lower || d.max_value() > b.upper))
    ck.fail(bias_field, "the true bias can take values in [" + fmt(d.min_value()) + ", " +
                            fmt(d.max_value()) + "], outside the search bounds [" + fmt(b.lower) +
                            ", " + fmt(b.upper) + "] (" + bound_field + ")");
  if (c == BiasComponent::kRangeGain && d.max_abs() >= 0.5) ck.fail(bias_field, "a range gain must be within (-0.5, 0.5)");
  validate_variation(ck, ss, c, at, s);
}

// The scans (period > 0, phase >= 0), the detection probability, the clutter and the coverage.
void validate_scans_and_clutter(const Checker& ck, const SensorSpec& ss, const std::string& at) {
  if (!(std::isfinite(ss.scan_period_s) && ss.scan_period_s > 0.0)) ck.fail(at + ".scan_period_s", "must be > 0");
  ck.plausible(ss.scan_period_s, plausible::kScanPeriod, at + ".scan_period_s");
  ck.drawn_finite(ss.scan_phase_s, at + ".scan_phase_s");
  if (ss.scan_phase_s.min_value() < 0.0) ck.fail(at + ".scan_phase_s", "must be >= 0");
  ck.drawn_plausible(ss.scan_phase_s, plausible::kScenarioTime, at + ".scan_phase_s");
  if (!(ss.detection_probability > 0.0 && ss.detection_probability <= 1.0))
    ck.fail(at + ".detection_probability", "must be in (0, 1]");
  if (!(ss.outliers.fraction >= 0.0 && ss.outliers.fraction < 1.0))
    ck.fail(at + ".outliers.fraction", "must be in [0, 1)");
  if (!(std::isfinite(ss.outliers.range_m) && ss.outliers.range_m >= 0.0)) ck.fail(at + ".outliers.range_m", "must be >= 0");
  ck.plausible(ss.outliers.range_m, plausible::kOutlierBox, at + ".outliers.range_m");
  if (!(std::isfinite(ss.outliers.azimuth_deg) && ss.outliers.azimuth_deg >= 0.0 && ss.outliers.azimuth_deg <= 180.0))
    ck.fail(at + ".outliers.azimuth_deg", "must be in [0, 180]");
  if (!(std::isfinite(ss.outliers.elevation_deg) && ss.outliers.elevation_deg >= 0.0 && ss.outliers.elevation_deg <= 90.0))
    ck.fail(at + ".outliers.elevation_deg", "must be in [0, 90]");
  if (!(ss.max_range_m > 0.0)) ck.fail(at + ".max_range_m", "must be > 0");
}

// Sensor i: its id (non-empty, unique: `ids` collects them), site, noise, biases, scans.
void validate_sensor(const Checker& ck, const ScenarioSpec& s, std::size_t i, std::set<std::string>& ids) {
  const SensorSpec& ss = s.sensors[i];
  const std::string at = "sensors[" + std::to_string(i) + "]";
  if (ss.sensor.id.empty()) ck.fail(at + ".id", "is empty");
  if (!ids.insert(ss.sensor.id).second) ck.fail(at + ".id", "duplicate sensor id '" + excerpt(ss.sensor.id) + "'");
  validate_site(ck, ss.sensor, s.frame, at);
  validate_noise_and_kind(ck, ss, s.dimension, at);
  for (BiasComponent c : kAllBiasComponents) validate_component(ck, ss, c, at, s);
  validate_scans_and_clutter(ck, ss, at);
}

// A waypoint target: at least two waypoints, one altitude flag each, finite plausible points, a speed.
void validate_waypoints(const Checker& ck, const TargetGroupSpec& g, const std::string& at) {
  if (g.waypoints.size() < 2) ck.fail(at + ".waypoints", "needs at least two waypoints");
  if (g.waypoint_has_altitude.size() != g.waypoints.size())
    ck.fail(at + ".waypoints", "waypoint_has_altitude must have one flag per waypoint");
  for (std::size_t k = 0; k < g.waypoints.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      const std::string f = at + ".waypoints[" + std::to_string(k) + "]";
      ck.finite(g.waypoints[k][c], f);
      ck.plausible(g.waypoints[k][c], c < 2 ? plausible::kSiteHorizontal : plausible::kSiteUp, f);
    }
  if (!(g.speed_mps.min_value() > 0.0)) ck.fail(at + ".speed_mps", "waypoints need a speed > 0");
}

// Target group i: count, start, motion, and a non-empty time window inside the scenario.
void validate_target(const Checker& ck, const ScenarioSpec& s, std::size_t i) {
  const TargetGroupSpec& g = s.targets[i];
  const std::string at = "targets[" + std::to_string(i) + "]";
  if (g.count < 1) ck.fail(at + ".count", "must be >= 1");
  ck.plausible(g.count, plausible::kTargetCount, at + ".count");
  for (const auto& [d, name] : {std::pair{&g.x_m, ".start.x_m"}, {&g.y_m, ".start.y_m"},
                                {&g.altitude_m, ".altitude_m"}, {&g.speed_mps, ".speed_mps"},
                                {&g.heading_deg, ".heading_deg"}, {&g.turn_rate_deg_s, ".turn_rate_deg_s"},
                                {&g.climb_mps, ".climb_mps"}})
    ck.drawn_finite(*d, at + name);
  if (g.speed_mps.min_value() < 0.0) ck.fail(at + ".speed_mps", "must be >= 0");
  ck.drawn_plausible(g.x_m, plausible::kSiteHorizontal, at + ".start.x_m");
  ck.drawn_plausible(g.y_m, plausible::kSiteHorizontal, at + ".start.y_m");
  ck.drawn_plausible(g.altitude_m, plausible::kSiteUp, at + ".altitude_m");
  ck.drawn_plausible(g.speed_mps, plausible::kSpeed, at + ".speed_mps");
  ck.drawn_plausible(g.heading_deg, plausible::kHeading, at + ".heading_deg");
  ck.drawn_plausible(g.turn_rate_deg_s, plausible::kTurnRate, at + ".turn_rate_deg_s");
  ck.drawn_plausible(g.climb_mps, plausible::kClimb, at + ".climb_mps");
  if (g.motion == Motion::kFlight) validate_flight(ck, g, at, s.dimension);
  if (g.motion == Motion::kWaypoints) validate_waypoints(ck, g, at);
  ck.finite(g.start_s, at + ".start_s");
  if (g.start_s < 0.0) ck.fail(at + ".start_s", "must be >= 0");
  ck.plausible(g.start_s, plausible::kScenarioTime, at + ".start_s");
  if (g.end_s && !std::isfinite(*g.end_s)) ck.fail(at + ".end_s", "value is not a finite number");
  if (g.end_s) ck.plausible(*g.end_s, plausible::kScenarioTime, at + ".end_s");
  const double end = std::min(g.end_or(s.duration_s), s.duration_s);
  if (!(end > g.start_s))
    ck.fail(g.end_s ? at + ".end_s" : at + ".start_s",
            "the target's time window [" + fmt(g.start_s) + ", " + fmt(end) +
                "] is empty (duration_s = " + fmt(s.duration_s) + ")");
}

// The alignment's settings and the sweep: non-empty axes, at most kMaxGridPoints grid points.
void validate_alignment_and_sweep(const Checker& ck, const ScenarioSpec& s) {
  if (!(std::isfinite(s.alignment.max_gap_s) && s.alignment.max_gap_s > 0.0))
    ck.fail("alignment.max_gap_s", "must be > 0");
  ck.plausible(s.alignment.max_gap_s, plausible::kDuration, "alignment.max_gap_s");
  if (s.alignment.min_nodes < 2) ck.fail("alignment.min_nodes", "must be >= 2");
  if (!s.sweep) return;
  if (s.sweep->axes.empty()) ck.fail("sweep", "needs at least one axis");
  for (std::size_t i = 0; i < s.sweep->axes.size(); ++i) {
    const std::string at = "sweep.grid[" + std::to_string(i) + "]";
    if (s.sweep->axes[i].parameter.empty()) ck.fail(at + ".parameter", "is empty");
    if (s.sweep->axes[i].values.empty()) ck.fail(at + ".values", "needs at least one value");
  }
  long points = 1;
  for (const SweepAxis& a : s.sweep->axes) {
    points *= std::max<long>(1, static_cast<long>(a.values.size()));
    if (points > kMaxGridPoints)
      ck.fail("sweep", "more than " + std::to_string(kMaxGridPoints) +
                           " grid points (the product of the axes' lengths); split the sweep");
  }
  const long entries = static_cast<long>(s.sensors.size() + s.targets.size());
  if (points * entries > kMaxSweepEntries)
    ck.fail("sweep", std::to_string(points) + " grid points x " + std::to_string(entries) +
                         " sensors and target groups = " + std::to_string(points * entries) + " > " +
                         std::to_string(kMaxSweepEntries) +
                         " (every grid point is a copy of the whole scenario); split the sweep");
}

}  // namespace

// Checks in the order a reader meets the fields: the first failure is the one reported.
void validate_scenario(const ScenarioSpec& s) {
  const Checker ck{s.file, s.lines.get()};
  validate_frame(ck, s);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < s.sensors.size(); ++i) validate_sensor(ck, s, i, ids);
  for (std::size_t i = 0; i < s.targets.size(); ++i) validate_target(ck, s, i);
  validate_alignment_and_sweep(ck, s);
}

// ---------------------------------------------------------------------------------------------
// Canonical JSON

nlohmann::json to_json(const ScenarioSpec& s) {
  nlohmann::json j;
  j["name"] = s.name;
  j["description"] = s.description;
  j["dimension"] = s.dimension;
  j["frame"] = s.frame == FrameKind::kWgs84 ? "wgs84" : "enu";
  if (s.has_origin)
    j["origin"] = {{"lat_deg", s.origin.lat_deg}, {"lon_deg", s.origin.lon_deg}, {"height_m", s.origin.height_m}};
  j["duration_s"] = s.duration_s;
  j["sensors"] = nlohmann::json::array();
  for (const SensorSpec& ss : s.sensors) {
    nlohmann::json e = sensor_fields_to_json(ss.sensor, s.dimension, s.frame);
    nlohmann::json bias = nlohmann::json::object();
    for (BiasComponent c : kAllBiasComponents) bias[std::string(component_field(c))] = ss.bias_of(c).to_json();
    e["bias"] = bias;
    if (ss.varies()) {  // absent otherwise, so that the canonical JSON of older specs is unchanged
      nlohmann::json var = nlohmann::json::object();
      for (BiasComponent c : kAllBiasComponents)
        if (ss.variation_of(c).any()) var[std::string(component_field(c))] = variation_to_json(ss.variation_of(c));
      e["bias_variation"] = var;
    }
    e["scan_period_s"] = ss.scan_period_s;
    e["scan_phase_s"] = ss.scan_phase_s.to_json();
    e["detection_probability"] = ss.detection_probability;
    e["outliers"] = {{"fraction", ss.outliers.fraction},
                     {"range_m", ss.outliers.range_m},
                     {"azimuth_deg", ss.outliers.azimuth_deg},
                     {"elevation_deg", ss.outliers.elevation_deg}};
    if (ss.sensor.measures_height()) e["outliers"]["height_m"] = ss.outliers.height_m;
    if (std::isfinite(ss.max_range_m)) e["max_range_m"] = ss.max_range_m;
    j["sensors"].push_back(e);
  }
  j["targets"] = nlohmann::json::array();
  for (const TargetGroupSpec& g : s.targets) {
    nlohmann::json e;
    e["count"] = g.count;
    e["motion"] = std::string(motion_name(g.motion));
    if (g.motion == Motion::kWaypoints) {
      e["waypoints"] = nlohmann::json::array();
      for (std::size_t k = 0; k < g.waypoints.size(); ++k) {
        const auto& w = g.waypoints[k];
        if (k < g.waypoint_has_altitude.size() && g.waypoint_has_altitude[k])
          e["waypoints"].push_back({w[0], w[1], w[2]});
        else
          e["waypoints"].push_back({w[0], w[1]});
      }
    } else {
      e["start"] = {{"x_m", g.x_m.to_json()}, {"y_m", g.y_m.to_json()}};
      e["heading_deg"] = g.heading_deg.to_json();
      if (g.motion == Motion::kCoordinatedTurn || g.motion == Motion::kFlight)
        e["turn_rate_deg_s"] = g.turn_rate_deg_s.to_json();
    }
    if (g.motion == Motion::kFlight) {
      const FlightSpec& f = g.flight;
      e["flight"] = {{"duration_s", f.duration_s.to_json()}, {"low_altitude_m", f.low_altitude_m.to_json()},
                     {"descent_mps", f.descent_mps.to_json()}, {"leg_s", f.leg_s.to_json()},
                     {"turn_deg", f.turn_deg.to_json()}};
    }
    e["speed_mps"] = g.speed_mps.to_json();
    e["altitude_m"] = g.altitude_m.to_json();
    e["climb_mps"] = g.climb_mps.to_json();
    if (g.motion != Motion::kFlight) e["start_s"] = g.start_s;
    if (g.end_s) e["end_s"] = *g.end_s;
    j["targets"].push_back(e);
  }
  j["alignment"] = {{"max_gap_s", s.alignment.max_gap_s}, {"min_nodes", s.alignment.min_nodes}};
  if (s.sweep) {
    nlohmann::json grid = nlohmann::json::array();
    for (const SweepAxis& a : s.sweep->axes) grid.push_back({{"parameter", a.parameter}, {"values", a.values}});
    j["sweep"] = {{"grid", grid}};
  }
  if (!s.run.is_null()) j["run"] = s.run;
  return j;
}

// ---------------------------------------------------------------------------------------------
// Presets

std::string preset_directory() {
  if (const char* env = std::getenv("REGBENCH_PRESET_DIR"); env && *env) return env;
  const std::string data = data_directory();
  return data.empty() ? "scenarios/presets" : data + "/presets";
}

std::vector<std::string> preset_names() {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(preset_directory(), ec))
    if (e.is_regular_file() && e.path().extension() == ".json") out.push_back(e.path().stem().string());
  std::sort(out.begin(), out.end());
  return out;
}

namespace {

// A preset is named with or without ".json"; its name without, when it is one.
std::optional<std::string> preset_named(std::string_view name) {
  std::string n(name);
  if (n.size() > 5 && n.substr(n.size() - 5) == ".json") n.resize(n.size() - 5);
  const auto names = preset_names();
  if (std::find(names.begin(), names.end(), n) == names.end()) return std::nullopt;
  return n;
}

}  // namespace

ScenarioSpec load_preset(std::string_view name) {
  const std::optional<std::string> n = preset_named(name);
  if (!n) {
    std::string known;
    for (const auto& k : preset_names()) known += (known.empty() ? "" : ", ") + k;
    throw InputError("", 0, "", "no scenario file or preset named '" + std::string(name) +
                                    "' (presets: " + known + ")");
  }
  return load_scenario((std::filesystem::path(preset_directory()) / (*n + ".json")).string());
}

ScenarioSpec resolve_scenario(const std::string& name_or_path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(name_or_path, ec)) return load_scenario(name_or_path);
  // A path that is no preset's name: a pipe (`<(zcat spec.json.gz)`) is read; a directory or a
  // device is refused by name, not as "no scenario file". A preset's name wins over a directory of
  // that name (`simulate crossing --out crossing`, then `run crossing`).
  if (!preset_named(name_or_path) && std::filesystem::exists(name_or_path, ec)) {
    require_input_file(name_or_path);
    return load_scenario(name_or_path);
  }
  return load_preset(name_or_path);
}

}  // namespace regbench::scenarios
