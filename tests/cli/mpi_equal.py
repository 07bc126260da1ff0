#!/usr/bin/python3
"""`ugv ARGS --json` under `mpirun -np 2` prints the single-process JSON.

Usage: mpi_equal.py MPIRUN UGV ARGS...   (fields that measure the run itself -- wall
time, speed, threads, processes, output path -- are left out of the comparison)."""
import json
import os
import subprocess
import sys
import tempfile

VOLATILE = {"wall_time_s", "missions_per_minute", "threads", "processes", "out"}


def run(cmd, out_file):
    args = [a.replace("@OUT@", out_file) for a in cmd]
    env = dict(os.environ)
    # Containers often forbid the cross-memory attach of OpenMPI's shared-memory transport.
    env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
    p = subprocess.run(args, capture_output=True, text=True, timeout=300, env=env)
    if p.returncode != 0:
        sys.exit(f"{' '.join(args)}: exit {p.returncode}\n{p.stderr}")
    lines = [l for l in p.stdout.splitlines() if l.strip()]
    if len(lines) != 1:
        sys.exit(f"{' '.join(args)}: expected one JSON line on stdout, got:\n{p.stdout}")
    j = json.loads(lines[0])
    return {k: v for k, v in j.items() if k not in VOLATILE}, j


def main():
    mpirun, ugv, args = sys.argv[1], sys.argv[2], sys.argv[3:]
    with tempfile.TemporaryDirectory() as tmp:
        one, _ = run([ugv] + args, os.path.join(tmp, "one"))
        launcher = [mpirun, "-np", "2", "--oversubscribe"]
        if os.geteuid() == 0:
            launcher.append("--allow-run-as-root")
        two, raw = run(launcher + [ugv] + args, os.path.join(tmp, "two"))
    if raw.get("processes") != 2:
        sys.exit(f"mpirun -np 2 ran {raw.get('processes')} process(es), not 2")
    if one != two:
        diff = {k: (one.get(k), two.get(k)) for k in set(one) | set(two) if one.get(k) != two.get(k)}
        sys.exit(f"single-process and 2-process results differ: {diff}")
    print("identical:", json.dumps(one)[:200], "...")


if __name__ == "__main__":
    main()
