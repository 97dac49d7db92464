#pragma once
// ceres-ml's residual blocks (ceres_ml.cpp): the clock-offset residual, the joint form's block per
// (epoch, sensor), and the projected form's chunk of epochs with every target solved inside the
// cost (variable projection). Private to the method; ceres_ml.cpp's header comment is the overview.
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <deque>
#include <vector>

#include "regbench/core/measurement_model.hpp"
#include "regbench/core/objectives.hpp"
#include "regbench/methods/ceres_common.hpp"

namespace regbench::ceres_ml_blocks {

using ceres_methods::EvaluationBudget;
using ceres_methods::LossFactory;
using ceres_methods::LossKind;

// The clock-offset model. MlResiduals evaluates a sensor with a free clock offset on its spline at
// τ_k + b_t, so that b_t re-interpolates the sensor's own noisy samples: the objective then moves
// with the noise between the nodes (interpolated samples have a smaller variance than the nodes,
// so it prefers offsets far from them) and its slope in b_t is the interpolant's slope, which
// carries the noise's slope (σ/scan period per sample) — curvature that no geometry provides.
// With b_t nearly traded against a common rotation (a straight track), that spurious term
// decides the estimate and its stated σ. Here instead every sensor keeps its stored sample at the
// epoch (the spline at τ_k in its own clock, as without a clock offset), which it took at true
// time τ_k − b_t, when the target was at x_k − b_t·v_k (exact for constant velocity):
//     r_ik = √w_k · (z_ik ⊖ h_i(x_k − b_t,i · v_k, b_i)) / σ_i,
// with v_k the target's velocity at the epoch from a local cubic fit of the fused points
// (epoch_velocities), so that ∂r/∂b_t = −H·v_k is geometry alone.
template <class T>
void clock_residual(const Problem& problem, int sensor, int epoch, const double* velocity, const T* x,
                    const T* bias5, T* r) {
  const Sensor& s = problem.sensors()[sensor];
  const SensorSamples& z = problem.aligned().sensors[sensor];
  const int dim = problem.dimension();
  T xt[3];
  for (int c = 0; c < 3; ++c) xt[c] = c < dim ? x[c] - bias5[4] * velocity[c] : T(0.0);
  T h[3];
  predict_measurement(problem.placements()[sensor], dim, xt, bias5, h);
  const double w = std::sqrt(problem.aligned().info_weight[epoch]);
  r[0] = (T(z.range_m[epoch]) - h[0]) * T(w / s.sigma.range_m);
  r[1] = azimuth_difference(T(z.azimuth_deg[epoch]), h[1]) * T(w / s.sigma.azimuth_deg);
  if (dim == 3) r[2] = (T(z.third()[epoch]) - h[2]) * T(w / s.third_sigma());
}

// The whitened residual of sensor `sensor` at epoch `epoch` under the problem's clock model:
// clock_residual with the epoch's velocity (D numbers), or MlResiduals when velocity is nullptr.
template <class T>
void epoch_residual(const MlResiduals& ml, const double* velocity, int sensor, int epoch, const T* x,
                    const T* bias5, T* r) {
  if (velocity == nullptr) {
    ml.residual(sensor, epoch, x, bias5, r);
  } else {
    clock_residual(ml.problem(), sensor, epoch, velocity, x, bias5, r);
  }
}

// The residual block of sensor `sensor` at epoch `epoch`: D whitened residuals of the target block
// (D numbers) and the sensor's five bias components, differentiated with Jets (forward mode, as
// AutoDiffCostFunction does). The blocks live in one std::deque owned by the solve (Ceres does not
// own them), so a block costs no heap allocation of its own besides its size vector; the
// epoch and sensor it needs are kept in it. Refuses a pass the budget refused, and a point whose
// residuals or Jacobian are not plausible (ceres_common: all_plausible), which Ceres treats as a
// failed evaluation.
template <int D>
class MlBlockCost final : public ceres::SizedCostFunction<D, D, kNumBiasComponents> {
 public:
  // velocity: the epoch's target velocity (D numbers) for the clock-offset model of ClockResidual,
  // or nullptr for MlResiduals (no free clock offset in the problem).
  MlBlockCost(const MlResiduals& ml, const EvaluationBudget& budget, int sensor, int epoch,
              ceres::LossFunction* loss, const double* velocity)
      : ml_(&ml), budget_(&budget), loss_(loss), velocity_(velocity), sensor_(sensor), epoch_(epoch) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!budget_->admitted()) return false;
    return budget_->counted(evaluate_admitted(parameters, residuals, jacobians));  // a failed pass counts
  }

  bool evaluate_admitted(double const* const* parameters, double* residuals, double** jacobians) const {
    const bool want_x = jacobians != nullptr && jacobians[0] != nullptr;
    const bool want_b = jacobians != nullptr && jacobians[1] != nullptr;
    if (!want_x && !want_b) {
      residual(parameters[0], parameters[1], residuals);
      return ceres_methods::all_plausible(residuals, D);
    }
    using J = ceres::Jet<double, D + kNumBiasComponents>;
    J x[D], b[kNumBiasComponents], r[D];
    for (int c = 0; c < D; ++c) x[c] = J(parameters[0][c], c);
    for (int c = 0; c < kNumBiasComponents; ++c) b[c] = J(parameters[1][c], D + c);
    residual(x, b, r);
    if (!ceres_methods::all_plausible(r, D)) return false;
    for (int i = 0; i < D; ++i) {
      residuals[i] = r[i].a;
      if (want_x)
        for (int c = 0; c < D; ++c) jacobians[0][i * D + c] = r[i].v[c];
      if (want_b)
        for (int c = 0; c < kNumBiasComponents; ++c) jacobians[1][i * kNumBiasComponents + c] = r[i].v[D + c];
    }
    return true;
  }

  int sensor() const { return sensor_; }
  int epoch() const { return epoch_; }
  ceres::LossFunction* loss() const { return loss_; }

 private:
  template <class T>
  void residual(const T* x, const T* bias5, T* r) const {
    epoch_residual(*ml_, velocity_, sensor_, epoch_, x, bias5, r);
  }

  const MlResiduals* ml_;
  const EvaluationBudget* budget_;
  ceres::LossFunction* loss_;
  const double* velocity_;
  int sensor_;
  int epoch_;
};

