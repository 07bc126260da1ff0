"""A scripted firmware session (docs/python.md): start ugv-firmware on the twin, arm it
through the Python client, drive forward, turn, stop, print telemetry, disarm.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/firmware_session.py [LOCAL REMOTE]

Without addresses it launches build/bin/ugv-firmware itself (storage in out/python/firmware,
so the magnetometer calibration of the first run is kept for the next); with them it talks
to a firmware (or robot) already running, e.g. `ugv-firmware` with its default ports:
127.0.0.1:14550 127.0.0.1:14556.
"""
import os
import subprocess
import sys
import time

import ugv


def drive(fw, left_us, right_us, seconds):
    """Commands PWM at 10 Hz for `seconds` and prints the telemetry once a second."""
    end = time.monotonic() + seconds
    tick = 0
    while time.monotonic() < end:
        fw.send_pwm(left_us, right_us)
        if tick % 10 == 0:
            t = fw.telemetry()
            wheels = t["wheels_rad_s"] or (0.0, 0.0)
            pose = t["truth"] or {"x_m": float("nan"), "y_m": float("nan"), "psi_rad": 0.0}
            print(f"  {t['mode']:13s} wheels {wheels[0]:+6.2f} {wheels[1]:+6.2f} rad/s  "
                  f"pose x {pose['x_m']:+.2f} y {pose['y_m']:+.2f} m psi {pose['psi_rad']:+.2f}")
        tick += 1
        time.sleep(0.1)


def session(local, remote):
    with ugv.FirmwareClient(local, remote) as fw:
        if not fw.wait_for_link(10.0):
            sys.exit(f"no HEARTBEAT on {local}: is ugv-firmware sending there?")
        started = fw.start(mode="auto")
        print("armed in SYS_RUN_AUTO" + (f" ({started['calibration']})"
                                         if started["calibrated_here"] else ""))
        print("forward 2 s"); drive(fw, 9000, 9000, 2.0)  # noqa: E702
        print("turn 1.5 s"); drive(fw, -8000, 8000, 1.5)  # noqa: E702
        print("stop 1 s"); drive(fw, 0, 0, 1.0)  # noqa: E702
        print("stopped:", fw.stop())


if __name__ == "__main__":
    if len(sys.argv) == 3:
        session(sys.argv[1], sys.argv[2])
        sys.exit(0)
    os.makedirs("out/python/firmware", exist_ok=True)
    firmware = subprocess.Popen(
        ["build/bin/ugv-firmware", "--udp-local", "127.0.0.1:14656", "--udp-remote",
         "127.0.0.1:14650", "--storage", "out/python/firmware", "--shell-port", "0",
         "--no-terminal"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        session("127.0.0.1:14650", "127.0.0.1:14656")
    finally:
        firmware.terminate()
        firmware.wait(timeout=10)
