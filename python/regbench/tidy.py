"""A run directory (``regbench run``, ``regbench paper``, Python ``run(out=...)``) as tidy pandas
DataFrames: one observation a row, one variable a column, every number with its unit.

``load(DIR)`` reads ``run.json``, ``trials.csv`` and ``summary.json`` (the files docs/running.md §2
describes) and returns a ``Run`` with

- ``trials``: one row per grid point, trial, method and parameter (``A.range``): the sensor, the
  component, its ``unit`` and ``true``, ``estimate``, ``error``, ``obs_error``, ``crlb_sigma``,
  ``epoch_crlb_sigma``, ``sd`` (the method's own σ; NaN without one); the trial's status and
  termination; the grid point's sweep values as one column per axis;
- ``outcomes``: one row per grid point, trial and method: its scalars (evaluations, wall_s,
  norm_error, residual RMS, …), with their units in ``outcomes.attrs["units"]``;
- ``summary``: one row per grid point, method and parameter: ``rmse`` with its bootstrap 95 %
  interval (``rmse_low``, ``rmse_high``), ``crlb_sigma``, ``efficiency`` (RMSE / bound),
  ``mean_error``, ``n`` and the ``unit``;
- ``config``: run.json as a dict;
- ``trace``: one row per grid point, trial, method and checkpoint of the anytime trace (trace.csv;
  None where the directory has none, as committed results): ``evaluations``, ``objective`` (the
  method's own objective at its incumbent, the point it would return if stopped) and that
  incumbent's true error, ``norm_error`` and ``obs_norm_error`` in bound σ (docs/running.md §2,
  "best so far"), units in ``trace.attrs["units"]``; the per-parameter errors stay in trace.csv.

Units follow docs/conventions.md: range m, azimuth and elevation deg, range gain 1 (a ratio),
clock offset s; errors and σ carry their parameter's unit; ``norm_error`` and ``obs_norm_error``
are in bound σ (the error normalised by the raw-plot bound).
"""
import csv
import json
import os
from dataclasses import dataclass, field
from typing import Optional

import pandas as pd

from . import _regbench
from ._regbench import InputError

COMPONENT_UNITS = {"range": "m", "azimuth": "deg", "elevation": "deg", "range_gain": "1", "time": "s"}

# trials.csv's per-parameter columns: prefix → the long frame's column.
_PARAMETER_COLUMNS = [("true_min_", "true_min"), ("true_max_", "true_max"), ("true_", "true"),
                      ("est_", "estimate"), ("err_", "error"), ("obs_err_", "obs_error"),
                      ("crlb_sigma_", "crlb_sigma"), ("epoch_crlb_sigma_", "epoch_crlb_sigma"), ("sd_", "sd")]

# Units of trials.csv's scalar columns (those not listed are labels or counts without a unit).
OUTCOME_UNITS = {
    "evaluations": "evaluations", "wall_s": "s", "objective": "the method's objective", "rank": "1",
    "full_rank": "1", "condition": "1", "norm_error": "bound sigma", "obs_norm_error": "bound sigma",
    "residual_rms_before_m": "m", "residual_rms_after_m": "m", "residual_rms_truth_m": "m",
    "pair_epochs": "epochs",
    "before_range_mean_m": "m", "before_range_rms_m": "m", "before_azimuth_mean_deg": "deg",
    "before_azimuth_rms_deg": "deg", "after_range_mean_m": "m", "after_range_rms_m": "m",
    "after_azimuth_mean_deg": "deg", "after_azimuth_rms_deg": "deg",
}


@dataclass
class Run:
    trials: pd.DataFrame
    outcomes: pd.DataFrame
    summary: pd.DataFrame
    config: dict = field(default_factory=dict)
    trace: Optional[pd.DataFrame] = None


def _split_parameter(name):
    sensor, _, component = name.rpartition(".")
    return sensor, component, COMPONENT_UNITS.get(component, "")


def _grid_axes(config):
    """One row per grid point: its index and one column per sweep axis (the axis's name)."""
    rows = []
    for g in config.get("grid_points", []):
        row = {"grid_point": g["index"], "grid_label": g.get("label", "")}
        for v in g.get("values", []):
            row[v["parameter"]] = v["value"]
        rows.append(row)
    return pd.DataFrame(rows) if rows else pd.DataFrame({"grid_point": [0], "grid_label": [""]})


