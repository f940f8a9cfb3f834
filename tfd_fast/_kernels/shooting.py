"""Steady state as the fixed point of the period map: Newton (shooting) with plain iteration
as the fallback, all in nopython code so a point costs one call."""
import math

import numpy as np
from numba import njit

from .joint import COS, ONE, P_KD1, S, SIN, STICK, V, W, X, Y, consistent_mode, mode_data
from .stepper import (A_EFRIC, A_EIN, A_EVISC, A_HC, A_HS, A_NTRANS, A_TSTICK, A_XMAX, A_XMIN,
                      A_YMAX, A_YMIN, N_ACC, TAYLOR_MAX, period, step_matrices,
                      steps_per_period)

# result vector layout (steady.py turns it into a SteadyState)
(R_AMP, R_OFFSET, R_AMP_H1, R_PHASE, R_AMP_TUNER, R_OFFSET_TUNER, R_E_INPUT, R_E_VISCOUS,
 R_E_FRICTION, R_STICK_FRACTION, R_ALWAYS_STUCK, R_PERIODS, R_STATUS, R_RESIDUAL, R_MODE,
 R_STEPS) = range(16)
N_RESULT = 16

# status codes; steady.MESSAGES explains each
OK, NOT_CONVERGED, DIVERGED, DRIFT = 0, 1, 2, 3

# plain periods taken whenever a Newton step fails to reduce the residual
PLAIN_BURST = 8
FD_STEP = 1e-7


@njit(cache=True)
def solve_small(A, b):
    """Solve A x = b in place (Gaussian elimination, partial pivoting); False if singular."""
    n = b.shape[0]
    big = np.max(np.abs(A)) + 1e-300
    for col in range(n):
        piv = col
        for r in range(col + 1, n):
            if abs(A[r, col]) > abs(A[piv, col]):
                piv = r
        if abs(A[piv, col]) <= 1e-13 * big:
            return False
        if piv != col:
            for c in range(n):
                A[col, c], A[piv, c] = A[piv, c], A[col, c]
            b[col], b[piv] = b[piv], b[col]
        for r in range(col + 1, n):
            f = A[r, col] / A[col, col]
            for c in range(col, n):
                A[r, c] -= f * A[col, c]
            b[r] -= f * b[col]
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for c in range(r + 1, n):
            acc -= A[r, c] * b[c]
        b[r] = acc / A[r, r]
    return True


@njit(cache=True)
def unknowns(d):
    """Positions in Z of the period map's unknowns: x, v, s (and y, w)."""
    if d == 8:
        return np.array([X, V, S, Y, W])
    return np.array([X, V, S])


@njit(cache=True)
def phase_zero(Z):
    Z[ONE] = 1.0
    Z[COS] = 1.0
    Z[SIN] = 0.0


@njit(cache=True)
def response_scale(acc, d):
    scale = 0.5 * (acc[A_XMAX] - acc[A_XMIN])
    if d == 8:
        scale = max(scale, 0.5 * (acc[A_YMAX] - acc[A_YMIN]))
    return max(scale, 1e-300)


@njit(cache=True)
def finite(Z):
    for i in range(Z.shape[0]):
        if not math.isfinite(Z[i]):
            return False
    return True


