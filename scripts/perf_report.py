#!/usr/bin/python3
"""Performance report of regbench from Google Benchmark JSON.

Reads the JSON of bench_objectives, bench_alignment and bench_methods (run with
--benchmark_repetitions=N --benchmark_report_aggregates_only=true), quotes medians, and writes
  <dir>/objectives_vs_M.png   time per unit against M, one panel per objective, one line per N
  <dir>/objectives_vs_N.png   time per sensor-epoch against N at fixed M (linear vs quadratic in N)
  <dir>/alignment.png         time alignment per plot against M, one line per N
  <dir>/methods.png           median solve time per method on each problem
  <dir>/methods_scaling.png   solve time per method against M (N = 2) and against N (M = 2,000)
  <dir>/README.md             the tables, the targets and the command that regenerates all of it

Usage:
  /usr/bin/python3 scripts/perf_report.py [--dir results/perf]
The JSON files are <dir>/bench_objectives.json, <dir>/bench_alignment.json, <dir>/bench_methods.json,
and <dir>/harness.json from scripts/perf_harness.sh (noise-sweep time, peak memory against trials);
a missing file leaves its sections out.
"""
import argparse
import json
import os
import re
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # scripts/plot_axes.py, beside this file
from plot_axes import (PAGE_W, legend_below, log_axis_of_data, method_styles, ordered,  # noqa: E402
                       panel_grid, save, value_ticks)

TO_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}

# Objective families: benchmark name → (label, counter quoted, unit label).
OBJECTIVES = [
    ("BM_PaperMeanDistance", "paper D̄, fast path (mean_distance)", "ns_per_pair", "ns / point pair"),
    ("BM_PaperMeanDistanceDirect", "paper D̄, direct (mean_distance_direct)", "ns_per_pair",
     "ns / point pair"),
    ("BM_PairwiseSumOfSquares", "pairwise LS Σr² (sum_of_squares)", "ns_per_sensor_epoch",
     "ns / sensor-epoch"),
    ("BM_PairwiseJacobian", "pairwise LS residuals + Jacobian (evaluate)", "ns_per_sensor_epoch",
     "ns / sensor-epoch"),
    ("BM_MlSumOfSquares", "ML Σr², targets given (sum_of_squares)", "ns_per_sensor_epoch",
     "ns / sensor-epoch"),
    ("BM_MlProfile", "ML profile Σr² (profile_sum_of_squares)", "ns_per_sensor_epoch",
     "ns / sensor-epoch"),
]


def load(path):
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def medians(doc):
    """run_name → the median aggregate entry (falls back to plain iterations when not aggregated)."""
    out = {}
    plain = defaultdict(list)
    for b in doc.get("benchmarks", []):
        name = re.sub(r"/min_time:[0-9.]+", "", b.get("run_name", b["name"]))
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") == "median":
                out[name] = b
        else:
            plain[name].append(b)
    for name, runs in plain.items():
        if name not in out:
            runs = sorted(runs, key=lambda r: r["cpu_time"])
            out[name] = runs[len(runs) // 2]
    return out


def repetitions(doc):
    reps = {b.get("repetitions", 1) for b in doc.get("benchmarks", [])}
    return max(reps) if reps else 1


def ms(entry, key="cpu_time"):
    return entry[key] * TO_MS[entry.get("time_unit", "ns")]


def context_line(name, doc):
    c = doc.get("context", {})
    load = c.get("load_avg", [])
    load_s = ", ".join(f"{x:.2f}" for x in load) if load else "n/a"
    return (f"- `{name}`: {c.get('date', '?')}, {c.get('num_cpus', '?')} CPUs at "
            f"{c.get('mhz_per_cpu', '?')} MHz, load average at start {load_s}, "
            f"{repetitions(doc)} repetitions (medians quoted)")


def parse_nm(name):
    m = re.match(r"([^/]+)/N:(\d+)/M:(\d+)", name)
    return (m.group(1), int(m.group(2)), int(m.group(3))) if m else (None, None, None)


def objective_grid(med):
    """family → {(N, M_nominal): entry}"""
    grid = defaultdict(dict)
    for name, e in med.items():
        fam, n, m = parse_nm(name)
        if fam:
            grid[fam][(n, m)] = e
    return grid


def plot_objectives_vs_m(grid, path):
    fams = [o for o in OBJECTIVES if o[0] in grid]
    n_values = sorted({n for fam, _, _, _ in fams for (n, _) in grid[fam]})
    fig, panels = panel_grid(len(fams), legend=[f"N = {n}" for n in n_values])
    handles = {}
    for ax, (fam, label, counter, unit) in zip(panels, fams):
        by_n = defaultdict(list)
        for (n, _), e in grid[fam].items():
            by_n[n].append((e["M"], e[counter]))
        for n in sorted(by_n):
            pts = sorted(by_n[n])
            handles[f"N = {n}"] = ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3,
                                          color=plt.cm.viridis(n_values.index(n) / max(1, len(n_values) - 1) * 0.8))[0]
        log_axis_of_data(ax, "x")
        log_axis_of_data(ax, "y")
        ax.set_xlabel("aligned epochs M")
        ax.set_ylabel(unit + " (CPU)")
        ax.set_title(label)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Objective cost per evaluation, 3-D (median CPU time per unit)")
    legend_below(fig, list(handles.values()), list(handles.keys()))
    save(fig, *split(path))


