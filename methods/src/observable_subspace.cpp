// The observable subspace and bounds along the null directions; see
// regbench/methods/observable_subspace.hpp.
#include "regbench/methods/observable_subspace.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "regbench/core/observability.hpp"
#include "regbench/core/row_reduce.hpp"

namespace regbench::observable {

Eigen::VectorXd Subspace::project(const Eigen::VectorXd& v) const {
  if (full_rank()) return v;
  return basis * (basis.transpose() * v);
}

Subspace full(int num_parameters) {
  Subspace s;
  s.basis = Eigen::MatrixXd::Identity(num_parameters, num_parameters);
  s.null = Eigen::MatrixXd::Zero(num_parameters, 0);
  s.coordinates = s.basis;
  for (int p = 0; p < num_parameters; ++p) s.pivots.push_back(p);
  return s;
}

Subspace of_problem(const Problem& problem, const std::vector<double>& at) {
  const int P = problem.num_parameters();
  const Observability obs = analyse_observability(problem, problem.layout().to_biases(at));
  // Not a rank-0 problem but none: a value of the input overflows the model (the method fails).
  if (!obs.fisher.allFinite())
    throw std::runtime_error("the bias information is not finite: the model cannot be evaluated on this input");
  if (obs.full_rank || P == 0) return full(P);
  Subspace s;
  s.basis = obs.observable_basis;
  const int r = static_cast<int>(s.basis.cols());
  // The null space: the orthogonal complement of the observable basis.
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(s.basis);
  const Eigen::MatrixXd Q = qr.householderQ() * Eigen::MatrixXd::Identity(P, P);
  s.null = Q.rightCols(P - r);
  Eigen::MatrixXd rows = s.basis.transpose();
  s.pivots = row_reduce(rows);
  s.coordinates = rows.topRows(static_cast<int>(s.pivots.size())).transpose();
  for (std::size_t q = 0; q < obs.unobservable.size(); ++q)
    s.words += (q ? "; " : "") + obs.unobservable[q].words;
  return s;
}

namespace {

bool inside(const std::vector<double>& lo, const std::vector<double>& hi, const Eigen::VectorXd& v,
            double relative) {
  for (int p = 0; p < v.size(); ++p) {
    const double tol = relative * std::max(1.0, hi[p] - lo[p]);
    if (!(v[p] >= lo[p] - tol && v[p] <= hi[p] + tol)) return false;
  }
  return true;
}

Eigen::VectorXd clamp_box(const std::vector<double>& lo, const std::vector<double>& hi,
                          Eigen::VectorXd v) {
  for (int p = 0; p < v.size(); ++p) v[p] = std::clamp(v[p], lo[p], hi[p]);
  return v;
}

}  // namespace

BoundsMove into_bounds(const BiasLayout& layout, const Subspace& s, std::vector<double>& x) {
  BoundsMove out;
  if (layout.within_bounds(x)) return out;
  const std::vector<double> lo = layout.lower(), hi = layout.upper();
  const Eigen::Map<Eigen::VectorXd> x0(x.data(), static_cast<Eigen::Index>(x.size()));
  if (!s.full_rank()) {
    // Dykstra: alternate the projection onto the affine set x0 + span(null) (no correction term is
    // needed for an affine set) and onto the box (with its correction term); the iterates converge
    // to the projection of x0 onto their intersection when it is not empty.
    const Eigen::VectorXd origin = x0;
    auto onto_valley = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
      return origin + s.null * (s.null.transpose() * (v - origin));
    };
    Eigen::VectorXd v = origin, q = Eigen::VectorXd::Zero(origin.size());
    Eigen::VectorXd on_valley = origin;
    for (int it = 0; it < 20000; ++it) {
      on_valley = onto_valley(v);
      const Eigen::VectorXd in_box = clamp_box(lo, hi, on_valley + q);
      q = on_valley + q - in_box;
      const double change = (in_box - v).cwiseAbs().maxCoeff();
      v = in_box;
      if (inside(lo, hi, on_valley, 1e-12) || change <= 1e-14 * (1.0 + v.cwiseAbs().maxCoeff())) break;
    }
    if (inside(lo, hi, on_valley, 1e-9)) {
      out.along_null = true;
      x.assign(on_valley.data(), on_valley.data() + on_valley.size());
      layout.clamp(x);  // what is left is below 1e-9 of a bound's width
      return out;
    }
    // No point of the valley within the bounds: the nearest one found, then clamp.
    x.assign(on_valley.data(), on_valley.data() + on_valley.size());
    out.along_null = true;
  }
  out.clamped = layout.clamp(x);
  return out;
}

}  // namespace regbench::observable
