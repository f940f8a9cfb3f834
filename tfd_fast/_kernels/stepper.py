"""Exact fixed-step integration of one forcing period through the joint state machine.

Each joint state is a linear ODE Z' = M Z (see joint.py), so a full step of size h is the matrix
exponential Phi = exp(M h), precomputed per state: the step itself has no truncation error.
When a leave-condition changes sign inside a step, the trajectory inside that step is the Taylor
series of exp(M tau) Z, a polynomial in tau whose scalar projections are root-found to machine
precision; the step is split there and continued in the new state. Extrema of x and y are located
the same way (roots of x' and y'), so ``amp`` is exact to rounding.

The period integrals (energies, first harmonic) use the trapezoidal rule with end corrections
(Euler-Maclaurin), exact to O(h^4) per smooth stretch between transitions; on a stretch without
transitions that wraps the whole period the rule is spectrally accurate.
"""
import math

import numpy as np
from numba import njit

from .joint import (COS, N_MODES, ONE, OPEN, P_C, P_F0, P_K, P_KD, P_KD1, P_M, P_MD,
                    P_MU_GAMMA, P_MU_N0, S, SIN, SLIP_POS, STICK, V, W, X, Y, dot, enter_mode, next_mode,
                    slip_rate_factor)

# largest h * (fastest rate) for which the Taylor series is used; keeps it short and exact
RHO_MAX = 0.5
TAYLOR_MAX = 40
MAX_EVENTS_PER_STEP = 16

# period accumulators
A_EIN, A_EVISC, A_EFRIC, A_HC, A_HS, A_TSTICK, A_XMAX, A_XMIN, A_YMAX, A_YMIN, A_NTRANS = range(11)
N_ACC = 11
# integrands of the period integrals
N_INT = 5


@njit(cache=True)
def fastest_rate(p, d, omega):
    """An upper bound of the fastest rate (1/time) in any joint state: sets the step limit."""
    m, c, k, kd = p[P_M], p[P_C], p[P_K], p[P_KD]
    rate = max(omega, math.sqrt((k + kd) / m), c / m)
    if d == 8:
        md, kd1 = p[P_MD], p[P_KD1]
        rate = max(rate, math.sqrt((kd + kd1) / md) + math.sqrt(kd / m))
    return rate


@njit(cache=True)
def steps_per_period(p, d, omega, n_min):
    """The step count: at least ``n_min`` and small enough that h * rate <= RHO_MAX."""
    period = 2.0 * math.pi / omega
    n = int(math.ceil(period * fastest_rate(p, d, omega) / RHO_MAX))
    return max(n, n_min)


@njit(cache=True)
def expm_small(A, h):
    """exp(A h) by its Taylor series; valid for ||A h|| of order RHO_MAX or less."""
    d = A.shape[0]
    out = np.eye(d)
    term = np.eye(d)
    tmp = np.zeros((d, d))
    for n in range(1, TAYLOR_MAX):
        # term = term @ A * h / n
        for i in range(d):
            for j in range(d):
                acc = 0.0
                for l in range(d):
                    acc += term[i, l] * A[l, j]
                tmp[i, j] = acc * h / n
        term[:, :] = tmp
        out += term
        if np.max(np.abs(term)) <= 1e-18 * np.max(np.abs(out)):
            break
    return out


@njit(cache=True)
def step_matrices(M, h):
    """Phi[mode] = exp(M[mode] h) for all joint states."""
    d = M.shape[1]
    Phi = np.zeros((N_MODES, d, d))
    for mode in range(N_MODES):
        Phi[mode] = expm_small(M[mode], h)
    return Phi


@njit(cache=True)
def taylor(A, Z, dt, coef):
    """Fill coef[n] = A^n Z / n!; returns how many terms matter over an interval dt."""
    d = Z.shape[0]
    coef[0, :] = Z
    scale = np.max(np.abs(Z)) + 1e-300
    n_terms = 1
    for n in range(1, coef.shape[0]):
        big = 0.0
        for i in range(d):
            acc = 0.0
            for j in range(d):
                acc += A[i, j] * coef[n - 1, j]
            acc /= n
            coef[n, i] = acc
            big = max(big, abs(acc))
        n_terms = n + 1
        if big * dt**n <= 1e-18 * scale:
            break
    return n_terms


@njit(cache=True)
def taylor_eval(coef, n_terms, tau, out):
    """out = sum_n coef[n] tau^n (Horner)."""
    out[:] = coef[n_terms - 1]
    for n in range(n_terms - 2, -1, -1):
        for i in range(out.shape[0]):
            out[i] = out[i] * tau + coef[n, i]


