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
import re
import sys

from sweep_readme import write_readme  # same folder: on sys.path when run as a script
import trial_columns as col  # the same folder
from cells import number as num  # the same folder


def rows_of(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def rms(values):
    values = [v for v in values if math.isfinite(v)]
    return math.sqrt(sum(v * v for v in values) / len(values)) if values else math.nan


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
        params = col.parameters(rows[0])
        methods = list(dict.fromkeys(r[col.METHOD] for r in rows))
        out += [f"## {p}", "", "| method | " + " | ".join(params) + " | failed |",
                "|---|" + "---|" * (len(params) + 1)]
        for m in methods:
            mr = [r for r in rows if r[col.METHOD] == m]
            ok = [r for r in mr if r[col.STATUS] == "ok"]
            cells = []
            for q in params:
                err = [num(r[col.ERR + q]) for r in ok]
                e = rms(err)
                bound = rms([num(r[col.CRLB_SIGMA + q]) for r in ok])
                epoch = rms([num(r.get(col.EPOCH_CRLB_SIGMA + q)) for r in ok])
                z = rms([num(r[col.ERR + q]) / num(r[col.SD + q]) for r in ok if num(r[col.SD + q]) > 0])
                cells.append(f"{fmt(e / bound)} ({fmt(e / epoch)}; z {fmt(z)})")
            out.append(f"| {m} | " + " | ".join(cells) + f" | {len(mr) - len(ok)} |")
        out.append("")
    long_runs = [p for p in presets if os.path.exists(os.path.join(root, p + "-1000", "trials.csv"))]
    if long_runs:
        out += ["## ml-track over 1,000 trials: the sampling spread of a 200-trial figure", "",
                "The same presets and base seed, ml-track alone, 1,000 trials (`regbench run PRESET "
                "--methods ml-track --trials 1000`, in `PRESET-1000/`; its first 200 trials are the "
                "tables' above). Per component: RMSE / raw-plot bound over all 1,000, then over the five "
                "consecutive blocks of 200 (the spread is sampling: the χ² 95 % interval of one 200-trial "
                "ratio is about [0.90, 1.09]); the kurtosis of error / bound (3 for a Gaussian; a heavy "
                "tail would show here); and in how many trials a second stage ran (a spline selected at the CV estimate).", "",
                "| preset | component | 1,000 trials | blocks of 200 | kurtosis | max \\|z\\| |", "|---|---|---|---|---|---|"]
        for p in long_runs:
            rows = [r for r in rows_of(os.path.join(root, p + "-1000", "trials.csv"))
                    if r[col.METHOD] == "ml-track" and r[col.STATUS] == "ok"]
            rows.sort(key=lambda r: int(r[col.TRIAL]))
            params = col.parameters(rows[0])
            for q in params:
                z = [num(r[col.ERR + q]) / num(r[col.CRLB_SIGMA + q]) for r in rows]
                blocks = [rms(z[i:i + 200]) for i in range(0, len(z) - 199, 200)]
                m2 = sum(v * v for v in z) / len(z)
                kurt = sum(v ** 4 for v in z) / len(z) / (m2 * m2)
                out.append(f"| {p} | {q} | {fmt(rms(z))} | " + ", ".join(fmt(b) for b in blocks) +
                           f" | {kurt:.2f} | {max(abs(v) for v in z):.2f} |")
            # A stage whose model words count a spline (a stage may also continue CV at its cap).
            spl = sum(1 for r in rows if re.search(r"stage \d+ \(\d+ CV, [1-9]\d* spline", r[col.MESSAGE]))
            out.append(f"| {p} | trials with a spline stage | {spl} of {len(rows)} | | | |")
        out.append("")
    if os.path.exists(os.path.join(root, "solve-check.md")):
        out += ["## `regbench solve --method ml-track` on 100 seeds per case", "",
                "`solve-check.md` (by `scripts/check_solve_ml_track.py`, run from scripts/results.sh): "
                "recordings written by `regbench simulate CASE --seed S` and solved by `regbench solve`, "
                "S = 1..100, RMSE / the solve's raw-plot bound per component for the check cases.", ""]
    write_readme(root, out)


if __name__ == "__main__":
    main()
