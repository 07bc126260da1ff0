#!/usr/bin/env bash
# Builds the Cortex-M4F firmware images (docs/firmware.md, "Microcontroller build")
# into DIR (default build/mcu) with Debian's arm-none-eabi toolchain: only the
# firmware core's sources, not the whole project. ccache is used when present.
# Usage: scripts/build-mcu.sh [DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
dir=${1:-$root/build/mcu}
launcher=()
command -v ccache >/dev/null 2>&1 && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S "$root/mcu" -B "$dir" -G Ninja -DCMAKE_TOOLCHAIN_FILE="$root/mcu/cmake/arm-none-eabi.cmake" "${launcher[@]}" >/dev/null
cmake --build "$dir" -j"$(nproc)"
