#include "regbench/scenarios/windowed.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "regbench/core/chi_square.hpp"
#include "regbench/core/covariance.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/scenarios/recorded.hpp"
#include "regbench/scenarios/solve.hpp"

namespace regbench::scenarios {

void check_window_options(const WindowOptions& o) {
  if (!(std::isfinite(o.window_s) && o.window_s > 0.0))
    throw InputError("", 0, "window", "must be a duration > 0 s, got " + format_number(o.window_s));
  if (o.window_s > 1e7) throw InputError("", 0, "window", "more than 1e7 s (116 days)");
  if (!(std::isfinite(o.overlap_s) && o.overlap_s >= 0.0))
    throw InputError("", 0, "overlap", "must be a duration >= 0 s, got " + format_number(o.overlap_s));
  if (!(o.overlap_s < o.window_s))
    throw InputError("", 0, "overlap", "must be shorter than the window (" + format_number(o.overlap_s) +
                                           " s >= window " + format_number(o.window_s) + " s)");
  if (!(o.false_alarm > 0.0 && o.false_alarm <= 0.5))
    throw InputError("", 0, "false_alarm", "must be in (0, 0.5], got " + format_number(o.false_alarm));
}

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// Per sensor id, per free component: values of a parameter vector (null where not finite).
nlohmann::json per_parameter(const BiasLayout& layout, const std::vector<Sensor>& sensors, const VectorXd& v) {
  nlohmann::json j = nlohmann::json::object();
  for (int k = 0; k < layout.size(); ++k) {
    const auto& p = layout.parameter(k);
    j[sensors[static_cast<std::size_t>(p.sensor)].id][std::string(component_field(p.component))] = num(v[k]);
  }
  return j;
}

// The median time between consecutive plots of one target by each sensor (its revisit), NaN
// for a sensor without two such plots.
std::vector<double> revisit_times(const Dataset& d) {
  std::map<std::pair<int, int>, std::vector<double>> times;
  for (const Plot& p : d.plots) times[{p.sensor, p.target}].push_back(p.time_s);
  std::vector<std::vector<double>> gaps(d.sensors.size());
  for (auto& [key, t] : times) {
    std::sort(t.begin(), t.end());
    for (std::size_t k = 1; k < t.size(); ++k)
      if (t[k] > t[k - 1]) gaps[static_cast<std::size_t>(key.first)].push_back(t[k] - t[k - 1]);
  }
  std::vector<double> out(d.sensors.size(), std::nan(""));
  for (std::size_t i = 0; i < gaps.size(); ++i) {
    if (gaps[i].empty()) continue;
    auto mid = gaps[i].begin() + static_cast<std::ptrdiff_t>(gaps[i].size() / 2);
    std::nth_element(gaps[i].begin(), mid, gaps[i].end());
    out[i] = *mid;
  }
  return out;
}

// A window shorter than two revisits of a sensor holds no track with two of its plots.
void check_window_length(const Dataset& d, const WindowOptions& o) {
  const std::vector<double> revisit = revisit_times(d);
  for (std::size_t i = 0; i < revisit.size(); ++i)
    if (std::isfinite(revisit[i]) && o.window_s < 2.0 * revisit[i])
      throw InputError("", 0, "window",
                       format_number(o.window_s) + " s is shorter than two revisits of sensor '" +
                           excerpt(d.sensors[i].id) + "' (its median time between plots of one target: " +
                           format_number(revisit[i]) + " s): no target could have two of its plots in a window");
}

struct Window {
  int index = 0;
  double begin_s = 0.0, end_s = 0.0;
  bool fused = false;  // one of the non-overlapping windows fusion and the tests use
};

// The windows of windowed.hpp over the plots' times.
std::vector<Window> split(const Dataset& d, const WindowOptions& o) {
  std::vector<Window> out;
  if (d.plots.empty()) return out;
  const auto [lo, hi] = std::minmax_element(d.plots.begin(), d.plots.end(),
                                            [](const Plot& a, const Plot& b) { return a.time_s < b.time_s; });
  const double step = o.step_s();
  const double t0 = std::floor(lo->time_s / step) * step;
  const auto every = static_cast<int>(std::ceil(o.window_s / step - 1e-12));
  for (int w = 0;; ++w) {
    Window win{w, t0 + w * step, t0 + w * step + o.window_s, w % every == 0};
    out.push_back(win);
    if (win.end_s > hi->time_s) break;
    if (out.size() > 1000000) throw InputError("", 0, "window", "more than a million windows");
  }
  return out;
}

// The plots of one window, and their reported velocities where the request has them.
struct WindowData {
  Dataset dataset;
  AlignmentOptions alignment;
  std::set<int> targets;
};

WindowData window_data(const Dataset& d, const SolveRequest& request, const Window& w) {
  WindowData out;
  Dataset& wd = out.dataset;
  wd.dimension = d.dimension;
  wd.frame = d.frame;
  wd.has_common_origin = d.has_common_origin;
  wd.common_origin = d.common_origin;
  wd.sensors = d.sensors;
  out.alignment = request.alignment;
  const auto& reported = request.alignment.short_track.reported;
  out.alignment.short_track.reported.clear();
  for (std::size_t k = 0; k < d.plots.size(); ++k) {
    const Plot& p = d.plots[k];
    if (!(p.time_s >= w.begin_s && p.time_s < w.end_s)) continue;
    wd.plots.push_back(p);
    out.targets.insert(p.target);
    if (!reported.empty()) out.alignment.short_track.reported.push_back(reported[k]);
  }
  return out;
}

// One method's answer in one window, as fusion needs it.
struct WindowEstimate {
  bool usable = false;
  std::string reason;  // why not, when not
  VectorXd params;
  MatrixXd information;  // J_w, zero on the parameters the window does not know
  int rank = 0;          // parameters it knows
};

// J_w from a covariance with unknown (NaN) parameters: the inverse of the known block.
WindowEstimate estimate_of(const MethodRun& run, int np) {
  WindowEstimate e;
  if (!run.ok) {
    e.reason = "the method failed: " + run.result.message;
    return e;
  }
  if (run.result.termination == Termination::kRankDeficient) {
    e.reason = "rank deficient: the window cannot determine every bias";
    return e;
  }
  if (!run.result.covariance || run.result.covariance->rows() != np) {
    e.reason = "the method gives no covariance";
    return e;
  }
  const MatrixXd& c = *run.result.covariance;
  std::vector<int> known;
  for (int k = 0; k < np; ++k)
    if (std::isfinite(c(k, k))) known.push_back(k);
  MatrixXd block(known.size(), known.size());
  for (std::size_t a = 0; a < known.size(); ++a)
    for (std::size_t b = 0; b < known.size(); ++b) block(a, b) = c(known[a], known[b]);
  Eigen::LLT<MatrixXd> llt(block);
  if (known.empty() || llt.info() != Eigen::Success) {
    e.reason = known.empty() ? "the covariance knows no parameter" : "the covariance is not positive definite";
    return e;
  }
  const MatrixXd inv = llt.solve(MatrixXd::Identity(block.rows(), block.cols()));
  e.information = MatrixXd::Zero(np, np);
  for (std::size_t a = 0; a < known.size(); ++a)
    for (std::size_t b = 0; b < known.size(); ++b) e.information(known[a], known[b]) = inv(a, b);
  e.params = Eigen::Map<const VectorXd>(run.result.params.data(), np);
  for (int k = 0; k < np; ++k)
    if (!std::isfinite(c(k, k))) e.params[k] = 0.0;  // carries no weight
  e.rank = static_cast<int>(known.size());
  e.usable = true;
  return e;
}

// The information fusion of estimates [first, last): Σ J, Σ J b, and the fused b̂, cov when Σ J is
// positive definite.
struct Fusion {
  MatrixXd information;
  VectorXd weighted;
  bool ok = false;
  VectorXd estimate;
  MatrixXd covariance;
};

Fusion fuse(const std::vector<const WindowEstimate*>& e, std::size_t first, std::size_t last, int np) {
  Fusion f;
  f.information = MatrixXd::Zero(np, np);
  f.weighted = VectorXd::Zero(np);
  for (std::size_t w = first; w < last; ++w) {
    f.information += e[w]->information;
    f.weighted += e[w]->information * e[w]->params;
  }
  Eigen::LLT<MatrixXd> llt(f.information);
  if (last <= first || llt.info() != Eigen::Success) return f;
  f.ok = true;
  f.estimate = llt.solve(f.weighted);
  f.covariance = llt.solve(MatrixXd::Identity(np, np));
  return f;
}

VectorXd sigmas(const MatrixXd& cov) { return cov.diagonal().cwiseMax(0.0).cwiseSqrt(); }

// The χ² of the windows against the fused estimate (windowed.hpp).
nlohmann::json consistency_json(const std::vector<const WindowEstimate*>& e, const Fusion& all, int np,
                                double alpha) {
  double chi2 = 0.0;
  int dof = -np;
  for (const WindowEstimate* w : e) {
    const VectorXd d = w->params - all.estimate;
    chi2 += d.dot(w->information * d);
    dof += w->rank;
  }
  if (dof <= 0)
    return {{"note", "no degrees of freedom: the fused windows hold no more information than one solve"}};
  const double p = chi_square_survival(chi2, dof);
  return {{"chi2", chi2}, {"dof", dof}, {"p_value", p}, {"false_alarm", alpha}, {"varying", p < alpha},
          {"note", "chi2 = sum_w (b_w - b)' J_w (b_w - b), dof = sum_w rank J_w - p; varying when p_value < false_alarm"}};
}

// The maximum two-segment likelihood ratio over the splits of the fused windows (windowed.hpp).
nlohmann::json change_point_json(const std::vector<const WindowEstimate*>& e, const std::vector<const Window*>& wins,
                                 const BiasLayout& layout, const std::vector<Sensor>& sensors, double alpha) {
  const int np = layout.size();
  double best = -1.0;
  std::size_t best_k = 0;
  VectorXd step, step_sigma;
  int tried = 0;
  nlohmann::json skipped = nlohmann::json::array();
  for (std::size_t k = 1; k < e.size(); ++k) {
    const Fusion left = fuse(e, 0, k, np), right = fuse(e, k, e.size(), np);
    if (!left.ok || !right.ok) {
      skipped.push_back(wins[k]->index);
      continue;
    }
    ++tried;
    const VectorXd d = right.estimate - left.estimate;
    const MatrixXd c = left.covariance + right.covariance;
    const double lr = d.dot(c.llt().solve(d));
    if (lr > best) best = lr, best_k = k, step = d, step_sigma = sigmas(c);
  }
  if (tried == 0)
    return {{"note", "no split of the fused windows leaves both sides with full information"}, {"skipped_splits", skipped}};
  const double threshold = chi_square_quantile(1.0 - alpha / tried, np);
  const Window& before = *wins[best_k - 1];
  const Window& after = *wins[best_k];
  return {{"statistic", best}, {"threshold", threshold}, {"false_alarm", alpha}, {"splits", tried},
          {"detected", best > threshold}, {"split_before_window", after.index}, {"split_time_s", after.begin_s},
          {"step_within_s", {before.begin_s, after.end_s}},
          {"step", per_parameter(layout, sensors, step)}, {"step_sigma", per_parameter(layout, sensors, step_sigma)},
          {"skipped_splits", skipped},
          {"note", "max over splits k of (b_R - b_L)' (J_L^-1 + J_R^-1)^-1 (b_R - b_L); threshold: the chi2_p quantile "
                   "at 1 - false_alarm / splits (Bonferroni: false-alarm rate <= false_alarm); a detected step lies "
                   "within step_within_s"}};
}

// One method's fusion and tests over the fused windows.
nlohmann::json combined_json(const MethodSpec& m, const std::vector<Window>& windows,
                             const std::vector<WindowEstimate>& estimates, const BiasLayout& layout,
                             const std::vector<Sensor>& sensors, double alpha) {
  const int np = layout.size();
  std::vector<const WindowEstimate*> used;
  std::vector<const Window*> used_windows;
  nlohmann::json fused = nlohmann::json::array(), excluded = nlohmann::json::array();
  for (std::size_t w = 0; w < windows.size(); ++w) {
    if (!windows[w].fused) continue;
    if (!estimates[w].usable) {
      excluded.push_back({{"window", windows[w].index}, {"reason", estimates[w].reason}});
      continue;
    }
    used.push_back(&estimates[w]);
    used_windows.push_back(&windows[w]);
    fused.push_back(windows[w].index);
  }
  nlohmann::json j = {{"method", m.id()}, {"windows_fused", fused}, {"windows_excluded", excluded}};
  const Fusion all = fuse(used, 0, used.size(), np);
  if (!all.ok) {
    j["note"] = "the fused windows do not determine every bias (their information is singular): no combined estimate";
    return j;
  }
  j["biases"] = per_parameter(layout, sensors, all.estimate);
  j["sigma"] = per_parameter(layout, sensors, sigmas(all.covariance));
  j["consistency"] = consistency_json(used, all, np, alpha);
  j["change_point"] = change_point_json(used, used_windows, layout, sensors, alpha);
  return j;
}

// One window's entry, and its estimates (per method) for the fusion.
nlohmann::json solve_window(const Dataset& d, const SolveRequest& request, const Window& w,
                            std::vector<std::vector<WindowEstimate>>& estimates) {
  WindowData data = window_data(d, request, w);
  nlohmann::json j = {{"index", w.index}, {"begin_s", w.begin_s}, {"end_s", w.end_s}, {"fused", w.fused},
                      {"plots", data.dataset.plots.size()}, {"targets", data.targets.size()}};
  const int np = BiasLayout(d.sensors).size();
  auto mark = [&](const std::string& status, const std::string& reason) {
    j["status"] = status;
    j["reason"] = reason;
    for (auto& per_method : estimates) per_method.push_back(WindowEstimate{false, status + ": " + reason, {}, {}, 0});
    return j;
  };
  if (data.dataset.plots.empty()) return mark("empty", "no plots in the window");
  std::optional<Problem> problem;
  try {
    problem.emplace(std::move(data.dataset), data.alignment, raw_plots_only(request.methods));
  } catch (const InputError& e) {
    return mark("unobservable", e.message());
  }
  nlohmann::json methods = nlohmann::json::array();
  for (std::size_t m = 0; m < request.methods.size(); ++m) {
    const MethodSpec& spec = request.methods[m];
    const MethodRun run = run_method(*problem, spec, request.max_evaluations, request.seed, request.threads);
    nlohmann::json r = {{"method", spec.id()}, {"ok", run.ok}, {"message", run.result.message},
                        {"termination", termination_name(run.ok ? run.result.termination : Termination::kFailed)}};
    if (run.refused) r["refused"] = true;  // the window's data, not the solve's input: reported here
    if (run.ok) {
      r["biases"] = biases_to_json(problem->sensors(), run.result.biases);
      if (run.result.covariance && run.result.covariance->rows() == np)
        r["sigma"] = per_parameter(problem->layout(), problem->sensors(),
                                   Eigen::Map<const VectorXd>(covariance_sigmas(*run.result.covariance).data(), np));
    }
    methods.push_back(r);
    estimates[m].push_back(estimate_of(run, np));
  }
  j["status"] = "solved";
  j["methods"] = methods;
  return j;
}

}  // namespace

