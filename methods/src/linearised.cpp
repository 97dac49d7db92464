// The linearised registration model (see regbench/methods/linearised.hpp): per-epoch contrast
// systems from the core's point Jacobians, normal equations, a rank-revealing minimum-norm solve on
// the observable subspace and consecutive-epoch windows.
#include "regbench/methods/linearised.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "regbench/core/measurement_model.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/observability.hpp"

namespace regbench::linearised {

EpochSystem epoch_system(const Problem& problem, int epoch, const Biases& b, Contrasts contrasts,
                         bool with_covariance, bool full_covariance) {
  const AlignedData& a = problem.aligned();
  const BiasLayout& layout = problem.layout();
  const int dim = problem.dimension() == 2 ? 2 : 3;
  const int n = layout.size();
  std::vector<int> present;
  for (int i = 0; i < problem.num_sensors(); ++i)
    if (a.sensors[i].present[epoch] != 0.0) present.push_back(i);

  // Per present sensor: point, the parameter Jacobian (dim × n) and the point covariance.
  const int np = static_cast<int>(present.size());
  std::vector<Vec3> point(np);
  std::vector<Eigen::MatrixXd> jac(np, Eigen::MatrixXd::Zero(dim, n));
  std::vector<Eigen::MatrixXd> cov(np);
  for (int s = 0; s < np; ++s) {
    const int i = present[s];
    const PointJacobian pj = point_jacobian(problem, i, epoch, b[i]);
    point[s] = pj.p;
    for (BiasComponent c : kAllBiasComponents) {
      const int col = layout.index_of(i, c);
      if (col < 0) continue;
      jac[s].col(col) = pj.d_bias.col(static_cast<int>(c)).head(dim);
    }
    if (with_covariance) {
      const Sensor& sensor = problem.sensors()[i];
      const Eigen::Vector3d var = sensor.measurement_variance(problem.dimension());
      const Eigen::Matrix3d D = pj.d_meas;
      const Eigen::Matrix3d C = D * var.asDiagonal() * D.transpose();
      cov[s] = C.topLeftCorner(dim, dim);
    }
  }

  EpochSystem out;
  out.epoch = epoch;
  out.weight = a.info_weight[epoch];
  std::vector<std::pair<int, int>> local;  // indices into present
  if (contrasts == Contrasts::kAllPairs) {
    for (int s = 0; s < np; ++s)
      for (int t = s + 1; t < np; ++t) local.emplace_back(s, t);
  } else {
    for (int t = 1; t < np; ++t) local.emplace_back(0, t);
  }
  const int m = static_cast<int>(local.size()) * dim;
  out.d.resize(m);
  out.G.resize(m, n);
  for (std::size_t c = 0; c < local.size(); ++c) {
    const auto [s, t] = local[c];
    out.pairs.emplace_back(present[s], present[t]);
    const int row = static_cast<int>(c) * dim;
    out.d.segment(row, dim) = (point[s] - point[t]).head(dim);
    out.G.middleRows(row, dim) = jac[s] - jac[t];
  }
  if (with_covariance) {
    out.point_covariance = cov;
    out.local_pairs = local;
  }
  if (with_covariance && full_covariance) {
    out.covariance = Eigen::MatrixXd::Zero(m, m);
    for (std::size_t c = 0; c < local.size(); ++c) {
      for (std::size_t e = 0; e < local.size(); ++e) {
        const auto [i, j] = local[c];
        const auto [k, l] = local[e];
        auto block = out.covariance.block(static_cast<int>(c) * dim, static_cast<int>(e) * dim, dim, dim);
        if (i == k) block += cov[i];
        if (i == l) block -= cov[i];
        if (j == k) block -= cov[j];
        if (j == l) block += cov[j];
      }
    }
  }
  return out;
}

Eigen::MatrixXd contrast_sandwich(const EpochSystem& sys) {
  const int n = static_cast<int>(sys.G.cols());
  const int np = static_cast<int>(sys.point_covariance.size());
  if (np == 0) return Eigen::MatrixXd::Zero(n, n);
  const int dim = static_cast<int>(sys.point_covariance.front().rows());
  std::vector<Eigen::MatrixXd> M(static_cast<std::size_t>(np), Eigen::MatrixXd::Zero(dim, n));
  for (std::size_t c = 0; c < sys.local_pairs.size(); ++c) {
    const auto [s, t] = sys.local_pairs[c];
    const auto rows = sys.G.middleRows(static_cast<int>(c) * dim, dim);
    M[s] += rows;  // d_c = p_s − p_t
    M[t] -= rows;
  }
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n, n);
  for (int s = 0; s < np; ++s) out.noalias() += M[s].transpose() * sys.point_covariance[s] * M[s];
  return out;
}

Normal::Normal(int n)
    : N(Eigen::MatrixXd::Zero(n, n)), g(Eigen::VectorXd::Zero(n)) {}