// ---- the projected form (variable projection) -----------------------------------------------
//
// Ceres sees the bias blocks only. For biases b every epoch's target sits at its conditional
// optimum x̂_k(b) = argmin_x Σ_i ρ(‖r_ik(x, b)‖²), found inside the cost by Gauss–Newton (IRLS
// weights ρ′ with a robust loss) from the previous evaluation's x̂_k, so the objective Ceres
// minimises is the joint one with the targets profiled out: F(b) = Σ_k min_x Σ_i ρ(‖r_ik‖²), the
// same minimum as the joint problem's. Its Gauss–Newton model per epoch, with A = ∂r/∂x and
// B = ∂r/∂b (rows of the sensors present, scaled by √ρ′), is the one the joint problem's Schur
// elimination forms (Golub–Pereyra/Kaufman; the implicit-function theorem at x̂):
//     N_k = BᵀB − BᵀA (AᵀA)⁻¹ AᵀB,   g_k = Bᵀr − BᵀA (AᵀA)⁻¹ Aᵀr,
// the projected Jacobian P⊥B with P⊥ = I − A(AᵀA)⁻¹Aᵀ. Both the target's Gauss–Newton step and
// P⊥ come from a QR factorisation of the stacked rows A, not from AᵀA: a target nearly above a
// radar has that radar's azimuth rows ∝ 1/(ground range), and AᵀA's condition (the square of
// A's) then exceeds what a double holds, so a Cholesky/LDLT of it finds a negative pivot. A chunk of epochs sums N, g and its cost c
// and hands Ceres an equivalent residual block of 5U + 1 numbers (U bias blocks): u with RᵀR = N,
// Rᵀu = g (from the eigen-decomposition of the Jacobi-scaled N), and t = √(c − ‖u‖²) with a zero
// Jacobian row, so that ½‖(u, t)‖² = ½c, the gradient is g and the Gauss–Newton matrix is N —
// everything a Levenberg–Marquardt step uses. Memory: D numbers per epoch for the warm starts,
// a few p × p matrices per chunk; no per-epoch parameter or residual block exists.

