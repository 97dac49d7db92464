// Tests of the two Kalman methods (methods/src/ekf_bias.cpp, methods/src/askf.cpp): noise-free
// recovery, consistency over seeded Monte Carlo trials (average NEES of the final bias estimate in
// its 95 % chi-square interval), the co-located case, the budget, the trace, clock offsets, 3-D,
// asynchronous sensors, determinism.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "regbench/core/chi_square.hpp"
#include "regbench/core/regbench.hpp"
#include "regbench/methods/kalman.hpp"
#include "support/synthetic.hpp"

using namespace regbench;

namespace {

Result run(const std::string& name, const Problem& p, long budget = 10000,
           const nlohmann::json& options = nlohmann::json::object(), unsigned long seed = 1) {
  auto m = MethodRegistry::instance().create(name, options);
  Rng rng(seed);
  p.reset_evaluations();
  return m->solve(p, Budget{budget, 1}, rng);
}

std::vector<double> truth_of(const Problem& p, const synth::SyntheticSpec& spec) {
  return p.layout().to_params(spec.truth);
}

struct Nees {
  double mean = 0.0, lo = 0.0, hi = 0.0, mean_nis = 0.0;
};

// Average NEES of the final bias estimate over `trials` seeded trials of `make(seed)`.
template <class Make>
Nees monte_carlo_nees(const std::string& name, Make make, int trials,
                      const nlohmann::json& options = nlohmann::json::object()) {
  double sum = 0.0, nis = 0.0;
  int P = 0;
  for (int t = 0; t < trials; ++t) {
    const synth::SyntheticSpec spec = make(static_cast<unsigned long>(1000 + t));
    const Problem p(synth::make_dataset(spec));
    const Result r = run(name, p, 100000, options);
    const std::vector<double> truth = truth_of(p, spec);
    P = static_cast<int>(truth.size());
    Eigen::VectorXd e(P);
    for (int k = 0; k < P; ++k) e[k] = r.params[static_cast<std::size_t>(k)] - truth[static_cast<std::size_t>(k)];
    EXPECT_TRUE(r.covariance.has_value());
    sum += e.dot(r.covariance->ldlt().solve(e));
    nis += r.objective;
  }
  Nees out;
  out.mean = sum / trials;
  out.mean_nis = nis / trials;
  out.lo = chi_square_quantile_at_z(-1.959964, static_cast<double>(trials * P)) / trials;
  out.hi = chi_square_quantile_at_z(1.959964, static_cast<double>(trials * P)) / trials;
  return out;
}

const char* kBoth[] = {"ekf-bias", "askf"};

}  // namespace

// ---------------------------------------------------------------------------------------------

TEST(KalmanMethods, AreRegisteredWithDescriptionsAndOptions) {
  for (const char* name : kBoth) {
    const MethodInfo* info = MethodRegistry::instance().find(name);
    ASSERT_NE(info, nullptr) << name;
    EXPECT_FALSE(info->description.empty());
    EXPECT_NE(info->options_help.find("prior"), std::string::npos);
    EXPECT_THROW(MethodRegistry::instance().create(name, {{"prior", "flat"}}), InputError);
    EXPECT_THROW(MethodRegistry::instance().create(name, {{"iterations", 0}}), InputError);
    EXPECT_THROW(MethodRegistry::instance().create(name, {{"trace", "sometimes"}}), InputError);
  }
  EXPECT_NE(MethodRegistry::instance().find("askf")->options_help.find("accel_noise"),
            std::string::npos);
  EXPECT_NO_THROW(MethodRegistry::instance().create("ekf-bias", {{"process_noise", 0.01}}));
}

