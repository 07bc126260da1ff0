#!/usr/bin/env bash
# Formats every C++ source with the project's .clang-format (what scripts/check-format.sh checks).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
find src apps tests bench fuzz mcu ros python -type f \( -name '*.h' -o -name '*.cpp' \) -print0 | xargs -0 clang-format -i
