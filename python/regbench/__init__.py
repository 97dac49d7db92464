"""regbench: multi-sensor radar bias registration, from Python.

The same library as the ``regbench`` command line, so results agree with it exactly:

    import regbench
    regbench.methods()                          # names of the registered methods
    print(regbench.method_help("paper-ga"))     # description and options
    sensors, plots, truth = regbench.simulate("crossing", seed=1, trial=0)
    result = regbench.solve(sensors, plots, methods=["ceres-ml", "paper-ga"],
                            options={"paper-ga": {"generations": 100}})
    trials, summary = regbench.run("crossing", trials=10, threads=2)
    run = regbench.load("runs/crossing")        # tidy DataFrames: run.trials, run.summary, …
    rows, info = regbench.track("crossing", window=200, trials=5)   # biases per window vs the bound

Conventions as everywhere in regbench: metres, seconds, degrees; every figure is a bias,
measured = true + bias. Bad input raises ``regbench.InputError`` (a ``ValueError``) whose message is
the CLI's ``file:line: field: what``, with attributes ``file``, ``line``, ``field``, ``message``.
Methods run with the GIL released.
"""
import io
import json
import os
import tempfile

import pandas as pd

from . import _regbench
from ._regbench import InputError
from .tidy import Run, load

__version__ = _regbench.version  # the project version of the build, as `regbench --version`
__git_commit__ = _regbench.git_commit  # the commit the build was configured at

__all__ = ["InputError", "Run", "__version__", "load", "method_help", "methods", "presets", "run", "simulate",
           "solve", "track"]



def _number(value, name):
    """value as a float, or the project's InputError naming the argument (as the module's checks do)."""
    if not isinstance(value, bool):
        try:
            return float(value)
        except (TypeError, ValueError):
            pass
    what = f"expected a number, not {value!r}"
    err = InputError(f"field '{name}': {what}")
    err.file, err.line, err.field, err.message = "", 0, name, what
    raise err from None


def methods():
    """The names of the registered methods, sorted."""
    return list(_regbench.methods())


def method_help(name):
    """A method's description and its options (JSON keys, defaults in brackets), as text."""
    return _regbench.method_help(name)


def presets():
    """The names of the shipped scenario presets."""
    return list(_regbench.preset_names())


def _is_path(x):
    return isinstance(x, (str, os.PathLike))


def _sensors_source(sensors):
    if _is_path(sensors):
        return True, os.fspath(sensors), os.fspath(sensors)
    if isinstance(sensors, dict):
        return False, json.dumps(sensors), "<sensors>"
    raise TypeError("sensors: a SENSORS.json path or its content as a dict")


def _plots_csv(frame):
    # repr() of a float is its shortest round-trip form, so the C++ side reads the same doubles.
    return frame.to_csv(index=False, float_format=None)


def _plots_source(plots):
    if _is_path(plots):
        return True, os.fspath(plots), os.fspath(plots)
    if isinstance(plots, pd.DataFrame):
        return False, _plots_csv(plots), "<plots>"
    if isinstance(plots, dict):
        return False, _plots_csv(pd.DataFrame({k: list(v) if not hasattr(v, "dtype") else v
                                               for k, v in plots.items()})), "<plots>"
    raise TypeError("plots: a PLOTS.csv path, a pandas DataFrame with its columns, "
                    "or a dict of arrays")


def solve(sensors, plots, methods=None, options=None, max_evaluations=10000, seed=1, threads=1,
          window=None, overlap=0.0, false_alarm=0.05, window_shard=None, window_parts=None):
    """Registers recorded data, as ``regbench solve`` does; returns the RESULT.json content.

    sensors: the SENSORS.json content as a dict, or its path.
    plots: a pandas DataFrame with the PLOTS.csv columns (scenarios/FORMAT.md §4), a dict of
        such arrays, or a PLOTS.csv path.
    methods: method names (default ["paper-ga"]); options: {method name: {option: value}}.
    window, overlap, false_alarm: as ``solve --window W --overlap O --false-alarm A`` (seconds;
        None: no windowed solve); the result then holds "windowed" (per window biases with
        sigma, their fusion, the consistency and change-point tests).
    window_shard: "K/N", as ``--window-shard K/N``: only block K of N of the windows is solved and
        the result is that part (a dict; save it as JSON for the merge).
    window_parts: paths of part files, as ``--window-part``: the windows are taken from them (every
        block 1..N of one N, of the same data, methods and window options) instead of solved.
    """
    if isinstance(methods, str):
        methods = [methods]
    s_is_path, s_value, s_name = _sensors_source(sensors)
    p_is_path, p_value, p_name = _plots_source(plots)
    text = _regbench.solve(s_is_path, s_value, s_name, p_is_path, p_value, p_name,
                           None if methods is None else list(methods), json.dumps(options or {}), max_evaluations,
                           seed, threads,
                           None if window is None else _number(window, 'window'), _number(overlap, 'overlap'),
                           _number(false_alarm, 'false_alarm'),
                           None if window_shard is None else str(window_shard),
                           [os.fspath(p) for p in (window_parts or [])])
    return json.loads(text)


