"""Compile time (issue 25): the first call of each public solver in a fresh process with an empty
JIT cache, then the same with the cache that run left behind; the first engine (d461800) in the
same run; where the compile time goes (numba's compile events, the kernels with the most
seconds of their own); and what bounds it: the same cold run with LLVM's optimiser off
(NUMBA_OPT=0), which leaves numba's own front end (typing and lowering).

Every run is a fresh interpreter of this Python, one after the other (the machine has 2 cores);
the load average is recorded before and after.
"""

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from .common import ROOT, write
from .first_engine import FIRST_ENGINE, extract

# the calls timed, in order: each is the first of its solver in the process (every later one
# reuses what the earlier ones compiled); the first engine has only some of them
SCRIPT = r"""
import json, sys, time
from numba.core import event

class Own(event.Listener):
    "seconds each kernel compiled for, less the kernels it compiled inside (its own share)"
    def __init__(self):
        self.stack, self.own = [], {}
    def on_start(self, e):
        f = e.data["dispatcher"].py_func
        self.stack.append([f"{f.__module__.rsplit('.', 1)[-1]}.{f.__name__}", time.perf_counter(), 0.0])
    def on_end(self, e):
        name, t0, inner = self.stack.pop()
        dt = time.perf_counter() - t0
        self.own[name] = self.own.get(name, 0.0) + dt - inner
        if self.stack:
            self.stack[-1][2] += dt

own = Own()
event.register("numba:compile", own)
t = {}
t0 = time.perf_counter()
import tfd_fast as tfd
t["import"] = time.perf_counter() - t0
m = tfd.OneDof(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_n0=1.0, mu_gamma=0.1)
calls = [
    ("steady_state", lambda: tfd.steady_state(m, 0.98)),
    ("sweep", lambda: tfd.sweep(m, [0.96, 0.97, 0.98])),
    ("time_history", lambda: tfd.time_history(m, 0.98, 2)),
    ("hbm", lambda: tfd.hbm(m, 0.98, harmonics=3)),
    ("hbm_sweep", lambda: tfd.hbm_sweep(m, [0.96, 0.98], harmonics=3)),
    ("hbm_branch", lambda: tfd.hbm_branch(m, 0.96, 1.0, harmonics=3)),
    ("nonlinear_mode", lambda: tfd.nonlinear_mode(m, [0.5, 1.0])),
    ("peak", lambda: tfd.peak(m, (0.95, 1.0))),
    ("second_steady_state", lambda: tfd.steady_state(m, 0.99)),
]
for name, call in calls:
    if name != "second_steady_state" and not hasattr(tfd, name):
        continue
    t0 = time.perf_counter()
    try:
        call()
    except TypeError:  # the first engine's signature differs: not timed
        continue
    t[name] = time.perf_counter() - t0
top = sorted(own.own.items(), key=lambda kv: -kv[1])[:12]
print(json.dumps({"seconds": t, "kernels": dict(top), "compiled": sum(own.own.values())}))
"""


def _once(tree, cache, opt=None):
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(tree)}
    env.pop("NUMBA_OPT", None)
    if opt is not None:
        env["NUMBA_OPT"] = str(opt)
    p = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, cwd=tree, capture_output=True, text=True, check=True
    )
    return json.loads(p.stdout.strip().splitlines()[-1])


def run(quick=False):
    load = {"before": os.getloadavg()}
    result = {}
    with tempfile.TemporaryDirectory() as tmp:
        first = Path(tmp) / FIRST_ENGINE
        extract(FIRST_ENGINE, first)
        for label, tree in (("this", ROOT), ("first_engine", first)):
            cache = tempfile.mkdtemp(dir=tmp)
            result[label] = {"cold_cache": _once(tree, cache), "warm_cache": _once(tree, cache)}
        if not quick:
            result["this"]["cold_cache_llvm_off"] = _once(ROOT, tempfile.mkdtemp(dir=tmp), opt=0)
    load["after"] = os.getloadavg()
    result["load_average"] = load
    result["first_engine_commit"] = FIRST_ENGINE
    return write("compile", result), result


def summary(result):
    this, first = result["this"], result["first_engine"]
    off = this.get("cold_cache_llvm_off")
    rows = [
        "| first call in a fresh process | empty JIT cache | warm cache | empty cache, LLVM optimiser off "
        f"| first engine {result['first_engine_commit']}, empty cache |",
        "|---|---|---|---|---|",
    ]
    for key in this["cold_cache"]["seconds"]:
        cells = [f"{this['cold_cache']['seconds'][key]:.2f} s", f"{this['warm_cache']['seconds'][key]:.3f} s"]
        cells.append(f"{off['seconds'][key]:.2f} s" if off and key in off["seconds"] else "")
        old = first["cold_cache"]["seconds"].get(key)
        cells.append(f"{old:.2f} s" if old is not None else "(none)")
        rows.append(f"| {key} | " + " | ".join(cells) + " |")
    load = result["load_average"]
    rows.append("")
    rows.append(
        f"Load average (1, 5, 15 min) {', '.join(f'{x:.2f}' for x in load['before'])} before, "
        f"{', '.join(f'{x:.2f}' for x in load['after'])} after. Compiling, this engine: "
        f"{this['cold_cache']['compiled']:.0f} s in numba's compile events"
        + (f", {off['compiled']:.0f} s of them with LLVM's optimiser off" if off else "")
        + "; the kernels with the most seconds of their own: "
        + ", ".join(f"{k} {v:.1f} s" for k, v in list(this["cold_cache"]["kernels"].items())[:8])
        + "."
    )
    return "\n".join(rows)
