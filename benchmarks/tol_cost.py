"""The cost of the step-based HBM stopping test (issue 16, one meaning of tol): this tree against
another checkout (main before the change), alternated in one run so that both see the same
machine load. Not in the suite (it needs the other tree):

    git archive <main commit> | tar -x -C /tmp/tol-base
    python -m benchmarks.tol_cost /tmp/tol-base      # writes benchmarks/results/tol_cost.json

Per tree: the one-term Figs. 4 + 5 grid of benchmarks.hbm (156 points, natural continuation),
the 7-harmonic tunable sweep (81 points), hbm_branch of the tunable system at 3 harmonics over
0.6..1.4, and a 30-amplitude nonlinear mode at 3 harmonics: seconds (median, min of repeats),
converged points and Newton iterations.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROUNDS = 2
REPEATS = {"grid": 7, "tunable7": 5, "branch3": 3, "mode3": 3}


def _timed(fn, repeats):
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return {"median": sorted(ts)[len(ts) // 2], "min": min(ts)}


def measure():
    """The figures of the tree on PYTHONPATH (run in that tree's root)."""
    import numpy as np

    import tfd_fast as tfd
    from benchmarks import hbm as B

    tun = tfd.Tunable(**B.FIG11, mu_n0=1.0)
    cases = {
        "grid": lambda: [
            r
            for g in (0.1, 0.6)
            for mu in B.MU_N0
            for r in tfd.hbm_sweep(tfd.OneDof(**B.FIG4, mu_n0=mu, mu_gamma=g), B.OMEGA, harmonics=1)
        ],
        "tunable7": B.tunable_sweep,
        "branch3": lambda: tfd.hbm_branch(tun, 0.6, 1.4, harmonics=3).points,
        "mode3": lambda: tfd.nonlinear_mode(tun, np.geomspace(1e-3, 3, 30), harmonics=3),
    }
    out = {}
    for name, fn in cases.items():
        res = fn()  # compiles on the first call
        if name == "mode3":
            out[name] = {
                "points": len(res.amps),
                "ok": int(res.converged.sum()),
                "iterations": int(res.iterations.sum()),
            }
        else:
            out[name] = {
                "points": len(res),
                "ok": sum(r.converged for r in res),
                "iterations": int(sum(r.periods for r in res)),
                "max_residual": max(r.residual for r in res),
            }
        out[name]["seconds"] = _timed(fn, REPEATS[name])
    out["grid"]["points_per_second"] = out["grid"]["points"] / out["grid"]["seconds"]["median"]
    return out


def _run(tree):
    env = {**os.environ, "PYTHONPATH": str(tree)}
    p = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--measure"],
        cwd=tree,
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return json.loads(p.stdout.strip().splitlines()[-1])


def main(base):
    from .common import RESULTS, machine

    here = Path(__file__).resolve().parents[1]
    rounds = [{"base": _run(Path(base).resolve()), "this": _run(here)} for _ in range(ROUNDS)]
    result = {
        "benchmark": "tol_cost",
        "command": f"python -m benchmarks.tol_cost {base}",
        "machine": machine(),
        "base_tree": str(base),
        "rounds": rounds,
    }
    (RESULTS / "tol_cost.json").write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    if sys.argv[1:] == ["--measure"]:
        print(json.dumps(measure()))
    else:
        main(sys.argv[1])
