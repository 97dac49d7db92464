// ceres-ml: exact maximum-likelihood bias registration with the target position of every aligned
// epoch as a nuisance parameter (Zhou, Leung & Blanchette 1997; Okello & Ristic 2003), solved with
// Ceres as a bundle adjustment.
//
// Model (DESIGN.md §4, core MlResiduals): for every epoch k and every sensor i present at k, the
// whitened residual r_ik = √w_k · ((z_ik − b_i) − h_i(x_k)) / σ_i (range, azimuth wrapped, and in
// 3-D elevation), w_k = 1/num_present the core's information weight (every raw plot counted once).
// One ceres::AutoDiffCostFunction per (epoch, sensor present) wraps MlResiduals::residual<T>; its
// parameter blocks are the epoch's target position (2 or 3 numbers) and the sensor's five bias
// components (b_r, b_θ, b_φ, g, b_t). Components the layout fixes are held at zero by a
// ceres::SubsetManifold, a sensor without free components (a reference) is a constant block, and
// the free components carry the layout's bounds. The target blocks are eliminated first
// (ordering: targets group 0, biases group 1) by a Schur-type linear solver (DENSE_SCHUR by
// default), so a Levenberg–Marquardt iteration costs O(epochs) plus a tiny reduced system.
//
// Start: biases at zero (no registration; clamped into the bounds where zero lies outside), every
// target at the mean of the sensors' corrected points at that epoch (Problem::fused_point).
//
// Result: params in layout order; objective = Σ ρ(‖r‖²) at the answer (×1, not ×½; the plain sum
// of squares without a robust loss); the covariance of the biases in layout order. The residuals are
// whitened by the true σ, so (JᵀJ)⁻¹ is the covariance without any rescaling — at the optimum of a
// well-posed problem it is the CRLB evaluated at the estimate. Two ways, both by ceres::Covariance:
//  - `covariance: schur` (default): one Jacobian pass over the residual blocks, the targets
//    marginalised per epoch (the Schur complement the DENSE_SCHUR solver forms), and
//    ceres::Covariance DENSE_SVD on a reduced problem whose one residual block carries that bias
//    information. Mathematically the same bias block as the full covariance, at O(epochs) cost.
//  - `covariance: full`: ceres::Covariance SPARSE_QR (SuiteSparseQR, rank-revealing) on the full
//    problem, targets included. Exact but slow (a sparse QR of the whole Jacobian).
// When the information is rank deficient (e.g. co-located radars: the common range offset and the
// common rotation are unobservable) ceres::Covariance refuses it or the Jacobi-scaled covariance has
// condition > 1e12; then no covariance is returned and the message names the unobservable
// directions (core observability analysis).
//
// Evaluations: every Ceres residual pass (with or without Jacobians; the covariance's Jacobian
// pass too) is counted once on the Problem; see ceres_common.hpp for how the budget is enforced.
// Ceres runs on one thread whatever Budget::threads says (bit-identical results).
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "regbench/core/error.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/core/registry.hpp"
#include "regbench/methods/ceres_common.hpp"

namespace regbench {
namespace {

using ceres_methods::EvaluationBudget;
using ceres_methods::LossFactory;
using ceres_methods::LossKind;

template <int D>
struct MlFunctor {
  const MlResiduals* ml;
  const EvaluationBudget* budget;
  int sensor;
  int epoch;
  template <class T>
  bool operator()(const T* x, const T* bias, T* r) const {
    if (!budget->admitted()) return false;
    ml->residual(sensor, epoch, x, bias, r);
    return true;
  }
};

struct BlockRef {
  ceres::CostFunction* cost;
  ceres::LossFunction* loss;
  int epoch;
  int sensor;
};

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
  LossKind loss = LossKind::kNone;
  double loss_scale = 3.0;  // in units of the whitened residual block norm (σ)
  int max_iterations = 50;
  ceres::LinearSolverType linear_solver = ceres::DENSE_SCHUR;
  CovarianceMethod covariance = CovarianceMethod::kSchur;
  double function_tolerance = 1e-8;
  double parameter_tolerance = 1e-10;
  double max_condition = 1e12;  // Jacobi-scaled covariance condition above which it is refused
};

template <int D>
ceres::CostFunction* make_cost(const MlResiduals& ml, const EvaluationBudget& budget, int sensor,
                               int epoch) {
  return new ceres::AutoDiffCostFunction<MlFunctor<D>, D, D, kNumBiasComponents>(
      new MlFunctor<D>{&ml, &budget, sensor, epoch});
}

class CeresMl final : public Method {
 public:
  explicit CeresMl(MlOptions options) : options_(options) {}
  std::string name() const override { return "ceres-ml"; }

