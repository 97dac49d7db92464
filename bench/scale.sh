#!/usr/bin/env bash
# The whole `regbench solve` at network size: the network-hour preset (twelve altitude-aided radars
# on WGS-84 sites, flights that climb, cruise, turn and descend) simulated over spans from a minute
# to hours, each size registered by every method named, each solve its own process under GNU time
# (wall and CPU seconds, peak RSS), its errors divided by its own σ (scripts/error_over_sigma.py).
# Writes OUT/scale.csv (one row per size and method) and, with /usr/bin/python3, OUT/scale.png.
#
#   bash bench/scale.sh [--out DIR] [--methods M1,M2] [--durations S1,S2,...] [--threads T]
#                       [--preset NAME] [--append]
#
# Defaults: results/scale, ml-track and ceres-ml, 60,300,900,3600 s (about 15 k to 0.5 M plots),
# every core, the network-hour preset (its 800 flights over every span). A day is
# `--preset network-day --durations 86400 --methods ml-track --append` (12 M plots; simulating it
# takes minutes and a few GB). --append adds the rows to OUT/scale.csv instead of replacing it.
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=$root/results/scale
methods=ml-track,ceres-ml
durations=60,300,900,3600
threads=$(nproc)
preset=network-hour
append=0
while (($#)); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --methods) methods=$2; shift 2 ;;
    --durations) durations=$2; shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    --preset) preset=$2; shift 2 ;;
    --append) append=1; shift ;;
    *) echo "bench/scale.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
csv=$scratch/scale.csv
echo "preset,duration_s,plots,method,termination,wall_s,cpu_s,peak_kb,method_s,max_abs_error_over_sigma,sigma_kind" >"$csv"

for d in ${durations//,/ }; do
  spec=$scratch/network-$d.json
  "$py" - "$root/scenarios/presets/$preset.json" "$d" "$spec" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
s["duration_s"] = float(sys.argv[2])
s["name"] = "network-" + sys.argv[2]
json.dump(s, open(sys.argv[3], "w"))
PY
  data=$scratch/data-$d
  "$regbench" simulate "$spec" --out "$data" --max-plots 1e9 >/dev/null
  plots=$(($(wc -l <"$data/PLOTS.csv") - 1))
  for m in ${methods//,/ }; do
    result=$scratch/result-$d-$m.json
    /usr/bin/time -f "%e %U %S %M" -o "$scratch/time" "$regbench" solve --sensors "$data/SENSORS.json" \
      --plots "$data/PLOTS.csv" --method "$m" --threads "$threads" --out "$result" >/dev/null 2>"$scratch/err" || true
    # GNU time puts "Command exited with non-zero status N" before its figures when the solve fails.
    read -r wall user sys peak < <(tail -n 1 "$scratch/time")
    cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }')
    if [ -s "$result" ]; then
      "$py" - "$result" "$data/TRUTH.json" "$m" "$root/scripts" >"$scratch/fig" <<'PY'
import json, sys
sys.path.insert(0, sys.argv[4])
from compare_truth import component_rows  # one comparison with the truth
res, truth, name = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))["biases"], sys.argv[3]
m = next(x for x in res["methods"] if x["method"] == name)
if not m.get("ok"):
    print(f"{m['termination']},nan,,")
    sys.exit()
own = "sigma" in m
rows = component_rows(m, truth, res.get("crlb", {}).get("sigma"))
worst = max((abs(err / (s_own if own else s_bound)) for _, _, err, s_own, s_bound in rows
             if (s_own if own else s_bound)), default=0.0)
print(f"{m['termination']},{m.get('seconds', float('nan')):.3f},{worst:.3f},{'own' if own else 'bound'}")
PY
      IFS=, read -r term msec worst kind <"$scratch/fig"
    else
      term="error: $(head -c 120 "$scratch/err" | tr ',\n' ';  ')"; msec=nan; worst=nan; kind=
    fi
    echo "$preset,$d,$plots,$m,$term,$wall,$cpu,$peak,$msec,$worst,$kind" >>"$csv"
    echo "scale: $d s, $plots plots, $m: $term, ${wall} s wall, ${cpu} s CPU, ${peak} kB, max |error/sigma| $worst" >&2
  done
  rm -rf "$data"
done
if ((append)) && [ -s "$out/scale.csv" ]; then tail -n +2 "$csv" >>"$out/scale.csv"; else cp "$csv" "$out/scale.csv"; fi
"$py" "$root/scripts/scale_report.py" "$out" || echo "bench/scale.sh: no figure (scripts/scale_report.py failed)" >&2
