#include "regbench/core/trajectory.hpp"

#include <Eigen/Dense>

#include "regbench/core/banded_spd.hpp"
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
  double lo = INFINITY, hi = -INFINITY, widest_gap = 0.0, widest_counted_gap = 0.0;
  const std::size_t counted = static_cast<std::size_t>(std::max(2, rule.min_plots_to_count));
  for (const auto& t : times_by_sensor) {
    if (t.empty()) continue;
    const auto [mn, mx] = std::minmax_element(t.begin(), t.end());
    lo = std::min(lo, *mn);
    hi = std::max(hi, *mx);
    if (t.size() < 2) continue;
    const double gap = (*mx - *mn) / static_cast<double>(t.size() - 1);
    widest_gap = std::max(widest_gap, gap);
    if (t.size() >= counted) widest_counted_gap = std::max(widest_counted_gap, gap);
  }
  if (widest_counted_gap > 0.0) widest_gap = widest_counted_gap;
  const double span = hi > lo ? hi - lo : 1.0;
  if (!(widest_gap > 0.0)) return span;
  return std::min(span, rule.min_plots_per_interval * widest_gap);
}

std::vector<double> fit_trajectory(const TrajectoryModel& model, const std::vector<double>& times,
                                   const std::vector<Vec3>& points) {
  const int n = model.num_points();
  const int d = model.dimension;
  BandedSpd A(n, model.support());
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n, d);
  for (std::size_t j = 0; j < times.size(); ++j) {
    double w[4], dw[4];
    const int first = model.basis(times[j], w, dw);
    for (int a = 0; a < model.support(); ++a) {
      for (int c = 0; c <= a; ++c) A.lower(first + a, first + c) += w[a] * w[c];
      for (int k = 0; k < d; ++k) b(first + a, k) += w[a] * points[j][k];
    }
  }
  if (model.kind == TrajectoryKind::kCubicSpline) {
    // Faint curvature penalty: negligible where points exist, decisive where none do.
    const double lambda = 1e-6 * std::max(1.0, A.max_diagonal());
    const double c[3] = {1.0, -2.0, 1.0};
    for (int i = 0; i + 2 < n; ++i)
      for (int a = 0; a < 3; ++a)
        for (int e = 0; e <= a; ++e) A.lower(i + a, i + e) += lambda * c[a] * c[e];
  }
  A.factor();
  A.solve_columns_in_place(b);
  std::vector<double> params(static_cast<std::size_t>(n * d));
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < d; ++k) params[static_cast<std::size_t>(i * d + k)] = b(i, k);
  return params;
}

std::vector<double> embed_trajectory(const TrajectoryModel& from, const std::vector<double>& params,
                                     const TrajectoryModel& to) {
  const int d = from.dimension;
  if (to.dimension != d || static_cast<int>(params.size()) != from.num_parameters()) return {};
  const bool same_span = std::abs(to.t0 - from.t0) <= 1e-9 * (1.0 + std::abs(from.t0)) &&
                         std::abs(to.num_intervals * to.knot_spacing - from.num_intervals * from.knot_spacing) <=
                             1e-9 * (1.0 + from.num_intervals * from.knot_spacing);
  std::vector<double> out(static_cast<std::size_t>(to.num_parameters()));
  auto c = [&](int j, int k) { return params[static_cast<std::size_t>(j * d + k)]; };
  auto set = [&](int j, int k, double v) { out[static_cast<std::size_t>(j * d + k)] = v; };
  if (from.kind == to.kind && from.num_parameters() == to.num_parameters() && same_span) return params;
  if (from.kind == TrajectoryKind::kConstantVelocity && to.kind == TrajectoryKind::kConstantVelocity) {
    for (int k = 0; k < d; ++k) {  // the same line referred to another t0
      set(0, k, c(0, k) + (to.t0 - from.t0) * c(1, k));
      set(1, k, c(1, k));
    }
    return out;
  }
  if (from.kind == TrajectoryKind::kConstantVelocity && to.kind == TrajectoryKind::kCubicSpline) {
    for (int j = 0; j < to.num_points(); ++j) {
      const double dt = to.t0 + (j - 1) * to.knot_spacing - from.t0;
      for (int k = 0; k < d; ++k) set(j, k, c(0, k) + dt * c(1, k));
    }
    return out;
  }
  if (from.kind == TrajectoryKind::kCubicSpline && to.kind == TrajectoryKind::kCubicSpline && same_span &&
      to.num_intervals == 2 * from.num_intervals) {
    const int L = from.num_intervals;
    for (int k = 0; k < d; ++k) {
      for (int j = 0; j <= L + 1; ++j) set(2 * j, k, 0.5 * (c(j, k) + c(j + 1, k)));
      for (int j = 1; j <= L + 1; ++j) set(2 * j - 1, k, (c(j - 1, k) + 6.0 * c(j, k) + c(j + 1, k)) / 8.0);
    }
    return out;
  }
  return {};
}

}  // namespace regbench
