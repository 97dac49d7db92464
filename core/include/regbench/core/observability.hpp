#pragma once
// What can be known at all (docs/bounds.md §1–§2).
//
// Fisher information of the free biases with the unknown target positions as nuisance, by the
// Schur complement over each epoch's target:
//     J_b = Σ_k w_k E_kᵀ (R⁻¹ − R⁻¹ H_k (H_kᵀ R⁻¹ H_k)⁻¹ H_kᵀ R⁻¹) E_k,
// H_k = ∂z/∂x_k and E_k = ∂z/∂b stacked over the sensors present at epoch k, R the block diagonal of
// their noise covariances, w_k the epoch's information weight (every raw plot counted once). J_b is
// in parameter units (m, °, 1, s). Rank and condition are judged on the Jacobi-scaled matrix
// D^{-1/2} J_b D^{-1/2} (D = diag J_b) so that mixing metres and degrees does not decide them. Where
// J_b is full rank, CRLB = J_b⁻¹ and each free component gets σ_CRLB = √(CRLB_kk).
// Jacobi scaling alone would make a parameter that the targets' elimination leaves at rounding level
// look healthy (its scaled diagonal is 1: a radar whose targets no other sensor sees, whose common
// rotation the targets absorb). So each parameter's J_b,kk is first compared with the information
// its plots would give were the targets known, G_kk = Σ (∂z/∂b_k)² / σ² over its sensor's plots:
// below rank_tolerance · G_kk it carries none of it, and its row and column count as zero (a
// positive semi-definite matrix with a zero diagonal entry has no coupling there).
// The derivatives are taken at `at` biases with each epoch's target at the fused corrected point.
#include "regbench/core/eigen_abi.hpp"
#include <string>
#include <vector>

#include "regbench/core/problem.hpp"

namespace regbench {

struct ObservabilityOptions {
  double rank_tolerance = 1e-9;  // eigenvalue of the scaled J_b below tol·λ_max counts as zero
  double weak_ratio = 1e-4;      // directions with λ/λ_max below this are reported as weak
};

struct Direction {
  Eigen::VectorXd vector;  // unit vector in parameter space (layout order)
  double eigenvalue = 0.0; // of the scaled information matrix; 0 for a null direction
  double sigma = 0.0;      // CRLB σ along the (unscaled) direction; +inf for a null direction
  std::string words;       // "the common range offset of A and B"
};

struct Observability {
  int num_parameters = 0;
  int rank = 0;
  bool full_rank = false;
  double condition = 0.0;              // λ_max / λ_min of the scaled J_b (inf when singular)
  Eigen::MatrixXd fisher;              // J_b
  Eigen::MatrixXd crlb;                // J_b⁻¹ when full rank, else the pseudo-inverse
  std::vector<double> crlb_sigma;      // per parameter; NaN for a parameter the data cannot determine
                                       // (one not orthogonal to the null space)
  Eigen::MatrixXd observable_basis;    // orthonormal columns spanning the observable subspace
  std::vector<Direction> unobservable; // a simple (sparse) basis of the null space, in words
  std::vector<Direction> weak;         // weakest observable directions, in words
  std::vector<std::string> summary() const;  // one line each for reports
};

// The epoch model's bound (the header comment): exact only when every sensor measures the target at
// the same epochs; on asynchronous scans it is below the raw-plot bound (raw_plot_bound.hpp).
Observability analyse_observability(const Problem& problem, const Biases& at,
                                    const ObservabilityOptions& options = {});

// Rank, condition, CRLB, null and weak directions of a given Fisher information of the free biases
// (any model's), judged as above: against `known_target` (known_target_information; empty: the
// comparison is skipped) and on the Jacobi-scaled matrix.
Observability analyse_information(Eigen::MatrixXd fisher, const BiasLayout& layout,
                                  const std::vector<Sensor>& sensors,
                                  const ObservabilityOptions& options = {},
                                  const Eigen::VectorXd& known_target = Eigen::VectorXd());

// The same, with the problem's own known_target_information.
Observability analyse_information(Eigen::MatrixXd fisher, const Problem& problem,
                                  const ObservabilityOptions& options = {});

// G_kk of the header comment for every free parameter of `layout`: range offset Σ 1/σ_r², azimuth
// Σ 1/σ_θ², elevation Σ 1/σ_φ² (a sensor measuring it), range gain Σ (r/σ_r)², clock offset
// Σ |ż/σ|², the rates by differences of a target's consecutive plots from the sensor. A scale,
// not a bound: noise in the differences makes the clock's G larger, never smaller, by a factor far
// inside the tolerance.
Eigen::VectorXd known_target_information(const Dataset& data, const PlotsByTarget& by_target,
                                         const BiasLayout& layout);

// Describes a parameter-space direction in words, e.g. "the common range offset of A and B",
// "the range offset difference A − B", or a weighted sum for anything else.
std::string describe_direction(const BiasLayout& layout, const std::vector<Sensor>& sensors,
                               const Eigen::VectorXd& v);

}  // namespace regbench
