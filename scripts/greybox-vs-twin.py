#!/usr/bin/python3
"""Compare a devastator-tracks grey-box model file with the twin's parameters.

Usage: scripts/greybox-vs-twin.py MODEL.json [TWIN.yaml]

Prints a Markdown table: every free parameter beside the twin's value (the
ground truth of data recorded on the twin), the relative error and whether the
95 % interval covers the truth; then the parameter ratios the wheel speeds
determine best (eta/J, tau_c/eta, tau_s/eta, b/eta per side). TWIN.yaml
defaults to config/devastator_twin.yaml (the twin the default dataset was
recorded on, data/devastator/README.md).
"""
import json
import os
import sys

import yaml


def twin_values(path):
    with open(path) as f:
        t = yaml.safe_load(f)
    values = {}
    for side in ("left", "right"):
        for k, v in t.get(side, {}).items():
            values[f"{k}_{side}"] = float(v)
    for section in ("power", "body", "ground"):
        for k, v in t.get(section, {}).items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                values[k] = float(v)
    return values


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    twin_path = sys.argv[2] if len(sys.argv) == 3 else os.path.join(root, "config", "devastator_twin.yaml")
    with open(sys.argv[1]) as f:
        model = json.load(f)
    if model.get("greybox") != "devastator-tracks":
        sys.exit(f"{sys.argv[1]}: not a devastator-tracks grey-box model")
    truth = twin_values(twin_path)
    params = {p["name"]: p for p in model["parameters"]}
    print("| parameter | unit | fitted | 95 % interval | twin | rel. error | covered |")
    print("|---|---|---|---|---|---|---|")
    for p in model["parameters"]:
        if p["fixed"]:
            continue
        t = truth.get(p["name"])
        ci = p.get("ci95")
        interval = f"[{ci[0]:.4g}, {ci[1]:.4g}]" if ci else "-"
        if t is None:
            print(f"| {p['name']} | {p['unit']} | {p['value']:.4g} | {interval} | - | - | - |")
            continue
        rel = (p["value"] - t) / t
        covered = "yes" if ci and ci[0] <= t <= ci[1] else "no"
        print(f"| {p['name']} | {p['unit']} | {p['value']:.4g} | {interval} | {t:.4g} | {100 * rel:+.1f} % | {covered} |")
    print()
    print("| ratio | side | fitted | twin | rel. error |")
    print("|---|---|---|---|---|")
    ratios = [("eta / J", "gear_efficiency", "inertia_kg_m2"),
              ("tau_c / eta", "coulomb_friction_n_m", "gear_efficiency"),
              ("tau_s / eta", "stiction_n_m", "gear_efficiency"),
              ("b / eta", "viscous_friction_n_m_s_rad", "gear_efficiency")]
    for side in ("left", "right"):
        for label, num, den in ratios:
            n, d = f"{num}_{side}", f"{den}_{side}"
            if n not in params or d not in params or n not in truth or d not in truth:
                continue
            fit = params[n]["value"] / params[d]["value"]
            t = truth[n] / truth[d]
            print(f"| {label} | {side} | {fit:.4g} | {t:.4g} | {100 * (fit - t) / t:+.1f} % |")


if __name__ == "__main__":
    main()
