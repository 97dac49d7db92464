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
//    a solve that cannot be the last (the knot floor would refine its models) stops at a looser
//    bias step (selection_stage_tolerance_sigma), the last one at bias_tolerance_sigma;
//  - spline: the knot rule's spline only (`knot_spacing_s` overrides the rule);
//  - cv: constant velocity for every target.
// Solver (raw_plot_lm.hpp): Levenberg–Marquardt with each target's trajectory eliminated on its
// own (banded normal equations per target, a reduced system over the biases), fixed components
// held, free ones clamped into the layout's bounds; time and memory per iteration linear in the
// plots, bit-identical for every thread count (Budget::threads: targets in parallel).
// Start: biases at the start point (zero, clamped), each trajectory the linear least-squares fit of
// its model to the target's plots converted to Cartesian at those biases, then Gauss–Newton on its
// raw plots with the biases held (one step alone costs stage 1 more iterations on long spline tracks
// than the refinement does: 5 -> 8 on a 2-hour cut of network-day).
//
// Covariance: the inverse of the raw-plot Fisher information of the biases with the trajectories
// as nuisance (per-target Schur complement, raw_plot_bound.hpp) at the estimate, under the final
// model — which is also the method's bound (the raw-plot bound under its own model); the message
// names the model. With a robust loss it is the plain-Gaussian figure (no IRLS weights). Refused
// (none) when the Jacobi-scaled covariance has condition > 1e12.
// Evaluations: every pass over the plots (a linearisation, or the cost at a trial point) is counted
// on the Problem. The covariance comes from the last stage's normal equations at the answer
// (raw_plot_lm::Summary::information); with a robust loss it costs one more pass.
#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <tuple>

#include "regbench/core/error.hpp"
#include "regbench/core/evaluation_pool.hpp"
#include "regbench/core/option_help.hpp"
#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/core/raw_plots.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/methods/ceres_common.hpp"
#include "regbench/methods/raw_plot_lm.hpp"

namespace regbench {
namespace {

using ceres_methods::LossKind;

enum class TrajectoryChoice { kAuto, kSpline, kCv };
const std::vector<std::pair<std::string, TrajectoryChoice>> kTrajectories = {
    {"auto", TrajectoryChoice::kAuto}, {"spline", TrajectoryChoice::kSpline}, {"cv", TrajectoryChoice::kCv}};

struct TrackOptions {
  TrajectoryChoice trajectory = TrajectoryChoice::kAuto;
  KnotRule knots;
  double knot_spacing_s = 0.0;  // > 0: overrides the knot rule
  LossKind loss = LossKind::kNone;
  double loss_scale = 3.0;
  int max_iterations = 100;
  double function_tolerance = 1e-10;
  double parameter_tolerance = 1e-10;
  double bias_tolerance_sigma = 1e-3;  // raw_plot_lm::Options
  // Auto mode: a stage that cannot be the last solve (the knot floor would refine its models, so
  // that a selection or the floor's solve follows) ends at a bias step of this many σ times
  // max(1, √(T/4)), T the targets; the last solve, under the final models, goes to
  // bias_tolerance_sigma. The selection tests each target at the estimate: a bias error of k σ
  // (k² = δbᵀJδb, J = Σ_t J_t the biases' information, a sum over targets) shifts target t's χ² by
  // about 2√(δbᵀJ_tδb) ≈ 2k/√T, so that k = ½√(T/4) keeps the shift near ½, far inside the
  // tests' margins; the solves that follow start from the answer.
  double selection_stage_tolerance_sigma = 0.5;
  double max_condition = 1e12;
  // The quantile of the model selection's χ² and likelihood-ratio tests. Stricter than the bound's
  // 0.99 (raw_plot_bound.hpp): the two errors cost unequally. A spline chosen by chance on a
  // straight 3-D track frees the vertical motion, which trades off with the elevation offsets (σ
  // of the elevation biases ×5 on crossing-3d, trial 158: errors of 10 CV-σ), while a misfit
  // too small to pass 0.9999 (gain ≲ 27 on 6 dof) moves the biases by about a σ at most there.
  double selection_acceptance = 0.9999;
  // Auto mode: the largest knot spacing of a target whose selected model is a spline of two or more
  // intervals (dense_floor_stage); 0 turns the floor off.
  double max_knot_spacing_s = 40.0;
};

// Levenberg–Marquardt iterations of the CV stage in auto mode (the straight presets need 3–4).
constexpr int kStageOneIterations = 8;

// What the fallback to the knot rule's spline needs at one estimate, built once for every target
// that takes it: the corrected tracks, each target's plots and its current trajectory.
class FallbackContext {
 public:
  FallbackContext(const Problem& problem, Biases at, const std::vector<TargetTrajectory>& tracks,
                  const TrackOptions& o)
      : problem_(problem), at_(std::move(at)), by_target_(problem.plots_by_target()) {
    for (const TargetTrajectory& t : tracks) current_.emplace(t.target, &t);
    for (CorrectedTrack& ct : corrected_tracks(problem, at_, by_target_)) {
      if (ct.times.empty()) continue;
      const auto [lo, hi] = std::minmax_element(ct.times.begin(), ct.times.end());
      const double spacing = o.knot_spacing_s > 0.0 ? o.knot_spacing_s : choose_knot_spacing(ct.times_by_sensor, o.knots);
      rule_.emplace(ct.target, TrajectoryModel::cubic_spline(problem.dimension(), *lo, *hi, spacing));
      corrected_.emplace(ct.target, std::move(ct));
    }
  }

