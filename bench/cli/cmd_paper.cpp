// regbench paper: the paper's Table 1 (Tang & Ling 2021) from preset paper-table1.
//
// Runs the Monte Carlo driver on the preset with the paper's GA settings (population 50, 200
// generations, 10,000 evaluations) and every other registered method on the same trials, then prints
// Table 1 in the paper's layout: rows range error (m) and azimuth error (°), columns after time
// registration (zero biases) and after spatial registration (each method's estimate). The figures
// are the paper's Eq. 19–20 for radar A against radar B about A's site over the time-aligned epochs:
// the signed mean of r_A − r_B and of θ_A − θ_B (the paper's −715.12 m is negative, so its printed
// figure is a signed mean though Eq. 19 is written as an RMS; docs/paper.md §4); the RMS is printed
// below. Each figure is the median over trials. Writes OUT (default results/paper/): the run
// (trials.csv, trace.csv, summary.json/.md), table1.md, table1.json, points.csv (the aligned points
// of trial 0 before and after paper-ga's registration, for the paper's Fig. 4/5) and the figures.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/metrics.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace regbench::cli {

using namespace regbench::scenarios;

namespace {

constexpr double kPaperBeforeRange = -715.12, kPaperBeforeAzimuth = 0.8159;
constexpr double kPaperAfterRange = -16.38, kPaperAfterAzimuth = 0.0130;

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string pad(const std::string& s, std::size_t w) {
  // Pads by code points (the table holds a few non-ASCII characters: °, –, −).
  std::size_t n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return s + std::string(w > n ? w - n : 0, ' ');
}

// The aligned points of one trial before and after a registration, about sensor 0's site.
std::string points_csv(const Problem& p, const Biases& after) {
  std::string s = csv_line({"stage", "sensor", "epoch", "time_s", "range_m", "azimuth_deg", "x_m", "y_m"});
  const Biases zero(static_cast<std::size_t>(p.num_sensors()));
  const Vec3 o = p.placements()[0].origin;
  for (int stage = 0; stage < 2; ++stage) {
    const Biases& b = stage == 0 ? zero : after;
    for (int i = 0; i < p.num_sensors(); ++i)
      for (int k = 0; k < p.num_epochs(); ++k) {
        if (p.aligned().sensors[i].present[k] == 0.0) continue;
        const Vec3 q = corrected_point_about(p, i, k, b[i], o);
        const Polar pol = enu_to_polar(q);
        s += csv_line({stage == 0 ? "before" : "after", p.sensors()[i].id, cell(k), cell(p.aligned().time_s[k]),
                       cell(pol.range_m), cell(pol.azimuth_deg), cell(q.x()), cell(q.y())});
      }
  }
  return s;
}

// The paper's experiment: preset paper-table1, the paper's GA settings, every method by default.
RunConfig paper_config(const Args& a) {
  if (!a.positional.empty()) throw InputError("", 0, a.positional[0], "unexpected argument");
  RunConfig c;
  c.scenario_source = "paper-table1";
  c.spec = load_preset("paper-table1");
  c.methods = a.has("--methods") ? parse_method_list(a.get("--methods"), "--methods") : all_methods();
  bool has_ga = false;
  for (auto& m : c.methods)
    if (m.name == "paper-ga") {
      m.options = {{"population", 50}, {"generations", 200}};  // the paper's §3
      has_ga = true;
    }
  if (!has_ga) throw InputError("", 0, "--methods", "the paper's table needs paper-ga");
  c.trials = static_cast<int>(a.integer("--trials", 20, 1, 1000000));
  c.seed = a.unsigned_integer("--seed", 1);
  c.max_evaluations = a.integer("--max-evaluations", 10000, 1, kMaxEvaluations);
  c.threads = static_cast<int>(a.integer("--threads", default_threads(), 1, kMaxThreads));
  c.out_dir = a.get("--out", "results/paper");
  c.overwrite = a.has("--force");
  check_output({c.out_dir, "--out", OutputTarget::Kind::kDirectory, c.overwrite, {}, {}});
  c.progress = a.has("--progress") ? 1 : a.has("--no-progress") ? 0 : -1;
  return c;
}

struct PaperTable {
  nlohmann::json json;  // table1.json
  std::string text;     // the printed table (table1.md, README, stdout)
};

// The figures the table compares: ours after time registration (zero biases) and paper-ga's
// median |figure| after spatial registration, against the paper's.
struct TableFigures {
  double before_range = 0.0, before_azimuth = 0.0;   // signed means, medians over trials
  double ga_abs_range = 0.0, ga_abs_azimuth = 0.0;   // paper-ga's median |figure|
  bool pass_range = false, pass_azimuth = false;      // paper-ga matches or beats the paper
};

TableFigures table_figures(const nlohmann::json& ga) {
  const auto& pf = ga.at("pair_figures_median");
  TableFigures f;
  f.before_range = number_from_json(pf.at("before").at("range_mean_m"));
  f.before_azimuth = number_from_json(pf.at("before").at("azimuth_mean_deg"));
  f.ga_abs_range = number_from_json(pf.at("after_abs").at("range_mean_m"));
  f.ga_abs_azimuth = number_from_json(pf.at("after_abs").at("azimuth_mean_deg"));
  f.pass_range = f.ga_abs_range <= std::fabs(kPaperAfterRange);
  f.pass_azimuth = f.ga_abs_azimuth <= kPaperAfterAzimuth;
  return f;
}

// table1.json's after_spatial_registration: one row per method.
nlohmann::json method_rows(const nlohmann::json& gp) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& m : gp.at("methods")) {
    const auto& af = m.at("pair_figures_median").at("after");
    const auto& ab = m.at("pair_figures_median").at("after_abs");
    nlohmann::json r = {{"method", m.at("method")},
                        {"range_error_m", af.at("range_mean_m")},
                        {"azimuth_error_deg", af.at("azimuth_mean_deg")},
                        {"range_error_abs_median_m", ab.at("range_mean_m")},
                        {"azimuth_error_abs_median_deg", ab.at("azimuth_mean_deg")},
                        {"range_rms_m", af.at("range_rms_m")},
                        {"azimuth_rms_deg", af.at("azimuth_rms_deg")},
                        {"runtime_median_s", m.at("runtime_s").at("median")},
                        {"evaluations_median", m.at("evaluations").at("median")},
                        {"failure_rate", m.at("failure_rate")}};
    nlohmann::json biases = nlohmann::json::object();
    for (const auto& p : m.at("parameters"))
      biases[p.at("parameter").get<std::string>()] = {{"rmse", p.at("rmse")}, {"crlb_sigma", p.at("crlb_sigma")}};
    r["bias_error"] = biases;
    rows.push_back(r);
  }
  return rows;
}

