#include "regbench/scenarios/experiment/drift_tracking.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "regbench/core/covariance.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/posterior_bound.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/truth_bound.hpp"
#include "regbench/scenarios/solve/windowed.hpp"

namespace regbench::scenarios {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The plots of `all` with measured time in [begin_s, end_s), the sensors and frame unchanged.
Dataset plots_between(const Dataset& all, double begin_s, double end_s) {
  Dataset d = all;
  d.plots.clear();
  for (const Plot& p : all.plots)
    if (p.time_s >= begin_s && p.time_s < end_s) d.plots.push_back(p);
  return d;
}

// Q's diagonal: the trial's realised drift rate q of each free parameter, squared.
std::vector<double> walk_rates(const Simulation& sim, const BiasLayout& layout) {
  std::vector<double> q(static_cast<std::size_t>(layout.size()), 0.0);
  for (int k = 0; k < layout.size(); ++k) {
    const auto& p = layout.parameter(k);
    if (static_cast<std::size_t>(p.sensor) < sim.bias_tracks.size())
      q[static_cast<std::size_t>(k)] =
          sim.bias_tracks[static_cast<std::size_t>(p.sensor)].component[static_cast<std::size_t>(p.component)].drift_rate;
  }
  return q;
}

// The method on `data` (a window, or everything so far): its error against `truth` and its σ.
TrackingEstimate estimate(const Dataset& data, const MethodSpec& method, const char* mode,
                          const std::vector<double>& truth, const AlignmentOptions& alignment,
                          const TrackingOptions& options, std::uint64_t seed) {
  TrackingEstimate e{method.id(), mode, std::vector<double>(truth.size(), kNaN), std::vector<double>(truth.size(), kNaN), ""};
  if (data.plots.empty()) {
    e.message = "no plots";
    return e;
  }
  std::optional<Problem> problem;
  try {
    problem.emplace(data, alignment);
  } catch (const InputError& err) {
    e.message = err.message();
    return e;
  }
  const MethodRun run = run_method(*problem, method, options.max_evaluations, seed);
  e.message = run.result.message;
  if (!run.ok || run.result.params.size() != truth.size()) return e;
  for (std::size_t k = 0; k < truth.size(); ++k) e.error[k] = run.result.params[k] - truth[k];
  if (run.result.covariance && static_cast<std::size_t>(run.result.covariance->rows()) == truth.size())
    e.sigma = covariance_sigmas(*run.result.covariance);
  return e;
}

// I_k: the raw-plot information of the window's plots under the simulated motion (zero when the
// window cannot be set up: no information).
Eigen::MatrixXd window_information(const Dataset& window, const Simulation& sim, int np) {
  if (window.plots.empty()) return Eigen::MatrixXd::Zero(np, np);
  try {
    const Problem problem(window, {}, true);  // the bound reads the raw plots only: no alignment
    return truth_raw_plot_bound(problem, sim).information.fisher;
  } catch (const InputError&) {
    return Eigen::MatrixXd::Zero(np, np);
  }
}

// √diag(I⁻¹) of one segment alone, NaN where I is singular: the recursion of one segment.
std::vector<double> sigmas_of_information(const Eigen::MatrixXd& information) {
  const auto np = information.rows();
  const Eigen::VectorXd s =
      random_walk_posterior_bound({{0.0, information}}, Eigen::MatrixXd::Zero(np, np), Eigen::MatrixXd::Zero(np, np))
          .sigma.at(0);
  return {s.data(), s.data() + s.size()};
}

}  // namespace

WindowOptions TrackingOptions::windows() const {
  WindowOptions o;
  o.window_s = window_s;
  o.names = window_names;
  o.names.overlap = "", o.names.shard = "";
  return o;
}

WindowWork tracking_work(const WindowedSolve& windows) {
  WindowWork out;
  double to_date = 0.0;
  for (long k = 0; k < windows.count(); ++k) {
    const WindowWork one = windows.work({k});
    out.methods = one.methods;
    to_date += one.plots;
    out.windows += 2;
    out.plots += one.plots + to_date;
  }
  return out;
}

