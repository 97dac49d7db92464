// The regbench CLI, run as a user runs it: exit status, messages naming file, line and field, and
// nothing half-written on failure.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <iomanip>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "regbench/core/registry.hpp"
#include "regbench/core/version.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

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
  for (const char* c : {"paper", "run", "merge", "compare", "plot", "solve", "simulate", "methods", "help"}) {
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
    // paper-ga promises no accuracy (tests/support/accuracy_promises.hpp), the less so on this
    // tiny budget: its answer is checked only by the residual falling, below.
    if (m["method"] != "paper-ga") {
      EXPECT_NEAR(ra, 200.0, 60.0) << m["method"];
      EXPECT_NEAR(ab, -0.2, 0.05) << m["method"];
    }
    for (const char* k : {"evaluations", "seconds", "termination", "residual_rms_after_m"})
      EXPECT_TRUE(m.contains(k)) << k;
    // ok goes with finite numbers only: σ where the method gives a covariance, else a note.
    EXPECT_TRUE(m.contains("sigma") || m.contains("sigma_note")) << m.dump();
    if (m.contains("sigma")) {
      for (const auto& [id, per] : m["sigma"].items())
        for (const auto& [k, v] : per.items()) EXPECT_TRUE(v.is_number()) << m["method"] << " " << id << " " << k;
    }
    EXPECT_LT(m["residual_rms_after_m"].get<double>(), r["residual_rms_before_m"].get<double>());
  }
  EXPECT_EQ(r["observability"]["rank"].get<int>(), 4);
  EXPECT_TRUE(r["observability"]["full_rank"].get<bool>());
  EXPECT_GT(r["crlb"]["sigma"]["A"]["range_m"].get<double>(), 0.0);
  EXPECT_GT(r["crlb"]["sigma"]["B"]["azimuth_deg"].get<double>(), 0.0);
  EXPECT_NE(r["crlb"]["at"].get<std::string>().find("paper-ga"), std::string::npos);
  EXPECT_EQ(r["regbench"], build_identity());
  // Wall seconds per phase: the method's own beside what the solve costs around it.
  for (const char* k : {"read", "problem", "methods", "bounds"})
    EXPECT_GE(r["seconds"][k].get<double>(), 0.0) << k;
  double method_seconds = 0.0;
  for (const auto& m : r["methods"]) method_seconds += m["seconds"].get<double>();
  EXPECT_GE(r["seconds"]["methods"].get<double>(), method_seconds);
}

// The table solve prints: the residual RMS where the aligned epochs exist (an epoch method ran);
// by raw-plot methods alone there are none, and the model check's fit per sensor stands instead of
// a column of dashes.
TEST(Cli, SolvesTableShowsAFitForEveryKindOfMethod) {
  if (!MethodRegistry::instance().find("ml-track") || !MethodRegistry::instance().find("ls-linear"))
    GTEST_SKIP() << "needs ml-track and ls-linear";
  const Recorded rec = tiny_dataset();
  const std::string data = "solve --sensors " + rec.sensors.string() + " --plots " + rec.plots.string();
  const Outcome raw = run(data + " --method ml-track --out " + (dir() / "RAW.json").string());
  ASSERT_EQ(raw.status, 0) << raw.err;
  EXPECT_EQ(raw.err.find("residual RMS"), std::string::npos) << raw.err;
  const nlohmann::json r = nlohmann::json::parse(slurp(dir() / "RAW.json"));
  const auto& a = r["model_check"]["sensors"]["A"];
  std::ostringstream ratio;
  ratio << " A " << std::setprecision(3) << a["chi_square"].get<double>() / a["expected"].get<double>();
  EXPECT_NE(raw.err.find("chi-square / expected per sensor:" + ratio.str()), std::string::npos) << raw.err;
  const Outcome both = run(data + " --method ml-track --method ls-linear --out " + (dir() / "BOTH.json").string());
  ASSERT_EQ(both.status, 0) << both.err;
  EXPECT_NE(both.err.find("residual RMS before registration: "), std::string::npos) << both.err;
  EXPECT_NE(both.err.find("residual RMS after (m)"), std::string::npos) << both.err;
}

