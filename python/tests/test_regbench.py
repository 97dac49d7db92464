"""The regbench Python package against the CLI (REGBENCH_TEST_CLI, set by ctest) and against
problems whose answer is known."""
import json
import os
import subprocess
import threading
import time

import numpy as np
import pandas as pd
import pytest

import regbench

CLI = os.environ.get("REGBENCH_TEST_CLI")
needs_cli = pytest.mark.skipif(not CLI, reason="REGBENCH_TEST_CLI not set (ctest sets it)")

# Keys of RESULT.json that are wall-clock times, the only ones allowed to differ between runs.
TIMING_KEYS = {"seconds"}


def strip_timing(x):
    if isinstance(x, dict):
        return {k: strip_timing(v) for k, v in x.items() if k not in TIMING_KEYS}
    if isinstance(x, list):
        return [strip_timing(v) for v in x]
    return x


def test_methods_lists_every_family_and_help_names_options():
    names = regbench.methods()
    assert names == sorted(names)
    for n in ["paper-ga", "ceres-ml", "ls-linear", "nlopt-direct-l", "askf", "pagmo-de"]:
        assert n in names
    assert "population (50)" in regbench.method_help("paper-ga")
    assert "F (0.8)" in regbench.method_help("pagmo-de")
    with pytest.raises(regbench.InputError, match="unknown method 'nope'"):
        regbench.method_help("nope")


@needs_cli
def test_methods_equal_the_cli_listing():
    out = subprocess.run([CLI, "methods"], check=True, capture_output=True, text=True).stdout
    assert regbench.methods() == [line.split("\t")[0] for line in out.splitlines()]


@needs_cli
def test_version_equals_the_cli():
    out = subprocess.run([CLI, "--version"], check=True, capture_output=True, text=True).stdout
    assert out.split()[1] == regbench.__version__
    assert f"commit {regbench.__git_commit__})" in out


@needs_cli
@pytest.mark.parametrize("preset,trial", [("crossing", 3), ("network-3d", 1)])
def test_solve_equals_the_cli_result(tmp_path, preset, trial):
    """Independent data (simulated by the CLI, read by Python), several methods with options."""
    subprocess.run([CLI, "simulate", preset, "--seed", "7", "--trial", str(trial), "--out",
                    str(tmp_path)], check=True, capture_output=True)
    sensors_path, plots_path = tmp_path / "SENSORS.json", tmp_path / "PLOTS.csv"
    methods = ["ls-linear", "ceres-ml", "paper-ga", "pagmo-de"]
    options = {"paper-ga": {"generations": 20}}
    cli = [CLI, "solve", "--sensors", str(sensors_path), "--plots", str(plots_path), "--seed", "5",
           "--max-evaluations", "3000", "--out", str(tmp_path / "RESULT.json")]
    for m in methods:
        cli += ["--method", m]
    cli += ["--options", "paper-ga=" + json.dumps(options["paper-ga"])]
    subprocess.run(cli, check=True, capture_output=True)
    expected = json.loads((tmp_path / "RESULT.json").read_text())

    # Paths: identical but for timing.
    got = regbench.solve(str(sensors_path), str(plots_path), methods=methods, options=options,
                         max_evaluations=3000, seed=5)
    assert strip_timing(got) == strip_timing(expected)
    assert set(got["seconds"]) == set(expected["seconds"]) == {"read", "problem", "figures_before", "methods", "bounds",
                                                                   "model_check"}

    # Content: a dict and a DataFrame (and a dict of NumPy arrays) give the same numbers.
    sensors = json.loads(sensors_path.read_text())
    frame = pd.read_csv(plots_path, float_precision="round_trip", dtype={"sensor": str})
    arrays = {c: frame[c].to_numpy() for c in frame.columns}
    for plots in (frame, arrays):
        got = regbench.solve(sensors, plots, methods=methods, options=options,
                             max_evaluations=3000, seed=5, threads=2)
        assert got["sensors_file"] == "<sensors>" and got["plots_file"] == "<plots>"
        for key in ("sensors_file", "plots_file"):
            got[key] = expected[key]
        assert strip_timing(got) == strip_timing(expected)


def test_simulate_then_solve_recovers_the_truth_within_the_crlb():
    sensors, plots, truth = regbench.simulate("crossing", seed=3, trial=2)
    assert list(plots.columns[:5]) == ["sensor", "target", "time_s", "range_m", "azimuth_deg"]
    assert len(plots) == truth["plots"]
    result = regbench.solve(sensors, plots, methods=["ceres-ml"])
    (m,) = result["methods"]
    assert m["ok"] and m["termination"] == "converged"
    sigma = result["crlb"]["sigma"]
    for sensor, comps in sigma.items():
        for field, s in comps.items():
            err = m["biases"][sensor][field] - truth["biases"][sensor][field]
            assert abs(err) <= 6 * s, (sensor, field, err, s)  # 6 sigma: false alarm ~ 2e-9


