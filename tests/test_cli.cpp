// The regbench CLI, run as a user runs it: exit status, messages naming file, line and field, and
// nothing half-written on failure.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "regbench/core/registry.hpp"
#include "regbench/scenarios/recorded.hpp"
#include "regbench/scenarios/scenario.hpp"
#include "regbench/scenarios/simulate.hpp"

namespace fs = std::filesystem;
using namespace regbench;
using namespace regbench::scenarios;

namespace {

const std::string kBinary = std::string(REGBENCH_BINARY_DIR) + "/bin/regbench";

struct Outcome {
  int status = -1;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

fs::path dir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("regbench_test_cli_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

Outcome run(const std::string& args) {
  const fs::path o = dir() / "stdout.txt", e = dir() / "stderr.txt";
  const std::string cmd = kBinary + " " + args + " >" + o.string() + " 2>" + e.string();
  const int rc = std::system(cmd.c_str());
  Outcome r;
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.out = slurp(o);
  r.err = slurp(e);
  return r;
}

// A tiny recorded dataset: two radars, one target, 30 scans, written with the library's writers.
struct Recorded {
  fs::path sensors, plots;
};

Recorded tiny_dataset() {
  const nlohmann::json j = nlohmann::json::parse(R"({
    "name": "tiny", "dimension": 2, "duration_s": 300,
    "sensors": [
      {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 30, "azimuth_deg": 0.03},
       "bias": {"range_m": 200, "azimuth_deg": 0.3}, "scan_period_s": 10},
      {"id": "B", "site": [60000, 0, 0], "sigma": {"range_m": 30, "azimuth_deg": 0.03},
       "bias": {"range_m": -150, "azimuth_deg": -0.2}, "scan_period_s": 10, "scan_phase_s": 3}
    ],
    "targets": [{"count": 1, "motion": "constant_velocity", "start": {"x_m": 30000, "y_m": -30000},
                 "heading_deg": 0, "speed_mps": 200}]
  })");
  const Simulation sim = simulate(parse_scenario(j, "tiny.json"), 11);
  Recorded r{dir() / "SENSORS.json", dir() / "PLOTS.csv"};
  write_sensors_json(sim.dataset, r.sensors.string());
  write_plots_csv(sim.dataset, r.plots.string());
  return r;
}

// Writes a copy of PLOTS.csv with line `line` (1 = header) replaced.
fs::path plots_with_line(const Recorded& rec, int line, const std::string& replacement,
                         const std::string& name) {
  std::ifstream in(rec.plots);
  std::string l, text;
  int n = 0;
  while (std::getline(in, l)) {
    ++n;
    text += (n == line ? replacement : l) + "\n";
  }
  const fs::path p = dir() / name;
  std::ofstream(p) << text;
  return p;
}

void expect_input_error(const Outcome& o, const std::vector<std::string>& needles, const fs::path& result) {
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_EQ(o.err.rfind("regbench: ", 0), 0u) << o.err;
  for (const auto& s : needles) EXPECT_NE(o.err.find(s), std::string::npos) << "'" << s << "' not in: " << o.err;
  EXPECT_FALSE(fs::exists(result)) << "half-written " << result;
  for (const auto& e : fs::directory_iterator(result.parent_path()))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

const std::string kGaSmall = "--options 'paper-ga={\"population\": 16, \"generations\": 40}'";

}  // namespace

TEST(Cli, HelpForEveryCommand) {
  const Outcome top = run("--help");
  EXPECT_EQ(top.status, 0);
  for (const char* c : {"paper", "run", "merge", "compare", "solve", "simulate", "methods", "help"}) {
    EXPECT_NE(top.out.find(c), std::string::npos) << c;
    const Outcome h = run(std::string(c) + " --help");
    EXPECT_EQ(h.status, 0) << c << ": " << h.err;
    EXPECT_NE(h.out.find("usage: regbench"), std::string::npos) << c;
  }
  EXPECT_EQ(run("").status, 2);
  const Outcome bad = run("frobnicate");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.err.find("unknown command 'frobnicate'"), std::string::npos);
  EXPECT_EQ(run("run --no-such-option x").status, 2);
}

TEST(Cli, MethodsAndMethodHelp) {
  const Outcome m = run("methods");
  EXPECT_EQ(m.status, 0);
  for (const auto& name : MethodRegistry::instance().names()) EXPECT_NE(m.out.find(name), std::string::npos) << name;
  const Outcome h = run("help paper-ga");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("population (50)"), std::string::npos) << h.out;
  const Outcome all = run("methods --help");
  EXPECT_NE(all.out.find("generations (200)"), std::string::npos);
  const Outcome unknown = run("help no-such-method");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.err.find("no-such-method"), std::string::npos);
}

