// ceres-ml: maximum-likelihood-type bias registration with the target position of every aligned
// epoch as a nuisance parameter (Zhou, Leung & Blanchette 1997; Okello & Ristic 2003), solved with
// Ceres as a bundle adjustment. It is a pseudo-likelihood: the aligned epochs are interpolated
// (cubic splines of each sensor's plots at the other sensors' nodes), so they reuse and correlate
// the raw plots, and its likelihood is exact only when every sensor measures at the same epochs
// (docs/bounds.md §2). Its curvature (the stated covariance) ignores that correlation; on asynchronous
// scans the spread over trials can exceed it somewhat. The ML on the raw plots is `ml-track`.
//
// Model (docs/models.md §7, core MlResiduals): for every epoch k and every sensor i present at k, the
// whitened residual r_ik = √w_k · ((z_ik − b_i) − h_i(x_k)) / σ_i (range, azimuth wrapped, and in
// 3-D elevation), w_k = 1/num_present the core's information weight (every raw plot counted once).
// A free clock offset b_t moves the target, not the samples (clock_residual: z_ik ⊖ h_i(x_k −
// b_t·v_k), v_k from a local cubic fit; option `clock: spline` keeps MlResiduals' spline
// re-evaluation at τ + b_t, whose σ comes from the noise's slope — see clock_residual).
// The objective is Σ_k Σ_i ρ(‖r_ik‖²) over the biases and every epoch's target x_k. Two forms
// minimise it (option `form`); both have the same minimum, estimate and covariance:
//  - `projected` (default; variable projection): Ceres sees the five-component bias blocks only.
//    Inside the cost every target is moved to its conditional optimum x̂_k(b) by Gauss–Newton
//    (warm-started from the last evaluation), and each chunk of 2,048 epochs gives Ceres one
//    residual block whose Jacobian and residual reproduce the chunk's Schur-complemented normal
//    equations (ProjectedChunk, ceres_ml_blocks.hpp). Memory: D numbers per epoch besides the Problem.
//  - `joint`: a bundle adjustment, one residual block per (epoch, sensor present) (MlBlockCost:
//    forward-mode Jets; the blocks held in one deque, not owned by Ceres one by one) on the
//    epoch's target block (2 or 3 numbers) and the sensor's bias block; the targets eliminated
//    first (ordering: targets group 0, biases group 1) by a Schur-type linear solver (DENSE_SCHUR
//    by default). Ceres's per-block structures make it several times the projected form's memory
//    per plot.
// In both, components the layout fixes are held at zero by a ceres::SubsetManifold, a sensor
// without free components (a reference) is a constant block, and the free components carry the
// layout's bounds.
//
// Start: biases at zero (no registration; clamped into the bounds where zero lies outside), every
// target at the mean of the sensors' corrected points at that epoch (Problem::fused_point).
//
// Result: params in layout order; objective = Σ ρ(‖r‖²) at the answer (×1, not ×½; the plain sum
// of squares without a robust loss); the covariance of the biases in layout order. The residuals are
// whitened by the true σ, so (JᵀJ)⁻¹ is the covariance without any rescaling — at the optimum of a
// well-posed problem it is the CRLB evaluated at the estimate. Two ways, both by ceres::Covariance:
//  - `covariance: schur` (default): one Jacobian pass, the targets marginalised per epoch (the
//    Schur complement S = Σ_k S_k: the projected form's normal matrix, the one DENSE_SCHUR forms in
//    the joint form), and ceres::Covariance DENSE_SVD on a reduced problem whose one residual block
//    carries that bias information. S⁻¹ is the bias block of the joint problem's covariance.
//  - `covariance: full` (form joint only): ceres::Covariance SPARSE_QR (SuiteSparseQR,
//    rank-revealing) on the joint problem, targets included. Exact but slow.
// A sensor with free components but no plots in the aligned window has no information: its rows
// and columns of the covariance are NaN (unknown; core/covariance.hpp), the others' are stated.
// When the information is rank deficient (e.g. co-located radars: the common range offset and the
// common rotation are unobservable) ceres::Covariance refuses it or the Jacobi-scaled covariance has
// condition > 1e12; then no covariance is returned and the message names the unobservable
// directions (core observability analysis).
//
// Evaluations: every Ceres residual pass (with or without Jacobians; the covariance's Jacobian
// pass too; in the projected form the inner Gauss–Newton steps are part of the pass, and the
// velocity refit's pass that moves the targets to the first answer) is counted once on the Problem; see ceres_common.hpp for how the budget is enforced.
// Ceres runs on one thread whatever Budget::threads says (bit-identical results).
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/option_help.hpp"
#include "regbench/core/measurement_model.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/methods/ceres_common.hpp"
#include "ceres_ml_blocks.hpp"

