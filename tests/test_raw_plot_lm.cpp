// ml-track's solver (methods/raw_plot_lm.hpp) and the per-target Gauss–Newton of the model
// selection (core refine_trajectory) where a target is far off its linear model: three radars in
// 3-D, targets crossing the network at cruise, and one flying low (2 km) past radar A at 400 m, so
// that near A its azimuth turns through 180° in seconds.
//
// - refine_trajectory never ends above the χ² it started from: from a 64-interval spline a few km
//   off the plots, undamped Gauss–Newton steps overshoot (their χ² has ended above the start's);
//   the steps are halved from the best point instead.
// - A turning target flown as constant velocity past A spoils the solver's trials (its cost rises
//   where every other target's falls): the solver re-fits it at the trial's biases. The cost it
//   reports must be the cost at the trajectories and biases it returns (a re-fit whose chunks kept
//   the sums of another point would not be), to rounding: the same sums in the same order; and the
//   same bits on three threads as on one.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/core/regbench.hpp"
#include "regbench/methods/raw_plot_lm.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

using namespace regbench;
using namespace regbench::scenarios;

namespace {

nlohmann::json radar(const std::string& id, std::vector<double> site, double period) {
  return {{"id", id},
          {"site", site},
          {"sigma", {{"range_m", 50}, {"azimuth_deg", 0.05}, {"elevation_deg", 0.05}}},
          {"bias", {{"range_m", {{"plus_minus", {100, 400}}}}, {"azimuth_deg", {{"plus_minus", {0.1, 0.5}}}}}},
          {"scan_period_s", period},
          {"scan_phase_s", {0, period}}};
}

// `cruising` targets across the network, then one past radar A (the last target id).
Simulation network_with_low_pass(int cruising, const nlohmann::json& low_pass) {
  nlohmann::json low = low_pass;
  low.update({{"count", 1}, {"start", {{"x_m", 400}, {"y_m", -2000}}}, {"heading_deg", 0}, {"speed_mps", 200},
              {"altitude_m", 2000}});
  const nlohmann::json s = {
      {"name", "low-pass"}, {"dimension", 3}, {"frame", "enu"}, {"duration_s", 600},
      {"sensors", {radar("A", {0, 0, 0}, 4), radar("B", {60000, 0, 200}, 10), radar("C", {30000, 50000, 500}, 5)}},
      {"targets",
       {{{"count", cruising}, {"motion", "constant_velocity"}, {"start", {{"x_m", {0, 60000}}, {"y_m", -60000}}},
         {"heading_deg", {-20, 20}}, {"speed_mps", 200}, {"altitude_m", {6000, 11000}}},
        low}}};
  return simulate(parse_scenario(s, "test"), 3);
}

Biases biases_of(const Simulation& sim) {
  Biases b(sim.biases.size());
  for (std::size_t s = 0; s < b.size(); ++s)
    for (BiasComponent c : kAllBiasComponents) b[s].value[static_cast<std::size_t>(c)] = sim.biases[s][c];
  return b;
}

struct Start {
  std::vector<TargetTrajectory> tracks;
  std::vector<std::array<double, kNumBiasComponents>> bias;
};

// Constant-velocity trajectories fitted to the plots corrected by zero biases (the solve's usual start).
Start cv_start_at_zero(const Problem& problem) {
  Start s;
  const Biases zero(static_cast<std::size_t>(problem.num_sensors()));
  for (const CorrectedTrack& ct : corrected_tracks(problem, zero)) {
    TargetTrajectory t;
    t.target = ct.target;
    t.model = TrajectoryModel::constant_velocity(3, *std::min_element(ct.times.begin(), ct.times.end()));
    t.params = fit_trajectory(t.model, ct.times, ct.points);
    s.tracks.push_back(std::move(t));
  }
  s.bias.assign(static_cast<std::size_t>(problem.num_sensors()), {});
  return s;
}

raw_plot_lm::Summary solve(const Problem& problem, Start& s, int max_iterations = 100, int threads = 1) {
  raw_plot_lm::Options o;
  o.max_iterations = max_iterations;
  o.threads = threads;
  o.bias_tolerance_sigma = 1e-4;
  return raw_plot_lm::solve(problem, raw_plot_lm::plots_of_tracks(problem, s.tracks), s.tracks, s.bias, o, 10000);
}

}  // namespace

TEST(RefineTrajectory, NeverEndsAboveItsStartFromAFarStart) {
  const Simulation sim = network_with_low_pass(5, {{"motion", "constant_velocity"}});
  const Problem problem(sim.dataset, {});
  const Biases truth = biases_of(sim);
  const int low = 5;
  for (const CorrectedTrack& ct : corrected_tracks(problem, truth)) {
    if (ct.target != low) continue;
    const auto [lo, hi] = std::minmax_element(ct.times.begin(), ct.times.end());
    for (const double offset_m : {300.0, 1000.0, 3000.0, 10000.0}) {
      TargetTrajectory t;
      t.target = low;
      t.model = TrajectoryModel::cubic_spline(3, *lo, *hi, (*hi - *lo) / 64);
      std::vector<Vec3> points = ct.points;
      for (Vec3& p : points) p += Vec3(offset_m, -offset_m, 0.0);
      t.params = fit_trajectory(t.model, ct.times, points);
      TargetTrajectory at_start = t;
      int rows = 0;
      const double chi2_start = refine_trajectory(problem, truth, at_start, &rows, 0);
      const double chi2 = refine_trajectory(problem, truth, t, &rows, 8);
      EXPECT_LE(chi2, chi2_start) << "offset " << offset_m << " m";
    }
    return;
  }
  FAIL() << "no plots of the low target";
}

TEST(RawPlotLm, AnswerIsItsOwnWhereOneTargetSpoilsTheTrials) {
  const Simulation sim = network_with_low_pass(60, {{"motion", "coordinated_turn"}, {"turn_rate_deg_s", 1.0}});
  const Problem problem(sim.dataset, {});
  Start s = cv_start_at_zero(problem);
  const raw_plot_lm::Summary sum = solve(problem, s);
  ASSERT_EQ(sum.stop, raw_plot_lm::Stop::kConverged) << sum.reason;
  ASSERT_GT(sum.refitted_targets, 0) << "no trial was spoilt: the test tests nothing";
  ASSERT_GT(sum.information.size(), 0);
  Start again = s;
  const raw_plot_lm::Summary at_answer = solve(problem, again, 0);
  EXPECT_NEAR(at_answer.initial_cost, sum.final_cost, 1e-12 * sum.final_cost);
  // The re-fits run on the pool: the answer is bit-identical for every thread count.
  Start threaded = cv_start_at_zero(problem);
  const raw_plot_lm::Summary t = solve(problem, threaded, 100, 3);
  EXPECT_EQ(t.refitted_targets, sum.refitted_targets);
  EXPECT_EQ(threaded.bias, s.bias);
}
