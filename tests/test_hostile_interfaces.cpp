// Hostile but fair use of the interfaces: every limit and check sits in the library code that the
// CLI, Python, MPI and scenario runs share, so each is tested there, and once through the CLI for
// its exit status and the files it must not leave.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <fstream>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "regbench/core/error.hpp"
#include "regbench/core/method.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/scenarios/io/csv_table.hpp"
#include "regbench/scenarios/io/estimated_components.hpp"
#include "regbench/scenarios/io/input_files.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/tracking_run.hpp"
#include "regbench/scenarios/io/output_paths.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/solve/solve.hpp"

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

// Crossing under the short-track alignment with a reported ground speed of 1e308 m/s on every
// plot: every evaluation of the epoch model overflows. Built past the reader, which refuses it.
Problem overflowed_short_track() {
  AlignmentOptions alignment;
  alignment.mode = AlignmentMode::kShortTrack;
  Dataset d = crossing();
  ReportedVelocity overflowing;
  overflowing.ground_speed_mps = 1e308;
  overflowing.heading_deg = 0.0;
  alignment.short_track.reported.assign(d.plots.size(), overflowing);
  return Problem(d, alignment);
}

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
  const Problem broken = overflowed_short_track();
  const Problem healthy(crossing());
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

// Ceres' passes whose residuals cannot be evaluated are failed evaluations of the Problem like an
// objective's (Problem::checked), so that the runner's rule above sees them.
TEST(HostileInterfaces, CeresPassesThatCannotBeEvaluatedAreFailedEvaluations) {
  const Problem broken = overflowed_short_track();
  const MethodRun run = run_method(broken, {"ceres-ml", {}, ""}, 2000, 1);
  EXPECT_FALSE(run.ok) << run.result.message;
  EXPECT_GT(broken.failed_evaluations(), 0) << run.result.message;
  EXPECT_EQ(broken.failed_evaluations(), broken.evaluations()) << "each pass counted once";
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
  // A window shorter than two revisits (crossing scans every 10 s), as solve --window refuses it:
  // every trial's window tests had been NaN with a note.
  c.methods[1].options = {{"window", 2}};
  c.window = WindowOptions{5.0, 0.0, 0.05};
  EXPECT_EQ(input_error_field([&] { run_monte_carlo(c); }), "window");
  EXPECT_FALSE(fs::exists(c.out_dir));
  c.window.reset();
  EXPECT_EQ(run_monte_carlo(c).failures, 0);
}

// A tracking run (`track`, Python's track(), regbench-mpi track: one TrackingJobs) refuses the same
// options before a trial is tracked: each had been run window by window and written as rows.
TEST(HostileInterfaces, TrackRefusesAnOptionItsTrialsCannotHonour) {
  TrackingRun run;
  run.spec = resolve_scenario("gain-clock");
  run.trials = 1;
  run.options.window_s = 500.0;
  for (const auto& [name, options, field] :
       {std::tuple<std::string, nlohmann::json, std::string>{"median", {{"window", 1}}, "median.window"},
        {"nlopt-crs2-lm", {{"population", 1}}, "nlopt-crs2-lm.population"},
        {"ml-track", {{"knot_spacing_s", 1e-4}}, "ml-track.knot_spacing_s"}}) {
    run.methods = {{"gls", {}, ""}, {name, options, ""}};
    EXPECT_EQ(input_error_field([&] { TrackingJobs jobs(run); }), field) << name;
  }
  run.methods = {{"gls", {}, ""}, {"median", {}, ""}};
  EXPECT_EQ(TrackingJobs(run).count(), 1);
  run.options.window_s = 1.0;  // shorter than two revisits of every radar
  EXPECT_EQ(input_error_field([&] { TrackingJobs jobs(run); }), "window");
}

