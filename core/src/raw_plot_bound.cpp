#include "regbench/core/raw_plot_bound.hpp"

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <map>
#include <cmath>
#include <sstream>

#include "regbench/core/raw_plots.hpp"

namespace regbench {
namespace {

// The sensor's five components as the measurement model wants them.
std::array<double, kNumBiasComponents> components(const SensorBias& b) { return b.value; }

// Accumulates one target's blocks F_bᵀF_b, F_θᵀF_b, F_θᵀF_θ. F_θᵀF_θ of a spline is banded (a plot
// touches four consecutive points), so long splines keep it sparse and factor it by a sparse LDLᵀ.
struct TargetBlocks {
  static constexpr int kDenseLimit = 120;  // parameters up to which F_θᵀF_θ is stored dense
  Eigen::MatrixXd bb, tb, tt;
  std::vector<Eigen::Triplet<double>> triplets;
  int p;
  TargetBlocks(int P, int p_) : bb(Eigen::MatrixXd::Zero(P, P)), tb(Eigen::MatrixXd::Zero(p_, P)), p(p_) {
    if (p <= kDenseLimit) tt = Eigen::MatrixXd::Zero(p, p);
  }

  template <class FT, class EB>
  void add(int off, const FT& F, const EB& Eb) {
    const int width = static_cast<int>(F.cols());
    bb.noalias() += Eb.transpose() * Eb;
    tb.middleRows(off, width).noalias() += F.transpose() * Eb;
    if (p <= kDenseLimit) {
      tt.block(off, off, width, width).noalias() += F.transpose() * F;
      return;
    }
    const Eigen::MatrixXd G = F.transpose() * F;
    for (int i = 0; i < width; ++i)
      for (int j = 0; j < width; ++j) triplets.emplace_back(off + i, off + j, G(i, j));
  }