  // The knot rule's spline of a target (fitted_spline_trajectories' model).
  TrajectoryModel rule_spline(int target) const {
    const auto it = rule_.find(target);
    return it == rule_.end() ? TrajectoryModel{} : it->second;
  }

  bool has_spline_of_at_least(int target, int intervals) const {
    const auto it = current_.find(target);
    return it != current_.end() && it->second->model.kind == TrajectoryKind::kCubicSpline &&
           it->second->model.num_intervals >= intervals;
  }

  // `model` for `target`, started from its current trajectory embedded when possible, else fitted
  // to the corrected plots, then refined on the raw plots.
  TargetTrajectory fitted_as(int target, const TrajectoryModel& model) const {
    TargetTrajectory out;
    out.target = target;
    out.model = model;
    if (const auto it = current_.find(target); it != current_.end())
      out.params = embed_trajectory(it->second->model, it->second->params, model);
    if (const auto it = corrected_.find(target); out.params.empty() && it != corrected_.end())
      out.params = fit_trajectory(model, it->second.times, it->second.points);
    improve_trajectory(problem_, at_, out, by_target_.of(target), 4);
    return out;
  }

 private:
  const Problem& problem_;
  const Biases at_;
  const PlotsByTarget& by_target_;
  std::map<int, const TargetTrajectory*> current_;
  std::map<int, TrajectoryModel> rule_;
  std::map<int, CorrectedTrack> corrected_;
};

// A knot spacing that leaves a target fewer plots than knot intervals leaves its spline
// undetermined (the trajectory absorbs the biases), and a fine enough one cannot even be
// allocated: refused before any work. A spline is determined by all of a target's plots together
// (each fixes a point in 3-D), so the rule counts every sensor's plots.
void require_determined_knots(const Problem& problem, double spacing) {
  if (!(spacing > 0.0)) return;
  std::map<int, std::vector<double>> times;  // target → its plot times, every sensor
  for (const Plot& p : problem.dataset().plots) times[p.target].push_back(p.time_s);
  KnotRule one_per_interval;
  one_per_interval.min_plots_per_interval = 1;
  for (auto& [target, t] : times) {
    const double least = choose_knot_spacing({std::move(t)}, one_per_interval);
    if (spacing >= least) continue;
    std::ostringstream os;
    os << spacing << " s leaves target " << target
       << " fewer plots than knot intervals: its spline would not be determined by its plots; at least " << least
       << " s on these plots, or 0 for the knot rule";
    throw InputError("", 0, "ml-track.knot_spacing_s", os.str());
  }
}

struct Stage {
  raw_plot_lm::Summary summary;
  Termination termination = Termination::kFailed;
  std::string words;
  bool usable = false;
  // False when the solve ended short of the method's own tests (a selection stage's looser bias
  // tolerance, stage 1's iteration cap): the answer needs one more solve if it is the last.
  bool settled = true;
};

class MlTrack final : public Method {
 public:
  explicit MlTrack(TrackOptions o) : o_(o) {}
  std::string name() const override { return "ml-track"; }

