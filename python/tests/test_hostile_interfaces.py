"""Limits and checks of the Python API that the CLI has too: the same library code refuses the
same input, with a regbench.InputError naming the argument, before any work starts."""
import json
import os
import time

import pytest

import regbench

# The CLI's --threads limit (regbench::kMaxThreads).
MAX_THREADS = 4096


@pytest.mark.parametrize("threads", [0, MAX_THREADS + 1, 10**6])
def test_solve_refuses_a_thread_count_beyond_the_limit(threads):
    sensors, plots, _ = regbench.simulate("crossing")
    start = time.monotonic()
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["paper-ga"], threads=threads)
    assert e.value.field == "threads"
    assert str(MAX_THREADS) in e.value.message
    assert time.monotonic() - start < 5, "refused before any thread was started"


@pytest.mark.parametrize("threads", [0, MAX_THREADS + 1])
def test_run_refuses_a_thread_count_beyond_the_limit(threads):
    with pytest.raises(regbench.InputError) as e:
        regbench.run("crossing", trials=1, threads=threads, methods=["gls"])
    assert e.value.field == "threads"


def test_kinematic_columns_outside_their_range_are_refused():
    sensors, plots, _ = regbench.simulate("crossing")
    plots = plots.assign(ground_speed_mps=200.0, heading_deg=90.0)
    plots.loc[3, "ground_speed_mps"] = 1e308
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["gls"])
    assert e.value.field == "ground_speed_mps" and e.value.line == 5


@pytest.mark.parametrize("method,options,field", [
    ("pagmo-de", {"population": 1}, "pagmo-de.population"),
    ("nlopt-crs2-lm", {"population": 2}, "nlopt-crs2-lm.population"),
    ("median", {"window": 1}, "median.window"),
    ("ml-track", {"knot_spacing_s": 1e-4}, "ml-track.knot_spacing_s"),
])
def test_an_option_a_method_cannot_honour_is_an_input_error(method, options, field):
    sensors, plots, _ = regbench.simulate("crossing")
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["gls", method], options={method: options})
    assert e.value.field == field


def test_solve_refuses_a_method_given_twice():
    sensors, plots, _ = regbench.simulate("crossing")
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["gls", "gls"])
    assert e.value.field == "methods" and "given twice" in e.value.message


def test_run_refuses_an_empty_method_list():
    with pytest.raises(regbench.InputError) as e:
        regbench.run("crossing", trials=1, methods=[])
    assert e.value.field == "methods"


def test_solve_refuses_an_empty_method_list():
    # None is the default method (paper-ga); an empty list names none, as for run and `--methods ''`.
    sensors, plots, _ = regbench.simulate("crossing")
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=[])
    assert e.value.field == "methods"


def test_load_checks_run_json_as_merge_does(tmp_path):
    regbench.run("crossing", trials=1, methods=["ls-linear"], out=tmp_path / "run")
    import json
    path = tmp_path / "run" / "run.json"
    run = json.loads(path.read_text())
    del run["parameters"]
    path.write_text(json.dumps(run))
    with pytest.raises(regbench.InputError) as e:
        regbench.load(tmp_path / "run")
    assert e.value.field == "parameters" and e.value.file.endswith("run.json")


@pytest.mark.parametrize("trials", [0, 2**32 + 1, 2**40])
def test_run_refuses_a_trial_count_out_of_range(trials):
    with pytest.raises(regbench.InputError) as e:
        regbench.run("crossing", trials=trials, methods=["gls"])
    assert e.value.field == "trials"


@pytest.mark.parametrize("call", ['regbench.run("crossing", trials=20000, threads=1, methods=["gls"])',
                                  'regbench.track("gain-clock", window=500, trials=20000, methods=["gls"])'])
