#!/usr/bin/python3
"""The figure and table of bench/scale.sh: time and peak memory per plot of the whole `regbench
solve` against the number of plots, one line per method (log-log), and a Markdown table.

usage: scale_report.py DIR        (reads DIR/scale.csv, writes DIR/scale.png and DIR/scale.md)
"""
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def main():
    out = sys.argv[1]
    t = pd.read_csv(f"{out}/scale.csv")
    t["us_per_plot"] = 1e6 * t["wall_s"] / t["plots"]
    t["cpu_us_per_plot"] = 1e6 * t["cpu_s"] / t["plots"]
    t["kb_per_plot"] = t["peak_kb"] / t["plots"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for name, g in t.groupby("method"):
        g = g.sort_values("plots")
        ax[0].plot(g["plots"], g["cpu_us_per_plot"], "o-", label=name)
        ax[1].plot(g["plots"], g["kb_per_plot"], "o-", label=name)
    ax[0].set_ylabel("CPU time per plot (µs)")
    ax[1].set_ylabel("peak memory per plot (kB)")
    for a in ax:
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlabel("plots")
        a.grid(True, which="both", alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    fig.suptitle("regbench solve on the network-hour preset (process totals, 2 cores)")
    fig.savefig(f"{out}/scale.png", dpi=120)
    rows = ["| span (s) | plots | method | termination | wall (s) | CPU (s) | peak (MB) | kB/plot | max abs(error/σ) |",
            "|---:|---:|---|---|---:|---:|---:|---:|---:|"]
    for _, r in t.sort_values(["plots", "method"]).iterrows():
        worst = "" if isinstance(r["max_abs_error_over_sigma"], float) and math.isnan(r["max_abs_error_over_sigma"]) \
            else f"{r['max_abs_error_over_sigma']:.2f} ({r['sigma_kind']})"
        rows.append(f"| {r['duration_s']:g} | {r['plots']:,} | {r['method']} | {r['termination']} | {r['wall_s']:.2f} | "
                    f"{r['cpu_s']:.2f} | {r['peak_kb'] / 1024:.0f} | {r['kb_per_plot']:.2f} | {worst} |")
    open(f"{out}/scale.md", "w").write("\n".join(rows) + "\n")


if __name__ == "__main__":
    main()
