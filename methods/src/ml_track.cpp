// ml-track: maximum likelihood on the raw plots with a smooth trajectory per target.
//
// Model (core raw_plots.hpp): every raw plot j of sensor s, stamped t_j, of target t,
//     e_j = W^{½} (z_j − h_s(x_t(t_j − b_t; θ_t), b_s))      (azimuth wrapped),
// minimised jointly over every free bias component (range, azimuth, elevation, gain, clock offset)
// and every target's trajectory parameters θ_t: Σ_j ρ(‖e_j‖²). No alignment, no interpolation,
// every plot once. The trajectory model (core trajectory.hpp) is a uniform cubic B-spline or
// constant velocity per target, chosen by `trajectory`:
//  - auto (default): stage 1 with constant velocity for every target (few parameters, well
//    conditioned, fast); then, at the estimate, the model the data select per target (core
//    raw_plot_bound.hpp, selected_trajectories: CV ⊂ splines of 1, 2, 4, … intervals, the first
//    not rejected by its residual χ² and not improved significantly by the next denser one, both
//    at the 0.9999 quantile, `selection_acceptance`), and
//    while that selection changes, another solve under it from the current answer (≤ 4 stages);
//  - spline: the knot rule's spline only (`knot_spacing_s` overrides the rule);
//  - cv: constant velocity for every target.
// Ceres: one parameter block per target (all of its points), one per sensor (five components,
// fixed ones held by a SubsetManifold, the free ones bounded by the layout); one residual block per
// plot with the analytic Jacobians of raw_plots.hpp (the position is linear in the points, so the
// Jacobian is the basis weights times ∂h/∂x). Every residual touches one target block, which
// Ceres eliminates first (DENSE_SCHUR by default; SPARSE_SCHUR, ITERATIVE_SCHUR as options).
// A spline of more than one knot interval (a manoeuvring track) is instead one block per control
// point, each plot touching the four of its knot interval, and that stage solves by
// SPARSE_NORMAL_CHOLESKY (the points are banded, not an independent set to eliminate): memory and
// time per plot then do not grow with the track's length. Without a robust loss, up to 16 plots of
// one target, sensor (and knot interval) share a residual block, which divides Ceres' per-block
// memory and time by up to 16; with one, every plot is its own block.
// Start: biases at the start point (zero, clamped), each trajectory the linear least-squares fit of
// its model to the target's plots converted to Cartesian at those biases, then Gauss–Newton on its
// raw plots with the biases held.
//
// Covariance: the inverse of the raw-plot Fisher information of the biases with the trajectories
// as nuisance (per-target Schur complement, raw_plot_bound.hpp) at the estimate, under the final
// model — which is also the method's bound (the raw-plot bound under its own model); the message
// names the model. With a robust loss it is the plain-Gaussian figure (no IRLS weights). Refused
// (none) when the Jacobi-scaled covariance has condition > 1e12.
// Evaluations: every Ceres residual pass is counted on the Problem (ceres_common.hpp); the
// covariance costs one more pass.
#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <sstream>
#include <tuple>

#include "regbench/core/error.hpp"
#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/core/raw_plots.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/methods/ceres_common.hpp"