def split(path):
    """(directory, name, formats) of a .png path, for plot_axes.save."""
    d, f = os.path.split(path)
    return d, os.path.splitext(f)[0], ["png"]


def plot_objectives_vs_n(grid, path, m_fixed):
    fig, ax = plt.subplots(figsize=(PAGE_W, 3.2))
    handles, labels = [], []
    for fam, label, _, _ in OBJECTIVES:
        if fam not in grid:
            continue
        pts = sorted((n, e["ns_per_sensor_epoch"]) for (n, m), e in grid[fam].items() if m == m_fixed)
        if len(pts) < 2:
            continue
        handles.append(ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3)[0])
        labels.append(label)
    ax.set_xscale("log", base=2)
    ax.set_xlim(1.7, 9.4)
    value_ticks(ax, "x", [2, 4, 8])
    log_axis_of_data(ax, "y")
    ax.set_xlabel("sensors N")
    ax.set_ylabel("ns / sensor-epoch (CPU)")
    ax.set_title(f"Cost per sensor-epoch against N at M = {m_fixed:,}: flat = linear in N")
    ax.grid(True, which="both", alpha=0.3)
    legend_below(fig, handles, labels)
    save(fig, *split(path))


def plot_alignment(med, path):
    by_n = defaultdict(list)
    for name, e in med.items():
        fam, n, _ = parse_nm(name)
        if fam == "BM_Align":
            by_n[n].append((e["M"], e["ns_per_plot"]))
    if not by_n:
        return False
    fig, ax = plt.subplots(figsize=(PAGE_W, 3.2))
    handles, labels = [], []
    for n in sorted(by_n):
        pts = sorted(by_n[n])
        handles.append(ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3)[0])
        labels.append(f"N = {n}")
    log_axis_of_data(ax, "x")
    log_axis_of_data(ax, "y")
    ax.set_xlabel("aligned epochs M")
    ax.set_ylabel("ns / raw plot (CPU)")
    ax.set_title("Time alignment (core align()), 3-D")
    ax.grid(True, which="both", alpha=0.3)
    legend_below(fig, handles, labels)
    save(fig, *split(path))
    return True


def solve_table(med):
    """method → problem → entry"""
    t = defaultdict(dict)
    for name, e in med.items():
        m = re.match(r"Solve/([^/]+)/([^/]+)$", name)
        if m:
            t[m.group(1)][m.group(2)] = e
    return t


def plot_methods(table, path):
    problems = sorted({p for v in table.values() for p in v})
    methods = [sorted(table)[i] for i in ordered(sorted(table))]  # by family, as in every figure
    if not methods:
        return False
    styles = method_styles(methods)
    fig, panels = panel_grid(len(problems), panel_h=0.1 * len(methods) + 0.6, min_panel_w=2.4, label_w=1.1)
    for ax, prob in zip(panels, problems):
        # Dots, not bars: a bar's length on a log axis depends on where the axis is cut.
        for k, m in enumerate(methods):
            if prob in table[m]:
                ax.plot([ms(table[m][prob])], [k], styles[m]["marker"], color=styles[m]["color"], ms=4)
        ax.set_yticks(range(len(methods)))
        ax.set_yticklabels(methods if ax.get_subplotspec().is_first_col() else [""] * len(methods))
        ax.set_ylim(len(methods) - 0.5, -0.5)
        log_axis_of_data(ax, "x")
        ax.set_xlabel("median CPU ms per solve (budget 2,000 evaluations)")
        ax.set_title(prob)
        ax.grid(True, axis="x", which="both", alpha=0.3)
    save(fig, *split(path))
    return True


