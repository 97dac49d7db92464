#!/usr/bin/python3
"""`regbench solve --method ml-track` on simulated recordings, an end-to-end check of the raw-plot
ML: for each case, seeds 1..N (`regbench simulate CASE --seed S`, trial 0), one solve each;
per free component the RMSE of the estimate against TRUTH.json, divided by the RMS over seeds of
the solve's own `crlb` sigma (the raw-plot bound: every plot once, each target's trajectory as
nuisance under the model the plots select, at the estimate; on these straight constant-velocity
targets the CV bound, which equals the bound under the simulated motion within rounding — test
RawPlotBound.TruthFunctionFormOfACvTargetGivesTheCvBound). Also z = RMS of error / the method's
stated sigma. Acceptance: ratio <= 1.2 for every component over 100 seeds.

Usage: check_solve_ml_track.py REGBENCH OUT_PREFIX [--seeds N] [--threads T] [CASE ...]
Writes OUT_PREFIX.json and OUT_PREFIX.md; exit status 1 if a ratio exceeds 1.2 or a solve failed.
"""
import argparse
import concurrent.futures
import json
import math
import os
import subprocess
import sys
import tempfile

CASES = ["async-5-8", "async-4-10", "crossing-3d", "triad-3d", "gain-clock"]
WORDS = {"async-5-8": "asynchronous 2-D, 5 s / 8 s scans",
         "async-4-10": "asynchronous 2-D, 4 s / 10 s scans",
         "crossing-3d": "two radars, 3-D",
         "triad-3d": "three radars, 3-D, asynchronous 4 / 10 / 5 s",
         "gain-clock": "2-D 5 s / 8 s, B's range gain and clock offset free"}
LIMIT = 1.2


def one(regbench, case, seed, tmp):
    d = os.path.join(tmp, f"{case}-{seed}")
    subprocess.run([regbench, "simulate", case, "--seed", str(seed), "--out", d, "--force"],
                   check=True, capture_output=True)
    out = os.path.join(d, "result.json")
    subprocess.run([regbench, "solve", "--sensors", os.path.join(d, "SENSORS.json"), "--plots",
                    os.path.join(d, "PLOTS.csv"), "--method", "ml-track", "--out", out],
                   check=True, capture_output=True)
    truth = json.load(open(os.path.join(d, "TRUTH.json")))["biases"]
    r = json.load(open(out))
    m = r["methods"][0]
    rows = {}
    for sensor, comps in r["crlb"]["sigma"].items():
        for comp, bound in comps.items():
            if bound is None:
                continue
            err = m["biases"][sensor][comp] - truth[sensor][comp]
            sd = (m.get("sigma") or {}).get(sensor, {}).get(comp)
            rows[f"{sensor}.{comp}"] = (err, bound, sd)
    return m["ok"], "spline" in r["crlb"]["model"].split("chosen:")[-1], rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("regbench")
    ap.add_argument("out_prefix")
    ap.add_argument("--seeds", type=int, default=100)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("cases", nargs="*", default=CASES)
    a = ap.parse_args()
    summary, worst, failed = {}, 0.0, 0
    with tempfile.TemporaryDirectory() as tmp, concurrent.futures.ThreadPoolExecutor(a.threads) as pool:
        for case in a.cases:
            jobs = [pool.submit(one, a.regbench, case, s, tmp) for s in range(1, a.seeds + 1)]
            acc, n_ok, n_spline = {}, 0, 0
            for j in jobs:
                ok, spline, rows = j.result()
                n_ok += ok
                n_spline += spline
                for k, (e, b, sd) in rows.items():
                    t = acc.setdefault(k, [0.0, 0.0, 0.0, 0])
                    t[0] += e * e
                    t[1] += b * b
                    if sd:
                        t[2] += (e / sd) ** 2
                        t[3] += 1
            comps = {}
            for k, (e2, b2, z2, nz) in acc.items():
                ratio = math.sqrt(e2 / b2)
                worst = max(worst, ratio)
                comps[k] = {"rmse": math.sqrt(e2 / a.seeds), "bound_rms": math.sqrt(b2 / a.seeds),
                            "ratio": ratio, "z": math.sqrt(z2 / nz) if nz else None}
            failed += a.seeds - n_ok
            summary[case] = {"words": WORDS.get(case, case), "seeds": a.seeds, "ok": n_ok,
                             "spline_selected": n_spline, "components": comps}
    doc = {"command": " ".join(["scripts/check_solve_ml_track.py"] + sys.argv[1:]), "limit": LIMIT,
           "seeds": f"regbench simulate CASE --seed S (trial 0), S = 1..{a.seeds}",
           "bound": "the solve's crlb (raw plots, trajectories as nuisance, the selected model, at the estimate)",
           "cases": summary}
    with open(a.out_prefix + ".json", "w") as f:
        json.dump(doc, f, indent=1)
    lines = [f"# `regbench solve --method ml-track`, {a.seeds} seeds per case\n",
             f"Produced by `{doc['command']}`. Each seed: `regbench simulate CASE --seed S --out DIR`, then "
             "`regbench solve --sensors DIR/SENSORS.json --plots DIR/PLOTS.csv --method ml-track`. "
             "Ratio = RMSE over seeds / RMS of the solve's `crlb` sigma (the raw-plot bound under the "
             "selected model at the estimate: CV on these straight targets); z = RMS of error / the "
             f"method's own sigma. Acceptance: ratio <= {LIMIT}. With {a.seeds} seeds the 95 % "
             f"chi-square interval of a ratio of 1 is about [{math.sqrt(1 - 1.96 * math.sqrt(2 / a.seeds)):.2f}, "
             f"{math.sqrt(1 + 1.96 * math.sqrt(2 / a.seeds)):.2f}].\n"]
    for case, s in summary.items():
        lines.append(f"\n## {case} ({s['words']}): {s['ok']}/{s['seeds']} ok, spline selected in {s['spline_selected']}\n")
        lines.append("| component | RMSE | bound (RMS) | ratio | z |\n|---|---|---|---|---|")
        for k, c in s["components"].items():
            z = f"{c['z']:.3g}" if c["z"] is not None else "–"
            lines.append(f"| {k} | {c['rmse']:.4g} | {c['bound_rms']:.4g} | {c['ratio']:.3g} | {z} |")
    with open(a.out_prefix + ".md", "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"worst ratio {worst:.3f}; failed solves {failed}")
    return 0 if worst <= LIMIT and failed == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
