// ceres-ls: pairwise least-squares bias registration over corrected Cartesian points, solved with
// Ceres: the classical "minimise the disagreement between sensors" formulation, the nonlinear
// counterpart of the linearised LS of Leung, Blanchette & Zhou (1994) and, whitened, of the GLS of
// Dana (1990) (those two are `ls-linear` and `gls`).
//
// Objective (docs/models.md §7, core PairwiseResiduals): Σ_k w_k Σ_{i<j} ‖p_ik − p_jk‖² over the aligned
// epochs, p_ik sensor i's measurement at epoch k corrected by its bias and placed in the common
// frame. Option `whiten` (GLS) whitens the n_k − 1 contrasts of an epoch against its first sensor
// present jointly, r_k = L_k⁻¹ d_k with L_k L_kᵀ their joint covariance from the measurement
// covariances propagated to the common frame (core PairwiseResiduals): the pairs share plots, so
// this, not a pair-by-pair whitening, is the GLS of Dana (1990) for any number of sensors.
// w_k = 1/num_present is the core's information weight: with synchronous sensors every scan appears once per sensor as an epoch, and
// w_k counts each raw plot once. It changes nothing in the estimate when the same sensors are present
// at every epoch, and makes the reported covariance count the data once.
//
// One Ceres residual block per epoch (PairwiseResiduals::evaluate_epoch, analytic Jacobian) on one
// parameter block, the free biases in layout order, with the layout's bounds
// (SetParameterLowerBound/UpperBound; trust-region Levenberg–Marquardt, DENSE_NORMAL_CHOLESKY:
// one small parameter block, so JᵀJ is P × P, where DENSE_QR would copy the whole Jacobian, every
// residual row × P, into a dense matrix and factor that). Robust losses
// (Huber, Cauchy) act on each epoch's block.
//
// Start: zero bias (no registration; the bound's centre where zero lies outside the bounds).
//
// Covariance: ceres::Covariance (DENSE_SVD, which refuses a rank-deficient Jacobian) of the
// parameter block, then the Jacobi-scaled condition check of ceres_common.hpp. Whitened residuals
// are in σ units and (JᵀJ)⁻¹ is used as it is. Unwhitened residuals are in metres and their errors
// far from isotropic (range and cross-range σ differ by the range times the azimuth σ), so the
// covariance is the sandwich H⁻¹ M H⁻¹ of the pairwise least squares: H⁻¹ = (JᵀJ)⁻¹ from Ceres,
// M = Σ_k w_k Gᵀ Cov(d_k) G the score's variance from the sensors' σ (linearised.hpp's
// contrast_sandwich over every pair, each epoch's points counted 1/w_k times as the epochs that
// share its plots do), as ls-linear forms it. With a robust loss the weights are not the sandwich's:
// (JᵀJ)⁻¹ is then scaled by the residual variance s² = Σ ρ(r²) / (Σ_k w_k·dim·(n_k − 1) − P), an
// isotropic approximation, and the message says so.
//
// Rank-deficient problems (co-located radars; the core's observability analysis at the start point
// decides, observable_subspace.hpp). The pairwise objective is not flat along the unobservable
// directions: a common range offset shrinks all corrected points towards a shared site and with it
// every distance, so an unconstrained solve runs to the bounds of the common modes, and Ceres' clamp
// there moves the observable differences as well. So the parameter block gets a SubspaceManifold:
// LM steps only along the observable subspace, the unobservable part stays at the start point's
// (zero bias: the minimum-norm point of the valley), and the answer is moved into the bounds along
// the null directions afterwards. Termination rank_deficient, no covariance, the directions named.
//
// Evaluations: every Ceres residual pass over all epochs counts one (ceres_common.hpp). Ceres runs
// on one thread whatever Budget::threads says.
#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/option_help.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/core/units.hpp"
#include "regbench/methods/ceres_common.hpp"
#include "regbench/methods/linearised.hpp"
#include "regbench/methods/observable_subspace.hpp"

