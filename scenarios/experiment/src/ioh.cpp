#include "regbench/scenarios/experiment/ioh.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/experiment/trial_columns.hpp"

namespace regbench::scenarios {

namespace fs = std::filesystem;

namespace {

// IOHanalyzer takes function and algorithm names into file names: letters, digits, '-', '_', '.'.
// "." and ".." (a label of dots) would name this folder or its parent: they become underscores.
std::string file_safe(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.') ? c : '_';
  if (out.find_first_not_of('.') == std::string::npos) out = std::string(out.size(), '_');
  return out.empty() ? std::string("_") : out;
}

std::string g17(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

struct RunRecord {
  long trial = -1;
  long last_evals = 0;
  long best_evals = 0;
  double best_y = 0.0;  // the incumbent's objective (raw_y) so far: non-increasing
  bool any = false;
};

// A rise of the trace's objective within this relative size is not a change of incumbent: it is the
// rounding of a re-evaluated answer, or the last reweighted step of an iterated GLS (which moves its
// own objective by ~1e-9 relative). raw_y keeps the earlier value, so it equals the incumbent's
// objective to this relative precision, far below any difference a comparison could resolve.
constexpr double kObjectiveTolerance = 1e-6;
bool rises(double before, double after) {
  return after - before > kObjectiveTolerance * std::max(std::fabs(before), std::fabs(after));
}

// One (algorithm, function) pair: its data file, open while the trace streams, and its runs.
struct Series {
  std::string folder;     // <method>
  std::string function;   // f<id>_<name>
  std::string dat_path;   // relative to the algorithm folder
  std::unique_ptr<std::ofstream> dat;
  std::vector<RunRecord> runs;
  RunRecord current;
  long skipped = 0;

  void close_run() {
    if (current.trial < 0) return;
    if (current.any) runs.push_back(current);
    else ++skipped;
    current = RunRecord{};
  }
};

std::string scenario_name(const nlohmann::json& run) {
  const auto it = run.find("scenario");
  if (it != run.end() && it->is_object()) return it->value("name", std::string("scenario"));
  return "scenario";
}

// The median wall time per evaluation of each method and grid point, from summary.json (absent: empty).
std::map<std::pair<std::string, long>, double> seconds_per_evaluation(const std::string& run_dir) {
  std::map<std::pair<std::string, long>, double> out;
  const fs::path path = fs::path(run_dir) / "summary.json";
  if (!fs::exists(path)) return out;
  const nlohmann::json s = read_json_file(path.string());
  for (const auto& g : s.at("grid_points"))
    for (const auto& m : g.at("methods"))
      if (m.contains("seconds_per_evaluation") && m.at("seconds_per_evaluation").is_number())
        out[{m.at("method").get<std::string>(), g.at("index").get<long>()}] = m.at("seconds_per_evaluation").get<double>();
  return out;
}

// The methods whose trace is not an incumbent search: their objective rises along a run beyond
// rounding (a filter's trace is its running state, which no objective selects).
std::map<std::string, std::string> methods_without_incumbent(const std::string& trace_path) {
  std::map<std::string, std::string> out;
  CsvReader in(trace_path);
  const int cg = in.require_column(columns::kGridPoint), ct = in.require_column(columns::kTrial),
            cm = in.require_column(columns::kMethod), cf = in.require_column(columns::kObjective);
  std::string last_key;
  double last = 0.0;
  bool have = false;
  std::vector<std::string> row;
  while (in.next(row)) {
    const std::string key = row[cm] + "|" + row[cg] + "|" + row[ct];
    if (key != last_key) {
      last_key = key;
      have = false;
    }
    const double f = parse_double_cell(row[cf]);
    if (!std::isfinite(f)) continue;
    if (have && rises(last, f) && !out.count(row[cm]))
      out[row[cm]] = "its objective rises along a run (line " + std::to_string(in.record_line()) +
                     " of trace.csv): its trace is not a best-so-far";
    last = have ? std::min(last, f) : f;
    have = true;
  }
  return out;
}

// The methods left out of the export and why, for every meta file (a reader of one algorithm's files
// learns that the comparison lacks them).
std::string left_out_text(const std::map<std::string, std::string>& left_out) {
  if (left_out.empty()) return "none";
  std::string text;
  for (const auto& [method, why] : left_out) text += (text.empty() ? "" : "; ") + method + ": " + why;
  return text + " (no best-so-far by its own objective, e.g. a Kalman filter, whose trace is its "
                "running state; its error against evaluations is in regbench's anytime, ERT and ECDF "
                "figures)";
}

nlohmann::json meta_json(const nlohmann::json& run, const nlohmann::json& method, long function_id,
                         const std::string& function_name, int dimension, const Series& s,
                         double seconds_per_evaluation, const std::string& left_out) {
  nlohmann::json runs = nlohmann::json::array();
  for (const RunRecord& r : s.runs)
    runs.push_back({{"instance", r.trial + 1}, {"evals", r.last_evals},
                    {"best", {{"evals", r.best_evals}, {"y", r.best_y}}}});
  std::string info = "regbench method " + method.at("name").get<std::string>() + ", options " +
                     method.value("options", nlohmann::json::object()).dump();
  if (std::isfinite(seconds_per_evaluation))
    info += "; median wall time per evaluation " + g17(seconds_per_evaluation) + " s";
  if (s.skipped > 0) info += "; " + std::to_string(s.skipped) + " failed runs left out";
  nlohmann::json j;
  j["version"] = "0.3.5";
  j["suite"] = "regbench";
  j["function_id"] = function_id;
  j["function_name"] = function_name;
  j["maximization"] = false;
  j["algorithm"] = {{"name", method.at("label").get<std::string>()}, {"info", info}};
  j["experiment_attributes"] = nlohmann::json::array(
      {{{"scenario", scenario_name(run)}},
       {{"raw_y", "the method's own objective at its incumbent, the best point it has evaluated: what it "
                  "returns if stopped (non-increasing; objectives differ between methods)"}},
       {{"obs_norm_error", "the true error of that incumbent: normalised error on the observable "
                           "subspace, in CRLB sigma units (compares methods; can rise when the "
                           "incumbent moves)"}},
       {{"seed", std::to_string(run.value("seed", 0ULL))}},
       {{"max_evaluations", std::to_string(run.value("max_evaluations", 0L))}},
       {{"methods_left_out", left_out}}});
  j["attributes"] = {"evaluations", "raw_y", "obs_norm_error"};
  j["scenarios"] = nlohmann::json::array({{{"dimension", dimension}, {"path", s.dat_path}, {"runs", runs}}});
  return j;
}

}  // namespace

namespace {

// Whether `inner` is `outer` or lies below it (both made absolute, links resolved).
bool within(const fs::path& inner, const fs::path& outer) {
  std::error_code ea, eb;
  const fs::path a = fs::weakly_canonical(fs::absolute(inner), ea), b = fs::weakly_canonical(fs::absolute(outer), eb);
  if (ea || eb) return false;
  return std::mismatch(b.begin(), b.end(), a.begin(), a.end()).first == b.end();
}

// The first entry under dir that is not part of an IOH export (IOHprofiler_*.json / .dat regular
// files, in directories); empty when there is none.
std::string not_an_export(const fs::path& dir) {
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->is_symlink(ec)) return it->path().string();
    if (it->is_directory(ec)) continue;
    const std::string name = it->path().filename().string(), ext = it->path().extension().string();
    if (!it->is_regular_file(ec) || name.rfind("IOHprofiler_", 0) != 0 || (ext != ".json" && ext != ".dat"))
      return it->path().string();
  }
  return ec ? dir.string() : std::string();
}

}  // namespace

