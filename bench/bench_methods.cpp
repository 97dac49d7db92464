// Every registered method's solve, and the end-to-end cost of one Monte Carlo trial.
// Benchmarks are registered at run time from MethodRegistry::instance().names(), so a new method is
// benchmarked the moment it is compiled in. The paper's GA refuses a budget its generations do not
// fit, so wherever a family fixes the budget, paper-ga* run with their generations cut to fit it
// (ga_options_within; every other option as registered).
//
//   Solve/<method>/<problem>      one solve, budget 2,000 evaluations, 1 thread, seed 1, on one
//                                 simulated trial of the `crossing` and `network-3d` presets
//                                 (scenarios::simulate, trial seed 1). Counters: evaluations,
//                                 range_err_m / angle_err_deg (RMS over the free parameters of
//                                 that component, estimate − truth), M (aligned epochs).
//   CeresOnTwoRadars3D/<method>   each registered ceres-* method, default budget, on two radars ×
//                                 2,000 epochs in 3-D (bench_problems.hpp: two_radars_3d). Target
//                                 for ceres-ml: ≤ 20 ms.
//   CeresMlForm/<form>/M:<m>      ceres-ml in its projected (default) and joint forms, default
//                                 budget, on two radars × m epochs in 3-D (two_radars_3d(m)), m =
//                                 2,000, 8,000, 32,000: time per plot against the form. Counter: plots.
//   TwoRadars2000Plots3D/<method> ml-track and ceres-ml, default budget, on two radars × 2,000 raw
//                                 plots each in 3-D (bench_problems.hpp: scaled(2, 3, 4000), two
//                                 targets, 1 s scans). Target for ml-track: ≤ 20 ms. Counter: plots.
//   MlTrackScaling/<motion>/plots:n  ml-track, default budget, two radars in 3-D with 1 s scans, n
//                                 raw plots in all (2,000, 8,000, 32,000): `straight` = n / 2,000
//                                 CV targets of 1,000 s (bench_problems.hpp scaled(2, 3, n)),
//                                 `turning` = one target in a coordinated turn (0.3°/s, 200 m/s)
//                                 for n / 2 s, so the model selection picks a long spline (one
//                                 parameter block per control point, SPARSE_NORMAL_CHOLESKY).
//                                 Counters: plots; s_per_plot (time / plots); bytes_per_plot = the
//                                 peak resident memory one solve adds (free heap returned by
//                                 malloc_trim, the kernel's peak reset by /proc/self/clear_refs,
//                                 then VmHWM − VmRSS before: every allocator included, page
//                                 granularity; measured on one solve before the timed loop) / n;
//                                 intervals = the spline's knot intervals (0: CV).
//   GaVsPagmoSga/<method>/<evals> paper-ga against pagmo-sga at equal evaluation budgets on the
//                                 crossing trial (paper-ga's generations cut to fit the budget);
//                                 the error counters are means over solver seeds 1–10 (computed
//                                 before the timed loop, which uses seed 1).
//   Scaling/<method>/N:n/M:m      one solve (budget 1,000, seed 1) on the synthetic 3-D problem of
//                                 bench_objectives (scaled()) at N = 2 with M = 500, 2,000, 8,000
//                                 and at M = 2,000 with N = 4 and 8: time against M and N per method.
//   MonteCarloTrial/<preset>      one trial end to end: simulate, align (Problem), solve with every
//                                 registered method (budget 2,000 each). Counter: methods.
//
// REGBENCH_BENCH_MESSAGES=1 in the environment prints each solve's message (stages, models) to stderr.
// --smoke registers only the smallest size of every family, one iteration each (the ctest smoke
// runs). A benchmark that throws reports the error and the others still run.
//
//   build-perf/bin/bench_methods --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "regbench/core/regbench.hpp"
#include "regbench/methods/paper_ga.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "support/bench_problems.hpp"
#include "support/guarded.hpp"

