#pragma once
// The raw-plot bound (docs/bounds.md §3): the Fisher information of the free biases b from the raw plots,
// with every target's trajectory parameters θ_t as nuisance.
//
// With the whitened residuals e_j of raw_plots.hpp (unit Gaussian noise), F_b = ∂e/∂b and
// F_t = ∂e/∂θ_t stacked over the plots of target t, the full information is block-arrowhead: the
// targets' θ blocks touch each other nowhere, so the Schur complement separates per target,
//     J_b = Σ_t ( F_bᵀF_b − F_bᵀF_t (F_tᵀF_t)⁻¹ F_tᵀF_b ),
// summed over every raw plot once (no interpolation, no epochs). The derivatives are taken at the
// given biases and trajectories (the bound of a nonlinear model is local). Rank, condition, CRLB
// and the words for null and weak directions come from observability.hpp (analyse_information).
//
// Why the epoch model's bound (observability.hpp) is not a bound on asynchronous scans: its epochs
// interpolate each plot into several aligned samples, and its 1/n_present weight counts each plot
// once only when all sensors scan at the same epochs; with unequal rates the interpolated samples
// are also correlated, so its information is that of a pseudo-likelihood, not of the data.
//
// A plot with no trajectory (its target missing from `trajectories`) is left out. Directions of θ
// that no plot determines (a spline interval without plots) carry no bias information; a relative
// ridge of 1e-12 on the Jacobi-scaled F_tᵀF_t keeps them from breaking the solve.
#include "regbench/core/eigen_abi.hpp"
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "regbench/core/observability.hpp"
#include "regbench/core/problem.hpp"
#include "regbench/core/trajectory.hpp"

