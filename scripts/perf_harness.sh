#!/usr/bin/env bash
# The harness's own cost, for results/perf/: the standard noise sweep (all methods, 2 threads) and
# the peak memory of a Monte Carlo run at 1,000 and 10,000 trials. Writes results/perf/harness.json,
# which scripts/perf_report.py turns into rows of the targets table. Needs a built build/ (or
# $REGBENCH_BUILD_DIR) and GNU time at /usr/bin/time.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${REGBENCH_BUILD_DIR:-$root/build}
out=${1:-$root/results/perf}
regbench="$build/bin/regbench"
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# One measured command: prints "<wall seconds> <peak kB>".
measure() {
  /usr/bin/time -f "%e %M" -o "$scratch/time" "$@" >/dev/null 2>&1
  cat "$scratch/time"
}

read -r sweep_s sweep_kb < <(measure "$regbench" run noise-sweep --threads 2 --out "$scratch/sweep" --no-plots)
read -r t1k_s t1k_kb < <(measure "$regbench" run crossing --methods ls-linear,gls --threads 2 \
  --trials 1000 --out "$scratch/t1000" --no-plots)
read -r t10k_s t10k_kb < <(measure "$regbench" run crossing --methods ls-linear,gls --threads 2 \
  --trials 10000 --out "$scratch/t10000" --no-plots)

cat > "$out/harness.json.tmp" <<JSON
{
  "date": "$(date -u +%Y-%m-%dT%H:%M:%S+00:00)",
  "load_average": "$(cut -d' ' -f1-3 /proc/loadavg)",
  "noise_sweep": {"command": "regbench run noise-sweep --threads 2 --no-plots", "wall_s": $sweep_s, "peak_kb": $sweep_kb},
  "memory": {"command": "regbench run crossing --methods ls-linear,gls --threads 2 --trials N --no-plots",
             "runs": [{"trials": 1000, "wall_s": $t1k_s, "peak_kb": $t1k_kb},
                      {"trials": 10000, "wall_s": $t10k_s, "peak_kb": $t10k_kb}]}
}
JSON
mv "$out/harness.json.tmp" "$out/harness.json"
cat "$out/harness.json"
