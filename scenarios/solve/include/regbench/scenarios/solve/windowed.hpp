#pragma once
// Windowed registration: the recorded plots split into time windows, each window solved on its
// own, the windows fused, and two tests of whether the biases stayed constant.
//
// Windows. Window w covers measured plot times [t₀ + w·s, t₀ + w·s + W), W the window, s = W − O
// the step (O the overlap, 0 ≤ O < W), t₀ = ⌊t_min / s⌋·s (windows aligned to multiples of the
// step: hours of the day for W = 3600 s on time-of-day data). A target's plots within a window are
// that target's track there. Windows follow one another until one reaches past the last plot.
// Every window appears in the output: solved, or marked unobservable / empty with the reason
// (no common targets, a method that refused or failed, no covariance): never a silent gap.
//
// Fusion (per method, from the windows that gave a covariance C_w). A window's information is
// J_w = C_w⁻¹ on the parameters it knows (those with a finite σ), zero on the others. The fused
// estimate is b̂ = (Σ J_w)⁻¹ Σ J_w b_w with covariance (Σ J_w)⁻¹: the maximum-likelihood combination
// of independent Gaussian estimates. Overlapping windows share plots and are not independent, so
// fusion and the tests use every m-th window only, m = ⌈W / s⌉ (windows 0, m, 2m, …, which do not
// overlap); the others are reported but not fused (WINDOWS' "fused" flag says which).
//
// Consistency: χ² = Σ_w (b_w − b̂)ᵀ J_w (b_w − b̂), with Σ_w rank J_w − p degrees of freedom under
// constant biases (p parameters); its p-value P(χ²_dof > χ²). The biases are flagged as varying
// when p-value < α (the false-alarm rate, default 0.05).
//
// Change point: for every split k of the fused windows into [0, k) and [k, n), the two-segment
// likelihood ratio LR_k = (b̂_R − b̂_L)ᵀ (J_L⁻¹ + J_R⁻¹)⁻¹ (b̂_R − b̂_L), J_L, b̂_L the fusion of the
// left windows, J_R, b̂_R of the right (a split whose either side is singular is skipped). Under
// constant biases each LR_k is χ²_p; the statistic is max_k LR_k, detected above the χ²_p quantile
// at 1 − α/K (K the splits tried): Bonferroni, so that the false-alarm rate is at most α. A step
// between the windows k−1 and k, or inside either, makes LR_k largest: the step lies within
// [begin of window k−1, end of window k]. The step per parameter is b̂_R − b̂_L with σ from
// J_L⁻¹ + J_R⁻¹. These are the tests' stated rates; their actual false-alarm rate and power on
// the generator's drifts and steps are measured by Monte Carlo (tests/test_windowed.cpp).
//
// Windows as independent jobs. A window's solve depends on its plots and the request alone (not
// on the other windows, the threads or the process), so windows may be solved anywhere: in order
// here, spread over MPI ranks (a WindowExecutor), or in blocks by separate processes that each
// write a part file (window_parts.hpp). Every path hands the same window records (text, the
// doubles written so that they read back exactly) to one combine(), so the "windowed" section is
// the same byte for byte whichever path solved the windows.
#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "regbench/core/alignment.hpp"
#include "regbench/core/bias.hpp"
#include "regbench/core/sensor.hpp"
#include "regbench/scenarios/io/json_fields.hpp"

namespace regbench::scenarios {

struct SolveRequest;  // solve.hpp, which holds a WindowOptions
struct MethodSpec;    // method_run.hpp

// The options of a windowed solve (regbench solve --window, Python solve(window=…)).
struct WindowOptions {
  double window_s = 0.0;      // W > 0
  double overlap_s = 0.0;     // O, 0 ≤ O < W
  double false_alarm = 0.05;  // α of both tests, in (0, 0.5]
  // How the interface that gave the options spells them and what bears on their cost, so that
  // every check below, wherever it runs, names the user's own field: "--overlap" on the command
  // line (and regbench-mpi), "overlap" in Python, "run.window.overlap_s" with the file and line in
  // a scenario. An empty `overlap` or `shard` is an interface without that field (track, run).
  struct Names {
    std::string window = "window", overlap = "overlap", false_alarm = "false_alarm";
    std::string methods = "methods", shard = "window_shard";
    std::string file;  // the file the options were read from ("" when none)
    long line = 0;     // their line there
  };
  Names names{};

