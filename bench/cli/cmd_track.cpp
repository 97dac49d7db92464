// regbench track: drifting biases tracked window by window, every method both on the window's
// plots and on all plots so far, against the posterior bound of a random-walk bias
// (drift_tracking.hpp) over Monte Carlo trials → OUT/tracking.csv (tracking_run.hpp).
#include <unistd.h>

#include <iostream>

#include "cli.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/tracking_run.hpp"
#include "regbench/scenarios/io/output_paths.hpp"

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
    "was run). DIR must be new or empty unless --force. One thread: trials one after another\n"
    "(`mpirun -n R regbench-mpi track …` spreads them over ranks, with the same tracking.csv).\n"
    "Efficiency per time: scripts/plot_drift_tracking.py DIR (bench/drift_tracking.sh).\n";

}  // namespace

Args parse_track_args(int argc, char** argv) {
  return parse_args(argc, argv, 2,
                    {{"--methods", true}, {"--trials", true}, {"--seed", true}, {"--max-evaluations", true},
                     {"--max-plots", true}, {"--window", true}, {"--out", true}, {"--force", false}});
}

TrackingRun tracking_run_from(const Args& a) {
  if (!a.has("--window")) throw InputError("", 0, "--window", "missing (the windows' length in seconds)");
  if (!a.has("--out")) throw InputError("", 0, "--out", "missing");
  const RunConfig c = run_config_from(a);
  return tracking_run_of(c, *c.window);
}

int cmd_track_with(int argc, char** argv, WindowExecutor* executor) {
  const Args a = parse_track_args(argc, argv);
  if (a.help) {
    std::cout << kTrackHelp;
    return 0;
  }
  const TrackingJobs jobs(tracking_run_from(a));
  const std::string out = a.get("--out");
  check_output({out, "--out", OutputTarget::Kind::kDirectory, a.has("--force"), {jobs.run().scenario_source},
                {"tracking.csv", "run.json"}});
  std::function<void(long, long)> progress;
  if (::isatty(2))  // a count on a terminal, nothing in a log
    progress = [](long done, long total) {
      std::cerr << "\rregbench: trial " << done << " of " << total << std::flush;
      if (done == total) std::cerr << "\n";
    };
  write_tracking_run(jobs, out, executor, progress);
  std::cerr << "regbench: wrote " << out << "/tracking.csv, run.json\n";
  return 0;
}

int cmd_track(int argc, char** argv) { return cmd_track_with(argc, argv, nullptr); }

}  // namespace regbench::cli
