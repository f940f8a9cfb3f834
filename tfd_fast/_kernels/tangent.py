"""The Jacobian of the period map from the exact propagation itself (issue 14 item 2).

Along one period the tangent matrix J = dz(t)/dz_b (z the dynamic state q, v, s; z_b the
unknowns at phase 0) is carried with the state:
- on a whole step in one combination of contact states, J <- Phi J (Phi the dynamic block of
  the cached step matrix, stepper.py);
- on a piece of a step of length tau, J <- exp(A tau) J, each column by the same Taylor series
  that carries the state (the forcing entries of a column are zero: a perturbation of the
  unknowns does not move the forcing);
- at a located transition of contact j by leave condition g_e, J <- S J with the saltation
  matrix S = DR + (f+ - DR f-) grad g^T / (grad g . f-): f- and f+ the rates of z before and
  after, DR the Jacobian of the reset of s_j (joint.entered_slip). It carries how the event time
  moves with z_b, so the map's Jacobian is exact, not a finite difference.
At the start, J is the Jacobian of shooting.consistent (a slipping contact's s follows its u).
Near grazing grad g . f- -> 0 and S grows without bound: the true period map is not smooth there.
"""
import numpy as np
from numba import njit

from .joint import (C_KD, C_MU_GAMMA, C_MU_N0, OPEN, SLIP_NEG, SLIP_POS, STICK, leave_coeffs,
                    slip_rate_factor)

# a transition whose rate grad g . f- is below this share of its terms is a graze
GRAZE_RATE = 1e-12


@njit(cache=True)
def tangent_workspace(nd, D, want):
    """(J, Jt, column, image, grad, f_minus, f_plus) for a period with its Jacobian, or empty
    arrays (want False: a period without one)."""
    m = nd if want else 0
    return (np.zeros((m, m)), np.zeros((m, m)), np.zeros(D), np.zeros(D), np.zeros(nd),
            np.zeros(nd), np.zeros(nd))


@njit(cache=True, inline="always")
def reset_slope(mode, mu_gamma):
    """ds/du of the slip a contact is given on entering ``mode`` (joint.entered_slip); STICK
    keeps s (returns nan: the row is the identity)."""
    if mode == SLIP_POS:
        return 1.0 - mu_gamma
    if mode == SLIP_NEG:
        return 1.0 + mu_gamma
    if mode == OPEN:
        return 1.0
    return np.nan


@njit(cache=True)
def consistent_jacobian(modes, ks, J):
    """J = the Jacobian of shooting.consistent at the unknowns, for the states it settled on:
    the identity, except that a contact that is not stuck has s_j = (ds/du) w_j . q."""
    W, cp = ks[5], ks[6]
    n = W.shape[1]
    nd = J.shape[0]
    J[:, :] = 0.0
    for i in range(nd):
        J[i, i] = 1.0
    for j in range(modes.shape[0]):
        if modes[j] == STICK:
            continue
        r = 2 * n + j
        J[r, r] = 0.0
        slope = reset_slope(modes[j], cp[j, C_MU_GAMMA])
        for c in range(n):
            J[r, c] = slope * W[j, c]


@njit(cache=True, inline="always")
def step_tangent(P, J, Jt, nd):
    """Jt = P[:nd, :nd] J (a whole step in one combination)."""
    for r in range(nd):
        for c in range(nd):
            acc = 0.0
            for m in range(nd):
                acc += P[r, m] * J[m, c]
            Jt[r, c] = acc


@njit(cache=True)
def rates(z, Av, modes, ks, f):
    """f = the dynamic part of z' = A z in the combination ``modes`` (Av: its v' rows)."""
    W, cp = ks[5], ks[6]
    n = Av.shape[0]
    D = z.shape[0]
    for i in range(n):
        f[i] = z[n + i]
        acc = 0.0
        for c in range(D):
            acc += Av[i, c] * z[c]
        f[n + i] = acc
    for j in range(modes.shape[0]):
        ud = 0.0
        for c in range(n):
            ud += W[j, c] * z[n + c]
        f[2 * n + j] = slip_rate_factor(modes[j], cp[j, C_MU_GAMMA]) * ud


@njit(cache=True)
def event_gradient(mode, event, j, ks, grad):
    """grad of leave condition ``event`` of contact j in ``mode`` over the dynamic state."""
    W, cp = ks[5], ks[6]
    n = W.shape[1]
    a_u, a_ud, a_s, _ = leave_coeffs(mode, event, cp[j, C_KD], cp[j, C_MU_N0],
                                     cp[j, C_MU_GAMMA])
    grad[:] = 0.0
    for c in range(n):
        grad[c] = a_u * W[j, c]
        grad[n + c] = a_ud * W[j, c]
    grad[2 * n + j] = a_s


@njit(cache=True)
def saltation(J, grad, f_minus, f_plus, new_mode, j, ks):
    """J <- S J at a transition of contact j into ``new_mode``; f_minus, f_plus the rates just
    before and just after (f_plus after the reset of s_j), grad that of the leave condition."""
    W, cp = ks[5], ks[6]
    n = W.shape[1]
    nd = J.shape[0]
    r = 2 * n + j
    slope = reset_slope(new_mode, cp[j, C_MU_GAMMA])
    rate = 0.0
    size = 0.0
    for i in range(nd):
        rate += grad[i] * f_minus[i]
        size += abs(grad[i] * f_minus[i])
    # a transition at zero rate (a graze on the event itself): the event time does not move
    # smoothly with z_b, so keep the smooth part of the map only
    inv_rate = 1.0 / rate if abs(rate) > GRAZE_RATE * size else 0.0
    # DR f-: only the reset row differs from f-
    dr_f_s = f_minus[r]
    if new_mode != STICK:
        dr_f_s = 0.0
        for c in range(n):
            dr_f_s += slope * W[j, c] * f_minus[c]
    for col in range(nd):
        gJ = 0.0
        for i in range(nd):
            gJ += grad[i] * J[i, col]
        w = gJ * inv_rate
        if new_mode != STICK:
            acc = 0.0
            for c in range(n):
                acc += W[j, c] * J[c, col]
            J[r, col] = slope * acc
        for i in range(nd):
            jump = f_plus[i] - (dr_f_s if i == r else f_minus[i])
            J[i, col] += jump * w