  Result solve(const Problem& problem, const Budget& budget, Rng& /*rng*/) override {
    threads_ = std::max(1, budget.threads);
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
    msg << "raw-plot ML, Levenberg-Marquardt with the trajectories eliminated per target, loss "
        << ceres_methods::loss_name(o_.loss) << ": ";
    // In auto mode stage 1 is a starting point: a CV fit that has not converged in
    // kStageOneIterations (a manoeuvring target flown as CV) goes to the model selection anyway.
    const bool auto_models = o_.trajectory == TrajectoryChoice::kAuto;
    Stage st = run_stage(problem, tracks, bias, frame, frame.limit - reserve, trace,
                         auto_models ? std::min(o_.max_iterations, kStageOneIterations) : o_.max_iterations,
                         auto_models);
    msg << "stage 1 (" << model_words(tracks) << ") " << st.words;
    if (auto_models && st.usable) {
      auto passes = std::make_shared<SelectionPasses>();
      further_stages(problem, tracks, bias, frame, reserve, trace, st, msg, *passes);
      result.selection_passes = std::move(passes);
      dense_floor_stage(problem, tracks, bias, frame, reserve, trace, st, msg);
      if (!st.settled) finish_stage(problem, tracks, bias, frame, reserve, trace, st, msg);
    }
    result.params = to_params(layout, bias);
    const std::vector<double> unclamped = result.params;
    layout.clamp(result.params);
    result.termination = st.termination;
    result.objective = 2.0 * st.summary.final_cost;
    if (const std::string on = ceres_methods::on_bounds_words(layout, result.params); !on.empty()) msg << "; " << on;
    // The last stage's normal equations give the information at the answer unless clamping moved it.
    const Eigen::MatrixXd* at_answer =
        result.params == unclamped && st.summary.information.size() > 0 ? &st.summary.information : nullptr;
    covariance(problem, tracks, frame.limit, at_answer, result, msg);
    result.message = msg.str();
    if (std::isfinite(result.objective)) trace.finish(problem.evaluations() - frame.start, result.objective, result.params);
    result.trace = trace.take();
    result.trajectories = std::make_shared<const std::vector<TargetTrajectory>>(std::move(tracks));
    return frame.finish(result);
  }

