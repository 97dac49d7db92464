// Tests of the Ceres methods `ceres-ls` and `ceres-ml` (methods/src/ceres_ls.cpp, ceres_ml.cpp):
// noise-free recovery, statistical efficiency of the ML estimate against the CRLB and the
// consistency of its reported covariance, the co-located (rank-deficient) case, the evaluation
// budget, bounds, robust losses and option errors.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "regbench/core/error.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/methods/ceres_common.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

Result run(const std::string& method, const Problem& problem, const nlohmann::json& options = {},
           long max_evaluations = 10000, int threads = 1) {
  auto m = MethodRegistry::instance().create(method, options.is_null() ? nlohmann::json::object() : options);
  Rng rng(7);
  Budget budget;
  budget.max_evaluations = max_evaluations;
  budget.threads = threads;
  return m->solve(problem, budget, rng);
}

std::vector<double> truth_params(const Problem& p, const synth::SyntheticSpec& spec) {
  return p.layout().to_params(spec.truth);
}

synth::SyntheticSpec crossing_3d(double noise, unsigned long seed) {
  synth::SyntheticSpec s = synth::crossing_spec(noise, seed);
  s.dimension = 3;
  for (auto& sensor : s.sensors) sensor.free[static_cast<int>(BiasComponent::kElevation)] = true;
  s.truth[0][BiasComponent::kElevation] = 0.2;
  s.truth[1][BiasComponent::kElevation] = -0.15;
  for (auto& t : s.targets) t.start.z() = 9000.0;
  return s;
}

// ---------------------------------------------------------------------------------------------