TEST(KalmanPrior, ComesFromTheBounds) {
  std::vector<Sensor> sensors = {synth::radar("A", {0, 0, 0}), synth::radar("B", {1e3, 0, 0})};
  sensors[1].bounds[0] = {100.0, 300.0};  // excludes zero: the mean is clamped to 100
  const BiasLayout layout(sensors);
  const kalman::BiasPrior u = kalman::make_bias_prior(layout, kalman::PriorKind::kUniform);
  EXPECT_NEAR(u.sigma[0], 1000.0 / std::sqrt(12.0), 1e-12);  // ±500 m
  EXPECT_NEAR(u.sigma[1], 4.0 / std::sqrt(12.0), 1e-12);     // ±2°
  EXPECT_NEAR(u.sigma[2], 200.0 / std::sqrt(12.0), 1e-12);
  EXPECT_EQ(u.mean[0], 0.0);
  EXPECT_EQ(u.mean[2], 100.0);
  const kalman::BiasPrior t = kalman::make_bias_prior(layout, kalman::PriorKind::kThreeSigma, 2.0);
  EXPECT_NEAR(t.sigma[0], 2.0 * 1000.0 / 6.0, 1e-12);
  EXPECT_NEAR(t.sigma[3], 2.0 * 4.0 / 6.0, 1e-12);
}

TEST(KalmanMethods, RecoverTheNoiseFreeCasesWithinTheirStatedResolution) {
  for (const char* name : kBoth) {
    for (const synth::SyntheticSpec& spec : {synth::conformance_spec(), synth::crossing_spec(0.0, 1)}) {
      const Problem p(synth::make_dataset(spec));
      const Result r = run(name, p);
      const std::vector<double> truth = truth_of(p, spec);
      const std::vector<double> res = MethodRegistry::instance().create(name)->stated_resolution(p);
      for (std::size_t k = 0; k < truth.size(); ++k) {
        EXPECT_LE(std::abs(r.params[k] - truth[k]), res[k])
            << name << " " << p.layout().parameter(static_cast<int>(k)).name << " " << r.message;
        // The promise is not vacuous: a few metres and hundredths of a degree at most (the CRLB
        // σ is 5–12 m and 0.01° here).
        EXPECT_LT(res[k], p.layout().parameter(static_cast<int>(k)).component == BiasComponent::kRange
                              ? 5.0 : 0.01);
      }
      EXPECT_EQ(r.termination, Termination::kConverged) << r.message;
      EXPECT_EQ(r.evaluations, p.evaluations());
    }
  }
}

TEST(KalmanMethods, TheNoiseFreeErrorIsThePriorShrinkageAndVanishesWithAWidePrior) {
  // With the prior 100× wider the posterior mean is the data's answer: an exact solver's resolution.
  const synth::SyntheticSpec spec = synth::conformance_spec();
  const Problem p(synth::make_dataset(spec));
  const std::vector<double> truth = truth_of(p, spec);
  for (const char* name : kBoth) {
    const Result narrow = run(name, p);
    const Result wide = run(name, p, 10000, {{"prior_scale", 100.0}});
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const bool range = p.layout().parameter(static_cast<int>(k)).component == BiasComponent::kRange;
      EXPECT_LT(std::abs(wide.params[k] - truth[k]), range ? 0.05 : 5e-5) << name << " " << k;
      // Shrinkage is towards the prior mean (zero): the default estimate is smaller in magnitude.
      EXPECT_LT(std::abs(narrow.params[k]), std::abs(truth[k])) << name << " " << k;
    }
  }
}

TEST(EkfBias, IsConsistentOverMonteCarloTrials) {
  const Nees n = monte_carlo_nees("ekf-bias", [](unsigned long s) { return synth::crossing_spec(1.0, s); }, 100);
  std::printf("ekf-bias crossing, 100 trials: mean NEES %.3f in [%.3f, %.3f] (P = 4); mean NIS/dof %.3f\n",
              n.mean, n.lo, n.hi, n.mean_nis);
  EXPECT_GE(n.mean, n.lo);
  EXPECT_LE(n.mean, n.hi);
  EXPECT_NEAR(n.mean_nis, 1.0, 0.1);  // per-epoch innovations against the uninflated noise
}

TEST(Askf, IsConsistentOverMonteCarloTrials) {
  const Nees n = monte_carlo_nees("askf", [](unsigned long s) { return synth::crossing_spec(1.0, s); }, 100);
  std::printf("askf crossing, 100 trials: mean NEES %.3f in [%.3f, %.3f] (P = 4); mean NIS/dof %.3f\n",
              n.mean, n.lo, n.hi, n.mean_nis);
  EXPECT_GE(n.mean, n.lo);
  EXPECT_LE(n.mean, n.hi);
}

