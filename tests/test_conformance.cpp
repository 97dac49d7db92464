// The conformance suite: one set of promises stamped over every registered method (manif-style), so
// a method is tested the moment it is registered.
//   - noise-free recovery within the method's own stated resolution;
//   - the evaluation budget, counted on the Problem, is respected (large and small budgets);
//   - the answer lies within the bounds, also when the truth lies outside them;
//   - the same seed gives bit-identical results with 1 and 2 threads;
//   - Result::biases is the layout's decoding of Result::params.
#include <gtest/gtest.h>

#include <cmath>

#include "regbench/core/regbench.hpp"
#include "support/synthetic.hpp"

using namespace regbench;

namespace {

const Problem& conformance_problem() {
  static const Problem problem(synth::make_dataset(synth::conformance_spec()));
  return problem;
}

std::vector<double> conformance_truth() {
  return conformance_problem().layout().to_params(synth::conformance_spec().truth);
}

Result solve(const std::string& name, const Problem& problem, long budget, int threads,
             unsigned long seed) {
  auto method = MethodRegistry::instance().create(name);
  Rng rng(seed);
  problem.reset_evaluations();
  return method->solve(problem, Budget{budget, threads}, rng);
}

class Conformance : public ::testing::TestWithParam<std::string> {};

TEST_P(Conformance, RecoversTheNoiseFreeCaseWithinItsStatedResolution) {
  const Problem& p = conformance_problem();
  const Result r = solve(GetParam(), p, 10000, 1, 42);
  const std::vector<double> truth = conformance_truth();
  const std::vector<double> res = MethodRegistry::instance().create(GetParam())->stated_resolution(p);
  ASSERT_EQ(r.params.size(), truth.size());
  ASSERT_EQ(res.size(), truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_LE(std::abs(r.params[k] - truth[k]), res[k])
        << p.layout().parameter(static_cast<int>(k)).name << ": estimate " << r.params[k]
        << ", truth " << truth[k] << " (" << r.message << ")";
}

TEST_P(Conformance, RespectsTheEvaluationBudget) {
  const Problem& p = conformance_problem();
  for (long budget : {10000L, 200L}) {
    const Result r = solve(GetParam(), p, budget, 1, 7);
    EXPECT_LE(p.evaluations(), budget) << "counted on the problem";
    EXPECT_LE(r.evaluations, budget) << "reported";
    EXPECT_EQ(r.evaluations, p.evaluations()) << "the reported count is the counted one";
  }
}

TEST_P(Conformance, StaysWithinTheBounds) {
  const Problem& p = conformance_problem();
  const Result r = solve(GetParam(), p, 10000, 1, 3);
  EXPECT_TRUE(p.layout().within_bounds(r.params, 1e-9));
  for (double v : r.params) EXPECT_TRUE(std::isfinite(v));
  // Bounds that exclude the truth (B's range offset is 180 m): the answer must still respect them.
  synth::SyntheticSpec spec = synth::conformance_spec();
  spec.sensors[1].bounds[static_cast<int>(BiasComponent::kRange)] = {-100.0, 100.0};
  const Problem narrow(synth::make_dataset(spec));
  const Result rn = solve(GetParam(), narrow, 10000, 1, 3);
  EXPECT_TRUE(narrow.layout().within_bounds(rn.params, 1e-9))
      << "B.range = " << rn.params[narrow.layout().index_of(1, BiasComponent::kRange)];
}

TEST_P(Conformance, IsBitIdenticalForTheSameSeedWithOneAndTwoThreads) {
  const Problem& p = conformance_problem();
  synth::SyntheticSpec spec = synth::conformance_spec();
  spec.noise_scale = 1.0;  // with noise, so that the answer is not just the truth
  const Problem noisy(synth::make_dataset(spec));
  for (const Problem* prob : {&p, &noisy}) {
    const Result a = solve(GetParam(), *prob, 3000, 1, 11);
    const Result b = solve(GetParam(), *prob, 3000, 2, 11);
    ASSERT_EQ(a.params.size(), b.params.size());
    for (std::size_t k = 0; k < a.params.size(); ++k) EXPECT_EQ(a.params[k], b.params[k]) << k;
    EXPECT_EQ(a.evaluations, b.evaluations);
  }
}

TEST_P(Conformance, ReportsBiasesAsTheLayoutDecodingOfItsParameters) {
  const Problem& p = conformance_problem();
  const Result r = solve(GetParam(), p, 2000, 1, 5);
  const Biases decoded = p.layout().to_biases(r.params);
  ASSERT_EQ(r.biases.size(), decoded.size());
  for (std::size_t i = 0; i < decoded.size(); ++i)
    for (BiasComponent c : kAllBiasComponents) EXPECT_EQ(r.biases[i][c], decoded[i][c]);
  // The reference sensor (REF) is held at zero.
  for (BiasComponent c : kAllBiasComponents) EXPECT_EQ(r.biases[0][c], 0.0);
  EXPECT_GE(r.seconds, 0.0);
  if (r.covariance) {
    EXPECT_EQ(r.covariance->rows(), p.num_parameters());
    EXPECT_EQ(r.covariance->cols(), p.num_parameters());
  }
}

std::string test_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string s;
  for (char c : info.param) s += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return s;
}

}  // namespace

INSTANTIATE_TEST_SUITE_P(AllRegisteredMethods, Conformance,
                         ::testing::ValuesIn(MethodRegistry::instance().names()), test_name);

TEST(Registry, ListsMethodsAndRefusesUnknownNamesAndOptions) {
  EXPECT_FALSE(MethodRegistry::instance().names().empty());
  try {
    MethodRegistry::instance().create("no-such-method");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown method 'no-such-method'"), std::string::npos);
  }
  for (const auto& name : MethodRegistry::instance().names()) {
    EXPECT_THROW(MethodRegistry::instance().create(name, {{"no_such_option", 1}}), InputError) << name;
    EXPECT_FALSE(MethodRegistry::instance().find(name)->description.empty()) << name;
  }
}
