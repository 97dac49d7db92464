#pragma once
// Registration of recorded data: a Dataset (SENSORS.json + PLOTS.csv) → the RESULT.json content.
// One function for every front end (regbench solve, the Python module), so that they agree.
//
// Every method runs on the same time-aligned problem (scenarios::run_method: its own seed derived
// from `seed` and its label, `threads` for its evaluations). The result holds, per method, the
// biases per sensor (convention measured = true + bias), their standard deviations where the
// method gives a covariance, evaluations, seconds, termination and the residual RMS after; once:
// the residual RMS before, the observability and the CRLB sigma per sensor and component,
// evaluated at the first successful method's estimate (at zero biases when every method failed).
// A method's termination says rank_deficient when the raw-plot bound at its own estimate is
// singular: it does not depend on which other methods ran, nor on their order.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "regbench/core/alignment.hpp"
#include "regbench/core/sensor.hpp"
#include "regbench/scenarios/io/recorded.hpp"
#include "regbench/scenarios/solve/method_run.hpp"
#include "regbench/scenarios/solve/window_parts.hpp"
#include "regbench/scenarios/solve/windowed.hpp"

namespace regbench::scenarios {

struct SolveRequest {
  std::vector<MethodSpec> methods;  // each created once beforehand by the caller, for option errors
  long max_evaluations = 10000;
  std::uint64_t seed = 1;
  int threads = 1;
  std::string sensors_file;  // written into the result, and named by errors about the plots
  std::string plots_file;
  std::vector<ImplausibleRow> implausible;  // the reader's warnings, counted in implausible_rows
  AlignmentOptions alignment;  // mode, short-track options and the plots' reported velocities
  std::optional<WindowOptions> windows;  // set: RESULT.json gains "windowed" (windowed.hpp)
  // With windows: solve only block K/N of them and return its part file instead of RESULT.json
  // (window_parts.hpp), or take every window from parts instead of solving them.
  std::optional<WindowShard> window_shard;
  std::vector<WindowPart> window_parts;
  WindowExecutor* window_executor = nullptr;  // who solves the windows (null: in order here)
  double read_seconds = 0.0;   // the caller's reading of the inputs: RESULT.json's seconds.read
};

// True when no requested method reads the aligned epochs: the solve then neither aligns nor
// reports the epoch model's figures.
bool raw_plots_only(const std::vector<MethodSpec>& methods);

// The plots' reported velocities (PLOTS.csv ground_speed_mps, heading_deg) for the short-track
// alignment; empty when the file has no such columns.
std::vector<ReportedVelocity> reported_velocities(const std::vector<PlotKinematics>& kinematics);
// "auto", "spline", "short-track" → the mode; throws InputError naming `field` otherwise.
AlignmentMode parse_alignment_mode(const std::string& word, const std::string& field);
std::string alignment_mode_name(AlignmentMode mode);

struct SolveOutcome {
  nlohmann::json result;  // the RESULT.json content
  bool any_ok = false;    // some method succeeded
};

// Throws InputError (naming request.plots_file) when no problem can be built from the data, or
// (check_window_request, solve_windows) when the windows cannot be. With a window shard the
// result is the part file of that block alone (no whole-span solve).
SolveOutcome solve_recorded(Dataset dataset, const SolveRequest& request);

// The one check of a request's window fields, for every interface: the options, a shard or parts
// only with windows, not both (InputError naming "window_shard" or "window_parts").
void check_window_request(const SolveRequest& request);

}  // namespace regbench::scenarios
