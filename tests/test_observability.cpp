// Observability and the bound: the CRLB against a perfect reference, the co-located rank
// deficiency named in words, full rank for separated radars; metrics on the observable subspace.
#include <gtest/gtest.h>

#include <cmath>

#include "regbench/core/regbench.hpp"
#include "support/synthetic.hpp"

using namespace regbench;

TEST(Observability, PerfectReferenceGivesSigmaOverRootK) {
  synth::SyntheticSpec spec = synth::crossing_spec(0.0, 1);
  spec.sensors[0] = synth::radar("REF", {0, 0, 0}, 1e-6, 1e-9);
  spec.sensors[0].reference = true;
  spec.truth[0] = SensorBias{};
  Problem p(synth::make_dataset(spec));
  // Synchronous scans: every scan time gives two epochs of weight 1/2, so K = number of scans.
  const double K = 100.0;
  ASSERT_EQ(p.num_epochs(), 200);
  const Observability obs = analyse_observability(p, spec.truth);
  ASSERT_TRUE(obs.full_rank);
  ASSERT_EQ(obs.num_parameters, 2);
  EXPECT_NEAR(obs.crlb_sigma[0], 50.0 / std::sqrt(K), 1e-4 * 50.0 / std::sqrt(K));
  EXPECT_NEAR(obs.crlb_sigma[1], 0.1 / std::sqrt(K), 1e-4 * 0.1 / std::sqrt(K));
}

TEST(Observability, ColocatedRadarsAreRankTwoOfFourWithTheCommonModesNamed) {
  synth::SyntheticSpec spec = synth::crossing_spec(0.0, 1);
  spec.sensors[1].site.enu = Vec3::Zero();
  Problem p(synth::make_dataset(spec));
  const Observability obs = analyse_observability(p, spec.truth);
  EXPECT_EQ(obs.num_parameters, 4);
  EXPECT_EQ(obs.rank, 2);
  EXPECT_FALSE(obs.full_rank);
  EXPECT_TRUE(std::isinf(obs.condition));
  ASSERT_EQ(obs.unobservable.size(), 2u);
  std::vector<std::string> words = {obs.unobservable[0].words, obs.unobservable[1].words};
  std::sort(words.begin(), words.end());
  EXPECT_EQ(words[0], "the common azimuth offset (a common rotation) of A and B");
  EXPECT_EQ(words[1], "the common range offset of A and B");
  for (double s : obs.crlb_sigma) EXPECT_TRUE(std::isnan(s));
  // The difference is still observable: an error along the common range mode is invisible.
  const std::vector<double> err = {10.0, 0.0, 10.0, 0.0};
  const std::vector<double> seen = observable_error(obs, err);
  for (double e : seen) EXPECT_NEAR(e, 0.0, 1e-9);
  const std::vector<double> err2 = {10.0, 0.0, -10.0, 0.0};
  const std::vector<double> seen2 = observable_error(obs, err2);
  EXPECT_NEAR(seen2[0], 10.0, 1e-9);
  EXPECT_NEAR(seen2[2], -10.0, 1e-9);
}

TEST(Observability, SeparatedRadarsAreFullRankAndTheWeakestDirectionIsNamed) {
  synth::SyntheticSpec spec = synth::crossing_spec(0.0, 1);
  Problem p(synth::make_dataset(spec));
  const Observability obs = analyse_observability(p, spec.truth);
  EXPECT_TRUE(obs.full_rank);
  EXPECT_EQ(obs.rank, 4);
  EXPECT_TRUE(std::isfinite(obs.condition));
  for (double s : obs.crlb_sigma) EXPECT_TRUE(std::isfinite(s) && s > 0.0);
  ASSERT_FALSE(obs.weak.empty());
  EXPECT_FALSE(obs.weak[0].words.empty());
  EXPECT_FALSE(obs.summary().empty());
}

TEST(Metrics, PairFiguresAndResidualRms) {
  // Co-located radars: before registration the range difference is b_A − b_B = 500 m and the
  // azimuth difference 0.8°, exactly; after correcting with the truth both vanish.
  synth::SyntheticSpec spec = synth::crossing_spec(0.0, 1);
  spec.sensors[1].site.enu = Vec3::Zero();
  Problem p(synth::make_dataset(spec));
  const Biases zero(2);
  const PairFigures before = pair_figures(p, zero);
  EXPECT_NEAR(before.range_mean_m, 500.0, 1e-6);
  EXPECT_NEAR(before.range_rms_m, 500.0, 1e-6);
  EXPECT_NEAR(before.azimuth_mean_deg, 0.8, 1e-9);
  const PairFigures after = pair_figures(p, spec.truth);
  EXPECT_NEAR(after.range_mean_m, 0.0, 1e-6);
  EXPECT_NEAR(after.azimuth_rms_deg, 0.0, 1e-9);
  EXPECT_NEAR(residual_rms(p, spec.truth), 0.0, 1e-6);
  EXPECT_GT(residual_rms(p, zero), 500.0);
}
