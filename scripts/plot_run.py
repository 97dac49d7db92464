#!/usr/bin/python3
"""Figures of a regbench run directory (summary.json, and trace.csv when present).

usage: /usr/bin/python3 scripts/plot_run.py RUN_DIR [--grid-point G] [--format png,pdf]
       (what `regbench plot RUN_DIR` runs; `regbench run` and `merge` run it at the end)

Writes into RUN_DIR, each as .png and .pdf (vector) unless --format says otherwise:
  rmse_vs_<parameter>   (a sweep) RMSE of one bias component against the swept value: one line per
                        method with its 95 % bootstrap interval, the bound σ dashed black. With more
                        than one sweep axis, x is the axis with the most values and there is one
                        panel per combination of the other axes' values, wrapped to the page.
  bias_rmse             (one grid point) RMSE per method and component as dots with their 95 %
                        bootstrap interval, the bound σ marked; one panel per component, wrapped.
  efficiency            RMSE / bound σ per method and component with the bootstrap interval as a
                        band, the bound (efficiency 1) as a line: against the swept value for a
                        sweep (the other axes at the shown grid point), as dots otherwise.
  runtime               wall time per trial, median and interquartile range, per method.
  anytime               median over trials of the error of the method's incumbent (its best point by
                        its own objective), against objective evaluations.
  ert, ecdf             (from trace.csv) the expected running time to reach an error of τ bound σ,
                        and the ECDF over runs and τ in [1, 100] against evaluations, up to the budget.
A run's "best so far" is everywhere the same: the method's own incumbent (the point with the lowest
objective it has evaluated, which is what it would return if stopped), scored by its true error. That
error can rise when the incumbent moves: no running minimum of the error is taken, since a method
cannot know which point it passed was closest to the truth.

Methods are grouped by family (one hue per family) in every figure, in the same order. The legend of
the anytime, ERT and ECDF figures states each method's median wall time per evaluation (what one
"evaluation" costs differs between methods). Figures from one grid point of a sweep (runtime,
anytime, ERT, ECDF, efficiency's other axes) say which in their title; --grid-point chooses it
(default: the middle one). Every figure follows the rules of docs/running.md §13 (scripts/plot_axes.py:
a page wide, legends below, readable log ticks, a warning on intervals from fewer than 20 trials).
Bad input (no summary.json, a malformed file, a grid point that does not exist): a message naming
the file and exit status 2.
"""
import argparse
import csv
import itertools
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # scripts/plot_axes.py, beside this file
import trial_columns as col  # noqa: E402  (scripts/, beside this file)
from cells import number as num  # noqa: E402
from plot_axes import (FEW_TRIALS, PAGE_W, OutputRefused, few_trials_note, legend_below, log_axis,  # noqa: E402
                       method_styles, ordered, panel_grid, save, time_unit, value_ticks)

# Sweep parameters (scenarios/FORMAT.md §3): a name and the unit of the swept value.
SWEEP_NAMES = {
    "noise_scale": ("noise scale", "× every σ"),
    "bias_scale": ("bias scale", "× every true bias"),
    "baseline": ("baseline", "m"),
    "scans": ("scans of the first sensor", ""),
    "targets": ("targets", ""),
}
UNIT_SUFFIXES = [("_mps", "m/s"), ("_deg", "°"), ("_m", "m"), ("_s", "s")]
COMPONENT_UNITS = {"range": "m", "azimuth": "°", "elevation": "°", "range_gain": "1", "time": "s"}
COMPONENT_NAMES = {"range": "range bias", "azimuth": "azimuth bias", "elevation": "elevation bias",
                   "range_gain": "range gain", "time": "clock offset"}


class InputError(Exception):
    """Bad input: printed as 'plot_run.py: FILE: what', exit status 2."""


def whiskers(value, lo, hi):
    """Distances from value down to lo and up to hi, for errorbar (0 where a limit is unknown)."""
    below = max(0.0, value - lo) if math.isfinite(lo) else 0.0
    above = max(0.0, hi - value) if math.isfinite(hi) else 0.0
    return below, above


# ---- names and units -------------------------------------------------------------------------------

def with_unit(name, unit):
    return f"{name} ({unit})" if unit else name


