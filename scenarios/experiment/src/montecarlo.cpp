#include "regbench/scenarios/experiment/montecarlo.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "regbench/core/covariance.hpp"
#include "regbench/core/error.hpp"
#include "regbench/core/metrics.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/version.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/experiment/report.hpp"
#include "regbench/scenarios/experiment/truth_bound.hpp"
#include "regbench/scenarios/experiment/trial_columns.hpp"
#include "regbench/scenarios/solve/solve.hpp"

namespace regbench::scenarios {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char* kTrialsCsv = "trials.csv";
const char* kTraceCsv = "trace.csv";
const char* kTrialsJournal = "trials.partial.csv";
const char* kTraceJournal = "trace.partial.csv";
const char* kRunJson = "run.json";
const char* kSummaryJson = "summary.json";
const char* kSummaryMd = "summary.md";

std::string path_in(const std::string& dir, const char* name) { return (fs::path(dir) / name).string(); }

// Fixed columns of trials.csv, before the per-parameter ones.
const std::vector<std::string>& fixed_trial_columns() {
  using namespace columns;
  static const std::vector<std::string> c = [] {
    std::vector<std::string> v = {kGridPoint, kTrial, kSeed, kMethod, kStatus, kTermination, kEvaluations,
                                  kWallS, kObjective, kRank, kFullRank, kCondition, kNormError, kObsNormError,
                                  kResidualRmsBefore, kResidualRmsAfter, kResidualRmsTruth, kPairEpochs};
    for (const char* stage : kPairStages)
      for (const char* figure : kPairFigures) v.push_back(std::string(stage) + "_" + figure);
    return v;
  }();
  return c;
}

std::vector<std::string> param_names(const BiasLayout& layout) {
  std::vector<std::string> n;
  for (const auto& p : layout.parameters()) n.push_back(p.name);
  return n;
}

nlohmann::json methods_to_json(const std::vector<MethodSpec>& methods) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& m : methods)
    a.push_back({{"name", m.name}, {"label", m.id()}, {"options", m.options}});
  return a;
}

std::vector<std::string> labels_of(const nlohmann::json& run) {
  std::vector<std::string> l;
  for (const auto& m : run.at("methods")) l.push_back(m.at("label").get<std::string>());
  return l;
}

}  // namespace

namespace {

// run.json's bias parameters and grid points, each field checked.
void check_parameters_and_grid(FieldReader& root) {
  for (FieldReader p : root.at("parameters").items()) p.as_string();
  for (FieldReader g : root.at("grid_points").items()) {
    if (!g.is_object()) g.fail("expected an object with index, label and values");
    g.at("index").as_int();
    g.at("label").as_string();
    g.at("values").items();
  }
}

}  // namespace

nlohmann::json read_run_parameters_and_grid(const std::string& path) {
  const JsonDocument doc = read_json_document(path);
  FieldReader root = doc.root();
  if (!root.is_object()) root.fail("a run.json must be a JSON object");
  check_parameters_and_grid(root);
  return doc.value;
}

nlohmann::json read_run_json(const std::string& path) {
  const JsonDocument doc = read_json_document(path);
  FieldReader root = doc.root();
  if (!root.is_object()) root.fail("a run.json must be a JSON object");
  parse_scenario(root.at("scenario").json(), path, nullptr);  // the spec's own errors
  for (FieldReader m : root.at("methods").items()) {
    if (!m.is_object()) m.fail("expected an object with name, label and options");
    m.at("name").as_string();
    require_path_component(m.at("label").as_string(), path, m.child_path("label"));
    if (auto o = m.find("options"); o && !o->is_object() && !o->json().is_null()) o->fail("must be an object");
  }
  {
    FieldReader t = root.at("trials");
    try {
      require_trial_count(t.as_integer(), t.path());
    } catch (const InputError& e) {
      throw e.at(path, t.line());
    }
  }
  if (!root.at("seed").json().is_number_unsigned()) root.at("seed").fail("must be a non-negative integer");
  root.at("max_evaluations").as_integer();
  check_parameters_and_grid(root);
  return doc.value;
}

namespace {

// The parts of run.json that must agree for two directories to hold the same experiment.
nlohmann::json identity_of(const nlohmann::json& run) {
  nlohmann::json id = {{"scenario", run.at("scenario")}, {"methods", run.at("methods")},
                       {"seed", run.at("seed")}, {"max_evaluations", run.at("max_evaluations")}};
  if (run.contains("window")) id["window"] = run.at("window");  // only where set: older runs are unchanged
  return id;
}

BiasLayout layout_of(const ScenarioSpec& spec) { return BiasLayout(dataset_skeleton(spec).sensors); }

// The layout shared by every grid point (a sweep may not change which components are estimated).
BiasLayout common_layout(const std::vector<GridPoint>& grid, const std::string& file) {
  BiasLayout layout = layout_of(grid.front().spec);
  for (const auto& g : grid) {
    if (param_names(layout_of(g.spec)) != param_names(layout))
      throw InputError(file, 0, "sweep",
                       "grid point '" + g.label + "' changes the estimated components");
  }
  return layout;
}

nlohmann::json grid_json(const std::vector<GridPoint>& grid) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& g : grid) {
    nlohmann::json values = nlohmann::json::array();
    for (const auto& [p, v] : g.values) values.push_back({{"parameter", p}, {"value", v}});
    a.push_back({{"index", g.index}, {"label", g.label}, {"values", values}});
  }
  return a;
}

nlohmann::json run_json_of(const RunConfig& c, const std::vector<GridPoint>& grid,
                           const BiasLayout& layout) {
  nlohmann::json j;
  j["scenario_source"] = c.scenario_source;
  j["scenario"] = to_json(c.spec);
  j["methods"] = methods_to_json(c.methods);
  j["trials"] = c.trials;
  j["seed"] = c.seed;
  j["max_evaluations"] = c.max_evaluations;
  j["shard"] = std::to_string(c.shard_index) + "/" + std::to_string(c.shard_count);
  j["parameters"] = param_names(layout);
  j["grid_points"] = grid_json(grid);
  j["reference_method"] = kReferenceMethod;
  j["max_plots"] = c.max_plots;
  if (c.window) j["window"] = window_options_json(*c.window);
  j["regbench"] = build_identity();  // not part of identity_of: a run resumes across builds
  return j;
}