  Result solve(const Problem& problem, const Budget& budget, Rng& /*rng*/) override {
    ceres_methods::SolveFrame frame(problem, budget);
    if (frame.trivial()) return frame.finish(frame.result);
    const long start = frame.start, max_evals = frame.max_evaluations, limit = frame.limit;
    auto finish = [&frame](Result& r) { return frame.finish(r); };
    Result& result = frame.result;
    const BiasLayout& layout = problem.layout();
    const int P = layout.size();
    const int n = problem.num_sensors();
    const int m = problem.num_epochs();
    const int d = problem.dimension();
    const AlignedData& a = problem.aligned();

    // Parameter blocks.
    const Biases b0 = layout.to_biases(result.params);
    std::vector<std::array<double, kNumBiasComponents>> bias(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) bias[i] = b0[i].value;
    std::vector<double> targets(static_cast<std::size_t>(m) * d);
    for (int k = 0; k < m; ++k) {
      const Vec3 x = problem.fused_point(k, b0);
      for (int c = 0; c < d; ++c) targets[static_cast<std::size_t>(k) * d + c] = x[c];
    }

    // One pass is held back for the covariance's Jacobian when there is room for it.
    const long reserve = options_.covariance != CovarianceMethod::kNone && max_evals >= 4 ? 1 : 0;
    EvaluationBudget counter(problem, limit - reserve);
    LossFactory losses(options_.loss, options_.loss_scale);
    const MlResiduals ml(problem);

    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    po.manifold_ownership = ceres::TAKE_OWNERSHIP;
    po.evaluation_callback = &counter;
    ceres::Problem cp(po);
    std::vector<bool> used(static_cast<std::size_t>(n), false);
    std::vector<BlockRef> refs;
    refs.reserve(static_cast<std::size_t>(m) * 2);
    for (int k = 0; k < m; ++k) {
      double* x = targets.data() + static_cast<std::size_t>(k) * d;
      for (int i = 0; i < n; ++i) {
        if (a.sensors[i].present[k] == 0.0) continue;
        ceres::CostFunction* cost = d == 3 ? make_cost<3>(ml, counter, i, k) : make_cost<2>(ml, counter, i, k);
        ceres::LossFunction* loss = losses.for_weight(a.info_weight[k]);
        cp.AddResidualBlock(cost, loss, x, bias[i].data());
        refs.push_back({cost, loss, k, i});
        used[i] = true;
      }
    }
    bool all_free_used = true;
    std::vector<std::vector<int>> fixed_of(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      if (!used[i]) {
        for (BiasComponent c : kAllBiasComponents) all_free_used &= layout.index_of(i, c) < 0;
        continue;
      }
      std::vector<int> fixed;
      for (BiasComponent c : kAllBiasComponents) {
        const int p = layout.index_of(i, c);
        const int ci = static_cast<int>(c);
        if (p < 0) {
          fixed.push_back(ci);
          continue;
        }
        const Bounds& bd = layout.parameter(p).bounds;
        if (bd.lower < bd.upper) {
          cp.SetParameterLowerBound(bias[i].data(), ci, bd.lower);
          cp.SetParameterUpperBound(bias[i].data(), ci, bd.upper);
        }
      }
      fixed_of[i] = fixed;
      if (static_cast<int>(fixed.size()) == kNumBiasComponents) {
        cp.SetParameterBlockConstant(bias[i].data());
      } else if (!fixed.empty()) {
        cp.SetManifold(bias[i].data(), new ceres::SubsetManifold(kNumBiasComponents, fixed));
      }
    }

    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (int k = 0; k < m; ++k) ordering->AddElementToGroup(targets.data() + static_cast<std::size_t>(k) * d, 0);
    for (int i = 0; i < n; ++i)
      if (used[i]) ordering->AddElementToGroup(bias[i].data(), 1);

    auto to_params = [&]() {
      std::vector<double> x(static_cast<std::size_t>(P));
      for (int p = 0; p < P; ++p) {
        const auto& par = layout.parameter(p);
        x[static_cast<std::size_t>(p)] = bias[par.sensor][static_cast<int>(par.component)];
      }
      return x;
    };

    // The last accepted iterate (biases and targets), and the anytime trace.
    std::vector<double> best_params = result.params;
    std::vector<double> best_targets = targets;
    std::vector<std::array<double, kNumBiasComponents>> best_bias = bias;
    double best_cost = std::numeric_limits<double>::quiet_NaN();
    ceres_methods::BestSoFarTrace trace;
    counter.on_iteration = [&](const ceres::IterationSummary& it) {
      best_params = to_params();
      best_targets = targets;
      best_bias = bias;
      best_cost = 2.0 * it.cost;
      trace.offer_iterate(problem.evaluations() - start, best_cost, best_params);
    };

    ceres::Solver::Options so = ceres_methods::base_solver_options(
        ceres_methods::iterations_for_budget(max_evals - reserve, options_.max_iterations),
        options_.function_tolerance, options_.parameter_tolerance);
    so.linear_solver_type = options_.linear_solver;
    so.linear_solver_ordering = ordering;
    so.callbacks.push_back(&counter);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &cp, &summary);

