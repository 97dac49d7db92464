#pragma once
// The Monte Carlo driver: trials × methods × grid points (a spec's sweep).
//
// Jobs. One job is one (grid point g, trial t), numbered j = g·trials + t. Its seed is
// derive_seed(base seed, g, t) (solve/method_run.hpp) and nothing else, so a job gives the same rows
// whatever the thread count, the shard or the order of execution. A job simulates the trial,
// builds the core Problem, analyses observability at the true biases (the CRLB), then runs every
// method on the same problem with its own Rng seeded by method_seed(trial seed, method label) — by
// label rather than position, so that `--methods a` reproduces a's rows of `--methods a,b` — and
// a budget of max_evaluations objective evaluations and one thread (parallelism is over jobs):
// run_method, the same call as `regbench solve` makes (solve/method_run.hpp).
//
// Shards. `shard K/N` runs the jobs with j % N == K − 1; `merge_runs` joins the shards' directories
// into one, identical (timing columns aside) to a run of all jobs in one process.
//
// Files in the output directory (run.json is written first; everything else at the end):
//   run.json            the configuration: canonical scenario JSON, methods with options, trials,
//                       seed, budget, shard. `resume` refuses a directory whose run.json differs
//                       (other than trials and threads).
//   trials.partial.csv  the journal: one row per (job, method), appended and flushed as each job
//   trace.partial.csv   finishes (rows of one job written together), in completion order. An
//                       interrupted run leaves them and nothing else; `resume` rewrites them with
//                       the complete jobs only (a torn last record is dropped), and runs the rest.
//   trials.csv          at the end: the journal's complete jobs in job order (grid point, trial;
//   trace.csv           methods in the run's order, trace points by evaluations), written
//   summary.json/.md    atomically, then the journal files are removed; likewise the summary
//                       (report.hpp). A finished directory has no *.partial.csv; a `resume` of a
//                       finished run re-opens its trials.csv as the journal (so more trials can
//                       be added by a larger --trials).
// Memory. Rows stream to the journal while jobs run; the finish re-orders the journal by copying
// each job's byte ranges (an index of ~100 bytes per job, dropped before the summary), and the
// summary keeps of each trial only the numbers its medians, bootstrap intervals and paired tests
// need (~0.35 KB per trial and method). Nothing holds the CSV text of the run.
// Timing columns (timing_columns()) are the only cells that differ between two runs of the same
// configuration; compare_runs() ignores exactly those.
#include <atomic>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "regbench/core/method.hpp"
#include "regbench/core/observability.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/solve/method_run.hpp"
#include "regbench/scenarios/solve/windowed.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/sweep.hpp"

