#include "regbench/core/raw_plot_bound.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <map>
#include <cmath>
#include <optional>
#include <sstream>
#include <type_traits>

#include "regbench/core/banded_spd.hpp"
#include "regbench/core/chi_square.hpp"
#include "regbench/core/evaluation_pool.hpp"
#include "regbench/core/raw_plots.hpp"

namespace regbench {
namespace {

// The sensor's five components as the measurement model wants them.
std::array<double, kNumBiasComponents> components(const SensorBias& b) { return b.value; }

// Accumulates one target's blocks: per sensor s, F_bᵀF_b and F_θᵀF_b over its five components
// (fixed-size products; scattered to the layout's free columns in schur()), and F_θᵀF_θ. F_θᵀF_θ of
// a spline is banded (a plot touches four consecutive points): long splines keep it in banded
// storage (banded_spd.hpp) and factor it in time and memory linear in their length.
struct TargetBlocks {
  // Parameters up to which F_θᵀF_θ is stored dense: CV and a spline of a few intervals, where the band
  // is most of the matrix; beyond, a dense factor costs p³ against the band's p·b².
  static constexpr int kDenseLimit = 24;
  int p;
  bool banded;
  Eigen::MatrixXd tt;
  BandedSpd band;
  std::vector<Eigen::Matrix<double, 5, 5>> bb;
  std::vector<Eigen::MatrixXd> tb;  // p × 5 per sensor, allocated at its first plot
  TargetBlocks(int p_, int num_sensors, int bandwidth)
      : p(p_), banded(p_ > kDenseLimit && bandwidth > 0 && bandwidth <= 12),
        bb(static_cast<std::size_t>(num_sensors), Eigen::Matrix<double, 5, 5>::Zero()),
        tb(static_cast<std::size_t>(num_sensors)) {
    if (banded)
      band.reset(p, bandwidth);
    else
      tt = Eigen::MatrixXd::Zero(p, p);
  }

  // One plot of `sensor` on a model trajectory (d coordinates per point) from parameter `off` on,
  // its point Jacobian in factors (raw_plots.hpp).
  void add(int sensor, int off, int d, const RawPlotLinearisation& lin) {
    const auto s = static_cast<std::size_t>(sensor);
    bb[s].noalias() += lin.d_bias.transpose().lazyProduct(lin.d_bias);
    if (tb[s].size() == 0) tb[s] = Eigen::MatrixXd::Zero(p, 5);
    with_point_products(lin, d, 1.0, [&](const auto& pp) {
      constexpr int W = std::decay_t<decltype(pp)>::W;
      tb[s].template middleRows<W>(off) += pp.rows(lin.d_bias);
      const Eigen::Matrix<double, W, W> G = pp.information();
      if (banded)
        band.add_block(off, G, W);
      else
        tt.template block<W, W>(off, off) += G;
    });
  }

  // One plot of `sensor` on a trajectory given as a function: F (3 × p) on every parameter.
  void add(int sensor, const Eigen::MatrixXd& F, const Eigen::Matrix<double, 3, 5>& Eb) {
    const auto s = static_cast<std::size_t>(sensor);
    bb[s].noalias() += Eb.transpose().lazyProduct(Eb);
    if (tb[s].size() == 0) tb[s] = Eigen::MatrixXd::Zero(p, 5);
    tb[s].noalias() += F.transpose() * Eb;
    tt.noalias() += F.transpose() * F;
  }

