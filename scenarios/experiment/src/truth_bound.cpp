#include "regbench/scenarios/experiment/truth_bound.hpp"

#include <algorithm>
#include <memory>
#include <sstream>

namespace regbench::scenarios {
namespace {

// A parameter of the truth, a way to change it and the central-difference step.
struct Knob {
  std::function<double&(TargetTruth&)> ref;
  double step;
};

std::vector<Knob> knobs(const TargetTruth& t) {
  std::vector<Knob> k;
  const bool three = t.dimension == 3;
  if (t.motion == Motion::kWaypoints) {
    for (std::size_t w = 0; w < t.waypoints.size(); ++w)
      for (int c = 0; c < (three ? 3 : 2); ++c)
        k.push_back({[w, c](TargetTruth& x) -> double& { return x.waypoints[w][c]; }, 1.0});
  } else {
    for (int c = 0; c < (three ? 3 : 2); ++c)
      k.push_back({[c](TargetTruth& x) -> double& { return x.start[c]; }, 1.0});
    k.push_back({[](TargetTruth& x) -> double& { return x.speed_mps; }, 1e-2});
    k.push_back({[](TargetTruth& x) -> double& { return x.heading_deg; }, 1e-4});
    if (t.motion == Motion::kCoordinatedTurn && t.turn_rate_deg_s != 0.0)
      k.push_back({[](TargetTruth& x) -> double& { return x.turn_rate_deg_s; }, 1e-6});
  }
  if (three) k.push_back({[](TargetTruth& x) -> double& { return x.climb_mps; }, 1e-3});
  if (three && t.motion == Motion::kFlight) {
    k.push_back({[](TargetTruth& x) -> double& { return x.cruise_altitude_m; }, 1.0});
    k.push_back({[](TargetTruth& x) -> double& { return x.descent_mps; }, 1e-3});
  }
  return k;
}

}  // namespace

LocalTrajectory truth_trajectory(const TargetTruth& truth) {
  auto base = std::make_shared<const TargetTruth>(truth);
  auto ks = std::make_shared<const std::vector<Knob>>(knobs(truth));
  LocalTrajectory out;
  out.target = truth.id;
  out.num_parameters = static_cast<int>(ks->size());
  out.at = [base, ks](double tau, Vec3* x, Vec3* v, Eigen::MatrixXd* d) {
    const TargetTruth& t = *base;
    *x = t.position(tau);
    // One-sided at the ends, where TargetTruth clamps the time.
    const double h = 1e-3;
    const double hi = std::min(tau + h, t.end_s), lo = std::max(tau - h, t.start_s);
    *v = hi > lo ? Vec3((t.position(hi) - t.position(lo)) / (hi - lo)) : Vec3::Zero();
    d->resize(3, static_cast<Eigen::Index>(ks->size()));
    TargetTruth m = t;
    for (std::size_t k = 0; k < ks->size(); ++k) {
      double& p = (*ks)[k].ref(m);
      const double p0 = p, s = (*ks)[k].step;
      p = p0 + s;
      const Vec3 plus = m.position(tau);
      p = p0 - s;
      const Vec3 minus = m.position(tau);
      p = p0;
      d->col(static_cast<Eigen::Index>(k)) = (plus - minus) / (2.0 * s);
    }
  };
  return out;
}

RawPlotBound truth_raw_plot_bound(const Problem& problem, const Simulation& sim) {
  const int dim = problem.dimension();
  std::vector<TargetTrajectory> linear;
  std::vector<LocalTrajectory> local;
  std::ostringstream words;
  words << "raw plots with the simulated motion as nuisance:";
  for (const TargetTruth& t : sim.targets) {
    if (t.motion == Motion::kConstantVelocity && !t.wgs84) {
      TargetTrajectory tr;
      tr.target = t.id;
      tr.model = TrajectoryModel::constant_velocity(dim, t.start_s);
      const double span = std::max(t.end_s - t.start_s, 1.0);
      const Vec3 p = t.position(t.start_s), v = (t.position(t.start_s + span) - p) / span;
      for (const Vec3* q : {&p, &v})
        for (int k = 0; k < dim; ++k) tr.params.push_back((*q)[k]);
      linear.push_back(std::move(tr));
      words << " target " << t.id << " CV;";
    } else {
      local.push_back(truth_trajectory(t));
      words << " target " << t.id << " " << motion_name(t.motion) << (t.wgs84 ? " (WGS-84)" : "")
            << ", its " << local.back().num_parameters << " simulated parameters;";
    }
  }
  return raw_plot_bound(problem, sim.biases, std::move(linear), words.str(), {}, local);
}

}  // namespace regbench::scenarios
