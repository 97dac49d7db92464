#pragma once
// Levenberg–Marquardt on the raw-plot likelihood (core raw_plots.hpp) with every target's
// trajectory eliminated per target: the solver of ml-track.
//
// Unknowns: the free bias components b (the layout's, of every sensor) and each target's
// trajectory parameters θ_t. With the whitened residuals e_j and F = ∂e/∂θ_t, E = ∂e/∂b, the
// Gauss–Newton normal equations are block-arrowhead, the targets touching each other nowhere:
//     [ A_bb   A_b1  …  A_bT ] [δb ]     [g_b]      A_tt = Σ FᵀF (banded: a plot touches
//     [ A_1b   A_11          ] [δθ_1] = −[g_1]      `support` consecutive points),
//     [  ⋮            ⋱      ] [ ⋮  ]     [ ⋮ ]      A_tb = Σ FᵀE,  g_t = Σ Fᵀe,
//     [ A_Tb          A_TT   ] [δθ_T]     [g_T]      A_bb = Σ EᵀE,  g_b = Σ Eᵀe.
// Each target is eliminated on its own (the Schur complement),
//     (A_bb − Σ_t A_bt A_tt⁻¹ A_tb) δb = −(g_b − Σ_t A_bt A_tt⁻¹ g_t),   δθ_t = −A_tt⁻¹(g_t + A_tb δb),
// so that an iteration costs one pass over the plots plus, per target, a banded factorisation:
// time and memory linear in the plots whatever the targets' number and length. Levenberg–Marquardt
// damps every diagonal entry by D_ii/μ (D = diag A clamped to [1e-6, 1e32], μ the trust radius),
// the step is accepted when the cost falls by more than 1e-3 of the model's prediction, and μ
// moves as in Ceres' LevenbergMarquardtStrategy. Biases leave the step clamped into their bounds.
//
// A target far off its linear model — a few plots and many parameters, a pass a few km from a
// radar, a manoeuvre its spline cannot follow — can raise its own cost by more than the step
// lowers every other's, and with one trust region for all the step is then rejected and every
// target damped for that one. So when a trial would be rejected, each target whose cost rose by
// more than 1 % of the step's predicted decrease has its trajectory re-fitted at the trial's biases
// (Levenberg–Marquardt on that trajectory alone, a few passes over its own plots), and the trial is
// judged again with them. The acceptance test is unchanged, so the solve still descends; where no
// trial is rejected the iteration is plain Levenberg–Marquardt.
//
// A robust loss ρ on each plot's ‖e‖² (Huber or Cauchy, as Ceres defines them) enters as the
// iteratively re-weighted form: weights ρ'(‖e‖²) on the plot's normal equations, cost ½Σρ; its
// stationary points are the robust estimate's.
//
// Determinism and threads: targets are cut into chunks by their plots (the cut depends on the data
// only); each chunk's sums are formed on its own and the chunks are added in order, so the answer
// is bit-identical for every thread count.
//
// Evaluations: each pass over the plots counts one on the Problem. A trial point is linearised
// where its cost is evaluated (one pass), so that an accepted step needs no second pass; a rejected
// one wastes the Jacobians, which is rare on these nearly quadratic problems. A pass that would
// exceed the limit is not made, and the solve stops there with the last accepted point.
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "regbench/core/problem.hpp"
#include "regbench/core/raw_plot_bound.hpp"

namespace regbench::raw_plot_lm {

enum class Loss { kNone, kHuber, kCauchy };

struct Options {
  int max_iterations = 100;
  double function_tolerance = 1e-10;   // |Δcost| ≤ tol · cost on an accepted step
  double parameter_tolerance = 1e-10;  // ‖δ‖ ≤ tol · (‖x‖ + tol)
  double gradient_tolerance = 1e-14;   // max |g| over the free parameters
  // Converged when the undamped step's bias part is below this many of its own σ: with the
  // trajectories eliminated, δb is where the linearised model puts the biases once every trajectory
  // has moved too, so that a trajectory still creeping (a weakly seen end of a track) no longer
  // costs passes over every plot. ‖δb‖ in the metric of the reduced system, the biases' information.
  // 0: off.
  double bias_tolerance_sigma = 0.0;
  Loss loss = Loss::kNone;
  double loss_scale = 3.0;             // in units of the whitened residual
  int threads = 1;
};

enum class Stop { kConverged, kIterations, kBudget, kFailed };

struct Summary {
  Stop stop = Stop::kFailed;
  int iterations = 0;
  int successful_steps = 0;
  double initial_cost = 0.0;  // ½ Σ ρ(‖e‖²)
  double final_cost = 0.0;
  long passes = 0;             // evaluations counted on the Problem
  int refitted_targets = 0;    // trajectories re-fitted at a trial's biases (a spoilt trial), summed over trials
  std::string reason;          // which test ended it, in words
  // The Gauss–Newton bias step (in σ, the metric of bias_tolerance_sigma) that ended the solve by
  // bias_tolerance_sigma; −1 when another test ended it.
  double final_bias_step_sigma = -1.0;
  // J_b over the layout's free components at the answer, with the plain Gaussian loss: the
  // raw-plot information under `tracks` (raw_plot_bound.hpp: the same Jacobi-scaled Schur
  // complement per target) from the normal equations the solver holds at its answer, without
  // another pass over the plots. Empty with a robust loss (its weights are not the information's)
  // and when the solve failed.
  Eigen::MatrixXd information;
  bool usable() const { return stop != Stop::kFailed; }
};

// The plots of each track as indices into the dataset's plots (one list per track, in the order
// of `tracks`; a target's plots go to its first track only), copied from the Problem's lists.
std::vector<std::vector<int>> plots_of_tracks(const Problem& problem, const std::vector<TargetTrajectory>& tracks);

// Solves from `tracks` and `bias` (the five components of every sensor; the layout says which
// move), both updated in place to the answer. `limit`: problem.evaluations() never exceeds it.
// `on_iteration` (optional) is called with the cost after every accepted step.
Summary solve(const Problem& problem, const std::vector<std::vector<int>>& plots,
              std::vector<TargetTrajectory>& tracks, std::vector<std::array<double, 5>>& bias,
              const Options& options, long limit, const std::function<void(double cost)>& on_iteration = {});

}  // namespace regbench::raw_plot_lm