// ---- file safety ---------------------------------------------------------------------------------

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// SENSORS.json and PLOTS.csv of crossing's trial 0 in a fresh scratch directory.
fs::path recording(const std::string& name) {
  const Dataset d = crossing();
  const fs::path dir = scratch(name);
  fs::create_directories(dir);
  write_sensors_json(d, (dir / "SENSORS.json").string());
  write_plots_csv(d, (dir / "PLOTS.csv").string());
  return dir;
}

}  // namespace

// A run's files in its directory are never its scenario file, even with --force (CLI, Python, MPI:
// run_monte_carlo): `run DIR/run.json --out DIR --force` had written run.json over the scenario.
TEST(HostileFiles, ARunDoesNotWriteOverItsScenarioFile) {
  const fs::path dir = scratch("run-over-spec");
  fs::create_directories(dir);
  const std::string spec = (dir / "run.json").string();
  std::ofstream(spec) << to_json(resolve_scenario("crossing")).dump();
  const std::string kept = slurp(spec);
  RunConfig c;
  c.spec = resolve_scenario(spec);
  c.scenario_source = spec;
  c.methods = {{"gls", {}, ""}};
  c.trials = 1;
  c.progress = 0;
  c.overwrite = true;
  c.out_dir = dir.string();
  EXPECT_EQ(input_error_field([&] { run_monte_carlo(c); }), "--out");
  EXPECT_EQ(slurp(spec), kept);
}

// The rules of output_paths.hpp, on the library call every command makes.
TEST(HostileFiles, OutputRulesCompareFilesByIdentity) {
  const fs::path dir = recording("identity");
  const std::string plots = (dir / "PLOTS.csv").string();
  fs::create_symlink(dir / "PLOTS.csv", dir / "link.csv");
  fs::create_hard_link(dir / "PLOTS.csv", dir / "hard.csv");
  for (const std::string& out : {plots, (dir / "." / "PLOTS.csv").string(), (dir / "link.csv").string(),
                                 (dir / "hard.csv").string()}) {
    EXPECT_EQ(input_error_field([&] { check_output({out, "--out", OutputTarget::Kind::kFile, true, {plots}, {}}); }),
              "--out")
        << out;
  }
  EXPECT_NO_THROW(check_output({(dir / "RESULT.json").string(), "--out", OutputTarget::Kind::kFile, false, {plots}, {}}));
  EXPECT_NO_THROW(check_output({"-", "--out", OutputTarget::Kind::kFile, false, {plots}, {}}));
  // A file that must be new; a directory that must be empty.
  EXPECT_EQ(input_error_field([&] { check_output({plots, "--asterix", OutputTarget::Kind::kNewFile, false, {}, {}}); }),
            "--asterix");
  EXPECT_NO_THROW(check_output({plots, "--asterix", OutputTarget::Kind::kNewFile, true, {}, {}}));
  EXPECT_EQ(input_error_field([&] { check_output({dir.string(), "--out", OutputTarget::Kind::kDirectory, false, {}, {}}); }),
            "--out");
  EXPECT_NO_THROW(check_output({dir.string(), "--out", OutputTarget::Kind::kDirectory, true, {}, {}}));
  EXPECT_EQ(input_error_field([&] { check_output({plots, "--out", OutputTarget::Kind::kDirectory, true, {}, {}}); }),
            "--out");
  EXPECT_EQ(input_error_field([&] { check_output({dir.string(), "--out", OutputTarget::Kind::kFile, true, {}, {}}); }),
            "--out");
  // A file written into a directory is no input either, --force or not.
  EXPECT_EQ(input_error_field([&] {
              check_output({dir.string(), "--out", OutputTarget::Kind::kDirectory, true, {plots}, {"PLOTS.csv"}});
            }),
            "--out");
  EXPECT_NO_THROW(check_output({dir.string(), "--out", OutputTarget::Kind::kDirectory, true, {plots}, {"RESULT.json"}}));
}