  Eigen::MatrixXd schur() const {
    if (p == 0) return bb;
    if (p <= kDenseLimit) {
      Eigen::VectorXd s(p);
      for (int i = 0; i < p; ++i) s[i] = tt(i, i) > 0.0 ? 1.0 / std::sqrt(tt(i, i)) : 1.0;
      Eigen::MatrixXd T = s.asDiagonal() * tt * s.asDiagonal();
      T.diagonal().array() += 1e-12;
      const Eigen::MatrixXd B = s.asDiagonal() * tb;
      return bb - B.transpose() * T.ldlt().solve(B);
    }
    Eigen::SparseMatrix<double> T(p, p);
    T.setFromTriplets(triplets.begin(), triplets.end());
    Eigen::VectorXd s(p);
    for (int i = 0; i < p; ++i) s[i] = T.coeff(i, i) > 0.0 ? 1.0 / std::sqrt(T.coeff(i, i)) : 1.0;
    T = s.asDiagonal() * T * s.asDiagonal();
    Eigen::SparseMatrix<double> I(p, p);
    I.setIdentity();
    T += 1e-12 * I;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(T);
    const Eigen::MatrixXd B = s.asDiagonal() * tb;
    return bb - B.transpose() * ldlt.solve(B);
  }
};

}  // namespace

Eigen::MatrixXd raw_plot_information(const Dataset& data, const std::vector<SensorPlacement>& placements,
                                     const BiasLayout& layout, const Biases& at,
                                     const std::vector<TargetTrajectory>& trajectories, int* plots_used) {
  return raw_plot_information(data, placements, layout, at, trajectories, {}, plots_used);
}

Eigen::MatrixXd raw_plot_information(const Dataset& data, const std::vector<SensorPlacement>& placements,
                                     const BiasLayout& layout, const Biases& at,
                                     const std::vector<TargetTrajectory>& trajectories,
                                     const std::vector<LocalTrajectory>& local, int* plots_used) {
  const int P = layout.size();
  const int dim = data.dimension;
  // Block index per target: spline/CV models first, then the functions (which win).
  std::map<int, std::size_t> index;
  std::vector<TargetBlocks> blocks;
  for (std::size_t t = 0; t < trajectories.size(); ++t) {
    index[trajectories[t].target] = blocks.size();
    blocks.emplace_back(P, trajectories[t].model.num_parameters());
  }
  std::map<int, std::size_t> local_index;
  for (std::size_t t = 0; t < local.size(); ++t) {
    local_index[local[t].target] = t;
    index[local[t].target] = blocks.size();
    blocks.emplace_back(P, local[t].num_parameters);
  }
  std::map<int, std::size_t> model_index;
  for (std::size_t t = 0; t < trajectories.size(); ++t) model_index[trajectories[t].target] = t;
  int used = 0;
  RawPlotLinearisation lin;
  Eigen::MatrixXd E(3, P), F;
  Eigen::MatrixXd dx;
  for (const Plot& plot : data.plots) {
    const auto it = index.find(plot.target);
    if (it == index.end()) continue;
    const Sensor& sensor = data.sensors[static_cast<std::size_t>(plot.sensor)];
    const SensorPlacement& pl = placements[static_cast<std::size_t>(plot.sensor)];
    const auto b = components(at[static_cast<std::size_t>(plot.sensor)]);
    TargetBlocks& blk = blocks[it->second];
    int off = 0;
    if (const auto li = local_index.find(plot.target); li != local_index.end()) {
      const LocalTrajectory& tr = local[li->second];
      Vec3 x, v;
      tr.at(plot.time_s - b[4], &x, &v, &dx);
      Eigen::Matrix3d WH;
      raw_plot_bias_jacobian(pl, dim, sensor.sigma, x, v, b.data(), &lin.d_bias, &WH);
      F = -(WH * dx).topRows(dim);
    } else {
      const TargetTrajectory& tr = trajectories[model_index.at(plot.target)];
      linearise_raw_plot(pl, dim, plot, sensor.sigma, tr.model, tr.params.data(), b.data(), &lin);
      const int d = tr.model.dimension;
      F = lin.d_points.leftCols(lin.support * d).topRows(dim);
      off = lin.first_point * d;
    }
    ++used;
    E.setZero();
    for (BiasComponent c : kAllBiasComponents) {
      const int col = layout.index_of(plot.sensor, c);
      if (col >= 0) E.col(col) = lin.d_bias.col(static_cast<int>(c));
    }
    blk.add(off, F, E.topRows(dim));
  }
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(P, P);
  for (const auto& blk : blocks) J += blk.schur();
  if (plots_used) *plots_used = used;
  return 0.5 * (J + J.transpose());
}

RawPlotBound raw_plot_bound(const Problem& problem, const Biases& at,
                            std::vector<TargetTrajectory> trajectories, std::string model_words,
                            const ObservabilityOptions& options, const std::vector<LocalTrajectory>& local) {
  RawPlotBound out;
  Eigen::MatrixXd J = raw_plot_information(problem.dataset(), problem.placements(), problem.layout(), at,
                                           trajectories, local, &out.plots_used);
  out.information = analyse_information(std::move(J), problem.layout(), problem.sensors(), options);
  out.trajectories = std::move(trajectories);
  out.model = std::move(model_words);
  return out;
}

std::vector<CorrectedTrack> corrected_tracks(const Problem& problem, const Biases& at) {
  const Dataset& data = problem.dataset();
  std::map<int, CorrectedTrack> tracks;
  for (const Plot& plot : data.plots) {
    CorrectedTrack& tr = tracks[plot.target];
    tr.target = plot.target;
    tr.times_by_sensor.resize(data.sensors.size());
    const auto b = components(at[static_cast<std::size_t>(plot.sensor)]);
    const double t = plot.time_s - b[4];
    tr.times_by_sensor[static_cast<std::size_t>(plot.sensor)].push_back(t);
    tr.times.push_back(t);
    tr.points.push_back(corrected_point_direct(problem.placements()[static_cast<std::size_t>(plot.sensor)],
                                               data.dimension, plot.range_m, plot.azimuth_deg,
                                               third_coordinate(plot, data.sensors[static_cast<std::size_t>(plot.sensor)].measurement),
                                               b.data()));
  }
  std::vector<CorrectedTrack> out;
  for (auto& [id, tr] : tracks) out.push_back(std::move(tr));
  return out;
}

std::vector<TargetTrajectory> fitted_spline_trajectories(const Problem& problem, const Biases& at,
                                                         const KnotRule& rule, double knot_spacing_s) {
  std::vector<TargetTrajectory> out;
  for (const CorrectedTrack& tr : corrected_tracks(problem, at)) {
    if (tr.times.empty()) continue;
    const auto [lo, hi] = std::minmax_element(tr.times.begin(), tr.times.end());
    const double spacing = knot_spacing_s > 0.0 ? knot_spacing_s : choose_knot_spacing(tr.times_by_sensor, rule);
    TargetTrajectory t;
    t.target = tr.target;
    t.model = TrajectoryModel::cubic_spline(problem.dimension(), *lo, *hi, spacing);
    t.params = fit_trajectory(t.model, tr.times, tr.points);
    out.push_back(std::move(t));
  }
  return out;
}

std::string describe_spline_trajectories(const std::vector<TargetTrajectory>& trajectories,
                                         const KnotRule& rule, double knot_spacing_s) {
  std::ostringstream os;
  os.precision(4);
  os << "uniform cubic B-spline per target (the trajectory as nuisance); knot spacing ";
  if (knot_spacing_s > 0.0)
    os << "given: " << knot_spacing_s << " s";
  else
    os << "by the knot rule: every sensor that sees the target has on average at least "
       << rule.min_plots_per_interval << " plots per knot interval (spacing = "
       << rule.min_plots_per_interval << " x the largest mean plot interval), at most the track's span";
  os << "; chosen:";
  for (const auto& t : trajectories)
    os << " target " << t.target << " " << t.model.knot_spacing << " s x " << t.model.num_intervals << ";";
  return os.str();
}

RawPlotBound spline_raw_plot_bound(const Problem& problem, const Biases& at, const KnotRule& rule,
                                   double knot_spacing_s, const ObservabilityOptions& options) {
  auto trajectories = fitted_spline_trajectories(problem, at, rule, knot_spacing_s);
  std::string words = describe_spline_trajectories(trajectories, rule, knot_spacing_s);
  return raw_plot_bound(problem, at, std::move(trajectories), std::move(words), options);
}

}  // namespace regbench