// Observability at the truth of trial 0 of every grid point, for the summary: that of the raw-plot
// bound under the simulated motion (truth_bound.hpp), with its model in words, and each
// parameter's search half-width (a bound wider than it gives no efficiency figure).
std::vector<nlohmann::json> observability_json(const std::vector<GridPoint>& grid,
                                               std::uint64_t seed, double max_plots) {
  std::vector<nlohmann::json> out;
  for (const auto& g : grid) {
    nlohmann::json o;
    try {
      const Simulation sim =
          simulate(g.spec, derive_seed(seed, static_cast<std::uint64_t>(g.index), 0), max_plots);
      const Problem problem(sim.dataset, g.spec.alignment);
      const RawPlotBound bound = truth_raw_plot_bound(problem, sim);
      const Observability& obs = bound.information;
      o["bound_model"] = bound.model;
      nlohmann::json half = nlohmann::json::object();
      for (const auto& p : problem.layout().parameters())
        half[p.name] = 0.5 * (p.bounds.upper - p.bounds.lower);
      o["search_half_width"] = half;
      o["rank"] = obs.rank;
      o["parameters"] = obs.num_parameters;
      o["full_rank"] = obs.full_rank;
      o["condition"] = std::isfinite(obs.condition) ? nlohmann::json(obs.condition) : nlohmann::json("inf");
      nlohmann::json un = nlohmann::json::array(), weak = nlohmann::json::array();
      for (const auto& d : obs.unobservable) un.push_back(d.words);
      for (const auto& d : obs.weak) weak.push_back(d.words);
      o["unobservable"] = un;
      o["weak"] = weak;
      o["epochs"] = problem.num_epochs();
      o["plots"] = sim.dataset.plots.size();
    } catch (const std::exception& e) {
      o["error"] = e.what();
    }
    out.push_back(o);
  }
  return out;
}

struct JobKey {
  int grid = 0;
  int trial = 0;
  bool operator<(const JobKey& o) const { return grid != o.grid ? grid < o.grid : trial < o.trial; }
};

// Where the records of each job lie in a set of CSV files of one header (the journal, or the
// finished files of run directories): byte ranges of consecutive records of the job. A job's rows
// are written together, so each job has one range per file, and the finished files are written
// by copying those ranges in job order — the rows are never held in memory, only this index
// (about 100 bytes per job).
struct Span {
  std::size_t file = 0;
  std::uint64_t begin = 0, end = 0;
  long line = 0;  // of the first record
};
struct JobRecords {
  std::vector<Span> trials, trace;
  std::vector<int> rows_per_method;  // trials rows per method label; complete when all are 1
  bool unknown_method = false;
};
using JobIndex = std::map<JobKey, JobRecords>;

// A job is done when each method has its one trials row; trace rows alone (the journal gets them
// first) are the remains of an interrupted job.
bool complete(const JobRecords& r) {
  if (r.unknown_method || r.rows_per_method.empty()) return false;
  for (int n : r.rows_per_method)
    if (n != 1) return false;
  return true;
}

void extend(std::vector<Span>& spans, std::size_t file, std::uint64_t begin, std::uint64_t end, long line) {
  if (!spans.empty() && spans.back().file == file && spans.back().end == begin)
    spans.back().end = end;
  else
    spans.push_back({file, begin, end, line});
}

// Adds the records of `path` (file number `file`) to `index`: trials rows when `trials`, else
// trace rows. The header must be `columns`.
void index_file(JobIndex& index, std::size_t file, const std::string& path, bool trials,
                const std::vector<std::string>& columns, const std::vector<std::string>& labels,
                bool tolerate_truncated_tail) {
  CsvReader in(path, tolerate_truncated_tail);
  if (in.header() != columns)
    throw InputError(path, 1, "", "columns differ from this run's (another version or experiment)");
  const int cg = in.require_column(columns::kGridPoint), ct = in.require_column(columns::kTrial),
            cm = in.require_column(columns::kMethod);
  std::map<std::string, std::size_t> label_index;
  for (std::size_t i = 0; i < labels.size(); ++i) label_index[labels[i]] = i;
  std::vector<std::string> row;
  while (in.next(row)) {
    const JobKey key{static_cast<int>(parse_long_cell(row[cg])), static_cast<int>(parse_long_cell(row[ct]))};
    JobRecords& r = index[key];
    if (trials) {
      if (r.rows_per_method.empty()) r.rows_per_method.assign(labels.size(), 0);
      const auto it = label_index.find(row[cm]);
      if (it == label_index.end())
        r.unknown_method = true;
      else
        ++r.rows_per_method[it->second];
    }
    extend(trials ? r.trials : r.trace, file, in.record_begin(), in.record_end(), in.record_line());
  }
}

// Keeps the complete jobs only.
void drop_incomplete(JobIndex& index) {
  for (auto it = index.begin(); it != index.end();)
    it = complete(it->second) ? std::next(it) : index.erase(it);
}

// Writes header + the jobs' records (trials or trace) in job order to `path`, atomically.
void write_in_job_order(const std::string& path, const std::vector<std::string>& header,
                        const JobIndex& index, const std::vector<std::string>& sources, bool trials) {
  std::vector<std::ifstream> in;
  for (const auto& s : sources) {
    in.emplace_back(s, std::ios::binary);
    if (!in.back()) throw InputError(s, 0, "", "cannot open file");
  }
  AtomicFile out(path);
  out.stream() << csv_line(header);
  std::vector<char> buffer(1 << 16);
  for (const auto& [key, records] : index) {
    for (const Span& sp : trials ? records.trials : records.trace) {
      std::ifstream& src = in[sp.file];
      src.clear();
      src.seekg(static_cast<std::streamoff>(sp.begin));
      for (std::uint64_t left = sp.end - sp.begin; left > 0;) {
        const auto n = static_cast<std::streamsize>(std::min<std::uint64_t>(left, buffer.size()));
        if (!src.read(buffer.data(), n)) throw InputError(sources[sp.file], 0, "", "read failed");
        out.stream().write(buffer.data(), n);
        left -= static_cast<std::uint64_t>(n);
      }
    }
  }
  out.commit();
}