TEST(Cli, VersionNamesTheProjectVersionAndTheCommit) {
  const Outcome o = run("--version");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(o.out, std::string("regbench ") + version() + " (commit " + git_commit() + ")\n");
  const std::string commit = git_commit();
  EXPECT_TRUE(commit == "unknown" ||
              (commit.size() == 40 && commit.find_first_not_of("0123456789abcdef") == std::string::npos))
      << commit;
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
  EXPECT_EQ(nlohmann::json::parse(slurp(a / "run.json"))["regbench"], build_identity());
  EXPECT_FALSE(fs::exists(a / "trials.partial.csv"));
  // A second run into the same directory refuses without --resume / --force.
  const Outcome again = run(base + " --out " + a.string());
  EXPECT_EQ(again.status, 2);
  EXPECT_NE(again.err.find("--resume"), std::string::npos);
  ASSERT_EQ(run(base + " --shard 1/2 --out " + s1.string()).status, 0);
  ASSERT_EQ(run(base + " --shard 2/2 --out " + s2.string()).status, 0);
  ASSERT_EQ(run("merge " + m.string() + " " + s1.string() + " " + s2.string() + " --no-plots").status, 0);
  const Outcome same = run("compare --reproduce " + a.string() + " " + m.string());
  EXPECT_EQ(same.status, 0) << same.out;
  // As committed results are (trace.csv is not committed): trials.csv alone, and a note says so.
  fs::remove(m / "trace.csv");
  const Outcome committed = run("compare --reproduce " + a.string() + " " + m.string());
  EXPECT_EQ(committed.status, 0) << committed.out << committed.err;
  EXPECT_NE(committed.err.find("trace.csv not compared"), std::string::npos) << committed.err;
  // The comparison of methods needs trials.csv alone: one method, so only the reference.
  const Outcome methods = run("compare " + m.string() + " --json");
  EXPECT_EQ(methods.status, 0) << methods.err;
  EXPECT_EQ(nlohmann::json::parse(methods.out).at("reference"), "paper-ga");
  EXPECT_EQ(run("compare " + m.string() + " --reference no-such").status, 2);
  // The figures, when /usr/bin/python3 has matplotlib (what `regbench plot` needs).
  if (std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0) {
    const Outcome p = run("plot " + a.string() + " --format png");
    EXPECT_EQ(p.status, 0) << p.err;
    for (const char* f : {"bias_rmse.png", "efficiency.png", "runtime.png", "anytime.png", "ert.png", "ecdf.png"})
      EXPECT_TRUE(fs::is_regular_file(a / f)) << f;
    EXPECT_NE(p.err.find("3 trials per grid point"), std::string::npos) << p.err;  // the few-trials warning
    EXPECT_EQ(run("plot " + a.string() + " --grid-point 5").status, 2);
  }
  EXPECT_EQ(run("plot " + (dir() / "no_run").string()).status, 2);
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

// The 1-based line of the first occurrence of `needle` in `text` (0 when absent).
long line_containing(const std::string& text, const std::string& needle) {
  const auto at = text.find(needle);
  if (at == std::string::npos) return 0;
  return 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
}

// SENSORS.json of the tiny dataset with one change, written one key a line (dump(2)).
fs::path sensors_with(const Recorded& rec, const std::string& name,
                      const std::function<void(nlohmann::json&)>& change) {
  nlohmann::json s = nlohmann::json::parse(slurp(rec.sensors));
  change(s);
  const fs::path p = dir() / name;
  std::ofstream(p) << s.dump(2);
  return p;
}

struct BadInput {
  std::string name;
  fs::path sensors, plots;      // the files given to solve
  fs::path named;               // the file the message must name
  std::string line_of;          // a text whose line in `named` the message must name ("" for none)
  std::vector<std::string> needles;  // the field and what is wrong
};

}  // namespace

