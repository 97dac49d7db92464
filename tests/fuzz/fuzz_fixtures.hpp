#pragma once
// Fixed data for the fuzz targets that vary options rather than data: the "crossing" preset (two
// radars, one target, 2-D) simulated once for trial seed 1 and cut to five minutes, so that a
// method run or a window solved on it costs little.
#include <algorithm>

#include "regbench/core/sensor.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace regbench::fuzz {

inline const Dataset& crossing_dataset() {
  static const Dataset d = [] {
    scenarios::ScenarioSpec spec = scenarios::load_preset("crossing");
    spec.duration_s = std::min(spec.duration_s, 300.0);
    return scenarios::simulate(spec, 1).dataset;
  }();
  return d;
}

}  // namespace regbench::fuzz
