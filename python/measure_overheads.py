"""Measures what the Python module copies and how long the array hand-overs take
(docs/python.md, "What is copied"). Run from the source tree:
    PYTHONPATH=build/python /usr/bin/python3 python/measure_overheads.py
"""
import time
import tracemalloc

import numpy as np

import ugv

N = 1_000_000
u = np.asfortranarray(np.random.default_rng(1).standard_normal((N, 2)))
y = np.asfortranarray(np.random.default_rng(2).standard_normal((N, 2)))
def best(f, n=5):
    ts = []
    for _ in range(n):
        t = time.perf_counter(); r = f(); ts.append(time.perf_counter() - t)
    return min(ts), r
t, data = best(lambda: ugv.data_from_arrays(u, y, 0.01))
print(f"data_from_arrays, 2 x (1e6 x 2) float64 (32 MB), Fortran order: {t*1e3:.1f} ms")
uc, yc = np.ascontiguousarray(u), np.ascontiguousarray(y)
t, _ = best(lambda: ugv.data_from_arrays(uc, yc, 0.01))
print(f"the same, C order (transposing copy): {t*1e3:.1f} ms")
e = data.estimation.experiments[0]
t, _ = best(lambda: e.u, 50)
print(f"Experiment.u view of 16 MB: {t*1e6:.1f} us")
tanks = ugv.load_data("data/benchmarks/cascaded_tanks/dataBenchmark.csv", ["uEst"], ["yEst"], 4.0)
model = ugv.identify(tanks, "arx").model
u1 = np.asfortranarray(u[:, :1])
t, free = best(lambda: model.simulate(u1), 3)
print(f"arx simulate on 1e6 samples: {t*1e3:.1f} ms; result owns its data: {free.flags.owndata}")
tracemalloc.start(); model.simulate(u1); peak = tracemalloc.get_traced_memory()[1]; tracemalloc.stop()
print(f"numpy/Python allocations during that simulate: {peak/1024:.1f} KiB (result 7812 KiB)")
t, run = best(lambda: ugv.simulate("obstacles", "smc"), 3)
print(f"simulate obstacles/smc (330 steps, NARX plant): {t*1e3:.0f} ms")
