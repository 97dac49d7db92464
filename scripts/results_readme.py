#!/usr/bin/python3
"""README.md of a committed results directory made by `regbench run`, from its summary.json and
trials.csv (so that the tables always match the committed run).

Usage:
  /usr/bin/python3 scripts/results_readme.py results/crossing-3d --preset crossing-3d \
      --command "build/bin/regbench run crossing-3d --methods all --threads 2 --out results/crossing-3d --force" \
      --wall-s 30

Tables: per grid point, efficiency RMSE / CRLB sigma per component and method; and, where the run
holds `paper-objective-exact` (the exact minimiser of the paper's objective D), the split of every
paper-objective method's error into objective error (exact minimiser vs truth) and search error
(method vs exact minimiser), each as the RMS over trials and components of error / CRLB sigma, with
the median excess of D over the exact minimiser's.
"""
import argparse
import csv
import json
import math
import os

from sweep_readme import write_readme  # same folder: on sys.path when run as a script
import trial_columns as col  # the same folder

# Methods that minimise the paper's D (their own default objective); the others minimise another
# objective (ML, least squares, linearised) or none (filters), so the split does not apply.
PAPER_OBJECTIVE = ("paper-ga", "nlopt-", "pagmo-")
EXACT = "paper-objective-exact"


def fmt(v):
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v:.3g}"


def efficiency_table(point, params):
    out = ["| method | " + " | ".join(params) + " | failed | termination (conv./budget/stalled/rank-def.) |",
           "|---|" + "---|" * (len(params) + 2)]
    crlb = {}
    for e in point["methods"]:
        for q in e["parameters"]:
            crlb[q["parameter"]] = q["crlb_sigma"]
    out.append("| CRLB σ | " + " | ".join(fmt(crlb.get(p)) for p in params) + " | | |")
    for e in point["methods"]:
        eff = {q["parameter"]: q["efficiency"] for q in e["parameters"]}
        t = e["termination"]
        out.append(f"| {e['method']} | " + " | ".join(fmt(eff.get(p)) for p in params) +
                   f" | {fmt(e['failure_rate'] * 100)} % | {t['converged']} / {t['budget']} / "
                   f"{t['stalled']} / {t['rank_deficient']} |")
    return out


