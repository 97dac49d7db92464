#include "regbench/scenarios/experiment/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/method.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/trial_columns.hpp"

namespace regbench::scenarios {

namespace {

// The unit of a parameter named "<sensor>.<component>" (trials.csv's names).
std::string unit_of_parameter(const std::string& name) {
  const std::string c = name.substr(name.rfind('.') + 1);
  for (BiasComponent k : kAllBiasComponents)
    if (component_name(k) == c) {
      const std::string_view u = component_unit(k);
      return u.empty() ? std::string("1") : std::string(u);
    }
  return "?";
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();


std::vector<double> finite(const std::vector<double>& v) {
  std::vector<double> out;
  for (double x : v)
    if (std::isfinite(x)) out.push_back(x);
  return out;
}

double mean(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

std::string fmt(double v, int digits = 4) {
  if (std::isnan(v)) return "–";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const double a = std::fabs(v);
  if (a != 0.0 && (a < 1e-3 || a >= 1e6))
    std::snprintf(buf, sizeof buf, "%.*e", digits - 1, v);
  else
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace

// ---- statistics ---------------------------------------------------------------------------------

double rms(const std::vector<double>& v) {
  if (v.empty()) return kNaN;
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / static_cast<double>(v.size()));
}

Interval bootstrap_rms_interval(const std::vector<double>& values, std::uint64_t seed, int resamples,
                                double alpha) {
  Interval iv{kNaN, kNaN};
  if (values.empty() || resamples < 1) return iv;
  Rng rng(seed);
  const auto n = static_cast<std::uint64_t>(values.size());
  std::vector<double> stats;
  stats.reserve(static_cast<std::size_t>(resamples));
  for (int b = 0; b < resamples; ++b) {
    double s = 0.0;
    for (std::uint64_t i = 0; i < n; ++i) {
      // Index uniform in [0, n) from 53 random bits (portable: raw engine output only).
      const auto k = static_cast<std::size_t>(uniform01(rng) * static_cast<double>(n));
      const double x = values[std::min<std::size_t>(k, values.size() - 1)];
      s += x * x;
    }
    stats.push_back(std::sqrt(s / static_cast<double>(n)));
  }
  iv.lo = quantile(stats, alpha / 2);
  iv.hi = quantile(stats, 1 - alpha / 2);
  return iv;
}

Interval wilson_interval(long k, long n) {
  if (n <= 0) return {kNaN, kNaN};
  const double z = 1.959963984540054;  // the standard normal's 97.5 % quantile
  const double nn = static_cast<double>(n), p = static_cast<double>(k) / nn, z2 = z * z;
  const double centre = (p + z2 / (2 * nn)) / (1 + z2 / nn);
  const double half = z * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn)) / (1 + z2 / nn);
  // Exactly 0 at k = 0 and 1 at k = n (the formula's, up to rounding).
  return {k == 0 ? 0.0 : centre - half, k == n ? 1.0 : centre + half};
}

SignedRankTest wilcoxon_signed_rank(const std::vector<double>& differences) {
  SignedRankTest t;
  std::vector<double> d;
  for (double x : differences) {
    if (!std::isfinite(x)) continue;
    if (x == 0.0) {
      ++t.zeros;
      continue;
    }
    d.push_back(x);
  }
  t.n = static_cast<int>(d.size());
  if (t.n == 0) return t;
  std::vector<std::size_t> order(d.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return std::fabs(d[a]) < std::fabs(d[b]); });
  // Doubled average ranks (integers), with the tie groups for the variance correction.
  std::vector<long> rank2(d.size());
  double tie_term = 0.0;
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i;
    while (j + 1 < order.size() && std::fabs(d[order[j + 1]]) == std::fabs(d[order[i]])) ++j;
    const long r2 = static_cast<long>(i + 1 + j + 1);  // 2 × average of ranks i+1 … j+1
    for (std::size_t k = i; k <= j; ++k) rank2[order[k]] = r2;
    const double tsize = static_cast<double>(j - i + 1);
    tie_term += tsize * tsize * tsize - tsize;
    i = j + 1;
  }
  long w2 = 0, total2 = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    total2 += rank2[i];
    if (d[i] > 0) w2 += rank2[i];
  }
  t.w_plus = static_cast<double>(w2) / 2.0;
  const double n = t.n;
  if (t.n <= 50) {
    // Exact: distribution of the doubled positive-rank sum over the 2^n sign patterns.
    std::vector<double> count(static_cast<std::size_t>(total2 + 1), 0.0);
    count[0] = 1.0;
    long reach = 0;
    for (long r : rank2) {
      for (long s = reach; s >= 0; --s)
        if (count[static_cast<std::size_t>(s)] != 0.0) count[static_cast<std::size_t>(s + r)] += count[static_cast<std::size_t>(s)];
      reach += r;
    }
    const double all = std::ldexp(1.0, t.n);
    double lower = 0.0, upper = 0.0;
    for (long s = 0; s <= total2; ++s) {
      if (s <= w2) lower += count[static_cast<std::size_t>(s)];
      if (s >= w2) upper += count[static_cast<std::size_t>(s)];
    }
    t.p_value = std::min(1.0, 2.0 * std::min(lower, upper) / all);
    t.exact = true;
  } else {
    const double mu = n * (n + 1) / 4.0;
    const double var = n * (n + 1) * (2 * n + 1) / 24.0 - tie_term / 48.0;
    if (var <= 0) return t;
    double diff = t.w_plus - mu;
    diff = diff > 0 ? std::max(0.0, diff - 0.5) : std::min(0.0, diff + 0.5);
    const double z = diff / std::sqrt(var);
    t.p_value = std::min(1.0, std::erfc(std::fabs(z) / std::sqrt(2.0)));
  }
  return t;
}

