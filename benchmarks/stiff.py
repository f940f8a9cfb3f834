"""Stiff FE models by time integration (issue 27 item 1): the clamped FE beam in SI units
(examples.fe_beam, the contact at node 2) of 8 to 40 elements at 0.9 of its stuck first
bending frequency, one steady state from rest a point, on levels of step (the default) and,
for FINE_ELEMENTS, on the fine grid alone (steps_per_period at the fine count: no levels, the
engine's stepping as it was before them), in one run; the steps a
period of each, the largest difference of the amplitudes and energies between the two.

``python -m benchmarks stiff``.
"""

import time

import numpy as np

import tfd_fast as tfd
from tfd_fast._kernels.stepper import step_grid, steps_per_period
from tfd_fast.solvers.packing import packed

from .common import write

ELEMENTS = (8, 16, 24, 40)
QUICK_ELEMENTS = (8,)
# the fine grid alone is run for the beams whose point takes less than this there (16 elements:
# about a minute; 24: some 340 s measured at 95d07e7, left out)
FINE_ELEMENTS = (8, 16)
FIELDS = ("amp", "amp_h1", "e_input", "e_viscous", "e_friction")


def _point(beam, omega, repeats, **solver):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = tfd.steady_state(beam, omega, **solver)
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), r


def _case(n_elements, repeats, fine):
    beam = tfd.examples.fe_beam(n_elements)
    omega = 0.9 * float(tfd.linear_modes(beam)[0][0])
    rate = packed(beam).ti.rate
    n_fine = steps_per_period(rate, omega, 64)
    n_coarse, levels = step_grid(rate, omega, 64)
    _point(beam, omega, 1)  # the step matrices' kernels loaded
    t, r = _point(beam, omega, repeats)
    row = {
        "elements": n_elements,
        "dofs": beam.ndof,
        "omega": omega,
        "fine_steps": int(n_fine),
        "coarse_steps": int(n_coarse),
        "levels": int(levels),
        "status": r.status,
        "periods": int(r.periods),
        "levels_s": t,
    }
    if fine:
        tf, f = _point(beam, omega, 1, steps_per_period=n_fine)
        row.update(
            fine_s=tf,
            fine_status=f.status,
            fine_periods=int(f.periods),
            speedup=tf / t,
            largest_rel_diff=max(abs(getattr(r, k) / getattr(f, k) - 1.0) for k in FIELDS),
            amps_rel_diff=float(np.max(np.abs(r.amps / f.amps - 1.0))),
        )
    return row


def run(quick=False):
    repeats = 1 if quick else 3
    elements = QUICK_ELEMENTS if quick else ELEMENTS
    rows = [_case(e, repeats, e in FINE_ELEMENTS) for e in elements]
    return write("stiff", {"cases": rows}), {"cases": rows}


def summary(result):
    lines = [
        "| elements (DOFs) | fine steps a period | coarse steps x levels | levels: s a point | "
        "fine grid: s a point | ratio | largest difference |",
        "|---|---|---|---|---|---|---|",
    ]
    for c in result["cases"]:
        fine = f"{c['fine_s']:.3g}" if "fine_s" in c else "-"
        ratio = f"{c['speedup']:.0f}x" if "speedup" in c else "-"
        diff = f"{max(c['largest_rel_diff'], c['amps_rel_diff']):.1e}" if "speedup" in c else "-"
        lines.append(
            f"| {c['elements']} ({c['dofs']}) | {c['fine_steps']:,} | {c['coarse_steps']} x 2^{c['levels']} | "
            f"{c['levels_s']:.3g} ({c['status']}, {c['periods']} periods) | {fine} | {ratio} | {diff} |"
        )
    return "\n".join(lines)