  Eigen::MatrixXd schur(const BiasLayout& layout) {
    const int P = layout.size();
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(P, P), B = Eigen::MatrixXd::Zero(p, P);
    for (std::size_t s = 0; s < bb.size(); ++s) {
      if (tb[s].size() == 0) continue;
      for (int a = 0; a < kNumBiasComponents; ++a) {
        const int ca = layout.index_of(static_cast<int>(s), static_cast<BiasComponent>(a));
        if (ca < 0) continue;
        B.col(ca) = tb[s].col(a);
        for (int e = 0; e < kNumBiasComponents; ++e) {
          const int ce = layout.index_of(static_cast<int>(s), static_cast<BiasComponent>(e));
          if (ce >= 0) J(ca, ce) = bb[s](a, e);
        }
      }
    }
    if (p == 0) return J;
    Eigen::VectorXd sc(p);
    if (!banded) {
      for (int i = 0; i < p; ++i) sc[i] = tt(i, i) > 0.0 ? 1.0 / std::sqrt(tt(i, i)) : 1.0;
      Eigen::MatrixXd T = sc.asDiagonal() * tt * sc.asDiagonal();
      T.diagonal().array() += 1e-12;
      const Eigen::MatrixXd Bs = sc.asDiagonal() * B;
      return J - Bs.transpose() * T.ldlt().solve(Bs);
    }
    for (int i = 0; i < p; ++i) sc[i] = band.lower(i, i) > 0.0 ? 1.0 / std::sqrt(band.lower(i, i)) : 1.0;
    band.scale(sc);
    band.add_to_diagonal(1e-12);
    band.factor();
    const Eigen::MatrixXd Bs = sc.asDiagonal() * B;
    Eigen::MatrixXd X = Bs;
    band.solve_columns_in_place(X);
    return J - Bs.transpose() * X;
  }
};

}  // namespace

namespace {

// Where one target's information comes from: a model trajectory or a function (which wins).
struct InformationSource {
  const TargetTrajectory* model = nullptr;
  const LocalTrajectory* local = nullptr;
  const std::vector<int>* plots = nullptr;  // indices into data.plots, in data order
};

// Every target with a trajectory and its plots, in the order the sums are taken: the model
// trajectories in their order, then the functions (a target in both counts once, as a function).
std::vector<InformationSource> information_sources(const PlotsByTarget& by_target,
                                                   const std::vector<TargetTrajectory>& trajectories,
                                                   const std::vector<LocalTrajectory>& local) {
  std::map<int, std::size_t> of_target;
  std::vector<InformationSource> out;
  out.reserve(trajectories.size() + local.size());
  std::map<int, const LocalTrajectory*> functions;
  for (const LocalTrajectory& l : local) functions[l.target] = &l;
  for (const TargetTrajectory& t : trajectories) {
    if (functions.count(t.target)) continue;
    if (const auto it = of_target.find(t.target); it != of_target.end()) {
      out[it->second].model = &t;  // the last of a target's trajectories, as a map would keep
      continue;
    }
    of_target[t.target] = out.size();
    out.push_back({&t, nullptr, &by_target.of(t.target)});
  }
  for (const LocalTrajectory& l : local) {
    if (functions.at(l.target) != &l || of_target.count(l.target)) continue;
    of_target[l.target] = out.size();
    out.push_back({nullptr, &l, &by_target.of(l.target)});
  }
  return out;
}

// One target's term of J_b: F_bᵀF_b − F_bᵀF_θ (F_θᵀF_θ)⁻¹ F_θᵀF_b over its plots.
Eigen::MatrixXd target_information(const Dataset& data, const std::vector<SensorPlacement>& placements,
                                   const BiasLayout& layout, const Biases& at, const InformationSource& src) {
  const int dim = data.dimension;
  const int S = static_cast<int>(data.sensors.size());
  const int p = src.local ? src.local->num_parameters : src.model->model.num_parameters();
  TargetBlocks blk(p, S, src.local ? 0 : src.model->model.support() * src.model->model.dimension);
  RawPlotLinearisation lin;
  Eigen::MatrixXd dx, F;
  for (const int j : *src.plots) {
    const Plot& plot = data.plots[static_cast<std::size_t>(j)];
    const Sensor& sensor = data.sensors[static_cast<std::size_t>(plot.sensor)];
    const SensorPlacement& pl = placements[static_cast<std::size_t>(plot.sensor)];
    const auto b = components(at[static_cast<std::size_t>(plot.sensor)]);
    if (src.local) {
      Vec3 x, v;
      src.local->at(plot.time_s - b[4], &x, &v, &dx);
      Eigen::Matrix3d WH;
      raw_plot_bias_jacobian(pl, dim, sensor.sigma, x, v, b.data(), &lin.d_bias, &WH);
      F = -(WH * dx);
      if (dim == 2) F.row(2).setZero();
      blk.add(plot.sensor, F, lin.d_bias);
      continue;
    }
    const TargetTrajectory& tr = *src.model;
    linearise_raw_plot(pl, dim, plot, sensor.sigma, tr.model, tr.params.data(), b.data(), &lin);
    blk.add(plot.sensor, lin.first_point * tr.model.dimension, tr.model.dimension, lin);
  }
  return blk.schur(layout);
}

Eigen::MatrixXd information_of(const Dataset& data, const std::vector<SensorPlacement>& placements,
                               const BiasLayout& layout, const Biases& at, const PlotsByTarget& by_target,
                               const std::vector<TargetTrajectory>& trajectories,
                               const std::vector<LocalTrajectory>& local, int* plots_used, int threads) {
  const int P = layout.size();
  const std::vector<InformationSource> sources = information_sources(by_target, trajectories, local);
  // Targets in parallel, a batch at a time (each term is P × P); the terms are summed in target
  // order, so J_b is the same for every thread count.
  constexpr std::size_t kBatch = 256;
  EvaluationPool pool(std::max(1, threads));
  std::vector<Eigen::MatrixXd> terms(std::min(kBatch, sources.size()));
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(P, P);
  int used = 0;
  for (std::size_t first = 0; first < sources.size(); first += kBatch) {
    const std::size_t n = std::min(kBatch, sources.size() - first);
    pool.run(static_cast<int>(n), [&](int k) {
      terms[static_cast<std::size_t>(k)] = target_information(data, placements, layout, at, sources[first + static_cast<std::size_t>(k)]);
    });
    for (std::size_t k = 0; k < n; ++k) {
      J += terms[k];
      used += static_cast<int>(sources[first + k].plots->size());
    }
  }
  if (plots_used) *plots_used = used;
  return 0.5 * (J + J.transpose());
}

}  // namespace

Eigen::MatrixXd raw_plot_information(const Dataset& data, const std::vector<SensorPlacement>& placements,
                                     const BiasLayout& layout, const Biases& at,
                                     const std::vector<TargetTrajectory>& trajectories, int* plots_used, int threads) {
  return information_of(data, placements, layout, at, plots_by_target(data), trajectories, {}, plots_used, threads);
}

Eigen::MatrixXd raw_plot_information(const Dataset& data, const std::vector<SensorPlacement>& placements,
                                     const BiasLayout& layout, const Biases& at,
                                     const std::vector<TargetTrajectory>& trajectories,
                                     const std::vector<LocalTrajectory>& local, int* plots_used, int threads) {
  return information_of(data, placements, layout, at, plots_by_target(data), trajectories, local, plots_used, threads);
}

Eigen::MatrixXd raw_plot_information(const Problem& problem, const Biases& at,
                                     const std::vector<TargetTrajectory>& trajectories,
                                     const std::vector<LocalTrajectory>& local, int* plots_used, int threads) {
  return information_of(problem.dataset(), problem.placements(), problem.layout(), at, problem.plots_by_target(),
                        trajectories, local, plots_used, threads);
}

RawPlotBound raw_plot_bound(const Problem& problem, const Biases& at,
                            std::vector<TargetTrajectory> trajectories, std::string model_words,
                            const ObservabilityOptions& options, const std::vector<LocalTrajectory>& local,
                            int threads) {
  RawPlotBound out;
  Eigen::MatrixXd J = raw_plot_information(problem, at, trajectories, local, &out.plots_used, threads);
  out.information = analyse_information(std::move(J), problem, options);
  out.trajectories = std::move(trajectories);
  out.model = std::move(model_words);
  return out;
}

std::vector<CorrectedTrack> corrected_tracks(const Problem& problem, const Biases& at, int threads) {
  return corrected_tracks(problem, at, problem.plots_by_target(), threads);
}

namespace {

// One target's plots corrected by `at`: their true times (per sensor too) and, with `points`, their
// positions in the common frame.
void correct_track(const Problem& problem, const Biases& at, const std::vector<int>& of_target, bool points,
                   CorrectedTrack& tr) {
  const Dataset& data = problem.dataset();
  tr.times_by_sensor.resize(data.sensors.size());
  tr.times.reserve(of_target.size());
  if (points) tr.points.reserve(of_target.size());
  for (const int j : of_target) {
    const Plot& plot = data.plots[static_cast<std::size_t>(j)];
    const auto s = static_cast<std::size_t>(plot.sensor);
    const auto b = components(at[s]);
    const double t = plot.time_s - b[4];
    tr.times_by_sensor[s].push_back(t);
    tr.times.push_back(t);
    if (points)
      tr.points.push_back(corrected_point_direct(problem.placements()[s], data.dimension, plot.range_m,
                                                 plot.azimuth_deg, third_coordinate(plot, data.sensors[s].measurement),
                                                 b.data()));
  }
}

// Every target's corrected track (correct_track), targets in parallel; `points`: with positions.
std::vector<CorrectedTrack> correct_tracks(const Problem& problem, const Biases& at, const PlotsByTarget& by_target,
                                           int threads, bool points) {
  std::vector<const std::vector<int>*> plots;
  std::vector<CorrectedTrack> out;
  for (const auto& [target, of_target] : by_target.plots) {
    out.emplace_back().target = target;
    plots.push_back(&of_target);
  }
  EvaluationPool pool(std::max(1, threads));
  pool.run(static_cast<int>(out.size()), [&](int k) {
    correct_track(problem, at, *plots[static_cast<std::size_t>(k)], points, out[static_cast<std::size_t>(k)]);
  });
  return out;
}

}  // namespace

std::vector<CorrectedTrack> corrected_tracks(const Problem& problem, const Biases& at, const PlotsByTarget& by_target,
                                             int threads) {
  return correct_tracks(problem, at, by_target, threads, true);
}

std::vector<TargetTrajectory> fitted_spline_trajectories(const Problem& problem, const Biases& at,
                                                         const KnotRule& rule, double knot_spacing_s, int threads,
                                                         const std::vector<TargetTrajectory>* start) {
  const PlotsByTarget& by_target = problem.plots_by_target();
  std::map<int, const TargetTrajectory*> current;
  if (start)
    for (const TargetTrajectory& t : *start) current[t.target] = &t;
  std::vector<std::pair<int, const std::vector<int>*>> targets;
  for (const auto& [target, of_target] : by_target.plots)
    if (!of_target.empty()) targets.emplace_back(target, &of_target);
  std::vector<TargetTrajectory> out(targets.size());
  EvaluationPool pool(std::max(1, threads));
  pool.run(static_cast<int>(targets.size()), [&](int k) {
    const auto& [target, of_target] = targets[static_cast<std::size_t>(k)];
    CorrectedTrack tr;
    correct_track(problem, at, *of_target, false, tr);
    const auto [lo, hi] = std::minmax_element(tr.times.begin(), tr.times.end());
    const double spacing = knot_spacing_s > 0.0 ? knot_spacing_s : choose_knot_spacing(tr.times_by_sensor, rule);
    TargetTrajectory& t = out[static_cast<std::size_t>(k)];
    t.target = target;
    t.model = TrajectoryModel::cubic_spline(problem.dimension(), *lo, *hi, spacing);
    if (const auto it = current.find(target); it != current.end())
      t.params = embed_trajectory(it->second->model, it->second->params, t.model);
    if (!t.params.empty()) return;
    correct_track(problem, at, *of_target, true, tr = CorrectedTrack{});
    t.params = fit_trajectory(t.model, tr.times, tr.points);
  });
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
                                   double knot_spacing_s, const ObservabilityOptions& options, int threads,
                                   const std::vector<TargetTrajectory>* start) {
  auto trajectories = fitted_spline_trajectories(problem, at, rule, knot_spacing_s, threads, start);
  std::string words = describe_spline_trajectories(trajectories, rule, knot_spacing_s);
  return raw_plot_bound(problem, at, std::move(trajectories), std::move(words), options, {}, threads);
}

}  // namespace regbench

