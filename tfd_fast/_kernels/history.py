"""Time histories on the fixed step grid (the paper's Fig. 10), from a seed state."""

import numpy as np
from numba import njit

from .shooting import consistent, phase_zero
from .stepper import A_NTRANS, acc_layout, new_cache, period, phase_tables, sizes, workspace
from .tangent import tangent_workspace


@njit(cache=True, nogil=True)
def time_history(ks, resp, omega, n, z0, modes0, slots, rec, z_out, modes_out):
    """Integrate (rec.shape[0] - 1) // n periods of n steps from z0 in contact states modes0;
    rec rows: q (n DOFs), fn (k), joint states (k). z_out, modes_out receive the final state."""
    nq, k, nd, D = sizes(ks)
    cache = new_cache(ks, slots)
    tabs = phase_tables(n)
    ws = workspace(ks)
    no_tg = tangent_workspace(nd, D, False)
    acc = np.zeros(acc_layout(nq, k)[5])
    z = z0.copy()
    modes = modes0.copy()
    phase_zero(z, nd)
    consistent(z, modes, ks)
    periods = (rec.shape[0] - 1) // n
    for p in range(periods):
        period(z, modes, ks, resp, omega, n, cache, tabs, ws, acc, rec[p * n:(p + 1) * n + 1],
               no_tg)
        phase_zero(z, nd)
    z_out[:] = z
    modes_out[:] = modes


@njit(cache=True)
def free_run(ks, resp, omega, n, periods, z0, modes0, slots, z_out):
    """Integrate ``periods`` periods of n steps from z0 without recording; returns the number
    of joint-state transitions (the benchmark of raw stepping speed)."""
    nq, k, nd, D = sizes(ks)
    cache = new_cache(ks, slots)
    tabs = phase_tables(n)
    ws = workspace(ks)
    no_tg = tangent_workspace(nd, D, False)
    acc = np.zeros(acc_layout(nq, k)[5])
    no_rec = np.zeros((0, 1))
    z = z0.copy()
    modes = modes0.copy()
    phase_zero(z, nd)
    consistent(z, modes, ks)
    transitions = 0
    for _ in range(periods):
        period(z, modes, ks, resp, omega, n, cache, tabs, ws, acc, no_rec, no_tg)
        transitions += int(acc[A_NTRANS])
        phase_zero(z, nd)
    z_out[:] = z
    return transitions
