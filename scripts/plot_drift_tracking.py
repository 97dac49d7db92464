#!/usr/bin/env python3
"""Sequential and windowed estimators of a drifting bias against the posterior bound, per time.

    /usr/bin/python3 scripts/plot_drift_tracking.py DIR COMMAND COMMIT

Reads DIR/tracking.csv and DIR/tracking.run.json (`regbench track`'s tracking.csv and run.json, docs/bounds.md §7). Per method, mode
(window: the window's plots alone; to_date: every plot so far) and window end t_k, over the trials:
the RMS of the error estimate − b(t_k) of each drifting parameter (walk rate > 0), the posterior
bound σ (√ of the mean over trials of its variance) in its two approximations (each window's
information spread over it, or placed at its end) and the efficiency RMS / the spread bound (1 =
efficient) with a 95 % interval from the χ² distribution of
the mean square (N trials: N·RMS²/σ² ~ χ²_N for an unbiased Gaussian error); the window-alone
bound beside it; and the method's consistency, the mean of (error / its own σ)² (≈ 1 for a filter
whose σ is right). Writes DIR/tracking.md and DIR/tracking.png / .pdf.
"""
import csv
import json
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from scipy.stats import chi2  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_run import save  # noqa: E402


# One colour per method; grey and black are the bounds'.
COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive",
           "tab:cyan"]


def number(text):
    try:
        return float(text)
    except ValueError:
        return math.nan


def read(directory):
    """(run.json, drifting parameters, {(method, mode, parameter, window): [rows]})."""
    run = json.load(open(os.path.join(directory, "tracking.run.json")))
    groups = defaultdict(list)
    drifting = set()
    with open(os.path.join(directory, "tracking.csv"), newline="") as f:
        for row in csv.DictReader(f):
            for p in run["parameters"]:
                if number(row["walk_rate_" + p]) > 0:
                    drifting.add(p)
                groups[(row["method"], row["mode"], p, int(row["window"]))].append(row)
    return run, [p for p in run["parameters"] if p in drifting], groups


def figures(rows, p):
    """Per (method, mode, parameter, window): the statistics of the header."""
    err = [number(r["err_" + p]) for r in rows]
    err = [e for e in err if math.isfinite(e)]
    bound = [number(r["posterior_crlb_" + p]) for r in rows]
    spread = [number(r["spread_crlb_" + p]) for r in rows]
    alone = [number(r["window_crlb_" + p]) for r in rows]
    nees = [(number(r["err_" + p]) / number(r["sd_" + p])) ** 2 for r in rows
            if math.isfinite(number(r["err_" + p])) and number(r["sd_" + p]) > 0]
    n = len(err)

    def mean_sigma(values):
        v = [x * x for x in values if math.isfinite(x)]
        return math.sqrt(sum(v) / len(v)) if v else math.nan

    rms = math.sqrt(sum(e * e for e in err) / n) if n else math.nan
    sigma = mean_sigma(bound)
    spread_sigma = mean_sigma(spread)
    eff = rms / spread_sigma if n and spread_sigma > 0 else math.nan
    lo = eff * math.sqrt(n / chi2.ppf(0.975, n)) if n else math.nan
    hi = eff * math.sqrt(n / chi2.ppf(0.025, n)) if n else math.nan
    return {"time": number(rows[0]["end_s"]), "n": n, "rms": rms, "bound": sigma, "alone": mean_sigma(alone),
            "spread": spread_sigma, "eff": eff, "lo": lo, "hi": hi,
            "eff_end": rms / sigma if n and sigma > 0 else math.nan,
            "nees": sum(nees) / len(nees) if nees else math.nan}


