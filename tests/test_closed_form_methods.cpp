// Tests of the linearised model and the closed-form classics (methods/src/linearised.cpp,
// closed_form.cpp) and of the robust median (median.cpp): exact noise-free recovery in 2-D and 3-D,
// the classic 2-D matrix A_k, the one-shot versus relinearised estimate, the GLS covariance against
// the core's CRLB, rank-deficient (co-located) problems, budgets, determinism and the median's
// robustness to gross outliers.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>
#include <nlohmann/json.hpp>

#include "regbench/core/batch_means.hpp"
#include "regbench/core/regbench.hpp"
#include "regbench/methods/linearised.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

// ls-linear's sandwich meat Gᵀ Cov(d) G per epoch without the pairs' covariance matrix
// (contrast_sandwich) equals the product with it, on every epoch of a three-radar problem in 2-D
// and four radars in 3-D (an algebraic identity: agreement to rounding).
TEST(Linearised, ContrastSandwichEqualsTheDenseProduct) {
  for (int dim : {2, 3}) {
    synth::SyntheticSpec spec = synth::conformance_spec();
    spec.dimension = dim;
    if (dim == 3) {
      spec.sensors.push_back(synth::radar("D", {-40e3, -30e3, 0}));
      spec.truth.resize(4);
      for (auto& t : spec.targets) t.start.z() = 9000.0;
    }
    const Problem problem(synth::make_dataset(spec));
    const Biases b = problem.layout().to_biases(std::vector<double>(problem.num_parameters(), 0.0));
    for (int k = 0; k < problem.num_epochs(); ++k) {
      const linearised::EpochSystem sys =
          linearised::epoch_system(problem, k, b, linearised::Contrasts::kAllPairs, true);
      if (sys.d.size() == 0) continue;
      const Eigen::MatrixXd dense = sys.G.transpose() * sys.covariance * sys.G;
      const Eigen::MatrixXd fast = linearised::contrast_sandwich(sys);
      ASSERT_LE((dense - fast).norm(), 1e-9 * dense.norm()) << "dim " << dim << " epoch " << k;
    }
  }
}

const std::vector<std::string> kMethods = {"rtqc", "ls-linear", "gls", "median"};

Result run(const std::string& name, const Problem& problem, long budget = 10000,
           const nlohmann::json& options = nlohmann::json::object(), int threads = 1) {
  auto method = MethodRegistry::instance().create(name, options);
  Rng rng(42);
  problem.reset_evaluations();
  return method->solve(problem, Budget{budget, threads}, rng);
}

std::vector<double> truth_of(const Problem& p, const synth::SyntheticSpec& spec) {
  return p.layout().to_params(spec.truth);
}

double max_error(const std::vector<double>& a, const std::vector<double>& b, const BiasLayout& layout,
                 BiasComponent c) {
  double e = 0.0;
  for (int k = 0; k < layout.size(); ++k)
    if (layout.parameter(k).component == c) e = std::max(e, std::abs(a[k] - b[k]));
  return e;
}

using SyntheticTargetList = std::vector<synth::SyntheticTarget>;

// A 3-D problem: three radars (one reference) at different heights, two climbing targets, range,
// azimuth and elevation free.
synth::SyntheticSpec spec_3d() {
  synth::SyntheticSpec s;
  s.dimension = 3;
  s.sensors = {synth::radar("REF", {0, 0, 50}), synth::radar("B", {70e3, 20e3, 300}),
               synth::radar("C", {20e3, 80e3, 800})};
  s.sensors[0].reference = true;
  for (auto& sensor : s.sensors) sensor.free[static_cast<int>(BiasComponent::kElevation)] = true;
  s.truth.resize(3);
  s.truth[1][BiasComponent::kRange] = 150.0;
  s.truth[1][BiasComponent::kAzimuth] = 0.4;
  s.truth[1][BiasComponent::kElevation] = 0.2;
  s.truth[2][BiasComponent::kRange] = -220.0;
  s.truth[2][BiasComponent::kAzimuth] = -0.35;
  s.truth[2][BiasComponent::kElevation] = -0.15;
  s.targets = {{{40e3, -50e3, 6000}, {0, 220, 2}}, {{-40e3, 40e3, 9000}, {230, 0, -3}}};
  s.duration_s = 500.0;
  return s;
}

// ---------------------------------------------------------------------------------------------
// The linearised model.

