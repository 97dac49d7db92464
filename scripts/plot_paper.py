#!/usr/bin/python3
"""The paper's Fig. 4/5 panels from `regbench paper`'s points.csv.

usage: /usr/bin/python3 scripts/plot_paper.py RESULTS_DIR

Reads RESULTS_DIR/points.csv (trial 0's time-aligned points of both radars, about radar A's site,
before and after paper-ga's registration) and writes
  fig4_after_time_registration.png   (the paper's Fig. 4: after time registration only)
  fig5_after_spatial_registration.png (the paper's Fig. 5: after spatial registration)
each with the four panels range-azimuth, X-Y, time-range, time-azimuth.
"""
import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # scripts/plot_axes.py, beside this file
from plot_axes import legend_below, panel_grid, save  # noqa: E402


def load(path):
    data = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            key = (row["stage"], row["sensor"])
            d = data.setdefault(key, {"t": [], "r": [], "az": [], "x": [], "y": []})
            d["t"].append(float(row["time_s"]))
            d["r"].append(float(row["range_m"]) / 1000.0)
            d["az"].append(float(row["azimuth_deg"]))
            d["x"].append(float(row["x_m"]) / 1000.0)
            d["y"].append(float(row["y_m"]) / 1000.0)
    return data


def figure(data, stage, title, out_dir, name):
    sensors = sorted({s for (st, s) in data if st == stage})
    fig, axes = panel_grid(4, panel_h=2.5, min_panel_w=3.0, legend=[f"radar {s}" for s in sensors])
    panels = [
        (axes[0], "az", "r", "azimuth (°)", "range (km)", "range–azimuth"),
        (axes[1], "x", "y", "X east (km)", "Y north (km)", "X–Y"),
        (axes[2], "t", "r", "time (s)", "range (km)", "time–range"),
        (axes[3], "t", "az", "time (s)", "azimuth (°)", "time–azimuth"),
    ]
    styles = ["o", "x", "^", "s"]
    for ax, kx, ky, lx, ly, panel in panels:
        for i, s in enumerate(sensors):
            d = data[(stage, s)]
            ax.plot(d[kx], d[ky], styles[i % len(styles)], ms=3, label=f"radar {s}", alpha=0.8)
        ax.set_xlabel(lx)
        ax.set_ylabel(ly)
        ax.set_title(panel)
        ax.grid(True, alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    legend_below(fig, handles, labels)
    fig.suptitle(title)
    save(fig, out_dir, name, ["png"])


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    d = sys.argv[1]
    data = load(os.path.join(d, "points.csv"))
    figure(data, "before", "After time registration (paper Fig. 4): both radars about A's site",
           d, "fig4_after_time_registration")
    figure(data, "after", "After spatial registration by paper-ga (paper Fig. 5)",
           d, "fig5_after_spatial_registration")
    return 0


if __name__ == "__main__":
    sys.exit(main())
