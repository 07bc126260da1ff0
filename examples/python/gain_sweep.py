"""A controller-gain sweep: the SMC's reaching gain p1 on the `obstacles` mission, on the
bundled NARX plant, with time to goal and cross-track error against the gain (docs/python.md)."""
import os

import matplotlib

matplotlib.use("Agg")  # files, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ugv  # noqa: E402

gains = np.geomspace(0.2, 3.0, 9)
runs = [ugv.simulate("obstacles", "smc", settings={"p1": float(g)}, trace=False) for g in gains]
for g, r in zip(gains, runs):
    m = r.metrics
    print(f"p1 {g:5.2f}: {r.termination:9s} time {m['elapsed_s']:5.1f} s  "
          f"rms cross-track {m['rms_cross_track_m']:.3f} m  clearance {m['min_clearance_m']:.3f} m")

fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(6, 5))
top.semilogx(gains, [r.metrics["elapsed_s"] for r in runs], "o-")
top.set_ylabel("time [s]")
bottom.semilogx(gains, [r.metrics["rms_cross_track_m"] for r in runs], "o-")
bottom.set_ylabel("rms cross-track [m]")
bottom.set_xlabel("SMC reaching gain p1")
top.set_title("smc on 'obstacles': gain sweep")
best = min(zip(gains, runs), key=lambda gr: (not gr[1].success, gr[1].metrics["elapsed_s"]))
os.makedirs("out/python", exist_ok=True)
fig.savefig("out/python/gain_sweep.png")
print(f"fastest success at p1 = {best[0]:.2f}; plot in out/python/gain_sweep.png")
