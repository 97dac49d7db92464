#include "regbench/core/row_reduce.hpp"

#include <cmath>

namespace regbench {

std::vector<int> row_reduce(Eigen::MatrixXd& M, double relative_tolerance) {
  std::vector<int> pivots;
  const int rows = static_cast<int>(M.rows()), cols = static_cast<int>(M.cols());
  if (rows == 0 || cols == 0) return pivots;
  const double zero = relative_tolerance * M.cwiseAbs().maxCoeff();
  if (!(zero > 0.0)) return pivots;  // the zero matrix (or not finite): no pivots
  int lead = 0;
  for (int r = 0; r < rows && lead < cols; ++r, ++lead) {
    int best = r;
    for (;;) {
      for (int i = r; i < rows; ++i)
        if (std::abs(M(i, lead)) > std::abs(M(best, lead))) best = i;
      if (std::abs(M(best, lead)) > zero) break;
      if (++lead == cols) return pivots;
      best = r;
    }
    M.row(r).swap(M.row(best));
    M.row(r) /= M(r, lead);
    for (int i = 0; i < rows; ++i)
      if (i != r) M.row(i) -= M(i, lead) * M.row(r);
    pivots.push_back(lead);
  }
  return pivots;
}

}  // namespace regbench
