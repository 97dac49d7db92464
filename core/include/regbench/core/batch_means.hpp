#pragma once
// The long-run covariance of a stationary sequence of rows by batch means: the n rows (centred on
// their mean) are cut into a = ⌊n/b⌋ batches of b = ⌊√n⌋ consecutive rows with means m_k, and
//     Σ̂ = (b / a) Σ_k m_k m_kᵀ
// estimates lim n·Cov(mean of the rows): the covariance of one row with the correlation between
// neighbours counted (consecutive windows of a registration share plots at their edges). The sum of
// the rows then has covariance ≈ n Σ̂. Batches of √n rows are long enough for a correlation that
// dies out within a few rows, and leave √n batches to average.
#include "regbench/core/eigen_abi.hpp"

namespace regbench {

// rows: n × P, n ≥ 1; P × P.
Eigen::MatrixXd batch_means_covariance(const Eigen::MatrixXd& rows);

}  // namespace regbench
