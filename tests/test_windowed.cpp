// Windowed registration (windowed.hpp): the χ² distribution it tests with, the windows, fusion
// against the whole-span solve, the consistency test's false alarms, the change point, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

#include "regbench/core/chi_square.hpp"
#include "regbench/core/error.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/report.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/solve/solve.hpp"
#include "regbench/scenarios/solve/window_parts.hpp"
#include "regbench/scenarios/solve/windowed.hpp"
#include "support/scratch.hpp"
#include "support/two_radars.hpp"

using namespace regbench;
using namespace regbench::scenarios;
using nlohmann::json;

namespace {

// Two radars 100 km apart, four slow targets between them for 4000 s: eight 500 s windows, each
// well determined. `step`: a step of B's azimuth bias (size, time), none when size is 0.
ScenarioSpec scenario(double step_size = 0.0, double step_time = 0.0) {
  json j = test_support::two_radars_four_targets("windows", 4000);
  if (step_size != 0.0)
    j["sensors"][1]["bias_variation"] = {{"azimuth_deg", {{"step", {{"size", step_size}, {"time_s", step_time}}}}}};
  return parse_scenario(j, "windows.json");
}

SolveRequest request(const std::string& method, WindowOptions w) {
  SolveRequest r;
  r.methods = {MethodSpec{method, json::object(), ""}};
  r.windows = w;
  return r;
}

json solve(const Dataset& d, const std::string& method, WindowOptions w) {
  return solve_recorded(d, request(method, w)).result;
}

double field(const json& per_sensor, const std::string& sensor, const std::string& component) {
  return per_sensor.at(sensor).at(component).get<double>();
}

std::string error_field(const Dataset& d, WindowOptions w) {
  try {
    solve(d, "gls", w);
  } catch (const InputError& e) {
    return e.field();
  }
  return "";
}

}  // namespace

TEST(ChiSquare, TailAndQuantileMatchTheClosedForms) {
  // k = 2: P(χ² > x) = e^{−x/2}; k = 1: erfc(√(x/2)).
  for (double x : {0.01, 0.5, 1.0, 3.0, 10.0, 40.0}) {
    EXPECT_NEAR(chi_square_survival(x, 2) / std::exp(-x / 2), 1.0, 1e-12) << x;
    EXPECT_NEAR(chi_square_survival(x, 1) / std::erfc(std::sqrt(x / 2)), 1.0, 1e-10) << x;
  }
  EXPECT_EQ(chi_square_survival(0.0, 3), 1.0);
  EXPECT_NEAR(chi_square_quantile(0.95, 2), -2.0 * std::log(0.05), 1e-9);
  // The quantile inverts the tail, in both branches of the incomplete gamma function.
  for (double k : {1.0, 4.0, 28.0, 300.0})
    for (double p : {0.01, 0.5, 0.95, 0.9999})
      EXPECT_NEAR(1.0 - chi_square_survival(chi_square_quantile(p, k), k), p, 1e-9) << k << " " << p;
}

TEST(ChiSquare, QuantileAtANormalLevelKeepsItsTailAndWilsonHilfertyApproachesIt) {
  // k = 2: the quantile with upper tail q is −2 ln q, q = Φ(−z) = erfc(z/√2)/2.
  for (double z : {-2.0, 0.0, 1.5, 3.5, 8.0, 20.0})
    EXPECT_NEAR(chi_square_quantile_at_z(z, 2) / (-2.0 * std::log(0.5 * std::erfc(z / std::sqrt(2.0)))),
                1.0, 1e-10) << z;
  EXPECT_TRUE(std::isinf(chi_square_quantile_at_z(40.0, 3)));  // the tail underflows: never exceeded
  // Wilson–Hilferty's relative error falls as k^(−3/2) (its cube-root normal matches the first
  // terms of the Cornish–Fisher expansion): it shrinks with k, and at k = 1e5 (k^(−3/2) ≈ 3e-8)
  // 1e-6 leaves a constant of 30 for the level's polynomial factor at |z| <= 3.5.
  for (double z : {-3.5, -1.0, 1.0, 3.5}) {
    double previous = 1.0;
    for (double k : {10.0, 100.0, 1000.0, 1e5}) {
      const double error = std::abs(chi_square_quantile_wilson_hilferty(z, k) / chi_square_quantile_at_z(z, k) - 1.0);
      EXPECT_LT(error, previous) << k << " " << z;
      previous = error;
    }
    EXPECT_LT(previous, 1e-6) << z;
  }
}

