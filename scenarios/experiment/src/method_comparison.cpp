#include "regbench/scenarios/experiment/method_comparison.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/trial_columns.hpp"

namespace regbench::scenarios {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr long kMinPairs = 6;  // exact two-sided signed-rank p reaches 2/2^6 = 0.031 first at n = 6
constexpr const char* kTotal = "total";

// One trial (a seed) of the runs: where it sits, its truth, and per method its errors
// (the parameters in order, then obs_norm_error); a method without an answer has no entry.
struct PairedTrial {
  std::size_t grid = 0;  // index into the grid points in order of first appearance
  std::vector<double> truth;
  std::map<std::string, std::vector<double>> errors;
  std::set<std::string> ran;  // the methods with a row for this trial, answer or not
};

struct GridKey {
  long index = 0;
  std::string label;
};

struct RunTables {
  std::vector<std::string> parameters;
  std::vector<std::string> methods;
  std::vector<GridKey> grid;               // in order of first appearance
  std::map<std::uint64_t, PairedTrial> trials;
  std::map<std::string, long> failures;    // rows without an answer, per method
};

std::string path_in(const std::string& dir, const char* file) { return (fs::path(dir) / file).string(); }

// The run's grid points as indices into t.grid (points of the same label are one, whichever run).
std::map<long, std::size_t> grid_indices(const nlohmann::json& run, RunTables& t) {
  std::map<long, std::size_t> grid_of_index;
  for (const auto& g : run.at("grid_points")) {
    const std::string label = g.value("label", std::string());
    std::size_t k = 0;
    while (k < t.grid.size() && t.grid[k].label != label) ++k;
    if (k == t.grid.size()) t.grid.push_back({g.at("index").get<long>(), label});
    grid_of_index[g.at("index").get<long>()] = k;
  }
  return grid_of_index;
}

std::uint64_t seed_cell(const std::string& path, long line, const std::string& text) {
  try {
    std::size_t used = 0;
    const std::uint64_t seed = std::stoull(text, &used);
    if (used != text.size()) throw std::invalid_argument("trailing characters");
    return seed;
  } catch (const std::exception&) {
    throw InputError(path, line, "seed", "not an unsigned integer: '" + text + "'");
  }
}

// Every method writes its row of every trial, failed or not: a row missing is damage too.
// `rows`: per seed, its first line and the methods that have a row.
void require_every_row(const std::string& path, const std::map<std::uint64_t, std::pair<long, std::set<std::string>>>& rows,
                       const std::map<std::string, std::string>& label_of) {
  for (const auto& [seed, seen] : rows)
    for (const auto& [label, shown] : label_of)
      if (!seen.second.count(label))
        throw InputError(path, seen.first, "method", "no row of method '" + label + "' for seed " +
                                                         std::to_string(seed) + ": a damaged trials.csv");
}

void read_run(const std::string& dir, RunTables& t) {
  const std::string run_path = path_in(dir, "run.json");
  const nlohmann::json run = read_run_parameters_and_grid(run_path);  // a damaged field is named
  const auto params = run.at("parameters").get<std::vector<std::string>>();
  if (t.parameters.empty()) t.parameters = params;
  if (params != t.parameters)
    throw InputError(run_path, 0, "parameters", "the runs estimate different bias parameters; nothing to pair");
  const std::map<long, std::size_t> grid_of_index = grid_indices(run, t);

  const std::string path = path_in(dir, "trials.csv");
  if (!fs::exists(path)) throw InputError(path, 0, "", "missing: not a finished run directory");
  CsvReader in(path);
  const int cg = in.require_column(columns::kGridPoint), cs = in.require_column(columns::kSeed),
            cm = in.require_column(columns::kMethod), cst = in.require_column(columns::kStatus),
            cn = in.require_column(columns::kObsNormError);
  std::vector<int> cerr, ctrue;
  for (const auto& p : params) {
    cerr.push_back(in.require_column(columns::kErr + p));
    ctrue.push_back(in.require_column(columns::kTrue + p));
  }
  // A label already taken by an earlier directory is this directory's method as label@DIR (the
  // same method in two runs, e.g. with other options, compares too).
  std::map<std::string, std::string> label_of;
  std::map<std::uint64_t, std::pair<long, std::set<std::string>>> here;  // seed: first line, methods
  std::vector<std::string> row;
  while (in.next(row)) {
    auto [lit, first_row] = label_of.try_emplace(row[cm], row[cm]);
    if (first_row) {
      if (std::find(t.methods.begin(), t.methods.end(), row[cm]) != t.methods.end()) lit->second = row[cm] + "@" + dir;
      if (std::find(t.methods.begin(), t.methods.end(), lit->second) != t.methods.end())
        throw InputError(path, in.record_line(), "method", "'" + lit->second + "' twice: give each run directory once");
      t.methods.push_back(lit->second);
    }
    const std::string& method = lit->second;
    const auto git = grid_of_index.find(parse_long_cell(row[cg]));
    if (git == grid_of_index.end())
      throw InputError(path, in.record_line(), columns::kGridPoint, "not a grid point of " + run_path);
    const std::string& seed_text = row[cs];
    const std::uint64_t seed = seed_cell(path, in.record_line(), seed_text);
    std::vector<double> truth;
    for (int c : ctrue) truth.push_back(parse_double_cell(row[static_cast<std::size_t>(c)]));
    auto [it, fresh] = t.trials.try_emplace(seed);
    PairedTrial& trial = it->second;
    if (fresh) {
      trial.grid = git->second;
      trial.truth = truth;
    } else if (trial.grid != git->second || trial.truth != truth) {
      throw InputError(path, in.record_line(), columns::kTrue + params.front(),
                       "seed " + seed_text + " has other true biases (or grid point) than in an earlier "
                       "run: the runs are not of the same trials");
    }
    if (!trial.ran.insert(method).second)
      throw InputError(path, in.record_line(), "method", "'" + method + "' twice for seed " + seed_text +
                                                             ": a damaged trials.csv");
    here.try_emplace(seed, in.record_line(), std::set<std::string>()).first->second.second.insert(row[cm]);
    if (row[cst] != "ok") {
      ++t.failures[method];
      continue;
    }
    std::vector<double> e;
    for (int c : cerr) e.push_back(parse_double_cell(row[static_cast<std::size_t>(c)]));
    e.push_back(parse_double_cell(row[static_cast<std::size_t>(cn)]));
    trial.errors[method] = std::move(e);
  }
  require_every_row(path, here, label_of);
}

// The method with the smallest RMS of obs_norm_error over its answers, among those that never
// failed (all methods when none is free of failures).
std::string most_efficient(const RunTables& t) {
  std::map<std::string, std::pair<double, long>> sums;
  for (const auto& [seed, trial] : t.trials)
    for (const auto& [method, e] : trial.errors)
      if (std::isfinite(e.back())) {
        sums[method].first += e.back() * e.back();
        ++sums[method].second;
      }
  bool any_clean = false;
  for (const auto& m : t.methods) any_clean |= sums.count(m) && !t.failures.count(m);
  std::string best;
  double best_rms = std::numeric_limits<double>::infinity();
  for (const auto& m : t.methods) {
    const auto it = sums.find(m);
    if (it == sums.end() || it->second.second == 0 || (any_clean && t.failures.count(m))) continue;
    const double r = std::sqrt(it->second.first / static_cast<double>(it->second.second));
    if (r < best_rms) {
      best_rms = r;
      best = m;
    }
  }
  return best;
}

double rms_of(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return v.empty() ? kNaN : std::sqrt(s / static_cast<double>(v.size()));
}

std::string verdict_of(const PairedComponent& c, double alpha) {
  if (c.pairs == 0) return "no pairs: no test possible";
  if (c.pairs < kMinPairs) return "too few pairs";
  const bool typical = c.p_adjusted < alpha;  // the signed-rank test: the typical trial differs
  const bool smaller = c.ratio_ci.hi < 1.0, larger = c.ratio_ci.lo > 1.0;  // the RMS differs
  // The direction of the rank test: W+ (ranks of |e_m| > |e_ref|) above its null mean n(n+1)/4.
  const bool typically_larger = c.test.w_plus > c.test.n * (c.test.n + 1) / 4.0;
  if (typical && smaller && !typically_larger) return "smaller";
  if (typical && larger && typically_larger) return "larger";
  if (smaller) return "smaller RMS only (the typical trial does not differ significantly)";
  if (larger) return "larger RMS only (the typical trial does not differ significantly)";
  if (typical) return typically_larger ? "larger in most trials, RMS not significantly"
                                       : "smaller in most trials, RMS not significantly";
  return "no significant difference";
}

PairedComponent compare_component(const std::vector<double>& mine, const std::vector<double>& theirs,
                                  const std::string& parameter, std::uint64_t seed, int resamples) {
  PairedComponent c;
  c.parameter = parameter;
  c.pairs = static_cast<long>(mine.size());
  c.ratio = rms_of(mine) / rms_of(theirs);
  c.ratio_ci = bootstrap_rms_ratio_interval(mine, theirs, seed, resamples);
  std::vector<double> d;
  for (std::size_t i = 0; i < mine.size(); ++i) d.push_back(std::fabs(mine[i]) - std::fabs(theirs[i]));
  c.test = wilcoxon_signed_rank(d);
  if (c.pairs == 0) c.test.p_value = kNaN;  // no pair, no test (not p = 1, "no difference")
  c.p_adjusted = c.test.p_value;
  return c;
}

PairedMethod compare_pair(const RunTables& t, std::size_t grid, const std::string& method,
                          const std::string& reference, const MethodComparisonOptions& o) {
  PairedMethod pm;
  pm.method = method;
  const std::size_t np = t.parameters.size();
  std::vector<std::vector<double>> mine(np + 1), theirs(np + 1);
  for (const auto& [seed, trial] : t.trials) {
    if (trial.grid != grid || !trial.ran.count(method) || !trial.ran.count(reference)) continue;
    ++pm.trials;
    const auto a = trial.errors.find(method), b = trial.errors.find(reference);
    if (a == trial.errors.end() || b == trial.errors.end()) {
      ++pm.unpaired;
      continue;
    }
    for (std::size_t k = 0; k <= np; ++k)
      if (std::isfinite(a->second[k]) && std::isfinite(b->second[k])) {
        mine[k].push_back(a->second[k]);
        theirs[k].push_back(b->second[k]);
      }
  }
  std::vector<double> p_values;
  std::vector<std::size_t> tested;  // the components with pairs: Holm's family
  for (std::size_t k = 0; k <= np; ++k) {
    const std::string name = k < np ? t.parameters[k] : std::string(kTotal);
    const std::uint64_t seed = method_seed(derive_seed(0xC0A1BA5EULL, grid, k), method + "|" + reference);
    pm.components.push_back(compare_component(mine[k], theirs[k], name, seed, o.resamples));
    if (k < np && pm.components.back().pairs > 0) {
      p_values.push_back(pm.components.back().test.p_value);
      tested.push_back(k);
    }
  }
  const std::vector<double> adjusted = holm_adjust(p_values);
  for (std::size_t i = 0; i < tested.size(); ++i) pm.components[tested[i]].p_adjusted = adjusted[i];
  for (auto& c : pm.components) c.verdict = verdict_of(c, o.alpha);
  return pm;
}

std::string fmt(double v) {
  if (std::isnan(v)) return "–";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  const double a = std::fabs(v);
  std::snprintf(buf, sizeof buf, a != 0.0 && (a < 1e-3 || a >= 1e5) ? "%.2e" : "%.3g", v);
  return buf;
}

}  // namespace