nlohmann::json table_json(const nlohmann::json& ga, const nlohmann::json& rows, const TableFigures& f,
                          const RunConfig& c) {
  const auto& before = ga.at("pair_figures_median").at("before");
  nlohmann::json tj;
  tj["description"] =
      "Table 1 of Tang & Ling (2021): Eq. 19-20 figures of radar A against radar B about A's site over "
      "the time-aligned epochs, after time registration (zero biases) and after spatial registration "
      "(each method's estimate). 'range_error_m' and 'azimuth_error_deg' are signed means of "
      "r_A - r_B and theta_A - theta_B (the paper's printed figures are signed: -715.12 m); *_rms "
      "are the RMS of Eq. 19-20 as written. Ours: medians over trials.";
  tj["scenario"] = "paper-table1";
  tj["trials"] = c.trials;
  tj["seed"] = c.seed;
  tj["max_evaluations"] = c.max_evaluations;
  tj["paper"] = {{"after_time_registration", {{"range_error_m", kPaperBeforeRange}, {"azimuth_error_deg", kPaperBeforeAzimuth}}},
                 {"after_spatial_registration", {{"range_error_m", kPaperAfterRange}, {"azimuth_error_deg", kPaperAfterAzimuth}}}};
  tj["ours_after_time_registration"] = {{"range_error_m", f.before_range}, {"azimuth_error_deg", f.before_azimuth},
                                        {"range_rms_m", before.at("range_rms_m")}, {"azimuth_rms_deg", before.at("azimuth_rms_deg")}};
  tj["after_spatial_registration"] = rows;
  tj["paper_ga_matches_or_beats_paper"] = {{"median_abs_range_error_m", f.ga_abs_range}, {"range", f.pass_range},
                                           {"median_abs_azimuth_error_deg", f.ga_abs_azimuth}, {"azimuth", f.pass_azimuth}};
  return tj;
}

