#!/usr/bin/python3
"""results/raw-plot-ml/README.md from its run directories (one per preset).

usage: /usr/bin/python3 scripts/raw_plot_ml_readme.py results/raw-plot-ml PRESET...

Per preset and method: efficiency RMSE / raw-plot bound per component (the bound of the raw plots
under the simulated motion, trials.csv's crlb_sigma_*), the epoch model's figure for comparison
(RMSE / epoch_crlb_sigma_*), and the consistency of the stated covariance: the RMS over trials of
error / stated sigma per component (1 = honest; '–' where the method states none).
"""
import csv
import math
import os
import sys

from sweep_readme import write_readme  # same folder: on sys.path when run as a script


def rows_of(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def rms(values):
    values = [v for v in values if math.isfinite(v)]
    return math.sqrt(sum(v * v for v in values) / len(values)) if values else math.nan


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def fmt(v):
    return "–" if not math.isfinite(v) else f"{v:.3g}"


def main():
    root, presets = sys.argv[1], sys.argv[2:]
    out = ["# results/raw-plot-ml — efficiency against the bound of the raw plots", "",
           "Produced by `bash scripts/results.sh` (for each preset: `build/bin/regbench run PRESET "
           "--trials 200 --threads 2 --out results/raw-plot-ml/PRESET --force`, the methods of the "
           "preset's run section), then `/usr/bin/python3 scripts/raw_plot_ml_readme.py "
           "results/raw-plot-ml " + " ".join(presets) + "`.", "",
           "Efficiency = RMSE / the raw-plot bound under the simulated motion (every plot once, the "
           "trajectory as nuisance). In brackets: RMSE / the epoch model's figure, which is not a bound "
           "on asynchronous scans. `z` = RMS over trials of error / the method's stated σ (1 = its "
           "covariance is honest). 200 trials: an RMSE ratio has a sampling spread of about ±5 % (1σ).", ""]
    for p in presets:
        rows = rows_of(os.path.join(root, p, "trials.csv"))
        params = [c[len("est_"):] for c in rows[0] if c.startswith("est_")]
        methods = list(dict.fromkeys(r["method"] for r in rows))
        out += [f"## {p}", "", "| method | " + " | ".join(params) + " | failed |",
                "|---|" + "---|" * (len(params) + 1)]
        for m in methods:
            mr = [r for r in rows if r["method"] == m]
            ok = [r for r in mr if r["status"] == "ok"]
            cells = []
            for q in params:
                err = [num(r["err_" + q]) for r in ok]
                e = rms(err)
                bound = rms([num(r["crlb_sigma_" + q]) for r in ok])
                epoch = rms([num(r.get("epoch_crlb_sigma_" + q)) for r in ok])
                z = rms([num(r["err_" + q]) / num(r["sd_" + q]) for r in ok if num(r["sd_" + q]) > 0])
                cells.append(f"{fmt(e / bound)} ({fmt(e / epoch)}; z {fmt(z)})")
            out.append(f"| {m} | " + " | ".join(cells) + f" | {len(mr) - len(ok)} |")
        out.append("")
    write_readme(root, out)


if __name__ == "__main__":
    main()
