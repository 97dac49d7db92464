#include "regbench/scenarios/solve/solve.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "regbench/core/covariance.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/metrics.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/version.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/solve/model_check.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace regbench::scenarios {

namespace {

// Per sensor id, per free component field: values from a parameter vector (null where NaN).
nlohmann::json per_sensor(const Problem& problem, const std::vector<double>& values) {
  nlohmann::json j = nlohmann::json::object();
  const auto& layout = problem.layout();
  for (int i = 0; i < problem.num_sensors(); ++i) {
    nlohmann::json s = nlohmann::json::object();
    for (BiasComponent c : kAllBiasComponents) {
      const int k = layout.index_of(i, c);
      if (k >= 0) s[std::string(component_field(c))] = json_number(values[static_cast<std::size_t>(k)]);
    }
    j[problem.sensors()[i].id] = s;
  }
  return j;
}

// One bound as RESULT.json reports it: σ per sensor and component, the model in words, and the
// components whose σ exceeds their search half-width (an efficiency against it would mean nothing).
nlohmann::json bound_json(const Problem& problem, const Observability& obs, const std::string& at,
                          const std::string& model) {
  nlohmann::json j = {{"at", at}, {"model", model}, {"rank", obs.rank}, {"full_rank", obs.full_rank},
                      {"note", obs.full_rank ? "sigma = sqrt(diag J_b^-1), the Cramer-Rao bound of each free component"
                                             : "J_b is rank-deficient: no per-component bound (null); see observability"},
                      {"sigma", per_sensor(problem, obs.crlb_sigma)}};
  nlohmann::json wide = nlohmann::json::array();
  for (int k = 0; k < problem.num_parameters(); ++k) {
    const auto& p = problem.layout().parameter(k);
    const double half = 0.5 * (p.bounds.upper - p.bounds.lower);
    if (k < static_cast<int>(obs.crlb_sigma.size()) && obs.crlb_sigma[static_cast<std::size_t>(k)] > half)
      wide.push_back(p.name + ": bound " + std::to_string(obs.crlb_sigma[static_cast<std::size_t>(k)]) +
                     " exceeds the search half-width " + std::to_string(half) +
                     "; the data cannot place it inside the interval, no efficiency figure");
  }
  if (!wide.empty()) j["exceeds_search_interval"] = wide;
  return j;
}

// Plot rows no radar produces: how many, how many were dropped (gated), and the first few.
nlohmann::json implausible_json(const std::vector<ImplausibleRow>& rows) {
  constexpr std::size_t kShown = 10;
  long gated = 0;
  nlohmann::json first = nlohmann::json::array();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    gated += rows[i].gated ? 1 : 0;
    if (i < kShown)
      first.push_back({{"line", rows[i].line}, {"field", rows[i].field}, {"value", rows[i].value},
                       {"reason", rows[i].reason}, {"gated", rows[i].gated}});
  }
  return {{"count", rows.size()}, {"gated", gated}, {"first", first}};
}

nlohmann::json figures_json(const PairFigures& f) {
  return {{"epochs", f.epochs}, {"range_mean_m", json_number(f.range_mean_m)}, {"range_rms_m", json_number(f.range_rms_m)},
          {"azimuth_mean_deg", json_number(f.azimuth_mean_deg)}, {"azimuth_rms_deg", json_number(f.azimuth_rms_deg)}};
}