TEST(Linearised, TwoDJacobianIsTheClassicMatrixA) {
  // With zero biases and no rotation, ∂p_i/∂(b_r, b_θ) = −[[sinθ, r cosθ], [cosθ, −r sinθ]]·(1, π/180):
  // the classic A_k of Leung 1994 / Dana 1990 up to the sign (corrected = measured − bias).
  const Problem p(synth::make_dataset(synth::crossing_spec(0.0, 1)));
  const int k = 17;
  for (int i = 0; i < 2; ++i) {
    const auto pj = point_jacobian(p, i, k, SensorBias{});
    const double r = p.aligned().sensors[i].range_m[k];
    const double th = deg_to_rad(p.aligned().sensors[i].azimuth_deg[k]);
    EXPECT_NEAR(pj.d_bias(0, 0), -std::sin(th), 1e-12);
    EXPECT_NEAR(pj.d_bias(1, 0), -std::cos(th), 1e-12);
    EXPECT_NEAR(pj.d_bias(0, 1), -r * std::cos(th) * kRadPerDeg, 1e-9);
    EXPECT_NEAR(pj.d_bias(1, 1), r * std::sin(th) * kRadPerDeg, 1e-9);
    EXPECT_NEAR(pj.d_meas(0, 0), std::sin(th), 1e-12);
  }
}

TEST(Linearised, JacobianMatchesFiniteDifferencesIn3DWithGainAndClock) {
  synth::SyntheticSpec s = spec_3d();
  s.sensors[1].free[static_cast<int>(BiasComponent::kRangeGain)] = true;
  s.sensors[1].free[static_cast<int>(BiasComponent::kTime)] = true;
  s.period_s = {10.0, 7.0, 12.0};
  const Problem p(synth::make_dataset(s));
  SensorBias b;
  b[BiasComponent::kRange] = 20;
  b[BiasComponent::kAzimuth] = 0.1;
  b[BiasComponent::kElevation] = 0.05;
  b[BiasComponent::kRangeGain] = 1e-4;
  b[BiasComponent::kTime] = 0.3;
  const int k = p.num_epochs() / 2;
  ASSERT_NE(p.aligned().sensors[1].present[k], 0.0);
  const auto pj = point_jacobian(p, 1, k, b);
  const double h[5] = {1e-3, 1e-6, 1e-6, 1e-9, 1e-5};
  for (int c = 0; c < 5; ++c) {
    SensorBias bp = b, bm = b;
    bp.value[c] += h[c];
    bm.value[c] -= h[c];
    const Vec3 fd = (p.corrected_point(1, k, bp) - p.corrected_point(1, k, bm)) / (2 * h[c]);
    for (int r = 0; r < 3; ++r)
      EXPECT_NEAR(pj.d_bias(r, c), fd[r], 1e-5 * (1.0 + std::abs(fd[r]))) << "component " << c;
  }
  EXPECT_LT((pj.p - p.corrected_point(1, k, b)).norm(), 1e-9);
}

TEST(Linearised, WindowsCoverEveryEpochOnce) {
  const Problem p(synth::make_dataset(synth::conformance_spec()));
  for (int len : {1, 7, 10, 1000}) {
    const auto w = linearised::epoch_windows(p, len);
    std::vector<int> seen(static_cast<std::size_t>(p.num_epochs()), 0);
    for (const auto& [b, e] : w) {
      EXPECT_LT(b, e);
      EXPECT_EQ(p.aligned().window[b], p.aligned().window[e - 1]) << "never across targets";
      for (int k = b; k < e; ++k) ++seen[k];
    }
    for (int v : seen) EXPECT_EQ(v, 1);
  }
}

// ---------------------------------------------------------------------------------------------
// Noise-free recovery.

TEST(ClosedForm, RecoverTheNoiseFreeCrossingAndConformanceProblems) {
  for (const auto& spec : {synth::crossing_spec(0.0, 1), synth::conformance_spec()}) {
    const Problem p(synth::make_dataset(spec));
    const auto truth = truth_of(p, spec);
    for (const auto& name : kMethods) {
      const Result r = run(name, p);
      EXPECT_LT(max_error(r.params, truth, p.layout(), BiasComponent::kRange), 1e-4)
          << name << ": " << r.message;
      EXPECT_LT(max_error(r.params, truth, p.layout(), BiasComponent::kAzimuth), 1e-8)
          << name << ": " << r.message;
      EXPECT_EQ(r.termination, Termination::kConverged) << name;
      EXPECT_LE(r.evaluations, 10000);
      EXPECT_EQ(r.evaluations, p.evaluations());
    }
  }
}