Interval bootstrap_rms_ratio_interval(const std::vector<double>& a, const std::vector<double>& b,
                                      std::uint64_t seed, int resamples, double alpha) {
  Interval iv{kNaN, kNaN};
  if (a.empty() || a.size() != b.size() || resamples < 1) return iv;
  Rng rng(seed);
  const std::size_t n = a.size();
  std::vector<double> stats;
  stats.reserve(static_cast<std::size_t>(resamples));
  for (int r = 0; r < resamples; ++r) {
    double sa = 0.0, sb = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = std::min(n - 1, static_cast<std::size_t>(uniform01(rng) * static_cast<double>(n)));
      sa += a[k] * a[k];
      sb += b[k] * b[k];
    }
    const double ratio = std::sqrt(sa / sb);
    if (!std::isnan(ratio)) stats.push_back(ratio);
  }
  iv.lo = quantile(stats, alpha / 2);
  iv.hi = quantile(stats, 1 - alpha / 2);
  return iv;
}

std::vector<double> holm_adjust(const std::vector<double>& p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) { return p[x] < p[y]; });
  std::vector<double> out(m);
  double running = 0.0;
  for (std::size_t r = 0; r < m; ++r) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - r) * p[order[r]]));
    out[order[r]] = running;
  }
  return out;
}

