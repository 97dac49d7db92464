// `ceres-ls` with `whiten` is generalised least squares for any number of sensors:
// the contrasts of an epoch share plots, so they are whitened jointly (core PairwiseResiduals).
// On three radars in 3-D (nine free biases, synchronous scans, where the epoch-form CRLB is the
// bound of the raw plots):
//   - the reported covariance agrees with the core's CRLB component by component. Both are the
//     first-order information of the same data; they differ only in where the Jacobians are taken
//     (measured points against fused points at the truth), a relative difference of the order of
//     σ_θ in radians and σ_r/ρ (about 2e-3 here), so 2 % is generous — pair-by-pair whitening
//     counts shared plots twice and reports σ 6–23 % below the bound;
//   - over Monte Carlo trials the empirical RMSE of each component agrees with the reported σ and
//     with the CRLB σ within the sampling interval of a variance estimate: with T trials,
//     T·s²/σ² ~ χ²_T, so s/σ lies in [√(χ²_T(lo)/T), √(χ²_T(hi)/T)] (exact quantiles at
//     ±3.5 standard-normal units: a false alarm about 5e-4 per check, under 1e-2 over the 18).
#include <gtest/gtest.h>

#include <cmath>

#include "regbench/core/chi_square.hpp"
#include "regbench/core/regbench.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

synth::SyntheticSpec three_radars_3d(unsigned long seed) {
  synth::SyntheticSpec s;
  s.dimension = 3;
  s.sensors = {synth::radar("A", {0, 0, 50}), synth::radar("B", {80e3, 10e3, 300}),
               synth::radar("C", {30e3, 90e3, 800})};
  for (auto& sensor : s.sensors) sensor.free[static_cast<int>(BiasComponent::kElevation)] = true;
  s.truth.resize(3);
  const double range[] = {120.0, -200.0, 80.0}, az[] = {0.3, -0.25, 0.15}, el[] = {0.1, -0.15, 0.05};
  for (int i = 0; i < 3; ++i) {
    s.truth[i][BiasComponent::kRange] = range[i];
    s.truth[i][BiasComponent::kAzimuth] = az[i];
    s.truth[i][BiasComponent::kElevation] = el[i];
  }
  s.targets = {{{40e3, -50e3, 6000}, {0, 220, 2}},
               {{-40e3, 40e3, 9000}, {230, 0, -3}},
               {{100e3, 100e3, 11000}, {-150, -150, 0}}};
  s.duration_s = 500.0;
  s.noise_scale = 1.0;
  s.seed = seed;
  return s;
}

Result solve_whitened(const Problem& p) {
  auto method = MethodRegistry::instance().create("ceres-ls", {{"whiten", true}});
  Rng rng(1);
  p.reset_evaluations();
  return method->solve(p, Budget{10000, 1}, rng);
}

TEST(WhitenedLs, ReportedCovarianceIsTheCrlbWithThreeRadarsIn3D) {
  const auto spec = three_radars_3d(3);
  const Problem p(synth::make_dataset(spec));
  const Observability obs = analyse_observability(p, spec.truth);
  ASSERT_TRUE(obs.full_rank);
  const Result r = solve_whitened(p);
  ASSERT_TRUE(r.covariance.has_value()) << r.message;
  for (int k = 0; k < p.num_parameters(); ++k) {
    const double ratio = std::sqrt((*r.covariance)(k, k)) / obs.crlb_sigma[static_cast<std::size_t>(k)];
    std::printf("%-12s reported sigma / CRLB sigma %.4f\n", p.layout().parameter(k).name.c_str(), ratio);
    EXPECT_NEAR(ratio, 1.0, 0.02) << p.layout().parameter(k).name;
  }
}

TEST(WhitenedLs, MonteCarloSpreadAgreesWithReportedSigmaAndTheCrlb) {
  constexpr int kTrials = 200;
  const auto spec0 = three_radars_3d(1000);
  const Problem p0(synth::make_dataset(spec0));
  const int P = p0.num_parameters();
  const std::vector<double> truth = p0.layout().to_params(spec0.truth);
  const Observability obs = analyse_observability(p0, spec0.truth);
  ASSERT_TRUE(obs.full_rank);
  std::vector<double> sq(static_cast<std::size_t>(P), 0.0), var(static_cast<std::size_t>(P), 0.0);
  int with_covariance = 0;
  for (int t = 0; t < kTrials; ++t) {
    const Problem p(synth::make_dataset(three_radars_3d(1000 + static_cast<unsigned long>(t))));
    const Result r = solve_whitened(p);
    ASSERT_NE(r.termination, Termination::kFailed) << r.message;
    for (int k = 0; k < P; ++k) {
      const double e = r.params[static_cast<std::size_t>(k)] - truth[static_cast<std::size_t>(k)];
      sq[static_cast<std::size_t>(k)] += e * e;
    }
    if (!r.covariance) continue;
    ++with_covariance;
    for (int k = 0; k < P; ++k) var[static_cast<std::size_t>(k)] += (*r.covariance)(k, k);
  }
  ASSERT_EQ(with_covariance, kTrials);
  const double lo = std::sqrt(chi_square_quantile_at_z(-3.5, kTrials) / kTrials);
  const double hi = std::sqrt(chi_square_quantile_at_z(3.5, kTrials) / kTrials);
  for (int k = 0; k < P; ++k) {
    const auto q = static_cast<std::size_t>(k);
    const double rmse = std::sqrt(sq[q] / kTrials);
    const double reported = std::sqrt(var[q] / kTrials);
    const double crlb = obs.crlb_sigma[q];
    std::printf("%-12s RMSE %.4g, reported sigma %.4g, CRLB sigma %.4g: RMSE/reported %.3f, "
                "RMSE/CRLB %.3f (interval [%.3f, %.3f])\n",
                p0.layout().parameter(k).name.c_str(), rmse, reported, crlb, rmse / reported,
                rmse / crlb, lo, hi);
    EXPECT_GE(rmse / reported, lo) << p0.layout().parameter(k).name;
    EXPECT_LE(rmse / reported, hi) << p0.layout().parameter(k).name;
    EXPECT_GE(rmse / crlb, lo) << p0.layout().parameter(k).name;
    EXPECT_LE(rmse / crlb, hi) << p0.layout().parameter(k).name;
  }
}

}  // namespace
}  // namespace regbench