// Writes the finished files of a run directory from the complete jobs of `index` (records in
// trials_sources / trace_sources), then removes the journal.
void finish_directory(const std::string& dir, const nlohmann::json& run, JobIndex index,
                      const std::vector<std::string>& trials_sources,
                      const std::vector<std::string>& trace_sources,
                      const std::vector<std::string>& trial_header,
                      const std::vector<std::string>& trace_header, bool write_summary) {
  write_in_job_order(path_in(dir, kTraceCsv), trace_header, index, trace_sources, false);
  write_in_job_order(path_in(dir, kTrialsCsv), trial_header, index, trials_sources, true);
  index = JobIndex{};  // the summary's samples need the memory
  if (write_summary) {
    const ScenarioSpec spec = parse_scenario(run.at("scenario"), path_in(dir, kRunJson));
    const auto obs = observability_json(expand_sweep(spec), run.at("seed").get<std::uint64_t>(),
                                        run.value("max_plots", kDefaultMaxPlots));
    const nlohmann::json summary =
        summarise(path_in(dir, kTrialsCsv), path_in(dir, kTraceCsv), run, obs);
    write_file_atomically(path_in(dir, kSummaryJson), summary.dump(2) + "\n");
    write_file_atomically(path_in(dir, kSummaryMd), summary_markdown(summary));
  }
  std::error_code ec;
  fs::remove(path_in(dir, kTrialsJournal), ec);
  fs::remove(path_in(dir, kTraceJournal), ec);
}

// A progress bar on stderr: done/total, rate, time left. Redrawn at most 10 times a second.
class Progress {
 public:
  Progress(long total, long already, bool enabled)
      : total_(total), done_(already), start_done_(already), enabled_(enabled),
        start_(std::chrono::steady_clock::now()) {
    if (enabled_) draw(true);
  }
  void step() {
    ++done_;
    if (enabled_) draw(done_ == total_);
  }
  void finish() {
    if (enabled_) std::fputc('\n', stderr);
  }

 private:
  static std::string clock(double s) {
    if (!std::isfinite(s)) return "--:--";
    const long t = std::lround(s);
    char buf[32];
    if (t >= 3600)
      std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
    else
      std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
    return buf;
  }
  void draw(bool force) {
    const auto now = std::chrono::steady_clock::now();
    if (!force && now - last_ < std::chrono::milliseconds(100)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? static_cast<double>(done_ - start_done_) / elapsed : 0.0;
    const double left = rate > 0 ? static_cast<double>(total_ - done_) / rate : kNaN;
    const int width = 30;
    const int filled = total_ > 0 ? static_cast<int>(width * done_ / total_) : width;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r[%s] %ld/%ld trials  %.2f/s  elapsed %s  left %s ", bar.c_str(), done_,
                 total_, rate, clock(elapsed).c_str(), clock(left).c_str());
    std::fflush(stderr);
  }
  long total_, done_, start_done_;
  bool enabled_;
  std::chrono::steady_clock::time_point start_, last_{};
};

}  // namespace

void apply_run_keys(RunConfig& c);

void apply_run_section(RunConfig& c) {
  try {
    apply_run_keys(c);
  } catch (const InputError& e) {
    throw e.at(c.spec.file, line_of(c.spec.lines.get(), e.field()));  // the line of the field
  }
}

std::uint64_t run_seed(const ScenarioSpec& spec) {
  RunConfig c;
  c.spec = spec;
  apply_run_section(c);
  return c.seed;
}

void apply_run_keys(RunConfig& c) {
  const nlohmann::json& run = c.spec.run;
  if (run.is_null()) return;
  const std::string& file = c.spec.file;
  if (!run.is_object()) throw InputError(file, 0, "run", "must be an object");
  for (auto it = run.begin(); it != run.end(); ++it) {
    const std::string& k = it.key();
    const std::string field = "run." + k;
    const auto& v = it.value();
    if (k == "trials") {
      if (!v.is_number_integer()) throw InputError(file, 0, field, "must be an integer");
      // An unsigned beyond a long reads as negative: refused by the range check like any other.
      require_trial_count(v.get<long>(), field);
      require_job_count(grid_size(c.spec), v.get<long>(), field);
      c.trials = static_cast<int>(v.get<long>());
    } else if (k == "seed") {
      if (!v.is_number_unsigned()) throw InputError(file, 0, field, "must be a non-negative integer");
      c.seed = v.get<std::uint64_t>();
    } else if (k == "max_evaluations") {
      if (!v.is_number_integer()) throw InputError(file, 0, field, "must be an integer");
      require_evaluation_budget(v.get<long>(), field);
      c.max_evaluations = v.get<long>();
    } else if (k == "methods") {
      c.methods = parse_method_json(v, file, field);
    } else if (k == "window") {
      c.window = parse_window_options(v, field);
      c.window->names.file = file, c.window->names.line = line_of(c.spec.lines.get(), field);
    } else {
      throw InputError(file, 0, field, "unknown key (trials, seed, max_evaluations, methods, window)");
    }
  }
}

void require_trial_count(long trials, const std::string& field) {
  if (trials < 1 || trials > kMaxTrials)
    throw InputError("", 0, field, "must be an integer in [1, " + std::to_string(kMaxTrials) + "], not " +
                                       std::to_string(trials));
}

void require_job_count(long grid_points, long trials, const std::string& field) {
  if (grid_points > kMaxJobs / std::max(trials, 1L))
    throw InputError("", 0, field,
                     std::to_string(grid_points) + " grid points x " + std::to_string(trials) + " trials exceed " +
                         std::to_string(kMaxJobs) + " jobs per run; split the sweep or use fewer trials");
}

// ---- one job --------------------------------------------------------------------------------------

std::vector<double> error_scales(const Problem& problem, const std::vector<double>& crlb_sigma) {
  std::vector<double> s;
  const auto& layout = problem.layout();
  for (int k = 0; k < layout.size(); ++k) {
    const auto& p = layout.parameter(k);
    double v = k < static_cast<int>(crlb_sigma.size()) ? crlb_sigma[k] : kNaN;
    if (!(std::isfinite(v) && v > 0)) {
      const Sensor& sensor = problem.sensors()[p.sensor];
      switch (p.component) {
        case BiasComponent::kRange: v = sensor.sigma.range_m; break;
        case BiasComponent::kAzimuth: v = sensor.sigma.azimuth_deg; break;
        case BiasComponent::kElevation: v = sensor.sigma.elevation_deg; break;
        case BiasComponent::kRangeGain: v = 1e-4; break;
        case BiasComponent::kTime: v = 0.1; break;
      }
      if (!(v > 0)) v = 1.0;
    }
    s.push_back(v);
  }
  return s;
}

double normalised_error(const std::vector<double>& error, const std::vector<double>& scales) {
  if (error.empty()) return 0.0;
  double sum = 0.0;
  for (std::size_t k = 0; k < error.size(); ++k) sum += (error[k] / scales[k]) * (error[k] / scales[k]);
  return std::sqrt(sum / static_cast<double>(error.size()));
}

