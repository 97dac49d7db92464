"""regbench.load (tidy frames with units), method options in run(), run(out=...)'s output check,
and simulate seeded as run is."""
import json
import math
import os

import numpy as np
import pandas as pd
import pytest

import regbench

METHODS = ["ls-linear", "paper-ga"]
GA_SMALL = {"paper-ga": {"population": 16, "generations": 10}}


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "noise"
    trials, summary = regbench.run("noise-sweep", trials=2, threads=1, methods=METHODS, options=GA_SMALL, out=out)
    return out, trials, summary


def test_load_gives_one_row_per_trial_method_and_parameter_with_units(small_run):
    out, wide, summary = small_run
    run = regbench.load(out)
    parameters = run.config["parameters"]
    grid = len(run.config["grid_points"])
    assert len(run.trials) == grid * 2 * len(METHODS) * len(parameters)
    assert set(run.trials.unit) == {"m", "deg"}  # noise-sweep estimates range and azimuth
    assert (run.trials.loc[run.trials.component == "range", "unit"] == "m").all()
    # The long frame holds the wide file's numbers, exactly.
    for p in parameters:
        rows = run.trials[run.trials.parameter == p].sort_values(["grid_point", "trial", "method"])
        ref = wide.sort_values(["grid_point", "trial", "method"])
        np.testing.assert_array_equal(rows.estimate.to_numpy(), ref["est_" + p].to_numpy())
        np.testing.assert_array_equal(rows.error.to_numpy(), ref["err_" + p].to_numpy())
    # The sweep axis is a column of its own, the same value on every row of a grid point.
    assert "noise_scale" in run.trials.columns
    assert run.trials.groupby("grid_point").noise_scale.nunique().eq(1).all()
    assert run.outcomes.attrs["units"]["wall_s"] == "s"
    assert len(run.outcomes) == grid * 2 * len(METHODS)
    # summary: per grid point, method and parameter, with the interval around the RMSE.
    assert len(run.summary) == grid * len(METHODS) * len(parameters)
    ok = run.summary.dropna(subset=["rmse_low", "rmse_high"])
    assert (ok.rmse_low <= ok.rmse).all() and (ok.rmse <= ok.rmse_high).all()
    ratio = run.summary.rmse / run.summary.crlb_sigma
    np.testing.assert_allclose(ratio, run.summary.efficiency, rtol=1e-12)


def test_run_options_reach_the_method(small_run):
    out, _, _ = small_run
    config = json.loads((out / "run.json").read_text())
    ga = [m for m in config["methods"] if m["name"] == "paper-ga"][0]
    assert ga["options"] == GA_SMALL["paper-ga"]
    # 16 × (10 + 1) evaluations at most: the budget of those options, not the default's.
    run = regbench.load(out)
    assert run.outcomes[run.outcomes.method == "paper-ga"].evaluations.max() <= 16 * 11


def test_run_options_for_a_method_not_in_the_run_are_an_error():
    with pytest.raises(regbench.InputError, match="no method named 'gls'"):
        regbench.run("crossing", trials=1, threads=1, methods=["ls-linear"], options={"gls": {}})
    with pytest.raises(regbench.InputError, match=r"paper-ga.population.: value 1 outside \[2, 1e6\]"):
        regbench.run("crossing", trials=1, threads=1, methods=["paper-ga"], options={"paper-ga": {"population": 1}})