 private:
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
                      Stage& st, std::ostringstream& msg, SelectionPasses& passes) const {
    constexpr int kMaxStages = 4;
    const BiasLayout& layout = problem.layout();
    ModelSelection selection;
    selection.knots = o_.knots;
    selection.acceptance = o_.selection_acceptance;
    selection.threads = threads_;
    selection.record = &passes;  // the last selection's, for the bound at the answer
    for (int stage = 2; stage <= kMaxStages; ++stage) {
      std::vector<char> none_accepted;
      std::vector<TargetTrajectory> chosen =
          selected_trajectories(problem, to_biases(layout, bias), selection, nullptr, &tracks, &none_accepted);
      // Every candidate rejected: the biases still carry the misfit of the previous model (a turn
      // flown as CV). The densest spline would follow that misfit at the highest cost; the knot
      // rule's spline (8 plots of every sensor per interval) follows manoeuvres, re-estimates the
      // biases, and the next selection starts from there.
      bool fell_back = false;
      std::optional<FallbackContext> fallback;  // built at the first target that needs it
      for (std::size_t t = 0; t < chosen.size(); ++t) {
        if (!none_accepted[t] || chosen[t].model.kind != TrajectoryKind::kCubicSpline) continue;
        if (!fallback) fallback.emplace(problem, to_biases(layout, bias), tracks, o_);
        const TrajectoryModel& m = chosen[t].model;
        const TrajectoryModel rule = fallback->rule_spline(chosen[t].target);
        if (rule.num_intervals >= m.num_intervals) continue;
        // Once a target has flown the knot rule's spline (or denser) and every model is still
        // rejected, the rule cannot follow its manoeuvre: the densest candidate it is.
        if (fallback->has_spline_of_at_least(chosen[t].target, rule.num_intervals)) continue;
        chosen[t] = fallback->fitted_as(chosen[t].target, rule);
        fell_back = true;
      }
      if (fell_back) msg << "; every model rejected at the estimate, the knot rule's spline first";
      if (same_models(chosen, tracks)) {
        msg << "; models confirmed at the estimate";
        return;
      }
      if (problem.evaluations() >= frame.limit - reserve) {
        msg << "; models changed at the estimate but no budget left for another stage";
        return;
      }
      const std::string words = "stage " + std::to_string(stage) + " (" + model_words(chosen) + ")";
      if (!solve_under(problem, std::move(chosen), tracks, bias, frame, reserve, trace, true, words, st, msg)) return;
    }
  }

  // The selection tests each target on its own: a misfit too small to reject any one target's model
  // (a turn's onset smoothed by knots far apart) is the same on many targets, and over a network's
  // hours it moves the clock offsets and ranges by several σ. A target whose selected model is a
  // spline of two or more intervals has shown a manoeuvre: its knots are halved (an exact
  // embedding) until at most max_knot_spacing_s apart, and one more solve starts from the answer.
  void dense_floor_stage(const Problem& problem, std::vector<TargetTrajectory>& tracks,
                         std::vector<std::array<double, kNumBiasComponents>>& bias,
                         const ceres_methods::SolveFrame& frame, long reserve, ceres_methods::BestSoFarTrace& trace,
                         Stage& st, std::ostringstream& msg) const {
    if (!(o_.max_knot_spacing_s > 0.0)) return;
    std::vector<TargetTrajectory> dense = tracks;
    int changed = 0;
    for (TargetTrajectory& t : dense) {
      bool refined = false;
      // Never more intervals than the target has plots: a tiny floor cannot multiply the work.
      while (floor_refines(t.model, problem.plots_by_target().of(t.target).size())) {
        const TrajectoryModel finer = TrajectoryModel::cubic_spline(
            t.model.dimension, t.model.t0, t.model.t0 + t.model.num_intervals * t.model.knot_spacing,
            t.model.knot_spacing / 2.0);
        std::vector<double> params = embed_trajectory(t.model, t.params, finer);
        if (params.empty()) break;
        t.model = finer;
        t.params = std::move(params);
        refined = true;
      }
      changed += refined ? 1 : 0;
    }
    if (changed == 0) return;
    if (problem.evaluations() >= frame.limit - reserve) {
      msg << "; no budget left for the knot floor's solve";
      return;
    }
    std::ostringstream words;
    words << "knot floor (" << changed << " manoeuvring targets' knots at most " << o_.max_knot_spacing_s
          << " s apart)";
    solve_under(problem, std::move(dense), tracks, bias, frame, reserve, trace, false, words.str(), st, msg);
  }

  // The last stage under the final models, when it ended short of the method's own tests: solved
  // on from its answer.
  void finish_stage(const Problem& problem, std::vector<TargetTrajectory>& tracks,
                    std::vector<std::array<double, kNumBiasComponents>>& bias, const ceres_methods::SolveFrame& frame,
                    long reserve, ceres_methods::BestSoFarTrace& trace, Stage& st, std::ostringstream& msg) const {
    if (problem.evaluations() >= frame.limit - reserve) {
      msg << "; no budget left to finish the last stage";
      return;
    }
    solve_under(problem, tracks, tracks, bias, frame, reserve, trace, false, "the same models solved on", st, msg);
  }

