#!/usr/bin/python3
"""Plots of a regbench run directory (summary.json + trials.csv).

usage: /usr/bin/python3 scripts/plot_run.py RUN_DIR

Writes into RUN_DIR:
  rmse_vs_<parameter>.png  (with a sweep) RMSE of each bias component against the swept value, one
                           line per method with its 95 % bootstrap interval, and the CRLB sigma
                           curve (dashed black)
  bias_rmse.png            (without a sweep) RMSE per method and component as dots with their 95 %
                           bootstrap interval, the CRLB sigma marked
  runtime.png              runtime per method (median and IQR over trials, dots on a log scale)
Methods are grouped by family (one hue per family) in every figure, in the same order.
  anytime.png              median best-so-far normalised error against objective evaluations
  ert.png, ecdf.png        (from trace.csv) the expected running time to reach an error of tau
                           CRLB sigma, against tau; and the ECDF over runs and targets
                           tau in [1, 100] against evaluations (IOHanalyzer's fixed-target and
                           fixed-budget views). As in IOHanalyzer, a run's error is its best so
                           far, at the trace's log-spaced checkpoints.
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Methods are grouped by family; a family has one hue, its members shades of it and their own
# marker, so that twenty lines stay readable and a method keeps its colour in every figure.
FAMILIES = [
    ("paper GA", ("paper-ga", "paper-objective"), plt.cm.Reds),
    ("pagmo2", ("pagmo-",), plt.cm.Oranges),
    ("NLopt", ("nlopt-",), plt.cm.Greens),
    ("Ceres LS / ML", ("ceres-", "ml-track"), plt.cm.Blues),
    ("linearised", ("rtqc", "ls-linear", "gls", "median"), plt.cm.Purples),
    ("Kalman", ("ekf-", "askf"), plt.cm.Greys),
]
MARKERS = ["o", "s", "^", "v", "D", "P", "X"]
LINESTYLES = ["-", "--", "-.", ":"]


def family_of(method):
    for i, (_, prefixes, _) in enumerate(FAMILIES):
        if method.startswith(prefixes):
            return i
    return len(FAMILIES)


def method_styles(methods):
    """Colour, marker and line style per method, by family and rank within the family."""
    members = {}
    for m in sorted(methods, key=lambda m: (family_of(m), m)):
        members.setdefault(family_of(m), []).append(m)
    styles = {}
    for f, ms in members.items():
        cmap = FAMILIES[f][2] if f < len(FAMILIES) else plt.cm.copper
        for k, m in enumerate(ms):
            shade = 0.9 - 0.45 * k / max(1, len(ms) - 1) if len(ms) > 1 else 0.7
            styles[m] = {"color": cmap(shade), "marker": MARKERS[k % len(MARKERS)],
                         "linestyle": LINESTYLES[k % len(LINESTYLES)]}
    return styles


def ordered(methods):
    """Methods in family order (the order of every legend and axis)."""
    return sorted(range(len(methods)), key=lambda i: (family_of(methods[i]), methods[i]))


def whiskers(value, lo, hi):
    """Distances from value down to lo and up to hi, for errorbar (0 where a limit is unknown)."""
    below = max(0.0, value - lo) if math.isfinite(lo) else 0.0
    above = max(0.0, hi - value) if math.isfinite(hi) else 0.0
    return below, above


def unit_of(parameter):
    c = parameter.split(".")[-1]
    return {"range": "m", "azimuth": "°", "elevation": "°", "range_gain": "1", "time": "s"}.get(c, "")


def num(v):
    if v is None:
        return math.nan
    if isinstance(v, str):
        return {"inf": math.inf, "-inf": -math.inf}.get(v, math.nan)
    return float(v)


def swept_values(grid):
    xs = []
    for g in grid:
        vals = g.get("values", [])
        if not vals or not isinstance(vals[0].get("value"), (int, float)):
            return None, None
        xs.append(float(vals[0]["value"]))
    name = grid[0]["values"][0]["parameter"] if grid and grid[0].get("values") else None
    return name, xs


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = sys.argv[1]
    with open(os.path.join(d, "summary.json")) as f:
        s = json.load(f)
    grid = s["grid_points"]
    methods = s["methods"]
    params = s["parameters"]
    sweep_name, xs = swept_values(grid)

    styles = method_styles(methods)
    order = ordered(methods)
    if sweep_name is not None and len(grid) > 1:
        for pi, p in enumerate(params):
            fig, ax = plt.subplots(figsize=(8, 5.5))
            logx = min(xs) > 0 and max(xs) / min(xs) >= 10
            for rank, mi in enumerate(order):
                m = methods[mi]
                # A small sideways offset per method keeps the intervals apart.
                off = (rank - (len(order) - 1) / 2) * 0.006
                xm = [x * 10 ** off for x in xs] if logx else [x + off * (max(xs) - min(xs)) for x in xs]
                ys = [num(g["methods"][mi]["parameters"][pi]["rmse"]) for g in grid]
                ci = [g["methods"][mi]["parameters"][pi].get("rmse_ci95") or [None, None] for g in grid]
                lo, hi = zip(*(whiskers(y, num(c[0]), num(c[1])) for y, c in zip(ys, ci)))
                ax.errorbar(xm, ys, yerr=[list(lo), list(hi)], ms=3, lw=1, capsize=2, label=m, **styles[m])
            crlb = [num(g["methods"][0]["parameters"][pi]["crlb_sigma"]) for g in grid]
            ax.plot(xs, crlb, "k--", lw=2, label="CRLB σ")
            if logx:
                ax.set_xscale("log")
            ax.set_xlabel(sweep_name)
            ax.set_ylabel(f"RMSE of {p} ({unit_of(p)}), 95 % bootstrap interval")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7, ncol=2)
            ax.set_title(f"{s['scenario']}: {p} error against {sweep_name}")
            fig.tight_layout()
            fig.savefig(os.path.join(d, f"rmse_vs_{p.replace('.', '_')}.png"), dpi=110)
            plt.close(fig)
    else:
        g = grid[0]
        rows = list(range(len(order)))
        fig, axes = plt.subplots(1, len(params), figsize=(4 * len(params), 0.32 * len(methods) + 2),
                                 squeeze=False)
        for pi, p in enumerate(params):
            ax = axes[0][pi]
            for row, mi in zip(rows, order):
                m = g["methods"][mi]
                y = num(m["parameters"][pi]["rmse"])
                ci = m["parameters"][pi].get("rmse_ci95") or [None, None]
                lo, hi = num(ci[0]), num(ci[1])
                err = [[w] for w in whiskers(y, lo, hi)]
                st = styles[methods[mi]]
                ax.errorbar([y], [row], xerr=err, fmt=st["marker"], color=st["color"], ms=5, capsize=2)
            c = num(g["methods"][0]["parameters"][pi]["crlb_sigma"])
            if math.isfinite(c):
                ax.axvline(c, color="k", ls="--", label="CRLB σ")
                ax.legend(fontsize=8)
            ax.set_yticks(rows)
            ax.set_yticklabels([methods[mi] for mi in order] if pi == 0 else [""] * len(rows), fontsize=8)
            ax.invert_yaxis()
            # Dots on a log axis: a bar's length would depend on where the axis is cut.
            ax.set_xscale("log")
            ax.set_xlabel(f"RMSE ({unit_of(p)})")
            ax.set_title(p)
            ax.grid(True, which="both", axis="x", alpha=0.3)
        fig.suptitle(f"{s['scenario']}: bias RMSE per method (dots, 95 % bootstrap interval)")
        fig.tight_layout()
        fig.savefig(os.path.join(d, "bias_rmse.png"), dpi=110)
        plt.close(fig)

    # Runtime per method: median and IQR over the first grid point's trials, as dots on a log axis.
    fig, ax = plt.subplots(figsize=(7, 0.32 * len(methods) + 1.5))
    for row, mi in enumerate(order):
        rt = grid[0]["methods"][mi]["runtime_s"]
        med, q1, q3 = num(rt["median"]), num(rt["q1"]), num(rt["q3"])
        err = [[w] for w in whiskers(med, q1, q3)]
        st = styles[methods[mi]]
        ax.errorbar([med], [row], xerr=err, fmt=st["marker"], color=st["color"], ms=5, capsize=2)
    ax.set_yticks(range(len(order)))
    ax.set_yticklabels([methods[mi] for mi in order], fontsize=8)
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlabel("wall time per trial (s): median, whiskers the interquartile range")
    ax.set_title(f"{s['scenario']}: runtime per method")
    ax.grid(True, which="both", axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "runtime.png"), dpi=110)
    plt.close(fig)

    # Anytime convergence at the first grid point (the middle one for a sweep).
    g = grid[len(grid) // 2]
    fig, ax = plt.subplots(figsize=(7, 5))
    for mi in order:
        m = g["methods"][mi]
        curve = m.get("anytime", [])
        if len(curve) < 2:
            continue
        ax.plot([c["evaluations"] for c in curve], [c["median_obs_norm_error"] for c in curve],
                ms=3, label=m["method"], **styles[m["method"]])
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("objective evaluations")
    ax.set_ylabel("median best-so-far normalised error (CRLB σ units)")
    ax.axhline(1.0, color="k", ls=":", lw=1)
    lbl = g.get("label") or s["scenario"]
    ax.set_title(f"anytime convergence ({lbl})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "anytime.png"), dpi=110)
    plt.close(fig)

    runs = read_runs(os.path.join(d, "trace.csv"), grid.index(g))
    if runs:
        plot_ert_ecdf(d, runs, [methods[mi] for mi in order], styles, lbl, s.get("max_evaluations"))
    return 0


def read_runs(path, grid_point):
    """{method: [(evaluations list, best-so-far error list) per trial]} of one grid point."""
    if not os.path.exists(path):
        return {}
    runs = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if int(row["grid_point"]) != grid_point:
                continue
            try:
                y = float(row["obs_norm_error"])
            except ValueError:
                continue
            if not math.isfinite(y):
                continue
            trials = runs.setdefault(row["method"], {})
            ev, err = trials.setdefault(row["trial"], ([], []))
            ev.append(int(row["evaluations"]))
            err.append(min(y, err[-1]) if err else y)
    return {m: list(t.values()) for m, t in runs.items()}


def first_hit(ev, err, tau):
    for e, y in zip(ev, err):
        if y <= tau:
            return e
    return None


def plot_ert_ecdf(d, runs, methods, styles, label, budget):
    taus = [10 ** (k / 8) for k in range(0, 17)]  # 1 … 100 CRLB σ
    fig, ax = plt.subplots(figsize=(7, 5))
    for m in methods:
        if m not in runs:
            continue
        ert = []
        for tau in taus:
            hits = [first_hit(ev, err, tau) for ev, err in runs[m]]
            spent = sum(h if h is not None else ev[-1] for h, (ev, _) in zip(hits, runs[m]))
            n = sum(h is not None for h in hits)
            ert.append(spent / n if n else math.nan)
        ax.plot(taus, ert, ms=3, label=m, **styles[m])
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.invert_xaxis()
    ax.set_xlabel("target: normalised error τ (CRLB σ units), harder to the right")
    ax.set_ylabel("expected running time (objective evaluations)")
    ax.set_title(f"ERT to reach τ ({label})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "ert.png"), dpi=110)
    plt.close(fig)

    top = max(e for m in runs for ev, _ in runs[m] for e in ev)
    budgets = sorted({max(1, round(10 ** (k / 10))) for k in range(0, int(10 * math.log10(top)) + 2)})
    fig, ax = plt.subplots(figsize=(7, 5))
    for m in methods:
        if m not in runs:
            continue
        frac = []
        for b in budgets:
            hit = 0
            for ev, err in runs[m]:
                best = math.inf
                for e, y in zip(ev, err):
                    if e <= b:
                        best = y
                hit += sum(best <= tau for tau in taus)
            frac.append(hit / (len(runs[m]) * len(taus)))
        ax.step(budgets, frac, where="post", label=m, color=styles[m]["color"],
                linestyle=styles[m]["linestyle"])
    ax.set_xscale("log")
    ax.set_ylim(0, 1.02)
    ax.set_xlabel("objective evaluations" + (f" (budget {budget})" if budget else ""))
    ax.set_ylabel("fraction of (run, τ) pairs reached, τ in [1, 100] CRLB σ")
    ax.set_title(f"ECDF of the anytime error ({label})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "ecdf.png"), dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
