#include "regbench/core/trajectory.hpp"

#include <Eigen/Dense>
#include <stdexcept>

namespace regbench {

TrajectoryModel TrajectoryModel::constant_velocity(int dimension, double t0) {
  TrajectoryModel m;
  m.kind = TrajectoryKind::kConstantVelocity;
  m.dimension = dimension;
  m.t0 = t0;
  return m;
}

TrajectoryModel TrajectoryModel::cubic_spline(int dimension, double t_begin, double t_end, double spacing) {
  if (!(spacing > 0.0) || !(t_end >= t_begin)) throw std::invalid_argument("cubic_spline: bad span or spacing");
  TrajectoryModel m;
  m.kind = TrajectoryKind::kCubicSpline;
  m.dimension = dimension;
  m.t0 = t_begin;
  const double span = t_end - t_begin;
  m.num_intervals = std::max(1, static_cast<int>(std::ceil(span / spacing - 1e-9)));
  m.knot_spacing = span > 0.0 ? span / m.num_intervals : spacing;
  return m;
}

double choose_knot_spacing(const std::vector<std::vector<double>>& times_by_sensor, const KnotRule& rule) {
  double lo = INFINITY, hi = -INFINITY, widest_gap = 0.0;
  for (const auto& t : times_by_sensor) {
    if (t.empty()) continue;
    const auto [mn, mx] = std::minmax_element(t.begin(), t.end());
    lo = std::min(lo, *mn);
    hi = std::max(hi, *mx);
    if (t.size() >= 2) widest_gap = std::max(widest_gap, (*mx - *mn) / static_cast<double>(t.size() - 1));
  }
  const double span = hi > lo ? hi - lo : 1.0;
  if (!(widest_gap > 0.0)) return span;
  return std::min(span, rule.min_plots_per_interval * widest_gap);
}

std::vector<double> fit_trajectory(const TrajectoryModel& model, const std::vector<double>& times,
                                   const std::vector<Vec3>& points) {
  const int n = model.num_points();
  const int d = model.dimension;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, d);
  for (std::size_t j = 0; j < times.size(); ++j) {
    double w[4], dw[4];
    const int first = model.basis(times[j], w, dw);
    for (int a = 0; a < model.support(); ++a) {
      for (int c = 0; c < model.support(); ++c) A(first + a, first + c) += w[a] * w[c];
      for (int k = 0; k < d; ++k) b(first + a, k) += w[a] * points[j][k];
    }
  }
  if (model.kind == TrajectoryKind::kCubicSpline) {
    // Faint curvature penalty: negligible where points exist, decisive where none do.
    const double lambda = 1e-6 * std::max(1.0, A.diagonal().maxCoeff());
    for (int i = 0; i + 2 < n; ++i) {
      const double c[3] = {1.0, -2.0, 1.0};
      for (int a = 0; a < 3; ++a)
        for (int e = 0; e < 3; ++e) A(i + a, i + e) += lambda * c[a] * c[e];
    }
  }
  const Eigen::MatrixXd x = A.ldlt().solve(b);
  std::vector<double> params(static_cast<std::size_t>(n * d));
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < d; ++k) params[static_cast<std::size_t>(i * d + k)] = x(i, k);
  return params;
}

}  // namespace regbench