namespace regbench::bench {
namespace {

constexpr long kBudget = 2000;

bool smoke = false;  // --smoke

// The paper's GA variants with their generations cut so that the run fits `budget`; the other
// methods' options unchanged (empty). The polish's reserve is stated here, so that the sum holds
// whatever the method's default.
nlohmann::json ga_options_within(const std::string& method, long budget) {
  if (method.rfind("paper-ga", 0) != 0) return nlohmann::json::object();
  constexpr long kPolishReserve = 100;
  const bool polish = method == "paper-ga+polish";
  const paper_ga::Options o = method == "paper-ga-tuned" ? paper_ga::tuned_options() : paper_ga::Options{};
  const long reserve = polish ? std::min(kPolishReserve, budget / 2) : 0L;
  paper_ga::Options none = o;
  none.generations = 0;
  const long initial = paper_ga::planned_evaluations(none);
  const long per_generation = o.population - paper_ga::kept_per_generation(o);
  const long fit = per_generation > 0 ? (budget - reserve - initial) / per_generation : o.generations;
  nlohmann::json options = {{"generations", std::clamp(fit, 0L, static_cast<long>(o.generations))}};
  if (polish) options["polish_evaluations"] = kPolishReserve;
  return options;
}

struct Case {
  std::string name;
  std::unique_ptr<Problem> problem;
  std::vector<double> truth;  // layout order
};

Case make_case(const std::string& name, Dataset data, const Biases& truth) {
  Case c;
  c.name = name;
  c.problem = std::make_unique<Problem>(std::move(data));
  c.truth = c.problem->layout().to_params(truth);
  return c;
}

const Case& preset_case(const std::string& preset) {
  static std::map<std::string, Case> cases;
  auto it = cases.find(preset);
  if (it == cases.end()) {
    const scenarios::Simulation sim = scenarios::simulate(scenarios::load_preset(preset), 1);
    it = cases.emplace(preset, make_case(preset, sim.dataset, sim.biases)).first;
  }
  return it->second;
}

const Case& two_radars_case() {
  static const Case c = [] {
    Synthetic s = two_radars_3d(2000);
    return make_case("two-radars-3d", std::move(s.data), s.truth);
  }();
  return c;
}

const Case& two_radars_2000_plots_case() {
  static const Case c = [] {
    Synthetic s = scaled(2, 3, 4000);
    return make_case("two-radars-2000-plots-3d", std::move(s.data), s.truth);
  }();
  return c;
}

struct Errors {
  double range_m = 0.0, angle_deg = 0.0;
};

// RMS over the free range parameters and over the free angle parameters of estimate − truth.
Errors errors_of(const Problem& p, const std::vector<double>& est, const std::vector<double>& truth) {
  double sr = 0, sa = 0;
  int nr = 0, na = 0;
  for (int k = 0; k < p.num_parameters(); ++k) {
    const double e = est[static_cast<std::size_t>(k)] - truth[static_cast<std::size_t>(k)];
    switch (p.layout().parameter(k).component) {
      case BiasComponent::kRange: sr += e * e; ++nr; break;
      case BiasComponent::kAzimuth:
      case BiasComponent::kElevation: sa += e * e; ++na; break;
      default: break;
    }
  }
  return {nr ? std::sqrt(sr / nr) : 0.0, na ? std::sqrt(sa / na) : 0.0};
}

void solve_once(benchmark::State& state, const std::string& method, const Case& c, long budget,
                const nlohmann::json& options = nlohmann::json::object()) {
  auto m = MethodRegistry::instance().create(method, options);
  Result r;
  for (auto _ : state) {
    Rng rng(1);
    c.problem->reset_evaluations();
    r = m->solve(*c.problem, Budget{budget, 1}, rng);
    benchmark::DoNotOptimize(r.params.data());
  }
  if (std::getenv("REGBENCH_BENCH_MESSAGES")) std::fprintf(stderr, "%s: %s\n", method.c_str(), r.message.c_str());
  const Errors e = errors_of(*c.problem, r.params, c.truth);
  state.counters["evaluations"] = static_cast<double>(r.evaluations);
  state.counters["range_err_m"] = e.range_m;
  state.counters["angle_err_deg"] = e.angle_deg;
  state.counters["M"] = c.problem->num_epochs();
}

const Case& two_radars_epochs_case(int epochs) {
  static std::map<int, Case> cases;
  auto it = cases.find(epochs);
  if (it == cases.end()) {
    Synthetic s = two_radars_3d(epochs);
    it = cases.emplace(epochs, make_case("two-radars-3d", std::move(s.data), s.truth)).first;
  }
  return it->second;
}

const Case& scaled_case(int n, long m) {
  static std::map<std::pair<int, long>, Case> cases;
  auto it = cases.find({n, m});
  if (it == cases.end()) {
    Synthetic s = scaled(n, 3, m);
    it = cases.emplace(std::make_pair(n, m), make_case("scaled", std::move(s.data), s.truth)).first;
  }
  return it->second;
}

// The turning case of MlTrackScaling: two radars 60 km apart (3-D, 1 s scans, B half a scan
// later), one target circling at 0.3°/s and 200 m/s (radius 38 km) between them for n / 2 s.
const Case& turning_case(long plots) {
  static std::map<long, Case> cases;
  auto it = cases.find(plots);
  if (it == cases.end()) {
    auto radar = [](const char* id, double x, double phase) {
      return nlohmann::json{{"id", id}, {"site", {x, 0.0, 100.0}},
                            {"sigma", {{"range_m", 50}, {"azimuth_deg", 0.05}, {"elevation_deg", 0.05}}},
                            {"bias", {{"range_m", 200}, {"azimuth_deg", 0.3}, {"elevation_deg", 0.1}}},
                            {"scan_period_s", 1.0}, {"scan_phase_s", phase}};
    };
    const nlohmann::json spec = {
        {"name", "turning-long"}, {"dimension", 3}, {"frame", "enu"},
        {"duration_s", static_cast<double>(plots) / 2.0},
        {"sensors", {radar("A", 0.0, 0.0), radar("B", 60000.0, 0.5)}},
        {"targets", {{{"count", 1}, {"motion", "coordinated_turn"}, {"start", {{"x_m", 30000}, {"y_m", 0}}},
                      {"heading_deg", 90}, {"turn_rate_deg_s", 0.3}, {"speed_mps", 200}, {"altitude_m", 9000}}}}};
    const scenarios::Simulation sim = scenarios::simulate(scenarios::parse_scenario(spec, "bench"), 1);
    it = cases.emplace(plots, make_case("turning", sim.dataset, sim.biases)).first;
  }
  return it->second;
}

long status_kb(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(field, 0) == 0) return std::stol(line.substr(std::strlen(field)));
  return -1;
}

// Peak resident memory that f() adds, in bytes (see MlTrackScaling above); −1 if /proc says nothing.
double peak_rss_added(const std::function<void()>& f) {
  malloc_trim(0);
  const long before = status_kb("VmRSS:");
  { std::ofstream("/proc/self/clear_refs") << "5"; }
  f();
  const long peak = status_kb("VmHWM:");
  return before < 0 || peak < 0 ? -1.0 : 1024.0 * static_cast<double>(peak - before);
}

void ml_track_scaling(benchmark::State& state, const Case& c) {
  const double plots = static_cast<double>(c.problem->dataset().plots.size());
  const char* options = std::getenv("REGBENCH_BENCH_ML_TRACK_OPTIONS");  // JSON, for experiments
  auto m = MethodRegistry::instance().create("ml-track", options ? nlohmann::json::parse(options) : nlohmann::json::object());
  Result r;
  const double bytes = peak_rss_added([&] {
    Rng rng(1);
    c.problem->reset_evaluations();
    r = m->solve(*c.problem, Budget{}, rng);
  });
  if (std::getenv("REGBENCH_BENCH_MESSAGES")) std::fprintf(stderr, "ml-track: %s\n", r.message.c_str());
  for (auto _ : state) {
    Rng rng(1);
    c.problem->reset_evaluations();
    r = m->solve(*c.problem, Budget{}, rng);
    benchmark::DoNotOptimize(r.params.data());
  }
  const Errors e = errors_of(*c.problem, r.params, c.truth);
  state.counters["plots"] = plots;
  state.counters["s_per_plot"] = benchmark::Counter(plots, benchmark::Counter::kIsIterationInvariantRate |
                                                               benchmark::Counter::kInvert);
  state.counters["bytes_per_plot"] = bytes / plots;
  state.counters["evaluations"] = static_cast<double>(r.evaluations);
  state.counters["range_err_m"] = e.range_m;
  state.counters["angle_err_deg"] = e.angle_deg;
}

void ga_vs_sga(benchmark::State& state, const std::string& method, long budget) {
  const Case& c = preset_case("crossing");
  auto m = MethodRegistry::instance().create(method, ga_options_within(method, budget));
  Errors mean;
  double objective = 0.0;
  constexpr int kSeeds = 10;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    Rng rng(static_cast<unsigned long>(seed));
    c.problem->reset_evaluations();
    const Result r = m->solve(*c.problem, Budget{budget, 1}, rng);
    const Errors e = errors_of(*c.problem, r.params, c.truth);
    mean.range_m += e.range_m / kSeeds;
    mean.angle_deg += e.angle_deg / kSeeds;
    objective += PaperObjective(*c.problem).mean_distance(r.params) / kSeeds;
  }
  long evaluations = 0;
  for (auto _ : state) {
    Rng rng(1);
    c.problem->reset_evaluations();
    const Result r = m->solve(*c.problem, Budget{budget, 1}, rng);
    evaluations = r.evaluations;
    benchmark::DoNotOptimize(r.params.data());
  }
  state.counters["evaluations"] = static_cast<double>(evaluations);
  state.counters["range_err_m"] = mean.range_m;
  state.counters["angle_err_deg"] = mean.angle_deg;
  state.counters["mean_distance_m"] = objective;
}