std::vector<std::string> trial_columns(const BiasLayout& layout, bool varying, bool windowed) {
  std::vector<std::string> c = fixed_trial_columns();
  for (const auto& p : layout.parameters())
    for (const char* pre : {columns::kTrue, columns::kEst, columns::kErr, columns::kObsErr, columns::kCrlbSigma,
                            columns::kEpochCrlbSigma, columns::kSd})
      c.push_back(pre + p.name);
  if (varying)
    for (const auto& p : layout.parameters())
      for (const char* pre : {columns::kTrueMin, columns::kTrueMax}) c.push_back(pre + p.name);
  if (windowed) c.insert(c.end(), window_test_columns().begin(), window_test_columns().end());
  c.push_back(columns::kMessage);
  return c;
}

std::vector<std::string> trace_columns(const BiasLayout& layout) {
  using namespace columns;
  std::vector<std::string> c = {kGridPoint, kTrial, kMethod, kEvaluations, kObjective, kNormError, kObsNormError};
  for (const auto& p : layout.parameters()) c.push_back(kErr + p.name);
  return c;
}

const std::vector<std::string>& timing_columns() {
  static const std::vector<std::string> c = {columns::kWallS};
  return c;
}

bool bias_varies(const std::vector<GridPoint>& grid) {
  return std::any_of(grid.begin(), grid.end(), [](const GridPoint& g) { return g.spec.has_bias_variation(); });
}

namespace {

// Everything of a trial that does not depend on the method; NaN where the trial could not be set
// up (`error` says why, and `problem` is empty).
struct TrialSetup {
  std::optional<Problem> problem;
  std::string error;
  // crlb: the raw-plot bound under the simulated motion; epoch_crlb: the epoch model's figure.
  std::vector<double> truth, crlb, epoch_crlb, scales;
  std::vector<double> truth_min, truth_max;  // of b(t), when it varies
  std::optional<Observability> obs;
  double rms_before = kNaN, rms_truth = kNaN;
  PairFigures before;
};

// Stage 1 of a job: simulate the trial, build its Problem and score the truth (the bounds, the
// residuals before registration and at the true biases).
TrialSetup set_up_trial(const GridPoint& point, std::uint64_t seed, const RunConfig& config, int np, bool varying) {
  TrialSetup t;
  const std::vector<double> nan_params(static_cast<std::size_t>(np), kNaN);
  t.truth = t.crlb = t.epoch_crlb = t.truth_min = t.truth_max = nan_params;
  try {
    Simulation sim = simulate(point.spec, seed, config.max_plots);
    t.problem.emplace(std::move(sim.dataset), point.spec.alignment);
    const Problem& problem = *t.problem;
    t.truth = problem.layout().to_params(sim.biases);
    if (varying) {
      t.truth_min = problem.layout().to_params(sim.biases_vary() ? sim.bias_min : sim.biases);
      t.truth_max = problem.layout().to_params(sim.biases_vary() ? sim.bias_max : sim.biases);
    }
    t.obs = truth_raw_plot_bound(problem, sim).information;
    t.crlb = t.obs->crlb_sigma;
    t.epoch_crlb = analyse_observability(problem, sim.biases).crlb_sigma;
    t.scales = error_scales(problem, t.crlb);
    const Biases zero(static_cast<std::size_t>(problem.num_sensors()));
    t.rms_before = residual_rms(problem, zero);
    t.rms_truth = residual_rms(problem, sim.biases);
    if (problem.num_sensors() >= 2) t.before = pair_figures(problem, zero, 0, 1);
  } catch (const std::exception& e) {
    t.problem.reset();
    t.error = std::string("trial set-up failed: ") + e.what();
  }
  return t;
}

// A method's answer against the truth; NaN unless the method succeeded.
struct MethodScore {
  std::vector<double> est, err, oerr, sd;
  double norm = kNaN, onorm = kNaN, rms_after = kNaN;
  PairFigures after;
  bool have_after = false;
};

// Stage 2 of a job, per method: the errors (all, and on the observable subspace), the residuals
// after registration, the pair figures and the method's own σ.
MethodScore score_method(const TrialSetup& t, const MethodRun& run, int np) {
  const std::vector<double> nan_params(static_cast<std::size_t>(np), kNaN);
  MethodScore s;
  s.est = run.ok ? run.result.params : nan_params;
  s.err = s.oerr = s.sd = nan_params;
  if (!run.ok) return s;
  const Result& r = run.result;
  const Problem& problem = *t.problem;
  s.err = parameter_error(s.est, t.truth);
  s.oerr = observable_error(*t.obs, s.err);
  s.norm = normalised_error(s.err, t.scales);
  s.onorm = normalised_error(s.oerr, t.scales);
  s.rms_after = residual_rms(problem, r.biases);
  if (problem.num_sensors() >= 2) {
    s.after = pair_figures(problem, r.biases, 0, 1);
    s.have_after = true;
  }
  if (r.covariance && r.covariance->rows() == np && r.covariance->cols() == np) {
    const std::vector<double> sd = covariance_sigmas(*r.covariance);  // NaN where unknown
    for (int k = 0; k < np; ++k) s.sd[k] = sd[static_cast<std::size_t>(k)];
  }
  return s;
}

// Stage 3, per method: its trials.csv row (the columns of trial_columns, in order).
std::string trial_row(const GridPoint& point, int trial, std::uint64_t seed, const TrialSetup& t,
                      const MethodRun& run, const MethodScore& s, bool varying,
                      const std::optional<WindowTests>& window) {
  const int np = static_cast<int>(s.est.size());
  const bool ok = run.ok;
  const Result& r = run.result;
  const bool have_problem = t.problem.has_value();
  const std::optional<Observability>& obs = t.obs;
  std::vector<std::string> row;
  row.reserve(fixed_trial_columns().size() + static_cast<std::size_t>(7 * np) + 1);
  auto num = [&](double v) { row.push_back(cell(v)); };
  row.push_back(cell(point.index));
  row.push_back(cell(trial));
  row.push_back(cell(seed));
  row.push_back(run.label);
  row.push_back(ok ? "ok" : "error");
  row.push_back(termination_name(ok ? r.termination : Termination::kFailed));
  row.push_back(cell(ok ? r.evaluations : 0L));
  num(run.wall_s);
  num(ok ? r.objective : kNaN);
  row.push_back(obs ? cell(obs->rank) : "nan");
  row.push_back(obs ? cell(obs->full_rank) : "nan");
  num(obs ? obs->condition : kNaN);
  num(s.norm);
  num(s.onorm);
  num(t.rms_before);
  num(s.rms_after);
  num(t.rms_truth);
  row.push_back(cell(t.before.epochs));
  num(have_problem ? t.before.range_mean_m : kNaN);
  num(have_problem ? t.before.range_rms_m : kNaN);
  num(have_problem ? t.before.azimuth_mean_deg : kNaN);
  num(have_problem ? t.before.azimuth_rms_deg : kNaN);
  num(s.have_after ? s.after.range_mean_m : kNaN);
  num(s.have_after ? s.after.range_rms_m : kNaN);
  num(s.have_after ? s.after.azimuth_mean_deg : kNaN);
  num(s.have_after ? s.after.azimuth_rms_deg : kNaN);
  for (int k = 0; k < np; ++k) {
    num(t.truth[k]);
    num(s.est[k]);
    num(s.err[k]);
    num(s.oerr[k]);
    num(t.crlb[k]);
    num(t.epoch_crlb[k]);
    num(s.sd[k]);
  }
  if (varying)
    for (int k = 0; k < np; ++k) {
      num(t.truth_min[k]);
      num(t.truth_max[k]);
    }
  std::string msg = r.message;
  if (window) {
    for (double v : window->values) num(v);
    if (!window->note.empty()) msg += (msg.empty() ? "" : "; ") + window->note;
  }
  std::replace(msg.begin(), msg.end(), '\n', ' ');
  row.push_back(msg);
  return csv_line(row);
}

// Stage 3, per successful method: its trace.csv rows, in order of evaluations (stable), as the
// finished trace.csv promises.
std::string trace_rows(const GridPoint& point, int trial, const TrialSetup& t, const MethodRun& run, int np) {
  std::string out;
  std::vector<const TracePoint*> trace;
  for (const TracePoint& tp : run.result.trace) trace.push_back(&tp);
  std::stable_sort(trace.begin(), trace.end(), [](const TracePoint* a, const TracePoint* b) {
    return a->evaluations < b->evaluations;
  });
  for (const TracePoint* in_order : trace) {
    const TracePoint& tp = *in_order;
    if (static_cast<int>(tp.params.size()) != np) continue;
    const auto te = parameter_error(tp.params, t.truth);
    const auto to = observable_error(*t.obs, te);
    std::vector<std::string> row = {cell(point.index), cell(trial), run.label, cell(tp.evaluations),
                                    cell(tp.objective), cell(normalised_error(te, t.scales)),
                                    cell(normalised_error(to, t.scales))};
    for (double e : te) row.push_back(cell(e));
    out += csv_line(row);
  }
  return out;
}

}  // namespace

