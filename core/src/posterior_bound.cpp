#include "regbench/core/posterior_bound.hpp"

#include <cmath>
#include <string>

#include "regbench/core/error.hpp"

namespace regbench {

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// √diag(J⁻¹), NaN everywhere when J is not positive definite.
VectorXd sigmas_of(const MatrixXd& j) {
  Eigen::LLT<MatrixXd> llt(j);
  if (j.rows() == 0 || llt.info() != Eigen::Success) return VectorXd::Constant(j.rows(), std::nan(""));
  return llt.solve(MatrixXd::Identity(j.rows(), j.cols())).diagonal().cwiseMax(0.0).cwiseSqrt();
}

// (J⁻¹ + S)⁻¹ = J (I + S J)⁻¹, symmetrised (both factors are symmetric; rounding is not).
MatrixXd predicted(const MatrixXd& j, const MatrixXd& s) {
  const MatrixXd m = (MatrixXd::Identity(j.rows(), j.cols()) + s * j).transpose().fullPivLu().solve(j).transpose();
  return 0.5 * (m + m.transpose());
}

}  // namespace

PosteriorBound random_walk_posterior_bound(const std::vector<RandomWalkSegment>& segments, const MatrixXd& walk,
                                           const MatrixXd& prior) {
  const Eigen::Index p = prior.rows();
  if (prior.cols() != p || walk.rows() != p || walk.cols() != p)
    throw InputError("", 0, "walk", "the walk's and the prior's matrices must both be " + std::to_string(p) + " x " +
                                        std::to_string(p));
  PosteriorBound out;
  MatrixXd j = prior;
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const RandomWalkSegment& seg = segments[k];
    if (seg.information.rows() != p || seg.information.cols() != p)
      throw InputError("", 0, "segments[" + std::to_string(k) + "].information", "must be " + std::to_string(p) +
                                                                                      " x " + std::to_string(p));
    if (k > 0) {
      const double dt = seg.time_s - segments[k - 1].time_s;
      if (!(dt > 0.0))
        throw InputError("", 0, "segments[" + std::to_string(k) + "].time_s", "times must increase");
      j = predicted(j, walk * dt);
    }
    j += seg.information;
    out.information.push_back(j);
    out.sigma.push_back(sigmas_of(j));
  }
  return out;
}

}  // namespace regbench
