// Tests of the NLopt global-search adapter (methods/src/nlopt_global.cpp): noise-free recovery on the
// conformance problem within each algorithm's stated resolution, the evaluation budget (also with
// the polish and MLSL's local runs), the objective switch, the polish, determinism for a seed,
// non-interference of solves in parallel threads (NLopt's generator), and the co-located case.
#include <gtest/gtest.h>

#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>

#include "regbench/core/regbench.hpp"
#include "regbench/methods/search_resolution.hpp"
#include "support/accuracy_promises.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

const std::vector<std::string> kAlgorithms = {"nlopt-direct-l", "nlopt-crs2-lm", "nlopt-isres",
                                              "nlopt-esch", "nlopt-mlsl-lds"};

Result run(const std::string& name, const Problem& problem, long budget,
           const nlohmann::json& options = nlohmann::json::object(), unsigned long seed = 42,
           int threads = 1) {
  auto method = MethodRegistry::instance().create(name, options);
  Rng rng(seed);
  problem.reset_evaluations();
  return method->solve(problem, Budget{budget, threads}, rng);
}

const Problem& conformance() {
  static const Problem p(synth::make_dataset(synth::conformance_spec()));
  return p;
}

TEST(Nlopt, AllAlgorithmsAreRegisteredWithDescriptions) {
  for (const auto& name : kAlgorithms) {
    const MethodInfo* info = MethodRegistry::instance().find(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_FALSE(info->description.empty());
    EXPECT_NE(info->options_help.find("objective (paper)"), std::string::npos);
  }
}

class NloptAlgorithm : public ::testing::TestWithParam<std::string> {};

TEST_P(NloptAlgorithm, RecoversTheNoiseFreeConformanceProblemWithinItsStatedResolution) {
  // The conformance suite's check, with the errors printed (10,000 evaluations, objective
  // "paper"); the algorithms that promise no resolution print theirs and are skipped.
  const std::string name = GetParam();
  const Problem& p = conformance();
  const auto truth = p.layout().to_params(synth::conformance_spec().truth);
  const Result r = run(name, p, 10000);
  const auto method = MethodRegistry::instance().create(name);
  std::printf("%-16s |error| range %.3g %.3g m, azimuth %.3g %.3g deg; D=%.3g m, %ld evaluations\n",
              name.c_str(), std::abs(r.params[0] - truth[0]), std::abs(r.params[2] - truth[2]),
              std::abs(r.params[1] - truth[1]), std::abs(r.params[3] - truth[3]), r.objective,
              r.evaluations);
  EXPECT_LE(r.evaluations, 10000);
  if (const std::string why = test::unpromised(name, *method, p); !why.empty()) GTEST_SKIP() << name << ": " << why;
  const auto res = method->stated_resolution(p);
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_LE(std::abs(r.params[k] - truth[k]), res[k]) << name << " " << k << ": " << r.message;
}

INSTANTIATE_TEST_SUITE_P(Every, NloptAlgorithm, ::testing::ValuesIn(kAlgorithms),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string s = param_info.param;
                           for (char& ch : s)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return s;
                         });

TEST(Nlopt, PolishReachesTheExactSolversResolution) {
  const Problem& p = conformance();
  const auto truth = p.layout().to_params(synth::conformance_spec().truth);
  for (const auto& name : kAlgorithms) {
    const Result r = run(name, p, 4000, {{"polish", true}});
    const auto res = MethodRegistry::instance().create(name, {{"polish", true}})->stated_resolution(p);
    EXPECT_EQ(res, MethodRegistry::instance().create("ls-linear")->stated_resolution(p))
        << "the polished searcher promises the default";
    for (std::size_t k = 0; k < truth.size(); ++k)
      EXPECT_LE(std::abs(r.params[k] - truth[k]), res[k]) << name << " " << k << ": " << r.message;
    EXPECT_LE(r.evaluations, 4000) << name;
    EXPECT_NE(r.message.find("BOBYQA polish"), std::string::npos) << r.message;
    // The reported objective is the paper's D̄ at the polished point.
    const PaperObjective obj(p);
    EXPECT_DOUBLE_EQ(r.objective, obj.mean_distance(r.params)) << name;
  }
}

TEST(Nlopt, MlslLocalOptimiserOption) {
  const Problem& p = conformance();
  const auto truth = p.layout().to_params(synth::conformance_spec().truth);
  // Whatever the local optimiser, the search error stays below the statistical error of the same
  // data at the sensors' noise (the CRLB σ): the scale of regbench/methods/search_resolution.hpp.
  const auto scale = crlb_fraction_resolution(*MethodRegistry::instance().create("nlopt-mlsl-lds"), p, 1.0);
  for (const std::string local : {"bobyqa", "neldermead", "sbplx"}) {
    const Result r = run("nlopt-mlsl-lds", p, 5000, {{"local", local}});
    for (std::size_t k = 0; k < truth.size(); ++k)
      EXPECT_LE(std::abs(r.params[k] - truth[k]), scale[k]) << local << " " << k << ": " << r.message;
    EXPECT_LE(r.evaluations, 5000);
  }
}