JobRows run_job(const GridPoint& point, int trial, const RunConfig& config, const BiasLayout& layout,
                bool varying) {
  JobRows out;
  const std::uint64_t seed =
      derive_seed(config.seed, static_cast<std::uint64_t>(point.index), static_cast<std::uint64_t>(trial));
  const int np = layout.size();
  const TrialSetup setup = set_up_trial(point, seed, config, np, varying);
  for (const MethodSpec& m : config.methods) {
    MethodRun run;
    run.label = m.id();
    if (setup.problem) {
      run = run_method(*setup.problem, m, config.max_evaluations, seed, 1, &*setup.obs);
    } else {
      run.result.message = setup.error;
    }
    if (!run.ok) ++out.failures;
    std::optional<WindowTests> window;
    if (config.window)
      window = setup.problem ? window_tests(setup.problem->dataset(), m, point.spec.alignment, *config.window,
                                            config.max_evaluations, seed)
                             : WindowTests{std::vector<double>(window_test_columns().size(), kNaN), ""};
    out.trials += trial_row(point, trial, seed, setup, run, score_method(setup, run, np), varying, window);
    if (run.ok) out.trace += trace_rows(point, trial, setup, run, np);
  }
  return out;
}

// ---- the driver -----------------------------------------------------------------------------------

namespace {

// The default executor: `threads` threads take the pending jobs in order; the first error stops
// them all and is rethrown.
class ThreadExecutor final : public JobExecutor {
 public:
  explicit ThreadExecutor(int threads) : threads_(threads) {}
  void execute(const std::vector<long>& pending, const std::function<JobRows(long)>& run,
               const std::function<void(const JobRows&)>& sink) override {
    std::mutex mutex;
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::atomic<bool> stop{false};
    auto worker = [&] {
      while (!stop.load()) {
        const std::size_t i = next.fetch_add(1);
        if (i >= pending.size()) return;
        try {
          sink(run(pending[i]));
        } catch (...) {
          std::lock_guard<std::mutex> lock(mutex);
          if (!failure) failure = std::current_exception();
          stop = true;
        }
      }
    };
    const int n = std::max(1, std::min<int>(threads_, static_cast<int>(pending.size())));
    if (n == 1) {
      worker();
    } else {
      std::vector<std::thread> pool;
      for (int t = 0; t < n; ++t) pool.emplace_back(worker);
      for (auto& t : pool) t.join();
    }
    if (failure) std::rethrow_exception(failure);
  }

 private:
  int threads_;
};

}  // namespace

JobRunner::JobRunner(const RunConfig& config)
    : config_(config), grid_(expand_sweep(config.spec)), layout_(common_layout(grid_, config.spec.file)),
      bias_varies_(bias_varies(grid_)) {
  config_.executor = nullptr;
}

JobRows JobRunner::operator()(long job) const {
  if (job < 0 || job >= num_jobs()) throw std::out_of_range("job " + std::to_string(job) + " out of range");
  return run_job(grid_[static_cast<std::size_t>(job / config_.trials)], static_cast<int>(job % config_.trials),
                 config_, layout_, bias_varies_);
}