namespace regbench {
namespace {

// Wilson–Hilferty approximation of the χ² quantile for `dof` degrees of freedom at normal z.
double chi2_quantile(double dof, double z) {
  if (dof <= 0) return 0.0;
  const double a = 2.0 / (9.0 * dof);
  const double c = 1.0 - a + z * std::sqrt(a);
  return dof * c * c * c;
}

// The normal quantile of p.
double normal_quantile(double p) {
  // Bisection on erfc: exact to 1e-10, a few dozen evaluations.
  double lo = -10, hi = 10;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(-mid / std::sqrt(2.0)) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

double refine_trajectory(const Problem& problem, const Biases& at, TargetTrajectory& tr, int* rows,
                         int iterations) {
  const Dataset& data = problem.dataset();
  const int dim = data.dimension, p = tr.model.num_parameters(), d = tr.model.dimension;
  RawPlotLinearisation lin;
  double chi2 = 0.0;
  for (int it = 0; it <= iterations; ++it) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(p, p);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(p);
    chi2 = 0.0;
    int n = 0;
    for (const Plot& plot : data.plots) {
      if (plot.target != tr.target) continue;
      const auto b = components(at[static_cast<std::size_t>(plot.sensor)]);
      linearise_raw_plot(problem.placements()[static_cast<std::size_t>(plot.sensor)], dim, plot,
                         data.sensors[static_cast<std::size_t>(plot.sensor)].sigma, tr.model,
                         tr.params.data(), b.data(), &lin);
      const int w = lin.support * d, off = lin.first_point * d;
      const auto F = lin.d_points.leftCols(w).topRows(dim);
      const auto e = lin.residual.head(dim);
      chi2 += e.squaredNorm();
      n += dim;
      A.block(off, off, w, w).noalias() += F.transpose() * F;
      g.segment(off, w).noalias() += F.transpose() * e;
    }
    if (rows) *rows = n;
    if (it == iterations || n == 0) break;
    A.diagonal().array() += 1e-12 * std::max(1.0, A.diagonal().maxCoeff());
    const Eigen::VectorXd step = -A.ldlt().solve(g);  // e(θ + δ) ≈ e + Fδ
    for (int k = 0; k < p; ++k) tr.params[static_cast<std::size_t>(k)] += step[k];
    if (step.norm() < 1e-9 * (1.0 + Eigen::Map<Eigen::VectorXd>(tr.params.data(), p).norm())) {
      iterations = it + 1;  // one more pass for χ² at the final point
    }
  }
  return chi2;
}

std::vector<TargetTrajectory> selected_trajectories(const Problem& problem, const Biases& at,
                                                    const ModelSelection& selection, std::string* words) {
  const double z = normal_quantile(selection.acceptance);
  const int dim = problem.dimension();
  std::ostringstream os;
  os.precision(4);
  os << "per target the sparsest of constant velocity and cubic B-splines of 1, 2, 4, ... intervals "
     << "(down to " << selection.densest_plots_per_interval << " plots of every sensor per interval) "
     << "that the plots do not reject (residual chi-square) and that the next denser one does not "
     << "improve significantly (likelihood ratio), both at the " << selection.acceptance << " quantile; chosen:";
  std::vector<TargetTrajectory> out;
  for (const CorrectedTrack& ct : corrected_tracks(problem, at)) {
    if (ct.times.size() < 2) continue;
    const auto [lo, hi] = std::minmax_element(ct.times.begin(), ct.times.end());
    const double densest = choose_knot_spacing(ct.times_by_sensor, KnotRule{selection.densest_plots_per_interval});
    const int max_intervals = std::max(1, static_cast<int>(std::floor((*hi - *lo) / densest + 1e-9)));
    std::vector<TrajectoryModel> candidates = {TrajectoryModel::constant_velocity(dim, *lo)};
    for (int L = 1; L <= max_intervals; L *= 2)
      candidates.push_back(TrajectoryModel::cubic_spline(dim, *lo, *hi, (*hi - *lo) / L));
    // Fits candidate c (memoised): the trajectory and its residual χ² with the biases held at `at`.
    std::vector<TargetTrajectory> fit(candidates.size());
    std::vector<double> chi2(candidates.size(), -1.0);
    std::vector<int> rows(candidates.size(), 0);
    auto fitted = [&](std::size_t c) {
      if (chi2[c] < 0.0) {
        fit[c].target = ct.target;
        fit[c].model = candidates[c];
        fit[c].params = fit_trajectory(fit[c].model, ct.times, ct.points);
        chi2[c] = refine_trajectory(problem, at, fit[c], &rows[c]);
      }
      return chi2[c];
    };
    std::size_t chosen = candidates.size() - 1;
    for (std::size_t c = 0; c + 1 < candidates.size(); ++c) {
      const double x2 = fitted(c);
      if (x2 > chi2_quantile(rows[c] - candidates[c].num_parameters(), z)) continue;  // rejected
      const double gain = x2 - fitted(c + 1);
      const double dp = candidates[c + 1].num_parameters() - candidates[c].num_parameters();
      if (gain <= chi2_quantile(dp, z)) {  // the denser model explains nothing more
        chosen = c;
        break;
      }
    }
    fitted(chosen);
    os << " target " << ct.target << ": "
       << (candidates[chosen].kind == TrajectoryKind::kConstantVelocity
               ? std::string("constant velocity")
               : "cubic B-spline, " + std::to_string(candidates[chosen].num_intervals) + " intervals of " +
                     std::to_string(candidates[chosen].knot_spacing) + " s")
       << " (chi-square " << chi2[chosen] << ", " << rows[chosen] - candidates[chosen].num_parameters() << " dof);";
    out.push_back(std::move(fit[chosen]));
  }
  if (words) *words = os.str();
  return out;
}

RawPlotBound selected_raw_plot_bound(const Problem& problem, const Biases& at,
                                     const ModelSelection& selection, const ObservabilityOptions& options) {
  std::string words;
  auto trajectories = selected_trajectories(problem, at, selection, &words);
  return raw_plot_bound(problem, at, std::move(trajectories), std::move(words), options);
}

}  // namespace regbench