@needs_cli
def test_simulate_equals_the_cli_files(tmp_path):
    subprocess.run([CLI, "simulate", "adsb-reference", "--seed", "4", "--trial", "1", "--out",
                    str(tmp_path)], check=True, capture_output=True)
    sensors, plots, truth = regbench.simulate("adsb-reference", seed=4, trial=1)
    assert sensors == json.loads((tmp_path / "SENSORS.json").read_text())
    assert truth == json.loads((tmp_path / "TRUTH.json").read_text())
    cli = pd.read_csv(tmp_path / "PLOTS.csv", float_precision="round_trip", dtype={"sensor": str})
    pd.testing.assert_frame_equal(plots, cli, check_exact=True)


def test_simulate_accepts_a_spec_dict():
    with open(os.path.join(os.path.dirname(regbench.__file__), "..", "..", "share", "regbench",
                           "presets", "crossing.json")) as f:
        spec = json.load(f)
    s1, p1, t1 = regbench.simulate(spec, seed=2)
    s2, p2, t2 = regbench.simulate("crossing", seed=2)
    assert s1 == s2 and t1["biases"] == t2["biases"]
    pd.testing.assert_frame_equal(p1, p2, check_exact=True)


@needs_cli
def test_run_equals_the_cli_run(tmp_path):
    methods = ["ls-linear", "gls", "pagmo-cmaes"]
    subprocess.run([CLI, "run", "crossing", "--trials", "3", "--threads", "1", "--methods",
                    ",".join(methods), "--no-plots", "--out", str(tmp_path / "cli")], check=True,
                   capture_output=True)
    trials, summary = regbench.run("crossing", trials=3, threads=2, methods=methods)
    cli = pd.read_csv(tmp_path / "cli" / "trials.csv", float_precision="round_trip")
    assert len(trials) == 3 * len(methods)
    pd.testing.assert_frame_equal(trials.drop(columns=["wall_s"]), cli.drop(columns=["wall_s"]),
                                  check_exact=True)
    expected = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert set(summary) == set(expected)


def test_errors_carry_file_line_and_field(tmp_path):
    sensors, plots, _ = regbench.simulate("crossing")
    bad = plots.copy()
    bad.loc[4, "sensor"] = "Z"  # row 5 of the data: line 6 of the CSV (after the header)
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, bad, methods=["ls-linear"])
    assert e.value.file == "<plots>" and e.value.line == 6 and e.value.field == "sensor"
    assert str(e.value).startswith("<plots>:6:")
    path = tmp_path / "PLOTS.csv"
    bad.to_csv(path, index=False)
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, str(path), methods=["ls-linear"])
    assert e.value.file == str(path) and e.value.line == 6
    broken = json.loads(json.dumps(sensors))
    broken["sensors"][0]["sigma"]["range_m"] = -1
    with pytest.raises(regbench.InputError, match="range_m"):
        regbench.solve(broken, plots)
    with pytest.raises(regbench.InputError, match="unknown option"):
        regbench.solve(sensors, plots, methods=["paper-ga"], options={"paper-ga": {"popsize": 3}})
    with pytest.raises(regbench.InputError, match="no method named"):
        regbench.solve(sensors, plots, methods=["ls-linear"], options={"paper-ga": {}})
    with pytest.raises(TypeError):
        regbench.solve(42, plots)


def test_solve_releases_the_gil(tmp_path):
    """While one thread is inside a method, another Python thread keeps running. Files are given
    by path, so the solving thread has almost no Python work of its own to switch from."""
    sensors, plots, _ = regbench.simulate("crossing")
    (tmp_path / "SENSORS.json").write_text(json.dumps(sensors))
    plots.to_csv(tmp_path / "PLOTS.csv", index=False)
    ticks, result = [], {}
    done = threading.Event()

    def solver():
        result.update(regbench.solve(str(tmp_path / "SENSORS.json"), str(tmp_path / "PLOTS.csv"),
                                     methods=["paper-ga-tuned"], options={"paper-ga-tuned": {"generations": 20000}},
                                     max_evaluations=1000000))
        done.set()

    worker = threading.Thread(target=solver)
    worker.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
        time.sleep(0.001)
    worker.join()
    seconds = result["methods"][0]["seconds"]
    # A held GIL would let this thread in only every 5 ms switch interval of Python code, of
    # which the solver has next to none: a few ticks at most, whatever the method's time. The
    # workload (about 900,000 evaluations) keeps the solver busy for far longer than 10 ticks of
    # 1 ms on any machine.
    assert len(ticks) >= 10, (len(ticks), seconds)


