#!/usr/bin/env python3
"""Compares two table1.json files of `regbench paper`, timings excepted.

Usage: compare_table1.py COMMITTED.json NEW.json
Prints whether the new table reproduces the committed one; every differing figure otherwise.
Exit status 0 when they agree, 1 when a figure differs (the same build on another CPU may move
last digits: the build is compiled for its host).
"""
import json
import sys


def flatten(value, path=""):
    """(path, leaf) pairs; list entries of methods are keyed by method name."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from flatten(v, f"{path}.{k}" if path else k)
    elif isinstance(value, list):
        for i, v in enumerate(value):
            key = v.get("method", i) if isinstance(v, dict) else i
            yield from flatten(v, f"{path}[{key}]")
    else:
        yield path, value


def figures(path):
    with open(path, encoding="utf-8") as f:
        table = json.load(f)
    return {k: v for k, v in flatten(table) if "runtime" not in k}


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    committed, new = figures(sys.argv[1]), figures(sys.argv[2])
    differ = sorted(k for k in committed.keys() | new.keys() if committed.get(k) != new.get(k))
    if not differ:
        print(f"{sys.argv[2]} reproduces {sys.argv[1]} (timings excepted)")
        return 0
    print(f"{sys.argv[2]} differs from {sys.argv[1]} in {len(differ)} figures (timings excepted):")
    for k in differ:
        print(f"  {k}: {committed.get(k)} -> {new.get(k)}")
    return 1


if __name__ == "__main__":
    sys.exit(main())
