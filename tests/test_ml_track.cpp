// ml-track against the raw-plot bound under the simulated motion (scenarios/truth_bound.hpp),
// over Monte Carlo trials on asynchronous 2-D scans (5 s / 8 s), three radars in 3-D (4 / 10 / 5 s)
// and a range gain + clock offset free (5 s / 8 s, a track crossing the baseline).
//
// Tolerances from the sampling distribution. If ml-track is efficient and unbiased, each trial's
// error of component k normalised by that trial's bound, z = e_k / σ_k, is ~N(0, 1), so
// Σ_trials z² ~ χ²_n and (RMSE/bound)² = Σz²/n lies in [χ²_n(α/2), χ²_n(1 − α/2)] / n. With
// α = 1e-3 per component (a Bonferroni family of ≤ 9 components per case keeps the family's
// false-alarm rate below 1 %) and n = 100 trials that interval is about [0.76, 1.24] on the ratio.
// NEES: Σ_trials eᵀ C⁻¹ e with the method's own covariance C ~ χ²_{nP}, checked at α = 1e-3.
// The χ² quantiles are exact (core's chi_square_quantile_at_z).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "regbench/core/chi_square.hpp"
#include "regbench/core/regbench.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/truth_bound.hpp"

using namespace regbench;
using namespace regbench::scenarios;

namespace {

constexpr double kZ = 3.2905;  // two-sided α = 1e-3

struct Tally {
  std::vector<std::string> names;
  std::vector<double> sum_z2;
  double nees = 0.0, max_abs_z = 0.0;
  int trials = 0, nees_trials = 0, params = 0;
};

Tally run_trials(const nlohmann::json& spec_json, int trials, const nlohmann::json& options = nlohmann::json::object()) {
  const ScenarioSpec spec = parse_scenario(spec_json, "test");
  Tally t;
  for (int k = 0; k < trials; ++k) {
    const Simulation sim = simulate(spec, derive_seed(20261215, 0, static_cast<std::uint64_t>(k)));
    const Problem problem(sim.dataset, spec.alignment);
    const RawPlotBound bound = truth_raw_plot_bound(problem, sim);
    EXPECT_TRUE(bound.information.full_rank);
    const int P = problem.num_parameters();
    if (t.names.empty()) {
      for (const auto& p : problem.layout().parameters()) t.names.push_back(p.name);
      t.sum_z2.assign(static_cast<std::size_t>(P), 0.0);
      t.params = P;
    }
    auto method = MethodRegistry::instance().create("ml-track", options);
    Budget budget;
    Rng rng(1);
    const Result r = method->solve(problem, budget, rng);
    EXPECT_TRUE(is_ok(r.termination)) << r.message;
    const auto truth = problem.layout().to_params(sim.biases);
    Eigen::VectorXd e(P);
    for (int p = 0; p < P; ++p) {
      e[p] = r.params[static_cast<std::size_t>(p)] - truth[static_cast<std::size_t>(p)];
      const double z = e[p] / bound.information.crlb_sigma[static_cast<std::size_t>(p)];
      t.sum_z2[static_cast<std::size_t>(p)] += z * z;
      t.max_abs_z = std::max(t.max_abs_z, std::abs(z));
    }
    if (r.covariance) {
      t.nees += e.dot(r.covariance->ldlt().solve(e));
      ++t.nees_trials;
    }
    ++t.trials;
  }
  return t;
}

void expect_efficient_and_consistent(const Tally& t) {
  const double n = t.trials;
  const double lo = chi_square_quantile_at_z(-kZ, n) / n, hi = chi_square_quantile_at_z(kZ, n) / n;
  for (std::size_t p = 0; p < t.names.size(); ++p) {
    const double ratio2 = t.sum_z2[p] / n;
    std::cout << "  " << t.names[p] << " RMSE/raw-plot bound " << std::sqrt(ratio2) << "\n";
    EXPECT_GE(ratio2, lo) << t.names[p] << ": RMSE/bound " << std::sqrt(ratio2);
    EXPECT_LE(ratio2, hi) << t.names[p] << ": RMSE/bound " << std::sqrt(ratio2);
  }
  ASSERT_EQ(t.nees_trials, t.trials) << "every trial should give a covariance";
  const double dof = n * t.params;
  std::cout << "  NEES per trial " << t.nees / n << " (expected " << t.params << ")\n";
  EXPECT_GE(t.nees, chi_square_quantile_at_z(-kZ, dof)) << "NEES per trial " << t.nees / n;
  EXPECT_LE(t.nees, chi_square_quantile_at_z(kZ, dof)) << "NEES per trial " << t.nees / n;
}

nlohmann::json radar(const std::string& id, std::vector<double> site, double period, double sr, double sa) {
  return {{"id", id},
          {"site", site},
          {"sigma", {{"range_m", sr}, {"azimuth_deg", sa}, {"elevation_deg", sa}}},
          {"bias", {{"range_m", {{"plus_minus", {100, 400}}}}, {"azimuth_deg", {{"plus_minus", {0.1, 0.5}}}}}},
          {"scan_period_s", period},
          {"scan_phase_s", {0, period}}};
}

nlohmann::json async_2d() {
  nlohmann::json a = radar("A", {0, 0, 0}, 5, 50, 0.1), b = radar("B", {100000, 0, 0}, 8, 50, 0.1);
  a["sigma"].erase("elevation_deg");
  b["sigma"].erase("elevation_deg");
  return {{"name", "async-2d"}, {"dimension", 2}, {"frame", "enu"}, {"duration_s", 1000},
          {"sensors", {a, b}},
          {"targets", {{{"count", 1}, {"motion", "constant_velocity"},
                        {"start", {{"x_m", {40000, 60000}}, {"y_m", -80000}}},
                        {"heading_deg", {-8, 8}}, {"speed_mps", 160}}}}};
}

}  // namespace

