#!/usr/bin/env bash
# Regenerates every committed results directory from the Release build in build/ (or
# $REGBENCH_BUILD_DIR): results/paper, results/noise-sweep, results/crossing-3d, results/triad-3d
# results/bias-sweep, results/ssr-3d, results/raw-plot-ml and results/real, each with its README, then
# the index results/README.md. results/perf (benchmarks: long, and they need a quiet machine) only
# with --perf, by the commands of results/perf/README.md.
# Usage: scripts/results.sh [--perf | --raw-plot-ml]     (builds first; 2 threads, a few minutes in
# all; --raw-plot-ml: results/raw-plot-ml alone)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${REGBENCH_BUILD_DIR:-$root/build}
cd "$root"
"$root/scripts/build.sh" >/dev/null
regbench="$build/bin/regbench"
py=/usr/bin/python3
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

# Raw-plot ML against the raw-plot bound: asynchronous 2-D, gain + clock offset, two and three 3-D
# radars (200 trials, the preset's methods); ml-track alone over 1,000 trials (the sampling spread
# of the 200-trial figures); `regbench solve --method ml-track` on 100 seeds per check case.
raw_plot_ml() {
  echo "results/raw-plot-ml"
  local presets=(async-5-8 async-4-10 gain-clock crossing-3d triad-3d) p methods
  for p in "${presets[@]}"; do
    methods=()
    case $p in crossing-3d|triad-3d) methods=(--methods ml-track,ceres-ml,gls,ekf-bias,askf,paper-objective-exact) ;; esac
    "$regbench" run "$p" "${methods[@]}" --trials 200 --threads 2 --out "results/raw-plot-ml/$p" --force \
      --no-progress --no-plots
    "$regbench" run "$p" --methods ml-track --trials 1000 --threads 2 --out "results/raw-plot-ml/$p-1000" \
      --force --no-progress --no-plots
    rm -f "results/raw-plot-ml/$p/trace.csv" "results/raw-plot-ml/$p-1000/trace.csv"
  done
  # The acceptance check fails the script at the end (check_failed), after the README that
  # reports it and the other directories have been written.
  "$py" scripts/check_solve_ml_track.py "$regbench" results/raw-plot-ml/solve-check --seeds 100 --threads 2 ||
    check_failed=1
  "$py" scripts/raw_plot_ml_readme.py results/raw-plot-ml "${presets[@]}"
}
check_failed=0
fail_if_check_failed() {
  if ((check_failed)); then
    echo "results.sh: the ml-track solve check failed (results/raw-plot-ml/solve-check.md)" >&2
    exit 1
  fi
}
if [[ "${1:-}" == "--raw-plot-ml" ]]; then  # that directory alone
  raw_plot_ml
  fail_if_check_failed
  exit 0
fi

echo "results/paper"
"$regbench" paper --threads 2 --force

echo "results/noise-sweep"
t0=$(now)
"$regbench" run noise-sweep --threads 2 --out results/noise-sweep --force --no-progress
"$py" scripts/sweep_readme.py results/noise-sweep --wall-s "$(since "$t0")"

# The 3-D comparisons and the bias-level sweep: every registered method.
run_preset() {  # name trials
  local name=$1 trials=$2 t0 cmd
  echo "results/$name"
  cmd="build/bin/regbench run $name --methods all --trials $trials --threads 2 --out results/$name --force"
  t0=$(now)
  "$regbench" run "$name" --methods all --trials "$trials" --threads 2 --out "results/$name" --force \
    --no-progress
  rm -f "results/$name/trace.csv"  # large; the command re-creates it, summary.json has the curves
  "$py" scripts/results_readme.py "results/$name" --preset "$name" --command "$cmd" \
    --wall-s "$(since "$t0")"
}
run_preset crossing-3d 30
run_preset triad-3d 30
run_preset bias-sweep 20
run_preset ssr-3d 30

raw_plot_ml

# Registration on the real recordings (import, every method, held-out validation, CAT063 report).
echo "results/real"
bash "$root/scripts/real_results.sh" "$build" >/dev/null

if [[ "${1:-}" == "--perf" ]]; then
  echo "results/perf"
  for b in objectives alignment methods; do
    "$build/bin/bench_$b" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
      --benchmark_format=json --benchmark_out="results/perf/bench_$b.json" >/dev/null
  done
  "$root/scripts/perf_harness.sh" results/perf
  "$py" scripts/perf_report.py --dir results/perf
fi
# The index of every directory (results/README.md), rebuilt from their READMEs.
"$py" scripts/results_index.py >/dev/null
fail_if_check_failed
echo "done: git status results/ shows what moved"
