"""Time histories on the fixed step grid (the paper's Fig. 10), from a seed state."""

import numpy as np
from numba import njit

from .shooting import consistent, phase_zero
from .stepper import A_NTRANS, acc_layout, any_period, new_cache, phase_tables, sizes, workspace
from .tangent import tangent_workspace


@njit(cache=True)
def _integrator(ks, slots, n, levels, z0, modes0):
    """What integrating periods of n steps from (z0, modes0) needs: the step-matrix table, the
    phase tables, the work arrays, an empty tangent workspace, the accumulators, the state's
    length, and copies of z0 (at phase 0) and modes0 made consistent."""
    nq, k, nd, D = sizes(ks)
    z = z0.copy()
    modes = modes0.copy()
    phase_zero(z, nd)
    consistent(z, modes, ks)
    return (
        new_cache(ks, slots, levels),
        phase_tables(n),
        workspace(ks),
        tangent_workspace(nd, D, False),
        np.zeros(acc_layout(nq, k)[5]),
        nd,
        z,
        modes,
    )


@njit(cache=True, nogil=True)
def time_history(ks, resp, omega, n, levels, z0, modes0, slots, rec, z_out, modes_out):
    """Integrate (rec.shape[0] - 1) // n periods of n steps (each of 2^levels fine steps) from
    z0 in contact states modes0; rec rows: q (n DOFs), fn (k), joint states (k), at the n
    steps' ends. z_out, modes_out receive the final state."""
    cache, tabs, ws, no_tg, acc, nd, z, modes = _integrator(ks, slots, n, levels, z0, modes0)
    periods = (rec.shape[0] - 1) // n
    for p in range(periods):
        any_period(z, modes, ks, resp, omega, n, cache, tabs, ws, acc, rec[p * n : (p + 1) * n + 1], no_tg)
        phase_zero(z, nd)
    z_out[:] = z
    modes_out[:] = modes


@njit(cache=True)
def free_run(ks, resp, omega, n, periods, z0, modes0, slots, z_out):
    """Integrate ``periods`` periods of n steps from z0 without recording; returns the number
    of joint-state transitions (the benchmark of raw stepping speed)."""
    cache, tabs, ws, no_tg, acc, nd, z, modes = _integrator(ks, slots, n, 0, z0, modes0)
    no_rec = np.zeros((0, 1))
    transitions = 0
    for _ in range(periods):
        any_period(z, modes, ks, resp, omega, n, cache, tabs, ws, acc, no_rec, no_tg)
        transitions += int(acc[A_NTRANS])
        phase_zero(z, nd)
    z_out[:] = z
    return transitions