  double step_s() const { return window_s - overlap_s; }
};

// The names of the command line's options (regbench solve, run, track; regbench-mpi).
WindowOptions::Names command_line_window_names();

// The one check of the options, for every interface: InputError naming options.names' window,
// overlap or false_alarm.
void check_window_options(const WindowOptions& options);
// The window against the data: InputError naming options.names.window when it is shorter than
// two revisits of some sensor (its median time between plots of one target), so that no track in a
// window could have two of its plots. A windowed solve checks it on its data, `run --window` and
// `track` on their first trial (check_first_trial, montecarlo.hpp).
void check_window_length(const Dataset& dataset, const WindowOptions& options);

// The work of a windowed computation, estimated before any window is solved, in plot-solves:
// every method solves every window that holds plots, and one such solve costs the window's plots
// plus a fixed part that no window's plots shrink (the window's problem set up, the method started
// and run to its budget, its record written and read back at the fusion), worth kWindowFixedPlots
// plots. So
//   work = methods × (Σ_w plots(w) + windows × kWindowFixedPlots),
// the sum over the windows this process solves (all of them, or one --window-shard block). A plot
// lies in about W / s windows (W the window, s the step), so Σ_w plots(w) ≈ N W / s for N plots.
// A plot-solve is the per-plot cost of the fastest raw-plot method (ml-track), and the fixed part
// the cost of the default method (paper-ga at 10,000 evaluations) on a window of a few plots in
// those units; the limit, kMaxWindowWork, is then a few minutes of one core: five methods on a
// non-overlapping windowed solve of 10⁷ plots (docs/running.md §4 gives the measurements). Above it
// the request is refused, before anything is solved, saying what it would cost and what to
// change: a longer step, fewer methods, or window shards, each of which solves its block of the
// windows (every block's work is within the limit when there are enough).
inline constexpr double kWindowFixedPlots = 400.0;
inline constexpr double kMaxWindowWork = 5e7;
struct WindowWork {
  long methods = 0;
  long windows = 0;   // windows that hold plots, each solved by every method
  double plots = 0;   // Σ over those windows of their plots
  double plot_solves() const { return static_cast<double>(methods) * (plots + static_cast<double>(windows) * kWindowFixedPlots); }
};
// InputError naming options.names.window when work.plot_solves() > kMaxWindowWork: the figures
// and what to change, in the interface's own words (options.names).
void check_window_work(const WindowWork& work, const WindowOptions& options);

// Block K of N of the windows (1 ≤ K ≤ N): windows [⌊n (K−1)/N⌋, ⌊n K/N⌋) of n, contiguous, so that
// the N blocks hold every window once whatever n is (a block may be empty when N > n).
struct WindowShard {
  int index = 1;  // K
  int count = 1;  // N
};
// "K/N" → the shard; InputError naming `field` otherwise (or N above kMaxWindowShards).
WindowShard parse_window_shard(const std::string& text, const std::string& field);
inline constexpr int kMaxWindowShards = 1000000;  // no more shards than windows can be

// Who solves the windows of a windowed solve: `solve(w)` gives window w's record on the calling
// thread; every record must be handed to `sink` exactly once, from any thread (sink is
// thread-safe). The default solves them in order on this thread; regbench-mpi hands them to ranks.
class WindowExecutor {
 public:
  virtual ~WindowExecutor() = default;
  virtual void execute(const std::vector<long>& windows, const std::function<std::string(long)>& solve,
                       const std::function<void(const std::string&)>& sink) = 0;
};

struct Window {
  int index = 0;
  double begin_s = 0.0, end_s = 0.0;
  bool fused = false;  // one of the non-overlapping windows fusion and the tests use
};

// The windows of one dataset and request: the checks and the split at construction (InputError
// naming "window" for a window shorter than two revisits of some sensor, i.e. its median time
// between consecutive plots of one target, so that no track in a window could have two plots of
// it), then each window solved on demand and the records combined. Every process of a spread solve
// builds one alike from the same data and request. Holds references to both.
class WindowedSolve {
 public:
  WindowedSolve(const Dataset& dataset, const SolveRequest& request, const WindowOptions& options);

