// Time registration: splines, azimuth wrap, M = Σ M_i, the gap rule, no overlap.
#include <gtest/gtest.h>

#include <cmath>

#include "regbench/core/regbench.hpp"
#include "support/synthetic.hpp"

using namespace regbench;

TEST(Spline, ExactOnCubicPolynomials) {
  const auto f = [](double t) { return 2.0 - 0.5 * t + 0.03 * t * t - 0.0007 * t * t * t; };
  const auto df = [](double t) { return -0.5 + 0.06 * t - 0.0021 * t * t; };
  std::vector<double> t = {0.0, 1.3, 2.0, 4.5, 5.1, 7.9, 9.0, 12.2};  // uneven spacing
  std::vector<double> y;
  for (double v : t) y.push_back(f(v));
  CubicSpline s(t, y);
  for (double v = 0.0; v <= 12.2; v += 0.137) {
    EXPECT_NEAR(s.evaluate(v), f(v), 1e-10) << v;
    EXPECT_NEAR(s.derivative(v), df(v), 1e-9) << v;
  }
  // Four nodes: still exact (the smallest not-a-knot system).
  CubicSpline s4({0.0, 1.0, 3.0, 4.0}, {f(0.0), f(1.0), f(3.0), f(4.0)});
  EXPECT_NEAR(s4.evaluate(2.2), f(2.2), 1e-12);
  // Three nodes give the parabola, two the line.
  CubicSpline s3({0.0, 1.0, 3.0}, {1.0, 2.0, 10.0});  // y = 1 + t²
  EXPECT_NEAR(s3.evaluate(2.0), 5.0, 1e-12);
  CubicSpline s2({0.0, 2.0}, {1.0, 5.0});
  EXPECT_NEAR(s2.evaluate(0.5), 2.0, 1e-12);
  EXPECT_THROW(CubicSpline({0.0, 0.0}, {1.0, 1.0}), std::invalid_argument);
}

namespace {
Dataset two_sensor_dataset(const std::vector<double>& ta, const std::vector<double>& tb,
                           const std::vector<double>& az_a = {}, const std::vector<double>& az_b = {}) {
  Dataset d;
  d.dimension = 2;
  d.sensors = {synth::radar("A", {0, 0, 0}), synth::radar("B", {1000, 0, 0})};
  for (std::size_t k = 0; k < ta.size(); ++k)
    d.plots.push_back({0, 1, ta[k], 50e3 + 10 * ta[k], az_a.empty() ? 10.0 : az_a[k], 0.0});
  for (std::size_t k = 0; k < tb.size(); ++k)
    d.plots.push_back({1, 1, tb[k], 51e3 + 10 * tb[k], az_b.empty() ? 11.0 : az_b[k], 0.0});
  return d;
}
std::vector<double> range_of(double a, double b, double step) {
  std::vector<double> v;
  for (double t = a; t <= b + 1e-9; t += step) v.push_back(t);
  return v;
}
}  // namespace

TEST(Alignment, EachSensorKeepsItsNodesSoMIsTheSumOfMi) {
  // A scans at 0, 10, …, 100; B at 5, 15, …, 95. Window = [5, 95]: A has 9 nodes in it (10 … 90),
  // B has 10 (5 … 95): M = 19.
  const Dataset d = two_sensor_dataset(range_of(0, 100, 10), range_of(5, 95, 10));
  const AlignedData a = align(d);
  ASSERT_EQ(a.windows.size(), 1u);
  EXPECT_DOUBLE_EQ(a.windows[0].start_s, 5.0);
  EXPECT_DOUBLE_EQ(a.windows[0].end_s, 95.0);
  EXPECT_EQ(a.num_epochs(), 19);
  int owned_by_a = 0;
  for (int o : a.owner) owned_by_a += o == 0;
  EXPECT_EQ(owned_by_a, 9);
  // At an A node, B is interpolated (its range is linear in time here): 51e3 + 10 t.
  for (int k = 0; k < a.num_epochs(); ++k) {
    EXPECT_NEAR(a.sensors[1].range_m[k], 51e3 + 10 * a.time_s[k], 1e-6);
    EXPECT_NEAR(a.sensors[0].range_m[k], 50e3 + 10 * a.time_s[k], 1e-6);
    EXPECT_DOUBLE_EQ(a.info_weight[k], 0.5);
  }
}

TEST(Alignment, AzimuthIsUnwrappedAcrossNorth) {
  std::vector<double> t = range_of(0, 60, 10);
  std::vector<double> az = {357.0, 358.0, 359.0, 0.0, 1.0, 2.0, 3.0};  // 1°/10 s through north
  const Dataset d = two_sensor_dataset(t, range_of(5, 55, 10), az,
                                       {357.5, 358.5, 359.5, 0.5, 1.5, 2.5});
  const AlignedData a = align(d);
  for (int k = 0; k < a.num_epochs(); ++k) {
    // B's interpolated azimuth at A's node t is 357.0 + t/10 (mod 360): never a swing through 180°.
    if (a.owner[k] != 0) continue;
    const double expect = 357.0 + a.time_s[k] / 10.0;
    EXPECT_NEAR(wrap_deg_180(a.sensors[1].azimuth_deg[k] - expect), 0.0, 1e-9) << a.time_s[k];
    EXPECT_NEAR(a.sensors[1].sin_az[k], std::sin(deg_to_rad(expect)), 1e-12);
  }
}

TEST(Alignment, GapRuleMarksTheSensorAbsentAndDropsEpochs) {
  // B misses detections between 40 and 80 s: its spline would bridge a 40 s gap there.
  std::vector<double> tb = {0, 10, 20, 30, 40, 80, 90, 100};
  AlignmentOptions opt;
  opt.max_gap_s = 30.0;
  const AlignedData a = align(two_sensor_dataset(range_of(0, 100, 10), tb), opt);
  // A's nodes 50, 60, 70 fall inside B's gap: dropped (only A would be left). M = 11 + 8 − 3.
  EXPECT_EQ(a.num_epochs(), 16);
  for (double t : a.time_s) EXPECT_FALSE(t > 40.0 && t < 80.0) << t;
  opt.max_gap_s = 45.0;  // a longer allowed gap bridges it
  EXPECT_EQ(align(two_sensor_dataset(range_of(0, 100, 10), tb), opt).num_epochs(), 19);
}

TEST(Alignment, NoOverlapIsAnInputError) {
  const Dataset d = two_sensor_dataset(range_of(0, 50, 10), range_of(100, 150, 10));
  try {
    Problem p(d);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no time overlap"), std::string::npos) << e.what();
  }
}

TEST(Alignment, FreeClockOffsetShrinksTheWindowByItsBounds) {
  Dataset d = two_sensor_dataset(range_of(0, 100, 10), range_of(0, 100, 10));
  d.sensors[1].free[static_cast<int>(BiasComponent::kTime)] = true;
  d.sensors[1].bounds[static_cast<int>(BiasComponent::kTime)] = {-2.0, 3.0};
  const AlignedData a = align(d);
  EXPECT_DOUBLE_EQ(a.windows[0].start_s, 2.0);
  EXPECT_DOUBLE_EQ(a.windows[0].end_s, 97.0);
}
