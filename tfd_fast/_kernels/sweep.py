"""Steady states along an omega sweep, a block of points a call: each point seeded from the one
before (continuation) in nopython code, so that a point costs the Python driver nothing and the
GIL is free while the block runs."""

import numpy as np
from numba import njit

from .shooting import (DIVERGED, R_AMP, R_STATUS, Solver_for, finite, linear_orbit, rest_seed,
                       steady_state)
from .stepper import acc_layout, sizes, steps_per_period


@njit(cache=True, nogil=True)
def sweep_rows(ks, resp, omegas, rate, n_min, tol, max_periods, warmup, z0, modes0, warmup0,
               from_rest0, linear0, rigid, slots, first, stop, out, z_out, modes_out, acc_out):
    """Points first .. stop - 1 of the sweep over ``omegas`` (in visit order) by
    shooting.steady_state, written into row i of its outputs out, z_out, modes_out, acc_out.

    Seeds (the rules of steady._seed for a single point, applied along the sweep):
    - point 0: the augmented state z0 in contact states modes0 (from_rest0: from the
      describing-function balance instead, shooting.rest_seed), after warmup0 plain periods;
      linear0: z0 is a linear orbit (as below);
    - a later point: the final state of the point before, without warm-up; but where that
      orbit is linear without an offset (shooting.linear_orbit) and the balance at this omega
      is linear too, the balance: it is the orbit continuation reaches, a period sooner;
    - after a diverged point: from rest with ``warmup`` plain periods;
    - after a non-finite final state: from rest without warm-up.
    rate, n_min: the step count at each omega is stepper.steps_per_period(rate, omega, n_min);
    the other arguments as steady_state's.
    """
    n, k, nd, D = sizes(ks)
    efric = acc_layout(n, k)[2]
    z = np.zeros(D)
    z_rest = np.zeros(D)
    # one workspace for the points of the block, made again only where the step count (that of
    # its phase tables) changes
    sv = Solver_for(ks, steps_per_period(rate, omegas[first], n_min), slots, rigid.shape[0],
                    acc_out.shape[1])
    for i in range(first, stop):
        continued, linear = False, False
        if i == 0:
            periods0 = warmup0
            if not from_rest0:
                z[:] = z0
                modes = modes0.copy()
                continued, linear = True, linear0
        else:
            diverged = out[i - 1, R_STATUS] == DIVERGED
            periods0 = warmup if diverged else 0
            if not diverged and finite(z_out[i - 1, :nd]):
                z[:] = 0.0
                z[:nd] = z_out[i - 1, :nd]
                modes = modes_out[i - 1].copy()
                linear = linear_orbit(ks, out[i - 1, R_STATUS], out[i - 1, R_AMP],
                                      acc_out[i - 1, efric:efric + k], z, modes, tol)
                continued = True
        if not continued:
            modes, closes = rest_seed(ks, omegas[i], z)
        else:
            closes = False
            if linear and periods0 == 0:
                modes_rest, closes = rest_seed(ks, omegas[i], z_rest)
                if closes:
                    z[:] = z_rest
                    modes = modes_rest
        n_steps = steps_per_period(rate, omegas[i], n_min)
        if n_steps != sv.tabs[0].shape[0] - 1:
            sv = Solver_for(ks, n_steps, slots, rigid.shape[0], acc_out.shape[1])
        steady_state(ks, resp, omegas[i], n_steps, tol, max_periods, periods0, closes, z, modes,
                     rigid, sv, out[i], z_out[i], modes_out[i], acc_out[i])
