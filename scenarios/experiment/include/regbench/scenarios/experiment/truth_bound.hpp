#pragma once
// The raw-plot bound under the simulated motion (raw_plot_bound.hpp), for Monte Carlo runs: the
// simulation knows each target's trajectory, so the nuisance is exactly its motion's parameters.
//  - A constant-velocity target in a flat frame (2-D or flat 3-D): the CV model (position at the
//    start and velocity), linear, the direct bound of biases + CV parameters.
//  - Anything else — a coordinated turn, waypoints, and CV in WGS-84 (a constant height above the
//    ellipsoid is curved in the common ENU frame) — the simulated trajectory's own parameters
//    (TargetTruth: start x, y, altitude, speed, heading, turn rate, climb; or every waypoint's
//    coordinates and the climb, the waypoint times held; a flight's start x, y, low altitude,
//    speed, heading, climb, cruise altitude and descent rate, its departure and path held), ∂x/∂θ
//    and ẋ by central differences of TargetTruth::position. In 2-D altitude and climb do not take
//    part.
// Derivatives at the true biases and the true trajectory.
#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace regbench::scenarios {

RawPlotBound truth_raw_plot_bound(const Problem& problem, const Simulation& sim);

// The function form of one simulated target's trajectory (exposed for the tests).
LocalTrajectory truth_trajectory(const TargetTruth& truth);

}  // namespace regbench::scenarios