// Per-solve scratch shared by the chunks (Ceres evaluates on one thread).
struct ChunkSystem {
  Eigen::MatrixXd N;    // p × p, p = 5 U
  Eigen::VectorXd g;    // p
  double cost = 0.0;    // Σ ρ(‖r‖²) over the chunk's (epoch, sensor) blocks
  // One epoch's stacked rows (D per sensor present, scaled by √ρ′): A = ∂r/∂x, r, and B = ∂r/∂b
  // over the five components of each sensor present, in the order present.
  Eigen::MatrixXd A;
  Eigen::VectorXd r;
  Eigen::MatrixXd B;
  std::vector<int> present;  // the sensors of B's column groups
};

template <int D>
class ProjectedChunk final : public ceres::CostFunction {
 public:
  static constexpr int kMaxInner = 10;  // Gauss–Newton steps per epoch and evaluation, at most

  // slot: sensor → index of its bias block among the chunk's parameter blocks (−1: none);
  // free: per column of the stacked blocks, 1 for a component the layout frees (read at
  // evaluation); targets: the warm starts, D per epoch (updated by every evaluation); velocity:
  // D per epoch for the clock model, or nullptr.
  ProjectedChunk(const MlResiduals& ml, const EvaluationBudget& budget, LossFactory& losses,
                 const std::vector<int>& slot, const std::vector<char>& free, int num_blocks, int first_epoch,
                 int num_epochs, double* targets, const double* velocity, ChunkSystem& scratch)
      : ml_(&ml), budget_(&budget), losses_(&losses), slot_(&slot), free_(&free), scratch_(&scratch),
        targets_(targets), velocity_(velocity), first_(first_epoch), count_(num_epochs),
        p_(kNumBiasComponents * num_blocks) {
    set_num_residuals(p_ + 1);
    last_bias_.assign(static_cast<std::size_t>(p_), 0.0);
    for (int u = 0; u < num_blocks; ++u) mutable_parameter_block_sizes()->push_back(kNumBiasComponents);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    if (!budget_->admitted()) return false;
    return budget_->counted(evaluate_admitted(parameters, residuals, jacobians));  // a failed pass counts
  }

  bool evaluate_admitted(double const* const* parameters, double* residuals, double** jacobians) const {
    const bool want_j = jacobians != nullptr;
    ChunkSystem& s = *scratch_;
    if (!system(parameters, want_j, s)) return false;
    if (!want_j) {
      std::fill(residuals, residuals + p_, 0.0);
      residuals[p_] = std::sqrt(s.cost);
      return ceres_methods::plausible(residuals[p_]);
    }
    return factor(s, residuals, jacobians);
  }

  // The chunk's cost and, with_terms, its N and g at the biases `bias` (one pointer per block),
  // each target moved to its conditional optimum. false when a residual is not plausible or an
  // epoch's normal matrix is singular (the epoch's warm start is then left as it was).
  // When the previous pass was at the same biases and every target settled there (the usual
  // Jacobian pass after an accepted step: same point as its trial pass), the targets are reused
  // as they are and only the terms are formed.
  bool system(double const* const* bias, bool with_terms, ChunkSystem& s) const {
    s.cost = 0.0;
    if (with_terms) {
      s.N.setZero(p_, p_);
      s.g.setZero(p_);
    }
    const bool reuse = settled_ && same_biases(bias);
    settled_ = false;
    bool settled = true;
    for (int k = first_; k < first_ + count_; ++k) {
      ceres::LossFunction* loss = losses_->for_weight(ml_->problem().aligned().info_weight[k]);
      if (reuse) {
        double cost = 0.0;
        if (with_terms && !projected_terms(k, bias, targets_ + static_cast<std::size_t>(k) * D, loss, s, cost))
          return false;
        if (!with_terms && !cost_at(k, bias, targets_ + static_cast<std::size_t>(k) * D, loss, cost)) return false;
        s.cost += cost;
      } else if (!epoch(k, bias, loss, with_terms, s, settled)) {
        return false;
      }
    }
    if (!reuse) {
      for (int u = 0; u * kNumBiasComponents < p_; ++u)
        for (int c = 0; c < kNumBiasComponents; ++c) last_bias_[u * kNumBiasComponents + c] = bias[u][c];
    }
    settled_ = reuse || settled;
    return ceres_methods::plausible(s.cost) && (!with_terms || ceres_methods::all_plausible(s.N));
  }

