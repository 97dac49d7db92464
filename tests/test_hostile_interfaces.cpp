// Hostile but fair use of the interfaces: every limit and check sits in the library code that the
// CLI, Python, MPI and scenario runs share, so each is tested there, and once through the CLI for
// its exit status and the files it must not leave.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "regbench/core/error.hpp"
#include "regbench/core/method.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/csv_table.hpp"
#include "regbench/scenarios/montecarlo.hpp"
#include "regbench/scenarios/recorded.hpp"
#include "regbench/scenarios/scenario.hpp"
#include "regbench/scenarios/simulate.hpp"
#include "regbench/scenarios/solve.hpp"

namespace fs = std::filesystem;
using namespace regbench;
using namespace regbench::scenarios;

namespace {

const std::string kBinary = std::string(REGBENCH_BINARY_DIR) + "/bin/regbench";

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("regbench_test_hostile_" + std::to_string(::getpid())) / name;
  fs::remove_all(p);
  fs::create_directories(p.parent_path());
  return p;
}

struct Outcome {
  int status = -1;
  std::string err;
};

Outcome run_cli(const std::string& args) {
  const fs::path e = scratch("stderr.txt");
  const std::string cmd = kBinary + " " + args + " >/dev/null 2>" + e.string();
  const int rc = std::system(cmd.c_str());
  std::ifstream in(e);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

// Trial 0 of the crossing preset (what `regbench simulate crossing` writes): two radars, range
// and azimuth free, one target.
Dataset crossing() { return simulate(resolve_scenario("crossing"), derive_seed(1, 0, 0)).dataset; }

SolveRequest request(std::vector<MethodSpec> methods, int threads = 1) {
  SolveRequest r;
  r.methods = std::move(methods);
  r.max_evaluations = 3000;
  r.threads = threads;
  r.sensors_file = "SENSORS.json";
  r.plots_file = "PLOTS.csv";
  return r;
}

// The error's field, or "" when `f` threw none.
template <class F>
std::string input_error_field(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.field().empty() ? "(no field) " + e.message() : e.field();
  }
  return "";
}

const nlohmann::json& method_entry(const nlohmann::json& result, const std::string& id) {
  for (const auto& m : result.at("methods"))
    if (m.at("method") == id) return m;
  throw std::runtime_error("no method " + id + " in the result");
}

}  // namespace

// One limit for the thread count, on the library entry points every interface calls.
TEST(HostileInterfaces, ThreadCountIsBoundedOnEveryEntryPoint) {
  EXPECT_NO_THROW(require_thread_count(kMaxThreads, "threads"));
  for (long t : {0L, -1L, static_cast<long>(kMaxThreads) + 1, 1000000L})
    EXPECT_EQ(input_error_field([&] { require_thread_count(t, "threads"); }), "threads") << t;

  EXPECT_EQ(input_error_field([] { solve_recorded(crossing(), request({{"gls", {}, ""}}, kMaxThreads + 1)); }),
            "threads");
  RunConfig c;
  c.spec = resolve_scenario("crossing");
  c.methods = {{"gls", {}, ""}};
  c.trials = 1;
  c.threads = kMaxThreads + 1;
  c.out_dir = scratch("threads").string();
  c.progress = 0;
  EXPECT_EQ(input_error_field([&] { run_monte_carlo(c); }), "--threads");
  EXPECT_FALSE(fs::exists(c.out_dir)) << "nothing is written before the check";
}

// Reported velocities no aircraft flies are errors of the reader, naming file, line and column.
TEST(HostileInterfaces, KinematicColumnsOutsideTheirPlausibleRangeAreErrors) {
  const Dataset d = crossing();
  const fs::path dir = scratch("kinematics");
  fs::create_directories(dir);
  write_sensors_json(d, (dir / "SENSORS.json").string());
  write_plots_csv(d, (dir / "PLOTS.csv").string());
  std::ifstream in(dir / "PLOTS.csv");
  std::string header, first, rest, line;
  std::getline(in, header);
  std::getline(in, first);
  while (std::getline(in, line)) rest += line + ",,,\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"ground_speed_mps", ",,1e308,0"}, {"heading_deg", ",,200,1e308"}, {"flight_level", ",1e308,,"},
      {"ground_speed_mps", ",,-1,0"}};
  for (const auto& [field, cells] : cases) {
    const fs::path plots = dir / "PLOTS_kin.csv", result = dir / "RESULT.json";
    std::ofstream(plots) << header << ",flight_level,ground_speed_mps,heading_deg\n" << first << cells << "\n" << rest;
    const Outcome o = run_cli("solve --sensors " + (dir / "SENSORS.json").string() + " --plots " + plots.string() +
                              " --method gls --alignment short-track --out " + result.string());
    EXPECT_EQ(o.status, 2) << field << ": " << o.err;
    EXPECT_NE(o.err.find("PLOTS_kin.csv:2"), std::string::npos) << o.err;
    EXPECT_NE(o.err.find(field), std::string::npos) << o.err;
    EXPECT_FALSE(fs::exists(result));
  }
}