namespace regbench {
namespace {

using ceres_methods::EvaluationBudget;
using ceres_methods::LossFactory;
using ceres_methods::LossKind;
using namespace ceres_ml_blocks;

// The slope at t = 0 of a least-squares polynomial in t of degree min(3, points − 1) through
// (t_j, x_j) (D numbers each), written into v; false when no slope is determined (fewer than two
// distinct times). A cubic, because a straight line through a turning target's track is biased:
// its slope over ±h shrinks by about (ωh)²/10 in the middle of a track and takes the curvature
// in at its ends, and b_t·v then carries that shrinkage into the clock offset; a cubic leaves a
// relative error of order (ωh)⁴ and none from the curvature.
bool local_slope(const std::vector<double>& t, const std::vector<Vec3>& x, int D, double scale, double* v) {
  const int n = static_cast<int>(t.size());
  for (int degree = std::min(3, n - 1); degree >= 1; --degree) {
    const int q = degree + 1;
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    Eigen::Matrix<double, 4, 3> rhs = Eigen::Matrix<double, 4, 3>::Zero();
    for (int j = 0; j < n; ++j) {
      const double u = t[j] / scale;  // scaled so that M stays well conditioned
      const Eigen::Vector4d row(1.0, u, u * u, u * u * u);
      M.topLeftCorner(q, q).noalias() += row.head(q) * row.head(q).transpose();
      rhs.topRows(q).noalias() += row.head(q) * x[j].transpose();
    }
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(M.topLeftCorner(q, q));
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-9 * ldlt.vectorD().maxCoeff()))
      continue;
    const Eigen::MatrixXd c = ldlt.solve(Eigen::MatrixXd(rhs.topRows(q)));
    for (int d = 0; d < D; ++d) v[d] = c(1, d) / scale;
    return true;
  }
  return false;
}

// Per epoch (D numbers each, into v) the target velocity: the slope at the epoch of a local cubic
// least-squares fit (local_slope) to `points` (D numbers per epoch: the fused points at the start,
// the fitted targets afterwards) of the epochs of the same window within ±half_window_s. The fit
// averages the plots' noise out of the velocity; zero where fewer than two distinct times fall in
// the span.
void epoch_velocities(const Problem& problem, const std::vector<double>& points, int D,
                      double half_window_s, std::vector<double>& v) {
  const AlignedData& a = problem.aligned();
  v.assign(static_cast<std::size_t>(problem.num_epochs()) * D, 0.0);
  std::vector<double> t;
  std::vector<Vec3> x;
  for (const TargetWindow& w : a.windows) {
    const int first = w.first_epoch, last = w.first_epoch + w.num_epochs;
    int lo = first, hi = first;
    for (int k = first; k < last; ++k) {
      while (a.time_s[lo] < a.time_s[k] - half_window_s) ++lo;
      while (hi < last && a.time_s[hi] <= a.time_s[k] + half_window_s) ++hi;
      t.clear();
      x.clear();
      for (int j = lo; j < hi; ++j) {
        t.push_back(a.time_s[j] - a.time_s[k]);
        Vec3 p = Vec3::Zero();
        for (int c = 0; c < D; ++c) p[c] = points[static_cast<std::size_t>(j) * D + c];
        x.push_back(p);
      }
      local_slope(t, x, D, half_window_s, v.data() + static_cast<std::size_t>(k) * D);
    }
  }
}

// r = L (b − b̂) over the stacked five-component bias blocks: a quadratic with information LᵀL.
class InformationCost final : public ceres::CostFunction {
 public:
  InformationCost(Eigen::MatrixXd L, const std::vector<std::array<double, kNumBiasComponents>>& at)
      : L_(std::move(L)), at_(at) {
    set_num_residuals(static_cast<int>(L_.rows()));
    for (std::size_t u = 0; u < at_.size(); ++u) mutable_parameter_block_sizes()->push_back(kNumBiasComponents);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int rows = static_cast<int>(L_.rows());
    Eigen::VectorXd delta(rows);
    for (std::size_t u = 0; u < at_.size(); ++u)
      for (int c = 0; c < kNumBiasComponents; ++c)
        delta[static_cast<int>(u) * kNumBiasComponents + c] = parameters[u][c] - at_[u][c];
    Eigen::Map<Eigen::VectorXd>(residuals, rows) = L_ * delta;
    if (jacobians != nullptr)
      for (std::size_t u = 0; u < at_.size(); ++u) {
        if (jacobians[u] == nullptr) continue;
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, kNumBiasComponents, Eigen::RowMajor>>(jacobians[u], rows, kNumBiasComponents) =
            L_.middleCols(static_cast<int>(u) * kNumBiasComponents, kNumBiasComponents);
      }
    return true;
  }

 private:
  Eigen::MatrixXd L_;
  std::vector<std::array<double, kNumBiasComponents>> at_;
};

enum class CovarianceMethod { kNone, kSchur, kFull };

struct MlOptions {
  // true: the projected form (Ceres sees the bias blocks only); false: the joint bundle adjustment
  // (a target block per epoch), kept to compare and for `covariance: full`.
  bool projected = true;
  LossKind loss = LossKind::kNone;
  double loss_scale = 3.0;  // in units of the whitened residual block norm (σ)
  int max_iterations = 50;
  ceres::LinearSolverType linear_solver = ceres::DENSE_SCHUR;
  CovarianceMethod covariance = CovarianceMethod::kSchur;
  double function_tolerance = 1e-8;
  double parameter_tolerance = 1e-10;
  double max_condition = 1e12;  // Jacobi-scaled covariance condition above which it is refused
  // Free clock offsets: true → clock_residual (stored samples, target moved by b_t·v); false →
  // MlResiduals (the sensor's spline re-evaluated at τ + b_t; kept to compare).
  bool clock_by_velocity = true;
  double velocity_half_window_s = 30.0;  // half-span of the local cubic fit of epoch_velocities
};

using BiasBlock = std::array<double, kNumBiasComponents>;