TEST(HostileFiles, NamesThatBecomeFileNamesAreOnePathComponent) {
  for (const std::string& bad : {std::string(""), std::string("."), std::string(".."), std::string("../../victim"),
                                 std::string("a/b"), std::string("a\0b", 3)})
    EXPECT_EQ(input_error_field([&] { require_path_component(bad, "f.json", "name"); }), "name") << bad;
  for (const char* good : {"crossing", "noise sweep", "..a", "a.b", "ml-track@2"})
    EXPECT_NO_THROW(require_path_component(good, "f.json", "name")) << good;
}

// solve never writes RESULT.json over one of its inputs, whatever the name it is given by.
TEST(HostileFiles, SolveRefusesToOverwriteItsInput) {
  const fs::path dir = recording("solve-own-input");
  const std::string before = slurp(dir / "PLOTS.csv");
  for (const std::string& out : {(dir / "PLOTS.csv").string(), (dir / "." / "PLOTS.csv").string(),
                                 (dir / "SENSORS.json").string()}) {
    const Outcome o = run_cli("solve --sensors " + (dir / "SENSORS.json").string() + " --plots " +
                              (dir / "PLOTS.csv").string() + " --method ls-linear --out " + out);
    EXPECT_EQ(o.status, 2) << o.err;
    EXPECT_NE(o.err.find("the same file"), std::string::npos) << o.err;
  }
  EXPECT_EQ(slurp(dir / "PLOTS.csv"), before);
}

// paper and simulate --asterix replace nothing without --force.
TEST(HostileFiles, PaperAndSimulateAsterixRefuseWithoutForce) {
  const fs::path run = scratch("paper-run");
  fs::create_directories(run);
  std::ofstream(run / "trials.csv") << "an earlier run\n";
  const Outcome o = run_cli("paper --trials 1 --methods paper-ga,ls-linear --no-plots --out " + run.string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("--force"), std::string::npos) << o.err;
  EXPECT_EQ(slurp(run / "trials.csv"), "an earlier run\n");

  const fs::path sim = scratch("simulate-asterix"), file = scratch("recording.ast");
  std::ofstream(file) << "keep me";
  Outcome s = run_cli("simulate ssr-3d --out " + sim.string() + " --asterix " + file.string());
  EXPECT_EQ(s.status, 2) << s.err;
  EXPECT_EQ(slurp(file), "keep me");
  EXPECT_FALSE(fs::exists(sim / "PLOTS.csv"));
  s = run_cli("simulate ssr-3d --out " + sim.string() + " --asterix " + file.string() + " --force");
  EXPECT_EQ(s.status, 0) << s.err;
  EXPECT_NE(slurp(file), "keep me");
  // The scenario file where simulate --force would write its PLOTS.csv: refused, the file kept.
  const fs::path spec = sim / "PLOTS.csv";
  std::ofstream(spec) << to_json(resolve_scenario("crossing")).dump();
  const std::string kept = slurp(spec);
  s = run_cli("simulate " + spec.string() + " --out " + sim.string() + " --force");
  EXPECT_EQ(s.status, 2) << s.err;
  EXPECT_NE(s.err.find("the same file"), std::string::npos) << s.err;
  EXPECT_EQ(slurp(spec), kept);
}

// A scenario's name and a method's label name files: "../../victim" and ".." are refused before
// anything is written, on every interface (the scenario parser and the run itself check them).
TEST(HostileFiles, ScenarioNamesAndMethodLabelsCannotLeaveTheDirectory) {
  nlohmann::json spec = to_json(resolve_scenario("crossing"));
  spec["name"] = "../../victim";
  EXPECT_EQ(input_error_field([&] { parse_scenario(spec, "evil.json"); }), "name");
  spec["name"] = "fine";
  spec["run"] = {{"methods", {{{"name", "gls"}, {"label", ".."}}}}};
  const fs::path dir = scratch("labels");
  fs::create_directories(dir);
  std::ofstream(dir / "evil.json") << spec.dump(1);
  const Outcome o = run_cli("run " + (dir / "evil.json").string() + " --trials 1 --no-plots --out " +
                            (dir / "out").string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("run.methods[0].label"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir / "out"));

  RunConfig c;
  c.spec = resolve_scenario("crossing");
  c.methods = {{"gls", {}, ".."}};
  c.trials = 1;
  c.progress = 0;
  c.out_dir = (dir / "direct").string();
  EXPECT_EQ(input_error_field([&] { run_monte_carlo(c); }), "--methods");
  EXPECT_FALSE(fs::exists(c.out_dir));
}

