#pragma once
// The linearised registration model shared by the closed-form classics (rtqc, ls-linear, gls) and
// the median estimator (docs/methods.md §8).
//
// Classic 2-D form (Leung 1994, Dana 1990): with x′_i the measured (uncorrected) Cartesian point of
// radar i and β = (Δr₁, Δθ₁, Δr₂, Δθ₂) the biases,
//     x′₁ − x′₂ ≈ A_k β,   A_k = [[sinθ₁, r₁cosθ₁, −sinθ₂, −r₂cosθ₂], [cosθ₁, −r₁sinθ₁, −cosθ₂, r₂sinθ₂]]
// (θ in radians in A; one column per radian, converted to the degree parameters here).
//
// General form used here (N sensors, 2-D and 3-D, any placement, gain and clock offset): with
// p_i(b_i) = R_i·f(z_i − b_i) + o_i the corrected common-frame point of sensor i (core's
// Problem::corrected_point; f the polar→ENU map), every contrast d = p_i − p_j of two sensors present
// at the same epoch vanishes at the true biases when there is no noise, and to first order about the
// current estimate b̂
//     d(b̂ + δ) ≈ d(b̂) + G δ,   G = ∂p_i/∂b_i − ∂p_j/∂b_j   (free columns of the layout only).
// At b̂ = 0 this is exactly the classic model (G = −A_k, and d(0) = x′₁ − x′₂). The derivatives are
// exact (the core's closed-form point Jacobian, point_jacobian.hpp), so iterating the
// linearisation (Gauss–Newton) recovers the noise-free truth exactly; one pass is the classic
// one-shot estimate, whose Jacobian is evaluated at the measured points.
//
// Rank-deficient problems (observable_subspace.hpp): the Gauss–Newton steps are taken within the
// problem's observable subspace only, so the unobservable part of the estimate stays at the start
// point's, and bounds are met along the null directions where possible.
//
// Noise: ∂p_i/∂z_i (z = measured r, θ, φ) gives each point's covariance C_i = D_i Σ_i D_iᵀ, and the
// stacked contrasts of one epoch have covariance (K⊗I) blockdiag(C_i) (K⊗I)ᵀ for the contrast
// matrix K. In 2-D only the horizontal rows (east, north) are used.
#include <Eigen/Core>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "regbench/core/method.hpp"
#include "regbench/core/point_jacobian.hpp"
#include "regbench/methods/observable_subspace.hpp"