// The Ceres problem of one solve: its parameter blocks (biases per sensor; in the joint form a
// target position per epoch, in the projected form the targets are the cost's warm starts), its
// residual blocks (joint: one per epoch and sensor present, in epoch order; projected: one per
// chunk of epochs), which sensors' blocks are used, and the components each holds fixed.
template <int D>
struct MlModel {
  std::vector<BiasBlock> bias;
  std::vector<double> targets;  // epoch k at [D k, D k + D)
  std::vector<double> velocity;  // epoch k at [D k, D k + D); empty without the clock model
  std::deque<MlBlockCost<D>> costs;       // the joint form's residual blocks
  std::deque<ProjectedChunk<D>> chunks;   // the projected form's
  std::vector<int> blocks;                // projected: the sensors whose bias blocks the chunks take
  std::vector<int> slot;                  // projected: sensor → index in blocks (−1: none)
  std::vector<char> free_columns;         // projected: 1 per free component of the stacked blocks
  ChunkSystem scratch;                    // projected: shared by the chunks
  std::vector<bool> used;
  std::vector<std::vector<int>> fixed_of;

  double* target(int k) { return targets.data() + static_cast<std::size_t>(k) * D; }
  std::vector<const double*> block_values() const {
    std::vector<const double*> v;
    for (int i : blocks) v.push_back(bias[i].data());
    return v;
  }
  std::vector<double> params(const BiasLayout& layout) const {
    std::vector<double> x(static_cast<std::size_t>(layout.size()));
    for (int p = 0; p < layout.size(); ++p) {
      const auto& par = layout.parameter(p);
      x[static_cast<std::size_t>(p)] = bias[par.sensor][static_cast<int>(par.component)];
    }
    return x;
  }
};

class CeresMl final : public Method {
 public:
  explicit CeresMl(MlOptions options) : options_(options) {}
  std::string name() const override { return "ceres-ml"; }

  Result solve(const Problem& problem, const Budget& budget, Rng& /*rng*/) override {
    return problem.dimension() == 3 ? solve_in<3>(problem, budget) : solve_in<2>(problem, budget);
  }

 private:
  template <int D>
  Result solve_in(const Problem& problem, const Budget& budget) const {
    ceres_methods::SolveFrame frame(problem, budget);
    if (frame.trivial()) return frame.finish(frame.result);
    const long start = frame.start, max_evals = frame.max_evaluations, limit = frame.limit;
    Result& result = frame.result;
    const BiasLayout& layout = problem.layout();

    // One pass is held back for the covariance's Jacobian when there is room for it.
    const long reserve = options_.covariance != CovarianceMethod::kNone && max_evals >= 4 ? 1 : 0;
    EvaluationBudget counter(problem, limit - reserve);
    LossFactory losses(options_.loss, options_.loss_scale);
    const MlResiduals ml(problem);

    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // model.costs owns them
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // `losses` owns them
    po.manifold_ownership = ceres::TAKE_OWNERSHIP;
    po.disable_all_safety_checks = true;  // the blocks are built here, distinct by construction
    po.evaluation_callback = &counter;
    ceres::Problem cp(po);
    MlModel<D> model;
    const auto ordering = build_model(problem, result.params, ml, counter, losses, cp, model);

    // The last accepted iterate (biases and targets), and the anytime trace.
    // (The projected form keeps no targets: they follow from the biases.)
    std::vector<double> best_params = result.params;
    std::vector<double> best_targets = options_.projected ? std::vector<double>{} : model.targets;
    std::vector<BiasBlock> best_bias = model.bias;
    double best_cost = std::numeric_limits<double>::quiet_NaN();
    ceres_methods::BestSoFarTrace trace;
    counter.on_iteration = [&](const ceres::IterationSummary& it) {
      best_params = model.params(layout);
      if (!options_.projected) best_targets = model.targets;
      best_bias = model.bias;
      best_cost = 2.0 * it.cost;
      trace.offer_iterate(problem.evaluations() - start, best_cost, best_params);
    };

    ceres::Solver::Options so = solver_options(max_evals - reserve, ordering);
    so.callbacks.push_back(&counter);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &cp, &summary);
    const bool refit = refit_with_fitted_velocities(problem, model, counter, so, cp, summary);

    const bool usable = summary.IsSolutionUsable() && counter.iterations_seen() > 0;
    if (usable) {
      best_params = model.params(layout);
      best_cost = 2.0 * summary.final_cost;
    } else {
      // Put the last accepted iterate back (the blocks may hold a refused trial point).
      model.bias = best_bias;
      if (!options_.projected) model.targets = best_targets;
    }
    best_targets = {};
    result.params = best_params;
    layout.clamp(result.params);
    result.objective = best_cost;
    result.termination = ceres_methods::termination_of(summary, counter);