TEST(Windowed, EveryWindowIsReportedAndTheOverlappingOnesAreNotFused) {
  const Simulation sim = simulate(scenario(), derive_seed(1, 0, 0));
  const json w = solve(sim.dataset, "gls", {500.0, 250.0, 0.05})["windowed"];
  const json& windows = w["windows"];
  ASSERT_EQ(windows.size(), 15u);  // starts 0, 250, …, 3500: that one reaches past the last plot
  EXPECT_EQ(w["fused_every"], 2);
  for (std::size_t k = 0; k < windows.size(); ++k) {
    EXPECT_EQ(windows[k]["begin_s"], 250.0 * static_cast<double>(k));
    EXPECT_EQ(windows[k]["fused"], k % 2 == 0);
    EXPECT_EQ(windows[k]["status"], "solved");
  }
  const json& fused = w["combined"][0]["windows_fused"];
  EXPECT_EQ(fused, json({0, 2, 4, 6, 8, 10, 12, 14}));
}

TEST(Windowed, ConstantBiasesFusedAgreeWithTheWholeSpanWithinTheirDifferencesSigma) {
  // Both estimates use the same plots: the whole span's is the more efficient, so their
  // difference has variance σ_fused² − σ_whole² (the windows lose only what tracks carry across
  // window boundaries). Each difference within 4 of its σ, for every parameter of three trials.
  for (std::uint64_t trial = 0; trial < 3; ++trial) {
    const Simulation sim = simulate(scenario(), derive_seed(1, 0, trial));
    const json r = solve(sim.dataset, "gls", {500.0, 0.0, 0.05});
    const json& whole = r["methods"][0];
    const json& fused = r["windowed"]["combined"][0];
    ASSERT_TRUE(fused.contains("biases")) << fused.dump();
    for (const char* s : {"A", "B"})
      for (const char* c : {"range_m", "azimuth_deg"}) {
        const double sf = field(fused["sigma"], s, c), sw = field(whole["sigma"], s, c);
        const double sd = std::sqrt(std::abs(sf * sf - sw * sw));
        EXPECT_NEAR(field(fused["biases"], s, c), field(whole["biases"], s, c), 4.0 * sd)
            << "trial " << trial << " " << s << "." << c << " sigma " << sf << " whole " << sw;
        EXPECT_GE(sf, sw * (1.0 - 1e-6));  // fusion cannot beat the whole span's information
      }
  }
}

TEST(Windowed, TheTestsFalseAlarmsOnConstantBiasesStayNearTheirRate) {
  // 40 trials at α = 0.2 with ml-track, whose covariance is the raw plots' information (gls's, the
  // epoch pseudo-likelihood's, is optimistic on asynchronous scans and inflates the rates). The
  // χ² test is exact under the linearised model, so its rejections are Binomial(40, 0.2) (mean
  // 8): within [1, 17], the 99.9 % range of that binomial. The change-point test's Bonferroni
  // threshold bounds its false alarms by α: at most 17 too.
  constexpr int kTrials = 40;
  int chi2_alarms = 0, step_alarms = 0;
  for (int t = 0; t < kTrials; ++t) {
    const Simulation sim = simulate(scenario(), derive_seed(7, 0, static_cast<std::uint64_t>(t)));
    const json c = solve(sim.dataset, "ml-track", {500.0, 0.0, 0.2})["windowed"]["combined"][0];
    ASSERT_TRUE(c.contains("consistency")) << c.dump();
    EXPECT_EQ(c["consistency"]["dof"], 28);  // 8 windows × 4 parameters − 4
    chi2_alarms += c["consistency"]["varying"].get<bool>() ? 1 : 0;
    EXPECT_EQ(c.contains("warning"), c["consistency"]["varying"].get<bool>());  // only then
    step_alarms += c["change_point"]["detected"].get<bool>() ? 1 : 0;
  }
  std::cout << "false alarms in " << kTrials << " trials at 0.2: chi-square " << chi2_alarms << ", change point "
            << step_alarms << "\n";
  EXPECT_GE(chi2_alarms, 1);
  EXPECT_LE(chi2_alarms, 17);
  EXPECT_LE(step_alarms, 17);
}

