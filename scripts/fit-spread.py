#!/usr/bin/env python3
"""How much an identification's validation fits move with a small change of the data.

Copies a dataset (a dataset.yaml directory with one CSV per experiment) N times,
adds Gaussian noise of REL times each output column's RMS to every copy (seeds
1..N; the inputs and the time column untouched), identifies the original and each
copy with the same `ugv identify` flags, and prints the validation fits of each
and their range (docs/deployed.md, "the thesis preset's spread").

    scripts/fit-spread.py DATASET_DIR [--copies 5] [--rel 0.01] [--ugv build/bin/ugv]
                          [-- IDENTIFY_FLAGS...]   (default: --preset thesis)

Standard library only.
"""
import argparse
import csv
import json
import math
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile


def output_columns(manifest_path):
    """The output column names of a dataset.yaml (its `outputs:` list)."""
    names, inside = [], False
    with open(manifest_path) as f:
        for line in f:
            stripped = line.strip()
            if not line.startswith(" ") and stripped.endswith(":"):
                inside = stripped == "outputs:"
                continue
            m = re.search(r"name:\s*['\"]?([^,}'\"\s]+)", stripped) if inside else None
            if m:
                names.append(m.group(1))
    if not names:
        sys.exit(f"fit-spread: {manifest_path}: no outputs: list with names")
    return names


def perturb(src, dst, outputs, rel, seed):
    shutil.copytree(src, dst)
    rng = random.Random(seed)
    touched = 0
    for name in sorted(os.listdir(dst)):
        if not name.endswith(".csv"):
            continue
        path = os.path.join(dst, name)
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        header, body = rows[0], rows[1:]
        for col in outputs:
            if col not in header:
                continue
            touched += 1
            i = header.index(col)
            values = [float(r[i]) for r in body]
            rms = math.sqrt(sum(v * v for v in values) / max(1, len(values)))
            for r, v in zip(body, values):
                r[i] = f"{v + rel * rms * rng.gauss(0.0, 1.0):.6f}"
        with open(path, "w", newline="") as f:
            csv.writer(f, lineterminator="\n").writerows([header] + body)
    if touched == 0:
        sys.exit(f"fit-spread: {src}: no CSV holds the outputs {outputs}")


def fits(ugv, data_dir, flags, work):
    model = os.path.join(work, "model.json")
    run = subprocess.run([ugv, "identify", "--data", os.path.join(data_dir, "dataset.yaml"), "--out", model,
                          "--json"] + flags, capture_output=True, text=True)
    if run.returncode != 0:
        sys.exit(f"fit-spread: ugv identify failed on {data_dir}:\n{run.stderr}")
    report = json.loads(run.stdout)
    return [(o["name"], o["fit_prediction_pct"], o["fit_simulation_pct"]) for o in report["validation"]["outputs"]]


def main():
    argv = sys.argv[1:]
    flags = ["--preset", "thesis"]
    if "--" in argv:
        cut = argv.index("--")
        argv, flags = argv[:cut], argv[cut + 1:]
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dataset")
    p.add_argument("--copies", type=int, default=5)
    p.add_argument("--rel", type=float, default=0.01, help="noise RMS as a fraction of each output's RMS")
    here = os.path.dirname(os.path.abspath(__file__))
    p.add_argument("--ugv", default=os.path.join(here, "..", "build", "bin", "ugv"))
    a = p.parse_args(argv)
    manifest = os.path.join(a.dataset, "dataset.yaml")
    if not os.path.isfile(manifest):
        sys.exit(f"fit-spread: {manifest}: no such file")
    if a.copies < 1 or not a.rel > 0:
        sys.exit("fit-spread: --copies must be >= 1 and --rel > 0")
    outputs = output_columns(manifest)
    table = []
    with tempfile.TemporaryDirectory() as work:
        table.append(("original", fits(a.ugv, a.dataset, flags, work)))
        for seed in range(1, a.copies + 1):
            copy = os.path.join(work, f"copy{seed}")
            perturb(a.dataset, copy, outputs, a.rel, seed)
            table.append((f"noise seed {seed}", fits(a.ugv, copy, flags, work)))
            shutil.rmtree(copy)
    names = [n for n, _, _ in table[0][1]]
    print(f"validation fits (one-step / free run), {a.rel * 100:g} % noise, ugv identify {' '.join(flags)}")
    for label, row in table:
        print(f"  {label:14s} " + "   ".join(f"{n}: {pp:6.2f} / {ps:6.2f} %" for n, pp, ps in row))
    for k, n in enumerate(names):
        free = [row[k][2] for _, row in table]
        print(f"  {n}: free run {min(free):.2f} .. {max(free):.2f} % (range {max(free) - min(free):.2f} points)")


if __name__ == "__main__":
    main()