namespace regbench {
namespace {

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

namespace {

// One Gauss–Newton linearisation of a target's raw-plot residuals (biases held at `at`) at
// tr.params: Σ‖e‖², the residual count, the step δ = −A⁻¹g (A = FᵀF + a 1e-12 relative ridge,
// banded) and the decrease of Σ‖e‖² the linearised model predicts for it, gᵀA⁻¹g.
struct GaussNewtonPass {
  double chi2 = 0.0;
  int rows = 0;
  Eigen::VectorXd step;
  double predicted_decrease = 0.0;
};

GaussNewtonPass gauss_newton_pass(const Problem& problem, const Biases& at, const TargetTrajectory& tr,
                                  const std::vector<int>& plots) {
  const Dataset& data = problem.dataset();
  const int dim = data.dimension, p = tr.model.num_parameters(), d = tr.model.dimension;
  BandedSpd A(p, tr.model.support() * d);
  GaussNewtonPass out;
  out.step = Eigen::VectorXd::Zero(p);
  RawPlotLinearisation lin;
  for (const int j : plots) {
    const Plot& plot = data.plots[static_cast<std::size_t>(j)];
    const auto b = components(at[static_cast<std::size_t>(plot.sensor)]);
    linearise_raw_plot(problem.placements()[static_cast<std::size_t>(plot.sensor)], dim, plot,
                       data.sensors[static_cast<std::size_t>(plot.sensor)].sigma, tr.model,
                       tr.params.data(), b.data(), &lin);
    const int off = lin.first_point * d;
    // Row 2 of the residual and of W½H is zero in 2-D: the fixed-size products are exact.
    with_point_products(lin, d, 1.0, [&](const auto& pp) {
      constexpr int W = std::decay_t<decltype(pp)>::W;
      A.add_block(off, pp.information(), W);
      out.step.template segment<W>(off) += pp.rows(lin.residual);
    });
    out.chi2 += lin.residual.squaredNorm();
    out.rows += dim;
  }
  if (out.rows == 0) return out;
  const Eigen::VectorXd grad = out.step;
  A.add_to_diagonal(1e-12 * std::max(1.0, A.max_diagonal()));
  A.factor();
  A.solve_in_place(out.step);
  out.predicted_decrease = grad.dot(out.step);
  out.step = -out.step;  // e(θ + δ) ≈ e + Fδ
  return out;
}

}  // namespace

double refine_trajectory(const Problem& problem, const Biases& at, TargetTrajectory& tr, int* rows,
                         int iterations) {
  return refine_trajectory(problem, at, tr, problem.plots_by_target().of(tr.target), rows, iterations);
}

namespace {

// Gauss–Newton passes on tr.params; returns the χ² of the last pass (its linearised decrease taken
// off when it converged), or −1 when `measure_final` is false and the last step was not measured.
// A step that raised χ² (a start far from the fit, where the model is not linear in the
// trajectory) is halved from the best point so far: undamped steps from a poor start can diverge.
double gauss_newton(const Problem& problem, const Biases& at, TargetTrajectory& tr, const std::vector<int>& plots,
                    int* rows, int iterations, bool measure_final) {
  const int p = tr.model.num_parameters();
  double chi2 = 0.0;
  std::vector<double> best;  // the point of least χ² measured so far, and the step last taken from it
  double best_chi2 = 0.0;
  Eigen::VectorXd step;
  for (int it = 0; it <= iterations; ++it) {
    if (it == iterations && !measure_final) return -1.0;
    const GaussNewtonPass pass = gauss_newton_pass(problem, at, tr, plots);
    chi2 = pass.chi2;
    if (rows) *rows = pass.rows;
    if (pass.rows == 0 || (best.empty() && !std::isfinite(pass.chi2))) break;
    if (!best.empty() && !(pass.chi2 <= best_chi2 * (1.0 + 1e-12))) {
      if (it == iterations) {
        tr.params = best;
        chi2 = best_chi2;
        break;
      }
      step *= 0.5;
      for (int k = 0; k < p; ++k) tr.params[static_cast<std::size_t>(k)] = best[static_cast<std::size_t>(k)] + step[k];
      continue;
    }
    best = tr.params;
    best_chi2 = pass.chi2;
    if (it == iterations) break;
    step = pass.step;
    for (int k = 0; k < p; ++k) tr.params[static_cast<std::size_t>(k)] += pass.step[k];
    // Converged when the step can lower Σ‖e‖² by less than 1e-4 (the tests that use it compare
    // χ² differences against quantiles ≥ 6): the linearised decrease is then exact to far below
    // that (the plots' curvature over a step of millimetres), so χ² − decrease is the final χ².
    if (pass.predicted_decrease < 1e-4) {
      chi2 = pass.chi2 - pass.predicted_decrease;
      break;
    }
    if (pass.step.norm() < 1e-9 * (1.0 + Eigen::Map<Eigen::VectorXd>(tr.params.data(), p).norm())) {
      iterations = it + 1;  // one more pass for χ² at the final point
    }
  }
  return chi2;
}

}  // namespace

double refine_trajectory(const Problem& problem, const Biases& at, TargetTrajectory& tr,
                         const std::vector<int>& plots, int* rows, int iterations) {
  return gauss_newton(problem, at, tr, plots, rows, iterations, true);
}

void improve_trajectory(const Problem& problem, const Biases& at, TargetTrajectory& tr,
                        const std::vector<int>& plots, int steps) {
  gauss_newton(problem, at, tr, plots, nullptr, steps, false);
}

namespace {

// The model selection of one target (selected_trajectories): its chosen trajectory, whether any
// candidate was accepted, the words for it and the passes it made at embeddings.
struct SelectedModel {
  TargetTrajectory fit;
  bool accepted = false;
  std::string words;
  std::vector<SelectionPasses::Entry> passes;
};

bool same_model(const TrajectoryModel& a, const TrajectoryModel& b) {
  return a.kind == b.kind && a.dimension == b.dimension && a.t0 == b.t0 && a.num_intervals == b.num_intervals &&
         a.knot_spacing == b.knot_spacing;
}

bool same_biases(const Biases& a, const Biases& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t s = 0; s < a.size(); ++s)
    if (a[s].value != b[s].value) return false;
  return true;
}

// The recorded pass of `target` at `from` embedded in `to`, if one matches exactly.
const SelectionPasses::Entry* recorded_pass(const std::vector<SelectionPasses::Entry>* entries,
                                            const TargetTrajectory& from, const TrajectoryModel& to) {
  if (!entries) return nullptr;
  for (const SelectionPasses::Entry& e : *entries)
    if (same_model(e.from, from.model) && same_model(e.to, to) && e.params == from.params) return &e;
  return nullptr;
}

// The walk over one target's candidate models, sparsest first (select_model): each candidate's
// fit is memoised, and most are reached by one Gauss–Newton step from the previous fit's exact
// embedding rather than fitted to convergence.
class ModelWalk {
 public:
  ModelWalk(const Problem& problem, const Biases& at, const ModelSelection& selection, double z,
            const CorrectedTrack& ct, const std::vector<int>& plots, const TargetTrajectory* current,
            const std::vector<SelectionPasses::Entry>* recorded)
      : problem_(problem), at_(at), selection_(selection), z_(z), ct_(ct), plots_(plots), current_(current),
        recorded_(recorded) {
    const int dim = problem.dimension();
    const auto [lo, hi] = std::minmax_element(ct.times.begin(), ct.times.end());
    const double densest = choose_knot_spacing(ct.times_by_sensor, KnotRule{selection.densest_plots_per_interval});
    const int max_intervals = std::max(1, static_cast<int>(std::floor((*hi - *lo) / densest + 1e-9)));
    candidates_ = {TrajectoryModel::constant_velocity(dim, *lo)};
    for (int L = 1; L <= max_intervals; L *= 2)
      candidates_.push_back(TrajectoryModel::cubic_spline(dim, *lo, *hi, (*hi - *lo) / L));
    const std::size_t n = candidates_.size();
    fit_.resize(n);
    chi2_.assign(n, -1.0);
    gain_.assign(n, -1.0);
    predicted_chi2_.assign(n, -1.0);
    one_step_.resize(n);
    rows_.assign(n, 0);
  }