namespace regbench {
namespace {

using ceres_methods::EvaluationBudget;
using ceres_methods::LossKind;

enum class TrajectoryChoice { kAuto, kSpline, kCv };

struct TrackOptions {
  TrajectoryChoice trajectory = TrajectoryChoice::kAuto;
  KnotRule knots;
  double knot_spacing_s = 0.0;  // > 0: overrides the knot rule
  LossKind loss = LossKind::kNone;
  double loss_scale = 3.0;
  int max_iterations = 100;
  ceres::LinearSolverType linear_solver = ceres::DENSE_SCHUR;
  double function_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  double max_condition = 1e12;
  // The quantile of the model selection's χ² and likelihood-ratio tests. Stricter than the bound's
  // 0.99 (raw_plot_bound.hpp): the two errors cost unequally. A spline chosen by chance on a
  // straight 3-D track frees the vertical motion, which trades off with the elevation offsets (σ
  // of the elevation biases ×5 on crossing-3d, trial 158: errors of 10 CV-σ), while a misfit
  // too small to pass 0.9999 (gain ≲ 27 on 6 dof) moves the biases by about a σ at most there.
  double selection_acceptance = 0.9999;
};

// A spline with more points than this (more than one knot interval) is split into one parameter
// block per control point (below): a whole-block plot's Jacobian row grows with the spline.
constexpr int kMaxWholeBlockPoints = 4;
// Without a robust loss, up to this many plots of one target and sensor (and, split, one knot
// interval) share a residual block: the same sum of squares, Ceres' bookkeeping per block shared.
constexpr int kPlotsPerGroup = 16;
// Levenberg–Marquardt iterations of the CV stage in auto mode (the straight presets need 3–4).
constexpr int kStageOneIterations = 8;

// The residuals of a group of plots of one target seen by one sensor, with the analytic Jacobians.
// Two layouts of the trajectory's parameters:
//  - whole: blocks (all of the target's points, the sensor's five biases); the target's block is
//    Schur-eliminated;
//  - window (long splines): blocks (the 4 points of the group's knot interval, each `dimension`
//    numbers, the biases). The model is that interval alone (a 1-interval spline on it, whose
//    polynomial is extended when a clock-offset step moves a plot's true time past a knot: the
//    spline is C², so the extension differs by O(jerk jump · shift³)). A plot's Jacobian is then
//    dim × (4·dimension + 5), independent of the track's length.
// Each plot's rows are its whitened residual e_j (raw_plots.hpp); a robust loss needs one plot per
// group (Ceres applies ρ to a block's whole ‖e‖²).
class PlotGroupCost final : public ceres::CostFunction {
 public:
  PlotGroupCost(const Problem& problem, int sensor, std::vector<const Plot*> plots, const TrajectoryModel& model,
                bool window, const EvaluationBudget& budget)
      : problem_(problem), plots_(std::move(plots)), model_(model), budget_(budget), sensor_(sensor),
        dim_(problem.dimension()), window_(window) {
    set_num_residuals(dim_ * static_cast<int>(plots_.size()));
    if (window_) {
      for (int j = 0; j < 4; ++j) mutable_parameter_block_sizes()->push_back(model.dimension);
    } else {
      mutable_parameter_block_sizes()->push_back(model.num_parameters());
    }
    mutable_parameter_block_sizes()->push_back(kNumBiasComponents);
  }

  // The window model of the interval that holds true time tau under `model`, and its index.
  static TrajectoryModel window_of(const TrajectoryModel& model, double tau, int* first) {
    double w[4], dw[4];
    *first = model.basis(tau, w, dw);
    TrajectoryModel m = model;
    m.t0 = model.t0 + *first * model.knot_spacing;
    m.num_intervals = 1;
    return m;
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!budget_.admitted()) return false;
    const SensorPlacement& placement = problem_.placements()[static_cast<std::size_t>(sensor_)];
    const NoiseSigma& sigma = problem_.sensors()[static_cast<std::size_t>(sensor_)].sigma;
    const int d = model_.dimension;
    double local[12];
    const double* points = parameters[0];
    const double* bias = parameters[window_ ? 4 : 1];
    if (window_) {
      for (int j = 0; j < 4; ++j) std::copy(parameters[j], parameters[j] + d, local + j * d);
      points = local;
    }
    const int p = window_ ? d : model_.num_parameters();  // columns of a point block's Jacobian
    if (jacobians != nullptr && !window_ && jacobians[0] != nullptr)
      std::fill(jacobians[0], jacobians[0] + num_residuals() * p, 0.0);
    RawPlotLinearisation lin;
    for (std::size_t g = 0; g < plots_.size(); ++g) {
      const Plot& plot = *plots_[g];
      const int row0 = static_cast<int>(g) * dim_;
      if (jacobians == nullptr) {
        raw_plot_residual(placement, dim_, plot, sigma, model_, points, bias, residuals + row0);
        continue;
      }
      linearise_raw_plot(placement, dim_, plot, sigma, model_, points, bias, &lin);
      for (int i = 0; i < dim_; ++i) residuals[row0 + i] = lin.residual[i];
      if (window_) {
        for (int j = 0; j < 4; ++j)
          if (jacobians[j] != nullptr)
            for (int i = 0; i < dim_; ++i)
              for (int k = 0; k < d; ++k) jacobians[j][(row0 + i) * d + k] = lin.d_points(i, j * d + k);
      } else if (jacobians[0] != nullptr) {
        const int off = lin.first_point * d, width = lin.support * d;
        for (int i = 0; i < dim_; ++i)
          for (int c = 0; c < width; ++c) jacobians[0][(row0 + i) * p + off + c] = lin.d_points(i, c);
      }
      double* jb = jacobians[window_ ? 4 : 1];
      if (jb != nullptr)
        for (int i = 0; i < dim_; ++i)
          for (int c = 0; c < kNumBiasComponents; ++c) jb[(row0 + i) * kNumBiasComponents + c] = lin.d_bias(i, c);
    }
    return true;
  }