// --ioh is checked before the first trial: a destination it would refuse leaves no run behind.
TEST(HostileFiles, IohDestinationIsCheckedBeforeTheRun) {
  const fs::path dir = scratch("ioh-early");
  fs::create_directories(dir / "ioh");
  std::ofstream(dir / "ioh" / "earlier") << "x";
  const Outcome o = run_cli("run crossing --methods ls-linear --trials 2 --no-plots --no-progress --out " +
                            (dir / "run").string() + " --ioh " + (dir / "ioh").string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("--ioh"), std::string::npos) << o.err;
  EXPECT_FALSE(fs::exists(dir / "run"));
}

// ---- work before the checks ----------------------------------------------------------------------

// 1,000 sensors without a plot made the solve run for minutes on matrices the data say nothing
// about; they are refused by the reader every interface shares, naming the first.
TEST(HostileLimits, SensorsWithoutPlotsAreRefusedBeforeTheSolve) {
  const fs::path dir = recording("plotless");
  nlohmann::json sensors = nlohmann::json::parse(slurp(dir / "SENSORS.json"));
  auto with_empty = [&](std::size_t n) {
    nlohmann::json s = sensors;
    for (std::size_t i = 0; i < n; ++i) {
      nlohmann::json e = s["sensors"][1];
      e["id"] = "empty" + std::to_string(i);
      s["sensors"].push_back(e);
    }
    std::ofstream(dir / "SENSORS_empty.json") << s.dump(1);
    return (dir / "SENSORS_empty.json").string();
  };
  const std::string plots = (dir / "PLOTS.csv").string();
  EXPECT_NO_THROW(read_recorded(with_empty(kMaxSensorsWithoutPlots), plots));
  const std::string many = with_empty(1000);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(input_error_field([&] { read_recorded(many, plots); }), "sensors[2]");
  const Outcome o = run_cli("solve --sensors " + many + " --plots " + plots + " --method ls-linear --threads 1 --out " +
                            (dir / "RESULT.json").string());
  EXPECT_EQ(o.status, 2) << o.err;
  EXPECT_NE(o.err.find("1000 sensors with free components have no plot"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("\"estimate\": []"), std::string::npos) << o.err;  // what to do
  EXPECT_NE(o.err.find("empty0"), std::string::npos) << o.err;
  // The reader's work only (a second on a loaded machine), not a solve of minutes.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 30.0);
  EXPECT_FALSE(fs::exists(dir / "RESULT.json"));
  // Sensors with nothing to estimate cost the solve nothing: not counted, in any number.
  nlohmann::json fixed = nlohmann::json::parse(slurp(many));
  for (std::size_t i = 2; i < fixed["sensors"].size(); ++i) fixed["sensors"][i]["estimate"] = nlohmann::json::array();
  std::ofstream(dir / "SENSORS_fixed.json") << fixed.dump(1);
  EXPECT_EQ(read_recorded((dir / "SENSORS_fixed.json").string(), plots).dataset.sensors.size(), 1002u);
}

// A device never ends: refused by name before reading, like a directory, on every reader.
TEST(HostileLimits, DevicesAndDirectoriesAreNotInputFiles) {
  EXPECT_EQ(input_error_field([] { require_input_file("/dev/zero", "--plots"); }), "--plots");
  EXPECT_EQ(input_error_field([] { require_input_file(fs::temp_directory_path().string(), "x"); }), "x");
  const fs::path dir = recording("devices");
  EXPECT_NO_THROW(require_input_file((dir / "PLOTS.csv").string()));
  const std::string sensors = (dir / "SENSORS.json").string(), plots = (dir / "PLOTS.csv").string();
  const std::string out = " --method gls --out " + (dir / "RESULT.json").string();
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"solve --sensors " + sensors + " --plots /dev/zero" + out, "/dev/zero: is a device"},
      {"solve --sensors /dev/zero --plots " + plots + out, "/dev/zero: is a device"},
      {"solve --sensors " + dir.string() + " --plots " + plots + out, dir.string() + ": is a directory"},
      {"solve --sensors " + sensors + " --plots " + dir.string() + out, dir.string() + ": is a directory"},
      {"import asterix /dev/zero --sites " + sensors + " --out " + (dir / "imp").string(), "/dev/zero: is a device"},
      {"run /dev/zero --trials 1 --out " + (dir / "run").string(), "/dev/zero: is a device"},
      {"track " + dir.string() + " --window 300 --out " + (dir / "track").string(), dir.string() + ": is a directory"}};
  for (const auto& [args, what] : cases) {
    const Outcome o = run_cli(args);
    EXPECT_EQ(o.status, 2) << args << ": " << o.err;
    EXPECT_NE(o.err.find(what), std::string::npos) << args << ": " << o.err;
  }
  EXPECT_FALSE(fs::exists(dir / "RESULT.json"));
  // A directory named like a preset does not hide the preset.
  const fs::path here = fs::current_path();
  fs::create_directories(dir / "crossing");
  fs::current_path(dir);
  EXPECT_EQ(resolve_scenario("crossing").name, "crossing");
  fs::current_path(here);
}