void check_first_trial(const GridPoint& point, const std::vector<MethodSpec>& methods,
                       const std::optional<WindowOptions>& window, std::uint64_t seed, long max_evaluations,
                       double max_plots, const std::function<WindowWork(const WindowedSolve&)>& window_work) {
  std::optional<Problem> problem;
  try {
    Simulation sim = simulate(point.spec, derive_seed(seed, static_cast<std::uint64_t>(point.index), 0), max_plots);
    problem.emplace(std::move(sim.dataset), point.spec.alignment);
  } catch (const std::exception&) {
    return;
  }
  const std::string trial = "trial 0" + (point.label.empty() ? "" : " of " + excerpt(point.label));
  if (window) try {
      SolveRequest request;  // what the windows' work depends on: the methods
      request.methods = methods;
      const WindowedSolve windows(problem->dataset(), request, *window);  // checks the window's length
      std::vector<long> all(static_cast<std::size_t>(windows.count()));
      for (long w = 0; w < windows.count(); ++w) all[static_cast<std::size_t>(w)] = w;
      check_window_work(window_work ? window_work(windows) : windows.work(all), *window);
    } catch (const InputError& e) {
      throw e.context(trial);
    }
  Budget budget;
  budget.max_evaluations = max_evaluations;
  for (const MethodSpec& m : methods) {
    try {
      MethodRegistry::instance().create(m.name, m.options)->check(*problem, budget);
    } catch (const InputError& e) {
      throw e.context("method '" + m.id() + "' on " + trial);
    }
  }
}

namespace {

// The run's own checks, before anything is simulated or written: counts, budget, shard, and every
// method's options and name.
void check_run_config(const RunConfig& config) {
  const std::string& dir = config.out_dir;
  if (dir.empty()) throw InputError("", 0, "--out", "no output directory");
  if (config.methods.empty()) throw InputError("", 0, "--methods", "no method to run");
  require_trial_count(config.trials, "--trials");
  require_thread_count(config.threads, "--threads");
  require_evaluation_budget(config.max_evaluations, "--max-evaluations");
  require_job_count(grid_size(config.spec), config.trials, "--trials");
  if (config.shard_count < 1 || config.shard_index < 1 || config.shard_index > config.shard_count)
    throw InputError("", 0, "--shard", "must be K/N with 1 <= K <= N");
  for (const auto& m : config.methods) {
    MethodRegistry::instance().create(m.name, m.options);  // option errors before any file
    require_path_component(m.id(), "", "--methods");         // a label names IOH folders
  }
  require_distinct_methods(config.methods, "--methods");
  // None of the run's files in DIR is its scenario file, --force or not (whether DIR may be written
  // at all is the journal's rule: open_journal).
  std::error_code ec;
  if (fs::is_directory(dir, ec))
    check_output({dir, "--out", OutputTarget::Kind::kDirectory, true, {config.scenario_source},
                  {kRunJson, kTrialsCsv, kTraceCsv, kTrialsJournal, kTraceJournal, kSummaryJson, kSummaryMd}});
}

// Every grid point's trial size against --max-plots, naming the sweep point that is too large.
void check_grid_sizes(const std::vector<GridPoint>& grid, const RunConfig& config) {
  for (const GridPoint& g : grid) {
    try {
      check_size(g.spec, config.max_plots);
    } catch (const InputError& e) {
      if (g.label.empty()) throw;
      throw e.context("at sweep point " + std::to_string(g.index) + " (" + excerpt(g.label) + ")");
    }
  }
}

// Creates the directory and the journal: new (after removing a replaced run's files) or, with
// --resume, rewritten with the complete jobs already there in job order. Returns those jobs.
std::set<JobKey> open_journal(const RunConfig& config, const nlohmann::json& run,
                              const std::vector<std::string>& labels, const std::vector<std::string>& tcols,
                              const std::vector<std::string>& rcols) {
  const std::string& dir = config.out_dir;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) throw InputError(dir, 0, "--out", "cannot create the directory");
  const std::string run_path = path_in(dir, kRunJson);
  const std::string tj = path_in(dir, kTrialsJournal), rj = path_in(dir, kTraceJournal);
  const bool has_journal = fs::exists(tj), has_finished = fs::exists(path_in(dir, kTrialsCsv));

  if ((has_journal || has_finished) && !config.resume && !config.overwrite)
    throw InputError(dir, 0, "--out",
                     "already holds a run; use --resume to continue it or --force to replace it");
  // The journal starts with the complete jobs of what is there (resume), in job order.
  JobIndex done_index;
  if (config.resume && (has_journal || has_finished)) {
    if (!fs::exists(run_path)) throw InputError(run_path, 0, "", "missing: cannot resume");
    const nlohmann::json old = read_run_json(run_path);
    if (identity_of(old) != identity_of(run))
      throw InputError(run_path, 0, "",
                       "the directory holds a different experiment (scenario, methods, seed or "
                       "budget differ); cannot resume it");
    const std::string tsrc = has_journal ? tj : path_in(dir, kTrialsCsv);
    const std::string rsrc = has_journal ? rj : path_in(dir, kTraceCsv);
    index_file(done_index, 0, tsrc, true, tcols, labels, true);
    if (fs::exists(rsrc)) index_file(done_index, 0, rsrc, false, rcols, labels, true);
    drop_incomplete(done_index);
    // The summary counts the trials of the run; a journal with more would be summarised whole.
    int trials_held = 0;
    for (const auto& [key, records] : done_index) trials_held = std::max(trials_held, key.trial + 1);
    if (trials_held > config.trials)
      throw InputError(dir, 0, "--trials",
                       "the directory already holds trials up to " + std::to_string(trials_held) +
                           " per grid point; resume with --trials " + std::to_string(trials_held) +
                           " or more (or --force to start again with " + std::to_string(config.trials) + ")");
    write_file_atomically(run_path, run.dump(2) + "\n");
    // Trace first: a job counts as done once its trial rows are in the journal.
    if (fs::exists(rsrc))
      write_in_job_order(rj, rcols, done_index, {rsrc}, false);
    else
      write_file_atomically(rj, csv_line(rcols));
    write_in_job_order(tj, tcols, done_index, {tsrc}, true);
  } else {
    for (const char* f : {kTrialsCsv, kTraceCsv, kTrialsJournal, kTraceJournal, kSummaryJson, kSummaryMd})
      fs::remove(path_in(dir, f), ec);
    write_file_atomically(run_path, run.dump(2) + "\n");
    write_file_atomically(rj, csv_line(rcols));
    write_file_atomically(tj, csv_line(tcols));
  }
  if (has_finished && config.resume) {
    fs::remove(path_in(dir, kTrialsCsv), ec);
    fs::remove(path_in(dir, kTraceCsv), ec);
    fs::remove(path_in(dir, kSummaryJson), ec);
    fs::remove(path_in(dir, kSummaryMd), ec);
  }
  std::set<JobKey> done;
  for (const auto& [key, records] : done_index) done.insert(key);
  done_index.clear();
  return done;
}

