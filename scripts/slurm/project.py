#!/usr/bin/env python3
"""Projects the wall time of a large sweep from a finished run's measured per-trial costs.

    /usr/bin/python3 scripts/slurm/project.py RUN_DIR [--trials 1e6] [--nodes 1,8,64] [--cores 32]

Per-trial cost = the sum over methods of the median wall_s per (trial, method) in RUN_DIR/trials.csv
(the set-up of a trial — simulation, alignment, bound — is not in wall_s and is small beside the
methods; the figure is a lower bound on it). Trials are independent, so the projection is
trials x cost / (nodes x cores), plus one merge.
"""
import argparse
import csv
import statistics
import sys
from collections import defaultdict


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir")
    ap.add_argument("--trials", type=float, default=1e6)
    ap.add_argument("--nodes", default="1,8,64")
    ap.add_argument("--cores", type=int, default=32, help="cores per node")
    a = ap.parse_args()
    per_method = defaultdict(list)
    with open(f"{a.run_dir}/trials.csv", newline="") as f:
        for row in csv.DictReader(f):
            per_method[row["method"]].append(float(row["wall_s"]))
    if not per_method:
        sys.exit(f"{a.run_dir}/trials.csv: no rows")
    cost = sum(statistics.median(v) for v in per_method.values())
    print(f"{len(per_method)} methods, median cost per trial (all methods) {cost * 1e3:.1f} ms "
          f"(from {len(next(iter(per_method.values())))} trials)")
    print("| nodes | cores | projected wall time for %.0e trials |" % a.trials)
    print("|---|---|---|")
    for k in (int(x) for x in a.nodes.split(",")):
        seconds = a.trials * cost / (k * a.cores)
        print(f"| {k} | {k * a.cores} | {seconds / 3600:.2f} h |")


if __name__ == "__main__":
    main()