// ---- summary ------------------------------------------------------------------------------------

namespace {

// Checkpoints of the anytime curve: 1, 2, 5, 10, 20, 50, … evaluations.
const std::vector<long>& standard_checkpoints() {
  static const std::vector<long> c = [] {
    std::vector<long> v;
    for (long decade = 1; decade <= 1000000000000000000L / 5; decade *= 10)
      for (long s : {1L, 2L, 5L}) v.push_back(s * decade);
    return v;
  }();
  return c;
}

// One trial's best-so-far curve, built as its trace rows stream by (in order of evaluations):
// at[k] is the error of the last point with evaluations ≤ standard_checkpoints()[k], recorded once
// a later point passes that checkpoint; beyond the trial's last point the value is `last`.
struct TrialCurve {
  std::vector<double> at;
  double last = kNaN;
  long max_evaluations = 0;

  void add(long evaluations, double error) {
    const auto& c = standard_checkpoints();
    while (at.size() < c.size() && c[at.size()] < evaluations) at.push_back(last);
    last = error;
    max_evaluations = evaluations;
  }
  // The value at `checkpoint`, the k-th of standard_checkpoints() unless it lies at or beyond the
  // trial's last point (the curve's final checkpoint is the largest evaluation count of any trial).
  double value(long checkpoint, std::size_t k) const {
    return checkpoint >= max_evaluations ? last : at[k];
  }
};

// Σx² and the count of the finite values of a column, summed in row order.
struct SumOfSquares {
  double sum = 0.0;
  long n = 0;
  void add(double x) {
    if (!std::isfinite(x)) return;
    sum += x * x;
    ++n;
  }
  double rms() const { return n == 0 ? kNaN : std::sqrt(sum / static_cast<double>(n)); }
};

// The window tests' verdicts of one (grid point, method) over its trials (trials.csv's window_*
// columns; a trial whose test had no answer, NaN, is not counted for that test).
struct WindowAlarms {
  long chi2_trials = 0, chi2_alarms = 0, change_trials = 0, change_alarms = 0;
  std::map<double, long> change_alarms_at;  // detected split time → trials
  std::vector<double> fused;                // windows fused per trial

  void add(double varying, double detected, double split_time_s, double windows_fused) {
    if (std::isfinite(varying)) {
      ++chi2_trials;
      chi2_alarms += varying != 0.0 ? 1 : 0;
    }
    if (std::isfinite(detected)) {
      ++change_trials;
      if (detected != 0.0) {
        ++change_alarms;
        if (std::isfinite(split_time_s)) ++change_alarms_at[split_time_s];
      }
    }
    if (std::isfinite(windows_fused)) fused.push_back(windows_fused);
  }
};

// summary.json's "window_tests" of one method: the measured rates with their intervals.
nlohmann::json window_alarm_rates(const WindowAlarms& w) {
  auto rate = [](long k, long n) { return n == 0 ? nlohmann::json(nullptr) : json_number(static_cast<double>(k) / static_cast<double>(n)); };
  auto interval = [](long k, long n) {
    const Interval ci = wilson_interval(k, n);
    return nlohmann::json::array({json_number(ci.lo), json_number(ci.hi)});
  };
  nlohmann::json at = nlohmann::json::array();
  for (const auto& [time, k] : w.change_alarms_at)
    at.push_back({{"split_time_s", time}, {"alarms", k}, {"rate", rate(k, w.change_trials)}});
  return {{"chi2", {{"trials", w.chi2_trials}, {"alarms", w.chi2_alarms}, {"rate", rate(w.chi2_alarms, w.chi2_trials)},
                    {"rate_ci95", interval(w.chi2_alarms, w.chi2_trials)}}},
          {"change_point", {{"trials", w.change_trials}, {"alarms", w.change_alarms},
                            {"rate", rate(w.change_alarms, w.change_trials)},
                            {"rate_ci95", interval(w.change_alarms, w.change_trials)},
                            {"by_split_time", at}}},
          {"windows_fused_median", json_number(median(w.fused))}};
}

// What the summary keeps of one (grid point, method): counts, running sums where a mean of squares
// is all a statistic needs, and for each trial whose method did not throw the cells that medians,
// bootstrap intervals and the paired test need as samples: (2P + 15) doubles per trial, against the
// ~1 KB of its CSV row.
struct MethodSamples {
  long rows = 0, errors = 0;
  std::map<std::string, long> terminations;  // by name; errors are `failed`
  bool any_deficient = false;
  std::vector<long> trial;
  std::vector<std::vector<double>> columns;  // [sample column][ok row]
  std::vector<SumOfSquares> crlb, epoch_crlb, observable_error;  // per parameter
  std::map<long, TrialCurve> curves;                  // by trial, from trace.csv
  WindowAlarms windows;