def component_label(parameter):
    """'B.range_gain' → 'B range gain (1)'."""
    sensor, _, comp = parameter.rpartition(".")
    return with_unit(f"{sensor} {COMPONENT_NAMES.get(comp, comp)}", COMPONENT_UNITS.get(comp, ""))


def component_unit(parameter):
    return COMPONENT_UNITS.get(parameter.rpartition(".")[2], "")


def sweep_name_unit(parameter, sensor_ids):
    """A sweep parameter's name and unit: '/sensors/*/sigma/range_m' → ('σ range, every sensor', 'm')."""
    if parameter in SWEEP_NAMES:
        return SWEEP_NAMES[parameter]
    if not parameter.startswith("/"):
        return parameter, ""
    parts = [p for p in parameter.split("/") if p]
    field, unit = parts[-1], ""
    for suffix, u in UNIT_SUFFIXES:
        if field.endswith(suffix):
            field, unit = field[: -len(suffix)], u
            break
    words = [field.replace("_", " ")]
    if len(parts) >= 3 and parts[-2] in ("sigma", "bias"):
        words.insert(0, "σ" if parts[-2] == "sigma" else "true bias")
    where = ""
    if len(parts) >= 2 and parts[0] in ("sensors", "targets"):
        kind = "sensor" if parts[0] == "sensors" else "target group"
        if parts[1] == "*":
            where = f", every {kind}"
        elif parts[0] == "sensors" and parts[1].isdigit() and int(parts[1]) < len(sensor_ids):
            where = f", sensor {sensor_ids[int(parts[1])]}"
        else:
            where = f", {kind} {parts[1]}"
    return " ".join(words) + where, unit


def value_text(value, unit):
    text = f"{value:g}" if isinstance(value, (int, float)) else str(value)
    return text if unit in ("", "1") else f"{text} {unit}"


def point_text(point, names):
    """'noise scale = 1 × every σ, baseline = 60000 m' (the grid point's values in words)."""
    parts = []
    for v in point.get("values", []):
        name, unit = names[v["parameter"]]
        parts.append(f"{name} = {value_text(v['value'], unit)}")
    return ", ".join(parts)


# ---- axes ------------------------------------------------------------------------------------------

def finite_limits(values, pad=1.25):
    vals = [v for v in values if math.isfinite(v) and v > 0]
    if not vals:
        return None
    return min(vals) / pad, max(vals) * pad


# ---- the run -----------------------------------------------------------------------------------------