  // One more solve under `models`, from the current answer: on success they become `tracks` and
  // the solve `st`; a solve that is not usable leaves tracks, bias and st as they were. `words`
  // name the solve in the message. Returns whether it was usable.
  bool solve_under(const Problem& problem, std::vector<TargetTrajectory> models, std::vector<TargetTrajectory>& tracks,
                   std::vector<std::array<double, kNumBiasComponents>>& bias, const ceres_methods::SolveFrame& frame,
                   long reserve, ceres_methods::BestSoFarTrace& trace, bool selection_follows, const std::string& words,
                   Stage& st, std::ostringstream& msg) const {
    const auto backup_bias = bias;
    Stage next = run_stage(problem, models, bias, frame, frame.limit - reserve, trace, o_.max_iterations,
                           selection_follows);
    msg << "; " << words << " " << next.words;
    if (!next.usable) {
      bias = backup_bias;
      msg << "; not usable, the previous stage kept";
      return false;
    }
    tracks = std::move(models);
    st = next;
    return true;
  }

  // Whether the knot floor refines target t's model (a spline of two or more intervals whose knots
  // are further apart than max_knot_spacing_s, with plots for twice its intervals).
  bool floor_refines(const TrajectoryModel& m, std::size_t plots) const {
    return o_.max_knot_spacing_s > 0.0 && m.kind == TrajectoryKind::kCubicSpline && m.num_intervals >= 2 &&
           m.knot_spacing > o_.max_knot_spacing_s && 2 * static_cast<std::size_t>(m.num_intervals) <= plots;
  }

  // A stage's bias tolerance: the looser one when a selection follows and the knot floor would
  // refine its models, so that it cannot be the last solve.
  double stage_tolerance(const std::vector<TargetTrajectory>& tracks, const std::vector<std::vector<int>>& plots,
                         bool selection_follows) const {
    if (!selection_follows) return o_.bias_tolerance_sigma;
    const double per_targets = std::max(1.0, std::sqrt(static_cast<double>(tracks.size()) / 4.0));
    for (std::size_t k = 0; k < tracks.size(); ++k)
      if (floor_refines(tracks[k].model, plots[k].size()))
        return std::max(o_.bias_tolerance_sigma, o_.selection_stage_tolerance_sigma * per_targets);
    return o_.bias_tolerance_sigma;
  }

  // Stage 1's model: CV (auto, cv), or the knot rule's spline (spline; and auto on WGS-84 sites,
  // where a target at constant height is no straight line of the common frame: over a minute at
  // cruise speed it falls below its tangent by about (v·T)²/(8R) ≈ 25 m, so CV is rejected for any
  // track of a few minutes and its stage only drags the biases away).
  bool starts_with_splines(const Problem& problem) const {
    if (o_.trajectory == TrajectoryChoice::kSpline) return true;
    return o_.trajectory == TrajectoryChoice::kAuto && problem.dataset().frame == FrameKind::kWgs84 &&
           problem.dimension() == 3;
  }