  // Sized for `samples` columns and `params` parameters (once, before the first row).
  void prepare(std::size_t samples, std::size_t params, std::size_t trials_per_point) {
    if (!columns.empty()) return;
    columns.resize(samples);
    for (auto& c : columns) c.reserve(trials_per_point);
    trial.reserve(trials_per_point);
    crlb.resize(params);
    epoch_crlb.resize(params);
    observable_error.resize(params);
  }
};

// The search half-width of parameter p recorded with the grid point's observability (+inf if absent).
double half_width(const nlohmann::json& observability, const std::string& p) {
  if (!observability.is_object() || !observability.contains("search_half_width")) return INFINITY;
  const auto& h = observability.at("search_half_width");
  return h.contains(p) ? h.at(p).get<double>() : INFINITY;
}

// What the summary takes from run.json, and the trials.csv columns it keeps per trial
// (MethodSamples::columns, in `samples` order): err_ and sd_ of each parameter, the normalised
// errors, residuals, timing and evaluations, the pair figures.
struct SummaryLayout {
  std::vector<std::string> labels, params;
  std::string reference;
  bool has_reference = false;
  std::vector<std::string> samples;
  std::map<std::string, std::size_t> sample_index;

  explicit SummaryLayout(const nlohmann::json& run) {
    for (const auto& m : run.at("methods")) labels.push_back(m.at("label").get<std::string>());
    params = run.at("parameters").get<std::vector<std::string>>();
    reference = run.value("reference_method", std::string(kReferenceMethod));
    has_reference = std::find(labels.begin(), labels.end(), reference) != labels.end();
    for (const auto& p : params)
      for (const char* pre : {columns::kErr, columns::kSd}) samples.push_back(pre + p);
    for (const char* c : {columns::kNormError, columns::kObsNormError, columns::kResidualRmsBefore,
                          columns::kResidualRmsAfter, columns::kResidualRmsTruth, columns::kWallS,
                          columns::kEvaluations})
      samples.push_back(c);
    for (const char* stage : columns::kPairStages)
      for (const char* f : columns::kPairFigures) samples.push_back(std::string(stage) + "_" + f);
    for (std::size_t k = 0; k < samples.size(); ++k) sample_index[samples[k]] = k;
  }
  const std::vector<double>& column(const MethodSamples& g, const std::string& name) const {
    return g.columns[sample_index.at(name)];
  }
};

using SampleGroups = std::map<std::pair<long, std::string>, MethodSamples>;  // by (grid point, method)

// Stage 1: trials.csv into the groups, row by row; returns whether the run has window tests.
bool read_trials(const std::string& trials_csv, const nlohmann::json& run, const SummaryLayout& layout,
                 SampleGroups& groups) {
  CsvReader in(trials_csv);
  const int cg = in.require_column(columns::kGridPoint), ct = in.require_column(columns::kTrial),
            cm = in.require_column(columns::kMethod), cs = in.require_column(columns::kStatus),
            cc = in.require_column(columns::kTermination), cf = in.require_column(columns::kFullRank);
  std::vector<int> sample_cols, crlb_cols, epoch_crlb_cols, observable_cols;
  for (const auto& n : layout.samples) sample_cols.push_back(in.require_column(n));
  for (const auto& p : layout.params) {
    crlb_cols.push_back(in.require_column(columns::kCrlbSigma + p));
    epoch_crlb_cols.push_back(in.column(columns::kEpochCrlbSigma + p));  // absent in older runs
    observable_cols.push_back(in.require_column(columns::kObsErr + p));
  }
  // The window tests' columns, in runs with windows (window_test_columns, windowed.hpp).
  const int cw_varying = in.column("window_varying"), cw_detected = in.column("window_change_detected"),
            cw_time = in.column("window_change_time_s"), cw_fused = in.column("windows_fused");
  const bool windowed = cw_varying >= 0 && cw_detected >= 0 && cw_time >= 0 && cw_fused >= 0;
  const auto trials_per_point = static_cast<std::size_t>(std::max(0, run.at("trials").get<int>()));
  std::vector<std::string> row;
  while (in.next(row)) {
    MethodSamples& g = groups[{parse_long_cell(row[cg]), row[cm]}];
    if (windowed)  // the windows are solved whether or not the whole-span solve threw
      g.windows.add(parse_double_cell(row[cw_varying]), parse_double_cell(row[cw_detected]),
                    parse_double_cell(row[cw_time]), parse_double_cell(row[cw_fused]));
    g.prepare(layout.samples.size(), layout.params.size(), trials_per_point);
    ++g.rows;
    ++g.terminations[row[cs] == "ok" ? row[cc] : std::string("failed")];
    if (row[cs] != "ok") {
      ++g.errors;
      continue;
    }
    if (parse_double_cell(row[cf]) == 0.0) g.any_deficient = true;
    g.trial.push_back(parse_long_cell(row[ct]));
    for (std::size_t k = 0; k < sample_cols.size(); ++k)
      g.columns[k].push_back(parse_double_cell(row[sample_cols[k]]));
    for (std::size_t k = 0; k < layout.params.size(); ++k) {
      g.crlb[k].add(parse_double_cell(row[crlb_cols[k]]));
      if (epoch_crlb_cols[k] >= 0) g.epoch_crlb[k].add(parse_double_cell(row[epoch_crlb_cols[k]]));
      g.observable_error[k].add(parse_double_cell(row[observable_cols[k]]));
    }
  }
  return windowed;
}

// Stage 2: trace.csv into each trial's anytime curve.
void read_traces(const std::string& trace_csv, SampleGroups& groups) {
  CsvReader in(trace_csv);
  const int cg = in.require_column(columns::kGridPoint), ct = in.require_column(columns::kTrial),
            cm = in.require_column(columns::kMethod), ce = in.require_column(columns::kEvaluations),
            cn = in.require_column(columns::kObsNormError);
  std::vector<std::string> row;
  while (in.next(row)) {
    TrialCurve& c = groups[{parse_long_cell(row[cg]), row[cm]}].curves[parse_long_cell(row[ct])];
    const long e = parse_long_cell(row[ce]);
    if (e < c.max_evaluations)
      throw InputError(trace_csv, in.record_line(), "evaluations",
                       "the trace of a trial must be in order of evaluations");
    c.add(e, parse_double_cell(row[cn]));
  }
}

// Stage 3: the summary's head: the run's identity and the notes that say what every figure is.
nlohmann::json summary_head(const nlohmann::json& run, const SummaryLayout& layout, bool windowed) {
  nlohmann::json out;
  out["scenario"] = run.at("scenario").value("name", std::string());
  out["scenario_source"] = run.value("scenario_source", std::string());
  out["trials"] = run.at("trials");
  out["seed"] = run.at("seed");
  out["max_evaluations"] = run.at("max_evaluations");
  out["methods"] = layout.labels;
  out["parameters"] = layout.params;
  out["reference_method"] = layout.has_reference ? nlohmann::json(layout.reference) : nlohmann::json(nullptr);
  out["notes"] = {
      "RMSE over trials whose method did not throw; CI: 95 % percentile bootstrap (2000 resamples, "
      "fixed seed)",
      "crlb_sigma: sqrt of the mean over trials of the CRLB variance at the true biases, the "
      "raw-plot bound: every raw plot once, each target's simulated motion as nuisance (CV "
      "parameters for straight targets in a flat frame, else a cubic B-spline following the truth; "
      "observability.bound_model says which); efficiency = RMSE / crlb_sigma, null where the bound "
      "exceeds the search half-width",
      "epoch_crlb_sigma: the same mean of the epoch model's figure (aligned epochs, one free target "
      "position per epoch, 1/n_present weights): a pseudo-likelihood's, below the raw-plot bound on "
      "asynchronous scans, shown for comparison only",
      "seconds_per_evaluation: median over trials of wall_s / evaluations (what one objective "
      "evaluation costs this method; methods evaluate different objectives)",
      "anytime: the error of the method's incumbent (its best point by its own objective, what it "
      "returns if stopped) at log-spaced evaluation counts; no running minimum of the error",
      "failure_rate: fraction of trials whose termination is failed (no usable answer); termination: count of each of converged, budget, stalled, rank_deficient, failed",
      "paired comparison on obs_norm_error (per-trial total normalised error on the observable "
      "subspace; scale = CRLB sigma, else the sensor's measurement sigma): win_rate = fraction of "
      "trials where the method's error is below the reference's (ties 1/2), Wilcoxon signed-rank "
      "two-sided p-value (exact for n <= 50)",
      "pair figures: the paper's Eq. 19-20 for sensors 0 and 1 about sensor 0's site; "
      "range_mean_m / azimuth_mean_deg are signed means, *_rms the RMS"};
  if (windowed)
    out["notes"].push_back(
        "window_tests: per method the fraction of trials whose chi-square test flags varying biases and "
        "whose change-point test detects a step (the false-alarm rate on constant biases, the power on "
        "varying ones), with a 95 % Wilson interval; by_split_time: the trials detecting the step at each "
        "window boundary");
  return out;
}

// One method's counts: trials, errors, each termination, the failure rate.
void add_counts(const MethodSamples& group, nlohmann::json& m) {
  m["trials"] = group.rows;
  m["errors"] = group.errors;
  nlohmann::json terms = nlohmann::json::object();
  for (const char* t : {"converged", "budget", "stalled", "rank_deficient", "failed"}) {
    const auto it = group.terminations.find(t);
    terms[t] = it == group.terminations.end() ? 0L : it->second;
  }
  m["termination"] = terms;
  // Failure = no usable answer (termination `failed`); the other four are reported above.
  m["failure_rate"] = group.rows == 0 ? nlohmann::json(nullptr)
                                      : nlohmann::json(static_cast<double>(group.errors) /
                                                       static_cast<double>(group.rows));
}

// Per parameter: RMSE with its bootstrap interval, mean error, the bounds, efficiency, the
// observable RMSE on rank-deficient trials, the method's own σ.
nlohmann::json parameter_figures(const MethodSamples& group, const SummaryLayout& layout, long g,
                                 const std::string& label, const nlohmann::json& observability) {
  nlohmann::json pj = nlohmann::json::array();
  for (std::size_t pk = 0; pk < layout.params.size(); ++pk) {
    const std::string& p = layout.params[pk];
    const auto err = finite(layout.column(group, columns::kErr + p));
    const auto sd = finite(layout.column(group, columns::kSd + p));
    nlohmann::json e;
    e["parameter"] = p;
    e["n"] = err.size();
    const double rmse = rms(err);
    e["rmse"] = json_number(rmse);
    const Interval ci = bootstrap_rms_interval(
        err, derive_seed(0xB0075712A9ULL, static_cast<std::uint64_t>(g), fnv1a(label + "|" + p)));
    e["rmse_ci95"] = {json_number(ci.lo), json_number(ci.hi)};
    e["mean_error"] = json_number(mean(err));
    const double crlb_sigma = group.crlb[pk].rms();
    e["crlb_sigma"] = json_number(crlb_sigma);
    e["epoch_crlb_sigma"] = json_number(group.epoch_crlb[pk].rms());
    // A bound wider than the search interval says nothing about an estimate held inside it.
    const double half = half_width(observability, p);
    if (crlb_sigma > half) {
      e["efficiency"] = nullptr;
      e["efficiency_note"] = "the bound exceeds the search half-width (" + std::to_string(half) +
                             "): no efficiency figure";
    } else {
      e["efficiency"] = json_number(rmse / crlb_sigma);
    }
    if (group.any_deficient) e["observable_rmse"] = json_number(group.observable_error[pk].rms());
    e["method_sigma_median"] = json_number(median(sd));
    pj.push_back(e);
  }
  return pj;
}

// The medians over trials: normalised errors, residuals, the pair figures (signed and absolute).
void add_medians(const MethodSamples& group, const SummaryLayout& layout, nlohmann::json& m) {
  auto column_median = [&](const char* c) { return json_number(median(finite(layout.column(group, c)))); };
  m["norm_error_median"] = column_median(columns::kNormError);
  m["obs_norm_error_median"] = column_median(columns::kObsNormError);
  m["residual_rms_m"] = {{"before", column_median(columns::kResidualRmsBefore)},
                         {"after", column_median(columns::kResidualRmsAfter)},
                         {"truth", column_median(columns::kResidualRmsTruth)}};
  nlohmann::json pf;
  for (const char* stage : columns::kPairStages) {
    nlohmann::json s, a;
    for (const char* f : columns::kPairFigures) {
      const auto v = finite(layout.column(group, std::string(stage) + "_" + f));
      std::vector<double> absv;
      for (double x : v) absv.push_back(std::fabs(x));
      s[f] = json_number(median(v));
      a[f] = json_number(median(absv));
    }
    pf[stage] = s;
    pf[std::string(stage) + "_abs"] = a;
  }
  m["pair_figures_median"] = pf;
}

// Wall time, the cost of one evaluation and the evaluations used.
void add_costs(const MethodSamples& group, const SummaryLayout& layout, nlohmann::json& m) {
  const auto& wall_s = layout.column(group, columns::kWallS);
  const auto& evaluations = layout.column(group, columns::kEvaluations);
  const auto wall = finite(wall_s);
  m["runtime_s"] = {{"median", json_number(median(wall))}, {"q1", json_number(quantile(wall, 0.25))},
                    {"q3", json_number(quantile(wall, 0.75))}};
  const auto evals = finite(evaluations);
  // What one evaluation costs: methods evaluate different objectives (a raw-plot likelihood,
  // the paper's epoch objective, a filter step), so a budget in evaluations is not one in time.
  std::vector<double> per_evaluation;
  for (std::size_t i = 0; i < wall_s.size(); ++i) {
    const double w = wall_s[i], e = evaluations[i];
    if (std::isfinite(w) && e > 0) per_evaluation.push_back(w / e);
  }
  m["seconds_per_evaluation"] = json_number(median(per_evaluation));
  m["evaluations"] = {{"median", json_number(median(evals))},
                      {"max", evals.empty() ? nlohmann::json(nullptr)
                                            : nlohmann::json(*std::max_element(evals.begin(), evals.end()))}};
}

// The reference method's obs_norm_error by trial at one grid point (empty without a reference).
std::map<long, double> reference_errors(SampleGroups& groups, const SummaryLayout& layout, long g) {
  std::map<long, double> ref_error;
  if (!layout.has_reference) return ref_error;
  const MethodSamples& ref = groups[{g, layout.reference}];
  if (!ref.columns.empty())
    for (std::size_t i = 0; i < ref.trial.size(); ++i)
      ref_error[ref.trial[i]] = layout.column(ref, columns::kObsNormError)[i];
  return ref_error;
}

// The paired comparison with the reference on the trials both have: win rate, Wilcoxon test.
nlohmann::json paired_comparison(const MethodSamples& group, const SummaryLayout& layout,
                                 const std::map<long, double>& ref_error) {
  std::vector<double> diffs;
  double wins = 0.0;
  const auto& own_error = layout.column(group, columns::kObsNormError);
  for (std::size_t i = 0; i < group.trial.size(); ++i) {
    auto it = ref_error.find(group.trial[i]);
    const double e = own_error[i];
    if (it == ref_error.end() || !std::isfinite(e) || !std::isfinite(it->second)) continue;
    diffs.push_back(e - it->second);
    wins += e < it->second ? 1.0 : (e == it->second ? 0.5 : 0.0);
  }
  const SignedRankTest w = wilcoxon_signed_rank(diffs);
  return {{"reference", layout.reference},
          {"pairs", diffs.size()},
          {"win_rate", diffs.empty() ? nlohmann::json(nullptr) : nlohmann::json(wins / static_cast<double>(diffs.size()))},
          {"median_difference", json_number(median(diffs))},
          {"wilcoxon_w_plus", w.w_plus},
          {"wilcoxon_n", w.n},
          {"wilcoxon_p", diffs.empty() ? nlohmann::json(nullptr) : nlohmann::json(w.p_value)},  // no pairs: no test
          {"wilcoxon_exact", w.exact}};
}

// The anytime curve: the incumbent's normalised error over trials at log-spaced evaluation counts,
// up to the largest count of any trial.
nlohmann::json anytime_curve(const std::map<long, TrialCurve>& per_trial) {
  long max_eval = 0;
  for (const auto& [trial, c] : per_trial) max_eval = std::max(max_eval, c.max_evaluations);
  nlohmann::json curve = nlohmann::json::array();
  if (per_trial.empty()) return curve;
  std::vector<long> checkpoints;
  for (long decade = 1; decade <= max_eval; decade *= 10)
    for (long s : {1L, 2L, 5L})
      if (s * decade <= max_eval) checkpoints.push_back(s * decade);
  if (checkpoints.empty() || checkpoints.back() != max_eval) checkpoints.push_back(max_eval);
  for (std::size_t k = 0; k < checkpoints.size(); ++k) {
    const long c = checkpoints[k];
    std::vector<double> v;
    for (const auto& [trial, curve_of_trial] : per_trial) {
      const double last = curve_of_trial.value(c, k);
      if (std::isfinite(last)) v.push_back(last);
    }
    if (v.empty()) continue;
    curve.push_back({{"evaluations", c}, {"median_obs_norm_error", median(v)},
                     {"q1", quantile(v, 0.25)}, {"q3", quantile(v, 0.75)}, {"trials", v.size()}});
  }
  return curve;
}

// Stage 4: one method at one grid point, every figure of summary.json's "methods" entry.
nlohmann::json method_summary(MethodSamples& group, const SummaryLayout& layout, long g, const std::string& label,
                              const nlohmann::json& observability, const std::map<long, double>& ref_error,
                              bool windowed) {
  group.prepare(layout.samples.size(), layout.params.size(), 0);  // a method with no row at this point
  nlohmann::json m;
  m["method"] = label;
  add_counts(group, m);
  m["parameters"] = parameter_figures(group, layout, g, label, observability);
  add_medians(group, layout, m);
  add_costs(group, layout, m);
  if (layout.has_reference && label != layout.reference)
    m["vs_reference"] = paired_comparison(group, layout, ref_error);
  m["anytime"] = anytime_curve(group.curves);
  if (windowed) m["window_tests"] = window_alarm_rates(group.windows);
  return m;
}

}  // namespace