// A sweep's size is known from its axes: 1,000 x 1,000 grid points are refused when the scenario
// is read, before a million specs are built; grid points x trials is limited as well.
TEST(HostileLimits, SweepsAndTrialCountsAreRefusedBeforeAllocation) {
  nlohmann::json spec = to_json(resolve_scenario("crossing"));
  nlohmann::json values = nlohmann::json::array();
  for (int i = 0; i < 1000; ++i) values.push_back(1.0 + i * 1e-3);
  spec["sweep"] = {{"grid", {{{"parameter", "noise_scale"}, {"values", values}},
                             {{"parameter", "bias_scale"}, {"values", values}}}}};
  EXPECT_EQ(input_error_field([&] { parse_scenario(spec, "big.json"); }), "sweep");
  spec["sweep"]["grid"][1]["values"] = {1.0, 2.0};
  RunConfig c;
  c.spec = parse_scenario(spec, "two_thousand.json");
  c.methods = {{"gls", {}, ""}};
  c.trials = static_cast<int>(kMaxJobs / 1000);  // 2,000 grid points: twice the jobs allowed
  c.progress = 0;
  c.out_dir = scratch("jobs").string();
  EXPECT_EQ(input_error_field([&] { run_monte_carlo(c); }), "--trials");
  EXPECT_FALSE(fs::exists(c.out_dir));
}

// Every grid point is a copy of the whole scenario, parsed again: 10,000 points of a scenario of
// 2,000 sensors (a 440 kB file) had taken over 1.2 GB and five minutes before the first trial.
TEST(HostileLimits, ASweepOfALargeScenarioIsRefusedBeforeItsCopies) {
  nlohmann::json spec = to_json(resolve_scenario("crossing"));
  const nlohmann::json sensor = spec["sensors"][0];
  spec["sensors"] = nlohmann::json::array();
  for (int i = 0; i < 2000; ++i) {
    nlohmann::json s = sensor;
    s["id"] = std::string("S").append(std::to_string(i));  // (operator+ trips GCC 12's -Wrestrict)
    s["site"] = {1000.0 * i, 0.0, 0.0};
    spec["sensors"].push_back(s);
  }
  nlohmann::json values = nlohmann::json::array();
  for (int i = 0; i < 100; ++i) values.push_back(1.0 + i * 1e-2);
  spec["sweep"] = {{"grid", {{{"parameter", "noise_scale"}, {"values", values}},
                             {{"parameter", "bias_scale"}, {"values", values}}}}};
  EXPECT_EQ(input_error_field([&] { parse_scenario(spec, "large.json"); }), "sweep");
  // The limit is the product: 4 points of the 2,001 sensors and target groups pass.
  spec["sweep"]["grid"][1]["values"] = {1.0, 2.0, 3.0, 4.0};
  spec["sweep"]["grid"][0]["values"] = nlohmann::json::array({1.0});
  EXPECT_NO_THROW(parse_scenario(spec, "large.json"));
}

