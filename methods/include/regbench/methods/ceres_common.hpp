#pragma once
// Shared plumbing of the Ceres methods `ceres-ls` and `ceres-ml` (methods/src/ceres_ls.cpp,
// methods/src/ceres_ml.cpp): robust-loss selection, the evaluation budget, bounds and the start
// point, and the rank check of a covariance.
//
// Evaluation budget. Every full residual pass Ceres makes over the problem — with or without
// Jacobians, at a trial point, in a line search or for ceres::Covariance — passes through one
// ceres::EvaluationCallback, which counts one evaluation on the regbench Problem. A pass that would
// take the count beyond the limit is refused (the cost functions then return false, which Ceres
// treats as a failed step or a failed evaluation), so the counted evaluations never exceed the
// budget. The same object is an IterationCallback that stops the solver while there is still room
// for one more iteration (a trial cost pass plus a Jacobian pass), and it records the last accepted
// iterate, so that a solve ended by a refused pass still returns the last accepted point.
//
// Threads. Ceres sums cost and gradient over residual blocks per thread and the Schur eliminator
// accumulates the reduced system across threads, so results are not bit-identical between thread
// counts; the methods always run Ceres on one thread and ignore Budget::threads.
#include <atomic>
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "regbench/core/registry.hpp"
#include "regbench/core/method.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/methods/stopwatch.hpp"

namespace regbench::ceres_methods {

enum class LossKind { kNone, kHuber, kCauchy };

// Option "loss": "none" (default) | "huber" | "cauchy" (OptionReader::choice).
LossKind read_loss(OptionReader& options);
std::string_view loss_name(LossKind kind);

// Robust losses for residual blocks whose residuals are premultiplied by √w (the epoch's information
// weight). With ρ_a the loss of scale a on the unweighted squared norm s, Huber and Cauchy satisfy
// ρ_{a√w}(w·s) = w·ρ_a(s), so the block gets the loss of scale a·√w: the threshold stays a in
// units of the unweighted residual and the weight multiplies the loss, as it multiplies s without
// a loss. Owns the loss objects (one per distinct weight); give Ceres DO_NOT_TAKE_OWNERSHIP.
class LossFactory {
 public:
  LossFactory(LossKind kind, double scale) : kind_(kind), scale_(scale) {}
  // nullptr (plain squares) when the kind is kNone.
  ceres::LossFunction* for_weight(double weight);
  LossKind kind() const { return kind_; }
  double scale() const { return scale_; }

 private:
  LossKind kind_;
  double scale_;
  std::map<double, std::unique_ptr<ceres::LossFunction>> cache_;
};

// Counts Ceres' residual passes on the Problem and keeps them within [start, limit].
class EvaluationBudget final : public ceres::EvaluationCallback, public ceres::IterationCallback {
 public:
  // limit: the absolute value of problem.evaluations() never to exceed.
  EvaluationBudget(const Problem& problem, long limit) : problem_(problem), limit_(limit) {}

  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override;
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override;

  // Whether the current pass was admitted; cost functions return false when not.
  bool admitted() const { return admitted_; }
  // `ok`, after counting an admitted pass that a cost function could not evaluate (ok false: its
  // residuals or Jacobian not plausible) once as a failed evaluation of the Problem
  // (Problem::checked), so that a method none of whose passes could be evaluated is `failed`
  // (scenarios::run_method) whatever Ceres reports. Thread-safe (cost functions run in parallel).
  bool counted(bool ok) const;
  long passes() const { return passes_; }
  long refused() const { return refused_; }
  bool stopped_by_budget() const { return stopped_; }
  int iterations_seen() const { return iterations_; }
  void set_limit(long limit) { limit_ = limit; }
  // Admits (and counts) one pass that the caller makes itself, outside Ceres' evaluator (e.g. a
  // Jacobian pass for the covariance); false when it would exceed the limit.
  bool admit_manual();
  long limit() const { return limit_; }
  // Called at the end of every iteration with the accepted iterate already in the user's
  // parameter blocks (needs Solver::Options::update_state_every_iteration = true) and its cost.
  std::function<void(const ceres::IterationSummary&)> on_iteration;

 private:
  const Problem& problem_;
  long limit_;
  bool admitted_ = true;
  mutable std::atomic<bool> pass_failed_{false};
  long passes_ = 0;
  long refused_ = 0;
  bool stopped_ = false;
  int iterations_ = 0;
};

// The frame every Ceres method's solve() shares: the clock, the evaluation window
// [start, start + max_evaluations], the start point in `result`, and the two cases that need no
// solver at all (nothing free to estimate; a budget of zero evaluations).
class SolveFrame {
 public:
  SolveFrame(const Problem& problem, const Budget& budget);
  // True, with `result` filled in, when the solver need not run.
  bool trivial();
  // Fills r's biases, evaluations since `start` and wall time, and returns it.
  Result finish(Result& r) const;

  const long start;            // problem.evaluations() on entry
  const long max_evaluations;  // the budget, ≥ 0
  const long limit;            // the evaluation count never to exceed
  Result result;               // params: start_point(layout)

