// Objectives: the paper's fitness on a hand-computed example, the trig-free hot path against the
// direct formula, the pairwise least-squares identity and Jacobians, ML residuals, counting.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "regbench/core/regbench.hpp"
#include "support/synthetic.hpp"

using namespace regbench;

namespace {
// A plot of `sensor` at time t that puts the target at common-frame point (x, y).
Plot plot_at(const Dataset& d, int sensor, double t, double x, double y) {
  const Polar p = true_polar(d.placements()[static_cast<std::size_t>(sensor)], 2, Vec3(x, y, 0.0));
  return {sensor, 0, t, p.range_m, p.azimuth_deg, 0.0};
}

// Three sensors, synchronous plots at t = 0 and t = 10 (2 nodes each: linear splines).
// Points at t = 0: A (0, 1000), B (0, 1100), C (0, 1300); at t = 10: A (0, 2000), B (0, 2050),
// C (0, 2000). A sits at the origin, B at (1000, 0), C at (0, −1000).
Dataset hand_example(int sensors) {
  Dataset d;
  d.dimension = 2;
  d.sensors = {synth::radar("A", {0, 0, 0}), synth::radar("B", {1000, 0, 0}),
               synth::radar("C", {0, -1000, 0})};
  d.sensors.resize(sensors);
  const double y0[3] = {1000, 1100, 1300}, y1[3] = {2000, 2050, 2000};
  for (int i = 0; i < sensors; ++i) {
    d.plots.push_back(plot_at(d, i, 0.0, 0.0, y0[i]));
    d.plots.push_back(plot_at(d, i, 10.0, 0.0, y1[i]));
  }
  return d;
}
}  // namespace

TEST(PaperObjective, HandComputedTwoSensors) {
  Problem p(hand_example(2));
  ASSERT_EQ(p.num_epochs(), 4);  // M = M_A + M_B = 2 + 2
  PaperObjective f(p);
  std::vector<double> x(p.num_parameters(), 0.0);
  // ΔD_A = ΔD_B = (100 + 100 + 50 + 50) / (1 · 4) = 75; fitness = 1 / 75.
  EXPECT_NEAR(f.mean_distance(x), 75.0, 1e-9);
  EXPECT_NEAR(f.fitness(x.data()), 1.0 / 75.0, 1e-12);
}

TEST(PaperObjective, HandComputedThreeSensorsWithABias) {
  Problem p(hand_example(3));
  ASSERT_EQ(p.num_epochs(), 6);
  PaperObjective f(p);
  std::vector<double> x(p.num_parameters(), 0.0);
  // t = 0: d_AB = 100, d_AC = 300, d_BC = 200; t = 10: 50, 0, 50. Each time appears 3 times.
  // ΔD_i = Σ_{j≠i} Σ_k d / (2 · 6): ΔD_A = 3(400 + 50)/12, ΔD_B = 3(300 + 100)/12,
  // ΔD_C = 3(500 + 50)/12; mean = (450 + 400 + 550)/12 = 116.67.
  EXPECT_NEAR(f.mean_distance(x), 1400.0 / 12.0, 1e-9);
  // A range bias of −100 m on A (at the origin, so radial) moves A's points to (0, 1100) and
  // (0, 2100): distances 0, 200, 200 and 50, 100, 50 → mean (400 + 200)/6 = 100.
  x[p.layout().index_of(0, BiasComponent::kRange)] = -100.0;
  EXPECT_NEAR(f.mean_distance(x), 100.0, 1e-9);
}

TEST(PaperObjective, TrigFreeHotPathEqualsDirectFormula) {
  // 3-D, WGS-84 (rotated sensor frames), four sensors, gains and elevation free.
  Dataset d;
  d.dimension = 3;
  d.frame = FrameKind::kWgs84;
  const double lat[4] = {31.0, 31.4, 30.7, 31.2}, lon[4] = {117.0, 117.9, 117.5, 116.4};
  for (int i = 0; i < 4; ++i) {
    Sensor s = synth::radar(std::string(1, static_cast<char>('A' + i)), Vec3::Zero());
    s.site.geodetic = {lat[i], lon[i], 100.0 * i};
    s.free = {true, true, true, true, false};
    d.sensors.push_back(s);
  }
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto pl = d.placements();
  for (int t = 0; t < 3; ++t) {
    const Vec3 x0(20e3 * u(rng), 30e3 * u(rng), 8000.0 + 1000 * t);
    const Vec3 v(150 * u(rng), 200 * u(rng), 0.0);
    for (int i = 0; i < 4; ++i)
      for (double tt = 0.3 * i; tt < 600; tt += 8.0) {
        const Polar q = true_polar(pl[i], 3, x0 + tt * v);
        d.plots.push_back({i, t, tt, q.range_m + 30 * u(rng), q.azimuth_deg, q.elevation_deg});
      }
  }
  Problem p(d);
  PaperObjective f(p);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> x;
    for (const auto& par : p.layout().parameters())
      x.push_back(par.bounds.lower + (par.bounds.upper - par.bounds.lower) * 0.5 * (1 + u(rng)));
    const double fast = f.mean_distance(x), direct = f.mean_distance_direct(x.data());
    EXPECT_NEAR(fast, direct, 1e-9 * direct) << trial;
  }
  EXPECT_EQ(p.evaluations(), 40);
  // The fused two-sensor kernel: sensors 1 and 2 only, with the common origin at a third place so
  // that both sensors' frames are rotated.
  Dataset d2 = d;
  d2.sensors = {d.sensors[1], d.sensors[2]};
  d2.has_common_origin = true;
  d2.common_origin = d.sensors[0].site.geodetic;
  d2.plots.clear();
  for (const Plot& pl2 : d.plots)
    if (pl2.sensor == 1 || pl2.sensor == 2) {
      Plot q = pl2;
      q.sensor -= 1;
      d2.plots.push_back(q);
    }
  Problem p2(d2);
  ASSERT_FALSE(p2.placements()[0].identity_rotation);
  ASSERT_FALSE(p2.placements()[1].identity_rotation);
  PaperObjective f2(p2);
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<double> x;
    for (const auto& par : p2.layout().parameters())
      x.push_back(par.bounds.lower + (par.bounds.upper - par.bounds.lower) * 0.5 * (1 + u(rng)));
    EXPECT_NEAR(f2.mean_distance(x), f2.mean_distance_direct(x.data()), 1e-9 * f2.mean_distance(x));
  }
}