TEST(EkfBias, WithoutTheInformationWeightInflationItIsOverconfident) {
  // Two sensors at the same scan times: every plot appears in two aligned epochs. Without dividing R
  // by the information weight 1/2 the filter counts it twice and its NEES doubles.
  const Nees n = monte_carlo_nees("ekf-bias", [](unsigned long s) { return synth::crossing_spec(1.0, s); },
                                  60, {{"inflate", false}});
  std::printf("ekf-bias crossing, inflate=false, 60 trials: mean NEES %.3f (interval [%.3f, %.3f])\n",
              n.mean, n.lo, n.hi);
  EXPECT_GT(n.mean, n.hi);
}

TEST(KalmanMethods, AreConsistentWithAsynchronousSensors) {
  // B scans every 12 s with a 3 s phase: the aligned epochs are interpolated, and askf sees the raw,
  // unaligned plots.
  auto make = [](unsigned long s) {
    synth::SyntheticSpec spec = synth::crossing_spec(1.0, s);
    spec.period_s = {10.0, 12.0};
    spec.phase_s = {0.0, 3.0};
    return spec;
  };
  for (const char* name : kBoth) {
    const Nees n = monte_carlo_nees(name, make, 60);
    std::printf("%s asynchronous crossing, 60 trials: mean NEES %.3f in [%.3f, %.3f]\n", name, n.mean,
                n.lo, n.hi);
    EXPECT_GE(n.mean, n.lo) << name;
    EXPECT_LE(n.mean, n.hi) << name;
  }
}

