#!/usr/bin/env bash
# The bias time series of a network registered window by window, with σ bands for every radar: a
# preset (default network-day: twelve altitude-aided radars, about 8,900 flights and 12 M plots in
# its 24 h) with biases that move — paracuellos1's azimuth follows a daily sinusoid of 0.05°,
# erillas' azimuth drifts as a random walk of 2e-4 °/√s, alcolea's azimuth steps by 0.05° at
# mid-span, valladolid's range steps by 60 m at a third of the span — simulated once, solved by
# `regbench solve --window W` with ml-track (regbench-mpi under mpirun -n 2 when it is built, else
# one process: the same result). --hours H keeps the first H hours of the preset and its traffic's
# density (the flights' count scaled by H h / duration_s), so a shorter run is a part of the same
# day, not the day's flights squeezed. Writes OUT/series.md (the windowed tests per radar),
# OUT/series_azimuth.png and OUT/series_range.png (+ .pdf), OUT/series.csv (per window, radar and
# component: estimate, σ, true b at mid-window) (scripts/plot_drift_series.py), and keeps
# RESULT.json's windowed section and TRUTH.json's b(t) as OUT/series.json.
#
#   bash bench/drift_series.sh [--out DIR] [--preset NAME] [--hours H] [--window W]
#                              (defaults results/drift, network-day, the preset's span, 3600)
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=$root/results/drift
preset=network-day
hours=
window=3600
while (($#)); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --preset) preset=$2; shift 2 ;;
    --hours) hours=$2; shift 2 ;;
    --window) window=$2; shift 2 ;;
    *) echo "bench/drift_series.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
spec_file=$root/scenarios/presets/$preset.json
[ -f "$spec_file" ] || { echo "bench/drift_series.sh: no preset '$preset' ($spec_file)" >&2; exit 2; }
hours=$("$py" - "$spec_file" "$hours" "$scratch/spec.json" <<'PY'
import json, sys
spec = json.load(open(sys.argv[1]))
full = spec["duration_s"]
duration = float(sys.argv[2]) * 3600 if sys.argv[2] else full
if not 0 < duration <= full:
    print(f"bench/drift_series.sh: --hours {sys.argv[2]} outside (0, {full / 3600:g}] h of the preset", file=sys.stderr)
    sys.exit(2)
for group in spec["targets"]:
    group["count"] = max(1, round(group["count"] * duration / full))
spec["name"], spec["duration_s"] = spec["name"] + "-drift", duration
moves = {"paracuellos1": {"azimuth_deg": {"daily": {"amplitude": 0.05, "phase_deg": 0, "period_s": 86400}}},
         "erillas": {"azimuth_deg": {"drift_rate": 2e-4}},
         "alcolea": {"azimuth_deg": {"step": {"size": 0.05, "time_s": duration / 2}}},
         "valladolid": {"range_m": {"step": {"size": 60, "time_s": duration / 3}}}}
for s in spec["sensors"]:
    if s["id"] in moves:
        s["bias_variation"] = moves[s["id"]]
json.dump(spec, open(sys.argv[3], "w"), indent=1)
print(f"{duration / 3600:g}")
PY
)
mkdir -p "$out"
nice -n 10 "$regbench" simulate "$scratch/spec.json" --seed 7 --out "$scratch/data" >/dev/null
solve=(solve --sensors "$scratch/data/SENSORS.json" --plots "$scratch/data/PLOTS.csv" --method ml-track
       --window "$window" --out "$scratch/RESULT.json")
how="one process"
if [ -x "$build/bin/regbench-mpi" ] && command -v mpirun >/dev/null; then
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1 \
    nice -n 10 mpirun -n 2 "$build/bin/regbench-mpi" "${solve[@]}" --threads 1 2>"$scratch/solve.log" ||
    { cat "$scratch/solve.log" >&2; exit 1; }
  how="regbench-mpi under mpirun -n 2, one thread each"
else
  nice -n 10 "$regbench" "${solve[@]}" 2>"$scratch/solve.log" || { cat "$scratch/solve.log" >&2; exit 1; }
fi
"$py" - "$scratch/RESULT.json" "$scratch/data/TRUTH.json" "$out/series.json" <<'PY'
import json, sys
result, truth = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
keep = {"plots": result["plots"], "whole_span": result["methods"][0], "crlb": result["crlb"]["sigma"],
        "windowed": result["windowed"], "seconds": result["seconds"],
        "truth": {"biases_constant": truth["biases_constant"], "bias_variation": truth.get("bias_variation", {})}}
json.dump(keep, open(sys.argv[3], "w"), indent=1)
PY
"$py" "$root/scripts/plot_drift_series.py" "$out" "$preset" "$hours" "$window" "$how" \
  "$(git -C "$root" rev-parse --short HEAD)"
echo "bench/drift_series.sh: wrote $out/series.md, series.csv, series_azimuth.png, series_range.png"