// A value that overflows the model makes every objective evaluation non-finite: whatever the
// search reports, the shared method runner says failed. Built past the reader (which refuses such
// values) so that the rule itself is what is tested.
TEST(HostileInterfaces, AMethodWhoseEveryEvaluationFailedIsFailed) {
  AlignmentOptions alignment;
  alignment.mode = AlignmentMode::kShortTrack;
  Dataset d = crossing();
  ReportedVelocity overflowing;
  overflowing.ground_speed_mps = 1e308;
  overflowing.heading_deg = 0.0;
  alignment.short_track.reported.assign(d.plots.size(), overflowing);
  const Problem broken(d, alignment);
  const Problem healthy(d);
  const std::vector<MethodSpec> methods = {
      {"paper-ga", {{"population", 16}, {"generations", 40}}, ""}, {"pagmo-de", {}, ""}, {"pagmo-cmaes", {}, ""},
      {"nlopt-direct-l", {}, ""}, {"paper-objective-exact", {}, ""}, {"gls", {}, ""}, {"ls-linear", {}, ""},
      {"rtqc", {}, ""}, {"median", {}, ""}, {"ceres-ls", {}, ""}};
  for (const MethodSpec& m : methods) {
    const MethodRun run = run_method(broken, m, 2000, 1);
    EXPECT_FALSE(run.ok) << m.name << ": " << termination_name(run.result.termination) << ", " << run.result.message;
    EXPECT_EQ(run.result.termination, Termination::kFailed) << m.name;
    EXPECT_TRUE(run_method(healthy, m, 2000, 1).ok) << m.name << " on the same plots, not overflowed";
  }
}

// Both clock offsets free: a common clock offset is not observable under straight flight. Each
// method's termination is judged at its own estimate, so it is the same alone and after another.
TEST(HostileInterfaces, TerminationDoesNotDependOnTheOtherMethods) {
  Dataset d = crossing();
  for (Sensor& s : d.sensors) s.free[static_cast<int>(BiasComponent::kTime)] = true;
  const std::vector<std::string> names = {"gls", "askf", "ls-linear"};
  for (const std::string& a : names)
    for (const std::string& b : names) {
      if (a == b) continue;
      const nlohmann::json alone = solve_recorded(d, request({{b, {}, ""}})).result;
      const nlohmann::json after = solve_recorded(d, request({{a, {}, ""}, {b, {}, ""}})).result;
      EXPECT_EQ(method_entry(alone, b).at("termination"), method_entry(after, b).at("termination"))
          << b << " alone and after " << a;
      EXPECT_EQ(method_entry(alone, b).at("biases"), method_entry(after, b).at("biases")) << b;
    }
}

// A job whose trace rows reached the journal but whose trials rows did not (interrupted between
// the two writes) is not done: resume runs it again, and the directory equals an uninterrupted run.
TEST(HostileInterfaces, ResumeRerunsAJobWithTraceRowsOnly) {
  RunConfig c;
  c.spec = resolve_scenario("crossing");
  c.scenario_source = "crossing";
  c.methods = {{"ls-linear", {}, ""}, {"gls", {}, ""}};
  c.trials = 3;
  c.progress = 0;
  const fs::path whole = scratch("whole"), cut = scratch("cut");
  c.out_dir = whole.string();
  run_monte_carlo(c);

  fs::create_directories(cut);
  fs::copy_file(whole / "run.json", cut / "run.json");
  const CsvTable trials = read_csv_file((whole / "trials.csv").string());
  const int trial = trials.column("trial");
  CsvTable partial{trials.header, {}, false};
  for (const auto& row : trials.rows)
    if (row[static_cast<std::size_t>(trial)] != "2") partial.rows.push_back(row);
  std::ofstream(cut / "trials.partial.csv") << partial.text();
  fs::copy_file(whole / "trace.csv", cut / "trace.partial.csv");  // every job's trace rows

  c.out_dir = cut.string();
  c.resume = true;
  const RunStats s = run_monte_carlo(c);
  EXPECT_EQ(s.jobs_skipped, 2);
  EXPECT_EQ(s.jobs_run, 1);
  const Comparison cmp = compare_runs(whole.string(), cut.string());
  EXPECT_TRUE(cmp.identical) << (cmp.differences.empty() ? "" : cmp.differences.front());
}