// run.trials of 2^32 + 1 became 1 through an int; every value out of range is an error.
TEST(HostileLimits, RunSectionCountsAreRangeChecked) {
  for (const nlohmann::json& trials : {nlohmann::json(4294967297LL), nlohmann::json(0), nlohmann::json(-3),
                                       nlohmann::json(kMaxTrials + 1), nlohmann::json(18446744073709551615ULL)}) {
    RunConfig c;
    c.spec = resolve_scenario("crossing");
    c.spec.run = {{"trials", trials}};
    EXPECT_EQ(input_error_field([&] { apply_run_section(c); }), "run.trials") << trials.dump();
  }
  RunConfig c;
  c.spec = resolve_scenario("crossing");
  c.spec.run = {{"max_evaluations", 0}};
  EXPECT_EQ(input_error_field([&] { apply_run_section(c); }), "run.max_evaluations");
  // No method is not every method (as `--methods ''`).
  c.spec.run = {{"methods", nlohmann::json::array()}};
  EXPECT_EQ(input_error_field([&] { apply_run_section(c); }), "run.methods");
  c.spec.run = {{"trials", 7}};
  apply_run_section(c);
  EXPECT_EQ(c.trials, 7);
}

// ---- errors that name the file and the field -----------------------------------------------------

// A damaged run.json (a field missing, a label not a string) is an InputError naming the file and
// the field, for resume, merge and the IOH export alike.
TEST(HostileErrors, ADamagedRunJsonNamesTheFileAndField) {
  RunConfig c;
  c.spec = resolve_scenario("crossing");
  c.scenario_source = "crossing";
  c.methods = {{"ls-linear", {}, ""}};
  c.trials = 1;
  c.progress = 0;
  const fs::path dir = scratch("damaged");
  c.out_dir = dir.string();
  run_monte_carlo(c);
  const nlohmann::json good = nlohmann::json::parse(slurp(dir / "run.json"));
  const std::vector<std::pair<std::function<void(nlohmann::json&)>, std::string>> damage = {
      {[](nlohmann::json& j) { j.erase("scenario"); }, "scenario"},
      {[](nlohmann::json& j) { j["methods"][0]["label"] = 7; }, "methods[0].label"},
      {[](nlohmann::json& j) { j["methods"][0]["label"] = ".."; }, "methods[0].label"},
      {[](nlohmann::json& j) { j["trials"] = "many"; }, "trials"},
      {[](nlohmann::json& j) { j.erase("grid_points"); }, "grid_points"},
      {[](nlohmann::json& j) { j["parameters"] = 5; }, "parameters"}};
  for (const auto& [edit, field] : damage) {
    nlohmann::json j = good;
    edit(j);
    std::ofstream(dir / "run.json") << j.dump(1);
    EXPECT_EQ(input_error_field([&] { read_run_json((dir / "run.json").string()); }), field) << j.dump();
    // merge reads it by this check, compare the two fields it reads (it had read them raw).
    std::vector<std::string> commands = {"merge " + scratch("merged").string() + " " + dir.string() + " --no-plots"};
    if (field == "grid_points" || field == "parameters") commands.push_back("compare " + dir.string());
    for (const std::string& command : commands) {
      const Outcome o = run_cli(command);
      EXPECT_EQ(o.status, 2) << command << ": " << o.err;
      EXPECT_NE(o.err.find("run.json"), std::string::npos) << o.err;
      EXPECT_NE(o.err.find(field), std::string::npos) << o.err;
    }
  }
}