 private:
  const Problem& problem_;
  const std::vector<const Plot*> plots_;
  const TrajectoryModel model_;  // the target's model, or the group's window of it
  const EvaluationBudget& budget_;
  int sensor_, dim_;
  bool window_;
};

struct Stage {
  ceres::Solver::Summary summary;
  Termination termination = Termination::kFailed;
  std::string words;
  bool usable = false;
};

class MlTrack final : public Method {
 public:
  explicit MlTrack(TrackOptions o) : o_(o) {}
  std::string name() const override { return "ml-track"; }

  Result solve(const Problem& problem, const Budget& budget, Rng& /*rng*/) override {
    ceres_methods::SolveFrame frame(problem, budget);
    if (frame.trivial()) return frame.finish(frame.result);
    Result& result = frame.result;
    const BiasLayout& layout = problem.layout();
    const int n = problem.num_sensors();
    std::vector<std::array<double, kNumBiasComponents>> bias(static_cast<std::size_t>(n));
    {
      const Biases b0 = layout.to_biases(result.params);
      for (int i = 0; i < n; ++i) bias[static_cast<std::size_t>(i)] = b0[static_cast<std::size_t>(i)].value;
    }
    const long reserve = frame.max_evaluations >= 4 ? 1 : 0;  // the covariance's pass
    ceres_methods::BestSoFarTrace trace;
    std::vector<TargetTrajectory> tracks = initial_trajectories(problem, layout.to_biases(result.params));
    std::ostringstream msg;
    msg << "raw-plot ML, Ceres LM " << ceres::LinearSolverTypeToString(o_.linear_solver) << ", loss "
        << ceres_methods::loss_name(o_.loss) << ": ";
    // In auto mode stage 1 is a starting point: a CV fit that has not converged in
    // kStageOneIterations (a manoeuvring target flown as CV) goes to the model selection anyway.
    const bool auto_models = o_.trajectory == TrajectoryChoice::kAuto;
    Stage st = run_stage(problem, tracks, bias, frame, frame.limit - reserve, trace,
                         auto_models ? std::min(o_.max_iterations, kStageOneIterations) : o_.max_iterations);
    msg << "stage 1 (" << model_words(tracks) << ") " << st.words;
    if (o_.trajectory == TrajectoryChoice::kAuto && st.usable) further_stages(problem, tracks, bias, frame, reserve, trace, st, msg);
    result.params = to_params(layout, bias);
    layout.clamp(result.params);
    result.termination = st.termination;
    result.objective = 2.0 * st.summary.final_cost;
    if (const std::string on = ceres_methods::on_bounds_words(layout, result.params); !on.empty()) msg << "; " << on;
    covariance(problem, tracks, frame.limit, result, msg);
    result.message = msg.str();
    if (std::isfinite(result.objective)) trace.finish(problem.evaluations() - frame.start, result.objective, result.params);
    result.trace = trace.take();
    return frame.finish(result);
  }

