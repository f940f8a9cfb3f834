"""Time histories on the fixed step grid (the paper's Fig. 10), from a seed state."""

import numpy as np
from numba import njit

from .joint import consistent_mode
from .shooting import phase_zero
from .stepper import A_NTRANS, N_ACC, period, setup, workspace


@njit(cache=True)
def time_history(p, d, omega, n, z0, mode0, rec, z_out):
    """Integrate rec.shape[0] // n periods of n steps from z0; rec rows: x, y, fn, joint state.

    rec must have periods * n + 1 rows; z_out receives the final state.
    """
    system = setup(p, d, omega, n)
    ws_coef, ws_vec = workspace(d)
    acc = np.zeros(N_ACC)
    z = z0.copy()
    phase_zero(z)
    mode = consistent_mode(z, mode0, p, d)
    periods = (rec.shape[0] - 1) // n
    for k in range(periods):
        mode = period(z, mode, p, d, omega, n, system, acc, ws_coef,
                      ws_vec, rec[k * n:(k + 1) * n + 1])
        phase_zero(z)
    z_out[:] = z
    return mode


@njit(cache=True)
def free_run(p, d, omega, n, periods, z0, mode0, z_out):
    """Integrate ``periods`` periods of n steps from z0 without recording; returns the number
    of joint-state transitions (the benchmark of raw stepping speed)."""
    system = setup(p, d, omega, n)
    ws_coef, ws_vec = workspace(d)
    acc = np.zeros(N_ACC)
    no_rec = np.zeros((0, 4))
    z = z0.copy()
    phase_zero(z)
    mode = consistent_mode(z, mode0, p, d)
    transitions = 0
    for _ in range(periods):
        mode = period(z, mode, p, d, omega, n, system, acc, ws_coef,
                      ws_vec, no_rec)
        transitions += int(acc[A_NTRANS])
        phase_zero(z)
    z_out[:] = z
    return transitions