// A label in a scenario's run section that is not a string: an error naming the field, not
// nlohmann's type_error.
TEST(HostileErrors, ANumericMethodLabelNamesTheField) {
  nlohmann::json spec = to_json(resolve_scenario("crossing"));
  spec["run"] = {{"methods", {{{"name", "gls"}, {"label", 7}}}}};
  RunConfig c;
  c.spec = parse_scenario(spec, "label.json");
  EXPECT_EQ(input_error_field([&] { apply_run_section(c); }), "run.methods[0].label");
}

// A NUL in a sensor id would cut messages and file names at it.
TEST(HostileErrors, ANulInASensorIdIsRefused) {
  const fs::path dir = recording("nul-id");
  nlohmann::json s = nlohmann::json::parse(slurp(dir / "SENSORS.json"));
  s["sensors"][0]["id"] = std::string("A\0B", 3);
  std::ofstream(dir / "SENSORS.json") << s.dump(1);
  EXPECT_EQ(input_error_field([&] { read_sensors_json((dir / "SENSORS.json").string()); }), "sensors[0].id");
}

// An unknown method's name is echoed cut short, as every value (`--method yyy…`, a scenario's
// run.methods, Python's methods=[…]: the registry's one message).
TEST(HostileErrors, AnUnknownMethodNameIsEchoedCutShort) {
  const std::string name(5000, 'y');
  try {
    MethodRegistry::instance().create(name);
    ADD_FAILURE() << "an unknown method was created";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "method");
    EXPECT_NE(e.message().find("(5000 bytes)"), std::string::npos) << e.message().substr(0, 200);
    EXPECT_EQ(e.message().find(name), std::string::npos);
  }
}

// Clock-offset bounds of ±499 s shrink every 1,000 s track to nothing: the error says that the
// bounds did it (SENSORS.json bounds.time), not only that the plots share no time.
TEST(HostileErrors, ClockBoundsThatLeaveNoOverlapAreNamed) {
  Dataset d = crossing();
  for (Sensor& s : d.sensors) {
    s.free[static_cast<int>(BiasComponent::kTime)] = true;
    s.bounds[static_cast<int>(BiasComponent::kTime)] = {-499.0, 499.0};
  }
  try {
    solve_recorded(d, request({{"gls", {}, ""}}));
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(e.message().find("clock-offset bounds"), std::string::npos) << e.what();
    EXPECT_NE(e.message().find("bounds.time"), std::string::npos) << e.what();
  }
}

// The filters keep their prior for a sensor without plots; RESULT.json promises null σ there.
TEST(HostileErrors, FiltersGiveNullSigmaForASensorWithoutPlots) {
  Dataset d = crossing();
  Sensor c = d.sensors[1];
  c.id = "C";
  d.sensors.push_back(c);
  const nlohmann::json r = solve_recorded(d, request({{"askf", {}, ""}, {"ekf-bias", {}, ""}})).result;
  for (const char* name : {"askf", "ekf-bias"}) {
    const nlohmann::json& m = method_entry(r, name);
    ASSERT_TRUE(m.contains("sigma")) << m.dump();
    EXPECT_TRUE(m["sigma"]["C"]["range_m"].is_null()) << name << ": " << m["sigma"].dump();
    EXPECT_TRUE(m["sigma"]["C"]["azimuth_deg"].is_null()) << name;
    EXPECT_TRUE(m["sigma"]["A"]["range_m"].is_number()) << name << ": " << m["sigma"].dump();
  }
}

