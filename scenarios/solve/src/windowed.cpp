#include "regbench/scenarios/solve/windowed.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include "regbench/core/chi_square.hpp"
#include "regbench/core/covariance.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/solve/solve.hpp"
#include "regbench/scenarios/solve/window_parts.hpp"

namespace regbench::scenarios {

WindowOptions::Names command_line_window_names() {
  WindowOptions::Names n;
  n.window = "--window", n.overlap = "--overlap", n.false_alarm = "--false-alarm";
  n.methods = "--method", n.shard = "--window-shard";
  return n;
}

namespace {

// An InputError about the field `field` of the options, located where they came from.
InputError window_error(const WindowOptions& o, const std::string& field, const std::string& what) {
  return InputError(o.names.file, o.names.line, field, what);
}

}  // namespace

void check_window_options(const WindowOptions& o) {
  const WindowOptions::Names& n = o.names;
  if (!(std::isfinite(o.window_s) && o.window_s > 0.0))
    throw window_error(o, n.window, "must be a duration > 0 s, got " + format_number(o.window_s));
  if (o.window_s > 1e7) throw window_error(o, n.window, "more than 1e7 s (116 days)");
  if (!(std::isfinite(o.overlap_s) && o.overlap_s >= 0.0))
    throw window_error(o, n.overlap, "must be a duration >= 0 s, got " + format_number(o.overlap_s));
  if (!(o.overlap_s < o.window_s))
    throw window_error(o, n.overlap, "must be shorter than the window (" + format_number(o.overlap_s) +
                                         " s >= window " + format_number(o.window_s) + " s)");
  if (!(o.false_alarm > 0.0 && o.false_alarm <= 0.5))
    throw window_error(o, n.false_alarm, "must be in (0, 0.5], got " + format_number(o.false_alarm));
}

namespace {

// Six significant digits, for figures that are ratios ("20000", not "19999.999999975556").
std::string rounded(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

}  // namespace

void check_window_work(const WindowWork& work, const WindowOptions& o) {
  const double cost = work.plot_solves();
  if (!(cost > kMaxWindowWork)) return;
  const WindowOptions::Names& n = o.names;
  const double over = cost / kMaxWindowWork;
  std::string what = "the windows would take " + format_number(cost) + " plot-solves, more than the limit of " +
                     format_number(kMaxWindowWork) + " (" + std::to_string(work.windows) + " windows holding " +
                     format_number(work.plots) + " plots in all, each window also costing " +
                     format_number(kWindowFixedPlots) + " plots' worth, x " + std::to_string(work.methods) +
                     " method(s); docs/running.md). Make it " + format_number(std::ceil(over)) +
                     " times smaller: ";
  std::vector<std::string> ways;
  if (!n.overlap.empty() && o.overlap_s > 0.0)
    ways.push_back("a longer step (a smaller " + n.overlap + ": each plot lies in window / step = " +
                   rounded(o.window_s / o.step_s()) + " windows)");
  else
    ways.push_back("a longer " + n.window);
  if (work.methods > 1) ways.push_back("fewer " + n.methods);
  if (!n.shard.empty())
    ways.push_back(n.shard + " K/N with N >= " + format_number(std::ceil(over)) + " (each block its share)");
  for (std::size_t k = 0; k < ways.size(); ++k) what += (k == 0 ? "" : k + 1 == ways.size() ? " or " : ", ") + ways[k];
  throw window_error(o, n.window, what);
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
    if (out.size() > 1000000)
      throw window_error(o, o.names.window, "more than a million windows (window / step and the data's span)");
  }
  return out;
}

// The plots of one window, and their reported velocities where the request has them.
struct WindowData {
  Dataset dataset;
  AlignmentOptions alignment;
  std::set<int> targets;
};

// `plots`: the indices of the window's plots in d, in file order.
WindowData window_data(const Dataset& d, const SolveRequest& request, const std::vector<std::size_t>& plots) {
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
  wd.plots.reserve(plots.size());
  for (const std::size_t k : plots) {
    const Plot& p = d.plots[k];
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

// A number of a record, as json_number wrote it (the double itself reads back exactly from JSON
// text): a number, null, "inf" or "-inf"; anything else is refused.
double exact_value(const FieldReader& r) {
  const nlohmann::json& j = r.json();
  if (!(j.is_null() || j.is_number() || j == "inf" || j == "-inf"))
    r.fail("expected a number, null, \"inf\" or \"-inf\", got " + r.shown());
  return number_from_json(j);
}

// J_w from a covariance with unknown (NaN) parameters: the inverse of the known block.
WindowEstimate estimate_from(const MatrixXd& c, const VectorXd& params) {
  WindowEstimate e;
  const auto np = static_cast<int>(params.size());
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
  e.params = params;
  for (int k = 0; k < np; ++k)
    if (!std::isfinite(c(k, k))) e.params[k] = 0.0;  // carries no weight
  e.rank = static_cast<int>(known.size());
  e.usable = true;
  return e;
}

// One method's entry of a window record as fusion reads it (ok, termination, message, and the
// parameters with their covariance where the method gave one), checked field by field; the
// entry without "params" and "covariance" goes to RESULT.json.
WindowEstimate method_estimate(FieldReader r, const MethodSpec& spec, int np, nlohmann::json& entry) {
  if (r.at("method").as_string() != spec.id()) r.fail("expected method '" + excerpt(spec.id()) + "' here");
  const bool ok = r.at("ok").as_bool();
  const std::string message = r.at("message").as_string();
  const std::string termination = r.at("termination").as_string();
  if (auto refused = r.find("refused")) refused->as_bool();
  for (const char* key : {"biases", "sigma"})
    if (auto v = r.find(key); v && !v->is_object()) v->fail("expected an object");
  entry = r.json();
  WindowEstimate e;
  std::optional<FieldReader> params = r.find("params"), cov = r.find("covariance");
  if (params.has_value() != cov.has_value()) r.fail("params and covariance go together");
  if (params) {
    if (params->size() != static_cast<std::size_t>(np) || cov->size() != static_cast<std::size_t>(np))
      r.fail("params and covariance must have " + std::to_string(np) + " entries");
    entry.erase("params");
    entry.erase("covariance");
  }
  r.done();
  if (!ok) e.reason = "the method failed: " + message;
  else if (termination == termination_name(Termination::kRankDeficient))
    e.reason = "rank deficient: the window cannot determine every bias";
  else if (!params) e.reason = "the method gives no covariance";
  if (!e.reason.empty()) return e;
  VectorXd p(np);
  MatrixXd c(np, np);
  const std::vector<FieldReader> rows = cov->items(), values = params->items();
  for (int a = 0; a < np; ++a) {
    p[a] = exact_value(values[static_cast<std::size_t>(a)]);
    const std::vector<FieldReader> row = rows[static_cast<std::size_t>(a)].items();
    if (row.size() != static_cast<std::size_t>(np))
      rows[static_cast<std::size_t>(a)].fail("expected " + std::to_string(np) + " entries");
    for (int b = 0; b < np; ++b) c(a, b) = exact_value(row[static_cast<std::size_t>(b)]);
  }
  return estimate_from(c, p);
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
  // The fusion is the combination for constant biases. Where some move, a share of their movement
  // reaches the constant components through the windows' cross-information (which differs from
  // window to window), so those are no longer right within their σ (docs/models.md §10): say so.
  if (j["consistency"].value("varying", false))
    j["warning"] = "the windows disagree (varying): the combined biases assume constant ones, and where some "
                  "move, the others' combined values take a share of that movement and can lie many sigma off";
  return j;
}

// A window record as combine() reads it: the RESULT.json entry and each method's estimate.
struct WindowRecord {
  long index = 0;
  nlohmann::json entry;
  std::vector<WindowEstimate> estimates;  // per method of the request
};

// One method's entry of a window record: as RESULT.json shows it, and where the method gave a
// covariance of every parameter its "params" and "covariance" (written exactly) for the fusion.
nlohmann::json method_record(const Problem& problem, const MethodSpec& spec, const MethodRun& run) {
  const int np = problem.num_parameters();
  nlohmann::json r = {{"method", spec.id()}, {"ok", run.ok}, {"message", run.result.message},
                      {"termination", termination_name(run.ok ? run.result.termination : Termination::kFailed)}};
  if (run.refused) r["refused"] = true;  // the window's data, not the solve's input: reported here
  if (!run.ok) return r;
  r["biases"] = biases_to_json(problem.sensors(), run.result.biases);
  if (!run.result.covariance || run.result.covariance->rows() != np) return r;
  const MatrixXd& c = *run.result.covariance;
  r["sigma"] = per_parameter(problem.layout(), problem.sensors(),
                             Eigen::Map<const VectorXd>(covariance_sigmas(c).data(), np));
  if (static_cast<int>(run.result.params.size()) != np) return r;
  nlohmann::json params = nlohmann::json::array(), cov = nlohmann::json::array();
  for (int a = 0; a < np; ++a) {
    params.push_back(json_number(run.result.params[static_cast<std::size_t>(a)]));
    nlohmann::json row = nlohmann::json::array();
    for (int b = 0; b < np; ++b) row.push_back(json_number(c(a, b)));
    cov.push_back(row);
  }
  r["params"] = params;
  r["covariance"] = cov;
  return r;
}

}  // namespace

void check_window_length(const Dataset& d, const WindowOptions& o) {
  const std::vector<double> revisit = revisit_times(d);
  for (std::size_t i = 0; i < revisit.size(); ++i)
    if (std::isfinite(revisit[i]) && o.window_s < 2.0 * revisit[i])
      throw window_error(o, o.names.window,
                         format_number(o.window_s) + " s is shorter than two revisits of sensor '" +
                           excerpt(d.sensors[i].id) + "' (its median time between plots of one target: " +
                           format_number(revisit[i]) + " s): no target could have two of its plots in a window");
}

WindowShard parse_window_shard(const std::string& text, const std::string& field) {
  WindowShard s;
  parse_shard(text, s.index, s.count, field);
  if (s.count > kMaxWindowShards)
    throw InputError("", 0, field, "more than " + std::to_string(kMaxWindowShards) + " blocks");
  return s;
}

WindowedSolve::WindowedSolve(const Dataset& dataset, const SolveRequest& request, const WindowOptions& options)
    : dataset_(dataset), request_(request), options_(options), layout_(dataset.sensors) {
  check_window_options(options);
  check_window_length(dataset, options);
  windows_ = split(dataset, options);
  by_time_.resize(dataset.plots.size());
  for (std::size_t k = 0; k < by_time_.size(); ++k) by_time_[k] = k;
  std::stable_sort(by_time_.begin(), by_time_.end(),
                   [&](std::size_t a, std::size_t b) { return dataset.plots[a].time_s < dataset.plots[b].time_s; });
  times_.reserve(by_time_.size());
  for (const std::size_t k : by_time_) times_.push_back(dataset.plots[k].time_s);
}

std::pair<std::size_t, std::size_t> WindowedSolve::span(const Window& w) const {
  const auto first = std::lower_bound(times_.begin(), times_.end(), w.begin_s);
  const auto last = std::lower_bound(first, times_.end(), w.end_s);
  return {static_cast<std::size_t>(first - times_.begin()), static_cast<std::size_t>(last - times_.begin())};
}

WindowWork WindowedSolve::work(const std::vector<long>& windows) const {
  WindowWork out;
  out.methods = static_cast<long>(request_.methods.size());
  for (const long w : windows) {
    const auto [first, last] = span(windows_.at(static_cast<std::size_t>(w)));
    if (last == first) continue;  // an empty window is marked, not solved
    ++out.windows;
    out.plots += static_cast<double>(last - first);
  }
  return out;
}

std::vector<long> WindowedSolve::shard_windows(const WindowShard& shard) const {
  const long n = count();
  std::vector<long> out;
  for (long w = n * (shard.index - 1) / shard.count; w < n * shard.index / shard.count; ++w) out.push_back(w);
  return out;
}

// The record: the window's RESULT.json entry, its methods' entries as method_record writes them.
std::string WindowedSolve::solve(long index) const {
  const Window& w = windows_.at(static_cast<std::size_t>(index));
  const auto [first, last] = span(w);
  std::vector<std::size_t> plots(by_time_.begin() + static_cast<std::ptrdiff_t>(first),
                                 by_time_.begin() + static_cast<std::ptrdiff_t>(last));
  std::sort(plots.begin(), plots.end());  // file order, as the whole-span solve sees them
  WindowData data = window_data(dataset_, request_, plots);
  nlohmann::json j = {{"index", w.index}, {"begin_s", w.begin_s}, {"end_s", w.end_s}, {"fused", w.fused},
                      {"plots", data.dataset.plots.size()}, {"targets", data.targets.size()}};
  auto mark = [&](const std::string& status, const std::string& reason) {
    j["status"] = status;
    j["reason"] = reason;
    return j.dump();
  };
  if (data.dataset.plots.empty()) return mark("empty", "no plots in the window");
  std::optional<Problem> problem;
  try {
    problem.emplace(std::move(data.dataset), data.alignment, raw_plots_only(request_.methods));
  } catch (const InputError& e) {
    return mark("unobservable", e.message());
  }
  nlohmann::json methods = nlohmann::json::array();
  for (const MethodSpec& spec : request_.methods) {
    const MethodRun run = run_method(*problem, spec, request_.max_evaluations, request_.seed, request_.threads);
    methods.push_back(method_record(*problem, spec, run));
  }
  j["status"] = "solved";
  j["methods"] = methods;
  return j.dump();
}

namespace {

// A record read back, checked against this solve's windows and methods field by field.
WindowRecord read_record(FieldReader r, const std::vector<Window>& windows, const std::vector<MethodSpec>& methods,
                         int np) {
  WindowRecord out;
  FieldReader index = r.at("index");
  out.index = index.as_integer();
  if (out.index < 0 || out.index >= static_cast<long>(windows.size()))
    index.fail("no window " + std::to_string(out.index) + " in this solve (it has " +
               std::to_string(windows.size()) + ")");
  const Window& w = windows[static_cast<std::size_t>(out.index)];
  if (r.at("begin_s").as_number() != w.begin_s || r.at("end_s").as_number() != w.end_s ||
      r.at("fused").as_bool() != w.fused)
    r.fail("window " + std::to_string(w.index) + " is not this solve's (begin, end or fused differ)");
  for (const char* key : {"plots", "targets"})
    if (r.at(key).as_integer() < 0) r.at(key).fail("must be >= 0");
  const std::string status = r.at("status").as_string();
  out.entry = r.json();
  if (status != "solved") {
    if (status != "empty" && status != "unobservable") r.at("status").fail("expected solved, empty or unobservable");
    const std::string reason = status + ": " + r.at("reason").as_string();
    out.estimates.assign(methods.size(), WindowEstimate{false, reason, {}, {}, 0});
    r.done();
    return out;
  }
  FieldReader list = r.at("methods");
  const std::vector<FieldReader> items = list.items();
  if (items.size() != methods.size())
    list.fail("expected " + std::to_string(methods.size()) + " methods, as this solve requests");
  for (std::size_t m = 0; m < methods.size(); ++m)
    out.estimates.push_back(method_estimate(items[m], methods[m], np, out.entry["methods"][m]));
  r.done();
  return out;
}

}  // namespace

void WindowedSolve::check_record(FieldReader record) const {
  read_record(std::move(record), windows_, request_.methods, layout_.size());
}

nlohmann::json WindowedSolve::combine(const std::vector<std::string>& records) const {
  const int np = layout_.size();
  std::vector<std::optional<WindowRecord>> by_index(windows_.size());
  for (std::size_t k = 0; k < records.size(); ++k) {
    const JsonDocument doc = parse_json_document(records[k], "");
    WindowRecord rec = read_record(FieldReader(doc.value, "", "windows[" + std::to_string(k) + "]"), windows_,
                                   request_.methods, np);
    auto& slot = by_index[static_cast<std::size_t>(rec.index)];
    if (slot) throw InputError("", 0, "windows", "window " + std::to_string(rec.index) + " given twice");
    slot = std::move(rec);
  }
  nlohmann::json wj = nlohmann::json::array();
  std::vector<std::vector<WindowEstimate>> estimates(request_.methods.size());
  for (std::size_t w = 0; w < by_index.size(); ++w) {
    if (!by_index[w])
      throw InputError("", 0, "windows", "window " + std::to_string(w) + " missing: every window must be solved once");
    wj.push_back(by_index[w]->entry);
    for (std::size_t m = 0; m < estimates.size(); ++m) estimates[m].push_back(by_index[w]->estimates[m]);
  }
  nlohmann::json combined = nlohmann::json::array();
  for (std::size_t m = 0; m < request_.methods.size(); ++m)
    combined.push_back(combined_json(request_.methods[m], windows_, estimates[m], layout_, dataset_.sensors,
                                     options_.false_alarm));
  const auto every = static_cast<int>(std::ceil(options_.window_s / options_.step_s() - 1e-12));
  return {{"window_s", options_.window_s}, {"overlap_s", options_.overlap_s}, {"false_alarm", options_.false_alarm},
          {"fused_every", every},
          {"note", "windows [begin_s, end_s) of measured plot time; fusion and tests use the windows marked fused "
                   "(every fused_every-th: they do not overlap); see docs/models.md, windowed registration"},
          {"windows", wj}, {"combined", combined}};
}

const std::vector<std::string>& window_test_columns() {
  static const std::vector<std::string> c = {
      "window_chi2", "window_dof", "window_p_value", "window_varying", "window_change_statistic",
      "window_change_threshold", "window_change_detected", "window_change_time_s", "window_step_from_s",
      "window_step_to_s", "windows_fused"};
  return c;
}

namespace {

// A number of the windowed section, NaN when absent or null; booleans as 1 / 0.
double section_number(const nlohmann::json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || j.at(key).is_null()) return std::nan("");
  const nlohmann::json& v = j.at(key);
  return v.is_boolean() ? (v.get<bool>() ? 1.0 : 0.0) : v.get<double>();
}

}  // namespace

WindowTests window_tests(const Dataset& dataset, const MethodSpec& method, const AlignmentOptions& alignment,
                         const WindowOptions& options, long max_evaluations, std::uint64_t seed) {
  SolveRequest request;
  request.methods = {method};
  request.max_evaluations = max_evaluations;
  request.seed = seed;
  request.alignment = alignment;
  request.windows = options;
  WindowTests out;
  out.values.assign(window_test_columns().size(), std::nan(""));
  nlohmann::json combined;
  try {
    combined = solve_windows(dataset, request, options).at("combined").at(0);
  } catch (const InputError& e) {
    out.note = "windows: " + e.message();
    return out;
  }
  const nlohmann::json& chi = combined.value("consistency", nlohmann::json());
  const nlohmann::json& cp = combined.value("change_point", nlohmann::json());
  const nlohmann::json within = cp.is_object() ? cp.value("step_within_s", nlohmann::json()) : nlohmann::json();
  out.values = {section_number(chi, "chi2"), section_number(chi, "dof"), section_number(chi, "p_value"),
                section_number(chi, "varying"), section_number(cp, "statistic"), section_number(cp, "threshold"),
                section_number(cp, "detected"), section_number(cp, "split_time_s"),
                within.is_array() ? within.at(0).get<double>() : std::nan(""),
                within.is_array() ? within.at(1).get<double>() : std::nan(""),
                static_cast<double>(combined.at("windows_fused").size())};
  if (combined.contains("note")) out.note = "windows: " + combined.at("note").get<std::string>();
  return out;
}

nlohmann::json window_options_json(const WindowOptions& o) {
  return {{"window_s", o.window_s}, {"overlap_s", o.overlap_s}, {"false_alarm", o.false_alarm}};
}

WindowOptions parse_window_options(const nlohmann::json& j, const std::string& field) {
  if (!j.is_object())
    throw InputError("", 0, field, "must be an object {\"window_s\", \"overlap_s\", \"false_alarm\"}");
  WindowOptions o;
  o.names.window = field + ".window_s", o.names.overlap = field + ".overlap_s";
  o.names.false_alarm = field + ".false_alarm", o.names.shard = "";
  for (const auto& [key, value] : j.items()) {
    double* target = key == "window_s" ? &o.window_s : key == "overlap_s" ? &o.overlap_s
                     : key == "false_alarm" ? &o.false_alarm : nullptr;
    if (!target) throw InputError("", 0, field + "." + key, "unknown key (window_s, overlap_s, false_alarm)");
    if (!value.is_number()) throw InputError("", 0, field + "." + key, "must be a number");
    *target = value.get<double>();
  }
  if (!j.contains("window_s")) throw InputError("", 0, field + ".window_s", "missing");
  check_window_options(o);
  return o;
}

std::vector<std::string> solve_records(const WindowedSolve& solve, const std::vector<long>& windows,
                                       WindowExecutor* executor) {
  check_window_work(solve.work(windows), solve.options());
  std::vector<std::string> records;
  std::mutex mutex;
  auto sink = [&](const std::string& record) {
    std::lock_guard<std::mutex> lock(mutex);
    records.push_back(record);
  };
  auto one = [&](long w) { return solve.solve(w); };
  if (executor) {
    executor->execute(windows, one, sink);
  } else {
    for (long w : windows) sink(one(w));
  }
  return records;
}

nlohmann::json solve_windows(const Dataset& dataset, const SolveRequest& request, const WindowOptions& options) {
  const WindowedSolve solve(dataset, request, options);
  if (!request.window_parts.empty())
    return solve.combine(records_from_parts(request.window_parts, solve, dataset, request));
  std::vector<long> all(static_cast<std::size_t>(solve.count()));
  for (long w = 0; w < solve.count(); ++w) all[static_cast<std::size_t>(w)] = w;
  return solve.combine(solve_records(solve, all, request.window_executor));
}

}  // namespace regbench::scenarios
