#pragma once
// The observable subspace of a problem, and how a method keeps to it (docs/bounds.md §1,
// docs/methods.md §10). Shared by the linearised classics, the median and ceres-ls.
//
// Why. On a rank-deficient problem (co-located radars: the common range offset and the common
// rotation) a contrast-based method's own system is not exactly singular on noisy data: the noise
// gives the unobservable common modes a small curvature (two noisy points of one target are not on
// one line of sight), and the pairwise distance objective even slopes along them (a common range
// offset shrinks every point towards the shared site, and with it every distance). A rank test on
// that system keeps those directions, the estimate runs along them to the bounds, and clamping it
// there component by component moves the observable differences too (hundreds of metres).
//
// What. The null space is the problem's, not the method's: the core's Fisher information with the
// targets as nuisance (analyse_observability at the start point) is exactly singular along the
// common modes whatever the noise. A method steps only within the observable subspace (the
// orthogonal complement of that null space in parameter coordinates, the same subspace on which
// core's observable_error judges), so the unobservable part of its estimate stays at the start
// point's — zero bias where zero lies within the bounds: the minimum-norm point of the valley.
// Bounds are then met by moving along the null directions only (the nearest such point), which
// leaves the observable part untouched; only where no point of the valley lies within the bounds
// is the rest clamped, which does move the observable part, and the method says so.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "regbench/core/problem.hpp"

namespace regbench::observable {

struct Subspace {
  Eigen::MatrixXd basis;  // P × r orthonormal columns spanning the observable subspace
  Eigen::MatrixXd null;   // P × (P − r) orthonormal columns spanning the unobservable directions
  // A sparse basis of the observable subspace in reduced row echelon form (columns): column j has
  // a 1 at parameter pivots[j] and 0 at every other pivot, so the coordinates of an observable
  // vector are its entries at the pivots (e.g. A.range, A.azimuth for "A − B" on co-located radars).
  Eigen::MatrixXd coordinates;
  std::vector<int> pivots;
  std::string words;  // the unobservable directions in words; empty when full rank

  int rank() const { return static_cast<int>(basis.cols()); }
  bool full_rank() const { return null.cols() == 0; }
  // B Bᵀ v: the observable part of a parameter-space vector.
  Eigen::VectorXd project(const Eigen::VectorXd& v) const;
};

// From the core's observability analysis at biases `at` (params in layout order).
Subspace of_problem(const Problem& problem, const std::vector<double>& at);
// The full-rank subspace (identity) of a P-parameter problem.
Subspace full(int num_parameters);

// Puts x within the layout's bounds. First along the null directions only: the point of
// x + span(null) nearest to x (Euclidean, parameter units) within the bounds, by Dykstra's
// alternating projections. Where that set has no point within the bounds (or the problem is full
// rank), whatever is still outside is clamped component-wise.
struct BoundsMove {
  bool along_null = false;  // moved along unobservable directions (observable part unchanged)
  bool clamped = false;     // clamped component-wise: the observable part moved
};
BoundsMove into_bounds(const BiasLayout& layout, const Subspace& s, std::vector<double>& x);

}  // namespace regbench::observable
