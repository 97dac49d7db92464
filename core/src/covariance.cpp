// Covariances with unknown parameters; see regbench/core/covariance.hpp.
#include "regbench/core/covariance.hpp"

#include <algorithm>
#include <cmath>

namespace regbench {

bool covariance_usable(const Eigen::MatrixXd& c) {
  if (c.rows() != c.cols()) return false;
  const Eigen::Index n = c.rows();
  std::vector<bool> unknown(static_cast<std::size_t>(n));
  for (Eigen::Index p = 0; p < n; ++p) unknown[static_cast<std::size_t>(p)] = std::isnan(c(p, p));
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = 0; b < n; ++b) {
      const bool nan_here = unknown[static_cast<std::size_t>(a)] || unknown[static_cast<std::size_t>(b)];
      if (nan_here ? !std::isnan(c(a, b)) : !std::isfinite(c(a, b))) return false;
    }
  return true;
}

std::vector<double> covariance_sigmas(const Eigen::MatrixXd& c) {
  std::vector<double> sd(static_cast<std::size_t>(c.rows()));
  for (Eigen::Index p = 0; p < c.rows(); ++p)
    sd[static_cast<std::size_t>(p)] = std::isnan(c(p, p)) ? c(p, p) : std::sqrt(std::max(0.0, c(p, p)));
  return sd;
}

}  // namespace regbench