@njit(cache=True)
def project(coef, n_terms, g, a):
    """a[n] = g . coef[n]: the scalar polynomial of a linear functional along the trajectory."""
    for n in range(n_terms):
        a[n] = dot(g, coef[n])


@njit(cache=True)
def poly_root(a, n_terms, dt):
    """Root in (0, dt] of sum a[n] tau^n, given p(0) <= 0 < p(dt): safeguarded Newton."""
    lo, hi = 0.0, dt
    p0 = a[0]
    p1 = 0.0
    for n in range(n_terms - 1, -1, -1):
        p1 = p1 * dt + a[n]
    tau = dt * (-p0) / (p1 - p0) if p0 < 0.0 else 0.5 * dt
    for _ in range(100):
        p = 0.0
        dp = 0.0
        for n in range(n_terms - 1, -1, -1):
            dp = dp * tau + p
            p = p * tau + a[n]
        if p > 0.0:
            hi = tau
        else:
            lo = tau
        new = tau - p / dp if dp != 0.0 else 0.5 * (lo + hi)
        if not (lo < new < hi):
            new = 0.5 * (lo + hi)
        if abs(new - tau) <= 1e-16 * dt or hi - lo <= 1e-15 * dt:
            return new
        tau = new
    return tau


@njit(cache=True)
def integrands(Z, mode, p, d, omega, f, df, with_derivatives):
    """Integrands of the period integrals at Z (and their time derivatives if asked).

    f = [f0 cos(wt) x', c x'^2, fn s', x cos(wt), x sin(wt)].
    """
    m, c, k, f0, kd = p[P_M], p[P_C], p[P_K], p[P_F0], p[P_KD]
    mu_gamma = p[P_MU_GAMMA]
    x, v, cs, sn = Z[X], Z[V], Z[COS], Z[SIN]
    w = Z[W] if d == 8 else 0.0
    udot = v - w
    r = slip_rate_factor(mode, mu_gamma)
    u = x - Z[Y] if d == 8 else x
    if mode == STICK:
        fn = kd * (u - Z[S])
        dfn = kd * udot
    elif mode == OPEN:
        fn = 0.0
        dfn = 0.0
    else:
        sign = 1.0 if mode == SLIP_POS else -1.0
        fn = sign * (Z[ONE] * p[P_MU_N0] + mu_gamma * kd * u)
        dfn = sign * mu_gamma * kd * udot
    sdot = r * udot
    f[0] = f0 * cs * v
    f[1] = c * v * v
    f[2] = fn * sdot
    f[3] = x * cs
    f[4] = x * sn
    if with_derivatives:
        ax = (f0 * cs - c * v - k * x - fn) / m
        ay = (fn - p[P_KD1] * Z[Y]) / p[P_MD] if d == 8 else 0.0
        df[0] = f0 * (-omega * sn * v + cs * ax)
        df[1] = 2.0 * c * v * ax
        df[2] = dfn * sdot + fn * r * (ax - ay)
        df[3] = v * cs - omega * x * sn
        df[4] = v * sn + omega * x * cs


@njit(cache=True)
def extremum_scan(coef, n_terms, a_buf, za, zb, dt, d, acc, work):
    """If x' (or y') changes sign on [0, dt], locate the extremum and update max/min."""
    for vel, pos, i_max, i_min in ((V, X, A_XMAX, A_XMIN), (W, Y, A_YMAX, A_YMIN)):
        if vel >= d:
            break
        if za[vel] * zb[vel] < 0.0:
            for n in range(n_terms):
                a_buf[n] = coef[n, vel] if za[vel] < 0.0 else -coef[n, vel]
            tau = poly_root(a_buf, n_terms, dt)
            taylor_eval(coef, n_terms, tau, work)
            acc[i_max] = max(acc[i_max], work[pos])
            acc[i_min] = min(acc[i_min], work[pos])


@njit(cache=True)
def track_extrema(Z, d, acc):
    acc[A_XMAX] = max(acc[A_XMAX], Z[X])
    acc[A_XMIN] = min(acc[A_XMIN], Z[X])
    if d == 8:
        acc[A_YMAX] = max(acc[A_YMAX], Z[Y])
        acc[A_YMIN] = min(acc[A_YMIN], Z[Y])


@njit(cache=True)
def _record(rec, row, Z, mode, F, d):
    rec[row, 0] = Z[X]
    rec[row, 1] = Z[Y] if d == 8 else 0.0
    rec[row, 2] = dot(F[mode], Z)
    rec[row, 3] = mode


