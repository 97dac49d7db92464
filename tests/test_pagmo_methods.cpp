// The pagmo2 peers (pagmo-sga, pagmo-de, pagmo-cmaes, pagmo-pso): registered, on the paper-ga
// objective and budget, deterministic, with an anytime trace. The conformance suite stamps the
// general promises over them as over every method; these tests pin what is specific to them.
#include <gtest/gtest.h>

#include <cmath>

#include "regbench/core/regbench.hpp"
#include "support/synthetic.hpp"

using namespace regbench;

namespace {

const std::vector<std::string> kPagmo = {"pagmo-cmaes", "pagmo-de", "pagmo-pso", "pagmo-pso-gen", "pagmo-sga"};

const Problem& crossing() {
  static const Problem p(synth::make_dataset(synth::crossing_spec(0.0, 1)));
  return p;
}

Result run(const std::string& name, const Problem& p, long budget, int threads, unsigned long seed,
           const nlohmann::json& options = nlohmann::json::object()) {
  auto m = MethodRegistry::instance().create(name, options);
  Rng rng(seed);
  p.reset_evaluations();
  return m->solve(p, Budget{budget, threads}, rng);
}

class PagmoPeer : public ::testing::TestWithParam<std::string> {};

TEST_P(PagmoPeer, IsRegisteredWithDescriptionAndOptionsHelp) {
  const MethodInfo* info = MethodRegistry::instance().find(GetParam());
  ASSERT_NE(info, nullptr);
  EXPECT_FALSE(info->description.empty());
  EXPECT_NE(info->options_help.find("objective (paper)"), std::string::npos);
  EXPECT_EQ(MethodRegistry::instance().create(GetParam())->name(), GetParam());
}

TEST_P(PagmoPeer, RecoversTheNoiseFreeCrossingWithinItsStatedResolution) {
  const Problem& p = crossing();
  const Result r = run(GetParam(), p, 10000, 1, 2);
  const std::vector<double> truth = p.layout().to_params(synth::crossing_spec(0.0, 1).truth);
  const auto res = MethodRegistry::instance().create(GetParam())->stated_resolution(p);
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_LE(std::abs(r.params[k] - truth[k]), res[k])
        << p.layout().parameter(static_cast<int>(k)).name << " " << r.message;
  EXPECT_LE(r.evaluations, 10000);
  EXPECT_EQ(r.evaluations, p.evaluations());
}

TEST_P(PagmoPeer, SpendsAtMostPopulationTimesGenerationsPlusOne) {
  const Problem& p = crossing();
  // population 30 within 1,000 evaluations: 32 generations after the initial population = 990.
  const Result r = run(GetParam(), p, 1000, 1, 3, {{"population", 30}, {"objective", "paper"}});
  EXPECT_LE(r.evaluations, 990);
  if (GetParam() == "pagmo-sga" || GetParam() == "pagmo-pso") {
    EXPECT_EQ(r.evaluations, 990);
  }
  // Explicit generations are honoured (and capped by the budget).
  const Result g = run(GetParam(), p, 1000, 1, 3, {{"population", 10}, {"generations", 5}});
  EXPECT_LE(g.evaluations, 60);
  const Result capped = run(GetParam(), p, 100, 1, 3, {{"population", 10}, {"generations", 500}});
  EXPECT_LE(capped.evaluations, 100);
}

TEST_P(PagmoPeer, TinyBudgetsStayWithinBudgetAndBounds) {
  const Problem& p = crossing();
  for (long budget : {0L, 1L, 6L, 40L}) {
    const Result r = run(GetParam(), p, budget, 1, 4);
    EXPECT_LE(r.evaluations, budget) << budget;
    EXPECT_EQ(r.evaluations, p.evaluations());
    EXPECT_TRUE(p.layout().within_bounds(r.params, 1e-12)) << budget;
  }
}

TEST_P(PagmoPeer, SameSeedSameResultWithOneOrTwoThreadsAndAnotherSeedDiffers) {
  const Problem noisy(synth::make_dataset(synth::crossing_spec(1.0, 9)));
  const Result a = run(GetParam(), noisy, 2000, 1, 17);
  const Result b = run(GetParam(), noisy, 2000, 2, 17);
  const Result c = run(GetParam(), noisy, 2000, 1, 18);
  ASSERT_EQ(a.params.size(), b.params.size());
  for (std::size_t k = 0; k < a.params.size(); ++k) EXPECT_EQ(a.params[k], b.params[k]);
  EXPECT_EQ(a.evaluations, b.evaluations);
  EXPECT_EQ(a.objective, b.objective);
  EXPECT_NE(a.params, c.params);
}

TEST_P(PagmoPeer, TraceIsTheBestSoFarAndEndsAtTheAnswer) {
  const Problem& p = crossing();
  const Result r = run(GetParam(), p, 3000, 1, 5);
  ASSERT_GE(r.trace.size(), 3u);
  EXPECT_EQ(r.trace.front().evaluations, 1);
  for (std::size_t i = 1; i < r.trace.size(); ++i) {
    EXPECT_GT(r.trace[i].evaluations, r.trace[i - 1].evaluations);
    EXPECT_LE(r.trace[i].objective, r.trace[i - 1].objective);
  }
  EXPECT_EQ(r.trace.back().evaluations, r.evaluations);
  EXPECT_EQ(r.trace.back().params, r.params);
  // The reported objective is the paper's D̄ of the answer.
  const PaperObjective obj(p);
  EXPECT_NEAR(obj.mean_distance(r.params), r.objective, 1e-9 * (1.0 + r.objective));
}

TEST_P(PagmoPeer, LeastSquaresObjectiveIsTheReportedOne) {
  const Problem& p = crossing();
  const Result r = run(GetParam(), p, 2000, 1, 6, {{"objective", "ls"}});
  const PairwiseResiduals ls(p);
  EXPECT_NEAR(ls.sum_of_squares(r.params.data()), r.objective, 1e-9 * (1.0 + r.objective));
  // Better than the bounds' centre by orders of magnitude.
  const std::vector<double> c = p.layout().centre();
  EXPECT_LT(r.objective, 1e-2 * ls.sum_of_squares(c.data()));
}

TEST_P(PagmoPeer, RefusesBadOptions) {
  EXPECT_THROW(MethodRegistry::instance().create(GetParam(), {{"objective", "fitness"}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create(GetParam(), {{"population", -1}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create(GetParam(), {{"population", 2.5}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create(GetParam(), {{"seed", 1}}), InputError);
}

std::string peer_name(const ::testing::TestParamInfo<std::string>& param) {
  std::string s;
  for (char ch : param.param) s += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  return s;
}

INSTANTIATE_TEST_SUITE_P(Pagmo, PagmoPeer, ::testing::ValuesIn(kPagmo), peer_name);

// Termination follows what stopped the run: CMA-ES stops on its ftol/xtol tests well inside the
// budget on a noise-free problem (converged, fewer evaluations than planned); SGA and PSO have no
// convergence test (budget, all planned evaluations); a budget below the minimum population
// returns the bounds' centre (budget), never failed.
TEST(PagmoTermination, ConvergedOnlyWhereATestHeld) {
  const Problem& p = crossing();
  const Result c = run("pagmo-cmaes", p, 10000, 1, 4);
  EXPECT_EQ(c.termination, Termination::kConverged) << c.message;
  EXPECT_LT(c.evaluations, 10000);
  for (const char* name : {"pagmo-sga", "pagmo-pso"}) {
    const Result r = run(name, p, 10000, 1, 4);
    EXPECT_EQ(r.termination, Termination::kBudget) << name << ": " << r.message;
  }
  const Result tiny = run("pagmo-de", p, 5, 1, 4);
  EXPECT_EQ(tiny.termination, Termination::kBudget) << tiny.message;
  EXPECT_LE(tiny.evaluations, 1);  // the centre's objective, for the report
}

// CMA-ES's Eigen state is allocated inside libpagmo and freed by the destructor compiled here: run
// it several times in a row; the sanitizer build (scripts/test_sanitized.sh) turns
// an allocator mismatch into a report, the native build into a crash.
TEST(PagmoTermination, CmaesRunsRepeatedlyWithoutAllocatorClash) {
  const Problem& p = crossing();
  for (unsigned long seed = 1; seed <= 5; ++seed) {
    const Result r = run("pagmo-cmaes", p, 3000, 1, seed);
    EXPECT_EQ(r.params.size(), 4u);
  }
}

TEST(PagmoSpecificOptions, AreCheckedAgainstPagmosRanges) {
  auto& reg = MethodRegistry::instance();
  EXPECT_THROW(reg.create("pagmo-sga", {{"crossover", "two-point"}}), InputError);
  EXPECT_THROW(reg.create("pagmo-sga", {{"m", 1.5}}), InputError);
  EXPECT_THROW(reg.create("pagmo-de", {{"variant", 11}}), InputError);
  EXPECT_THROW(reg.create("pagmo-cmaes", {{"sigma0", 0.0}}), InputError);
  EXPECT_THROW(reg.create("pagmo-pso", {{"neighb_type", 5}}), InputError);
  EXPECT_NO_THROW(reg.create("pagmo-sga", {{"crossover", "sbx"}, {"mutation", "gaussian"},
                                           {"param_m", 0.1}, {"selection", "truncated"}}));
  EXPECT_NO_THROW(reg.create("pagmo-de", {{"variant", 7}, {"F", 0.5}, {"CR", 0.3}}));
}


std::string refused_field(const nlohmann::json& options) {
  try {
    MethodRegistry::instance().create("pagmo-sga", options);
  } catch (const InputError& e) {
    return e.field();
  }
  return "";
}

// What pagmo's SGA would throw inside evolve() (an odd population for sbx, a selection larger
// than the population) is an option error before the run; a budget that caps the population makes
// it one SGA evolves (even for sbx), or the bounds' centre below the smallest.
TEST(PagmoSpecificOptions, SgaPopulationsPagmoCannotEvolveAreRefusedOrAvoided) {
  EXPECT_EQ(refused_field({{"crossover", "sbx"}, {"population", 9}}), "pagmo-sga.population");
  EXPECT_EQ(refused_field({{"population", 4}, {"param_s", 5}}), "pagmo-sga.param_s");
  EXPECT_EQ(refused_field({{"param_s", 51}}), "pagmo-sga.param_s");  // the default population is 50
  EXPECT_EQ(refused_field({{"population", 4}, {"param_s", 4}, {"crossover", "sbx"}}), "");
  for (const long budget : {9L, 11L, 5L}) {
    const Result r = run("pagmo-sga", crossing(), budget, 1, 3, {{"crossover", "sbx"}});
    EXPECT_NE(r.termination, Termination::kFailed) << budget << ": " << r.message;
    EXPECT_LE(crossing().evaluations(), budget) << r.message;
  }
  const Result tiny = run("pagmo-sga", crossing(), 3, 1, 3, {{"param_s", 4}});
  EXPECT_NE(tiny.message.find("minimum population of 4"), std::string::npos) << tiny.message;
}

}  // namespace
