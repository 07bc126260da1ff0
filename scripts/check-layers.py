#!/usr/bin/python3
"""Checks that the includes between the layers of src/ugv run one way.

The core modules (math, models, identification, guidance, navigation, control,
simulation, the MAVLink codec) include only each other; io (host sockets) adds
nothing but the core; the firmware client and the firmware each build on io and
the core; the companion and teleop (manual driving) on the client; the
rosbag reader (ROS 1's bag library, optional) on the core only. No layer includes one above it or a
sibling it must not know (the companion never includes the firmware).
Usage: scripts/check-layers.py [SOURCE_ROOT]; exit 1 listing each offending line.
"""
import pathlib
import re
import sys

CORE = {"core", "model", "sysid", "guidance", "navigation", "control", "sim", "mavlink"}
ALLOWED = {m: CORE for m in CORE}
ALLOWED.update({
    "io": CORE | {"io"},
    "client": CORE | {"io", "client"},
    "firmware": CORE | {"io", "firmware"},
    "companion": CORE | {"io", "client", "companion"},
    "teleop": CORE | {"io", "client", "teleop"},
    "rosbag": CORE | {"rosbag"},
})
INCLUDE = re.compile(r'^\s*#\s*include\s+"ugv/([a-z_]+)/')


def main() -> int:
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[1])
    src = root / "src" / "ugv"
    problems = []
    modules = sorted(p.name for p in src.iterdir() if p.is_dir())
    for module in modules:
        if module not in ALLOWED:
            problems.append(f"src/ugv/{module}: a module no layer rule names (add it to scripts/check-layers.py)")
            continue
        for path in sorted((src / module).rglob("*")):
            if path.suffix not in (".h", ".cpp"):
                continue
            for number, line in enumerate(path.read_text().splitlines(), 1):
                m = INCLUDE.match(line)
                if m and m.group(1) not in ALLOWED[module]:
                    problems.append(f"{path.relative_to(root)}:{number}: {module} must not include ugv/{m.group(1)}/")
    for p in problems:
        print(p)
    print(f"check-layers: {len(modules)} modules, {len(problems)} include(s) against the layering")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
