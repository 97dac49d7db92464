// regbench track: drifting biases tracked window by window, every method both on the window's
// plots and on all plots so far, against the posterior bound of a random-walk bias
// (drift_tracking.hpp) over Monte Carlo trials → OUT/tracking.csv.
#include <unistd.h>

#include <iostream>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/drift_tracking.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/sweep.hpp"

namespace regbench::cli {

using namespace regbench::scenarios;

namespace {

const char* kTrackHelp =
    "usage: regbench track SCENARIO --window W [--methods a,b,...] [--trials N] [--seed S]\n"
    "                      [--max-evaluations E] [--max-plots P] --out DIR [--force]\n\n"
    "Biases that drift, tracked: for trial t of every grid point (the seeds of `regbench run`), the\n"
    "plots are cut into windows of W seconds ([k W, (k+1) W), as `solve --window W`), and every\n"
    "method (--methods, else the scenario's run.methods with their options and labels) estimates\n"
    "the biases at the end t_k of each window twice: from the window's plots alone (mode window)\n"
    "and from every plot before t_k (mode to_date: a filter's sequential estimate, a batch method's\n"
    "growing window). Each estimate's error is taken against the true b(t_k), beside the posterior\n"
    "Cramér–Rao bound of the trial's random walk (its drift rates; the windows' raw-plot\n"
    "information under the simulated motion; docs/bounds.md §7), the same with each window's\n"
    "information spread evenly over it (an approximation of the exact bound), and the bound of the\n"
    "window alone.\n"
    "Writes DIR/tracking.csv (one row per trial, window, method and mode) and DIR/run.json (what\n"
    "was run). DIR must be new or empty unless --force. One thread: trials one after another.\n"
    "Efficiency per time: scripts/plot_drift_tracking.py DIR (bench/drift_tracking.sh).\n";

}  // namespace

int cmd_track(int argc, char** argv) {
  const Args a = parse_args(argc, argv, 2,
                            {{"--methods", true}, {"--trials", true}, {"--seed", true}, {"--max-evaluations", true},
                             {"--max-plots", true}, {"--window", true}, {"--out", true}, {"--force", false}});
  if (a.help) {
    std::cout << kTrackHelp;
    return 0;
  }
  if (!a.has("--window")) throw InputError("", 0, "--window", "missing (the windows' length in seconds)");
  if (!a.has("--out")) throw InputError("", 0, "--out", "missing");
  const RunConfig c = run_config_from(a);
  check_output({c.out_dir, "--out", OutputTarget::Kind::kDirectory, c.overwrite, {c.scenario_source}});
  TrackingOptions options;
  options.window_s = c.window->window_s;
  options.max_evaluations = c.max_evaluations;
  options.max_plots = c.max_plots;
  const std::vector<GridPoint> grid = expand_sweep(c.spec);
  std::string rows;
  std::vector<std::string> parameters;
  const bool progress = ::isatty(2);  // a count on a terminal, nothing in a log
  for (const GridPoint& point : grid)
    for (int t = 0; t < c.trials; ++t) {
      const std::uint64_t seed =
          derive_seed(c.seed, static_cast<std::uint64_t>(point.index), static_cast<std::uint64_t>(t));
      const TrialTracking tracking = track_trial(point.spec, seed, c.methods, options);
      if (parameters.empty()) parameters = tracking.parameters;
      rows += tracking_rows(static_cast<long>(point.index), t, tracking);
      if (progress) std::cerr << "\rregbench: grid point " << point.index << ", trial " << t + 1 << " of " << c.trials << std::flush;
    }
  if (progress) std::cerr << "\n";
  nlohmann::json methods = nlohmann::json::array();
  for (const MethodSpec& m : c.methods) methods.push_back({{"name", m.name}, {"options", m.options}, {"label", m.id()}});
  const nlohmann::json run = {{"scenario", to_json(c.spec)}, {"scenario_source", c.scenario_source},
                              {"trials", c.trials}, {"seed", c.seed}, {"max_evaluations", c.max_evaluations},
                              {"window_s", options.window_s}, {"methods", methods}, {"parameters", parameters}};
  write_file_atomically(c.out_dir + "/tracking.csv", csv_line(tracking_columns(parameters)) + rows);
  write_file_atomically(c.out_dir + "/run.json", run.dump(1) + "\n");
  std::cerr << "regbench: wrote " << c.out_dir << "/tracking.csv, run.json\n";
  return 0;
}

}  // namespace regbench::cli
