#!/usr/bin/env bash
# A windowed solve gives the same RESULT.json (timing aside) whoever solves the windows: one
# process; regbench-mpi under `mpirun -n 1` and `-n 2`; the Slurm job array's tasks
# (scripts/slurm/windows.sbatch, run here with the array's environment by hand) and their merge
# (windows_merge.sbatch), with the parts given in any order. A bad window is exit 2 on every rank.
#   windowed_solve_everywhere.sh SOURCE_DIR BIN_DIR [MPIEXEC]
set -euo pipefail
src=$1
bin=$2
mpiexec=${3:-}
source "$(dirname "$0")/two_radars.sh"
# The scenario of tests/test_windowed.cpp with a 0.3 deg step of B's azimuth at 1700 s.
two_radars_spec windows 4000 '{"azimuth_deg": {"step": {"size": 0.3, "time_s": 1700}}}' >"$work/spec.json"
"$bin/regbench" simulate "$work/spec.json" --out "$work/data" >/dev/null 2>&1
data=(--sensors "$work/data/SENSORS.json" --plots "$work/data/PLOTS.csv")
solve=(--method ml-track --method gls --window 500 --overlap 100)
"$bin/regbench" solve "${data[@]}" "${solve[@]}" --threads 1 --out "$work/local.json" 2>/dev/null
# The text of a RESULT.json without its timing fields ("seconds" everywhere).
untimed() {
  /usr/bin/python3 -c '
import json, sys
def strip(x):
    if isinstance(x, dict): return {k: strip(v) for k, v in x.items() if k != "seconds"}
    if isinstance(x, list): return [strip(v) for v in x]
    return x
print(json.dumps(strip(json.load(open(sys.argv[1]))), indent=1, sort_keys=True))' "$1"
}
same() {
  cmp -s <(untimed "$work/local.json") <(untimed "$1") ||
    { echo "$2 differs from the one-process windowed solve:" >&2; diff <(untimed "$work/local.json") <(untimed "$1") | head -20 >&2; exit 1; }
}
# The job array of four tasks (more blocks than some windows: 11 windows in 4 blocks), then the merge;
# its indices start at 3 and step by 2 (--array=3-9:2), so a task's block is its position.
for k in 3 5 7 9; do
  SLURM_ARRAY_TASK_ID=$k SLURM_ARRAY_TASK_COUNT=4 SLURM_ARRAY_TASK_MIN=3 SLURM_ARRAY_TASK_STEP=2 SLURM_CPUS_PER_TASK=1 \
    REGBENCH=$bin/regbench \
    bash "$src/scripts/slurm/windows.sbatch" "$work/data/SENSORS.json" "$work/data/PLOTS.csv" "$work/array" \
    "${solve[@]}" 2>/dev/null
done
REGBENCH=$bin/regbench bash "$src/scripts/slurm/windows_merge.sbatch" "$work/data/SENSORS.json" \
  "$work/data/PLOTS.csv" "$work/array" "${solve[@]}" 2>/dev/null
same "$work/array/RESULT.json" "the Slurm array's merge"
"$bin/regbench" solve "${data[@]}" "${solve[@]}" --out "$work/reversed.json" \
  --window-part "$work/array/part-4-of-4.json" --window-part "$work/array/part-2-of-4.json" \
  --window-part "$work/array/part-3-of-4.json" --window-part "$work/array/part-1-of-4.json" 2>/dev/null
same "$work/reversed.json" "the merge of the parts in reverse order"
# A part of another solve (another window) is refused, naming the field; nothing is written.
"$bin/regbench" solve "${data[@]}" --method ml-track --method gls --window 400 --overlap 100 --window-shard 1/1 --threads 1 \
  --out "$work/other.json" 2>/dev/null
set +e
message=$("$bin/regbench" solve "${data[@]}" "${solve[@]}" --window-part "$work/other.json" --out "$work/bad.json" 2>&1)
status=$?
set -e
[ "$status" -eq 2 ] && [[ $message == *"window_part.request.window_s"* ]] ||
  { echo "a part of another window gave status $status: $message" >&2; exit 1; }
