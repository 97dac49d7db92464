#include "regbench/core/plots_by_target.hpp"

namespace regbench {

PlotsByTarget plots_by_target(const Dataset& data) {
  PlotsByTarget out;
  // Recorded data come grouped by target: the previous plot's entry spares most lookups.
  std::vector<int>* last = nullptr;
  int last_target = 0;
  for (std::size_t j = 0; j < data.plots.size(); ++j) {
    const int target = data.plots[j].target;
    if (!last || target != last_target) {
      last = &out.plots[target];
      last_target = target;
    }
    last->push_back(static_cast<int>(j));
  }
  return out;
}

const std::vector<int>& PlotsByTarget::of(int target) const {
  static const std::vector<int> kNone;
  const auto it = plots.find(target);
  return it == plots.end() ? kNone : it->second;
}

}  // namespace regbench
