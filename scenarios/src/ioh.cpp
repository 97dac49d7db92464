#include "regbench/scenarios/ioh.hpp"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/csv_table.hpp"
#include "regbench/scenarios/json_fields.hpp"
#include "regbench/scenarios/recorded.hpp"

namespace regbench::scenarios {

namespace fs = std::filesystem;

namespace {

// IOHanalyzer splits file names on '_': keep letters, digits, '-' and '.'.
std::string file_safe(const std::string& s) {
  std::string out;
  for (char c : s) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.') ? c : '-';
  return out.empty() ? "run" : out;
}

struct Point {
  long evaluations;
  double raw_y;
};

struct Run {
  long trial;
  std::vector<Point> points;
};

double to_double(const std::string& s) {
  if (s.empty() || s == "nan") return std::nan("");
  return std::stod(s);
}

}  // namespace

long write_ioh(const std::string& run_dir, const std::string& ioh_dir) {
  const nlohmann::json run = read_json_file((fs::path(run_dir) / "run.json").string());
  const std::string scenario = run.at("scenario").value("name", std::string("scenario"));
  const int dimension = static_cast<int>(run.at("parameters").size());
  std::vector<std::string> labels;  // per grid point
  for (const auto& g : run.at("grid_points")) labels.push_back(g.value("label", std::string()));

  // (method, grid point) → runs in trial order; trace.csv is sorted by grid point, trial, method.
  const std::string trace_path = (fs::path(run_dir) / "trace.csv").string();
  CsvReader reader(trace_path);
  const int c_grid = reader.require_column("grid_point"), c_trial = reader.require_column("trial");
  const int c_method = reader.require_column("method"), c_evals = reader.require_column("evaluations");
  const int c_err = reader.require_column("norm_error");
  std::map<std::pair<std::string, long>, std::vector<Run>> runs;
  std::vector<std::string> fields;
  while (reader.next(fields)) {
    const auto at = [&](int c) -> const std::string& { return fields[static_cast<std::size_t>(c)]; };
    long grid = 0, trial = 0, evals = 0;
    double err = 0;
    try {
      grid = std::stol(at(c_grid));
      trial = std::stol(at(c_trial));
      evals = std::stol(at(c_evals));
      err = to_double(at(c_err));
    } catch (const std::exception&) {
      throw InputError(trace_path, reader.record_line(), "", "not a number where one is expected");
    }
    if (grid < 0 || grid >= static_cast<long>(labels.size()))
      throw InputError(trace_path, reader.record_line(), "grid_point", "not a grid point of run.json");
    auto& list = runs[{at(c_method), grid}];
    if (list.empty() || list.back().trial != trial) list.push_back({trial, {}});
    if (std::isfinite(err)) list.back().points.push_back({evals, err});
  }

  long written = 0;
  for (const auto& [key, trials] : runs) {
    const auto& [method, grid] = key;
    bool any = false;
    for (const Run& r : trials) any = any || !r.points.empty();
    if (!any) continue;
    const long fid = grid + 1;
    const std::string label = labels[static_cast<std::size_t>(grid)];
    const std::string fname = file_safe(scenario + (label.empty() ? "" : "-" + label));
    const fs::path folder = fs::path(ioh_dir) / file_safe(method);
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "literal" + to_string chains.
    std::string stem = "f";
    stem += std::to_string(fid);
    stem += '_';
    stem += fname;
    std::string dat_rel = "data_";
    dat_rel += stem;
    dat_rel += "/IOHprofiler_f";
    dat_rel += std::to_string(fid);
    dat_rel += "_DIM";
    dat_rel += std::to_string(dimension);
    dat_rel += ".dat";
    std::string dat;
    nlohmann::json run_list = nlohmann::json::array();
    for (const Run& r : trials) {
      if (r.points.empty()) continue;  // nothing finite to show (the trial could not be set up)
      dat += "evaluations raw_y\n";
      long last = 0;
      Point best{0, std::nan("")};
      for (const Point& p : r.points) {
        dat += std::to_string(p.evaluations) + " " + format_number(p.raw_y) + "\n";
        last = std::max(last, p.evaluations);
        if (!(p.raw_y >= best.raw_y)) best = p;
      }
      nlohmann::json best_j = {{"evals", best.evaluations},
                               {"y", std::isfinite(best.raw_y) ? nlohmann::json(best.raw_y) : nlohmann::json()}};
      run_list.push_back({{"instance", r.trial + 1}, {"evals", last}, {"best", best_j}});
      ++written;
    }
    const nlohmann::json meta = {
        {"version", "0.3.3"},
        {"suite", "regbench"},
        {"function_id", fid},
        {"function_name", fname},
        {"maximization", false},
        {"algorithm", {{"name", method}, {"info", "regbench " + scenario}}},
        {"attributes", {"evaluations", "raw_y"}},
        {"scenarios", nlohmann::json::array({{{"dimension", dimension}, {"path", dat_rel}, {"runs", run_list}}})}};
    std::error_code ec;
    fs::create_directories(folder / ("data_" + stem), ec);
    if (ec) throw InputError(folder.string(), 0, "--ioh", "cannot create the directory");
    write_file_atomically((folder / ("IOHprofiler_" + stem + ".json")).string(), meta.dump(2) + "\n");
    write_file_atomically((folder / dat_rel).string(), dat);
  }
  return written;
}

}  // namespace regbench::scenarios