  SelectedModel select() {
    const std::size_t n = candidates_.size();
    std::size_t chosen = n - 1;
    bool decided = false;
    // The cheap test: when the current trajectory is a CV answer at `at` (the estimator's own), one
    // linearisation of the 1-interval spline at its exact embedding gives the CV χ² and the gain; a
    // clear accept (gain ≤ 0.9 × the threshold) settles it in one pass.
    if (current_ && current_->model.kind == TrajectoryKind::kConstantVelocity && n > 1) {
      fit_[0] = start_of(0);
      chi2_[0] = -1.0;
      visit(0);
      if (gain_[0] >= 0.0 && !rejected(0) && clear_accept(0)) {
        chosen = 0;
        decided = true;
      }
    }
    bool accepted = decided && chosen == 0;
    // The walk: one pass per candidate (visit), each candidate's fit the one Gauss–Newton step from
    // the previous fit's embedding, its χ² measured by the next pass.
    for (std::size_t c = decided ? n : first_to_visit(); c + 1 < n; ++c) {
      visit(c);
      if (rejected(c)) continue;
      accepted = true;
      if (gain_[c] >= 0.0 && clear_accept(c)) {
        chosen = c;
        break;
      }
      if (c + 2 < n) visit(c + 1);
      const double x2_next = c + 2 < n ? chi2_[c + 1] : fitted(c + 1);
      if (chi2_[c] - x2_next <= lr_threshold(c)) {  // the denser model explains nothing more
        chosen = c;
        break;
      }
    }
    fitted(chosen);
    if (!accepted && !rejected(chosen)) accepted = true;
    return {std::move(fit_[chosen]), accepted, words(chosen), std::move(passes_)};
  }