 private:
  static bool has_spline_of_at_least(const std::vector<TargetTrajectory>& tracks, int target, int intervals) {
    for (const TargetTrajectory& t : tracks)
      if (t.target == target)
        return t.model.kind == TrajectoryKind::kCubicSpline && t.model.num_intervals >= intervals;
    return false;
  }

  static bool same_models(const std::vector<TargetTrajectory>& a, const std::vector<TargetTrajectory>& b) {
    if (a.size() != b.size()) return false;
    for (std::size_t t = 0; t < a.size(); ++t)
      if (a[t].target != b[t].target || a[t].model.kind != b[t].model.kind ||
          a[t].model.num_parameters() != b[t].model.num_parameters())
        return false;
    return true;
  }

  // Re-selects the trajectory models at the current estimate (core selected_trajectories) and, when
  // they change, solves again under them from the current answer; at most kMaxStages solves in all,
  // a stage whose solve is not usable is dropped (the previous answer kept).
  void further_stages(const Problem& problem, std::vector<TargetTrajectory>& tracks,
                      std::vector<std::array<double, kNumBiasComponents>>& bias,
                      const ceres_methods::SolveFrame& frame, long reserve, ceres_methods::BestSoFarTrace& trace,
                      Stage& st, std::ostringstream& msg) const {
    constexpr int kMaxStages = 4;
    const BiasLayout& layout = problem.layout();
    ModelSelection selection;
    selection.knots = o_.knots;
    selection.acceptance = o_.selection_acceptance;
    for (int stage = 2; stage <= kMaxStages; ++stage) {
      std::vector<char> none_accepted;
      std::vector<TargetTrajectory> chosen =
          selected_trajectories(problem, to_biases(layout, bias), selection, nullptr, &tracks, &none_accepted);
      // Every candidate rejected: the biases still carry the misfit of the previous model (a turn
      // flown as CV). The densest spline would follow that misfit at the highest cost; the knot
      // rule's spline (8 plots of every sensor per interval) follows manoeuvres, re-estimates the
      // biases, and the next selection starts from there.
      bool fell_back = false;
      for (std::size_t t = 0; t < chosen.size(); ++t) {
        if (!none_accepted[t] || chosen[t].model.kind != TrajectoryKind::kCubicSpline) continue;
        const TrajectoryModel& m = chosen[t].model;
        const TrajectoryModel rule = rule_spline(problem, to_biases(layout, bias), chosen[t].target);
        if (rule.num_intervals >= m.num_intervals) continue;
        // Once a target has flown the knot rule's spline (or denser) and every model is still
        // rejected, the rule cannot follow its manoeuvre: the densest candidate it is.
        if (has_spline_of_at_least(tracks, chosen[t].target, rule.num_intervals)) continue;
        chosen[t] = fitted_as(problem, to_biases(layout, bias), tracks, chosen[t].target, rule);
        fell_back = true;
      }
      if (fell_back) msg << "; every model rejected at the estimate, the knot rule's spline first";
      const bool capped = st.summary.termination_type == ceres::NO_CONVERGENCE && stage == 2 &&
                          o_.max_iterations > kStageOneIterations;
      if (same_models(chosen, tracks) && !capped) {
        msg << "; models confirmed at the estimate";
        return;
      }
      if (same_models(chosen, tracks)) msg << "; models confirmed, stage 1 continued";
      if (problem.evaluations() >= frame.limit - reserve) {
        msg << "; models changed at the estimate but no budget left for another stage";
        return;
      }
      const auto backup_bias = bias;
      auto backup_tracks = tracks;
      tracks = std::move(chosen);
      Stage next = run_stage(problem, tracks, bias, frame, frame.limit - reserve, trace, o_.max_iterations);
      msg << "; stage " << stage << " (" << model_words(tracks) << ") " << next.words;
      if (!next.usable) {
        bias = backup_bias;
        tracks = std::move(backup_tracks);
        msg << "; not usable, the previous stage kept";
        return;
      }
      st = next;
    }
  }