nlohmann::json solve_windows(const Dataset& dataset, const SolveRequest& request, const WindowOptions& options) {
  check_window_options(options);
  check_window_length(dataset, options);
  const std::vector<Window> windows = split(dataset, options);
  const BiasLayout layout(dataset.sensors);
  std::vector<std::vector<WindowEstimate>> estimates(request.methods.size());
  nlohmann::json wj = nlohmann::json::array();
  for (const Window& w : windows) wj.push_back(solve_window(dataset, request, w, estimates));
  nlohmann::json combined = nlohmann::json::array();
  for (std::size_t m = 0; m < request.methods.size(); ++m)
    combined.push_back(combined_json(request.methods[m], windows, estimates[m], layout, dataset.sensors,
                                     options.false_alarm));
  const auto every = static_cast<int>(std::ceil(options.window_s / options.step_s() - 1e-12));
  return {{"window_s", options.window_s}, {"overlap_s", options.overlap_s}, {"false_alarm", options.false_alarm},
          {"fused_every", every},
          {"note", "windows [begin_s, end_s) of measured plot time; fusion and tests use the windows marked fused "
                   "(every fused_every-th: they do not overlap); see docs/models.md, windowed registration"},
          {"windows", wj}, {"combined", combined}};
}

}  // namespace regbench::scenarios