nlohmann::json summarise(const std::string& trials_csv, const std::string& trace_csv,
                         const nlohmann::json& run, const std::vector<nlohmann::json>& observability) {
  const SummaryLayout layout(run);
  SampleGroups groups;
  const bool windowed = read_trials(trials_csv, run, layout, groups);
  read_traces(trace_csv, groups);
  nlohmann::json out = summary_head(run, layout, windowed);
  nlohmann::json points = nlohmann::json::array();
  const auto& grid = run.at("grid_points");
  for (std::size_t gi = 0; gi < grid.size(); ++gi) {
    const long g = grid[gi].at("index").get<long>();
    const nlohmann::json point_observability = gi < observability.size() ? observability[gi] : nlohmann::json();
    nlohmann::json gp;
    gp["index"] = g;
    gp["label"] = grid[gi].at("label");
    gp["values"] = grid[gi].at("values");
    if (gi < observability.size()) gp["observability"] = observability[gi];
    const std::map<long, double> ref_error = reference_errors(groups, layout, g);
    nlohmann::json methods = nlohmann::json::array();
    for (const auto& label : layout.labels)
      methods.push_back(method_summary(groups[{g, label}], layout, g, label, point_observability, ref_error, windowed));
    gp["methods"] = methods;
    points.push_back(gp);
  }
  out["grid_points"] = points;
  return out;
}

