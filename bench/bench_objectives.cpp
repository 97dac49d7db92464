// Cost curves of the objectives, 3-D, N = 2, 4, 8 sensors, M = 100 … 100,000 aligned
// epochs (bench/support/bench_problems.hpp: scaled()):
//
//   PaperMeanDistance        PaperObjective::mean_distance, the trig-free hot path
//   PaperMeanDistanceDirect  PaperObjective::mean_distance_direct, trig per point (for comparison)
//   PairwiseSumOfSquares     PairwiseResiduals::sum_of_squares (unwhitened: O(N) per epoch)
//   PairwiseJacobian         PairwiseResiduals::evaluate with the Jacobian
//   MlSumOfSquares           MlResiduals::sum_of_squares with every target given (fused points)
//   MlProfile                MlResiduals::profile_sum_of_squares (targets solved per epoch)
//
// Counters (per evaluation, CPU time of the benchmark thread):
//   ns_per_pair          ns per sensor pair per epoch, Σ_k C(n_k, 2) pairs (the paper's D̄ terms)
//   ns_per_sensor_epoch  ns per present (sensor, epoch), Σ_k n_k — flat across N when the cost is
//                        linear in N (the pairwise LS identity n Σ‖p_i − p̄‖²)
//   ns_per_residual      ns per scalar residual (LS and ML families)
//   M, N                 the actual aligned epochs and sensors
//
//   build-perf/bin/bench_objectives --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <utility>

#include "support/bench_problems.hpp"

