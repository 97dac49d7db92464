// The short-track alignment (short_track_alignment.hpp) on the sparse plots of a few-second
// recording: four 3-D radars with 4.0–5.5 s scans at different phases, each seeing every aircraft
// twice (the five-radar recording's situation, where splines cannot run).
//
//  - Exactness against the truth: without noise and bias the carried samples are the truth's
//    measurements at the epoch (constant velocity is exact), by the fitted and by the reported
//    velocity; the clock-offset spline's rate is the truth's range rate.
//  - Auto chooses short-track here and spline on long tracks, and says so.
//  - Statistics over independent trials: ceres-ml on the short-track epochs is unbiased and its
//    stated σ is honest (χ² of the normalised errors), and never below the raw-plot bound
//    (raw_plot_bound.hpp: no unbiased estimator beats it).
//  - Hostile input: a reported-velocity list of the wrong length; windows without any velocity.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "regbench/core/measurement_model.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/short_track_alignment.hpp"
#include "support/synthetic.hpp"

namespace regbench {
namespace {

// Four radars around a 200 km area, 40 level or climbing aircraft, 6.2 s of data: every radar has
// two plots of each aircraft (scans 4.0, 4.5, 5.0, 5.5 s; phases 0.0, 1.1, 1.0, 0.6 s).
synth::SyntheticSpec sparse_spec(double noise, unsigned long seed, double climb_mps = 5.0) {
  synth::SyntheticSpec s;
  s.dimension = 3;
  s.sensors = {synth::radar("A", {0, 0, 0}, 30.0, 0.03, 0.05), synth::radar("B", {120e3, 10e3, 500}, 30.0, 0.03, 0.05),
               synth::radar("C", {40e3, 130e3, 200}, 30.0, 0.03, 0.05), synth::radar("D", {150e3, 140e3, 800}, 30.0, 0.03, 0.05)};
  s.truth.resize(4);
  const double range[] = {150.0, -220.0, 90.0, 260.0}, az[] = {0.15, -0.25, 0.30, -0.10};
  for (int i = 0; i < 4; ++i) {
    s.truth[i][BiasComponent::kRange] = range[i];
    s.truth[i][BiasComponent::kAzimuth] = az[i];
  }
  std::mt19937_64 g(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int k = 0; k < 40; ++k) {
    const double heading = 2.0 * M_PI * u(g), speed = 180.0 + 80.0 * u(g);
    s.targets.push_back({{-40e3 + 230e3 * u(g), -40e3 + 230e3 * u(g), 7000.0 + 5000.0 * u(g)},
                         {speed * std::sin(heading), speed * std::cos(heading), (k % 3 == 0) ? climb_mps : 0.0}});
  }
  s.period_s = {4.0, 4.5, 5.0, 5.5};
  s.phase_s = {0.0, 1.1, 1.0, 0.6};
  s.duration_s = 6.2;
  s.noise_scale = noise;
  s.seed = seed;
  return s;
}

// The truth's measurement of sensor i at time t (zero bias), through the core's geometry.
Polar truth_measurement(const synth::SyntheticSpec& s, const Dataset& d, int sensor, int target, double t) {
  const auto pl = d.placements();
  const Vec3 x = s.targets[target].start + t * s.targets[target].velocity;
  return true_polar(pl[sensor], d.dimension, x);
}

synth::SyntheticSpec without_bias(synth::SyntheticSpec s) {
  for (auto& b : s.truth) b = SensorBias{};
  return s;
}

TEST(ShortTrackAlignment, AutoChoosesShortTrackForSparsePlotsAndSaysSo) {
  const Dataset d = synth::make_dataset(sparse_spec(1.0, 1));
  for (int i = 0; i < 4; ++i) {
    int n = 0;
    for (const Plot& p : d.plots) n += (p.sensor == i && p.target == 0) ? 1 : 0;
    ASSERT_EQ(n, 2) << "the scenario must give two plots per radar and aircraft";
  }
  const AlignedData a = align(d);
  EXPECT_EQ(a.mode_used, "short-track");
  ASSERT_FALSE(a.notes.empty());
  EXPECT_NE(a.notes.front().find("short-track"), std::string::npos) << a.notes.front();
  EXPECT_EQ(static_cast<int>(a.windows.size()), 40);
  EXPECT_EQ(a.num_epochs(), 40 * 8);  // every plot is an epoch (M = Σ M_i)
  // Long tracks: exactly the spline alignment.
  synth::SyntheticSpec longer = sparse_spec(1.0, 1);
  longer.duration_s = 120.0;
  const Dataset dl = synth::make_dataset(longer);
  const AlignedData al = align(dl), as = align_splines(dl);
  EXPECT_EQ(al.mode_used, "spline");
  EXPECT_EQ(al.num_epochs(), as.num_epochs());
  EXPECT_EQ(al.info_weight, as.info_weight);
}

TEST(ShortTrackAlignment, NoiseFreeSamplesAreTheTruthAtTheEpochByTheFit) {
  const synth::SyntheticSpec s = without_bias(sparse_spec(0.0, 1));
  const Dataset d = synth::make_dataset(s);
  AlignmentOptions o;
  o.mode = AlignmentMode::kShortTrack;
  o.short_track.velocity = VelocitySource::kFit;
  const AlignedData a = align(d, o);
  ASSERT_EQ(a.num_epochs(), 40 * 8);
  for (int k = 0; k < a.num_epochs(); ++k)
    for (int i = 0; i < 4; ++i) {
      if (a.sensors[i].present[k] == 0.0) continue;
      const Polar q = truth_measurement(s, d, i, a.windows[a.window[k]].target, a.time_s[k]);
      // The spline of h(p(t)) on a 0.5 s grid: its error is O(h⁴ · d⁴r/dt⁴), far below 1 mm here.
      EXPECT_NEAR(a.sensors[i].range_m[k], q.range_m, 1e-3);
      EXPECT_NEAR(a.sensors[i].azimuth_deg[k], q.azimuth_deg, 1e-7);
      EXPECT_NEAR(a.sensors[i].elevation_deg[k], q.elevation_deg, 1e-7);
    }
}

// The same four radars as Mode S radars with Mode C heights (range–azimuth–height, σ_h 25 m).
synth::SyntheticSpec with_height_radars(synth::SyntheticSpec s) {
  for (Sensor& sensor : s.sensors) {
    sensor.measurement = MeasurementKind::kSlantRangeAzimuthHeight;
    sensor.sigma.height_m = 25.0;
  }
  return s;
}

TEST(ShortTrackAlignment, HeightRadarsCarryTheTruthHeight) {
  const synth::SyntheticSpec s = with_height_radars(without_bias(sparse_spec(0.0, 1)));
  const Dataset d = synth::make_dataset(s);
  const AlignedData a = align(d);
  ASSERT_EQ(a.mode_used, "short-track");
  ASSERT_EQ(a.num_epochs(), 40 * 8);
  for (int k = 0; k < a.num_epochs(); ++k)
    for (int i = 0; i < 4; ++i) {
      ASSERT_TRUE(a.sensors[i].measures_height);
      ASSERT_EQ(a.sensors[i].height_m.size(), a.sensors[i].range_m.size());
      if (a.sensors[i].present[k] == 0.0) continue;
      const int target = a.windows[a.window[k]].target;
      const Polar q = truth_measurement(s, d, i, target, a.time_s[k]);
      const Vec3 x = s.targets[target].start + a.time_s[k] * s.targets[target].velocity;
      EXPECT_NEAR(a.sensors[i].range_m[k], q.range_m, 1e-3);
      EXPECT_NEAR(a.sensors[i].azimuth_deg[k], q.azimuth_deg, 1e-7);
      EXPECT_NEAR(a.sensors[i].height_m[k], x.z(), 1e-3);  // the flat frame's height is its up
      EXPECT_NEAR(a.sensors[i].elevation_deg[k], q.elevation_deg, 1e-6);
    }
}

TEST(ShortTrackAlignment, TwoDimensionalSamplesAreTheTruthToo) {
  synth::SyntheticSpec s = without_bias(sparse_spec(0.0, 1, 0.0));
  s.dimension = 2;
  for (auto& t : s.targets) t.start.z() = 0.0;
  const Dataset d = synth::make_dataset(s);
  const AlignedData a = align(d);
  ASSERT_EQ(a.mode_used, "short-track");
  for (int k = 0; k < a.num_epochs(); ++k)
    for (int i = 0; i < 4; ++i) {
      if (a.sensors[i].present[k] == 0.0) continue;
      const Polar q = truth_measurement(s, d, i, a.windows[a.window[k]].target, a.time_s[k]);
      EXPECT_NEAR(a.sensors[i].range_m[k], q.range_m, 1e-3);
      EXPECT_NEAR(a.sensors[i].azimuth_deg[k], q.azimuth_deg, 1e-7);
      EXPECT_EQ(a.sensors[i].elevation_deg[k], 0.0);
    }
}

TEST(ShortTrackAlignment, CoLocatedRadarsStayRankDeficient) {
  // B at A's site: only the differences of their biases are observable, with short tracks as with
  // long ones (docs/bounds.md §1); the alignment must not invent information.
  synth::SyntheticSpec s = sparse_spec(1.0, 3);
  s.sensors.resize(2);
  s.truth.resize(2);
  s.period_s.resize(2);
  s.phase_s.resize(2);
  s.sensors[1].site.enu = s.sensors[0].site.enu;
  const Problem p(synth::make_dataset(s));
  ASSERT_EQ(p.aligned().mode_used, "short-track");
  const Observability obs = analyse_observability(p, Biases(2));
  EXPECT_FALSE(obs.full_rank);
  EXPECT_EQ(obs.rank, 2);
}

TEST(ShortTrackAlignment, ReportedVelocityCarriesSinglePlotsExactly) {
  // One plot per radar (2.4 s of data): no fit is possible; the reported ground velocity of level
  // aircraft carries them.
  synth::SyntheticSpec s = without_bias(sparse_spec(0.0, 1, 0.0));
  s.duration_s = 2.4;
  const Dataset d = synth::make_dataset(s);
  AlignmentOptions o;
  o.mode = AlignmentMode::kShortTrack;
  EXPECT_THROW(align(d, o), InputError) << "no velocity at all: nothing can be carried";
  for (const Plot& p : d.plots) {
    const Vec3 v = s.targets[p.target].velocity;
    o.short_track.reported.push_back({std::hypot(v.x(), v.y()), rad_to_deg(std::atan2(v.x(), v.y()))});
  }
  const AlignedData a = align(d, o);
  EXPECT_EQ(a.num_epochs(), static_cast<int>(d.plots.size()));
  for (int k = 0; k < a.num_epochs(); ++k)
    for (int i = 0; i < 4; ++i) {
      if (a.sensors[i].present[k] == 0.0) continue;
      const Polar q = truth_measurement(s, d, i, a.windows[a.window[k]].target, a.time_s[k]);
      EXPECT_NEAR(a.sensors[i].range_m[k], q.range_m, 1e-3);
      EXPECT_NEAR(a.sensors[i].azimuth_deg[k], q.azimuth_deg, 1e-7);
    }
  o.short_track.reported.pop_back();
  EXPECT_THROW(align(d, o), InputError) << "a list not parallel to the plots";
}

TEST(ShortTrackAlignment, ClockSplineRateIsTheTruthRangeRate) {
  synth::SyntheticSpec s = without_bias(sparse_spec(0.0, 1));
  for (auto& sensor : s.sensors) {
    sensor.free[static_cast<int>(BiasComponent::kTime)] = true;
    sensor.bounds[static_cast<int>(BiasComponent::kTime)] = {-1.0, 1.0};
  }
  const Dataset d = synth::make_dataset(s);
  AlignmentOptions o;
  o.mode = AlignmentMode::kShortTrack;
  const AlignedData a = align(d, o);
  for (int k = 0; k < a.num_epochs(); k += 7)
    for (int i = 0; i < 4; ++i) {
      if (a.sensors[i].present[k] == 0.0) continue;
      const TrackSplines& sp = a.splines[a.window[k]][i];
      const int target = a.windows[a.window[k]].target;
      for (double bt : {-1.0, 0.0, 1.0}) {
        const double t = a.time_s[k] + bt, h = 1e-3;
        ASSERT_TRUE(sp.range_m.contains(t)) << "the clock bounds must stay inside the spline";
        const double rate = (truth_measurement(s, d, i, target, t + h).range_m -
                             truth_measurement(s, d, i, target, t - h).range_m) / (2 * h);
        EXPECT_NEAR(sp.range_m.derivative(t), rate, 1e-3);
        EXPECT_NEAR(sp.range_m.evaluate(t), truth_measurement(s, d, i, target, t).range_m, 1e-3);
      }
    }
}

// Over independent noise draws: ceres-ml on the short-track epochs. The normalised errors
// z = (estimate − truth)/σ_stated of the 8 free components: their mean over trials within
// 4/√T (a 4-sigma test of unbiasedness when σ_stated is right or conservative), Σz²/(T·8) below
// the χ²(T·8) 99.9 % quantile / (T·8) times 1.3 (the pseudo-likelihood's allowance, as in
// test_ceres_ml_clock), and σ_stated never below the raw-plot bound's σ.
void expect_unbiased_with_honest_sigma(bool height_radars) {
  constexpr int kTrials = 16;
  double sum_z2 = 0.0;
  int n = 0;
  std::vector<double> mean_z(8, 0.0);
  for (int t = 0; t < kTrials; ++t) {
    const synth::SyntheticSpec spec =
        height_radars ? with_height_radars(sparse_spec(1.0, 200 + t)) : sparse_spec(1.0, 200 + t);
    const Problem p(synth::make_dataset(spec));
    ASSERT_EQ(p.aligned().mode_used, "short-track");
    auto m = MethodRegistry::instance().create("ceres-ml", nlohmann::json::object());
    Rng rng(1);
    Budget budget;
    budget.max_evaluations = 2000;
    const Result r = m->solve(p, budget, rng);
    ASSERT_TRUE(r.covariance.has_value()) << r.message;
    const std::vector<double> truth = p.layout().to_params(spec.truth);
    const RawPlotBound bound = selected_raw_plot_bound(p, r.biases);
    ASSERT_EQ(p.num_parameters(), 8);
    for (int k = 0; k < 8; ++k) {
      const double sigma = std::sqrt((*r.covariance)(k, k));
      const double z = (r.params[k] - truth[k]) / sigma;
      mean_z[k] += z / kTrials;
      sum_z2 += z * z;
      ++n;
      if (bound.information.full_rank) {
        EXPECT_GE(sigma, 0.95 * bound.information.crlb_sigma[k]) << "stated sigma below the raw-plot bound, k=" << k;
      }
    }
  }
  // χ²(128) 99.9 % quantile: 181.99.
  std::printf("short-track ceres-ml: sum z^2 / n = %.3f over %d components\n", sum_z2 / n, n);
  EXPECT_LT(sum_z2, 1.3 * 181.99);
  for (int k = 0; k < 8; ++k) EXPECT_LT(std::abs(mean_z[k]), 4.0 / std::sqrt(static_cast<double>(kTrials))) << k;
}

TEST(ShortTrackAlignment, CeresMlIsUnbiasedWithHonestSigmaOnSparse3dPlots) { expect_unbiased_with_honest_sigma(false); }

TEST(ShortTrackAlignment, CeresMlIsUnbiasedWithHonestSigmaOnSparseHeightRadars) {
  expect_unbiased_with_honest_sigma(true);
}

}  // namespace
}  // namespace regbench