void check_ioh_destination(const std::string& ioh_dir, bool replace, const std::vector<std::string>& keep) {
  std::error_code ec;
  // A symbolic link in its place would be replaced by the rename of the finished export.
  if (fs::is_symlink(fs::symlink_status(ioh_dir, ec)))
    throw InputError(ioh_dir, 0, "--ioh", "exists and is not a directory; nothing was replaced");
  for (const std::string& k : keep)
    if (!ioh_dir.empty() && within(k, ioh_dir))
      throw InputError(ioh_dir, 0, "--ioh", "is or holds the run directory " + k +
                                                ", which the export would replace; give the export its own directory");
  check_output({ioh_dir, "--ioh", OutputTarget::Kind::kDirectory, replace, {}, {}});
  if (replace && fs::is_directory(ioh_dir, ec)) {
    const std::string other = not_an_export(ioh_dir);
    if (!other.empty())
      throw InputError(ioh_dir, 0, "--ioh", "holds " + other + ", which is not part of an IOH export: --force "
                                            "replaces an earlier export only; give a new or empty directory");
  }
}

namespace {

// The export's series, one per (method, grid point), each with its data file opened on first use
// under the partial directory.
class SeriesFiles {
 public:
  SeriesFiles(const nlohmann::json& run, fs::path tmp) : methods_(run.at("methods")), tmp_(std::move(tmp)) {
    const auto& grid = run.at("grid_points");
    dimension_ = static_cast<int>(run.at("parameters").size());
    const std::string scenario = scenario_name(run);
    for (std::size_t g = 0; g < grid.size(); ++g) {
      const std::string label = grid[g].value("label", std::string());
      function_names_.push_back(file_safe(label.empty() ? scenario : scenario + "_" + label));
    }
  }
  int dimension() const { return dimension_; }
  const std::string& function_name(std::size_t g) const { return function_names_[g]; }
  std::map<std::pair<std::size_t, std::size_t>, Series>& all() { return series_; }

