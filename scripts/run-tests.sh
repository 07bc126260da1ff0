#!/usr/bin/env bash
# The whole test suite on a fresh Debian 12 machine (also what CI runs):
#   1. install dependencies, build (Release), run every ctest test;
#   2. build again with AddressSanitizer + UndefinedBehaviorSanitizer and run the unit tests;
#   3. fuzz each libFuzzer target briefly (scripts/run-fuzz.sh, on the sanitizer tree);
#   4. the ROS 1 package and its rostests (scripts/build-ros.sh).
# The sanitizer tree and the ROS package are compiled while step 1's tests run, at the
# idle scheduling class (SCHED_IDLE): the compilers only get CPU time the tests leave
# (the real-time tests of step 1 run one at a time and leave a core mostly idle), so
# they cannot starve a test. Their log: build-asan.log.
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

echo "== build (Release)"
"$root/scripts/build.sh" "$root/build"

background=0
background_log="$root/build-asan.log"
if [ "$quick" = 0 ]; then
  echo "== building the sanitizer tree and the ROS package in the background (log: $background_log)"
  idle=(chrt --idle 0)
  "${idle[@]}" true 2>/dev/null || idle=(nice -n 19)
  # clang -O1 -g1 (line tables: a report still names file and line). The tree also holds
  # the libFuzzer targets (-DUGV_BUILD_FUZZ=ON instruments ugv_core and ugv_firmware for
  # coverage as well), so one sanitizer build serves both stages.
  # setsid: its own process group, stopped with this script (the trap below).
  setsid "${idle[@]}" bash -c '
    set -e
    "$1/scripts/build.sh" "$1/build-asan" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
      "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DUGV_SANITIZE=ON -DUGV_BUILD_FUZZ=ON \
      -DUGV_BUILD_BENCH=OFF -DUGV_BUILD_MCU=OFF
    if [ -x "$1/scripts/build-ros.sh" ]; then "$1/scripts/build-ros.sh" --no-run; fi
  ' build-in-background "$root" >"$background_log" 2>&1 &
  background=$!
  trap 'kill -- "-$background" 2>/dev/null || true' EXIT
fi

echo "== tests (Release)"
(cd "$root/build" && ctest --output-on-failure -j"$jobs" --timeout 600)
[ "$quick" = 1 ] && exit 0

echo "== waiting for the sanitizer tree and the ROS package"
if ! wait "$background"; then
  tail -n 60 "$background_log"
  echo "run-tests.sh: the background build failed (whole log: $background_log)" >&2
  exit 1
fi
trap - EXIT
echo "built: build-asan/ and the ROS package"

echo "== unit tests under ASan + UBSan (clang)"
# Not here: whole processes in real time (interop, sitl, system) and the accuracy targets
# whose fits take minutes under the sanitizers (their code paths run here in the smaller
# fits of the same suites: SsFit.SameSeed*, Identify.*, Greybox.*, Hybrid.*).
asan_skip='^(Cli\.DefaultIdentify|MotorPosition\.RecoversTheFriction|Hybrid\.RecoversATerm|SsFit\.PositionOutputStays|SsFit\.RecoversAHiddenState)'
(cd "$root/build-asan" && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --output-on-failure -j"$jobs" --timeout 900 -LE 'interop|sitl|system' -E "$asan_skip")

echo "== fuzzing (short: 10 s per target, $jobs at a time)"
# A fixed libFuzzer seed: the same mutations every run (scripts/run-fuzz.sh, FUZZ_SEED).
FUZZ_SEED="${FUZZ_SEED:-1}" FUZZ_JOBS="$jobs" "$root/scripts/run-fuzz.sh" --build "$root/build-asan" 10
if [ -x "$root/scripts/build-ros.sh" ]; then
  echo "== ROS 1 package and rostests"
  "$root/scripts/build-ros.sh"
fi
echo "== all test suites passed"
