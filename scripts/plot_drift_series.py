#!/usr/bin/env python3
"""The bias time series of a windowed network solve, from bench/drift_series.sh's series.json.

    /usr/bin/python3 scripts/plot_drift_series.py DIR PRESET HOURS WINDOW_S HOW COMMIT

Per radar and component (range offset, azimuth offset): each window's estimate with its ±2σ band
(the method's own σ in that window), the whole-span estimate, and the true b(t) of TRUTH.json
(constant where the bias does not move); each figure's title names the preset, the span and the
plots. Writes DIR/series_azimuth.png, DIR/series_range.png (and .pdf), DIR/series.csv (per window,
radar and component: the estimate, its σ and b at mid-window) and DIR/series.md (the consistency
and change-point tests, and per radar the largest |window estimate − b(mid-window)| / σ).
"""
import csv
import json
import os
import sys

from matplotlib import ticker

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from plot_axes import legend_below, panel_grid, save  # noqa: E402

COMPONENTS = {"azimuth": ("azimuth_deg", "azimuth offset (°)"), "range": ("range_m", "range offset (m)")}
MOVES = ("paracuellos1's azimuth following a daily sinusoid of amplitude 0.05° (period 24 h, phase 0), "
         "erillas' azimuth drifting as a random walk of 2·10⁻⁴ °/√s, alcolea's azimuth stepping by 0.05° "
         "at mid-span, valladolid's range stepping by 60 m at a third of the span; the others constant")


def truth_at(series, constant, t):
    """b(t) from TRUTH.json: the sampled series (linear between samples) or the constant."""
    if series is None:
        return constant
    ts, vs = series["time_s"], series["value"]
    if t <= ts[0]:
        return vs[0]
    for k in range(1, len(ts)):
        if t <= ts[k]:
            return vs[k - 1] + (vs[k] - vs[k - 1]) * (t - ts[k - 1]) / (ts[k] - ts[k - 1])
    return vs[-1]


def window_series(windowed, sensor, field):
    """(mid time, estimate, sigma, begin, end) per solved window with a σ for this parameter."""
    out = []
    last_end = windowed["windows"][-1]["end_s"]
    for w in windowed["windows"]:
        if w.get("status") != "solved":
            continue
        m = w["methods"][0]
        est, sig = m.get("biases", {}).get(sensor, {}).get(field), m.get("sigma", {}).get(sensor, {}).get(field)
        if est is None or sig is None:
            continue
        out.append((0.5 * (w["begin_s"] + min(w["end_s"], last_end)), est, sig, w["begin_s"], w["end_s"]))
    return out


def truth_of(truth, sensor, field):
    """(sampled b(t) or None, b₀) of one radar's component."""
    var = truth["bias_variation"].get(sensor, {}).get(field)
    return (var["series"] if var else None), truth["biases_constant"][sensor][field]


def draw_panel(ax, sensor, field, data, rows):
    """One radar's panel (hours on x); appends its windows to rows; returns the legend's handles."""
    series, constant = truth_of(data["truth"], sensor, field)
    handles = None
    for mid, est, sig, b, e in window_series(data["windowed"], sensor, field):
        band = ax.fill_between([b / 3600, e / 3600], est - 2 * sig, est + 2 * sig, color="tab:blue", alpha=0.25,
                               linewidth=0)
        line = ax.plot([b / 3600, e / 3600], [est, est], color="tab:blue", linewidth=1.5)[0]
        handles = (band, line)
        rows.append([b, e, sensor, field, est, sig, truth_at(series, constant, mid)])
    if series:
        true = ax.plot([t / 3600 for t in series["time_s"]], series["value"], color="black", linewidth=1)[0]
    else:
        true = ax.axhline(constant, color="black", linewidth=1)
    span = ax.axhline(data["whole_span"]["biases"][sensor][field], color="tab:red", linestyle="--", linewidth=1)
    ax.set_title(sensor + (" (moves)" if series else ""))
    ax.grid(alpha=0.3)
    return [handles, true, span]


def draw(directory, name, data, sensors, title, rows, hours):
    field, label = COMPONENTS[name]
    legend = ["window estimate ± 2σ", "true b (or b(t))", "whole span"]
    fig, panels = panel_grid(len(sensors), panel_h=1.7, legend=legend, share_x=True)
    for ax, sensor in zip(panels, sensors):
        handles = draw_panel(ax, sensor, field, data, rows)
        ax.xaxis.set_major_locator(ticker.MultipleLocator(6 if hours > 12 else 2 if hours > 4 else 1))
        if ax.get_subplotspec().is_last_row() or ax is panels[-1]:
            ax.set_xlabel("time (h)")
        if ax.get_subplotspec().is_first_col():
            ax.set_ylabel(label)
    legend_below(fig, handles, legend)
    fig.suptitle(title)
    save(fig, directory, f"series_{name}", ["png", "pdf"])