  // The knot rule's spline for one target at `at` (fitted_spline_trajectories' model).
  TrajectoryModel rule_spline(const Problem& problem, const Biases& at, int target) const {
    for (const TargetTrajectory& t : fitted_spline_trajectories(problem, at, o_.knots, o_.knot_spacing_s))
      if (t.target == target) return t.model;
    return TrajectoryModel{};
  }

  // `model` for `target`, started from its current trajectory embedded when possible, else fitted
  // to the corrected plots, then refined on the raw plots.
  static TargetTrajectory fitted_as(const Problem& problem, const Biases& at, const std::vector<TargetTrajectory>& tracks,
                                    int target, const TrajectoryModel& model) {
    TargetTrajectory out;
    out.target = target;
    out.model = model;
    for (const TargetTrajectory& t : tracks)
      if (t.target == target) out.params = embed_trajectory(t.model, t.params, model);
    if (out.params.empty())
      for (const CorrectedTrack& ct : corrected_tracks(problem, at))
        if (ct.target == target) out.params = fit_trajectory(model, ct.times, ct.points);
    refine_trajectory(problem, at, out, nullptr, 4);
    return out;
  }

  std::vector<TargetTrajectory> initial_trajectories(const Problem& problem, const Biases& at) const {
    std::vector<TargetTrajectory> tracks;
    if (o_.trajectory != TrajectoryChoice::kSpline) {
      for (const CorrectedTrack& ct : corrected_tracks(problem, at)) {
        TargetTrajectory t;
        t.target = ct.target;
        t.model = TrajectoryModel::constant_velocity(problem.dimension(),
                                                     *std::min_element(ct.times.begin(), ct.times.end()));
        t.params = fit_trajectory(t.model, ct.times, ct.points);
        tracks.push_back(std::move(t));
      }
    } else {
      tracks = fitted_spline_trajectories(problem, at, o_.knots, o_.knot_spacing_s);
    }
    const PlotsByTarget by_target = plots_by_target(problem.dataset());
    for (auto& t : tracks) refine_trajectory(problem, at, t, by_target.of(t.target), nullptr, 4);
    return tracks;
  }

  static Biases to_biases(const BiasLayout& layout,
                          const std::vector<std::array<double, kNumBiasComponents>>& bias) {
    Biases b(bias.size());
    for (std::size_t i = 0; i < bias.size(); ++i) b[i].value = bias[i];
    (void)layout;
    return b;
  }

  static std::vector<double> to_params(const BiasLayout& layout,
                                       const std::vector<std::array<double, kNumBiasComponents>>& bias) {
    std::vector<double> x(static_cast<std::size_t>(layout.size()));
    for (int p = 0; p < layout.size(); ++p) {
      const auto& par = layout.parameter(p);
      x[static_cast<std::size_t>(p)] = bias[static_cast<std::size_t>(par.sensor)][static_cast<int>(par.component)];
    }
    return x;
  }

  static std::string model_words(const std::vector<TargetTrajectory>& tracks) {
    int cv = 0, spline = 0;
    for (const auto& t : tracks) (t.model.kind == TrajectoryKind::kConstantVelocity ? cv : spline) += 1;
    std::ostringstream os;
    os << cv << " CV, " << spline << " spline";
    if (spline > 0) {
      os << " (knots";
      for (const auto& t : tracks)
        if (t.model.kind == TrajectoryKind::kCubicSpline) os << " " << std::lround(t.model.knot_spacing) << " s";
      os << ")";
    }
    return os.str();
  }

