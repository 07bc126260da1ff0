#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine (also what CI runs):
#   1. install dependencies, build (Release), run every ctest test;
#   2. build again with AddressSanitizer + UndefinedBehaviorSanitizer and run the unit tests;
#   3. fuzz each libFuzzer target briefly (scripts/run-fuzz.sh, on the sanitizer tree);
#   4. the ROS 1 package and its rostests (scripts/build-ros.sh).
# Usage: scripts/run-tests.sh [--quick]   (--quick: step 1 only)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
quick=0
for arg in "$@"; do
  case "$arg" in
    --quick) quick=1 ;;
    *) echo "run-tests.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done
jobs=$(nproc)
# ROS tools need Debian's python, not a user-installed one earlier on PATH.
export PATH="/usr/bin:$PATH"

"$root/scripts/install-deps.sh"

echo "== build and test (Release)"
"$root/scripts/build.sh" "$root/build"
(cd "$root/build" && ctest --output-on-failure -j"$jobs" --timeout 600)
[ "$quick" = 1 ] && exit 0

echo "== unit tests under ASan + UBSan (clang), then the fuzz targets of the same tree"
# clang -O1 -g1 (line tables: a report still names file and line). The tree also holds
# the libFuzzer targets (-DUGV_BUILD_FUZZ=ON instruments ugv_core and ugv_firmware for
# coverage as well), so one sanitizer build serves both stages.
"$root/scripts/build.sh" "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DUGV_SANITIZE=ON -DUGV_BUILD_FUZZ=ON \
  -DUGV_BUILD_BENCH=OFF -DUGV_BUILD_MCU=OFF
(cd "$root/build-asan" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --output-on-failure -j"$jobs" --timeout 900 -LE 'interop|sitl|system')

echo "== fuzzing (short: 10 s per target)"
# A fixed libFuzzer seed: the same mutations every run (scripts/run-fuzz.sh, FUZZ_SEED).
FUZZ_SEED="${FUZZ_SEED:-1}" "$root/scripts/run-fuzz.sh" --build "$root/build-asan" 10
if [ -x "$root/scripts/build-ros.sh" ]; then
  echo "== ROS 1 package and rostests"
  "$root/scripts/build-ros.sh"
fi
echo "== all test suites passed"