class Run:
    """summary.json of a run, its sweep axes in words, and the figures' shared choices."""

    def __init__(self, d, grid_point):
        path = os.path.join(d, "summary.json")
        if not os.path.isfile(path):
            raise InputError(f"{path}: missing (is {d} a finished run directory?)")
        try:
            with open(path) as f:
                s = json.load(f)
            self.grid = s["grid_points"]
            self.methods = s["methods"]
            self.params = s["parameters"]
        except (ValueError, KeyError, TypeError) as e:
            raise InputError(f"{path}: not a regbench summary ({e})")
        if not self.grid:
            raise InputError(f"{path}: no grid points")
        self.d, self.s = d, s
        self.trials = int(s.get("trials", 0))
        self.budget = s.get("max_evaluations")
        self.scenario = s.get("scenario") or "run"
        sensor_ids = [p.rpartition(".")[0] for p in self.params]
        sensor_ids = list(dict.fromkeys(sensor_ids))
        try:
            with open(os.path.join(d, "run.json")) as f:
                sensor_ids = [x["id"] for x in json.load(f)["scenario"]["sensors"]]
        except (OSError, ValueError, KeyError, TypeError):
            pass
        # Sweep axes in grid order, each with its distinct values in order of appearance.
        self.axes = []
        for v in self.grid[0].get("values", []):
            self.axes.append(v["parameter"])
        self.names = {a: sweep_name_unit(a, sensor_ids) for a in self.axes}
        self.values = {a: [] for a in self.axes}
        for g in self.grid:
            for v in g.get("values", []):
                if v["parameter"] in self.values and v["value"] not in self.values[v["parameter"]]:
                    self.values[v["parameter"]].append(v["value"])
        if grid_point is None:
            grid_point = len(self.grid) // 2
        if not 0 <= grid_point < len(self.grid):
            raise InputError(f"{path}: --grid-point {grid_point}: the run has grid points 0 to {len(self.grid) - 1}")
        self.shown = grid_point
        self.styles = method_styles(self.methods)
        self.order = ordered(self.methods)

    def value(self, g, axis):
        for v in self.grid[g].get("values", []):
            if v["parameter"] == axis:
                return v["value"]
        return None

    def shown_text(self):
        """Which grid point a figure shows, in words (empty without a sweep)."""
        if len(self.grid) == 1:
            return ""
        return f"grid point {self.shown} (of 0–{len(self.grid) - 1}): {point_text(self.grid[self.shown], self.names)}"

    def failed(self, points):
        """The methods without a finite RMSE at any of these grid points: no answer in any trial."""
        return [m for mi, m in enumerate(self.methods)
                if not any(math.isfinite(num(e["rmse"])) for g in points for e in self.grid[g]["methods"][mi]["parameters"])]

    def failed_text(self, points):
        """A title line naming the methods a figure cannot show (empty when it shows every one)."""
        failed = self.failed(points)
        return "\nnot shown, no answer in any trial: " + ", ".join(failed) if failed else ""

    def title(self, what):
        where = self.shown_text()
        return f"{self.scenario}: {what}" + (f"\n{where}" if where else "") + self.failed_text([self.shown])

    def x_axis(self):
        """The sweep axis drawn along x: the one with the most values (the first of equals)."""
        return max(self.axes, key=lambda a: len(self.values[a])) if self.axes else None

    def numeric(self, axis):
        return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in self.values[axis])

    def answered(self, points):
        """(the fewest trials behind an interval at these grid points, and whose): summary.json's n,
        the trials a method answered, over the methods that answered any; all of them unless one
        failed in some trials, whose intervals then rest on fewer."""
        fewest, who = self.trials, ""
        for g in points:
            for m in self.grid[g]["methods"]:
                n = min((e.get("n") or 0) for e in m["parameters"]) if m["parameters"] else 0
                if 0 < n < fewest:
                    where = f" at grid point {g}" if len(self.grid) > 1 else ""
                    fewest, who = n, f"{m['method']} answered {n} of {self.trials}{where}"
        return fewest, who

    def few_answered(self, points):
        return self.answered(points)[0] < FEW_TRIALS

    def bound_sigma(self, g, pi):
        """The bound σ of parameter pi at grid point g, over the trials of the method that answered
        most of them (summary.json gives each method the bound over its own answered trials, so a
        method that failed everywhere has none and one that failed sometimes a slightly other)."""
        entries = [m["parameters"][pi] for m in self.grid[g]["methods"]]
        best = max(entries, key=lambda e: (e.get("n") or 0, math.isfinite(num(e.get("crlb_sigma")))))
        return num(best.get("crlb_sigma"))

    def per_evaluation(self, mi, g=None):
        """Median wall time per objective evaluation of method mi (s), from summary.json."""
        m = self.grid[self.shown if g is None else g]["methods"][mi]
        v = num(m.get("seconds_per_evaluation"))
        if math.isfinite(v):
            return v
        rt, ev = num(m["runtime_s"]["median"]), num(m["evaluations"]["median"])
        return rt / ev if ev > 0 else math.nan


def seconds_text(s):
    if not math.isfinite(s):
        return "–"
    for unit, f in (("s", 1), ("ms", 1e-3), ("µs", 1e-6)):
        if s >= f:
            return f"{s / f:.3g} {unit}"
    return f"{s / 1e-9:.3g} ns"


# ---- accuracy figures --------------------------------------------------------------------------------

def x_positions(run, axis):
    xs = run.values[axis]
    if run.numeric(axis):
        xs = [float(x) for x in xs]
        logx = min(xs) > 0 and max(xs) / min(xs) >= 4
        return xs, logx, None
    return list(range(len(xs))), False, [str(x) for x in xs]


