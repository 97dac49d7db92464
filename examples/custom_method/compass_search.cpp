// A method of one's own, registered from a project outside regbench: compass search (Torczon's
// pattern search in its simplest form) on the paper's objective D̄(b), the mean distance between
// the corrected points of every sensor pair (core objectives.hpp, PaperObjective).
//
// From the centre of the search box, each parameter in turn is moved by ±step; a move that lowers
// D̄ is kept, and when a full sweep keeps none, every step halves. It stops when the steps are below
// `tolerance` of their box's half-width (converged) or when the budget is spent (budget). Steps
// start at a quarter of each half-width. Deterministic: no randomness is used, so rng is unused.
#include <cmath>
#include <memory>
#include <vector>

#include "regbench/core/method.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/registry.hpp"

namespace example {

using namespace regbench;

class CompassSearch final : public Method {
 public:
  explicit CompassSearch(double tolerance) : tolerance_(tolerance) {}
  std::string name() const override { return "compass-search"; }

  Result solve(const Problem& problem, const Budget& budget, Rng& /*rng*/) override {
    const long start = problem.evaluations();
    const PaperObjective objective(problem);
    const std::vector<double> lo = problem.layout().lower(), hi = problem.layout().upper();
    Result result;
    result.params = problem.layout().centre();
    std::vector<double> step(lo.size()), floor(lo.size());
    for (std::size_t k = 0; k < lo.size(); ++k) {
      step[k] = 0.25 * (hi[k] - lo[k]);
      floor[k] = tolerance_ * 0.5 * (hi[k] - lo[k]);
    }
    auto spent = [&] { return problem.evaluations() - start >= budget.max_evaluations; };
    double best = objective.mean_distance(result.params);
    TraceRecorder trace;
    trace.offer(problem.evaluations() - start, best, result.params);
    result.termination = Termination::kBudget;
    while (!spent()) {
      bool moved = false;
      for (std::size_t k = 0; k < step.size() && !spent(); ++k)
        for (const double sign : {+1.0, -1.0}) {
          if (spent()) break;
          std::vector<double> trial = result.params;
          trial[k] = std::fmin(hi[k], std::fmax(lo[k], trial[k] + sign * step[k]));
          const double value = objective.mean_distance(trial);
          if (value < best) {
            best = value;
            result.params = trial;
            moved = true;
            trace.offer(problem.evaluations() - start, best, result.params);
            break;
          }
        }
      if (moved) continue;
      bool above_floor = false;
      for (std::size_t k = 0; k < step.size(); ++k) {
        step[k] *= 0.5;
        above_floor = above_floor || step[k] > floor[k];
      }
      if (!above_floor) {
        result.termination = Termination::kConverged;
        break;
      }
    }
    trace.finish(problem.evaluations() - start, best, result.params);
    result.objective = best;
    result.trace = trace.take();
    result.message = "compass search on the paper's mean distance";
    finalise_result(problem, result, start, /*seconds=*/0.0);
    return result;
  }

 private:
  double tolerance_;
};

}  // namespace example

REGBENCH_REGISTER_METHOD(regbench::MethodInfo{
    "compass-search", "Compass (pattern) search on the paper's mean distance; an example of a method outside regbench",
    "tolerance (1e-6): stop when every step is below this fraction of its half-width",
    [](const nlohmann::json& json) {
      regbench::OptionReader r("compass-search", json);
      const double tolerance = r.number("tolerance", 1e-6, 1e-12, 0.5);
      r.finish();
      return std::make_unique<example::CompassSearch>(tolerance);
    }});
