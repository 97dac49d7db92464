#pragma once
// The posterior Cramér–Rao bound of a random-walk bias (Tichavský, Muravchik & Nehorai 1998): the
// bound a filter that tracks a drifting bias must be judged by, beside the raw-plot bound of a
// constant one (raw_plot_bound.hpp).
//
// Model. The bias vector follows a random walk between the times t_0 < t_1 < …:
//   b_k = b_{k−1} + w_k,   w_k ~ N(0, Q (t_k − t_{k−1})),
// Q the walk's variance per second (q² per component for a rate q per √s; zero for a component
// that does not drift). Segment k's data (the plots near t_k, e.g. a window's) carry the Fisher
// information I_k about b_k, the bias taken as constant over the segment (for a window, its
// raw-plot bound's information with the trajectories eliminated). For this linear-Gaussian
// transition the recursive Fisher information of the filtering problem is
//   J_k = (J_{k−1}⁻¹ + Q Δt_k)⁻¹ + I_k,   J_{−1} the prior's information (zero: none),
// evaluated as J (I + S J)⁻¹ with S = Q Δt_k, which holds for a singular J (no information yet) and
// a singular S (components that do not drift) alike. Any estimator of b_k from the data up to t_k
// has covariance ≥ J_k⁻¹; with Q = 0 J_k is the prior plus the sum of the segments' information,
// the batch bound of a constant bias. The bound is tight for linear-Gaussian measurements: a
// Kalman filter attains it.
#include <Eigen/Dense>
#include <vector>

namespace regbench {

struct RandomWalkSegment {
  double time_s = 0.0;                // t_k
  Eigen::MatrixXd information;        // I_k (p × p, symmetric positive semi-definite)
};

struct PosteriorBound {
  std::vector<Eigen::MatrixXd> information;  // J_k per segment
  std::vector<Eigen::VectorXd> sigma;        // √diag(J_k⁻¹); NaN where J_k is singular
};

// The recursion above over `segments` (times increasing; InputError otherwise), `walk` = Q (p × p,
// symmetric positive semi-definite, per second), `prior` = J_{−1} (p × p; zero for none).
PosteriorBound random_walk_posterior_bound(const std::vector<RandomWalkSegment>& segments,
                                           const Eigen::MatrixXd& walk, const Eigen::MatrixXd& prior);

}  // namespace regbench
