"""scripts/plot_run.py on a two-axis sweep run by the CLI: one panel per value of the second axis,
every line monotone in x (no zig-zag joining the second axis's values), axis labels in words with
units, the shown grid point named, the ECDF within the budget, and the incumbent's error taken as
trace.csv holds it (no running minimum)."""
import importlib.util
import json
import math
import os
import struct
import subprocess

import pytest

CLI = os.environ.get("REGBENCH_TEST_CLI")
pytestmark = pytest.mark.skipif(not CLI, reason="REGBENCH_TEST_CLI not set (ctest sets it)")
SCRIPT = os.path.join(os.path.dirname(__file__), "..", "..", "scripts", "plot_run.py")


def load_module(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(os.path.dirname(SCRIPT), f"{name}.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_plot_run():
    return load_module("plot_run")


def run_sweep(root, name, axes, run):
    """A small two-radar scenario swept over `axes` (a sweep grid), run by the CLI without figures."""
    spec = {
        "name": name, "dimension": 2, "duration_s": 400,
        "sensors": [
            {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05},
             "bias": {"range_m": 150, "azimuth_deg": 0.3}, "scan_period_s": 10},
            {"id": "B", "site": [80000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.05},
             "bias": {"range_m": -100, "azimuth_deg": -0.2}, "scan_period_s": 10}],
        "targets": [{"count": 1, "motion": "constant_velocity", "start": {"x_m": 40000, "y_m": -30000},
                     "heading_deg": 0, "speed_mps": 200}],
        "sweep": {"grid": axes},
        "run": run,
    }
    path = root / f"{name}.json"
    path.write_text(json.dumps(spec))
    out = root / name
    subprocess.run([CLI, "run", str(path), "--threads", "2", "--no-plots", "--no-progress", "--out", str(out)],
                   check=True, capture_output=True)
    return out


@pytest.fixture(scope="module")
def two_axis_run(tmp_path_factory):
    return run_sweep(tmp_path_factory.mktemp("two_axis"), "two-axis",
                     [{"parameter": "noise_scale", "values": [0.5, 1, 2]},
                      {"parameter": "/sensors/*/sigma/range_m", "values": [30, 90]}],
                     {"trials": 4, "seed": 2, "max_evaluations": 300, "methods": ["ls-linear", "nlopt-direct-l"]})


def test_two_axis_sweep_is_faceted_and_labelled(two_axis_run):
    pr = load_plot_run()
    figures = {}
    pr.save = lambda fig, d, name, formats: figures.__setitem__(name, fig)  # keep them open
    run = pr.Run(str(two_axis_run), None)
    assert run.x_axis() == "noise_scale"  # three values against two
    pr.plot_sweep_rmse(run, ["png"])
    fig = figures["rmse_vs_A_range"]
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 2  # one per value of the range sigma
    assert [ax.get_title() for ax in panels] == ["σ range, every sensor = 30 m", "σ range, every sensor = 90 m"]
    for ax in panels:
        assert ax.get_xlabel() == "noise scale (× every σ)"
        for line in ax.get_lines():
            xs = list(line.get_xdata())
            if len(xs) > 1:
                assert xs == sorted(xs) and len(set(xs)) == len(xs)  # no zig-zag
    pr.plot_runtime(run, ["png"])
    title = figures["runtime"].axes[0].get_title()
    assert "grid point 3 (of 0–5)" in title and "noise scale = 1 × every σ" in title
    pr.plot_ert_ecdf(run, ["png"])
    lo, hi = figures["ecdf"].axes[0].get_xlim()
    assert hi <= 300  # the budget


def test_the_cli_draws_png_and_pdf_and_warns_on_few_trials(two_axis_run):
    pa = load_module("plot_axes")
    p = subprocess.run([CLI, "plot", str(two_axis_run), "--grid-point", "0"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "4 trials per grid point" in p.stderr
    assert "larger than a page" not in p.stderr
    for name in ["rmse_vs_A_range", "rmse_vs_B_azimuth", "efficiency", "runtime", "anytime", "ert", "ecdf"]:
        for ext in ("png", "pdf"):
            assert os.path.getsize(two_axis_run / f"{name}.{ext}") > 0, name
        # A page wide at most: PAGE_W inches and bbox_inches="tight"'s pad of 0.1 in on each side.
        with open(two_axis_run / f"{name}.png", "rb") as f:
            width, height = struct.unpack(">II", f.read(24)[16:24])
        assert width <= (pa.PAGE_W + 0.2) * pa.DPI + 1 and height <= (pa.PAGE_H + 0.2) * pa.DPI + 1, name
    # One threshold for every interval: the summary written by the C++ harness states the same rule.
    summary = (two_axis_run / "summary.md").read_text()
    assert f"intervals from 4 trials per point: an interval from fewer than {pa.FEW_TRIALS} trials" in summary


def test_figures_with_intervals_from_few_trials_say_so(two_axis_run):
    pr = load_plot_run()
    figures = {}
    pr.save = lambda fig, d, name, formats: figures.__setitem__(name, fig)
    run = pr.Run(str(two_axis_run), None)
    pr.plot_sweep_rmse(run, ["png"])
    pr.plot_efficiency(run, ["png"])
    pr.plot_runtime(run, ["png"])
    for name in ["rmse_vs_A_range", "efficiency", "runtime"]:
        assert any("intervals from 4 trials" in t.get_text() for t in figures[name].texts), name


def test_the_bound_line_does_not_depend_on_the_first_method_answering(two_axis_run, tmp_path):
    # summary.json gives each method the bound over its own answered trials: a first method that
    # failed everywhere has none. The figure's bound line comes from the method that answered most.
    pr = load_plot_run()
    for name in ("summary.json", "run.json"):
        (tmp_path / name).write_text((two_axis_run / name).read_text())
    summary = json.loads((tmp_path / "summary.json").read_text())
    for g in summary["grid_points"]:
        for e in g["methods"][0]["parameters"]:
            e.update({"n": 0, "rmse": None, "rmse_ci95": [None, None], "crlb_sigma": None, "efficiency": None})
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    figures = {}
    pr.save = lambda fig, d, name, formats: figures.__setitem__(name, fig)
    run = pr.Run(str(tmp_path), None)
    pr.plot_sweep_rmse(run, ["png"])
    first, other = run.methods[0], run.methods[1]
    assert first in figures["rmse_vs_A_range"]._suptitle.get_text()  # named as not shown
    panel = [ax for ax in figures["rmse_vs_A_range"].axes if ax.get_visible()][0]
    bound = [line for line in panel.get_lines() if line.get_linestyle() == "--" and line.get_color() == "k"]
    assert len(bound) == 1
    ys = list(bound[0].get_ydata())
    x_axis = run.x_axis()
    others, combos = pr.facets(run, x_axis)
    points = [pr.point_at(run, x_axis, x, others, combos[0]) for x in run.values[x_axis]]
    mi = run.methods.index(other)
    assert ys == [summary["grid_points"][g]["methods"][mi]["parameters"][0]["crlb_sigma"] for g in points]
    pr.plt.close("all")


def test_log_axes_label_at_least_two_ticks_and_no_more_than_fit():
    pa = load_module("plot_axes")
    for lo, hi in [(0.9, 1.6), (3e-4, 2e-3), (1e-3, 1e2), (1, 1e7)]:
        fig = pa.plt.figure(figsize=(1.5, 1.5))
        ax = fig.add_axes([0.1, 0.1, 0.8, 0.8])  # 1.2 in long
        pa.log_axis(ax, "x", lo, hi)
        labelled = [t for t in ax.xaxis.get_major_locator()() if lo <= t <= hi]
        assert len(labelled) >= 2, (lo, hi, labelled)
        gaps = [math.log10(b / a) for a, b in zip(labelled, labelled[1:])]
        assert min(gaps) / math.log10(hi / lo) * 1.2 >= pa.LABEL_SPACING - 1e-9, (lo, hi, labelled)
        pa.plt.close(fig)


def test_incumbent_error_is_not_a_running_minimum(tmp_path):
    pr = load_plot_run()
    trace = tmp_path / "trace.csv"
    trace.write_text("grid_point,trial,method,evaluations,objective,norm_error,obs_norm_error\n"
                     "0,0,m,1,10,5,5\n0,0,m,2,9,2,2\n0,0,m,5,8,3,3\n")
    (ev, err), = pr.read_runs(str(trace), 0)["m"]
    assert ev == [1, 2, 5] and err == [5.0, 2.0, 3.0]
    # The ERT to reach 2.5: first reached at 2 evaluations; the ECDF at 5 evaluations counts 3, not 2.
    assert pr.first_hit(ev, err, 2.5) == 2


def test_sweep_names():
    pr = load_plot_run()
    assert pr.sweep_name_unit("baseline", []) == ("baseline", "m")
    assert pr.sweep_name_unit("/sensors/1/bias/azimuth_deg", ["A", "B"]) == ("true bias azimuth, sensor B", "°")
    assert pr.sweep_name_unit("/targets/0/speed_mps", []) == ("speed, target group 0", "m/s")
    assert pr.component_label("B.range_gain") == "B range gain (1)"


def test_a_title_longer_than_the_page_is_wrapped_not_widening_the_figure(tmp_path, capsys):
    pa = load_module("plot_axes")
    fig, panels = pa.panel_grid(3)
    for ax in panels:
        ax.plot([1, 2], [1, 2])
    words = ", ".join(f"σ range of sensor {k} = {50 + k} m" for k in range(12))  # some 330 characters
    fig.suptitle(f"a scenario: efficiency at {words} (grid point 7)")
    pa.save(fig, str(tmp_path), "long", ["png"])
    with open(tmp_path / "long.png", "rb") as f:
        width, _ = struct.unpack(">II", f.read(24)[16:24])
    assert width <= (pa.PAGE_W + 0.2) * pa.DPI + 1
    assert "larger than a page" not in capsys.readouterr().err


def test_a_method_that_answered_few_trials_has_its_intervals_flagged(two_axis_run, tmp_path):
    # Twenty trials per point, but one method answered 5 of them at grid point 1: its intervals there
    # rest on 5 trials, and the figures say so; with every method at 20 they carry no warning.
    pr = load_plot_run()
    for name in ("summary.json", "run.json"):
        (tmp_path / name).write_text((two_axis_run / name).read_text())
    summary = json.loads((tmp_path / "summary.json").read_text())
    summary["trials"] = 20
    for g in summary["grid_points"]:
        for m in g["methods"]:
            for e in m["parameters"]:
                e["n"] = 20
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    figures = {}
    pr.save = lambda fig, d, name, formats: figures.__setitem__(name, fig)
    pr.plot_sweep_rmse(pr.Run(str(tmp_path), None), ["png"])
    assert not any("⚠" in t.get_text() for t in figures["rmse_vs_A_range"].texts)
    pr.plt.close("all")  # the kept figures
    first = summary["grid_points"][1]["methods"][0]
    for e in first["parameters"]:
        e["n"] = 5
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    run = pr.Run(str(tmp_path), 1)
    pr.plot_sweep_rmse(run, ["png"])
    pr.plot_runtime(run, ["png"])
    want = f"intervals from 5 trials per point ({first['method']} answered 5 of 20 at grid point 1)"
    for name in ("rmse_vs_A_range", "runtime"):
        assert any(want in t.get_text() for t in figures[name].texts), name
    pr.plt.close("all")


def test_three_axis_facet_titles_fit_their_panels_and_the_page(tmp_path):
    # x is the axis with the most values; the other two give 2 × 2 panels whose titles name both
    # values in words: each title wraps to its panel instead of running into the next one's.
    out = run_sweep(tmp_path, "three-axis",
                    [{"parameter": "noise_scale", "values": [0.5, 1, 2]}, {"parameter": "bias_scale", "values": [0.5, 2]},
                     {"parameter": "/sensors/*/sigma/range_m", "values": [30, 90]}],
                    {"trials": 2, "seed": 2, "max_evaluations": 100, "methods": ["ls-linear"]})
    pr = load_plot_run()
    kept = []
    close = pr.plt.close
    pr.plt.close = lambda fig=None: kept.append(fig)  # keep the saved figures to measure them
    try:
        pr.plot_sweep_rmse(pr.Run(str(out), None), ["png"])
    finally:
        pr.plt.close = close
    with open(out / "rmse_vs_B_azimuth.png", "rb") as f:
        width, height = struct.unpack(">II", f.read(24)[16:24])
    pa = load_module("plot_axes")
    assert width <= (pa.PAGE_W + 0.2) * pa.DPI + 1 and height <= (pa.PAGE_H + 0.2) * pa.DPI + 1
    fig = [f for f in kept if hasattr(f, "canvas")][-1]  # the last saved: rmse_vs_B_azimuth
    renderer = fig.canvas.get_renderer()
    panels = [ax for ax in fig.axes if ax.get_visible()]
    assert len(panels) == 4
    boxes = [ax.title.get_window_extent(renderer) for ax in panels]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            assert not a.overlaps(b), (a, b)
    assert "σ range, every sensor = 30 m" in panels[0].title.get_text().replace("\n", " ")
    close("all")


def test_plot_without_trace_says_that_ert_and_ecdf_are_not_redrawn(two_axis_run, tmp_path):
    # Committed results carry no trace.csv: `regbench plot` redraws the rest, and says that the ERT
    # and ECDF figures already there are not from this drawing (e.g. of another --grid-point).
    for name in ("summary.json", "run.json", "trials.csv"):
        (tmp_path / name).write_bytes((two_axis_run / name).read_bytes())
    for name in ("ert.png", "ecdf.png"):
        (tmp_path / name).write_bytes(b"drawn by an earlier run")
    p = subprocess.run([CLI, "plot", str(tmp_path), "--grid-point", "1"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "ert and ecdf not drawn" in p.stderr and "ert, ecdf in" in p.stderr, p.stderr
    assert (tmp_path / "anytime.png").exists()
    assert (tmp_path / "ert.png").read_bytes() == b"drawn by an earlier run"  # left as it was


def copy_run(src, dst):
    for name in ("summary.json", "run.json", "trials.csv", "trace.csv"):
        (dst / name).write_bytes((src / name).read_bytes())


@pytest.mark.parametrize("kind", ["link", "directory", "pipe"])
def test_figures_are_written_as_every_output_is(two_axis_run, tmp_path, kind):
    # As docs/running.md says of every output: a link stays a link and its target receives the
    # file (renamed into place, nothing half-written), a FIFO is written into, a directory is refused
    # with exit 2 naming it. A directory and a FIFO had given a Python traceback and exit 1.
    import threading
    run = tmp_path / "run"
    run.mkdir()
    copy_run(two_axis_run, run)
    target = run / "runtime.png"
    received = []
    if kind == "link":
        victim = tmp_path / "elsewhere.png"
        victim.write_text("an older figure")
        target.symlink_to(victim)
    elif kind == "directory":
        target.mkdir()
    else:
        os.mkfifo(target)
        reader = threading.Thread(target=lambda: received.append(open(target, "rb").read()), daemon=True)
        reader.start()
    p = subprocess.run([CLI, "plot", str(run), "--format", "png"], capture_output=True, text=True, timeout=300)
    assert "Traceback" not in p.stderr, p.stderr
    if kind == "directory":
        assert p.returncode == 2 and f"{target}: is a directory, not a file" in p.stderr, p.stderr
    else:
        assert p.returncode == 0, p.stderr
    if kind == "link":
        assert target.is_symlink() and victim.read_bytes().startswith(b"\x89PNG")
    if kind == "pipe":
        reader.join(60)
        assert received and received[0].startswith(b"\x89PNG")
    assert not [f for d in (run, tmp_path) for f in os.listdir(d) if f.endswith(".tmp")]


@pytest.mark.parametrize("damage", ["grid_points", "parameters", "trials", "runtime_s"])
def test_a_damaged_summary_is_named_not_a_traceback(two_axis_run, tmp_path, damage):
    copy_run(two_axis_run, tmp_path)
    s = json.loads((tmp_path / "summary.json").read_text())
    if damage == "grid_points":
        s["grid_points"] = 5
    elif damage == "parameters":
        del s["grid_points"][0]["methods"][0]["parameters"]
    elif damage == "trials":
        s["trials"] = "many"
    else:
        s["grid_points"][0]["methods"][0]["runtime_s"] = None
    (tmp_path / "summary.json").write_text(json.dumps(s))
    p = subprocess.run([CLI, "plot", str(tmp_path), "--grid-point", "0"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 2, p.stderr
    assert f"{tmp_path / 'summary.json'}: not a regbench summary" in p.stderr, p.stderr
    assert "Traceback" not in p.stderr, p.stderr