 private:
  using VecD = Eigen::Matrix<double, D, 1>;

  bool same_biases(double const* const* bias) const {
    for (int u = 0; u * kNumBiasComponents < p_; ++u)
      for (int c = 0; c < kNumBiasComponents; ++c)
        if (!(last_bias_[u * kNumBiasComponents + c] == bias[u][c])) return false;
    return true;
  }

  const double* velocity_at(int k) const {
    return velocity_ == nullptr ? nullptr : velocity_ + static_cast<std::size_t>(k) * D;
  }

  // (ρ, ρ′) of the block's squared norm s2 under the epoch's loss (s2, 1 without one).
  static void robust(ceres::LossFunction* loss, double s2, double* rho) {
    rho[0] = s2;
    rho[1] = 1.0;
    rho[2] = 0.0;
    if (loss != nullptr) loss->Evaluate(s2, rho);
    rho[1] = std::max(rho[1], 0.0);
  }

  // The cost of epoch k at target x (plain doubles); false when a residual is not plausible.
  bool cost_at(int k, double const* const* bias, const double* x, ceres::LossFunction* loss, double& cost) const {
    const AlignedData& a = ml_->problem().aligned();
    double r[D];
    cost = 0.0;
    for (int i = 0; i < static_cast<int>(slot_->size()); ++i) {
      if (a.sensors[i].present[k] == 0.0) continue;
      epoch_residual(*ml_, velocity_at(k), i, k, x, bias[(*slot_)[i]], r);
      if (!ceres_methods::all_plausible(r, D)) return false;
      double s2 = 0.0, rho[3];
      for (int q = 0; q < D; ++q) s2 += r[q] * r[q];
      robust(loss, s2, rho);
      cost += rho[0];
    }
    return true;
  }

  // The stacked rows of epoch k at target x into s (A and r; with_b also B and s.present), each
  // sensor's D rows scaled by √ρ′, and the epoch's cost.
  template <bool with_b>
  bool epoch_rows(int k, double const* const* bias, const double* x, ceres::LossFunction* loss, ChunkSystem& s,
                  double& cost) const {
    constexpr int B5 = kNumBiasComponents;
    using J = ceres::Jet<double, with_b ? D + B5 : D>;
    const AlignedData& a = ml_->problem().aligned();
    s.present.clear();
    for (int i = 0; i < static_cast<int>(slot_->size()); ++i)
      if (a.sensors[i].present[k] != 0.0) s.present.push_back(i);
    const int m = D * static_cast<int>(s.present.size());
    s.A.resize(m, D);
    s.r.resize(m);
    if constexpr (with_b) s.B.setZero(m, B5 * static_cast<int>(s.present.size()));
    J xj[D], r[D], bj[B5];
    for (int c = 0; c < D; ++c) xj[c] = J(x[c], c);
    cost = 0.0;
    for (int q = 0; q < static_cast<int>(s.present.size()); ++q) {
      const int i = s.present[q];
      const double* b = bias[(*slot_)[i]];
      for (int c = 0; c < B5; ++c) {
        if constexpr (with_b) {
          bj[c] = J(b[c], D + c);
        } else {
          bj[c] = J(b[c]);
        }
      }
      epoch_residual(*ml_, velocity_at(k), i, k, xj, bj, r);
      if (!ceres_methods::all_plausible(r, D)) return false;
      double s2 = 0.0, rho[3];
      for (int d = 0; d < D; ++d) s2 += r[d].a * r[d].a;
      robust(loss, s2, rho);
      cost += rho[0];
      const double w = std::sqrt(rho[1]);
      for (int d = 0; d < D; ++d) {
        const int row = D * q + d;
        s.r[row] = w * r[d].a;
        for (int c = 0; c < D; ++c) s.A(row, c) = w * r[d].v[c];
        if constexpr (with_b)
          for (int c = 0; c < B5; ++c) s.B(row, B5 * q + c) = w * r[d].v[D + c];
      }
    }
    return true;
  }

