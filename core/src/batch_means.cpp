#include "regbench/core/batch_means.hpp"

#include <Eigen/Dense>
#include <cmath>

namespace regbench {

Eigen::MatrixXd batch_means_covariance(const Eigen::MatrixXd& rows) {
  const auto n = static_cast<std::size_t>(rows.rows());
  const std::size_t batch = static_cast<std::size_t>(std::sqrt(static_cast<double>(n)));
  const std::size_t batches = n / batch;
  const Eigen::MatrixXd centred = rows.rowwise() - rows.colwise().mean();
  Eigen::MatrixXd means(static_cast<Eigen::Index>(batches), rows.cols());
  for (std::size_t b = 0; b < batches; ++b)
    means.row(static_cast<Eigen::Index>(b)) =
        centred.middleRows(static_cast<Eigen::Index>(b * batch), static_cast<Eigen::Index>(batch)).colwise().mean();
  return means.transpose() * means * (static_cast<double>(batch) / static_cast<double>(batches));
}

}  // namespace regbench