def scaling_table(med):
    """method → {(N, M): entry}"""
    t = defaultdict(dict)
    for name, e in med.items():
        m = re.match(r"Scaling/([^/]+)/N:(\d+)/M:(\d+)$", name)
        if m:
            t[m.group(1)][(int(m.group(2)), int(m.group(3)))] = e
    return t


def plot_scaling(table, path):
    if not table:
        return False
    methods = [sorted(table)[i] for i in ordered(sorted(table))]
    styles = method_styles(methods)
    fig, (a1, a2) = panel_grid(2, panel_h=3.0, legend=methods)
    handles = []
    for meth in methods:
        pts = table[meth]
        kw = dict(ms=3, lw=1, **styles[meth])
        vm = sorted((e["M"], ms(e)) for (n, _), e in pts.items() if n == 2)
        if vm:
            handles.append(a1.plot([p[0] for p in vm], [p[1] for p in vm], **kw)[0])
        m_ref = 2000
        vn = sorted((n, ms(e)) for (n, m), e in pts.items() if m == m_ref)
        if vn:
            line = a2.plot([p[0] for p in vn], [p[1] for p in vn], **kw)[0]
            if not vm:
                handles.append(line)
    ms_values = sorted({e["M"] for v in table.values() for (n, _), e in v.items() if n == 2})
    a1.set_xscale("log")
    a1.set_xlim(ms_values[0] / 1.3, ms_values[-1] * 1.3)
    value_ticks(a1, "x", ms_values)
    a1.set_xlabel("aligned epochs M (N = 2)")
    a1.set_ylabel("median CPU ms per solve (budget 1,000)")
    ns = sorted({n for v in table.values() for (n, _) in v})
    a2.set_xscale("log", base=2)
    a2.set_xlim(ns[0] / 1.15, ns[-1] * 1.15)
    value_ticks(a2, "x", ns)
    a2.set_xlabel("sensors N (M = 2,000)")
    for a in (a1, a2):
        log_axis_of_data(a, "y")
        a.grid(True, which="both", alpha=0.3)
    fig.suptitle("Every registered method on the synthetic 3-D problem: time against M and N")
    legend_below(fig, handles, methods)
    save(fig, *split(path))
    return True


def fmt(x, digits=3):
    if x is None:
        return "—"
    if x == 0:
        return "0"
    if abs(x) >= 1000:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}"


def header_lines(docs, note):
    """The title, how to regenerate, and one line per benchmark run."""
    lines = ["# Performance", ""]
    lines += [
        "Generated by `scripts/perf_report.py` from one run of the Google Benchmark executables; every",
        "figure is the **median** over the repetitions of **CPU time** of the benchmark thread (the",
        "machine's 2 cores are shared, so wall time is also given where it matters). Regenerate with:",
        "",
        "```sh",
        "scripts/build.sh",
        "for b in objectives alignment methods; do",
        "  build/bin/bench_$b --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \\",
        "    --benchmark_format=json --benchmark_out=results/perf/bench_$b.json > /dev/null",
        "done",
        "scripts/perf_harness.sh results/perf   # noise sweep time, peak memory at 1,000 / 10,000 trials",
        "/usr/bin/python3 scripts/perf_report.py --dir results/perf",
        "```",
        "",
        "## The run",
        "",
    ]
    for k, v in docs.items():
        if v:
            lines.append(context_line(f"bench_{k}", v))
    if note:
        lines += ["", note]
    lines.append("")
    return lines


