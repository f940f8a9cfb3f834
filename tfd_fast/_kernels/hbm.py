"""Harmonic balance residual, its exact Jacobian, and Newton, in nopython code.

Unknowns q: the Fourier coefficients of x (and y for the tunable model), each block
[offset, a_1, b_1, ..., a_H, b_H] with x = offset + sum a_h cos(h theta) + b_h sin(h theta),
theta = omega t. Residual: the harmonic balance of m x'' + c x' + k x + fn = f0 cos(theta) and
md y'' + kd1 y - fn = 0, with fn's coefficients from aft.joint_force.
"""
import math

import numpy as np
from numba import njit

from .aft import MAX_PIECES, joint_force, trig
from .joint import P_C, P_F0, P_K, P_KD1, P_M, P_MD
from .shooting import solve_small


@njit(cache=True)
def linear_part(p, d, omega, H, A):
    """The linear dynamic stiffness acting on q (A q = linear forces), tunable when d == 8."""
    n = 2 * H + 1
    m, c, k = p[P_M], p[P_C], p[P_K]
    A[:, :] = 0.0
    A[0, 0] = k
    for h in range(1, H + 1):
        kk = k - m * (h * omega) ** 2
        ch = c * h * omega
        A[2 * h - 1, 2 * h - 1] = kk
        A[2 * h - 1, 2 * h] = ch
        A[2 * h, 2 * h - 1] = -ch
        A[2 * h, 2 * h] = kk
    if d == 8:
        md, kd1 = p[P_MD], p[P_KD1]
        A[n, n] = kd1
        for h in range(1, H + 1):
            kk = kd1 - md * (h * omega) ** 2
            A[n + 2 * h - 1, n + 2 * h - 1] = kk
            A[n + 2 * h, n + 2 * h] = kk


@njit(cache=True)
def omega_derivative(p, d, omega, H, q, out):
    """dR/domega at fixed q (only the linear part depends on omega)."""
    n = 2 * H + 1
    m, c = p[P_M], p[P_C]
    out[:] = 0.0
    for h in range(1, H + 1):
        a, b = q[2 * h - 1], q[2 * h]
        out[2 * h - 1] = -2.0 * m * h * h * omega * a + c * h * b
        out[2 * h] = -2.0 * m * h * h * omega * b - c * h * a
    if d == 8:
        md = p[P_MD]
        for h in range(1, H + 1):
            out[n + 2 * h - 1] = -2.0 * md * h * h * omega * q[n + 2 * h - 1]
            out[n + 2 * h] = -2.0 * md * h * h * omega * q[n + 2 * h]


@njit(cache=True)
def residual(p, d, omega, H, q, s0, R, J, ws):
    """R(q) and dR/dq; returns aft.joint_force's (work, stick share, slipped, s at start)."""
    n = 2 * H + 1
    A, U, coef, jac, pieces, table = ws
    linear_part(p, d, omega, H, A)
    U[:] = q[:n]
    if d == 8:
        U[:] -= q[n:2 * n]
    out = joint_force(p, U, H, s0, coef, jac, pieces, table)
    N = q.shape[0]
    for i in range(N):
        acc = 0.0
        for j in range(N):
            acc += A[i, j] * q[j]
        R[i] = acc
    J[:, :] = A
    for i in range(n):
        R[i] += coef[i]
        for j in range(n):
            J[i, j] += jac[i, j]
            if d == 8:
                J[i, n + j] -= jac[i, j]
    R[1] -= p[P_F0]
    if d == 8:
        for i in range(n):
            R[n + i] -= coef[i]
            for j in range(n):
                J[n + i, j] -= jac[i, j]
                J[n + i, n + j] += jac[i, j]
    return out


@njit(cache=True)
def workspace(d, H):
    n = 2 * H + 1
    N = n * (2 if d == 8 else 1)
    return (np.zeros((N, N)), np.zeros(n), np.zeros(n), np.zeros((n, n)),
            np.zeros((MAX_PIECES, 6)), np.zeros((n, n)))


@njit(cache=True)
def newton(p, d, omega, H, q, s0, tol, max_iter, ws, info):
    """Newton with backtracking on R(q) = 0, in place on q. info receives (iterations,
    residual, work, stick share, slipped, s at start); returns True when converged: the
    residual, relative to f0 and the joint force, below tol."""
    N = q.shape[0]
    R = np.zeros(N)
    J = np.zeros((N, N))
    R_try = np.zeros(N)
    J_try = np.zeros((N, N))
    q_try = np.zeros(N)
    step = np.zeros(N)
    out = residual(p, d, omega, H, q, s0, R, J, ws)
    scale = abs(p[P_F0]) + 1e-300
    norm = np.max(np.abs(R)) / scale
    it = 0
    converged = norm <= tol
    while not converged and it < max_iter:
        it += 1
        step[:] = -R
        Jc = J.copy()
        if not solve_small(Jc, step):
            break
        lam = 1.0
        accepted = False
        for _ in range(30):
            q_try[:] = q + lam * step
            out_try = residual(p, d, omega, H, q_try, s0, R_try, J_try, ws)
            norm_try = np.max(np.abs(R_try)) / scale
            if math.isfinite(norm_try) and norm_try < (1.0 - 1e-4 * lam) * norm:
                accepted = True
                break
            lam *= 0.5
        if not accepted:
            break
        q[:] = q_try
        R[:] = R_try
        J[:, :] = J_try
        out = out_try
        norm = norm_try
        converged = norm <= tol
    info[0] = it
    info[1] = norm
    info[2] = out[0]
    info[3] = out[1]
    info[4] = 1.0 if out[2] else 0.0
    info[5] = out[3]
    return converged


@njit(cache=True)
def extrema(U, H):
    """(min, max) of the trigonometric polynomial U: dense samples, refined by Newton."""
    N = 64 * max(H, 1)
    lo, hi = math.inf, -math.inf
    t_lo, t_hi = 0.0, 0.0
    for i in range(N):
        t = 2.0 * math.pi * i / N
        u = trig(U, H, t, 0)
        if u < lo:
            lo, t_lo = u, t
        if u > hi:
            hi, t_hi = u, t
    for which in range(2):
        t = t_lo if which == 0 else t_hi
        for _ in range(20):
            du = trig(U, H, t, 1)
            d2 = 0.0
            for h in range(1, H + 1):
                d2 -= h * h * (U[2 * h - 1] * math.cos(h * t) + U[2 * h] * math.sin(h * t))
            if d2 == 0.0:
                break
            dt = du / d2
            t -= dt
            if abs(dt) < 1e-14:
                break
        u = trig(U, H, t, 0)
        if which == 0:
            lo = min(lo, u)
        else:
            hi = max(hi, u)
    return lo, hi
