#pragma once
// A tracking run: track_trial (drift_tracking.hpp) over every trial of every grid point, as
// `regbench track`, `regbench-mpi track` and Python's regbench.track() run it.
//
// Jobs. Trial t of grid point g is job j = g × trials + t, with the seed `regbench run` gives it
// (derive_seed(seed, g, t)). A job depends on the run and its number alone, so jobs may be
// computed anywhere — in order here, or spread over MPI ranks by the text-job executor a windowed
// solve uses (WindowExecutor, windowed.hpp) — and tracking.csv, its rows put in job order, is the
// same byte for byte whoever computed them.
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regbench/scenarios/experiment/drift_tracking.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/sweep.hpp"
#include "regbench/scenarios/solve/windowed.hpp"

namespace regbench::scenarios {

struct TrackingRun {
  ScenarioSpec spec;
  std::string scenario_source;  // the file or preset it came from (run.json)
  std::vector<MethodSpec> methods;
  int trials = 20;
  std::uint64_t seed = 1;
  TrackingOptions options;
};

// A tracking run of a run's configuration (what `regbench run` would run: spec, methods, trials,
// seed, budget, plot limit) with windows of window.window_s, its errors named by window.names: the
// front ends read their arguments as for `run` and make the run here.
TrackingRun tracking_run_of(const RunConfig& config, const WindowOptions& window);

// The one check of a tracking run, for every interface, before anything is written:
// InputError naming the window (options.window_names), "trials", "max_evaluations", "max_plots"
// or "methods" (no method, two with one id), the scenario's size against max_plots (check_size),
// then, as `run` does, a window shorter than two revisits, the windows' work (tracking_work above
// the limit, check_window_work) or an option a method cannot honour on the first trial
// (check_first_trial, montecarlo.hpp).
void check_tracking_run(const TrackingRun& run);

// The jobs of a run (checked at construction). A job's result is text: its number, the trial's
// parameter names and its tracking.csv rows (tracking_rows), which tracking_table() puts together.
class TrackingJobs {
 public:
  explicit TrackingJobs(TrackingRun run);

  long count() const { return static_cast<long>(grid_.size()) * run_.trials; }
  const TrackingRun& run() const { return run_; }
  std::string operator()(long job) const;

 private:
  TrackingRun run_;
  std::vector<GridPoint> grid_;
};

// What the jobs gave, in job order: tracking.csv's text (the header holds the parameters of job 0,
// as every trial of one scenario has the same layout) and those parameters.
struct TrackingTable {
  std::string csv;
  std::vector<std::string> parameters;
};

// Every job through `executor` (null: in order on this thread); `progress(done, total)`, when set,
// after each job, from the thread that handed the result in (one at a time).
TrackingTable tracking_table(const TrackingJobs& jobs, WindowExecutor* executor,
                             const std::function<void(long, long)>& progress = {});

// run.json of a tracking run: what was run (scenario, trials, seed, budget, window, methods with
// their options and labels, the parameters).
nlohmann::json tracking_run_json(const TrackingRun& run, const std::vector<std::string>& parameters);

// The run written to out_dir (checked by the caller, check_output): tracking.csv and run.json,
// each atomically. Returns the table.
TrackingTable write_tracking_run(const TrackingJobs& jobs, const std::string& out_dir, WindowExecutor* executor,
                                 const std::function<void(long, long)>& progress = {});

}  // namespace regbench::scenarios