def test_ctrl_c_interrupts_a_long_run(call):
    """SIGINT during a run (or a tracking run) of many trials: KeyboardInterrupt once the trials
    running finish, not at the end of the run."""
    import os
    import signal
    import subprocess
    import sys
    import textwrap
    child = textwrap.dedent("""
        import sys, regbench
        print("started", flush=True)
        try:
            CALL
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(0)
        print("finished", flush=True)
    """).replace("CALL", call)
    p = subprocess.Popen([sys.executable, "-c", child], stdout=subprocess.PIPE, text=True,
                         env=dict(os.environ))
    assert p.stdout.readline().strip() == "started"
    time.sleep(2.0)
    start = time.monotonic()
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=60)
    assert out.strip() == "interrupted"
    assert p.returncode == 0
    # One gls trial of crossing (or tracked on gain-clock) takes well under a second; the whole
    # run would take minutes (hours).
    assert time.monotonic() - start < 30


def test_one_sensor_is_a_degenerate_problem_not_an_error():
    # As `regbench solve`: a SENSORS.json of one sensor is read, and the result says that nothing
    # can be estimated (every free component unobservable, no bound), with no method claiming an
    # answer, instead of an error or a method's start point reported as converged.
    sensors, plots, _ = regbench.simulate("crossing")
    lone = sensors["sensors"][0]["id"]
    sensors["sensors"] = sensors["sensors"][:1]
    plots = plots[plots["sensor"] == lone].reset_index(drop=True)
    result = regbench.solve(sensors, plots, methods=["ml-track", "gls", "ekf-bias"])
    assert [m["termination"] for m in result["methods"]] == ["failed"] * 3
    assert not any(m["ok"] for m in result["methods"])
    assert all("one sensor" in m["message"] for m in result["methods"])
    free = len(result["parameters"])
    assert free > 0
    assert result["observability"]["rank"] == 0
    assert len(result["observability"]["unobservable"]) == free
    assert all(v is None for v in result["crlb"]["sigma"][lone].values())


def test_sensors_without_plots_are_limited_as_on_the_cli():
    # The reader every interface shares (scenarios::assemble_recorded): more than 8 sensors with
    # free components and no plot are refused, naming the first; ones with nothing to estimate
    # ("estimate": []) cost nothing and are accepted in any number.
    sensors, plots, _ = regbench.simulate("crossing")
    template = sensors["sensors"][1]
    many = dict(sensors, sensors=sensors["sensors"] + [dict(template, id=f"empty{i}") for i in range(9)])
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(many, plots, methods=["gls"])
    assert e.value.field == "sensors[2]"
    assert "9 sensors with free components have no plot" in e.value.message and "empty0" in e.value.message
    fixed = dict(sensors, sensors=sensors["sensors"] +
                 [dict(template, id=f"empty{i}", estimate=[]) for i in range(20)])
    result = regbench.solve(fixed, plots, methods=["gls"])
    assert result["methods"][0]["ok"]


@pytest.mark.parametrize("option", [{"overlap": 5.0}, {"false_alarm": 0.01}])
def test_window_options_without_a_window_are_refused(option):
    # As the CLI's --overlap / --false-alarm without --window: not silently ignored.
    sensors, plots, _ = regbench.simulate("crossing")
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["gls"], **option)
    assert e.value.field == next(iter(option))
    with pytest.raises(regbench.InputError) as e:
        regbench.run("crossing", trials=1, methods=["gls"], **option)
    assert e.value.field == next(iter(option))


# Integer arguments out of a C++ integer's reach, or not integers at all, are the project's
# InputError naming the argument (pybind11 alone raised a TypeError naming none).
@pytest.mark.parametrize("argument,value", [
    ("max_evaluations", 1e300), ("max_evaluations", 2.5), ("max_evaluations", 10**30),
    ("max_evaluations", "100"), ("threads", 10**30), ("threads", True), ("seed", -1), ("seed", 2**64),
    ("seed", 1.0),
])
def test_solve_names_an_integer_argument_it_cannot_take(argument, value):
    sensors, plots, _ = regbench.simulate("crossing")
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["gls"], **{argument: value})
    assert e.value.field == argument