namespace regbench::scenarios {

struct JobRows;

// Where the pending jobs of a run are executed. run_monte_carlo keeps the journal, resume and the
// finish; an executor only decides who computes each job. `run(j)` computes job j (j = grid point
// × trials + trial) on the calling thread; every result must be handed to `sink` exactly once, from
// any thread (sink is thread-safe). If sink throws, the executor stops and rethrows. The default
// executor runs the jobs on RunConfig::threads threads; regbench-mpi hands them out to MPI ranks.
class JobExecutor {
 public:
  virtual ~JobExecutor() = default;
  virtual void execute(const std::vector<long>& pending, const std::function<JobRows(long)>& run,
                       const std::function<void(const JobRows&)>& sink) = 0;
};

struct RunConfig {
  ScenarioSpec spec;
  std::string scenario_source;  // the file or preset it came from (for run.json and messages)
  std::vector<MethodSpec> methods;
  int trials = 20;
  std::uint64_t seed = 1;
  long max_evaluations = 10000;  // per method per trial (the paper's GA: 50 × 200)
  int threads = 1;
  int shard_index = 1;  // K of K/N, 1-based
  int shard_count = 1;  // N
  bool resume = false;
  bool overwrite = false;  // replace a finished or interrupted run in out_dir instead of refusing
  std::string out_dir;
  int progress = -1;  // −1: a bar when stderr is a terminal; 0: never; 1: always
  bool write_summary = true;
  JobExecutor* executor = nullptr;  // null: threads in this process
  double max_plots = kDefaultMaxPlots;  // per trial (check_size, simulate.hpp)
  // Set: each method is also run window by window on every trial, and trials.csv gains the window
  // tests' columns (window_tests, windowed.hpp); the scenario's run.window or `run --window`.
  std::optional<WindowOptions> window;
  // When set, holds the number of this shard's jobs in the journal as the run goes (for a
  // front end's interrupt message).
  std::atomic<long>* jobs_done = nullptr;
  // When set and true, no further job starts: the jobs running finish into the journal and
  // run_monte_carlo throws RunCancelled (a front end's interrupt, e.g. Python's Ctrl-C; the
  // directory can then be resumed).
  const std::atomic<bool>* cancel = nullptr;
};

struct RunCancelled : std::runtime_error {
  RunCancelled() : std::runtime_error("the run was cancelled; its journal is kept for a resume") {}
};

// The size of a run, checked on every interface (CLI, Python, MPI, a scenario's "run" section)
// before anything is allocated: trials per grid point, jobs (grid points × trials, each of which
// the driver indexes and journals), and the evaluation budget per method and trial.
inline constexpr long kMaxTrials = 100000000;
inline constexpr long kMaxJobs = 100000000;
// InputError naming `field` unless 1 <= trials <= kMaxTrials.
void require_trial_count(long trials, const std::string& field);
// InputError naming `field` (the trials' field of the interface) unless grid_points × trials <=
// kMaxJobs.
void require_job_count(long grid_points, long trials, const std::string& field);

// What an experiment's data cannot honour is refused before anything is written: on trial 0 of
// `point` (seed derive_seed(seed, point, 0)) the window's length (check_window_length, windowed.hpp:
// as `solve --window` on recorded data) and the windows' work per trial (check_window_work: by
// default a windowed solve's of every window with every method, or what `window_work` says of the
// windows), and each method's check (Method::check, its options against the problem and the
// budget), an InputError naming the option. A trial that cannot be set up is not refused here: its
// job reports that itself. `run` and `track` (CLI, Python, MPI) call it, so an option is refused
// alike whichever runs it.
void check_first_trial(const GridPoint& point, const std::vector<MethodSpec>& methods,
                       const std::optional<WindowOptions>& window, std::uint64_t seed, long max_evaluations,
                       double max_plots, const std::function<WindowWork(const WindowedSolve&)>& window_work = {});

// Reads a run directory's run.json and checks every field the driver, merge, reports and the IOH
// export read (scenario parsed as a spec, methods, trials, seed, budget, parameters, grid points):
// a damaged or hand-edited file is an InputError naming it, the line and the field.
nlohmann::json read_run_json(const std::string& path);
// Only the fields `compare` reads of it (parameters, grid_points), checked alike; the rest of the
// file may be absent (a run.json written by another tool for the comparison).
nlohmann::json read_run_parameters_and_grid(const std::string& path);

// Applies a spec's "run" section: {"trials", "seed", "methods", "max_evaluations"} (all optional).
// Unknown keys are an InputError naming spec.file and "run.<key>".
void apply_run_section(RunConfig& config);
// The base seed `regbench run` uses for a spec: its run.seed, else 1. `simulate` (CLI, Python)
// defaults to it, so that "trial t of grid point g" is the same trial for both.
std::uint64_t run_seed(const ScenarioSpec& spec);

struct RunStats {
  long jobs_total = 0;    // jobs of this shard
  long jobs_skipped = 0;  // already in the journal (resume)
  long jobs_run = 0;
  long failures = 0;      // method rows whose termination is `failed`
  double seconds = 0.0;
};

// Runs (a shard of) the experiment into config.out_dir. Method names and options, and the size of
// every grid point's trials (check_size), are checked before anything is written. A resume with
// fewer trials than the directory's journal holds is refused. Throws InputError on bad input.
RunStats run_monte_carlo(const RunConfig& config);

// Joins the directories of shards (or of any runs of the same configuration) into out_dir: rows
// are unioned (a job present in several is taken once: the directories must agree on it, timing
// columns excepted), sorted, and the summary is recomputed. Throws InputError when the
// configurations differ, a directory is incomplete, or a finished file is damaged (as
// check_finished_run finds).
// Returns the number of jobs missing from the union (0 when all shards were given). An out_dir
// that already holds a run is refused unless `overwrite`; one of the run_dirs as out_dir always.
long merge_runs(const std::string& out_dir, const std::vector<std::string>& run_dirs, bool overwrite = false);

// Reads a finished run directory as merge does: run.json (read_run_json), trials.csv and, where
// there, trace.csv record by record. A malformed or cut record, a row of a method run.json does not
// name, or a method's row twice or missing for one trial (a method that fails still writes its row)
// is an InputError naming the file, line and field.
// Python's load() checks a directory with it before it reads the tables.
void check_finished_run(const std::string& dir);

// The columns that hold wall-clock times: the only ones allowed to differ between runs.
const std::vector<std::string>& timing_columns();

struct Comparison {
  bool identical = true;
  std::vector<std::string> differences;  // the first few, in words
  std::vector<std::string> notes;        // what was not compared, and why
};
// Compares trials.csv and trace.csv of two finished run directories cell by cell, except the
// timing columns. trace.csv is compared only where both directories have it (committed results
// leave it out; a note says so).
Comparison compare_runs(const std::string& dir_a, const std::string& dir_b);

// ---- the pieces of one job, public for the CLI (`paper`, `solve`) and the tests ----------------

// Per-parameter scale used for the normalised error: the CRLB σ where finite, else the sensor's
// measurement σ of the component (range, azimuth, elevation), 1e-4 for a gain, 0.1 s for time.
std::vector<double> error_scales(const Problem& problem, const std::vector<double>& crlb_sigma);
// sqrt(mean_k (e_k / scale_k)²).
double normalised_error(const std::vector<double>& error, const std::vector<double>& scales);

// The columns of trials.csv for a parameter layout (names "A.range", …), in order. Where some
// grid point's biases vary in time (`bias_varies`), true_ is the mean of b(t) over the sensor's
// plots and true_min_, true_max_ (its extremes over them) follow the per-parameter columns; with a
// window (`windowed`), the window tests' columns (window_test_columns, windowed.hpp) come last
// before the message.
std::vector<std::string> trial_columns(const BiasLayout& layout, bool bias_varies = false, bool windowed = false);
std::vector<std::string> trace_columns(const BiasLayout& layout);

// The rows of one job (all methods), as CSV text for trials.csv and trace.csv.
struct JobRows {
  std::string trials;
  std::string trace;
  long failures = 0;
};
JobRows run_job(const GridPoint& point, int trial, const RunConfig& config,
                const BiasLayout& layout, bool bias_varies = false);
// Whether some grid point has a time-varying bias (the columns of trial_columns).
bool bias_varies(const std::vector<GridPoint>& grid);

// Job j of a configuration, as run_monte_carlo computes it (for executors that run jobs in other
// processes: every process builds one from the same configuration).
class JobRunner {
 public:
  explicit JobRunner(const RunConfig& config);
  JobRows operator()(long job) const;
  long num_jobs() const { return static_cast<long>(grid_.size()) * config_.trials; }

 private:
  RunConfig config_;
  std::vector<GridPoint> grid_;
  BiasLayout layout_;
  bool bias_varies_ = false;
};

}  // namespace regbench::scenarios
