// The work of windowed computations (windowed.hpp: WindowWork, check_window_work) estimated and
// refused before any window is solved, on every path that windows: a windowed solve (CLI, Python,
// regbench-mpi, window shards), `run --window` / a scenario's run.window, and `track`; and the
// window errors named as each interface spells its fields. Every refusal here must come before the
// work: the executors below fail the test the moment a window or a trial would be solved.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/drift_tracking.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/experiment/tracking_run.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/solve/solve.hpp"
#include "regbench/scenarios/solve/windowed.hpp"
#include "support/scratch.hpp"
#include "support/two_radars.hpp"

namespace fs = std::filesystem;
using namespace regbench;
using namespace regbench::scenarios;

namespace {

// Solving any window is a failure of the test: the refusal must come first.
class NoWindowSolved : public WindowExecutor {
 public:
  void execute(const std::vector<long>& windows, const std::function<std::string(long)>&,
               const std::function<void(const std::string&)>&) override {
    ADD_FAILURE() << windows.size() << " windows handed out to be solved";
    throw std::runtime_error("windows solved");
  }
};

// Counts the windows it is given, solving none.
class CountingExecutor : public WindowExecutor {
 public:
  long given = 0;
  void execute(const std::vector<long>& windows, const std::function<std::string(long)>&,
               const std::function<void(const std::string&)>&) override {
    given += static_cast<long>(windows.size());
  }
};

// Running any trial is a failure of the test.
class NoTrialRun : public JobExecutor {
 public:
  void execute(const std::vector<long>& jobs, const std::function<JobRows(long)>&,
               const std::function<void(const JobRows&)>&) override {
    ADD_FAILURE() << jobs.size() << " trials handed out to be run";
    throw std::runtime_error("trials run");
  }
};

// The crossing preset's trial 0: two radars, 10 s scans, 1,000 s, 200 plots.
Dataset crossing() { return simulate(resolve_scenario("crossing"), derive_seed(1, 0, 0)).dataset; }

SolveRequest request(int methods, const WindowOptions& w) {
  SolveRequest r;
  for (int m = 0; m < methods; ++m) r.methods.push_back({"gls", nlohmann::json::object(), "gls-" + std::to_string(m)});
  r.windows = w;
  return r;
}

WindowOptions window(double window_s, double overlap_s) {
  WindowOptions o;
  o.window_s = window_s, o.overlap_s = overlap_s;
  return o;
}

template <class F>
InputError input_error(F f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no InputError";
  return InputError("none");
}

bool has(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

std::vector<long> all_windows(const WindowedSolve& s) {
  std::vector<long> out(static_cast<std::size_t>(s.count()));
  for (long w = 0; w < s.count(); ++w) out[static_cast<std::size_t>(w)] = w;
  return out;
}

// The work by its definition (windowed.hpp), window by window over every plot: window w covers
// [t0 + w s, t0 + w s + W), t0 = ⌊t_min / s⌋ s.
WindowWork work_by_definition(const Dataset& d, const WindowOptions& o, long windows, long methods) {
  double t_min = d.plots.front().time_s;
  for (const Plot& p : d.plots) t_min = std::min(t_min, p.time_s);
  const double s = o.step_s(), t0 = std::floor(t_min / s) * s;
  WindowWork out;
  out.methods = methods;
  for (long w = 0; w < windows; ++w) {
    const double begin = t0 + static_cast<double>(w) * s, end = begin + o.window_s;
    long n = 0;
    for (const Plot& p : d.plots) n += p.time_s >= begin && p.time_s < end;
    if (n == 0) continue;
    ++out.windows;
    out.plots += static_cast<double>(n);
  }
  return out;
}

// The tests' scenario (two radars, four targets, 1,000 s) with a run section, written to `file`
// and read back as the CLI reads it (so that errors can name the file and a line).
ScenarioSpec scenario_file(const fs::path& file, const nlohmann::json& run) {
  nlohmann::json spec = test_support::two_radars_four_targets("window-limits", 1000);
  spec["run"] = run;
  std::ofstream(file) << spec.dump(2);
  return resolve_scenario(file.string());
}

}  // namespace

// The estimate is the definition's count, made on the sorted times without copying a window.
TEST(WindowWork, TheEstimateCountsEveryWindowsPlots) {
  const Dataset d = crossing();
  for (const WindowOptions& o : {window(20, 0), window(20, 19), window(100, 37.5), window(1000, 0)}) {
    const SolveRequest r = request(3, o);
    const WindowedSolve s(d, r, o);
    const WindowWork got = s.work(all_windows(s)), want = work_by_definition(d, o, s.count(), 3);
    EXPECT_EQ(got.methods, 3);
    EXPECT_EQ(got.windows, want.windows) << o.window_s << " " << o.overlap_s;
    EXPECT_EQ(got.plots, want.plots) << o.window_s << " " << o.overlap_s;
    // A plot lies in at most ⌈W / s⌉ windows (fewer within W of the span's ends).
    EXPECT_LE(got.plots, static_cast<double>(d.plots.size()) * std::ceil(o.window_s / o.step_s()));
  }
}

// The filer's request: windows of 20 s stepping by 1 ms over 1,000 s, about 970,000 windows (under
// the count limit of a million), had run past 120 s. Now refused before any window, saying what
// it would cost, the limit, and what to change.
TEST(WindowWork, AWindowedSolveBeyondTheLimitIsRefusedBeforeAnyWindow) {
  const Dataset d = crossing();
  const WindowOptions o = window(20, 19.999);
  SolveRequest r = request(1, o);
  NoWindowSolved none;
  r.window_executor = &none;
  const InputError e = input_error([&] { solve_recorded(d, r); });
  EXPECT_EQ(e.field(), "window");  // Python's names (WindowOptions::Names' defaults)
  const WindowedSolve s(d, r, o);
  const WindowWork w = s.work(all_windows(s));
  ASSERT_GT(w.plot_solves(), kMaxWindowWork);
  for (const std::string& part : std::vector<std::string>{
           format_number(w.plot_solves()) + " plot-solves", format_number(kMaxWindowWork),
           std::to_string(w.windows) + " windows", "a smaller overlap",
           "window_shard K/N with N >= " + format_number(std::ceil(w.plot_solves() / kMaxWindowWork))})
    EXPECT_TRUE(has(e.message(), part)) << part << " not in: " << e.message();
  EXPECT_FALSE(has(e.message(), "fewer methods")) << "one method: " << e.message();
  // The same data with methods enough to pass the limit only together.
  const WindowOptions coarse = window(20, 19.99);
  const SolveRequest one = request(1, coarse);
  const WindowedSolve single(d, one, coarse);
  const double per_method = single.work(all_windows(single)).plot_solves();
  const int methods = static_cast<int>(std::floor(kMaxWindowWork / per_method)) + 1;
  SolveRequest many = request(methods, coarse);
  many.window_executor = &none;
  const InputError m = input_error([&] { solve_recorded(d, many); });
  EXPECT_TRUE(has(m.message(), "fewer methods")) << m.message();
  EXPECT_NO_THROW(check_window_work(single.work(all_windows(single)), coarse));
}

// A shard's block is its own work: the blocks of enough shards pass, each handed whole to the
// executor; too few shards are refused, the merge of parts solves nothing and is not limited.
TEST(WindowWork, AShardIsLimitedByItsOwnBlock) {
  const Dataset d = crossing();
  const WindowOptions o = window(20, 19.999);
  SolveRequest r = request(1, o);
  const WindowedSolve s(d, r, o);
  const double total = s.work(all_windows(s)).plot_solves();
  const int enough = static_cast<int>(std::ceil(total / kMaxWindowWork)) + 1;
  CountingExecutor counting;
  const std::vector<long> block = s.shard_windows({1, enough});
  EXPECT_NO_THROW(solve_records(s, block, &counting));
  EXPECT_EQ(counting.given, static_cast<long>(block.size()));
  NoWindowSolved none;
  EXPECT_EQ(input_error([&] { solve_records(s, s.shard_windows({1, 1}), &none); }).field(), "window");
  r.window_shard = WindowShard{1, 1};
  r.window_executor = &none;
  EXPECT_EQ(input_error([&] { solve_recorded(d, r); }).field(), "window");
}

// `run --window` and a scenario's run.window: the work of trial 0's windows with every method of
// the run, refused before any trial runs or any file is written.
TEST(WindowWork, ARunWithWindowsBeyondTheLimitIsRefusedBeforeAnyTrial) {
  RunConfig c;
  c.spec = resolve_scenario("crossing");
  c.methods = {{"gls", {}, ""}};
  c.trials = 2;
  c.progress = 0;
  c.out_dir = test_support::scratch_path("window-limits-run").string();
  NoTrialRun none;
  c.executor = &none;
  c.window = window(20, 19.999);
  c.window->names = command_line_window_names();
  c.window->names.methods = "--methods", c.window->names.shard = "";
  const InputError e = input_error([&] { run_monte_carlo(c); });
  EXPECT_EQ(e.field(), "--window");
  EXPECT_TRUE(has(e.message(), "a smaller --overlap")) << e.message();
  EXPECT_FALSE(has(e.message(), "shard")) << "run has no window shards: " << e.message();
  EXPECT_FALSE(fs::exists(c.out_dir));

  // The same in a scenario file: its field, file and line.
  const fs::path file = test_support::scratch_path("window-limits-scenario.json");
  RunConfig f;
  f.spec = scenario_file(file, {{"methods", {"gls"}}, {"trials", 1},
                                {"window", {{"window_s", 20}, {"overlap_s", 19.999}}}});
  apply_run_section(f);
  f.progress = 0, f.executor = &none;
  f.out_dir = test_support::scratch_path("window-limits-run-file").string();
  const InputError g = input_error([&] { run_monte_carlo(f); });
  EXPECT_EQ(g.field(), "run.window.window_s");
  EXPECT_EQ(g.file(), file.string());
  EXPECT_GT(g.line(), 1);
  EXPECT_TRUE(has(g.message(), "a smaller run.window.overlap_s")) << g.message();
  EXPECT_FALSE(fs::exists(f.out_dir));
}

// `track`: each window solved on its own plots and on every plot to date, so the work grows with
// the square of the windows. 40 targets for 20,000 s (160,000 plots): 1,000 windows of 20 s would
// be about 8e7 plot-solves to date alone; 10 windows of 2,000 s pass.
TEST(WindowWork, TrackingBeyondTheLimitIsRefusedBeforeAnyTrial) {
  nlohmann::json spec = test_support::two_radars_four_targets("window-limits-track", 20000);
  spec["targets"][0]["count"] = 40;
  TrackingRun run;
  run.spec = parse_scenario(spec, "track.json");
  run.trials = 1;
  run.methods = {{"gls", {}, ""}};
  run.options.window_s = 20;
  run.options.window_names = command_line_window_names();
  run.options.window_names.methods = "--methods";
  const InputError e = input_error([&] { TrackingJobs jobs(run); });
  EXPECT_EQ(e.field(), "--window");
  EXPECT_TRUE(has(e.message(), "a longer --window")) << e.message();
  EXPECT_FALSE(has(e.message(), "overlap") || has(e.message(), "shard")) << e.message();

  // tracking_work by its definition: per window its plots and those to date, two solves each.
  const Dataset d = simulate(run.spec, derive_seed(1, 0, 0)).dataset;
  for (const double w : {20.0, 2000.0}) {
    const WindowOptions o = window(w, 0);
    const SolveRequest r = request(1, o);
    const WindowedSolve s(d, r, o);
    const WindowWork got = tracking_work(s);
    double t_min = d.plots.front().time_s;
    for (const Plot& p : d.plots) t_min = std::min(t_min, p.time_s);
    const double t0 = std::floor(t_min / w) * w;
    double plots = 0;
    for (long k = 0; k < s.count(); ++k) {
      const double begin = t0 + static_cast<double>(k) * w, end = begin + w;
      for (const Plot& p : d.plots) plots += (p.time_s >= begin && p.time_s < end) + (p.time_s < end);
    }
    EXPECT_EQ(got.windows, 2 * s.count()) << w;
    EXPECT_EQ(got.plots, plots) << w;
  }
  run.options.window_s = 2000;
  EXPECT_NO_THROW(TrackingJobs jobs(run));
}

// ---- the interfaces' own names for the window's fields --------------------------------------------

namespace {

const std::string kBinary = std::string(REGBENCH_BINARY_DIR) + "/bin/regbench";

struct Outcome {
  int status = -1;
  std::string err;
};

// The command under a time limit, so that a build that does the work fails the test in seconds.
Outcome run_cli(const std::string& args) {
  const fs::path e = test_support::scratch_path("window-limits-stderr.txt");
  const std::string cmd = "timeout 60 " + kBinary + " " + args + " >/dev/null 2>" + e.string();
  const int rc = std::system(cmd.c_str());
  std::ifstream in(e);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

}  // namespace

TEST(WindowNames, EachCommandNamesItsOwnOptions) {
  const test_support::ScratchDir scratch("window-limits-cli");
  const fs::path& dir = scratch.path;
  ASSERT_EQ(run_cli("simulate crossing --out " + (dir / "data").string()).status, 0);
  const std::string data = " --sensors " + (dir / "data/SENSORS.json").string() + " --plots " +
                           (dir / "data/PLOTS.csv").string() + " --method gls";
  const std::string out = (dir / "RESULT.json").string();
  struct Case {
    std::string args, field, says;
  };
  for (const Case& c : {
           Case{"solve" + data + " --window 20 --overlap 19.999 --out " + out, "'--window'", "--window-shard K/N"},
           Case{"solve" + data + " --window 20 --overlap 30 --out " + out, "'--overlap'", "shorter than the window"},
           Case{"solve" + data + " --window 5 --out " + out, "'--window'", "two revisits"},
           Case{"solve" + data + " --window 20 --false-alarm 0.9 --out " + out, "'--false-alarm'", "(0, 0.5]"},
           Case{"run crossing --methods gls --trials 1 --window 5 --out " + (dir / "run").string(), "'--window'",
                "two revisits"},
           Case{"run crossing --methods gls --trials 1 --window 20 --overlap 19.999 --out " + (dir / "run").string(),
                "'--window'", "a smaller --overlap"},
           Case{"track crossing --methods gls --trials 1 --window 5 --out " + (dir / "track").string(), "'--window'",
                "two revisits"},
       }) {
    const Outcome o = run_cli(c.args);
    EXPECT_EQ(o.status, 2) << c.args << "\n" << o.err;
    EXPECT_TRUE(has(o.err, "field " + c.field)) << c.args << "\n" << o.err;
    EXPECT_TRUE(has(o.err, c.says)) << c.args << "\n" << o.err;
  }
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(dir / "run"));
  EXPECT_FALSE(fs::exists(dir / "track"));
}

// A scenario's run.window too short for its trials: the file, the line of run.window and its key.
TEST(WindowNames, AScenarioWindowIsNamedWithItsFileAndLine) {
  const fs::path file = test_support::scratch_path("window-limits-short.json");
  RunConfig c;
  c.spec = scenario_file(file, {{"methods", {"gls"}}, {"trials", 1}, {"window", {{"window_s", 5}}}});
  apply_run_section(c);
  c.progress = 0;
  NoTrialRun none;
  c.executor = &none;
  c.out_dir = test_support::scratch_path("window-limits-short-run").string();
  const InputError e = input_error([&] { run_monte_carlo(c); });
  EXPECT_EQ(e.field(), "run.window.window_s");
  EXPECT_EQ(e.file(), file.string());
  EXPECT_GT(e.line(), 1);
  EXPECT_TRUE(has(e.message(), "two revisits")) << e.message();
}

// Shared checks that name a field take the interface's name of it: a repeated method in a
// scenario's methods is run.methods (with the file), the container of simulate's recording is
// --asterix-container.
TEST(WindowNames, SharedChecksTakeTheInterfacesName) {
  const test_support::ScratchDir scratch("window-limits-names");
  const fs::path file = scratch.path / "methods.json";
  RunConfig c;
  c.spec = scenario_file(file, {{"methods", {"gls", "gls"}}});
  const InputError e = input_error([&] { apply_run_section(c); });
  EXPECT_EQ(e.field(), "run.methods");
  EXPECT_EQ(e.file(), file.string());
  const Outcome o = run_cli("run " + file.string() + " --out " + (scratch.path / "run-m").string());
  EXPECT_EQ(o.status, 2);
  EXPECT_TRUE(has(o.err, "field 'run.methods'")) << o.err;
  // A method's option in the scenario: its key there, not the method's own name for it.
  RunConfig with_options;
  with_options.spec =
      scenario_file(file, {{"methods", {"gls", {{"name", "ml-track"}, {"options", {{"knot_spacing_s", -1}}}}}}});
  const InputError opt = input_error([&] { apply_run_section(with_options); });
  EXPECT_EQ(opt.field(), "run.methods[1].options.knot_spacing_s");
  EXPECT_EQ(opt.file(), file.string());
  EXPECT_GT(opt.line(), 1);
  const Outcome dup = run_cli("run crossing --methods gls,gls --out " + (scratch.path / "run-d").string());
  EXPECT_EQ(dup.status, 2);
  EXPECT_TRUE(has(dup.err, "field '--methods'")) << dup.err;

  const fs::path sim = scratch.path / "sim";
  for (const std::string bad : {"zip", "auto"}) {
    const Outcome a = run_cli("simulate ssr-3d --out " + sim.string() + " --asterix " + sim.string() +
                              ".ast --asterix-container " + bad);
    EXPECT_EQ(a.status, 2) << bad;
    EXPECT_TRUE(has(a.err, "field '--asterix-container'")) << a.err;
    EXPECT_FALSE(fs::exists(sim.string() + ".ast"));
  }
}