// Hostile inputs through `regbench solve`: exit status 2, a message naming file, line and field
// (and the value, cut short, and the allowed range), and no RESULT.json or temporary file left.
TEST(Cli, ImplausibleAndMalformedInputsAreRefusedWithFileLineAndField) {
  const Recorded rec = tiny_dataset();
  const fs::path result = dir() / "RESULT_hostile.json";
  std::vector<BadInput> cases;
  auto add_sensors = [&](const std::string& name, const std::function<void(nlohmann::json&)>& change,
                         const std::string& line_of, std::vector<std::string> needles) {
    const fs::path p = sensors_with(rec, name, change);
    cases.push_back({name, p, rec.plots, p, line_of, std::move(needles)});
  };
  add_sensors("site155.json", [](nlohmann::json& s) { s["sensors"][1]["site"][0] = 1e155; }, "1e+155",
              {"sensors[1].site[0]", "1e+155", "plausible range [-1e+07, 1e+07] m"});
  add_sensors("sigma_tiny.json", [](nlohmann::json& s) { s["sensors"][0]["sigma"]["range_m"] = 1e-151; },
              "1e-151", {"sensors[0].sigma.range_m", "plausible range [1e-06, 1e+05] m"});
  add_sensors("sigma_az_tiny.json", [](nlohmann::json& s) { s["sensors"][1]["sigma"]["azimuth_deg"] = 1e-200; },
              "1e-200", {"sensors[1].sigma.azimuth_deg", "plausible range"});
  add_sensors("bounds_huge.json", [](nlohmann::json& s) { s["sensors"][0]["bounds"]["range"] = {-1e300, 1e300}; },
              "\"range\": [", {"sensors[0].bounds.range", "plausible range [-1e+05, 1e+05] m"});
  {  // a key given twice (nlohmann would keep the last)
    std::string text = slurp(rec.sensors);
    text.replace(text.find("\"dimension\": 2,"), 15, "\"dimension\": 2,\n  \"dimension\": 3,");
    const fs::path p = dir() / "dup_key.json";
    std::ofstream(p) << text;
    cases.push_back({"dup_key", p, rec.plots, p, "\"dimension\": 3", {"dimension", "given twice", "first at line"}});
  }
  auto add_row = [&](const std::string& name, const std::string& row, std::vector<std::string> needles) {
    const fs::path p = plots_with_line(rec, 6, row, name);
    cases.push_back({name, rec.sensors, p, p, row.substr(0, 12), std::move(needles)});
  };
  add_row("range_1e20.csv", "A,0,50,1e20,140", {"range_m", "1e20", "plausible range [0, 1e+08] m"});
  add_row("time_huge.csv", "A,0,1e300,50000,140", {"time_s", "1e300", "plausible range"});
  add_row("azimuth_huge.csv", "A,0,50,50000,1e155", {"azimuth_deg", "plausible range [-360, 360] deg"});
  add_row("long_value.csv", "A,0,50," + std::string(200000, '9') + ",140", {"range_m", "(200000 bytes)"});
  add_row("long_sensor.csv", std::string(200000, 'Z') + ",0,50,50000,140", {"sensor", "(200000 bytes)"});
  for (const BadInput& c : cases) {
    SCOPED_TRACE(c.name);
    const Outcome o = run("solve --sensors " + c.sensors.string() + " --plots " + c.plots.string() +
                          " --method ls-linear --out " + result.string());
    std::vector<std::string> needles = c.needles;
    needles.push_back(c.named.string() + ":" + std::to_string(line_containing(slurp(c.named), c.line_of)) + ": ");
    expect_input_error(o, needles, result);
    EXPECT_LT(o.err.size(), 1000u) << "a long value is echoed whole";
  }
  {  // the same method twice is an error, not two runs
    const Outcome o = run("solve --sensors " + rec.sensors.string() + " --plots " + rec.plots.string() +
                          " --method ls-linear --method ls-linear --out " + result.string());
    expect_input_error(o, {"--method", "given twice"}, result);
  }
}