 private:
  // Where the current trajectory is one of the splines (the estimator's own choice), the walk can
  // start there: when the next sparser candidate's χ² is above the sparsest's threshold, every
  // sparser candidate is rejected (nested fits), and the walk would only have fitted them.
  std::size_t first_to_visit() {
    if (!current_ || current_->model.kind != TrajectoryKind::kCubicSpline) return 0;
    for (std::size_t c = 2; c < candidates_.size(); ++c) {
      if (candidates_[c].num_parameters() != current_->model.num_parameters()) continue;
      const double sparser = fitted(c - 1);  // before the threshold, which needs its rows
      return sparser > sparsest_threshold() ? c : 0;
    }
    return 0;
  }

  // The corrected positions, for a linear fit: most candidates start from an embedding instead.
  const std::vector<Vec3>& points() {
    if (corrected_.empty()) {
      CorrectedTrack full;
      correct_track(problem_, at_, plots_, true, full);
      corrected_ = std::move(full.points);
    }
    return corrected_;
  }

  TargetTrajectory start_of(std::size_t c) {
    TargetTrajectory t;
    t.target = ct_.target;
    t.model = candidates_[c];
    t.params = one_step_[c];
    if (t.params.empty() && current_ && current_->model.kind == t.model.kind &&
        current_->model.num_parameters() == t.model.num_parameters())
      t.params = embed_trajectory(current_->model, current_->params, t.model);
    if (t.params.empty() && c > 0 && chi2_[c - 1] >= 0.0)
      t.params = embed_trajectory(fit_[c - 1].model, fit_[c - 1].params, t.model);
    if (t.params.empty()) t.params = fit_trajectory(t.model, ct_.times, points());
    return t;
  }

