// Shared plumbing of the Ceres methods; see regbench/methods/ceres_common.hpp.
#include "regbench/methods/ceres_common.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/observability.hpp"

namespace regbench::ceres_methods {

LossKind read_loss(OptionReader& options) {
  return options.choice<LossKind>("loss", "none",
                                  {{"none", LossKind::kNone}, {"huber", LossKind::kHuber}, {"cauchy", LossKind::kCauchy}});
}

std::string_view loss_name(LossKind kind) {
  switch (kind) {
    case LossKind::kNone: return "none";
    case LossKind::kHuber: return "huber";
    case LossKind::kCauchy: return "cauchy";
  }
  return "?";
}

ceres::LossFunction* LossFactory::for_weight(double weight) {
  if (kind_ == LossKind::kNone) return nullptr;
  auto it = cache_.find(weight);
  if (it != cache_.end()) return it->second.get();
  const double a = scale_ * std::sqrt(weight);
  std::unique_ptr<ceres::LossFunction> loss;
  if (kind_ == LossKind::kHuber) {
    loss = std::make_unique<ceres::HuberLoss>(a);
  } else {
    loss = std::make_unique<ceres::CauchyLoss>(a);
  }
  ceres::LossFunction* raw = loss.get();
  cache_.emplace(weight, std::move(loss));
  return raw;
}

bool all_plausible(const Eigen::MatrixXd& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      if (!plausible(m(r, c))) return false;
  return true;
}

void EvaluationBudget::PrepareForEvaluation(bool /*evaluate_jacobians*/,
                                            bool /*new_evaluation_point*/) {
  if (problem_.evaluations() < limit_) {
    problem_.count_evaluations(1);
    ++passes_;
    admitted_ = true;
    pass_failed_.store(false);
  } else {
    ++refused_;
    admitted_ = false;
  }
}

bool EvaluationBudget::counted(bool ok) const {
  if (!ok && !pass_failed_.exchange(true)) problem_.checked(std::numeric_limits<double>::quiet_NaN());
  return ok;
}

bool EvaluationBudget::admit_manual() {
  PrepareForEvaluation(true, false);
  return admitted_;
}

ceres::CallbackReturnType EvaluationBudget::operator()(const ceres::IterationSummary& summary) {
  ++iterations_;
  if (on_iteration) on_iteration(summary);
  // The next iteration needs a trial pass and, if accepted, a Jacobian pass.
  if (problem_.evaluations() + 2 > limit_) {
    stopped_ = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  return ceres::SOLVER_CONTINUE;
}

ceres::Solver::Options base_solver_options(int max_iterations, double function_tolerance,
                                           double parameter_tolerance) {
  ceres::Solver::Options so;
  so.minimizer_type = ceres::TRUST_REGION;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = function_tolerance;
  so.parameter_tolerance = parameter_tolerance;
  so.gradient_tolerance = 1e-14;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.update_state_every_iteration = true;
  // Bounds: a projected Levenberg–Marquardt step (ParameterBlock::Plus clamps into the box). The
  // projected line search Ceres adds on bounded problems would cost one more Jacobian pass per
  // iteration and is switched off.
  so.max_num_line_search_step_size_iterations = 0;
  // The problems are nearly linear near the answer: start close to Gauss–Newton, and allow
  // non-monotonic steps, which cross the long valleys of weakly observable directions (3-D common
  // elevation and range) in fewer iterations (3-D, 2,000 epochs: 9 instead of 12 iterations).
  so.initial_trust_region_radius = 1e8;
  so.use_nonmonotonic_steps = true;
  return so;
}

int iterations_for_budget(long evaluations, int max_iterations) {
  if (evaluations <= 1) return 0;
  const long fit = (evaluations - 1) / 2;
  return static_cast<int>(std::min<long>(fit, max_iterations));
}

SolveFrame::SolveFrame(const Problem& problem, const Budget& budget)
    : start(problem.evaluations()), max_evaluations(std::max(0L, budget.max_evaluations)),
      limit(start + max_evaluations), problem_(problem) {
  result.params = start_point(problem.layout());
}

Termination termination_of(const ceres::Solver::Summary& summary, const EvaluationBudget& budget) {
  if (summary.termination_type == ceres::CONVERGENCE) return Termination::kConverged;
  if (budget.stopped_by_budget() || summary.termination_type == ceres::NO_CONVERGENCE ||
      summary.termination_type == ceres::USER_SUCCESS)
    return Termination::kBudget;
  return summary.IsSolutionUsable() ? Termination::kStalled : Termination::kFailed;
}

bool SolveFrame::trivial() {
  if (problem_.num_parameters() == 0) {
    result.termination = Termination::kConverged;
    result.message = "no free bias components: nothing to estimate";
    return true;
  }
  if (max_evaluations < 1) {
    result.termination = Termination::kBudget;
    result.message = "evaluation budget 0: start point returned";
    return true;
  }
  return false;
}

Result SolveFrame::finish(Result& r) const {
  finalise_result(problem_, r, start, clock_.seconds());
  return r;
}

std::vector<double> start_point(const BiasLayout& layout) {
  std::vector<double> x(static_cast<std::size_t>(layout.size()), 0.0);
  const std::vector<double> centre = layout.centre();
  for (int p = 0; p < layout.size(); ++p) {
    const Bounds& b = layout.parameter(p).bounds;
    if (!(b.lower <= 0.0 && 0.0 <= b.upper)) x[static_cast<std::size_t>(p)] = centre[static_cast<std::size_t>(p)];
  }
  return x;
}

bool well_conditioned(const Eigen::MatrixXd& c, double max_condition, double* condition) {
  *condition = std::numeric_limits<double>::infinity();
  if (c.rows() == 0) {
    *condition = 1.0;
    return true;
  }
  if (!c.allFinite()) return false;
  const Eigen::VectorXd d = c.diagonal();
  if ((d.array() <= 0.0).any()) return false;
  const Eigen::VectorXd s = d.cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd scaled = s.asDiagonal() * c * s.asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled, Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) return false;
  const double lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
  if (!(lo > 0.0)) return false;
  *condition = hi / lo;
  return *condition < max_condition;
}

void mark_unknown(Eigen::MatrixXd& c, const std::vector<int>& known) {
  std::vector<bool> is_known(static_cast<std::size_t>(c.rows()), false);
  for (int p : known) is_known[static_cast<std::size_t>(p)] = true;
  for (int p = 0; p < c.rows(); ++p)
    if (!is_known[static_cast<std::size_t>(p)]) {
      c.row(p).setConstant(std::numeric_limits<double>::quiet_NaN());
      c.col(p).setConstant(std::numeric_limits<double>::quiet_NaN());
    }
}

std::string unobservable_words(const Problem& problem, const Biases& at) {
  const Observability obs = analyse_observability(problem, at);
  if (obs.full_rank) return {};
  std::ostringstream os;
  os << "information rank " << obs.rank << " of " << obs.num_parameters;
  if (!obs.unobservable.empty()) {
    os << ", unobservable: ";
    for (std::size_t i = 0; i < obs.unobservable.size(); ++i)
      os << (i > 0 ? "; " : "") << obs.unobservable[i].words;
  }
  return os.str();
}

std::string on_bounds_words(const BiasLayout& layout, const std::vector<double>& x) {
  std::string s;
  for (int p = 0; p < layout.size(); ++p) {
    const Bounds& b = layout.parameter(p).bounds;
    const double v = x[static_cast<std::size_t>(p)];
    const double tol = 1e-9 * std::max({1.0, std::abs(b.lower), std::abs(b.upper)});
    const char* side = std::abs(v - b.lower) <= tol ? "lower" : std::abs(v - b.upper) <= tol ? "upper" : nullptr;
    if (side == nullptr || b.lower == b.upper) continue;
    s += (s.empty() ? "on bounds: " : ", ") + layout.parameter(p).name + " (" + side + ")";
  }
  return s;
}

std::string summary_words(const ceres::Solver::Summary& summary, const EvaluationBudget& budget) {
  std::ostringstream os;
  os << summary.iterations.size() << " iterations ("
     << summary.num_successful_steps << " successful), "
     << ceres::TerminationTypeToString(summary.termination_type) << ", " << budget.passes()
     << " evaluations";
  if (budget.stopped_by_budget() || budget.refused() > 0) os << "; stopped by the evaluation budget";
  return os.str();
}

bool SubspaceManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Index P = basis_.rows(), r = basis_.cols();
  Eigen::Map<Eigen::VectorXd>(x_plus_delta, P) =
      Eigen::Map<const Eigen::VectorXd>(x, P) + basis_ * Eigen::Map<const Eigen::VectorXd>(delta, r);
  return true;
}

bool SubspaceManifold::PlusJacobian(const double* /*x*/, double* jacobian) const {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Map<RowMajor>(jacobian, basis_.rows(), basis_.cols()) = basis_;
  return true;
}

bool SubspaceManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const Eigen::Index P = basis_.rows(), r = basis_.cols();
  Eigen::Map<Eigen::VectorXd>(y_minus_x, r) =
      basis_.transpose() * (Eigen::Map<const Eigen::VectorXd>(y, P) - Eigen::Map<const Eigen::VectorXd>(x, P));
  return true;
}

bool SubspaceManifold::MinusJacobian(const double* /*x*/, double* jacobian) const {
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Map<RowMajor>(jacobian, basis_.cols(), basis_.rows()) = basis_.transpose();
  return true;
}

}  // namespace regbench::ceres_methods