def test_run_out_never_replaces_a_file_or_a_non_empty_directory(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    with pytest.raises(regbench.InputError, match="not a directory"):
        regbench.run("crossing", trials=1, threads=1, methods=["ls-linear"], out=victim)
    with pytest.raises(regbench.InputError, match="not a directory"):
        regbench.run("crossing", trials=1, threads=1, methods=["ls-linear"], out=victim, force=True)
    assert victim.read_text() == "keep me"
    full = tmp_path / "full"
    full.mkdir()
    (full / "notes.txt").write_text("mine")
    with pytest.raises(regbench.InputError, match="not empty"):
        regbench.run("crossing", trials=1, threads=1, methods=["ls-linear"], out=full)
    assert sorted(os.listdir(full)) == ["notes.txt"]
    regbench.run("crossing", trials=1, threads=1, methods=["ls-linear"], out=full, force=True)
    assert (full / "trials.csv").exists() and (full / "notes.txt").read_text() == "mine"


def test_simulate_defaults_to_the_scenarios_run_seed():
    with open(os.path.join(os.path.dirname(regbench.__file__), "..", "..", "share", "regbench",
                           "presets", "crossing.json")) as f:
        spec = json.load(f)
    spec["run"] = {"seed": 7}
    _, p_default, t_default = regbench.simulate(spec)
    _, p_seven, t_seven = regbench.simulate(spec, seed=7)
    _, p_one, _ = regbench.simulate(spec, seed=1)
    pd.testing.assert_frame_equal(p_default, p_seven, check_exact=True)
    assert t_default == t_seven
    assert not p_default.equals(p_one)


def test_load_reads_a_failed_methods_cells_as_missing_numbers(tmp_path):
    # paper-ga needs 50 × 197 evaluations: with a budget of 100 every one of its runs fails, and
    # trials.csv holds "nan" in its estimate, error and σ cells.
    out = tmp_path / "failed"
    regbench.run("crossing", trials=2, threads=1, methods=["ls-linear", "paper-ga"], max_evaluations=100, out=out)
    run = regbench.load(out)
    for column in ("estimate", "error", "obs_error", "sd", "true", "crlb_sigma"):
        assert pd.api.types.is_float_dtype(run.trials[column]), column
    for column in ("norm_error", "obs_norm_error", "objective", "evaluations", "wall_s"):
        assert pd.api.types.is_numeric_dtype(run.outcomes[column]), column
    failed = run.trials[run.trials.method == "paper-ga"]
    ok = run.trials[run.trials.method == "ls-linear"]
    assert (run.outcomes[run.outcomes.method == "paper-ga"].termination == "failed").all()
    assert failed.error.isna().all() and np.isfinite(ok.error).all()
    assert (run.outcomes.message.map(type) == str).all()  # text stays text, an empty message ""


def test_load_gives_the_anytime_trace_as_the_figures_read_it(small_run):
    out, _, _ = small_run
    run = regbench.load(out)
    raw = pd.read_csv(out / "trace.csv")
    assert len(run.trace) == len(raw)
    assert list(run.trace.columns[:7]) == ["grid_point", "trial", "method", "evaluations", "objective",
                                           "norm_error", "obs_norm_error"]
    assert run.trace.attrs["units"]["obs_norm_error"] == "bound sigma"
    assert "noise_scale" in run.trace.columns
    # One "best so far": the incumbent's error per checkpoint, as scripts/plot_run.py draws it.
    import importlib.util
    spec = importlib.util.spec_from_file_location(
        "plot_run", os.path.join(os.path.dirname(__file__), "..", "..", "scripts", "plot_run.py"))
    plot_run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(plot_run)
    drawn = plot_run.read_runs(str(out / "trace.csv"), 0)
    for method, runs in drawn.items():
        rows = run.trace[(run.trace.grid_point == 0) & (run.trace.method == method)]
        for trial, (ev, err) in zip(sorted(rows.trial.unique()), runs):
            steps = rows[(rows.trial == trial) & np.isfinite(rows.obs_norm_error)]
            assert steps.evaluations.tolist() == ev and steps.obs_norm_error.tolist() == err


def test_load_of_a_run_without_trace_has_none(small_run, tmp_path):
    out, _, _ = small_run
    for name in ("run.json", "trials.csv", "summary.json"):
        (tmp_path / name).write_bytes((out / name).read_bytes())
    assert regbench.load(tmp_path).trace is None


@pytest.mark.parametrize("damage", ["cut", "row_twice", "summary"])
def test_load_of_a_damaged_directory_is_an_input_error_naming_the_file(small_run, tmp_path, damage):
    # A trials.csv cut mid-record had been read as far as it went (fewer trials, no error), a
    # method's row twice counted twice, and a summary.json of the wrong shape gave a raw TypeError.
    out, _, _ = small_run
    for name in ("run.json", "trials.csv", "trace.csv", "summary.json"):
        (tmp_path / name).write_bytes((out / name).read_bytes())
    lines = (out / "trials.csv").read_text().splitlines(keepends=True)
    if damage == "cut":
        (tmp_path / "trials.csv").write_text("".join(lines[:3]) + lines[3][:20])
        where, words = "trials.csv:4", "expected"
    elif damage == "row_twice":
        (tmp_path / "trials.csv").write_text("".join(lines + [lines[1]]))
        where, words = "trials.csv:2", "2 rows of method"
    else:
        s = json.loads((out / "summary.json").read_text())
        s["grid_points"] = 5
        (tmp_path / "summary.json").write_text(json.dumps(s))
        where, words = "summary.json", "not a regbench summary"
    with pytest.raises(regbench.InputError) as e:
        regbench.load(tmp_path)
    assert where in str(e.value) and words in str(e.value), str(e.value)
