#pragma once
// The objective as a black box, the one adapter through which the NLopt searchers
// (nlopt_global.cpp) and pagmo's (pagmo_methods.cpp) see a problem, so that both families count,
// refuse, penalise and record evaluations the same way (docs/methods.md §7):
//
//  - Objective: "paper" the paper's D̄ (PaperObjective::mean_distance), "ls" the pairwise least
//    squares Σ‖p_i − p_j‖² (PairwiseResiduals::sum_of_squares), "ml" the profile likelihood
//    (MlResiduals::profile_sum_of_squares).
//  - Counting: one evaluation is one call of the objective, counted on the Problem by the objective
//    itself; the adapter reads that count (since `start`, the solve's start), the same figure the
//    result reports, so a searcher's own counting (MLSL's local runs, pagmo's initial population)
//    cannot disagree with it.
//  - Budget: a call once `limit` evaluations are used is refused without evaluating: it counts a
//    refusal and gets the penalty. NLopt's callback then stops the search (forced_stop); pagmo's runs
//    are planned within the budget and carry on.
//  - Bounds: the point is clamped to the layout's bounds before it is evaluated and recorded. The
//    searchers keep to the bounds; the clamp catches roundoff and the hair's width by which pagmo,
//    which refuses equal bounds, widens a parameter whose bounds are equal.
//  - A failed evaluation (a value that is not finite, counted as failed on the Problem by the
//    objective) is penalised: the searcher sees the largest finite double, so that every comparison
//    it makes stays defined, and such a point is the best only while nothing else has been seen.
//  - Best so far: the first point evaluated, then each with a strictly lower value; the anytime
//    trace (when given) is offered the best after every evaluation, at its count since `start`.
//  - No scaling: the searchers see the parameters in their interface units within the layout's own
//    bounds (DIRECT normalises to the unit box internally; CMA-ES's σ₀ and PSO's velocity limit are
//    fractions of the bounds' width).
//
// Threads: value() may run on several threads at once (the objectives count atomically); evaluate()
// and record() on one thread only.
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "regbench/core/method.hpp"
#include "regbench/core/objectives.hpp"

namespace regbench {

class BlackBoxObjective {
 public:
  enum class Kind { kPaper, kLs, kMl };
  static constexpr double kPenalty = std::numeric_limits<double>::max();

  BlackBoxObjective(const Problem& problem, Kind kind, long start, long limit, TraceRecorder* trace)
      : problem_(problem), kind_(kind), start_(start), limit_(limit), trace_(trace) {
    switch (kind) {
      case Kind::kPaper: paper_ = std::make_unique<PaperObjective>(problem); break;
      case Kind::kLs: ls_ = std::make_unique<PairwiseResiduals>(problem); break;
      case Kind::kMl: ml_ = std::make_unique<MlResiduals>(problem); break;
    }
  }

  Kind kind() const { return kind_; }
  long used() const { return problem_.evaluations() - start_; }
  long limit() const { return limit_; }
  void set_limit(long limit) { limit_ = limit; }
  long remaining() const { return limit_ > used() ? limit_ - used() : 0; }
  bool exhausted() const { return used() >= limit_; }

  // A call beyond the budget: counted, not evaluated; returns the penalty.
  double refuse() {
    ++refused_;
    return kPenalty;
  }
  long refused() const { return refused_; }

  // One call from a searcher within the budget: clamped, evaluated, penalised, recorded.
  double evaluate(const double* x) {
    const std::vector<double> y = in_bounds(x);
    const double f = value(y);
    return record(y, f, used());
  }

  // The pieces of evaluate() for a batch evaluated on several threads: in_bounds and value on any
  // thread, then record in batch order with each point's evaluation count, as a serial run would.
  std::vector<double> in_bounds(const double* x) const {
    std::vector<double> y(x, x + problem_.layout().size());
    problem_.layout().clamp(y);
    return y;
  }
  double value(const std::vector<double>& x) const {
    switch (kind_) {
      case Kind::kPaper: return paper_->mean_distance(x.data());
      case Kind::kLs: return ls_->sum_of_squares(x.data());
      case Kind::kMl: return ml_->profile_sum_of_squares(x.data());
    }
    return std::numeric_limits<double>::quiet_NaN();
  }
  double record(const std::vector<double>& x, double f, long count) {
    const double v = std::isfinite(f) ? f : kPenalty;
    if (v < best_) {
      best_ = v;
      best_x_ = x;
    }
    if (trace_) trace_->offer(count, best_, best_x_);
    return v;
  }

  // The best point so far (empty before the first evaluation) and its value (+∞ before it).
  bool has_best() const { return !best_x_.empty(); }
  double best() const { return best_; }
  const std::vector<double>& best_x() const { return best_x_; }

 private:
  const Problem& problem_;
  Kind kind_;
  long start_;
  long limit_;
  TraceRecorder* trace_;
  std::unique_ptr<PaperObjective> paper_;
  std::unique_ptr<PairwiseResiduals> ls_;
  std::unique_ptr<MlResiduals> ml_;
  long refused_ = 0;
  double best_ = std::numeric_limits<double>::infinity();
  std::vector<double> best_x_;
};

}  // namespace regbench