TEST(ClosedForm, RecoverTheNoiseFree3DProblem) {
  const auto spec = spec_3d();
  const Problem p(synth::make_dataset(spec));
  const auto truth = truth_of(p, spec);
  ASSERT_EQ(p.num_parameters(), 6);
  for (const auto& name : kMethods) {
    const Result r = run(name, p);
    EXPECT_LT(max_error(r.params, truth, p.layout(), BiasComponent::kRange), 1e-4) << name << ": " << r.message;
    EXPECT_LT(max_error(r.params, truth, p.layout(), BiasComponent::kAzimuth), 1e-8) << name;
    EXPECT_LT(max_error(r.params, truth, p.layout(), BiasComponent::kElevation), 1e-8) << name;
  }
}

// WGS-84: three radars 60-90 km apart, each with its own local ENU rotation, one reference.
Dataset wgs84_dataset(std::vector<double>* truth_params) {
  Dataset d;
  d.dimension = 3;
  d.frame = FrameKind::kWgs84;
  const Geodetic sites[3] = {{48.0, 11.0, 500.0}, {48.6, 11.5, 300.0}, {47.7, 12.0, 900.0}};
  const char* ids[3] = {"REF", "B", "C"};
  for (int i = 0; i < 3; ++i) {
    Sensor s = synth::radar(ids[i], Vec3::Zero());
    s.site.geodetic = sites[i];
    s.free[static_cast<int>(BiasComponent::kElevation)] = true;
    d.sensors.push_back(s);
  }
  d.sensors[0].reference = true;
  Biases truth(3);
  truth[1][BiasComponent::kRange] = 120.0;
  truth[1][BiasComponent::kAzimuth] = 0.3;
  truth[1][BiasComponent::kElevation] = 0.1;
  truth[2][BiasComponent::kRange] = -160.0;
  truth[2][BiasComponent::kAzimuth] = -0.25;
  truth[2][BiasComponent::kElevation] = -0.12;
  const auto placements = d.placements();
  const SyntheticTargetList targets = {{{10e3, -40e3, 8000}, {0, 200, 0}}, {{-30e3, 20e3, 10000}, {210, 30, 0}}};
  for (int i = 0; i < 3; ++i) {
    for (std::size_t t = 0; t < targets.size(); ++t) {
      for (double tt = 0.0; tt <= 400.0; tt += 10.0) {
        const Vec3 x = targets[t].start + tt * targets[t].velocity;
        const Polar p = biased_polar(true_polar(placements[i], 3, x), truth[i].value.data(), 3);
        Plot plot;
        plot.sensor = i;
        plot.target = static_cast<int>(t);
        plot.time_s = tt;
        plot.range_m = p.range_m;
        plot.azimuth_deg = wrap_deg_360(p.azimuth_deg);
        plot.elevation_deg = p.elevation_deg;
        d.plots.push_back(plot);
      }
    }
  }
  *truth_params = BiasLayout(d.sensors).to_params(truth);
  return d;
}

TEST(ClosedForm, RecoverTheNoiseFreeWgs84Problem) {
  std::vector<double> truth;
  const Problem p(wgs84_dataset(&truth));
  ASSERT_FALSE(p.placements()[1].identity_rotation);
  for (const auto& name : kMethods) {
    const Result r = run(name, p);
    EXPECT_LT(max_error(r.params, truth, p.layout(), BiasComponent::kRange), 1e-3) << name << ": " << r.message;
    EXPECT_LT(max_error(r.params, truth, p.layout(), BiasComponent::kAzimuth), 1e-7) << name;
    EXPECT_LT(max_error(r.params, truth, p.layout(), BiasComponent::kElevation), 1e-7) << name;
  }
}

