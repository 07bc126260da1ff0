#!/usr/bin/env bash
# Builds the libFuzzer targets with clang and runs each briefly on the
# committed corpus (CI calls this). Usage: scripts/run-fuzz.sh [seconds per target]
set -euo pipefail
seconds="${1:-30}"
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${root}/build-fuzz"
cmake -S "${root}" -B "${build}" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER=clang++ -DUGV_BUILD_FUZZ=ON -DUGV_BUILD_BENCH=OFF -DBUILD_TESTING=OFF
ninja -C "${build}" -j2 fuzz_mavlink_parser fuzz_mavlink_signature
for target in parser signature; do
  work="$(mktemp -d)"
  cp "${root}/fuzz/corpus/${target}/"* "${work}/"
  echo "== fuzz_mavlink_${target}: ${seconds} s"
  "${build}/bin/fuzz_mavlink_${target}" -max_total_time="${seconds}" -max_len=2048 \
    -print_final_stats=1 "${work}"
  rm -rf "${work}"
done
