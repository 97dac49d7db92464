// ceres-ml's projected form (variable projection: Ceres sees the bias blocks only, every epoch's
// target is solved inside the cost) against its joint form (a target block per epoch, Schur
// elimination). Both minimise the same objective, so on the same problem they must return the
// same estimate and the same covariance (the bias-marginal covariance of the joint problem is the
// inverse of the Schur complement) to within the solvers' tolerances, which the test sets tight:
// a function tolerance of 1e-14 leaves the estimate within √(2·1e-14·cost) ≈ 1e-5 σ of the
// minimum, so 1e-3 σ (σ from the core's bound, not from the method) cannot be met by a different
// minimum. Cases: asynchronous 3-D scans with three radars, a robust loss with outliers, a free
// range gain and clock offset (the velocity model and its refit).
//
// A sensor with no plots in the aligned window: only its own σ are unknown (NaN rows and columns
// of the covariance); the others' equal those of the problem without it (it adds no information),
// in both forms and with `covariance: full`. A reference sensor without plots changes nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regbench/core/covariance.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/registry.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

Result solve(const Problem& p, nlohmann::json options) {
  options["function_tolerance"] = 1e-14;
  options["parameter_tolerance"] = 1e-14;
  options["max_iterations"] = 500;
  auto m = MethodRegistry::instance().create("ceres-ml", options);
  Rng rng(1);
  Budget budget;
  budget.max_evaluations = 100000;
  return m->solve(p, budget, rng);
}

// Three radars in 3-D, asynchronous 5 / 8 / 10 s scans, two targets at altitude.
synth::SyntheticSpec three_radars_3d(unsigned long seed) {
  synth::SyntheticSpec s;
  s.dimension = 3;
  s.sensors = {synth::radar("A", {0, 0, 0}, 50.0, 0.05, 0.05), synth::radar("B", {90e3, 10e3, 50}, 60.0, 0.06, 0.06),
               synth::radar("C", {30e3, 95e3, 120}, 40.0, 0.04, 0.05)};
  s.truth.resize(3);
  const double range[3] = {250.0, -180.0, 120.0}, az[3] = {0.4, -0.3, 0.2}, el[3] = {0.2, -0.1, 0.15};
  for (int i = 0; i < 3; ++i) {
    s.sensors[i].free[static_cast<int>(BiasComponent::kElevation)] = true;
    s.truth[i][BiasComponent::kRange] = range[i];
    s.truth[i][BiasComponent::kAzimuth] = az[i];
    s.truth[i][BiasComponent::kElevation] = el[i];
  }
  s.targets = {{{40e3, -70e3, 9000}, {0, 220, 0}}, {{-60e3, 40e3, 7000}, {230, 10, 0}}};
  s.period_s = {5.0, 8.0, 10.0};
  s.phase_s = {0.0, 3.0, 1.0};
  s.duration_s = 600.0;
  s.noise_scale = 1.0;
  s.seed = seed;
  return s;
}

// The bound's σ per parameter (the core's observability analysis at the truth).
std::vector<double> bound_sigma(const Problem& p, const synth::SyntheticSpec& spec) {
  const Observability obs = analyse_observability(p, spec.truth);
  EXPECT_TRUE(obs.full_rank);
  return obs.crlb_sigma;
}

void expect_same_answer(const Problem& p, const std::vector<double>& sigma, const nlohmann::json& options) {
  nlohmann::json joint = options;
  joint["form"] = "joint";
  const Result a = solve(p, options), b = solve(p, joint);
  ASSERT_TRUE(is_ok(a.termination)) << a.message;
  ASSERT_TRUE(is_ok(b.termination)) << b.message;
  const int P = p.num_parameters();
  for (int k = 0; k < P; ++k)
    EXPECT_NEAR(a.params[k], b.params[k], 1e-3 * sigma[k]) << p.layout().parameter(k).name << "\n" << a.message
                                                           << "\n" << b.message;
  EXPECT_NEAR(a.objective, b.objective, 1e-9 * b.objective);
  ASSERT_TRUE(a.covariance.has_value()) << a.message;
  ASSERT_TRUE(b.covariance.has_value()) << b.message;
  for (int r = 0; r < P; ++r)
    for (int c = 0; c < P; ++c) {
      const double scale = std::sqrt((*b.covariance)(r, r) * (*b.covariance)(c, c));
      EXPECT_NEAR((*a.covariance)(r, c), (*b.covariance)(r, c), 1e-4 * scale) << r << "," << c;
    }
}

TEST(CeresMlProjected, SameAnswerAsJointOnAsynchronous3DThreeRadars) {
  for (unsigned long seed : {3ul, 4ul}) {
    const synth::SyntheticSpec spec = three_radars_3d(seed);
    const Problem p(synth::make_dataset(spec));
    expect_same_answer(p, bound_sigma(p, spec), nlohmann::json::object());
  }
}

// Huber's loss is convex: with gross errors the minimum is unique and both forms must find it.
// Cauchy's is not: with gross errors the objective has several local minima (an epoch's target
// can fit or reject an outlier), and the two forms' different paths may end in different ones
// (seen: 0.5 apart in an objective of 1,601), so Cauchy is compared on clean data only.
TEST(CeresMlProjected, SameAnswerAsJointWithARobustLoss) {
  const synth::SyntheticSpec spec = three_radars_3d(5);
  Dataset d = synth::make_dataset(spec);
  const Problem clean(d);
  const std::vector<double> sigma = bound_sigma(clean, spec);
  expect_same_answer(clean, sigma, {{"loss", "cauchy"}});
  for (std::size_t j = 0; j < d.plots.size(); j += 37) d.plots[j].range_m += 2000.0;  // gross errors
  const Problem outliers(d);
  expect_same_answer(outliers, sigma, {{"loss", "huber"}});
}