// The printed table: the paper's layout, then every method's row, then the verdict.
std::string table_text(const nlohmann::json& ga, const nlohmann::json& rows, const TableFigures& f,
                       const RunConfig& c) {
  const auto& before = ga.at("pair_figures_median").at("before");
  const auto& after = ga.at("pair_figures_median").at("after");
  std::ostringstream t;
  t << "Table 1 (Tang & Ling 2021): radar A against radar B, Eq. 19-20 about A's site over the\n"
       "time-aligned epochs; signed means of r_A - r_B and theta_A - theta_B; ours = median over "
    << c.trials << " trials\n\n";
  const std::size_t w0 = 22, w = 14;
  t << pad("", w0) << pad("after time registration", 2 * w) << "after spatial registration\n";
  t << pad("", w0) << pad("paper", w) << pad("ours", w) << pad("paper", w) << "paper-ga (ours)\n";
  t << pad("range error (m)", w0) << pad(fixed(kPaperBeforeRange, 2), w) << pad(fixed(f.before_range, 2), w)
    << pad(fixed(kPaperAfterRange, 2), w) << fixed(number_from_json(after.at("range_mean_m")), 2) << "\n";
  t << pad("azimuth error (°)", w0) << pad(fixed(kPaperBeforeAzimuth, 4), w) << pad(fixed(f.before_azimuth, 4), w)
    << pad(fixed(kPaperAfterAzimuth, 4), w) << fixed(number_from_json(after.at("azimuth_mean_deg")), 4) << "\n\n";
  t << "After spatial registration, every method on the same trials (medians over trials):\n\n";
  const std::size_t wm = 23;  // the longest method name (paper-objective-exact) and a space
  t << pad("method", wm) << pad("range err (m)", w) << pad("azimuth err (°)", 17) << pad("|range| (m)", w)
    << pad("|azimuth| (°)", w) << pad("range RMS (m)", w) << pad("az. RMS (°)", w) << "runtime (s)\n";
  t << pad("(paper: GA)", wm) << pad(fixed(kPaperAfterRange, 2), w) << pad(fixed(kPaperAfterAzimuth, 4), 17)
    << pad("16.38", w) << pad("0.0130", w) << pad("–", w) << pad("–", w) << "–\n";
  t << pad("(before)", wm) << pad(fixed(f.before_range, 2), w) << pad(fixed(f.before_azimuth, 4), 17)
    << pad("", w) << pad("", w) << pad(fixed(number_from_json(before.at("range_rms_m")), 2), w)
    << pad(fixed(number_from_json(before.at("azimuth_rms_deg")), 4), w) << "\n";
  auto figure = [](const nlohmann::json& r, const char* key, int decimals) {
    return fixed(number_from_json(r.at(key)), decimals);
  };
  for (const auto& r : rows)
    t << pad(r.at("method").get<std::string>(), wm) << pad(figure(r, "range_error_m", 2), w)
      << pad(figure(r, "azimuth_error_deg", 4), 17) << pad(figure(r, "range_error_abs_median_m", 2), w)
      << pad(figure(r, "azimuth_error_abs_median_deg", 4), w) << pad(figure(r, "range_rms_m", 2), w)
      << pad(figure(r, "azimuth_rms_deg", 4), w) << figure(r, "runtime_median_s", 3) << "\n";
  t << "\npaper-ga against the paper (median over trials of |figure|): range " << fixed(f.ga_abs_range, 2)
    << " m " << (f.pass_range ? "<=" : ">") << " 16.38 m: " << (f.pass_range ? "matches or beats" : "WORSE")
    << "; azimuth " << fixed(f.ga_abs_azimuth, 4) << "° " << (f.pass_azimuth ? "<=" : ">") << " 0.0130°: "
    << (f.pass_azimuth ? "matches or beats" : "WORSE") << "\n";
  t << "The RMS columns are Eq. 19-20 as written; they include the measurement noise (sigma_r = "
    << c.spec.sensors[0].sensor.sigma.range_m << " m, sigma_theta = " << c.spec.sensors[0].sensor.sigma.azimuth_deg
    << "° per radar), which no registration removes.\n";
  return t.str();
}