  // Fits candidate c (memoised) by Gauss–Newton to convergence: the trajectory and its residual χ²
  // with the biases held at `at`.
  double fitted(std::size_t c) {
    if (chi2_[c] < 0.0) {
      fit_[c] = start_of(c);
      chi2_[c] = refine_trajectory(problem_, at_, fit_[c], plots_, &rows_[c], 8);
    }
    return chi2_[c];
  }

  // Candidate c rejected at twice its threshold by the least χ² that the pass at its embedding in
  // c + 1 predicts for c + 1.
  bool clearly_rejected(std::size_t c, const GaussNewtonPass& at_embedding) const {
    const double least = at_embedding.chi2 - std::max(0.0, at_embedding.predicted_decrease);
    return least > 2.0 * threshold(c, at_embedding.rows);
  }

  bool rejected(std::size_t c) const { return chi2_[c] > threshold(c, rows_[c]); }
  // Candidate c's χ² threshold on `rows` residual rows.
  double threshold(std::size_t c, int rows) const {
    return chi_square_quantile_wilson_hilferty(z_, rows - candidates_[c].num_parameters());
  }
  // The largest χ² threshold, the sparsest candidate's: every candidate has the same residual rows
  // (those of the target's plots), known once any candidate was fitted.
  double sparsest_threshold() const {
    return threshold(0, *std::max_element(rows_.begin(), rows_.end()));
  }
  double lr_threshold(std::size_t c) const {
    return chi_square_quantile_wilson_hilferty(
        z_, candidates_[c + 1].num_parameters() - candidates_[c].num_parameters());
  }
  bool clear_accept(std::size_t c) const { return gain_[c] <= 0.9 * lr_threshold(c); }