def set_x(ax, run, axis, xs, logx, ticklabels):
    """The sweep axis along x: its name and unit, ticks at the swept values, a margin for the dodge."""
    name, unit = run.names[axis]
    ax.set_xlabel(with_unit(name, unit), fontsize=8)
    if ticklabels:
        ax.set_xticks(xs)
        ax.set_xticklabels(ticklabels, fontsize=7)
        ax.set_xlim(min(xs) - 0.5, max(xs) + 0.5)
        return
    if logx:
        log_axis(ax, "x", min(xs) / 1.3, max(xs) * 1.3)
    else:
        pad = 0.08 * ((max(xs) - min(xs)) or 1.0)
        ax.set_xlim(min(xs) - pad, max(xs) + pad)
    value_ticks(ax, "x", xs)


def first_column(panels):
    return [ax for ax in panels if ax.get_subplotspec().is_first_col()]


def facets(run, x_axis):
    """The combinations of the other axes' values: one panel each ([] → a single panel)."""
    others = [a for a in run.axes if a != x_axis]
    combos = list(itertools.product(*(run.values[a] for a in others)))
    return others, combos


def point_at(run, x_axis, x_value, others, combo):
    for g in range(len(run.grid)):
        if run.value(g, x_axis) == x_value and all(run.value(g, a) == v for a, v in zip(others, combo)):
            return g
    return None


def facet_title(run, others, combo):
    return ", ".join(f"{run.names[a][0]} = {value_text(v, run.names[a][1])}" for a, v in zip(others, combo))


def plot_sweep_rmse(run, formats):
    x_axis = run.x_axis()
    xs, logx, ticklabels = x_positions(run, x_axis)
    others, combos = facets(run, x_axis)
    failed = run.failed(range(len(run.grid)))
    for pi, p in enumerate(run.params):
        fig, panels = panel_grid(len(combos), share_y=True, legend=run.methods + ["bound σ (raw plots)"],
                                 note=run.few_answered(range(len(run.grid))))
        handles = {}
        ys_all = []
        for ax, combo in zip(panels, combos):
            points = [point_at(run, x_axis, x, others, combo) for x in run.values[x_axis]]
            for rank, mi in enumerate(run.order):
                m = run.methods[mi]
                if m in failed:
                    continue
                # A small sideways offset per method keeps the intervals apart.
                off = (rank - (len(run.order) - 1) / 2) * 0.004
                spread = (max(xs) - min(xs)) or 1.0
                xm, ys, lo, hi = [], [], [], []
                for x, g in zip(xs, points):
                    if g is None:
                        continue
                    e = run.grid[g]["methods"][mi]["parameters"][pi]
                    y = num(e["rmse"])
                    ci = e.get("rmse_ci95") or [None, None]
                    w = whiskers(y, num(ci[0]), num(ci[1]))
                    xm.append(x * 10 ** off if logx else x + off * spread)
                    ys.append(y)
                    lo.append(w[0])
                    hi.append(w[1])
                    ys_all += [y, y - w[0], y + w[1]]
                h = ax.errorbar(xm, ys, yerr=[lo, hi], ms=3, lw=1, capsize=2, **run.styles[m])
                handles[m] = h
            crlb = [run.bound_sigma(g, pi) if g is not None else math.nan for g in points]
            ys_all += crlb
            handles["bound σ (raw plots)"] = ax.plot(xs, crlb, "k--", lw=1.8)[0]
            set_x(ax, run, x_axis, xs, logx, ticklabels)
            if others:
                ax.set_title(facet_title(run, others, combo), fontsize=8)
            ax.grid(True, which="both", alpha=0.3)
        lim = finite_limits(ys_all)
        for ax in panels:
            if lim:
                ax.set_ylim(*lim)
                log_axis(ax, "y", *lim)
            else:
                ax.set_yscale("log")
        for ax in first_column(panels):
            ax.set_ylabel(f"RMSE ({component_unit(p)}), 95 % bootstrap interval", fontsize=8)
        fig.suptitle(f"{run.scenario}: error of the {component_label(p)}" + run.failed_text(range(len(run.grid))),
                     fontsize=10)
        legend_below(fig, list(handles.values()), list(handles.keys()))
        few_trials_note(fig, *run.answered(range(len(run.grid))))
        save(fig, run.d, f"rmse_vs_{p.replace('.', '_')}", formats)


def method_rows_grid(run):
    """One panel per component, one row per method (its name on the first column's axis)."""
    return panel_grid(len(run.params), panel_h=0.09 * len(run.methods) + 0.6, min_panel_w=1.3, label_w=1.1,
                      note=run.few_answered([run.shown]))


