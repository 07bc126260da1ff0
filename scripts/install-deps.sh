#!/usr/bin/env bash
# Installs every Debian package the project needs (apt-get only; idempotent).
# Usage: scripts/install-deps.sh [--no-ros]
set -euo pipefail

with_ros=1
for arg in "$@"; do
  case "$arg" in
    --no-ros) with_ros=0 ;;
    *) echo "install-deps.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done

packages=(
  build-essential cmake ninja-build pkg-config git
  clang clang-format clang-tidy libclang-rt-14-dev
  libeigen3-dev libceres-dev libcli11-dev libyaml-cpp-dev nlohmann-json3-dev
  libfmt-dev libspdlog-dev libmatio-dev libssl-dev libboost-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libpagmo-dev libtbb-dev libopenmpi-dev openmpi-bin libpng-dev
  gnuplot-nox tmux
  libevdev-dev  # gamepads (src/ugv/teleop, docs/firmware.md "Driving with a gamepad")
  # The Cortex-M4F firmware images and their emulation (docs/firmware.md).
  gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib qemu-system-arm
  python3-yaml  # scripts/greybox-vs-twin.py
  # The Python module (python/, docs/python.md), its tests and examples.
  python3-dev python3-pybind11 pybind11-dev python3-numpy python3-pytest
  python3-matplotlib python3-pandas
)
# node-mavlink (the MAVLink interoperability peer in tests) needs Node.js and npm;
# machines that already carry a Node.js outside Debian's packages keep theirs.
command -v npm >/dev/null 2>&1 || packages+=(nodejs npm)
if [ "$with_ros" = 1 ]; then
  packages+=(
    ros-core-dev catkin python3-catkin-pkg python3-rostest python3-rosbag
    librosbag-dev libmessage-filters-dev libstd-msgs-dev libgeometry-msgs-dev
    libnav-msgs-dev libsensor-msgs-dev python3-roslaunch rosbash
    ros-message-generation ros-message-runtime
    libtf2-ros-dev libvisualization-msgs-dev zlib1g-dev
    # RViz (mission.launch rviz:=true) and its screenshot rostest: a virtual X
    # server, xwd for the screenshot, Mesa's software OpenGL for the rendering.
    rviz xvfb x11-apps libgl1-mesa-dri
  )
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -eq 0 ]; then
  echo "install-deps.sh: all ${#packages[@]} packages already installed"
  exit 0
fi

sudo_cmd=()
[ "$(id -u)" -eq 0 ] || sudo_cmd=(sudo)
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