MethodComparisonReport compare_methods(const std::vector<std::string>& run_dirs,
                                       const MethodComparisonOptions& options) {
  if (run_dirs.empty()) throw InputError("", 0, "compare", "give at least one run directory");
  for (std::size_t i = 0; i < run_dirs.size(); ++i)
    for (std::size_t j = 0; j < i; ++j) {
      std::error_code ec;
      if (fs::equivalent(run_dirs[i], run_dirs[j], ec))
        throw InputError(run_dirs[i], 0, "RUN_DIR", "the same directory as " + run_dirs[j] +
                                                        ": give each run directory once");
    }
  RunTables t;
  for (const auto& d : run_dirs) read_run(d, t);
  MethodComparisonReport out;
  out.parameters = t.parameters;
  out.methods = t.methods;
  out.sources = run_dirs;
  out.reference = options.reference;
  if (out.reference.empty()) {
    out.reference = most_efficient(t);
    out.reference_chosen = true;
    if (out.reference.empty()) throw InputError(run_dirs.front(), 0, "--reference", "no method has an answer");
  } else if (std::find(t.methods.begin(), t.methods.end(), out.reference) == t.methods.end()) {
    std::string list;
    for (const auto& m : t.methods) list += (list.empty() ? "" : ", ") + m;
    throw InputError("", 0, "--reference", "'" + out.reference + "' is not a method of the runs (" + list + ")");
  }
  for (std::size_t g = 0; g < t.grid.size(); ++g) {
    PairedGridPoint gp;
    gp.index = t.grid[g].index;
    gp.label = t.grid[g].label;
    for (const auto& m : t.methods)
      if (m != out.reference) gp.methods.push_back(compare_pair(t, g, m, out.reference, options));
    out.grid_points.push_back(std::move(gp));
  }
  return out;
}