def split_table(rows, params):
    """Objective error and search error per paper-objective method (one grid point's rows)."""
    by_trial = {}
    for r in rows:
        by_trial.setdefault(r[col.TRIAL], {})[r[col.METHOD]] = r
    methods = []
    for r in rows:
        if r[col.METHOD] not in methods:
            methods.append(r[col.METHOD])
    if not any(EXACT in d for d in by_trial.values()):
        return []

    def norm(r, p, ref=None):
        s = float(r[col.CRLB_SIGMA + p])
        if not (s > 0):
            return None
        est = float(r[col.EST + p])
        other = float(ref[col.EST + p]) if ref is not None else float(r[col.TRUE + p])
        return (est - other) / s

    def rms(v):
        v = [x for x in v if x is not None and math.isfinite(x)]
        return math.sqrt(sum(x * x for x in v) / len(v)) if v else None

    out = ["| method | total | objective error of D (its exact minimiser vs truth) | search error (method vs exact) | "
           "median D − D_exact (m) |", "|---|---|---|---|---|"]
    for m in methods:
        total, objective, search, excess = [], [], [], []
        for d in by_trial.values():
            if m not in d or EXACT not in d or d[m][col.STATUS] != "ok" or d[EXACT][col.STATUS] != "ok":
                continue
            for p in params:
                total.append(norm(d[m], p))
                objective.append(norm(d[EXACT], p))
                search.append(norm(d[m], p, d[EXACT]))
            try:
                excess.append(float(d[m][col.OBJECTIVE]) - float(d[EXACT][col.OBJECTIVE]))
            except ValueError:
                pass
        paper = (m == EXACT or m.startswith(PAPER_OBJECTIVE)) and m != "paper-ga+polish"
        excess = sorted(x for x in excess if math.isfinite(x))
        med = excess[len(excess) // 2] if excess and paper else None
        out.append(f"| {m} | {fmt(rms(total))} | {fmt(rms(objective))} | "
                   f"{fmt(rms(search)) if paper else 'other objective'} | {fmt(med)} |")
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("--preset", required=True)
    ap.add_argument("--command", required=True)
    ap.add_argument("--wall-s", type=float, required=True)
    ap.add_argument("--title", default=None)
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(args.dir, "summary.json")) as f:
        s = json.load(f)
    with open(os.path.join(root, "scenarios", "presets", args.preset + ".json")) as f:
        preset = json.load(f)
    with open(os.path.join(args.dir, "trials.csv")) as f:
        rows = list(csv.DictReader(f))
    params = s["parameters"]
    name = os.path.basename(os.path.normpath(args.dir))
    out = [f"# results/{name} — {args.title or preset.get('name', name)}", "", "Produced by", "", "```",
           args.command,
           f"/usr/bin/python3 scripts/results_readme.py results/{name} --preset {args.preset} "
           f"--command '…' --wall-s {args.wall_s:g}", "```", "",
           f"Preset `scenarios/presets/{args.preset}.json`: {preset.get('description', '')}", "",
           f"{s['trials']} trials per grid point, base seed {s['seed']}, {len(s['methods'])} methods, a "
           f"budget of {s['max_evaluations']} objective evaluations per method and trial. Wall time of "
           f"the command: {args.wall_s:g} s with 2 threads (shared 2-core machine).", "",
           "Full tables (RMSE per component with bootstrap 95 % CI, CRLB σ, runtime, paired Wilcoxon "
           "test against paper-ga): [summary.md](summary.md), [summary.json](summary.json); per-trial "
           "rows: `trials.csv`; `run.json` is the exact configuration (`trace.csv` is not committed).", "",
           "Efficiency = RMSE / CRLB σ (1 = efficient; the CRLB is the bound of the raw plots under the "
           "simulated motion, each target's trajectory a nuisance, at the true biases — "
           "`epoch_crlb_sigma_*` in trials.csv is the epoch model's figure, beside it). Split of the error: for each method on the paper's objective D, total = its "
           "error, objective error = `paper-objective-exact`'s error (the exact minimiser of D against "
           "the truth: what D itself costs), search error = the method against that minimiser (what "
           "the search leaves); each the RMS over trials and components of error / CRLB σ. Methods "
           "on other objectives (ML, least squares, linearised, filters) have no search error "
           "against D; `paper-ga+polish` switches to least squares after the GA.", ""]
    if len(s["grid_points"]) > 1:
        out += ["## Median per-trial normalised error over the sweep (CRLB σ units, all components)", "",
                "| method | " + " | ".join(p["label"] for p in s["grid_points"]) + " |",
                "|---|" + "---|" * len(s["grid_points"])]
        for m in s["methods"]:
            cells = []
            for p in s["grid_points"]:
                e = next((x for x in p["methods"] if x["method"] == m), None)
                cells.append(fmt(e["obs_norm_error_median"]) if e else "–")
            out.append(f"| {m} | " + " | ".join(cells) + " |")
        out.append("")
    for p in s["grid_points"]:
        label = p.get("label") or "single grid point"
        obs = p.get("observability", {})
        out += [f"## {label}", ""]
        if obs:
            out += [f"Observability at the truth of trial 0: rank {obs.get('rank')} of "
                    f"{obs.get('parameters', len(params))}, condition {fmt(obs.get('condition'))}.", ""]
        out += ["### Efficiency (RMSE / CRLB σ)", ""] + efficiency_table(p, params) + [""]
        split = split_table([r for r in rows if int(r[col.GRID_POINT]) == p["index"]], params)
        if split:
            out += ["### Objective error and search error (CRLB σ units)", ""] + split + [""]
    for fn in sorted(os.listdir(args.dir)):
        if fn.endswith(".png"):
            out.append(f"![{fn[:-4]}]({fn})")
    write_readme(args.dir, out)


if __name__ == "__main__":
    main()