// An option a method cannot honour is an InputError before the method answers: at creation when
// the option alone decides it, at the start of the solve when the data do.
TEST(HostileInterfaces, ImpossibleOptionsAreInputErrors) {
  for (const char* name : {"pagmo-sga", "pagmo-de", "pagmo-cmaes", "pagmo-pso", "pagmo-pso-gen"}) {
    EXPECT_EQ(input_error_field([&] { MethodRegistry::instance().create(name, {{"population", 1}}); }),
              std::string(name) + ".population");
    EXPECT_NO_THROW(MethodRegistry::instance().create(name, {{"population", 0}}));
  }
  // Crossing: four free parameters.
  const std::vector<std::tuple<std::string, nlohmann::json, std::string>> refused = {
      {"nlopt-crs2-lm", {{"population", 4}}, "nlopt-crs2-lm.population"},
      {"median", {{"window", 1}}, "median.window"},
      {"ml-track", {{"trajectory", "spline"}, {"knot_spacing_s", 1}}, "ml-track.knot_spacing_s"},
      {"ml-track", {{"knot_spacing_s", 1e-4}}, "ml-track.knot_spacing_s"}};
  for (const auto& [name, options, field] : refused) {
    EXPECT_EQ(input_error_field([&] { solve_recorded(crossing(), request({{"gls", {}, ""}, {name, options, ""}})); }),
              field)
        << options.dump();
  }
  const std::vector<std::pair<std::string, nlohmann::json>> honoured = {
      {"nlopt-crs2-lm", {{"population", 5}}}, {"median", {{"window", 2}}},
      {"ml-track", {{"trajectory", "spline"}, {"knot_spacing_s", 40}}}};
  for (const auto& [name, options] : honoured) {
    const nlohmann::json r = solve_recorded(crossing(), request({{name, options, ""}})).result;
    EXPECT_TRUE(method_entry(r, name).at("ok").get<bool>()) << name << " " << options.dump();
  }
}

// Through the CLI: exit status 2 and no RESULT.json, also beside a method that succeeds.
TEST(HostileInterfaces, CliRefusesAnImpossibleOptionWithStatus2) {
  const Dataset d = crossing();
  const fs::path dir = scratch("options");
  fs::create_directories(dir);
  write_sensors_json(d, (dir / "SENSORS.json").string());
  write_plots_csv(d, (dir / "PLOTS.csv").string());
  const fs::path result = dir / "RESULT.json";
  const std::string input = "solve --sensors " + (dir / "SENSORS.json").string() + " --plots " +
                            (dir / "PLOTS.csv").string() + " --out " + result.string() + " --method gls ";
  for (const std::string& method : {std::string("--method median --options 'median={\"window\": 1}'"),
                                    std::string("--method ml-track --options 'ml-track={\"knot_spacing_s\": 1e-4}'")}) {
    const Outcome o = run_cli(input + method);
    EXPECT_EQ(o.status, 2) << o.err;
    EXPECT_NE(o.err.find(method.find("median") != std::string::npos ? "median.window" : "ml-track.knot_spacing_s"),
              std::string::npos)
        << o.err;
    EXPECT_FALSE(fs::exists(result));
  }
}

// A run checks its methods on its first trial: an option no trial can honour is an InputError
// before any file, not a directory of failed rows.
TEST(HostileInterfaces, RunRefusesAnOptionItsTrialsCannotHonourBeforeWriting) {
  RunConfig c;
  c.spec = resolve_scenario("crossing");
  c.methods = {{"gls", {}, ""}, {"median", {{"window", 1}}, ""}};
  c.trials = 2;
  c.progress = 0;
  c.out_dir = scratch("run-options").string();
  EXPECT_EQ(input_error_field([&] { run_monte_carlo(c); }), "median.window");
  EXPECT_FALSE(fs::exists(c.out_dir));
  c.methods[1].options = {{"window", 2}};
  EXPECT_EQ(run_monte_carlo(c).failures, 0);
}
