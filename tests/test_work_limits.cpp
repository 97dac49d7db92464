// Size refusals of the methods whose cost grows faster than the data with a large constant
// (methods/work_limit.hpp): beyond the limit of their option they throw an InputError naming the
// method and the option, before any evaluation; within it they solve as before.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "regbench/core/registry.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

const char* const kSearchMethods[] = {
    "paper-ga",       "paper-ga-tuned", "paper-ga+polish", "paper-objective-exact", "nlopt-crs2-lm",
    "nlopt-direct-l", "nlopt-esch",     "nlopt-isres",     "nlopt-mlsl-lds",        "pagmo-cmaes",
    "pagmo-de",       "pagmo-pso",      "pagmo-pso-gen",   "pagmo-sga"};

// Refused: the limit set just below budget × epochs; the message names method and option, and
// the refusal comes before the first evaluation.
TEST(WorkLimits, SearchMethodsRefuseBeyondMaxEpochEvaluations) {
  const Problem problem(synth::make_dataset(synth::conformance_spec()));
  Budget budget;
  budget.max_evaluations = 10000;
  const double work = 10000.0 * problem.num_epochs();
  for (const char* name : kSearchMethods) {
    auto m = MethodRegistry::instance().create(name, {{"max_epoch_evaluations", 0.5 * work}});
    Rng rng(1);
    const long before = problem.evaluations();
    try {
      m->solve(problem, budget, rng);
      ADD_FAILURE() << name << " did not refuse";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(name), std::string::npos) << what;
      EXPECT_NE(what.find("max_epoch_evaluations"), std::string::npos) << what;
    }
    EXPECT_EQ(problem.evaluations(), before) << name;
  }
}

// Within the limit (set a little above budget × epochs) the same methods run.
TEST(WorkLimits, SearchMethodsRunWithinTheLimit) {
  const Problem problem(synth::make_dataset(synth::conformance_spec()));
  Budget budget;
  budget.max_evaluations = 10000;
  const double work = 10000.0 * problem.num_epochs();
  for (const char* name : kSearchMethods) {
    auto m = MethodRegistry::instance().create(name, {{"max_epoch_evaluations", 1.01 * work}});
    Rng rng(1);
    const Result r = m->solve(problem, budget, rng);
    EXPECT_TRUE(is_ok(r.termination)) << name << ": " << r.message;
  }
}

// askf: plots × (state size)² against max_covariance_work, before any plot is filtered.
TEST(WorkLimits, AskfRefusesBeyondMaxCovarianceWork) {
  const Problem problem(synth::make_dataset(synth::conformance_spec()));
  const double n = 2.0 * problem.dimension() * 2 + problem.num_parameters();  // two targets
  const double work = static_cast<double>(problem.dataset().plots.size()) * n * n;
  Budget budget;
  Rng rng(1);
  const long before = problem.evaluations();
  try {
    MethodRegistry::instance().create("askf", {{"max_covariance_work", 0.99 * work}})->solve(problem, budget, rng);
    ADD_FAILURE() << "askf did not refuse";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("max_covariance_work"), std::string::npos) << e.what();
  }
  EXPECT_EQ(problem.evaluations(), before);
  const Result r = MethodRegistry::instance().create("askf", {{"max_covariance_work", 1.01 * work}})->solve(problem, budget, rng);
  EXPECT_TRUE(is_ok(r.termination)) << r.message;
}

}  // namespace
}  // namespace regbench