    const bool usable = summary.IsSolutionUsable() && counter.iterations_seen() > 0;
    if (usable) {
      best_params = to_params();
      best_cost = 2.0 * summary.final_cost;
    } else {
      // Put the last accepted iterate back (the blocks may hold a refused trial point).
      bias = best_bias;
      targets = best_targets;
    }
    result.params = best_params;
    layout.clamp(result.params);
    result.objective = best_cost;
    result.termination = ceres_methods::termination_of(summary, counter);

    std::ostringstream msg;
    msg << "Ceres LM, " << ceres::LinearSolverTypeToString(options_.linear_solver) << ", loss "
        << ceres_methods::loss_name(options_.loss) << ": "
        << ceres_methods::summary_words(summary, counter);
    if (!usable) msg << "; solution not usable (" << summary.message << "), last accepted iterate kept";

    if (const std::string on = ceres_methods::on_bounds_words(layout, result.params); !on.empty())
      msg << "; " << on;

    // Covariance of the biases.
    if (options_.covariance != CovarianceMethod::kNone) {
      counter.set_limit(limit);
      const bool schur = options_.covariance == CovarianceMethod::kSchur;
      if (!all_free_used) {
        msg << "; covariance: not available, a sensor with free components has no plots in the "
               "aligned window (rank deficient)";
      } else if (problem.evaluations() >= limit) {
        msg << "; covariance: skipped, evaluation budget spent";
      } else {
        std::string why;
        std::optional<Eigen::MatrixXd> C =
            schur ? schur_covariance(refs, targets, bias, used, fixed_of, layout, d, counter, &why)
                  : full_covariance(cp, bias, used, layout, &why);
        if (C) {
          double cond = 0.0;
          if (ceres_methods::well_conditioned(*C, options_.max_condition, &cond)) {
            result.covariance = std::move(*C);
            msg << "; covariance: ceres::Covariance "
                << (schur ? "DENSE_SVD on the Schur-reduced bias information" : "SPARSE_QR on the full problem")
                << " (scaled condition " << cond << ")";
          } else {
            why = "rank deficient (Jacobi-scaled condition " + std::to_string(cond) + ")";
          }
        }
        if (!result.covariance) {
          const std::string words = ceres_methods::unobservable_words(problem, layout.to_biases(result.params));
          msg << "; covariance: not available, " << why;
          if (!words.empty()) msg << "; " << words;
        }
      }
    }
    result.message = msg.str();
    const long total = problem.evaluations() - start;
    if (!std::isnan(result.objective)) trace.finish(total, result.objective, result.params);
    result.trace = trace.take();
    return finish(result);
  }

