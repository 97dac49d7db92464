// The posterior bound of a random-walk bias (posterior_bound.hpp): against the batch bound when
// nothing drifts, the scalar Riccati fixed point, and a Kalman filter's Monte Carlo error.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "regbench/core/error.hpp"
#include "regbench/core/posterior_bound.hpp"

using namespace regbench;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// A random symmetric positive definite p × p matrix of scale `scale`.
MatrixXd random_spd(std::mt19937_64& rng, int p, double scale) {
  std::normal_distribution<double> n(0.0, 1.0);
  MatrixXd a(p, p);
  for (int r = 0; r < p; ++r)
    for (int c = 0; c < p; ++c) a(r, c) = n(rng);
  return scale * (a * a.transpose() + 0.5 * MatrixXd::Identity(p, p));
}

}  // namespace

TEST(PosteriorBound, WithoutDriftItIsThePriorPlusEverySegmentsInformation) {
  std::mt19937_64 rng(3);
  std::vector<RandomWalkSegment> segments;
  MatrixXd sum = MatrixXd::Zero(3, 3);
  for (int k = 0; k < 6; ++k) {
    segments.push_back({100.0 * k, random_spd(rng, 3, 1.0 + k)});
    sum += segments.back().information;
  }
  const PosteriorBound b = random_walk_posterior_bound(segments, MatrixXd::Zero(3, 3), MatrixXd::Zero(3, 3));
  // Exact algebra up to rounding: relative 1e-12 of the sum's scale.
  EXPECT_LE((b.information.back() - sum).norm(), 1e-12 * sum.norm());
}

TEST(PosteriorBound, AScalarWalkReachesTheRiccatiFixedPoint) {
  // J = (1/J + s)⁻¹ + i has the positive root J* = (i + √(i² + 4 i / s)) / 2; the recursion is a
  // contraction, so after many steps it sits there to rounding.
  const double i = 4.0, q2 = 0.01, dt = 5.0, s = q2 * dt;
  std::vector<RandomWalkSegment> segments;
  for (int k = 0; k < 400; ++k) segments.push_back({dt * k, MatrixXd::Constant(1, 1, i)});
  const PosteriorBound b = random_walk_posterior_bound(segments, MatrixXd::Constant(1, 1, q2), MatrixXd::Zero(1, 1));
  const double fixed = 0.5 * (i + std::sqrt(i * i + 4.0 * i / s));
  EXPECT_NEAR(b.information.back()(0, 0) / fixed, 1.0, 1e-12);
  EXPECT_NEAR(b.sigma.back()[0], 1.0 / std::sqrt(fixed), 1e-12);
  // From no information the recursion rises to the fixed point and never passes it.
  for (std::size_t k = 1; k < b.information.size(); ++k) EXPECT_LE(b.information[k](0, 0), fixed * (1 + 1e-12));
}

TEST(PosteriorBound, AKalmanFilterOnLinearGaussianDataAttainsIt) {
  // Two drifting components (one of them not drifting), measured once per segment with
  // covariance I_k⁻¹: the filter's error covariance is J_k⁻¹. Over N trials the mean squared error
  // of each component over its bound is χ²_N / N; its 99.9 % range for N = 4000 is about
  // 1 ± 3.29 √(2/N) = 1 ± 0.074; checked at three times along the walk.
  const int n_trials = 4000, steps = 30;
  const double dt = 10.0;
  MatrixXd walk = MatrixXd::Zero(2, 2);
  walk(0, 0) = 0.02;  // component 1 does not drift
  std::mt19937_64 rng(11);
  std::vector<RandomWalkSegment> segments;
  for (int k = 0; k < steps; ++k) segments.push_back({dt * k, random_spd(rng, 2, 0.5)});
  const MatrixXd prior = MatrixXd::Identity(2, 2) * 0.25;  // b_0 ~ N(0, 4 I)
  const PosteriorBound bound = random_walk_posterior_bound(segments, walk, prior);
  std::normal_distribution<double> n(0.0, 1.0);
  auto draw = [&](const MatrixXd& cov) {
    const MatrixXd l = cov.llt().matrixL();
    return VectorXd(l * VectorXd::NullaryExpr(2, [&] { return n(rng); }));
  };
  const int checked[] = {0, 9, steps - 1};
  MatrixXd sq = MatrixXd::Zero(3, 2);
  for (int t = 0; t < n_trials; ++t) {
    VectorXd b = draw(prior.inverse()), est = VectorXd::Zero(2);
    MatrixXd p = prior.inverse();
    for (int k = 0; k < steps; ++k) {
      if (k > 0) {
        for (int comp = 0; comp < 2; ++comp) b[comp] += std::sqrt(walk(comp, comp) * dt) * n(rng);  // Q diagonal
        p += walk * dt;
      }
      const MatrixXd r = segments[static_cast<std::size_t>(k)].information.inverse();
      const VectorXd y = b + draw(r);
      const MatrixXd gain = p * (p + r).inverse();
      est += gain * (y - est);
      p = (MatrixXd::Identity(2, 2) - gain) * p;
      for (int c = 0; c < 3; ++c)
        if (checked[c] == k) sq.row(c) += (est - b).cwiseAbs2().transpose();
    }
  }
  for (int c = 0; c < 3; ++c)
    for (int comp = 0; comp < 2; ++comp) {
      const double sigma = bound.sigma[static_cast<std::size_t>(checked[c])][comp];
      EXPECT_NEAR(sq(c, comp) / n_trials / (sigma * sigma), 1.0, 3.29 * std::sqrt(2.0 / n_trials))
          << "step " << checked[c] << " component " << comp;
    }
}

TEST(PosteriorBound, TimesThatDoNotIncreaseAndWrongSizesAreRefused) {
  const MatrixXd one = MatrixXd::Identity(1, 1);
  EXPECT_THROW(random_walk_posterior_bound({{0.0, one}, {0.0, one}}, one, one), InputError);
  EXPECT_THROW(random_walk_posterior_bound({{0.0, MatrixXd::Identity(2, 2)}}, one, one), InputError);
  // No information at all: σ is NaN, not a number from a singular matrix.
  const PosteriorBound none = random_walk_posterior_bound({{0.0, MatrixXd::Zero(1, 1)}}, one, MatrixXd::Zero(1, 1));
  EXPECT_TRUE(std::isnan(none.sigma[0][0]));
}
