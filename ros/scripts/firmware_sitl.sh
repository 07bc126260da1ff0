#!/usr/bin/env bash
# Runs the firmware (build/bin/ugv-firmware on the digital twin) as a roslaunch
# node for mission.launch simulate:=false and the firmware rostests:
#   firmware_sitl.sh FIRMWARE_BIN [ugv-firmware options ...]
# adds --shell-port 0 --no-terminal and, unless --storage is given, a fresh
# storage directory (so the magnetometer starts uncalibrated), removed at exit.
# roslaunch's own arguments (__name:=, __log:=) and an empty --signing-key=
# are dropped. SIGINT/SIGTERM are passed on after 1 s: roslaunch signals every
# node at once, and the delay lets mavlink_bridge_node's stop sequence (PWM 0,
# safe mode, disarm) reach a running firmware. The firmware's exit status is returned.
set -u
if [ $# -lt 1 ]; then
  echo "firmware_sitl.sh: usage: firmware_sitl.sh FIRMWARE_BIN [options]" >&2
  exit 2
fi
bin="$1"
shift
if [ ! -x "$bin" ]; then
  echo "firmware_sitl.sh: '$bin' is not an executable (scripts/build-ros.sh builds it)" >&2
  exit 1
fi
args=()
have_storage=0
for a in "$@"; do
  case "$a" in
    __*:=*) ;;
    --signing-key=) ;;
    --storage|--storage=*) have_storage=1; args+=("$a") ;;
    *) args+=("$a") ;;
  esac
done
storage=""
if [ "$have_storage" = 0 ]; then
  storage="$(mktemp -d "${TMPDIR:-/tmp}/ugv_fw_storage.XXXXXX")"
  args+=(--storage "$storage")
fi
cleanup() {
  [ -n "${pid:-}" ] && kill -INT "$pid" 2>/dev/null
  [ -n "$storage" ] && rm -rf "$storage"
}
trap cleanup EXIT
# Own process group (setsid): roslaunch signals the whole group of a node.
setsid "$bin" --shell-port 0 --no-terminal "${args[@]}" </dev/null &
pid=$!
trap 'sleep 1; kill -INT "$pid" 2>/dev/null' INT TERM
rc=0
wait "$pid" || rc=$?
# A trapped signal ends `wait` early: wait for the firmware itself to stop.
while kill -0 "$pid" 2>/dev/null; do
  rc=0
  wait "$pid" || rc=$?
done
exit "$rc"