namespace regbench {
namespace {

using ceres_methods::EvaluationBudget;
using ceres_methods::LossFactory;
using ceres_methods::LossKind;

class EpochCost final : public ceres::CostFunction {
 public:
  EpochCost(const PairwiseResiduals& residuals, const EvaluationBudget& budget, int epoch,
            double sqrt_weight)
      : residuals_(residuals), budget_(budget), epoch_(epoch), sqrt_weight_(sqrt_weight) {
    set_num_residuals(residuals.epoch_size(epoch));
    mutable_parameter_block_sizes()->push_back(residuals.num_parameters());
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!budget_.admitted()) return false;
    return budget_.counted(evaluate_admitted(parameters, residuals, jacobians));  // a failed pass counts
  }

  bool evaluate_admitted(double const* const* parameters, double* residuals, double** jacobians) const {
    double* jac = jacobians != nullptr ? jacobians[0] : nullptr;
    residuals_.evaluate_epoch(epoch_, parameters[0], residuals, jac);
    const int rows = num_residuals();
    for (int q = 0; q < rows; ++q) residuals[q] *= sqrt_weight_;
    if (jac != nullptr) {
      const int size = rows * residuals_.num_parameters();
      for (int q = 0; q < size; ++q) jac[q] *= sqrt_weight_;
    }
    // A point whose squares overflow is a failed evaluation, never the input of a covariance.
    return ceres_methods::all_plausible(residuals, rows) &&
           (jac == nullptr || ceres_methods::all_plausible(jac, rows * residuals_.num_parameters()));
  }

