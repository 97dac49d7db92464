#!/usr/bin/env bash
# Power curves of `solve --window`'s two tests (docs/models.md §10), measured on the generator by
# `regbench run --window` sweeps: the scenario of bench/window_test_rates.sh (two radars 100 km
# apart, four slow targets, 4000 s in eight 500 s windows, α = 0.05), with B's azimuth bias
#   - stepping at 2000 s (a window boundary) by a swept size, and
#   - drifting as a random walk of a swept rate q (σ of the increment per √s; over the 4000 s the
#     walk's spread is q √4000 ≈ 63 q),
# N trials per point. Per point the fraction of trials in which the χ² test flags varying biases
# and the change point is detected, with a 95 % Wilson interval (binomial). Writes OUT/power.md,
# OUT/power.png and .pdf (scripts/plot_drift_power.py, from the runs' summary.json: their
# window_tests) and keeps the runs' trials.csv, run.json and summary.json there.
#
#   bash bench/drift_power.sh [--out DIR] [--trials N] [--method M]   (default results/drift, 100, ml-track)
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=$root/results/drift
trials=100
method=ml-track
while (($#)); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --trials) trials=$2; shift 2 ;;
    --method) method=$2; shift 2 ;;
    *) echo "bench/drift_power.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"

# The scenario with one sweep axis: KIND (step | drift) → SPEC.
spec() {
  "$py" - "$1" "$2" <<'PY'
import json, sys
kind, path = sys.argv[1], sys.argv[2]
rng = {"plus_minus": [100, 400]}
spec = {"name": f"drift-power-{kind}", "dimension": 2, "duration_s": 4000,
        "sensors": [{"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
                     "bias": {"range_m": rng, "azimuth_deg": {"plus_minus": [0.1, 1.0]}}, "scan_period_s": 10},
                    {"id": "B", "site": [100000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
                     "bias": {"range_m": rng, "azimuth_deg": {"plus_minus": [0.1, 0.9]}},
                     "scan_period_s": 10, "scan_phase_s": [0, 10]}],
        "targets": [{"count": 4, "motion": "constant_velocity",
                     "start": {"x_m": [30000, 70000], "y_m": [-90000, -60000]},
                     "heading_deg": [-8, 8], "speed_mps": 40}],
        "run": {"seed": 31, "window": {"window_s": 500, "overlap_s": 0, "false_alarm": 0.05}}}
if kind == "step":
    # No size 0 (a step of 0 is no step, and its time is then refused): the walk's rate 0 is the
    # constant case, the false-alarm rate of both figures.
    spec["sensors"][1]["bias_variation"] = {"azimuth_deg": {"step": {"size": 0.005, "time_s": 2000}}}
    spec["sweep"] = {"parameter": "/sensors/1/bias_variation/azimuth_deg/step/size",
                     "values": [0.005, 0.01, 0.015, 0.02, 0.03, 0.04, 0.06]}
else:
    spec["sweep"] = {"parameter": "/sensors/1/bias_variation/azimuth_deg/drift_rate",
                     "values": [0, 2.5e-4, 5e-4, 1e-3, 1.5e-3, 2e-3, 3e-3]}
json.dump(spec, open(path, "w"), indent=1)
PY
}

for kind in step drift; do
  spec "$kind" "$scratch/$kind.json"
  nice -n 10 "$regbench" run "$scratch/$kind.json" --methods "$method" --trials "$trials" --out "$scratch/$kind" \
    --force --no-plots --no-progress >/dev/null
  cp "$scratch/$kind/trials.csv" "$out/power_$kind.trials.csv"
  cp "$scratch/$kind/run.json" "$out/power_$kind.run.json"
  cp "$scratch/$kind/summary.json" "$out/power_$kind.summary.json"
done
commit=$(git -C "$root" rev-parse --short HEAD)
"$py" "$root/scripts/plot_drift_power.py" "$out" "$method" "$trials" "$commit"
echo "bench/drift_power.sh: wrote $out/power.md, power.png, power.pdf"