@njit(cache=True)
def steady_state(p, d, omega, n_min, tol, max_periods, warmup, z0, mode0, out, z_out):
    """Converged steady state at ``omega`` from the seed ``z0`` (length d) in joint state ``mode0``.

    Writes the result vector (R_* layout) to ``out`` and the final state at phase 0 to ``z_out``.
    ``tol`` bounds the period-map residual |z(T) - z(0)|, scaled by the response amplitude
    (velocities by omega times it). ``max_periods`` counts every integrated period, including
    those of the finite-difference Jacobian.
    """
    n = steps_per_period(p, d, omega, n_min)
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
    acc_fd = np.zeros(N_ACC)
    no_rec = np.zeros((0, 4))
    idx = unknowns(d)
    nq = idx.shape[0]
    i_s = 2  # s is the third unknown
    J = np.zeros((nq, nq))
    rhs = np.zeros(nq)

    zb = z0.copy()
    phase_zero(zb)
    mode_b = consistent_mode(zb, mode0, p, d)
    periods = 0
    for _ in range(warmup):
        mode_b = period(zb, mode_b, p, d, omega, n, M, F, G, Phi, cos_tab, sin_tab, acc,
                        ws_coef, ws_vec, no_rec)
        periods += 1
        phase_zero(zb)
    z1 = zb.copy()
    zj = zb.copy()
    status = NOT_CONVERGED
    res = math.inf
    res_prev = math.inf
    plain_left = 0
    mode1 = mode_b
    while True:
        z1[:] = zb
        mode1 = period(z1, mode_b, p, d, omega, n, M, F, G, Phi, cos_tab, sin_tab, acc,
                       ws_coef, ws_vec, no_rec)
        periods += 1
        phase_zero(z1)
        if not finite(z1):
            status = DIVERGED
            break
        scale = response_scale(acc, d)
        res = 0.0
        for j in range(nq):
            r = abs(z1[idx[j]] - zb[idx[j]]) / scale
            if idx[j] == V or idx[j] == W:
                r /= omega
            res = max(res, r)
        if res <= tol:
            status = OK
            break
        if periods >= max_periods:
            break
        if plain_left > 0 or res > 0.5 * res_prev:
            # Newton is not contracting (or is resting): integrate on from the period's end
            if plain_left == 0:
                plain_left = PLAIN_BURST
            plain_left -= 1
            res_prev = math.inf if plain_left == 0 else res
            zb[:] = z1
            mode_b = consistent_mode(zb, mode1, p, d)
            continue
        res_prev = res
        # finite-difference Jacobian of the period map in the unknowns
        for j in range(nq):
            eps = FD_STEP * scale * (omega if (idx[j] == V or idx[j] == W) else 1.0)
            zj[:] = zb
            zj[idx[j]] += eps
            mj = consistent_mode(zj, mode_b, p, d)
            period(zj, mj, p, d, omega, n, M, F, G, Phi, cos_tab, sin_tab, acc_fd, ws_coef,
                   ws_vec, no_rec)
            periods += 1
            for i in range(nq):
                J[i, j] = (zj[idx[i]] - z1[idx[i]]) / eps
        for i in range(nq):
            J[i, i] -= 1.0
            rhs[i] = -(z1[idx[i]] - zb[idx[i]])
        if mode_b == STICK and acc[A_NTRANS] == 0.0:
            # never left STICK: any constant slip is steady, so hold s where it is
            J[i_s, :] = 0.0
            J[:, i_s] = 0.0
            J[i_s, i_s] = 1.0
            rhs[i_s] = 0.0
        if not solve_small(J, rhs):
            plain_left = PLAIN_BURST
            continue
        for i in range(nq):
            zb[idx[i]] += rhs[i]
        if not finite(zb):
            status = DIVERGED
            break
        mode_b = consistent_mode(zb, mode1, p, d)

    if status == NOT_CONVERGED and d == 8 and p[P_KD1] == 0.0:
        status = DRIFT
    T = 2.0 * math.pi / omega
    out[R_AMP] = 0.5 * (acc[A_XMAX] - acc[A_XMIN])
    out[R_OFFSET] = 0.5 * (acc[A_XMAX] + acc[A_XMIN])
    a1 = 2.0 / T * acc[A_HC]
    b1 = 2.0 / T * acc[A_HS]
    out[R_AMP_H1] = math.hypot(a1, b1)
    out[R_PHASE] = math.atan2(b1, a1)
    if d == 8:
        out[R_AMP_TUNER] = 0.5 * (acc[A_YMAX] - acc[A_YMIN])
        out[R_OFFSET_TUNER] = 0.5 * (acc[A_YMAX] + acc[A_YMIN])
    else:
        out[R_AMP_TUNER] = 0.0
        out[R_OFFSET_TUNER] = 0.0
    out[R_E_INPUT] = acc[A_EIN]
    out[R_E_VISCOUS] = acc[A_EVISC]
    out[R_E_FRICTION] = acc[A_EFRIC]
    out[R_STICK_FRACTION] = acc[A_TSTICK] / T
    out[R_ALWAYS_STUCK] = 1.0 if (mode_b == STICK and acc[A_NTRANS] == 0.0) else 0.0
    out[R_PERIODS] = periods
    out[R_STATUS] = status
    out[R_RESIDUAL] = res
    out[R_MODE] = mode1
    out[R_STEPS] = n
    z_out[:] = z1