TEST(Windowed, AStepInOneRadarsAzimuthIsFoundInTheRightWindow) {
  // 0.1° against a window's σ of about 0.02-0.05°: a step of several σ of the split's difference.
  for (double step_time : {2000.0, 2750.0}) {
    const Simulation sim = simulate(scenario(0.1, step_time), derive_seed(3, 0, 0));
    const json c = solve(sim.dataset, "gls", {500.0, 0.0, 0.05})["windowed"]["combined"][0];
    const json& cp = c["change_point"];
    ASSERT_TRUE(cp["detected"].get<bool>()) << cp.dump();
    EXPECT_TRUE(c["consistency"]["varying"].get<bool>());
    EXPECT_TRUE(c.contains("warning")) << "a varying span's combined biases carry the warning";
    const double lo = cp["step_within_s"][0], hi = cp["step_within_s"][1];
    EXPECT_LE(lo, step_time);
    EXPECT_GE(hi, step_time);
    if (step_time == 2000.0) {
      EXPECT_EQ(cp["split_time_s"], 2000.0);  // on a window boundary
    }
    // The step estimate of B's azimuth is 0.1 within 4 of its σ.
    EXPECT_NEAR(field(cp["step"], "B", "azimuth_deg"), 0.1, 4.0 * field(cp["step_sigma"], "B", "azimuth_deg"));
  }
}

TEST(Windowed, AWindowWithoutCommonTargetsIsMarkedAndLeftOutOfTheFusion) {
  Simulation sim = simulate(scenario(), derive_seed(1, 0, 0));
  std::erase_if(sim.dataset.plots, [](const Plot& p) { return p.sensor == 1 && p.time_s >= 1000 && p.time_s < 1500; });
  const json w = solve(sim.dataset, "gls", {500.0, 0.0, 0.05})["windowed"];
  const json& win = w["windows"][2];
  EXPECT_EQ(win["begin_s"], 1000.0);
  const bool marked = win["status"] != "solved" || !win["methods"][0]["ok"].get<bool>() ||
                      !win["methods"][0].contains("sigma");
  EXPECT_TRUE(marked) << win.dump();
  std::cout << "window 2: " << win.dump() << "\n";
  const json& c = w["combined"][0];
  ASSERT_EQ(c["windows_excluded"].size(), 1u) << c.dump();
  EXPECT_EQ(c["windows_excluded"][0]["window"], 2);
  EXPECT_EQ(c["windows_fused"].size(), 7u);
}

TEST(Windowed, BadWindowsAreRefusedNamingTheOption) {
  const Simulation sim = simulate(scenario(), derive_seed(1, 0, 0));
  EXPECT_EQ(error_field(sim.dataset, {0.0, 0.0, 0.05}), "window");
  EXPECT_EQ(error_field(sim.dataset, {-5.0, 0.0, 0.05}), "window");
  EXPECT_EQ(error_field(sim.dataset, {std::nan(""), 0.0, 0.05}), "window");
  EXPECT_EQ(error_field(sim.dataset, {500.0, 500.0, 0.05}), "overlap");
  EXPECT_EQ(error_field(sim.dataset, {500.0, -1.0, 0.05}), "overlap");
  EXPECT_EQ(error_field(sim.dataset, {500.0, 0.0, 0.0}), "false_alarm");
  EXPECT_EQ(error_field(sim.dataset, {500.0, 0.0, 0.7}), "false_alarm");
  // Shorter than two revisits (10 s scans): no track has two plots of a radar in a window.
  EXPECT_EQ(error_field(sim.dataset, {15.0, 0.0, 0.05}), "window");
}

TEST(Windowed, TheSameAnswerWhateverTheThreads) {
  const Simulation sim = simulate(scenario(0.1, 2000.0), derive_seed(1, 0, 0));
  SolveRequest one = request("ml-track", {500.0, 0.0, 0.05}), two = one;
  two.threads = 2;
  const json a = solve_recorded(sim.dataset, one).result["windowed"];
  const json b = solve_recorded(sim.dataset, two).result["windowed"];
  EXPECT_EQ(a["combined"], b["combined"]);
  for (std::size_t k = 0; k < a["windows"].size(); ++k)
    EXPECT_EQ(a["windows"][k]["methods"][0]["biases"], b["windows"][k]["methods"][0]["biases"]);
}