  // One Gauss–Newton pass of candidate c + 1 at the trajectory `from` (a fit of c) embedded in it:
  // the residuals are c's (the embedding is exact), so the pass gives c's χ² at `from`, and its
  // step the first-order gain of c + 1 (gᵀA⁻¹g, exact for a model linear in the trajectory; the
  // plots' curvature over a step of metres is ~1e-4 of it).
  std::optional<std::pair<GaussNewtonPass, std::vector<double>>> pass_at_embedding(const TargetTrajectory& from,
                                                                                   std::size_t c) {
    TargetTrajectory next;
    next.target = ct_.target;
    next.model = candidates_[c + 1];
    next.params = embed_trajectory(from.model, from.params, next.model);
    std::optional<std::pair<GaussNewtonPass, std::vector<double>>> out;
    if (next.params.empty()) return out;
    if (const SelectionPasses::Entry* e = recorded_pass(recorded_, from, next.model)) {
      out.emplace(GaussNewtonPass{e->chi2, e->rows, e->step, e->predicted_decrease}, std::move(next.params));
    } else {
      out.emplace(gauss_newton_pass(problem_, at_, next, plots_), std::move(next.params));
    }
    if (selection_.record) {
      const GaussNewtonPass& p = out->first;
      passes_.push_back({from.model, next.model, from.params, p.chi2, p.rows, p.predicted_decrease, p.step});
    }
    return out;
  }

  // The walk's step (c < n − 1): candidate c's fit (from the walk's one step when it has one, and
  // refined to convergence when the step's prediction of its χ² was off) and the pass at its
  // embedding in c + 1, which gives c's χ², its gain and c + 1's one-step point.
  void visit(std::size_t c) {
    if (gain_[c] >= 0.0) return;
    if (fit_[c].params.empty()) {
      if (one_step_[c].empty()) fitted(c);
      else fit_[c] = start_of(c);
    }
    auto pass = pass_at_embedding(fit_[c], c);
    if (!pass) return (void)fitted(c);
    // A step whose χ² the linear model did not predict (a strongly nonlinear start) is refined,
    // unless the candidate is rejected whatever its refinement: the pass's own prediction of the
    // next, larger, model's least χ² from here (a bound below c's, the models nested) is still
    // above twice c's threshold. A walk from a manoeuvring track's sparse candidates would
    // otherwise converge each of them, at up to eight passes, only to reject it.
    if (!one_step_[c].empty() && chi2_[c] < 0.0 &&
        pass->first.chi2 > predicted_chi2_[c] + std::max(1e-2, 1e-3 * std::abs(predicted_chi2_[c])) &&
        !clearly_rejected(c, pass->first)) {
      chi2_[c] = refine_trajectory(problem_, at_, fit_[c], plots_, &rows_[c], 8);
      pass = pass_at_embedding(fit_[c], c);
      if (!pass) return;
    }
    const GaussNewtonPass& p = pass->first;
    chi2_[c] = p.chi2;
    rows_[c] = p.rows;
    gain_[c] = std::max(0.0, p.predicted_decrease);
    one_step_[c + 1] = std::move(pass->second);
    for (std::size_t k = 0; k < one_step_[c + 1].size(); ++k) one_step_[c + 1][k] += p.step[static_cast<Eigen::Index>(k)];
    predicted_chi2_[c + 1] = p.chi2 - p.predicted_decrease;
  }

  std::string words(std::size_t chosen) const {
    std::ostringstream os;
    os.precision(4);
    const TrajectoryModel& m = candidates_[chosen];
    os << " target " << ct_.target << ": "
       << (m.kind == TrajectoryKind::kConstantVelocity
               ? std::string("constant velocity")
               : "cubic B-spline, " + std::to_string(m.num_intervals) + " intervals of " +
                     std::to_string(m.knot_spacing) + " s")
       << " (chi-square " << chi2_[chosen] << ", " << rows_[chosen] - m.num_parameters() << " dof);";
    return os.str();
  }