TEST(PaperObjective, ShiftedClockOffsetPathEqualsDirectFormula) {
  synth::SyntheticSpec spec = synth::crossing_spec(1.0, 5);
  spec.sensors[1].free[static_cast<int>(BiasComponent::kTime)] = true;
  spec.phase_s = {0.0, 3.0};
  Problem p(synth::make_dataset(spec));
  PaperObjective f(p);
  std::vector<double> x = {100.0, 0.2, -50.0, 0.1, 0.7};
  EXPECT_NEAR(f.mean_distance(x), f.mean_distance_direct(x.data()), 1e-9 * f.mean_distance(x));
}

TEST(PairwiseResiduals, SumOfSquaresIsThePairwiseSumAndJacobianMatchesFiniteDifferences) {
  synth::SyntheticSpec spec = synth::conformance_spec();
  spec.sensors[0].reference = false;  // all three free: 6 parameters
  spec.noise_scale = 1.0;
  for (auto& s : spec.sensors) s.free[static_cast<int>(BiasComponent::kRangeGain)] = true;
  Problem p(synth::make_dataset(spec));
  for (bool whiten : {false, true}) {
    PairwiseResiduals ls(p, {whiten});
    std::vector<double> x(p.num_parameters());
    for (int k = 0; k < p.num_parameters(); ++k)
      x[k] = 0.3 * p.layout().parameter(k).bounds.upper * ((k % 3) - 1);
    std::vector<double> r(ls.num_residuals()), J(static_cast<std::size_t>(ls.num_residuals()) * x.size());
    ls.evaluate(x.data(), r.data(), J.data());
    if (!whiten) {
      // Σ_{i<j} ‖p_i − p_j‖² by the direct formula.
      const Biases b = p.layout().to_biases(x);
      double direct = 0.0;
      for (int k = 0; k < p.num_epochs(); ++k)
        for (int i = 0; i < 3; ++i)
          for (int j = i + 1; j < 3; ++j)
            if (p.aligned().sensors[i].present[k] != 0.0 && p.aligned().sensors[j].present[k] != 0.0)
              direct += (p.corrected_point(i, k, b[i]) - p.corrected_point(j, k, b[j])).squaredNorm();
      EXPECT_NEAR(ls.sum_of_squares(x.data()), direct, 1e-9 * direct);
    }
    for (std::size_t c = 0; c < x.size(); ++c) {
      const double h = std::max(1e-6, 1e-5 * std::abs(p.layout().parameter(static_cast<int>(c)).bounds.upper));
      std::vector<double> xp = x, xm = x, rp(r.size()), rm(r.size());
      xp[c] += h;
      xm[c] -= h;
      ls.evaluate(xp.data(), rp.data(), nullptr);
      ls.evaluate(xm.data(), rm.data(), nullptr);
      for (std::size_t q = 0; q < r.size(); q += 7) {
        const double fd = (rp[q] - rm[q]) / (2 * h);
        const double an = J[q * x.size() + c];
        EXPECT_NEAR(an, fd, 1e-5 * (1.0 + std::abs(fd))) << "whiten " << whiten << " param " << c << " row " << q;
      }
    }
  }
}

TEST(MlResiduals, VanishAtTheTruthWithoutNoise) {
  synth::SyntheticSpec spec = synth::crossing_spec(0.0, 1);
  Problem p(synth::make_dataset(spec));
  MlResiduals ml(p);
  const std::vector<double> truth = p.layout().to_params(spec.truth);
  EXPECT_LT(ml.profile_sum_of_squares(truth.data()), 1e-10);
  std::vector<double> off = truth;
  off[0] += 50.0;
  EXPECT_GT(ml.profile_sum_of_squares(off.data()), 1.0);
  EXPECT_EQ(p.evaluations(), 2);
}