namespace regbench {

// One target's trajectory: its model and the parameters the derivatives are taken at.
struct TargetTrajectory {
  int target = 0;  // Plot::target
  TrajectoryModel model;
  std::vector<double> params;
};

// A trajectory known only as a function x(τ; θ) (the simulator's own motion models), for the bound:
// at a true time τ it gives the position, the velocity and ∂x/∂θ (3 × num_parameters).
struct LocalTrajectory {
  int target = 0;
  int num_parameters = 0;
  std::function<void(double tau, Vec3* x, Vec3* velocity, Eigen::MatrixXd* d_params)> at;
};

struct RawPlotBound {
  Observability information;               // J_b and everything derived from it
  std::vector<TargetTrajectory> trajectories;
  int plots_used = 0;
  std::string model;                       // in words, e.g. the knot rule
};

// J_b of the raw plots of `data` (placements from data.placements()) under `trajectories`.
// `threads`: targets in parallel; the terms are summed in target order, the same J_b for any count.
Eigen::MatrixXd raw_plot_information(const Dataset& data, const std::vector<SensorPlacement>& placements,
                                     const BiasLayout& layout, const Biases& at,
                                     const std::vector<TargetTrajectory>& trajectories,
                                     int* plots_used = nullptr, int threads = 1);

// The same for trajectories given as functions; a target in both lists is taken from `local`.
Eigen::MatrixXd raw_plot_information(const Dataset& data, const std::vector<SensorPlacement>& placements,
                                     const BiasLayout& layout, const Biases& at,
                                     const std::vector<TargetTrajectory>& trajectories,
                                     const std::vector<LocalTrajectory>& local, int* plots_used = nullptr,
                                     int threads = 1);

// The same over a Problem's dataset, with its per-target plot lists (Problem::plots_by_target).
Eigen::MatrixXd raw_plot_information(const Problem& problem, const Biases& at,
                                     const std::vector<TargetTrajectory>& trajectories,
                                     const std::vector<LocalTrajectory>& local = {}, int* plots_used = nullptr,
                                     int threads = 1);

RawPlotBound raw_plot_bound(const Problem& problem, const Biases& at,
                            std::vector<TargetTrajectory> trajectories, std::string model_words,
                            const ObservabilityOptions& options = {},
                            const std::vector<LocalTrajectory>& local = {}, int threads = 1);


// Each target's plots, corrected by `at` (range, angles, gain and the clock offset: true time
// t − b_t), in the common frame: the data a trajectory is fitted to.
struct CorrectedTrack {
  int target = 0;
  std::vector<std::vector<double>> times_by_sensor;  // true times per sensor (for the knot rule)
  std::vector<double> times;
  std::vector<Vec3> points;
};
// Targets converted in parallel with `threads`; the same tracks for every count. `by_target`: the
// dataset's plots_by_target, where the caller has it.
std::vector<CorrectedTrack> corrected_tracks(const Problem& problem, const Biases& at, const PlotsByTarget& by_target,
                                             int threads = 1);
std::vector<CorrectedTrack> corrected_tracks(const Problem& problem, const Biases& at, int threads = 1);

// A cubic B-spline per target with the knot rule of trajectory.hpp, fitted by linear least squares
// to the target's corrected plots. knot_spacing_s > 0 overrides the rule. `start` (optional):
// trajectories at `at` (an estimator's); a target whose trajectory the spline contains exactly
// (embed_trajectory: constant velocity, or a spline the rule's subdivides) takes it instead of the fit.
std::vector<TargetTrajectory> fitted_spline_trajectories(const Problem& problem, const Biases& at,
                                                         const KnotRule& rule = {},
                                                         double knot_spacing_s = 0.0, int threads = 1,
                                                         const std::vector<TargetTrajectory>* start = nullptr);
// The words for the knot rule and the spacings chosen, for reports.
std::string describe_spline_trajectories(const std::vector<TargetTrajectory>& trajectories,
                                         const KnotRule& rule, double knot_spacing_s = 0.0);

// The raw-plot bound under the knot rule's spline (what `regbench solve` reports as
// `crlb_knot_rule_spline`), at fitted_spline_trajectories(…, start).
RawPlotBound spline_raw_plot_bound(const Problem& problem, const Biases& at, const KnotRule& rule = {},
                                   double knot_spacing_s = 0.0, const ObservabilityOptions& options = {},
                                   int threads = 1, const std::vector<TargetTrajectory>* start = nullptr);

// Gauss–Newton on one target's raw-plot residuals with the biases fixed at `at`, from tr.params;
// returns the whitened residual sum of squares Σ‖e‖² at the end and sets *rows to the residual count.
// The normal matrix is banded (banded_spd.hpp): each iteration is linear in the target's plots.
// `plots`: the target's plots (plots_by_target); the first form builds that index itself.
double refine_trajectory(const Problem& problem, const Biases& at, TargetTrajectory& tr, int* rows,
                         int iterations = 8);
double refine_trajectory(const Problem& problem, const Biases& at, TargetTrajectory& tr,
                         const std::vector<int>& plots, int* rows, int iterations = 8);
// refine_trajectory's steps (at most `steps`, fewer once converged) for a start, where the final χ²
// is not wanted: without the pass that would only measure it.
void improve_trajectory(const Problem& problem, const Biases& at, TargetTrajectory& tr,
                        const std::vector<int>& plots, int steps);

// The passes a model selection made at the embedding of a target's fit in the next candidate
// (selected_trajectories), kept so that a second selection at the same biases from the same
// trajectories — the bound's, at its own quantile, after the estimator's — takes them instead of
// passing over the plots again. An entry matches on the target, both models and the parameters
// exactly; the biases must be equal too. A miss costs only the pass it would have spared.
struct SelectionPasses {
  struct Entry {
    TrajectoryModel from, to;
    std::vector<double> params;  // of `from`, where the pass was taken
    double chi2 = 0.0;           // Σ‖e‖² there
    int rows = 0;
    double predicted_decrease = 0.0;
    Eigen::VectorXd step;        // the Gauss–Newton step of `to` from the embedding
  };
  Biases at;
  std::map<int, std::vector<Entry>> by_target;
};

// The trajectory model per target by the data (model selection with the biases held at `at`):
// among the nested candidates constant velocity ⊂ cubic B-spline of 1 interval ⊂ 2 ⊂ 4 ⊂ … (halving
// the knot spacing keeps the old knots, so each contains the previous), down to
// `densest_plots_per_interval` plots of every sensor per interval, the first that
//   (a) the plots do not reject: residual Σ‖e‖² ≤ χ²_{rows − params}(acceptance), and
//   (b) the next denser candidate does not improve significantly: the drop of Σ‖e‖² ≤
//       χ²_{Δparams}(acceptance) (the likelihood-ratio test of nested Gaussian models),
// else the densest. (b) keeps a manoeuvre's systematic misfit, which (a) alone can miss on long
// tracks, out of the biases. The words say what was chosen. The walk costs one pass over a
// target's plots per candidate: one Gauss–Newton linearisation of c + 1 at c's fit embedded exactly
// (embed_trajectory) gives c's Σ‖e‖² there (the same residuals), the first-order gain of c + 1
// (gᵀA⁻¹g) and its step, whose point is c + 1's fit, measured by the next pass; a step whose
// measured Σ‖e‖² misses the predicted one, and the densest candidate, are refined to convergence
// (refine_trajectory). A candidate with neither a start nor an embedding starts from the linear
// least-squares fit to the corrected plots.
// `start` (optional): trajectories at `at` already fitted by the caller (ml-track's answer). A
// candidate of the same model starts from it; when it is CV, one linearisation of the 1-interval
// spline at its embedding gives the CV χ² and the spline's gain to first order, and a clear accept
// (gain ≤ 0.9 × the threshold, CV not rejected) ends the selection there in one pass over the plots.
// `none_accepted` (optional, per returned trajectory): 1 where every candidate was rejected by its
// χ² and the densest was returned by default (a sign that the biases at `at` are still off).
struct ModelSelection {
  KnotRule knots;                      // the knot rule (for reports)
  int densest_plots_per_interval = 2;  // the densest candidate: every sensor ≥ this per interval
  double acceptance = 0.99;
  int threads = 1;                     // targets selected in parallel; the outcome is the same
  const SelectionPasses* reuse = nullptr;  // optional: passes of an earlier selection to take
  SelectionPasses* record = nullptr;       // optional: where this selection's passes are kept
};
std::vector<TargetTrajectory> selected_trajectories(const Problem& problem, const Biases& at,
                                                    const ModelSelection& selection, std::string* words,
                                                    const std::vector<TargetTrajectory>* start = nullptr,
                                                    std::vector<char>* none_accepted = nullptr);
// `start` (optional): trajectories at `at` (an estimator's own), where the selection starts;
// `start_information` (optional): J_b at `at` under `start`. J_b is a sum over targets, so where the
// selection keeps `start` for targets holding most of the plots, only the others' terms are taken again:
// J_b = start_information − Σ_changed J_t(start) + Σ_changed J_t(selected).
RawPlotBound selected_raw_plot_bound(const Problem& problem, const Biases& at,
                                     const ModelSelection& selection = {},
                                     const ObservabilityOptions& options = {},
                                     const std::vector<TargetTrajectory>* start = nullptr,
                                     const Eigen::MatrixXd* start_information = nullptr);

}  // namespace regbench
