#pragma once
// Covariances that leave some parameters unknown. A method's covariance (Result::covariance) may
// say nothing about a parameter the data do not reach — a sensor with free components but no
// plots in the aligned window, whose information is zero. Such a parameter has NaN in its whole
// row and column ("unknown": reported as null); every other entry is finite and is the covariance
// of the remaining parameters, which the unknown ones do not couple to (zero information means
// zero cross-information too).
#include <Eigen/Core>
#include <vector>

namespace regbench {

// True when the matrix is square and finite except in whole rows and columns of NaN, the same
// indices on both sides of the diagonal.
bool covariance_usable(const Eigen::MatrixXd& covariance);

// √ of the diagonal (0 for a negative rounding error), NaN where unknown.
std::vector<double> covariance_sigmas(const Eigen::MatrixXd& covariance);

}  // namespace regbench
