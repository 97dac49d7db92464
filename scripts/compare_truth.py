#!/usr/bin/python3
"""Compares the biases of a RESULT.json (regbench solve) with a TRUTH.json (regbench simulate).

Per method: termination, and per estimated component the error (estimate - truth) divided by the
method's own sigma (where it states one) and by the CRLB sigma of RESULT.json. Prints one line per
method with the largest |error/sigma|, or every component with --all. Exit status 1 when a method
with a covariance exceeds --max-z (default 5) on some component, so scripts can gate on it.

usage: compare_truth.py RESULT.json TRUTH.json [--all] [--max-z Z]
"""
import argparse
import json
import math
import sys

COMPONENTS = ("range_m", "azimuth_deg", "elevation_deg", "range_gain", "time_s")


def component_rows(method, truth, crlb):
    """(sensor, component, error, own sigma or None, crlb sigma or None) of every stated sigma or CRLB."""
    rows = []
    sigma = method.get("sigma") or {}
    for sensor, est in (method.get("biases") or {}).items():
        for comp in COMPONENTS:
            own = (sigma.get(sensor) or {}).get(comp)
            bound = ((crlb or {}).get(sensor) or {}).get(comp)
            if own is None and bound is None:
                continue  # not estimated (fixed) or unknown to both
            err = est[comp] - truth[sensor][comp]
            rows.append((sensor, comp, err, own, bound))
    return rows


def ratio(err, sig):
    return abs(err) / sig if sig and sig > 0 and math.isfinite(sig) else None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("result")
    ap.add_argument("truth")
    ap.add_argument("--all", action="store_true", help="print every component")
    ap.add_argument("--max-z", type=float, default=5.0)
    a = ap.parse_args()
    result = json.load(open(a.result))
    truth = json.load(open(a.truth))["biases"]
    crlb = (result.get("crlb") or {}).get("sigma")
    bad = False
    for m in result["methods"]:
        rows = component_rows(m, truth, crlb)
        own = [ratio(e, s) for _, _, e, s, _ in rows if ratio(e, s) is not None]
        bnd = [ratio(e, b) for _, _, e, _, b in rows if ratio(e, b) is not None]
        max_own = max(own) if own else None
        max_bnd = max(bnd) if bnd else None
        fmt = lambda v: "-" if v is None else "%.2f" % v
        print("%-22s %-14s seconds %8.2f  max|err/own sigma| %7s  max|err/crlb| %7s" % (
            m["method"], m.get("termination"), m.get("seconds", float("nan")), fmt(max_own), fmt(max_bnd)))
        if a.all:
            for sensor, comp, err, s, b in rows:
                print("    %s.%-13s err %+12.6g  own sigma %10s  z %7s  crlb %10s  z %7s" % (
                    sensor, comp, err, fmt(s) if s is None else "%.3g" % s, fmt(ratio(err, s)),
                    fmt(b) if b is None else "%.3g" % b, fmt(ratio(err, b))))
        if max_own is not None and max_own > a.max_z:
            bad = True
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
