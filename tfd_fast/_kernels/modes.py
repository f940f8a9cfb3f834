"""Nonlinear modes (extended periodic motion concept, Krack 2015) in nopython code: the harmonic
balance of the unforced structure with the self-excitation -xi M q',

    M q'' + (C - xi M) q' + K q + sum_j w_j fn_j(w_j . q) = 0,

its exact Jacobian, and Newton.

Unknowns z: the Fourier coefficients Q of q, DOF-major blocks [offset, a_1, b_1, ..., a_H, b_H]
(q_i = offset + sum a_h cos(h theta) + b_h sin(h theta), theta = omega t), except that the places
of the response DOF's a_1 and b_1 hold omega and xi: the amplitude constraint a_1 = amp and the
phase condition b_1 = 0 are imposed by substitution, so the system stays square.
"""
import math

import numpy as np
from numba import njit

from .aft import MAX_PIECES, joint_force
from .joint import P_KD, P_MU_GAMMA, P_MU_N0
from .shooting import solve_small

N_PARAMS = 9  # length of the joint parameter vector aft.joint_force reads (model.PARAM_NAMES)


@njit(cache=True)
def linear_forces(M, C, K, H, omega, xi, Q, R, J, d_omega, d_xi):
    """Add the linear forces of harmonic balance to R and dR/dQ to J; d_omega, d_xi receive
    dR/domega and dR/dxi. Per harmonic h: cos rows (K - (h w)^2 M) a + h w (C - xi M) b, sin rows
    (K - (h w)^2 M) b - h w (C - xi M) a; the offset rows K q0."""
    n = M.shape[0]
    nh = 2 * H + 1
    d_omega[:] = 0.0
    d_xi[:] = 0.0
    for i in range(n):
        for l in range(n):
            k, m, ceff = K[i, l], M[i, l], C[i, l] - xi * M[i, l]
            if k == 0.0 and m == 0.0 and C[i, l] == 0.0:
                continue
            R[i * nh] += k * Q[l * nh]
            J[i * nh, l * nh] += k
            for h in range(1, H + 1):
                rc, rs = i * nh + 2 * h - 1, i * nh + 2 * h
                cc, cs = l * nh + 2 * h - 1, l * nh + 2 * h
                a, b = Q[cc], Q[cs]
                hw = h * omega
                kk = k - hw * hw * m
                R[rc] += kk * a + hw * ceff * b
                R[rs] += kk * b - hw * ceff * a
                J[rc, cc] += kk
                J[rc, cs] += hw * ceff
                J[rs, cc] -= hw * ceff
                J[rs, cs] += kk
                d_omega[rc] += -2.0 * h * hw * m * a + h * ceff * b
                d_omega[rs] += -2.0 * h * hw * m * b - h * ceff * a
                d_xi[rc] -= hw * m * b
                d_xi[rs] += hw * m * a


@njit(cache=True)
def contact_forces(W, cparams, Q, H, s0, R, J, c_out, ws):
    """Add the contact forces sum_j W_j^T fn_j(U_j), U_j = W_j Q, to R and their Jacobian
    W_j^T (d coef_j / d U_j) W_j to J, each joint force from the exact AFT (aft.joint_force).

    c_out[j] receives contact j's (friction work per cycle, stick share, slipped 0/1, slip s at
    the start of the loop, to seed the next call). The per-contact assembly of the forced
    structure HBM can replace this function one for one.
    """
    U, coef, jac, pieces, table, p = ws
    k, n = W.shape
    nh = 2 * H + 1
    for j in range(k):
        p[P_KD], p[P_MU_N0], p[P_MU_GAMMA] = cparams[j, 0], cparams[j, 1], cparams[j, 2]
        U[:] = 0.0
        for i in range(n):
            w = W[j, i]
            if w != 0.0:
                for r in range(nh):
                    U[r] += w * Q[i * nh + r]
        work, stick, slipped, s_start = joint_force(p, U, H, s0[j], coef, jac, pieces, table)
        c_out[j, 0], c_out[j, 1] = work, stick
        c_out[j, 2], c_out[j, 3] = (1.0 if slipped else 0.0), s_start
        for i in range(n):
            wi = W[j, i]
            if wi == 0.0:
                continue
            for r in range(nh):
                R[i * nh + r] += wi * coef[r]
            for l in range(n):
                wil = wi * W[j, l]
                if wil == 0.0:
                    continue
                for r in range(nh):
                    for c in range(nh):
                        J[i * nh + r, l * nh + c] += wil * jac[r, c]