namespace regbench::bench {
namespace {

constexpr int kDim = 3;

// Problems are built once per size (alignment of 100,000 epochs takes a while) and kept.
const Problem& problem_of(int n, long m) {
  static std::map<std::pair<int, long>, std::unique_ptr<Problem>> cache;
  auto& slot = cache[{n, m}];
  if (!slot) slot = std::make_unique<Problem>(scaled(n, kDim, m).data);
  return *slot;
}

struct Sizes {
  double pairs = 0.0, sensor_epochs = 0.0;
};

Sizes sizes_of(const Problem& p) {
  Sizes s;
  for (int k = 0; k < p.num_epochs(); ++k) {
    const double np = p.aligned().num_present[static_cast<std::size_t>(k)];
    s.pairs += 0.5 * np * (np - 1.0);
    s.sensor_epochs += np;
  }
  return s;
}

// A bias vector near (not at) the truth: what a searcher evaluates late in a run.
std::vector<double> near_truth(const Problem& p, int n) {
  Biases b;
  for (int i = 0; i < n; ++i) b.push_back(typical_bias(i, kDim));
  std::vector<double> x = p.layout().to_params(b);
  for (std::size_t k = 0; k < x.size(); ++k) x[k] *= 1.01;
  return x;
}

// ns per unit, from Google Benchmark's own clock: value = time / (units · 1e-9 · iterations).
benchmark::Counter ns_per(double units) {
  return benchmark::Counter(units * 1e-9,
                            benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void common_counters(benchmark::State& state, const Problem& p) {
  const Sizes s = sizes_of(p);
  state.counters["ns_per_pair"] = ns_per(s.pairs);
  state.counters["ns_per_sensor_epoch"] = ns_per(s.sensor_epochs);
  state.counters["M"] = p.num_epochs();
  state.counters["N"] = p.num_sensors();
}

void BM_PaperMeanDistance(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Problem& p = problem_of(n, state.range(1));
  const PaperObjective objective(p);
  std::vector<double> x = near_truth(p, n);
  for (auto _ : state) {
    x[0] += 1e-9;  // a new point every evaluation, as in a search
    benchmark::DoNotOptimize(objective.mean_distance(x.data()));
  }
  common_counters(state, p);
}

void BM_PaperMeanDistanceDirect(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Problem& p = problem_of(n, state.range(1));
  const PaperObjective objective(p);
  std::vector<double> x = near_truth(p, n);
  for (auto _ : state) {
    x[0] += 1e-9;
    benchmark::DoNotOptimize(objective.mean_distance_direct(x.data()));
  }
  common_counters(state, p);
}

void BM_PairwiseSumOfSquares(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Problem& p = problem_of(n, state.range(1));
  const PairwiseResiduals ls(p);
  std::vector<double> x = near_truth(p, n);
  for (auto _ : state) {
    x[0] += 1e-9;
    benchmark::DoNotOptimize(ls.sum_of_squares(x.data()));
  }
  common_counters(state, p);
  state.counters["ns_per_residual"] = ns_per(ls.num_residuals());
}

void BM_PairwiseJacobian(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Problem& p = problem_of(n, state.range(1));
  const PairwiseResiduals ls(p);
  std::vector<double> x = near_truth(p, n);
  std::vector<double> r(static_cast<std::size_t>(ls.num_residuals()));
  std::vector<double> jac(r.size() * static_cast<std::size_t>(ls.num_parameters()));
  for (auto _ : state) {
    x[0] += 1e-9;
    ls.evaluate(x.data(), r.data(), jac.data());
    benchmark::DoNotOptimize(jac.data());
    benchmark::ClobberMemory();
  }
  common_counters(state, p);
  state.counters["ns_per_residual"] = ns_per(ls.num_residuals());
}

// Targets at the fused corrected points (what an ML solver starts from).
std::vector<double> fused_targets(const Problem& p, const std::vector<double>& x) {
  const Biases b = p.layout().to_biases(x);
  std::vector<double> t;
  t.reserve(static_cast<std::size_t>(p.num_epochs()) * kDim);
  for (int k = 0; k < p.num_epochs(); ++k) {
    const Vec3 f = p.fused_point(k, b);
    for (int c = 0; c < kDim; ++c) t.push_back(f[c]);
  }
  return t;
}

void BM_MlSumOfSquares(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Problem& p = problem_of(n, state.range(1));
  const MlResiduals ml(p);
  std::vector<double> x = near_truth(p, n);
  const std::vector<double> targets = fused_targets(p, x);
  for (auto _ : state) {
    x[0] += 1e-9;
    benchmark::DoNotOptimize(ml.sum_of_squares(x.data(), targets));
  }
  common_counters(state, p);
  state.counters["ns_per_residual"] = ns_per(sizes_of(p).sensor_epochs * ml.measurement_size());
}

void BM_MlProfile(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Problem& p = problem_of(n, state.range(1));
  const MlResiduals ml(p);
  std::vector<double> x = near_truth(p, n);
  for (auto _ : state) {
    x[0] += 1e-9;
    benchmark::DoNotOptimize(ml.profile_sum_of_squares(x.data()));
  }
  common_counters(state, p);
  state.counters["ns_per_residual"] = ns_per(sizes_of(p).sensor_epochs * ml.measurement_size());
}

// N × M grid; `max_cells` bounds N·M for the costly families (Jacobian memory, profile time).
void grid(benchmark::internal::Benchmark* b, double max_cells) {
  b->ArgNames({"N", "M"});
  for (int n : {2, 4, 8})
    for (long m : {100L, 1000L, 2000L, 10000L, 100000L})
      if (static_cast<double>(n) * static_cast<double>(m) <= max_cells) b->Args({n, m});
  b->Unit(benchmark::kMicrosecond)->MinTime(0.1);
}
void full_grid(benchmark::internal::Benchmark* b) { grid(b, 1e9); }
void jacobian_grid(benchmark::internal::Benchmark* b) { grid(b, 2e5); }  // ≤ 2e5·3·(3N) doubles
void profile_grid(benchmark::internal::Benchmark* b) { grid(b, 1e5); }

BENCHMARK(BM_PaperMeanDistance)->Apply(full_grid);
BENCHMARK(BM_PaperMeanDistanceDirect)->Apply(full_grid);
BENCHMARK(BM_PairwiseSumOfSquares)->Apply(full_grid);
BENCHMARK(BM_PairwiseJacobian)->Apply(jacobian_grid);
BENCHMARK(BM_MlSumOfSquares)->Apply(full_grid);
BENCHMARK(BM_MlProfile)->Apply(profile_grid);

}  // namespace
}  // namespace regbench::bench

BENCHMARK_MAIN();