  std::vector<TargetTrajectory> initial_trajectories(const Problem& problem, const Biases& at) const {
    std::vector<TargetTrajectory> tracks;
    const PlotsByTarget& by_target = problem.plots_by_target();
    if (!starts_with_splines(problem)) {
      for (const CorrectedTrack& ct : corrected_tracks(problem, at, by_target, threads_)) {
        TargetTrajectory t;
        t.target = ct.target;
        t.model = TrajectoryModel::constant_velocity(problem.dimension(),
                                                     *std::min_element(ct.times.begin(), ct.times.end()));
        t.params = fit_trajectory(t.model, ct.times, ct.points);
        tracks.push_back(std::move(t));
      }
    } else {
      tracks = fitted_spline_trajectories(problem, at, o_.knots, o_.knot_spacing_s, threads_);
    }
    // Gauss–Newton steps on the raw plots from the linear fit to the corrected positions (unweighted):
    // a CV trajectory is linear in its parameters, so one step reaches the weighted fit but for the
    // plots' curvature, which the joint solve removes in the same iterations it needs for the
    // biases. A long spline's first step is far from its fit (the fit's faint curvature penalty, the
    // intervals with few plots): stopping there costs the joint solve more iterations than the steps.
    EvaluationPool pool(threads_);
    pool.run(static_cast<int>(tracks.size()), [&](int k) {
      TargetTrajectory& t = tracks[static_cast<std::size_t>(k)];
      improve_trajectory(problem, at, t, by_target.of(t.target), t.model.kind == TrajectoryKind::kConstantVelocity ? 1 : 4);
    });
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
    std::vector<double> spacing;
    for (const auto& t : tracks)
      if (t.model.kind == TrajectoryKind::kCubicSpline) spacing.push_back(t.model.knot_spacing);
    if (!spacing.empty()) {
      std::sort(spacing.begin(), spacing.end());
      os << " (knots " << std::lround(spacing.front()) << "-" << std::lround(spacing.back()) << " s apart, median "
         << std::lround(spacing[spacing.size() / 2]) << " s)";
    }
    return os.str();
  }

  // Solves over `tracks` and `bias` (both updated in place; the last accepted point when the solve
  // is not usable).
  Stage run_stage(const Problem& problem, std::vector<TargetTrajectory>& tracks,
                  std::vector<std::array<double, kNumBiasComponents>>& bias,
                  const ceres_methods::SolveFrame& frame, long limit, ceres_methods::BestSoFarTrace& trace,
                  int max_iterations, bool selection_follows) const {
    const BiasLayout& layout = problem.layout();
    raw_plot_lm::Options lo;
    lo.max_iterations = max_iterations;
    lo.function_tolerance = o_.function_tolerance;
    lo.parameter_tolerance = o_.parameter_tolerance;
    lo.loss = o_.loss == LossKind::kHuber ? raw_plot_lm::Loss::kHuber
              : o_.loss == LossKind::kCauchy ? raw_plot_lm::Loss::kCauchy
                                             : raw_plot_lm::Loss::kNone;
    lo.loss_scale = o_.loss_scale;
    lo.threads = threads_;
    const std::vector<std::vector<int>> plots = raw_plot_lm::plots_of_tracks(problem, tracks);
    lo.bias_tolerance_sigma = stage_tolerance(tracks, plots, selection_follows);
    auto on_iteration = [&](double cost) {
      trace.offer_iterate(problem.evaluations() - frame.start, 2.0 * cost, to_params(layout, bias));
    };
    Stage st;
    st.summary = raw_plot_lm::solve(problem, plots, tracks, bias, lo, limit, on_iteration);
    st.usable = st.summary.usable() && st.summary.passes > 0;
    switch (st.summary.stop) {
      case raw_plot_lm::Stop::kConverged: st.termination = Termination::kConverged; break;
      case raw_plot_lm::Stop::kIterations:
      case raw_plot_lm::Stop::kBudget: st.termination = Termination::kBudget; break;
      default: st.termination = st.summary.successful_steps > 0 ? Termination::kStalled : Termination::kFailed;
    }
    st.settled = st.summary.final_bias_step_sigma <= o_.bias_tolerance_sigma &&
                 !(st.summary.stop == raw_plot_lm::Stop::kIterations && max_iterations < o_.max_iterations);
    std::ostringstream words;
    words << st.summary.iterations << " iterations (" << st.summary.successful_steps << " successful";
    if (st.summary.refitted_targets > 0)
      words << "; " << st.summary.refitted_targets << " trajectories re-fitted at a trial's biases";
    words << "), "
          << termination_name(st.termination) << " (" << st.summary.reason;
    if (st.summary.final_bias_step_sigma >= 0.0) words << " " << lo.bias_tolerance_sigma << " sigma";
    words << "), " << st.summary.passes << " evaluations";
    st.words = words.str();
    return st;
  }

