#!/usr/bin/python3
"""Each method's bias error over its own σ (or, without one, over the raw-plot bound's σ) in a
`regbench solve` RESULT.json against the TRUTH.json `regbench simulate` wrote beside the plots.

usage: error_over_sigma.py RESULT.json TRUTH.json [--limit K]
Prints one line per method (termination, seconds, the largest |error/σ| and where); with --limit,
exits 1 when a method that says ok has a component beyond K σ or when a method failed.
"""
import argparse
import json
import math
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("result")
    ap.add_argument("truth")
    ap.add_argument("--limit", type=float)
    a = ap.parse_args()
    res, truth = json.load(open(a.result)), json.load(open(a.truth))["biases"]
    bound = res.get("crlb", {}).get("sigma", {})
    bad = False
    for m in res["methods"]:
        name, term = m["method"], m["termination"]
        if not m.get("ok"):
            print(f"{name:22s} {term:15s} (no answer) {m.get('message', '')[:120]}")
            bad = True
            continue
        own = "sigma" in m
        sig = m["sigma"] if own else bound
        worst, where = 0.0, ""
        for sensor, comps in m["biases"].items():
            for comp, value in comps.items():
                s = (sig.get(sensor) or {}).get(comp)
                if s is None or not (s > 0):
                    continue
                z = (value - truth[sensor][comp]) / s
                if abs(z) > abs(worst):
                    worst, where = z, f"{sensor}.{comp}"
        kind = "own sigma" if own else "bound sigma"
        print(f"{name:22s} {term:15s} {m.get('seconds', float('nan')):8.2f} s  max |err/sigma| {abs(worst):7.2f} "
              f"({where}, {kind})")
        if a.limit is not None and abs(worst) > a.limit:
            bad = True
    sys.exit(1 if (a.limit is not None and bad) else 0)


if __name__ == "__main__":
    main()