namespace regbench::linearised {

// Which sensor differences form the equations of one epoch.
enum class Contrasts {
  kAllPairs,  // every pair i < j of the sensors present (the pairwise least squares of docs/models.md §7)
  kFirst,     // every present sensor against the first one present (N − 1 independent contrasts)
};

// The linear system of one epoch at biases b: rows = contrasts × dim (dim 2 in 2-D, 3 in 3-D).
struct EpochSystem {
  int epoch = 0;
  std::vector<std::pair<int, int>> pairs;  // (i, j) of each contrast block d = p_i − p_j
  Eigen::VectorXd d;                       // contrasts at b (m)
  Eigen::MatrixXd G;                       // ∂d/∂x, rows × num_parameters
  Eigen::MatrixXd covariance;              // of d, from the sensors' σ (rows × rows)
  double weight = 1.0;                     // the epoch's information weight w_k (alignment.hpp)
  // With covariance: each present sensor's point covariance C_i (dim × dim, in the order present)
  // and each contrast's (first, second) index into that order.
  std::vector<Eigen::MatrixXd> point_covariance;
  std::vector<std::pair<int, int>> local_pairs;
};
// with_covariance: fills point_covariance and local_pairs, and `covariance` too unless
// full_covariance is false (all pairs of N sensors make it (3N(N−1)/2)² numbers per epoch).
EpochSystem epoch_system(const Problem& problem, int epoch, const Biases& b, Contrasts contrasts,
                         bool with_covariance, bool full_covariance = true);

// Gᵀ Cov(d) G of an epoch system built with covariance, without forming Cov(d): with K the
// contrast matrix, Cov(d) = (K⊗I) blockdiag(C_i) (K⊗I)ᵀ, so Gᵀ Cov G = Σ_i M_iᵀ C_i M_i with
// M_i = Σ_c K_ci G_c (the contrast rows summed per sensor, signed). Linear in the contrasts.
Eigen::MatrixXd contrast_sandwich(const EpochSystem& sys);

// Normal equations Σ Gᵀ W G δ = −Σ Gᵀ W d of a set of equations.
struct Normal {
  Eigen::MatrixXd N;     // Σ Gᵀ W G
  Eigen::VectorXd g;     // Σ Gᵀ W d
  Eigen::MatrixXd meat;  // Σ Gᵀ W (Cov / w) W G: the sandwich's meat (empty when not requested)
  double cost = 0.0;     // Σ dᵀ W d
  long equations = 0;
  explicit Normal(int n = 0);
  // Adds rows (d, G) with weight matrix W (identity when W is empty).
  void add(const Eigen::VectorXd& d, const Eigen::MatrixXd& G, const Eigen::MatrixXd& W);
};

// Minimum-norm solution of N δ = −g, rank-revealing: eigen-decomposition of the Jacobi-scaled
// S⁻¹NS⁻¹ (S = √diag N, so that metres and degrees do not decide the rank), eigenvalues below
// tol·λ_max treated as zero. pinv is the (scaled-metric) pseudo-inverse of N.
struct NormalSolution {
  Eigen::VectorXd step;
  Eigen::MatrixXd pinv;
  int rank = 0;
  double condition = 0.0;  // λ_max / λ_min of the kept eigenvalues of the scaled matrix
  std::vector<Eigen::VectorXd> null_directions;  // unit vectors (parameter space) of the null space
};
NormalSolution solve_normal(const Eigen::MatrixXd& N, const Eigen::VectorXd& g,
                            double tolerance = 1e-10);

// Consecutive epochs in windows of `length` (never across a target window); a remainder shorter
// than half a window joins the previous window. [begin, end) epoch ranges.
std::vector<std::pair<int, int>> epoch_windows(const Problem& problem, int length);

// Gauss–Newton on an assembled system: `assemble(x)` returns the normal equations at x (one pass
// over the data). Each step solves the normal equations restricted to the observable subspace
// (Bᵀ N B δ_y = −Bᵀ g, δ = B δ_y, minimum-norm where even that is singular), then moves into the
// bounds (observable::into_bounds). Stops after `max_passes` passes or when every step component is
// below 1e-9 of its bound width (converged).
struct GaussNewton {
  std::vector<double> x;
  int passes = 0;
  bool converged = false;
  observable::BoundsMove bounds;  // of the last step
  bool ever_clamped = false;      // some step was clamped (the observable part moved)
  Normal normal;                  // of the last pass (at the point before its step)
  NormalSolution solution;        // of the last pass, on the observable subspace
};
template <class Assemble>
GaussNewton gauss_newton(const BiasLayout& layout, const observable::Subspace& subspace,
                         std::vector<double> x, int max_passes, Assemble&& assemble);

// The normal equations restricted to the observable subspace: the solution's step is in parameter
// space (B δ_y), its pinv is B (BᵀNB)⁺ Bᵀ and its rank and null directions are those of BᵀNB
// (its null directions mapped back to parameter space): the method's own deficiency on top of the
// problem's.
NormalSolution solve_observable(const observable::Subspace& subspace, const Normal& normal);

// Words for the message: "rank 2 of 2 on the observable subspace; the problem is rank 2 of 4
// (unobservable: ...)", listing the method's own singular directions too.
std::string describe_rank(const Problem& problem, const observable::Subspace& subspace,
                          const NormalSolution& s);
// Names of the parameters at (within 1e-12 of) a bound.
std::string parameters_at_bounds(const BiasLayout& layout, const std::vector<double>& x);

// Biases of x (all sensors); helper.
inline Biases biases_of(const Problem& problem, const std::vector<double>& x) {
  return problem.layout().to_biases(x);
}

// ---- template body --------------------------------------------------------------------------
template <class Assemble>
GaussNewton gauss_newton(const BiasLayout& layout, const observable::Subspace& subspace,
                         std::vector<double> x, int max_passes, Assemble&& assemble) {
  GaussNewton out;
  const std::vector<double> lo = layout.lower(), hi = layout.upper();
  for (int pass = 0; pass < max_passes; ++pass) {
    out.normal = assemble(x);
    ++out.passes;
    out.solution = solve_observable(subspace, out.normal);
    if (!out.solution.step.allFinite()) break;  // non-finite data: keep the last finite point
    bool small = true;
    for (int p = 0; p < layout.size(); ++p) {
      const double step = out.solution.step[p];
      if (!(std::abs(step) <= 1e-9 * (hi[p] - lo[p]))) small = false;
      x[p] += step;
    }
    out.bounds = observable::into_bounds(layout, subspace, x);
    out.ever_clamped = out.ever_clamped || out.bounds.clamped;
    if (small) {
      out.converged = true;
      break;
    }
  }
  out.x = std::move(x);
  return out;
}

}  // namespace regbench::linearised
