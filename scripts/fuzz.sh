#!/usr/bin/env bash
# Fuzzes every target of tests/fuzz (fuzz_*.cpp) with libFuzzer for a bounded time each:
#   scripts/fuzz.sh [--seconds S] [--jobs J] [TARGET...]      (default: 60 s, every target)
# Builds with clang++ and -fsanitize=fuzzer,address,undefined (REGBENCH_FUZZ=ON,
# REGBENCH_SANITIZE=address;undefined) into build-fuzz/ (or $REGBENCH_FUZZ_DIR), without
# -march=native (REGBENCH_NATIVE=OFF: the fuzz build allocates as Debian's libceres.a does, see the
# Eigen comment in CMakeLists.txt). Each target starts from tests/fuzz/corpus/<name>/ and its saved
# findings tests/fuzz/regressions/<name>/; its working corpus grows in build-fuzz/corpus/<name>/.
# A finding (crash, sanitizer report, timeout of 10 s, out of memory) is copied to
# tests/fuzz/regressions/<name>/ — commit it with the fix, and the normal test suite replays it
# (ctest -R fuzz_replay). Prints per target: seconds run, executions, findings. Exit 1 on a finding.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${REGBENCH_FUZZ_DIR:-$root/build-fuzz}
seconds=60
jobs=1
targets=()
while (($#)); do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    -h|--help) sed -n 2,12p "$0"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done
"$root/scripts/setup.sh" --fuzz
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
  -DREGBENCH_FUZZ=ON -DREGBENCH_SANITIZE="address;undefined" -DREGBENCH_NATIVE=OFF \
  -DREGBENCH_BUILD_TESTS=OFF -DREGBENCH_BUILD_BENCH=OFF >/dev/null
if ((${#targets[@]} == 0)); then
  for src in "$root"/tests/fuzz/fuzz_*.cpp; do targets+=("$(basename "$src" .cpp)"); done
fi
targets=("${targets[@]/#fuzz_/}")
cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
found=0
printf '%-14s %8s %12s %9s\n' target seconds executions findings
for name in "${targets[@]}"; do
  work=$build/corpus/$name artifacts=$build/findings/$name
  regressions=$root/tests/fuzz/regressions/$name
  mkdir -p "$work" "$artifacts" "$regressions"
  log=$build/fuzz_$name.log
  start=$(date +%s)
  set +e
  parallel=()
  ((jobs <= 1)) || parallel=(-jobs="$jobs" -workers="$jobs")
  rm -f "$build"/fuzz-*.log
  (cd "$build" && "$build/bin/fuzz_$name" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    "${parallel[@]}" -artifact_prefix="$artifacts/" -print_final_stats=1 \
    "$work" "$root/tests/fuzz/corpus/$name" "$regressions") >"$log" 2>&1
  set -e
  ran=$(($(date +%s) - start))
  execs=$({ cat "$log"; cat "$build"/fuzz-*.log 2>/dev/null || true; } |
    awk '/stat::number_of_executed_units/ {s += $2} END {print s + 0}')
  n=0
  for f in "$artifacts"/*; do
    [ -f "$f" ] || continue
    cp "$f" "$regressions/"
    rm "$f"
    n=$((n + 1))
  done
  ((n == 0)) || found=1
  printf '%-14s %8d %12d %9d\n' "$name" "$ran" "$execs" "$n"
done
((found == 0)) || echo "findings copied to tests/fuzz/regressions/<target>/ (logs: $build/fuzz_*.log)" >&2
exit $found