// One method's entry of RESULT.json. Only finite numbers go with ok: a method without a
// covariance has no "sigma" (sigma_note says so), one whose objective was not evaluated at the
// answer has no "objective".
nlohmann::json method_json(const Problem& P, const MethodSpec& m, const MethodRun& run) {
  const Result& res = run.result;
  nlohmann::json r;
  r["method"] = m.id();
  if (!m.options.empty()) r["options"] = m.options;
  r["ok"] = run.ok;
  r["message"] = res.message;
  r["termination"] = termination_name(run.ok ? res.termination : Termination::kFailed);
  if (!run.ok) return r;
  r["biases"] = biases_to_json(P.sensors(), res.biases);
  if (res.covariance && res.covariance->rows() == P.num_parameters()) {
    r["sigma"] = per_sensor(P, covariance_sigmas(*res.covariance));  // null where unknown
  } else {
    r["sigma_note"] = "the method gives no covariance here (see message)";
  }
  r["evaluations"] = res.evaluations;
  r["seconds"] = res.seconds > 0 ? res.seconds : run.wall_s;
  if (std::isfinite(res.objective))
    r["objective"] = res.objective;
  else
    r["objective_note"] = "not evaluated at the answer (no budget left)";
  if (!P.alignment_built()) return r;  // the epoch figures need the aligned epochs
  r["residual_rms_after_m"] = json_number(residual_rms(P, res.biases));
  if (P.num_sensors() >= 2) r["pair_figures_after"] = figures_json(pair_figures(P, res.biases, 0, 1));
  return r;
}


}  // namespace

std::vector<ReportedVelocity> reported_velocities(const std::vector<PlotKinematics>& kinematics) {
  std::vector<ReportedVelocity> out;
  bool any = false;
  for (const PlotKinematics& k : kinematics) {
    ReportedVelocity v;
    if (k.ground_speed_mps && k.heading_deg) {
      v.ground_speed_mps = *k.ground_speed_mps;
      v.heading_deg = *k.heading_deg;
      any = true;
    }
    out.push_back(v);
  }
  if (!any) out.clear();
  return out;
}

AlignmentMode parse_alignment_mode(const std::string& word, const std::string& field) {
  if (word == "auto") return AlignmentMode::kAuto;
  if (word == "spline") return AlignmentMode::kSpline;
  if (word == "short-track") return AlignmentMode::kShortTrack;
  throw InputError("", 0, field, "unknown alignment '" + word + "' (auto, spline, short-track)");
}

std::string alignment_mode_name(AlignmentMode mode) {
  switch (mode) {
    case AlignmentMode::kSpline: return "spline";
    case AlignmentMode::kShortTrack: return "short-track";
    default: return "auto";
  }
}

bool raw_plots_only(const std::vector<MethodSpec>& methods) {
  for (const MethodSpec& m : methods) {
    const MethodInfo* info = MethodRegistry::instance().find(m.name);
    if (!info || info->uses_aligned_epochs) return false;
  }
  return !methods.empty();
}