TEST(CeresMethods, RegisteredWithDescriptions) {
  for (const char* name : {"ceres-ls", "ceres-ml"}) {
    const MethodInfo* info = MethodRegistry::instance().find(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_FALSE(info->description.empty());
    EXPECT_NE(info->options_help.find("loss"), std::string::npos);
  }
  EXPECT_NE(MethodRegistry::instance().find("ceres-ml")->description.find("Okello"), std::string::npos);
}

TEST(CeresMethods, UnknownOptionsAndWordsAreRefused) {
  EXPECT_THROW(MethodRegistry::instance().create("ceres-ml", {{"bogus", 1}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("ceres-ml", {{"loss", "tukey"}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("ceres-ml", {{"linear_solver", "dense_qr"}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("ceres-ls", {{"loss", "l1"}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("ceres-ls", {{"whitened", true}}), InputError);
}

struct Case {
  std::string method;
  nlohmann::json options;
};

std::string case_name(const ::testing::TestParamInfo<Case>& param_info) {
  std::string s = param_info.param.method + "_" + std::to_string(param_info.index);
  for (char& c : s)
    if (c == '-') c = '_';
  return s;
}

class NoiseFree : public ::testing::TestWithParam<Case> {};

TEST_P(NoiseFree, RecoversCrossing2D) {
  const auto spec = synth::crossing_spec(0.0, 1);
  const Problem p(synth::make_dataset(spec));
  const Result r = run(GetParam().method, p, GetParam().options);
  const auto t = truth_params(p, spec);
  ASSERT_EQ(r.params.size(), t.size());
  for (std::size_t q = 0; q < t.size(); ++q) {
    const double tol = p.layout().parameter(static_cast<int>(q)).component == BiasComponent::kRange ? 1e-3 : 1e-6;
    EXPECT_NEAR(r.params[q], t[q], tol) << p.layout().parameter(static_cast<int>(q)).name << " " << r.message;
  }
  EXPECT_EQ(r.termination, Termination::kConverged) << r.message;
  EXPECT_LE(r.evaluations, 10000);
  EXPECT_LT(r.objective, 1e-6) << r.message;
}

TEST_P(NoiseFree, RecoversCrossing3DWithElevation) {
  const auto spec = crossing_3d(0.0, 1);
  const Problem p(synth::make_dataset(spec));
  ASSERT_EQ(p.num_parameters(), 6);
  const Result r = run(GetParam().method, p, GetParam().options);
  const auto t = truth_params(p, spec);
  for (std::size_t q = 0; q < t.size(); ++q) {
    const double tol = p.layout().parameter(static_cast<int>(q)).component == BiasComponent::kRange ? 1e-2 : 1e-5;
    EXPECT_NEAR(r.params[q], t[q], tol) << p.layout().parameter(static_cast<int>(q)).name << " " << r.message;
  }
}

TEST_P(NoiseFree, RecoversConformanceProblemWithReference) {
  const auto spec = synth::conformance_spec();
  const Problem p(synth::make_dataset(spec));
  const Result r = run(GetParam().method, p, GetParam().options);
  const auto t = truth_params(p, spec);
  const auto res = MethodRegistry::instance().create(GetParam().method, GetParam().options)->stated_resolution(p);
  for (std::size_t q = 0; q < t.size(); ++q)
    EXPECT_NEAR(r.params[q], t[q], 0.1 * res[q]) << p.layout().parameter(static_cast<int>(q)).name;
  EXPECT_TRUE(r.covariance.has_value()) << r.message;
}

TEST_P(NoiseFree, BitIdenticalAcrossThreadCounts) {
  const auto spec = synth::crossing_spec(1.0, 3);
  const Problem p(synth::make_dataset(spec));
  const Result a = run(GetParam().method, p, GetParam().options, 10000, 1);
  const Result b = run(GetParam().method, p, GetParam().options, 10000, 2);
  EXPECT_EQ(a.params, b.params);
  EXPECT_EQ(a.evaluations, b.evaluations);
}

TEST_P(NoiseFree, StaysWithinSmallBudgetsAndBounds) {
  const auto spec = synth::crossing_spec(1.0, 5);
  const Problem p(synth::make_dataset(spec));
  for (long budget : {0L, 1L, 2L, 3L, 4L, 5L, 7L, 10L, 200L}) {
    const long before = p.evaluations();
    const Result r = run(GetParam().method, p, GetParam().options, budget);
    EXPECT_LE(r.evaluations, budget) << budget << ": " << r.message;
    EXPECT_EQ(r.evaluations, p.evaluations() - before);
    EXPECT_TRUE(p.layout().within_bounds(r.params)) << budget;
    for (double v : r.params) EXPECT_TRUE(std::isfinite(v)) << budget;
  }
}

TEST_P(NoiseFree, TightBoundsAreRespected) {
  auto spec = synth::crossing_spec(0.0, 1);
  // The true A range offset (300 m) lies outside [−100, 100]: the answer must sit on the bound.
  spec.sensors[0].bounds[static_cast<int>(BiasComponent::kRange)] = {-100.0, 100.0};
  const Problem p(synth::make_dataset(spec));
  const Result r = run(GetParam().method, p, GetParam().options);
  EXPECT_TRUE(p.layout().within_bounds(r.params)) << r.message;
  EXPECT_NEAR(r.params[0], 100.0, 1e-6) << r.message;
}

INSTANTIATE_TEST_SUITE_P(Ceres, NoiseFree,
                         ::testing::Values(Case{"ceres-ml", nlohmann::json::object()},
                                           Case{"ceres-ml", {{"loss", "huber"}}},
                                           Case{"ceres-ml", {{"form", "joint"}, {"linear_solver", "sparse_schur"}}},
                                           Case{"ceres-ml", {{"form", "joint"}}},
                                           Case{"ceres-ls", nlohmann::json::object()},
                                           Case{"ceres-ls", {{"whiten", true}}},
                                           Case{"ceres-ls", {{"loss", "cauchy"}}}),
                         case_name);

// ---------------------------------------------------------------------------------------------
// Statistical efficiency: RMSE over 200 seeded trials against the CRLB, and the reported σ
// against the empirical spread.

TEST(CeresMl, EfficientAndConsistentOnCrossingScenario) {
  const auto spec0 = synth::crossing_spec(0.0, 1);
  const Problem p0(synth::make_dataset(spec0));
  const Observability obs = analyse_observability(p0, spec0.truth);
  ASSERT_TRUE(obs.full_rank);
  const int P = p0.num_parameters();
  const auto truth = truth_params(p0, spec0);
  constexpr int kTrials = 200;
  std::vector<double> sq(P, 0.0), sum(P, 0.0), sum2(P, 0.0), reported(P, 0.0);
  for (int t = 0; t < kTrials; ++t) {
    const auto spec = synth::crossing_spec(1.0, 1000 + static_cast<unsigned long>(t));
    const Problem p(synth::make_dataset(spec));
    const Result r = run("ceres-ml", p);
    ASSERT_EQ(r.termination, Termination::kConverged) << r.message;
    ASSERT_TRUE(r.covariance.has_value()) << r.message;
    for (int q = 0; q < P; ++q) {
      const double e = r.params[q] - truth[q];
      sq[q] += e * e;
      sum[q] += e;
      sum2[q] += e * e;
      reported[q] += std::sqrt((*r.covariance)(q, q));
    }
  }
  for (int q = 0; q < P; ++q) {
    const double rmse = std::sqrt(sq[q] / kTrials);
    const double mean = sum[q] / kTrials;
    const double sd = std::sqrt((sum2[q] - kTrials * mean * mean) / (kTrials - 1));
    const double rep = reported[q] / kTrials;
    const double crlb = obs.crlb_sigma[q];
    const std::string name = p0.layout().parameter(q).name;
    std::printf("%-12s RMSE %.6g  CRLB σ %.6g  ratio %.3f   empirical sd %.6g  reported σ %.6g  ratio %.3f\n",
                name.c_str(), rmse, crlb, rmse / crlb, sd, rep, rep / sd);
    EXPECT_LE(std::abs(rmse / crlb - 1.0), 0.15) << name;
    EXPECT_LE(std::abs(rep / sd - 1.0), 0.20) << name;
  }
}

// ---------------------------------------------------------------------------------------------
// Co-located radars: only the differences are observable.

class CoLocated : public ::testing::TestWithParam<Case> {};

TEST_P(CoLocated, ReturnsWithMessageAndNoCovariance) {
  auto spec = synth::crossing_spec(1.0, 11);
  spec.sensors[1].site.enu = Vec3::Zero();
  const Problem p(synth::make_dataset(spec));
  const Observability obs = analyse_observability(p, spec.truth);
  EXPECT_EQ(obs.rank, 2);
  EXPECT_EQ(obs.num_parameters, 4);
  EXPECT_FALSE(obs.full_rank);
  const Result r = run(GetParam().method, p, GetParam().options);
  EXPECT_FALSE(r.covariance.has_value()) << r.message;
  EXPECT_NE(r.message.find("rank"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("not available"), std::string::npos) << r.message;
  EXPECT_TRUE(p.layout().within_bounds(r.params));
  for (double v : r.params) EXPECT_TRUE(std::isfinite(v));
  // The observable differences are still estimated, b_A − b_B within a few σ (ceres-ls solves on
  // the observable subspace: its objective slopes along the common range offset, so it may not
  // follow it; tests/test_rank_deficient.cpp checks every method against the bound).
  const auto t = truth_params(p, spec);
  EXPECT_NEAR(r.params[0] - r.params[2], t[0] - t[2], 30.0) << r.message;
  EXPECT_NEAR(r.params[1] - r.params[3], t[1] - t[3], 0.05) << r.message;
}

INSTANTIATE_TEST_SUITE_P(Ceres, CoLocated,
                         ::testing::Values(Case{"ceres-ml", nlohmann::json::object()},
                                           Case{"ceres-ls", nlohmann::json::object()},
                                           Case{"ceres-ls", {{"whiten", true}}}),
                         case_name);

// ---------------------------------------------------------------------------------------------
// Robust loss: ~5 % gross outliers.

Dataset with_outliers(const synth::SyntheticSpec& spec, double fraction, unsigned long seed) {
  Dataset d = synth::make_dataset(spec);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (Plot& pl : d.plots) {
    if (u(rng) >= fraction) continue;
    pl.range_m += (u(rng) < 0.5 ? -1.0 : 1.0) * (2000.0 + 3000.0 * u(rng));
    pl.azimuth_deg += (u(rng) < 0.5 ? -1.0 : 1.0) * (1.0 + 2.0 * u(rng));
  }
  return d;
}

TEST(CeresMethods, RobustLossResistsGrossOutliers) {
  double err_plain_ml = 0.0, err_huber_ml = 0.0, err_cauchy_ml = 0.0, err_plain_ls = 0.0,
         err_cauchy_ls = 0.0;
  constexpr int kTrials = 5;
  for (int t = 0; t < kTrials; ++t) {
    const auto spec = synth::crossing_spec(1.0, 200 + static_cast<unsigned long>(t));
    const Problem p(with_outliers(spec, 0.05, 900 + static_cast<unsigned long>(t)));
    const auto truth = truth_params(p, spec);
    // Normalised error: each component in units of its truth magnitude scale (m / 50, ° / 0.1).
    auto err = [&](const Result& r) {
      double e = 0.0;
      for (std::size_t q = 0; q < truth.size(); ++q) {
        const double unit = p.layout().parameter(static_cast<int>(q)).component == BiasComponent::kRange ? 50.0 : 0.1;
        e += std::pow((r.params[q] - truth[q]) / unit, 2);
      }
      return std::sqrt(e);
    };
    err_plain_ml += err(run("ceres-ml", p));
    err_huber_ml += err(run("ceres-ml", p, {{"loss", "huber"}}));
    err_cauchy_ml += err(run("ceres-ml", p, {{"loss", "cauchy"}}));
    err_plain_ls += err(run("ceres-ls", p));
    err_cauchy_ls += err(run("ceres-ls", p, {{"loss", "cauchy"}}));
  }
  std::printf("mean normalised error: ml %.3f  ml+huber %.3f  ml+cauchy %.3f  ls %.3f  ls+cauchy %.3f\n",
              err_plain_ml / kTrials, err_huber_ml / kTrials, err_cauchy_ml / kTrials,
              err_plain_ls / kTrials, err_cauchy_ls / kTrials);
  EXPECT_LT(err_huber_ml, 0.7 * err_plain_ml);
  EXPECT_LT(err_cauchy_ml, 0.5 * err_plain_ml);
  EXPECT_LT(err_cauchy_ls, 0.7 * err_plain_ls);
}

// ---------------------------------------------------------------------------------------------
// Internals.

TEST(CeresCommon, IterationsForBudget) {
  using ceres_methods::iterations_for_budget;
  EXPECT_EQ(iterations_for_budget(0, 50), 0);
  EXPECT_EQ(iterations_for_budget(1, 50), 0);
  EXPECT_EQ(iterations_for_budget(3, 50), 1);
  EXPECT_EQ(iterations_for_budget(200, 50), 50);
  EXPECT_EQ(iterations_for_budget(21, 50), 10);
}

TEST(CeresCommon, WellConditioned) {
  double cond = 0.0;
  Eigen::MatrixXd c(2, 2);
  c << 1e4, 0.0, 0.0, 1e-6;  // badly scaled but independent: fine after Jacobi scaling
  EXPECT_TRUE(ceres_methods::well_conditioned(c, 1e12, &cond));
  EXPECT_NEAR(cond, 1.0, 1e-12);
  c << 1.0, 1.0, 1.0, 1.0;  // singular
  EXPECT_FALSE(ceres_methods::well_conditioned(c, 1e12, &cond));
}

TEST(CeresCommon, StartPointIsZeroOrCentre) {
  std::vector<Sensor> sensors = {synth::radar("A", Vec3::Zero()), synth::radar("B", Vec3(1e4, 0, 0))};
  sensors[1].bounds[0] = {100.0, 300.0};
  const BiasLayout layout(sensors);
  const auto x = ceres_methods::start_point(layout);
  EXPECT_EQ(x, (std::vector<double>{0.0, 0.0, 200.0, 0.0}));
}


// Eight radars in 3-D: 21 free parameters, where Ceres's dense covariance switches to Eigen's
// BDCSVD (above 16). Objects of ours compiled for AVX-512 once brought their own Eigen heap
// allocator into that code path (free() of a malloc chunk header: a crash, see
// core/include/regbench/core/eigen_abi.hpp); this is the size that exposed it.
TEST(CeresMethods, CovarianceOfEightRadarsIn3D) {
  synth::SyntheticSpec s;
  s.dimension = 3;
  for (int i = 0; i < 8; ++i) {
    const double a = 2.0 * kPi * i / 8.0;
    s.sensors.push_back(synth::radar(std::string(1, static_cast<char>('A' + i)),
                                     {60e3 * std::cos(a), 60e3 * std::sin(a), 0.0}, 50.0, 0.05, 0.05));
    s.sensors.back().free[static_cast<int>(BiasComponent::kElevation)] = true;
  }
  s.sensors[0].reference = true;
  s.truth.resize(8);
  for (int i = 1; i < 8; ++i) {
    s.truth[i][BiasComponent::kRange] = 40.0 * i - 150.0;
    s.truth[i][BiasComponent::kAzimuth] = 0.05 * i - 0.2;
    s.truth[i][BiasComponent::kElevation] = 0.02 * i - 0.08;
  }
  s.targets = {{{-40e3, -50e3, 9000}, {0, 220, 0}}, {{-50e3, 30e3, 10000}, {230, 0, 0}},
               {{30e3, -45e3, 8000}, {-120, 180, 0}}};
  s.duration_s = 450.0;
  s.noise_scale = 1.0;
  s.seed = 11;
  const Problem p(synth::make_dataset(s));
  ASSERT_EQ(p.num_parameters(), 21);
  for (const char* method : {"ceres-ls", "ceres-ml"}) {
    const Result r = run(method, p);
    ASSERT_TRUE(r.covariance.has_value()) << method << ": " << r.message;
    ASSERT_EQ(r.covariance->rows(), 21);
    for (int k = 0; k < 21; ++k) EXPECT_GT((*r.covariance)(k, k), 0.0) << method;
    EXPECT_TRUE(r.covariance->allFinite()) << method;
  }
}

}  // namespace
}  // namespace regbench