// The jobs of this shard not yet done, in job order; counts them into stats.
std::vector<long> pending_jobs(const RunConfig& config, std::size_t grid_points, const std::set<JobKey>& done,
                               RunStats& stats) {
  std::vector<long> pending;
  const long total = static_cast<long>(grid_points) * config.trials;
  for (long j = 0; j < total; ++j) {
    if (j % config.shard_count != config.shard_index - 1) continue;
    ++stats.jobs_total;
    const JobKey key{static_cast<int>(j / config.trials), static_cast<int>(j % config.trials)};
    if (done.count(key)) {
      ++stats.jobs_skipped;
      continue;
    }
    pending.push_back(j);
  }
  return pending;
}

// Runs the pending jobs on the executor, appending each job's rows to the journal as it finishes
// (trace first: a job counts as done once its trial rows are in).
void run_into_journal(const RunConfig& config, const std::vector<GridPoint>& grid, const BiasLayout& layout,
                      bool varies, const std::vector<long>& pending, RunStats& stats) {
  const std::string tj = path_in(config.out_dir, kTrialsJournal), rj = path_in(config.out_dir, kTraceJournal);
  std::ofstream tout(tj, std::ios::app | std::ios::binary), rout(rj, std::ios::app | std::ios::binary);
  if (!tout || !rout) throw InputError(tj, 0, "", "cannot append to the journal");
  if (config.jobs_done) config.jobs_done->store(stats.jobs_skipped);
  const bool show = config.progress == 1 || (config.progress < 0 && ::isatty(fileno(stderr)));
  Progress progress(stats.jobs_total, stats.jobs_skipped, show);
  std::mutex mutex;
  auto sink = [&](const JobRows& rows) {
    std::lock_guard<std::mutex> lock(mutex);
    rout << rows.trace;  // trace first: a job counts as done once its trial rows are in
    rout.flush();
    tout << rows.trials;
    tout.flush();
    if (!tout || !rout) throw InputError(tj, 0, "", "write to the journal failed");
    stats.failures += rows.failures;
    ++stats.jobs_run;
    if (config.jobs_done) config.jobs_done->store(stats.jobs_skipped + stats.jobs_run);
    progress.step();
  };
  auto run_one = [&](long j) {
    if (config.cancel && config.cancel->load()) throw RunCancelled();
    return run_job(grid[static_cast<std::size_t>(j / config.trials)], static_cast<int>(j % config.trials),
                   config, layout, varies);
  };
  ThreadExecutor threads(config.threads);
  try {
    (config.executor ? *config.executor : static_cast<JobExecutor&>(threads)).execute(pending, run_one, sink);
  } catch (...) {
    progress.finish();
    throw;  // the journal stays for --resume
  }
  progress.finish();
  tout.close();
  rout.close();
}

}  // namespace

RunStats run_monte_carlo(const RunConfig& config) {
  const auto t0 = std::chrono::steady_clock::now();
  check_run_config(config);
  const std::vector<GridPoint> grid = expand_sweep(config.spec);
  check_grid_sizes(grid, config);
  const BiasLayout layout = common_layout(grid, config.spec.file);
  check_first_trial(grid.front(), config.methods, config.window, config.seed, config.max_evaluations, config.max_plots);
  const nlohmann::json run = run_json_of(config, grid, layout);
  const std::vector<std::string> labels = labels_of(run);
  const bool varies = bias_varies(grid);
  const auto tcols = trial_columns(layout, varies, config.window.has_value()), rcols = trace_columns(layout);
  const std::set<JobKey> done = open_journal(config, run, labels, tcols, rcols);
  RunStats stats;
  const std::vector<long> pending = pending_jobs(config, grid.size(), done, stats);
  run_into_journal(config, grid, layout, varies, pending, stats);

  const std::string& dir = config.out_dir;
  const std::string tj = path_in(dir, kTrialsJournal), rj = path_in(dir, kTraceJournal);
  JobIndex index;
  index_file(index, 0, tj, true, tcols, labels, false);
  index_file(index, 0, rj, false, rcols, labels, false);
  drop_incomplete(index);
  finish_directory(dir, run, std::move(index), {tj}, {rj}, tcols, rcols, config.write_summary);
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return stats;
}

namespace {

// The bytes of a job's records (its spans in `sources`), as CSV text.
std::string records_text(const std::vector<Span>& spans, const std::vector<std::string>& sources) {
  std::string text;
  for (const Span& sp : spans) {
    std::ifstream in(sources[sp.file], std::ios::binary);
    std::string part(sp.end - sp.begin, '\0');
    in.seekg(static_cast<std::streamoff>(sp.begin));
    if (!in.read(part.data(), static_cast<std::streamsize>(part.size())))
      throw InputError(sources[sp.file], 0, "", "read failed");
    text += part;
  }
  return text;
}

std::string job_words(const JobKey& key) {
  return "grid point " + std::to_string(key.grid) + ", trial " + std::to_string(key.trial);
}

// A finished trials.csv has one row per method for each of its jobs (a method that failed writes
// its row, status "error"): a repeated or a missing row, or a method run.json does not name, is
// damage (an incomplete job is what an interrupted journal leaves, never a finished file).
void check_finished_rows(const JobIndex& here, const std::string& path, const std::vector<std::string>& labels) {
  for (const auto& [key, r] : here) {
    const long line = r.trials.empty() ? 0 : r.trials.front().line;
    if (r.unknown_method)
      throw InputError(path, line, columns::kMethod, job_words(key) + ": a method run.json does not name");
    for (std::size_t m = 0; m < r.rows_per_method.size(); ++m) {
      if (r.rows_per_method[m] > 1)
        throw InputError(path, line, columns::kMethod, job_words(key) + ": " + std::to_string(r.rows_per_method[m]) +
                                                           " rows of method " + labels[m] + " (a damaged trials.csv)");
      if (r.rows_per_method[m] == 0)
        throw InputError(path, line, columns::kMethod,
                         job_words(key) + ": no row of method " + labels[m] +
                             " (a damaged trials.csv: a method that fails still writes its row)");
    }
  }
}

// Two directories that both hold a job must hold the same results for it, timing columns excepted:
// otherwise which copy the merge keeps would depend on the order the directories are given in.
void check_overlap_agrees(const JobIndex& index, const JobIndex& here, const std::vector<std::string>& sources,
                          const std::vector<std::string>& header) {
  const auto& timing = timing_columns();
  const int cm = static_cast<int>(std::find(header.begin(), header.end(), columns::kMethod) - header.begin());
  for (const auto& [key, r] : here) {
    const auto it = index.find(key);
    if (it == index.end()) continue;
    const Span &first = it->second.trials.front(), &now = r.trials.front();
    const CsvTable a = parse_csv(csv_line(header) + records_text(it->second.trials, sources), sources[first.file]);
    const CsvTable b = parse_csv(csv_line(header) + records_text(r.trials, sources), sources[now.file]);
    for (std::size_t i = 0; i < a.rows.size() && i < b.rows.size(); ++i)
      for (std::size_t k = 0; k < header.size(); ++k)
        if (a.rows[i][k] != b.rows[i][k] && std::find(timing.begin(), timing.end(), header[k]) == timing.end())
          throw InputError(sources[now.file], now.line, header[k],
                           job_words(key) + ", method " + b.rows[i][static_cast<std::size_t>(cm)] + ": '" +
                               excerpt(b.rows[i][k]) + "' against '" + excerpt(a.rows[i][k]) + "' in " +
                               sources[first.file] + " (line " + std::to_string(first.line) +
                               "): the directories hold other results for the same trial; merge the shards "
                               "of one run, or runs of disjoint trials");
  }
}

}  // namespace

