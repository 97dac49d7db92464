// ceres-ml on network-like geometry: turning targets with a free clock offset, and targets flying
// over a radar.
//
// The clock model on turning targets: a free clock offset b_t moves each target by b_t·v_k,
// v_k the velocity of a local fit to the fitted targets. A straight-line fit through a turn
// shrinks the velocity (by about (ωh)²/10 over ±h), and the estimate of b_t grows by the same
// factor: on a network of mostly cruising aircraft that bias is a few per cent of b_t, which more
// data turns into many σ. Here every target turns fast (1.2-1.5 °/s), so a few thousand plots
// show it.
//
// Tolerance: for an unbiased estimator with a correct σ, each trial's z = error / own σ is ~N(0, 1);
// |z| ≤ 5 fails by chance with probability 6e-7 per component and trial.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "regbench/core/regbench.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

using namespace regbench;
using namespace regbench::scenarios;

namespace {

// ssr-3d (four altitude-aided radars, C's clock offset and B's range gain free) with eight targets
// all in fast coordinated turns over 600 s: about 4,000 plots.
nlohmann::json turning_spec() {
  nlohmann::json j = to_json(load_preset("ssr-3d"));
  nlohmann::json turning = j["targets"][1];
  turning["count"] = 8;
  turning["turn_rate_deg_s"] = {{"plus_minus", {1.2, 1.5}}};
  j["targets"] = nlohmann::json::array({turning});
  return j;
}

TEST(CeresMlTurning, ClockOffsetWithinItsSigmaOnTurningTargets) {
  const ScenarioSpec spec = parse_scenario(turning_spec(), "turning");
  for (int trial = 0; trial < 3; ++trial) {
    const Simulation sim = simulate(spec, derive_seed(20261220, 0, static_cast<std::uint64_t>(trial)));
    const Problem problem(sim.dataset, spec.alignment);
    Budget budget;
    Rng rng(1);
    const Result r = MethodRegistry::instance().create("ceres-ml", nlohmann::json::object())->solve(problem, budget, rng);
    ASSERT_TRUE(is_ok(r.termination)) << r.message;
    ASSERT_TRUE(r.covariance.has_value()) << r.message;
    const auto truth = problem.layout().to_params(sim.biases);
    for (int p = 0; p < problem.num_parameters(); ++p) {
      const auto& par = problem.layout().parameters()[static_cast<std::size_t>(p)];
      if (par.component != BiasComponent::kTime) continue;
      const double z = (r.params[static_cast<std::size_t>(p)] - truth[static_cast<std::size_t>(p)]) /
                       std::sqrt((*r.covariance)(p, p));
      EXPECT_LE(std::abs(z), 5.0) << "trial " << trial << " " << par.name << "\n" << r.message;
    }
  }
}

// Five aircraft flying straight over radar B (within 600 m of its vertical) among ssr-3d's six:
// near the vertical, B's azimuth rows grow as 1/(ground range) while the other radars pin the
// target's radial position at the 1/(50 m) level, so the epoch's AᵀA had a condition beyond 1e16
// and its LDLT a negative pivot: the projected form's Jacobian pass failed ("Residual and
// Jacobian evaluation failed") on base seeds 1 and 2. Any network of a few hundred aircraft over
// its radars meets such an epoch once it has ~150 k plots. Tolerance as above.
nlohmann::json overhead_spec() {
  nlohmann::json j = to_json(load_preset("ssr-3d"));
  nlohmann::json over = j["targets"][0];
  over["count"] = 1;
  over["heading_deg"] = {0, 0};
  over["speed_mps"] = {200, 200};
  nlohmann::json targets = nlohmann::json::array();
  for (double dx : {-600.0, -300.0, 0.0, 300.0, 600.0}) {  // B is about 7.52 km west of the origin
    over["start"] = {{"x_m", {-7520.0 + dx, -7520.0 + dx}}, {"y_m", {0.0, 0.0}}};
    targets.push_back(over);
  }
  for (const auto& t : j["targets"]) targets.push_back(t);
  j["targets"] = targets;
  return j;
}

TEST(CeresMlOverhead, TargetsOverARadarDoNotFailTheSolve) {
  const ScenarioSpec spec = parse_scenario(overhead_spec(), "overhead");
  for (std::uint64_t base : {1, 2}) {
    const Simulation sim = simulate(spec, derive_seed(base, 0, 0));
    const Problem problem(sim.dataset, spec.alignment);
    Budget budget;
    Rng rng(1);
    const Result r = MethodRegistry::instance().create("ceres-ml", nlohmann::json::object())->solve(problem, budget, rng);
    ASSERT_EQ(r.termination, Termination::kConverged) << "base seed " << base << ": " << r.message;
    ASSERT_TRUE(r.covariance.has_value()) << r.message;
    const auto truth = problem.layout().to_params(sim.biases);
    for (int p = 0; p < problem.num_parameters(); ++p) {
      const double z = (r.params[static_cast<std::size_t>(p)] - truth[static_cast<std::size_t>(p)]) /
                       std::sqrt((*r.covariance)(p, p));
      EXPECT_LE(std::abs(z), 5.0) << "base seed " << base << " "
                                  << problem.layout().parameters()[static_cast<std::size_t>(p)].name;
    }
  }
}

}  // namespace
