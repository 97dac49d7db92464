#!/usr/bin/env bash
# Fuzzes every target of tests/fuzz (fuzz_*.cpp) with libFuzzer for a bounded time each:
#   scripts/fuzz.sh [--seconds S] [--jobs J] [-DVAR=VALUE...] [TARGET...]   (default: 60 s, every target)
#   (-D... is passed to CMake, e.g. -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
#   --no-build: run the targets already built in build-fuzz/ (while another build goes on there)
#   --keep-corpus: after each run, the working corpus's inputs that add coverage to the committed
#   tests/fuzz/corpus/<name>/ are merged into it (libFuzzer -merge=1; the seeds already there stay)
# Builds with clang++ and -fsanitize=fuzzer,address,undefined (REGBENCH_FUZZ=ON,
# REGBENCH_SANITIZE=address;undefined) into build-fuzz/ (or $REGBENCH_FUZZ_DIR), without
# -march=native (REGBENCH_NATIVE=OFF: the fuzz build allocates as Debian's libceres.a does, see the
# Eigen comment in CMakeLists.txt). Each target starts from tests/fuzz/corpus/<name>/ and its saved
# findings tests/fuzz/regressions/<name>/; its working corpus grows in build-fuzz/corpus/<name>/.
# A finding (crash, sanitizer report, timeout of 10 s, out of memory) is copied to
# tests/fuzz/regressions/<name>/ — commit it with the fix, and the normal test suite replays it
# (ctest -R fuzz_replay). Prints per target: seconds run, executions, findings, the working corpus's
# files and the peak resident memory (MB). Exit 1 on a finding.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${REGBENCH_FUZZ_DIR:-$root/build-fuzz}
seconds=60
jobs=1
keep=0
build_first=1
targets=()
cmake_args=()
while (($#)); do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --keep-corpus) keep=1; shift ;;
    --no-build) build_first=0; shift ;;
    -D*) cmake_args+=("$1"); shift ;;
    -h|--help) sed -n 2,17p "$0"; exit 0 ;;
    *) targets+=("$1"); shift ;;
  esac
done
if ((${#targets[@]} == 0)); then
  for src in "$root"/tests/fuzz/fuzz_*.cpp; do targets+=("$(basename "$src" .cpp)"); done
fi
targets=("${targets[@]/#fuzz_/}")
if ((build_first)); then
  "$root/scripts/setup.sh" --fuzz
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DREGBENCH_FUZZ=ON -DREGBENCH_SANITIZE="address;undefined" -DREGBENCH_NATIVE=OFF \
    -DREGBENCH_BUILD_TESTS=OFF -DREGBENCH_BUILD_BENCH=OFF "${cmake_args[@]}" >/dev/null
  cmake --build "$build" -j"$(nproc)" --target "${targets[@]/#/fuzz_}"
fi

export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
found=0
printf '%-16s %8s %12s %9s %7s %8s\n' target seconds executions findings corpus peak_mb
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
  stats() { { cat "$log"; cat "$build"/fuzz-*.log 2>/dev/null || true; } | awk "$1"; }
  execs=$(stats '/stat::number_of_executed_units/ {s += $2} END {print s + 0}')
  peak=$(stats '/stat::peak_rss_mb/ {if ($2 > m) m = $2} END {print m + 0}')
  corpus=$(find "$work" -maxdepth 1 -type f | wc -l)
  n=0
  for f in "$artifacts"/*; do
    [ -f "$f" ] || continue
    cp "$f" "$regressions/"
    rm "$f"
    n=$((n + 1))
  done
  ((n == 0)) || found=1
  if ((keep)); then
    mkdir -p "$root/tests/fuzz/corpus/$name"
    (cd "$build" && "$build/bin/fuzz_$name" -merge=1 -timeout=10 -rss_limit_mb=2048 \
      "$root/tests/fuzz/corpus/$name" "$work") >"$build/merge_$name.log" 2>&1
  fi
  printf '%-16s %8d %12d %9d %7d %8d\n' "$name" "$ran" "$execs" "$n" "$corpus" "$peak"
done
((found == 0)) || echo "findings copied to tests/fuzz/regressions/<target>/ (logs: $build/fuzz_*.log)" >&2
exit $found
