"""Loads a regbench run and draws one figure of it: for every method, each trial's error of each
parameter divided by that trial's raw-plot bound σ, a panel per parameter. An efficient, unbiased
method's errors scatter like N(0, 1) in those units: |error| / σ ≤ 2 about 95 % of the time, and its
RMS is 1 (the dashed line).

    PYTHONPATH=build/python /usr/bin/python3 examples/analysis/analyse_run.py RUN_DIR OUT.png [GRID_POINT]

OUT may end in .png or .pdf (vector). GRID_POINT chooses the grid point of a sweep (default the
middle one, as `regbench plot`). Prints, per method and parameter, the RMS of error / σ (1 = at
the bound) from the tidy frames of regbench.load, and the share of trials inside ±2.

The figure follows the project's figure rules (docs/running.md §13, scripts/plot_axes.py): a page
wide with the panels wrapped, one legend below them, a log axis with readable ticks (|error| / σ
spans decades between an efficient method and a biased one), the parameters named with their units
and the bound's size in them, methods in their family colours, the grid point shown named when the
run is a sweep, and a warning when there are fewer than 20 trials.
"""
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "scripts"))  # the figure rules, beside plot_run.py
import plot_axes as pa  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402
from plot_run import COMPONENT_UNITS, component_label, first_column, point_text, sweep_name_unit  # noqa: E402

import regbench  # noqa: E402


def rms_table(t):
    """RMS of error / σ and the share inside ±2, per method and parameter."""
    return t.groupby(["method", "parameter"]).z.agg(rms=lambda z: float(np.sqrt(np.mean(z ** 2))),
                                                    inside_2=lambda z: float(np.mean(np.abs(z) <= 2)))


def shown_grid_point(run, g=None):
    """The grid point drawn (the only one, g, or the middle one of a sweep) and its description."""
    points = run.config.get("grid_points", [])
    if len(points) <= 1:
        return 0, ""
    g = len(points) // 2 if g is None else g
    sensors = [s["id"] for s in run.config.get("scenario", {}).get("sensors", [])]
    names = {v["parameter"]: sweep_name_unit(v["parameter"], sensors) for v in points[g].get("values", [])}
    where = point_text(points[g], names)  # the sweep's values in words with their units
    return g, f",\ngrid point {g} (of 0–{len(points) - 1}){': ' + where if where else ''}"


def bound_text(t, parameter):
    """'bound σ 12.3 m' (the median over trials) in the parameter's unit."""
    sigma = float(np.median(t[t.parameter == parameter].crlb_sigma))
    unit = COMPONENT_UNITS.get(parameter.rpartition(".")[2], "")
    return f"median bound σ {sigma:.3g}" + ("" if unit in ("", "1") else f" {unit}")


def draw(run, figure, grid_point=None):
    g, point_text = shown_grid_point(run, grid_point)
    every = run.trials[run.trials.grid_point == g]
    t = every[every.status == "ok"].copy()
    t["z"] = t.error / t.crlb_sigma
    print(rms_table(t).to_string(float_format=lambda v: f"{v:.3f}"))

    methods = list(dict.fromkeys(every.method))
    without = [m for m in methods if m not in set(t.method)]
    drawn = [methods[i] for i in pa.ordered(methods) if methods[i] not in without]
    styles = pa.method_styles(drawn)
    parameters = list(run.config["parameters"])
    z = t.z[np.isfinite(t.z) & (t.z != 0)].abs()
    lo = min(0.1, float(z.min()) / 1.5) if len(z) else 0.1
    hi = max(3.0, float(z.max()) * 1.5) if len(z) else 3.0

    labels = drawn + ["open: error < 0 (filled: > 0)", "1: an efficient method's RMS",
                      "≤ 2: 95 % of an efficient method's trials"]
    fig, panels = pa.panel_grid(len(parameters), min_panel_w=1.6, label_w=0.3, legend=labels, share_y=True,
                                note=True)
    for ax, p in zip(panels, parameters):
        ax.axhspan(lo, 2.0, color="0.92", zorder=0)
        ax.axhline(1.0, color="black", linestyle="--", linewidth=0.8)
        for k, m in enumerate(drawn):
            v = t[(t.method == m) & (t.parameter == p)].z
            v = v[np.isfinite(v) & (v != 0)]
            x = k + np.linspace(-0.25, 0.25, len(v)) if len(v) > 1 else np.full(len(v), float(k))
            s = styles[m]
            for sign, face in ((v > 0, s["color"]), (v < 0, "none")):
                ax.plot(x[sign.to_numpy()], v[sign].abs(), linestyle="none", marker=s["marker"], ms=3.2,
                        markerfacecolor=face, markeredgecolor=s["color"], markeredgewidth=0.7, alpha=0.85)
        ax.set_xlim(-0.6, len(drawn) - 0.4)
        ax.set_xticks([])
        pa.log_axis(ax, "y", lo, hi)
        ax.set_title(f"{component_label(p)}\n{bound_text(t, p)}", fontsize=7)
    for ax in first_column(panels):
        ax.set_ylabel("|error| / the trial's bound σ (1)")

    handles = [Line2D([], [], linestyle="none", marker=styles[m]["marker"], color=styles[m]["color"], ms=4)
               for m in drawn]
    handles += [Line2D([], [], linestyle="none", marker="o", markerfacecolor="none", markeredgecolor="0.3", ms=4),
                Line2D([], [], color="black", linestyle="--", linewidth=0.8),
                Patch(color="0.92")]
    pa.legend_below(fig, handles, labels)
    trials = int(t.groupby("method").trial.nunique().min()) if len(t) else 0
    pa.few_trials_note(fig, trials)
    missing = f"; no answer from {', '.join(without)}" if without else ""
    fig.suptitle(f"{run.config['scenario']['name']}: every trial's error over its raw-plot bound, "
                 f"{trials} trials{point_text}{missing}")
    directory, name = os.path.split(os.path.abspath(figure))
    stem, ext = os.path.splitext(name)
    pa.save(fig, directory, stem, [ext[1:]])
    print(f"wrote {figure}")


def main(argv):
    if len(argv) not in (2, 3):
        sys.exit(__doc__)
    run_dir, figure = argv[:2]
    if os.path.splitext(figure)[1] not in (".png", ".pdf"):
        print(f"analyse_run.py: {figure}: the figure must end in .png or .pdf", file=sys.stderr)
        return 2
    run = regbench.load(run_dir)
    points = len(run.config.get("grid_points", [])) or 1
    grid_point = None
    if len(argv) == 3:
        if not (argv[2].isdigit() and int(argv[2]) < points):
            print(f"analyse_run.py: GRID_POINT {argv[2]}: the run has grid points 0 to {points - 1}", file=sys.stderr)
            return 2
        grid_point = int(argv[2])
    draw(run, figure, grid_point)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
