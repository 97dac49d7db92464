// The conformance suite: one set of promises stamped over every registered method (manif-style), so
// a method is tested the moment it is registered.
//   - noise-free recovery within the method's own stated resolution, on the conformance problem
//     and on a second problem no stated resolution was measured on (3-D, asynchronous scans);
//     a method that promises no accuracy on a problem (tests/support/accuracy_promises.hpp) is
//     skipped there with the reason;
//   - termination: one of the five, and neither failed nor rank-deficient on well-posed problems;
//   - the evaluation budget, counted on the Problem, is respected (large and small budgets), or
//     options that cannot keep to it are refused with an InputError naming the budget;
//   - the answer lies within the bounds, also when the truth lies outside them;
//   - the same seed gives the same result; the methods that evaluate in parallel
//     (kParallelMethods) give bit-identical results with 1, 2 and 3 threads;
//   - Result::biases is the layout's decoding of Result::params;
//   - altitude-aided radars (range, azimuth, height; 3-D WGS-84, asynchronous, gain and clock
//     free): noise-free within one raw-plot-bound σ, noisy within six (the bound, not the method).
#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>

#include "regbench/core/option_help.hpp"
#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/core/regbench.hpp"
#include "support/accuracy_promises.hpp"
#include "support/synthetic.hpp"

using namespace regbench;

