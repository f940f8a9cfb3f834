"""Steady states along an omega sweep, a block of points a call: each point seeded from the one
before (continuation) in nopython code, so that a point costs the Python driver nothing and the
GIL is free while the block runs."""

import numpy as np
from numba import njit

from .joint import rest_modes
from .shooting import DIVERGED, R_STATUS, Solver_for, finite, steady_state
from .stepper import steps_per_period


@njit(cache=True, nogil=True)
def sweep_rows(ks, resp, omegas, rate, n_min, tol, max_periods, warmup, z0, modes0, warmup0,
               from_rest0, rigid, slots, first, stop, out, z_out, modes_out, acc_out):
    """Points first .. stop - 1 of the sweep over ``omegas`` (in visit order) by
    shooting.steady_state, written into row i of its outputs out, z_out, modes_out, acc_out.

    Seeds (the rules of steady._seed for a single point, applied along the sweep):
    - point 0: the augmented state z0 in contact states modes0 (from_rest0: from the
      describing-function balance instead, shooting.linear_seed), after warmup0 plain periods;
    - a later point: the final state of the point before, without warm-up;
    - after a diverged point: from rest (the describing-function seed) with ``warmup`` plain periods;
    - after a non-finite final state: from rest without warm-up.
    rate, n_min: the step count at each omega is stepper.steps_per_period(rate, omega, n_min);
    the other arguments as steady_state's.
    """
    nd = z0.shape[0] - 3
    z = np.zeros(z0.shape[0])
    # one workspace for the points of the block, made again only where the step count (that of
    # its phase tables) changes
    sv = Solver_for(ks, steps_per_period(rate, omegas[first], n_min), slots, rigid.shape[0],
                    acc_out.shape[1])
    for i in range(first, stop):
        z[:] = 0.0
        from_rest = True
        if i == 0:
            z[:] = z0
            modes = modes0.copy()
            periods0 = warmup0
            from_rest = from_rest0
        elif out[i - 1, R_STATUS] == DIVERGED:
            modes = rest_modes(ks[6])
            periods0 = warmup
        elif finite(z_out[i - 1, :nd]):
            z[:nd] = z_out[i - 1, :nd]
            modes = modes_out[i - 1].copy()
            periods0 = 0
            from_rest = False
        else:
            modes = rest_modes(ks[6])
            periods0 = 0
        n_steps = steps_per_period(rate, omegas[i], n_min)
        if n_steps != sv.tabs[0].shape[0] - 1:
            sv = Solver_for(ks, n_steps, slots, rigid.shape[0], acc_out.shape[1])
        steady_state(ks, resp, omegas[i], n_steps, tol, max_periods, periods0, from_rest, z,
                     modes, rigid, sv, out[i], z_out[i], modes_out[i], acc_out[i])
