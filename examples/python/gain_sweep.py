"""A controller-gain sweep (docs/python.md): the PID's heading gain heading_kp on the
`obstacles` mission, on the bundled NARX plant. A low gain wanders off the line, a high
one chatters; the plot shows both against the gain, and the paths."""
import os

import matplotlib

matplotlib.use("Agg")  # files, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ugv  # noqa: E402

gains = np.geomspace(0.05, 3.0, 10)
runs = [ugv.simulate("obstacles", "pid", settings={"heading_kp": float(k)}) for k in gains]
for k, r in zip(gains, runs):
    m = r.metrics
    print(f"heading_kp {k:5.2f}: {r.termination:8s} time {m['elapsed_s']:5.1f} s  rms cross-track "
          f"{m['rms_cross_track_m']:.3f} m  command total variation {m['command_total_variation']:6.2f}")

fig, (err, chatter, paths) = plt.subplots(1, 3, figsize=(13, 4))
err.semilogx(gains, [r.metrics["rms_cross_track_m"] for r in runs], "o-")
err.set(xlabel="heading_kp", ylabel="rms cross-track [m]", title="tracking")
chatter.loglog(gains, [r.metrics["command_total_variation"] for r in runs], "o-")
chatter.set(xlabel="heading_kp", ylabel="sum |dv_c| + |domega_c|", title="chattering")
for k, r in list(zip(gains, runs))[::3]:
    paths.plot(r.trace["x_m"], r.trace["y_m"], label=f"heading_kp {k:.2f}")
paths.set(xlabel="x [m]", ylabel="y [m]", title="paths on 'obstacles'", aspect="equal")
paths.legend(fontsize=8)
fig.tight_layout()
os.makedirs("out/python", exist_ok=True)
fig.savefig("out/python/gain_sweep.png")
best = min(zip(gains, runs), key=lambda kr: kr[1].metrics["rms_cross_track_m"]
           + 0.01 * kr[1].metrics["command_total_variation"])
print(f"best trade-off at heading_kp = {best[0]:.2f}; plot in out/python/gain_sweep.png")
