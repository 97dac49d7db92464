#pragma once
// Sweeps: a spec's "sweep" expanded into grid points, each a modified spec and a label.
//
//   "sweep": {"parameter": "noise_scale", "values": [0.5, 1, 2]}
//   "sweep": {"grid": [{"parameter": "noise_scale", "values": [0.5, 1]},
//                      {"parameter": "/sensors/*/sigma/range_m", "values": [50, 120]}]}
//
// The grid is the Cartesian product of the axes, the first axis varying slowest; grid point
// indices are 0 … N−1 in that order (they feed derive_seed, so keep them stable).
//
// A parameter is either a convenience scalar
//   noise_scale   multiplies every sensor's sigma (range, azimuth, elevation)
//   bias_scale    multiplies every true-bias magnitude (fixed values and draw ranges; not bounds)
//   baseline      horizontal distance (m) between the first two sensor sites, moved symmetrically
//                 about their midpoint along the line joining them (east when co-located); in
//                 WGS-84 the common origin is pinned first so that targets do not move
//   scans         number of scans: duration_s = scans × scan_period_s of the first sensor
//   targets       number of targets (needs exactly one target group)
// or a JSON-pointer-like path into the spec's canonical JSON (to_json) with '*' matching every
// element of an array, e.g. "/sensors/*/sigma/range_m", "/sensors/1/bias/azimuth_deg",
// "/targets/0/speed_mps". Intermediate keys must exist; the last key may be new. The modified JSON
// is parsed and validated again, so an impossible value is an InputError naming the grid point.
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "regbench/scenarios/experiment/scenario.hpp"

namespace regbench::scenarios {

struct GridPoint {
  int index = 0;
  std::string label;  // "noise_scale=2,baseline=50000"; "" without a sweep
  std::vector<std::pair<std::string, nlohmann::json>> values;  // per axis: parameter, value
  ScenarioSpec spec;  // the spec at this point, with no sweep left
};

// Without a sweep: one grid point (index 0, empty label) holding the spec itself.
std::vector<GridPoint> expand_sweep(const ScenarioSpec& spec);

// Number of grid points (1 without a sweep).
int grid_size(const ScenarioSpec& spec);

bool is_convenience_parameter(std::string_view parameter);

// Applies one parameter value to a spec (the spec is re-validated). `field` names the sweep entry
// in error messages (e.g. "sweep.grid[1].values[2]").
void apply_parameter(ScenarioSpec& spec, const std::string& parameter, const nlohmann::json& value,
                     const std::string& field = "sweep");

// Horizontal distance between the first two sensor sites in the common frame (m).
double baseline_m(const ScenarioSpec& spec);

}  // namespace regbench::scenarios