STEP_SPEC = {
    "name": "step", "dimension": 2, "duration_s": 3000,
    "sensors": [
        {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
         "bias": {"range_m": 200, "azimuth_deg": -0.3}, "scan_period_s": 10},
        {"id": "B", "site": [100000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
         "bias": {"range_m": -150, "azimuth_deg": 0.4}, "scan_period_s": 10, "scan_phase_s": 4,
         "bias_variation": {"azimuth_deg": {"step": {"size": 0.2, "time_s": 1500}}}}],
    "targets": [{"count": 4, "motion": "constant_velocity",
                 "start": {"x_m": [30000, 70000], "y_m": [-90000, -60000]},
                 "heading_deg": [-8, 8], "speed_mps": 40}]}


def test_simulate_reports_a_varying_bias_and_solve_finds_its_step():
    sensors, plots, truth = regbench.simulate(STEP_SPEC, seed=2)
    series = truth["bias_variation"]["B"]["azimuth_deg"]["series"]
    assert all(v == pytest.approx(0.6 if t >= 1500 else 0.4, abs=1e-12)
               for t, v in zip(series["time_s"], series["value"]))
    result = regbench.solve(sensors, plots, methods=["gls"], window=500)
    (combined,) = result["windowed"]["combined"]
    cp = combined["change_point"]
    assert cp["detected"] and cp["split_time_s"] == 1500
    assert len(result["windowed"]["windows"]) == 6


def test_windowed_solve_in_parts_equals_one_solve_and_refuses_a_part_of_another(tmp_path):
    sensors, plots, _ = regbench.simulate(STEP_SPEC, seed=2)
    one = regbench.solve(sensors, plots, methods=["gls"], window=500)
    paths = []
    for k in (1, 2):
        part = regbench.solve(sensors, plots, methods=["gls"], window=500, window_shard=f"{k}/2")
        assert "methods" not in part and part["window_part"]["shard"] == f"{k}/2"
        paths.append(tmp_path / f"part-{k}.json")
        paths[-1].write_text(json.dumps(part))
    merged = regbench.solve(sensors, plots, methods=["gls"], window=500, window_parts=paths[::-1])
    assert strip_timing(merged) == strip_timing(one)
    with pytest.raises(regbench.InputError, match="window_part.request.window_s"):
        regbench.solve(sensors, plots, methods=["gls"], window=400, window_parts=paths)
    with pytest.raises(regbench.InputError, match="block 2/2 missing"):
        regbench.solve(sensors, plots, methods=["gls"], window=500, window_parts=paths[:1])
    with pytest.raises(regbench.InputError, match="window_shard"):
        regbench.solve(sensors, plots, methods=["gls"], window_shard="1/2")


@needs_cli
def test_windowed_solve_equals_the_cli_and_refuses_an_overlap_beyond_the_window(tmp_path):
    (tmp_path / "spec.json").write_text(json.dumps(STEP_SPEC))
    subprocess.run([CLI, "simulate", str(tmp_path / "spec.json"), "--seed", "2", "--out", str(tmp_path / "d")],
                   check=True, capture_output=True)
    sensors, plots = tmp_path / "d" / "SENSORS.json", tmp_path / "d" / "PLOTS.csv"
    subprocess.run([CLI, "solve", "--sensors", str(sensors), "--plots", str(plots), "--method", "gls",
                    "--window", "500", "--overlap", "100", "--out", str(tmp_path / "RESULT.json")],
                   check=True, capture_output=True)
    cli = json.loads((tmp_path / "RESULT.json").read_text())
    py = regbench.solve(sensors, plots, methods=["gls"], window=500, overlap=100)
    assert strip_timing(cli) == strip_timing(py)
    with pytest.raises(regbench.InputError, match="overlap"):
        regbench.solve(sensors, plots, methods=["gls"], window=500, overlap=500)
    bad = subprocess.run([CLI, "solve", "--sensors", str(sensors), "--plots", str(plots), "--method", "gls",
                          "--window", "500", "--overlap", "600", "--out", str(tmp_path / "BAD.json")],
                         capture_output=True, text=True)
    assert bad.returncode == 2 and "overlap" in bad.stderr
    assert not (tmp_path / "BAD.json").exists()
    alone = subprocess.run([CLI, "solve", "--sensors", str(sensors), "--plots", str(plots), "--method", "gls",
                            "--overlap", "100", "--out", str(tmp_path / "BAD.json")], capture_output=True, text=True)
    assert alone.returncode == 2 and "only with --window" in alone.stderr
