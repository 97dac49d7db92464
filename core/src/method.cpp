#include "regbench/core/method.hpp"

#include <cmath>

#include "regbench/core/covariance.hpp"
#include "regbench/core/error.hpp"

namespace regbench {

std::vector<double> Method::stated_resolution(const Problem& problem) const {
  std::vector<double> res;
  for (const auto& p : problem.layout().parameters()) {
    switch (p.component) {
      case BiasComponent::kRange: res.push_back(0.05); break;        // m
      case BiasComponent::kAzimuth: res.push_back(5e-5); break;      // °
      case BiasComponent::kElevation: res.push_back(5e-5); break;    // °
      case BiasComponent::kRangeGain: res.push_back(1e-6); break;
      case BiasComponent::kTime: res.push_back(1e-3); break;         // s
    }
  }
  return res;
}

void TraceRecorder::offer(long evaluations, double best_objective,
                          const std::vector<double>& best_params) {
  if (evaluations < next_) return;
  points_.push_back({evaluations, best_objective, best_params});
  while (next_ <= evaluations) {
    static constexpr long kSteps[3] = {1, 2, 5};
    ++step_;
    long decade = 1;
    for (int i = 0; i < step_ / 3; ++i) decade *= 10;
    next_ = kSteps[step_ % 3] * decade;
  }
}

void TraceRecorder::finish(long evaluations, double best_objective,
                           const std::vector<double>& best_params) {
  if (!points_.empty() && points_.back().evaluations == evaluations) {
    points_.back().objective = best_objective;
    points_.back().params = best_params;
    return;
  }
  points_.push_back({evaluations, best_objective, best_params});
}

void require_thread_count(long threads, const std::string& field) {
  if (threads >= 1 && threads <= kMaxThreads) return;
  throw InputError("", 0, field,
                   "must lie in [1, " + std::to_string(kMaxThreads) + "], not " + std::to_string(threads));
}

const char* termination_name(Termination t) {
  switch (t) {
    case Termination::kConverged: return "converged";
    case Termination::kBudget: return "budget";
    case Termination::kStalled: return "stalled";
    case Termination::kRankDeficient: return "rank_deficient";
    case Termination::kFailed: return "failed";
  }
  return "failed";
}

void finalise_result(const Problem& problem, Result& result, long evaluations_at_start,
                     double seconds) {
  bool finite = static_cast<int>(result.params.size()) == problem.num_parameters();
  for (double v : result.params) finite = finite && std::isfinite(v);
  if (!finite) {
    result.termination = Termination::kFailed;
    result.message += result.message.empty() ? "" : "; ";
    result.message += "non-finite or missing parameters";
  } else if (result.covariance && !covariance_usable(*result.covariance)) {  // NaN rows: unknown
    result.covariance.reset();
    result.message += "; covariance not finite, dropped";
  }
  result.biases = problem.layout().to_biases(result.params);
  result.evaluations = problem.evaluations() - evaluations_at_start;
  result.seconds = seconds;
}

}  // namespace regbench