// One trial end to end: simulate → Problem (validation, placement, time alignment) → every method.
void monte_carlo_trial(benchmark::State& state, const std::string& preset) {
  const scenarios::ScenarioSpec spec = scenarios::load_preset(preset);
  const std::vector<std::string> names = MethodRegistry::instance().names();
  std::vector<std::unique_ptr<Method>> methods;
  for (const auto& n : names) methods.push_back(MethodRegistry::instance().create(n, ga_options_within(n, kBudget)));
  std::uint64_t trial = 0;
  int epochs = 0;
  for (auto _ : state) {
    const std::uint64_t t = trial++ % 8;  // eight trials in turn, so that repetitions agree
    const scenarios::Simulation sim = scenarios::simulate(spec, scenarios::derive_seed(1, 0, t));
    const Problem problem(sim.dataset);
    epochs = problem.num_epochs();
    for (auto& m : methods) {
      Rng rng(scenarios::derive_seed(2, 0, t));
      problem.reset_evaluations();
      const Result r = m->solve(problem, Budget{kBudget, 1}, rng);
      benchmark::DoNotOptimize(r.params.data());
    }
  }
  state.counters["methods"] = static_cast<double>(methods.size());
  state.counters["M"] = epochs;
}

// Registers `body` under `name`: its unit, its minimum time (one iteration with --smoke) and the
// error report instead of an abort when it throws.
template <class Body>
void add(const std::string& name, double min_time, Body body) {
  benchmark::internal::Benchmark* b = benchmark::RegisterBenchmark(name.c_str(), guarded(std::move(body)));
  b->Unit(benchmark::kMillisecond);
  if (smoke) {
    b->Iterations(1);
  } else {
    b->MinTime(min_time);
  }
}

