#pragma once
// The raw-plot bound under the simulated motion (raw_plot_bound.hpp), for Monte Carlo runs: the
// simulation knows each target's trajectory, so the nuisance is exactly its motion's parameters.
//  - A constant-velocity target in a flat frame (2-D or flat 3-D): the CV model (position at the
//    start and velocity), the direct bound of biases + CV parameters.
//  - Anything else (turns, waypoints, and CV in WGS-84, whose constant height above the ellipsoid
//    is curved in the common ENU frame): a cubic B-spline fitted to the true trajectory, its knot
//    spacing halved from the knot rule's until the spline follows the truth to within
//    `follow_fraction` of the smallest range σ of the sensors (checked at the plots' true times and
//    every second of the track), but never denser than one knot per largest mean plot interval of a
//    sensor (the data would not support it); where that floor stops it, the words say so.
// Derivatives at the true biases and the true (or fitted true) trajectory.
#include <string>

#include "regbench/core/raw_plot_bound.hpp"
#include "regbench/scenarios/simulate.hpp"

namespace regbench::scenarios {

struct TruthBoundOptions {
  KnotRule knots;
  double follow_fraction = 0.05;
};

RawPlotBound truth_raw_plot_bound(const Problem& problem, const Simulation& sim,
                                  const TruthBoundOptions& options = {});

}  // namespace regbench::scenarios
