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
from statistics import NormalDist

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


def constant_z(rows, truth):
    """(window begin, radar, component, (estimate − b) / σ) of every window value of a constant bias."""
    return [(b, sensor, field, (est - true) / sig) for b, _e, sensor, field, est, sig, true in rows
            if field not in truth["bias_variation"].get(sensor, {})]


def constant_distribution(rows, truth):
    """The |error| / σ of the constant biases' window values: quantiles, the largest, and the counts
    beyond 2, 3 and 4 σ against a normal's."""
    z = sorted(abs(v) for *_, v in constant_z(rows, truth))
    if not z:
        return "No constant bias in any window."
    q = lambda p: z[min(len(z) - 1, int(p * len(z)))]
    tails = ", ".join(f"{sum(v > k for v in z)} beyond {k}σ (a normal gives {len(z) * 2 * NormalDist().cdf(-k):.2g})"
                      for k in (2, 3, 4))
    return (f"Constant biases, |window estimate − b| / σ over {len(z)} window values: median {q(0.5):.2f} (a normal "
            f"gives 0.67), 90 % {q(0.9):.2f} (1.64), 99 % {q(0.99):.2f} (2.58), largest {z[-1]:.2f}; {tails}.")


def window_table(data, rows):
    """Per window: its plots, ml-track's termination, and its constant biases' largest |error| / σ."""
    worst = {}
    for b, sensor, field, v in constant_z(rows, data["truth"]):
        if abs(v) > worst.get(b, (0.0, ""))[0]:
            worst[b] = (abs(v), f"{sensor}.{field.split('_')[0]}")
    beyond = {}
    for b, *_, v in constant_z(rows, data["truth"]):
        beyond[b] = beyond.get(b, 0) + (abs(v) > 2)
    lines = ["| window (h) | plots | ml-track | largest \\|error\\|/σ of a constant bias | beyond 2σ |",
             "|---|---|---|---|---|"]
    for w in data["windowed"]["windows"]:
        m = w["methods"][0] if w.get("status") == "solved" else {}
        z, where = worst.get(w["begin_s"], (float("nan"), "–"))
        lines.append(f"| {w['begin_s'] / 3600:g}–{w['end_s'] / 3600:g} | {w['plots']:,} | "
                     f"{m.get('termination', w.get('status'))} | {z:.2f} ({where}) | {beyond.get(w['begin_s'], 0)} |")
    return lines


def marginal_change_points(data, sensors, alpha):
    """Per radar and component, the change-point scan on that component alone: for each split k of
    the fused windows, (b̂_R − b̂_L)² / (V_L + V_R) with each side the inverse-variance mean of the
    windows' estimates (the diagonal of the windows' information only), against the χ²₁ quantile at
    1 − α / (K P) (Bonferroni over the K splits and the P components). The project's test
    (windowed.hpp) reports the one largest step over every parameter; this says where each
    component moved most. Rows for the components detected."""
    windows = [w for w in data["windowed"]["windows"] if w.get("fused") and w.get("status") == "solved"]
    found, tested = [], 0
    for sensor in sensors:
        for field in ("azimuth_deg", "range_m"):
            series = []
            for w in windows:
                m = w["methods"][0]
                est, sig = m.get("biases", {}).get(sensor, {}).get(field), m.get("sigma", {}).get(sensor, {}).get(field)
                if est is not None and sig:
                    series.append((w, est, 1.0 / sig ** 2))
            tested += 1
            best = None
            for k in range(1, len(series)):
                side = lambda part: (sum(e * j for _, e, j in part) / sum(j for *_, j in part), 1.0 / sum(j for *_, j in part))
                (bl, vl), (br, vr) = side(series[:k]), side(series[k:])
                lr = (br - bl) ** 2 / (vl + vr)
                if best is None or lr > best[0]:
                    best = (lr, k, br - bl, (vl + vr) ** 0.5)
            if best:
                found.append((sensor, field, series, best))
    splits = max((len(s) - 1 for *_, s, _b in found), default=1)
    threshold = NormalDist().inv_cdf(1.0 - alpha / (2.0 * splits * tested)) ** 2
    lines = [f"Per component, alone (the windows' σ only; χ²₁ threshold {threshold:.1f}: α = {alpha} over {splits} "
             f"splits and {tested} components), the components whose largest split passes it:", "",
             "| radar | component | statistic | split at (h) | step within (h) | step ± σ |", "|---|---|---|---|---|---|"]
    for sensor, field, series, (lr, k, step, sd) in found:
        if lr <= threshold:
            continue
        before, after = series[k - 1][0], series[k][0]
        lines.append(f"| {sensor} | {field} | {lr:.1f} | {after['begin_s'] / 3600:g} | "
                     f"[{before['begin_s'] / 3600:g}, {after['end_s'] / 3600:g}] | {step:.4g} ± {sd:.2g} |")
    return lines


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
             constant_tails(rows, data["truth"]), "", constant_distribution(rows, data["truth"]), "",
             *window_table(data, rows), "", *marginal_change_points(data, sensors, data["windowed"]["false_alarm"]), "",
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