@njit(cache=True)
def period(Z, mode, p, d, omega, n_steps, M, F, G, Phi, cos_tab, sin_tab, acc, ws_coef, ws_vec,
           rec):
    """Integrate one forcing period from phase 0, in place on Z; returns the final joint state.

    Z must be consistent with ``mode`` (joint.consistent_mode) and have Z[COS] = 1, Z[SIN] = 0.
    acc (N_ACC) receives the period integrals, time stuck, extrema and the transition count.
    ws_coef (TAYLOR_MAX, d) and ws_vec (8, max(d, TAYLOR_MAX)) are caller-provided workspace.
    rec, if it has n_steps + 1 rows, receives x, y, fn and the joint state at every grid point.
    """
    h = 2.0 * math.pi / omega / n_steps
    acc[:] = 0.0
    acc[A_XMAX] = acc[A_XMIN] = Z[X]
    if d == 8:
        acc[A_YMAX] = acc[A_YMIN] = Z[Y]
    znew = ws_vec[0, :d]
    zs = ws_vec[1, :d]
    fa = ws_vec[2, :N_INT]
    fb = ws_vec[3, :N_INT]
    df_start = ws_vec[4, :N_INT]
    df_end = ws_vec[5, :N_INT]
    a_buf = ws_vec[6]
    df_tmp = ws_vec[7, :N_INT]
    record = rec.shape[0] > n_steps
    if record:
        _record(rec, 0, Z, mode, F, d)
    integrands(Z, mode, p, d, omega, fa, df_start, True)
    for i in range(n_steps):
        # full exact step in the current state
        P = Phi[mode]
        for r in range(d):
            if r == ONE or r == COS or r == SIN:
                continue
            s_ = 0.0
            for j in range(d):
                s_ += P[r, j] * Z[j]
            znew[r] = s_
        znew[ONE] = 1.0
        znew[COS] = cos_tab[i + 1]
        znew[SIN] = sin_tab[i + 1]
        leaves = dot(G[mode, 0], znew) > 0.0 or dot(G[mode, 1], znew) > 0.0
        if not leaves:
            integrands(znew, mode, p, d, omega, fb, df_tmp, False)
            for q in range(N_INT):
                acc[q] += 0.5 * h * (fa[q] + fb[q])
                fa[q] = fb[q]
            if mode == STICK:
                acc[A_TSTICK] += h
            if Z[V] * znew[V] < 0.0 or (d == 8 and Z[W] * znew[W] < 0.0):
                nt = taylor(M[mode], Z, h, ws_coef)
                extremum_scan(ws_coef, nt, a_buf, Z, znew, h, d, acc, zs)
            Z[:] = znew
            track_extrema(Z, d, acc)
            if record:
                _record(rec, i + 1, Z, mode, F, d)
            continue
        # a transition inside this step: close the smooth stretch, then split the step
        integrands(Z, mode, p, d, omega, fa, df_end, True)
        for q in range(N_INT):
            acc[q] += h * h / 12.0 * (df_start[q] - df_end[q])
        left = h
        for n_ev in range(MAX_EVENTS_PER_STEP + 1):
            nt = taylor(M[mode], Z, left, ws_coef)
            taylor_eval(ws_coef, nt, left, znew)
            tau = left
            event = -1
            if n_ev < MAX_EVENTS_PER_STEP:
                for e in range(2):
                    if dot(G[mode, e], znew) > 0.0:
                        project(ws_coef, nt, G[mode, e], a_buf)
                        t_e = poly_root(a_buf, nt, left)
                        if t_e < tau:
                            tau = t_e
                            event = e
            if event >= 0:
                taylor_eval(ws_coef, nt, tau, zs)
            else:
                zs[:] = znew
            # the piece [0, tau] in the current state
            extremum_scan(ws_coef, nt, a_buf, Z, zs, tau, d, acc, znew)
            integrands(Z, mode, p, d, omega, fa, df_start, True)
            integrands(zs, mode, p, d, omega, fb, df_end, True)
            for q in range(N_INT):
                acc[q] += 0.5 * tau * (fa[q] + fb[q]) + tau * tau / 12.0 * (df_start[q] - df_end[q])
            if mode == STICK:
                acc[A_TSTICK] += tau
            Z[:] = zs
            track_extrema(Z, d, acc)
            left -= tau
            if event < 0:
                break
            mode = next_mode(mode, event, Z, d)
            enter_mode(Z, mode, p, d)
            acc[A_NTRANS] += 1.0
            if left <= 0.0:
                break
        # back on the grid: the forcing phase is known exactly there
        Z[ONE] = 1.0
        Z[COS] = cos_tab[i + 1]
        Z[SIN] = sin_tab[i + 1]
        integrands(Z, mode, p, d, omega, fa, df_start, True)
        if record:
            _record(rec, i + 1, Z, mode, F, d)
    integrands(Z, mode, p, d, omega, fb, df_end, True)
    for q in range(N_INT):
        acc[q] += h * h / 12.0 * (df_start[q] - df_end[q])
    return mode
