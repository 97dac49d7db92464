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
PYTHONPATH=$python /usr/bin/python3 "$here/analyse_run.py" "$out/run" "$out/errors_over_bound.png"
test -s "$out/errors_over_bound.png"
echo "example analysis: outputs in $out"
