// libFuzzer target: SENSORS.json through `regbench solve`'s path with the Ceres ML and the
// augmented-state filter (the methods that factorise an information matrix): read with a fixed
// PLOTS.csv of a crossing track seen by A and B (5 s / 8 s scans), build the Problem, run each
// method through scenarios::run_method with a small budget. Besides the readers' contract
// (accepted or InputError), a method run must end (no signal) and, when it says ok, with finite
// numbers. One sensor goes through solve_recorded, which runs no method on it and must say so.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "fuzz_input.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/solve/solve.hpp"

namespace {

// A at (0, 0), B at (60 km, 0), a target crossing the baseline northwards at 200 m/s; exact
// polar coordinates, no bias, no noise (the fuzzer varies the sensors, not the plots).
std::string crossing_plots() {
  std::ostringstream out;
  out.precision(17);
  out << "sensor,target,time_s,range_m,azimuth_deg,elevation_deg\n";
  const double sites[2] = {0.0, 60000.0}, periods[2] = {5.0, 8.0};
  const char* ids[2] = {"A", "B"};
  for (int s = 0; s < 2; ++s)
    for (double t = 0.0; t <= 200.0; t += periods[s]) {
      const double x = 30000.0 - sites[s], y = -20000.0 + 200.0 * t, z = 3000.0;
      const double ground = std::hypot(x, y);
      double az = std::atan2(x, y) * 180.0 / M_PI;
      if (az < 0) az += 360.0;
      out << ids[s] << ",1," << t << "," << std::hypot(ground, z) << "," << az << ","
          << std::atan2(z, ground) * 180.0 / M_PI << "\n";
    }
  return out.str();
}

void check_run(const regbench::Problem& problem, const char* method) {
  regbench::scenarios::MethodSpec spec;
  spec.name = method;
  const regbench::scenarios::MethodRun run = regbench::scenarios::run_method(problem, spec, 200, 1);
  if (std::getenv("REGBENCH_FUZZ_VERBOSE") != nullptr)
    std::fprintf(stderr, "fuzz: %s: %s\n", method, run.result.message.c_str());
  if (!run.ok) return;
  for (double v : run.result.params)
    if (!std::isfinite(v)) {
      std::fprintf(stderr, "fuzz: %s says ok with a non-finite estimate\n", method);
      std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace regbench;
  static const std::string plots = fuzz::write_scratch("PLOTS.csv", crossing_plots());
  const std::string sensors = fuzz::write_scratch("SENSORS.json", data, size);
  return fuzz::expect_success_or_input_error([&] {
    scenarios::RecordedData rec = scenarios::read_recorded(sensors, plots);
    if (rec.dataset.sensors.size() < 2) {  // solve's degenerate path: a result, no method run
      scenarios::SolveRequest request;
      request.methods = {{"ceres-ml", {}, ""}, {"askf", {}, ""}};
      if (scenarios::solve_recorded(std::move(rec.dataset), request).any_ok) {
        std::fprintf(stderr, "fuzz: a method says ok on one sensor\n");
        std::abort();
      }
      return;
    }
    const Problem problem(std::move(rec.dataset));
    check_run(problem, "ceres-ml");
    check_run(problem, "askf");
  });
}