def objective_targets(grid):
    """The targets on the objectives: the paper fitness' fast path, and least squares linear in N."""
    targets = []
    fast = grid.get("BM_PaperMeanDistance", {}).get((2, 2000))
    direct = grid.get("BM_PaperMeanDistanceDirect", {}).get((2, 2000))
    if fast:
        v = fast["ns_per_pair"]
        targets.append(("paper fitness, fast path, N = 2, 3-D, M = 2,000", "≤ 1.5 ns / point pair",
                        f"{v:.3g} ns", "met" if v <= 1.5 else "**missed**"))
    if direct:
        v = direct["ns_per_pair"]
        ratio = f" ({v / fast['ns_per_pair']:.0f}× the fast path)" if fast else ""
        targets.append(("direct per-point-trig loop, same size", "≈ 40 ns / point pair (reference)",
                        f"{v:.3g} ns{ratio}", "—"))
    ls = grid.get("BM_PairwiseSumOfSquares", {})
    for m_fix in (10000, 100000):
        pts = {n: ls[(n, m_fix)]["ns_per_sensor_epoch"] for n in (2, 4, 8) if (n, m_fix) in ls}
        if len(pts) == 3:
            r = pts[8] / pts[2]
            targets.append((f"pairwise LS linear in N (M = {m_fix:,})",
                            "ns / sensor-epoch flat in N (quadratic: ×7 from N = 2 to 8 per pair count)",
                            " / ".join(f"N={n}: {pts[n]:.3g}" for n in (2, 4, 8)) + f" ns (N=8/N=2: {r:.2f})",
                            "met" if r < 2.0 else "**missed**"))
    return targets


def harness_targets(h):
    """The targets of scripts/perf_harness.sh: the noise sweep's time, peak memory flat in trials."""
    targets = []
    sw = h["noise_sweep"]
    targets.append(("standard noise sweep, all methods, 2 threads (`scripts/perf_harness.sh`)",
                    "< 2 min", f"{sw['wall_s']:.3g} s wall, peak {sw['peak_kb'] / 1024:.0f} MB",
                    "met" if sw["wall_s"] < 120 else "**missed**"))
    runs = sorted(h["memory"]["runs"], key=lambda r: r["trials"])
    if len(runs) >= 2:
        a, b = runs[0], runs[-1]
        per_trial = (b["peak_kb"] - a["peak_kb"]) * 1024 / (b["trials"] - a["trials"])
        ratio = b["peak_kb"] / a["peak_kb"]
        targets.append(("peak memory flat in trials (`scripts/perf_harness.sh`)",
                        f"same peak at {a['trials']:,} and {b['trials']:,} trials",
                        f"{a['peak_kb'] / 1024:.1f} MB / {b['peak_kb'] / 1024:.1f} MB (×{ratio:.2f}; "
                        f"{per_trial:.0f} bytes per extra trial, the summary's samples)",
                        "met" if ratio <= 1.25 else "**missed**"))
    return targets


def targets_lines(grid, ceres, d):
    """The Targets table: each target, what is wanted, what was measured, met or missed."""
    targets = objective_targets(grid) if grid else []
    if "ceres-ml" in ceres:
        e = ceres["ceres-ml"]
        v = ms(e)
        targets.append(("ceres-ml, 2 radars × 2,000 epochs, 3-D", "≤ 20 ms",
                        f"{v:.3g} ms CPU ({ms(e, 'real_time'):.3g} ms wall)", "met" if v <= 20 else "**missed**"))
    harness_path = os.path.join(d, "harness.json")
    if os.path.exists(harness_path):
        with open(harness_path) as f:
            targets += harness_targets(json.load(f))
    if not targets:
        return []
    lines = ["## Targets", "", "| target | wanted | measured (median) | |", "|---|---|---|---|"]
    lines += [f"| {a} | {b} | {c} | {s} |" for a, b, c, s in targets]
    lines.append("")
    return lines


def objectives_lines(grid, d):
    """Per objective, time per unit of work against N and M; draws objectives_vs_M/N.png."""
    lines = ["## Objectives (3-D), per evaluation", "",
             "Time per unit of work: per point pair for the paper's D̄ (Σ_k C(n_k, 2) pairs), per",
             "present (sensor, epoch) for least squares and ML. N sensors, M nominal aligned epochs",
             "(the actual M after alignment is within 4 % of it; the JSON has it as counter M).",
             "", "![objectives against M](objectives_vs_M.png)", "",
             "![objectives against N](objectives_vs_N.png)", ""]
    ms_list = sorted({m for f in grid.values() for (_, m) in f})
    for fam, label, counter, unit in OBJECTIVES:
        if fam not in grid:
            continue
        lines += [f"**{label}** — {unit} (whole evaluation, µs, in brackets)", "",
                  "| N | " + " | ".join(f"M = {m:,}" for m in ms_list) + " |",
                  "|---|" + "---|" * len(ms_list)]
        for n in (2, 4, 8):
            row = []
            for m in ms_list:
                e = grid[fam].get((n, m))
                row.append(f"{fmt(e[counter])} ({fmt(ms(e) * 1e3)})" if e else "—")
            lines.append(f"| {n} | " + " | ".join(row) + " |")
        lines.append("")
    plot_objectives_vs_m(grid, os.path.join(d, "objectives_vs_M.png"))
    plot_objectives_vs_n(grid, os.path.join(d, "objectives_vs_N.png"), 10000)
    return lines