 private:
  // Bias covariance in layout order from ceres::Covariance (SPARSE_QR) on the bias blocks of the
  // full problem (targets included), or nullopt.
  static std::optional<Eigen::MatrixXd> full_covariance(
      ceres::Problem& cp, const std::vector<std::array<double, kNumBiasComponents>>& bias,
      const std::vector<bool>& used, const BiasLayout& layout, std::string* why) {
    std::vector<int> blocks;  // sensors with free components
    for (int i = 0; i < static_cast<int>(bias.size()); ++i) {
      if (!used[i]) continue;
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
        pairs.emplace_back(bias[blocks[u]].data(), bias[blocks[v]].data());
    if (!cov.Compute(pairs, &cp)) {
      *why = "rank deficient (ceres::Covariance SPARSE_QR refused the Jacobian)";
      return std::nullopt;
    }
    std::vector<double*> ptrs;
    for (int i : blocks) ptrs.push_back(const_cast<double*>(bias[i].data()));
    return tangent_blocks(cov, ptrs, blocks, layout, why);
  }

  // The same covariance with the targets marginalised first (what DENSE_SCHUR does): one Jacobian
  // pass over the residual blocks (counted), per epoch the Schur complement
  //     S_k = BᵀB − BᵀA (AᵀA)⁻¹ AᵀB      (A = ∂r/∂x_k, B = ∂r/∂b, rows of the sensors present),
  // S = Σ_k S_k, the information of the biases with the targets as nuisance. A robust loss scales a
  // block's rows by √ρ′(‖r‖²) (IRLS weights). S is then handed to ceres::Covariance as one residual
  // block r = L (b − b̂) with LᵀL = S on copies of the bias blocks (same manifolds): DENSE_SVD refuses
  // a rank-deficient S (reciprocal condition below 1e-14) and returns S⁻¹ on the free components.
  static std::optional<Eigen::MatrixXd> schur_covariance(
      const std::vector<BlockRef>& refs, std::vector<double>& targets,
      std::vector<std::array<double, kNumBiasComponents>>& bias, const std::vector<bool>& used,
      const std::vector<std::vector<int>>& fixed_of, const BiasLayout& layout, int d,
      EvaluationBudget& counter, std::string* why) {
    constexpr int B5 = kNumBiasComponents;
    const int n = static_cast<int>(bias.size());
    std::vector<int> slot(static_cast<std::size_t>(n), -1), sensors;
    for (int i = 0; i < n; ++i) {
      if (!used[i] || static_cast<int>(fixed_of[i].size()) == B5) continue;
      slot[i] = static_cast<int>(sensors.size());
      sensors.push_back(i);
    }
    const int U = static_cast<int>(sensors.size());
    if (!counter.admit_manual()) {
      *why = "evaluation budget spent";
      return std::nullopt;
    }
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(B5 * U, B5 * U);
    const int D = d;  // residuals per block = target size = dimension
    Eigen::MatrixXd A, Bm;
    double res[3], jx[9], jb[15];
    std::size_t r = 0;
    while (r < refs.size()) {
      std::size_t e = r;
      while (e < refs.size() && refs[e].epoch == refs[r].epoch) ++e;
      const int rows = D * static_cast<int>(e - r);
      A.setZero(rows, d);
      Bm.setZero(rows, B5 * U);
      double* x = targets.data() + static_cast<std::size_t>(refs[r].epoch) * d;
      for (std::size_t q = r; q < e; ++q) {
        const BlockRef& br = refs[q];
        const double* params[2] = {x, bias[br.sensor].data()};
        double* jac[2] = {jx, jb};
        if (!br.cost->Evaluate(params, res, jac)) {
          *why = "a residual block failed to evaluate";
          return std::nullopt;
        }
        double w = 1.0;
        if (br.loss != nullptr) {
          double s2 = 0.0, rho[3];
          for (int c = 0; c < D; ++c) s2 += res[c] * res[c];
          br.loss->Evaluate(s2, rho);
          w = std::sqrt(std::max(rho[1], 0.0));
        }
        const int row = D * static_cast<int>(q - r);
        for (int i = 0; i < D; ++i) {
          for (int c = 0; c < d; ++c) A(row + i, c) = w * jx[i * d + c];
          if (slot[br.sensor] >= 0)
            for (int c = 0; c < B5; ++c) Bm(row + i, B5 * slot[br.sensor] + c) = w * jb[i * B5 + c];
        }
      }
      const Eigen::MatrixXd AtB = A.transpose() * Bm;
      const Eigen::LDLT<Eigen::MatrixXd> AtA(A.transpose() * A);
      S.noalias() += Bm.transpose() * Bm;
      S.noalias() -= AtB.transpose() * AtA.solve(AtB);
      r = e;
    }
    S = 0.5 * (S + S.transpose()).eval();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(S);
    const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(0.0);
    const Eigen::MatrixXd L = lambda.cwiseSqrt().asDiagonal() * eig.eigenvectors().transpose();

    // The reduced problem: copies of the bias blocks, one information residual block.
    std::vector<std::array<double, B5>> copy(static_cast<std::size_t>(U));
    std::vector<double*> blocks;
    for (int u = 0; u < U; ++u) {
      copy[u] = bias[sensors[u]];
      blocks.push_back(copy[u].data());
    }
    ceres::Problem reduced;
    reduced.AddResidualBlock(new InformationCost(L, copy), nullptr, blocks);
    for (int u = 0; u < U; ++u)
      if (!fixed_of[sensors[u]].empty())
        reduced.SetManifold(blocks[u], new ceres::SubsetManifold(B5, fixed_of[sensors[u]]));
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

ceres::LinearSolverType parse_linear_solver(const std::string& word) {
  if (word == "dense_schur") return ceres::DENSE_SCHUR;
  if (word == "sparse_schur") return ceres::SPARSE_SCHUR;
  if (word == "iterative_schur") return ceres::ITERATIVE_SCHUR;
  throw InputError("ceres-ml: option 'linear_solver': unknown solver '" + word +
                   "' (dense_schur, sparse_schur, iterative_schur)");
}

std::unique_ptr<Method> make_ceres_ml(const nlohmann::json& json) {
  OptionReader r("ceres-ml", json);
  MlOptions o;
  o.loss = ceres_methods::parse_loss("ceres-ml", r.text("loss", "none"));
  o.loss_scale = r.number("loss_scale", o.loss_scale);
  OptionReader::require_range("ceres-ml", "loss_scale", o.loss_scale, 1e-9, 1e9);
  o.max_iterations = static_cast<int>(r.integer("max_iterations", o.max_iterations));
  OptionReader::require_range("ceres-ml", "max_iterations", o.max_iterations, 1, 100000);
  o.linear_solver = parse_linear_solver(r.text("linear_solver", "dense_schur"));
  const std::string cov = r.text("covariance", "schur");
  if (cov == "schur") {
    o.covariance = CovarianceMethod::kSchur;
  } else if (cov == "full") {
    o.covariance = CovarianceMethod::kFull;
  } else if (cov == "none") {
    o.covariance = CovarianceMethod::kNone;
  } else {
    throw InputError("ceres-ml: option 'covariance': unknown method '" + cov + "' (schur, full, none)");
  }
  o.function_tolerance = r.number("function_tolerance", o.function_tolerance);
  OptionReader::require_range("ceres-ml", "function_tolerance", o.function_tolerance, 0.0, 1.0);
  o.parameter_tolerance = r.number("parameter_tolerance", o.parameter_tolerance);
  OptionReader::require_range("ceres-ml", "parameter_tolerance", o.parameter_tolerance, 0.0, 1.0);
  r.finish();
  return std::make_unique<CeresMl>(o);
}

}  // namespace

REGBENCH_REGISTER_METHOD(MethodInfo{
    "ceres-ml",
    "exact maximum-likelihood registration (Zhou/Leung 1997, Okello/Ristic 2003): per-epoch target "
    "positions as nuisance blocks, sigma-whitened polar residuals, Ceres LM with Schur elimination "
    "(bundle-adjustment structure), bias covariance from ceres::Covariance",
    "loss (none): robust loss on each (epoch, sensor) residual block: none, huber, cauchy\n"
    "loss_scale (3): robust-loss threshold in sigma units of the whitened residual block\n"
    "max_iterations (50): Levenberg-Marquardt iterations at most (also capped by the budget)\n"
    "linear_solver (dense_schur): dense_schur, sparse_schur or iterative_schur (targets eliminated)\n"
    "covariance (schur): bias covariance by ceres::Covariance: schur = DENSE_SVD on the bias "
    "information with the targets marginalised (fast, one evaluation), full = SPARSE_QR on the whole "
    "problem (slow, one evaluation), none\n"
    "function_tolerance (1e-8): Ceres relative cost-change tolerance\n"
    "parameter_tolerance (1e-10): Ceres relative step tolerance",
    make_ceres_ml});

}  // namespace regbench
