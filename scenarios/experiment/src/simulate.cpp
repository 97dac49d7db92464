#include "regbench/scenarios/experiment/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/LocalCartesian.hpp>

#include "regbench/core/geometry.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/units.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace regbench::scenarios {

double uniform01(Rng& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double uniform(Rng& rng, double lo, double hi) { return lo + (hi - lo) * uniform01(rng); }

double standard_normal(Rng& rng) {
  const double u1 = 1.0 - uniform01(rng);  // (0, 1]
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

double draw(const Drawn& d, Rng& rng) {
  switch (d.kind) {
    case Drawn::Kind::kFixed: return d.value;
    case Drawn::Kind::kUniform: return uniform(rng, d.lo, d.hi);
    case Drawn::Kind::kPlusMinus: {
      const double magnitude = d.lo == d.hi ? d.hi : uniform(rng, d.lo, d.hi);
      return (rng() >> 63) ? -magnitude : magnitude;
    }
  }
  return d.value;
}

// ---------------------------------------------------------------------------------------------

namespace {

// Displacement per unit speed after dt on a path of heading psi (rad) turning at w (rad/s).
Vec3 unit_displacement(double psi, double w, double dt) {
  if (w == 0.0) return {dt * std::sin(psi), dt * std::cos(psi), 0.0};
  return {(std::cos(psi) - std::cos(psi + w * dt)) / w, (std::sin(psi + w * dt) - std::sin(psi)) / w, 0.0};
}

// A flight's x, y and altitude τ = t − departure after departure: the segment holding τ, carried
// from the flight's own frame (relative heading, unit speed) to the common one.
Vec3 flight_state(const TargetTruth& f, double t) {
  const double tau = t - f.departure_s;
  auto it = std::upper_bound(f.path.begin(), f.path.end(), tau,
                             [](double x, const FlightSegment& s) { return x < s.tau_s; });
  const FlightSegment& seg = *std::prev(it == f.path.begin() ? std::next(it) : it);
  const Vec3 d = unit_displacement(deg_to_rad(seg.heading_deg), deg_to_rad(seg.turn_rate_deg_s), tau - seg.tau_s);
  const double e = seg.east_s + d.x(), n = seg.north_s + d.y();
  const double h0 = deg_to_rad(f.heading_deg), c = std::cos(h0), s = std::sin(h0);
  return {f.start.x() + f.speed_mps * (e * c + n * s), f.start.y() + f.speed_mps * (n * c - e * s),
          f.flight_altitude(tau)};
}

}  // namespace

double TargetTruth::flight_altitude(double tau) const {
  const double climb = start.z() + climb_mps * tau;
  const double descent = start.z() + descent_mps * (flight_duration_s - tau);
  return std::min({cruise_altitude_m, climb, descent});
}

Vec3 TargetTruth::horizontal_state(double t) const {
  t = std::clamp(t, start_s, end_s);
  if (motion == Motion::kFlight) return flight_state(*this, t);
  const double dt = t - start_s;
  if (motion == Motion::kWaypoints) {
    const std::size_t n = waypoints.size();
    if (n == 1 || t <= waypoint_times.front()) return waypoints.front();
    for (std::size_t k = 1; k < n; ++k) {
      if (t <= waypoint_times[k]) {
        const double span = waypoint_times[k] - waypoint_times[k - 1];
        const double f = span > 0.0 ? (t - waypoint_times[k - 1]) / span : 1.0;
        Vec3 p = waypoints[k - 1] + f * (waypoints[k] - waypoints[k - 1]);
        p.z() += climb_mps * dt;
        return p;
      }
    }
    Vec3 p = waypoints.back();
    p.z() += climb_mps * dt;
    return p;
  }
  const double h0 = deg_to_rad(heading_deg);
  const double w = deg_to_rad(turn_rate_deg_s);
  Vec3 p = start;
  if (motion == Motion::kCoordinatedTurn && std::abs(w) > 1e-12) {
    const double h = h0 + w * dt;
    p.x() += speed_mps / w * (std::cos(h0) - std::cos(h));
    p.y() += speed_mps / w * (std::sin(h) - std::sin(h0));
  } else {
    p.x() += speed_mps * dt * std::sin(h0);
    p.y() += speed_mps * dt * std::cos(h0);
  }
  p.z() += climb_mps * dt;
  return p;
}

Vec3 TargetTruth::position(double t) const { return position_of(horizontal_state(t)); }

Vec3 TargetTruth::position_of(const Vec3& p) const {
  if (dimension == 2) return {p.x(), p.y(), 0.0};
  if (!wgs84) return p;
  Geodetic g = common_enu_to_geodetic(origin, Vec3(p.x(), p.y(), 0.0));
  g.height_m = p.z();
  return geodetic_to_common_enu(origin, g);
}

int Simulation::num_outliers() const {
  return static_cast<int>(std::count_if(truth.begin(), truth.end(), [](const PlotTruth& t) { return t.outlier; }));
}

bool Simulation::biases_vary() const {
  return std::any_of(bias_tracks.begin(), bias_tracks.end(), [](const BiasTrack& b) { return b.any(); });
}

SensorBias Simulation::bias_at(int sensor, double t) const {
  SensorBias b = constant_biases[static_cast<std::size_t>(sensor)];
  const BiasTrack& track = bias_tracks[static_cast<std::size_t>(sensor)];
  if (track.any())
    for (BiasComponent c : kAllBiasComponents) b[c] += track.at(c, t);
  return b;
}

std::vector<int> Simulation::plots_per_sensor() const {
  std::vector<int> n(dataset.sensors.size(), 0);
  for (const Plot& p : dataset.plots) ++n[p.sensor];
  return n;
}

nlohmann::json truth_json(const Simulation& sim, const TrialOrigin& origin, double duration_s) {
  nlohmann::json truth = {{"scenario", origin.scenario}, {"grid_point", origin.grid_point},
                          {"grid_label", origin.grid_label}, {"trial", origin.trial},
                          {"base_seed", origin.base_seed}, {"trial_seed", sim.seed},
                          {"convention", "measured = true + bias"},
                          {"biases", biases_to_json(sim.dataset.sensors, sim.biases)},
                          {"plots", sim.dataset.plots.size()}, {"outliers", sim.num_outliers()}};
  if (!sim.biases_vary()) return truth;
  truth["biases_note"] = "biases: the mean of b(t) over each sensor's plots; biases_constant: b0; "
                         "bias_variation: b(t) = b0 + walk + step + sinusoid of the sensors whose bias varies";
  truth["biases_constant"] = biases_to_json(sim.dataset.sensors, sim.constant_biases);
  nlohmann::json variation = nlohmann::json::object();
  for (std::size_t i = 0; i < sim.bias_tracks.size(); ++i)
    if (sim.bias_tracks[i].any())
      variation[sim.dataset.sensors[i].id] = track_to_json(sim.bias_tracks[i], sim.constant_biases[i], duration_s);
  truth["bias_variation"] = variation;
  return truth;
}

Dataset dataset_skeleton(const ScenarioSpec& spec) {
  Dataset d;
  d.dimension = spec.dimension;
  d.frame = spec.frame;
  d.has_common_origin = spec.has_origin;
  d.common_origin = spec.origin;
  for (const SensorSpec& s : spec.sensors) d.sensors.push_back(s.sensor);
  return d;
}

namespace {
std::string num(double v) { return format_number(v); }

// The longest time a flight of the group is alive: its longest flight, cut to the scenario.
double longest_flight(const ScenarioSpec& spec, const TargetGroupSpec& g) {
  return std::min(g.flight.duration_s.max_value(), spec.duration_s);
}

// Upper bound of a flight's path segments: a leg and a turn per shortest leg.
double flight_segments(const TargetGroupSpec& g) {
  return 2.0 * (std::floor(g.flight.duration_s.max_value() / g.flight.leg_s.min_value()) + 1.0);
}

void add_flight_segments(const ScenarioSpec& spec, SizeEstimate& e) {
  double largest = -1.0;
  for (std::size_t g = 0; g < spec.targets.size(); ++g) {
    const TargetGroupSpec& tg = spec.targets[g];
    if (tg.motion != Motion::kFlight) continue;
    const double term = tg.count * flight_segments(tg);
    e.segments += term;
    if (term > largest) largest = term, e.segments_field = "targets[" + std::to_string(g) + "].flight.leg_s";
  }
}

// The field to name and the words for one group's term (sensor i, its scans in the window).
void describe_term(const ScenarioSpec& spec, std::size_t i, std::size_t g, double scans, SizeEstimate& e) {
  const TargetGroupSpec& tg = spec.targets[g];
  const double period = spec.sensors[i].scan_period_s;
  const std::string group = "targets[" + std::to_string(g) + "]";
  const std::string sensor = "sensors[" + std::to_string(i) + "]";
  const std::string head = sensor + " ('" + excerpt(spec.sensors[i].id()) + "'): " + num(scans) + " scans of " +
                           sensor + ".scan_period_s = " + num(period) + " s ";
  const std::string tail = " (duration_s = " + num(spec.duration_s) + ") x " + group + ".count = " +
                           std::to_string(tg.count);
  if (tg.motion == Motion::kFlight) {
    const bool by_flight = tg.flight.duration_s.max_value() < spec.duration_s;
    e.field = tg.count >= scans ? group + ".count" : by_flight ? group + ".flight.duration_s" : "duration_s";
    e.detail = head + "in a flight of up to " + num(longest_flight(spec, tg)) + " s (the longest " + group +
               ".flight.duration_s, at most duration_s = " + num(spec.duration_s) + ") x " + group +
               ".count = " + std::to_string(tg.count) + " flights";
    return;
  }
  const double end = std::min(tg.end_or(spec.duration_s), spec.duration_s);
  e.field = tg.count >= scans ? group + ".count" : tg.end_s ? group + ".end_s" : "duration_s";
  e.detail = head + "over [" + num(tg.start_s) + ", " + num(end) + "] s" + tail + " targets";
}

// Scans of a sensor of this period within one target's window: at most ⌊window / period⌋ + 1.
double scans_in_window(const ScenarioSpec& spec, const TargetGroupSpec& tg, double period) {
  if (tg.motion == Motion::kFlight) return std::floor(longest_flight(spec, tg) / period) + 1.0;
  const double end = std::min(tg.end_or(spec.duration_s), spec.duration_s);
  return end >= tg.start_s ? std::floor((end - tg.start_s) / period) + 1.0 : 0.0;
}

}  // namespace

SizeEstimate estimate_size(const ScenarioSpec& spec) {
  SizeEstimate e;
  double largest = -1.0;
  for (std::size_t i = 0; i < spec.sensors.size(); ++i) {
    const double period = spec.sensors[i].scan_period_s;
    e.scans += std::floor(spec.duration_s / period) + 1.0;
    for (std::size_t g = 0; g < spec.targets.size(); ++g) {
      const double scans = scans_in_window(spec, spec.targets[g], period);
      const double term = scans * spec.targets[g].count;
      e.plots += term;
      if (term <= largest) continue;
      largest = term;
      describe_term(spec, i, g, scans, e);
    }
  }
  add_flight_segments(spec, e);
  return e;
}

namespace {
// The plot bound of the groups whose bound is tight (every motion but flights).
double firm_plot_bound(const ScenarioSpec& spec) {
  double plots = 0.0;
  for (const SensorSpec& s : spec.sensors)
    for (const TargetGroupSpec& tg : spec.targets)
      if (tg.motion != Motion::kFlight) plots += scans_in_window(spec, tg, s.scan_period_s) * tg.count;
  return plots;
}
}  // namespace

void check_size(const ScenarioSpec& spec, double max_plots) {
  const SizeEstimate e = estimate_size(spec);
  if (e.plots > max_plots && firm_plot_bound(spec) > max_plots)
    throw InputError(spec.file, line_of(spec.lines.get(), e.field), e.field,
                     "one trial asks for up to " + num(e.plots) + " plots, beyond the limit of " +
                         num(max_plots) + " (--max-plots); the largest term: " + e.detail);
  if (e.scans > max_plots)
    throw InputError(spec.file, line_of(spec.lines.get(), "duration_s"), "duration_s",
                     "one trial walks through " + num(e.scans) + " scans (duration_s / scan_period_s, summed over "
                     "the sensors), beyond the limit of " + num(max_plots) + " (--max-plots)");
  if (e.segments > max_plots)
    throw InputError(spec.file, line_of(spec.lines.get(), e.segments_field), e.segments_field,
                     "the flights' paths need up to " + num(e.segments) + " legs and turns (flight.duration_s / "
                     "flight.leg_s, twice, per flight), beyond the limit of " + num(max_plots) + " (--max-plots)");
}

namespace {

// A flight's path: legs and turns, drawn in turn, until it covers the flight (simulate.hpp).
std::vector<FlightSegment> draw_flight_path(const FlightSpec& f, const Drawn& turn_rate, double duration_s,
                                            Rng& rng) {
  std::vector<FlightSegment> path;
  FlightSegment seg;
  for (;;) {
    seg.turn_rate_deg_s = 0.0;
    path.push_back(seg);
    const double leg = draw(f.leg_s, rng);
    seg.east_s += leg * std::sin(deg_to_rad(seg.heading_deg));
    seg.north_s += leg * std::cos(deg_to_rad(seg.heading_deg));
    seg.tau_s += leg;
    if (seg.tau_s >= duration_s) break;
    seg.turn_rate_deg_s = draw(turn_rate, rng);
    const double span = draw(f.turn_deg, rng) / std::abs(seg.turn_rate_deg_s);
    path.push_back(seg);
    const Vec3 d = unit_displacement(deg_to_rad(seg.heading_deg), deg_to_rad(seg.turn_rate_deg_s), span);
    seg.east_s += d.x();
    seg.north_s += d.y();
    seg.heading_deg += seg.turn_rate_deg_s * span;
    seg.tau_s += span;
    if (seg.tau_s >= duration_s) break;
  }
  return path;
}

// A flight target's draws after x, y (in the order of simulate.hpp).
void draw_flight(const TargetGroupSpec& g, double scenario_s, Rng& rng, TargetTruth& t) {
  t.cruise_altitude_m = draw(g.altitude_m, rng);
  t.speed_mps = draw(g.speed_mps, rng);
  t.heading_deg = draw(g.heading_deg, rng);
  t.climb_mps = draw(g.climb_mps, rng);
  t.flight_duration_s = draw(g.flight.duration_s, rng);
  t.departure_s = uniform(rng, -t.flight_duration_s, scenario_s);
  t.start.z() = draw(g.flight.low_altitude_m, rng);
  t.descent_mps = draw(g.flight.descent_mps, rng);
  t.path = draw_flight_path(g.flight, g.turn_rate_deg_s, t.flight_duration_s, rng);
  t.start_s = std::max(t.departure_s, 0.0);
  t.end_s = std::min(t.departure_s + t.flight_duration_s, scenario_s);
}

// One target of group g, its values drawn in the order of simulate.hpp.
TargetTruth draw_target(const ScenarioSpec& spec, const TargetGroupSpec& g, Rng& rng) {
  TargetTruth t;
  t.motion = g.motion;
  t.start.x() = draw(g.x_m, rng);
  t.start.y() = draw(g.y_m, rng);
  if (g.motion == Motion::kFlight) {
    draw_flight(g, spec.duration_s, rng, t);
    return t;
  }
  t.start.z() = draw(g.altitude_m, rng);
  t.speed_mps = draw(g.speed_mps, rng);
  t.heading_deg = draw(g.heading_deg, rng);
  t.turn_rate_deg_s = draw(g.turn_rate_deg_s, rng);
  t.climb_mps = draw(g.climb_mps, rng);
  t.start_s = g.start_s;
  t.end_s = std::min(g.end_or(spec.duration_s), spec.duration_s);
  if (g.motion == Motion::kWaypoints) {
    double time = g.start_s;
    for (std::size_t w = 0; w < g.waypoints.size(); ++w) {
      const auto& p = g.waypoints[w];
      const Vec3 v(p[0], p[1], g.waypoint_has_altitude[w] ? p[2] : t.start.z());
      if (w > 0) time += (v - t.waypoints.back()).norm() / t.speed_mps;
      t.waypoints.push_back(v);
      t.waypoint_times.push_back(time);
    }
    t.start = t.waypoints.front();
    t.end_s = std::min(t.end_s, t.waypoint_times.back());
  }
  return t;
}

// The common frame's WGS-84 conversions with one LocalCartesian for the whole simulation: the
// same arithmetic as TargetTruth::position_of (core geometry builds the same one per call).
class CommonFrame {
 public:
  CommonFrame(const Geodetic& o, bool wgs84)
      : wgs84_(wgs84), origin_height_(o.height_m),
        lc_(o.lat_deg, o.lon_deg, o.height_m, GeographicLib::Geocentric::WGS84()) {}

  Vec3 position(const TargetTruth& tg, const Vec3& h) const {
    if (!wgs84_ || tg.dimension == 2) return tg.position_of(h);
    double lat, lon, height, x, y, z;
    lc_.Reverse(h.x(), h.y(), 0.0, lat, lon, height);
    lc_.Forward(lat, lon, h.z(), x, y, z);
    return {x, y, z};
  }
  double height(const Vec3& x) const {
    double lat, lon, height;
    lc_.Reverse(x.x(), x.y(), x.z(), lat, lon, height);
    return height;
  }
  // True only when the target at horizontal state h (x, y, altitude) is certainly farther than
  // max_range from o. The target lies on the ellipsoid normal through the tangent-plane point
  // T = (x, y, 0), |h − h_T| from it, and T's own height is at most |origin height| + d²/(2 R)
  // (d = |(x, y)|, R ≤ the ellipsoid's smallest radius of curvature, b²/a): the ellipsoid holds
  // the sphere of that radius tangent below the origin. A kilometre more covers rounding.
  bool surely_beyond(const Vec3& h, const Vec3& o, double max_range) const {
    if (!wgs84_ || !std::isfinite(max_range)) return false;
    constexpr double kSmallestRadius = 6.3e6;  // b²/a = 6,335,439 m for WGS-84
    const double d2 = h.x() * h.x() + h.y() * h.y();
    const double slack = std::abs(h.z()) + std::abs(origin_height_) + d2 / (2.0 * kSmallestRadius) + 1000.0;
    return (Vec3(h.x(), h.y(), 0.0) - o).norm() - slack > max_range;
  }

 private:
  bool wgs84_;
  double origin_height_;
  GeographicLib::LocalCartesian lc_;
};

// The targets alive at the scan times of one sensor, which only increase: entered once their
// start_s ≤ t, dropped once t > end_s, kept in id order (the order of the random numbers).
class AliveTargets {
 public:
  explicit AliveTargets(const std::vector<TargetTruth>& targets) : targets_(targets) {
    by_start_.resize(targets.size());
    for (std::size_t k = 0; k < targets.size(); ++k) by_start_[k] = static_cast<int>(k);
    std::stable_sort(by_start_.begin(), by_start_.end(),
                     [&](int a, int b) { return targets[a].start_s < targets[b].start_s; });
  }
  const std::vector<int>& at(double t) {
    for (; next_ < by_start_.size() && !(t < targets_[by_start_[next_]].start_s); ++next_)
      alive_.insert(std::lower_bound(alive_.begin(), alive_.end(), by_start_[next_]), by_start_[next_]);
    std::erase_if(alive_, [&](int k) { return t > targets_[k].end_s; });
    return alive_;
  }

 private:
  const std::vector<TargetTruth>& targets_;
  std::vector<int> by_start_;
  std::size_t next_ = 0;
  std::vector<int> alive_;
};

}  // namespace

namespace {

// The mean, smallest and largest b(t) over each varying sensor's plots (Simulation::biases).
class BiasSummary {
 public:
  explicit BiasSummary(const Biases& constant)
      : sum_(constant.size()), min_(constant), max_(constant), count_(constant.size(), 0) {}
  void add(int sensor, const SensorBias& b) {
    const auto i = static_cast<std::size_t>(sensor);
    for (BiasComponent c : kAllBiasComponents) {
      sum_[i][c] += b[c];
      min_[i][c] = count_[i] == 0 ? b[c] : std::min(min_[i][c], b[c]);
      max_[i][c] = count_[i] == 0 ? b[c] : std::max(max_[i][c], b[c]);
    }
    ++count_[i];
  }
  // Varying components with plots get their mean; the others keep b₀ (a varying one without
  // plots its value at t = 0).
  void finish(Simulation& sim) {
    for (std::size_t i = 0; i < sum_.size(); ++i) {
      if (!sim.bias_tracks[i].any()) continue;
      if (count_[i] == 0) {
        sim.biases[i] = sim.bias_at(static_cast<int>(i), 0.0);
        min_[i] = max_[i] = sim.biases[i];
        continue;
      }
      for (BiasComponent c : kAllBiasComponents)  // the constant components stay exactly b₀
        if (sim.bias_tracks[i].component[static_cast<int>(c)].any())
          sim.biases[i][c] = sum_[i][c] / static_cast<double>(count_[i]);
    }
    sim.bias_min = min_;
    sim.bias_max = max_;
  }

 private:
  Biases sum_;
  Biases min_, max_;
  std::vector<long> count_;
};

[[noreturn]] void refuse_plots(const ScenarioSpec& spec, double max_plots) {
  std::string field = "duration_s";
  for (std::size_t g = 0; g < spec.targets.size(); ++g)
    if (spec.targets[g].motion == Motion::kFlight) field = "targets[" + std::to_string(g) + "].count";
  throw InputError(spec.file, line_of(spec.lines.get(), field), field,
                   "the trial produces more than " + num(max_plots) + " plots, the limit (--max-plots)");
}

// Stage 1: the biases and scan phases, sensor by sensor (each component's draw in turn, then the
// phase), and each sensor's b(t) − b₀ from its own stream (bias_variation.hpp).
void draw_biases(const ScenarioSpec& spec, Rng& rng, Simulation& sim) {
  const int ns = static_cast<int>(spec.sensors.size());
  sim.biases.resize(ns);
  sim.scan_phase_s.resize(ns);
  for (int i = 0; i < ns; ++i) {
    const SensorSpec& s = spec.sensors[i];
    for (BiasComponent c : kAllBiasComponents) {
      const double v = draw(s.bias_of(c), rng);
      sim.biases[i][c] = s.sensor.reference ? 0.0 : v;
    }
    if (spec.dimension == 2) sim.biases[i][BiasComponent::kElevation] = 0.0;
    sim.scan_phase_s[i] = draw(s.scan_phase_s, rng);
  }
  sim.constant_biases = sim.biases;
  for (int i = 0; i < ns; ++i)
    sim.bias_tracks.push_back(
        realise_bias_track(spec.sensors[i], i, sim.scan_phase_s[i], spec.duration_s, spec.dimension, sim.seed));
}

// The origin of the common frame: the spec's, else (WGS-84) the first sensor's site.
Geodetic frame_origin(const ScenarioSpec& spec) {
  if (spec.has_origin) return spec.origin;
  return spec.frame == FrameKind::kWgs84 ? spec.sensors.front().sensor.site.geodetic : Geodetic{};
}

// Stage 2: the targets, group by group, numbered in that order.
void draw_targets(const ScenarioSpec& spec, const Geodetic& origin, Rng& rng, Simulation& sim) {
  int id = 0;
  for (std::size_t gi = 0; gi < spec.targets.size(); ++gi) {
    const TargetGroupSpec& g = spec.targets[gi];
    for (int k = 0; k < g.count; ++k) {
      TargetTruth t = draw_target(spec, g, rng);
      t.id = id++;
      t.group = static_cast<int>(gi);
      t.dimension = spec.dimension;
      t.wgs84 = spec.frame == FrameKind::kWgs84;
      t.origin = origin;
      sim.targets.push_back(std::move(t));
    }
  }
}

// What one sensor's scans share.
struct SensorView {
  const ScenarioSpec& spec;
  const SensorSpec& sensor;
  const SensorPlacement& placement;
  const CommonFrame& frame;
  int index = 0;
};

// One target seen by one scan at time t with bias b: its plot and the plot's truth, or nothing
// (not detected, beyond the range, below the horizon, a non-positive range). The eight random
// numbers are drawn first, whatever happens, so that the stream does not depend on the geometry.
std::optional<std::pair<Plot, PlotTruth>> observe(const SensorView& v, const TargetTruth& tg, double t,
                                                  const SensorBias& b, Rng& rng) {
  const SensorSpec& s = v.sensor;
  const int dim = v.spec.dimension;
  const double u_detect = uniform01(rng);
  const double u_outlier = uniform01(rng);
  const double n_r = standard_normal(rng), n_a = standard_normal(rng), n_e = standard_normal(rng);
  const double o_r = uniform01(rng), o_a = uniform01(rng), o_e = uniform01(rng);
  if (!(u_detect < s.detection_probability)) return std::nullopt;
  const Vec3 h = tg.horizontal_state(t);
  if (v.frame.surely_beyond(h, v.placement.origin, s.max_range_m)) return std::nullopt;
  const Vec3 x = v.frame.position(tg, h);
  const Polar truth = true_polar(v.placement, dim, x);
  if (dim == 3 && truth.elevation_deg < 0.0) return std::nullopt;
  if (truth.range_m > s.max_range_m) return std::nullopt;
  Plot p;
  p.sensor = v.index;
  p.target = tg.id;
  p.time_s = t + b.time_s();
  const bool outlier = u_outlier < s.outliers.fraction;
  // A range–azimuth–height sensor's third coordinate: the target's exact height (geodetic,
  // GeographicLib, in WGS-84; the up coordinate in the flat frame) plus noise σ_h — not the
  // model's sphere, so that a registration on these plots also carries the sphere's error.
  const bool height = dim == 3 && s.sensor.measures_height();
  if (height) {
    const double h_true = v.spec.frame == FrameKind::kWgs84 ? v.frame.height(x) : x.z();
    p.height_m = outlier ? h_true + (2.0 * o_e - 1.0) * s.outliers.height_m
                         : h_true + s.sensor.sigma.height_m * n_e;
  }
  if (outlier) {
    p.range_m = truth.range_m + (2.0 * o_r - 1.0) * s.outliers.range_m;
    p.azimuth_deg = truth.azimuth_deg + (2.0 * o_a - 1.0) * s.outliers.azimuth_deg;
    p.elevation_deg = dim == 3 ? truth.elevation_deg + (2.0 * o_e - 1.0) * s.outliers.elevation_deg : 0.0;
  } else {
    const Polar z = biased_polar(truth, b.value.data(), dim);
    p.range_m = z.range_m + s.sensor.sigma.range_m * n_r;
    p.azimuth_deg = z.azimuth_deg + s.sensor.sigma.azimuth_deg * n_a;
    p.elevation_deg = dim == 3 ? z.elevation_deg + s.sensor.sigma.elevation_deg * n_e : 0.0;
    if (height) p.elevation_deg = 0.0;  // not measured
  }
  if (!(p.range_m > 0.0)) return std::nullopt;
  p.azimuth_deg = wrap_deg_360(p.azimuth_deg);
  p.elevation_deg = std::clamp(p.elevation_deg, -89.999, 89.999);
  PlotTruth pt;
  pt.time_s = t;
  pt.position = x;
  pt.polar = truth;
  pt.outlier = outlier;
  return std::make_pair(p, pt);
}

// Stage 3 for one sensor: its scans in [0, duration), each over the targets alive then, in id order.
void scan_sensor(const SensorView& v, double max_plots, Rng& rng, BiasSummary& summary, Simulation& sim) {
  const SensorSpec& s = v.sensor;
  const BiasTrack& track = sim.bias_tracks[static_cast<std::size_t>(v.index)];
  AliveTargets alive(sim.targets);
  for (long k = 0;; ++k) {
    const double t = sim.scan_phase_s[v.index] + static_cast<double>(k) * s.scan_period_s;
    if (t >= v.spec.duration_s) break;  // scans in [0, duration)
    SensorBias b = sim.constant_biases[static_cast<std::size_t>(v.index)];  // b(t) of this scan
    if (track.any())
      for (BiasComponent c : kAllBiasComponents) b[c] += track.at_scan(c, k, t);
    for (const int id_alive : alive.at(t)) {
      auto plot = observe(v, sim.targets[static_cast<std::size_t>(id_alive)], t, b, rng);
      if (!plot) continue;
      if (static_cast<double>(sim.dataset.plots.size()) >= max_plots) refuse_plots(v.spec, max_plots);
      sim.dataset.plots.push_back(plot->first);
      if (track.any()) summary.add(v.index, b);
      sim.truth.push_back(plot->second);
    }
  }
}

}  // namespace

Simulation simulate(const ScenarioSpec& spec, std::uint64_t trial_seed, double max_plots) {
  validate_scenario(spec);
  check_size(spec, max_plots);
  Simulation sim;
  sim.seed = trial_seed;
  sim.dataset = dataset_skeleton(spec);
  Rng rng(trial_seed);
  draw_biases(spec, rng, sim);
  BiasSummary summary(sim.constant_biases);
  const Geodetic origin = frame_origin(spec);
  draw_targets(spec, origin, rng, sim);
  // Plots, sensor by sensor, scan by scan, target by target.
  const std::vector<SensorPlacement> placements = sim.dataset.placements();
  const CommonFrame frame(origin, spec.frame == FrameKind::kWgs84);
  for (int i = 0; i < static_cast<int>(spec.sensors.size()); ++i)
    scan_sensor({spec, spec.sensors[i], placements[i], frame, i}, max_plots, rng, summary, sim);
  summary.finish(sim);
  return sim;
}

}  // namespace regbench::scenarios