def alignment_lines(alignment, d):
    """ns per raw plot of the time alignment against N and M; draws alignment.png."""
    if not plot_alignment(alignment, os.path.join(d, "alignment.png")):
        return []
    ag = defaultdict(dict)
    for name, e in alignment.items():
        fam, n, m = parse_nm(name)
        if fam == "BM_Align":
            ag[n][m] = e
    ms_list = sorted({m for v in ag.values() for m in v})
    lines = ["## Time alignment (core `align()`, 3-D)", "",
             "ns per raw plot (whole alignment, ms, in brackets).", "",
             "![alignment](alignment.png)", "",
             "| N | " + " | ".join(f"M = {m:,}" for m in ms_list) + " |",
             "|---|" + "---|" * len(ms_list)]
    for n in sorted(ag):
        lines.append(f"| {n} | " + " | ".join(
            f"{fmt(ag[n][m]['ns_per_plot'])} ({fmt(ms(ag[n][m]))})" if m in ag[n] else "—"
            for m in ms_list) + " |")
    lines.append("")
    return lines


def methods_lines(mt, d):
    """Every method's one solve on each preset: CPU time, evaluations, errors; draws methods.png."""
    plot_methods(mt, os.path.join(d, "methods.png"))
    problems = sorted({p for v in mt.values() for p in v})
    lines = ["## Every registered method, one solve", "",
             "One simulated trial of each preset (trial seed 1), budget 2,000 evaluations, 1 thread,",
             "solver seed 1. Errors: RMS of estimate − truth over the free range parameters (m) and the",
             "free angle parameters (°) — on `network-3d` the common elevation offset is weakly",
             "observable, so its error is the problem's as much as the method's.", "",
             "![methods](methods.png)", "",
             "| method | " + " | ".join(f"{p}: CPU ms (wall) | evals | range err m | angle err °"
                                       for p in problems) + " |",
             "|---|" + "---|---|---|---|" * len(problems)]
    for m in sorted(mt):
        cells = []
        for p in problems:
            e = mt[m].get(p)
            if not e:
                cells += ["—"] * 4
                continue
            cells += [f"{fmt(ms(e))} ({fmt(ms(e, 'real_time'))})", f"{e['evaluations']:.0f}",
                      fmt(e["range_err_m"]), fmt(e["angle_err_deg"])]
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    lines.append("")
    return lines


def scaling_lines(st, d):
    """Every method's solve time against M and N; draws methods_scaling.png."""
    plot_scaling(st, os.path.join(d, "methods_scaling.png"))
    sizes = sorted({k for v in st.values() for k in v}, key=lambda nm: (nm[0], nm[1]))
    lines = ["## Every registered method against M and N", "",
             "One solve (budget 1,000 evaluations, seed 1) on the synthetic 3-D problem of the objective",
             "benchmarks (no reference sensor: the common modes are unobservable, which is irrelevant to",
             "time). Median CPU ms per solve.", "",
             "![methods against M and N](methods_scaling.png)", "",
             "| method | " + " | ".join(f"N={n}, M={m:,}" for n, m in sizes) + " |",
             "|---|" + "---|" * len(sizes)]
    for meth in sorted(st):
        lines.append(f"| {meth} | " + " | ".join(fmt(ms(st[meth][k])) if k in st[meth] else "—"
                                                for k in sizes) + " |")
    lines.append("")
    return lines