TEST(KalmanMethods, CoLocatedRadarsKeepThePriorInTheUnobservableDirections) {
  synth::SyntheticSpec spec = synth::crossing_spec(0.0, 1);
  spec.sensors[1].site.enu = spec.sensors[0].site.enu;  // co-located: rank 2 of 4
  const Problem p(synth::make_dataset(spec));
  const BiasLayout& L = p.layout();
  const int ar = L.index_of(0, BiasComponent::kRange), aa = L.index_of(0, BiasComponent::kAzimuth);
  const int br = L.index_of(1, BiasComponent::kRange), ba = L.index_of(1, BiasComponent::kAzimuth);
  const std::vector<double> truth = truth_of(p, spec);
  const kalman::BiasPrior prior = kalman::make_bias_prior(L, kalman::PriorKind::kUniform);
  for (const char* name : kBoth) {
    const Result r = run(name, p);
    for (double v : r.params) EXPECT_TRUE(std::isfinite(v)) << name;
    ASSERT_TRUE(r.covariance.has_value());
    const Eigen::MatrixXd& C = *r.covariance;
    EXPECT_TRUE(C.allFinite());
    // The differences are observed: recovered (noise-free) to the shrinkage of a well-determined
    // direction.
    EXPECT_NEAR(r.params[ar] - r.params[br], truth[ar] - truth[br], 1.0) << name;
    EXPECT_NEAR(r.params[aa] - r.params[ba], truth[aa] - truth[ba], 1e-3) << name;
    // The common range offset and the common rotation keep their prior variance (the mean of two
    // parameters of prior variance σ² has variance σ²/2).
    const double common_r = 0.25 * (C(ar, ar) + C(br, br) + 2 * C(ar, br));
    const double common_a = 0.25 * (C(aa, aa) + C(ba, ba) + 2 * C(aa, ba));
    EXPECT_NEAR(common_r / (0.5 * prior.sigma[ar] * prior.sigma[ar]), 1.0, 0.05) << name;
    EXPECT_NEAR(common_a / (0.5 * prior.sigma[aa] * prior.sigma[aa]), 1.0, 0.05) << name;
    // … and the common modes stay at the prior mean (zero) instead of wandering.
    EXPECT_NEAR(r.params[ar] + r.params[br], 0.0, 1.0) << name;
    // The message flags them. (askf's constant-velocity model sees a little of the common range
    // offset — it would bend a straight track — which tilts its second weak direction slightly
    // towards a range term: it names both azimuths then, not "the common azimuth offset".)
    EXPECT_NE(r.message.find("not resolved by the data"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("common range offset of A and B"), std::string::npos) << r.message;
    if (std::string(name) == "ekf-bias") {
      EXPECT_NE(r.message.find("common azimuth offset"), std::string::npos) << r.message;
    } else {
      EXPECT_NE(r.message.find("A.azimuth"), std::string::npos) << r.message;
      EXPECT_NE(r.message.find("B.azimuth"), std::string::npos) << r.message;
    }
  }
  // Separated radars: nothing flagged.
  const Problem sep(synth::make_dataset(synth::crossing_spec(0.0, 1)));
  for (const char* name : kBoth)
    EXPECT_EQ(run(name, sep).message.find("not resolved"), std::string::npos) << name;
}

TEST(KalmanMethods, StopAtTheBudgetAndSaySo) {
  const Problem p(synth::make_dataset(synth::conformance_spec()));
  for (const char* name : kBoth) {
    const Result r = run(name, p, 50);
    EXPECT_EQ(p.evaluations(), 50) << name;
    EXPECT_EQ(r.evaluations, 50) << name;
    EXPECT_EQ(r.termination, Termination::kBudget);
    EXPECT_NE(r.message.find("stopped: budget of 50"), std::string::npos) << r.message;
    EXPECT_TRUE(p.layout().within_bounds(r.params));
    const Result none = run(name, p, 0);
    EXPECT_EQ(none.evaluations, 0) << name;
    for (double v : none.params) EXPECT_EQ(v, 0.0) << name;  // the prior mean
  }
}

TEST(KalmanMethods, TraceTheEstimateAfterEveryEpochOrAtLogSpacedEpochs) {
  const Problem p(synth::make_dataset(synth::crossing_spec(1.0, 3)));
  for (const char* name : kBoth) {
    const Result r = run(name, p, 10000, {{"trace", "every"}});
    ASSERT_EQ(static_cast<long>(r.trace.size()), r.evaluations) << name;
    for (std::size_t k = 0; k < r.trace.size(); ++k) EXPECT_EQ(r.trace[k].evaluations, static_cast<long>(k) + 1);
    EXPECT_EQ(r.trace.back().params, r.params);
    EXPECT_EQ(r.trace.back().objective, r.objective);
    const Result lg = run(name, p, 10000, {{"trace", "log"}});
    ASSERT_GE(lg.trace.size(), 3u);
    EXPECT_LT(lg.trace.size(), 12u);
    EXPECT_EQ(lg.trace[0].evaluations, 1);
    EXPECT_EQ(lg.trace[1].evaluations, 2);
    EXPECT_EQ(lg.trace[2].evaluations, 5);
    EXPECT_EQ(lg.trace.back().evaluations, r.evaluations);
    EXPECT_EQ(lg.params, r.params);
    // askf traces plots, whose number grows with the data: log-spaced unless asked otherwise.
    if (std::string(name) == "askf") {
      EXPECT_EQ(run(name, p).trace.size(), lg.trace.size());
    }
    // The estimate converges: the error after the last epoch is smaller than after the tenth.
    const std::vector<double> truth = truth_of(p, synth::crossing_spec(1.0, 3));
    EXPECT_LT(std::abs(r.trace.back().params[1] - truth[1]), std::abs(r.trace[9].params[1] - truth[1]) + 1e-3);
  }
}

TEST(KalmanMethods, AreDeterministic) {
  const Problem p(synth::make_dataset(synth::crossing_spec(1.0, 5)));
  for (const char* name : kBoth) {
    const Result a = run(name, p, 10000, nlohmann::json::object(), 1);
    const Problem copy(p);
    const Result b = run(name, copy, 10000, nlohmann::json::object(), 99);
    EXPECT_EQ(a.params, b.params) << name;
    EXPECT_EQ(*a.covariance, *b.covariance) << name;
  }
}

TEST(KalmanMethods, EstimateAClockOffset) {
  // The conformance geometry (a reference radar, two targets) with C's clock 0.6 s late. (On the
  // two-radar crossing a clock offset trades against a common rotation: unobservable there.)
  synth::SyntheticSpec spec = synth::conformance_spec();
  spec.sensors[2].free[static_cast<int>(BiasComponent::kTime)] = true;
  spec.truth[2][BiasComponent::kTime] = 0.6;
  const Problem p(synth::make_dataset(spec));
  const int ct = p.layout().index_of(2, BiasComponent::kTime);
  ASSERT_GE(ct, 0);
  const std::vector<double> truth = truth_of(p, spec);
  for (const char* name : kBoth) {
    const Result r = run(name, p);
    const std::vector<double> res = MethodRegistry::instance().create(name)->stated_resolution(p);
    for (std::size_t k = 0; k < truth.size(); ++k)
      EXPECT_LE(std::abs(r.params[k] - truth[k]), res[k])
          << name << " " << p.layout().parameter(static_cast<int>(k)).name << " " << r.message;
    EXPECT_NEAR(r.params[ct], 0.6, 0.01) << name << " " << r.message;
    // With a wide prior the posterior mean is the data's answer, clock offset included. (askf less
    // exactly: with σ0 = 115 s its first plots are linearised kilometres from the truth, and an
    // EKF never relinearises the past.)
    const Result wide = run(name, p, 10000, {{"prior_scale", 100.0}});
    EXPECT_NEAR(wide.params[ct], 0.6, std::string(name) == "askf" ? 0.03 : 1e-3)
        << name << " " << wide.message;
  }
}

TEST(KalmanMethods, WorkInThreeDimensions) {
  synth::SyntheticSpec spec = synth::conformance_spec();
  spec.dimension = 3;
  for (auto& t : spec.targets) t.start.z() = 9000.0;
  for (int i = 1; i < 3; ++i) spec.sensors[i].free[static_cast<int>(BiasComponent::kElevation)] = true;
  spec.truth[1][BiasComponent::kElevation] = 0.2;
  spec.truth[2][BiasComponent::kElevation] = -0.15;
  const Problem p(synth::make_dataset(spec));
  ASSERT_EQ(p.num_parameters(), 6);
  const std::vector<double> truth = truth_of(p, spec);
  for (const char* name : kBoth) {
    const Result r = run(name, p, 10000, {{"prior_scale", 100.0}});
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const BiasComponent c = p.layout().parameter(static_cast<int>(k)).component;
      EXPECT_NEAR(r.params[k], truth[k], c == BiasComponent::kRange ? 0.05 : 5e-5)
          << name << " " << p.layout().parameter(static_cast<int>(k)).name << " " << r.message;
    }
  }
}

