#!/usr/bin/env bash
# Sequential and windowed estimators of a drifting bias judged against the posterior Cramér–Rao
# bound of a random walk (docs/bounds.md §7), per time: `regbench track` on the scenario of
# bench/drift_power.sh (two radars 100 km apart, four slow targets, 4000 s in eight 500 s windows)
# with B's azimuth bias drifting as a random walk of q = 1e-3 °/√s (its spread over the 4000 s:
# q √4000 ≈ 0.063°), N trials. Methods: ml-track (a batch method: per window, and on all plots so
# far as a growing window that takes the bias as constant); ekf-bias and askf told the walk of B's
# azimuth (walk_azimuth_deg = q, walk_sensors = B: the model of the truth); askf told a walk of q
# on both radars' azimuths (it does not know which radar drifts); askf with constant biases. Writes OUT/tracking.md, OUT/tracking.png and .pdf
# (scripts/plot_drift_tracking.py) and keeps there run.json (as tracking.run.json) and the per-time
# figures behind them (tracking_by_time.csv); the per-trial tracking.csv (megabytes) stays in the
# scratch directory, removed at the end: the same command regenerates it.
#
#   bash bench/drift_tracking.sh [--out DIR] [--trials N]   (default results/drift, 100)
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=$root/results/drift
trials=100
out_and_trials drift_tracking.sh "$@"

"$py" - "$scratch/drift.json" <<'PY'
import json, sys
q = 1e-3
rng = {"plus_minus": [100, 400]}
walk_b = {"walk_azimuth_deg": q, "walk_sensors": "B"}
walk_all = {"walk_azimuth_deg": q}
spec = {"name": "drift-tracking", "dimension": 2, "duration_s": 4000,
        "sensors": [{"id": "A", "site": [0, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
                     "bias": {"range_m": rng, "azimuth_deg": {"plus_minus": [0.1, 1.0]}}, "scan_period_s": 10},
                    {"id": "B", "site": [100000, 0, 0], "sigma": {"range_m": 50, "azimuth_deg": 0.1},
                     "bias": {"range_m": rng, "azimuth_deg": {"plus_minus": [0.1, 0.9]}},
                     "scan_period_s": 10, "scan_phase_s": [0, 10],
                     "bias_variation": {"azimuth_deg": {"drift_rate": q}}}],
        "targets": [{"count": 4, "motion": "constant_velocity",
                     "start": {"x_m": [30000, 70000], "y_m": [-90000, -60000]},
                     "heading_deg": [-8, 8], "speed_mps": 40}],
        "run": {"seed": 31, "methods": ["ml-track",
                                        {"name": "ekf-bias", "options": walk_b, "label": "ekf-bias-walk-B"},
                                        {"name": "askf", "options": walk_b, "label": "askf-walk-B"},
                                        {"name": "askf", "options": walk_all, "label": "askf-walk-all"},
                                        {"name": "askf", "label": "askf-constant"}]}}
json.dump(spec, open(sys.argv[1], "w"), indent=1)
PY
nice -n 10 "$regbench" track "$scratch/drift.json" --window 500 --trials "$trials" --out "$scratch/run" --force
mkdir -p "$out"
cp "$scratch/run/run.json" "$out/tracking.run.json"
commit=$(git -C "$root" rev-parse --short HEAD)
"$py" "$root/scripts/plot_drift_tracking.py" "$out" "bash bench/drift_tracking.sh --trials $trials" "$commit" \
  "$scratch/run/tracking.csv"
echo "bench/drift_tracking.sh: wrote $out/tracking.md, tracking.png, tracking.pdf"