// A bound on a component the sensor does not estimate cannot be honoured (the bias stays 0):
// ESTIMATE.json's bounds must be on estimated components, and a later --estimate may not leave a
// bounded component fixed. Each is refused naming the file, line and field (or the option).
TEST(HostileErrors, EstimateBoundsOnAFixedComponentAreRefused) {
  const Dataset d = crossing();
  const std::string id = d.sensors.at(1).id;
  const fs::path file = scratch("ESTIMATE.json");
  auto write_estimate = [&](const std::string& entry) {
    std::ofstream(file) << "{\"sensors\": [\n {\"id\": \"" << id << "\",\n" << entry << "}]}\n";
  };
  write_estimate(" \"estimate\": [\"range\", \"azimuth\"],\n \"bounds\": {\"range_gain\": [-1e-3, 1e-3]}");
  std::vector<Sensor> sensors = d.sensors;
  try {
    apply_estimate_file(file.string(), sensors, d.dimension);
    ADD_FAILURE() << "a bound on a fixed range gain was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "sensors[0].bounds.range_gain") << e.what();
    EXPECT_EQ(e.line(), 4) << e.what();
    EXPECT_NE(e.message().find("does not estimate"), std::string::npos) << e.what();
  }
  // Without "estimate" the sensor's list is the import's (range, azimuth): a clock bound is refused.
  write_estimate(" \"bounds\": {\"time\": [-2, 2]}");
  sensors = d.sensors;
  EXPECT_EQ(input_error_field([&] { apply_estimate_file(file.string(), sensors, d.dimension); }),
            "sensors[0].bounds.time");
  // A bound on an estimated component is honoured; --estimate then fixing it is refused.
  write_estimate(" \"bounds\": {\"range\": [-300, 300]}");
  sensors = d.sensors;
  const std::vector<GivenBound> given = apply_estimate_file(file.string(), sensors, d.dimension);
  ASSERT_EQ(given.size(), 1u);
  EXPECT_EQ(sensors[1].bound(BiasComponent::kRange).upper, 300.0);
  try {
    apply_estimate_options({id + "=azimuth"}, sensors, d.dimension, given);
    ADD_FAILURE() << "--estimate left a bounded range fixed";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--estimate") << e.what();
    EXPECT_NE(e.message().find(file.string() + ":3 field 'sensors[0].bounds.range' bounds it"), std::string::npos)
        << e.what();
  }
  sensors = d.sensors;
  apply_estimate_file(file.string(), sensors, d.dimension);
  apply_estimate_options({id + "=range,azimuth,range_gain"}, sensors, d.dimension, given);  // keeps range
}

// Nothing estimated (every estimate list empty): no method has anything to solve for, so none runs
// (each `failed`, saying why) instead of each saying `converged`; RESULT.json says so plainly, and
// the model check, at the fixed zero biases, names them as a cause. Crossing's biases are hundreds
// of metres, so both sensors exceed their thresholds.
TEST(HostileErrors, NothingEstimatedIsSaidPlainly) {
  Dataset d = crossing();
  for (Sensor& s : d.sensors) s.free.fill(false);
  const SolveOutcome solved = solve_recorded(d, request({{"gls", {}, ""}, {"ls-linear", {}, ""}}));
  const nlohmann::json& r = solved.result;
  EXPECT_FALSE(solved.any_ok);
  ASSERT_TRUE(r.contains("nothing_estimated")) << r.dump(1).substr(0, 2000);
  EXPECT_NE(r["nothing_estimated"].get<std::string>().find("no bias component is estimated"), std::string::npos);
  for (const auto& m : r["methods"]) {
    EXPECT_EQ(m["termination"], "failed") << m.dump();
    EXPECT_EQ(m["message"].get<std::string>().rfind("not run: no bias component is estimated", 0), 0u) << m.dump();
  }
  const auto& warnings = r["model_check"]["warnings"];
  ASSERT_FALSE(warnings.empty()) << r["model_check"].dump(1);
  for (const auto& w : warnings) EXPECT_NE(w.get<std::string>().find("held at zero"), std::string::npos) << w;
  EXPECT_NE(r["model_check"]["at"].get<std::string>().find("nothing is estimated"), std::string::npos);
}
