#!/usr/bin/env bash
# The whole test suite under AddressSanitizer and UndefinedBehaviorSanitizer, in build-asan/ (or
# $REGBENCH_ASAN_DIR). Not part of .ci/run: the sanitized build takes ~30 minutes on 2 cores. Any
# sanitizer report fails the run, also one a test would not notice.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${REGBENCH_ASAN_DIR:-$root/build-asan}
"$root/scripts/setup.sh"
# Without the Python module (an uninstrumented python3 cannot load an instrumented module) and
# without the install test (its consumer is built without the sanitizer runtime).
cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DREGBENCH_BUILD_BENCH=OFF \
  -DREGBENCH_BUILD_PYTHON=OFF -DREGBENCH_SANITIZE="address;undefined" >/dev/null
cmake --build "$build" -j"$(nproc)"
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1
(cd "$build" && ctest -j"$(nproc)" --timeout 900 --output-on-failure -E '^install\.')
if grep -q "runtime error\|ERROR: AddressSanitizer\|ERROR: LeakSanitizer" "$build/Testing/Temporary/LastTest.log"; then
  echo "sanitizer reports in $build/Testing/Temporary/LastTest.log" >&2
  exit 1
fi
echo "no sanitizer reports"