[ ! -e "$work/bad.json" ] || { echo "a refused merge left bad.json behind" >&2; exit 1; }
if [ -n "$mpiexec" ]; then
  for n in 1 2; do
    timeout 300 "$mpiexec" -n "$n" "$bin/regbench-mpi" solve "${data[@]}" "${solve[@]}" --out "$work/mpi$n.json" 2>/dev/null
    same "$work/mpi$n.json" "regbench-mpi solve under mpirun -n $n"
  done
  set +e
  timeout 120 "$mpiexec" -n 2 "$bin/regbench-mpi" solve "${data[@]}" --method gls --window 500 --overlap 600 \
    --out "$work/bad.json" >/dev/null 2>&1
  status=$?
  set -e
  [ "$status" -eq 2 ] || { echo "regbench-mpi solve with a bad overlap gave exit status $status, expected 2" >&2; exit 1; }
  [ ! -e "$work/bad.json" ] || { echo "a refused MPI solve left bad.json behind" >&2; exit 1; }
  # Windows beyond the work limit (350,000 windows of 500 s stepping by 10 ms): refused on rank 0
  # before any window is handed out, naming the command line's option; none solved for minutes.
  set +e
  message=$(timeout 120 "$mpiexec" -n 2 "$bin/regbench-mpi" solve "${data[@]}" --method gls --window 500 \
    --overlap 499.99 --out "$work/bad.json" 2>&1 >/dev/null)
  status=$?
  set -e
  [ "$status" -eq 2 ] && [[ $message == *"field '--window'"* ]] && [[ $message == *"--window-shard K/N"* ]] ||
    { echo "regbench-mpi solve beyond the windows' work limit gave status $status: $message" >&2; exit 1; }
  [ ! -e "$work/bad.json" ] || { echo "a refused MPI solve left bad.json behind" >&2; exit 1; }
  # An ASTERIX recording (of a 3-D WGS-84 preset: a flat scenario has none) read by every rank:
  # the import's summary is said once (rank 0), not per rank.
  "$bin/regbench" simulate ssr-3d --asterix "$work/rec.ast" --out "$work/ast" >/dev/null 2>&1
  timeout 300 "$mpiexec" -n 2 "$bin/regbench-mpi" solve --asterix "$work/rec.ast" --sites "$work/ast/SITES.json" \
    --method gls --window 300 --out "$work/ast.json" 2>"$work/ast.err" >/dev/null
  said=$(grep -c 'CAT048' "$work/ast.err" || true)
  [ "$said" -eq 1 ] || { echo "regbench-mpi solve --asterix under -n 2 printed the import summary $said times:" >&2; cat "$work/ast.err" >&2; exit 1; }
  # One sensor (A alone): a degenerate problem, not an error. Every rank ends; the RESULT.json is
  # the one-process one (nothing estimated, no method ok) with the same exit status, 1.
  /usr/bin/python3 -c '
import json, sys
s = json.load(open(sys.argv[1])); s["sensors"] = s["sensors"][:1]
json.dump(s, open(sys.argv[2], "w"))' "$work/data/SENSORS.json" "$work/one.json"
  awk -F, 'NR == 1 || $1 == "A"' "$work/data/PLOTS.csv" >"$work/one.csv"
  one=(--sensors "$work/one.json" --plots "$work/one.csv" "${solve[@]}")
  set +e
  "$bin/regbench" solve "${one[@]}" --threads 1 --out "$work/local.json" 2>/dev/null
  local_status=$?
  timeout 120 "$mpiexec" -n 2 "$bin/regbench-mpi" solve "${one[@]}" --out "$work/mpi-one.json" >/dev/null 2>&1
  status=$?
  set -e
  [ "$local_status" -eq 1 ] && [ "$status" -eq 1 ] ||
    { echo "one sensor: exit status $local_status (one process), $status (regbench-mpi), expected 1" >&2; exit 1; }
  same "$work/mpi-one.json" "regbench-mpi solve of one sensor"
fi
echo "windowed solve: one process = Slurm array + merge = parts in any order${mpiexec:+ = mpirun -n 1 = -n 2}"