@pytest.mark.parametrize("call,field", [
    ('regbench.run("crossing", trials=1e300, methods=["gls"])', "trials"),
    ('regbench.run("crossing", trials=1, max_evaluations=1e300, methods=["gls"])', "max_evaluations"),
    ('regbench.run("crossing", trials=1, threads=2.5, methods=["gls"])', "threads"),
    ('regbench.run("crossing", trials=1, seed=-1, methods=["gls"])', "seed"),
    ('regbench.track("crossing", window=100, trials=10**30, methods=["gls"])', "trials"),
    ('regbench.track("crossing", window=100, trials=1, max_evaluations=1e300, methods=["gls"])', "max_evaluations"),
    ('regbench.simulate("crossing", trial=10**30)', "trial"),
    ('regbench.simulate("crossing", grid_point=0.5)', "grid_point"),
    # a number argument that is not a number (the package's own conversion)
    ('regbench.solve(*regbench.simulate("crossing")[:2], methods=["gls"], window="abc")', "window"),
    ('regbench.solve(*regbench.simulate("crossing")[:2], methods=["gls"], window=100, overlap=None)', "overlap"),
    ('regbench.run("crossing", trials=1, methods=["gls"], window=True)', "window"),
    ('regbench.track("crossing", window="100 s", trials=1, methods=["gls"])', "window"),
])
def test_run_track_simulate_and_solve_name_an_argument_they_cannot_take(call, field):
    with pytest.raises(regbench.InputError) as e:
        eval(call)
    assert e.value.field == field


def test_an_integral_float_is_taken_as_its_integer():
    sensors, plots, _ = regbench.simulate("crossing")
    a = regbench.solve(sensors, plots, methods=["gls"], max_evaluations=100.0)
    b = regbench.solve(sensors, plots, methods=["gls"], max_evaluations=100)
    assert a["methods"][0]["biases"] == b["methods"][0]["biases"]


def test_run_refuses_a_method_given_twice_under_its_own_name():
    with pytest.raises(regbench.InputError) as e:
        regbench.run("crossing", trials=1, methods=["gls", "gls"])
    assert e.value.field == "methods" and "given twice" in e.value.message
    with pytest.raises(regbench.InputError) as e:
        regbench.track("crossing", window=100, trials=1, methods=["gls,gls"])
    assert e.value.field == "methods"


def test_a_scenarios_repeated_method_is_named_in_the_scenario():
    preset = os.path.join(os.path.dirname(__file__), "..", "..", "scenarios", "presets", "crossing.json")
    with open(preset) as f:
        scenario = json.load(f)
    scenario["run"] = {"methods": ["gls", "gls"]}
    with pytest.raises(regbench.InputError) as e:
        regbench.run(scenario, trials=1)
    assert e.value.field == "run.methods"


def test_window_errors_name_pythons_arguments_and_the_work_limit_is_before_any_window():
    sensors, plots, _ = regbench.simulate("crossing")
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["gls"], window=20, overlap=30)
    assert e.value.field == "overlap"
    # About 970,000 windows of 20 s stepping by 1 ms: refused with the figures and what to change,
    # in Python's words, before any window (that solve had run past 120 s).
    start = time.monotonic()
    with pytest.raises(regbench.InputError) as e:
        regbench.solve(sensors, plots, methods=["gls"], window=20, overlap=19.999)
    assert e.value.field == "window"
    assert "plot-solves" in e.value.message and "a smaller overlap" in e.value.message
    assert "window_shard K/N" in e.value.message
    assert time.monotonic() - start < 30, "refused before the windows were solved"
    with pytest.raises(regbench.InputError) as e:
        regbench.run("crossing", trials=1, methods=["gls"], window=20, overlap=19.999)
    assert e.value.field == "window" and "window_shard" not in e.value.message
