#pragma once
// Each target's plots as indices into a dataset's plots, in data order: per-target work (a
// trajectory's fit, a target's term of the information, its model selection) touches only its own
// plots. One pass over the plots builds it; a Problem holds one (Problem::plots_by_target), so
// that the passes of a solve share it.
#include <map>
#include <vector>

#include "regbench/core/sensor.hpp"

namespace regbench {

struct PlotsByTarget {
  std::map<int, std::vector<int>> plots;
  const std::vector<int>& of(int target) const;  // empty when the target has no plots
};

PlotsByTarget plots_by_target(const Dataset& data);

}  // namespace regbench