def plot_point_rmse(run, formats):
    g = run.grid[run.shown]
    fig, panels = method_rows_grid(run)
    rows = list(range(len(run.order)))
    for pi, (ax, p) in enumerate(zip(panels, run.params)):
        vals = []
        for row, mi in zip(rows, run.order):
            e = g["methods"][mi]["parameters"][pi]
            y = num(e["rmse"])
            if not math.isfinite(y):
                continue  # no answer in any trial: named in the title
            ci = e.get("rmse_ci95") or [None, None]
            err = [[w] for w in whiskers(y, num(ci[0]), num(ci[1]))]
            st = run.styles[run.methods[mi]]
            ax.errorbar([y], [row], xerr=err, fmt=st["marker"], color=st["color"], ms=4, capsize=2)
            vals += [y, num(ci[0]), num(ci[1])]
        c = run.bound_sigma(run.shown, pi)
        if math.isfinite(c):
            ax.axvline(c, color="k", ls="--", lw=1.2)
            vals.append(c)
        ax.set_yticks(rows)
        first = ax.get_subplotspec().is_first_col()
        ax.set_yticklabels([run.methods[mi] for mi in run.order] if first else [""] * len(rows), fontsize=7)
        ax.set_ylim(len(rows) - 0.5, -0.5)
        # Dots on a log axis: a bar's length would depend on where the axis is cut.
        lim = finite_limits(vals)
        if lim:
            ax.set_xlim(*lim)
            log_axis(ax, "x", *lim)
        else:
            ax.set_xscale("log")
        ax.set_xlabel(f"RMSE ({component_unit(p)})", fontsize=8)
        ax.set_title(component_label(p), fontsize=8)
        ax.grid(True, which="both", axis="x", alpha=0.3)
    fig.suptitle(run.title("bias RMSE per method (dots: 95 % bootstrap interval; dashed: the bound σ)"),
                 fontsize=10)
    few_trials_note(fig, *run.answered([run.shown]))
    save(fig, run.d, "bias_rmse", formats)


def efficiency_of(e):
    """Efficiency and its interval (the RMSE's bootstrap interval over the bound σ)."""
    c = num(e.get("crlb_sigma"))
    eff = num(e.get("efficiency"))
    ci = e.get("rmse_ci95") or [None, None]
    if not math.isfinite(eff) or not (c > 0):
        return math.nan, math.nan, math.nan
    return eff, num(ci[0]) / c, num(ci[1]) / c


