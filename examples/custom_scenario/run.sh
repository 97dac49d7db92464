#!/usr/bin/env bash
# A scenario of one's own, end to end: check it, simulate one trial as recorded data and register
# it, then a Monte Carlo run of three methods against the bound, the comparison and the figures.
#   bash examples/custom_scenario/run.sh [--trials N] [BIN_DIR] [OUT_DIR]
# BIN_DIR defaults to build/bin, OUT_DIR to a new temporary directory; ctest runs it with
# --trials 3 (the scenario's run section says 20).
set -euo pipefail
trials=()
if [[ "${1:-}" == --trials ]]; then trials=(--trials "$2"); shift 2; fi
here=$(cd "$(dirname "$0")" && pwd)
bin=${1:-$here/../../build/bin}
out=${2:-$(mktemp -d)}
scenario=$here/three_radars.json
regbench=$bin/regbench

# 1. One trial as recorded data (SENSORS.json, PLOTS.csv, TRUTH.json): the trial `run` calls
#    grid point 0, trial 0 (the same seed: the scenario's run.seed).
"$regbench" simulate "$scenario" --out "$out/trial0"
# 2. Registered by two methods; RESULT.json beside it (biases, sigma, the bound, model_check).
"$regbench" solve --sensors "$out/trial0/SENSORS.json" --plots "$out/trial0/PLOTS.csv" \
  --method ml-track --method gls --threads 2 --out "$out/trial0/RESULT.json"
# 3. The Monte Carlo run: every trial, each method on the same trials (--no-plots keeps ctest
#    short; drop it, or run `regbench plot DIR`, for the figures).
"$regbench" run "$scenario" "${trials[@]}" --threads 2 --no-plots --out "$out/run"
# 4. The methods compared, paired per trial (ratio, bootstrap interval, signed-rank test).
"$regbench" compare "$out/run" --reference gls
echo "example custom_scenario: outputs in $out"
