#pragma once
// A symmetric positive definite banded matrix A (n × n, A_ij = 0 for |i − j| ≥ b), stored as its
// lower band (n · b numbers), with the LDLᵀ factorisation and solves in O(n · b²).
//
// Where it is used: the normal equations of one target's trajectory. A plot depends on `support`
// consecutive trajectory points (CV 2, cubic B-spline 4) of `dimension` coordinates each, so FᵀF
// of a target is banded with b = support · dimension (≤ 12), and a spline's second-difference
// penalty stays inside that band. Dense storage of a long spline would cost n² memory and n³ time;
// the band keeps fitting, refining and marginalising a trajectory linear in its length.
//
// LDLᵀ without pivoting (A is SPD; the callers add a small ridge): for j = 0 … n−1,
//     d_j = A_jj − Σ_{k<j} L_jk² d_k,   L_ij = (A_ij − Σ_{k<j} L_ik L_jk d_k) / d_j   (i − j < b).
// A pivot d_j ≤ 1e-14 · max_i A_ii (a direction no data determine, lost to rounding) is taken as
// infinite: that direction gets a zero solution component instead of a division by zero.
#include "regbench/core/eigen_abi.hpp"
#include <Eigen/Core>
#include <vector>

namespace regbench {

class BandedSpd {
 public:
  BandedSpd() = default;
  BandedSpd(int n, int bandwidth) { reset(n, bandwidth); }

  void reset(int n, int bandwidth);
  int size() const { return n_; }
  int bandwidth() const { return b_; }

  // A_ij for i ≥ j, i − j < bandwidth.
  double& lower(int i, int j) { return band_[at(i, j)]; }
  double lower(int i, int j) const { return band_[at(i, j)]; }

  // A[off … off+w) × [off … off+w) += G (G symmetric, w ≤ bandwidth; only its lower part is read).
  template <class M>
  void add_block(int off, const M& G, int w) {
    for (int c = 0; c < w; ++c)
      for (int r = c; r < w; ++r) lower(off + r, off + c) += G(r, c);
  }

  double max_diagonal() const;
  void add_to_diagonal(double value);
  // A_ii *= s_i s_i, A_ij *= s_i s_j (symmetric scaling diag(s) A diag(s)).
  void scale(const Eigen::VectorXd& s);

  // Factors A = L D Lᵀ in place (A is lost).
  void factor();
  // Solves A X = B in place for every column of B (after factor()).
  void solve_columns_in_place(Eigen::Ref<Eigen::MatrixXd> B) const;
  void solve_in_place(Eigen::Ref<Eigen::VectorXd> b) const;

 private:
  std::size_t at(int i, int j) const {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(b_) + static_cast<std::size_t>(i - j);
  }
  int n_ = 0, b_ = 1;
  std::vector<double> band_;  // column j: A_jj, A_{j+1,j}, …, A_{j+b−1,j}
};

}  // namespace regbench