TEST(MlTrack, EfficientOnAsynchronous2d) { expect_efficient_and_consistent(run_trials(async_2d(), 100)); }

TEST(MlTrack, EfficientWithRangeGainAndClockOffsetFree) {
  nlohmann::json s = async_2d();
  s["name"] = "gain-clock";
  s["sensors"][1]["estimate"] = {"range", "azimuth", "range_gain", "time"};
  s["sensors"][1]["bias"]["range_gain"] = 2e-4;
  s["sensors"][1]["bias"]["time_s"] = 0.8;
  // Heading north-east across the baseline: a track flying along the baseline's normal would make
  // B's clock offset (a displacement along the track) and the common rotation (a displacement of
  // B's points along the normal) the same direction, unobservable.
  s["targets"][0]["start"] = {{"x_m", {-10000, 10000}}, {"y_m", -80000}};
  s["targets"][0]["heading_deg"] = {35, 55};
  expect_efficient_and_consistent(run_trials(s, 100));
}

TEST(MlTrack, EfficientOnThreeRadars3d) {
  nlohmann::json s = {{"name", "three-3d"}, {"dimension", 3}, {"frame", "enu"}, {"duration_s", 900},
                      {"sensors", {radar("A", {0, 0, 0}, 4, 50, 0.05), radar("B", {60000, 0, 200}, 10, 60, 0.05),
                                   radar("C", {30000, 50000, 500}, 5, 50, 0.06)}},
                      {"targets", {{{"count", 2}, {"motion", "constant_velocity"},
                                    {"start", {{"x_m", {0, 60000}}, {"y_m", -60000}}},
                                    {"heading_deg", {-20, 20}}, {"speed_mps", 180},
                                    {"altitude_m", {6000, 11000}}}}}};
  for (auto& sn : s["sensors"]) sn["bias"]["elevation_deg"] = {{"plus_minus", {0.05, 0.2}}};
  expect_efficient_and_consistent(run_trials(s, 60));
}