  // Builds the Ceres problem over `tracks` and `bias` (both updated in place) and solves it.
  Stage run_stage(const Problem& problem, std::vector<TargetTrajectory>& tracks,
                  std::vector<std::array<double, kNumBiasComponents>>& bias,
                  const ceres_methods::SolveFrame& frame, long limit, ceres_methods::BestSoFarTrace& trace,
                  int max_iterations) const {
    const BiasLayout& layout = problem.layout();
    const int n = problem.num_sensors();
    EvaluationBudget counter(problem, limit);
    ceres_methods::LossFactory losses(o_.loss, o_.loss_scale);
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::TAKE_OWNERSHIP;
    po.evaluation_callback = &counter;
    ceres::Problem cp(po);
    // All trajectory blocks in one buffer, in target order: Ceres orders the blocks of an
    // elimination group by address, so separate allocations would make the summation order (and
    // the last bits of the answer) depend on the heap.
    std::vector<std::size_t> offset(tracks.size() + 1, 0);
    for (std::size_t t = 0; t < tracks.size(); ++t) offset[t + 1] = offset[t] + tracks[t].params.size();
    std::vector<double> pool(offset.back());
    auto gather = [&] {
      for (std::size_t t = 0; t < tracks.size(); ++t)
        std::copy(tracks[t].params.begin(), tracks[t].params.end(), pool.begin() + static_cast<long>(offset[t]));
    };
    auto scatter = [&] {
      for (std::size_t t = 0; t < tracks.size(); ++t)
        std::copy(pool.begin() + static_cast<long>(offset[t]), pool.begin() + static_cast<long>(offset[t + 1]),
                  tracks[t].params.begin());
    };
    gather();
    std::map<int, std::size_t> index;
    for (std::size_t t = 0; t < tracks.size(); ++t) index[tracks[t].target] = t;
    std::vector<bool> used(static_cast<std::size_t>(n), false);
    std::vector<char> split(tracks.size(), 0);
    bool any_split = false;
    for (std::size_t t = 0; t < tracks.size(); ++t) {
      split[t] = tracks[t].model.kind == TrajectoryKind::kCubicSpline && tracks[t].model.num_points() > kMaxWholeBlockPoints;
      any_split = any_split || split[t];
    }
    // Groups of plots (one target, one sensor, and for a split spline one knot interval), in the
    // order of their first plot: deterministic whatever the heap does.
    struct Group {
      std::size_t track;
      int sensor, first;
      std::vector<const Plot*> plots;
    };
    std::vector<Group> groups;
    std::map<std::tuple<std::size_t, int, int>, std::size_t> open;  // key → the group being filled
    const std::size_t per_group = o_.loss == LossKind::kNone ? kPlotsPerGroup : 1;
    for (const Plot& plot : problem.dataset().plots) {
      const auto it = index.find(plot.target);
      if (it == index.end()) continue;
      const std::size_t t = it->second;
      int first = -1;
      if (split[t]) PlotGroupCost::window_of(tracks[t].model, plot.time_s - bias[static_cast<std::size_t>(plot.sensor)][4], &first);
      const auto key = std::make_tuple(t, plot.sensor, first);
      auto g = open.find(key);
      if (g == open.end() || groups[g->second].plots.size() >= per_group) {
        groups.push_back(Group{t, plot.sensor, first, {}});
        g = open.insert_or_assign(key, groups.size() - 1).first;
      }
      groups[g->second].plots.push_back(&plot);
      used[static_cast<std::size_t>(plot.sensor)] = true;
    }
    for (Group& g : groups) {
      const TrajectoryModel& model = tracks[g.track].model;
      double* b = bias[static_cast<std::size_t>(g.sensor)].data();
      if (!split[g.track]) {
        cp.AddResidualBlock(new PlotGroupCost(problem, g.sensor, std::move(g.plots), model, false, counter),
                            losses.for_weight(1.0), pool.data() + offset[g.track], b);
        continue;
      }
      int first = 0;
      const TrajectoryModel window =
          PlotGroupCost::window_of(model, model.t0 + (g.first + 0.5) * model.knot_spacing, &first);
      double* c = pool.data() + offset[g.track] + static_cast<std::size_t>(first * model.dimension);
      const int d = model.dimension;
      cp.AddResidualBlock(new PlotGroupCost(problem, g.sensor, std::move(g.plots), window, true, counter),
                          losses.for_weight(1.0), c, c + d, c + 2 * d, c + 3 * d, b);
    }
    for (int i = 0; i < n; ++i) {
      if (!used[static_cast<std::size_t>(i)]) continue;
      double* b = bias[static_cast<std::size_t>(i)].data();
      std::vector<int> fixed;
      for (BiasComponent c : kAllBiasComponents) {
        const int p = layout.index_of(i, c);
        if (p < 0) {
          fixed.push_back(static_cast<int>(c));
          continue;
        }
        const Bounds& bd = layout.parameter(p).bounds;
        if (bd.lower < bd.upper) {
          cp.SetParameterLowerBound(b, static_cast<int>(c), bd.lower);
          cp.SetParameterUpperBound(b, static_cast<int>(c), bd.upper);
        }
      }
      if (static_cast<int>(fixed.size()) == kNumBiasComponents)
        cp.SetParameterBlockConstant(b);
      else if (!fixed.empty())
        cp.SetManifold(b, new ceres::SubsetManifold(kNumBiasComponents, fixed));
    }
    // Whole-target blocks are Schur-eliminated; a split spline's points are not an independent set
    // (a plot touches four), so a stage with one uses sparse Cholesky on the normal equations: the
    // band of the points plus the bias columns, linear in the plots.
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (std::size_t t = 0; t < tracks.size(); ++t)
      if (cp.HasParameterBlock(pool.data() + offset[t])) ordering->AddElementToGroup(pool.data() + offset[t], 0);
    for (int i = 0; i < n; ++i)
      if (used[static_cast<std::size_t>(i)]) ordering->AddElementToGroup(bias[static_cast<std::size_t>(i)].data(), 1);

    auto best_bias = bias;
    auto best_pool = pool;
    counter.on_iteration = [&](const ceres::IterationSummary& it) {
      best_bias = bias;
      best_pool = pool;
      trace.offer_iterate(problem.evaluations() - frame.start, 2.0 * it.cost, to_params(layout, bias));
    };
    ceres::Solver::Options so = ceres_methods::base_solver_options(
        ceres_methods::iterations_for_budget(limit - problem.evaluations(), max_iterations),
        o_.function_tolerance, o_.parameter_tolerance);
    if (any_split) {
      so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    } else {
      so.linear_solver_type = o_.linear_solver;
      so.linear_solver_ordering = ordering;
    }
    so.callbacks.push_back(&counter);
    Stage st;
    ceres::Solve(so, &cp, &st.summary);
    st.usable = st.summary.IsSolutionUsable() && counter.iterations_seen() > 0;
    if (!st.usable) {
      bias = best_bias;
      pool = best_pool;
    }
    scatter();
    st.termination = ceres_methods::termination_of(st.summary, counter);
    st.words = ceres_methods::summary_words(st.summary, counter);
    if (any_split) st.words += " (a spline of more than one interval: SPARSE_NORMAL_CHOLESKY)";
    return st;
  }

