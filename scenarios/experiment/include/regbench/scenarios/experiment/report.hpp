#pragma once
// Reports of a Monte Carlo run: summary.json and summary.md computed from trials.csv and trace.csv
// (so a summary recomputed after resume or merge is the same as one computed in one go), and the
// statistics behind them.
//
// Per grid point and method (rows with status "ok"; a method that threw counts as a failure and
// has no estimate):
//  - per parameter: RMSE of (estimate − truth) over trials with a 95 % percentile bootstrap
//    interval (2000 resamples, fixed seed per grid point / method / parameter), the mean error,
//    the CRLB σ (√ of the mean over trials of the CRLB variance at the truth), the efficiency
//    RMSE / CRLB σ (1 = efficient), the RMSE of the observable-subspace error where any trial is
//    rank-deficient, and the median of the method's own σ where it reports a covariance;
//  - the residual RMS before, after and at the truth (medians), the paper's Eq. 19–20 figures
//    (medians of the signed figures and of their magnitudes), runtime median and IQR, evaluations,
//    the wall time per evaluation (median of wall_s / evaluations), the failure rate (threw or did
//    not converge);
//  - against the reference method (paper-ga, when it ran): on each trial's total normalised
//    observable error (obs_norm_error), the win rate (ties count one half), the median paired
//    difference and the two-sided Wilcoxon signed-rank p-value;
//  - the anytime curve: at 1, 2, 5, 10, … evaluations the median over trials of the normalised
//    error of the method's incumbent (its best point by its own objective, trace.csv's row at or
//    before the checkpoint): the one "best so far" of the anytime, ERT and ECDF figures and the
//    IOH export (ioh.hpp). The error itself may rise when the incumbent moves;
//  - with windows (`run --window`, trials.csv's window_* columns): the window tests' measured
//    rates (`window_tests`), per run the fraction of trials in which the χ² test flags varying
//    biases and in which the change-point test detects a step, each with its Wilson interval, and
//    per window boundary the fraction of trials whose detected split lies there (where the step
//    was put), so that a sweep over drift or step sizes reports the tests' false-alarm rate and
//    power directly. Absent from runs without windows.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regbench/core/statistics.hpp"
#include "regbench/scenarios/io/csv_table.hpp"

namespace regbench::scenarios {

// ---- statistics ---------------------------------------------------------------------------------
// quantile and median: regbench/core/statistics.hpp.
double rms(const std::vector<double>& values);

struct Interval {
  double lo = 0.0, hi = 0.0;
};
// An interval from fewer trials than this is flagged wherever one is shown: summary.md, compare's
// report and every figure (scripts/plot_axes.py's FEW_TRIALS is the same number; the rule is in
// docs/running.md §13). A percentile bootstrap from so few trials covers less than its nominal
// 95 % (the resamples hold few distinct values) and its width is itself uncertain.
inline constexpr long kFewTrials = 20;
// The warning for intervals from `trials` trials; empty from kFewTrials on. `whose` names them when
// they are not every method's ("gls answered 5 of 20 at grid point 1").
std::string few_trials_warning(long trials, const std::string& whose = "");

// Percentile bootstrap interval (1 − alpha) of the RMS of `values`.
Interval bootstrap_rms_interval(const std::vector<double>& values, std::uint64_t seed,
                                int resamples = 2000, double alpha = 0.05);

// The 95 % Wilson score interval of a binomial proportion k / n (NaN for n = 0): the interval of
// a measured alarm rate, which unlike p ± 1.96 √(p(1−p)/n) stays inside [0, 1] and is not empty
// at k = 0 or k = n.
Interval wilson_interval(long k, long n);

struct SignedRankTest {
  int n = 0;            // non-zero differences
  int zeros = 0;        // dropped zero differences (Wilcoxon's treatment)
  double w_plus = 0.0;  // sum of the ranks of the positive differences (ties: average ranks)
  double p_value = 1.0; // two-sided
  bool exact = false;   // exact null distribution (n ≤ 50, conditional on the ties) or normal
                        // approximation with tie correction and continuity correction
};
SignedRankTest wilcoxon_signed_rank(const std::vector<double>& differences);

// ---- summary ------------------------------------------------------------------------------------
// trials_csv, trace_csv: a run directory's finished files (trace rows of a trial in order of
// evaluations), read one record at a time; of each trial only the cells the statistics use are
// kept. run: the run.json object (methods, trials, seed, grid points). observability: per grid
// point an object written into the summary as is (may be empty).
nlohmann::json summarise(const std::string& trials_csv, const std::string& trace_csv,
                         const nlohmann::json& run, const std::vector<nlohmann::json>& observability);
std::string summary_markdown(const nlohmann::json& summary);

// Reference method of the paired comparison.
inline constexpr const char* kReferenceMethod = "paper-ga";

}  // namespace regbench::scenarios