 private:
  const PairwiseResiduals& residuals_;
  const EvaluationBudget& budget_;
  int epoch_;
  double sqrt_weight_;
};

struct LsOptions {
  bool whiten = false;
  LossKind loss = LossKind::kNone;
  double loss_scale = 0.0;  // 0: automatic (see auto_loss_scale)
  int max_iterations = 100;
  bool covariance = true;
  double function_tolerance = 1e-12;
  double parameter_tolerance = 1e-12;
  double max_condition = 1e12;
};

// The automatic robust-loss threshold: 3 × the typical root of an epoch block's expected squared
// norm under the noise model. Whitened, each pair difference has unit covariance per coordinate,
// so E‖r‖² = dim · pairs; unwhitened, E Σ_{i<j}‖p_i − p_j‖² = (n − 1) Σ_i tr C_i with
// tr C_i ≈ σ_r² + (ρ σ_θ)² (+ (ρ σ_φ)² in 3-D) at the measured range ρ. The median over epochs.
double auto_loss_scale(const Problem& problem, bool whiten) {
  const AlignedData& a = problem.aligned();
  const int d = problem.dimension();
  std::vector<double> e;
  e.reserve(static_cast<std::size_t>(problem.num_epochs()));
  for (int k = 0; k < problem.num_epochs(); ++k) {
    const int np = a.num_present[k];
    if (whiten) {
      e.push_back(d * 0.5 * np * (np - 1));
      continue;
    }
    double tr = 0.0;
    for (int i = 0; i < problem.num_sensors(); ++i) {
      if (a.sensors[i].present[k] == 0.0) continue;
      const Sensor& s = problem.sensors()[i];
      const double rho = a.sensors[i].range_m[k];
      const double st = rho * deg_to_rad(s.sigma.azimuth_deg);
      tr += s.sigma.range_m * s.sigma.range_m + st * st;
      if (d == 3) {  // a height's σ_h moves the point by about σ_h (elevation: ρ σ_φ)
        const double sp = s.measures_height() ? s.sigma.height_m : rho * deg_to_rad(s.sigma.elevation_deg);
        tr += sp * sp;
      }
    }
    e.push_back((np - 1) * tr);
  }
  if (e.empty()) return 1.0;
  std::nth_element(e.begin(), e.begin() + static_cast<long>(e.size() / 2), e.end());
  return 3.0 * std::sqrt(std::max(e[e.size() / 2], 1e-12));
}

// The sandwich's meat of the unwhitened pairwise least squares at x: Σ_k w_k Gᵀ Cov(d_k) G over
// every pair of every epoch (the file's header).
Eigen::MatrixXd pairwise_score_variance(const Problem& problem, const std::vector<double>& x) {
  const int P = problem.num_parameters();
  const Biases b = problem.layout().to_biases(x);
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(P, P);
  for (int k = 0; k < problem.num_epochs(); ++k) {
    const linearised::EpochSystem sys =
        linearised::epoch_system(problem, k, b, linearised::Contrasts::kAllPairs, true, false);
    if (sys.d.size() > 0) meat.noalias() += sys.weight * linearised::contrast_sandwich(sys);
  }
  return meat;
}

// Covariance of the parameter block by ceres::Covariance (DENSE_SVD), rank-checked on its
// Jacobi-scaled form; unwhitened, the sandwich (or, with a robust loss, scaled by the residual
// variance). Appends what it did to msg.
std::optional<Eigen::MatrixXd> ls_covariance(const Problem& problem, ceres::Problem& cp,
                                             std::vector<double>& x, double cost, const LsOptions& o,
                                             std::ostringstream& msg) {
  const bool whiten = o.whiten;
  const double max_condition = o.max_condition;
  const int P = problem.num_parameters();
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = 0;
  co.num_threads = 1;
  co.apply_loss_function = true;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> pairs = {{x.data(), x.data()}};
  if (!cov.Compute(pairs, &cp)) {
    msg << "; covariance: not available, rank deficient (ceres::Covariance DENSE_SVD refused the "
           "Jacobian)";
    return std::nullopt;
  }
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rm(P, P);
  cov.GetCovarianceBlock(x.data(), x.data(), rm.data());
  Eigen::MatrixXd C = rm;
  C = 0.5 * (C + C.transpose()).eval();
  // The rank check is made on (JᵀJ)⁻¹ itself: a perfect fit (s² = 0) is not rank deficient.
  double cond = 0.0;
  if (!ceres_methods::well_conditioned(C, max_condition, &cond)) {
    msg << "; covariance: not available, rank deficient or not finite (Jacobi-scaled condition "
        << cond << ")";
    return std::nullopt;
  }
  const char* form = "";
  if (!whiten && o.loss == LossKind::kNone) {
    C = (C * pairwise_score_variance(problem, x) * C).eval();
    C = 0.5 * (C + C.transpose()).eval();
    form = ", the sandwich (JᵀJ)⁻¹ M (JᵀJ)⁻¹ with M from the sensors' sigma";
  } else if (!whiten) {
    const AlignedData& a = problem.aligned();
    double dof = -P;
    for (int k = 0; k < problem.num_epochs(); ++k)
      dof += a.info_weight[k] * problem.dimension() * (a.num_present[k] - 1);
    C *= dof > 0.0 ? cost / dof : std::numeric_limits<double>::quiet_NaN();
    form = " × residual variance (isotropic: an approximation; whiten for an honest sigma)";
  }
  msg << "; covariance: ceres::Covariance DENSE_SVD" << form << " (scaled condition " << cond << ")";
  return C;
}

class CeresLs final : public Method {
 public:
  explicit CeresLs(LsOptions options) : options_(options) {}
  std::string name() const override { return "ceres-ls"; }
  Result solve(const Problem& problem, const Budget& budget, Rng& /*rng*/) override;