TrialTracking track_trial(const ScenarioSpec& spec, std::uint64_t trial_seed, const std::vector<MethodSpec>& methods,
                          const TrackingOptions& options) {
  check_window_options(options.windows());
  const Simulation sim = simulate(spec, trial_seed, options.max_plots);
  const Dataset& all = sim.dataset;
  const BiasLayout layout(all.sensors);
  const int np = layout.size();
  TrialTracking out;
  for (int k = 0; k < np; ++k) out.parameters.push_back(layout.parameter(k).name);
  out.walk_rate = walk_rates(sim, layout);
  if (all.plots.empty()) return out;
  const auto [lo, hi] = std::minmax_element(all.plots.begin(), all.plots.end(),
                                            [](const Plot& a, const Plot& b) { return a.time_s < b.time_s; });
  const double w = options.window_s, t0 = std::floor(lo->time_s / w) * w;
  // A window reaching past the trial is judged where the trial ends: its plots say nothing of b(t)
  // after the scenario's duration (or a last plot stamped later by a clock offset).
  const double trial_end = std::max(spec.duration_s, hi->time_s);

  std::vector<RandomWalkSegment> segments;
  std::vector<double> begins;
  for (double begin = t0; begin <= hi->time_s; begin += w) {
    TrackingWindow win;
    win.end_s = std::min(begin + w, trial_end);
    begins.push_back(begin);
    const Dataset window = plots_between(all, begin, begin + w);
    win.plots = static_cast<long>(window.plots.size());
    Biases truth_now(all.sensors.size());
    for (std::size_t i = 0; i < all.sensors.size(); ++i) truth_now[i] = sim.bias_at(static_cast<int>(i), win.end_s);
    win.truth = layout.to_params(truth_now);
    segments.push_back({win.end_s, window_information(window, sim, np)});
    win.window_sigma = sigmas_of_information(segments.back().information);
    const Dataset so_far = plots_between(all, t0, begin + w);
    for (const MethodSpec& m : methods) {
      win.estimates.push_back(estimate(window, m, "window", win.truth, spec.alignment, options, trial_seed));
      win.estimates.push_back(estimate(so_far, m, "to_date", win.truth, spec.alignment, options, trial_seed));
    }
    out.windows.push_back(std::move(win));
  }
  Eigen::MatrixXd walk = Eigen::MatrixXd::Zero(np, np);
  for (int k = 0; k < np; ++k) walk(k, k) = out.walk_rate[static_cast<std::size_t>(k)] * out.walk_rate[static_cast<std::size_t>(k)];
  const Eigen::MatrixXd none = Eigen::MatrixXd::Zero(np, np);
  const PosteriorBound bound = random_walk_posterior_bound(segments, walk, none);
  // The same information spread evenly over each window: I_k / M at M times within it.
  std::vector<RandomWalkSegment> spread;
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const double length = segments[k].time_s - begins[k];
    for (int m = 0; m < kSpreadSegments; ++m)
      spread.push_back({begins[k] + (m + 1) * length / kSpreadSegments, segments[k].information / kSpreadSegments});
  }
  const PosteriorBound spread_bound = random_walk_posterior_bound(spread, walk, none);
  for (std::size_t k = 0; k < out.windows.size(); ++k) {
    out.windows[k].posterior_sigma.assign(bound.sigma[k].data(), bound.sigma[k].data() + np);
    const Eigen::VectorXd& s = spread_bound.sigma[(k + 1) * kSpreadSegments - 1];
    out.windows[k].spread_sigma.assign(s.data(), s.data() + np);
  }
  return out;
}

std::vector<std::string> tracking_columns(const std::vector<std::string>& parameters) {
  std::vector<std::string> c = {"grid_point", "trial", "window", "end_s", "plots", "method", "mode"};
  for (const std::string& p : parameters)
    for (const char* pre : {"truth_", "walk_rate_", "err_", "sd_", "posterior_crlb_", "spread_crlb_", "window_crlb_"})
      c.push_back(pre + p);
  c.push_back("message");
  return c;
}

std::string tracking_rows(long grid_point, long trial, const TrialTracking& t) {
  std::string out;
  for (std::size_t w = 0; w < t.windows.size(); ++w) {
    const TrackingWindow& win = t.windows[w];
    for (const TrackingEstimate& e : win.estimates) {
      std::vector<std::string> row = {cell(grid_point), cell(trial), cell(static_cast<long>(w)), cell(win.end_s), cell(win.plots),
                                      e.method, e.mode};
      for (std::size_t k = 0; k < t.parameters.size(); ++k)
        for (double v : {win.truth[k], t.walk_rate[k], e.error[k], e.sigma[k], win.posterior_sigma[k],
                         win.spread_sigma[k], win.window_sigma[k]})
          row.push_back(cell(v));
      std::string msg = e.message;
      std::replace(msg.begin(), msg.end(), '\n', ' ');
      row.push_back(msg);
      out += csv_line(row);
    }
  }
  return out;
}

}  // namespace regbench::scenarios
