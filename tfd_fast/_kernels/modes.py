"""Nonlinear modes (extended periodic motion concept, Krack 2015) in nopython code: the harmonic
balance of the unforced structure with the self-excitation -xi M q',

    M q'' + (C - xi M) q' + K q + sum_j w_j fn_j(w_j . q) = 0,

its exact Jacobian, and Newton. The balance itself (linear dynamic stiffness per harmonic, the
exact AFT per contact chained through W) is the forced structure HBM's, _kernels/hbm.py.

Unknowns z: the Fourier coefficients Q of q, DOF-major blocks [offset, a_1, b_1, ..., a_H, b_H]
(q_i = offset + sum a_h cos(h theta) + b_h sin(h theta), theta = omega t), except that the places
of the response DOF's a_1 and b_1 hold omega and xi: the amplitude constraint a_1 = amp and the
phase condition b_1 = 0 are imposed by substitution, so the system stays square.
"""

import math

import numpy as np
from numba import njit

from ..schema import StructureArrays
from . import hbm as _hbm
from .dense import solve_panels
from .newton import next_trial


@njit(cache=True)
def unpack(z, H, resp, amp, Q):
    """Q from z: the response DOF's a_1 = amp, b_1 = 0; returns (omega, xi) from their places."""
    ia = resp * (2 * H + 1) + 1
    Q[:] = z
    Q[ia], Q[ia + 1] = amp, 0.0
    return z[ia], z[ia + 1]


@njit(cache=True)
def residual(sa, H, resp, amp, z, s0, R, J, c_out, ws):
    """R(z) and dR/dz of the extended periodic motion concept (module docstring). sa: the
    structure arrays with a zero force; the balance, its Jacobian and dR/domega are those of the
    forced structure HBM (_kernels/hbm.py) with the damping C - xi M; dR/dxi = -(the action of
    M as a damping matrix)."""
    Q, d_omega, d_xi, C_eff, jacs, hws = ws
    M, C = sa.M, sa.C
    omega, xi = unpack(z, H, resp, amp, Q)
    n = M.shape[0]
    for i in range(n):
        for l in range(n):
            C_eff[i, l] = C[i, l] - xi * M[i, l]
    se = StructureArrays(M, C_eff, sa.K, sa.force_re, sa.force_im, sa.W, sa.contact_params)
    _hbm.residual(se, omega, H, Q, s0, R, jacs, c_out, hws)
    _hbm.jacobian(se, omega, H, jacs, J)
    _hbm.omega_derivative(se, omega, H, Q, d_omega)
    _hbm.damping_action(M, omega, H, Q, d_xi)
    ia = resp * (2 * H + 1) + 1
    J[:, ia] = d_omega
    J[:, ia + 1] = -d_xi


@njit(cache=True)
def workspace(n, k, H):
    """Scratch for residual: Q, dR/domega, dR/dxi, C - xi M, the contacts' Jacobians and the
    structure HBM's workspace."""
    nh = 2 * H + 1
    N = n * nh
    return (
        np.zeros(N),
        np.zeros(N),
        np.zeros(N),
        np.zeros((n, n)),
        np.zeros((k, 2, nh, nh)),
        _hbm.workspace(n, k, H),
    )


# xi is measured against at least this share of omega (a damping ratio of 5e-7, below any
# structure's), so that an undamped mode (xi = 0) has a relative error too
XI_FLOOR = 1e-6


@njit(cache=True)
def step_size(step, z, H, resp, Q):
    """The estimated relative state error of z given its Newton step: the harmonics' step
    relative to the response amplitude (_hbm.step_size on Q, z unpacked), omega's relative to
    omega, xi's relative to max(|xi|, XI_FLOOR omega)."""
    ia = resp * (2 * H + 1) + 1
    d_omega, d_xi = step[ia], step[ia + 1]
    step[ia], step[ia + 1] = 0.0, 0.0
    size = _hbm.step_size(step, Q, Q.shape[0] // (2 * H + 1), H)
    step[ia], step[ia + 1] = d_omega, d_xi
    omega = max(abs(z[ia]), 1e-300)
    return max(size, abs(d_omega) / omega, abs(d_xi) / max(abs(z[ia + 1]), XI_FLOOR * omega))


@njit(cache=True)
def scaled_step(J, R, z, H, resp, amp, step):
    """The Newton step J step = -R, solved with the unknowns in their own scales: the Fourier
    coefficients by the prescribed amplitude, omega and xi (rates) by omega. The unknowns
    carry different units (a length, two rates), so the pivot test of solve_panels, relative to
    the largest entry, is the same in any units only on the scaled columns. False if
    singular."""
    N = z.shape[0]
    ia = resp * (2 * H + 1) + 1
    d = np.full(N, amp)
    d[ia] = d[ia + 1] = max(abs(z[ia]), 1e-300)
    A = J * d.reshape(1, N)
    step[:] = -R
    if not solve_panels(A, step):
        return False
    step *= d
    return True


@njit(cache=True, nogil=True)
def newton(sa, H, resp, amp, z, s0, tol, max_iter, c_out, ws):
    """Newton with backtracking (Armijo on max |R|) on R(z) = 0, in place on z, the joint slips
    s0 fixed.

    Converged when the Newton step from the current z has step_size <= tol (the step is taken
    where the line search accepts it, leaving a quadratically smaller error); a zero residual
    converges at once. c_out receives the contacts' outputs at the final z. Returns (converged,
    iterations, the last step_size: the estimated relative state error, inf when no step was
    computed); a singular Jacobian or a failed line search ends early.
    """
    N = z.shape[0]
    R = np.zeros(N)
    J = np.zeros((N, N))
    R_try = np.zeros(N)
    z_try = np.zeros(N)
    step = np.zeros(N)
    out_try = np.zeros_like(c_out)
    residual(sa, H, resp, amp, z, s0, R, J, c_out, ws)
    norm = np.max(np.abs(R))
    it = 0
    size = 0.0 if norm == 0.0 else math.inf
    converged = norm == 0.0
    while not converged and it < max_iter and math.isfinite(norm):
        it += 1
        if not scaled_step(J, R, z, H, resp, amp, step):
            break
        size = step_size(step, z, H, resp, ws[0])
        lam, accepted = 1.0, False
        while lam > 0.0:
            z_try[:] = z + lam * step
            residual(sa, H, resp, amp, z_try, s0, R_try, J, out_try, ws)
            lam, accepted, norm_try = next_trial(R_try, norm, lam, size, tol)
        # a step within tol: z is that close, whether or not the step was kept
        converged = size <= tol
        if not accepted:
            residual(sa, H, resp, amp, z, s0, R, J, c_out, ws)
            break
        z[:] = z_try
        R[:] = R_try
        c_out[:, :] = out_try
        norm = norm_try
    return converged, it, size