// Table 1 from the run's summary: the paper's figures beside paper-ga's and every other method's.
PaperTable paper_table(const nlohmann::json& summary, const RunConfig& c) {
  const auto& gp = summary.at("grid_points").at(0);
  const nlohmann::json* ga = nullptr;
  for (const auto& m : gp.at("methods"))
    if (m.at("method") == "paper-ga") ga = &m;
  const TableFigures f = table_figures(*ga);
  const nlohmann::json rows = method_rows(gp);
  return {table_json(*ga, rows, f, c), table_text(*ga, rows, f, c)};
}

// Trial 0 again (deterministic: the same seeds as the run), for the paper's Fig. 4/5.
void write_points(const RunConfig& c, const std::string& dir) {
  const std::uint64_t trial_seed = derive_seed(c.seed, 0, 0);
  Simulation sim = simulate(c.spec, trial_seed);
  const Problem problem(std::move(sim.dataset), c.spec.alignment);
  MethodSpec gaspec;
  for (const auto& m : c.methods)
    if (m.name == "paper-ga") gaspec = m;
  const MethodRun run = run_method(problem, gaspec, c.max_evaluations, trial_seed);
  if (!run.ok) throw std::runtime_error("paper-ga failed on trial 0: " + run.result.message);
  write_file_atomically(dir + "/points.csv", points_csv(problem, run.result.biases));
}

void write_readme(const RunConfig& c, const RunStats& stats, const std::string& table, int argc, char** argv,
                  const std::string& dir) {
  std::ostringstream cmd;
  cmd << "regbench";
  for (int i = 1; i < argc; ++i) cmd << " " << argv[i];
  std::ostringstream readme;
  readme << "# results/paper — the paper's Table 1\n\n"
            "Produced by\n\n```\nbuild/bin/" << cmd.str() << "\n```\n\n"
            "(" << c.trials << " trials, seed " << c.seed << ", " << c.methods.size() << " methods, "
         << c.max_evaluations << " evaluations per method and trial; run time "
         << fixed(stats.seconds, 1) << " s with " << c.threads << " threads).\n\n"
            "## Table 1\n\n```\n" << table << "```\n\n"
            "## Files\n\n"
            "- `table1.md`, `table1.json`: the table above; the JSON also has the per-parameter bias RMSE and CRLB.\n"
            "- `summary.md`, `summary.json`: the full Monte Carlo summary (RMSE with bootstrap CI, CRLB, efficiency,\n"
            "  runtime, failure rate, paired comparison against paper-ga).\n"
            "- `trials.csv` (one row per trial and method), `trace.csv` (anytime traces), `run.json` (configuration).\n"
            "- `points.csv`: trial 0's time-aligned points before and after paper-ga's registration.\n"
            "- `fig4_after_time_registration.png`, `fig5_after_spatial_registration.png`: the paper's Fig. 4/5 panels\n"
            "  (range-azimuth, X-Y, time-range, time-azimuth) from `points.csv`.\n"
            "- `bias_rmse.png`, `efficiency.png`, `runtime.png`, `anytime.png` (each also as PDF): per-method\n"
            "  accuracy against the CRLB, efficiency with its bootstrap band, runtime,\n"
            "  and best-so-far error against objective evaluations.\n\n"
            "![Fig. 4](fig4_after_time_registration.png)\n![Fig. 5](fig5_after_spatial_registration.png)\n"
            "![bias RMSE](bias_rmse.png)\n![efficiency](efficiency.png)\n![runtime](runtime.png)\n![anytime](anytime.png)\n";
  write_file_atomically(dir + "/README.md", readme.str());
}