def _parameter_rows(wide, parameters, keys):
    """trials.csv's per-parameter columns stacked: one row per (keys…, parameter)."""
    parts = []
    for p in parameters:
        part = wide[keys].copy()
        part["parameter"] = p
        part["sensor"], part["component"], part["unit"] = _split_parameter(p)
        for prefix, column in _PARAMETER_COLUMNS:
            if prefix + p in wide.columns:
                part[column] = wide[prefix + p].to_numpy()
        parts.append(part)
    return pd.concat(parts, ignore_index=True)


def _summary_table(path):
    """summary.json's rows (_summary_rows); a file that is not JSON, or a field of the wrong type or
    missing, is an InputError naming the file."""
    try:
        with open(path) as f:
            return _summary_rows(json.load(f))
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as e:
        what = f"not a regbench summary ({type(e).__name__}: {e})"
        err = InputError(f"{path}: {what}")
        err.file, err.line, err.field, err.message = path, 0, "", what
        raise err from None


def _summary_rows(summary):
    rows = []
    for g in summary.get("grid_points", []):
        for m in g.get("methods", []):
            for p in m.get("parameters", []):
                sensor, component, unit = _split_parameter(p["parameter"])
                ci = p.get("rmse_ci95") or [None, None]
                rows.append({"grid_point": g["index"], "method": m["method"], "parameter": p["parameter"],
                             "sensor": sensor, "component": component, "unit": unit,
                             "rmse": p.get("rmse"), "rmse_low": ci[0], "rmse_high": ci[1],
                             "crlb_sigma": p.get("crlb_sigma"), "epoch_crlb_sigma": p.get("epoch_crlb_sigma"),
                             "efficiency": p.get("efficiency"), "mean_error": p.get("mean_error"),
                             "method_sigma_median": p.get("method_sigma_median"), "n": p.get("n")})
    return pd.DataFrame(rows)


# trials.csv's text columns; every other column is a number, "nan" where there is none.
_TEXT_COLUMNS = ("method", "status", "termination", "message")


# trace.csv's scalar columns (the per-parameter err_ columns are left to the file) and their units.
TRACE_UNITS = {"evaluations": "evaluations", "objective": "the method's objective", "norm_error": "bound sigma",
               "obs_norm_error": "bound sigma"}


def _read_trials_csv(path):
    """trials.csv (or trace.csv) with its text read as written (a label such as "NA" stays a label)
    and every other column numeric, a failed method's "nan" cells as NaN (not strings)."""
    with open(path, newline="") as f:
        header = next(csv.reader(f), [])
    numeric = [c for c in header if c not in _TEXT_COLUMNS]
    return pd.read_csv(path, float_precision="round_trip", keep_default_na=False,
                       na_values={c: ["", "nan", "-nan"] for c in numeric},
                       dtype={c: str for c in _TEXT_COLUMNS if c in header})


def load(directory):
    """The run in DIR as a ``Run`` (trials, outcomes, summary, config); see the module's text."""
    directory = os.fspath(directory)
    for name in ("run.json", "trials.csv", "summary.json"):
        if not os.path.isfile(os.path.join(directory, name)):
            raise FileNotFoundError(f"{directory}: no {name} (not a finished regbench run directory)")
    # run.json, trials.csv and trace.csv checked as merge checks them: a damaged field, a cut or
    # malformed record, a method's row twice or missing is an InputError naming the file, line and field.
    config = json.loads(_regbench.read_run_json(os.path.join(directory, "run.json")))
    _regbench.check_finished_run(directory)
    wide = _read_trials_csv(os.path.join(directory, "trials.csv"))
    parameters = config["parameters"]
    axes = _grid_axes(config)
    keys = ["grid_point", "trial", "seed", "method", "status", "termination"]
    trials = _parameter_rows(wide, parameters, keys).merge(axes, on="grid_point", how="left")
    per_parameter = {prefix + p for p in parameters for prefix, _ in _PARAMETER_COLUMNS}
    outcomes = wide[[c for c in wide.columns if c not in per_parameter]].merge(axes, on="grid_point", how="left")
    outcomes.attrs["units"] = {c: u for c, u in OUTCOME_UNITS.items() if c in outcomes.columns}
    table = _summary_table(os.path.join(directory, "summary.json"))
    if not table.empty:
        table = table.merge(axes, on="grid_point", how="left")
    trace = None
    if os.path.isfile(os.path.join(directory, "trace.csv")):
        steps = _read_trials_csv(os.path.join(directory, "trace.csv"))
        trace = steps[["grid_point", "trial", "method", *TRACE_UNITS]].merge(axes, on="grid_point", how="left")
        trace.attrs["units"] = dict(TRACE_UNITS)
    return Run(trials=trials, outcomes=outcomes, summary=table, config=config, trace=trace)