  // The bias covariance: the inverse raw-plot information under the final model, from the last
  // stage's normal equations (`at_answer`) or else one counted pass.
  // Where the information is singular, the bound of the components it determines (the
  // pseudo-inverse's entries of the parameters orthogonal to its null space: the CRLB of an
  // estimable function is cᵀJ⁺c); NaN in the rows and columns of the others.
  static void estimable_covariance(const Observability& info, Result& result, std::ostringstream& msg) {
    std::vector<int> known;
    for (int p = 0; p < info.num_parameters; ++p)
      if (std::isfinite(info.crlb_sigma[static_cast<std::size_t>(p)])) known.push_back(p);
    if (known.empty()) {
      msg << "; covariance: not available, rank deficient";
      return;
    }
    Eigen::MatrixXd C = info.crlb;
    ceres_methods::mark_unknown(C, known);
    result.covariance = std::move(C);
    msg << "; covariance: rank deficient (rank " << info.rank << " of " << info.num_parameters
        << "), sigma of the " << known.size() << " components the data determine, the raw-plot information's "
        << "pseudo-inverse";
  }

  void covariance(const Problem& problem, const std::vector<TargetTrajectory>& tracks, long limit,
                  const Eigen::MatrixXd* at_answer, Result& result, std::ostringstream& msg) const {
    std::shared_ptr<const Eigen::MatrixXd> information;
    if (at_answer) {
      information = std::make_shared<const Eigen::MatrixXd>(*at_answer);
    } else {
      if (problem.evaluations() >= limit) {
        msg << "; covariance: skipped, evaluation budget spent";
        return;
      }
      problem.count_evaluations(1);
      const Biases at = problem.layout().to_biases(result.params);
      information = std::make_shared<const Eigen::MatrixXd>(
          raw_plot_information(problem, at, tracks, {}, nullptr, threads_));
    }
    const Observability info = analyse_information(*information, problem);
    result.information = std::move(information);
    double cond = 0.0;
    if (info.full_rank && ceres_methods::well_conditioned(info.crlb, o_.max_condition, &cond)) {
      result.covariance = info.crlb;
      msg << "; covariance and bound: the raw-plot information under the final trajectory model, "
             "trajectories marginalised per target (scaled condition "
          << cond << ")";
      return;
    }
    if (!info.full_rank) estimable_covariance(info, result, msg);
    else msg << "; covariance: not available, rank deficient";
    for (const auto& d : info.unobservable) msg << "; unobservable: " << d.words;
    if (is_ok(result.termination)) result.termination = Termination::kRankDeficient;
  }

 public:
  void check(const Problem& problem, const Budget& /*budget*/) const override {
    if (o_.trajectory != TrajectoryChoice::kCv) require_determined_knots(problem, o_.knot_spacing_s);
  }

