// IOHprofiler export: the files are re-read the way IOHanalyzer reads them (the meta file names the
// data file per dimension and lists the runs in order; the data file holds the runs one after
// another, each opened by the header "evaluations raw_y obs_norm_error") and checked against
// trace.csv: the reader's best-so-far (a running minimum of raw_y) is raw_y itself and is the
// method's own incumbent's objective; the third column is that incumbent's true error.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/experiment/ioh.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"

namespace fs = std::filesystem;
using namespace regbench;
using namespace regbench::scenarios;

namespace {

ScenarioSpec sweep_spec() {
  return parse_scenario(nlohmann::json::parse(R"({
    "name": "ioh-test", "dimension": 2, "duration_s": 300,
    "sensors": [
      {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05},
       "bias": {"range_m": 200, "azimuth_deg": 0.3}, "scan_period_s": 10},
      {"id": "B", "site": [80000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05},
       "bias": {"range_m": -150, "azimuth_deg": -0.2}, "scan_period_s": 8}
    ],
    "targets": [{"count": 1, "motion": "constant_velocity",
                 "start": {"x_m": 40000, "y_m": -30000}, "heading_deg": 0, "speed_mps": 200}],
    "sweep": {"parameter": "noise_scale", "values": [0.5, 2]}
  })"),
                        "ioh-test.json");
}

struct DatRun {
  std::vector<long> evals;
  std::vector<double> y;      // raw_y (the dat file) or the objective (trace.csv)
  std::vector<double> error;  // obs_norm_error
};

// Splits a data file into runs at its header lines, as IOHanalyzer's reader does.
std::vector<DatRun> read_dat(const fs::path& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in) << file;
  std::vector<DatRun> runs;
  std::string line;
  while (std::getline(in, line)) {
    if (line == "evaluations raw_y obs_norm_error") {
      runs.emplace_back();
      continue;
    }
    EXPECT_FALSE(runs.empty()) << file << ": a data line before the first header";
    std::istringstream fields(line);
    long e = 0;
    double y = 0, error = 0;
    fields >> e >> y >> error;
    EXPECT_TRUE(fields && fields.eof()) << file << ": not three numbers: " << line;
    runs.back().evals.push_back(e);
    runs.back().y.push_back(y);
    runs.back().error.push_back(error);
  }
  return runs;
}

