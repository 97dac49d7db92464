#include "regbench/core/banded_spd.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace regbench {

void BandedSpd::reset(int n, int bandwidth) {
  n_ = n;
  b_ = std::max(1, bandwidth);
  band_.assign(static_cast<std::size_t>(n_) * b_, 0.0);
}

double BandedSpd::max_diagonal() const {
  double m = 0.0;
  for (int j = 0; j < n_; ++j) m = std::max(m, lower(j, j));
  return m;
}

void BandedSpd::add_to_diagonal(double value) {
  for (int j = 0; j < n_; ++j) lower(j, j) += value;
}

void BandedSpd::scale(const Eigen::VectorXd& s) {
  for (int j = 0; j < n_; ++j)
    for (int i = j; i < std::min(n_, j + b_); ++i) lower(i, j) *= s[i] * s[j];
}

void BandedSpd::factor() {
  const double tiny = 1e-14 * max_diagonal();
  const std::size_t b = static_cast<std::size_t>(b_), n = static_cast<std::size_t>(n_);
  double* A = band_.data();  // A_ij (i ≥ j) at j·b + (i − j)
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t k0 = j + 1 >= b ? j + 1 - b : 0;
    double d = A[j * b];
    for (std::size_t k = k0; k < j; ++k) {
      const double l = A[k * b + (j - k)];
      if (l != 0.0) d -= l * l * A[k * b];  // an infinite pivot's column of L is zero
    }
    if (!(d > tiny)) d = std::numeric_limits<double>::infinity();
    A[j * b] = d;
    const std::size_t i1 = std::min(n, j + b);
    for (std::size_t i = j + 1; i < i1; ++i) {
      double a = A[j * b + (i - j)];
      for (std::size_t k = i + 1 >= b ? std::max(k0, i + 1 - b) : k0; k < j; ++k) {
        const double l = A[k * b + (i - k)] * A[k * b + (j - k)];
        if (l != 0.0) a -= l * A[k * b];
      }
      A[j * b + (i - j)] = std::isinf(d) ? 0.0 : a / d;
    }
  }
}

void BandedSpd::solve_columns_in_place(Eigen::Ref<Eigen::MatrixXd> B) const {
  for (int c = 0; c < B.cols(); ++c) {
    Eigen::Ref<Eigen::VectorXd> col = B.col(c);
    solve_in_place(col);
  }
}

void BandedSpd::solve_in_place(Eigen::Ref<Eigen::VectorXd> x) const {
  for (int i = 0; i < n_; ++i)  // L y = b
    for (int k = std::max(0, i - b_ + 1); k < i; ++k) x[i] -= lower(i, k) * x[k];
  for (int i = 0; i < n_; ++i) x[i] /= lower(i, i);  // D z = y (an infinite pivot gives 0)
  for (int i = n_ - 1; i >= 0; --i)  // Lᵀ x = z
    for (int k = i + 1; k < std::min(n_, i + b_); ++k) x[i] -= lower(k, i) * x[k];
}

}  // namespace regbench