 private:
  TrackOptions o_;
  int threads_ = 1;
};

std::unique_ptr<Method> make_ml_track(const nlohmann::json& json) {
  OptionReader r("ml-track", json);
  TrackOptions o;
  o.trajectory = r.choice("trajectory", word_for(kTrajectories, o.trajectory), kTrajectories);
  o.knots.min_plots_per_interval = static_cast<int>(r.integer("min_plots_per_interval", o.knots.min_plots_per_interval, 1, 100000));
  o.knot_spacing_s = r.number("knot_spacing_s", o.knot_spacing_s, 0.0, 1e9);
  o.loss = ceres_methods::read_loss(r);
  o.loss_scale = r.number("loss_scale", o.loss_scale, 1e-9, 1e9);
  o.max_iterations = static_cast<int>(r.integer("max_iterations", o.max_iterations, 1, 100000));
  o.selection_acceptance = r.number("selection_acceptance", o.selection_acceptance, 0.5, 1.0 - 1e-12);
  o.max_knot_spacing_s = r.number("max_knot_spacing_s", o.max_knot_spacing_s, 0.0, 1e9);
  if (o.max_knot_spacing_s > 0.0 && o.max_knot_spacing_s < 1.0)
    throw InputError("", 0, "ml-track.max_knot_spacing_s", "must be 0 (off) or at least 1 s");
  o.function_tolerance = r.number("function_tolerance", o.function_tolerance, 0.0, 1.0);
  o.parameter_tolerance = r.number("parameter_tolerance", o.parameter_tolerance, 0.0, 1.0);
  o.bias_tolerance_sigma = r.number("bias_tolerance_sigma", o.bias_tolerance_sigma, 0.0, 1.0);
  o.selection_stage_tolerance_sigma =
      r.number("selection_stage_tolerance_sigma", o.selection_stage_tolerance_sigma, 0.0, 10.0);
  r.finish();
  return std::make_unique<MlTrack>(o);
}

// The options' help, each default taken from TrackOptions.
std::string options_help() {
  const TrackOptions d;
  return help_lines({
      option_line("trajectory", word_for(kTrajectories, d.trajectory),
                  "auto = CV first (the knot rule's spline on WGS-84 sites in 3-D), then per target the model "
                  "the data select at the estimate (CV or splines of 1, 2, 4, ... intervals: chi-square and "
                  "likelihood-ratio tests) and further solves while the selection changes (at most 4); spline = "
                  "the knot rule's spline only; cv"),
      option_line("min_plots_per_interval", d.knots.min_plots_per_interval,
                  "knot rule: plots of every sensor per knot interval, on average"),
      option_line("selection_acceptance", d.selection_acceptance,
                  "quantile of the model selection's chi-square and likelihood-ratio tests (a spline chosen by "
                  "chance costs the 3-D elevation offsets much information)"),
      option_line("max_knot_spacing_s", d.max_knot_spacing_s,
                  "0 = off; auto: a target whose selected model is a spline of 2 or more intervals (a "
                  "manoeuvre) gets its knots halved until at most this far apart, then one more solve from the "
                  "answer (per-target tests miss a misfit shared by many targets, which moves clock offsets and "
                  "ranges over hours)"),
      option_line("knot_spacing_s", d.knot_spacing_s, "> 0 overrides the knot rule"),
      option_line("loss", std::string(ceres_methods::loss_name(d.loss)),
                  "robust loss on each plot's whitened residual: none, huber, cauchy"),
      option_line("loss_scale", d.loss_scale, "robust-loss threshold in sigma units"),
      option_line("max_iterations", d.max_iterations,
                  "Levenberg-Marquardt iterations per stage at most (also capped by the budget)"),
      option_line("function_tolerance", d.function_tolerance, "relative cost decrease that ends a solve"),
      option_line("parameter_tolerance", d.parameter_tolerance, "relative step size that ends a solve"),
      option_line("bias_tolerance_sigma", d.bias_tolerance_sigma,
                  "a solve also ends when the Gauss-Newton step of the biases (with every trajectory moving "
                  "too) is below this many of their sigma; 0 = off"),
      option_line("selection_stage_tolerance_sigma", d.selection_stage_tolerance_sigma,
                  "auto: the same, times max(1, sqrt(targets/4)), for a solve that cannot be the last (the "
                  "knot floor would refine its models; the selection needs the biases only roughly); the last "
                  "solve uses bias_tolerance_sigma")});
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "ml-track",
    "maximum likelihood on the raw plots with a trajectory per target (constant velocity or a "
    "uniform cubic B-spline, chosen by the data) as nuisance: every bias component including gain "
    "and clock offset, no alignment or interpolation; Levenberg-Marquardt with the trajectories "
    "eliminated per target (threads: targets in parallel, the same answer for every count); "
    "covariance = the raw-plot bound under its own model",
    options_help(),
    make_ml_track, /*uses_aligned_epochs=*/false});

}  // namespace regbench
