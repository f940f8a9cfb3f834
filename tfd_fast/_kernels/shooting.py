"""Steady state as the fixed point of the period map: Newton (shooting) with plain iteration
as the fallback, all in nopython code so a point costs one call."""
import math

import numpy as np
from numba import njit

from .joint import P_F0, P_KD1, STICK, V, W, X, consistent_mode
from .stepper import (A_EFRIC, A_EIN, A_EVISC, A_HC, A_HS, A_NTRANS, A_TSTICK, A_XMAX, A_XMIN,
                      A_YMAX, A_YMIN, N_ACC, period, setup, steps_per_period, workspace)

# result vector layout (steady.py turns it into a SteadyState)
(R_AMP, R_OFFSET, R_AMP_H1, R_PHASE, R_AMP_TUNER, R_OFFSET_TUNER, R_E_INPUT, R_E_VISCOUS,
 R_E_FRICTION, R_STICK_FRACTION, R_ALWAYS_STUCK, R_PERIODS, R_STATUS, R_RESIDUAL, R_MODE,
 R_STEPS, R_FLOQUET) = range(17)
N_RESULT = 17

# status codes; steady.MESSAGES explains each
OK, NOT_CONVERGED, DIVERGED, DRIFT, UNSTABLE, ENERGY_MISMATCH = 0, 1, 2, 3, 4, 5

# plain periods taken when a Newton step with a fresh Jacobian fails to reduce the residual,
# doubled at each such failure up to MAX_BURST
PLAIN_BURST = 8
MAX_BURST = 512
FD_STEP = 1e-7
POLISH = 1e-4
# a periodic solution whose largest |Floquet multiplier| exceeds 1 by more than this repels;
# within it of 1 it is neutral (undamped or decoupled motion that never dies out)
UNSTABLE_MARGIN = 1e-6
# an orbit flagged repelling is disturbed by this share of its amplitude and integrated this
# many periods: only if the disturbance grows is it reported unstable
CONFIRM_KICK = 1e-6
CONFIRM_PERIODS = 40
# pivots below this share of the largest entry make the Newton matrix singular: the finite-
# difference Jacobian is good to about 1e-9, so smaller pivots are noise (resonance at c = 0)
SINGULAR = 1e-8
# largest Newton step, relative to the current response amplitude
MAX_STEP = 1e6
# a closed period map whose energy balance misses by more than this share is no steady state
ENERGY_TOL = 1e-3


@njit(cache=True)
def spectral_radius(G, stuck, i_s):
    """Largest |multiplier| of the period map, D P = G + I, by repeated squaring.

    With ``stuck``, the neutral slip direction (multiplier exactly 1) is left out.
    """
    n = G.shape[0]
    B = G.copy()
    for i in range(n):
        B[i, i] += 1.0
    if stuck:
        B[i_s, :] = 0.0
        B[:, i_s] = 0.0
    nb = np.max(np.abs(B))
    if nb == 0.0:
        return 0.0
    log_norm = math.log(nb)
    B /= nb
    power = 1.0
    C = np.zeros((n, n))
    for _ in range(40):
        # B = B @ B, by hand: numba's matmul would need scipy's BLAS
        for i in range(n):
            for j in range(n):
                acc = 0.0
                for l in range(n):
                    acc += B[i, l] * B[l, j]
                C[i, j] = acc
        B[:, :] = C
        nb = np.max(np.abs(B))
        if nb == 0.0:
            return 0.0
        B /= nb
        log_norm = 2.0 * log_norm + math.log(nb)
        power *= 2.0
    return math.exp(log_norm / power)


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
        if abs(A[piv, col]) <= SINGULAR * big:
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
    return np.arange(d - 3)


@njit(cache=True)
def phase_zero(Z):
    d = Z.shape[0]
    Z[d - 3] = 1.0
    Z[d - 2] = 1.0
    Z[d - 1] = 0.0


@njit(cache=True)
def response_scale(acc, d):
    scale = 0.5 * (acc[A_XMAX] - acc[A_XMIN])
    if d == 8:
        scale = max(scale, 0.5 * (acc[A_YMAX] - acc[A_YMIN]))
    return max(scale, 1e-300)