  // The bias covariance: the inverse raw-plot information under the final model (one counted pass).
  void covariance(const Problem& problem, const std::vector<TargetTrajectory>& tracks, long limit,
                  Result& result, std::ostringstream& msg) const {
    if (problem.evaluations() >= limit) {
      msg << "; covariance: skipped, evaluation budget spent";
      return;
    }
    problem.count_evaluations(1);
    const Biases at = problem.layout().to_biases(result.params);
    const Observability info = analyse_information(
        raw_plot_information(problem.dataset(), problem.placements(), problem.layout(), at, tracks),
        problem.layout(), problem.sensors());
    double cond = 0.0;
    if (info.full_rank && ceres_methods::well_conditioned(info.crlb, o_.max_condition, &cond)) {
      result.covariance = info.crlb;
      msg << "; covariance and bound: the raw-plot information under the final trajectory model, "
             "trajectories marginalised per target (scaled condition "
          << cond << ")";
      return;
    }
    msg << "; covariance: not available, rank deficient";
    for (const auto& d : info.unobservable) msg << "; unobservable: " << d.words;
    if (is_ok(result.termination)) result.termination = Termination::kRankDeficient;
  }

  TrackOptions o_;
};

ceres::LinearSolverType parse_solver(const std::string& word) {
  if (word == "dense_schur") return ceres::DENSE_SCHUR;
  if (word == "sparse_schur") return ceres::SPARSE_SCHUR;
  if (word == "iterative_schur") return ceres::ITERATIVE_SCHUR;
  throw InputError("ml-track: option 'linear_solver': unknown solver '" + word +
                   "' (dense_schur, sparse_schur, iterative_schur)");
}

std::unique_ptr<Method> make_ml_track(const nlohmann::json& json) {
  OptionReader r("ml-track", json);
  TrackOptions o;
  const std::string traj = r.text("trajectory", "auto");
  if (traj == "auto") o.trajectory = TrajectoryChoice::kAuto;
  else if (traj == "spline") o.trajectory = TrajectoryChoice::kSpline;
  else if (traj == "cv") o.trajectory = TrajectoryChoice::kCv;
  else throw InputError("ml-track: option 'trajectory': unknown model '" + traj + "' (auto, spline, cv)");
  o.knots.min_plots_per_interval = static_cast<int>(r.integer("min_plots_per_interval", o.knots.min_plots_per_interval, 1, 100000));
  o.knot_spacing_s = r.number("knot_spacing_s", 0.0, 0.0, 1e9);
  o.loss = ceres_methods::parse_loss("ml-track", r.text("loss", "none"));
  o.loss_scale = r.number("loss_scale", o.loss_scale, 1e-9, 1e9);
  o.max_iterations = static_cast<int>(r.integer("max_iterations", o.max_iterations, 1, 100000));
  o.selection_acceptance = r.number("selection_acceptance", o.selection_acceptance, 0.5, 1.0 - 1e-12);
  o.linear_solver = parse_solver(r.text("linear_solver", "dense_schur"));
  o.function_tolerance = r.number("function_tolerance", o.function_tolerance, 0.0, 1.0);
  o.parameter_tolerance = r.number("parameter_tolerance", o.parameter_tolerance, 0.0, 1.0);
  r.finish();
  return std::make_unique<MlTrack>(o);
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "ml-track",
    "maximum likelihood on the raw plots with a trajectory per target (constant velocity or a "
    "uniform cubic B-spline, chosen by the data) as nuisance: every bias component including gain "
    "and clock offset, no alignment or interpolation; Ceres LM with the trajectories Schur-eliminated; "
    "covariance = the raw-plot bound under its own model",
    "trajectory (auto): auto = CV first, then per target the model the data select at the estimate "
    "(CV or splines of 1, 2, 4, ... intervals: chi-square and likelihood-ratio tests) and further "
    "solves while the selection changes (at most 4); spline = the knot rule's spline only; cv\n"
    "min_plots_per_interval (8): knot rule: plots of every sensor per knot interval, on average\n"
    "selection_acceptance (0.9999): quantile of the model selection's chi-square and likelihood-ratio "
    "tests (a spline chosen by chance costs the 3-D elevation offsets much information)\n"
    "knot_spacing_s (0): > 0 overrides the knot rule\n"
    "loss (none): robust loss on each plot's whitened residual: none, huber, cauchy\n"
    "loss_scale (3): robust-loss threshold in sigma units\n"
    "max_iterations (100): Levenberg-Marquardt iterations per stage at most (also capped by the budget)\n"
    "linear_solver (dense_schur): dense_schur, sparse_schur or iterative_schur (trajectories eliminated)\n"
    "function_tolerance (1e-10), parameter_tolerance (1e-10): Ceres tolerances",
    make_ml_track});

}  // namespace regbench