// The sizes a family runs: all of them, or with --smoke the first (the smallest).
template <class T>
std::vector<T> sizes(std::initializer_list<T> all) {
  return smoke ? std::vector<T>{*all.begin()} : std::vector<T>(all);
}

void register_all() {
  const std::vector<std::string> names = MethodRegistry::instance().names();
  for (const char* preset : {"crossing", "network-3d"})
    for (const auto& n : names)
      add("Solve/" + n + "/" + preset, 0.05, [n, p = std::string(preset)](benchmark::State& s) {
        solve_once(s, n, preset_case(p), kBudget, ga_options_within(n, kBudget));
      });
  for (const auto& n : names) {
    if (n.rfind("ceres", 0) != 0) continue;
    add("CeresOnTwoRadars3D/" + n, 0.1, [n](benchmark::State& s) {
      solve_once(s, n, two_radars_case(), Budget{}.max_evaluations);
    });
  }
  for (const char* form : {"projected", "joint"})
    for (int epochs : sizes({2000, 8000, 32000}))
      add("CeresMlForm/" + std::string(form) + "/M:" + std::to_string(epochs), 0.1,
          [f = std::string(form), epochs](benchmark::State& s) {
            const Case& c = two_radars_epochs_case(epochs);
            solve_once(s, "ceres-ml", c, Budget{}.max_evaluations, {{"form", f}});
            s.counters["plots"] = static_cast<double>(c.problem->dataset().plots.size());
          });
  for (const char* m : {"ml-track", "ceres-ml"}) {
    if (!MethodRegistry::instance().find(m)) continue;
    add("TwoRadars2000Plots3D/" + std::string(m), 0.1, [n = std::string(m)](benchmark::State& s) {
      const Case& c = two_radars_2000_plots_case();
      solve_once(s, n, c, Budget{}.max_evaluations);
      s.counters["plots"] = static_cast<double>(c.problem->dataset().plots.size());
    });
  }
  if (MethodRegistry::instance().find("ml-track")) {
    for (long plots : sizes({2000L, 8000L, 32000L})) {
      add("MlTrackScaling/straight/plots:" + std::to_string(plots), 0.1,
          [plots](benchmark::State& s) { ml_track_scaling(s, scaled_case(2, plots)); });
      add("MlTrackScaling/turning/plots:" + std::to_string(plots), 0.1,
          [plots](benchmark::State& s) { ml_track_scaling(s, turning_case(plots)); });
    }
  }
  for (const char* m : {"paper-ga", "pagmo-sga"}) {
    if (!MethodRegistry::instance().find(m)) continue;
    for (long budget : sizes({2000L, 10000L}))
      add("GaVsPagmoSga/" + std::string(m) + "/evals:" + std::to_string(budget), 0.1,
          [n = std::string(m), budget](benchmark::State& s) { ga_vs_sga(s, n, budget); });
  }
  for (const auto& n : names)
    for (const auto& [ns, ms] : sizes<std::pair<int, long>>({{2, 500}, {2, 2000}, {2, 8000}, {4, 2000}, {8, 2000}}))
      add("Scaling/" + n + "/N:" + std::to_string(ns) + "/M:" + std::to_string(ms), 0.02,
          [n, ns = ns, ms = ms](benchmark::State& s) {
            solve_once(s, n, scaled_case(ns, ms), 1000, ga_options_within(n, 1000));
          });
  for (const char* preset : {"crossing", "network-3d"})
    add("MonteCarloTrial/" + std::string(preset), 0.2,
        [p = std::string(preset)](benchmark::State& s) { monte_carlo_trial(s, p); });
}

}  // namespace
}  // namespace regbench::bench

int main(int argc, char** argv) {
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--smoke") == 0) {
      regbench::bench::smoke = true;
    } else {
      argv[kept++] = argv[i];
    }
  }
  argc = kept;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  regbench::bench::register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