std::string few_trials_warning(long trials, const std::string& whose) {
  if (trials >= kFewTrials) return "";
  return "⚠ intervals from " + std::to_string(trials) + " trials per point" +
         (whose.empty() ? "" : " (" + whose + ")") + ": an interval from fewer than " +
         std::to_string(kFewTrials) + " trials is unreliable (its coverage falls below 95 %).";
}

namespace {

// "k / n = rate [lo, hi]" of a rate in window_tests.
std::string alarm_cell(const nlohmann::json& t) {
  std::ostringstream c;
  c << t.at("alarms").get<long>() << " / " << t.at("trials").get<long>() << " = " << fmt(number_from_json(t.at("rate")), 3)
    << " [" << fmt(number_from_json(t.at("rate_ci95")[0]), 3) << ", " << fmt(number_from_json(t.at("rate_ci95")[1]), 3) << "]";
  return c.str();
}

// The window tests' table of one grid point (runs with windows only).
void window_alarms_markdown(const nlohmann::json& methods, std::ostringstream& md) {
  if (methods.empty() || !methods.at(0).contains("window_tests")) return;
  md << "\nWindow tests (measured over the trials, 95 % Wilson interval):\n\n"
        "| method | χ² test: varying | change point: detected | windows fused (median) | "
        "detected split times (s): trials |\n|---|---|---|---|---|\n";
  for (const auto& m : methods) {
    const auto& w = m.at("window_tests");
    std::ostringstream at;
    for (const auto& a : w.at("change_point").at("by_split_time"))
      at << (at.tellp() > 0 ? ", " : "") << fmt(number_from_json(a.at("split_time_s"))) << ": " << a.at("alarms").get<long>();
    md << "| " << m.at("method").get<std::string>() << " | " << alarm_cell(w.at("chi2")) << " | "
       << alarm_cell(w.at("change_point")) << " | " << fmt(number_from_json(w.at("windows_fused_median"))) << " | "
       << (at.tellp() > 0 ? at.str() : std::string("–")) << " |\n";
  }
}

}  // namespace

