"""A quick side-by-side of the per-point cost (not a recorded benchmark): 100 points from rest,
along a sweep and by HBM (3 harmonics), one-DOF and tunable, median of 5 loops; and the
24-sector disk's HBM point at H = 5 (median of 7), the scale benchmark's largest disk.

    python benchmarks/quick_side_by_side.py                        # this checkout
    PYTHONPATH=/path/to/other/worktree python benchmarks/quick_side_by_side.py

Run both in turn, twice, interleaved: the shared host's speed moves by 2x within minutes.
"""

import statistics
import time

import numpy as np

import tfd_fast as tfd

one = tfd.OneDof(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_n0=1.0, mu_gamma=0.1)
tun = tfd.Tunable(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.09, kd1=0.01, md=0.111, mu_n0=2.0, mu_gamma=0.01)
w = np.linspace(0.9, 1.05, 100)


def rest(m):
    t = time.perf_counter()
    for x in w:
        tfd.steady_state(m, float(x))
    return (time.perf_counter() - t) / len(w)


def sweep(m):
    t = time.perf_counter()
    tfd.sweep(m, w)
    return (time.perf_counter() - t) / len(w)


def hbm(m):
    t = time.perf_counter()
    for x in w:
        tfd.hbm(m, float(x), harmonics=3)
    return (time.perf_counter() - t) / len(w)


for f in (rest, sweep, hbm):
    for m in (one, tun):
        f(m)
out = {}
for f in (rest, sweep, hbm):
    for name, m in (("one_dof", one), ("tunable", tun)):
        out[f"{f.__name__} {name}"] = statistics.median(f(m) for _ in range(5)) * 1e6
disk = tfd.examples.bladed_disk(24, engine_order=3)
tfd.hbm(disk, 1.0, harmonics=5)
times = []
for _ in range(7):
    t = time.perf_counter()
    tfd.hbm(disk, 1.0, harmonics=5)
    times.append(time.perf_counter() - t)
out["hbm disk24 H5"] = statistics.median(times) * 1e6
print(" ".join(f"{k}={v:.1f}us" for k, v in out.items()))
