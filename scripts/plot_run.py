#!/usr/bin/python3
"""Plots of a regbench run directory (summary.json + trials.csv).

usage: /usr/bin/python3 scripts/plot_run.py RUN_DIR

Writes into RUN_DIR:
  rmse_vs_<parameter>.png  (with a sweep) RMSE of each bias component against the swept value, one
                           line per method, with the CRLB sigma curve (dashed black)
  bias_rmse.png            (without a sweep) RMSE per method and component, the CRLB sigma marked
  runtime.png              runtime per method (median and IQR over trials; log scale)
  anytime.png              median best-so-far normalised error against objective evaluations
"""
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from cycler import cycler  # noqa: E402

# Up to 20 methods distinguishable: 20 colours, and line styles / markers cycling independently.
plt.rcParams["axes.prop_cycle"] = (
    cycler(color=[plt.cm.tab20(i) for i in range(20)])
    + cycler(linestyle=["-", "--", "-.", ":"] * 5)
    + cycler(marker=["o", "s", "^", "v", "D"] * 4))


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

    if sweep_name is not None and len(grid) > 1:
        for pi, p in enumerate(params):
            fig, ax = plt.subplots(figsize=(7, 5))
            for mi, m in enumerate(methods):
                ys = [num(g["methods"][mi]["parameters"][pi]["rmse"]) for g in grid]
                ax.plot(xs, ys, ms=3, label=m)
            crlb = [num(g["methods"][0]["parameters"][pi]["crlb_sigma"]) for g in grid]
            ax.plot(xs, crlb, "k--", lw=2, label="CRLB σ")
            if min(xs) > 0 and max(xs) / min(xs) >= 10:
                ax.set_xscale("log")
            ax.set_xlabel(sweep_name)
            ax.set_ylabel(f"RMSE of {p}")
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7, ncol=2)
            ax.set_title(f"{s['scenario']}: {p} error against {sweep_name}")
            fig.tight_layout()
            fig.savefig(os.path.join(d, f"rmse_vs_{p.replace('.', '_')}.png"), dpi=110)
            plt.close(fig)
    else:
        g = grid[0]
        fig, axes = plt.subplots(1, len(params), figsize=(4 * len(params), 5), squeeze=False)
        for pi, p in enumerate(params):
            ax = axes[0][pi]
            ys = [num(m["parameters"][pi]["rmse"]) for m in g["methods"]]
            lo = [num(m["parameters"][pi]["rmse_ci95"][0]) for m in g["methods"]]
            hi = [num(m["parameters"][pi]["rmse_ci95"][1]) for m in g["methods"]]
            err = [[max(0.0, y - l) if math.isfinite(l) else 0.0 for y, l in zip(ys, lo)],
                   [max(0.0, h - y) if math.isfinite(h) else 0.0 for y, h in zip(ys, hi)]]
            ax.barh(range(len(methods)), ys, xerr=err, color="tab:blue", alpha=0.7)
            c = num(g["methods"][0]["parameters"][pi]["crlb_sigma"])
            if math.isfinite(c):
                ax.axvline(c, color="k", ls="--", label="CRLB σ")
                ax.legend(fontsize=8)
            ax.set_yticks(range(len(methods)))
            ax.set_yticklabels(methods if pi == 0 else [""] * len(methods), fontsize=8)
            ax.set_xscale("log")
            ax.set_title(f"RMSE {p}")
            ax.grid(True, which="both", axis="x", alpha=0.3)
        fig.suptitle(f"{s['scenario']}: bias RMSE per method (95 % bootstrap CI)")
        fig.tight_layout()
        fig.savefig(os.path.join(d, "bias_rmse.png"), dpi=110)
        plt.close(fig)

    # Runtime per method: median and IQR over every grid point's trials (first grid point when many).
    fig, ax = plt.subplots(figsize=(7, 0.35 * len(methods) + 1.5))
    med, q1, q3 = [], [], []
    for mi in range(len(methods)):
        vals = [num(g["methods"][mi]["runtime_s"]["median"]) for g in grid]
        vals = [v for v in vals if math.isfinite(v)]
        med.append(sorted(vals)[len(vals) // 2] if vals else math.nan)
        q1.append(num(grid[0]["methods"][mi]["runtime_s"]["q1"]))
        q3.append(num(grid[0]["methods"][mi]["runtime_s"]["q3"]))
    err = [[max(0.0, m - a) if math.isfinite(a) else 0 for m, a in zip(med, q1)],
           [max(0.0, b - m) if math.isfinite(b) else 0 for m, b in zip(med, q3)]]
    ax.barh(range(len(methods)), med, xerr=err, color="tab:orange", alpha=0.8)
    ax.set_yticks(range(len(methods)))
    ax.set_yticklabels(methods, fontsize=8)
    ax.set_xscale("log")
    ax.set_xlabel("wall time per trial (s), median and IQR")
    ax.set_title(f"{s['scenario']}: runtime per method")
    ax.grid(True, which="both", axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "runtime.png"), dpi=110)
    plt.close(fig)

    # Anytime convergence at the first grid point (the middle one for a sweep).
    g = grid[len(grid) // 2]
    fig, ax = plt.subplots(figsize=(7, 5))
    for m in g["methods"]:
        curve = m.get("anytime", [])
        if len(curve) < 2:
            continue
        ax.plot([c["evaluations"] for c in curve], [c["median_obs_norm_error"] for c in curve],
                ms=3, label=m["method"])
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
    return 0


if __name__ == "__main__":
    sys.exit(main())
