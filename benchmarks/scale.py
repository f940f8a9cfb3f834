"""Cost against size (issue 27): time integration and harmonic balance (H = 1, 5) per point from
rest, for chains of n DOFs with k contacts and for bladed disks of 4, 12 and 24 sectors, this
engine and the issue's baseline (4a2408e) side by side in one run, with the fitted growth
exponents in n and in k and a plot of cost against n (benchmarks/results/scale.png).

The chain: n unit masses in a line, a unit spring between neighbours and from the first to
ground, viscous damping 0.02 K + 0.01 M, a unit force on the last mass; k Jenkins contacts to
ground (kd 0.3, mu_n0 0.02, slipping at resonance) at evenly spaced masses, the last one at the
tip; omega 1.01 times the first natural frequency with the contacts stuck. Its highest mode
grows with n against the first (about 4n / pi), as an FE model's does, so the time integration's
steps per period grow too. The disks: examples.bladed_disk(N) at omega 1.0, engine order 1 for 4
sectors and 3 for 12 and 24 (benchmarks/structures' disk_24, the issue's 4.4-6.5 s a point).

Each engine runs in a fresh interpreter of this Python (the baseline's tree from git), one after
the other. A point is timed once where it takes more than a second, else the median of 3.
"""

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from . import common
from .common import ROOT, write
from .first_engine import extract

BASELINE = "4a2408e"
CHAINS_N = (2, 8, 32, 64, 128, 200, 400)
CHAINS_K = (1, 4, 16)
DISKS = (4, 12, 24)
# time integration of the largest chains takes minutes a point at the baseline: skipped there
TI_MAX_N = 200
QUICK = {"n": (2, 8, 32), "k": (1, 4), "disks": (4,)}

SCRIPT = r"""
import json, sys, time
import numpy as np
import scipy.linalg
import tfd_fast as tfd
from tfd_fast import examples

cases = json.loads(sys.argv[1])
ti_max_n = int(sys.argv[2])

def chain(n, k):
    K = np.zeros((n, n))
    K[0, 0] = 1.0
    for i in range(1, n):
        K[i - 1, i - 1] += 1.0; K[i, i] += 1.0; K[i - 1, i] -= 1.0; K[i, i - 1] -= 1.0
    M = np.eye(n)
    f = np.zeros(n); f[-1] = 1.0
    at = np.unique(np.round(np.linspace(n - 1, 0, k + 1)[:k]).astype(int))
    contacts = [tfd.Contact(0.3, 0.02, 0.0, dof=int(d), name=f"c{j}") for j, d in enumerate(at)]
    Ks = K.copy()
    for d in at:
        Ks[d, d] += 0.3
    w1 = float(np.sqrt(scipy.linalg.eigh(Ks, M, eigvals_only=True)[0]))
    return tfd.Structure(M, K, C=0.02 * K + 0.01 * M, force=f, contacts=contacts, response=n - 1), 1.01 * w1

def timed(f):
    t0 = time.perf_counter(); r = f(); t = time.perf_counter() - t0
    if t < 1.0:
        ts = [t]
        for _ in range(2):
            t0 = time.perf_counter(); f(); ts.append(time.perf_counter() - t0)
        t = float(np.median(ts))
    return t, r

# every solver compiled before anything is timed (the baseline's cache starts empty)
s, omega = chain(2, 1)
tfd.steady_state(s, omega); tfd.hbm(s, omega, harmonics=1); tfd.hbm(s, omega, harmonics=5)
out = []
for case in cases:
    if case["kind"] == "chain":
        s, omega = chain(case["n"], case["k"])
    else:
        N = case["n"] // 2
        s, omega = examples.bladed_disk(N, engine_order=1 if N < 12 else 3), 1.0
    row = dict(case)
    row["omega"] = omega
    for H in (1, 5):
        t, r = timed(lambda: tfd.hbm(s, omega, harmonics=H))
        row[f"hbm{H}_s"], row[f"hbm{H}_status"], row[f"hbm{H}_amp"] = t, r.status, float(r.amp)
    if case["n"] <= ti_max_n:
        t, r = timed(lambda: tfd.steady_state(s, omega))
        row.update(ti_s=t, ti_status=r.status, ti_amp=float(r.amp), ti_steps=int(r.steps_per_period),
                   ti_periods=int(r.periods))
    out.append(row)
    print(json.dumps(row), file=sys.stderr, flush=True)
print(json.dumps(out))
"""


def _cases(quick):
    ns, ks, disks = (QUICK["n"], QUICK["k"], QUICK["disks"]) if quick else (CHAINS_N, CHAINS_K, DISKS)
    cases = [{"kind": "chain", "n": n, "k": k} for k in ks for n in ns if k <= n]
    return cases + [{"kind": "disk", "n": 2 * N, "k": N} for N in disks]