long merge_runs(const std::string& out_dir, const std::vector<std::string>& run_dirs, bool overwrite) {
  if (run_dirs.empty()) throw InputError("", 0, "merge", "no run directory given");
  for (const auto& d : run_dirs) {
    std::error_code ec;
    if (fs::equivalent(out_dir, d, ec))
      throw InputError(out_dir, 0, "OUT_DIR", "is one of the run directories being merged (" + d +
                                                  "): merge into a new directory");
  }
  if (!overwrite && (fs::exists(path_in(out_dir, kRunJson)) || fs::exists(path_in(out_dir, kTrialsCsv)) ||
                     fs::exists(path_in(out_dir, kTrialsJournal))))
    throw InputError(out_dir, 0, "OUT_DIR", "already holds a run; use --force to replace it");
  nlohmann::json run;
  std::vector<std::string> labels, trial_header, trace_header, trials_sources, trace_sources;
  JobIndex index;  // the union: each job from the first directory that holds it complete
  for (const auto& d : run_dirs) {
    const std::string rp = path_in(d, kRunJson);
    if (!fs::exists(rp)) throw InputError(rp, 0, "", "missing: not a run directory");
    const nlohmann::json r = read_run_json(rp);
    if (fs::exists(path_in(d, kTrialsJournal)) || !fs::exists(path_in(d, kTrialsCsv)))
      throw InputError(d, 0, "", "the run is not finished (resume it first)");
    const std::string tp = path_in(d, kTrialsCsv), rq = path_in(d, kTraceCsv);
    if (run.is_null()) {
      run = r;
      labels = labels_of(run);
      trial_header = CsvReader(tp).header();
      trace_header = CsvReader(rq).header();
    } else if (identity_of(r) != identity_of(run)) {
      throw InputError(rp, 0, "", "a different experiment from " + run_dirs.front() +
                                      " (scenario, methods, seed or budget differ)");
    }
    run["trials"] = std::max(run["trials"].get<int>(), r.at("trials").get<int>());
    JobIndex here;
    const std::size_t file = trials_sources.size();
    index_file(here, file, tp, true, trial_header, labels, false);
    check_finished_rows(here, tp, labels);
    index_file(here, file, rq, false, trace_header, labels, false);
    drop_incomplete(here);
    trials_sources.push_back(tp);
    trace_sources.push_back(rq);
    check_overlap_agrees(index, here, trials_sources, trial_header);
    index.merge(here);  // keeps what `index` already has (the same, timing excepted)
  }
  run["shard"] = "1/1";
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (!fs::is_directory(out_dir)) throw InputError(out_dir, 0, "", "cannot create the directory");
  write_file_atomically(path_in(out_dir, kRunJson), run.dump(2) + "\n");
  const long missing = static_cast<long>(run.at("grid_points").size()) * run.at("trials").get<long>() -
                       static_cast<long>(index.size());
  finish_directory(out_dir, run, std::move(index), trials_sources, trace_sources, trial_header, trace_header, true);
  return missing;
}

void check_finished_run(const std::string& dir) {
  const std::vector<std::string> labels = labels_of(read_run_json(path_in(dir, kRunJson)));
  const std::string tp = path_in(dir, kTrialsCsv), rq = path_in(dir, kTraceCsv);
  JobIndex index;
  index_file(index, 0, tp, true, CsvReader(tp).header(), labels, false);
  check_finished_rows(index, tp, labels);
  if (fs::exists(rq)) index_file(index, 0, rq, false, CsvReader(rq).header(), labels, false);
}

Comparison compare_runs(const std::string& dir_a, const std::string& dir_b) {
  Comparison c;
  const auto& timing = timing_columns();
  auto count_rows = [](const std::string& path) {
    CsvReader in(path);
    std::vector<std::string> row;
    std::size_t n = 0;
    while (in.next(row)) ++n;
    return n;
  };
  for (const char* f : {kTrialsCsv, kTraceCsv}) {
    const std::string pa = path_in(dir_a, f), pb = path_in(dir_b, f);
    if (f == kTraceCsv && !(fs::exists(pa) && fs::exists(pb))) {
      c.notes.push_back(std::string(kTraceCsv) + " not compared: absent from " + (fs::exists(pa) ? pb : pa));
      continue;
    }
    CsvReader a(pa), b(pb);
    auto note = [&](const std::string& s) {
      c.identical = false;
      if (c.differences.size() < 20) c.differences.push_back(std::string(f) + ": " + s);
    };
    if (a.header() != b.header()) {
      note("columns differ");
      continue;
    }
    const std::size_t na = count_rows(pa), nb = count_rows(pb);
    if (na != nb) {
      note(std::to_string(na) + " rows against " + std::to_string(nb));
      continue;
    }
    const auto& header = a.header();
    std::vector<bool> skip(header.size(), false);
    for (std::size_t k = 0; k < header.size(); ++k)
      skip[k] = std::find(timing.begin(), timing.end(), header[k]) != timing.end();
    std::vector<std::string> ra, rb;
    for (std::size_t r = 0; a.next(ra) && b.next(rb); ++r)
      for (std::size_t k = 0; k < header.size(); ++k)
        if (!skip[k] && ra[k] != rb[k])
          note("row " + std::to_string(r + 2) + " column " + header[k] + ": '" + ra[k] +
               "' against '" + rb[k] + "'");
  }
  return c;
}

}  // namespace regbench::scenarios