 private:
  LsOptions options_;
};

// Full rank: the layout's bounds on the block. Rank deficient: the block moves only within the
// observable subspace (no bounds; the answer is moved into them afterwards).
void constrain_block(ceres::Problem& cp, std::vector<double>& x, const BiasLayout& layout,
                     const observable::Subspace& subspace) {
  if (!subspace.full_rank()) {
    cp.SetManifold(x.data(), new ceres_methods::SubspaceManifold(subspace.basis));
    return;
  }
  const std::vector<double> lo = layout.lower(), hi = layout.upper();
  for (int p = 0; p < layout.size(); ++p) {
    const auto q = static_cast<std::size_t>(p);
    if (lo[q] < hi[q]) {
      cp.SetParameterLowerBound(x.data(), p, lo[q]);
      cp.SetParameterUpperBound(x.data(), p, hi[q]);
    }
  }
}

// LM (DENSE_NORMAL_CHOLESKY, see the header comment) within `evaluations` passes.
void solve_within(ceres::Problem& cp, EvaluationBudget& counter, long evaluations, const LsOptions& o,
                  ceres::Solver::Summary& summary) {
  ceres::Solver::Options so = ceres_methods::base_solver_options(
      ceres_methods::iterations_for_budget(evaluations, o.max_iterations), o.function_tolerance,
      o.parameter_tolerance);
  so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  so.callbacks.push_back(&counter);
  ceres::Solve(so, &cp, &summary);
}

// One residual block per epoch with two or more sensors, weighted by its information weight.
void add_epoch_blocks(ceres::Problem& cp, const Problem& problem, const PairwiseResiduals& residuals,
                      EvaluationBudget& counter, LossFactory& losses, std::vector<double>& x) {
  const AlignedData& a = problem.aligned();
  for (int k = 0; k < problem.num_epochs(); ++k) {
    if (residuals.epoch_size(k) == 0) continue;
    const double w = a.info_weight[k];
    cp.AddResidualBlock(new EpochCost(residuals, counter, k, std::sqrt(w)), losses.for_weight(w), x.data());
  }
}

// The result's message: the solver and its options, how it ended, what the rank and the bounds did.
void describe_solve(std::ostringstream& msg, const LsOptions& o, double scale, const ceres::Solver::Summary& summary,
                    const EvaluationBudget& counter, bool usable, const observable::Subspace& subspace,
                    const observable::BoundsMove& moved, const BiasLayout& layout, const std::vector<double>& params) {
  msg << "Ceres LM, DENSE_NORMAL_CHOLESKY, " << (o.whiten ? "whitened (GLS)" : "unwhitened")
      << ", loss " << ceres_methods::loss_name(o.loss);
  if (o.loss != LossKind::kNone) msg << " (scale " << scale << ")";
  msg << ": " << ceres_methods::summary_words(summary, counter);
  if (!usable) msg << "; solution not usable (" << summary.message << "), last accepted iterate kept";
  if (!subspace.full_rank()) {
    // The pairwise objective is not flat where the problem is rank deficient (a common range offset
    // of co-located radars shrinks every point towards the site, and with it every distance): its
    // minimum along those directions is an artefact, so the solve stays in the observable subspace.
    msg << "; the problem is rank " << subspace.rank() << " of " << layout.size()
        << " (unobservable: " << subspace.words
        << "): solved on the observable subspace, the unobservable part held at the start point's "
           "(minimum norm) within the bounds; covariance: not available, the problem is rank deficient";
  }
  if (moved.along_null && !moved.clamped) msg << "; moved along the unobservable directions into the bounds";
  if (moved.clamped) msg << "; clamped into the bounds";
  if (const std::string on = ceres_methods::on_bounds_words(layout, params); !on.empty()) msg << "; " << on;
}

Result CeresLs::solve(const Problem& problem, const Budget& budget, Rng& /*rng*/) {
  ceres_methods::SolveFrame frame(problem, budget);
  if (frame.trivial()) return frame.finish(frame.result);
  const long start = frame.start, max_evals = frame.max_evaluations, limit = frame.limit;
  Result& result = frame.result;
  const BiasLayout& layout = problem.layout();
  const observable::Subspace subspace = observable::of_problem(problem, result.params);
  if (subspace.rank() == 0) {
    result.termination = Termination::kRankDeficient;
    result.message = "nothing observable (" + subspace.words + "): start point returned";
    return frame.finish(result);
  }

  const PairwiseResiduals residuals(problem, PairwiseResiduals::Options{options_.whiten});
  const long reserve = options_.covariance && max_evals >= 4 && subspace.full_rank() ? 1 : 0;
  EvaluationBudget counter(problem, limit - reserve);
  const double scale = options_.loss_scale > 0.0 ? options_.loss_scale
                                                 : auto_loss_scale(problem, options_.whiten);
  LossFactory losses(options_.loss, scale);

  std::vector<double> x = result.params;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.evaluation_callback = &counter;
  ceres::Problem cp(po);
  add_epoch_blocks(cp, problem, residuals, counter, losses, x);
  if (cp.NumResidualBlocks() == 0) {
    result.termination = Termination::kStalled;
    result.message = "no epoch with two sensors: start point returned";
    return frame.finish(result);
  }
  constrain_block(cp, x, layout, subspace);

  std::vector<double> best = x;
  double best_cost = std::numeric_limits<double>::quiet_NaN();
  ceres_methods::BestSoFarTrace trace;
  counter.on_iteration = [&](const ceres::IterationSummary& it) {
    best = x;
    best_cost = 2.0 * it.cost;
    trace.offer_iterate(problem.evaluations() - start, best_cost, best);
  };

  ceres::Solver::Summary summary;
  solve_within(cp, counter, max_evals - reserve, options_, summary);

  const bool usable = summary.IsSolutionUsable() && counter.iterations_seen() > 0;
  if (usable) {
    best = x;
    best_cost = 2.0 * summary.final_cost;
  } else {
    x = best;
  }
  result.params = best;
  const observable::BoundsMove moved = observable::into_bounds(layout, subspace, result.params);
  result.objective = best_cost;
  result.termination = ceres_methods::termination_of(summary, counter);
  if (!subspace.full_rank() && is_ok(result.termination))
    result.termination = Termination::kRankDeficient;

  std::ostringstream msg;
  describe_solve(msg, options_, scale, summary, counter, usable, subspace, moved, layout, result.params);

  if (options_.covariance && subspace.full_rank()) {
    counter.set_limit(limit);  // the pass held back
    if (problem.evaluations() >= limit)
      msg << "; covariance: skipped, evaluation budget spent";
    else
      result.covariance = ls_covariance(problem, cp, x, best_cost, options_, msg);
  }
  result.message = msg.str();
  const long total = problem.evaluations() - start;
  if (!std::isnan(result.objective)) trace.finish(total, result.objective, result.params);
  result.trace = trace.take();
  return frame.finish(result);
}

std::unique_ptr<Method> make_ceres_ls(const nlohmann::json& json) {
  OptionReader r("ceres-ls", json);
  LsOptions o;
  o.whiten = r.boolean("whiten", o.whiten);
  o.loss = ceres_methods::read_loss(r);
  o.loss_scale = r.number("loss_scale", o.loss_scale, 0.0, 1e12);
  o.max_iterations = static_cast<int>(r.integer("max_iterations", o.max_iterations, 1, 100000));
  o.covariance = r.boolean("covariance", o.covariance);
  o.function_tolerance = r.number("function_tolerance", o.function_tolerance, 0.0, 1.0);
  o.parameter_tolerance = r.number("parameter_tolerance", o.parameter_tolerance, 0.0, 1.0);
  r.finish();
  return std::make_unique<CeresLs>(o);
}

// The options' help, each default taken from LsOptions.
std::string options_help() {
  const LsOptions d;
  return help_lines({
      option_line("whiten", d.whiten, "GLS, whiten each pair difference by its propagated measurement covariance"),
      option_line("loss", std::string(ceres_methods::loss_name(d.loss)),
                  "robust loss on each epoch's residual block: none, huber, cauchy"),
      option_line("loss_scale", d.loss_scale,
                  "robust-loss threshold in residual units (m unwhitened, sigma whitened); 0 = auto, 3x the "
                  "median expected block norm under the noise model"),
      option_line("max_iterations", d.max_iterations,
                  "Levenberg-Marquardt iterations at most (also capped by the budget)"),
      option_line("covariance", d.covariance, "compute the covariance with ceres::Covariance (one evaluation)"),
      option_line("function_tolerance", d.function_tolerance, "Ceres relative cost-change tolerance"),
      option_line("parameter_tolerance", d.parameter_tolerance, "Ceres relative step tolerance")});
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "ceres-ls",
    "pairwise least squares over corrected Cartesian points, the nonlinear counterpart of Leung 1994's "
    "LS (and, with whiten=true, of Dana 1990's GLS); Ceres LM within the bounds, covariance from "
    "ceres::Covariance",
    options_help(), make_ceres_ls});

}  // namespace regbench