def main():
    directory, command, commit = sys.argv[1], sys.argv[2], sys.argv[3]
    run, drifting, groups = read(directory)
    if not drifting:
        sys.exit("plot_drift_tracking.py: no parameter drifts in tracking.csv (walk rate 0 everywhere)")
    series = defaultdict(list)
    for (method, mode, p, w), rows in sorted(groups.items(), key=lambda kv: (kv[0][0], kv[0][1], kv[0][2], kv[0][3])):
        if p in drifting:
            series[(method, mode, p)].append(figures(rows, p))
    labels = [m["label"] for m in run["methods"]]
    fig, axes = plt.subplots(len(drifting), 2, figsize=(11, 3.8 * len(drifting)), squeeze=False)
    for i, p in enumerate(drifting):
        ax_rms, ax_eff = axes[i]
        first = series[(labels[0], "window", p)]
        ax_rms.plot([f["time"] for f in first], [f["spread"] for f in first], "k-", linewidth=2.5,
                    label="posterior bound, each window's information spread over it")
        ax_rms.plot([f["time"] for f in first], [f["bound"] for f in first], "k-.", linewidth=1.5,
                    label="the same, placed at each window's end")
        ax_rms.plot([f["time"] for f in first], [f["alone"] for f in first], "k:", label="bound of the window alone")
        for method, colour in zip(labels, COLOURS):  # one colour per method, a line style per mode
            for mode, style in [("window", "--"), ("to_date", "-")]:
                s = series[(method, mode, p)]
                t = [f["time"] for f in s]
                ax_rms.plot(t, [f["rms"] for f in s], style, marker="o", markersize=3, color=colour,
                            label=f"{method} ({mode.replace('_', ' ')})")
                ax_eff.errorbar(t, [f["eff"] for f in s],
                                yerr=[[f["eff"] - f["lo"] for f in s], [f["hi"] - f["eff"] for f in s]],
                                linestyle=style, marker="o", markersize=3, capsize=2, color=colour)
        ax_eff.axhline(1.0, color="grey", linewidth=1)
        ax_rms.set_yscale("log")
        ax_eff.set_yscale("log")
        for ax in (ax_rms, ax_eff):
            ax.set_xlabel("window end t_k (s)")
            ax.grid(alpha=0.3, which="both")
        ax_rms.set_ylabel(f"RMS error of {p} at t_k")
        ax_eff.set_ylabel("RMS / posterior bound (spread)")
        if i == 0:
            handles, names = ax_rms.get_legend_handles_labels()
            fig.legend(handles, names, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8,
                       title="window: dashed, to date: solid", title_fontsize=8)
    fig.suptitle(f"{run['trials']} trials, {run['window_s']:g} s windows: error of b(t_k) against the posterior "
                 "Cramér–Rao bound of the random walk (bars: 95 % χ² intervals)", fontsize=10)
    save(fig, directory, "tracking", ["png", "pdf"])

    lines = ["# Drifting biases: sequential and windowed estimators against the posterior bound", "",
             f"Generated by `{command}` ({commit}): `regbench track` on the scenario in the script's header, "
             f"{run['trials']} trials, {run['window_s']:g} s windows. Per window end t_k the RMS over the trials of "
             "the error of b(t_k), the posterior Cramér–Rao bound of the trial's random walk fed with each window's "
             "raw-plot information (docs/bounds.md §7), and the efficiency RMS / bound with a 95 % χ² interval; "
             "`window`: the method on the window's plots alone, `to_date`: on every plot before t_k (a filter's "
             "sequential estimate). Two approximations of the exact bound (every plot seeing the bias at its own "
             "time), neither proven to lie below it: `spread`, each window's information spread evenly over it (ten "
             "segments), and `at the end`, all of a window's plots placed at t_k, which credits them with more "
             "than they know about b(t_k) where a window's information is large against the walk within it. "
             "Efficiency is RMS / the spread bound. NEES: the mean of (error / the method's own σ)², about 1 when the method's σ "
             "is right. `tracking.csv` and `tracking.run.json` are beside this file; the figure is `tracking.png`.", ""]
    methods = run["methods"]
    lines.append("Methods: " + "; ".join(f"`{m['label']}` = {m['name']} {json.dumps(m['options'])}" for m in methods)
                 + ".")
    lines.append("")
    for p in drifting:
        lines += [f"## {p}", "", "| method | mode | t_k (s) | trials | RMS | bound (spread) | bound (at the end) | "
                  "window-alone bound | RMS / spread [95 %] | RMS / end | NEES |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for method in labels:
            for mode in ("window", "to_date"):
                for f in series[(method, mode, p)]:
                    lines.append(f"| {method} | {mode} | {f['time']:g} | {f['n']} | {f['rms']:.4g} | {f['spread']:.4g} | "
                                 f"{f['bound']:.4g} | {f['alone']:.4g} | {f['eff']:.3g} [{f['lo']:.3g}, {f['hi']:.3g}] | "
                                 f"{f['eff_end']:.3g} | {f['nees']:.3g} |")
        lines.append("")
    open(os.path.join(directory, "tracking.md"), "w").write("\n".join(lines))


if __name__ == "__main__":
    main()
