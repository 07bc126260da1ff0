#!/usr/bin/python3
"""Footprint of the Cortex-M4F images (docs/firmware.md, "Footprint and timing").

Usage: scripts/mcu-footprint.py BUILD_DIR [--check]
Prints, per image, flash (.text + .ARM.exidx + .data) and static RAM (.data + .bss)
from `arm-none-eabi-size -A`, and the stack frame of each task's step function from
the -fstack-usage files. With --check, exits 1 when the K64F image exceeds the goals
(flash <= 256 KB, static RAM <= 64 KB) or does not fit the K64F (1 MB / 256 KB).
"""
import glob
import os
import subprocess
import sys

GOAL_FLASH, GOAL_RAM = 256 * 1024, 64 * 1024
K64F_FLASH, K64F_RAM = 1024 * 1024, 256 * 1024
STEPS = ["SensingStep", "ActuationStep", "ReceiveStep", "SendStep", "SuperviseStep", "LoggerStep"]


def sections(elf):
    out = subprocess.run(["arm-none-eabi-size", "-A", elf], check=True, capture_output=True, text=True).stdout
    s = {}
    for line in out.splitlines()[2:]:
        parts = line.split()
        if len(parts) >= 2 and parts[1].isdigit():
            s[parts[0]] = int(parts[1])
    return s


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    build, check = sys.argv[1], "--check" in sys.argv[2:]
    ok = True
    for name in ("ugv_fw_k64f", "ugv_fw_mps2"):
        elf = os.path.join(build, name + ".elf")
        if not os.path.exists(elf):
            print(f"mcu-footprint: {elf} missing (scripts/build-mcu.sh builds it)", file=sys.stderr)
            return 1
        s = sections(elf)
        flash = s.get(".text", 0) + s.get(".ARM.exidx", 0) + s.get(".data", 0)
        ram = s.get(".data", 0) + s.get(".bss", 0)
        print(f"{name}: flash {flash} B ({flash / 1024:.1f} KB), static RAM {ram} B ({ram / 1024:.1f} KB), "
              f"stack reserved {s.get('.stack', 0)} B, heap {s.get('.heap', 0)} B")
        if name == "ugv_fw_k64f" and (flash > GOAL_FLASH or ram > GOAL_RAM or flash > K64F_FLASH or ram > K64F_RAM):
            print(f"mcu-footprint: {name} exceeds the goals (flash <= 256 KB, static RAM <= 64 KB)", file=sys.stderr)
            ok = False
    for su in glob.glob(os.path.join(build, "**", "firmware.cpp.su"), recursive=True):
        for line in open(su):
            fn, size, kind = line.rstrip("\n").split("\t")
            for step in STEPS:
                if f"Firmware::{step}(" in fn:
                    print(f"  frame of {step}: {size} B ({kind})")
    return 0 if ok or not check else 1


if __name__ == "__main__":
    sys.exit(main())
