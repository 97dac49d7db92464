#!/usr/bin/env bash
# The speed and memory of `regbench import asterix` on network-size recordings: each preset
# simulated once as an ASTERIX recording (kept in DATA, so that a day is simulated only once), then
# imported RUNS times, each import its own process under GNU time (wall seconds, peak RSS). Writes
# OUT (a Markdown table: file, MB, plots, median wall seconds, MB/s, the median CPU seconds (user
# + system, which other work on the machine changes less than the wall time), peak MB, bytes per
# plot) and the load average before and after, and checks
# that the files written with one thread and with two are the same bytes. With --baseline BIN the
# same imports by another build of regbench, and whether it wrote the same bytes.
#
#   bash bench/import_speed.sh [--data DIR] [--presets network-hour,network-day] [--runs 5,1]
#                              [--baseline BIN] [--out results/scale/import.md]
#
# --runs gives each preset's number of imports (the last number for the rest). A network-day
# recording is 312 MB; simulating it takes minutes and its import a few GB.
set -euo pipefail
source "$(dirname "$0")/common.sh"
data=
presets=network-hour,network-day
runs=5,1
baseline=
out=$root/results/scale/import.md
while (($#)); do
  case $1 in
    --data) data=$2; shift 2 ;;
    --presets) presets=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    --baseline) baseline=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "bench/import_speed.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[[ -n $data ]] || data=$scratch/data
mkdir -p "$data" "$(dirname "$out")"
IFS=, read -r -a run_counts <<<"$runs"

# median of the numbers on standard input
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

# import BIN FILE SITES DIR THREADS: one import under GNU time; prints "wall user sys peak_kb"
import_once() {
  local bin=$1 file=$2 sites=$3 dir=$4 threads=$5 extra=()
  rm -rf "$dir" && mkdir -p "$dir"
  [[ -n $threads ]] && extra=(--threads "$threads")
  /usr/bin/time -f "%e %U %S %M" -o "$scratch/time" "$bin" import asterix "$file" --sites "$sites" --out "$dir" \
    "${extra[@]}" >/dev/null 2>"$scratch/err" || { cat "$scratch/err" >&2; exit 1; }
  cat "$scratch/time"
}

# row LABEL NAME BIN FILE SITES RUNS THREADS: RUNS imports, the median wall time and the largest peak
row() {
  local label=$1 name=$2 bin=$3 file=$4 sites=$5 n=$6 threads=$7 walls=() cpus=() peak=0
  for ((k = 0; k < n; k++)); do
    read -r wall user sys kb < <(import_once "$bin" "$file" "$sites" "$scratch/out-$label" "$threads")
    [[ -n ${kb:-} ]] || { echo "bench/import_speed.sh: $label: the import failed" >&2; exit 1; }
    walls+=("$wall")
    cpus+=("$(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')")
    ((kb > peak)) && peak=$kb
  done
  local s cpu mb plots
  s=$(printf '%s\n' "${walls[@]}" | median)
  cpu=$(printf '%s\n' "${cpus[@]}" | median)
  mb=$(awk -v b="$(stat -L -c %s "$file")" 'BEGIN { printf "%.1f", b / 1e6 }')
  plots=$(($(wc -l <"$scratch/out-$label/PLOTS.csv") - 1))
  awk -v f="$(basename "$file")" -v l="$name" -v mb="$mb" -v p="$plots" -v s="$s" -v c="$cpu" -v kb="$peak" \
    -v n="$n" 'BEGIN { printf "| %s | %s | %.1f | %d | %d | %.2f | %.1f | %.2f | %.0f | %.0f |\n", f, l, mb, p, n, s, mb / s, c,
                       kb / 1024, kb * 1024 / p }' \
    >>"$scratch/rows"
}

same() { cmp -s "$1/PLOTS.csv" "$2/PLOTS.csv" && cmp -s "$1/SENSORS.json" "$2/SENSORS.json" &&
  cmp -s "$1/IMPORT.json" "$2/IMPORT.json" && echo yes || echo NO; }

: >"$scratch/rows"
: >"$scratch/checks"
load_before=$(cut -d' ' -f1-3 /proc/loadavg)
i=0
for p in ${presets//,/ }; do
  n=${run_counts[$i]:-${run_counts[-1]}}
  i=$((i + 1))
  file=$data/$p.ast
  if [[ ! -s $file || ! -s $data/$p/SITES.json ]]; then
    "$regbench" simulate "$p" --out "$data/$p" --force --asterix "$file" --max-plots 1e9 >/dev/null 2>&1
  fi
  row "$p-2" "this, --threads 2" "$regbench" "$file" "$data/$p/SITES.json" "$n" 2
  import_once "$regbench" "$file" "$data/$p/SITES.json" "$scratch/out-$p-1" 1 >/dev/null
  echo "- $p: one thread and two wrote the same bytes: $(same "$scratch/out-$p-1" "$scratch/out-$p-2")" >>"$scratch/checks"
  rm -rf "$scratch/out-$p-1"
  if [[ -n $baseline ]]; then
    row "$p-baseline" "baseline" "$baseline" "$file" "$data/$p/SITES.json" "$n" ""
    echo "- $p: the baseline wrote the same bytes: $(same "$scratch/out-$p-baseline" "$scratch/out-$p-2")" >>"$scratch/checks"
    rm -rf "$scratch/out-$p-baseline"
  fi
  rm -rf "$scratch/out-$p-2"
done

{
  echo "# ASTERIX import: speed and memory"
  echo
  echo "Written by \`bash bench/import_speed.sh\` ($(date -u +%Y-%m-%d), $(nproc) cores, load average" \
    "$load_before when it started, $(cut -d' ' -f1-3 /proc/loadavg) when it ended; $(scheduling_note)). Each import is its own process" \
    "(\`regbench import asterix FILE --sites SITES.json --out DIR\`, writing SENSORS.json, PLOTS.csv" \
    "and IMPORT.json), timed by GNU time; wall and CPU seconds are medians of the runs, peak the largest RSS." \
    "$([[ -n $baseline ]] && echo "The baseline is the build given as --baseline ($baseline).")"
  echo
  echo "| file | build | MB | plots | runs | wall s | MB/s | CPU s | peak MB | peak bytes/plot |"
  echo "|---|---|---|---|---|---|---|---|---|---|"
  cat "$scratch/rows"
  echo
  cat "$scratch/checks"
} >"$out"
cat "$out"
