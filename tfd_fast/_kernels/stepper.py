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

from .joint import (N_MODES, OPEN, P_C, P_F0, P_K, P_KD, P_KD1, P_M, P_MD, P_MU_GAMMA,
                    P_MU_N0, S, SLIP_POS, STICK, V, W, X, Y, dot, enter_mode, mode_data,
                    next_mode, slip_rate_factor)

# largest h * (fastest rate) for which the Taylor series is used; keeps it short and exact
RHO_MAX = 0.5
TAYLOR_MAX = 40
MAX_EVENTS_PER_STEP = 16

# period accumulators
A_EIN, A_EVISC, A_EFRIC, A_HC, A_HS, A_TSTICK, A_XMAX, A_XMIN, A_YMAX, A_YMIN, A_NTRANS = range(11)
N_ACC = 11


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


@njit(cache=True, inline="always")
def joint_force(Z, mode, p, d):
    """fn and its time derivative in ``mode``."""
    kd, mu_gamma = p[P_KD], p[P_MU_GAMMA]
    u = Z[X] - Z[Y] if d == 8 else Z[X]
    udot = Z[V] - Z[W] if d == 8 else Z[V]
    if mode == STICK:
        return kd * (u - Z[S]), kd * udot
    if mode == OPEN:
        return 0.0, 0.0
    sign = 1.0 if mode == SLIP_POS else -1.0
    return sign * (p[P_MU_N0] + mu_gamma * kd * u), sign * mu_gamma * kd * udot


@njit(cache=True)
def first_crossing(a, n_terms, dt, g_end, d_buf):
    """Earliest tau in (0, dt] where the polynomial g(tau) = sum a[n] tau^n, inside (<= 0) at
    0, crosses to > 0; inf if it does not. Catches a crossing and return within the interval
    (a graze: g' > 0 at 0 and < 0 at dt, and g > 0 at its maximum)."""
    if g_end > 0.0:
        return poly_root(a, n_terms, dt)
    if n_terms < 2 or a[1] <= 0.0:
        return math.inf
    slope_end = 0.0
    size = 0.0
    for n in range(n_terms - 1, 0, -1):
        slope_end = slope_end * dt + n * a[n]
    for n in range(n_terms):
        size += abs(a[n]) * dt**n
    if slope_end >= 0.0:
        return math.inf
    for n in range(n_terms - 1):
        d_buf[n] = -(n + 1) * a[n + 1]
    t_max = poly_root(d_buf, n_terms - 1, dt)
    g_max = 0.0
    for n in range(n_terms - 1, -1, -1):
        g_max = g_max * t_max + a[n]
    if g_max <= 1e-12 * size:
        return math.inf
    return poly_root(a, n_terms, t_max)


@njit(cache=True, inline="always")
def may_graze(ga, gb, ma, mb):
    """Could g, inside at both ends of a step (ga, gb <= 0) with slopes*h ma, mb, have poked
    outside in between? A cheap screen: the maximum of the quadratic through the end slopes,
    with a margin of a quarter of the slopes (the cubic term it misses is of relative size
    omega h, a few per cent)."""
    if ma <= 0.0 or mb >= 0.0:
        return False
    t_star = ma / (ma - mb)
    return ga + 0.5 * ma * t_star > -0.25 * (ma - mb)


@njit(cache=True, inline="always")
def integrand_values(Z, mode, p, d):
    """Integrands of the period integrals at Z:
    f0 cos(wt) x' (input), c x'^2 (viscous), fn s' (friction), x cos(wt), x sin(wt)."""
    x, v, cs, sn = Z[X], Z[V], Z[d - 2], Z[d - 1]
    udot = v - Z[W] if d == 8 else v
    fn, _ = joint_force(Z, mode, p, d)
    sdot = slip_rate_factor(mode, p[P_MU_GAMMA]) * udot
    return p[P_F0] * cs * v, p[P_C] * v * v, fn * sdot, x * cs, x * sn