def _measure(tree, cases, ti_max_n):
    p = subprocess.run(
        [sys.executable, "-c", SCRIPT, json.dumps(cases), str(ti_max_n)],
        env={"PYTHONPATH": str(tree), "PATH": "/usr/bin:/bin"},
        cwd=tree,
        capture_output=True,
        text=True,
    )
    if p.returncode != 0:
        raise RuntimeError(p.stderr[-3000:])
    return json.loads(p.stdout.strip().splitlines()[-1])


def _exponent(rows, key, along, fixed):
    """The least-squares slope of log(seconds) against log(along) over the rows matching fixed,
    from n = 32 on (below it fixed costs dominate)."""
    pts = [
        (r[along], r[key])
        for r in rows
        if r["kind"] == "chain" and all(r[f] == v for f, v in fixed.items()) and key in r and r["n"] >= 32
    ]
    if len(pts) < 2:
        return None
    x, y = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    return float(np.polyfit(x, y, 1)[0])


def _plot(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.8), sharey=True)
    for ax, key, title in zip(
        axes, ("ti_s", "hbm1_s", "hbm5_s"), ("time integration", "HBM, H = 1", "HBM, H = 5")
    ):
        for label, style in (("this", "-"), ("baseline", ":")):
            # a colour per k, a line style per engine
            for i, k in enumerate(sorted({r["k"] for r in result[label] if r["kind"] == "chain"})):
                pts = [
                    (r["n"], r[key])
                    for r in result[label]
                    if r["kind"] == "chain" and r["k"] == k and key in r
                ]
                if pts:
                    n, s = zip(*pts)
                    ax.loglog(n, s, style, color=f"C{i}", marker="o", ms=3, label=f"{label}, k = {k}")
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("DOFs n (chain)")
        ax.grid(True, alpha=0.3, which="both")
    axes[0].set_ylabel("seconds a point, from rest")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run(quick=False):
    cases = _cases(quick)
    result = {"baseline_commit": BASELINE, "ti_max_n": TI_MAX_N}
    with tempfile.TemporaryDirectory() as tmp:
        old = extract(BASELINE, Path(tmp) / BASELINE)
        result["this"] = _measure(ROOT, cases, TI_MAX_N)
        result["baseline"] = _measure(old, cases, TI_MAX_N)
    result["exponents"] = {
        label: {
            key: {f"n (k = {k})": _exponent(result[label], key, "n", {"k": k}) for k in CHAINS_K}
            for key in ("ti_s", "hbm1_s", "hbm5_s")
        }
        for label in ("this", "baseline")
    }
    Path(common.RESULTS).mkdir(parents=True, exist_ok=True)
    _plot(result, Path(common.RESULTS) / "scale.png")
    return write("scale", result), result


def _cell(row, key):
    return f"{row[key] * 1e3:.3g}" if key in row else ""


def summary(result):
    base = {(r["kind"], r["n"], r["k"]): r for r in result["baseline"]}
    rows = [
        "![cost against size](scale.png)",
        "",
        "| model | n | k | TI ms (steps/period) | baseline | HBM H=1 ms | baseline | HBM H=5 ms | baseline | statuses |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in result["this"]:
        b = base.get((r["kind"], r["n"], r["k"]), {})
        ti = f"{_cell(r, 'ti_s')} ({r['ti_steps']})" if "ti_s" in r else ""
        statuses = ", ".join(
            sorted({r.get(k) for k in ("ti_status", "hbm1_status", "hbm5_status") if k in r})
        )
        rows.append(
            f"| {r['kind']} | {r['n']} | {r['k']} | {ti} | {_cell(b, 'ti_s')} | {_cell(r, 'hbm1_s')} | "
            f"{_cell(b, 'hbm1_s')} | {_cell(r, 'hbm5_s')} | {_cell(b, 'hbm5_s')} | {statuses} |"
        )
    rows.append("")
    for label in ("this", "baseline"):
        ex = result["exponents"][label]
        parts = [
            f"{key[:-2]} " + ", ".join(f"{v:.2f} ({c})" for c, v in e.items() if v is not None)
            for key, e in ex.items()
        ]
        name = "this engine" if label == "this" else f"baseline {result['baseline_commit']}"
        rows.append(f"Growth exponent in n from n = 32 ({name}): " + "; ".join(parts) + ".")
        rows.append("")
    rows.append(f"Time integration is measured up to n = {result['ti_max_n']}.")
    return "\n".join(rows)
