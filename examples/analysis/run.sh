#!/usr/bin/env bash
# A short run of three methods on preset crossing, then the analysis script on it:
#   bash examples/analysis/run.sh [BIN_DIR] [PYTHON_DIR] [OUT_DIR] [TRIALS]
# (defaults build/bin, build/python, a temporary directory, 10 trials; ctest runs it with 4).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-$here/../../build/bin}
python=${2:-$here/../../build/python}
out=${3:-$(mktemp -d)}
trials=${4:-10}
"$bin/regbench" run crossing --trials "$trials" --methods ml-track,gls,ls-linear --threads 2 --no-plots \
  --no-progress --out "$out/run"
PYTHONPATH=$python /usr/bin/python3 "$here/analyse_run.py" "$out/run" "$out/errors_over_bound.png" |
  tee "$out/table.txt"
# The outputs are sane: a PNG no larger than a page (docs/running.md §13: 7 × 9 in at 150 dpi, and the
# 0.1 in pad of a tight box), and the table has a finite, positive RMS for every method and parameter.
/usr/bin/python3 - "$out" "$here/../../scripts" <<'PY'
import json, math, os, sys
out, scripts = sys.argv[1], sys.argv[2]
sys.path.insert(0, scripts)
import matplotlib.image
import plot_axes as pa
h, w = matplotlib.image.imread(os.path.join(out, "errors_over_bound.png")).shape[:2]
assert 0 < w <= (pa.PAGE_W + 0.2) * pa.DPI and 0 < h <= (pa.PAGE_H + 0.2) * pa.DPI, (w, h)
run = json.load(open(os.path.join(out, "run", "run.json")))
parameters = set(run["parameters"])  # the table's rows: [method] parameter rms inside_2
rows = [r for r in map(str.split, open(os.path.join(out, "table.txt"))) if len(r) >= 3 and r[-3] in parameters]
rms = [float(r[-2]) for r in rows]
assert len(rms) == len(run["methods"]) * len(run["parameters"]), rows
assert all(math.isfinite(v) and v > 0 for v in rms), rms
PY
echo "example analysis: outputs in $out"
