"""Steady states along an omega sweep, a block of points a call: each point seeded from the one
before (continuation) in nopython code, so that a point costs the Python driver nothing and the
GIL is free while the block runs."""

import numpy as np
from numba import njit

from .seed import branch_seed, linear_orbit, rest_seed, slipping_orbit
from .shooting import (
    DIVERGED,
    R_AMP,
    R_AMP_H1,
    R_PHASE,
    R_STATUS,
    Solver_for,
    finite,
    steady_state,
)
from .stepper import acc_layout, sizes, step_grid


@njit(cache=True, nogil=True)
def sweep_rows(
    ks,
    resp,
    omegas,
    rate,
    n_min,
    tol,
    max_periods,
    warmup,
    z0,
    modes0,
    warmup0,
    from_rest0,
    out0,
    efric0,
    omega0,
    rigid,
    slots,
    first,
    stop,
    out,
    z_out,
    modes_out,
    acc_out,
    dof_out,
):
    """Points first .. stop - 1 of the sweep over ``omegas`` (in visit order) by
    shooting.steady_state, written into row i of its outputs out, z_out, modes_out, acc_out,
    and dof_out (shooting.per_dof: each DOF's amplitude and offset, each contact's stick
    fraction).

    Seeds (the rules of steady._seed for a single point, applied along the sweep):
    - point 0: from rest (from_rest0: the describing-function balance, seed.rest_seed),
      after warmup0 plain periods; or continued (continued_seed) from the augmented state z0
      in contact states modes0, the orbit at omega0 with the result vector out0 and the
      friction work per contact efric0;
    - a later point: continued from the point before, without warm-up;
    - after a diverged point: from rest with ``warmup`` plain periods;
    - after a non-finite final state: from rest without warm-up.
    rate, n_min: the step grid at each omega is stepper.step_grid(rate, omega, n_min);
    the other arguments as steady_state's.
    """
    n, k, nd, D = sizes(ks)
    efric = acc_layout(n, k)[2]
    z = np.zeros(D)
    z_rest = np.zeros(D)
    # one workspace for the points of the block, made again only where the step count (that of
    # its phase tables) changes
    n_steps, levels = step_grid(rate, omegas[first], n_min)
    sv = Solver_for(ks, n_steps, levels, slots, rigid.shape[0], acc_out.shape[1])
    for i in range(first, stop):
        periods0 = warmup0 if i == 0 else 0
        if i == 0 and not from_rest0:
            z[:] = z0
            modes, closes = continued_seed(
                ks, resp, tol, rigid, out0, efric0, omega0, omegas[i], z, modes0.copy(), z_rest, periods0
            )
        elif i > 0 and out[i - 1, R_STATUS] != DIVERGED and finite(z_out[i - 1, :nd]):
            z[:] = 0.0
            z[:nd] = z_out[i - 1, :nd]
            modes, closes = continued_seed(
                ks,
                resp,
                tol,
                rigid,
                out[i - 1],
                acc_out[i - 1, efric : efric + k],
                omegas[i - 1],
                omegas[i],
                z,
                modes_out[i - 1].copy(),
                z_rest,
                0,
            )
        else:
            if i > 0 and out[i - 1, R_STATUS] == DIVERGED:
                periods0 = warmup
            modes, closes = rest_seed(ks, omegas[i], z)
        n_steps, levels = step_grid(rate, omegas[i], n_min)
        if n_steps != sv.tabs[0].shape[0] - 1 or levels != sv.cache[6][2]:
            sv = Solver_for(ks, n_steps, levels, slots, rigid.shape[0], acc_out.shape[1])
        steady_state(
            ks,
            resp,
            omegas[i],
            n_steps,
            tol,
            max_periods,
            periods0,
            closes,
            z,
            modes,
            rigid,
            sv,
            out[i],
            z_out[i],
            modes_out[i],
            acc_out[i],
            dof_out[i],
        )


@njit(cache=True)
def continued_seed(ks, resp, tol, rigid, prev_out, prev_efric, prev_omega, omega, z, modes, z_rest, warmup):
    """(contact states, may close) of a point at omega continued from the orbit in z (at phase
    0 in ``modes``; prev_out its result vector, prev_efric its friction work per contact, at
    prev_omega), the seed left in z: that orbit; but where it is linear without an offset
    (seed.linear_orbit) and the balance at omega is linear too, that balance (it is the
    orbit continuation reaches, and it closes at once); or where every contact slipped in it
    (no offset of history) on a structure without rigid-body directions and the balance
    follows its branch (seed.branch_seed), that balance. z_rest: scratch. After warm-up
    periods, always the orbit itself."""
    if warmup > 0:
        return modes, False
    if linear_orbit(ks, prev_out[R_STATUS], prev_out[R_AMP], prev_efric, z, modes, tol):
        modes_rest, closes = rest_seed(ks, omega, z_rest)
        if closes:
            z[:] = z_rest
            return modes_rest, True
        return modes, False
    # branch_seed writes modes only where it takes the balance
    if (
        rigid.shape[0] == 0
        and slipping_orbit(ks, prev_out[R_STATUS], prev_efric)
        and branch_seed(ks, resp, prev_omega, prev_out[R_AMP_H1], prev_out[R_PHASE], omega, z_rest, modes)
    ):
        z[:] = z_rest
    return modes, False