TEST(ClosedForm, OneShotIsTheClassicApproximationAndRelinearisingMakesItExact) {
  const auto spec = synth::crossing_spec(0.0, 1);
  const Problem p(synth::make_dataset(spec));
  const auto truth = truth_of(p, spec);
  const Result one = run("ls-linear", p, 10000, {{"iterations", 1}});
  const Result five = run("ls-linear", p, 10000, {{"iterations", 5}});
  const double e1 = max_error(one.params, truth, p.layout(), BiasComponent::kRange);
  const double e5 = max_error(five.params, truth, p.layout(), BiasComponent::kRange);
  std::printf("ls-linear range error: one-shot %.3g m, 5 iterations %.3g m\n", e1, e5);
  EXPECT_GT(e1, 1e-2) << "the one-shot linearisation at the measured points is not exact";
  EXPECT_LT(e1, 100.0) << "but it is close";
  EXPECT_LT(e5, 1e-4);
  EXPECT_EQ(one.evaluations, 2);  // one pass, one more for the objective at the answer
}

TEST(ClosedForm, PairsOptionsAgreeWithoutNoise) {
  const auto spec = synth::conformance_spec();
  const Problem p(synth::make_dataset(spec));
  const auto truth = truth_of(p, spec);
  for (const auto& name : {"ls-linear", "rtqc"}) {
    const Result r = run(name, p, 10000, {{"pairs", "first"}});
    EXPECT_LT(max_error(r.params, truth, p.layout(), BiasComponent::kRange), 1e-4) << name;
  }
  EXPECT_THROW(MethodRegistry::instance().create("ls-linear", {{"pairs", "some"}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("gls", {{"pairs", "all"}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("rtqc", {{"window", 0}}), InputError);
}

// ---------------------------------------------------------------------------------------------
// Noise: the GLS covariance is the first-order CRLB, and GLS is not worse than LS.

TEST(ClosedForm, GlsCovarianceMatchesTheCrlbAndLsSandwichIsLarger) {
  const auto spec = synth::crossing_spec(1.0, 3);
  const Problem p(synth::make_dataset(spec));
  const Result gls = run("gls", p);
  const Result ls = run("ls-linear", p);
  ASSERT_TRUE(gls.covariance.has_value()) << gls.message;
  ASSERT_TRUE(ls.covariance.has_value()) << ls.message;
  const Observability obs = analyse_observability(p, gls.biases);
  ASSERT_TRUE(obs.full_rank);
  for (int k = 0; k < p.num_parameters(); ++k) {
    const double sg = std::sqrt((*gls.covariance)(k, k));
    const double sc = obs.crlb_sigma[k];
    EXPECT_NEAR(sg / sc, 1.0, 0.05) << p.layout().parameter(k).name << ": gls " << sg << ", crlb " << sc;
    // The sandwich of unweighted LS is never below the GLS bound (Gauss–Markov).
    EXPECT_GE(std::sqrt((*ls.covariance)(k, k)), sg * (1 - 1e-6)) << p.layout().parameter(k).name;
  }
}

// 40 noisy trials of the crossing scenario: the empirical RMSE against the reported σ, for every
// method here that reports one and for ceres-ls unwhitened (the same pairwise least squares as
// ls-linear, solved by Ceres: its sandwich covariance). The median's σ is the Bahadur covariance of
// the window estimates' spread (median.cpp), on seven targets.
TEST(ClosedForm, MonteCarloSpreadAgreesWithTheReportedCovariance) {
  const int trials = 40;
  for (const std::string name : {"gls", "ls-linear", "ceres-ls", "median", "rtqc"}) {
    std::vector<double> sum2(4, 0.0), var(4, 0.0);
    for (int t = 0; t < trials; ++t) {
      auto spec = synth::crossing_spec(1.0, 1000 + static_cast<unsigned long>(t));
      // The median's covariance needs 100 window estimates: seven parallel targets give them.
      if (name == "median" || name == "rtqc")
        for (const double x : {10e3, 20e3, 35e3, 65e3, 80e3, 90e3}) spec.targets.push_back({{x, -100e3, 0}, {0, 200, 0}});
      const Problem p(synth::make_dataset(spec));
      const auto truth = truth_of(p, spec);
      const Result r = run(name, p);
      ASSERT_TRUE(r.covariance.has_value()) << name << ": " << r.message;
      for (int k = 0; k < 4; ++k) {
        sum2[k] += (r.params[k] - truth[k]) * (r.params[k] - truth[k]);
        var[k] += (*r.covariance)(k, k);
      }
    }
    for (int k = 0; k < 4; ++k) {
      const double ratio = std::sqrt(sum2[k] / var[k]);
      std::printf("%s parameter %d: empirical RMSE / reported sigma = %.3f\n", name.c_str(), k, ratio);
      // 40 trials: the χ² spread of the ratio is about ±0.2 (2σ); the model (interpolated epochs,
      // information weights) is first order.
      EXPECT_GT(ratio, 0.6) << name;
      EXPECT_LT(ratio, 1.5) << name;
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Rank deficiency, bounds, budgets, determinism.

TEST(ClosedForm, CoLocatedRadarsReturnMinimumNormAndSaySo) {
  synth::SyntheticSpec spec = synth::crossing_spec(0.0, 1);
  spec.sensors[1].site.enu = spec.sensors[0].site.enu;  // co-located
  const Problem p(synth::make_dataset(spec));
  const auto truth = truth_of(p, spec);
  for (const auto& name : kMethods) {
    const Result r = run(name, p);
    ASSERT_EQ(r.params.size(), 4u) << name;
    for (double v : r.params) EXPECT_TRUE(std::isfinite(v)) << name;
    EXPECT_TRUE(p.layout().within_bounds(r.params, 1e-9)) << name;
    EXPECT_NE(r.message.find("rank 2 of 4"), std::string::npos) << name << ": " << r.message;
    EXPECT_NE(r.message.find("unobservable"), std::string::npos) << name << ": " << r.message;
    EXPECT_FALSE(r.covariance.has_value()) << name;
    // Only the differences are identifiable, and those are recovered exactly.
    EXPECT_NEAR(r.params[0] - r.params[2], truth[0] - truth[2], 1e-4) << name;
    EXPECT_NEAR(r.params[1] - r.params[3], truth[1] - truth[3], 1e-8) << name;
  }
}

TEST(ClosedForm, ClampsToBoundsThatExcludeTheTruthAndSaysSo) {
  synth::SyntheticSpec spec = synth::conformance_spec();
  spec.sensors[1].bounds[static_cast<int>(BiasComponent::kRange)] = {-100.0, 100.0};
  const Problem p(synth::make_dataset(spec));
  for (const auto& name : kMethods) {
    const Result r = run(name, p);
    EXPECT_TRUE(p.layout().within_bounds(r.params, 0.0)) << name;
    EXPECT_NE(r.message.find("clamped to the bounds: B.range"), std::string::npos) << name << ": " << r.message;
  }
}

TEST(ClosedForm, RespectTinyBudgets) {
  const Problem p(synth::make_dataset(synth::conformance_spec()));
  for (const auto& name : kMethods) {
    for (long budget : {1L, 2L, 3L, 7L, 200L}) {
      const Result r = run(name, p, budget);
      EXPECT_LE(p.evaluations(), budget) << name;
      EXPECT_EQ(r.evaluations, p.evaluations()) << name;
      for (double v : r.params) EXPECT_TRUE(std::isfinite(v)) << name;
    }
  }
}

TEST(ClosedForm, DeterministicWhateverTheThreads) {
  const Problem p(synth::make_dataset(synth::crossing_spec(1.0, 9)));
  for (const auto& name : kMethods) {
    const Result a = run(name, p, 10000, nlohmann::json::object(), 1);
    const Result b = run(name, p, 10000, nlohmann::json::object(), 2);
    EXPECT_EQ(a.params, b.params) << name;
    EXPECT_EQ(a.evaluations, b.evaluations) << name;
  }
}

// ---------------------------------------------------------------------------------------------
// The median's robustness.

// Replaces `fraction` of the plots (chosen by the seed) by gross outliers: ±5 km in range and ±3° in
// azimuth, signs at random.
Dataset with_outliers(Dataset d, double fraction, unsigned long seed) {
  Rng rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int replaced = 0;
  for (auto& plot : d.plots) {
    if (u(rng) >= fraction) continue;
    plot.range_m += u(rng) < 0.5 ? 5000.0 : -5000.0;
    plot.azimuth_deg = wrap_deg_360(plot.azimuth_deg + (u(rng) < 0.5 ? 3.0 : -3.0));
    ++replaced;
  }
  EXPECT_GT(replaced, 0);
  return d;
}

// The standard deviation of the median of the consecutive window estimates, per parameter, from
// the windows' information alone: window j's GLS estimate has covariance (Σ_k w_k G_kᵀ R_k⁻¹ G_k)⁻¹
// over its epochs (linearised at the truth), so its component p is ≈ N(truth, σ_jp²); for W
// independent such estimates the sample median has variance 1 / (4 W f(0)²), f(0) = (1/W) Σ_j
// φ(0)/σ_jp the density of their mixture at the truth. Windows whose system is singular are left out,
// as the median leaves them out.
std::vector<double> median_sigma_of_window_estimates(const Problem& p, const synth::SyntheticSpec& spec,
                                                     int length) {
  using namespace linearised;
  const int n = p.num_parameters();
  std::vector<double> density(static_cast<std::size_t>(n), 0.0);
  int count = 0;
  for (const auto& [begin, end] : epoch_windows(p, length)) {
    Normal normal(n);
    for (int k = begin; k < end; ++k) {
      const EpochSystem sys = epoch_system(p, k, spec.truth, Contrasts::kFirst, true);
      if (sys.d.size() == 0) continue;
      normal.add(sys.d, sys.G, sys.weight * sys.covariance.inverse());
    }
    const NormalSolution s = solve_normal(normal.N, normal.g);
    if (s.rank < n) continue;
    ++count;
    for (int q = 0; q < n; ++q) density[static_cast<std::size_t>(q)] += 1.0 / std::sqrt(2.0 * M_PI * s.pinv(q, q));
  }
  std::vector<double> sd(static_cast<std::size_t>(n));
  for (int q = 0; q < n; ++q) {
    const double f0 = density[static_cast<std::size_t>(q)] / count;
    sd[static_cast<std::size_t>(q)] = 1.0 / (2.0 * f0 * std::sqrt(static_cast<double>(count)));
  }
  return sd;
}

TEST(Median, KeepsItsEstimateUnderGrossOutliersWhereLeastSquaresDoesNot) {
  // 10 % of the plots of the crossing scenario replaced by gross outliers (±5 km, ±3°).
  for (double noise : {0.0, 1.0}) {
    const auto spec = synth::crossing_spec(noise, 5);
    const Problem p(with_outliers(synth::make_dataset(spec), 0.10, 77));
    const auto truth = truth_of(p, spec);
    for (const std::string windows : {"interleaved", "consecutive"}) {
      const Result med = run("median", p, 10000, {{"windows", windows}});
      const Result ls = run("ls-linear", p);
      const Result gls = run("gls", p);
      const double mr = max_error(med.params, truth, p.layout(), BiasComponent::kRange);
      const double ma = max_error(med.params, truth, p.layout(), BiasComponent::kAzimuth);
      const double lr = max_error(ls.params, truth, p.layout(), BiasComponent::kRange);
      const double la = max_error(ls.params, truth, p.layout(), BiasComponent::kAzimuth);
      const double gr = max_error(gls.params, truth, p.layout(), BiasComponent::kRange);
      const double ga = max_error(gls.params, truth, p.layout(), BiasComponent::kAzimuth);
      std::printf("10%% gross outliers, noise %.0f, %s windows: max |error| median %.3g m / %.3g deg, "
                  "ls-linear %.3g m / %.3g deg, gls %.3g m / %.3g deg\n  (%s)\n",
                  noise, windows.c_str(), mr, ma, lr, la, gr, ga, med.message.c_str());
      EXPECT_GT(lr, 150.0) << "least squares is moved by the outliers";
      EXPECT_GT(gr, 150.0) << "so is GLS";
      EXPECT_GT(la, 0.1);
      if (noise == 0.0) {
        // Without noise the gated window fits are exact, and so is their median.
        EXPECT_LT(mr, 1e-3) << windows;
        EXPECT_LT(ma, 1e-7) << windows;
      } else if (windows == "interleaved") {
        // With σ = 50 m / 0.1° (the GLS CRLB is about 12 m / 0.012° here): the median is a few
        // CRLB σ off, the least-squares estimates ten times more.
        EXPECT_LT(mr, 50.0);
        EXPECT_LT(ma, 0.05);
      }
    }
  }
}

TEST(Median, ConsecutiveWindowsAreAsGoodAsTheirOwnInformationAllows) {
  // Consecutive windows (10 epochs of one target: a 50 s arc of the crossing track) each see
  // almost nothing of the geometry, so every window estimate is poor and so is their median
  // (hundreds of metres with σ = 50 m / 0.1°, where the interleaved windows give 14 m). That is the
  // windows' information, not a fault of the median: its error stays within 4 σ of the median of
  // estimates with the windows' own GLS covariances (median_sigma_of_window_estimates). The bounds
  // are widened so that they cannot make the check vacuous (4 σ is well inside them), and 10 % of
  // the plots are gross outliers, as above.
  auto spec = synth::crossing_spec(1.0, 5);
  for (auto& sensor : spec.sensors) {
    sensor.bounds[static_cast<int>(BiasComponent::kRange)] = {-5000.0, 5000.0};
    sensor.bounds[static_cast<int>(BiasComponent::kAzimuth)] = {-5.0, 5.0};
  }
  const Problem p(with_outliers(synth::make_dataset(spec), 0.10, 77));
  const auto truth = truth_of(p, spec);
  const Result med = run("median", p, 10000, {{"windows", "consecutive"}});
  const std::vector<double> sd = median_sigma_of_window_estimates(p, spec, 10);
  for (int k = 0; k < p.num_parameters(); ++k) {
    const double e = std::abs(med.params[k] - truth[k]);
    const auto& par = p.layout().parameter(k);
    std::printf("%s: error %.3g, the median's sigma from the window information %.3g\n",
                par.name.c_str(), e, sd[k]);
    ASSERT_LT(4.0 * sd[k], 0.5 * (par.bounds.upper - par.bounds.lower)) << "not vacuous";
    EXPECT_LE(e, 4.0 * sd[k]) << par.name << " (" << med.message << ")";
  }
}

TEST(Median, WithoutTheGateTheMedianAloneNeedsCleanWindows) {
  // With the gate off the answer is the plain median of window estimates: still exact when fewer
  // than half the windows hold an outlier (1 % of the plots here), which the LS estimate is not.
  const auto spec = synth::crossing_spec(0.0, 5);
  const Problem p(with_outliers(synth::make_dataset(spec), 0.01, 3));
  const auto truth = truth_of(p, spec);
  const Result med = run("median", p, 10000, {{"gate", 0.0}});
  const Result ls = run("ls-linear", p);
  EXPECT_LT(max_error(med.params, truth, p.layout(), BiasComponent::kRange), 1e-3) << med.message;
  EXPECT_GT(max_error(ls.params, truth, p.layout(), BiasComponent::kRange), 1.0);
}

TEST(Median, WindowOptionChangesTheWindows) {
  const Problem p(synth::make_dataset(synth::crossing_spec(1.0, 2)));
  const Result a = run("median", p, 10000, {{"window", 10}});
  const Result b = run("median", p, 10000, {{"window", 20}});
  EXPECT_NE(a.message, b.message);
  EXPECT_NE(a.params, b.params);
  EXPECT_THROW(MethodRegistry::instance().create("median", {{"window", 0}}), InputError);
  EXPECT_THROW(MethodRegistry::instance().create("median", {{"gate", -1.0}}), InputError);
}


// The batch-means long-run covariance (median's and rtqc's σ) of an AR(1) sequence
// x_t = φ x_{t−1} + e_t, e_t ~ N(0, 1): lim n·Var(mean) = 1 / (1 − φ)², four times the variance of
// one row at φ = ½. Beside it an independent column of variance 1 (long-run 1, no covariance). With
// a = √n batches the estimate's relative standard error is about √(2 / a); the test allows four.
TEST(BatchMeans, LongRunCovarianceOfAnAutoregressiveSequence) {
  const int n = 250000;
  const double phi = 0.5;
  std::mt19937_64 rng(17);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Eigen::MatrixXd rows(n, 2);
  double x = 0.0;
  for (int t = 0; t < n; ++t) {
    x = phi * x + gauss(rng);
    rows(t, 0) = x;
    rows(t, 1) = gauss(rng);
  }
  const Eigen::MatrixXd c = batch_means_covariance(rows);
  const double tolerance = 4.0 * std::sqrt(2.0 / std::sqrt(static_cast<double>(n)));
  EXPECT_NEAR(c(0, 0) * (1.0 - phi) * (1.0 - phi), 1.0, tolerance);
  EXPECT_NEAR(c(1, 1), 1.0, tolerance);
  EXPECT_NEAR(c(0, 1) / std::sqrt(c(0, 0) * c(1, 1)), 0.0, tolerance);
}

}  // namespace
}  // namespace regbench