void paper_figures(const std::string& dir) {
  const std::string sd = script_directory();
  if (!have_matplotlib()) {
    std::cerr << "regbench: no figures: /usr/bin/python3 with matplotlib not found "
                 "(scripts/setup.sh installs python3-matplotlib)\n";
  } else {
    if (run_python(sd + "/plot_paper.py", {dir}) != 0) std::cerr << "regbench: plot_paper.py failed\n";
    if (run_python(sd + "/plot_run.py", {dir}) != 0) std::cerr << "regbench: plot_run.py failed\n";
  }
}

}  // namespace

int cmd_paper(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2,
                            {{"--trials", true}, {"--seed", true}, {"--threads", true},
                             {"--methods", true}, {"--out", true}, {"--max-evaluations", true},
                             {"--no-plots", false}, {"--progress", false}, {"--no-progress", false},
                             {"--force", false}});
  if (a.help) {
    std::cout <<
        "usage: regbench paper [--trials N] [--seed S] [--threads T] [--methods a,b,...] [--out DIR]\n"
        "                      [--max-evaluations E] [--no-plots] [--force]\n\n"
        "Reproduces Table 1 of Tang & Ling (2021): preset paper-table1 (two radars, 2-D), the paper's GA\n"
        "(paper-ga: population 50, 200 generations) and, on the same trials, every other method\n"
        "(default: all registered). Prints the table (Eq. 19-20 figures of radar A against radar B\n"
        "about A's site; medians over trials) with the paper's figures beside ours, and writes DIR\n"
        "(default results/paper): table1.md, table1.json, the run (trials.csv, trace.csv, summary.*),\n"
        "points.csv (trial 0 before/after paper-ga) and figures (scripts/plot_paper.py, plot_run.py;\n"
        "needs /usr/bin/python3 with matplotlib). DIR must be new or empty unless --force (which\n"
        "replaces the run there).\n\n"
        "  --trials N           trials (default 20)\n"
        "  --seed S             base seed (default 1)\n"
        "  --max-evaluations E  budget per method and trial (default 10000 = 50 x 200)\n"
        "  --threads T          worker threads (default: the number of cores)\n";
    return 0;
  }
  const RunConfig c = paper_config(a);
  std::cerr << "regbench paper: " << c.trials << " trials x " << c.methods.size() << " methods on "
            << c.spec.name << " (" << c.threads << " threads)\n";
  const RunStats stats = run_monte_carlo(c);
  const std::string dir = c.out_dir;
  const PaperTable table = paper_table(read_json_file(dir + "/summary.json"), c);
  write_file_atomically(dir + "/table1.json", table.json.dump(2) + "\n");
  write_file_atomically(dir + "/table1.md", "# Table 1 of Tang & Ling (2021), reproduced\n\n```\n" + table.text + "```\n");
  write_points(c, dir);
  write_readme(c, stats, table.text, argc, argv, dir);
  if (!a.has("--no-plots")) paper_figures(dir);
  std::cout << table.text;
  std::cerr << "regbench paper: wrote " << dir << "/ in " << fixed(stats.seconds, 1) << " s\n";
  return 0;
}

}  // namespace regbench::cli