  const Problem& problem_;
  const Biases& at_;
  const ModelSelection& selection_;
  const double z_;
  const CorrectedTrack& ct_;
  const std::vector<int>& plots_;
  const TargetTrajectory* current_;
  const std::vector<SelectionPasses::Entry>* recorded_;
  std::vector<TrajectoryModel> candidates_;
  // Per candidate c: its fit and residual χ² (−1: not yet known); gain[c] (−1: not yet known), the
  // decrease of χ² that one Gauss–Newton step of c + 1 from c's fit embedded exactly in it predicts
  // (the likelihood-ratio gain to first order); one_step[c + 1], the point that step reaches and
  // the χ² it predicts there, where the walk takes c + 1's fit from.
  std::vector<TargetTrajectory> fit_;
  std::vector<double> chi2_, gain_, predicted_chi2_;
  std::vector<std::vector<double>> one_step_;
  std::vector<int> rows_;
  std::vector<Vec3> corrected_;
  std::vector<SelectionPasses::Entry> passes_;
};

SelectedModel select_model(const Problem& problem, const Biases& at, const ModelSelection& selection, double z,
                           const CorrectedTrack& ct, const std::vector<int>& plots, const TargetTrajectory* current,
                           const std::vector<SelectionPasses::Entry>* recorded) {
  return ModelWalk(problem, at, selection, z, ct, plots, current, recorded).select();
}

}  // namespace

std::vector<TargetTrajectory> selected_trajectories(const Problem& problem, const Biases& at,
                                                    const ModelSelection& selection, std::string* words,
                                                    const std::vector<TargetTrajectory>* start,
                                                    std::vector<char>* none_accepted) {
  const double z = normal_quantile(selection.acceptance);
  const PlotsByTarget& by_target = problem.plots_by_target();
  // The corrected times of every target (its candidates' spans and knot rule); select_model
  // corrects positions only for a target that needs a linear fit.
  std::vector<CorrectedTrack> tracks = correct_tracks(problem, at, by_target, selection.threads, false);
  tracks.erase(std::remove_if(tracks.begin(), tracks.end(), [](const CorrectedTrack& ct) { return ct.times.size() < 2; }),
               tracks.end());
  std::map<int, const TargetTrajectory*> current;
  if (start)
    for (const auto& t : *start) current[t.target] = &t;
  const bool reusable = selection.reuse && same_biases(selection.reuse->at, at);
  std::vector<SelectedModel> chosen(tracks.size());
  EvaluationPool pool(std::clamp(selection.threads, 1, std::max(1, static_cast<int>(tracks.size()))));
  pool.run(static_cast<int>(tracks.size()), [&](int k) {
    const CorrectedTrack& ct = tracks[static_cast<std::size_t>(k)];
    const auto it = current.find(ct.target);
    const std::vector<SelectionPasses::Entry>* recorded = nullptr;
    if (reusable)
      if (const auto r = selection.reuse->by_target.find(ct.target); r != selection.reuse->by_target.end())
        recorded = &r->second;
    chosen[static_cast<std::size_t>(k)] = select_model(problem, at, selection, z, ct, by_target.of(ct.target),
                                                       it == current.end() ? nullptr : it->second, recorded);
  });
  std::ostringstream os;
  os.precision(4);
  os << "per target the sparsest of constant velocity and cubic B-splines of 1, 2, 4, ... intervals "
     << "(down to " << selection.densest_plots_per_interval << " plots of every sensor per interval) "
     << "that the plots do not reject (residual chi-square) and that the next denser one does not "
     << "improve significantly (likelihood ratio), both at the " << selection.acceptance << " quantile; chosen:";
  std::vector<TargetTrajectory> out;
  if (selection.record) {
    selection.record->at = at;
    selection.record->by_target.clear();
  }
  for (SelectedModel& m : chosen) {
    if (selection.record && !m.passes.empty()) selection.record->by_target[m.fit.target] = std::move(m.passes);
    if (none_accepted) none_accepted->push_back(m.accepted ? 0 : 1);
    os << m.words;
    out.push_back(std::move(m.fit));
  }
  if (words) *words = os.str();
  return out;
}

namespace {

bool same_trajectory(const TargetTrajectory& a, const TargetTrajectory& b) {
  return a.target == b.target && same_model(a.model, b.model) && a.params == b.params;
}

// The targets whose selected trajectory differs from the start's, as (start, selected) lists;
// false when the two lists do not hold the same targets in the same order.
bool changed_trajectories(const std::vector<TargetTrajectory>& start, const std::vector<TargetTrajectory>& selected,
                          std::vector<TargetTrajectory>& was, std::vector<TargetTrajectory>& now) {
  if (start.size() != selected.size()) return false;
  for (std::size_t t = 0; t < start.size(); ++t) {
    if (start[t].target != selected[t].target) return false;
    if (same_trajectory(start[t], selected[t])) continue;
    was.push_back(start[t]);
    now.push_back(selected[t]);
  }
  return true;
}

// The plots of the targets of `tracks`.
std::size_t plots_of(const Problem& problem, const std::vector<TargetTrajectory>& tracks) {
  std::size_t n = 0;
  for (const TargetTrajectory& t : tracks) n += problem.plots_by_target().of(t.target).size();
  return n;
}

}  // namespace

RawPlotBound selected_raw_plot_bound(const Problem& problem, const Biases& at,
                                     const ModelSelection& selection, const ObservabilityOptions& options,
                                     const std::vector<TargetTrajectory>* start,
                                     const Eigen::MatrixXd* start_information) {
  std::string words;
  auto trajectories = selected_trajectories(problem, at, selection, &words, start);
  std::vector<TargetTrajectory> was, now;
  // Exchanging a target's term costs two of its passes (the old term off, the new one on): where
  // the changed targets hold more than half the plots, one pass over every target costs less.
  if (!start || !start_information || !changed_trajectories(*start, trajectories, was, now) ||
      2 * plots_of(problem, now) > problem.dataset().plots.size())
    return raw_plot_bound(problem, at, std::move(trajectories), std::move(words), options, {}, selection.threads);
  Eigen::MatrixXd J = *start_information;
  if (!now.empty()) {
    J -= raw_plot_information(problem, at, was, {}, nullptr, selection.threads);
    J += raw_plot_information(problem, at, now, {}, nullptr, selection.threads);
  }
  RawPlotBound out;
  out.information = analyse_information(std::move(J), problem, options);
  out.plots_used = static_cast<int>(plots_of(problem, trajectories));
  out.trajectories = std::move(trajectories);
  out.model = std::move(words);
  return out;
}

}  // namespace regbench
