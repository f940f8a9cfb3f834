"""Harmonic balance of general structures (issue 10): time per point (H = 1, 5) for the 3-DOF
blade (one and two contacts), the 4-sector and the 24-sector bladed disk, dense against
condensed Newton solves, and tfd-fast against pyHarm on the 4-sector disk at equal harmonics.

On request: ``python -m benchmarks hbm_structures`` (pyHarm goes through benchmarks/peer_pyharm's
separate venv; install once, minutes).
"""

import json
import tempfile
import time
from pathlib import Path

import numpy as np

import tfd_fast as tfd
from tfd_fast.system.examples import bladed_disk, cantilever_blade

from . import peer_pyharm as peer
from .common import timings, write

CASES = {
    "blade_tip": lambda: cantilever_blade(),
    "blade_tip_mid": lambda: cantilever_blade(dampers=("tip", "mid")),
    "disk_4": lambda: bladed_disk(4, engine_order=1),
    "disk_24": lambda: bladed_disk(24, engine_order=3),
}
OMEGA = 1.0
HARMONICS = (1, 5)
SWEEP = OMEGA + 0.01 * np.arange(5)
PEER_OMEGAS = (0.95, 1.0, 1.05)
PEER_CONFIGS = ((1, 64), (1, 256), (5, 64), (5, 256))  # (harmonics, pyHarm time samples)
PEER_SCRIPT = Path(__file__).resolve().parent / "peer" / "run_pyharm_structure.py"


def per_point(s, H, repeats):
    row = {"ndof": s.ndof, "contacts": len(s.contacts), "harmonics": H, "omega": OMEGA}
    for label, condense in (("auto", None), ("dense", False), ("condensed", True)):
        r = tfd.hbm(s, OMEGA, harmonics=H, condense=condense)
        row[label] = {
            "seconds": timings(lambda: tfd.hbm(s, OMEGA, harmonics=H, condense=condense), repeats),
            "status": r.status,
            "newton_iterations": r.periods,
            "amp": r.amp,
        }
    t0 = time.perf_counter()
    sweep = tfd.hbm_sweep(s, SWEEP, harmonics=H)
    row["sweep_seconds_per_point"] = (time.perf_counter() - t0) / len(SWEEP)
    row["sweep_status"] = [x.status for x in sweep]
    return row


def run_pyharm(s, timeout=1800):
    """pyHarm on structure s (every contact between two DOFs or to ground, mu_gamma = 0)."""
    a = s.arrays()
    if np.any(a.contact_params[:, 2] != 0.0):
        return {"ok": False, "stage": "setup", "reason": "pyHarm's Jenkins has a constant limit"}
    pairs = []
    for w in a.W:
        plus, minus = np.flatnonzero(w == 1.0), np.flatnonzero(w == -1.0)
        if len(plus) != 1 or len(minus) > 1 or np.count_nonzero(w) != 1 + len(minus):
            return {"ok": False, "stage": "setup", "reason": f"weights {w} are no node pair"}
        pairs.append((plus[0], minus[0] if len(minus) else -1))
    deadline = time.monotonic() + timeout
    with tempfile.TemporaryDirectory(prefix="tfd-peer-structure-") as work:
        work = Path(work)
        (work / "home").mkdir()
        env = peer._peer_env(work / "home")
        reused, install_seconds, failure = peer._install(deadline, timeout, env, work)
        if failure:
            return failure
        np.savez(
            work / "in.npz",
            M=a.M,
            C=a.C,
            K=a.K,
            force=s.force,
            pairs=np.array(pairs),
            kd=a.contact_params[:, 0],
            mu_n0=a.contact_params[:, 1],
            omegas=np.array(PEER_OMEGAS),
            configs=np.array(PEER_CONFIGS),
            repeats=3,
        )
        try:
            rc, out, err = peer._call(
                [peer._python(), PEER_SCRIPT, work / "in.npz", work / "out.json"],
                deadline,
                cwd=work,
                env=env,
                budget=timeout,
            )
        except peer._Timeout as exc:
            return peer._fail("run", str(exc))
        if rc != 0:
            return peer._fail("run", f"rc {rc}: {peer._tail(err) or peer._tail(out)}")
        return {
            "ok": True,
            **json.loads((work / "out.json").read_text()),
            "setup": {
                "requirement": peer.REQUIREMENT,
                "reused_venv": reused,
                "install_seconds": install_seconds,
            },
        }