@njit(cache=True)
def integrand_rates(Z, mode, p, d, omega):
    """Time derivatives of integrand_values at Z, for the end corrections."""
    m, c, k, f0 = p[P_M], p[P_C], p[P_K], p[P_F0]
    x, v, cs, sn = Z[X], Z[V], Z[d - 2], Z[d - 1]
    udot = v - Z[W] if d == 8 else v
    fn, dfn = joint_force(Z, mode, p, d)
    r = slip_rate_factor(mode, p[P_MU_GAMMA])
    ax = (f0 * cs - c * v - k * x - fn) / m
    ay = (fn - p[P_KD1] * Z[Y]) / p[P_MD] if d == 8 else 0.0
    return (f0 * (-omega * sn * v + cs * ax), 2.0 * c * v * ax,
            dfn * r * udot + fn * r * (ax - ay), v * cs - omega * x * sn,
            v * sn + omega * x * cs)


@njit(cache=True)
def piece_integrals(za, zb, mode, p, d, omega, dt):
    """Corrected trapezoid (O(dt^5)) of the five integrands over a piece in one joint state."""
    a0, a1, a2, a3, a4 = integrand_values(za, mode, p, d)
    b0, b1, b2, b3, b4 = integrand_values(zb, mode, p, d)
    da0, da1, da2, da3, da4 = integrand_rates(za, mode, p, d, omega)
    db0, db1, db2, db3, db4 = integrand_rates(zb, mode, p, d, omega)
    t, c = 0.5 * dt, dt * dt / 12.0
    return (t * (a0 + b0) + c * (da0 - db0), t * (a1 + b1) + c * (da1 - db1),
            t * (a2 + b2) + c * (da2 - db2), t * (a3 + b3) + c * (da3 - db3),
            t * (a4 + b4) + c * (da4 - db4))


@njit(cache=True)
def extrema_inside(coef, n_terms, a_buf, za, zb, dt, d, work):
    """x and y at a turning point inside [0, dt] (where x' or y' changes sign); NaN if none."""
    x_ext = math.nan
    y_ext = math.nan
    for vel, pos in ((V, X), (W, Y)):
        if vel == W and d != 8:
            break
        if za[vel] * zb[vel] < 0.0:
            for n in range(n_terms):
                a_buf[n] = coef[n, vel] if za[vel] < 0.0 else -coef[n, vel]
            tau = poly_root(a_buf, n_terms, dt)
            taylor_eval(coef, n_terms, tau, work)
            if pos == X:
                x_ext = work[X]
            else:
                y_ext = work[Y]
    return x_ext, y_ext


@njit(cache=True, inline="always")
def widen(lo, hi, v):
    """The range [lo, hi] grown to hold v (a NaN v, no turning point, changes nothing)."""
    if v < lo:
        lo = v
    if v > hi:
        hi = v
    return lo, hi


@njit(cache=True)
def setup(p, d, omega, n_steps):
    """Everything a period needs that depends only on the parameters, omega and the step:

    (M, F, G, GM, Phi, Bf, cos_tab, sin_tab): the joint-state data of joint.mode_data, the
    rates of the leave conditions GM[mode, e] = G[mode, e] M[mode], the step
    matrices Phi[mode] = exp(M h), the forcing part of each step Bf[mode, i] (Phi applied to the
    forcing components at grid point i) and the forcing phase at the grid points.
    """
    h = 2.0 * math.pi / omega / n_steps
    M, F, G, Lf = mode_data(p, d, omega)
    Phi = step_matrices(M, h)
    cos_tab = np.cos(2.0 * math.pi * np.arange(n_steps + 1) / n_steps)
    sin_tab = np.sin(2.0 * math.pi * np.arange(n_steps + 1) / n_steps)
    cos_tab[n_steps] = 1.0
    sin_tab[n_steps] = 0.0
    nq = d - 3
    Bf = np.zeros((N_MODES, n_steps, nq))
    for mode in range(N_MODES):
        for i in range(n_steps):
            for r in range(nq):
                Bf[mode, i, r] = (Phi[mode, r, d - 3] + Phi[mode, r, d - 2] * cos_tab[i]
                                  + Phi[mode, r, d - 1] * sin_tab[i])
    # time derivatives of the leave conditions: g' = (G M) . Z
    GM = np.zeros((N_MODES, 2, d))
    for mode in range(N_MODES):
        for e in range(2):
            for j in range(d):
                acc = 0.0
                for l in range(d):
                    acc += G[mode, e, l] * M[mode, l, j]
                GM[mode, e, j] = acc
    return M, F, G, GM, Phi, Bf, cos_tab, sin_tab


