#include "regbench/scenarios/simulate.hpp"

#include <algorithm>
#include <cmath>

#include "regbench/core/geometry.hpp"
#include "regbench/core/units.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/json_fields.hpp"
#include "regbench/scenarios/recorded.hpp"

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

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

std::uint64_t derive_seed(std::uint64_t base_seed, std::uint64_t grid_point, std::uint64_t trial) {
  std::uint64_t h = splitmix64(base_seed);
  h = splitmix64(h ^ splitmix64(grid_point + 0x632BE59BD9B4E019ULL));
  h = splitmix64(h ^ splitmix64(trial + 0x85157AF5ULL));
  return h;
}

// ---------------------------------------------------------------------------------------------

Vec3 TargetTruth::horizontal_state(double t) const {
  t = std::clamp(t, start_s, end_s);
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

Vec3 TargetTruth::position(double t) const {
  Vec3 p = horizontal_state(t);
  if (dimension == 2) return {p.x(), p.y(), 0.0};
  if (!wgs84) return p;
  Geodetic g = common_enu_to_geodetic(origin, Vec3(p.x(), p.y(), 0.0));
  g.height_m = p.z();
  return geodetic_to_common_enu(origin, g);
}

int Simulation::num_outliers() const {
  return static_cast<int>(std::count_if(truth.begin(), truth.end(), [](const PlotTruth& t) { return t.outlier; }));
}

std::vector<int> Simulation::plots_per_sensor() const {
  std::vector<int> n(dataset.sensors.size(), 0);
  for (const Plot& p : dataset.plots) ++n[p.sensor];
  return n;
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
}  // namespace

SizeEstimate estimate_size(const ScenarioSpec& spec) {
  SizeEstimate e;
  double largest = -1.0;
  for (std::size_t i = 0; i < spec.sensors.size(); ++i) {
    const double period = spec.sensors[i].scan_period_s;
    e.scans += std::floor(spec.duration_s / period) + 1.0;
    for (std::size_t g = 0; g < spec.targets.size(); ++g) {
      const TargetGroupSpec& tg = spec.targets[g];
      const double end = std::min(tg.end_or(spec.duration_s), spec.duration_s);
      const double scans = end >= tg.start_s ? std::floor((end - tg.start_s) / period) + 1.0 : 0.0;
      const double term = scans * tg.count;
      e.plots += term;
      if (term <= largest) continue;
      largest = term;
      const std::string group = "targets[" + std::to_string(g) + "]";
      const std::string sensor = "sensors[" + std::to_string(i) + "]";
      e.field = tg.count >= scans ? group + ".count" : tg.end_s ? group + ".end_s" : "duration_s";
      e.detail = sensor + " ('" + excerpt(spec.sensors[i].id()) + "'): " + num(scans) + " scans of " +
                 sensor + ".scan_period_s = " + num(period) + " s over [" + num(tg.start_s) + ", " +
                 num(end) + "] s (duration_s = " + num(spec.duration_s) + ") x " + group +
                 ".count = " + std::to_string(tg.count) + " targets";
    }
  }
  return e;
}

void check_size(const ScenarioSpec& spec, double max_plots) {
  const SizeEstimate e = estimate_size(spec);
  if (e.plots > max_plots)
    throw InputError(spec.file, line_of(spec.lines.get(), e.field), e.field,
                     "one trial asks for up to " + num(e.plots) + " plots, beyond the limit of " +
                         num(max_plots) + " (--max-plots); the largest term: " + e.detail);
  if (e.scans > max_plots)
    throw InputError(spec.file, line_of(spec.lines.get(), "duration_s"), "duration_s",
                     "one trial walks through " + num(e.scans) + " scans (duration_s / scan_period_s, summed over "
                     "the sensors), beyond the limit of " + num(max_plots) + " (--max-plots)");
}

Simulation simulate(const ScenarioSpec& spec, std::uint64_t trial_seed, double max_plots) {
  validate_scenario(spec);
  check_size(spec, max_plots);
  Simulation sim;
  sim.seed = trial_seed;
  sim.dataset = dataset_skeleton(spec);
  Rng rng(trial_seed);
  const int ns = static_cast<int>(spec.sensors.size());
  const int dim = spec.dimension;

  // 1. Biases and scan phases, sensor by sensor.
  sim.biases.resize(ns);
  sim.scan_phase_s.resize(ns);
  for (int i = 0; i < ns; ++i) {
    const SensorSpec& s = spec.sensors[i];
    for (BiasComponent c : kAllBiasComponents) {
      const double v = draw(s.bias_of(c), rng);
      sim.biases[i][c] = s.sensor.reference ? 0.0 : v;
    }
    if (dim == 2) sim.biases[i][BiasComponent::kElevation] = 0.0;
    sim.scan_phase_s[i] = draw(s.scan_phase_s, rng);
  }

  // 2. Targets.
  const Geodetic origin = spec.has_origin ? spec.origin
                          : (spec.frame == FrameKind::kWgs84 ? spec.sensors.front().sensor.site.geodetic
                                                             : Geodetic{});
  int id = 0;
  for (std::size_t gi = 0; gi < spec.targets.size(); ++gi) {
    const TargetGroupSpec& g = spec.targets[gi];
    for (int k = 0; k < g.count; ++k) {
      TargetTruth t;
      t.id = id++;
      t.group = static_cast<int>(gi);
      t.motion = g.motion;
      t.dimension = dim;
      t.wgs84 = spec.frame == FrameKind::kWgs84;
      t.origin = origin;
      t.start.x() = draw(g.x_m, rng);
      t.start.y() = draw(g.y_m, rng);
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
      sim.targets.push_back(std::move(t));
    }
  }

  // 3. Plots, sensor by sensor, scan by scan, target by target.
  const std::vector<SensorPlacement> placements = sim.dataset.placements();
  for (int i = 0; i < ns; ++i) {
    const SensorSpec& s = spec.sensors[i];
    const SensorPlacement& pl = placements[i];
    const SensorBias& b = sim.biases[i];
    for (long k = 0;; ++k) {
      const double t = sim.scan_phase_s[i] + static_cast<double>(k) * s.scan_period_s;
      if (t >= spec.duration_s) break;  // scans in [0, duration)
      for (const TargetTruth& tg : sim.targets) {
        if (t < tg.start_s || t > tg.end_s) continue;
        const double u_detect = uniform01(rng);
        const double u_outlier = uniform01(rng);
        const double n_r = standard_normal(rng), n_a = standard_normal(rng), n_e = standard_normal(rng);
        const double o_r = uniform01(rng), o_a = uniform01(rng), o_e = uniform01(rng);
        if (!(u_detect < s.detection_probability)) continue;
        const Vec3 x = tg.position(t);
        Vec3 local = pl.identity_rotation ? Vec3(x - pl.origin) : Vec3(pl.rotation.transpose() * (x - pl.origin));
        if (dim == 2) local.z() = 0.0;
        const Polar truth = enu_to_polar(local);
        if (dim == 3 && truth.elevation_deg < 0.0) continue;
        if (truth.range_m > s.max_range_m) continue;
        Plot p;
        p.sensor = i;
        p.target = tg.id;
        p.time_s = t + b.time_s();
        const bool outlier = u_outlier < s.outliers.fraction;
        // A range–azimuth–height sensor's third coordinate: the target's exact height (geodetic,
        // GeographicLib, in WGS-84; the up coordinate in the flat frame) plus noise σ_h — not the
        // model's sphere, so that a registration on these plots also carries the sphere's error.
        const bool height = dim == 3 && s.sensor.measures_height();
        if (height) {
          const double h_true = spec.frame == FrameKind::kWgs84 ? common_enu_to_geodetic(origin, x).height_m : x.z();
          p.height_m = outlier ? h_true + (2.0 * o_e - 1.0) * s.outliers.height_m
                               : h_true + s.sensor.sigma.height_m * n_e;
        }
        if (outlier) {
          p.range_m = truth.range_m + (2.0 * o_r - 1.0) * s.outliers.range_m;
          p.azimuth_deg = truth.azimuth_deg + (2.0 * o_a - 1.0) * s.outliers.azimuth_deg;
          p.elevation_deg = dim == 3 ? truth.elevation_deg + (2.0 * o_e - 1.0) * s.outliers.elevation_deg : 0.0;
        } else {
          p.range_m = (1.0 + b.range_gain()) * truth.range_m + b.range_m() + s.sensor.sigma.range_m * n_r;
          p.azimuth_deg = truth.azimuth_deg + b.azimuth_deg() + s.sensor.sigma.azimuth_deg * n_a;
          p.elevation_deg =
              dim == 3 ? truth.elevation_deg + b.elevation_deg() + s.sensor.sigma.elevation_deg * n_e : 0.0;
          if (height) p.elevation_deg = 0.0;  // not measured
        }
        if (!(p.range_m > 0.0)) continue;
        p.azimuth_deg = wrap_deg_360(p.azimuth_deg);
        p.elevation_deg = std::clamp(p.elevation_deg, -89.999, 89.999);
        sim.dataset.plots.push_back(p);
        PlotTruth pt;
        pt.time_s = t;
        pt.position = x;
        pt.polar = truth;
        pt.outlier = outlier;
        sim.truth.push_back(pt);
      }
    }
  }
  return sim;
}

}  // namespace regbench::scenarios