void Normal::add(const Eigen::VectorXd& d, const Eigen::MatrixXd& G, const Eigen::MatrixXd& W) {
  if (W.size() == 0) {
    N.noalias() += G.transpose() * G;
    g.noalias() += G.transpose() * d;
    cost += d.squaredNorm();
  } else {
    const Eigen::MatrixXd WG = W * G;
    N.noalias() += G.transpose() * WG;
    g.noalias() += WG.transpose() * d;
    cost += d.dot(W * d);
  }
  equations += d.size();
}

NormalSolution solve_normal(const Eigen::MatrixXd& N, const Eigen::VectorXd& g, double tolerance) {
  const int n = static_cast<int>(N.rows());
  NormalSolution out;
  out.step = Eigen::VectorXd::Zero(n);
  out.pinv = Eigen::MatrixXd::Zero(n, n);
  if (n == 0) return out;
  Eigen::VectorXd s(n);
  for (int p = 0; p < n; ++p) s[p] = N(p, p) > 0.0 ? std::sqrt(N(p, p)) : 1.0;
  const Eigen::VectorXd inv_s = s.cwiseInverse();
  const Eigen::MatrixXd scaled = inv_s.asDiagonal() * N * inv_s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (scaled + scaled.transpose()));
  if (eig.info() != Eigen::Success) {
    out.step.setConstant(std::numeric_limits<double>::quiet_NaN());
    return out;
  }
  const Eigen::VectorXd& lambda = eig.eigenvalues();  // ascending
  const double lmax = lambda[n - 1];
  Eigen::MatrixXd pinv_scaled = Eigen::MatrixXd::Zero(n, n);
  double lmin_kept = 0.0;
  for (int q = 0; q < n; ++q) {
    const Eigen::VectorXd v = eig.eigenvectors().col(q);
    if (lmax > 0.0 && lambda[q] > tolerance * lmax) {
      pinv_scaled.noalias() += v * v.transpose() / lambda[q];
      if (out.rank == 0) lmin_kept = lambda[q];
      ++out.rank;
    } else {
      // Null direction of the scaled matrix, back in parameter units.
      Eigen::VectorXd u = inv_s.asDiagonal() * v;
      out.null_directions.push_back(u / u.norm());
    }
  }
  out.condition = out.rank == n && lmin_kept > 0.0 ? lmax / lmin_kept
                                                   : std::numeric_limits<double>::infinity();
  out.pinv = inv_s.asDiagonal() * pinv_scaled * inv_s.asDiagonal();
  out.step = -(out.pinv * g);
  return out;
}

std::vector<std::pair<int, int>> epoch_windows(const Problem& problem, int length) {
  std::vector<std::pair<int, int>> out;
  const int len = std::max(1, length);
  for (const TargetWindow& w : problem.aligned().windows) {
    const int end = w.first_epoch + w.num_epochs;
    const std::size_t first_of_target = out.size();
    for (int begin = w.first_epoch; begin < end; begin += len) {
      const int stop = std::min(end, begin + len);
      if (stop - begin < (len + 1) / 2 && out.size() > first_of_target) {
        out.back().second = stop;  // a short remainder joins the previous window
      } else {
        out.emplace_back(begin, stop);
      }
    }
  }
  return out;
}

NormalSolution solve_observable(const observable::Subspace& subspace, const Normal& normal) {
  if (subspace.full_rank()) return solve_normal(normal.N, normal.g);
  const Eigen::MatrixXd& B = subspace.basis;
  NormalSolution reduced = solve_normal(B.transpose() * normal.N * B, B.transpose() * normal.g);
  NormalSolution out;
  out.step = B * reduced.step;
  out.pinv = B * reduced.pinv * B.transpose();
  out.rank = reduced.rank;
  out.condition = reduced.condition;
  for (const Eigen::VectorXd& v : reduced.null_directions) out.null_directions.push_back((B * v).normalized());
  return out;
}

std::string describe_rank(const Problem& problem, const observable::Subspace& subspace,
                          const NormalSolution& s) {
  std::ostringstream os;
  os << "rank " << s.rank << " of " << subspace.rank();
  if (!subspace.full_rank()) os << " on the observable subspace";
  if (!s.null_directions.empty()) {
    os << " (singular along: ";
    for (std::size_t q = 0; q < s.null_directions.size(); ++q) {
      os << (q ? "; " : "")
         << describe_direction(problem.layout(), problem.sensors(), s.null_directions[q]);
    }
    os << ")";
  }
  if (!subspace.full_rank()) {
    os << "; the problem is rank " << subspace.rank() << " of " << problem.num_parameters()
       << " (unobservable: " << subspace.words
       << "), held at the start point's (minimum norm) within the bounds";
  }
  return os.str();
}

std::string parameters_at_bounds(const BiasLayout& layout, const std::vector<double>& x) {
  std::string out;
  for (int p = 0; p < layout.size(); ++p) {
    const auto& par = layout.parameter(p);
    const double tol = 1e-12 * std::max(1.0, par.bounds.upper - par.bounds.lower);
    if (x[p] <= par.bounds.lower + tol || x[p] >= par.bounds.upper - tol)
      out += (out.empty() ? "" : ", ") + par.name;
  }
  return out;
}

}  // namespace regbench::linearised