    std::ostringstream msg;
    describe_solve(msg, summary, counter, refit, usable, layout, result.params);
    if (options_.covariance != CovarianceMethod::kNone) {
      counter.set_limit(limit);
      msg << "; covariance: " << covariance_of(problem, result, model, cp, counter);
    }
    result.message = msg.str();
    const long total = problem.evaluations() - start;
    if (!std::isnan(result.objective)) trace.finish(total, result.objective, result.params);
    result.trace = trace.take();
    return frame.finish(result);
  }

  // LM within `evaluations` passes. Projected: a dense QR of the chunks' (5U + 1)-row blocks over the
  // bias components, and Ceres' own default first radius, not the near-Gauss–Newton 1e8 of
  // base_solver_options: from the unregistered start a full Gauss–Newton step in the biases alone
  // can cross the ridge of a curved, nearly unobservable valley (3-D, common range and elevation)
  // into another local minimum, which the joint form's damping of the targets avoids.
  ceres::Solver::Options solver_options(long evaluations,
                                        const std::shared_ptr<ceres::ParameterBlockOrdering>& ordering) const {
    ceres::Solver::Options so = ceres_methods::base_solver_options(
        ceres_methods::iterations_for_budget(evaluations, options_.max_iterations), options_.function_tolerance,
        options_.parameter_tolerance);
    so.linear_solver_type = options_.projected ? ceres::DENSE_QR : options_.linear_solver;
    if (options_.projected) so.initial_trust_region_radius = 1e4;
    if (ordering) so.linear_solver_ordering = ordering;
    return so;
  }

  // With the clock model, the velocities came from the fused points at the start biases; a second
  // solve from the answer uses the velocities of the fitted targets instead, where the first solve
  // was usable and the budget leaves room (projected: the targets of the answer come from one more
  // counted pass). Returns whether it was made.
  template <int D>
  bool refit_with_fitted_velocities(const Problem& problem, MlModel<D>& model, EvaluationBudget& counter,
                                    ceres::Solver::Options& so, ceres::Problem& cp,
                                    ceres::Solver::Summary& summary) const {
    const bool refit = !model.velocity.empty() && summary.IsSolutionUsable() && counter.iterations_seen() > 0 &&
                       problem.evaluations() + (options_.projected ? 3 : 2) < counter.limit() &&
                       (!options_.projected || project_targets(model, counter));
    if (!refit) return false;
    epoch_velocities(problem, model.targets, D, options_.velocity_half_window_s, model.velocity);
    so.max_num_iterations =
        ceres_methods::iterations_for_budget(counter.limit() - problem.evaluations(), options_.max_iterations);
    ceres::Solve(so, &cp, &summary);
    return true;
  }

  // The result's message before the covariance: the form, the loss, how the solve ended.
  void describe_solve(std::ostringstream& msg, const ceres::Solver::Summary& summary, const EvaluationBudget& counter,
                      bool refit, bool usable, const BiasLayout& layout, const std::vector<double>& params) const {
    msg << "Ceres LM, "
        << (options_.projected ? std::string("projected (targets in closed form per epoch)")
                               : std::string("joint, ") + ceres::LinearSolverTypeToString(options_.linear_solver))
        << ", loss " << ceres_methods::loss_name(options_.loss) << ": "
        << ceres_methods::summary_words(summary, counter) << " (" << summary.message << ")";
    if (refit) msg << " (second solve, velocities of the fitted targets)";
    if (!usable) msg << "; solution not usable (" << summary.message << "), last accepted iterate kept";
    if (const std::string on = ceres_methods::on_bounds_words(layout, params); !on.empty()) msg << "; " << on;
  }

  // Adds the parameter blocks (start: biases at `params`, every target at the fused point of its
  // epoch), one residual block per epoch and sensor present, the bounds and the manifolds of the
  // fixed components; returns the Schur ordering (targets group 0, biases group 1).
  template <int D>
  std::shared_ptr<ceres::ParameterBlockOrdering> build_model(
      const Problem& problem, const std::vector<double>& params, const MlResiduals& ml,
      const EvaluationBudget& counter, LossFactory& losses, ceres::Problem& cp,
      MlModel<D>& model) const {
    const BiasLayout& layout = problem.layout();
    const int n = problem.num_sensors(), m = problem.num_epochs();
    const AlignedData& a = problem.aligned();
    const Biases b0 = layout.to_biases(params);
    model.bias.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) model.bias[i] = b0[i].value;
    model.targets.resize(static_cast<std::size_t>(m) * D);
    for (int k = 0; k < m; ++k) {
      const Vec3 x = problem.fused_point(k, b0);
      for (int c = 0; c < D; ++c) model.target(k)[c] = x[c];
    }
    bool clock_free = false;
    for (int i = 0; i < n; ++i) clock_free |= layout.index_of(i, BiasComponent::kTime) >= 0;
    if (clock_free && options_.clock_by_velocity)
      epoch_velocities(problem, model.targets, D, options_.velocity_half_window_s, model.velocity);
    model.used.assign(static_cast<std::size_t>(n), false);
    for (int k = 0; k < m; ++k)
      for (int i = 0; i < n; ++i) model.used[i] = model.used[i] || a.sensors[i].present[k] != 0.0;
    if (options_.projected) {
      add_chunks(problem, ml, counter, losses, cp, model);
    } else {
      add_joint_blocks(problem, ml, counter, losses, cp, model);
    }
    model.fixed_of.assign(static_cast<std::size_t>(n), {});
    for (int i = 0; i < n; ++i) {
      if (!model.used[i]) continue;
      std::vector<int>& fixed = model.fixed_of[i];
      for (BiasComponent c : kAllBiasComponents) {
        const int p = layout.index_of(i, c);
        const int ci = static_cast<int>(c);
        if (p < 0) {
          fixed.push_back(ci);
          continue;
        }
        const Bounds& bd = layout.parameter(p).bounds;
        if (bd.lower < bd.upper) {
          cp.SetParameterLowerBound(model.bias[i].data(), ci, bd.lower);
          cp.SetParameterUpperBound(model.bias[i].data(), ci, bd.upper);
        }
      }
      if (static_cast<int>(fixed.size()) == kNumBiasComponents) {
        cp.SetParameterBlockConstant(model.bias[i].data());
      } else if (!fixed.empty()) {
        cp.SetManifold(model.bias[i].data(), new ceres::SubsetManifold(kNumBiasComponents, fixed));
      }
    }
    if (options_.projected) return nullptr;
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (int k = 0; k < m; ++k) ordering->AddElementToGroup(model.target(k), 0);
    for (int i = 0; i < n; ++i)
      if (model.used[i]) ordering->AddElementToGroup(model.bias[i].data(), 1);
    return ordering;
  }

  // The joint form: one residual block per epoch and sensor present (target block, bias block).
  template <int D>
  static void add_joint_blocks(const Problem& problem, const MlResiduals& ml, const EvaluationBudget& counter,
                               LossFactory& losses, ceres::Problem& cp, MlModel<D>& model) {
    const AlignedData& a = problem.aligned();
    for (int k = 0; k < problem.num_epochs(); ++k)
      for (int i = 0; i < problem.num_sensors(); ++i) {
        if (a.sensors[i].present[k] == 0.0) continue;
        ceres::LossFunction* loss = losses.for_weight(a.info_weight[k]);
        const double* v = model.velocity.empty() ? nullptr : model.velocity.data() + static_cast<std::size_t>(k) * D;
        model.costs.emplace_back(ml, counter, i, k, loss, v);
        cp.AddResidualBlock(&model.costs.back(), loss, model.target(k), model.bias[i].data());
      }
  }

  // The projected form: one residual block per chunk of kChunkEpochs epochs, on the bias blocks of
  // every sensor with plots in the aligned window.
  static constexpr int kChunkEpochs = 2048;
  template <int D>
  static void add_chunks(const Problem& problem, const MlResiduals& ml, const EvaluationBudget& counter,
                         LossFactory& losses, ceres::Problem& cp, MlModel<D>& model) {
    const int n = problem.num_sensors(), m = problem.num_epochs();
    model.slot.assign(static_cast<std::size_t>(n), -1);
    for (int i = 0; i < n; ++i)
      if (model.used[i]) {
        model.slot[i] = static_cast<int>(model.blocks.size());
        model.blocks.push_back(i);
      }
    std::vector<double*> ptrs;
    for (int i : model.blocks) ptrs.push_back(model.bias[i].data());
    for (int i : model.blocks)
      for (BiasComponent c : kAllBiasComponents)
        model.free_columns.push_back(problem.layout().index_of(i, c) >= 0 ? 1 : 0);
    const double* v = model.velocity.empty() ? nullptr : model.velocity.data();
    for (int k0 = 0; k0 < m; k0 += kChunkEpochs) {
      model.chunks.emplace_back(ml, counter, losses, model.slot, model.free_columns,
                                static_cast<int>(model.blocks.size()), k0, std::min(kChunkEpochs, m - k0),
                                model.targets.data(), v, model.scratch);
      cp.AddResidualBlock(&model.chunks.back(), nullptr, ptrs);
    }
  }

  // Projected form: every target at its conditional optimum for the current biases (one counted
  // pass, made here rather than by Ceres); false when the budget refuses it or an epoch fails.
  template <int D>
  static bool project_targets(MlModel<D>& model, EvaluationBudget& counter) {
    if (!counter.admit_manual()) return false;
    const std::vector<const double*> values = model.block_values();
    for (const ProjectedChunk<D>& c : model.chunks)
      if (!c.system(values.data(), false, model.scratch)) return false;
    return true;
  }

  // Fills result.covariance where it can be had, and returns the words for the message.
  template <int D>
  std::string covariance_of(const Problem& problem, Result& result, MlModel<D>& model,
                            ceres::Problem& cp, EvaluationBudget& counter) const {
    const BiasLayout& layout = problem.layout();
    if (result.termination == Termination::kFailed) return "not computed, the solve failed";
    if (known_parameters(layout, model).empty())
      return "not available, no sensor with free components has plots in the aligned window";
    if (problem.evaluations() >= counter.limit()) return "skipped, evaluation budget spent";
    const bool schur = options_.covariance == CovarianceMethod::kSchur;
    std::string why;
    std::optional<Eigen::MatrixXd> C = schur ? schur_covariance(model, layout, counter, &why)
                                             : full_covariance(cp, model, layout, &why);
    if (C) {
      // A sensor with free components but no plots in the aligned window: nothing is known of its
      // biases (its rows and columns are NaN, "unknown"); the others' covariance stands.
      const std::vector<int> known = known_parameters(layout, model);
      double cond = 0.0;
      if (ceres_methods::well_conditioned(submatrix(*C, known), options_.max_condition, &cond)) {
        std::ostringstream w;
        w << "ceres::Covariance "
          << (schur ? "DENSE_SVD on the Schur-reduced bias information" : "SPARSE_QR on the full problem")
          << " (scaled condition " << cond << ")" << wider_than_bounds_words(layout, *C)
          << unknown_words(problem, model);
        ceres_methods::mark_unknown(*C, known);
        result.covariance = std::move(*C);
        return w.str();
      }
      why = "rank deficient (Jacobi-scaled condition " + std::to_string(cond) + ")";
    }
    std::string words = "not available, " + why;
    if (const std::string un = ceres_methods::unobservable_words(problem, layout.to_biases(result.params));
        !un.empty())
      words += "; " + un;
    return words;
  }

  // The layout indices of the parameters of sensors with plots in the aligned window.
  template <int D>
  static std::vector<int> known_parameters(const BiasLayout& layout, const MlModel<D>& model) {
    std::vector<int> known;
    for (int p = 0; p < layout.size(); ++p)
      if (model.used[layout.parameter(p).sensor]) known.push_back(p);
    return known;
  }
  static Eigen::MatrixXd submatrix(const Eigen::MatrixXd& C, const std::vector<int>& idx) {
    const int n = static_cast<int>(idx.size());
    Eigen::MatrixXd out(n, n);
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) out(a, b) = C(idx[a], idx[b]);
    return out;
  }
  // "; sigma unknown for C (no plots in the aligned window)" for sensors with free components
  // and no plots; empty when there is none.
  template <int D>
  static std::string unknown_words(const Problem& problem, const MlModel<D>& model) {
    std::string ids;
    for (int i = 0; i < problem.num_sensors(); ++i) {
      bool free = false;
      for (BiasComponent c : kAllBiasComponents) free |= problem.layout().index_of(i, c) >= 0;
      if (free && !model.used[i]) ids += (ids.empty() ? "" : ", ") + problem.sensors()[i].id;
    }
    return ids.empty() ? "" : "; sigma unknown for " + ids + " (no plots in the aligned window)";
  }

  // "; σ beyond the search interval: B.time (σ 9.2, half-width 2): not determined by the data"
  // for every free component whose stated σ exceeds half the width of its bounds: there the
  // estimate is the bounds' choice, and σ is the curvature of an objective the bounds cut off.
  static std::string wider_than_bounds_words(const BiasLayout& layout, const Eigen::MatrixXd& C) {
    std::ostringstream w;
    int count = 0;
    for (int p = 0; p < layout.size(); ++p) {
      const auto& par = layout.parameter(p);
      const double half = 0.5 * (par.bounds.upper - par.bounds.lower);
      const double sigma = std::sqrt(C(p, p));
      if (!(sigma > half)) continue;  // (NaN: unknown, said elsewhere)
      w << (count++ == 0 ? "; sigma beyond the search interval: " : ", ") << par.name
        << " (sigma " << sigma << ", half-width " << half << ")";
    }
    if (count > 0) w << ": not determined by the data";
    return w.str();
  }

  // Bias covariance in layout order from ceres::Covariance (SPARSE_QR) on the bias blocks of the
  // full problem (targets included), or nullopt. The cost functions refuse an implausible Jacobian
  // (MlBlockCost), so ceres::Covariance fails instead of factorising one.
  template <int D>
  static std::optional<Eigen::MatrixXd> full_covariance(ceres::Problem& cp, MlModel<D>& model,
                                                        const BiasLayout& layout, std::string* why) {
    std::vector<int> blocks;  // sensors with free components
    for (int i = 0; i < static_cast<int>(model.bias.size()); ++i) {
      if (!model.used[i]) continue;
      bool any = false;
      for (BiasComponent c : kAllBiasComponents) any |= layout.index_of(i, c) >= 0;
      if (any) blocks.push_back(i);
    }
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::SPARSE_QR;
    co.num_threads = 1;
    co.apply_loss_function = true;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (std::size_t u = 0; u < blocks.size(); ++u)
      for (std::size_t v = u; v < blocks.size(); ++v)
        pairs.emplace_back(model.bias[blocks[u]].data(), model.bias[blocks[v]].data());
    if (!cov.Compute(pairs, &cp)) {
      *why = "rank deficient or not finite (ceres::Covariance SPARSE_QR refused the Jacobian)";
      return std::nullopt;
    }
    std::vector<double*> ptrs;
    for (int i : blocks) ptrs.push_back(model.bias[i].data());
    return tangent_blocks(cov, ptrs, blocks, layout, why);
  }

  // The same covariance with the targets marginalised first (what DENSE_SCHUR does): one Jacobian
  // pass over the residual blocks (counted), per epoch the Schur complement
  //     S_k = BᵀB − BᵀA (AᵀA)⁻¹ AᵀB      (A = ∂r/∂x_k, B = ∂r/∂b, rows of the sensors present),
  // S = Σ_k S_k, the information of the biases with the targets as nuisance. A robust loss scales a
  // block's rows by √ρ′(‖r‖²) (IRLS weights). S is then handed to ceres::Covariance as one residual
  // block r = L (b − b̂) with LᵀL = S on copies of the bias blocks (same manifolds): DENSE_SVD refuses
  // a rank-deficient S (reciprocal condition below 1e-14) and returns S⁻¹ on the free components.
  // An S that is not plausible (ceres_common: all_plausible) is refused before any factorisation.
  template <int D>
  static std::optional<Eigen::MatrixXd> schur_covariance(MlModel<D>& model, const BiasLayout& layout,
                                                         EvaluationBudget& counter, std::string* why) {
    constexpr int B5 = kNumBiasComponents;
    std::vector<int> slot(model.bias.size(), -1), sensors;
    for (int i = 0; i < static_cast<int>(model.bias.size()); ++i) {
      if (!model.used[i] || static_cast<int>(model.fixed_of[i].size()) == B5) continue;
      slot[i] = static_cast<int>(sensors.size());
      sensors.push_back(i);
    }
    const int U = static_cast<int>(sensors.size());
    if (!counter.admit_manual()) {
      *why = "evaluation budget spent";
      return std::nullopt;
    }
    std::optional<Eigen::MatrixXd> S =
        model.chunks.empty() && !model.costs.empty() ? schur_information(model, slot, U, why)
                                                     : projected_information(model, sensors, why);
    if (!S) return std::nullopt;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(*S);
    const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(0.0);
    const Eigen::MatrixXd L = lambda.cwiseSqrt().asDiagonal() * eig.eigenvectors().transpose();

    // The reduced problem: copies of the bias blocks, one information residual block.
    std::vector<BiasBlock> copy(static_cast<std::size_t>(U));
    std::vector<double*> blocks;
    for (int u = 0; u < U; ++u) {
      copy[u] = model.bias[sensors[u]];
      blocks.push_back(copy[u].data());
    }
    ceres::Problem reduced;
    reduced.AddResidualBlock(new InformationCost(L, copy), nullptr, blocks);
    for (int u = 0; u < U; ++u)
      if (!model.fixed_of[sensors[u]].empty())
        reduced.SetManifold(blocks[u], new ceres::SubsetManifold(B5, model.fixed_of[sensors[u]]));
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = 0;
    co.min_reciprocal_condition_number = 1e-14;
    co.num_threads = 1;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> pairs;
    for (int u = 0; u < U; ++u)
      for (int v = u; v < U; ++v) pairs.emplace_back(blocks[u], blocks[v]);
    if (!cov.Compute(pairs, &reduced)) {
      *why = "rank deficient (ceres::Covariance DENSE_SVD refused the bias information)";
      return std::nullopt;
    }
    return tangent_blocks(cov, blocks, sensors, layout, why);
  }

  // The same S from the projected form: Σ over chunks of N at the answer (each target at its
  // conditional optimum), restricted to the bias blocks of `sensors` in order.
  template <int D>
  static std::optional<Eigen::MatrixXd> projected_information(MlModel<D>& model, const std::vector<int>& sensors,
                                                              std::string* why) {
    constexpr int B5 = kNumBiasComponents;
    const int p = B5 * static_cast<int>(model.blocks.size());
    Eigen::MatrixXd all = Eigen::MatrixXd::Zero(p, p);
    const std::vector<const double*> values = model.block_values();
    for (const ProjectedChunk<D>& c : model.chunks) {
      if (!c.system(values.data(), true, model.scratch)) {
        *why = "an epoch failed to evaluate (not finite, beyond the plausible range, or a target not determined)";
        return std::nullopt;
      }
      all += model.scratch.N;
    }
    const int U = static_cast<int>(sensors.size());
    Eigen::MatrixXd S(B5 * U, B5 * U);
    for (int u = 0; u < U; ++u)
      for (int v = 0; v < U; ++v)
        S.block(B5 * u, B5 * v, B5, B5) = all.block(B5 * model.slot[sensors[u]], B5 * model.slot[sensors[v]], B5, B5);
    S = 0.5 * (S + S.transpose()).eval();
    if (!ceres_methods::all_plausible(S)) {
      *why = "the bias information is not finite (or beyond the plausible range)";
      return std::nullopt;
    }
    return S;
  }

  // S = Σ_k S_k (see schur_covariance) over the used sensors with free components (slot ≥ 0), in
  // stacked five-component blocks; nullopt when a block fails to evaluate or S is not plausible.
  template <int D>
  static std::optional<Eigen::MatrixXd> schur_information(MlModel<D>& model, const std::vector<int>& slot,
                                                          int U, std::string* why) {
    constexpr int B5 = kNumBiasComponents;
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(B5 * U, B5 * U);
    Eigen::MatrixXd A, Bm;
    double res[D], jx[D * D], jb[D * B5];
    const auto& costs = model.costs;
    std::size_t r = 0;
    while (r < costs.size()) {
      std::size_t e = r;
      while (e < costs.size() && costs[e].epoch() == costs[r].epoch()) ++e;
      const int rows = D * static_cast<int>(e - r);
      A.setZero(rows, D);
      Bm.setZero(rows, B5 * U);
      double* x = model.target(costs[r].epoch());
      for (std::size_t q = r; q < e; ++q) {
        const MlBlockCost<D>& cost = costs[q];
        const double* params[2] = {x, model.bias[cost.sensor()].data()};
        double* jac[2] = {jx, jb};
        if (!cost.Evaluate(params, res, jac)) {
          *why = "a residual block failed to evaluate (not finite, or beyond the plausible range)";
          return std::nullopt;
        }
        double w = 1.0;
        if (cost.loss() != nullptr) {
          double s2 = 0.0, rho[3];
          for (int c = 0; c < D; ++c) s2 += res[c] * res[c];
          cost.loss()->Evaluate(s2, rho);
          w = std::sqrt(std::max(rho[1], 0.0));
        }
        const int row = D * static_cast<int>(q - r);
        for (int i = 0; i < D; ++i) {
          for (int c = 0; c < D; ++c) A(row + i, c) = w * jx[i * D + c];
          if (slot[cost.sensor()] >= 0)
            for (int c = 0; c < B5; ++c) Bm(row + i, B5 * slot[cost.sensor()] + c) = w * jb[i * B5 + c];
        }
      }
      const Eigen::MatrixXd AtB = A.transpose() * Bm;
      const Eigen::LDLT<Eigen::MatrixXd> AtA(A.transpose() * A);
      S.noalias() += Bm.transpose() * Bm;
      S.noalias() -= AtB.transpose() * AtA.solve(AtB);
      r = e;
    }
    S = 0.5 * (S + S.transpose()).eval();
    if (!ceres_methods::all_plausible(S)) {
      *why = "the bias information is not finite (or beyond the plausible range)";
      return std::nullopt;
    }
    return S;
  }

  // Assembles the layout-order covariance from the tangent-space blocks of `blocks` (sensor
  // sensors[u] for blocks[u]). For a SubsetManifold the tangent coordinates are the free components
  // in order, so no lifting to the ambient space is needed.
  static std::optional<Eigen::MatrixXd> tangent_blocks(const ceres::Covariance& cov,
                                                       const std::vector<double*>& blocks,
                                                       const std::vector<int>& sensors,
                                                       const BiasLayout& layout, std::string* why) {
    const int P = layout.size();
    auto free_indices = [&](int i) {
      std::vector<int> idx;
      for (BiasComponent c : kAllBiasComponents)
        if (layout.index_of(i, c) >= 0) idx.push_back(layout.index_of(i, c));
      return idx;
    };
    Eigen::MatrixXd C = Eigen::MatrixXd::Zero(P, P);
    for (std::size_t u = 0; u < blocks.size(); ++u)
      for (std::size_t v = u; v < blocks.size(); ++v) {
        const std::vector<int> fi = free_indices(sensors[u]), fj = free_indices(sensors[v]);
        std::vector<double> block(fi.size() * fj.size());
        if (!cov.GetCovarianceBlockInTangentSpace(blocks[u], blocks[v], block.data())) {
          *why = "ceres::Covariance could not return a block";
          return std::nullopt;
        }
        for (std::size_t a = 0; a < fi.size(); ++a)
          for (std::size_t b = 0; b < fj.size(); ++b) {
            const double val = block[a * fj.size() + b];
            C(fi[a], fj[b]) = val;
            C(fj[b], fi[a]) = val;
          }
      }
    return C;
  }

  MlOptions options_;
};