nlohmann::json to_json(const MethodComparisonReport& r) {
  nlohmann::json j;
  j["reference"] = r.reference;
  j["reference_rule"] = r.reference_chosen ? "the most efficient: smallest RMS of obs_norm_error"
                                           : "given (--reference)";
  j["sources"] = r.sources;
  j["parameters"] = r.parameters;
  j["notes"] = {
      "ratio: RMS over paired trials of the method's error over the reference's (< 1: smaller); "
      "ci95: percentile bootstrap of the pairs (2000 resamples, fixed seed)",
      "wilcoxon_p: two-sided signed-rank test of |e_method| - |e_reference| (exact for n <= 50); "
      "p_holm: Holm-adjusted over the method's components; total = obs_norm_error, tested alone",
      "verdict: smaller / larger when p_holm < 0.05 and the interval excludes 1; too few pairs below 6"};
  nlohmann::json points = nlohmann::json::array();
  for (const auto& g : r.grid_points) {
    nlohmann::json methods = nlohmann::json::array();
    for (const auto& m : g.methods) {
      nlohmann::json comps = nlohmann::json::array();
      for (const auto& c : m.components)
        comps.push_back({{"parameter", c.parameter}, {"pairs", c.pairs}, {"ratio", json_number(c.ratio)},
                         {"ratio_ci95", {json_number(c.ratio_ci.lo), json_number(c.ratio_ci.hi)}},
                         {"wilcoxon_p", json_number(c.test.p_value)}, {"wilcoxon_exact", c.test.exact},
                         {"p_holm", json_number(c.p_adjusted)}, {"verdict", c.verdict}});
      methods.push_back({{"method", m.method}, {"trials", m.trials}, {"unpaired", m.unpaired}, {"components", comps}});
    }
    points.push_back({{"index", g.index}, {"label", g.label}, {"methods", methods}});
  }
  j["grid_points"] = points;
  return j;
}

