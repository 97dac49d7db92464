#pragma once
// Tracking drifting biases: on one simulated trial, each method's estimate of b(t_k) at the end t_k
// of every time window, set against the posterior Cramér–Rao bound of a random-walk bias
// (posterior_bound.hpp, docs/bounds.md §7) — the comparison of sequential and windowed estimators
// that a constant-bias bound cannot judge.
//
// Windows. [t₀ + kW, t₀ + (k+1)W), t₀ = ⌊t_min / W⌋ W, no overlap: those of `solve --window W`
// (windowed.hpp), whose records give the windowed estimates. t_k is the window's end.
//
// Two ways of estimating b(t_k), per method:
//  - "window": the method on window k's plots alone (the windowed solve's record): a batch
//    estimate that takes the bias as constant over the window;
//  - "to_date": the method on every plot before t_k. For a filter (askf, ekf-bias with a walk)
//    this is its sequential estimate at t_k — the filter processes the plots in time order, so its
//    state after the plots before t_k is its answer on them; for a batch method it is a growing
//    window that takes the bias as constant since the start.
// The error is estimate − b(t_k), the truth at the window's end (Simulation::bias_at).
//
// The bound. Segment k's information I_k is the raw-plot Fisher information of window k's plots
// (raw_plot_bound.hpp) under the simulated motion (truth_bound.hpp), at the true biases: what those
// plots carry about b, each window's trajectories as its own nuisance. The walk's covariance per
// second Q = diag(q²) holds the trial's realised drift rate q of every free parameter (zero where
// the component does not drift). Then J_k = (J_{k−1}⁻¹ + Q W)⁻¹ + I_k (no prior), and
// posterior_sigma = √diag(J_k⁻¹); window_sigma = √diag(I_k⁻¹) is the bound of window k alone.
// Both recursions below approximate the exact posterior bound, in which every plot sees the bias
// at its own time; neither is proven to lie below it. posterior_sigma places each window's plots
// at its end, as if they all saw b(t_k): it credits a window with more than it knows about b(t_k),
// most where a window's information is large against the walk within it (q √W). spread_sigma
// spreads each window's information evenly over it (I_k / M at M = kSpreadSegments equally spaced
// times), which is exact in the limit of a window whose information arrives at an even rate.
// What neither credits is a target's trajectory known across windows (every window's
// trajectories are nuisance afresh); a filter whose target model spans windows (askf) could use
// that. The measured efficiencies (results/drift/tracking.md) show how close each is.
#include <cstdint>
#include <string>
#include <vector>

#include "regbench/scenarios/experiment/montecarlo.hpp"
#include "regbench/scenarios/experiment/scenario.hpp"
#include "regbench/scenarios/experiment/simulate.hpp"

namespace regbench::scenarios {

struct TrackingOptions {
  double window_s = 0.0;       // W > 0 (check_window_options)
  long max_evaluations = 1000000;
  double max_plots = kDefaultMaxPlots;  // simulate's limit
  WindowOptions::Names window_names{};  // the interface's names of the window and the methods

  // The windows as WindowOptions: W, no overlap, under window_names (no overlap, no shards).
  WindowOptions windows() const;
};

// The work of a trial's tracking (WindowWork): every method solves each window's plots and every
// plot up to the window's end, so the windows' solves are twice their count, and their plots the
// windows' own and those to date, Σ_k (n_k + Σ_{j≤k} n_j): quadratic in the number of windows.
WindowWork tracking_work(const WindowedSolve& windows);

// One estimate of b(t_k): per free parameter (layout order) the error and the method's σ (NaN
// where the method gave no estimate or no covariance; `message` says why).
struct TrackingEstimate {
  std::string method;  // MethodSpec::id()
  std::string mode;    // "window" or "to_date"
  std::vector<double> error, sigma;
  std::string message;
};

inline constexpr int kSpreadSegments = 10;

struct TrackingWindow {
  double end_s = 0.0;  // t_k: the window's end, or the trial's where the window reaches past it
  long plots = 0;      // window k's plots
  std::vector<double> truth, posterior_sigma, spread_sigma, window_sigma;
  std::vector<TrackingEstimate> estimates;  // per method: window, then to_date
};

struct TrialTracking {
  std::vector<std::string> parameters;  // "A.range", … (BiasLayout names)
  std::vector<double> walk_rate;        // q per parameter, per √s
  std::vector<TrackingWindow> windows;
};

// One trial of `spec` (its trial seed: simulate.hpp derive_seed), every method both ways.
TrialTracking track_trial(const ScenarioSpec& spec, std::uint64_t trial_seed, const std::vector<MethodSpec>& methods,
                          const TrackingOptions& options);

// tracking.csv: a header, then one row per window, method and mode of trial `trial` of grid
// point `grid_point`.
std::vector<std::string> tracking_columns(const std::vector<std::string>& parameters);
std::string tracking_rows(long grid_point, long trial, const TrialTracking& tracking);

}  // namespace regbench::scenarios
