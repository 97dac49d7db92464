#include "regbench/scenarios/truth_bound.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

namespace regbench::scenarios {
namespace {

struct TrackTimes {
  std::vector<std::vector<double>> by_sensor;
  double lo = INFINITY, hi = -INFINITY;
};

// The true times of each target's plots (measured time − true b_t).
std::map<int, TrackTimes> true_plot_times(const Problem& problem, const Biases& truth) {
  std::map<int, TrackTimes> out;
  for (const Plot& p : problem.dataset().plots) {
    TrackTimes& tt = out[p.target];
    tt.by_sensor.resize(problem.sensors().size());
    const double t = p.time_s - truth[static_cast<std::size_t>(p.sensor)].time_s();
    tt.by_sensor[static_cast<std::size_t>(p.sensor)].push_back(t);
    tt.lo = std::min(tt.lo, t);
    tt.hi = std::max(tt.hi, t);
  }
  return out;
}

double largest_mean_interval(const TrackTimes& tt) {
  double g = 0.0;
  for (const auto& t : tt.by_sensor)
    if (t.size() >= 2) {
      const auto [mn, mx] = std::minmax_element(t.begin(), t.end());
      g = std::max(g, (*mx - *mn) / static_cast<double>(t.size() - 1));
    }
  return g;
}

// A spline following the truth; returns whether it follows within `tolerance`.
bool follow_truth(const TargetTruth& truth, const TrackTimes& tt, int dim, double spacing, double tolerance,
                  TargetTrajectory* out) {
  std::vector<double> times;
  for (const auto& t : tt.by_sensor) times.insert(times.end(), t.begin(), t.end());
  for (double t = tt.lo; t <= tt.hi; t += 1.0) times.push_back(t);
  std::vector<Vec3> points;
  for (double t : times) points.push_back(truth.position(t));
  out->model = TrajectoryModel::cubic_spline(dim, tt.lo, tt.hi, spacing);
  out->params = fit_trajectory(out->model, times, points);
  double worst = 0.0;
  for (std::size_t j = 0; j < times.size(); ++j) {
    Vec3 x;
    out->model.evaluate(out->params.data(), times[j], x.data());
    worst = std::max(worst, (x - points[j]).norm());
  }
  return worst <= tolerance;
}

}  // namespace

RawPlotBound truth_raw_plot_bound(const Problem& problem, const Simulation& sim,
                                  const TruthBoundOptions& options) {
  const int dim = problem.dimension();
  double sigma_r = INFINITY;
  for (const Sensor& s : problem.sensors()) sigma_r = std::min(sigma_r, s.sigma.range_m);
  const double tolerance = options.follow_fraction * sigma_r;
  std::vector<TargetTrajectory> trajectories;
  std::ostringstream words;
  words.precision(4);
  words << "raw plots with the simulated motion as nuisance:";
  for (const auto& [id, tt] : true_plot_times(problem, sim.biases)) {
    const auto it = std::find_if(sim.targets.begin(), sim.targets.end(),
                                 [id = id](const TargetTruth& t) { return t.id == id; });
    if (it == sim.targets.end()) continue;
    TargetTrajectory tr;
    tr.target = id;
    if (it->motion == Motion::kConstantVelocity && !it->wgs84) {
      tr.model = TrajectoryModel::constant_velocity(dim, it->start_s);
      const double span = std::max(it->end_s - it->start_s, 1.0);
      const Vec3 p = it->position(it->start_s), v = (it->position(it->start_s + span) - p) / span;
      for (const Vec3* q : {&p, &v})
        for (int k = 0; k < dim; ++k) tr.params.push_back((*q)[k]);
      words << " target " << id << " CV;";
    } else {
      const double floor = std::max(largest_mean_interval(tt), 1e-3);
      double spacing = choose_knot_spacing(tt.by_sensor, options.knots);
      bool follows = follow_truth(*it, tt, dim, spacing, tolerance, &tr);
      while (!follows && spacing / 2.0 >= floor) {
        spacing /= 2.0;
        follows = follow_truth(*it, tt, dim, spacing, tolerance, &tr);
      }
      words << " target " << id << " cubic B-spline, knots " << tr.model.knot_spacing << " s"
            << (follows ? " (follows the truth)" : " (densest the data support; does not follow the truth within tolerance)")
            << ";";
    }
    trajectories.push_back(std::move(tr));
  }
  return raw_plot_bound(problem, sim.biases, std::move(trajectories), words.str());
}

}  // namespace regbench::scenarios
