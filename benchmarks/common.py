"""What every benchmark records: the machine, the versions, the commit, and timings as
min/median/max over repeats."""

import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numba
import numpy as np

import tfd_fast

RESULTS = Path(__file__).parent / "results"
ROOT = Path(__file__).resolve().parents[1]


def machine():
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT
    ).stdout.strip()
    dirty = subprocess.run(
        ["git", "status", "--porcelain", "--", "tfd_fast"], capture_output=True, text=True, cwd=ROOT
    ).stdout
    cpu = platform.processor() or platform.machine()
    try:
        cpu = next(
            line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")
        )
    except (OSError, StopIteration):
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "tfd_fast": tfd_fast.__version__,
        "commit": commit + ("+dirty" if dirty else ""),
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def timings(fn, repeats):
    """min/median/max seconds of ``fn()`` over ``repeats`` calls."""
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return stats(ts)


def stats(ts):
    ts = np.asarray(ts, dtype=float)
    return {
        "min": float(ts.min()),
        "median": float(np.median(ts)),
        "max": float(ts.max()),
        "repeats": int(ts.size),
    }


def write(name, payload):
    """Write benchmarks' JSON into RESULTS (set by __main__: --results, or a temporary folder
    for --quick)."""
    results = globals()["RESULTS"]
    results.mkdir(parents=True, exist_ok=True)
    payload = {
        "benchmark": name,
        "command": "python -m benchmarks " + " ".join(sys.argv[1:]),
        "machine": machine(),
        **payload,
    }
    path = results / f"{name}.json"
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(payload, indent=2))
    tmp.replace(path)
    return path
