// Benchmark of the paper's GA: one default `paper-ga` run on two radars × 2,000 aligned
// epochs in 3-D, and the objective it spends its time in (PaperObjective::mean_distance, the
// trig-free hot path) against the direct per-point formula.
//
//   build/bin/bench_paper_ga --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Target: ≤ 30 ms per default run (50 × 200, at most 10,000 evaluations). Counters:
//   ns_per_point_pair_per_eval  time per evaluation per aligned point pair (whole run: the GA's
//                               own overhead is included);
//   evals_per_second, evaluations (per run).
#include <benchmark/benchmark.h>

#include <chrono>
#include <ctime>
#include <random>

#include "regbench/core/geometry.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/units.hpp"
#include "support/guarded.hpp"

namespace regbench {
namespace {

// Two 3-D radars 80 km apart, synchronous 4 s scans of one straight, level target: 1,000 nodes per
// radar, so M = 2,000 aligned epochs with one point pair each. Small noise (a tenth of typical).
const Problem& bench_problem() {
  static const Problem problem = [] {
    Dataset d;
    d.dimension = 3;
    d.frame = FrameKind::kFlatEnu;
    const Vec3 sites[2] = {Vec3(0, 0, 0), Vec3(80e3, 10e3, 200)};
    for (int i = 0; i < 2; ++i) {
      Sensor s;
      s.id = std::string(1, static_cast<char>('A' + i));
      s.site.enu = sites[i];
      s.free = {true, true, true, false, false};
      s.sigma = {50.0, 0.05, 0.05};
      d.sensors.push_back(s);
    }
    const double bias[2][kNumBiasComponents] = {{120.0, 0.4, 0.1, 0.0, 0.0}, {-230.0, -0.6, 0.2, 0.0, 0.0}};
    const auto placements = d.placements();
    std::mt19937_64 rng(2021);
    std::normal_distribution<double> gauss(0.0, 1.0);
    const Vec3 start(-60e3, 90e3, 9e3), velocity(40.0, 10.0, 0.0);
    for (int k = 0; k < 1000; ++k) {
      const double t = 4.0 * k;
      const Vec3 p = start + velocity * t;
      for (int i = 0; i < 2; ++i) {
        const Polar z = biased_polar(true_polar(placements[static_cast<std::size_t>(i)], 3, p), bias[i], 3);
        const NoiseSigma& sg = d.sensors[static_cast<std::size_t>(i)].sigma;
        Plot plot;
        plot.sensor = i;
        plot.target = 0;
        plot.time_s = t;
        plot.range_m = z.range_m + 0.1 * sg.range_m * gauss(rng);
        plot.azimuth_deg = wrap_deg_360(z.azimuth_deg + 0.1 * sg.azimuth_deg * gauss(rng));
        plot.elevation_deg = z.elevation_deg + 0.1 * sg.elevation_deg * gauss(rng);
        d.plots.push_back(plot);
      }
    }
    return Problem(std::move(d));
  }();
  return problem;
}

double point_pairs(const Problem& p) {
  double pairs = 0.0;
  for (int k = 0; k < p.num_epochs(); ++k) {
    const double n = p.aligned().num_present[static_cast<std::size_t>(k)];
    pairs += n * (n - 1) / 2;
  }
  return pairs;
}

// Seconds on the clock the benchmark reports: the calling thread's CPU time, or wall time.
double now_s(bool wall) {
  if (wall) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  }
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void set_pair_counters(benchmark::State& state, double seconds, double evaluations, double pairs) {
  state.counters["evals_per_second"] = evaluations / seconds;
  state.counters["ns_per_point_pair_per_eval"] = 1e9 * seconds / (evaluations * pairs);
}

void paper_ga_default_run(benchmark::State& state) {
  const Problem& problem = bench_problem();
  const double pairs = point_pairs(problem);
  auto method = MethodRegistry::instance().create(state.range(1) ? "paper-ga+polish" : "paper-ga");
  Budget budget;
  budget.threads = static_cast<int>(state.range(0));
  const bool wall = budget.threads > 1;
  double evaluations = 0.0, seconds = 0.0;
  long last = 0;
  for (auto _ : state) {
    const double t0 = now_s(wall);
    Rng rng(42);
    problem.reset_evaluations();
    const Result r = method->solve(problem, budget, rng);
    benchmark::DoNotOptimize(r.params.data());
    seconds += now_s(wall) - t0;
    evaluations += static_cast<double>(r.evaluations);
    last = r.evaluations;
  }
  set_pair_counters(state, seconds, evaluations, pairs);
  state.counters["evaluations"] = static_cast<double>(last);
  state.counters["epochs"] = problem.num_epochs();
}
void BM_PaperGaDefaultRun(benchmark::State& state) { bench::guarded(paper_ga_default_run)(state); }
// One thread: the main thread's CPU time (robust on a loaded machine). Two threads: wall time.
BENCHMARK(BM_PaperGaDefaultRun)
    ->ArgNames({"threads", "polish"})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PaperGaDefaultRun)
    ->ArgNames({"threads", "polish"})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One evaluation of `evaluate` (a PaperObjective member) per iteration, at a new point each time.
void time_objective(benchmark::State& state, double (PaperObjective::*evaluate)(const double*) const) {
  const Problem& problem = bench_problem();
  const PaperObjective objective(problem);
  const double pairs = point_pairs(problem);
  std::vector<double> x = {110.0, 0.41, 0.09, -220.0, -0.61, 0.21};
  double evaluations = 0.0;
  const double t0 = now_s(false);
  for (auto _ : state) {
    x[0] += 1e-9;  // a new point each time
    benchmark::DoNotOptimize((objective.*evaluate)(x.data()));
    evaluations += 1.0;
  }
  set_pair_counters(state, now_s(false) - t0, evaluations, pairs);
}

void BM_MeanDistance(benchmark::State& state) { time_objective(state, &PaperObjective::mean_distance); }
BENCHMARK(BM_MeanDistance)->Unit(benchmark::kMicrosecond);

void BM_MeanDistanceDirect(benchmark::State& state) {
  time_objective(state, &PaperObjective::mean_distance_direct);
}
BENCHMARK(BM_MeanDistanceDirect)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace regbench

BENCHMARK_MAIN();