TEST(Nlopt, RespectsSmallBudgetsAlsoWithPolishAndLocalRuns) {
  const Problem& p = conformance();
  for (const auto& name : kAlgorithms) {
    for (long budget : {1L, 5L, 37L, 150L}) {
      for (bool polish : {false, true}) {
        const Result r = run(name, p, budget, {{"polish", polish}});
        EXPECT_LE(p.evaluations(), budget) << name << " polish " << polish;
        EXPECT_EQ(r.evaluations, p.evaluations()) << name;
        EXPECT_TRUE(p.layout().within_bounds(r.params, 1e-12)) << name;
        EXPECT_FALSE(r.trace.empty()) << name;
        for (std::size_t t = 1; t < r.trace.size(); ++t) {
          EXPECT_GT(r.trace[t].evaluations, r.trace[t - 1].evaluations);
          if (!polish) {
            EXPECT_LE(r.trace[t].objective, r.trace[t - 1].objective) << "best so far";
          }
        }
      }
    }
  }
}

TEST(Nlopt, ObjectiveOptionSelectsTheObjective) {
  synth::SyntheticSpec spec = synth::crossing_spec(1.0, 4);
  const Problem p(synth::make_dataset(spec));
  const PaperObjective paper(p);
  const PairwiseResiduals ls(p);
  const MlResiduals ml(p);
  std::vector<std::vector<double>> answers;
  for (const std::string obj : {"paper", "ls", "ml"}) {
    const Result r = run("nlopt-crs2-lm", p, 1500, {{"objective", obj}});
    const double expected = obj == "paper" ? paper.mean_distance(r.params)
                            : obj == "ls"  ? ls.sum_of_squares(r.params.data())
                                           : ml.profile_sum_of_squares(r.params.data());
    EXPECT_DOUBLE_EQ(r.objective, expected) << obj;
    EXPECT_NE(r.message.find("objective '" + obj + "'"), std::string::npos) << r.message;
    answers.push_back(r.params);
  }
  EXPECT_NE(answers[0], answers[1]);
  EXPECT_NE(answers[1], answers[2]);
  EXPECT_THROW(MethodRegistry::instance().create("nlopt-esch", {{"objective", "fitness"}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("nlopt-esch", {{"local", "bobyqa"}}), InputError)
      << "only MLSL has a local optimiser";
  EXPECT_NO_THROW(MethodRegistry::instance().create("nlopt-mlsl-lds", {{"local", "neldermead"}}));
}

TEST(Nlopt, SameSeedSameResultOtherSeedOtherRun) {
  synth::SyntheticSpec spec = synth::conformance_spec();
  spec.noise_scale = 1.0;
  const Problem p(synth::make_dataset(spec));
  for (const auto& name : kAlgorithms) {
    const Result a = run(name, p, 800, nlohmann::json::object(), 5, 1);
    const Result b = run(name, p, 800, nlohmann::json::object(), 5, 2);
    EXPECT_EQ(a.params, b.params) << name;
    EXPECT_EQ(a.evaluations, b.evaluations) << name;
    if (name == "nlopt-crs2-lm" || name == "nlopt-isres" || name == "nlopt-esch") {
      const Result c = run(name, p, 800, nlohmann::json::object(), 6, 1);
      EXPECT_NE(a.params, c.params) << name << ": the seed reaches NLopt's generator";
    }
  }
}

TEST(Nlopt, ParallelSolvesDoNotShareNloptsGenerator) {
  // Two stochastic solves in two threads at the same time give what each gives alone: NLopt's
  // generator is per thread and seeded right before each optimisation.
  synth::SyntheticSpec spec = synth::conformance_spec();
  spec.noise_scale = 1.0;
  const Problem p1(synth::make_dataset(spec));
  const Problem p2(p1);
  const Result alone1 = run("nlopt-isres", p1, 3000, nlohmann::json::object(), 1);
  const Result alone2 = run("nlopt-crs2-lm", p2, 3000, nlohmann::json::object(), 2);
  for (int repeat = 0; repeat < 3; ++repeat) {
    Result t1, t2;
    std::thread a([&] { t1 = run("nlopt-isres", p1, 3000, nlohmann::json::object(), 1); });
    std::thread b([&] { t2 = run("nlopt-crs2-lm", p2, 3000, nlohmann::json::object(), 2); });
    a.join();
    b.join();
    EXPECT_EQ(t1.params, alone1.params);
    EXPECT_EQ(t2.params, alone2.params);
  }
}

TEST(Nlopt, CoLocatedRadarsReturnWithoutCrashing) {
  synth::SyntheticSpec spec = synth::crossing_spec(0.0, 1);
  spec.sensors[1].site.enu = spec.sensors[0].site.enu;
  const Problem p(synth::make_dataset(spec));
  const auto truth = p.layout().to_params(spec.truth);
  const Observability obs = analyse_observability(p, spec.truth);
  ASSERT_FALSE(obs.full_rank);
  const Eigen::MatrixXd& c = obs.crlb;  // the pseudo-inverse: exact on the observable subspace
  const double difference_sigma = std::sqrt(c(1, 1) + c(3, 3) - 2.0 * c(1, 3));
  ASSERT_TRUE(difference_sigma > 0.0 && difference_sigma < 0.1) << difference_sigma;
  for (const auto& name : kAlgorithms) {
    const Result r = run(name, p, 2000, {{"polish", true}});
    ASSERT_EQ(r.params.size(), 4u);
    for (double v : r.params) EXPECT_TRUE(std::isfinite(v)) << name;
    EXPECT_TRUE(p.layout().within_bounds(r.params, 1e-12)) << name;
    EXPECT_LE(r.evaluations, 2000);
    // The identifiable difference is found (the common mode is anywhere in its valley), within
    // the CRLB σ of that difference (the bound on the observable subspace, noise at the sensors' σ).
    EXPECT_NEAR(r.params[1] - r.params[3], truth[1] - truth[3], difference_sigma) << name << ": " << r.message;
  }
}


// paper-objective-exact is the reference of the objective/search split, so it must be the lowest
// D̄ any searcher finds on the same data: checked against independent searchers on a noisy 3-D
// two-radar problem (6 parameters, a weak common mode), and against a local probe of its answer
// (no coordinate step of 1e-6 of the bounds' width lowers D̄).
TEST(PaperObjectiveExact, IsTheLowestDAnySearcherFindsAndALocalMinimum) {
  synth::SyntheticSpec spec;
  spec.dimension = 3;
  spec.sensors = {synth::radar("A", {0, 0, 100}, 50.0, 0.02, 0.05), synth::radar("B", {100e3, 0, 300}, 50.0, 0.02, 0.05)};
  for (auto& sensor : spec.sensors) sensor.free[static_cast<int>(BiasComponent::kElevation)] = true;
  spec.truth.resize(2);
  spec.truth[0][BiasComponent::kRange] = 230.0;
  spec.truth[0][BiasComponent::kAzimuth] = 0.4;
  spec.truth[0][BiasComponent::kElevation] = 0.2;
  spec.truth[1][BiasComponent::kRange] = -180.0;
  spec.truth[1][BiasComponent::kAzimuth] = -0.7;
  spec.truth[1][BiasComponent::kElevation] = 0.25;
  spec.targets = {{{50e3, -80e3, 10000}, {0, 160, 0}}};
  spec.duration_s = 1000.0;
  spec.noise_scale = 1.0;
  spec.seed = 3;
  const Problem p(synth::make_dataset(spec));
  ASSERT_EQ(p.num_parameters(), 6);
  const Result exact = run("paper-objective-exact", p, 10000);
  EXPECT_NE(exact.termination, Termination::kFailed) << exact.message;
  EXPECT_LE(exact.evaluations, 10000);
  const PaperObjective obj(p);
  EXPECT_DOUBLE_EQ(obj.mean_distance(exact.params), exact.objective);
  for (const std::string other : {"nlopt-crs2-lm", "nlopt-mlsl-lds", "pagmo-cmaes", "pagmo-de", "paper-ga",
                                  "paper-ga-tuned"}) {
    const Result r = run(other, p, 10000);
    EXPECT_LE(exact.objective, r.objective * (1.0 + 1e-12)) << other << ": " << r.message;
  }
  const auto lo = p.layout().lower(), hi = p.layout().upper();
  for (std::size_t k = 0; k < exact.params.size(); ++k) {
    for (double sign : {-1.0, 1.0}) {
      std::vector<double> x = exact.params;
      x[k] += sign * 1e-6 * (hi[k] - lo[k]);
      p.layout().clamp(x);
      EXPECT_GE(obj.mean_distance(x), exact.objective * (1.0 - 1e-12)) << k << " " << sign;
    }
  }
}

}  // namespace
}  // namespace regbench