// Scenario specs that ask for implausible values or for more work than the limit are refused
// before anything is allocated or written, naming the file, line and field.
TEST(Cli, ScenarioSizeAndRangesAreCheckedBeforeAnyWork) {
  const nlohmann::json base = nlohmann::json::parse(slurp(fs::path(REGBENCH_SOURCE_DIR) / "scenarios" / "presets" / "crossing.json"));
  struct Case {
    std::string name, pointer;
    nlohmann::json value;
    std::string field, what;
  };
  const std::vector<Case> cases = {
      {"duration", "/duration_s", 1e12, "duration_s", "plausible range [0.001, 1e+08] s"},
      {"period", "/sensors/0/scan_period_s", 1e-9, "sensors[0].scan_period_s", "plausible range"},
      {"count", "/targets/0/count", 1e9, "targets[0].count", "plausible range [1, 1e+06]"},
      {"size", "/targets/0/count", 1000000, "targets[0].count", "beyond the limit of 3e+07 (--max-plots)"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    nlohmann::json j = base;
    j[nlohmann::json::json_pointer(c.pointer)] = c.value;
    const fs::path spec = dir() / ("spec_" + c.name + ".json");
    const std::string text = j.dump(2);
    std::ofstream(spec) << text;
    const std::string key = c.pointer.substr(c.pointer.rfind('/') + 1);
    const long line = line_containing(text, "\"" + key + "\"");
    for (const std::string cmd : {"simulate", "run"}) {
      const fs::path out = dir() / ("out_" + c.name + "_" + cmd);
      const Outcome o = run(cmd + " " + spec.string() + " --out " + out.string() +
                            (cmd == "run" ? " --methods ls-linear --no-plots --no-progress" : ""));
      EXPECT_EQ(o.status, 2) << cmd << ": " << o.err;
      for (const std::string& needle :
           {spec.string() + ":" + std::to_string(line) + ": ", "field '" + c.field + "'", c.what})
        EXPECT_NE(o.err.find(needle), std::string::npos) << cmd << ": '" << needle << "' not in " << o.err;
      EXPECT_FALSE(fs::exists(out)) << cmd;
    }
  }
  // --max-plots raises the limit: the "size" case runs with a larger one (one trial, one method).
  nlohmann::json j = base;
  j["targets"][0]["count"] = 2000;
  const fs::path spec = dir() / "spec_2000.json";
  std::ofstream(spec) << j.dump(2);
  EXPECT_EQ(run("simulate " + spec.string() + " --out " + (dir() / "sim_small_limit").string() + " --max-plots 1000").status, 2);
  EXPECT_EQ(run("simulate " + spec.string() + " --out " + (dir() / "sim_large_limit").string() + " --max-plots 1e6").status, 0);
}

// Rows no radar produces are warned about; --gate-implausible drops and counts them. CR-only line
// endings are accepted.
TEST(Cli, ImplausibleRowsAreWarnedAboutAndGatedOnRequest) {
  const Recorded rec = tiny_dataset();
  const fs::path result = dir() / "RESULT_gate.json";
  const fs::path far = plots_with_line(rec, 6, "A,0,41,2e6,140", "far.csv");
  const std::string solve = "solve --sensors " + rec.sensors.string() + " --method ls-linear --out " + result.string();
  const Outcome warned = run(solve + " --plots " + far.string());
  ASSERT_EQ(warned.status, 0) << warned.err;
  EXPECT_NE(warned.err.find("warning: " + far.string() + ":6: field 'range_m'"), std::string::npos) << warned.err;
  EXPECT_NE(warned.err.find("instrumented range [0, 1e+06] m"), std::string::npos) << warned.err;
  nlohmann::json r = nlohmann::json::parse(slurp(result));
  EXPECT_EQ(r["implausible_rows"]["count"], 1);
  EXPECT_EQ(r["implausible_rows"]["gated"], 0);
  const long plots_all = r["plots"].get<long>();
  // Gated: the far row and a row outside the plausible range (otherwise an error) are dropped.
  std::string text = slurp(far);
  text += "B,0,55,1e20,10\n";
  const fs::path both = dir() / "far_and_absurd.csv";
  std::ofstream(both) << text;
  EXPECT_EQ(run(solve + " --plots " + both.string()).status, 2);
  const Outcome gated = run(solve + " --plots " + both.string() + " --gate-implausible");
  ASSERT_EQ(gated.status, 0) << gated.err;
  r = nlohmann::json::parse(slurp(result));
  EXPECT_EQ(r["implausible_rows"]["gated"], 2);
  EXPECT_EQ(r["plots"].get<long>(), plots_all - 1);  // one more row in the file, two dropped
  for (const auto& m : r["methods"]) EXPECT_TRUE(m["ok"].get<bool>()) << m.dump();
  // CR-only line endings (old Mac files) read like LF ones.
  std::string cr = slurp(rec.plots);
  std::replace(cr.begin(), cr.end(), '\n', '\r');
  const fs::path crp = dir() / "cr_only.csv";
  std::ofstream(crp) << cr;
  const Outcome o = run(solve + " --plots " + crp.string());
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(nlohmann::json::parse(slurp(result))["plots"].get<long>(), plots_all);
}

// A sensor without plots leaves its own biases unknown, not everyone's.
TEST(Cli, ASensorWithoutPlotsNullsOnlyItsOwnBound) {
  const Recorded rec = tiny_dataset();
  const fs::path three = sensors_with(rec, "three.json", [](nlohmann::json& s) {
    nlohmann::json c = s["sensors"][1];
    c["id"] = "C";
    c["site"] = {30000.0, 50000.0, 0.0};
    s["sensors"].push_back(c);
  });
  const fs::path result = dir() / "RESULT_three.json";
  const Outcome o = run("solve --sensors " + three.string() + " --plots " + rec.plots.string() +
                        " --method ls-linear --out " + result.string());
  ASSERT_EQ(o.status, 0) << o.err;
  const nlohmann::json r = nlohmann::json::parse(slurp(result));
  EXPECT_EQ(r["observability"]["rank"], 4);
  for (const char* id : {"A", "B"})
    for (const char* k : {"range_m", "azimuth_deg"}) {
      ASSERT_TRUE(r["crlb"]["sigma"][id][k].is_number()) << id << " " << k << ": " << r["crlb"].dump();
      EXPECT_GT(r["crlb"]["sigma"][id][k].get<double>(), 0.0);
    }
  EXPECT_TRUE(r["crlb"]["sigma"]["C"]["range_m"].is_null());
  EXPECT_TRUE(r["crlb"]["sigma"]["C"]["azimuth_deg"].is_null());
  // The two-sensor bound is the same: C adds nothing.
  const fs::path two = dir() / "RESULT_two.json";
  ASSERT_EQ(run("solve --sensors " + rec.sensors.string() + " --plots " + rec.plots.string() +
                " --method ls-linear --out " + two.string()).status, 0);
  const nlohmann::json r2 = nlohmann::json::parse(slurp(two));
  EXPECT_NEAR(r["crlb"]["sigma"]["A"]["range_m"].get<double>(), r2["crlb"]["sigma"]["A"]["range_m"].get<double>(),
              1e-6 * r2["crlb"]["sigma"]["A"]["range_m"].get<double>());
}

// ceres-ml on the same three sensors: C's σ are null, A's and B's are stated.
TEST(Cli, CeresMlStatesTheSigmaOfEverySensorWithPlots) {
  const Recorded rec = tiny_dataset();
  const fs::path three = sensors_with(rec, "three_ml.json", [](nlohmann::json& s) {
    nlohmann::json c = s["sensors"][1];
    c["id"] = "C";
    c["site"] = {30000.0, 50000.0, 0.0};
    s["sensors"].push_back(c);
  });
  for (const char* options : {"{}", "{\"form\": \"joint\"}"}) {
    const fs::path result = dir() / "RESULT_three_ml.json";
    const Outcome o = run("solve --sensors " + three.string() + " --plots " + rec.plots.string() +
                          " --method ceres-ml --options 'ceres-ml=" + options + "' --out " + result.string());
    ASSERT_EQ(o.status, 0) << o.err;
    const nlohmann::json r = nlohmann::json::parse(slurp(result));
    const nlohmann::json& m = r["methods"][0];
    ASSERT_TRUE(m["ok"].get<bool>()) << m.dump();
    ASSERT_TRUE(m.contains("sigma")) << m.dump();
    for (const char* id : {"A", "B"})
      for (const char* k : {"range_m", "azimuth_deg"}) {
        ASSERT_TRUE(m["sigma"][id][k].is_number()) << id << " " << k << ": " << m.dump();
        EXPECT_GT(m["sigma"][id][k].get<double>(), 0.0);
      }
    EXPECT_TRUE(m["sigma"]["C"]["range_m"].is_null()) << m.dump();
    EXPECT_TRUE(m["sigma"]["C"]["azimuth_deg"].is_null()) << m.dump();
    EXPECT_NE(m["message"].get<std::string>().find("sigma unknown for C"), std::string::npos) << m.dump();
  }
}

// --options is read as strictly as every JSON input: a key given twice in one object, or options
// given twice for one method, is an error naming it (exit 2, nothing written).
TEST(Cli, OptionsJsonRefusesDuplicateKeys) {
  const Recorded rec = tiny_dataset();
  const fs::path result = dir() / "RESULT_dup.json";
  const std::string base = "solve --sensors " + rec.sensors.string() + " --plots " + rec.plots.string() +
                           " --method ceres-ml --out " + result.string();
  expect_input_error(run(base + " --options 'ceres-ml={\"loss\": \"huber\", \"loss\": \"cauchy\"}'"),
                     {"--options", "ceres-ml", "loss", "twice"}, result);
  expect_input_error(run(base + " --options 'ceres-ml={\"max_iterations\": 5, \"x\": {\"a\": 1, \"a\": 2}}'"),
                     {"--options", "x.a", "twice"}, result);
  expect_input_error(run(base + " --options 'ceres-ml={\"loss\": \"huber\"}' --options 'ceres-ml={}'"),
                     {"--options", "ceres-ml", "given twice"}, result);
  expect_input_error(run(base + " --options 'ceres-ml={\"loss\": '"), {"--options", "ceres-ml"}, result);
  // The same keys once each are fine.
  ASSERT_EQ(run(base + " --options 'ceres-ml={\"loss\": \"huber\"}'").status, 0);
}

// A method that refuses the problem (beyond its size limit) makes the solve an input error: exit 2,
// the method and its option named, no RESULT.json, and the other methods do not run.
TEST(Cli, AMethodsRefusalIsAnInputErrorOfTheSolve) {
  const Recorded rec = tiny_dataset();
  const fs::path result = dir() / "RESULT_refused.json";
  const std::string base = "solve --sensors " + rec.sensors.string() + " --plots " + rec.plots.string() +
                           " --method ls-linear --method paper-ga --out " + result.string();
  expect_input_error(run(base + " --options 'paper-ga={\"max_epoch_evaluations\": 1}'"),
                     {"paper-ga", "max_epoch_evaluations"}, result);
  ASSERT_EQ(run(base + " " + kGaSmall).status, 0);
}

// Outputs destroy nothing: a symbolic link stays a link and its target gets the result, a FIFO gets
// the bytes, /dev/null stays a device, a directory is refused, "-" is standard output.
TEST(Cli, OutputsFollowLinksAndNeverReplaceWhatIsNotARegularFile) {
  const Recorded rec = tiny_dataset();
  const std::string solve = "solve --sensors " + rec.sensors.string() + " --plots " + rec.plots.string() +
                            " --method ls-linear --out ";
  const fs::path target = dir() / "link_target.json", link = dir() / "link.json";
  std::ofstream(target) << "old";
  fs::permissions(target, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  fs::remove(link);
  fs::create_symlink(target.filename(), link);
  ASSERT_EQ(run(solve + link.string()).status, 0);
  EXPECT_TRUE(fs::is_symlink(link));
  EXPECT_EQ(fs::read_symlink(link), target.filename());
  EXPECT_TRUE(nlohmann::json::parse(slurp(target)).is_object());
  EXPECT_EQ(fs::status(target).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  // A dangling link: its target is created, the link stays.
  const fs::path dangling = dir() / "dangling.json";
  fs::remove(dangling);
  fs::create_symlink("made_by_link.json", dangling);
  ASSERT_EQ(run(solve + dangling.string()).status, 0);
  EXPECT_TRUE(fs::is_symlink(dangling));
  EXPECT_TRUE(fs::is_regular_file(dir() / "made_by_link.json"));
  // /dev/null stays the device.
  ASSERT_EQ(run(solve + "/dev/null").status, 0);
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
  // A FIFO gets the bytes and stays a FIFO.
  const fs::path fifo = dir() / "out.fifo", got = dir() / "from_fifo.json";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string reader = "cat " + fifo.string() + " > " + got.string() + " &";
  ASSERT_EQ(std::system(reader.c_str()), 0);
  ASSERT_EQ(run(solve + fifo.string()).status, 0);
  for (int i = 0; i < 50 && slurp(got).empty(); ++i) ::usleep(20000);
  EXPECT_TRUE(fs::is_fifo(fifo));
  EXPECT_TRUE(nlohmann::json::parse(slurp(got)).is_object());
  // A directory is refused; "-" is standard output.
  const fs::path d = dir() / "a_directory";
  fs::create_directories(d);
  EXPECT_EQ(run(solve + d.string()).status, 2);
  EXPECT_TRUE(fs::is_directory(d));
  const Outcome out = run(solve + "-");
  ASSERT_EQ(out.status, 0) << out.err;
  EXPECT_EQ(nlohmann::json::parse(out.out)["methods"][0]["method"], "ls-linear");
}

// merge refuses to overwrite a finished experiment or one of its inputs without --force; simulate
// refuses a non-empty directory; resume refuses fewer trials than the directory holds.
TEST(Cli, MergeSimulateAndResumeRefuseToDestroy) {
  const std::string run_base = "run crossing --methods ls-linear --no-plots --no-progress --trials 4";
  const fs::path s1 = dir() / "g_s1", s2 = dir() / "g_s2", m = dir() / "g_m", other = dir() / "g_other";
  ASSERT_EQ(run(run_base + " --shard 1/2 --out " + s1.string()).status, 0);
  ASSERT_EQ(run(run_base + " --shard 2/2 --out " + s2.string()).status, 0);
  ASSERT_EQ(run(run_base + " --seed 9 --out " + other.string()).status, 0);
  const std::string other_trials = slurp(other / "trials.csv");
  // Into another finished experiment: refused, untouched.
  Outcome o = run("merge " + other.string() + " " + s1.string() + " " + s2.string() + " --no-plots");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--force"), std::string::npos) << o.err;
  EXPECT_EQ(slurp(other / "trials.csv"), other_trials);
  // Into one of its own inputs: refused even with --force.
  const std::string s1_trials = slurp(s1 / "trials.csv");
  o = run("merge " + s1.string() + " " + s1.string() + " " + s2.string() + " --no-plots --force");
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("one of the run directories"), std::string::npos) << o.err;
  EXPECT_EQ(slurp(s1 / "trials.csv"), s1_trials);
  ASSERT_EQ(run("merge " + m.string() + " " + s1.string() + " " + s2.string() + " --no-plots").status, 0);
  EXPECT_EQ(run("merge " + m.string() + " " + s1.string() + " " + s2.string() + " --no-plots").status, 2);
  EXPECT_EQ(run("merge " + m.string() + " " + s1.string() + " " + s2.string() + " --no-plots --force").status, 0);
  // simulate into a non-empty directory.
  o = run("simulate crossing --out " + m.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("not empty"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(m / "PLOTS.csv"));
  // resume with fewer trials than the directory holds.
  o = run("run crossing --methods ls-linear --no-plots --no-progress --seed 9 --trials 2 --resume --out " + other.string());
  EXPECT_EQ(o.status, 2);
  EXPECT_NE(o.err.find("--trials 4"), std::string::npos) << o.err;
  EXPECT_EQ(slurp(other / "trials.csv"), other_trials);
}

// A rethrown error names its field once.
TEST(Cli, ErrorsNameTheirFieldOnce) {
  const Recorded rec = tiny_dataset();
  // Only A's plots: building the problem fails (no overlap) in the core, and the CLI re-throws it
  // with the file.
  std::ifstream in(rec.plots);
  std::string line, text;
  while (std::getline(in, line))
    if (line.rfind("B,", 0) != 0) text += line + "\n";
  const fs::path p = dir() / "only_a.csv";
  std::ofstream(p) << text;
  const Outcome o = run("solve --sensors " + rec.sensors.string() + " --plots " + p.string() + " --method ls-linear");
  EXPECT_NE(o.err.find(p.string() + ": field 'time_s': no time overlap"), std::string::npos) << o.err;
  EXPECT_EQ(o.status, 2);
  const auto first = o.err.find("field 'time_s'");
  ASSERT_NE(first, std::string::npos) << o.err;
  EXPECT_EQ(o.err.find("field 'time_s'", first + 1), std::string::npos) << o.err;
}

namespace {
class Cleanup : public ::testing::Environment {
 public:
  void TearDown() override { fs::remove_all(dir()); }
};
[[maybe_unused]] ::testing::Environment* const kCleanup = ::testing::AddGlobalTestEnvironment(new Cleanup);
}  // namespace

namespace {

// The cell of trials.csv in the row of (trial, method) and the column named `column`.
std::string trials_cell(const fs::path& csv, long trial, const std::string& method, const std::string& column) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  auto split = [](const std::string& s) {
    std::vector<std::string> cells;
    std::stringstream ss(s);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    return cells;
  };
  const std::vector<std::string> header = split(line);
  const auto col = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    if (cells.at(col("trial")) == std::to_string(trial) && cells.at(col("method")) == method)
      return cells.at(col(column));
  }
  return "";
}

}  // namespace

// `simulate` takes the scenario's run.seed by default, as `run` does: its trial T is run's trial T
// (the same true biases), and --seed still overrides it.
TEST(Cli, SimulateIsSeededAsRunIs) {
  nlohmann::json spec = read_json_file(std::string(REGBENCH_SOURCE_DIR) + "/scenarios/presets/crossing.json");
  spec["name"] = "seeded";
  spec["run"] = {{"seed", 7}, {"trials", 2}};
  const fs::path file = dir() / "seeded.json", runs = dir() / "seeded_run";
  std::ofstream(file) << spec.dump(1);
  ASSERT_EQ(run("run " + file.string() + " --methods ls-linear --no-plots --no-progress --out " + runs.string()).status, 0);
  ASSERT_EQ(run("simulate " + file.string() + " --trial 1 --out " + (dir() / "seeded_t1").string()).status, 0);
  const nlohmann::json truth = read_json_file((dir() / "seeded_t1" / "TRUTH.json").string());
  const std::string cell = trials_cell(runs / "trials.csv", 1, "ls-linear", "true_A.range");
  ASSERT_FALSE(cell.empty());
  EXPECT_EQ(std::stod(cell), truth["biases"]["A"]["range_m"].get<double>());
  ASSERT_EQ(run("simulate " + file.string() + " --trial 1 --seed 1 --out " + (dir() / "seeded_s1").string()).status, 0);
  EXPECT_NE(read_json_file((dir() / "seeded_s1" / "TRUTH.json").string())["biases"], truth["biases"]);
}
