#pragma once
// Sparse bases of subspaces by row reduction: the reduced row echelon form of the rows of a matrix
// spans the same row space, and each row has a leading 1 in a column (its pivot) where every other
// row is 0. So a basis in this form names its directions by their pivot parameters ("the common
// range offset of A and B" rather than an arbitrary rotation of it), and the coordinates of a vector
// of the row space in this basis are simply its entries at the pivots.
//
// The one row reduction of regbench (observability's null directions, the Kalman filters' unresolved
// directions, the methods' observable coordinates).
#include "regbench/core/eigen_abi.hpp"
#include <Eigen/Core>
#include <vector>

namespace regbench {

// Reduces the rows of M in place to reduced row echelon form (partial pivoting). An entry counts as
// zero when its magnitude is below relative_tolerance × the largest magnitude in M. Rows that reduce
// to zero are left at the bottom as zeros. Returns the pivot column of each non-zero row, in order.
std::vector<int> row_reduce(Eigen::MatrixXd& M, double relative_tolerance = 1e-9);

}  // namespace regbench