@njit(cache=True, inline="always")
def unit(i, scale, omega):
    """The size that state entry i is measured against: the response amplitude for
    displacements and slip, omega times it for velocities."""
    return scale * omega if (i == V or i == W) else scale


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
    system = setup(p, d, omega, n)
    ws_coef, ws_vec = workspace(d)
    acc = np.zeros(N_ACC)
    acc_fd = np.zeros(N_ACC)
    no_rec = np.zeros((0, 4))
    idx = unknowns(d)
    nq = idx.shape[0]
    i_s = 2  # s is the third unknown
    Jac = np.zeros((nq, nq))
    A = np.zeros((nq, nq))
    rhs = np.zeros(nq)

    zb = z0.copy()
    phase_zero(zb)
    mode_b = consistent_mode(zb, mode0, p, d)
    periods = 0
    for _ in range(warmup):
        mode_b = period(zb, mode_b, p, d, omega, n, system, acc,
                        ws_coef, ws_vec, no_rec)
        periods += 1
        phase_zero(zb)
    z1 = zb.copy()
    zj = zb.copy()
    z_good = zb.copy()   # the image of the last iterate before a Newton step
    mode_good = mode_b
    burst = PLAIN_BURST
    F_prev = np.zeros(nq)
    step = np.zeros(nq)
    # a tuner without spring has a neutral drift direction: Newton would wander along it, so
    # only plain integration (what a physical run does) decides where it settles, if anywhere
    newton = not (d == 8 and p[P_KD1] == 0.0)
    status = NOT_CONVERGED
    res = math.inf
    res_prev = math.inf
    plain_left = 0
    have_jac = False     # Jac approximates D(P - I) near zb
    stepped = False      # the last update of zb was a (quasi-)Newton step
    jac_fresh = False    # ... with a finite-difference Jacobian rather than a Broyden update
    floquet = math.nan
    polished = False
    mode1 = mode_b
    while True:
        z1[:] = zb
        mode1 = period(z1, mode_b, p, d, omega, n, system, acc,
                       ws_coef, ws_vec, no_rec)
        periods += 1
        phase_zero(z1)
        if not (finite(z1) and finite(acc)):
            status = DIVERGED
            break
        scale = response_scale(acc, d)
        res = 0.0
        for j in range(nq):
            res = max(res, abs(z1[idx[j]] - zb[idx[j]]) / unit(idx[j], scale, omega))
        stuck = mode_b == STICK and acc[A_NTRANS] == 0.0
        # Below tol after a quasi-Newton step, one more step (one period) takes the error from
        # about tol / (1 - floquet) to rounding: the residual alone understates it.
        polish = stepped and not polished and res > POLISH * tol
        if res <= tol and not polish:
            status = OK
            if have_jac:
                floquet = spectral_radius(Jac, stuck, i_s)
                # a stuck orbit is linear and damped, never repelling; on the edge of the stuck
                # family the finite differences see one-sided slips that say otherwise
                if floquet > 1.0 + UNSTABLE_MARGIN and not stuck:
                    # near grazing the Jacobian of the non-smooth map can mislead too: believe
                    # it only if a small disturbance of the orbit really grows
                    zj[:] = z1
                    zj[X] += CONFIRM_KICK * scale
                    mj = consistent_mode(zj, mode1, p, d)
                    for _ in range(CONFIRM_PERIODS):
                        mj = period(zj, mj, p, d, omega, n, system, acc_fd, ws_coef, ws_vec,
                                    no_rec)
                        phase_zero(zj)
                    periods += CONFIRM_PERIODS
                    gap = 0.0
                    for j in range(nq):
                        gap = max(gap, abs(zj[idx[j]] - z1[idx[j]]) / unit(idx[j], scale, omega))
                    if gap > CONFIRM_KICK:
                        status = UNSTABLE
                    else:
                        # it decayed: the multiplier it shows is the better estimate
                        floquet = (max(gap, 1e-300) / CONFIRM_KICK) ** (1.0 / CONFIRM_PERIODS)
            break
        if periods >= max_periods:
            break
        if res <= tol:
            polished = True
        contracting = res <= 0.5 * res_prev
        if stepped and contracting:
            # Broyden: correct Jac with what the last step taught (one period, no FD)
            dq2 = 0.0
            for i in range(nq):
                dq2 += step[i] * step[i]
            for i in range(nq):
                y = (z1[idx[i]] - zb[idx[i]]) - F_prev[i]
                for j in range(nq):
                    y -= Jac[i, j] * step[j]
                for j in range(nq):
                    Jac[i, j] += y * step[j] / dq2
            jac_fresh = False
        elif stepped:
            # The step did not pay: back to where plain integration had got to, then a fresh
            # Jacobian, or, if it was fresh, a burst of plain periods, longer each time, so that
            # a stubborn point ends as plain integration (which settles on any attractor)
            have_jac = False
            if jac_fresh:
                plain_left = burst
                burst = min(2 * burst, MAX_BURST)
            zb[:] = z_good
            mode_b = consistent_mode(zb, mode_good, p, d)
            stepped = False
            res_prev = math.inf
            continue
        stepped = False
        if not newton or plain_left > 0:
            plain_left = max(plain_left - 1, 0)
            res_prev = math.inf
            zb[:] = z1
            mode_b = consistent_mode(zb, mode1, p, d)
            continue
        if not have_jac:
            # finite-difference Jacobian of the period map in the unknowns
            for j in range(nq):
                eps = FD_STEP * unit(idx[j], scale, omega)
                zj[:] = zb
                zj[idx[j]] += eps
                mj = consistent_mode(zj, mode_b, p, d)
                period(zj, mj, p, d, omega, n, system, acc_fd, ws_coef,
                       ws_vec, no_rec)
                periods += 1
                for i in range(nq):
                    Jac[i, j] = (zj[idx[i]] - z1[idx[i]]) / eps
                Jac[j, j] -= 1.0
            have_jac = True
            jac_fresh = True
        A[:, :] = Jac
        for i in range(nq):
            F_prev[i] = z1[idx[i]] - zb[idx[i]]
            rhs[i] = -F_prev[i]
        if stuck:
            # never left STICK: any constant slip is steady, so hold s where it is
            A[i_s, :] = 0.0
            A[:, i_s] = 0.0
            A[i_s, i_s] = 1.0
            rhs[i_s] = 0.0
        step_size = math.inf
        if solve_small(A, rhs):
            step_size = 0.0
            for i in range(nq):
                step_size = max(step_size, abs(rhs[i]) / unit(idx[i], scale, omega))
        if not step_size <= MAX_STEP:
            # singular, or a leap no physical response makes (resonance without damping)
            plain_left = burst
            burst = min(2 * burst, MAX_BURST)
            have_jac = False
            continue
        z_good[:] = z1
        mode_good = mode1
        for i in range(nq):
            step[i] = rhs[i]
            zb[idx[i]] += rhs[i]
        if not finite(zb):
            status = DIVERGED
            break
        res_prev = res
        stepped = True
        mode_b = consistent_mode(zb, mode1, p, d)

    if status == NOT_CONVERGED and d == 8 and p[P_KD1] == 0.0:
        status = DRIFT
    if status == OK:
        gap = abs(acc[A_EIN] - acc[A_EVISC] - acc[A_EFRIC])
        # measured against the energies, or against the work f0 could do over the response
        # where they all vanish (a blade held still by a tuned absorber)
        size = max(abs(acc[A_EIN]) + acc[A_EVISC] + abs(acc[A_EFRIC]),
                   math.pi * abs(p[P_F0]) * response_scale(acc, d))
        if gap > ENERGY_TOL * (size + 1e-300):
            status = ENERGY_MISMATCH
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
    # A period whose friction work is below tol of the input is stuck to within the solver's
    # tolerance: Newton can land on the edge of the stuck family (any constant slip is steady),
    # where a vanishing slip per period remains. Its offset depends on history like any other.
    never_slips = mode_b == STICK and acc[A_NTRANS] == 0.0
    barely_slips = (acc[A_TSTICK] >= 0.99 * T and acc[A_EFRIC] <= tol * abs(acc[A_EIN]))
    out[R_ALWAYS_STUCK] = 1.0 if (never_slips or barely_slips) else 0.0
    out[R_PERIODS] = periods
    out[R_STATUS] = status
    out[R_RESIDUAL] = res
    out[R_MODE] = mode1
    out[R_STEPS] = n
    out[R_FLOQUET] = floquet
    z_out[:] = z1
