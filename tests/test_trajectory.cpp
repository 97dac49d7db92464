// Trajectory models (trajectory.hpp) and the banded normal equations (banded_spd.hpp), against
// independent computations: Eigen's dense LDLᵀ, direct evaluation of the embedded trajectories,
// and exact reproduction of lines by the least-squares fit.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "regbench/core/banded_spd.hpp"
#include "regbench/core/trajectory.hpp"

using namespace regbench;

namespace {

// A random SPD matrix with bandwidth b: Σ of random rank-one blocks of width b (like FᵀF of plots).
Eigen::MatrixXd random_banded_spd(int n, int b, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  for (int off = 0; off + b <= n; ++off)
    for (int r = 0; r < 3; ++r) {
      Eigen::VectorXd f(b);
      for (int i = 0; i < b; ++i) f[i] = g(rng);
      A.block(off, off, b, b) += f * f.transpose();
    }
  A.diagonal().array() += 1e-3;
  return A;
}

}  // namespace

TEST(BandedSpd, SolvesLikeDenseLdlt) {
  std::mt19937_64 rng(7);
  for (const auto& [n, b] : {std::pair{40, 12}, std::pair{7, 4}, std::pair{30, 1}, std::pair{5, 12}}) {
    const Eigen::MatrixXd A = random_banded_spd(n, std::min(n, b), rng);
    BandedSpd band(n, b);
    for (int j = 0; j < n; ++j)
      for (int i = j; i < std::min(n, j + b); ++i) band.lower(i, j) = A(i, j);
    Eigen::MatrixXd B = Eigen::MatrixXd::Random(n, 3);
    const Eigen::MatrixXd expected = A.ldlt().solve(B);
    band.factor();
    band.solve_columns_in_place(B);
    // Forward error ≤ cond(A)·ε·(a small factor); these matrices have cond ≲ 1e7.
    const double cond = 1.0 / A.ldlt().rcond();
    EXPECT_LE((B - expected).norm(), 1e3 * cond * 1e-16 * expected.norm()) << "n " << n << " b " << b;
  }
}

TEST(BandedSpd, UndeterminedDirectionGetsZero) {
  // The middle coordinate appears in no block: its pivot is zero; the solve must stay finite and
  // give it 0 while solving the rest exactly.
  BandedSpd band(3, 2);
  band.lower(0, 0) = 2.0;
  band.lower(2, 2) = 4.0;
  Eigen::VectorXd x(3);
  x << 2.0, 1.0, 8.0;
  band.factor();
  band.solve_in_place(x);
  EXPECT_DOUBLE_EQ(x[0], 1.0);
  EXPECT_DOUBLE_EQ(x[1], 0.0);
  EXPECT_DOUBLE_EQ(x[2], 2.0);
}

TEST(Trajectory, EmbeddingReproducesTheCoarserTrajectory) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1e4, 1e4);
  for (int dim : {2, 3}) {
    const TrajectoryModel cv = TrajectoryModel::constant_velocity(dim, 12.0);
    std::vector<double> pcv(static_cast<std::size_t>(cv.num_parameters()));
    for (auto& v : pcv) v = u(rng);
    const TrajectoryModel s3 = TrajectoryModel::cubic_spline(dim, 10.0, 310.0, 100.0);
    const TrajectoryModel s6 = TrajectoryModel::cubic_spline(dim, 10.0, 310.0, 50.0);
    const TrajectoryModel cv2 = TrajectoryModel::constant_velocity(dim, 40.0);
    ASSERT_EQ(s6.num_intervals, 2 * s3.num_intervals);
    const std::vector<double> p3 = embed_trajectory(cv, pcv, s3);
    std::vector<double> q3(static_cast<std::size_t>(s3.num_parameters()));
    for (auto& v : q3) v = u(rng);  // an arbitrary spline, not a line
    const std::vector<double> q6 = embed_trajectory(s3, q3, s6);
    const std::vector<double> pcv2 = embed_trajectory(cv, pcv, cv2);
    ASSERT_FALSE(p3.empty());
    ASSERT_FALSE(q6.empty());
    ASSERT_FALSE(pcv2.empty());
    EXPECT_TRUE(embed_trajectory(s6, q6, s3).empty()) << "a coarser model does not contain a finer one";
    for (double t = 5.0; t <= 315.0; t += 3.7) {  // also a little outside the span
      double a[3], b[3], va[3], vb[3];
      cv.evaluate(pcv.data(), t, a, va);
      s3.evaluate(p3.data(), t, b, vb);
      for (int k = 0; k < dim; ++k) {
        EXPECT_NEAR(a[k], b[k], 1e-9 * 1e4);
        EXPECT_NEAR(va[k], vb[k], 1e-9 * 1e4);
      }
      cv2.evaluate(pcv2.data(), t, b);
      for (int k = 0; k < dim; ++k) EXPECT_NEAR(a[k], b[k], 1e-9 * 1e4);
      s3.evaluate(q3.data(), t, a, va);
      s6.evaluate(q6.data(), t, b, vb);
      for (int k = 0; k < dim; ++k) {
        EXPECT_NEAR(a[k], b[k], 1e-9 * 1e4) << "t " << t;
        EXPECT_NEAR(va[k], vb[k], 1e-9 * 1e4) << "t " << t;
      }
    }
  }
}

TEST(Trajectory, FitReproducesALineOnLongSplines) {
  // Points on a line: the banded fit must return it (the curvature penalty vanishes on a line),
  // also with a long gap (intervals without points are bridged by the penalty).
  const TrajectoryModel s = TrajectoryModel::cubic_spline(3, 0.0, 4000.0, 10.0);  // 400 intervals
  std::vector<double> times;
  std::vector<Vec3> points;
  for (double t = 0.0; t <= 4000.0; t += 2.5) {
    if (t > 1000.0 && t < 1100.0) continue;
    times.push_back(t);
    points.emplace_back(1000.0 + 200.0 * t, -5.0 * t, 9000.0 + 0.5 * t);
  }
  const std::vector<double> p = fit_trajectory(s, times, points);
  for (double t = 0.0; t <= 4000.0; t += 7.3) {
    double x[3];
    s.evaluate(p.data(), t, x);
    EXPECT_NEAR(x[0], 1000.0 + 200.0 * t, 1e-6 * 8e5) << t;
    EXPECT_NEAR(x[1], -5.0 * t, 1e-6 * 8e5) << t;
    EXPECT_NEAR(x[2], 9000.0 + 0.5 * t, 1e-6 * 8e5) << t;
  }
}
