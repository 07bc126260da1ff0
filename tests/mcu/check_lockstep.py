#!/usr/bin/python3
"""Lockstep check (docs/firmware.md, "Lockstep check"): the host build and the
emulated Cortex-M4F build of the firmware core replay the same recorded stream
and must print the same lines.

Usage: check_lockstep.py UGV_LOCKSTEP QEMU IMAGE WORK_DIR [--seed N]
       check_lockstep.py --self-test   (the comparison finds what it must)

Writes WORK_DIR/stream.bin with `ugv-lockstep record`, replays it with
`ugv-lockstep run` (host.txt) and with the image in QEMU (mcu.txt), and compares
the `ls ...` lines: same number of lines, and token by token the same text;
integers (times, states, counters, ACK results) identical; a number with a
fraction (PWM, heading, calibrated field, wheel speeds) equal within
FLOAT_REL_TOL relative (FLOAT_ABS_TOL absolute near zero). Prints the largest
float difference seen. The emulated board must also report no heap allocation
by the core after its start-up ("heap-after-startup 0"). Exit 0 when all holds,
1 otherwise.
"""
import os
import re
import subprocess
import sys

FLOAT_REL_TOL = 1e-9
FLOAT_ABS_TOL = 1e-9
NUMBER = re.compile(r"^-?(\d+\.\d*|\d*\.\d+)(e[-+]?\d+)?$|^-?\d+e[-+]?\d+$", re.IGNORECASE)


def ls_lines(text):
    return [l for l in text.splitlines() if l.startswith("ls ")]


def compare(host, mcu):
    """Returns (problems, largest float difference)."""
    problems, worst = [], 0.0
    if len(host) != len(mcu):
        problems.append(f"{len(host)} host lines, {len(mcu)} emulated-board lines")
    for i, (h, m) in enumerate(zip(host, mcu)):
        ht, mt = h.split(" "), m.split(" ")
        same = len(ht) == len(mt)
        if same:
            for a, b in zip(ht, mt):
                if a == b:
                    continue
                if NUMBER.match(a) and NUMBER.match(b):
                    fa, fb = float(a), float(b)
                    d = abs(fa - fb)
                    worst = max(worst, d / max(1.0, abs(fa)))
                    if d <= max(FLOAT_ABS_TOL, FLOAT_REL_TOL * abs(fa)):
                        continue
                same = False
                break
        if not same:
            problems.append(f"line {i + 1} differs:\n  host: {h}\n  mcu:  {m}")
            if len(problems) > 10:
                break
    return problems, worst


def self_test():
    same = ["ls 10 pwm 100.000000 -5.000000", "ls 20 state SYS_SAFE -> SYS_RUN_AUTO", "ls 30 sample heading 1.5"]
    cases = [
        (same, [], True),
        (same, ["ls 10 pwm 100.000000 -5.000000", "ls 20 state SYS_SAFE -> SYS_RUN_AUTO", "ls 30 sample heading 1.5000000000001"], True),
        (same, ["ls 10 pwm 100.000100 -5.000000"] + same[1:], False),    # a float beyond the tolerance
        (same, ["ls 11 pwm 100.000000 -5.000000"] + same[1:], False),    # an integer (time) differs
        (same, same[:1] + ["ls 20 state SYS_SAFE -> SYS_RUN_MANUAL"] + same[2:], False),
        (same, same[:2], False),                                          # a line missing
        (same, same[:2] + ["ls 30 sample heading nan"], False),
    ]
    for host, mcu, agree in cases:
        problems, _ = compare(host, mcu or host)
        if (not problems) != agree:
            print(f"check_lockstep self-test: expected {'agreement' if agree else 'a difference'}: {mcu}", file=sys.stderr)
            return 1
    print(f"check_lockstep self-test: {len(cases)} cases")
    return 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    if len(sys.argv) < 5:
        print(__doc__, file=sys.stderr)
        return 2
    tool, qemu, image, work = sys.argv[1:5]
    seed = "1"
    if "--seed" in sys.argv[5:]:
        seed = sys.argv[sys.argv.index("--seed") + 1]
    os.makedirs(work, exist_ok=True)
    stream = os.path.join(work, "stream.bin")
    subprocess.run([tool, "record", stream, "--seed", seed], check=True, timeout=60)
    host = subprocess.run([tool, "run", stream], capture_output=True, text=True, timeout=60)
    open(os.path.join(work, "host.txt"), "w").write(host.stdout + host.stderr)
    if host.returncode != 0:
        print(host.stderr, file=sys.stderr)
        return 1
    cmd = [qemu, "-M", "mps2-an386", "-kernel", image, "-nographic", "-monitor", "none", "-serial", "null",
           "-semihosting-config", f"enable=on,target=native,arg=lockstep,arg={stream}"]
    mcu = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    open(os.path.join(work, "mcu.txt"), "w").write(mcu.stdout + mcu.stderr)
    if mcu.returncode != 0:
        print(mcu.stdout[-2000:], mcu.stderr[-2000:], sep="\n", file=sys.stderr)
        print(f"check_lockstep: the emulated board exited {mcu.returncode}", file=sys.stderr)
        return 1
    h, m = ls_lines(host.stdout), ls_lines(mcu.stdout + mcu.stderr)
    if not h or not h[-1].endswith(" end"):
        print("check_lockstep: the host replay did not finish", file=sys.stderr)
        return 1
    # The emulated board also counts the core's heap allocations after start-up.
    heap = [l for l in (mcu.stdout + mcu.stderr).splitlines() if l.startswith("heap")]
    if "heap-after-startup 0" not in heap:
        print("check_lockstep: the core allocated after start-up on the emulated board:\n" + "\n".join(heap[:20]),
              file=sys.stderr)
        return 1
    problems, worst = compare(h, m)
    print(f"check_lockstep: {len(h)} host lines, {len(m)} emulated-board lines, "
          f"largest float difference {worst:.3g} (relative), tolerance {FLOAT_REL_TOL:g}")
    if problems:
        print("\n".join(problems), file=sys.stderr)
        return 1
    print(f"check_lockstep: the host and the emulated board agree ({work}/host.txt, {work}/mcu.txt)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
