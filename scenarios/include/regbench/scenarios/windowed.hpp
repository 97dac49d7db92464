#pragma once
// Windowed registration: the recorded plots split into time windows, each window solved on its
// own, the windows fused, and two tests of whether the biases stayed constant.
//
// Windows. Window w covers measured plot times [t₀ + w·s, t₀ + w·s + W), W the window, s = W − O
// the step (O the overlap, 0 ≤ O < W), t₀ = ⌊t_min / s⌋·s (windows aligned to multiples of the
// step: hours of the day for W = 3600 s on time-of-day data). A target's plots within a window are
// that target's track there. Windows follow one another until one reaches past the last plot.
// Every window appears in the output: solved, or marked unobservable / empty with the reason
// (no common targets, a method that refused or failed, no covariance): never a silent gap.
//
// Fusion (per method, from the windows that gave a covariance C_w). A window's information is
// J_w = C_w⁻¹ on the parameters it knows (those with a finite σ), zero on the others. The fused
// estimate is b̂ = (Σ J_w)⁻¹ Σ J_w b_w with covariance (Σ J_w)⁻¹: the maximum-likelihood combination
// of independent Gaussian estimates. Overlapping windows share plots and are not independent, so
// fusion and the tests use every m-th window only, m = ⌈W / s⌉ (windows 0, m, 2m, …, which do not
// overlap); the others are reported but not fused (WINDOWS' "fused" flag says which).
//
// Consistency: χ² = Σ_w (b_w − b̂)ᵀ J_w (b_w − b̂), with Σ_w rank J_w − p degrees of freedom under
// constant biases (p parameters); its p-value P(χ²_dof > χ²). The biases are flagged as varying
// when p-value < α (the false-alarm rate, default 0.05).
//
// Change point: for every split k of the fused windows into [0, k) and [k, n), the two-segment
// likelihood ratio LR_k = (b̂_R − b̂_L)ᵀ (J_L⁻¹ + J_R⁻¹)⁻¹ (b̂_R − b̂_L), J_L, b̂_L the fusion of the
// left windows, J_R, b̂_R of the right (a split whose either side is singular is skipped). Under
// constant biases each LR_k is χ²_p; the statistic is max_k LR_k, detected above the χ²_p quantile
// at 1 − α/K (K the splits tried): Bonferroni, so that the false-alarm rate is at most α. A step
// between the windows k−1 and k, or inside either, makes LR_k largest: the step lies within
// [begin of window k−1, end of window k]. The step per parameter is b̂_R − b̂_L with σ from
// J_L⁻¹ + J_R⁻¹. These are the tests' stated rates; their actual false-alarm rate and power on
// the generator's drifts and steps are measured by Monte Carlo (tests/test_windowed.cpp).
#include <nlohmann/json.hpp>
#include <string>

#include "regbench/core/sensor.hpp"

namespace regbench::scenarios {

struct SolveRequest;  // solve.hpp, which holds a WindowOptions

// The options of a windowed solve (regbench solve --window, Python solve(window=…)).
struct WindowOptions {
  double window_s = 0.0;      // W > 0
  double overlap_s = 0.0;     // O, 0 ≤ O < W
  double false_alarm = 0.05;  // α of both tests, in (0, 0.5]

  double step_s() const { return window_s - overlap_s; }
};

// The one check of the options, for every interface: InputError naming "window", "overlap" or
// "false_alarm".
void check_window_options(const WindowOptions& options);

// The windowed solve of a dataset with the request's methods (each window as solve_recorded
// would set it up; solve_recorded calls it when request.windows is set): the "windowed"
// section of RESULT.json. Throws InputError naming "window" when
// the window is shorter than two revisits of some sensor (the median time between consecutive
// plots of one target by it), so that no track in a window could have two plots of that sensor.
nlohmann::json solve_windows(const Dataset& dataset, const SolveRequest& request, const WindowOptions& options);

}  // namespace regbench::scenarios
