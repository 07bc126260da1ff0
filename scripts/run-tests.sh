#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine (also what CI runs):
#   1. install dependencies, build (Release), run every ctest test;
#   2. build again with AddressSanitizer + UndefinedBehaviorSanitizer and run the unit tests;
#   3. extra suites when present: ROS 1 (scripts/build-ros.sh), fuzzing (scripts/run-fuzz.sh).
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
# `emulated`: the QEMU board's mission tests, not yet reliable (tests/mcu/CMakeLists.txt).
(cd "$root/build" && ctest --output-on-failure -j"$jobs" --timeout 600 -LE emulated)
[ "$quick" = 1 ] && exit 0

echo "== unit tests under ASan + UBSan"
# -O1 -g1 (line tables): a sanitizer report still names file and line, and the build
# takes about half the time of -O2 -g (measured on sysid/fit.cpp: 30 s against 68 s).
# (-Og compiles a quarter faster, but the firmware's real-time tests then missed a
# 1 s deadline once under the parallel ctest run.)
"$root/scripts/build.sh" "$root/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DUGV_SANITIZE=ON -DUGV_BUILD_BENCH=OFF -DUGV_BUILD_MCU=OFF
(cd "$root/build-asan" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --output-on-failure -j"$jobs" --timeout 900 -LE 'interop|sitl|system')

if [ -x "$root/scripts/run-fuzz.sh" ]; then
  echo "== fuzzing (short: 10 s per target)"
  "$root/scripts/run-fuzz.sh" 10
fi
if [ -x "$root/scripts/build-ros.sh" ]; then
  echo "== ROS 1 package and rostests"
  "$root/scripts/build-ros.sh"
fi
echo "== all test suites passed"