namespace {

// The methods that evaluate their population on Budget::threads threads (docs/methods.md §1):
// the paper's GA in its three forms and pagmo's generational PSO (pso_gen, the one pagmo
// algorithm here that takes a batch evaluator). The others evaluate serially: NLopt's algorithms
// call the objective one point at a time, pagmo's sga, de, cmaes and pso evaluate inside libpagmo's
// evolve(), paper-objective-exact runs its local searches one after another, and the
// least-squares, closed-form and filter methods are sequential by nature.
const std::set<std::string> kParallelMethods = {"paper-ga", "paper-ga-tuned", "paper-ga+polish",
                                                 "pagmo-pso-gen"};

const Problem& conformance_problem() {
  static const Problem problem(synth::make_dataset(synth::conformance_spec()));
  return problem;
}

std::vector<double> conformance_truth() {
  return conformance_problem().layout().to_params(synth::conformance_spec().truth);
}

// A second well-posed problem that no stated resolution was measured on: 3-D, a reference and two
// biased radars with range, azimuth and elevation free, asynchronous scans (10, 7 and 13 s), two
// targets climbing across the network.
synth::SyntheticSpec second_spec(double noise_scale) {
  synth::SyntheticSpec s;
  s.dimension = 3;
  s.sensors = {synth::radar("REF", {0, 0, 50}, 30.0, 0.05, 0.05), synth::radar("B", {70e3, -20e3, 300}),
               synth::radar("C", {20e3, 80e3, 150})};
  s.sensors[0].reference = true;
  for (int i : {1, 2}) s.sensors[static_cast<std::size_t>(i)].free[static_cast<int>(BiasComponent::kElevation)] = true;
  s.truth.resize(3);
  s.truth[1][BiasComponent::kRange] = -137.0;
  s.truth[1][BiasComponent::kAzimuth] = 0.83;
  s.truth[1][BiasComponent::kElevation] = 0.21;
  s.truth[2][BiasComponent::kRange] = 312.5;
  s.truth[2][BiasComponent::kAzimuth] = -0.37;
  s.truth[2][BiasComponent::kElevation] = -0.16;
  s.targets = {{{30e3, -70e3, 8000}, {20, 210, 5}}, {{-60e3, 30e3, 10000}, {220, 10, -4}}};
  s.period_s = {10.0, 7.0, 13.0};
  s.phase_s = {0.0, 2.5, 5.0};
  s.duration_s = 650.0;
  s.noise_scale = noise_scale;
  return s;
}

const Problem& second_problem() {
  static const Problem problem(synth::make_dataset(second_spec(0.0)));
  return problem;
}

// Altitude-aided radars: 3-D WGS-84, three SSR / Mode S radars measuring slant range, azimuth and
// the target's height (range_azimuth_height; the first declared a reference), asynchronous scans
// (4.7, 6 and 8 s), B's range gain and C's clock offset free besides range and azimuth. The plots'
// heights are the targets' exact geodetic heights (GeographicLib), so the sphere model's error is
// in the data.
Sensor ssr(const std::string& id, Geodetic site) {
  Sensor s;
  s.id = id;
  s.site.geodetic = site;
  s.measurement = MeasurementKind::kSlantRangeAzimuthHeight;
  s.sigma.range_m = 40.0;
  s.sigma.azimuth_deg = 0.05;
  s.sigma.height_m = 25.0;
  return s;
}

synth::SyntheticSpec altitude_spec(double noise_scale, unsigned long seed = 1) {
  synth::SyntheticSpec s;
  s.dimension = 3;
  s.frame = FrameKind::kWgs84;
  s.sensors = {ssr("REF", {40.40, -3.70, 700}), ssr("B", {40.95, -2.95, 300}), ssr("C", {39.85, -2.75, 900})};
  s.sensors[0].reference = true;
  s.sensors[1].free[static_cast<int>(BiasComponent::kRangeGain)] = true;
  s.sensors[2].free[static_cast<int>(BiasComponent::kTime)] = true;
  s.truth.resize(3);
  s.truth[1][BiasComponent::kRange] = 210.0;
  s.truth[1][BiasComponent::kAzimuth] = 0.42;
  s.truth[1][BiasComponent::kRangeGain] = 2e-4;
  s.truth[2][BiasComponent::kRange] = -160.0;
  s.truth[2][BiasComponent::kAzimuth] = -0.31;
  s.truth[2][BiasComponent::kTime] = 0.6;
  s.targets = {{{30e3, -60e3, 9500}, {40, 220, 2}},
               {{-40e3, 50e3, 11000}, {210, -30, 0}},
               {{90e3, 60e3, 8000}, {-180, -150, -3}}};
  s.period_s = {4.7, 6.0, 8.0};
  s.phase_s = {0.0, 1.9, 4.3};
  s.duration_s = 600.0;
  s.noise_scale = noise_scale;
  s.seed = seed;
  return s;
}

const Problem& altitude_problem() {
  static const Problem problem(synth::make_dataset(altitude_spec(0.0)));
  return problem;
}

// σ of every free parameter by the raw-plot bound (raw_plot_bound.hpp) at the truth, the targets'
// straight lines as trajectories (exactly the synthetic motion): what the noise of one trial allows.
std::vector<double> altitude_bound_sigmas() {
  const synth::SyntheticSpec spec = altitude_spec(1.0);
  const Dataset d = synth::make_dataset(spec);
  const BiasLayout layout(d.sensors);
  std::vector<TargetTrajectory> cv;
  for (std::size_t t = 0; t < spec.targets.size(); ++t) {
    TargetTrajectory tr;
    tr.target = static_cast<int>(t);
    tr.model = TrajectoryModel::constant_velocity(3, 0.0);
    for (const Vec3* q : {&spec.targets[t].start, &spec.targets[t].velocity})
      for (int k = 0; k < 3; ++k) tr.params.push_back((*q)[k]);
    cv.push_back(tr);
  }
  const Eigen::MatrixXd J = raw_plot_information(d, d.placements(), layout, spec.truth, cv);
  const Eigen::MatrixXd C = J.inverse();
  std::vector<double> s;
  for (int k = 0; k < layout.size(); ++k) s.push_back(std::sqrt(C(k, k)));
  return s;
}

Result solve(const std::string& name, const Problem& problem, long budget, int threads,
             unsigned long seed) {
  auto method = MethodRegistry::instance().create(name);
  Rng rng(seed);
  problem.reset_evaluations();
  return method->solve(problem, Budget{budget, threads}, rng);
}

void expect_recovery(const std::string& name, const Problem& p, const std::vector<double>& truth) {
  const auto method = MethodRegistry::instance().create(name);
  if (const std::string why = test::unpromised(name, *method, p); !why.empty()) GTEST_SKIP() << name << ": " << why;
  const Result r = solve(name, p, 10000, 1, 42);
  const std::vector<double> res = method->stated_resolution(p);
  ASSERT_EQ(r.params.size(), truth.size());
  ASSERT_EQ(res.size(), truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_LE(std::abs(r.params[k] - truth[k]), res[k])
        << p.layout().parameter(static_cast<int>(k)).name << ": estimate " << r.params[k]
        << ", truth " << truth[k] << " (" << r.message << ")";
}

class Conformance : public ::testing::TestWithParam<std::string> {};

TEST_P(Conformance, RecoversTheNoiseFreeCaseWithinItsStatedResolution) {
  expect_recovery(GetParam(), conformance_problem(), conformance_truth());
}

TEST_P(Conformance, RecoversASecondNoiseFree3DAsynchronousProblemWithinItsStatedResolution) {
  expect_recovery(GetParam(), second_problem(), second_problem().layout().to_params(second_spec(0.0).truth));
}

// Noise-free, the estimate's error is the model's own (the sphere against the ellipsoid, the
// splines' interpolation): it must stay below one bound σ of the noisy problem (+ the method's
// stated resolution, its quantum). With noise (two seeds), within kAltitudeSigmas bound σ + the
// resolution: the CRLB is what an efficient estimator reaches; the methods on aligned points are
// less efficient, and kAltitudeSigmas = 6 leaves a 3× efficiency loss a 2σ margin, while a σ_h
// ignored or a height read as an elevation moves the estimates by hundreds of σ. The budget is
// 30,000 evaluations: with the range gain free, MLSL's local runs need more than 10,000 to reach
// the resolution it promises here (checked: it does with 30,000).
constexpr double kAltitudeSigmas = 6.0;
constexpr long kAltitudeBudget = 30000;

TEST_P(Conformance, EstimatesAltitudeAidedRadarsWithinBoundSigmas) {
  const Problem& p = altitude_problem();
  const auto method = MethodRegistry::instance().create(GetParam());
  // The tolerance adds the stated resolution: without a promise it would be the bounds' width.
  if (const std::string why = test::unpromised(GetParam(), *method, p); !why.empty())
    GTEST_SKIP() << GetParam() << ": " << why;
  static const std::vector<double> sigma = altitude_bound_sigmas();
  const std::vector<double> truth = p.layout().to_params(altitude_spec(0.0).truth);
  const std::vector<double> res = method->stated_resolution(p);
  ASSERT_EQ(sigma.size(), truth.size());
  const Result r = solve(GetParam(), p, kAltitudeBudget, 1, 42);
  ASSERT_EQ(r.params.size(), truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k)
    EXPECT_LE(std::abs(r.params[k] - truth[k]), sigma[k] + res[k])
        << "noise-free, " << p.layout().parameter(static_cast<int>(k)).name << ": estimate " << r.params[k]
        << ", truth " << truth[k] << ", bound sigma " << sigma[k] << " (" << r.message << ")";
  for (unsigned long seed : {11UL, 12UL}) {
    const Problem noisy(synth::make_dataset(altitude_spec(1.0, seed)));
    const Result rn = solve(GetParam(), noisy, kAltitudeBudget, 1, 42);
    EXPECT_NE(rn.termination, Termination::kFailed) << rn.message;
    for (std::size_t k = 0; k < truth.size(); ++k)
      EXPECT_LE(std::abs(rn.params[k] - truth[k]), kAltitudeSigmas * sigma[k] + res[k])
          << "seed " << seed << ", " << noisy.layout().parameter(static_cast<int>(k)).name << ": estimate "
          << rn.params[k] << ", truth " << truth[k] << ", bound sigma " << sigma[k] << " (" << rn.message << ")";
  }
}

TEST_P(Conformance, TerminatesWithOneOfTheFiveAndNotFailedOnWellPosedProblems) {
  const std::set<std::string> five = {"converged", "budget", "stalled", "rank_deficient", "failed"};
  const Problem noisy(synth::make_dataset(second_spec(1.0)));
  for (const Problem* p : {&conformance_problem(), &second_problem(), &noisy}) {
    const Result r = solve(GetParam(), *p, 10000, 1, 13);
    EXPECT_EQ(five.count(termination_name(r.termination)), 1u) << static_cast<int>(r.termination);
    EXPECT_NE(r.termination, Termination::kFailed) << r.message;
    EXPECT_NE(r.termination, Termination::kRankDeficient) << "full rank: " << r.message;
  }
}

TEST_P(Conformance, RespectsTheEvaluationBudget) {
  const Problem& p = conformance_problem();
  for (long budget : {10000L, 200L}) {
    try {
      const Result r = solve(GetParam(), p, budget, 1, 7);
      EXPECT_LE(p.evaluations(), budget) << "counted on the problem";
      EXPECT_LE(r.evaluations, budget) << "reported";
      EXPECT_EQ(r.evaluations, p.evaluations()) << "the reported count is the counted one";
    } catch (const InputError& e) {
      // Refusing options that need more than the budget is allowed, with the budget named and
      // nothing evaluated; refusing the default budget is not.
      EXPECT_NE(budget, 10000L) << e.what();
      EXPECT_NE(std::string(e.what()).find(std::to_string(budget)), std::string::npos) << e.what();
      EXPECT_EQ(p.evaluations(), 0);
    }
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

TEST_P(Conformance, IsDeterministicForTheSameSeed) {
  synth::SyntheticSpec spec = synth::conformance_spec();
  spec.noise_scale = 1.0;  // with noise, so that the answer is not just the truth
  const Problem noisy(synth::make_dataset(spec));
  const Result a = solve(GetParam(), noisy, 10000, 1, 11);
  const Result b = solve(GetParam(), noisy, 10000, 1, 11);
  EXPECT_EQ(a.params, b.params);
  EXPECT_EQ(a.evaluations, b.evaluations);
}

class ParallelConformance : public ::testing::TestWithParam<std::string> {};

TEST_P(ParallelConformance, IsBitIdenticalForTheSameSeedWithOneTwoAndThreeThreads) {
  ASSERT_NE(MethodRegistry::instance().find(GetParam()), nullptr) << "listed but not registered";
  const Problem noisy(synth::make_dataset(second_spec(1.0)));
  for (const Problem* prob : {&conformance_problem(), &noisy}) {
    const Result a = solve(GetParam(), *prob, 10000, 1, 11);
    for (int threads : {2, 3}) {
      const Result b = solve(GetParam(), *prob, 10000, threads, 11);
      EXPECT_EQ(a.params, b.params) << threads;
      EXPECT_EQ(a.objective, b.objective) << threads;
      EXPECT_EQ(a.evaluations, b.evaluations) << threads;
    }
  }
}

TEST_P(Conformance, ReportsBiasesAsTheLayoutDecodingOfItsParameters) {
  const Problem& p = conformance_problem();
  const Result r = solve(GetParam(), p, 10000, 1, 5);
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
INSTANTIATE_TEST_SUITE_P(ParallelMethods, ParallelConformance,
                         ::testing::ValuesIn(std::vector<std::string>(kParallelMethods.begin(),
                                                                      kParallelMethods.end())),
                         test_name);

TEST(AccuracyPromises, ListOnlyRegisteredMethods) {
  for (const test::NoAccuracyPromise& n : test::no_accuracy_promises()) {
    EXPECT_NE(MethodRegistry::instance().find(n.method), nullptr) << n.method << " is listed but not registered";
    EXPECT_FALSE(n.reason.empty()) << n.method;
  }
}

// The help's defaults (option_help.hpp): the shortest form that reads back to the same double,
// exponents unpadded; the word of a value from the table the reader uses.
TEST(Registry, HelpPrintsEachDefaultAsTheValueItReadsBackTo) {
  EXPECT_EQ(format_default(20.0), "20");
  EXPECT_EQ(format_default(0.7298), "0.7298");
  EXPECT_EQ(format_default(1e-6), "1e-6");
  EXPECT_EQ(format_default(2e8), "2e8");
  EXPECT_EQ(format_default(0.0), "0");
  for (double v : {0.1, 1.0 / 3.0, 2.05, 1e-12, 6.02214076e23, -4.5e-300, 1e300})
    EXPECT_EQ(std::strtod(format_default(v).c_str(), nullptr), v) << format_default(v);
  EXPECT_EQ(option_line("gate", 3.5, "level"), "gate (3.5): level");
  EXPECT_EQ(option_line("whiten", false, "GLS"), "whiten (false): GLS");
  EXPECT_EQ(help_lines({"a (1): x", "b (2): y"}), "a (1): x\nb (2): y");
  const std::vector<std::pair<std::string, int>> words = {{"one", 1}, {"two", 2}};
  EXPECT_EQ(word_for(words, 2), "two");
  // A default the help prints is the one the reader falls back on: both come from the struct.
  const MethodInfo* median = MethodRegistry::instance().find("median");
  ASSERT_NE(median, nullptr);
  EXPECT_NE(median->options_help.find("gate (3.5)"), std::string::npos) << median->options_help;
}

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