TEST(Cli, SolveRegistersARecordedDataset) {
  const Recorded rec = tiny_dataset();
  const fs::path result = dir() / "RESULT.json";
  std::string methods = "--method paper-ga " + kGaSmall;
  if (MethodRegistry::instance().find("ls-linear")) methods += " --method ls-linear";
  const Outcome o = run("solve --sensors " + rec.sensors.string() + " --plots " + rec.plots.string() +
                        " " + methods + " --out " + result.string());
  ASSERT_EQ(o.status, 0) << o.err;
  const nlohmann::json r = nlohmann::json::parse(slurp(result));
  ASSERT_GE(r["methods"].size(), 1u);
  for (const auto& m : r["methods"]) {
    ASSERT_TRUE(m["ok"].get<bool>()) << m["message"];
    const double ra = m["biases"]["A"]["range_m"].get<double>();
    const double ab = m["biases"]["B"]["azimuth_deg"].get<double>();
    if (m["method"] != "paper-ga") {  // the GA runs on a tiny budget here
      EXPECT_NEAR(ra, 200.0, 60.0) << m["method"];
      EXPECT_NEAR(ab, -0.2, 0.05) << m["method"];
    } else {
      EXPECT_LE(std::abs(ra), 500.0);
      EXPECT_LE(std::abs(ab), 2.0);
    }
    for (const char* k : {"evaluations", "seconds", "termination", "residual_rms_after_m", "sigma"})
      EXPECT_TRUE(m.contains(k)) << k;
    EXPECT_LT(m["residual_rms_after_m"].get<double>(), r["residual_rms_before_m"].get<double>());
  }
  EXPECT_EQ(r["observability"]["rank"].get<int>(), 4);
  EXPECT_TRUE(r["observability"]["full_rank"].get<bool>());
  EXPECT_GT(r["crlb"]["sigma"]["A"]["range_m"].get<double>(), 0.0);
  EXPECT_GT(r["crlb"]["sigma"]["B"]["azimuth_deg"].get<double>(), 0.0);
  EXPECT_NE(r["crlb"]["at"].get<std::string>().find("paper-ga"), std::string::npos);
}

TEST(Cli, SolveErrorPathsNameFileLineAndFieldAndWriteNothing) {
  const Recorded rec = tiny_dataset();
  const fs::path result = dir() / "RESULT_bad.json";
  const std::string tail = " --method paper-ga " + kGaSmall + " --out " + result.string();
  auto solve = [&](const fs::path& sensors, const fs::path& plots) {
    return run("solve --sensors " + sensors.string() + " --plots " + plots.string() + tail);
  };
  {  // a malformed row: too few fields
    const fs::path p = plots_with_line(rec, 5, "A,0,40", "malformed.csv");
    expect_input_error(solve(rec.sensors, p), {"malformed.csv", ":5"}, result);
  }
  {  // an unknown sensor id
    const fs::path p = plots_with_line(rec, 4, "Z,0,30,50000,45", "unknown_sensor.csv");
    expect_input_error(solve(rec.sensors, p), {"unknown_sensor.csv", ":4", "sensor", "'Z'"}, result);
  }
  {  // a missing column
    const fs::path p = plots_with_line(rec, 1, "sensor,target,time_s,range_m", "missing_column.csv");
    expect_input_error(solve(rec.sensors, p), {"missing_column.csv", ":1", "azimuth_deg"}, result);
  }
  {  // NaN
    std::ifstream in(rec.plots);
    std::string header, first;
    std::getline(in, header);
    std::getline(in, first);
    const auto c = first.find(',', first.find(',', first.find(',') + 1) + 1);  // after time_s
    const std::string row = first.substr(0, c + 1) + "nan" + first.substr(first.find(',', c + 1));
    const fs::path p = plots_with_line(rec, 2, row, "nan.csv");
    expect_input_error(solve(rec.sensors, p), {"nan.csv", ":2", "range_m"}, result);
  }
  {  // no overlap: B's plots shifted 10,000 s later
    std::ifstream in(rec.plots);
    std::string l, text;
    std::getline(in, l);
    text = l + "\n";
    while (std::getline(in, l)) {
      std::stringstream ss(l);
      std::string s, t, time, rest;
      std::getline(ss, s, ',');
      std::getline(ss, t, ',');
      std::getline(ss, time, ',');
      std::getline(ss, rest);
      const double tt = std::stod(time) + (s == "B" ? 10000.0 : 0.0);
      text += s + "," + t + "," + std::to_string(tt) + "," + rest + "\n";
    }
    const fs::path p = dir() / "no_overlap.csv";
    std::ofstream(p) << text;
    expect_input_error(solve(rec.sensors, p), {"no_overlap.csv", "overlap"}, result);
  }
  {  // an unknown method
    const Outcome o = run("solve --sensors " + rec.sensors.string() + " --plots " + rec.plots.string() +
                          " --method no-such-method --out " + result.string());
    expect_input_error(o, {"no-such-method", "paper-ga"}, result);
  }
  {  // a bad method option
    const Outcome o = run("solve --sensors " + rec.sensors.string() + " --plots " + rec.plots.string() +
                          " --method paper-ga --options 'paper-ga={\"populaton\": 3}' --out " + result.string());
    expect_input_error(o, {"populaton"}, result);
  }
  {  // a bad SENSORS.json field
    nlohmann::json s = nlohmann::json::parse(slurp(rec.sensors));
    s["sensors"][1]["sigma"]["range_m"] = "fifty";
    const fs::path p = dir() / "bad_sensors.json";
    std::ofstream(p) << s.dump(2);
    expect_input_error(solve(p, rec.plots), {"bad_sensors.json", "sensors[1].sigma.range_m"}, result);
  }
  {  // a missing file
    expect_input_error(solve(dir() / "nope.json", rec.plots), {"nope.json"}, result);
  }
}