  Series& of(std::size_t m, std::size_t g) {
    Series& s = series_[{m, g}];
    if (s.dat) return s;
    const std::string id = std::to_string(g + 1);
    s.folder = file_safe(methods_[m].at("label").get<std::string>());
    s.function = "f" + id + "_" + function_names_[g];
    s.dat_path = "data_" + s.function + "/IOHprofiler_f" + id + "_DIM" + std::to_string(dimension_) + ".dat";
    const fs::path file = tmp_ / s.folder / s.dat_path;
    fs::create_directories(file.parent_path());
    s.dat = std::make_unique<std::ofstream>(file, std::ios::binary);
    if (!*s.dat) throw InputError(file.string(), 0, "--ioh", "cannot write");
    return s;
  }

 private:
  const nlohmann::json& methods_;
  fs::path tmp_;
  int dimension_ = 0;
  std::vector<std::string> function_names_;
  std::map<std::pair<std::size_t, std::size_t>, Series> series_;  // (method, grid point)
};

// trace.csv's rows into the series: per run, the best-so-far objective (it never rises) and the
// error at each counted evaluation, from the run's first finite point on.
void write_trace_rows(const std::string& trace_path, const nlohmann::json& run,
                      const std::map<std::string, std::string>& left_out, SeriesFiles& files) {
  const auto& methods = run.at("methods");
  const std::size_t grid_points = run.at("grid_points").size();
  std::map<std::string, std::size_t> method_index;
  for (std::size_t m = 0; m < methods.size(); ++m) method_index[methods[m].at("label").get<std::string>()] = m;
  CsvReader in(trace_path);
  const int cg = in.require_column(columns::kGridPoint), ct = in.require_column(columns::kTrial),
            cm = in.require_column(columns::kMethod), ce = in.require_column(columns::kEvaluations),
            cf = in.require_column(columns::kObjective), cy = in.require_column(columns::kObsNormError);
  std::vector<std::string> row;
  while (in.next(row)) {
    const auto it = method_index.find(row[cm]);
    const long g = parse_long_cell(row[cg]);
    if (it == method_index.end() || g < 0 || g >= static_cast<long>(grid_points))
      throw InputError(trace_path, in.record_line(), "method", "not a method or grid point of run.json");
    if (left_out.count(row[cm])) continue;
    Series& s = files.of(it->second, static_cast<std::size_t>(g));
    const long trial = parse_long_cell(row[ct]), evals = parse_long_cell(row[ce]);
    if (trial != s.current.trial) {
      s.close_run();
      s.current.trial = trial;
    }
    const double f = parse_double_cell(row[cf]), error = parse_double_cell(row[cy]);
    if (!std::isfinite(f) || evals < 1) continue;
    RunRecord& r = s.current;
    if (!r.any) *s.dat << "evaluations raw_y obs_norm_error\n";  // a run starts at its first finite point
    if (!r.any || f < r.best_y) {
      r.best_y = f;  // a rise within rounding keeps the value: raw_y never rises
      r.best_evals = evals;
    }
    *s.dat << evals << ' ' << g17(r.best_y) << ' ' << g17(error) << '\n';
    r.last_evals = evals;
    r.any = true;
  }
}

// Closes every series' data file and writes its meta file; counts runs into `out`.
void finish_series(const nlohmann::json& run, const std::map<std::pair<std::string, long>, double>& cost,
                   const std::string& ioh_dir, const fs::path& tmp,
                   const std::map<std::string, std::string>& left_out, SeriesFiles& files, IohSummary& out) {
  const auto& grid = run.at("grid_points");
  const auto& methods = run.at("methods");
  for (auto& [key, s] : files.all()) {
    s.close_run();
    s.dat->close();
    if (!*s.dat) throw InputError(s.dat_path, 0, "--ioh", "write failed");
    out.runs += static_cast<long>(s.runs.size());
    out.skipped_runs += s.skipped;
    const auto& [m, g] = key;
    const std::string label = methods[m].at("label").get<std::string>();
    const auto c = cost.find({label, grid[g].at("index").get<long>()});
    const nlohmann::json meta = meta_json(run, methods[m], static_cast<long>(g) + 1, files.function_name(g),
                                          files.dimension(), s, c == cost.end() ? std::nan("") : c->second,
                                          left_out_text(left_out));
    std::ofstream f(tmp / s.folder / ("IOHprofiler_" + s.function + ".json"), std::ios::binary);
    f << meta.dump(1) << "\n";
    if (!f) throw InputError(ioh_dir, 0, "--ioh", "write failed");
  }
}

}  // namespace

