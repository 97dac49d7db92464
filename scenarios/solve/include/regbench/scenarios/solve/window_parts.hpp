#pragma once
// A windowed solve in parts: separate processes (a Slurm job array) each solve one block of the
// windows, `regbench solve --window W --window-shard K/N`, and write a part file; a last solve of the
// same data and request, given every part (`--window-part FILE`…), takes the windows from them
// instead of solving them, and writes the RESULT.json a single process would have written (timing
// aside): every path hands the same window records to WindowedSolve::combine (windowed.hpp).
//
// A part file (JSON): {"regbench": the build, "window_part": {"shard": "K/N", "request": the
// request's fingerprint, "windows": the records of block K}}. The fingerprint is what the records
// depend on: the methods with their options and labels, seed, evaluation budget, alignment, window
// and overlap, the number of windows, and the data (sensor ids, plot count and an FNV-1a checksum of
// SENSORS.json's content, the plots and their reported velocities). A part whose fingerprint
// differs from the merging solve's is refused naming the first field that differs, as are parts
// that are not the blocks 1…N of one N, each once. The false-alarm rate is not in the fingerprint:
// the tests run at the merge, at its --false-alarm.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regbench/core/sensor.hpp"
#include "regbench/scenarios/io/json_fields.hpp"
#include "regbench/scenarios/solve/windowed.hpp"

namespace regbench::scenarios {

struct WindowPart {
  JsonDocument document;  // .file: the part's path
};

// Reads a part file strictly (InputError naming the file, line and field).
WindowPart read_window_part(const std::string& path);

// What the window records of `solve` depend on (above).
nlohmann::json window_fingerprint(const WindowedSolve& solve, const Dataset& dataset, const SolveRequest& request);

// The part file of block `shard`, its records solved (by request.window_executor, null: here).
nlohmann::json solve_window_part(const WindowedSolve& solve, const Dataset& dataset, const SolveRequest& request,
                                 const WindowShard& shard);

// The records of every window from `parts`, each part checked against this solve (its fingerprint,
// its shard, each record field by field); InputError naming the part's file otherwise.
std::vector<std::string> records_from_parts(const std::vector<WindowPart>& parts, const WindowedSolve& solve,
                                            const Dataset& dataset, const SolveRequest& request);

}  // namespace regbench::scenarios
