#pragma once
// Objectives on the aligned problem, written once and used by every method. Every evaluation is
// counted on the Problem.
//
// PaperObjective — the paper's Eq. 13–15: with d_ijk the distance between the corrected common-frame
// points of sensors i and j at epoch k,
//     ΔD_i = Σ_{j≠i} Σ_k d_ijk / ((N − 1) M),   fitness = 1 / ((1/N) Σ_i ΔD_i).
// (1/N)Σ_i ΔD_i is the mean distance over all sensor pairs and epochs, D̄; when a target is seen by
// a subset of sensors only, D̄ averages over the pairs present (identical to the paper when all are).
// Minimisers minimise D̄; the GA maximises fitness = 1/D̄.
//
// The hot path uses no trigonometry per point: the measured angles' sines and cosines are
// precomputed at alignment, and a bias enters by angle addition,
//     sin(θ − b) = sinθ cos b − cosθ sin b,   cos(θ − b) = cosθ cos b + sinθ sin b,
// so one evaluation costs two sin/cos per sensor and a few fused multiply-adds and one sqrt per
// point pair. Sums are taken over fixed blocks of epochs and then over blocks in order, so the value
// does not depend on how many threads evaluate individuals. A free clock offset moves the
// evaluation time off the nodes; sensors with b_t ≠ 0 then take the direct path (spline + trig).
//
// PairwiseResiduals — least squares over corrected points, Σ_k Σ_{i<j} ‖p_ik − p_jk‖². Unwhitened,
// it uses the identity Σ_{i<j}‖p_i − p_j‖² = n Σ_i ‖p_i − p̄‖² (n sensors present) and so costs O(N)
// per epoch: one residual triple √n (p_ik − p̄_k) per sensor and epoch. Whitened (GLS), the n − 1
// contrasts of an epoch against its first sensor present, d_t = p_t − p_0, are whitened jointly:
// r_k = L_k⁻¹ d with L_k L_kᵀ their joint covariance (C_0 + δ_tu C_t, C_i the measurement covariance
// propagated to the common frame at the measured points). The pairs share plots, so whitening them
// one by one would count every plot n − 1 times; the joint form is the GLS of Dana (1990) for any n
// and does not depend on which sensor comes first.
//
// MlResiduals — exact maximum likelihood with the target position x_k of every epoch a nuisance
// parameter: r_ik = √w_k · ((z_ik − b_i) − h_i(x_k)) / σ_i, component-wise, azimuth wrapped, w_k the
// epoch's information weight (alignment.hpp).
#include <vector>

#include "regbench/core/problem.hpp"

namespace regbench {

class PaperObjective {
 public:
  explicit PaperObjective(const Problem& problem);

  // D̄(x) in metres; x in layout order. One evaluation.
  double mean_distance(const double* x) const;
  double mean_distance(const std::vector<double>& x) const { return mean_distance(x.data()); }
  // The paper's fitness 1/D̄. One evaluation.
  double fitness(const double* x) const { return 1.0 / mean_distance(x); }
  // The same D̄ by the direct per-point formula (trig per point). For tests and benchmarks; counts.
  double mean_distance_direct(const double* x) const;

  const Problem& problem() const { return problem_; }

 private:
  const Problem& problem_;
  double total_pairs_ = 0.0;  // Σ_k (number of sensor pairs present at k)
};

class PairwiseResiduals {
 public:
  struct Options {
    bool whiten = false;  // GLS: whiten each epoch's contrasts jointly by their propagated covariance
  };
  explicit PairwiseResiduals(const Problem& problem) : PairwiseResiduals(problem, Options{}) {}
  PairwiseResiduals(const Problem& problem, Options options);

  int num_residuals() const { return num_residuals_; }
  int num_parameters() const { return problem_.num_parameters(); }
  // Residual block of epoch k: its offset and size (dimension rows per point difference).
  int epoch_offset(int k) const { return offsets_[k]; }
  int epoch_size(int k) const { return offsets_[k + 1] - offsets_[k]; }

  // All residuals; jacobian (row-major, num_residuals × num_parameters) when non-null. Counts one.
  void evaluate(const double* x, double* residuals, double* jacobian) const;
  // Residuals of one epoch only (for per-epoch cost functions); does not count: the caller counts
  // one evaluation per full pass.
  void evaluate_epoch(int k, const double* x, double* residuals, double* jacobian) const;
  // Σ r² (the least-squares cost, ×1 not ×½). Counts one.
  double sum_of_squares(const double* x) const;

  const Problem& problem() const { return problem_; }
  const Options& options() const { return options_; }

 private:
  const Problem& problem_;
  Options options_;
  int num_residuals_ = 0;
  std::vector<int> offsets_;
  std::vector<Eigen::MatrixXd> whitening_;  // per epoch when whitened: L_k⁻¹
};

class MlResiduals {
 public:
  explicit MlResiduals(const Problem& problem);
  int measurement_size() const;  // 2 in 2-D (r, θ), 3 in 3-D
  int target_size() const;       // 2 in 2-D, 3 in 3-D

  // Whitened residual of sensor i at epoch k for target position x (target_size()) and the
  // sensor's five bias components. Templated for automatic differentiation.
  template <class T>
  void residual(int sensor, int epoch, const T* x, const T* bias5, T* r) const;

  // Σ_k Σ_i ‖r_ik‖² with every x_k given (targets: num_epochs × target_size()). Counts one.
  double sum_of_squares(const double* params, const std::vector<double>& targets) const;
  // Σ ‖r‖² with each x_k at its conditional optimum for these biases (a few Gauss–Newton steps
  // from the fused point): the profile likelihood used by global searchers. Counts one.
  double profile_sum_of_squares(const double* params) const;

  const Problem& problem() const { return problem_; }

 private:
  const Problem& problem_;
};

}  // namespace regbench

#include "regbench/core/objectives_impl.hpp"