def worst_z(rows):
    """Per (radar, component): the largest |estimate − b(mid-window)| / σ over the windows."""
    worst = {}
    for _b, _e, sensor, field, est, sig, true in rows:
        worst[(sensor, field)] = max(worst.get((sensor, field), 0.0), abs(est - true) / sig)
    return worst


def constant_tails(rows, truth):
    """The constant biases' window values beyond 2σ and 3σ (a normal gives 4.6 % and 0.27 %), and the
    windows (hour of begin) that hold those beyond 3σ."""
    z = [((est - true) / sig, b) for b, _e, sensor, field, est, sig, true in rows
         if field not in truth["bias_variation"].get(sensor, {})]
    beyond3 = sorted({int(b // 3600) for v, b in z if abs(v) > 3})
    return (f"Constant biases: {sum(abs(v) > 2 for v, _ in z)} of {len(z)} window values beyond 2σ "
            f"(a normal gives {0.0455 * len(z):.0f}), {sum(abs(v) > 3 for v, _ in z)} beyond 3σ "
            f"(a normal gives {0.0027 * len(z):.1f}), in the windows beginning at hour {beyond3}.")


def write_md(directory, data, sensors, rows, words, command, commit, how):
    combined = data["windowed"]["combined"][0]
    chi, cp = combined.get("consistency", {}), combined.get("change_point", {})
    worst = worst_z(rows)
    lines = ["# Bias time series of a network, window by window", "",
             f"Generated by `{command}` ({commit}; {how}): {words}, {MOVES}. Figures: `series_azimuth.png`, "
             "`series_range.png` (each window's ml-track estimate with ±2σ, the whole-span estimate, the true "
             "b(t)); the same per window in `series.csv`; the windowed section and the truth in `series.json`.", "",
             f"- χ² consistency: χ² = {chi.get('chi2', float('nan')):.1f} on {chi.get('dof', '–')} dof, "
             f"p = {chi.get('p_value', float('nan')):.3g}, varying: {chi.get('varying')}",
             f"- change point: statistic {cp.get('statistic', float('nan')):.1f} against the threshold "
             f"{cp.get('threshold', float('nan')):.1f}, detected: {cp.get('detected')}, split at "
             f"{cp.get('split_time_s')} s, the step within {cp.get('step_within_s')} s", "",
             constant_tails(rows, data["truth"]), "",
             "Largest |window estimate − b(mid-window)| / σ over the windows (b(t) moves inside a window, so a "
             "moving bias's figure also holds what the window averages over):", "",
             "| radar | azimuth | range |", "|---|---|---|"]
    for s in sensors:
        lines.append(f"| {s} | {worst.get((s, 'azimuth_deg'), float('nan')):.2f} | "
                     f"{worst.get((s, 'range_m'), float('nan')):.2f} |")
    open(os.path.join(directory, "series.md"), "w").write("\n".join(lines) + "\n")


def write_csv(directory, rows):
    with open(os.path.join(directory, "series.csv"), "w", newline="") as f:
        out = csv.writer(f, lineterminator="\n")
        out.writerow(["begin_s", "end_s", "sensor", "component", "estimate", "sigma", "true_mid"])
        for r in rows:
            out.writerow(r[:4] + [f"{v:.9g}" for v in r[4:]])


def main():
    directory, preset, hours, window, how, commit = sys.argv[1:7]
    data = json.load(open(os.path.join(directory, "series.json")))
    sensors = list(data["whole_span"]["biases"].keys())
    hours, window = float(hours), float(window)
    words = f"{preset}'s twelve radars over {hours:g} h, its traffic ({data['plots']:,} plots)"
    title = (f"{preset}, {hours:g} h, {data['plots'] / 1e6:.2f} M plots: ml-track per {window:g} s window "
             "(blue: estimate ± 2σ), black: true b(t)")
    rows = []
    for name in COMPONENTS:
        draw(directory, name, data, sensors, title, rows, hours)
    command = f"bash bench/drift_series.sh --preset {preset} --hours {hours:g} --window {window:g}"
    write_md(directory, data, sensors, rows, words, command, commit, how)
    write_csv(directory, rows)


if __name__ == "__main__":
    main()
