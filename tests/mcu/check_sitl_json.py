#!/usr/bin/python3
"""Runs `ugv sitl ... --json` (the arguments after the mode) and checks its JSON line.

goal:     success true, termination "goal", firmware "qemu".
failsafe: the companion was killed and the firmware's link-loss failsafe stopped
          the motors (SERVO_OUTPUT_RAW at zero) within 1.5 s of the kill
          (link timeout 0.5 s + the watcher's start).
"""
import json
import subprocess
import sys

mode, cmd = sys.argv[1], sys.argv[2:]
run = subprocess.run(cmd, capture_output=True, text=True, timeout=110)
lines = [l for l in run.stdout.splitlines() if l.startswith("{")]
if not lines:
    print(run.stdout, run.stderr, sep="\n")
    sys.exit("no JSON line from ugv sitl")
j = json.loads(lines[-1])
print(json.dumps({k: j.get(k) for k in ("success", "termination", "time_to_goal_s", "firmware", "failsafe")}))
if j.get("firmware") != "qemu":
    sys.exit("not run on the emulated board")
if mode == "goal":
    if not (j.get("success") is True and j.get("termination") == "goal"):
        sys.exit(f"mission did not reach the goal: {j.get('termination')} ({j.get('message')})")
elif mode == "failsafe":
    f = j.get("failsafe") or {}
    if not (j.get("termination") == "companion-killed" and f.get("failsafe_state_seen") and f.get("motors_stopped")):
        sys.exit(f"no link-loss failsafe after the kill: {f}")
    if not f.get("motors_stopped_after_kill_s", 99) < 1.5:
        sys.exit(f"motors stopped only after {f.get('motors_stopped_after_kill_s')} s")
else:
    sys.exit(f"unknown mode {mode}")
