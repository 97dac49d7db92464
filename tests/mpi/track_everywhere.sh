#!/usr/bin/env bash
# `regbench track` gives the same tracking.csv and run.json byte for byte whoever computes the
# trials: the CLI in one process, Python's regbench.track(), and regbench-mpi track under
# `mpirun -n 1` and `-n 2` (trials spread over ranks). A bad option is refused by the one check
# every interface shares (check_tracking_run, tracking_run.hpp), naming the same field: exit status
# 2 on every rank and nothing written, or regbench.InputError in Python.
#   track_everywhere.sh BIN_DIR PYTHON_DIR [MPIEXEC]
set -euo pipefail
bin=$1
pydir=$2
mpiexec=${3:-}
source "$(dirname "$0")/two_radars.sh"
# 1000 s in four 250 s windows, B's azimuth walking; a batch method and a filter told the walk.
two_radars_spec track 1000 '{"azimuth_deg": {"drift_rate": 1e-3}}' \
  '{"seed": 3, "methods": ["gls", {"name": "askf", "options": {"walk_azimuth_deg": 1e-3, "walk_sensors": "B"},
                                   "label": "askf-walk-B"}]}' >"$work/spec.json"
args=("$work/spec.json" --window 250 --trials 3 --max-evaluations 2000)
"$bin/regbench" track "${args[@]}" --out "$work/cli" 2>/dev/null
same() {  # DIR WHAT: DIR's files equal the CLI's
  for f in tracking.csv run.json; do
    cmp -s "$work/cli/$f" "$1/$f" ||
      { echo "$2: $f differs from the CLI's:" >&2; diff "$work/cli/$f" "$1/$f" | head -5 >&2; exit 1; }
  done
}
[ "$(wc -l <"$work/cli/tracking.csv")" -eq $((1 + 3 * 4 * 2 * 2)) ] ||
  { echo "tracking.csv: expected a header and 48 rows (3 trials x 4 windows x 2 methods x 2 modes)" >&2; exit 1; }
# Python: the same file; the run dict is run.json. The scenario given as a path, so that run.json's
# scenario_source is the CLI's.
PYTHONPATH=$pydir /usr/bin/python3 - "$work" <<'PY'
import json, os, sys
import regbench
work = sys.argv[1]
frame, info = regbench.track(os.path.join(work, "spec.json"), window=250, trials=3, max_evaluations=2000,
                             out=os.path.join(work, "py"))
assert len(frame) == 48, len(frame)
assert info == json.load(open(os.path.join(work, "cli", "run.json")))
bad = [({"window": 0}, "window"), ({"window": 250, "trials": 0}, "trials"),
       ({"window": 250, "methods": ["gls", "gls"]}, "methods"), ({"window": 250, "max_plots": 10}, "max-plots"),
       ({"window": 250, "max_evaluations": 0}, "max_evaluations")]
for kwargs, field in bad:
    target = os.path.join(work, "py-bad")
    try:
        regbench.track(os.path.join(work, "spec.json"), out=target, **kwargs)
    except regbench.InputError as e:
        assert field in str(e), (kwargs, str(e))  # the field, or (max-plots) the limit's name
        assert not os.path.exists(target), f"{kwargs}: {target} left behind"
    else:
        raise AssertionError(f"{kwargs}: not refused")
PY
same "$work/py" "regbench.track()"
# A bad option: exit status 2 naming the field, nothing written (the CLI's own parse or the shared
# check: two methods of one id and a size beyond --max-plots reach only the latter).
refused() {  # WHAT FIELD COMMAND...
  local what=$1 field=$2
  shift 2
  set +e
  message=$("$@" 2>&1)
  status=$?
  set -e
  [ "$status" -eq 2 ] && [[ $message == *"$field"* ]] ||
    { echo "$what gave status $status, expected 2 naming $field: $message" >&2; exit 1; }
  [ ! -e "$work/bad" ] || { echo "$what left $work/bad behind" >&2; exit 1; }
}
for run in "$bin/regbench" ${mpiexec:+"$mpiexec -n 2 $bin/regbench-mpi"}; do
  read -r -a cmd <<<"$run"
  refused "${cmd[*]} track --window 0" window timeout 120 "${cmd[@]}" track "$work/spec.json" --window 0 --out "$work/bad"
  refused "${cmd[*]} track --methods gls,gls" methods \
    timeout 120 "${cmd[@]}" track "$work/spec.json" --window 250 --methods gls,gls --out "$work/bad"
  refused "${cmd[*]} track --max-plots 10" max-plots \
    timeout 120 "${cmd[@]}" track "$work/spec.json" --window 250 --max-plots 10 --out "$work/bad"
done
if [ -n "$mpiexec" ]; then
  for n in 1 2; do
    timeout 300 "$mpiexec" -n "$n" "$bin/regbench-mpi" track "${args[@]}" --out "$work/mpi$n" 2>/dev/null
    same "$work/mpi$n" "regbench-mpi track under mpirun -n $n"
  done
fi
echo "track: CLI = Python${mpiexec:+ = mpirun -n 1 = -n 2}; bad options refused alike"
