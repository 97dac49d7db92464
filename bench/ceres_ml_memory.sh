#!/usr/bin/env bash
# Peak memory of `ceres-ml` against the number of plots. Simulates two radars
# 100 km apart with asynchronous 5 s / 8 s scans and N constant-velocity tracks of 1,000 s (325
# plots per track; the async-5-8 preset with more targets) at three sizes, and runs
# `regbench solve` on each under GNU time (peak RSS, %M) with
#   ceres-ml            the projected form (default): Ceres sees the bias blocks only
#   ceres-ml form joint the bundle adjustment with a target block per epoch (the old form)
#   ls-linear           the reading, alignment and bounds every method's solve shares
# and prints peak kB, kB per plot overall, and kB per added plot (the slope from the smallest
# size, which leaves out the fixed cost of the process).
#   bash bench/ceres_ml_memory.sh [TRACKS...]      (default: 138 277 554 ≈ 45 k, 90 k, 180 k plots)
set -euo pipefail
source "$(dirname "$0")/common.sh"
tracks=("$@")
[ ${#tracks[@]} -gt 0 ] || tracks=(138 277 554)

scenario() {  # $1 = number of tracks
  cat <<JSON
{"name": "memory-$1", "dimension": 2, "frame": "enu", "duration_s": 1000,
 "sensors": [
  {"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
   "bias": {"range_m": 250, "azimuth_deg": 0.4}, "scan_period_s": 5, "scan_phase_s": 0},
  {"id": "B", "site": [100000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
   "bias": {"range_m": -180, "azimuth_deg": -0.3}, "scan_period_s": 8, "scan_phase_s": 3}],
 "targets": [{"count": $1, "motion": "constant_velocity",
   "start": {"x_m": [20000, 80000], "y_m": [-90000, -60000]}, "heading_deg": [-8, 8], "speed_mps": 160}]}
JSON
}

peak_kb() {  # $1 = data dir, rest = solve arguments
  local d=$1
  shift
  /usr/bin/time -f "%M" -o "$scratch/time" "$regbench" solve --sensors "$d/SENSORS.json" \
    --plots "$d/PLOTS.csv" --out "$scratch/RESULT.json" "$@" >/dev/null 2>"$scratch/err" ||
    { cat "$scratch/err" >&2; exit 1; }
  cat "$scratch/time"
}

printf "%-22s %9s %10s %12s %16s\n" method plots peak_kB kB_per_plot kB_per_added_plot
declare -A base_kb
base_plots=0
for n in "${tracks[@]}"; do
  scenario "$n" > "$scratch/s$n.json"
  "$regbench" simulate "$scratch/s$n.json" --out "$scratch/d$n" >/dev/null 2>&1
  plots=$(($(wc -l < "$scratch/d$n/PLOTS.csv") - 1))
  for m in ceres-ml ceres-ml:joint ls-linear; do
    args=(--method "${m%%:*}")
    [ "$m" = ceres-ml:joint ] && args+=(--options 'ceres-ml={"form": "joint"}')
    kb=$(peak_kb "$scratch/d$n" "${args[@]}")
    per=$(awk -v k="$kb" -v p="$plots" 'BEGIN { printf "%.3f", k / p }')
    added="-"
    if [ "$base_plots" -gt 0 ]; then
      added=$(awk -v k="$kb" -v k0="${base_kb[$m]}" -v p="$plots" -v p0="$base_plots" \
        'BEGIN { printf "%.3f", (k - k0) / (p - p0) }')
    else
      base_kb[$m]=$kb
    fi
    printf "%-22s %9d %10d %12s %16s\n" "$m" "$plots" "$kb" "$per" "$added"
  done
  [ "$base_plots" -gt 0 ] || base_plots=$plots
  rm -rf "$scratch/d$n"
done
echo "# $(date -u +%Y-%m-%dT%H:%M:%SZ), load average $(cut -d' ' -f1-3 /proc/loadavg)"