@njit(cache=True)
def workspace(d):
    """Scratch arrays for period(): Taylor coefficients and five work vectors."""
    return np.zeros((TAYLOR_MAX, d)), np.zeros((5, max(d, TAYLOR_MAX)))


@njit(cache=True)
def _record(rec, row, Z, mode, F, d):
    rec[row, 0] = Z[X]
    rec[row, 1] = Z[Y] if d == 8 else 0.0
    rec[row, 2] = dot(F[mode], Z)
    rec[row, 3] = mode


@njit(cache=True, inline="always")
def _set_phase(Z, d, i, cos_tab, sin_tab):
    Z[d - 3] = 1.0
    Z[d - 2] = cos_tab[i]
    Z[d - 1] = sin_tab[i]


@njit(cache=True, inline="always")
def advance(P, b, src, dst, d):
    """dst[:d-3] = P[:d-3, :d-3] @ src[:d-3] + b: one exact step of the dynamic state.

    Written out for the two state sizes: loops of run-time length cost four times as much.
    """
    if d == 6:
        z0, z1, z2 = src[0], src[1], src[2]
        dst[0] = b[0] + P[0, 0] * z0 + P[0, 1] * z1 + P[0, 2] * z2
        dst[1] = b[1] + P[1, 0] * z0 + P[1, 1] * z1 + P[1, 2] * z2
        dst[2] = b[2] + P[2, 0] * z0 + P[2, 1] * z1 + P[2, 2] * z2
    else:
        z0, z1, z2, z3, z4 = src[0], src[1], src[2], src[3], src[4]
        dst[0] = b[0] + P[0, 0] * z0 + P[0, 1] * z1 + P[0, 2] * z2 + P[0, 3] * z3 + P[0, 4] * z4
        dst[1] = b[1] + P[1, 0] * z0 + P[1, 1] * z1 + P[1, 2] * z2 + P[1, 3] * z3 + P[1, 4] * z4
        dst[2] = b[2] + P[2, 0] * z0 + P[2, 1] * z1 + P[2, 2] * z2 + P[2, 3] * z3 + P[2, 4] * z4
        dst[3] = b[3] + P[3, 0] * z0 + P[3, 1] * z1 + P[3, 2] * z2 + P[3, 3] * z3 + P[3, 4] * z4
        dst[4] = b[4] + P[4, 0] * z0 + P[4, 1] * z1 + P[4, 2] * z2 + P[4, 3] * z3 + P[4, 4] * z4


@njit(cache=True, inline="always")
def affine(g, z, d):
    """g . z for a functional g whose forcing part is only its constant (ONE) entry."""
    if d == 6:
        return g[3] + g[0] * z[0] + g[1] * z[1] + g[2] * z[2]
    return g[5] + g[0] * z[0] + g[1] * z[1] + g[2] * z[2] + g[3] * z[3] + g[4] * z[4]


@njit(cache=True, inline="always")
def dot_full(g, z, d):
    """g . z over the whole augmented state (forcing included)."""
    if d == 6:
        return g[0] * z[0] + g[1] * z[1] + g[2] * z[2] + g[3] * z[3] + g[4] * z[4] + g[5] * z[5]
    return (g[0] * z[0] + g[1] * z[1] + g[2] * z[2] + g[3] * z[3] + g[4] * z[4] + g[5] * z[5]
            + g[6] * z[6] + g[7] * z[7])