 private:
  const Problem& problem_;
  Stopwatch clock_;
};

// The anytime trace of a Ceres solve, offered every accepted iterate. The trust region's
// non-monotonic steps may raise the cost for a while, so each offer records the best so far.
class BestSoFarTrace : public TraceRecorder {
 public:
  void offer_iterate(long evaluations, double cost, const std::vector<double>& params) {
    if (!(cost >= best_cost_)) {
      best_cost_ = cost;
      best_params_ = params;
    }
    offer(evaluations, best_cost_, best_params_);
  }

 private:
  double best_cost_ = std::numeric_limits<double>::infinity();
  std::vector<double> best_params_;
};

// Finiteness guard of what a covariance is computed from. ceres::Covariance and every dense
// factorisation of JᵀJ square the Jacobian's entries; an entry beyond ~1e154 (a site at 1e155 m,
// a σ of 1e-150) makes JᵀJ infinite and its SVD NaN, and Ceres' SVD then crashes. An entry is
// plausible when finite and of magnitude ≤ kMaxPlausibleEntry: the sum of squares of up to 1e8
// such entries stays finite (1e8 · 1e299 < 1e308). The guard looks at values and, for Jets, at
// every derivative part, so a cost function that returns `all_plausible(r, n)` refuses such a
// point (Ceres treats it as a failed evaluation: the solver shrinks its step, ceres::Covariance
// returns false instead of crashing).
inline constexpr double kMaxPlausibleEntry = 1e149;
inline bool plausible(double v) { return std::abs(v) <= kMaxPlausibleEntry; }  // false for NaN
template <int N>
bool plausible(const ceres::Jet<double, N>& j) {
  if (!plausible(j.a)) return false;
  for (int c = 0; c < N; ++c)
    if (!plausible(j.v[c])) return false;
  return true;
}
template <class T>
bool all_plausible(const T* values, int n) {
  for (int c = 0; c < n; ++c)
    if (!plausible(values[c])) return false;
  return true;
}
// The same test on a matrix handed to a factorisation (an information matrix, a Jacobian).
bool all_plausible(const Eigen::MatrixXd& m);

// Solver options shared by both methods: trust region (Levenberg–Marquardt), one thread, silent.
ceres::Solver::Options base_solver_options(int max_iterations, double function_tolerance,
                                           double parameter_tolerance);

// Iterations that fit a budget of `evaluations` passes: iteration 0 costs one pass (cost and
// Jacobian), every further iteration at most two (a trial cost pass, and a Jacobian pass when the
// step is accepted). Line searches of the bounded trust region may need more; the callback and the
// refusal cover those.
int iterations_for_budget(long evaluations, int max_iterations);

// The start point: zero bias (no registration) for every free component, clamped into the bounds
// (the centre of the bounds where zero lies outside them).
std::vector<double> start_point(const BiasLayout& layout);

// Rank check of a covariance (or any symmetric PSD matrix) on its Jacobi-scaled form
// D^{-1/2} C D^{-1/2}: true when finite, with positive diagonal and condition number below
// `max_condition`. *condition receives the condition number (inf when not positive definite).
bool well_conditioned(const Eigen::MatrixXd& covariance, double max_condition, double* condition);

// NaN in the rows and columns of the parameters not in `known`: a covariance of which only those
// are determined (the others' σ are "unknown", not a number).
void mark_unknown(Eigen::MatrixXd& covariance, const std::vector<int>& known);

// "the common range offset of A and B; the common azimuth offset ... of A and B" from the core's
// observability analysis at `at`, for messages about rank-deficient problems; empty when the
// analysis finds the problem full rank.
std::string unobservable_words(const Problem& problem, const Biases& at);

// "on bounds: A.range (upper), ..." for parameters within 1e-9 (relative) of a bound; empty if none.
std::string on_bounds_words(const BiasLayout& layout, const std::vector<double>& x);

// The termination of a Ceres solve in regbench's vocabulary: CONVERGENCE → converged; stopped by
// the evaluation budget or the iteration limit → budget; a failure with a usable iterate →
// stalled; no usable solution → failed.
Termination termination_of(const ceres::Solver::Summary& summary, const EvaluationBudget& budget);

// A parameter block that moves only within a subspace: x = x_start + B δ (B: ambient × tangent,
// orthonormal columns, e.g. observable::Subspace::basis). Ceres then steps only along the
// observable directions, and the unobservable part of the block stays where it started
// (observable_subspace.hpp). Ceres clamps to bounds component-wise after Plus, which would move the
// observable part, so a block with this manifold gets no bounds: the caller moves the answer into
// them along the null directions afterwards.
class SubspaceManifold final : public ceres::Manifold {
 public:
  explicit SubspaceManifold(Eigen::MatrixXd basis) : basis_(std::move(basis)) {}
  int AmbientSize() const override { return static_cast<int>(basis_.rows()); }
  int TangentSize() const override { return static_cast<int>(basis_.cols()); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;

 private:
  Eigen::MatrixXd basis_;
};

// Writes summary words: "<n> iterations, <termination>, <passes> evaluations".
std::string summary_words(const ceres::Solver::Summary& summary, const EvaluationBudget& budget);

}  // namespace regbench::ceres_methods