std::string comparison_markdown(const MethodComparisonReport& r) {
  std::ostringstream md;
  md << "# Paired comparison against " << r.reference
     << (r.reference_chosen ? " (the most efficient method)" : "") << "\n\n"
     << "Error ratio = RMS of the method's error over the reference's on the same trials (< 1: "
        "smaller), 95 % bootstrap interval of the pairs; p: Wilcoxon signed-rank on |e| − |e_ref|, "
        "Holm-adjusted over the components (total: the normalised error on the observable "
        "subspace, tested alone); verdict at 5 %.\n";
  long fewest = kFewTrials;
  for (const auto& g : r.grid_points)
    for (const auto& m : g.methods) fewest = std::min(fewest, m.trials);
  if (const std::string w = few_trials_warning(fewest); !w.empty()) md << "\n" << w << "\n";
  for (const auto& g : r.grid_points) {
    md << "\n## Grid point " << g.index << (g.label.empty() ? "" : ": " + g.label) << "\n\n";
    for (const auto& m : g.methods) {
      std::vector<std::string> smaller, larger;
      std::string total;
      for (const auto& c : m.components) {
        if (c.parameter == kTotal) {
          total = fmt(c.ratio) + "× [" + fmt(c.ratio_ci.lo) + ", " + fmt(c.ratio_ci.hi) + "], " + c.verdict;
          continue;
        }
        if (c.verdict == "smaller") smaller.push_back(c.parameter);
        if (c.verdict == "larger") larger.push_back(c.parameter);
      }
      auto list = [](const std::vector<std::string>& v) {
        std::string s;
        for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
        return v.empty() ? std::string("none") : s;
      };
      if (m.trials == 0) {
        md << "- **" << m.method << "** against " << r.reference
           << ": no trial in common (the runs hold other trials, or one of the two did not run): no "
              "test possible.\n";
        continue;
      }
      md << "- **" << m.method << "** against " << r.reference << " on " << m.trials
         << " common trials: total error " << total
         << "; smaller in " << list(smaller) << "; larger in " << list(larger);
      if (m.unpaired) md << "; " << m.unpaired << " of them left out (one of the two without an answer)";
      md << ".\n";
    }
    md << "\n| method | component | pairs | ratio [95 % CI] | p (Holm) | verdict |\n|---|---|---|---|---|---|\n";
    for (const auto& m : g.methods)
      for (const auto& c : m.components)
        md << "| " << m.method << " | " << c.parameter << " | " << c.pairs << " | " << fmt(c.ratio) << " ["
           << fmt(c.ratio_ci.lo) << ", " << fmt(c.ratio_ci.hi) << "] | " << fmt(c.p_adjusted) << " | "
           << c.verdict << " |\n";
  }
  return md.str();
}

}  // namespace regbench::scenarios