// Written into IOH_DIR.partial, which replaces IOH_DIR only when complete.
IohSummary write_ioh(const std::string& run_dir, const std::string& ioh_dir, bool replace) {
  check_ioh_destination(ioh_dir, replace, {run_dir});
  const nlohmann::json run = read_run_json((fs::path(run_dir) / "run.json").string());
  const std::string trace_path = (fs::path(run_dir) / "trace.csv").string();
  if (!fs::exists(trace_path)) throw InputError(trace_path, 0, "", "missing: the run is not finished");
  // A sibling of this process's own (a directory of that name someone else made is not removed),
  // removed again if the export fails.
  const fs::path tmp = fs::path(ioh_dir).string() + ".partial." + std::to_string(::getpid());
  std::error_code ec;
  if (fs::exists(fs::symlink_status(tmp, ec)))
    throw InputError(tmp.string(), 0, "--ioh", "exists (the export's temporary directory): remove it first");
  fs::create_directories(tmp, ec);
  if (ec) throw InputError(tmp.string(), 0, "--ioh", "cannot create the directory: " + ec.message());
  struct RemoveUnlessMoved {
    const fs::path& dir;
    ~RemoveUnlessMoved() {
      std::error_code e;
      fs::remove_all(dir, e);  // nothing left once moved into place
    }
  } cleanup{tmp};
  SeriesFiles files(run, tmp);  // opens nothing yet
  const auto left_out = methods_without_incumbent(trace_path);
  const auto cost = seconds_per_evaluation(run_dir);

  write_trace_rows(trace_path, run, left_out, files);
  IohSummary out;
  out.functions = static_cast<long>(run.at("grid_points").size());
  out.algorithms = static_cast<long>(run.at("methods").size() - left_out.size());
  out.left_out = left_out;
  finish_series(run, cost, ioh_dir, tmp, left_out, files, out);
  if (fs::exists(ioh_dir)) fs::remove_all(ioh_dir, ec);
  fs::rename(tmp, ioh_dir, ec);
  if (ec) throw InputError(ioh_dir, 0, "--ioh", "cannot move the export into place: " + ec.message());
  return out;
}

}  // namespace regbench::scenarios
