#pragma once
// The columns of trials.csv and trace.csv, each named once. The Monte Carlo driver writes them in
// the order of trial_columns() and trace_columns() (montecarlo.hpp); every C++ reader (the summary,
// merge and resume, the method comparison, the IOH export) looks them up by these names. The
// scripts take the same names from scripts/trial_columns.py, the Python package its prefixes and
// units from python/regbench/tidy.py; tests/test_trial_columns.py fails when either differs from
// this file. What they hold: docs/running.md §2.
// A per-parameter column is a prefix and the parameter's name ("err_" + "A.range").

namespace regbench::scenarios::columns {

// One row per (grid point, trial, method), in this order.
inline constexpr const char* kGridPoint = "grid_point";
inline constexpr const char* kTrial = "trial";
inline constexpr const char* kSeed = "seed";
inline constexpr const char* kMethod = "method";
inline constexpr const char* kStatus = "status";            // ok | error (the method threw)
inline constexpr const char* kTermination = "termination";
inline constexpr const char* kEvaluations = "evaluations";
inline constexpr const char* kWallS = "wall_s";             // the only timing column
inline constexpr const char* kObjective = "objective";
inline constexpr const char* kRank = "rank";
inline constexpr const char* kFullRank = "full_rank";
inline constexpr const char* kCondition = "condition";
inline constexpr const char* kNormError = "norm_error";
inline constexpr const char* kObsNormError = "obs_norm_error";
inline constexpr const char* kResidualRmsBefore = "residual_rms_before_m";
inline constexpr const char* kResidualRmsAfter = "residual_rms_after_m";
inline constexpr const char* kResidualRmsTruth = "residual_rms_truth_m";
inline constexpr const char* kPairEpochs = "pair_epochs";
// The pair figures (the paper's Eq. 19-20 for sensors 0 and 1): stage "before" or "after", then
// one of kPairFigures: "before_range_mean_m", ...
inline constexpr const char* kPairStages[] = {"before", "after"};
inline constexpr const char* kPairFigures[] = {"range_mean_m", "range_rms_m", "azimuth_mean_deg",
                                               "azimuth_rms_deg"};
inline constexpr const char* kMessage = "message";          // last

// Per parameter, after the fixed columns: these seven for each parameter in turn, then, where some
// bias varies in time, kTrueMin and kTrueMax for each; trace.csv has kErr for each.
inline constexpr const char* kTrue = "true_";
inline constexpr const char* kEst = "est_";
inline constexpr const char* kErr = "err_";
inline constexpr const char* kObsErr = "obs_err_";
inline constexpr const char* kCrlbSigma = "crlb_sigma_";
inline constexpr const char* kEpochCrlbSigma = "epoch_crlb_sigma_";
inline constexpr const char* kSd = "sd_";
inline constexpr const char* kTrueMin = "true_min_";
inline constexpr const char* kTrueMax = "true_max_";

}  // namespace regbench::scenarios::columns
