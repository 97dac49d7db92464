// Cost of the time alignment (the paper's §2.2, core's align()): per raw plot and per aligned
// epoch, 3-D, N = 2, 4, 8 sensors, M = 100 … 100,000 aligned epochs (the sizes of
// bench_objectives; bench/support/bench_problems.hpp: scaled()). One iteration fits every sensor's
// splines and interpolates the others onto every sensor's nodes.
//
// Counters: ns_per_plot (per raw plot in), ns_per_epoch (per aligned epoch out),
// ns_per_sensor_epoch (per interpolated or kept sample), M, N, plots.
//
//   build-perf/bin/bench_alignment --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <map>
#include <utility>

#include "support/bench_problems.hpp"

namespace regbench::bench {
namespace {

const Dataset& dataset_of(int n, long m) {
  static std::map<std::pair<int, long>, Dataset> cache;
  auto it = cache.find({n, m});
  if (it == cache.end()) it = cache.emplace(std::make_pair(n, m), scaled(n, 3, m).data).first;
  return it->second;
}

benchmark::Counter ns_per(double units) {
  return benchmark::Counter(units * 1e-9,
                            benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_Align(benchmark::State& state) {
  const Dataset& d = dataset_of(static_cast<int>(state.range(0)), state.range(1));
  int epochs = 0;
  double sensor_epochs = 0.0;
  for (auto _ : state) {
    AlignedData a = align(d);
    epochs = a.num_epochs();
    benchmark::DoNotOptimize(a.time_s.data());
    if (sensor_epochs == 0.0)
      for (int np : a.num_present) sensor_epochs += np;
  }
  state.counters["ns_per_plot"] = ns_per(static_cast<double>(d.plots.size()));
  state.counters["ns_per_epoch"] = ns_per(epochs);
  state.counters["ns_per_sensor_epoch"] = ns_per(sensor_epochs);
  state.counters["M"] = epochs;
  state.counters["N"] = static_cast<double>(d.sensors.size());
  state.counters["plots"] = static_cast<double>(d.plots.size());
}

void grid(benchmark::internal::Benchmark* b) {
  b->ArgNames({"N", "M"});
  for (int n : {2, 4, 8})
    for (long m : {100L, 1000L, 2000L, 10000L, 100000L}) b->Args({n, m});
  b->Unit(benchmark::kMicrosecond)->MinTime(0.1);
}
BENCHMARK(BM_Align)->Apply(grid);

}  // namespace
}  // namespace regbench::bench

BENCHMARK_MAIN();
