#!/usr/bin/env bash
# Builds the ROS 1 package ros/ (ugv_ros) against Debian's ROS packages and runs
# its rostests. The core library is built first (build/, no ROS involved);
# the catkin package lands in build/ros with its devel space build/ros/devel
# and test results in build/ros/test_results.
#
# Usage: scripts/build-ros.sh [--no-tests | --no-run] [--jobs N]
#   --no-tests: the package only; --no-run: the package and its test programs, none run.
# Exit status: non-zero when the build fails or catkin_test_results reports a
# failing test (`make run_tests` alone exits 0 on test failures).
set -euo pipefail

run_tests=1
build_tests=1
jobs=2
while [ $# -gt 0 ]; do
  case "$1" in
    --no-tests) run_tests=0; build_tests=0 ;;
    --no-run) run_tests=0 ;;
    --jobs) jobs="$2"; shift ;;
    *) echo "build-ros.sh: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
core_build="$root/build"
ros_build="$root/build/ros"

# ROS tools are Python 3 programs for Debian's /usr/bin/python3; an interpreter
# earlier on PATH (pyenv, venv) lacks the ROS modules.
export PATH="/usr/bin:$PATH"
export PYTHONNOUSERSITE=1
unset PYTHONHOME PYTHONPATH VIRTUAL_ENV || true

for tool in cmake catkin_test_results rostest; do
  command -v "$tool" >/dev/null || { echo "build-ros.sh: '$tool' not found; run scripts/install-deps.sh" >&2; exit 1; }
done

# 1. The core library and the firmware layer (the targets the nodes link), the
#    firmware binary the simulate:=false launch and its rostests run, and ugv (the
#    bag rostest imports its bag with `ugv import rosbag`).
if [ ! -f "$core_build/CMakeCache.txt" ]; then
  generator=()
  command -v ninja >/dev/null && generator=(-G Ninja)
  cmake -S "$root" -B "$core_build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$core_build" --target ugv_core ugv_io ugv_client ugv_teleop ugv-firmware ugv -j "$jobs"

# 2. The catkin package. The second configure picks up the generated message
#    modules (PYTHONPATH of the devel space), which the first cannot see yet.
configure() {
  cmake -S "$root/ros" -B "$ros_build" -DCMAKE_BUILD_TYPE=Release \
    -DUGV_CORE_BUILD_DIR="$core_build" -DPYTHON_EXECUTABLE=/usr/bin/python3 \
    -DCATKIN_DEVEL_PREFIX="$ros_build/devel" -DCATKIN_ENABLE_TESTING=ON >/dev/null
}
configure
make -C "$ros_build" -j "$jobs" --no-print-directory
configure
make -C "$ros_build" -j "$jobs" --no-print-directory
echo "build-ros.sh: built; devel space $ros_build/devel/setup.bash"

[ "$build_tests" = 1 ] || exit 0

# 3. rostests (each starts its own roscore on a free port).
make -C "$ros_build" -j "$jobs" --no-print-directory tests
[ "$run_tests" = 1 ] || exit 0
rm -rf "$ros_build/test_results"
set +u  # the ROS environment hooks read unset variables
# shellcheck disable=SC1091
source "$ros_build/devel/setup.bash"
set -u
export ROS_HOME="$ros_build/ros_home"
export ROS_LOG_DIR="$ros_build/ros_home/log"
make -C "$ros_build" -j 1 --no-print-directory run_tests || true
catkin_test_results "$ros_build/test_results"
