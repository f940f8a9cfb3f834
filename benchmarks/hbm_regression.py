"""HBM results of two engines on the paper's grids, dumped and compared field by field.

    PYTHONPATH=<old checkout> python benchmarks/hbm_regression.py dump old.pkl
    PYTHONPATH=.              python benchmarks/hbm_regression.py dump new.pkl
    python benchmarks/hbm_regression.py compare old.pkl new.pkl

``dump`` imports whichever tfd_fast is first on the path, so one function serves both engines
(the keyword calls it makes are accepted by the engine at 75f1ceb too).
"""

import math
import pickle
import sys
import time

import numpy as np


def dump(path):
    import tfd_fast as tfd

    FIELDS = (
        "omega amp offset amp_h1 phase amp_tuner offset_tuner e_input e_viscous e_friction "
        "stick_fraction always_stuck status residual periods"
    ).split()
    FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1)
    MU = (-0.2, 0.1, 0.5, 1.0, 2.0, 5.0)
    lines = []
    for g, step in ((0.1, 0.01), (0.6, 0.01), (0.01, 0.0025), (0.6, 0.0025)):
        om = np.round(np.arange(0.92, 1.04 + 1e-9, step), 6)
        for mu in MU:
            lines.append((f"one g={g} mu={mu} step={step}", tfd.OneDof(**FIG4, mu_n0=mu, mu_gamma=g), om, 1))
    for c in (0.01, 0.1):
        om = np.round(np.arange(0.4, 1.6 + 1e-9, 0.0025), 6)
        lines.append(
            (f"bare c={c}", tfd.OneDof(m=1.0, c=c, k=0.9, f0=1.0, kd=0.1, mu_n0=-1.0, mu_gamma=0.0), om, 1)
        )
    FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_gamma=0.01)
    for mu in (0.5, 1.0, 2.0):
        for H in (1, 3, 7):
            lines.append(
                (
                    f"tun mu={mu} H={H}",
                    tfd.Tunable(**FIG11, mu_n0=mu),
                    np.round(np.arange(0.6, 1.4001, 0.01), 2),
                    H,
                )
            )
    for H in (3, 7, 15):
        lines.append(
            (
                f"one strong H={H}",
                tfd.OneDof(**FIG4, mu_n0=0.5, mu_gamma=0.6),
                np.round(np.arange(0.92, 1.04001, 0.01), 2),
                H,
            )
        )
    out = {}
    t0 = time.perf_counter()
    for name, model, om, H in lines:
        for d in ("up", "down"):
            rs = tfd.hbm_sweep(model, om, harmonics=H, direction=d)
            out[(name, d)] = [{f: getattr(r, f) for f in FIELDS} | {"state": r.state} for r in rs]
        # independent points (no seed)
        out[(name, "points")] = [
            {f: getattr(r, f) for f in FIELDS} | {"state": r.state}
            for r in (tfd.hbm(model, w, harmonics=H) for w in om[::4])
        ]
    FOLD = tfd.Tunable(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_n0=0.3, mu_gamma=0.6)
    b = tfd.hbm_branch(FOLD, 0.7, 0.9, harmonics=7)
    out[("fold", "branch")] = [{f: getattr(r, f) for f in FIELDS} | {"state": r.state} for r in b.points]
    out[("fold", "turning")] = list(b.turning_points)
    print("seconds", time.perf_counter() - t0, "lines", len(lines), file=sys.stderr)
    pickle.dump(out, open(path, "wb"))


def compare(path_old, path_new):
    old = pickle.load(open(path_old, "rb"))
    new = pickle.load(open(path_new, "rb"))
    worst = {}
    bad = 0
    npts = 0
    for key in old:
        if key[1] == "turning":
            if old[key] != new[key]:
                print("turning differ", old[key], new[key])
                bad += 1
            continue
        if len(old[key]) != len(new[key]):
            print("len differ", key, len(old[key]), len(new[key]))
            bad += 1
            continue
        for a, b in zip(old[key], new[key]):
            npts += 1
            for f, va in a.items():
                vb = b[f]
                if f == "state":
                    va, vb = np.asarray(va), np.asarray(vb)
                    sc = max(np.max(np.abs(va)), 1e-300)
                    e = float(np.max(np.abs(va - vb)) / sc) if va.shape == vb.shape else math.inf
                elif va is None or vb is None:
                    e = 0.0 if va is vb else math.inf
                elif isinstance(va, (str, bool, np.bool_)) or f in ("periods",):
                    e = 0.0 if va == vb else math.inf
                    if f == "periods":
                        e = abs(va - vb)
                elif f == "residual":
                    e = 0.0 if (va <= 1e-10) == (vb <= 1e-10) else math.inf
                else:
                    e = abs(va - vb) / max(abs(va), 1.0) if not (math.isnan(va) and math.isnan(vb)) else 0.0
                if e > worst.get(f, (0,))[0]:
                    worst[f] = (e, key, a["omega"], va, vb)
                if f not in ("periods",) and e > 1e-9:
                    bad += 1
    print("points", npts, "bad", bad)
    for f, w in worst.items():
        print(f"{f:15s} {w[0]:.2e} {w[1]} {w[2]} {w[3]!r} {w[4]!r}")


if __name__ == "__main__":
    if sys.argv[1] == "dump":
        dump(sys.argv[2])
    else:
        compare(sys.argv[2], sys.argv[3])