@njit(cache=True, inline="always")
def copy_state(src, dst, d):
    if d == 6:
        dst[0], dst[1], dst[2] = src[0], src[1], src[2]
    else:
        dst[0], dst[1], dst[2], dst[3], dst[4] = src[0], src[1], src[2], src[3], src[4]


@njit(cache=True)
def period(Z, mode, p, d, omega, n_steps, system, acc, ws_coef, ws_vec, rec):
    """Integrate one forcing period from phase 0, in place on Z; returns the final joint state.

    Z must be consistent with ``mode`` (joint.consistent_mode) and at phase 0. ``system`` is
    setup(p, d, omega, n_steps); ws_coef, ws_vec come from workspace(d). acc (N_ACC) receives
    the period integrals, time stuck, extrema and the transition count. rec, if it has
    n_steps + 1 rows, receives x, y, fn and the joint state at every grid point.
    """
    M, F, G, GM, Phi, Bf, cos_tab, sin_tab = system
    h = 2.0 * math.pi / omega / n_steps
    tunable = d == 8
    znew = ws_vec[0, :d]
    zs = ws_vec[1, :d]
    work = ws_vec[2, :d]
    a_buf = ws_vec[3]
    d_buf = ws_vec[4]
    # accumulators live in locals (registers) in the hot loop; acc is written once at the end
    xmax = xmin = Z[X]
    ymax = ymin = Z[Y] if tunable else 0.0
    t_stick = 0.0
    n_trans = 0
    e_in = e_visc = e_fric = h_c = h_s = 0.0
    record = rec.shape[0] > n_steps
    if record:
        _record(rec, 0, Z, mode, F, d)
    fa0, fa1, fa2, fa3, fa4 = integrand_values(Z, mode, p, d)
    # end correction of the current smooth stretch: + h^2/12 (f'(start) - f'(end))
    c0, c1, c2, c3, c4 = integrand_rates(Z, mode, p, d, omega)
    # the current joint state's step, forcing table, leave conditions and their rates
    P, Bm, g_out0, g_out1 = Phi[mode], Bf[mode], G[mode, 0], G[mode, 1]
    gm0, gm1 = GM[mode, 0], GM[mode, 1]
    ga0, ga1 = affine(g_out0, Z, d), affine(g_out1, Z, d)
    ma0, ma1 = h * dot_full(gm0, Z, d), h * dot_full(gm1, Z, d)
    for i in range(n_steps):
        # full exact step in the current joint state; the forcing part is tabulated
        advance(P, Bm[i], Z, znew, d)
        _set_phase(znew, d, i + 1, cos_tab, sin_tab)
        gb0, gb1 = affine(g_out0, znew, d), affine(g_out1, znew, d)
        mb0, mb1 = h * dot_full(gm0, znew, d), h * dot_full(gm1, znew, d)
        if (gb0 <= 0.0 and gb1 <= 0.0 and not may_graze(ga0, gb0, ma0, mb0)
                and not may_graze(ga1, gb1, ma1, mb1)):
            ga0, ga1, ma0, ma1 = gb0, gb1, mb0, mb1
            fb0, fb1, fb2, fb3, fb4 = integrand_values(znew, mode, p, d)
            e_in += 0.5 * h * (fa0 + fb0)
            e_visc += 0.5 * h * (fa1 + fb1)
            e_fric += 0.5 * h * (fa2 + fb2)
            h_c += 0.5 * h * (fa3 + fb3)
            h_s += 0.5 * h * (fa4 + fb4)
            fa0, fa1, fa2, fa3, fa4 = fb0, fb1, fb2, fb3, fb4
            if mode == STICK:
                t_stick += h
            if Z[V] * znew[V] < 0.0 or (tunable and Z[W] * znew[W] < 0.0):
                nt = taylor(M[mode], Z, h, ws_coef)
                x_ext, y_ext = extrema_inside(ws_coef, nt, a_buf, Z, znew, h, d, work)
                xmin, xmax = widen(xmin, xmax, x_ext)
                ymin, ymax = widen(ymin, ymax, y_ext)
            copy_state(znew, Z, d)
            _set_phase(Z, d, i + 1, cos_tab, sin_tab)
            xmin, xmax = widen(xmin, xmax, Z[X])
            if tunable:
                ymin, ymax = widen(ymin, ymax, Z[Y])
            if record:
                _record(rec, i + 1, Z, mode, F, d)
            continue
        # a transition inside this step: close the smooth stretch, then split the step
        d0, d1, d2, d3, d4 = integrand_rates(Z, mode, p, d, omega)
        corr = h * h / 12.0
        e_in += corr * (c0 - d0)
        e_visc += corr * (c1 - d1)
        e_fric += corr * (c2 - d2)
        h_c += corr * (c3 - d3)
        h_s += corr * (c4 - d4)
        left = h
        for n_ev in range(MAX_EVENTS_PER_STEP + 1):
            nt = taylor(M[mode], Z, left, ws_coef)
            taylor_eval(ws_coef, nt, left, znew)
            tau = left
            event = -1
            if n_ev < MAX_EVENTS_PER_STEP:
                for e in range(2):
                    project(ws_coef, nt, G[mode, e], a_buf)
                    t_e = first_crossing(a_buf, nt, left, dot(G[mode, e], znew), d_buf)
                    if t_e < tau:
                        tau = t_e
                        event = e
            if event >= 0:
                taylor_eval(ws_coef, nt, tau, zs)
            else:
                zs[:] = znew
            # the piece [0, tau] in the current joint state
            x_ext, y_ext = extrema_inside(ws_coef, nt, a_buf, Z, zs, tau, d, work)
            xmin, xmax = widen(xmin, xmax, x_ext)
            ymin, ymax = widen(ymin, ymax, y_ext)
            q0, q1, q2, q3, q4 = piece_integrals(Z, zs, mode, p, d, omega, tau)
            e_in += q0
            e_visc += q1
            e_fric += q2
            h_c += q3
            h_s += q4
            if mode == STICK:
                t_stick += tau
            Z[:] = zs
            xmin, xmax = widen(xmin, xmax, Z[X])
            if tunable:
                ymin, ymax = widen(ymin, ymax, Z[Y])
            left -= tau
            if event < 0:
                break
            mode = next_mode(mode, event, Z, d)
            enter_mode(Z, mode, p, d)
            n_trans += 1
            if left <= 0.0:
                break
        # back on the grid, where the forcing phase is known exactly
        _set_phase(Z, d, i + 1, cos_tab, sin_tab)
        P, Bm, g_out0, g_out1 = Phi[mode], Bf[mode], G[mode, 0], G[mode, 1]
        gm0, gm1 = GM[mode, 0], GM[mode, 1]
        ga0, ga1 = affine(g_out0, Z, d), affine(g_out1, Z, d)
        ma0, ma1 = h * dot_full(gm0, Z, d), h * dot_full(gm1, Z, d)
        fa0, fa1, fa2, fa3, fa4 = integrand_values(Z, mode, p, d)
        c0, c1, c2, c3, c4 = integrand_rates(Z, mode, p, d, omega)
        if record:
            _record(rec, i + 1, Z, mode, F, d)
    d0, d1, d2, d3, d4 = integrand_rates(Z, mode, p, d, omega)
    corr = h * h / 12.0
    acc[A_EIN] = e_in + corr * (c0 - d0)
    acc[A_EVISC] = e_visc + corr * (c1 - d1)
    acc[A_EFRIC] = e_fric + corr * (c2 - d2)
    acc[A_HC] = h_c + corr * (c3 - d3)
    acc[A_HS] = h_s + corr * (c4 - d4)
    acc[A_TSTICK] = t_stick
    acc[A_XMAX] = xmax
    acc[A_XMIN] = xmin
    acc[A_YMAX] = ymax
    acc[A_YMIN] = ymin
    acc[A_NTRANS] = n_trans
    return mode
