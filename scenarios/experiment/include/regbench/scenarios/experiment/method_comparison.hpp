#pragma once
// Paired comparison of methods on the same trials (`regbench compare`), from trials.csv alone.
//
// A Monte Carlo run gives every method the same trials (the trial seed is derive_seed(S, g, t),
// whatever the method), so two methods' errors on one trial are a pair: the comparison is paired,
// and the trial-to-trial spread of the geometry and the noise, which both methods share, cancels.
// Trials of several run directories pair by their seed, and the pair is refused unless the true
// biases agree (the same scenario and trial). A method label already taken by an earlier directory
// is named label@DIR (the same method run twice, e.g. with other options, compares too).
//
// For each method against the reference, at each grid point, per bias component p and for the total
// (obs_norm_error, the per-trial error on the observable subspace in bound σ units):
//  - the error ratio  r = RMS_t(e_m,t) / RMS_t(e_ref,t)  over the trials where both have an answer
//    (r < 1: the method's error is smaller), with a 95 % percentile bootstrap interval that resamples
//    the trials as pairs (2000 resamples, a fixed seed per grid point, method and component);
//  - the two-sided Wilcoxon signed-rank test of the paired differences |e_m,t| − |e_ref,t|;
//  - a verdict in words. The components of one method are a family of tests, so the verdict uses
//    Holm's step-down adjustment of their p-values (the total is tested on its own): "smaller" or
//    "larger" when the adjusted p is below alpha, the ratio's interval excludes 1 and both point
//    the same way; "smaller/larger RMS only" when only the interval excludes 1 (a few trials make
//    the difference); "smaller/larger in most trials, RMS not significantly" when only the test
//    holds; "no significant difference" otherwise; "too few pairs" below 6 pairs (the smallest n
//    whose exact two-sided signed-rank p can fall below 0.05 is 6).
// The default reference is the most efficient method: the smallest RMS of obs_norm_error over all
// its trials, among the methods that never failed (all methods when every one failed somewhere).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "regbench/scenarios/experiment/report.hpp"

namespace regbench::scenarios {

struct MethodComparisonOptions {
  std::string reference;        // empty: the most efficient method
  double alpha = 0.05;          // the verdict's significance level
  int resamples = 2000;         // bootstrap resamples of the ratio's interval
};

struct PairedComponent {
  std::string parameter;        // "A.range", or "total" (obs_norm_error)
  long pairs = 0;               // trials where both methods have a finite error
  double ratio = 0.0;           // RMS ratio, method over reference
  Interval ratio_ci;            // 95 % percentile bootstrap interval
  SignedRankTest test;          // on |e_m| − |e_ref|
  double p_adjusted = 1.0;      // Holm over the method's components (the total: its own p)
  std::string verdict;          // "smaller", "larger", "no significant difference", … (above)
};

struct PairedMethod {
  std::string method;
  long trials = 0;              // trials both methods ran (in any of the run directories)
  long unpaired = 0;            // of them, those where one of the two has no answer (left out)
  std::vector<PairedComponent> components;  // the run's parameters in order, then "total"
};

struct PairedGridPoint {
  long index = 0;
  std::string label;
  std::vector<PairedMethod> methods;  // every method but the reference, in the runs' order
};

struct MethodComparisonReport {
  std::string reference;
  bool reference_chosen = false;      // true when chosen as the most efficient
  std::vector<std::string> parameters;
  std::vector<std::string> methods;   // every method of the runs, in order
  std::vector<std::string> sources;   // the run directories
  std::vector<PairedGridPoint> grid_points;
};

// Reads trials.csv of each run directory (trace.csv is not needed), pairs the trials by seed and
// compares every method with the reference. Throws InputError for a missing or malformed file, a
// method's row repeated or missing for a trial (a damaged trials.csv), runs of different parameters, a seed whose true biases differ between runs, a directory given twice,
// or an unknown reference (the message lists the methods).
MethodComparisonReport compare_methods(const std::vector<std::string>& run_dirs,
                                       const MethodComparisonOptions& options = {});

// Percentile bootstrap interval of RMS(a) / RMS(b) over pairs (a_i, b_i) resampled together.
Interval bootstrap_rms_ratio_interval(const std::vector<double>& a, const std::vector<double>& b,
                                      std::uint64_t seed, int resamples = 2000, double alpha = 0.05);
// Holm's step-down adjusted p-values, in the order given.
std::vector<double> holm_adjust(const std::vector<double>& p_values);

nlohmann::json to_json(const MethodComparisonReport& report);
// The report in words: per grid point a table (method, component, ratio [CI], p, verdict) and one
// sentence per method.
std::string comparison_markdown(const MethodComparisonReport& report);

}  // namespace regbench::scenarios