  long count() const { return static_cast<long>(windows_.size()); }
  const WindowOptions& options() const { return options_; }
  // The window numbers of block `shard` (WindowShard).
  std::vector<long> shard_windows(const WindowShard& shard) const;
  // The work of solving `windows` with the request's methods (WindowWork); counted on the plots'
  // sorted times, without solving or copying any window.
  WindowWork work(const std::vector<long>& windows) const;
  // Window w solved with every method of the request: its record (JSON text; windowed.cpp).
  std::string solve(long w) const;
  // Checks a record read from elsewhere (a part file) field by field against this solve's windows
  // and methods: InputError naming the reader's file, line and field.
  void check_record(FieldReader record) const;
  // The "windowed" section of RESULT.json from the records of every window, in any order (each
  // window once; InputError naming "windows" otherwise).
  nlohmann::json combine(const std::vector<std::string>& records) const;

 private:
  const Dataset& dataset_;
  const SolveRequest& request_;
  WindowOptions options_;
  std::vector<Window> windows_;
  BiasLayout layout_;
  std::vector<std::size_t> by_time_;  // the plots' indices in order of time (ties in file order)
  std::vector<double> times_;         // their times, in that order
  // The plots of window w: [first, last) of by_time_.
  std::pair<std::size_t, std::size_t> span(const Window& w) const;
};

// The windowed solve of a dataset with the request's methods (each window as solve_recorded
// would set it up; solve_recorded calls it when request.windows is set): the "windowed" section of
// RESULT.json, its windows solved by request.window_executor (null: in order here) or, when the
// request has window parts, read from them (window_parts.hpp).
nlohmann::json solve_windows(const Dataset& dataset, const SolveRequest& request, const WindowOptions& options);

// The window tests of one method on one simulated trial (`regbench run` with a window, the
// scenario's run.window): trials.csv's columns window_test_columns(), in that order — the χ²
// test's statistic, dof, p-value and verdict (1 varying, 0 not), the change point's statistic,
// threshold, verdict, split time and the interval the step lies in, the windows fused. NaN where a
// test has no answer; every value NaN and `note` set when the windows cannot be set up.
struct WindowTests {
  std::vector<double> values;
  std::string note;
};
const std::vector<std::string>& window_test_columns();
WindowTests window_tests(const Dataset& dataset, const MethodSpec& method, const AlignmentOptions& alignment,
                         const WindowOptions& options, long max_evaluations, std::uint64_t seed);
// A run's window as JSON ({"window_s", "overlap_s", "false_alarm"}) and back; reading checks the
// keys and the values (check_window_options), InputError naming `field`.window_s etc., which are
// also the options' names (the caller adds the file and line).
nlohmann::json window_options_json(const WindowOptions& options);
WindowOptions parse_window_options(const nlohmann::json& j, const std::string& field);

// Windows `windows` of `solve` through `executor` (null: in order on this thread): their records,
// in the order they came. Every path that solves windows comes here: the work is checked first
// (check_window_work).
std::vector<std::string> solve_records(const WindowedSolve& solve, const std::vector<long>& windows,
                                       WindowExecutor* executor);

}  // namespace regbench::scenarios