namespace {

// A RESULT.json without its timing fields ("seconds" at every level).
json untimed(json j) {
  if (j.is_object()) {
    j.erase("seconds");
    for (auto& [key, value] : j.items()) value = untimed(value);
  } else if (j.is_array()) {
    for (auto& value : j) value = untimed(value);
  }
  return j;
}

// Solves the windows in reverse order, as another process might (any order must do).
class ReverseExecutor final : public WindowExecutor {
 public:
  void execute(const std::vector<long>& windows, const std::function<std::string(long)>& solve,
               const std::function<void(const std::string&)>& sink) override {
    for (auto w = windows.rbegin(); w != windows.rend(); ++w) sink(solve(*w));
  }
};

// Block K/N of the windows as a part file; its path.
std::string write_part(const Dataset& d, SolveRequest r, int k, int n, const std::string& name) {
  r.window_shard = WindowShard{k, n};
  const std::string path = regbench::test_support::scratch_path(name).string();
  std::ofstream(path) << solve_recorded(d, r).result.dump(2);
  return path;
}

}  // namespace

TEST(Windowed, PartsAndAnyOrderOfTheWindowsGiveTheOneProcessResult) {
  // A step, two methods, overlapping windows: the same RESULT.json (timing aside) from the
  // windows solved in order, in reverse order, and from three part files merged in any order.
  const Simulation sim = simulate(scenario(0.3, 1700.0), derive_seed(1, 0, 0));
  SolveRequest r = request("ml-track", {500.0, 100.0, 0.05});
  r.methods.push_back(MethodSpec{"gls", json::object(), ""});
  const json direct = untimed(solve_recorded(sim.dataset, r).result);
  ASSERT_EQ(direct["windowed"]["windows"].size(), 10u);
  ReverseExecutor reverse;
  SolveRequest reversed = r;
  reversed.window_executor = &reverse;
  EXPECT_EQ(untimed(solve_recorded(sim.dataset, reversed).result).dump(), direct.dump());
  std::vector<std::string> paths;
  for (int k = 1; k <= 3; ++k) paths.push_back(write_part(sim.dataset, r, k, 3, "part" + std::to_string(k) + ".json"));
  SolveRequest merged = r;
  for (int k : {2, 0, 1}) merged.window_parts.push_back(read_window_part(paths[static_cast<std::size_t>(k)]));
  EXPECT_EQ(untimed(solve_recorded(sim.dataset, merged).result).dump(), direct.dump());
  // Blocks hold every window once, also with more blocks than windows.
  const WindowedSolve windows(sim.dataset, r, *r.windows);
  for (int n : {1, 3, 7, 25}) {
    std::vector<long> all;
    for (int k = 1; k <= n; ++k)
      for (long w : windows.shard_windows({k, n})) all.push_back(w);
    EXPECT_EQ(all.size(), 10u) << n;
    EXPECT_TRUE(std::is_sorted(all.begin(), all.end()) && std::adjacent_find(all.begin(), all.end()) == all.end());
  }
  for (const std::string& p : paths) std::filesystem::remove(p);
}