TEST(Ioh, FilesAreWellFormedAndCarryTheTrace) {
  const fs::path root = fs::temp_directory_path() / ("regbench_test_ioh_" + std::to_string(::getpid()));
  fs::remove_all(root);
  RunConfig c;
  c.spec = sweep_spec();
  // ekf-bias: a filter, whose trace is its running state rather than a best-so-far (left out).
  c.methods = {{"paper-ga", {{"population", 10}, {"generations", 12}}, ""},
               {"ls-linear", nlohmann::json::object(), ""},
               {"ekf-bias", nlohmann::json::object(), ""}};
  c.trials = 3;
  c.seed = 3;
  c.max_evaluations = 500;
  c.out_dir = (root / "run").string();
  c.progress = 0;
  run_monte_carlo(c);
  const IohSummary s = write_ioh(c.out_dir, (root / "ioh").string(), false);
  EXPECT_EQ(s.functions, 2);
  EXPECT_EQ(s.algorithms, 2);
  EXPECT_EQ(s.runs + s.skipped_runs, 2 * 2 * 3);
  ASSERT_EQ(s.left_out.size(), 1u);
  EXPECT_EQ(s.left_out.begin()->first, "ekf-bias");
  EXPECT_FALSE(fs::exists(root / "ioh" / "ekf-bias"));

  // The trace, by (method, grid point, trial): evaluations, the objective and obs_norm_error.
  std::map<std::tuple<std::string, long, long>, DatRun> trace;
  {
    CsvReader in(c.out_dir + "/trace.csv");
    const int cm = in.require_column("method"), cg = in.require_column("grid_point"),
              ct = in.require_column("trial"), ce = in.require_column("evaluations"),
              cf = in.require_column("objective"), cy = in.require_column("obs_norm_error");
    std::vector<std::string> row;
    while (in.next(row)) {
      const double f = parse_double_cell(row[cf]);
      if (!std::isfinite(f)) continue;
      DatRun& r = trace[{row[cm], parse_long_cell(row[cg]), parse_long_cell(row[ct])}];
      r.evals.push_back(parse_long_cell(row[ce]));
      r.y.push_back(f);
      r.error.push_back(parse_double_cell(row[cy]));
    }
  }

  int meta_files = 0;
  for (const auto& algo : fs::directory_iterator(root / "ioh")) {
    for (const auto& f : fs::directory_iterator(algo.path())) {
      if (f.path().extension() != ".json") continue;
      ++meta_files;
      const nlohmann::json meta = read_json_file(f.path().string());
      EXPECT_EQ(meta.at("suite"), "regbench");
      EXPECT_FALSE(meta.at("maximization").get<bool>());
      EXPECT_EQ(meta.at("attributes"), nlohmann::json({"evaluations", "raw_y", "obs_norm_error"}));
      // Every meta file names the methods left out, so that no reader of it takes the comparison as whole.
      std::string left_out;
      for (const auto& a : meta.at("experiment_attributes"))
        if (a.contains("methods_left_out")) left_out = a.at("methods_left_out").get<std::string>();
      EXPECT_EQ(left_out.rfind("ekf-bias: its objective rises along a run", 0), 0u) << left_out;
      const std::string method = meta.at("algorithm").at("name");
      EXPECT_EQ(algo.path().filename().string(), method);
      const long fid = meta.at("function_id");
      EXPECT_EQ(f.path().filename().string(),
                "IOHprofiler_f" + std::to_string(fid) + "_" + meta.at("function_name").get<std::string>() + ".json");
      ASSERT_EQ(meta.at("scenarios").size(), 1u);
      const auto& sc = meta.at("scenarios")[0];
      EXPECT_EQ(sc.at("dimension"), 4);  // A and B: range and azimuth
      const std::vector<DatRun> runs = read_dat(algo.path() / sc.at("path").get<std::string>());
      ASSERT_EQ(runs.size(), sc.at("runs").size()) << f.path();
      for (std::size_t r = 0; r < runs.size(); ++r) {
        const auto& info = sc.at("runs")[r];
        const long trial = info.at("instance").get<long>() - 1;
        const DatRun& want = trace.at({method, fid - 1, trial});
        EXPECT_EQ(runs[r].evals, want.evals) << method << " f" << fid << " trial " << trial;
        ASSERT_EQ(runs[r].y.size(), want.y.size());
        double reader_best = INFINITY;  // IOHanalyzer's best-so-far: the running minimum of raw_y
        for (std::size_t k = 0; k < want.y.size(); ++k) {
          reader_best = std::min(reader_best, runs[r].y[k]);
          // Monotone, so the reader's best-so-far is the row itself: nothing it did not keep ...
          EXPECT_EQ(reader_best, runs[r].y[k]) << method << " trial " << trial << " row " << k;
          // ... and it is the incumbent's own objective (1e-6 relative: the export's stated
          // tolerance for a re-evaluated answer) and that incumbent's true error.
          EXPECT_NEAR(runs[r].y[k], want.y[k], 1e-6 * std::fabs(want.y[k])) << method << " row " << k;
          EXPECT_NEAR(runs[r].error[k], want.error[k], 1e-12 * (1 + want.error[k]));
        }
        for (std::size_t k = 1; k < runs[r].evals.size(); ++k) EXPECT_GT(runs[r].evals[k], runs[r].evals[k - 1]);
        EXPECT_EQ(info.at("evals").get<long>(), runs[r].evals.back());
        EXPECT_LE(info.at("evals").get<long>(), c.max_evaluations);
        const auto best = std::min_element(runs[r].y.begin(), runs[r].y.end());
        EXPECT_DOUBLE_EQ(info.at("best").at("y").get<double>(), *best);
        EXPECT_EQ(*best, runs[r].y.back());  // the final incumbent is the best
        EXPECT_EQ(info.at("best").at("evals").get<long>(), runs[r].evals[static_cast<std::size_t>(best - runs[r].y.begin())]);
      }
    }
  }
  EXPECT_EQ(meta_files, 4);

  // An existing non-empty directory is not replaced without asking; a file is never replaced.
  EXPECT_THROW(write_ioh(c.out_dir, (root / "ioh").string(), false), InputError);
  std::ofstream(root / "plain.txt") << "keep";
  EXPECT_THROW(write_ioh(c.out_dir, (root / "plain.txt").string(), true), InputError);
  EXPECT_TRUE(fs::is_regular_file(root / "plain.txt"));
  EXPECT_NO_THROW(write_ioh(c.out_dir, (root / "ioh").string(), true));
  // Replacing removes the directory: never the run's own, nor one holding it, nor one holding
  // anything but an earlier export (these had been removed: the run, or the working directory).
  for (const fs::path& bad : {fs::path(c.out_dir), root}) {
    try {
      write_ioh(c.out_dir, bad.string(), true);
      ADD_FAILURE() << bad << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("is or holds the run directory"), std::string::npos) << e.what();
    }
    EXPECT_TRUE(fs::exists(fs::path(c.out_dir) / "run.json"));
  }
  fs::create_directories(root / "mine");
  std::ofstream(root / "mine" / "notes.txt") << "keep";
  try {
    write_ioh(c.out_dir, (root / "mine").string(), true);
    ADD_FAILURE() << "a directory of other files replaced";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("notes.txt, which is not part of an IOH export"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(fs::is_regular_file(root / "mine" / "notes.txt"));
  fs::remove_all(root);
}

}  // namespace
