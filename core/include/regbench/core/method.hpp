#pragma once
// The method interface. A method is a small object with its own options (pagmo2's algorithms); it
// receives the model (Problem) and solves it. All methods return biases in the one convention of
// docs/conventions.md §4 (measured = true + bias) and are charged the same budget, counted in objective
// evaluations on the Problem.
#include "regbench/core/eigen_abi.hpp"
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "regbench/core/problem.hpp"

namespace regbench {

struct TargetTrajectory;  // raw_plot_bound.hpp
struct SelectionPasses;   // raw_plot_bound.hpp

// The one random engine of regbench: the same seed gives the same stream on every platform.
using Rng = std::mt19937_64;

struct Budget {
  long max_evaluations = 10000;  // objective evaluations, as counted by Problem::evaluations()
  int threads = 1;               // a method may evaluate in parallel; results must not change
};

// The most threads any interface (CLI, Python, MPI, the library's solve and run) starts: far above
// any core count, and low enough that a slip (threads=10**6) cannot fill the machine's thread table.
inline constexpr int kMaxThreads = 4096;
// Throws InputError naming `field` unless 1 <= threads <= kMaxThreads.
void require_thread_count(long threads, const std::string& field);

// One point of the anytime trace: the best objective so far and its parameters, at log-spaced
// evaluation counts (1, 2, 5, 10, 20, 50, ...). The harness turns params into bias errors.
struct TracePoint {
  long evaluations = 0;
  double objective = 0.0;
  std::vector<double> params;
};

// Why a method stopped: one vocabulary, one meaning for every method (docs/methods.md §2).
//   kConverged     the method's own convergence test held: a step, gradient or objective tolerance
//                  of an iterative solver, a closed form or Gauss-Newton on a full-rank system, a
//                  filter that used every epoch, a population whose spread fell below tolerance.
//   kBudget        it stopped at the evaluation budget, or at its own iteration or generation limit,
//                  before a convergence test held (the normal end of a fixed-length search).
//   kStalled       it stopped with budget left and no convergence test met: no step could be
//                  taken, a line search failed, data it needed was skipped.
//   kRankDeficient the information about the biases is singular (the problem's or the method's own
//                  system): the numbers hold on the observable subspace only, the unobservable part
//                  sits at the method's stated point.
//   kFailed        no usable answer: it threw, or produced non-finite numbers.
// A result is `ok` exactly when it is not kFailed; ok results have finite parameters.
enum class Termination : int { kConverged = 0, kBudget, kStalled, kRankDeficient, kFailed };
// "converged", "budget", "stalled", "rank_deficient", "failed".
const char* termination_name(Termination t);
inline bool is_ok(Termination t) { return t != Termination::kFailed; }

struct Result {
  std::vector<double> params;  // layout order, interface units
  Biases biases;               // the same, per sensor (fixed components zero)
  std::optional<Eigen::MatrixXd> covariance;  // of params, where the method gives one
  double objective = std::numeric_limits<double>::quiet_NaN();  // in the method's own objective
  long evaluations = 0;
  double seconds = 0.0;
  Termination termination = Termination::kFailed;  // set by every method
  std::string message;
  std::vector<TracePoint> trace;
  // The nuisance a method estimated beside the biases, where it has one: every target's trajectory
  // at the answer (ml-track). The raw-plot bound's model selection at that answer starts from it.
  std::shared_ptr<const std::vector<TargetTrajectory>> trajectories;
  // J_b, the raw-plot information of the free biases at `biases` under `trajectories`, where the
  // method computed it (raw_plot_bound.hpp): a bound whose selection keeps those trajectories
  // takes it instead of another pass over the plots.
  std::shared_ptr<const Eigen::MatrixXd> information;
  // The passes of the method's last model selection (raw_plot_bound.hpp), which the bound's
  // selection at the same answer takes instead of passing over the plots again.
  std::shared_ptr<const SelectionPasses> selection_passes;
};

class Method {
 public:
  virtual ~Method() = default;
  virtual std::string name() const = 0;
  // Solves the problem. Implementations must stay within budget.max_evaluations (counted on the
  // problem), keep params within the layout's bounds, and be deterministic in (problem, rng state)
  // whatever budget.threads is.
  virtual Result solve(const Problem& problem, const Budget& budget, Rng& rng) = 0;
  // Refuses, with an InputError naming the option, what the method cannot honour on this problem
  // and budget, before any work: scenarios::run_method calls it before solve, and a Monte Carlo
  // run on its first trial before it writes anything. The default accepts everything.
  virtual void check(const Problem& /*problem*/, const Budget& /*budget*/) const {}
  // How close to the truth this method promises to land on a noise-free, well-posed problem, per
  // parameter (interface units). Exact solvers keep the default; the GA states its encoding step.
  virtual std::vector<double> stated_resolution(const Problem& problem) const;
};

// Records the anytime trace at log-spaced evaluation counts.
class TraceRecorder {
 public:
  // Offers the best-so-far after `evaluations` evaluations; recorded when a checkpoint was passed.
  void offer(long evaluations, double best_objective, const std::vector<double>& best_params);
  // Records the final point unconditionally (if it is not the last one already).
  void finish(long evaluations, double best_objective, const std::vector<double>& best_params);
  std::vector<TracePoint> take() { return std::move(points_); }

 private:
  long next_ = 1;
  int step_ = 0;  // 1, 2, 5 × 10^k
  std::vector<TracePoint> points_;
};

// Fills biases from params, copies wall time and evaluations: the bookkeeping every method repeats.
// A result whose parameters or covariance are not finite becomes kFailed (the message says why).
void finalise_result(const Problem& problem, Result& result, long evaluations_at_start,
                     double seconds);

}  // namespace regbench
