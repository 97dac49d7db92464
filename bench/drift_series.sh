#!/usr/bin/env bash
# The bias time series of a network registered window by window, with σ bands for every radar:
# network-hour (twelve altitude-aided radars, about 0.5 M plots in its hour; --hours H scales the
# preset's duration_s to H hours and keeps its 800 flights, spread over the longer span: about
# 0.7 M plots in 2 h, 1.1 M in 24 h — not network-day's traffic) with biases that move — alcolea's
# azimuth steps by 0.05° at mid-span, erillas' azimuth drifts as a random walk of 2e-4 °/√s,
# valladolid's range steps by 60 m at a third of the span — solved by `regbench solve --window W`
# with ml-track (regbench-mpi under mpirun -n 2 when it is built, else one process: the same
# result). Writes OUT/series.md (the windowed tests per radar), OUT/series_azimuth.png and
# OUT/series_range.png (+ .pdf) (scripts/plot_drift_series.py), and keeps RESULT.json's windowed
# section and TRUTH.json's b(t) as OUT/series.json.
#
#   bash bench/drift_series.sh [--out DIR] [--hours H] [--window W]   (default results/drift, 1, 600)
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=$root/results/drift
hours=1
window=600
while (($#)); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --hours) hours=$2; shift 2 ;;
    --window) window=$2; shift 2 ;;
    *) echo "bench/drift_series.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
"$py" - "$root/scenarios/presets/network-hour.json" "$hours" "$scratch/spec.json" <<'PY'
import json, sys
spec = json.load(open(sys.argv[1]))
duration = spec["duration_s"] * float(sys.argv[2])
spec["name"], spec["duration_s"] = "network-drift", duration
moves = {"alcolea": {"azimuth_deg": {"step": {"size": 0.05, "time_s": duration / 2}}},
         "erillas": {"azimuth_deg": {"drift_rate": 2e-4}},
         "valladolid": {"range_m": {"step": {"size": 60, "time_s": duration / 3}}}}
for s in spec["sensors"]:
    if s["id"] in moves:
        s["bias_variation"] = moves[s["id"]]
json.dump(spec, open(sys.argv[3], "w"), indent=1)
PY
nice -n 10 "$regbench" simulate "$scratch/spec.json" --seed 7 --out "$scratch/data" >/dev/null 2>&1
solve=(solve --sensors "$scratch/data/SENSORS.json" --plots "$scratch/data/PLOTS.csv" --method ml-track
       --window "$window" --out "$scratch/RESULT.json")
how="one process"
if [ -x "$build/bin/regbench-mpi" ] && command -v mpirun >/dev/null; then
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 \
    nice -n 10 mpirun -n 2 "$build/bin/regbench-mpi" "${solve[@]}" --threads 1 2>/dev/null
  how="regbench-mpi under mpirun -n 2, one thread each"
else
  nice -n 10 "$regbench" "${solve[@]}" 2>/dev/null
fi
"$py" - "$scratch/RESULT.json" "$scratch/data/TRUTH.json" "$out/series.json" <<'PY'
import json, sys
result, truth = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
keep = {"plots": result["plots"], "whole_span": result["methods"][0], "crlb": result["crlb"]["sigma"],
        "windowed": result["windowed"], "seconds": result["seconds"],
        "truth": {"biases_constant": truth["biases_constant"], "bias_variation": truth.get("bias_variation", {})}}
json.dump(keep, open(sys.argv[3], "w"), indent=1)
PY
"$py" "$root/scripts/plot_drift_series.py" "$out" "$hours" "$window" "$how" "$(git -C "$root" rev-parse --short HEAD)"
echo "bench/drift_series.sh: wrote $out/series.md, series_azimuth.png, series_range.png"
