#include "regbench/scenarios/experiment/tracking_run.hpp"

#include <cmath>
#include <mutex>
#include <stdexcept>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/recorded.hpp"

namespace regbench::scenarios {
namespace {

// A job's text: "j\nname,name,…\n" then its rows.
std::string encode(long job, const TrialTracking& t, const std::string& rows) {
  std::string names;
  for (const std::string& p : t.parameters) names += (names.empty() ? "" : ",") + p;
  return std::to_string(job) + "\n" + names + "\n" + rows;
}

struct JobText {
  long job = 0;
  std::vector<std::string> parameters;
  std::string rows;
};

JobText decode(const std::string& text) {
  const std::size_t a = text.find('\n'), b = a == std::string::npos ? a : text.find('\n', a + 1);
  if (b == std::string::npos) throw std::runtime_error("malformed tracking job result");
  JobText out;
  out.job = std::stol(text.substr(0, a));
  const std::string names = text.substr(a + 1, b - a - 1);
  for (std::size_t from = 0; from < names.size();) {
    const std::size_t comma = std::min(names.find(',', from), names.size());
    out.parameters.push_back(names.substr(from, comma - from));
    from = comma + 1;
  }
  out.rows = text.substr(b + 1);
  return out;
}

}  // namespace

TrackingRun tracking_run_of(const RunConfig& config, const WindowOptions& window) {
  TrackingRun run;
  run.spec = config.spec;
  run.scenario_source = config.scenario_source;
  run.methods = config.methods;
  run.trials = config.trials;
  run.seed = config.seed;
  run.options.window_s = window.window_s;
  run.options.window_names = window.names;
  run.options.max_evaluations = config.max_evaluations;
  run.options.max_plots = config.max_plots;
  return run;
}

void check_tracking_run(const TrackingRun& run) {
  check_window_options(run.options.windows());
  require_trial_count(run.trials, "trials");
  require_job_count(grid_size(run.spec), run.trials, "trials");
  require_evaluation_budget(run.options.max_evaluations, "max_evaluations");
  if (!(run.options.max_plots >= 1.0) || !std::isfinite(run.options.max_plots))
    throw InputError("", 0, "max_plots", "expected a number >= 1, got " + format_number(run.options.max_plots));
  if (run.methods.empty()) throw InputError("", 0, "methods", "no method to track with");
  require_distinct_methods(run.methods, "methods");
  const std::vector<GridPoint> grid = expand_sweep(run.spec);
  for (const GridPoint& g : grid) check_size(g.spec, run.options.max_plots);
  check_first_trial(grid.front(), run.methods, run.options.windows(), run.seed, run.options.max_evaluations,
                    run.options.max_plots, tracking_work);
}

TrackingJobs::TrackingJobs(TrackingRun run) : run_(std::move(run)) {
  check_tracking_run(run_);
  grid_ = expand_sweep(run_.spec);
}

std::string TrackingJobs::operator()(long job) const {
  if (job < 0 || job >= count()) throw std::out_of_range("tracking job " + std::to_string(job));
  const GridPoint& point = grid_[static_cast<std::size_t>(job / run_.trials)];
  const long trial = job % run_.trials;
  const std::uint64_t seed =
      derive_seed(run_.seed, static_cast<std::uint64_t>(point.index), static_cast<std::uint64_t>(trial));
  const TrialTracking t = track_trial(point.spec, seed, run_.methods, run_.options);
  return encode(job, t, tracking_rows(static_cast<long>(point.index), trial, t));
}

TrackingTable tracking_table(const TrackingJobs& jobs, WindowExecutor* executor,
                             const std::function<void(long, long)>& progress) {
  const long n = jobs.count();
  std::vector<JobText> done(static_cast<std::size_t>(n));
  std::vector<bool> seen(static_cast<std::size_t>(n), false);
  long count = 0;
  std::mutex mutex;
  auto sink = [&](const std::string& text) {
    JobText r = decode(text);
    std::lock_guard<std::mutex> lock(mutex);
    if (r.job < 0 || r.job >= n || seen[static_cast<std::size_t>(r.job)])
      throw std::runtime_error("tracking job " + std::to_string(r.job) + " handed in twice or unknown");
    seen[static_cast<std::size_t>(r.job)] = true;
    done[static_cast<std::size_t>(r.job)] = std::move(r);
    if (progress) progress(++count, n);
  };
  std::vector<long> all(static_cast<std::size_t>(n));
  for (long j = 0; j < n; ++j) all[static_cast<std::size_t>(j)] = j;
  if (executor) {
    executor->execute(all, [&](long j) { return jobs(j); }, sink);
  } else {
    for (long j : all) sink(jobs(j));
  }
  TrackingTable table;
  std::string rows;
  for (long j = 0; j < n; ++j) {
    if (!seen[static_cast<std::size_t>(j)]) throw std::runtime_error("tracking job " + std::to_string(j) + " missing");
    if (j == 0) table.parameters = done[0].parameters;
    rows += done[static_cast<std::size_t>(j)].rows;
  }
  table.csv = csv_line(tracking_columns(table.parameters)) + rows;
  return table;
}

nlohmann::json tracking_run_json(const TrackingRun& run, const std::vector<std::string>& parameters) {
  nlohmann::json methods = nlohmann::json::array();
  for (const MethodSpec& m : run.methods) methods.push_back({{"name", m.name}, {"options", m.options}, {"label", m.id()}});
  return {{"scenario", to_json(run.spec)}, {"scenario_source", run.scenario_source},
          {"trials", run.trials}, {"seed", run.seed}, {"max_evaluations", run.options.max_evaluations},
          {"window_s", run.options.window_s}, {"methods", methods}, {"parameters", parameters}};
}

TrackingTable write_tracking_run(const TrackingJobs& jobs, const std::string& out_dir, WindowExecutor* executor,
                                 const std::function<void(long, long)>& progress) {
  TrackingTable table = tracking_table(jobs, executor, progress);
  write_file_atomically(out_dir + "/tracking.csv", table.csv);
  write_file_atomically(out_dir + "/run.json", tracking_run_json(jobs.run(), table.parameters).dump(1) + "\n");
  return table;
}

}  // namespace regbench::scenarios