  // Epoch k's projected terms at target x (added into s.N, s.g) and its cost. With A = QR (the
  // first D columns of Q span A's range), BᵀA(AᵀA)⁻¹AᵀB = WᵀW with W = QᵀB's first D rows, so
  // N_k = BᵀB − WᵀW and g_k = Bᵀr − Wᵀ(Qᵀr)_D: a rank-D update, the QR's accuracy where AᵀA's
  // condition is beyond a double, and BᵀB block-diagonal (each sensor's bias moves its own rows).
  bool projected_terms(int k, double const* const* bias, const double* x, ceres::LossFunction* loss,
                       ChunkSystem& s, double& cost) const {
    constexpr int B5 = kNumBiasComponents;
    if (!epoch_rows<true>(k, bias, x, loss, s, cost)) return false;
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(s.A);
    if (qr.rank() < D) return false;
    const auto Qt = qr.householderQ().transpose();
    const Eigen::MatrixXd W = (Qt * s.B).topRows(D);
    const Eigen::VectorXd w = (Qt * s.r).head(D);
    const int n = static_cast<int>(s.present.size());
    for (int q = 0; q < n; ++q) {
      const int cq = B5 * (*slot_)[s.present[q]];
      const auto Bq = s.B.block(D * q, B5 * q, D, B5);  // sensor q's rows and columns
      s.N.block(cq, cq, B5, B5).noalias() += Bq.transpose() * Bq;
      s.g.segment(cq, B5).noalias() += Bq.transpose() * s.r.segment(D * q, D);
      s.g.segment(cq, B5).noalias() -= W.middleCols(B5 * q, B5).transpose() * w;
      for (int u = 0; u < n; ++u)
        s.N.block(cq, B5 * (*slot_)[s.present[u]], B5, B5).noalias() -=
            W.middleCols(B5 * q, B5).transpose() * W.middleCols(B5 * u, B5);
    }
    return true;
  }

  // Moves epoch k's target to its conditional optimum and adds its cost (and terms) into s.
  // Gauss–Newton with step halving: a step is taken only when it lowers the epoch's cost (a plain
  // evaluation), so the target never leaves its warm start for a worse point (a gross outlier or
  // a trial bias far off cannot throw it away). Gauss–Newton converges quadratically with an error
  // after a step s of about |s|²/|x| (the curvature of the polar map is 1/range), so the steps end
  // after one below 1e-5·|x| (what is left is below 1e-10·|x|) or one that is not needed (below
  // 1e-10·|x|), at most kMaxInner; `settled` is cleared when they run out first.
  bool epoch(int k, double const* const* bias, ceres::LossFunction* loss, bool with_terms, ChunkSystem& s,
             bool& settled) const {
    double* xk = targets_ + static_cast<std::size_t>(k) * D;
    VecD x = Eigen::Map<const VecD>(xk);
    double cost = 0.0, cost_trial = 0.0;
    int iter = 0;
    for (; iter < kMaxInner; ++iter) {
      if (!epoch_rows<false>(k, bias, x.data(), loss, s, cost)) return false;
      const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(s.A);
      if (qr.rank() < D) {
        if (iter == 0) return false;  // the target is not determined at this epoch
        break;
      }
      const VecD step = -qr.solve(s.r);
      const double scale = 1.0 + x.norm();
      if (!step.allFinite() || step.norm() <= 1e-10 * scale) break;
      bool lowered = false;
      double t = 1.0;
      for (int halving = 0; halving < 20; ++halving, t *= 0.5) {
        const VecD trial = x + t * step;
        if (cost_at(k, bias, trial.data(), loss, cost_trial) && cost_trial <= cost) {
          x = trial;
          cost = cost_trial;
          lowered = true;
          break;
        }
      }
      if (!lowered) break;
      if (t == 1.0 && step.norm() <= 1e-5 * scale) break;
    }
    if (iter == kMaxInner) settled = false;
    if (with_terms && !projected_terms(k, bias, x.data(), loss, s, cost)) return false;
    for (int c = 0; c < D; ++c) xk[c] = x[c];
    s.cost += cost;
    return true;
  }