TEST(CeresMlProjected, SameAnswerAsJointWithGainAndClockFree) {
  const synth::SyntheticSpec spec = synth::gain_clock_crossing_spec(21);
  const Problem p(synth::make_dataset(spec));
  expect_same_answer(p, bound_sigma(p, spec), nlohmann::json::object());
}

// ---------------------------------------------------------------------------------------------
// A sensor without plots.

// The crossing pair with a third radar C whose plots are dropped (kept: false) or moved out of
// the others' time span (so it has plots but no aligned epoch).
enum class Missing { kNoPlots, kNoAlignedEpoch };

Dataset with_silent_third(Missing how, bool third_is_reference) {
  synth::SyntheticSpec spec = synth::crossing_spec(1.0, 9);
  spec.period_s = {5.0, 8.0, 10.0};
  spec.phase_s = {0.0, 3.0, 0.0};
  spec.sensors.push_back(synth::radar("C", {20e3, 80e3, 0}));  // 30 km off the track
  spec.sensors[2].reference = third_is_reference;
  spec.truth.resize(3);
  Dataset d = synth::make_dataset(spec);
  std::vector<Plot> kept;
  for (Plot pl : d.plots) {
    if (pl.sensor == 2 && how == Missing::kNoPlots) continue;
    if (pl.sensor == 2) pl.time_s += 1e5;
    kept.push_back(pl);
  }
  d.plots = kept;
  return d;
}

Dataset without_third(const Dataset& d) {
  Dataset two = d;
  two.sensors.pop_back();
  std::vector<Plot> kept;
  for (const Plot& pl : d.plots)
    if (pl.sensor != 2) kept.push_back(pl);
  two.plots = kept;
  return two;
}

class SilentSensor : public ::testing::TestWithParam<std::tuple<Missing, nlohmann::json>> {};

TEST_P(SilentSensor, OnlyItsOwnSigmaIsUnknown) {
  const auto& [how, options] = GetParam();
  const Dataset d = with_silent_third(how, false);
  const Problem three(d), two(without_third(d));
  const Result r3 = solve(three, options), r2 = solve(two, options);
  ASSERT_TRUE(is_ok(r3.termination)) << r3.message;
  ASSERT_TRUE(r3.covariance.has_value()) << r3.message;
  ASSERT_TRUE(r2.covariance.has_value()) << r2.message;
  EXPECT_NE(r3.message.find("sigma unknown for C"), std::string::npos) << r3.message;
  const BiasLayout& l3 = three.layout();
  const BiasLayout& l2 = two.layout();
  for (int a = 0; a < l3.size(); ++a)
    for (int b = 0; b < l3.size(); ++b) {
      const double v = (*r3.covariance)(a, b);
      if (l3.parameter(a).sensor == 2 || l3.parameter(b).sensor == 2) {
        EXPECT_TRUE(std::isnan(v)) << a << "," << b << ": " << v;
        continue;
      }
      const int a2 = l2.index_of(l3.parameter(a).sensor, l3.parameter(a).component);
      const int b2 = l2.index_of(l3.parameter(b).sensor, l3.parameter(b).component);
      const double ref = (*r2.covariance)(a2, b2);
      const double scale = std::sqrt((*r2.covariance)(a2, a2) * (*r2.covariance)(b2, b2));
      EXPECT_NEAR(v, ref, 1e-6 * scale) << a << "," << b;
    }
  EXPECT_TRUE(covariance_usable(*r3.covariance));
  const std::vector<double> sd = covariance_sigmas(*r3.covariance);
  for (int a = 0; a < l3.size(); ++a)
    EXPECT_EQ(std::isnan(sd[a]), l3.parameter(a).sensor == 2) << l3.parameter(a).name;
}

INSTANTIATE_TEST_SUITE_P(
    Forms, SilentSensor,
    ::testing::Combine(::testing::Values(Missing::kNoPlots, Missing::kNoAlignedEpoch),
                       ::testing::Values(nlohmann::json::object(), nlohmann::json{{"form", "joint"}},
                                         nlohmann::json{{"form", "joint"}, {"covariance", "full"}})));

TEST(CeresMlProjected, AReferenceWithoutPlotsChangesNothing) {
  const Dataset d = with_silent_third(Missing::kNoPlots, true);
  const Problem three(d), two(without_third(d));
  ASSERT_EQ(three.num_parameters(), two.num_parameters());
  const Result r3 = solve(three, nlohmann::json::object()), r2 = solve(two, nlohmann::json::object());
  ASSERT_TRUE(r3.covariance.has_value()) << r3.message;
  ASSERT_TRUE(r3.covariance->allFinite());
  EXPECT_EQ(r3.message.find("sigma unknown"), std::string::npos) << r3.message;
  for (int k = 0; k < two.num_parameters(); ++k) {
    EXPECT_NEAR(r3.params[k], r2.params[k], 1e-6 * std::sqrt((*r2.covariance)(k, k)));
    EXPECT_NEAR((*r3.covariance)(k, k), (*r2.covariance)(k, k), 1e-6 * (*r2.covariance)(k, k));
  }
}

TEST(CeresMlProjected, JointOnlyOptionsNeedTheJointForm) {
  EXPECT_THROW(MethodRegistry::instance().create("ceres-ml", {{"linear_solver", "sparse_schur"}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("ceres-ml", {{"covariance", "full"}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("ceres-ml", {{"form", "sideways"}}), InputError);
  EXPECT_NO_THROW(MethodRegistry::instance().create(
      "ceres-ml", {{"form", "joint"}, {"linear_solver", "sparse_schur"}, {"covariance", "full"}}));
}

}  // namespace
}  // namespace regbench