def against_pyharm(quick):
    s = CASES["disk_4"]()
    res = run_pyharm(s)
    if not res.get("ok"):
        return res
    for p in res["points"]:
        r = tfd.hbm(s, p["omega"], harmonics=p["harmonics"])
        p["tfd_seconds"] = timings(
            lambda: tfd.hbm(s, p["omega"], harmonics=p["harmonics"]), 3 if quick else 10
        )["median"]
        p["tfd_amps"] = r.amps.tolist()
        p["tfd_status"] = r.status
        if p["converged"] and p["seconds_median"]:
            p["ratio"] = p["seconds_median"] / p["tfd_seconds"]
            p["amp_rel_diff"] = float(np.max(np.abs(np.array(p["amps"]) - r.amps) / r.amps))
    return res


def run(quick=False):
    repeats = 2 if quick else 7
    for make in CASES.values():  # compile
        tfd.hbm(make(), OMEGA, harmonics=1)
    table = {
        f"{name} H={H}": per_point(make(), H, repeats) for name, make in CASES.items() for H in HARMONICS
    }
    result = {"per_point": table, "pyharm_disk_4": against_pyharm(quick), "targets": {"pyharm_ratio": 10.0}}
    return write("hbm_structures", result), result


def summary(result):
    lines = [
        "| structure | n | k | H | auto (ms) | dense (ms) | condensed (ms) | Newton it. | "
        "sweep (ms/point) | status |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for label, r in result["per_point"].items():
        ms = {key: r[key]["seconds"]["median"] * 1e3 for key in ("auto", "dense", "condensed")}
        lines.append(
            f"| {label.split()[0]} | {r['ndof']} | {r['contacts']} | {r['harmonics']} | "
            f"{ms['auto']:.2f} | {ms['dense']:.2f} | {ms['condensed']:.2f} | "
            f"{r['auto']['newton_iterations']} | {r['sweep_seconds_per_point'] * 1e3:.2f} "
            f"| {r['auto']['status']} |"
        )
    peer_res = result["pyharm_disk_4"]
    lines.append("")
    if not peer_res.get("ok"):
        lines.append(f"pyHarm: not run ({peer_res.get('stage')}: {peer_res.get('reason')})")
        return "\n".join(lines)
    lines += [
        f"pyHarm {peer_res['pyharm_version']} against tfd-fast HBM on the 4-sector disk "
        "(8 DOFs, 4 under-platform dampers, engine order 1), each point independent:",
        "",
        "| omega | H | pyHarm samples | pyHarm s | tfd-fast s | ratio | max amp rel. diff | |",
        "|---|---|---|---|---|---|---|---|",
    ]
    ratios = {}
    for p in peer_res["points"]:
        if "ratio" not in p:
            lines.append(
                f"| {p['omega']} | {p['harmonics']} | {p['samples']} | - | "
                f"{p['tfd_seconds']:.5f} | - | - | {p['message'][:80]} |"
            )
            continue
        ratios.setdefault(p["harmonics"], []).append(p["ratio"])
        lines.append(
            f"| {p['omega']} | {p['harmonics']} | {p['samples']} | "
            f"{p['seconds_median']:.4f} | {p['tfd_seconds']:.5f} | {p['ratio']:.0f} | "
            f"{p['amp_rel_diff']:.1e} | |"
        )
    lines.append("")
    for H, rs in ratios.items():
        med = float(np.median(rs))
        lines.append(
            f"- H = {H}: median ratio {med:.0f}x (target >= 10x: {'met' if med >= 10 else 'not met'})"
        )
    return "\n".join(lines)