namespace {

// What RESULT.json says of the time alignment and the epoch model's figures before registration.
void alignment_json(const Problem& P, const SolveRequest& request, nlohmann::json& out) {
  if (!P.alignment_built()) {
    out["epoch_model"] = "not built: every method registered the raw plots, so the plots were not aligned in "
                         "time; the epoch figures (aligned_epochs, residual RMS, pair figures, epoch_crlb) come "
                         "with a method that uses the aligned epochs";
    return;
  }
  out["aligned_epochs"] = P.num_epochs();
  out["alignment_notes"] = P.aligned().notes;
  out["alignment"] = {{"mode", alignment_mode_name(request.alignment.mode)},
                      {"used", P.aligned().mode_used},
                      {"reported_velocities", !request.alignment.short_track.reported.empty()}};
}

// A successful method's answer, as the rank verdict of its termination needs it.
struct Estimate {
  std::size_t entry;  // its entry of RESULT.json's methods
  std::string label;
  std::vector<double> params;
  Biases biases;
  std::shared_ptr<const std::vector<TargetTrajectory>> trajectories;
  std::shared_ptr<const Eigen::MatrixXd> information;  // the method's own J_b, where it has one
  std::shared_ptr<const SelectionPasses> selection_passes;  // its last model selection's passes
};

// An answer on a rank-deficient problem holds on the observable subspace only: each method's
// termination says so from the raw-plot bound at its own estimate (`first_obs` at the first's), so
// that it depends on that method's run alone, not on which methods ran before it.
void mark_rank_deficient(const Problem& P, const ModelSelection& selection, const std::vector<Estimate>& estimates,
                         const Observability& first_obs, nlohmann::json& mj) {
  for (const Estimate& e : estimates) {
    const Estimate& first = estimates.front();
    ModelSelection own = selection;
    own.reuse = e.selection_passes.get();
    const bool same = e.params == first.params && e.trajectories == first.trajectories;
    const bool full_rank =
        same ? first_obs.full_rank
             : selected_raw_plot_bound(P, e.biases, own, {}, e.trajectories.get(), e.information.get())
                   .information.full_rank;
    if (!full_rank) mj[e.entry]["termination"] = termination_name(Termination::kRankDeficient);
  }
}

// RESULT.json's observability: rank, condition, the unobservable and the weak directions in words.
nlohmann::json observability_json(const Observability& obs) {
  nlohmann::json un = nlohmann::json::array(), weak = nlohmann::json::array();
  for (const auto& d : obs.unobservable) un.push_back(d.words);
  for (const auto& d : obs.weak) weak.push_back({{"direction", d.words}, {"crlb_sigma", json_number(d.sigma)}});
  return {{"rank", obs.rank}, {"parameters", obs.num_parameters}, {"full_rank", obs.full_rank},
          {"condition", json_number(obs.condition)}, {"unobservable", un}, {"weak", weak}, {"summary", obs.summary()}};
}

// The head of RESULT.json: the files, the build, the convention, the data's size and parameters.
nlohmann::json result_head(const Problem& P, const SolveRequest& request, std::size_t num_plots) {
  nlohmann::json out;
  out["sensors_file"] = request.sensors_file;
  out["plots_file"] = request.plots_file;
  out["regbench"] = build_identity();
  out["convention"] = "bias: measured = true + bias; corrected = measured - bias (the paper's Delta = -bias)";
  out["dimension"] = P.dimension();
  out["plots"] = num_plots;
  nlohmann::json names = nlohmann::json::array();
  for (const auto& p : P.layout().parameters()) names.push_back(p.name);
  out["parameters"] = names;
  return out;
}

// One sensor: a degenerate problem, not an error. Registration estimates each sensor's biases from
// the other sensors' views of the same targets; a lone sensor has none, and what its biases do to
// its own tracks the unknown trajectories absorb. So the information of its free components is
// zero: the observability analysis of that zero matrix names each of them unobservable, the bound
// is null, and no method runs (each `failed`, ok false, its message saying why), rather than
// methods reporting start points or track-shape artefacts as estimates. With --window-shard there
// is no part to write: an InputError, since a merge could not use one.
SolveOutcome solve_single_sensor(Dataset dataset, const SolveRequest& request) {
  const std::size_t num_plots = dataset.plots.size();
  if (request.window_shard)
    throw InputError(request.sensors_file, 0, "sensors",
                     "one sensor: nothing is estimated, so there are no windows to solve in blocks "
                     "(solve without --window-shard for the RESULT.json that says so)");
  const Problem P(std::move(dataset), request.alignment, true);
  const std::string why = "one sensor ('" + excerpt(P.sensors().front().id) +
                          "'); its biases are relative to other sensors' views of the same targets, "
                          "and there are none, so nothing can be estimated (add a second sensor)";
  nlohmann::json out = result_head(P, request, num_plots);
  out["single_sensor"] = why;
  out["implausible_rows"] = implausible_json(request.implausible);
  nlohmann::json mj = nlohmann::json::array();
  for (const MethodSpec& m : request.methods) {
    MethodRun skipped;
    skipped.result.message = "not run: " + why;
    mj.push_back(method_json(P, m, skipped));
  }
  out["methods"] = mj;
  const int n = P.num_parameters();
  const Observability obs = analyse_information(Eigen::MatrixXd::Zero(n, n), P.layout(), P.sensors());
  out["observability"] = observability_json(obs);
  out["crlb"] = bound_json(P, obs, "no estimate (one sensor)", "none: one sensor gives no information on its biases");
  if (request.windows) out["windowed"] = {{"note", "not solved: one sensor (see single_sensor)"}};
  out["seconds"] = {{"read", request.read_seconds}};
  return {out, false};
}

// No component estimated (every sensor's estimate list empty, or only reference sensors): a
// degenerate problem too, not an error. There is nothing to solve for, so no method runs (each
// `failed`, its message saying why, exit status 1 as for one sensor) rather than each reporting
// `converged` on nothing; the bound and the model check are taken at the fixed biases (zero), so the
// check tests them. The words, or "" when some component is free.
std::string nothing_estimated_words(const Dataset& dataset) {
  for (const Sensor& s : dataset.sensors)
    for (BiasComponent c : kAllBiasComponents)
      if (s.is_free(c)) return "";
  return "no bias component is estimated (every sensor's estimate list is empty): there is nothing to "
         "solve for, so no method ran; the biases stay fixed at zero, and model_check tests them (list "
         "the components to estimate in SENSORS.json's estimate, or with import's --estimate)";
}

}  // namespace

