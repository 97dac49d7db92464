// Observability and the bound: the CRLB against a perfect reference, the co-located rank
// deficiency named in words, full rank for separated radars; metrics on the observable subspace.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "regbench/core/raw_plot_bound.hpp"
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

namespace {

// A and B see targets 0 and 1; C sees only target 2, which no other sensor sees. C's clock offset
// is free too; scans asynchronous. `with_c` false: the same plots without C.
Dataset isolated_radar_dataset(bool with_c) {
  synth::SyntheticSpec s;
  s.dimension = 2;
  s.sensors = {synth::radar("A", {0, 0, 0}, 30.0, 0.05), synth::radar("B", {70e3, 5e3, 0}, 40.0, 0.05),
               synth::radar("C", {30e3, 90e3, 0}, 50.0, 0.08)};
  Sensor& c = s.sensors[2];
  c.free[static_cast<int>(BiasComponent::kTime)] = true;
  c.bounds[static_cast<int>(BiasComponent::kTime)] = {-4.0, 4.0};
  s.truth.resize(3);
  s.truth[0][BiasComponent::kRange] = 120.0;
  s.truth[1][BiasComponent::kAzimuth] = -0.2;
  s.truth[2][BiasComponent::kRange] = 250.0;
  s.truth[2][BiasComponent::kAzimuth] = 0.3;
  s.truth[2][BiasComponent::kTime] = 1.5;
  s.targets = {{{20e3, -60e3, 0}, {30, 210, 0}}, {{80e3, 70e3, 0}, {-180, -90, 0}}, {{10e3, 140e3, 0}, {220, 20, 0}}};
  s.period_s = {10.0, 7.0, 4.0};
  s.phase_s = {0.0, 2.0, 1.0};
  s.duration_s = 600.0;
  s.noise_scale = 1.0;
  s.seed = 21;
  Dataset d = synth::make_dataset(s);
  std::vector<Plot> kept;
  for (const Plot& p : d.plots) {
    const bool c_plot = p.sensor == 2;
    if (c_plot ? p.target == 2 : p.target != 2) kept.push_back(p);
  }
  d.plots = std::move(kept);
  if (!with_c) {
    d.sensors.pop_back();
    d.plots.erase(std::remove_if(d.plots.begin(), d.plots.end(), [](const Plot& p) { return p.sensor == 2; }),
                  d.plots.end());
  }
  return d;
}

std::vector<std::string> sorted_words(const Observability& obs) {
  std::vector<std::string> words;
  for (const auto& d : obs.unobservable) words.push_back(d.words);
  std::sort(words.begin(), words.end());
  return words;
}

// A's and B's σ with C beside them equal their σ without C: C's information and its target's
// are their own, so J_b is block diagonal.
void expect_a_and_b_as_without_c(const Observability& with_c, const Observability& without_c) {
  ASSERT_EQ(without_c.num_parameters, 4);
  ASSERT_TRUE(without_c.full_rank);
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(with_c.crlb_sigma[k], without_c.crlb_sigma[k], 1e-6 * without_c.crlb_sigma[k]) << k;
}

}  // namespace

// The epoch model: C is never present at an epoch with another sensor, so every component of C
// has no information at all.
TEST(Observability, ARadarSeenByNoCommonTargetKnowsNothingInTheEpochModel) {
  const Problem p(isolated_radar_dataset(true));
  const Observability obs = analyse_observability(p, Biases(3));
  EXPECT_EQ(obs.num_parameters, 7);
  EXPECT_EQ(obs.rank, 4);
  EXPECT_EQ(sorted_words(obs), (std::vector<std::string>{"the azimuth offset (a common rotation) of C",
                                                         "the clock offset of C", "the range offset of C"}));
  for (int k = 4; k < 7; ++k) EXPECT_TRUE(std::isnan(obs.crlb_sigma[k])) << k;
  const Problem ab(isolated_radar_dataset(false));
  expect_a_and_b_as_without_c(obs, analyse_observability(ab, Biases(2)));
}

// The raw-plot model: C's plots of its constant-velocity target determine its range offset (a
// range offset bends the straight track) but not its azimuth (a rotation about C keeps it straight)
// nor its clock (a shift in time keeps it a constant velocity). Those two are left at rounding
// level, not zero, by the elimination of C's target: Jacobi scaling alone made them look healthy
// (rank 7 of 7, C's azimuth with a bound of thousands of degrees).
TEST(RawPlotBound, ARadarSeenByNoCommonTargetKeepsOnlyWhatItsOwnTrackDetermines) {
  const Problem p(isolated_radar_dataset(true));
  const RawPlotBound raw = selected_raw_plot_bound(p, Biases(3));
  EXPECT_EQ(raw.information.rank, 5);
  EXPECT_EQ(sorted_words(raw.information),
            (std::vector<std::string>{"the azimuth offset (a common rotation) of C", "the clock offset of C"}));
  EXPECT_TRUE(std::isfinite(raw.information.crlb_sigma[4]));
  EXPECT_TRUE(std::isnan(raw.information.crlb_sigma[5]));
  EXPECT_TRUE(std::isnan(raw.information.crlb_sigma[6]));
  const Problem ab(isolated_radar_dataset(false));
  expect_a_and_b_as_without_c(raw.information, selected_raw_plot_bound(ab, Biases(2)).information);
}

// ml-track on that problem says rank_deficient and gives σ for what the data determine only.
TEST(RawPlotBound, MlTrackStatesTheSigmaOfWhatARadarSeenByNoCommonTargetDetermines) {
  const Problem p(isolated_radar_dataset(true));
  auto method = MethodRegistry::instance().create("ml-track");
  Rng rng(3);
  const Result r = method->solve(p, Budget{10000, 1}, rng);
  EXPECT_EQ(r.termination, Termination::kRankDeficient) << r.message;
  ASSERT_TRUE(r.covariance.has_value()) << r.message;
  for (int k = 0; k < 5; ++k) EXPECT_TRUE((*r.covariance)(k, k) > 0.0) << k << ": " << r.message;
  EXPECT_TRUE(std::isnan((*r.covariance)(5, 5)));
  EXPECT_TRUE(std::isnan((*r.covariance)(6, 6)));
  EXPECT_NE(r.message.find("unobservable: the azimuth offset (a common rotation) of C"), std::string::npos)
      << r.message;
}
