#!/usr/bin/python3
"""README.md of a committed noise-sweep directory, made from its summary.json (so that the tables
always match the committed run).

Usage:
  /usr/bin/python3 scripts/sweep_readme.py results/noise-sweep --wall-s 9.2
--wall-s: the wall time of the `regbench run` command that produced the directory (it is not in
the summary, whose runtimes are per method and trial).
"""
import argparse
import json
import os


def fmt(v):
    if v is None:
        return "–"
    if isinstance(v, str):
        return v
    return f"{v:.3g}"


def write_readme(directory, lines):
    """Writes DIRECTORY/README.md whole or not at all (a temporary file renamed into place)."""
    tmp = os.path.join(directory, "README.md.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, os.path.join(directory, "README.md"))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--wall-s", type=float, required=True)
    args = ap.parse_args()
    with open(os.path.join(args.dir, "summary.json")) as f:
        s = json.load(f)
    points = s["grid_points"]
    methods = s["methods"]
    levels = [p["values"][0]["value"] for p in points]
    out = [
        "# results/noise-sweep — the standard noise sweep over all methods",
        "",
        "Produced by",
        "",
        "```",
        "build/bin/regbench run noise-sweep --threads 2 --out results/noise-sweep --force",
        f"/usr/bin/python3 scripts/sweep_readme.py results/noise-sweep --wall-s {args.wall_s:g}",
        "```",
        "",
        "Preset `scenarios/presets/noise-sweep.json`: the crossing geometry (two radars 80 km apart, one "
        "track crossing the baseline, 2-D, all four biases observable), 60 scans of 10 s, Mode S noise "
        "(σr = 50 m, σθ = 0.02°) scaled by `noise_scale` ∈ {" + ", ".join(f"{v:g}" for v in levels) + "}, "
        "biases drawn per trial (range ±[100, 400] m, azimuth ±[0.1°, 1°]); "
        f"{s['trials']} trials per noise level, base seed {s['seed']}, {len(methods)} methods, a budget of "
        f"{s['max_evaluations']} objective evaluations per method and trial. Wall time of the command: "
        f"{args.wall_s:g} s with 2 threads (shared 2-core machine).",
        "",
        "Full tables (RMSE per component with bootstrap 95 % CI, CRLB σ, efficiency, runtime, failure "
        "rate, paired Wilcoxon test against paper-ga): [summary.md](summary.md), "
        "[summary.json](summary.json); per-trial rows: `trials.csv`; the anytime traces (`trace.csv`) are "
        "not committed — the command above re-creates them, and `summary.json` holds the anytime curves. "
        "`run.json` is the exact configuration.",
        "",
    ]
    param = s["parameters"][0]
    out += [f"## Efficiency RMSE / CRLB σ of {param} (1 = efficient)", "",
            "| method | " + " | ".join(f"noise ×{v:g}" for v in levels) + " |",
            "|---|" + "---|" * len(levels)]
    for m in methods:
        row = []
        for p in points:
            e = next(x for x in p["methods"] if x["method"] == m)
            row.append(fmt(next(q for q in e["parameters"] if q["parameter"] == param)["efficiency"]))
        out.append(f"| {m} | " + " | ".join(row) + " |")
    ref = next((p for p in points if p["values"][0]["value"] == 1), points[len(points) // 2])
    out += ["", f"## Median per-trial normalised error (CRLB σ units, all components) and win rate "
            f"against paper-ga at noise ×{ref['values'][0]['value']:g}", "",
            "| method | median normalised error | win rate vs paper-ga | Wilcoxon p | runtime median (s) | failure rate |",
            "|---|---|---|---|---|---|"]
    for e in ref["methods"]:
        vs = e.get("vs_reference", {})
        out.append(f"| {e['method']} | {fmt(e['obs_norm_error_median'])} | {fmt(vs.get('win_rate'))} | "
                   f"{fmt(vs.get('wilcoxon_p'))} | {fmt(e['runtime_s']['median'])} | {fmt(e['failure_rate'])} |")
    out += ["", "failure rate = the fraction of trials whose termination is `failed` (no usable answer); summary.md counts every termination.", "", "## Figures", "",
            "Each also as PDF (vector) beside the PNG; `regbench plot DIR --grid-point G` redraws the one-point "
            "figures (efficiency's other axes, runtime, anytime, ERT, ECDF) for another grid point.", ""]
    for p in s["parameters"]:
        fn = "rmse_vs_" + p.replace(".", "_") + ".png"
        if os.path.exists(os.path.join(args.dir, fn)):
            out.append(f"![{p}]({fn})")
    for fn, label in (("efficiency.png", "efficiency"), ("runtime.png", "runtime"), ("anytime.png", "anytime"),
                      ("ert.png", "ERT"), ("ecdf.png", "ECDF")):
        if os.path.exists(os.path.join(args.dir, fn)):
            out.append(f"![{label}]({fn})")
    write_readme(args.dir, out)


if __name__ == "__main__":
    main()
