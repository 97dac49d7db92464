#pragma once
// The scenario of the window and drift tests (test_windowed, test_drift_tracking): two radars
// 100 km apart, four slow targets between them, 10 s scans, `duration_s` long — every 500 s window
// well determined. As scenario JSON, for the tests to add a bias variation to.
#include <nlohmann/json.hpp>

namespace regbench::test_support {

inline nlohmann::json two_radars_four_targets(const char* name, double duration_s) {
  nlohmann::json j = nlohmann::json::parse(R"({
    "dimension": 2,
    "sensors": [
      {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
       "bias": {"range_m": {"plus_minus": [100, 400]}, "azimuth_deg": {"plus_minus": [0.1, 1.0]}},
       "scan_period_s": 10},
      {"id": "B", "site": [100000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
       "bias": {"range_m": {"plus_minus": [100, 400]}, "azimuth_deg": {"plus_minus": [0.1, 0.9]}},
       "scan_period_s": 10, "scan_phase_s": [0, 10]}
    ],
    "targets": [{"count": 4, "motion": "constant_velocity",
                 "start": {"x_m": [30000, 70000], "y_m": [-90000, -60000]},
                 "heading_deg": [-8, 8], "speed_mps": 40}]
  })");
  j["name"] = name;
  j["duration_s"] = duration_s;
  return j;
}

}  // namespace regbench::test_support