  // (u, t) and the Jacobian rows (R, 0) of the chunk from N, g and the cost (see the section's
  // comment), on the free components only: a fixed component's column (its manifold drops it)
  // would otherwise mix into the factor — a fixed range gain is nearly collinear with the range
  // offset. The eigen-decomposition is of the Jacobi-scaled N: columns without information and
  // eigenvalues below 1e-14 of the largest carry nothing.
  bool factor(const ChunkSystem& s, double* residuals, double** jacobians) const {
    const Eigen::VectorXd d = s.N.diagonal();
    Eigen::VectorXd scale(p_);
    for (int c = 0; c < p_; ++c) scale[c] = (*free_)[c] != 0 && d[c] > 0.0 ? 1.0 / std::sqrt(d[c]) : 0.0;
    const Eigen::MatrixXd scaled = scale.asDiagonal() * s.N * scale.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
    if (eig.info() != Eigen::Success) return false;
    const Eigen::VectorXd& lambda = eig.eigenvalues();
    const double floor = 1e-14 * std::max(lambda.maxCoeff(), 0.0);
    Eigen::VectorXd root = Eigen::VectorXd::Zero(p_), inv_root = Eigen::VectorXd::Zero(p_);
    for (int c = 0; c < p_; ++c)
      if (lambda[c] > floor && lambda[c] > 0.0) {
        root[c] = std::sqrt(lambda[c]);
        inv_root[c] = 1.0 / root[c];
      }
    // N = S⁻¹ V Λ Vᵀ S⁻¹ (S = diag(scale) on the informed columns): R = Λ^½ Vᵀ S⁻¹, u = Λ^-½ Vᵀ S g.
    Eigen::VectorXd unscale(p_);
    for (int c = 0; c < p_; ++c) unscale[c] = scale[c] > 0.0 ? 1.0 / scale[c] : 0.0;
    const Eigen::MatrixXd R = root.asDiagonal() * eig.eigenvectors().transpose() * unscale.asDiagonal();
    const Eigen::VectorXd u = inv_root.asDiagonal() * (eig.eigenvectors().transpose() * scale.cwiseProduct(s.g));
    Eigen::Map<Eigen::VectorXd>(residuals, p_) = u;
    residuals[p_] = std::sqrt(std::max(0.0, s.cost - u.squaredNorm()));
    if (!ceres_methods::all_plausible(residuals, p_ + 1) || !ceres_methods::all_plausible(R)) return false;
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, kNumBiasComponents, Eigen::RowMajor>;
    for (int u_block = 0; u_block * kNumBiasComponents < p_; ++u_block) {
      if (jacobians[u_block] == nullptr) continue;
      Eigen::Map<RowMajor> jac(jacobians[u_block], p_ + 1, kNumBiasComponents);
      jac.topRows(p_) = R.middleCols(u_block * kNumBiasComponents, kNumBiasComponents);
      jac.row(p_).setZero();
    }
    return true;
  }

  const MlResiduals* ml_;
  const EvaluationBudget* budget_;
  LossFactory* losses_;
  const std::vector<int>* slot_;
  const std::vector<char>* free_;
  ChunkSystem* scratch_;
  mutable std::vector<double> last_bias_;  // the biases of the previous pass
  mutable bool settled_ = false;           // every target settled at last_bias_
  double* targets_;
  const double* velocity_;
  int first_, count_, p_;
};

}  // namespace regbench::ceres_ml_blocks