// The words of the options kept as values.
const std::vector<std::pair<std::string, bool>> kForms = {{"projected", true}, {"joint", false}};
const std::vector<std::pair<std::string, ceres::LinearSolverType>> kLinearSolvers = {
    {"dense_schur", ceres::DENSE_SCHUR}, {"sparse_schur", ceres::SPARSE_SCHUR}, {"iterative_schur", ceres::ITERATIVE_SCHUR}};
const std::vector<std::pair<std::string, CovarianceMethod>> kCovariances = {
    {"schur", CovarianceMethod::kSchur}, {"full", CovarianceMethod::kFull}, {"none", CovarianceMethod::kNone}};
const std::vector<std::pair<std::string, bool>> kClocks = {{"velocity", true}, {"spline", false}};

std::unique_ptr<Method> make_ceres_ml(const nlohmann::json& json) {
  OptionReader r("ceres-ml", json);
  MlOptions o;
  o.projected = r.choice<bool>("form", word_for(kForms, o.projected), kForms);
  if (o.projected && json.contains("linear_solver"))
    throw InputError("ceres-ml: option 'linear_solver': only with form 'joint' (the projected form "
                     "has no target blocks to eliminate)");
  o.loss = ceres_methods::read_loss(r);
  o.loss_scale = r.number("loss_scale", o.loss_scale, 1e-9, 1e9);
  o.max_iterations = static_cast<int>(r.integer("max_iterations", o.max_iterations, 1, 100000));
  o.linear_solver = r.choice("linear_solver", word_for(kLinearSolvers, o.linear_solver), kLinearSolvers);
  o.covariance = r.choice("covariance", word_for(kCovariances, o.covariance), kCovariances);
  if (o.projected && o.covariance == CovarianceMethod::kFull)
    throw InputError("ceres-ml: option 'covariance': 'full' needs form 'joint' (it factorises the "
                     "joint problem's Jacobian)");
  o.function_tolerance = r.number("function_tolerance", o.function_tolerance, 0.0, 1.0);
  o.parameter_tolerance = r.number("parameter_tolerance", o.parameter_tolerance, 0.0, 1.0);
  o.clock_by_velocity = r.choice("clock", word_for(kClocks, o.clock_by_velocity), kClocks);
  o.velocity_half_window_s = r.number("velocity_half_window_s", o.velocity_half_window_s, 1.0, 1e5);
  r.finish();
  return std::make_unique<CeresMl>(o);
}

