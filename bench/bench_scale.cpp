// The whole `regbench solve` (the method, the bounds and the report; not the file reading) against
// the size of the data, on realistic traffic: the network-day preset (twelve altitude-aided radars,
// flights that climb, cruise, turn and descend, steady traffic) over a span chosen for about the
// argument's plots. Cost linear in the plots shows as a flat time per plot.
//
//   BM_SolveNetwork/<method>/<plots>   simulated once per size (not timed), solved per iteration
// Counters: plots; us_per_plot (wall time of the solve per plot); max_abs_z (the largest
// |error / the method's own σ| over the estimated components, against the simulation's truth).
//
//   build/bin/bench_scale                                  every size up to 10 M plots (minutes)
//   build/bin/bench_scale --benchmark_filter='^BM_SolveNetwork/ml-track/10000/'   the smallest (ctest's smoke run)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "regbench/core/registry.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"
#include "regbench/scenarios/solve/solve.hpp"

namespace regbench::bench {
namespace {

using namespace regbench::scenarios;

// network-day's plots per second of span, for choosing the span of a size.
constexpr double kPlotsPerSecond = 143.0;
// Its flights' mean length (20-120 min): a flight departs in [-length, span), so the day's count
// scaled by (span + mean length) keeps the traffic airborne at once the same at every span.
constexpr double kMeanFlight_s = 4200.0;

const Simulation& network(long plots) {
  static std::map<long, Simulation> cache;
  if (auto it = cache.find(plots); it != cache.end()) return it->second;
  ScenarioSpec spec = load_preset("network-day");
  const double day = spec.duration_s;
  spec.duration_s = std::max(30.0, static_cast<double>(plots) / kPlotsPerSecond);
  TargetGroupSpec& flights = spec.targets.at(0);
  flights.count = std::max(1, static_cast<int>(std::lround(flights.count * (spec.duration_s + kMeanFlight_s) /
                                                           (day + kMeanFlight_s))));
  validate_scenario(spec);
  return cache.emplace(plots, simulate(spec, 1)).first->second;
}

// The largest |estimate − truth| / σ over the components the method gives a σ for.
double max_abs_z(const nlohmann::json& method, const Simulation& sim) {
  double worst = 0.0;
  if (!method.contains("sigma") || !method["sigma"].is_object()) return NAN;
  for (std::size_t s = 0; s < sim.dataset.sensors.size(); ++s) {
    const std::string& id = sim.dataset.sensors[s].id;
    const auto& sigma = method["sigma"][id];
    const auto& est = method["biases"][id];
    for (BiasComponent c : kAllBiasComponents) {
      const std::string name(component_field(c));
      if (!sigma.contains(name) || !sigma[name].is_number()) continue;
      const double err = est[name].get<double>() - sim.biases[s][c];
      worst = std::max(worst, std::abs(err) / sigma[name].get<double>());
    }
  }
  return worst;
}

void BM_SolveNetwork(benchmark::State& state, const std::string& method) {
  const Simulation& sim = network(state.range(0));
  SolveRequest request;
  request.methods = {{method, nlohmann::json::object(), ""}};
  request.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  request.sensors_file = "SENSORS.json";
  request.plots_file = "PLOTS.csv";
  nlohmann::json result;
  double seconds = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    Dataset data = sim.dataset;
    state.ResumeTiming();
    const auto begin = std::chrono::steady_clock::now();
    result = solve_recorded(std::move(data), request).result;
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  }
  const double n = static_cast<double>(sim.dataset.plots.size());
  state.counters["plots"] = n;
  state.counters["us_per_plot"] = benchmark::Counter(seconds * 1e6 / n, benchmark::Counter::kAvgIterations);
  const nlohmann::json& m = result["methods"][0];
  state.counters["max_abs_z"] = max_abs_z(m, sim);
  state.SetLabel(m["termination"].get<std::string>());
}

void sizes(benchmark::internal::Benchmark* b, long largest) {
  for (long n = 10000; n <= largest; n *= 10) b->Arg(n);
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
}

// ceres-ml keeps every plot's residual block: stopped at a million plots (memory).
const auto* ml_track = benchmark::RegisterBenchmark("BM_SolveNetwork/ml-track", BM_SolveNetwork, "ml-track")
                           ->Apply([](benchmark::internal::Benchmark* b) { sizes(b, 10000000); });
const auto* ceres_ml = benchmark::RegisterBenchmark("BM_SolveNetwork/ceres-ml", BM_SolveNetwork, "ceres-ml")
                           ->Apply([](benchmark::internal::Benchmark* b) { sizes(b, 1000000); });

}  // namespace
}  // namespace regbench::bench

BENCHMARK_MAIN();
