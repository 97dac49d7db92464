#!/usr/bin/env bash
# Regenerates results/real/ from the committed recordings and sites:
# imports both recordings, then scripts/real_results.py solves, validates on held-out aircraft,
# writes the CAT063 bias report, describes the long one-radar tracks and draws the figures.
# Usage: scripts/real_results.sh [BUILD_DIR]   (default build/; regbench at BUILD_DIR/bin/regbench)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
regbench=$build/bin/regbench
data=scenarios/data/realdata   # relative, so that IMPORT.json names the files the same everywhere
out=results/real
cd "$root"
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1
[[ -x $regbench ]] || { echo "real_results.sh: $regbench not built" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$regbench" import asterix "$data/068test_rrd3.gps" --sites "$data/sites.json" --out "$tmp/rrd3" 2> "$tmp/rrd3.log" ||
  { cat "$tmp/rrd3.log" >&2; exit 2; }
"$regbench" import asterix "$data/068test_bds30.gps" --sites "$data/sites.json" --out "$tmp/bds30" 2> "$tmp/bds30.log" ||
  { cat "$tmp/bds30.log" >&2; exit 2; }
mkdir -p "$out"
cp "$tmp/rrd3/IMPORT.json" "$out/IMPORT_rrd3.json"
cp "$tmp/bds30/IMPORT.json" "$out/IMPORT_bds30.json"
cp "$tmp/rrd3/SENSORS.json" "$out/SENSORS_rrd3.json"
grep -h "warning" "$tmp/rrd3.log" "$tmp/bds30.log" > "$out/import_warnings.txt" || true
/usr/bin/python3 scripts/real_results.py --regbench "$regbench" --sites "$data/sites.json" \
  --rrd3 "$tmp/rrd3" --bds30 "$tmp/bds30" --out "$out"
