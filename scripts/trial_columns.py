"""The column names of trials.csv and trace.csv for the scripts, each named once.

The names are those of scenarios/experiment/include/regbench/scenarios/experiment/trial_columns.hpp,
which the Monte Carlo driver writes and every C++ reader looks up; tests/test_trial_columns.py fails
when the two disagree (and checks the Python package's python/regbench/tidy.py the same way). What
the columns hold: docs/running.md §2. A per-parameter column is a prefix and the parameter's name:
ERR + "A.range" is "err_A.range".
"""

# One row per (grid point, trial, method), in this order.
GRID_POINT = "grid_point"
TRIAL = "trial"
SEED = "seed"
METHOD = "method"
STATUS = "status"  # ok | error (the method threw)
TERMINATION = "termination"
EVALUATIONS = "evaluations"
WALL_S = "wall_s"
OBJECTIVE = "objective"
RANK = "rank"
FULL_RANK = "full_rank"
CONDITION = "condition"
NORM_ERROR = "norm_error"
OBS_NORM_ERROR = "obs_norm_error"
RESIDUAL_RMS_BEFORE = "residual_rms_before_m"
RESIDUAL_RMS_AFTER = "residual_rms_after_m"
RESIDUAL_RMS_TRUTH = "residual_rms_truth_m"
PAIR_EPOCHS = "pair_epochs"
# The pair figures: a stage, "_", a figure ("before_range_mean_m", ...).
PAIR_STAGES = ("before", "after")
PAIR_FIGURES = ("range_mean_m", "range_rms_m", "azimuth_mean_deg", "azimuth_rms_deg")
MESSAGE = "message"

# Per-parameter prefixes.
TRUE = "true_"
EST = "est_"
ERR = "err_"
OBS_ERR = "obs_err_"
CRLB_SIGMA = "crlb_sigma_"
EPOCH_CRLB_SIGMA = "epoch_crlb_sigma_"
SD = "sd_"
TRUE_MIN = "true_min_"
TRUE_MAX = "true_max_"


def parameters(header):
    """The parameters' names in a trials.csv header, in their order (from the EST columns)."""
    return [c[len(EST):] for c in header if c.startswith(EST)]