@njit(cache=True)
def unpack(z, H, resp, amp, Q):
    """Q from z: the response DOF's a_1 = amp, b_1 = 0; returns (omega, xi) from their places."""
    ia = resp * (2 * H + 1) + 1
    Q[:] = z
    Q[ia], Q[ia + 1] = amp, 0.0
    return z[ia], z[ia + 1]


@njit(cache=True)
def residual(M, C, K, W, cparams, H, resp, amp, z, s0, R, J, c_out, ws):
    """R(z) and dR/dz of the extended periodic motion concept (module docstring)."""
    Q, d_omega, d_xi = ws[6], ws[7], ws[8]
    omega, xi = unpack(z, H, resp, amp, Q)
    R[:] = 0.0
    J[:, :] = 0.0
    linear_forces(M, C, K, H, omega, xi, Q, R, J, d_omega, d_xi)
    contact_forces(W, cparams, Q, H, s0, R, J, c_out, (ws[0], ws[1], ws[2], ws[3], ws[4], ws[5]))
    ia = resp * (2 * H + 1) + 1
    J[:, ia] = d_omega
    J[:, ia + 1] = d_xi


@njit(cache=True)
def workspace(n, k, H):
    """Scratch for residual: the AFT's (U, coef, jac, pieces, table, joint parameters), then
    Q, dR/domega, dR/dxi."""
    nh = 2 * H + 1
    N = n * nh
    return (np.zeros(nh), np.zeros(nh), np.zeros((nh, nh)), np.zeros((MAX_PIECES, 6)),
            np.zeros((nh, nh)), np.zeros(N_PARAMS), np.zeros(N), np.zeros(N), np.zeros(N))


@njit(cache=True)
def newton(M, C, K, W, cparams, H, resp, amp, z, s0, scale, tol, max_iter, c_out, ws):
    """Newton with backtracking on R(z) = 0, in place on z, the joint slips s0 fixed.

    Converged when max |R| <= tol * scale (scale: a force, the structure's stiffness times the
    amplitude). c_out receives the contacts' outputs at the final z. Returns (converged,
    iterations, max |R| / scale); a singular Jacobian or a failed line search ends early.
    """
    N = z.shape[0]
    R = np.zeros(N)
    J = np.zeros((N, N))
    R_try = np.zeros(N)
    z_try = np.zeros(N)
    step = np.zeros(N)
    out_try = np.zeros_like(c_out)
    residual(M, C, K, W, cparams, H, resp, amp, z, s0, R, J, c_out, ws)
    norm = np.max(np.abs(R)) / scale
    it = 0
    converged = norm <= tol
    while not converged and it < max_iter and math.isfinite(norm):
        it += 1
        step[:] = -R
        if not solve_small(J.copy(), step):
            break
        lam = 1.0
        accepted = False
        for _ in range(30):
            z_try[:] = z + lam * step
            residual(M, C, K, W, cparams, H, resp, amp, z_try, s0, R_try, J, out_try, ws)
            norm_try = np.max(np.abs(R_try)) / scale
            if math.isfinite(norm_try) and norm_try < (1.0 - 1e-4 * lam) * norm:
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            residual(M, C, K, W, cparams, H, resp, amp, z, s0, R, J, c_out, ws)
            break
        z[:] = z_try
        R[:] = R_try
        c_out[:, :] = out_try
        norm = norm_try
        converged = norm <= tol
    return converged, it, norm
