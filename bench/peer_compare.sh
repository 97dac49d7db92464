#!/usr/bin/env bash
# The whole `regbench solve --method ml-track` beside the scipy raw-plot ML a researcher would write
# instead (bench/peer_scipy_ml.py), timed side by side in one run on the same data: the straight
# flat-frame network of bench/scenarios/straight-network.json (eight radars, 200 constant-velocity
# flights over an hour). Each is its own process under GNU time; the answers are compared
# component by component. Writes OUT/peer.csv and OUT/peer.md.
#
#   bash bench/peer_compare.sh [--out DIR] [--repeats N]      (defaults: results/scale, 3)
set -euo pipefail
source "$(dirname "$0")/common.sh"
out=$root/results/scale
repeats=3
while (($#)); do
  case $1 in
    --out) out=$2; shift 2 ;;
    --repeats) repeats=$2; shift 2 ;;
    *) echo "bench/peer_compare.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"
"$regbench" simulate "$root/bench/scenarios/straight-network.json" --out "$scratch/data" >/dev/null
plots=$(($(wc -l <"$scratch/data/PLOTS.csv") - 1))
echo "run,tool,wall_s,cpu_s,peak_kb" >"$scratch/peer.csv"
for r in $(seq 1 "$repeats"); do
  /usr/bin/time -f "%e %U %S %M" -o "$scratch/t" "$regbench" solve --sensors "$scratch/data/SENSORS.json" \
    --plots "$scratch/data/PLOTS.csv" --method ml-track --out "$scratch/regbench.json" 2>/dev/null
  read -r w u s m <"$scratch/t"
  echo "$r,regbench,$w,$(awk -v u="$u" -v s="$s" 'BEGIN { print u + s }'),$m" >>"$scratch/peer.csv"
  /usr/bin/time -f "%e %U %S %M" -o "$scratch/t" "$py" "$root/bench/peer_scipy_ml.py" \
    "$scratch/data/SENSORS.json" "$scratch/data/PLOTS.csv" "$scratch/peer.json"
  read -r w u s m <"$scratch/t"
  echo "$r,scipy,$w,$(awk -v u="$u" -v s="$s" 'BEGIN { print u + s }'),$m" >>"$scratch/peer.csv"
done
cp "$scratch/peer.csv" "$out/peer.csv"
"$py" - "$scratch/peer.csv" "$scratch/regbench.json" "$scratch/peer.json" "$scratch/data/TRUTH.json" "$plots" "$(scheduling_note)" \
  >"$out/peer.md" <<'PY'
import json, sys
import pandas as pd
t = pd.read_csv(sys.argv[1])
ours = next(m for m in json.load(open(sys.argv[2]))["methods"] if m["method"] == "ml-track")
peer, truth, plots = json.load(open(sys.argv[3])), json.load(open(sys.argv[4]))["biases"], int(sys.argv[5])
med = t.groupby("tool")[["wall_s", "cpu_s", "peak_kb"]].median()
print(f"# regbench solve against a scipy sparse raw-plot ML\n")
print(f"Data: `bench/scenarios/straight-network.json`, {plots:,} plots (eight radars, 200 straight flights, "
      f"one hour, flat frame). Each tool is a separate process (reading the files included); medians of "
      f"{t['run'].nunique()} runs in one session (`bash bench/peer_compare.sh`; {sys.argv[6]}).\n")
print("| tool | wall (s) | CPU (s) | peak (MB) |\n|---|---:|---:|---:|")
for tool in ["regbench", "scipy"]:
    r = med.loc[tool]
    print(f"| {'regbench solve --method ml-track' if tool == 'regbench' else 'bench/peer_scipy_ml.py'} | "
          f"{r['wall_s']:.2f} | {r['cpu_s']:.2f} | {r['peak_kb'] / 1024:.0f} |")
print(f"\nRatio scipy / regbench: wall {med.loc['scipy', 'wall_s'] / med.loc['regbench', 'wall_s']:.2f}×, "
      f"CPU {med.loc['scipy', 'cpu_s'] / med.loc['regbench', 'cpu_s']:.2f}×.\n")
worst, where = 0.0, ""
for s, comps in peer["biases"].items():
    for c, v in comps.items():
        sig = ours["sigma"][s][c]
        d = abs(v - ours["biases"][s][c]) / sig
        if d > worst:
            worst, where = d, f"{s}.{c}"
print(f"Same answer: the largest difference between the two estimates is {worst:.2e} of ml-track's σ "
      f"({where}); scipy ended with status {peer['status']} ({peer['message']}).")
PY
cat "$out/peer.md"