void check_window_request(const SolveRequest& request) {
  if (request.windows) check_window_options(*request.windows);
  if (!request.windows && request.window_shard)
    throw InputError("", 0, "window_shard", "only with a window (the block of which windows?)");
  if (!request.windows && !request.window_parts.empty())
    throw InputError("", 0, "window_parts", "only with a window (the parts of which windows?)");
  if (request.window_shard && !request.window_parts.empty())
    throw InputError("", 0, "window_parts", "not with window_shard: a block is solved, parts are merged");
}

namespace {

// Wall seconds per phase, so that what a solve costs around its methods is in the output.
class PhaseClock {
 public:
  explicit PhaseClock(double read_seconds) { seconds_["read"] = read_seconds; }
  void done(const char* phase) {
    const auto now = std::chrono::steady_clock::now();
    seconds_[phase] = std::chrono::duration<double>(now - lap_).count();
    lap_ = now;
  }
  const nlohmann::json& seconds() const { return seconds_; }

 private:
  nlohmann::json seconds_;
  std::chrono::steady_clock::time_point lap_ = std::chrono::steady_clock::now();
};

// Every requested method on P, in order: their RESULT.json entries, and the estimates of those that
// succeeded. A method that refuses the input (too large for it, an option it cannot honour) is an
// input error of the solve: exit status 2, nothing written.
nlohmann::json run_methods(const Problem& P, const SolveRequest& request, std::vector<Estimate>& estimates,
                           const std::string& nothing_estimated) {
  nlohmann::json mj = nlohmann::json::array();
  for (const auto& m : request.methods) {
    if (!nothing_estimated.empty()) {
      MethodRun skipped;
      skipped.result.message = "not run: " + nothing_estimated;
      mj.push_back(method_json(P, m, skipped));
      continue;
    }
    // threads > 1 lets a method evaluate in parallel; methods promise the same result.
    const MethodRun run = run_method(P, m, request.max_evaluations, request.seed, request.threads);
    if (run.refused) std::rethrow_exception(run.refused);
    mj.push_back(method_json(P, m, run));
    if (run.ok)
      estimates.push_back({mj.size() - 1, m.id(), run.result.params, run.result.biases, run.result.trajectories,
                           run.result.information, run.result.selection_passes});
  }
  return mj;
}

// The bounds at `at` (the first estimate, else zero biases) into out: the raw plots with each
// target's trajectory as nuisance (raw_plot_bound.hpp), under the sparsest model the plots do not
// reject; beside it the knot rule's spline and the epoch model; the observability, and the methods'
// entries marked where the information is rank-deficient. Returns the bound's trajectories.
std::vector<TargetTrajectory> bounds_json(const Problem& P, const SolveRequest& request, const Biases& at,
                                          const std::string& crlb_at, const std::vector<Estimate>& estimates,
                                          nlohmann::json& mj, nlohmann::json& out) {
  const bool any_ok = !estimates.empty();
  ModelSelection selection;
  selection.threads = request.threads;
  if (any_ok) selection.reuse = estimates.front().selection_passes.get();
  RawPlotBound raw = any_ok ? selected_raw_plot_bound(P, at, selection, {}, estimates.front().trajectories.get(),
                                                      estimates.front().information.get())
                            : selected_raw_plot_bound(P, at, selection);
  const RawPlotBound spline = spline_raw_plot_bound(P, at, {}, 0.0, {}, request.threads, &raw.trajectories);
  const Observability& obs = raw.information;
  mark_rank_deficient(P, selection, estimates, obs, mj);
  out["methods"] = mj;
  out["observability"] = observability_json(obs);
  out["crlb"] = bound_json(P, obs, crlb_at, "raw plots, every plot once, trajectories as nuisance: " + raw.model);
  out["crlb_knot_rule_spline"] =
      bound_json(P, spline.information, crlb_at,
                 "raw plots under the knot rule's cubic B-spline (never below crlb when the motion is "
                 "CV): " + spline.model);
  if (P.alignment_built())
    out["epoch_crlb"] = bound_json(P, analyse_observability(P, at), crlb_at,
                                   "the epoch model (aligned epochs, a free target position per epoch, "
                                   "1/n_present weights): a pseudo-likelihood's figure, below the "
                                   "raw-plot bound on asynchronous scans; for comparison only");
  return std::move(raw.trajectories);
}

}  // namespace