// The options' help, each default taken from MlOptions.
std::string options_help() {
  const MlOptions d;
  return help_lines({
      option_line("form", word_for(kForms, d.projected),
                  "projected = Ceres sees the bias blocks only, every epoch's target solved in closed form "
                  "(Gauss-Newton) inside the cost (variable projection; D numbers per epoch); joint = a target "
                  "parameter block per epoch and Schur elimination (the same objective and minimum, several "
                  "times the memory per plot)"),
      option_line("loss", std::string(ceres_methods::loss_name(d.loss)),
                  "robust loss on each (epoch, sensor) residual block: none, huber, cauchy"),
      option_line("loss_scale", d.loss_scale, "robust-loss threshold in sigma units of the whitened residual block"),
      option_line("max_iterations", d.max_iterations,
                  "Levenberg-Marquardt iterations at most (also capped by the budget)"),
      option_line("linear_solver", word_for(kLinearSolvers, d.linear_solver),
                  "form joint only: dense_schur, sparse_schur or iterative_schur (targets eliminated)"),
      option_line("covariance", word_for(kCovariances, d.covariance),
                  "bias covariance by ceres::Covariance: schur = DENSE_SVD on the bias information with the "
                  "targets marginalised (fast, one evaluation), full = SPARSE_QR on the whole joint problem "
                  "(form joint only; slow, one evaluation), none"),
      option_line("function_tolerance", d.function_tolerance, "Ceres relative cost-change tolerance"),
      option_line("parameter_tolerance", d.parameter_tolerance, "Ceres relative step tolerance"),
      option_line("clock", word_for(kClocks, d.clock_by_velocity),
                  "model of a free clock offset: velocity = each sensor keeps its stored samples and the target "
                  "moves by b_t times its velocity (local cubic fit, refitted after a first solve); spline = the "
                  "sensor's spline re-evaluated at t + b_t (its sigma comes from the noise's slope between the "
                  "nodes and is too small)"),
      option_line("velocity_half_window_s", d.velocity_half_window_s,
                  "half-span of the local velocity fit (a cubic, so that a turning target's velocity is not "
                  "shrunk), s")});
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "ceres-ml",
    "pseudo-likelihood on aligned (interpolated) epochs (the ML of Zhou/Leung 1997, Okello/Ristic "
    "2003 where all sensors share epochs): per-epoch target positions as nuisance, "
    "sigma-whitened polar residuals, a free clock offset moving the target by b_t times its "
    "velocity, Ceres LM on the biases with every target solved in closed form inside the cost "
    "(variable projection; form joint: target blocks and Schur elimination, bundle-adjustment "
    "structure), bias covariance from ceres::Covariance (the pseudo-likelihood's curvature)",
    options_help(), make_ceres_ml});

}  // namespace regbench
