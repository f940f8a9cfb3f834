"""Harmonic balance of general structures (issue 10): time per point (H = 1, 5) for the 3-DOF
blade (one and two contacts), the 4-sector and the 24-sector bladed disk, dense against
condensed Newton solves, and tfd-fast against pyHarm on the 4-sector and the 24-sector disk at
equal harmonics (PEER_CASES).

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
# One thread for BLAS, OpenMP and XLA in pyHarm's process: the single-process timings of the
# 24-sector disk on a shared machine.
PYHARM_ONE_THREAD = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "XLA_FLAGS": "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1",
}
PEER_CASES = {
    # disk_4: all points in one pyHarm process, the environment as it is (as recorded before).
    "disk_4": {
        "configs": PEER_CONFIGS,
        "point_timeout": None,
        "env": {},
        "target": 10.0,
        "label": "the 4-sector disk (8 DOFs, 4 under-platform dampers, engine order 1)",
    },
    # disk_24 (issue 27 item 4: >= 20x): one pyHarm process per point, each with its timeout,
    # one thread.
    "disk_24": {
        "configs": PEER_CONFIGS,
        "point_timeout": 300.0,
        "env": PYHARM_ONE_THREAD,
        "target": 20.0,
        "label": "the 24-sector disk (48 DOFs, 24 under-platform dampers, engine order 3)",
    },
}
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


def run_pyharm(s, timeout=1800, omegas=PEER_OMEGAS, configs=PEER_CONFIGS, env=None):
    """pyHarm on structure s (every contact between two DOFs or to ground, mu_gamma = 0) at
    every omega of ``omegas`` for every (harmonics, samples) of ``configs``, in one process
    that gets ``timeout`` seconds (install included); ``env``: variables set in its
    environment on top of this one's."""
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
        env = {**peer._peer_env(work / "home"), **(env or {})}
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
            omegas=np.array(omegas),
            configs=np.array(configs),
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


def pyharm_point_by_point(s, configs, point_timeout, env):
    """run_pyharm on s once per point (each its own process and ``point_timeout`` seconds), in
    the order of run_pyharm's points; a point whose run failed or timed out is kept as not
    converged, with the reason as its message. Stops at a failed install or import."""
    res, points = None, []
    for H, samples in configs:
        for omega in PEER_OMEGAS:
            t0 = time.monotonic()
            one = run_pyharm(s, point_timeout, omegas=(omega,), configs=((H, samples),), env=env)
            if not one.get("ok") and one.get("stage") in ("setup", "install", "import"):
                return one
            if one.get("ok"):
                res = res or one
                points += one["points"]
            else:
                points.append(_failed_point(omega, H, samples, f"{one['stage']}: {one['reason']}"))
            points[-1]["process_seconds"] = time.monotonic() - t0
    if res is None:
        return {"ok": False, "stage": "run", "reason": "no pyHarm point ran", "points": points}
    return {**res, "points": points, "point_timeout": point_timeout, "env": env}


def _failed_point(omega, H, samples, message):
    """A point of run_pyharm's form for a pyHarm process that gave none."""
    return {
        "omega": omega,
        "harmonics": H,
        "samples": samples,
        "amps": None,
        "seconds_median": None,
        "seconds_all": [],
        "converged": False,
        "message": message,
    }


def add_tfd(s, p, repeats):
    """tfd-fast's HBM at pyHarm's point p (omega, harmonics): its warm median seconds over
    ``repeats`` calls, amplitudes and status, and, where pyHarm converged, the time ratio
    pyHarm / tfd-fast and the largest relative amplitude difference over the DOFs."""
    r = tfd.hbm(s, p["omega"], harmonics=p["harmonics"])
    p["tfd_seconds"] = timings(lambda: tfd.hbm(s, p["omega"], harmonics=p["harmonics"]), repeats)["median"]
    p["tfd_amps"] = r.amps.tolist()
    p["tfd_status"] = r.status
    if p["converged"] and p["seconds_median"]:
        p["ratio"] = p["seconds_median"] / p["tfd_seconds"]
        p["amp_rel_diff"] = float(np.max(np.abs(np.array(p["amps"]) - r.amps) / r.amps))


def against_pyharm(quick, case="disk_4"):
    """pyHarm against tfd-fast on the structure CASES[case] as PEER_CASES[case] says."""
    spec = PEER_CASES[case]
    s = CASES[case]()
    if spec["point_timeout"] is None:
        res = run_pyharm(s, configs=spec["configs"], env=spec["env"])
    else:
        res = pyharm_point_by_point(s, spec["configs"], spec["point_timeout"], spec["env"])
    if not res.get("ok"):
        return res
    for p in res["points"]:
        add_tfd(s, p, 3 if quick else 10)
    return res


def run(quick=False):
    repeats = 2 if quick else 7
    for make in CASES.values():  # compile
        tfd.hbm(make(), OMEGA, harmonics=1)
    table = {
        f"{name} H={H}": per_point(make(), H, repeats) for name, make in CASES.items() for H in HARMONICS
    }
    result = {
        "per_point": table,
        **{f"pyharm_{case}": against_pyharm(quick, case) for case in PEER_CASES},
        "targets": {"pyharm_ratio": 10.0, "pyharm_ratio_disk_24": PEER_CASES["disk_24"]["target"]},
    }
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
    for case in PEER_CASES:
        if f"pyharm_{case}" in result:
            lines += [""] + peer_summary(result[f"pyharm_{case}"], case)
    return "\n".join(lines)


def peer_summary(peer_res, case):
    """Lines of the pyHarm against tfd-fast table of one PEER_CASES structure, and the median
    ratio per H against the case's target."""
    spec = PEER_CASES[case]
    if not peer_res.get("ok"):
        return [f"pyHarm on {spec['label']}: not run ({peer_res.get('stage')}: {peer_res.get('reason')})"]
    lines = [
        f"pyHarm {peer_res['pyharm_version']} against tfd-fast HBM on {spec['label']}, each point "
        "independent:",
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
    target = spec["target"]
    for H, rs in ratios.items():
        med = float(np.median(rs))
        lines.append(
            f"- H = {H}: median ratio {med:.0f}x "
            f"(target >= {target:.0f}x: {'met' if med >= target else 'not met'})"
        )
    return lines
