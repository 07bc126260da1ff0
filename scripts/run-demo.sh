#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: install dependencies, build, run `ugv demo`.
# Usage: scripts/run-demo.sh [ugv demo options...]   (results in out/demo by default)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" "$root/build"
cd "$root"
exec "$root/build/bin/ugv" demo "$@"