def _scenario(preset_or_spec):
    if isinstance(preset_or_spec, dict):
        return True, json.dumps(preset_or_spec)
    if _is_path(preset_or_spec):
        return False, os.fspath(preset_or_spec)
    raise TypeError("a preset name, a scenario file path, or a scenario spec as a dict")


def simulate(preset_or_spec, seed=None, trial=0, grid_point=0):
    """One simulated trial, as ``regbench simulate`` writes it: (sensors, plots, truth).

    sensors: the SENSORS.json content (dict); plots: a DataFrame with the PLOTS.csv columns;
    truth: the TRUTH.json content (true biases per sensor, seeds). The trial is the one
    ``regbench run`` runs for the same seed, trial and grid point; seed None is the scenario's
    run.seed, else 1, as for ``run``.
    """
    is_json, value = _scenario(preset_or_spec)
    sensors, csv, truth = _regbench.simulate(is_json, value, seed, trial, grid_point)
    plots = pd.read_csv(io.StringIO(csv), float_precision="round_trip", dtype={"sensor": str})
    return json.loads(sensors), plots, json.loads(truth)


def run(preset_or_spec, trials=None, threads=None, methods=None, seed=None, max_evaluations=None,
        out=None, options=None, force=False, window=None, overlap=0.0, false_alarm=0.05):
    """A Monte Carlo run, as ``regbench run`` (without plots): (trials DataFrame, summary dict).

    Defaults come from the scenario's run section, else 20 trials, every method, seed 1, 10,000
    evaluations; threads default to the number of cores. options: {method name: {option: value}}
    for methods of the run, as in ``solve``. out: keep the run directory there (``load(out)`` reads
    it as tidy frames); as ``regbench run --out``, a directory that is not empty, or a file, there
    is refused unless force=True (then a run in it is replaced; a file never is). Without out a
    temporary directory is used and removed. window, overlap, false_alarm: as ``run --window W
    --overlap O --false-alarm A`` (None: the scenario's run.window, if any): every trial is also
    registered window by window, and the trials gain the window tests' columns (window_varying,
    window_change_detected, ...).
    """
    if isinstance(methods, str):
        methods = [methods]
    is_json, value = _scenario(preset_or_spec)

    def go(directory, replace):
        _regbench.run(is_json, value, trials, threads, list(methods) if methods is not None else None, seed,
                      max_evaluations, json.dumps(options or {}), directory, bool(replace),
                      None if window is None else _number(window, 'window'), _number(overlap, 'overlap'),
                      _number(false_alarm, 'false_alarm'))

    return _run_in(out, force, "run", go, "trials.csv", "summary.json")


def _run_in(out, force, name, go, table, info):
    """go(directory, replace) into out (or a temporary directory, removed after), then
    (directory/table as a DataFrame, directory/info as a dict)."""
    def read(directory):
        with open(os.path.join(directory, info)) as f:
            content = json.load(f)
        return pd.read_csv(os.path.join(directory, table), float_precision="round_trip"), content

    if out is not None:
        go(os.fspath(out), force)
        return read(os.fspath(out))
    with tempfile.TemporaryDirectory(prefix=f"regbench-{name}-") as tmp:
        go(os.path.join(tmp, name), False)
        return read(os.path.join(tmp, name))


def track(preset_or_spec, window, trials=None, methods=None, seed=None, max_evaluations=None, max_plots=None,
          out=None, options=None, force=False):
    """Drifting biases tracked window by window, as ``regbench track``: (tracking DataFrame, run dict).

    window: the windows' length in seconds (``--window W``). Every method (None: the scenario's
    run.methods, else all) estimates b(t_k) at the end t_k of each window from the window's plots
    alone (mode "window") and from every plot before t_k (mode "to_date"), set against the
    posterior Cramér–Rao bound of the trial's random walk (docs/bounds.md §7). The frame is
    tracking.csv (one row per trial, window, method and mode), the dict run.json. trials, seed,
    max_evaluations, options as for ``run``; max_plots as ``--max-plots``. out: keep the directory
    there; a directory that is not empty, or a file, is refused unless force=True. Without out a
    temporary directory is used and removed. The file is the CLI's byte for byte.
    """
    if isinstance(methods, str):
        methods = [methods]
    is_json, value = _scenario(preset_or_spec)

    def go(directory, replace):
        _regbench.track(is_json, value, _number(window, 'window'), trials, list(methods) if methods is not None else None, seed,
                        max_evaluations, None if max_plots is None else _number(max_plots, 'max_plots'), json.dumps(options or {}),
                        directory, bool(replace))

    return _run_in(out, force, "track", go, "tracking.csv", "run.json")
