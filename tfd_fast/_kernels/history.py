"""Time histories on the fixed step grid (the paper's Fig. 10), from a seed state."""
import math

import numpy as np
from numba import njit

from .joint import consistent_mode, mode_data
from .shooting import phase_zero
from .stepper import N_ACC, TAYLOR_MAX, period, step_matrices, steps_per_period


@njit(cache=True)
def n_steps(p, d, omega, n_min):
    return steps_per_period(p, d, omega, n_min)


@njit(cache=True)
def time_history(p, d, omega, n, z0, mode0, rec, z_out):
    """Integrate rec.shape[0] // n periods of n steps from z0; rec rows: x, y, fn, joint state.

    rec must have periods * n + 1 rows; z_out receives the final state.
    """
    h = 2.0 * math.pi / omega / n
    M, F, G, Lf = mode_data(p, d, omega)
    Phi = step_matrices(M, h)
    cos_tab = np.cos(2.0 * math.pi * np.arange(n + 1) / n)
    sin_tab = np.sin(2.0 * math.pi * np.arange(n + 1) / n)
    cos_tab[n] = 1.0
    sin_tab[n] = 0.0
    ws_coef = np.zeros((TAYLOR_MAX, d))
    ws_vec = np.zeros((8, max(d, TAYLOR_MAX)))
    acc = np.zeros(N_ACC)
    z = z0.copy()
    phase_zero(z)
    mode = consistent_mode(z, mode0, p, d)
    periods = (rec.shape[0] - 1) // n
    for k in range(periods):
        mode = period(z, mode, p, d, omega, n, M, F, G, Phi, cos_tab, sin_tab, acc, ws_coef,
                      ws_vec, rec[k * n:(k + 1) * n + 1])
        phase_zero(z)
    z_out[:] = z
    return mode