def ceres_lines(ceres):
    """The Ceres methods on two radars × 2,000 epochs."""
    lines = ["## Ceres methods on two radars × 2,000 epochs, 3-D (default budget)", "",
             "| method | CPU ms | wall ms | evaluations | range err m | angle err ° |",
             "|---|---|---|---|---|---|"]
    for n, e in sorted(ceres.items()):
        lines.append(f"| {n} | {fmt(ms(e))} | {fmt(ms(e, 'real_time'))} | {e['evaluations']:.0f} | "
                     f"{fmt(e['range_err_m'])} | {fmt(e['angle_err_deg'])} |")
    lines.append("")
    return lines


def ga_lines(ga):
    """paper-ga against pagmo-sga at equal evaluations, and their ratio of CPU time per budget."""
    lines = ["## paper-ga against pagmo-sga at equal evaluations (crossing trial)", "",
             "Time: one solve, seed 1. Errors and final D̄: means over solver seeds 1–10.", "",
             "| method | budget | evaluations | CPU ms | range err m | angle err ° | final D̄ m |",
             "|---|---|---|---|---|---|---|"]
    for n, e in sorted(ga.items(), key=lambda kv: (int(kv[0].split(":")[-1]), kv[0])):
        _, meth, budget = n.split("/")
        lines.append(f"| {meth} | {budget.split(':')[1]} | {e['evaluations']:.0f} | {fmt(ms(e))} | "
                     f"{fmt(e['range_err_m'])} | {fmt(e['angle_err_deg'])} | {fmt(e['mean_distance_m'], 6)} |")
    pairs = defaultdict(dict)
    for n, e in ga.items():
        _, meth, budget = n.split("/")
        pairs[budget][meth] = e
    for budget, v in sorted(pairs.items(), key=lambda kv: int(kv[0].split(":")[1])):
        if "paper-ga" in v and "pagmo-sga" in v:
            lines.append(f"\nAt {budget.split(':')[1]} evaluations pagmo-sga takes "
                         f"{ms(v['pagmo-sga']) / ms(v['paper-ga']):.2f}× the CPU time of paper-ga.")
    lines.append("")
    return lines


def monte_carlo_lines(mc):
    """One Monte Carlo trial end to end, per preset."""
    lines = ["## One Monte Carlo trial end to end", "",
             "simulate (scenarios) → Problem (validation, placement, time alignment) → solve with every",
             "registered method (budget 2,000 each); eight trial seeds in turn.", "",
             "| preset | methods | M | CPU ms | wall ms |", "|---|---|---|---|---|"]
    for n, e in sorted(mc.items()):
        lines.append(f"| {n.split('/')[1]} | {e['methods']:.0f} | {e['M']:.0f} | {fmt(ms(e))} | "
                     f"{fmt(ms(e, 'real_time'))} |")
    lines.append("")
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", default="results/perf")
    ap.add_argument("--note", default="", help="free text on the run (e.g. the load) for the README")
    args = ap.parse_args()
    d = args.dir
    docs = {k: load(os.path.join(d, f"bench_{k}.json")) for k in ("objectives", "alignment", "methods")}
    if not any(docs.values()):
        sys.exit(f"no bench_*.json in {d}")
    med = {k: medians(v) if v else {} for k, v in docs.items()}
    grid = objective_grid(med["objectives"])
    ceres = {re.sub("CeresOnTwoRadars3D/", "", n): e for n, e in med["methods"].items()
             if n.startswith("CeresOnTwoRadars3D/")}
    mt = solve_table(med["methods"])
    st = scaling_table(med["methods"])
    ga = {n: e for n, e in med["methods"].items() if n.startswith("GaVsPagmoSga/")}
    mc = {n: e for n, e in med["methods"].items() if n.startswith("MonteCarloTrial/")}
    lines = header_lines(docs, args.note) + targets_lines(grid, ceres, d)
    if grid:
        lines += objectives_lines(grid, d)
    if med["alignment"]:
        lines += alignment_lines(med["alignment"], d)
    if mt:
        lines += methods_lines(mt, d)
    if st:
        lines += scaling_lines(st, d)
    if ceres:
        lines += ceres_lines(ceres)
    if ga:
        lines += ga_lines(ga)
    if mc:
        lines += monte_carlo_lines(mc)
    notes = os.path.join(d, "run_notes.md")
    if os.path.exists(notes):
        with open(notes) as f:
            lines += [f.read().rstrip(), ""]
    with open(os.path.join(d, "README.md"), "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {os.path.join(d, 'README.md')}")


if __name__ == "__main__":
    main()