namespace {

// The few-trials warning of the summary: the trials per point, or fewer where a method that answered
// some trials failed in others (its intervals rest on those it answered; a method that answered none
// has no interval). The same rule as scripts/plot_run.py's Run.answered.
std::string fewest_answered_warning(const nlohmann::json& s) {
  const long trials = s.at("trials").get<long>();
  long fewest = trials;
  std::string whose;
  for (const auto& g : s.at("grid_points"))
    for (const auto& m : g.at("methods")) {
      long n = m.at("parameters").empty() ? 0 : trials;
      for (const auto& e : m.at("parameters")) n = std::min(n, e.value("n", 0L));
      if (n > 0 && n < fewest) {
        fewest = n;
        whose = m.at("method").get<std::string>() + " answered " + std::to_string(n) + " of " + std::to_string(trials) +
                (s.at("grid_points").size() > 1 ? " at grid point " + std::to_string(g.at("index").get<long>()) : "");
      }
    }
  return few_trials_warning(fewest, whose);
}

// The run in one paragraph: scenario, trials, seed, budget, and what the tables' figures are.
void summary_header_markdown(const nlohmann::json& s, std::ostringstream& md) {
  md << "# Monte Carlo summary: " << s.value("scenario", std::string()) << "\n\n";
  md << "Source `" << s.value("scenario_source", std::string()) << "`, " << s.at("trials")
     << " trials per grid point, base seed " << s.at("seed") << ", budget "
     << s.at("max_evaluations") << " objective evaluations per method and trial.\n\n";
  if (const std::string w = fewest_answered_warning(s); !w.empty()) md << w << "\n\n";
  md << "Errors are estimate − truth (bias convention measured = true + bias). RMSE with a 95 % "
        "bootstrap interval; CRLB σ at the true biases; efficiency = RMSE / CRLB σ (1 = "
        "efficient).";
  if (!s.at("reference_method").is_null())
    md << " Paired comparison with `" << s.at("reference_method").get<std::string>()
       << "` on the per-trial normalised observable error: win rate (the method better) and the "
          "Wilcoxon signed-rank p-value.";
  md << " Per component against any reference, with a verdict: `regbench compare DIR [--reference "
        "METHOD]`.\n";
}

// The grid point's observability at the truth of trial 0 (or why it could not be computed).
void observability_markdown(const nlohmann::json& o, std::ostringstream& md) {
  if (o.contains("error")) {
    md << "Observability (trial 0): " << o["error"].get<std::string>() << "\n\n";
    return;
  }
  md << "Observability at the truth of trial 0: rank " << o.at("rank") << " of " << o.at("parameters")
     << ", condition " << fmt(number_from_json(o.at("condition"))) << ", " << o.at("epochs") << " aligned epochs.";
  for (const auto& w : o.at("unobservable")) md << " Unobservable: " << w.get<std::string>() << ".";
  for (const auto& w : o.at("weak")) md << " Weak: " << w.get<std::string>() << ".";
  if (o.contains("bound_model")) md << " Bound: " << o["bound_model"].get<std::string>();
  md << "\n\n";
}

// Per parameter: the bounds' σ (first two rows), then each method's RMSE [95 % CI] (efficiency).
void accuracy_table_markdown(const nlohmann::json& gp, const std::vector<std::string>& params,
                             std::ostringstream& md) {
  md << "| method |";
  for (const auto& p : params) md << " " << p << " RMSE (" << unit_of_parameter(p) << ") [95 % CI] (eff.) |";
  md << "\n|---|";
  for (std::size_t k = 0; k < params.size(); ++k) md << "---|";
  md << "\n";
  bool first = true;
  for (const auto& m : gp.at("methods")) {
    if (first) {
      md << "| CRLB σ (raw plots) |";
      for (const auto& p : m.at("parameters")) md << " " << fmt(number_from_json(p.at("crlb_sigma"))) << " |";
      md << "\n| epoch-model σ |";
      for (const auto& p : m.at("parameters"))
        md << " " << (p.contains("epoch_crlb_sigma") ? fmt(number_from_json(p.at("epoch_crlb_sigma"))) : std::string("-"))
           << " |";
      md << "\n";
      first = false;
    }
    md << "| " << m.at("method").get<std::string>() << " |";
    for (const auto& p : m.at("parameters")) {
      md << " " << fmt(number_from_json(p.at("rmse"))) << " [" << fmt(number_from_json(p.at("rmse_ci95")[0]), 3)
         << ", " << fmt(number_from_json(p.at("rmse_ci95")[1]), 3) << "] ("
         << fmt(number_from_json(p.at("efficiency")), 3) << ")";
      if (p.contains("observable_rmse")) md << " obs. " << fmt(number_from_json(p.at("observable_rmse")));
      md << " |";
    }
    md << "\n";
  }
}

// Per method: failures, terminations, residual, runtime, evaluations, and the paired comparison.
void run_table_markdown(const nlohmann::json& gp, std::ostringstream& md) {
  md << "\n| method | failed | termination (converged / budget / stalled / rank-deficient) | "
        "residual RMS after (m) | runtime median [IQR] (s) | evaluations | s / evaluation | "
        "win rate vs ref. | Wilcoxon p |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& m : gp.at("methods")) {
    const auto& t = m.at("termination");
    const auto& runtime = m.at("runtime_s");
    md << "| " << m.at("method").get<std::string>() << " | " << fmt(100 * number_from_json(m.at("failure_rate")), 3)
       << " % | " << t.at("converged").get<long>() << " / " << t.at("budget").get<long>() << " / "
       << t.at("stalled").get<long>() << " / " << t.at("rank_deficient").get<long>() << " | "
       << fmt(number_from_json(m.at("residual_rms_m").at("after"))) << " | "
       << fmt(number_from_json(runtime.at("median")), 3) << " [" << fmt(number_from_json(runtime.at("q1")), 3)
       << ", " << fmt(number_from_json(runtime.at("q3")), 3) << "] | "
       << fmt(number_from_json(m.at("evaluations").at("median")), 6) << " | "
       << (m.contains("seconds_per_evaluation") ? fmt(number_from_json(m.at("seconds_per_evaluation")), 3)
                                                : std::string("–"))
       << " | ";
    if (m.contains("vs_reference")) {
      const auto& v = m["vs_reference"];
      md << fmt(number_from_json(v.at("win_rate")), 3) << " | " << fmt(number_from_json(v.at("wilcoxon_p")), 3)
         << " |\n";
    } else {
      md << "– | – |\n";
    }
  }
}

}  // namespace

std::string summary_markdown(const nlohmann::json& s) {
  std::ostringstream md;
  summary_header_markdown(s, md);
  const auto params = s.at("parameters").get<std::vector<std::string>>();
  for (const auto& gp : s.at("grid_points")) {
    const std::string label = gp.at("label").get<std::string>();
    md << "\n## Grid point " << gp.at("index") << (label.empty() ? "" : ": " + label) << "\n\n";
    if (gp.contains("observability")) observability_markdown(gp["observability"], md);
    accuracy_table_markdown(gp, params, md);
    run_table_markdown(gp, md);
    window_alarms_markdown(gp.at("methods"), md);
  }
  return md.str();
}

}  // namespace regbench::scenarios