TEST(Cli, RunMergeCompareOnATinyScenario) {
  const fs::path spec = dir() / "tiny_run.json";
  std::ofstream(spec) << R"({
    "name": "tiny-run", "dimension": 2, "duration_s": 300,
    "sensors": [
      {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 30, "azimuth_deg": 0.03},
       "bias": {"range_m": [-300, 300], "azimuth_deg": [-0.5, 0.5]}, "scan_period_s": 10},
      {"id": "B", "site": [60000, 0, 0], "sigma": {"range_m": 30, "azimuth_deg": 0.03},
       "bias": {"range_m": [-300, 300], "azimuth_deg": [-0.5, 0.5]}, "scan_period_s": 10}
    ],
    "targets": [{"count": 1, "motion": "constant_velocity", "start": {"x_m": 30000, "y_m": -30000},
                 "heading_deg": 0, "speed_mps": 200}],
    "run": {"trials": 3, "seed": 5, "max_evaluations": 400,
            "methods": [{"name": "paper-ga", "options": {"population": 10, "generations": 40}}]}
  })";
  const fs::path a = dir() / "run_a", s1 = dir() / "run_s1", s2 = dir() / "run_s2", m = dir() / "run_m";
  const std::string base = "run " + spec.string() + " --no-plots --no-progress";
  ASSERT_EQ(run(base + " --threads 2 --out " + a.string()).status, 0);
  EXPECT_TRUE(fs::exists(a / "summary.md"));
  EXPECT_FALSE(fs::exists(a / "trials.partial.csv"));
  // A second run into the same directory refuses without --resume / --force.
  const Outcome again = run(base + " --out " + a.string());
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.err.find("--resume"), std::string::npos);
  ASSERT_EQ(run(base + " --shard 1/2 --out " + s1.string()).status, 0);
  ASSERT_EQ(run(base + " --shard 2/2 --out " + s2.string()).status, 0);
  ASSERT_EQ(run("merge " + m.string() + " " + s1.string() + " " + s2.string() + " --no-plots").status, 0);
  const Outcome same = run("compare " + a.string() + " " + m.string());
  EXPECT_EQ(same.status, 0) << same.out;
  // A bad scenario: file and field named, nothing written.
  const fs::path bad = dir() / "bad_scenario.json";
  std::ofstream(bad) << R"({"name": "x", "dimension": 2, "duration_s": 100, "sensors": [], "targetz": []})";
  const Outcome b = run("run " + bad.string() + " --out " + (dir() / "bad_out").string());
  EXPECT_EQ(b.status, 2);
  EXPECT_NE(b.err.find("bad_scenario.json"), std::string::npos) << b.err;
  EXPECT_FALSE(fs::exists(dir() / "bad_out"));
  const Outcome u = run("run " + spec.string() + " --methods no-such-method --out " + (dir() / "u").string());
  EXPECT_EQ(u.status, 2);
  EXPECT_NE(u.err.find("no-such-method"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir() / "u"));
}

namespace {
class Cleanup : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(dir()); }
};
[[maybe_unused]] ::testing::Environment* const kCleanup = ::testing::AddGlobalTestEnvironment(new Cleanup);
}  // namespace
