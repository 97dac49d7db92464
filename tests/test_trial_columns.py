"""The scripts' and the Python package's trials.csv column names against the C++ header that the
Monte Carlo driver writes them from (trial_columns.hpp): exits 1, naming each difference, when they
drift apart.

  /usr/bin/python3 tests/test_trial_columns.py
"""
import ast
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HEADER = os.path.join(ROOT, "scenarios/experiment/include/regbench/scenarios/experiment/trial_columns.hpp")
sys.path.insert(0, os.path.join(ROOT, "scripts"))
import trial_columns  # noqa: E402


def header_constants(path):
    """{kName: "value" or ("v1", "v2", ...)} of the header's string constants and arrays."""
    text = open(path, encoding="utf-8").read()
    found = {m[1]: m[2] for m in re.finditer(r'constexpr const char\*\s+(k\w+)\s*=\s*"([^"]*)"\s*;', text)}
    for m in re.finditer(r'constexpr const char\*\s+(k\w+)\[\]\s*=\s*\{([^}]*)\}\s*;', text):
        found[m[1]] = tuple(re.findall(r'"([^"]*)"', m[2]))
    return found


def python_name(k_name):
    """kResidualRmsBefore → RESIDUAL_RMS_BEFORE; kWallS → WALL_S."""
    return re.sub(r"(?<!^)(?=[A-Z])", "_", k_name[1:]).upper()


def tidy_literals():
    """tidy.py's column literals (_PARAMETER_COLUMNS, OUTCOME_UNITS, _TEXT_COLUMNS, TRACE_UNITS), read
    without importing pandas."""
    tree = ast.parse(open(os.path.join(ROOT, "python/regbench/tidy.py"), encoding="utf-8").read())
    values = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            if node.targets[0].id in ("_PARAMETER_COLUMNS", "OUTCOME_UNITS", "_TEXT_COLUMNS", "TRACE_UNITS"):
                values[node.targets[0].id] = ast.literal_eval(node.value)
    return values


def main():
    problems = []
    header = header_constants(HEADER)
    if len(header) < 25:  # the header holds 30; fewer means the pattern no longer reads it
        problems.append(f"{HEADER}: read only {len(header)} constants; has its form changed?")
    module = {k: v for k, v in vars(trial_columns).items() if k.isupper()}
    for k, v in header.items():
        name = python_name(k)
        if name not in module:
            problems.append(f"scripts/trial_columns.py: no {name} (the header's {k} = {v!r})")
        elif (tuple(module[name]) if isinstance(v, tuple) else module[name]) != v:
            problems.append(f"scripts/trial_columns.py: {name} = {module[name]!r}, the header's {k} = {v!r}")
    expected = {python_name(k) for k in header}
    for name in sorted(set(module) - expected):
        problems.append(f"scripts/trial_columns.py: {name} is not in the header")

    prefixes = {v for k, v in header.items() if isinstance(v, str) and v.endswith("_")}
    scalars = {v for v in header.values() if isinstance(v, str) and not v.endswith("_")}
    scalars |= {f"{s}_{f}" for s in header.get("kPairStages", ()) for f in header.get("kPairFigures", ())}
    tidy = tidy_literals()
    tidy_prefixes = {p for p, _ in tidy.get("_PARAMETER_COLUMNS", [])}
    if tidy_prefixes != prefixes:
        problems.append(f"python/regbench/tidy.py: _PARAMETER_COLUMNS prefixes {sorted(tidy_prefixes)}, "
                        f"the header's {sorted(prefixes)}")
    for column in sorted(set(tidy.get("OUTCOME_UNITS", {})) - scalars):
        problems.append(f"python/regbench/tidy.py: OUTCOME_UNITS names {column!r}, not a column of the header")
    for literal in ("_TEXT_COLUMNS", "TRACE_UNITS"):
        for column in sorted(set(tidy.get(literal, ())) - scalars):
            problems.append(f"python/regbench/tidy.py: {literal} names {column!r}, not a column of the header")
        if not tidy.get(literal):
            problems.append(f"python/regbench/tidy.py: no {literal} found")
    if not tidy.get("OUTCOME_UNITS"):
        problems.append("python/regbench/tidy.py: no OUTCOME_UNITS found")

    for p in problems:
        print("FAIL", p)
    print(f"{len(header)} header constants, {len(module)} script names, {len(tidy_prefixes)} tidy prefixes: "
          f"{'ok' if not problems else str(len(problems)) + ' problems'}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