TEST(KalmanMethods, ProcessNoiseOptionsWidenTheCovariance) {
  const synth::SyntheticSpec spec = synth::crossing_spec(0.0, 1);
  const Problem p(synth::make_dataset(spec));
  const std::vector<double> truth = truth_of(p, spec);
  struct Case {
    const char* name;
    nlohmann::json less, more;
  };
  const Case cases[] = {{"ekf-bias", {{"process_noise", 0.0}}, {{"process_noise", 1e-3}}},
                        {"askf", {{"accel_noise", 0.0}}, {{"accel_noise", 5.0}}}};
  for (const Case& c : cases) {
    const Result a = run(c.name, p, 10000, c.less);
    const Result b = run(c.name, p, 10000, c.more);
    for (int k = 0; k < p.num_parameters(); ++k) {
      EXPECT_GT((*b.covariance)(k, k), (*a.covariance)(k, k)) << c.name << " " << k;
      // Noise-free, the estimate stays near the truth either way (within a CRLB σ: 12 m, 0.011°).
      const bool range = p.layout().parameter(k).component == BiasComponent::kRange;
      EXPECT_NEAR(b.params[static_cast<std::size_t>(k)], truth[static_cast<std::size_t>(k)], range ? 12.0 : 0.011)
          << c.name << " " << k;
    }
  }
  // ekf-bias states its bias model when it has a random walk, and only then.
  EXPECT_NE(run("ekf-bias", p, 10000, {{"process_noise", 1e-3}}).message.find("bias model: random walk"),
            std::string::npos);
  EXPECT_EQ(run("ekf-bias", p, 10000, {{"process_noise", 0.0}}).message.find("bias model"), std::string::npos);
}