TEST(Windowed, APartOfAnotherSolveOrAMissingBlockIsRefusedByField) {
  const Simulation sim = simulate(scenario(), derive_seed(1, 0, 0));
  const SolveRequest r = request("gls", {500.0, 0.0, 0.05});
  SolveRequest other_seed = r;
  other_seed.seed = 2;
  const std::string one = write_part(sim.dataset, r, 1, 2, "one.json");
  const std::string other = write_part(sim.dataset, other_seed, 2, 2, "other.json");
  auto refusal = [&](const std::vector<std::string>& parts) {
    SolveRequest m = r;
    for (const std::string& p : parts) m.window_parts.push_back(read_window_part(p));
    try {
      solve_recorded(sim.dataset, m);
    } catch (const InputError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refusal({one, other}), "window_part.request.seed");
  EXPECT_EQ(refusal({one}), "window parts");  // block 2/2 missing
  EXPECT_EQ(refusal({one, one}), "window_part.shard");
  SolveRequest both = r;
  both.window_shard = WindowShard{1, 2};
  both.window_parts.push_back(read_window_part(one));
  EXPECT_THROW(solve_recorded(sim.dataset, both), InputError);
  EXPECT_THROW(parse_window_shard("3/2", "window_shard"), InputError);
  std::filesystem::remove(one);
  std::filesystem::remove(other);
}

TEST(Windowed, ARunWithAWindowReportsEachTrialsWindowTestsAsSolveDoes) {
  // run.window: per trial and method the window tests' columns, the same numbers as solve --window
  // on that trial's plots (derive_seed(S, g, t)), the same computation on the same data.
  RunConfig c;
  c.spec = scenario(0.3, 1700.0);
  c.methods = {MethodSpec{"gls", json::object(), ""}};
  c.trials = 3;
  c.seed = 5;
  c.threads = 2;
  c.progress = 0;
  c.overwrite = true;
  c.out_dir = regbench::test_support::scratch_path("run-window").string();
  c.window = WindowOptions{500.0, 0.0, 0.05};
  run_monte_carlo(c);
  CsvReader trials(c.out_dir + "/trials.csv");
  std::vector<std::string> row;
  int rows = 0;
  long varying = 0, detected = 0;
  std::map<double, long> detected_at;
  while (trials.next(row)) {
    const int t = std::stoi(row[static_cast<std::size_t>(trials.require_column("trial"))]);
    auto column = [&](const char* name) {
      return parse_double_cell(row[static_cast<std::size_t>(trials.require_column(name))]);
    };
    varying += column("window_varying") == 1.0;
    if (column("window_change_detected") == 1.0) {
      ++detected;
      ++detected_at[column("window_change_time_s")];
    }
    const std::uint64_t seed = derive_seed(c.seed, 0, static_cast<std::uint64_t>(t));
    const Simulation sim = simulate(c.spec, seed);
    SolveRequest r = request("gls", *c.window);
    r.seed = seed;  // a trial's methods are seeded from the trial seed
    const json combined = solve_recorded(sim.dataset, r).result["windowed"]["combined"][0];
    // trials.csv writes the shortest text that reads back exactly: equal to the last bit.
    EXPECT_EQ(column("window_p_value"), combined["consistency"]["p_value"].get<double>()) << t;
    EXPECT_EQ(column("window_change_statistic"), combined["change_point"]["statistic"].get<double>()) << t;
    EXPECT_EQ(column("window_change_detected"), combined["change_point"]["detected"].get<bool>() ? 1.0 : 0.0) << t;
    EXPECT_EQ(column("window_change_time_s"), combined["change_point"]["split_time_s"].get<double>()) << t;
    EXPECT_EQ(column("windows_fused"), 8.0);
    ++rows;
  }
  EXPECT_EQ(rows, 3);
  // summary.json counts the same verdicts: the tests' rates per run and the alarms per split time.
  std::ifstream in(c.out_dir + "/summary.json");
  const json tests = json::parse(in)["grid_points"][0]["methods"][0]["window_tests"];
  EXPECT_EQ(tests["chi2"]["trials"], 3);
  EXPECT_EQ(tests["chi2"]["alarms"], varying);
  EXPECT_EQ(tests["change_point"]["alarms"], detected);
  EXPECT_DOUBLE_EQ(tests["change_point"]["rate"].get<double>(), static_cast<double>(detected) / 3.0);
  std::map<double, long> summary_at;
  for (const json& a : tests["change_point"]["by_split_time"]) summary_at[a["split_time_s"]] = a["alarms"];
  EXPECT_EQ(summary_at, detected_at);
  std::filesystem::remove_all(c.out_dir);
}

TEST(Windowed, TheAlarmRatesIntervalIsWilsons) {
  // The score interval solved by hand: k = 0 of n = 10 gives [0, z²/(n + z²)] = [0, 0.2775];
  // k = n, its mirror; k = 5 of 10, symmetric about 1/2 with half-width
  // z √(n/4 + z²/4) / (n + z²) = 0.2683 (z = 1.96).
  const Interval none = wilson_interval(0, 10), all = wilson_interval(10, 10), half = wilson_interval(5, 10);
  const double z = 1.959963984540054, top = z * z / (10 + z * z);
  EXPECT_EQ(none.lo, 0.0);
  EXPECT_NEAR(none.hi, top, 1e-15);
  EXPECT_NEAR(all.lo, 1 - top, 1e-15);
  EXPECT_EQ(all.hi, 1.0);
  EXPECT_NEAR(half.lo + half.hi, 1.0, 1e-15);
  EXPECT_NEAR(half.hi - 0.5, z * std::sqrt(10 / 4.0 + z * z / 4) / (10 + z * z), 1e-15);
  EXPECT_TRUE(std::isnan(wilson_interval(0, 0).lo));
}
