#!/usr/bin/env bash
# Fails, listing each file and line, where the project's .clang-format would
# change a C++ source of src/ apps/ tests/ bench/ fuzz/ mcu/ ros/ python/.
# Usage: scripts/check-format.sh [SOURCE_ROOT]    (scripts/format.sh rewrites them)
set -euo pipefail
root=$(cd "${1:-$(dirname "$0")/..}" && pwd)
cd "$root"
mapfile -t files < <(find src apps tests bench fuzz mcu ros python -type f \( -name '*.h' -o -name '*.cpp' \) | sort)
if clang-format --dry-run --Werror "${files[@]}"; then
  echo "check-format: ${#files[@]} files formatted as .clang-format says"
else
  echo "check-format: the files above are not formatted (scripts/format.sh formats them)" >&2
  exit 1
fi
