"""Harmonic balance before and after (issue 26): points converged / total and the cost per point
on the paper's grids, a structure and the tunable design's peaks, for two engines side by side.

    python -m benchmarks.hbm_convergence OLD_CHECKOUT [--rounds 3]

OLD_CHECKOUT is a worktree of the engine to compare (git worktree add /tmp/old <commit>). Each
engine runs in its own process (PYTHONPATH), the rounds interleaved; the new one twice, with
the stability verdict (the default) and without (stability=False: the same work as before).
Writes benchmarks/results/hbm_convergence.json; medians over the rounds.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.09, kd1=0.01, md=0.111, mu_gamma=0.01)
TUNED = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.09, kd1=0.01, mu_n0=2.0, mu_gamma=0.01)


def _grids(tfd, np):
    """(name, [(model, omegas, harmonics)]) of each grid."""
    fig45 = [
        (tfd.OneDof(**FIG4, mu_n0=mu, mu_gamma=g), np.round(np.arange(0.92, 1.0401, 0.01), 2), 1)
        for g in (0.1, 0.6)
        for mu in (-0.2, 0.1, 0.5, 1.0, 2.0, 5.0)
    ]
    fig11 = [
        (tfd.Tunable(**FIG11, mu_n0=mu), np.round(np.arange(0.6, 1.4001, 0.02), 2), H)
        for mu in (-0.2, 1.0, 2.0, 5.0, 10.0)
        for H in (1, 5)
    ]
    blade = tfd.examples.cantilever_blade(dampers=("tip", "mid"), mu_n0=0.5, mu_gamma=0.3)
    structure = [(blade, np.round(np.arange(0.8, 1.3001, 0.01), 2), 5)]
    return [
        ("fig04/05 one-term", fig45),
        ("fig11 H=1 and H=5", fig11),
        ("3-DOF blade, 2 contacts, H=5", structure),
    ]


def measure(stability):
    """One engine's numbers (this process's tfd_fast)."""
    import math

    import numpy as np

    import tfd_fast as tfd

    print("engine", tfd.__file__, file=sys.stderr)
    kw = {} if stability is None else {"stability": stability}
    out = {}
    for name, lines in _grids(tfd, np):
        for model, w, H in lines[:1]:  # compile and warm
            tfd.hbm_sweep(model, w[:3], harmonics=H, **kw)
        t0, ok, total = time.perf_counter(), 0, 0
        for model, w, H in lines:
            for direction in ("up", "down"):
                rs = tfd.hbm_sweep(model, w, harmonics=H, direction=direction, **kw)
                ok += sum(r.status == "ok" for r in rs)
                total += len(rs)
        out[name] = {"ok": ok, "points": total, "us_per_point": (time.perf_counter() - t0) / total * 1e6}
    model = tfd.Tunable(**TUNED, md=tfd.tuned_md(math.sqrt(0.9), 0.1))
    t0 = time.perf_counter()
    p = tfd.peak(model, (0.6, 1.4), method="hbm", harmonics=1)
    out["tunable design peaks (hbm, H=1)"] = {
        "ok": sum(q.status == "ok" for q in p.peaks),
        "points": len(p.peaks),
        "seconds": time.perf_counter() - t0,
        "peaks": [[q.omega, q.amp, q.status] for q in p.peaks],
    }
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("old")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    here = str(Path(__file__).resolve().parents[1])
    engines = {"old": (args.old, "None"), "new": (here, "True"), "new, stability=False": (here, "False")}
    runs = {label: [] for label in engines}
    for _ in range(args.rounds):
        for label, (path, stability) in engines.items():
            # this file by its path (the other checkout has a benchmarks package of its own),
            # that checkout's tfd_fast first on the path
            code = (
                "import importlib.util, json; "
                f"spec = importlib.util.spec_from_file_location('hbm_convergence', {__file__!r}); "
                "m = importlib.util.module_from_spec(spec); spec.loader.exec_module(m); "
                f"print(json.dumps(m.measure({stability})))"
            )
            env = dict(os.environ, PYTHONPATH=path)
            # run outside the checkout: python -c puts the working directory first on the path
            done = subprocess.run(
                [sys.executable, "-c", code],
                env=env,
                cwd=tempfile.gettempdir(),
                capture_output=True,
                text=True,
            )
            if done.returncode:
                raise SystemExit(f"{label}: {done.stderr}")
            runs[label].append(json.loads(done.stdout.strip().splitlines()[-1]))
    result = {}
    for label, rs in runs.items():
        result[label] = {}
        for grid in rs[0]:
            row = dict(rs[0][grid])
            for key in ("us_per_point", "seconds"):
                if key in row:
                    row[key] = statistics.median(r[grid][key] for r in rs)
            result[label][grid] = row
    record = {"command": "python -m benchmarks.hbm_convergence " + args.old, "rounds": args.rounds, **result}
    Path(here, "benchmarks", "results", "hbm_convergence.json").write_text(
        json.dumps(record, indent=1) + "\n"
    )
    for label, grids in result.items():
        for grid, row in grids.items():
            cost = (
                f"{row['us_per_point']:.0f} us/point" if "us_per_point" in row else f"{row['seconds']:.2f} s"
            )
            print(f"{label:22s} {grid:34s} {row['ok']}/{row['points']} ok, {cost}")


if __name__ == "__main__":
    main()