SolveOutcome solve_recorded(Dataset dataset, const SolveRequest& request) {
  require_thread_count(request.threads, "threads");
  require_evaluation_budget(request.max_evaluations, "max_evaluations");
  require_distinct_methods(request.methods, "methods");
  const std::size_t num_plots = dataset.plots.size();
  PhaseClock clock(request.read_seconds);
  check_window_request(request);
  if (dataset.sensors.size() < 2) return solve_single_sensor(std::move(dataset), request);
  const std::string nothing_estimated = nothing_estimated_words(dataset);
  if (!nothing_estimated.empty() && request.window_shard)
    throw InputError(request.sensors_file, 0, "estimate",
                     "no component is estimated, so there are no windows to solve in blocks (solve "
                     "without --window-shard for the RESULT.json that says so)");
  if (request.window_shard) {
    const WindowedSolve windows(dataset, request, *request.windows);
    return {solve_window_part(windows, dataset, request, *request.window_shard), true};
  }
  nlohmann::json windowed;
  if (request.windows && !nothing_estimated.empty()) windowed = {{"note", "not solved: " + nothing_estimated}};
  if (request.windows && nothing_estimated.empty()) {
    windowed = solve_windows(dataset, request, *request.windows);
    clock.done("windows");
  }
  std::optional<Problem> problem;
  try {
    problem.emplace(std::move(dataset), request.alignment, raw_plots_only(request.methods));
  } catch (const InputError& e) {
    throw e.at(request.plots_file);
  }
  const Problem& P = *problem;
  const Biases zero(static_cast<std::size_t>(P.num_sensors()));
  clock.done("problem");

  nlohmann::json out = result_head(P, request, num_plots);
  if (!nothing_estimated.empty()) out["nothing_estimated"] = nothing_estimated;
  alignment_json(P, request, out);
  if (P.alignment_built()) out["residual_rms_before_m"] = json_number(residual_rms(P, zero));
  out["implausible_rows"] = implausible_json(request.implausible);
  if (P.alignment_built() && P.num_sensors() >= 2) out["pair_figures_before"] = figures_json(pair_figures(P, zero, 0, 1));
  clock.done("figures_before");

  std::vector<Estimate> estimates;  // of the methods that succeeded, in the order they ran
  nlohmann::json mj = run_methods(P, request, estimates, nothing_estimated);
  const bool any_ok = !estimates.empty();
  clock.done("methods");
  const Biases& at = any_ok ? estimates.front().biases : zero;
  const std::string crlb_at = any_ok ? "the estimate of " + estimates.front().label + " (the first method that succeeded)"
                              : nothing_estimated.empty() ? "zero biases (every method failed)"
                                                          : "the fixed biases, zero (nothing is estimated)";
  const std::vector<TargetTrajectory> trajectories = bounds_json(P, request, at, crlb_at, estimates, mj, out);
  if (!windowed.is_null()) out["windowed"] = windowed;
  clock.done("bounds");
  out["model_check"] = model_check_json(check_model(P, at, trajectories, request.threads), crlb_at);
  clock.done("model_check");
  out["seconds"] = clock.seconds();
  return {out, any_ok};
}

}  // namespace regbench::scenarios