def plot_efficiency(run, formats):
    sweep = len(run.grid) > 1 and run.axes
    if sweep:
        fig, panels = panel_grid(len(run.params), share_y=True, note=run.few_answered(range(len(run.grid))),
                                 legend=run.methods + ["the bound (efficiency 1)"])
    else:
        fig, panels = method_rows_grid(run)
    handles = {}
    vals = [1.0]
    if sweep:
        x_axis = run.x_axis()
        xs, logx, ticklabels = x_positions(run, x_axis)
        others = [a for a in run.axes if a != x_axis]
        combo = [run.value(run.shown, a) for a in others]
        points = [point_at(run, x_axis, x, others, combo) for x in run.values[x_axis]]
    for pi, (ax, p) in enumerate(zip(panels, run.params)):
        for row, mi in enumerate(run.order):
            m = run.methods[mi]
            st = run.styles[m]
            if sweep:
                xv, ys, lo, hi = [], [], [], []
                for x, g in zip(xs, points):
                    if g is None:
                        continue
                    eff, a, b = efficiency_of(run.grid[g]["methods"][mi]["parameters"][pi])
                    xv.append(x)
                    ys.append(eff)
                    lo.append(a)
                    hi.append(b)
                    vals += [eff, a, b]
                if not any(math.isfinite(y) for y in ys):
                    continue
                line = ax.plot(xv, ys, lw=1, ms=3, **st)[0]
                # Light enough that twenty overlapping bands still show the lines through them.
                ax.fill_between(xv, lo, hi, color=st["color"], alpha=min(0.2, 1.2 / len(run.methods)), lw=0)
                handles[m] = line
            else:
                eff, a, b = efficiency_of(run.grid[run.shown]["methods"][mi]["parameters"][pi])
                if not math.isfinite(eff):
                    continue
                ax.plot([a, b], [row, row], color=st["color"], lw=5, alpha=0.35, solid_capstyle="butt")
                ax.plot([eff], [row], st["marker"], color=st["color"], ms=4)
                vals += [eff, a, b]
        if sweep:
            handles["the bound (efficiency 1)"] = ax.axhline(1.0, color="k", ls="--", lw=1.2)
            set_x(ax, run, x_axis, xs, logx, ticklabels)
        else:
            ax.axvline(1.0, color="k", ls="--", lw=1.2)
            ax.set_yticks(range(len(run.order)))
            first = ax.get_subplotspec().is_first_col()
            ax.set_yticklabels([run.methods[mi] for mi in run.order] if first else [""] * len(run.order),
                               fontsize=7)
            ax.set_ylim(len(run.order) - 0.5, -0.5)
            ax.set_xlabel("RMSE / bound σ", fontsize=8)
        ax.set_title(component_label(p), fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
    lim = finite_limits(vals)
    for ax in panels:
        if lim:
            (ax.set_ylim if sweep else ax.set_xlim)(*lim)
            log_axis(ax, "y" if sweep else "x", *lim)
    if sweep:
        for ax in first_column(panels):
            ax.set_ylabel("efficiency RMSE / bound σ", fontsize=8)
        others_text = facet_title(run, others, combo)
        title = f"{run.scenario}: efficiency, band = 95 % bootstrap interval, dashed = the bound"
        if others_text:
            title += f"\nat {others_text} (grid point {run.shown})"
        title += run.failed_text([g for g in points if g is not None])
        fig.suptitle(title, fontsize=10)
        legend_below(fig, list(handles.values()), list(handles.keys()))
    else:
        fig.suptitle(run.title("efficiency RMSE / bound σ (dot; band: 95 % bootstrap interval; dashed: the bound)"),
                     fontsize=10)
    few_trials_note(fig, *run.answered([g for g in points if g is not None] if sweep else [run.shown]))
    save(fig, run.d, "efficiency", formats)


# ---- cost and convergence ------------------------------------------------------------------------------

def plot_runtime(run, formats):
    g = run.grid[run.shown]
    fig, ax = plt.subplots(figsize=(PAGE_W, 0.16 * len(run.methods) + 1.2))
    factor, unit = time_unit([num(g["methods"][mi]["runtime_s"]["median"]) for mi in run.order])
    vals = []
    for row, mi in enumerate(run.order):
        rt = g["methods"][mi]["runtime_s"]
        med, q1, q3 = (factor * num(rt[k]) for k in ("median", "q1", "q3"))
        if not math.isfinite(med):
            continue
        err = [[w] for w in whiskers(med, q1, q3)]
        st = run.styles[run.methods[mi]]
        ax.errorbar([med], [row], xerr=err, fmt=st["marker"], color=st["color"], ms=5, capsize=2)
        vals += [med, q1, q3]
    ax.set_yticks(range(len(run.order)))
    ax.set_yticklabels([run.methods[mi] for mi in run.order], fontsize=7)
    ax.set_ylim(len(run.order) - 0.5, -0.5)
    lim = finite_limits(vals)
    if lim:
        ax.set_xlim(*lim)
        log_axis(ax, "x", *lim)
    ax.set_xlabel(f"wall time per trial ({unit}): median, whiskers the interquartile range", fontsize=8)
    ax.set_title(run.title("runtime per method"), fontsize=9)
    ax.grid(True, which="both", axis="x", alpha=0.3)
    few_trials_note(fig, *run.answered([run.shown]))  # the interquartile range of so few trials is as unsure
    save(fig, run.d, "runtime", formats)


def cost_label(run, mi):
    return f"{run.methods[mi]} ({seconds_text(run.per_evaluation(mi))}/eval.)"


def budget_axis(ax, run, top):
    hi = min(x for x in (run.budget, top) if x) if (run.budget or top) else None
    if hi and hi > 1:
        ax.set_xlim(1, hi)
        log_axis(ax, "x", 1, hi)
    else:
        ax.set_xscale("log")


def plot_anytime(run, formats):
    g = run.grid[run.shown]
    fig, ax = plt.subplots(figsize=(PAGE_W, 3.4))
    handles, labels, vals, top = [], [], [], 1
    for mi in run.order:
        curve = g["methods"][mi].get("anytime", [])
        if len(curve) < 2:
            continue
        ev = [c["evaluations"] for c in curve]
        ys = [num(c["median_obs_norm_error"]) for c in curve]
        handles.append(ax.plot(ev, ys, ms=3, lw=1, **run.styles[run.methods[mi]])[0])
        labels.append(cost_label(run, mi))
        vals += ys
        top = max(top, max(ev))
    handles.append(ax.axhline(1.0, color="k", ls="--", lw=1))
    labels.append("the bound (1 σ)")
    budget_axis(ax, run, top)
    lim = finite_limits(vals)
    if lim:
        ax.set_ylim(min(lim[0], 0.8), max(lim[1], 1.25))
        log_axis(ax, "y", *ax.get_ylim())
    ax.set_xlabel("objective evaluations" + (f" (budget {run.budget})" if run.budget else ""), fontsize=8)
    ax.set_ylabel("median error of the incumbent\n(observable subspace, bound σ units)", fontsize=8)
    ax.set_title(run.title("anytime convergence"), fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    legend_below(fig, handles, labels, "method (wall time per evaluation)")
    save(fig, run.d, "anytime", formats)


def read_runs(path, grid_point):
    """{method: [(evaluations list, incumbent error list) per trial]} of one grid point: the error of
    the method's own incumbent at each checkpoint, as trace.csv holds it (not a running minimum)."""
    if not os.path.exists(path):
        return {}
    runs = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        for row in reader:
            try:
                if int(row[col.GRID_POINT]) != grid_point:
                    continue
                y = float(row[col.OBS_NORM_ERROR])
                e = int(row[col.EVALUATIONS])
            except (KeyError, TypeError, ValueError) as err:
                raise InputError(f"{path}:{reader.line_num}: {err}")
            if not math.isfinite(y):
                continue
            trials = runs.setdefault(row[col.METHOD], {})
            ev, errs = trials.setdefault(row[col.TRIAL], ([], []))
            ev.append(e)
            errs.append(y)
    return {m: list(t.values()) for m, t in runs.items()}


def first_hit(ev, err, tau):
    for e, y in zip(ev, err):
        if y <= tau:
            return e
    return None


def plot_ert_ecdf(run, formats):
    runs = read_runs(os.path.join(run.d, "trace.csv"), run.shown)
    if not runs:
        return False
    taus = [10 ** (k / 8) for k in range(0, 17)]  # 1 … 100 bound σ
    idx = {m: i for i, m in enumerate(run.methods)}
    fig, ax = plt.subplots(figsize=(PAGE_W, 3.4))
    handles, labels = [], []
    for mi in run.order:
        m = run.methods[mi]
        if m not in runs:
            continue
        ert = []
        for tau in taus:
            hits = [first_hit(ev, err, tau) for ev, err in runs[m]]
            spent = sum(h if h is not None else ev[-1] for h, (ev, _) in zip(hits, runs[m]))
            n = sum(h is not None for h in hits)
            ert.append(spent / n if n else math.nan)
        handles.append(ax.plot(taus, ert, ms=3, lw=1, **run.styles[m])[0])
        labels.append(cost_label(run, idx[m]))
    if run.budget:
        # ERT counts the evaluations of failed runs too, so it can exceed one run's budget.
        handles.append(ax.axhline(float(run.budget), color="0.45", ls=":", lw=1))
        labels.append(f"one run's budget ({run.budget})")
    log_axis(ax, "x", 1, 100)
    ax.set_xlim(100, 1)
    finite = [y for line in handles for y in line.get_ydata() if math.isfinite(y) and y > 0]
    if finite:
        log_axis(ax, "y", min(finite) / 1.3, max(finite) * 1.3)
    ax.set_xlabel("target: error τ of the incumbent (bound σ units), harder to the right", fontsize=8)
    ax.set_ylabel("expected running time (objective evaluations)\nabove one run's budget: most runs fail",
                  fontsize=8)
    ax.set_title(run.title("ERT to reach τ"), fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    legend_below(fig, handles, labels, "method (wall time per evaluation)")
    save(fig, run.d, "ert", formats)

    top = max(e for m in runs for ev, _ in runs[m] for e in ev)
    if run.budget:
        top = min(top, int(run.budget))
    budgets = sorted({max(1, round(10 ** (k / 10))) for k in range(0, int(10 * math.log10(max(top, 1))) + 1)}
                     | {top})
    fig, ax = plt.subplots(figsize=(PAGE_W, 3.4))
    handles, labels = [], []
    for mi in run.order:
        m = run.methods[mi]
        if m not in runs:
            continue
        frac = []
        for b in budgets:
            hit = 0
            for ev, err in runs[m]:
                now = math.inf  # the incumbent's error after b evaluations
                for e, y in zip(ev, err):
                    if e <= b:
                        now = y
                hit += sum(now <= tau for tau in taus)
            frac.append(hit / (len(runs[m]) * len(taus)))
        handles.append(ax.step(budgets, frac, where="post", color=run.styles[m]["color"],
                               linestyle=run.styles[m]["linestyle"], lw=1)[0])
        labels.append(cost_label(run, idx[m]))
    budget_axis(ax, run, top)
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("objective evaluations" + (f" (budget {run.budget})" if run.budget else ""), fontsize=8)
    ax.set_ylabel("fraction of (run, τ) pairs with the incumbent's\nerror ≤ τ, τ in [1, 100] bound σ",
                  fontsize=8)
    ax.set_title(run.title("ECDF of the incumbent's error"), fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    legend_below(fig, handles, labels, "method (wall time per evaluation)")
    save(fig, run.d, "ecdf", formats)
    return True


def main(argv):
    ap = argparse.ArgumentParser(description="Figures of a regbench run directory.")
    ap.add_argument("run_dir")
    ap.add_argument("--grid-point", type=int, default=None,
                    help="the grid point of the one-point figures (default: the middle one)")
    ap.add_argument("--format", default="png,pdf", help="comma-separated: png, pdf, svg (default png,pdf)")
    a = ap.parse_args(argv)
    formats = [f for f in a.format.split(",") if f]
    bad = [f for f in formats if f not in ("png", "pdf", "svg")]
    if bad or not formats:
        raise InputError(f"--format {a.format}: give png, pdf and/or svg")
    if not os.path.isdir(a.run_dir):
        raise InputError(f"{a.run_dir}: not a directory")
    try:
        return draw(Run(a.run_dir, a.grid_point), a)
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as e:
        # A summary.json with a field of the wrong type, or damaged below its top-level fields: named,
        # not a traceback.
        raise InputError(f"{os.path.join(a.run_dir, 'summary.json')}: not a regbench summary "
                         f"({type(e).__name__}: {e})")


def draw(run, a):
    """Every figure of the run (main's choices in `a`)."""
    formats = [f for f in a.format.split(",") if f]
    fewest, whose = run.answered(range(len(run.grid)))
    if fewest < FEW_TRIALS:
        print(f"plot_run.py: warning: {fewest} trials per grid point{f' ({whose})' if whose else ''}: the "
              f"figures' bootstrap intervals are unreliable below {FEW_TRIALS}", file=sys.stderr)
    if len(run.grid) > 1 and run.axes:
        plot_sweep_rmse(run, formats)
    else:
        plot_point_rmse(run, formats)
    plot_efficiency(run, formats)
    plot_runtime(run, formats)
    plot_anytime(run, formats)
    if not plot_ert_ecdf(run, formats):
        stale = [n for n in ("ert", "ecdf") if any(os.path.exists(os.path.join(a.run_dir, f"{n}.{f}")) for f in formats)]
        print(f"plot_run.py: ert and ecdf not drawn: {os.path.join(a.run_dir, 'trace.csv')} is missing or holds no "
              f"trace of grid point {run.shown} (committed results leave trace.csv out; rerun the run to draw them)"
              + (f"; {', '.join(stale)} in {a.run_dir} are older, from the run that wrote them" if stale else ""),
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except (InputError, OutputRefused) as e:
        print(f"plot_run.py: {e}", file=sys.stderr)
        sys.exit(2)