// Two 3-D radars (the crossing-3d preset: 10 s scans, Mode S noise), 1,000 trials: no heavy tail.
// A spline chosen by chance on the straight track frees its vertical motion, which trades off with
// the elevation offsets (their σ ×5); at the bound's 0.99 selection level one trial in a thousand
// or so came out 10 σ off. If the errors are N(0, σ²) the largest |z| of 1,000 × 6 is above 5 with
// probability 6,000 · 5.7e-7 ≈ 3e-3.
// Four altitude-aided radars with two fast-turning targets (ssr-3d, trial 12 of base seed 1): every
// model is rejected for the turning targets at the CV estimate, and again at the knot rule's spline,
// whose misfit once kept B's gain and C's clock 15-20 bound σ off while "converged". The densest
// candidate must follow the turn: every component within 5 bound σ.
TEST(MlTrack, TurningTargetsLeaveTheKnotRuleWhenItIsRejected) {
  const ScenarioSpec spec = parse_scenario(to_json(load_preset("ssr-3d")), "ssr-3d");
  const Simulation sim = simulate(spec, derive_seed(1, 0, 12));
  const Problem problem(sim.dataset, spec.alignment);
  const RawPlotBound bound = truth_raw_plot_bound(problem, sim);
  ASSERT_TRUE(bound.information.full_rank);
  Budget budget;
  Rng rng(1);
  const Result r = MethodRegistry::instance().create("ml-track", nlohmann::json::object())->solve(problem, budget, rng);
  ASSERT_TRUE(is_ok(r.termination)) << r.message;
  const auto truth = problem.layout().to_params(sim.biases);
  for (int p = 0; p < problem.num_parameters(); ++p) {
    const double z = (r.params[static_cast<std::size_t>(p)] - truth[static_cast<std::size_t>(p)]) /
                     bound.information.crlb_sigma[static_cast<std::size_t>(p)];
    EXPECT_LE(std::abs(z), 5.0) << problem.layout().parameters()[static_cast<std::size_t>(p)].name << "\n" << r.message;
  }
}

TEST(MlTrack, NoHeavyTailOnTwoRadars3d) {
  const Tally t = run_trials(to_json(load_preset("crossing-3d")), 1000);
  expect_efficient_and_consistent(t);
  std::cout << "  largest |error| / bound " << t.max_abs_z << "\n";
  EXPECT_LE(t.max_abs_z, 5.0);
}

// The knot floor: every target whose selected model is a spline of two or more intervals ends with
// knots at most max_knot_spacing_s apart; CV and one-interval targets keep their selected model,
// and 0 turns the floor off.
TEST(MlTrack, ManoeuvringTargetsGetTheKnotFloor) {
  const ScenarioSpec spec = parse_scenario(to_json(load_preset("ssr-3d")), "ssr-3d");
  const Simulation sim = simulate(spec, derive_seed(1, 0, 12));
  const Problem problem(sim.dataset, spec.alignment);
  auto solve = [&](const nlohmann::json& options) {
    Budget budget;
    Rng rng(1);
    const Result r = MethodRegistry::instance().create("ml-track", options)->solve(problem, budget, rng);
    EXPECT_TRUE(is_ok(r.termination)) << r.message;
    return r;
  };
  const double floor_s = 25.0;
  const Result off = solve({{"max_knot_spacing_s", 0}});
  const Result on = solve({{"max_knot_spacing_s", floor_s}});
  ASSERT_TRUE(off.trajectories && on.trajectories);
  ASSERT_EQ(off.trajectories->size(), on.trajectories->size());
  int floored = 0;
  for (std::size_t t = 0; t < off.trajectories->size(); ++t) {
    const TrajectoryModel& before = (*off.trajectories)[t].model;
    const TrajectoryModel& after = (*on.trajectories)[t].model;
    if (before.kind == TrajectoryKind::kCubicSpline && before.num_intervals >= 2 && before.knot_spacing > floor_s) {
      EXPECT_EQ(after.kind, TrajectoryKind::kCubicSpline);
      EXPECT_LE(after.knot_spacing, floor_s * (1 + 1e-12)) << "target " << (*on.trajectories)[t].target;
      ++floored;
    } else if (before.kind != TrajectoryKind::kCubicSpline || before.num_intervals < 2) {
      EXPECT_EQ(after.kind, before.kind);
      EXPECT_EQ(after.num_parameters(), before.num_parameters());
    }
  }
  EXPECT_GT(floored, 0) << "no manoeuvring target in the fixture: the test tests nothing";
  EXPECT_NE(on.message.find("knot floor"), std::string::npos) << on.message;
}
