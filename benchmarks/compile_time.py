"""Compile time: the first steady state (and the first HBM) of a fresh process with an empty JIT
cache, and the same with the cache that run left behind (numba's cache=True)."""

import json
import os
import subprocess
import sys
import tempfile

from .common import ROOT, write

SCRIPT = """
import json, time
t0 = time.perf_counter()
import tfd_fast as tfd
t1 = time.perf_counter()
m = tfd.OneDof(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_n0=1.0, mu_gamma=0.1)
tfd.steady_state(m, 0.98)
t2 = time.perf_counter()
tfd.hbm(m, 0.98, harmonics=3)
t3 = time.perf_counter()
tfd.steady_state(m, 0.99)
t4 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "first_steady_state": t2 - t1, "first_hbm": t3 - t2,
                  "second_steady_state": t4 - t3}))
"""


def _once(cache):
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    p = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, cwd=ROOT, capture_output=True, text=True, check=True
    )
    return json.loads(p.stdout.strip().splitlines()[-1])


def run(quick=False):
    with tempfile.TemporaryDirectory() as cache:
        cold = _once(cache)
        warm = _once(cache)
    result = {"cold_cache": cold, "warm_cache": warm}
    return write("compile", result), result


def summary(result):
    c, w = result["cold_cache"], result["warm_cache"]
    rows = ["| first call in a fresh process | empty JIT cache | warm cache (cache=True) |", "|---|---|---|"]
    for key, label in (
        ("import", "import tfd_fast"),
        ("first_steady_state", "first steady_state"),
        ("first_hbm", "first hbm (3 harmonics)"),
        ("second_steady_state", "a second steady_state"),
    ):
        rows.append(f"| {label} | {c[key]:.2f} s | {w[key]:.3f} s |")
    return "\n".join(rows)
