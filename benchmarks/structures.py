"""Time integration of general structures (issue 10): time per converged point for the 3-DOF
blade (one and two contacts), the 4-sector and the 24-sector bladed disk (one under-platform
damper per blade), from rest and along an up-sweep, and against the event-driven scipy
reference (tests/reference.py: DOP853 per contact-state combination with located events, a
graze check and Newton on the period map; both agree to about 1e-10 in the amplitudes).

On request (it takes minutes): ``python -m benchmarks structures``.
"""

import sys
import time
from pathlib import Path

import numpy as np

import tfd_fast as tfd
from tfd_fast.system.examples import bladed_disk, cantilever_blade

from .common import timings, write

CASES = {
    "blade_tip": (lambda: cantilever_blade(), 1.0),
    "blade_tip_mid": (lambda: cantilever_blade(dampers=("tip", "mid")), 1.0),
    "disk_4": (lambda: bladed_disk(4, engine_order=1), 1.0),
    "disk_24": (lambda: bladed_disk(24, engine_order=3), 1.0),
}
SWEEP_POINTS = 3
SWEEP_STEP = 0.01


def per_point(structure, omega, repeats):
    """Median seconds, periods and status of one point from rest; seconds per point along a
    short up-sweep around it."""
    r = tfd.steady_state(structure, omega)
    t = timings(lambda: tfd.steady_state(structure, omega), repeats)
    omegas = omega + SWEEP_STEP * np.arange(SWEEP_POINTS)
    t0 = time.perf_counter()
    rs = tfd.sweep(structure, omegas, direction="up")
    sweep_s = (time.perf_counter() - t0) / SWEEP_POINTS
    return {
        "ndof": structure.ndof,
        "contacts": len(structure.contacts),
        "omega": omega,
        "status": r.status,
        "periods": r.periods,
        "steps_per_period": r.steps_per_period,
        "from_rest": t,
        "sweep_seconds_per_point": sweep_s,
        "sweep_periods": [x.periods for x in rs],
        "sweep_status": [x.status for x in rs],
    }


def against_reference(structure, omega):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from reference import reference_structure_steady_state

    a = structure.arrays()
    t0 = time.perf_counter()
    ref = reference_structure_steady_state(
        a.M, a.K, a.C, a.force_re + 1j * a.force_im, a.W, a.contact_params, omega
    )
    t_ref = time.perf_counter() - t0
    t_tfd = timings(lambda: tfd.steady_state(structure, omega), 3)["median"]
    r = tfd.steady_state(structure, omega)
    return {
        "scipy_seconds": t_ref,
        "tfd_seconds": t_tfd,
        "ratio": t_ref / t_tfd,
        "amp_rel_diff": float(np.max(np.abs(r.amps - ref["amps"]) / ref["amps"])),
    }


def run(quick=False):
    repeats = 1 if quick else 3
    names = ("blade_tip", "disk_4") if quick else tuple(CASES)
    result = {"cases": {}, "scipy": {}}
    for name in names:
        make, omega = CASES[name]
        structure = make()
        result["cases"][name] = per_point(structure, omega, 1 if name == "disk_24" else repeats)
        if name in ("blade_tip", "blade_tip_mid", "disk_4"):
            result["scipy"][name] = against_reference(structure, omega)
    return write("structures", result), result


def summary(result):
    lines = [
        "| structure | DOFs | contacts | s per point from rest (periods) | "
        "s per point along an up-sweep | scipy events reference / tfd-fast |",
        "|---|---|---|---|---|---|",
    ]
    for name, c in result["cases"].items():
        sc = result["scipy"].get(name)
        ratio = (
            f"{sc['ratio']:.0f}x ({sc['scipy_seconds']:.1f} s vs "
            f"{sc['tfd_seconds'] * 1e3:.1f} ms; amps agree to {sc['amp_rel_diff']:.0e})"
            if sc
            else ""
        )
        lines.append(
            f"| {name} | {c['ndof']} | {c['contacts']} | "
            f"{c['from_rest']['median']:.3g} ({c['periods']}, {c['status']}) | "
            f"{c['sweep_seconds_per_point']:.3g} | {ratio} |"
        )
    return "\n".join(lines)
