"""Steady state as the fixed point of the period map: Newton (shooting) with plain iteration
as the fallback, all in nopython code so a point costs one call.

The unknowns are the dynamic state (q, v, s) at phase 0. Two kinds of neutral direction (a
Floquet multiplier exactly 1, a family of periodic orbits) are handled rather than given up on:
- a contact that never leaves STICK: any constant slip is steady, so its s is held;
- a rigid-body mode of K (a DOF without spring to ground, a tuner with kd1 = 0): translating
  it, with the slips of the contacts it moves, is a symmetry while every such contact slips
  with a constant limit (mu_gamma = 0); the Newton system is bordered with the condition that
  the step has no component along it. Only a real runaway along it is DRIFT.
"""
import math

import numpy as np
from numba import njit

from ..schema import TI_RESULT, TI_STATUSES
from .joint import C_MU_GAMMA, STICK, consistent_mode
from .stepper import (A_EIN, A_EVISC, A_HC, A_HS, acc_layout, contact_motion,
                      new_cache, period, phase_tables, sizes, workspace)

# result vector layout (steady.py turns it into a SteadyState): the index of each name in
# schema.TI_RESULT; status codes: the index of each name in schema.TI_STATUSES (steady.MESSAGES
# explains each)
(R_AMP, R_OFFSET, R_AMP_H1, R_PHASE, R_E_INPUT, R_E_VISCOUS, R_E_FRICTION, R_STICK_FRACTION,
 R_ALWAYS_STUCK, R_PERIODS, R_STATUS, R_RESIDUAL, R_STEPS, R_FLOQUET, R_CACHE_MISSES,
 R_CACHE_LOOKUPS) = (TI_RESULT.index(name) for name in (
    "amp", "offset", "amp_h1", "phase", "e_input", "e_viscous", "e_friction", "stick_fraction",
    "always_stuck", "periods", "status", "residual", "steps", "floquet", "cache_misses",
    "cache_lookups"))
N_RESULT = len(TI_RESULT)
OK, NOT_CONVERGED, DIVERGED, DRIFT, UNSTABLE, ENERGY_MISMATCH = (TI_STATUSES.index(name) for name in (
    "ok", "not_converged", "diverged", "drift", "unstable", "energy_mismatch"))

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
# ... and grows means past this many kicks: along a neutral direction (a family of orbits: the
# slip of a stuck contact, a free tuner) a kick moves to a neighbour and stays of its own size
CONFIRM_GROWTH = 4.0
# pivots below this share of the largest entry make the Newton matrix singular: the finite-
# difference Jacobian is good to about 1e-9, so smaller pivots are noise (resonance at c = 0)
SINGULAR = 1e-8
# largest Newton step, relative to the current response amplitude
MAX_STEP = 1e6
# a closed period map whose energy balance misses by more than this share is no steady state
ENERGY_TOL = 1e-3
# a weight of a rigid-body mode on a contact below this is no coupling
RIGID_TOUCH = 1e-12


@njit(cache=True)
def spectral_radius(B):
    """Largest |eigenvalue| of B (overwritten), by repeated squaring."""
    n = B.shape[0]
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
def floquet_radius(Jac, held, neutral, rigid):
    """Largest |multiplier| of the period map D P = Jac + I with the neutral directions left
    out: the held slips (rows and columns dropped) and the neutral rigid-body directions
    (projected out; rigid rows are orthonormal)."""
    nq = Jac.shape[0]
    B = Jac.copy()
    for i in range(nq):
        B[i, i] += 1.0
    for i in range(nq):
        if held[i]:
            B[i, :] = 0.0
            B[:, i] = 0.0
    Bn = np.zeros(nq)
    for r in range(rigid.shape[0]):
        if not neutral[r]:
            continue
        # B <- B (I - n n^T)
        for i in range(nq):
            acc = 0.0
            for c in range(nq):
                acc += B[i, c] * rigid[r, c]
            Bn[i] = acc
        for i in range(nq):
            for c in range(nq):
                B[i, c] -= Bn[i] * rigid[r, c]
    return spectral_radius(B)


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
def phase_zero(Z, nd):
    Z[nd] = 1.0
    Z[nd + 1] = 1.0
    Z[nd + 2] = 0.0


@njit(cache=True)
def consistent(Z, modes, ks):
    """Make every contact's state and slip consistent with Z (joint.consistent_mode)."""
    W, cp = ks[5], ks[6]
    n = ks[0].shape[0]
    for j in range(modes.shape[0]):
        u, ud = contact_motion(W, Z, n, j)
        modes[j], Z[2 * n + j] = consistent_mode(modes[j], cp[j], u, ud, Z[2 * n + j])


@njit(cache=True)
def response_scale(acc, n):
    """The largest half peak-to-peak of any DOF over the period."""
    qmax = acc_layout(n, 0)[0]
    scale = 0.0
    for i in range(n):
        scale = max(scale, 0.5 * (acc[qmax + i] - acc[qmax + n + i]))
    return max(scale, 1e-300)


@njit(cache=True, inline="always")
def unit(i, n, scale, omega):
    """The size that state entry i is measured against: the response amplitude for
    displacements and slips, omega times it for velocities."""
    return scale * omega if n <= i < 2 * n else scale


@njit(cache=True)
def finite(Z):
    for i in range(Z.shape[0]):
        if not math.isfinite(Z[i]):
            return False
    return True


@njit(cache=True)
def residual(z1, zb, nq, n, scale, omega):
    res = 0.0
    for j in range(nq):
        res = max(res, abs(z1[j] - zb[j]) / unit(j, n, scale, omega))
    return res


@njit(cache=True)
def neutral_directions(acc, modes_b, ks, rigid, held, neutral):
    """Which slips are held (contact stuck all period) and which rigid-body directions are
    neutral (they move only contacts that slip or stay open with a constant limit)."""
    n, k, nd, D = sizes(ks)
    cp = ks[6]
    ntrans = acc_layout(n, k)[4]
    held[:] = False
    all_stuck = k > 0
    for j in range(k):
        stuck = modes_b[j] == STICK and acc[ntrans + j] == 0.0
        held[2 * n + j] = stuck
        all_stuck = all_stuck and stuck
    for r in range(rigid.shape[0]):
        neutral[r] = True
        for j in range(k):
            if abs(rigid[r, 2 * n + j]) > RIGID_TOUCH and (held[2 * n + j] or
                                                           cp[j, C_MU_GAMMA] != 0.0):
                neutral[r] = False
    return all_stuck


@njit(cache=True)
def newton_step(Jac, F, held, neutral, rigid, A, rhs):
    """The Newton step (in rhs[:nq]) of Jac step = -F, held slips fixed, bordered by the
    neutral rigid-body directions (no step along them); False if singular."""
    nq = F.shape[0]
    nb = 0
    for r in range(rigid.shape[0]):
        if neutral[r]:
            nb += 1
    m = nq + nb
    A[:, :] = 0.0
    A[:nq, :nq] = Jac
    for i in range(nq):
        rhs[i] = -F[i]
    for i in range(m, rhs.shape[0]):
        rhs[i] = 0.0
    for i in range(nq):
        if held[i]:
            # never left STICK: any constant slip is steady, so hold s where it is
            A[i, :] = 0.0
            A[:, i] = 0.0
            A[i, i] = 1.0
            rhs[i] = 0.0
    b = nq
    for r in range(rigid.shape[0]):
        if neutral[r]:
            for i in range(nq):
                A[i, b] = rigid[r, i]
                A[b, i] = rigid[r, i]
            rhs[b] = 0.0
            b += 1
    if m == A.shape[0]:
        return solve_small(A, rhs)
    return solve_small(A[:m, :m].copy(), rhs[:m])


@njit(cache=True)
def fd_jacobian(zb, modes_b, z1, ks, resp, omega, n_steps, cache, tabs, ws, acc_fd, scale,
                Jac, zj, mj):
    """Forward-difference Jacobian of P(z) - z in the unknowns (nq periods)."""
    n, k, nd, D = sizes(ks)
    no_rec = np.zeros((0, 1))
    for j in range(nd):
        eps = FD_STEP * unit(j, n, scale, omega)
        zj[:] = zb
        zj[j] += eps
        mj[:] = modes_b
        consistent(zj, mj, ks)
        period(zj, mj, ks, resp, omega, n_steps, cache, tabs, ws, acc_fd, no_rec)
        for i in range(nd):
            Jac[i, j] = (zj[i] - z1[i]) / eps
        Jac[j, j] -= 1.0


@njit(cache=True)
def broyden(Jac, step, z1, zb, F_prev):
    """Correct Jac with what the last step taught (one period, no finite differences)."""
    nq = step.shape[0]
    dq2 = 0.0
    for i in range(nq):
        dq2 += step[i] * step[i]
    for i in range(nq):
        y = (z1[i] - zb[i]) - F_prev[i]
        for j in range(nq):
            y -= Jac[i, j] * step[j]
        for j in range(nq):
            Jac[i, j] += y * step[j] / dq2


@njit(cache=True)
def confirm_unstable(z1, modes1, ks, resp, omega, n_steps, cache, tabs, ws, acc_fd, scale,
                     zj, mj):
    """(grows, multiplier): disturb the orbit by CONFIRM_KICK of its amplitude and integrate
    CONFIRM_PERIODS periods; near grazing the Jacobian of the non-smooth map can mislead."""
    n, k, nd, D = sizes(ks)
    no_rec = np.zeros((0, 1))
    zj[:] = z1
    zj[resp] += CONFIRM_KICK * scale
    mj[:] = modes1
    consistent(zj, mj, ks)
    for _ in range(CONFIRM_PERIODS):
        period(zj, mj, ks, resp, omega, n_steps, cache, tabs, ws, acc_fd, no_rec)
        phase_zero(zj, nd)
    gap = residual(zj, z1, nd, n, scale, omega)
    if gap > CONFIRM_GROWTH * CONFIRM_KICK:
        return True, math.nan
    return False, (max(gap, 1e-300) / CONFIRM_KICK) ** (1.0 / CONFIRM_PERIODS)


@njit(cache=True)
def rigid_offset(z, rigid):
    """The largest |position along a rigid-body direction| of z (its q and s part)."""
    big = 0.0
    for r in range(rigid.shape[0]):
        acc = 0.0
        for i in range(rigid.shape[1]):
            acc += rigid[r, i] * z[i]
        big = max(big, abs(acc))
    return big


@njit(cache=True, nogil=True)
def steady_state(ks, resp, omega, n_steps, tol, max_periods, warmup, z0, modes0, rigid, slots,
                 out, z_out, modes_out, acc_out):
    """Converged steady state at ``omega`` from the seed ``z0`` (length D) in the contact states
    ``modes0``.

    ks: the structure's kernel arrays (steady.py); resp: the response DOF; rigid: orthonormal
    rigid-body directions in the unknowns (rows of length 2n + k); slots: size of the step
    matrix table. Writes the result vector (R_* layout) to ``out``, the final state at phase 0
    to ``z_out``, its contact states to ``modes_out`` and the final period's accumulators
    (stepper.acc_layout) to ``acc_out``. ``tol`` bounds the period-map residual
    |z(T) - z(0)|, scaled by the response amplitude (velocities by omega times it).
    ``max_periods`` counts every integrated period, including the Jacobian's.
    """
    n, k, nd, D = sizes(ks)
    cache = new_cache(ks, slots)
    tabs = phase_tables(n_steps)
    ws = workspace(ks)
    acc = np.zeros(acc_out.shape[0])
    acc_fd = np.zeros(acc_out.shape[0])
    no_rec = np.zeros((0, 1))
    nq = nd
    nr = rigid.shape[0]
    Jac = np.zeros((nq, nq))
    A = np.zeros((nq + nr, nq + nr))
    rhs = np.zeros(nq + nr)
    held = np.zeros(nq, np.bool_)
    neutral = np.zeros(max(nr, 1), np.bool_)

    zb = z0.copy()
    modes_b = modes0.copy()
    phase_zero(zb, nd)
    consistent(zb, modes_b, ks)
    periods = 0
    for _ in range(warmup):
        period(zb, modes_b, ks, resp, omega, n_steps, cache, tabs, ws, acc, no_rec)
        periods += 1
        phase_zero(zb, nd)
    offset_start = rigid_offset(zb, rigid)
    z1 = zb.copy()
    zj = zb.copy()
    z_good = zb.copy()   # the image of the last iterate before a Newton step
    modes1 = modes_b.copy()
    mj = modes_b.copy()
    modes_good = modes_b.copy()
    burst = PLAIN_BURST
    F_prev = np.zeros(nq)
    step = np.zeros(nq)
    status = NOT_CONVERGED
    res = math.inf
    res_prev = math.inf
    plain_left = 0
    have_jac = False     # Jac approximates D(P - I) near zb
    stepped = False      # the last update of zb was a (quasi-)Newton step
    jac_fresh = False    # ... with a finite-difference Jacobian rather than a Broyden update
    floquet = math.nan
    polished = False
    scale = 1e-300
    while True:
        z1[:] = zb
        modes1[:] = modes_b
        period(z1, modes1, ks, resp, omega, n_steps, cache, tabs, ws, acc, no_rec)
        periods += 1
        phase_zero(z1, nd)
        if not (finite(z1) and finite(acc)):
            status = DIVERGED
            break
        scale = response_scale(acc, n)
        res = residual(z1, zb, nq, n, scale, omega)
        all_stuck = neutral_directions(acc, modes_b, ks, rigid, held, neutral)
        # Below tol after a quasi-Newton step, one more step (one period) takes the error from
        # about tol / (1 - floquet) to rounding: the residual alone understates it.
        polish = stepped and not polished and res > POLISH * tol
        if res <= tol and not polish:
            status = OK
            if have_jac:
                floquet = floquet_radius(Jac, held, neutral, rigid)
                # a stuck orbit is linear and damped, never repelling; on the edge of the stuck
                # family the finite differences see one-sided slips that say otherwise
                if floquet > 1.0 + UNSTABLE_MARGIN and not all_stuck:
                    grows, mult = confirm_unstable(z1, modes1, ks, resp, omega, n_steps, cache,
                                                   tabs, ws, acc_fd, scale, zj, mj)
                    periods += CONFIRM_PERIODS
                    if grows:
                        status = UNSTABLE
                    else:
                        # it decayed: the multiplier it shows is the better estimate
                        floquet = mult
            break
        if periods >= max_periods:
            break
        if res <= tol:
            polished = True
        contracting = res <= 0.5 * res_prev
        if stepped and contracting:
            broyden(Jac, step, z1, zb, F_prev)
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
            modes_b[:] = modes_good
            consistent(zb, modes_b, ks)
            stepped = False
            res_prev = math.inf
            continue
        stepped = False
        if plain_left > 0:
            plain_left -= 1
            res_prev = math.inf
            zb[:] = z1
            modes_b[:] = modes1
            consistent(zb, modes_b, ks)
            continue
        if not have_jac:
            fd_jacobian(zb, modes_b, z1, ks, resp, omega, n_steps, cache, tabs, ws, acc_fd,
                        scale, Jac, zj, mj)
            periods += nq
            have_jac = True
            jac_fresh = True
        for i in range(nq):
            F_prev[i] = z1[i] - zb[i]
        step_size = math.inf
        if newton_step(Jac, F_prev, held, neutral, rigid, A, rhs):
            step_size = 0.0
            for i in range(nq):
                step_size = max(step_size, abs(rhs[i]) / unit(i, n, scale, omega))
        if not step_size <= MAX_STEP:
            # singular, or a leap no physical response makes (resonance without damping)
            plain_left = burst
            burst = min(2 * burst, MAX_BURST)
            have_jac = False
            continue
        z_good[:] = z1
        modes_good[:] = modes1
        for i in range(nq):
            step[i] = rhs[i]
            zb[i] += rhs[i]
        if not finite(zb):
            status = DIVERGED
            break
        res_prev = res
        stepped = True
        modes_b[:] = modes1
        consistent(zb, modes_b, ks)

    # a run that did not settle and moved along a rigid-body direction by more than the
    # response amplitude runs away: no periodic steady state
    if status == NOT_CONVERGED and nr > 0 and \
            abs(rigid_offset(z1, rigid) - offset_start) > scale:
        status = DRIFT
    if status == OK:
        status = energy_check(acc, ks, scale)
    results(acc, ks, resp, omega, tol, modes_b, status, periods, res, floquet, n_steps, cache,
            out)
    z_out[:] = z1
    modes_out[:] = modes1
    acc_out[:] = acc


@njit(cache=True)
def energy_check(acc, ks, scale):
    """OK, or ENERGY_MISMATCH where the work of the forcing does not match the dissipation,
    measured against the energies or against the work the force could do over the response
    where they all vanish (a blade held still by a tuned absorber)."""
    n, k, nd, D = sizes(ks)
    efric = acc_layout(n, k)[2]
    e_fric = 0.0
    for j in range(k):
        e_fric += acc[efric + j]
    f_re, f_im = ks[8], ks[9]
    force = 0.0
    for i in range(n):
        force += f_re[i] ** 2 + f_im[i] ** 2
    gap = abs(acc[A_EIN] - acc[A_EVISC] - e_fric)
    size = max(abs(acc[A_EIN]) + acc[A_EVISC] + abs(e_fric), math.pi * math.sqrt(force) * scale)
    return ENERGY_MISMATCH if gap > ENERGY_TOL * (size + 1e-300) else OK


@njit(cache=True)
def results(acc, ks, resp, omega, tol, modes_b, status, periods, res, floquet, n_steps, cache,
            out):
    """The result vector of the final period (the per-DOF and per-contact values stay in acc)."""
    n, k, nd, D = sizes(ks)
    qmax, qmin, efric, tstick, ntrans, _ = acc_layout(n, k)
    T = 2.0 * math.pi / omega
    out[R_AMP] = 0.5 * (acc[qmax + resp] - acc[qmin + resp])
    out[R_OFFSET] = 0.5 * (acc[qmax + resp] + acc[qmin + resp])
    a1 = 2.0 / T * acc[A_HC]
    b1 = 2.0 / T * acc[A_HS]
    out[R_AMP_H1] = math.hypot(a1, b1)
    out[R_PHASE] = math.atan2(b1, a1)
    out[R_E_INPUT] = acc[A_EIN]
    out[R_E_VISCOUS] = acc[A_EVISC]
    e_fric = 0.0
    t_stick = 0.0
    always_stuck = k > 0
    for j in range(k):
        e_fric += acc[efric + j]
        t_stick += acc[tstick + j]
        # A period whose friction work is below tol of the input is stuck to within the
        # solver's tolerance: Newton can land on the edge of the stuck family (any constant
        # slip is steady), where a vanishing slip per period remains. Its offset depends on
        # history like any other.
        never_slips = modes_b[j] == STICK and acc[ntrans + j] == 0.0
        barely_slips = (acc[tstick + j] >= 0.99 * T and
                        acc[efric + j] <= tol * abs(acc[A_EIN]))
        always_stuck = always_stuck and (never_slips or barely_slips)
    out[R_E_FRICTION] = e_fric
    out[R_STICK_FRACTION] = t_stick / T / max(k, 1)
    out[R_ALWAYS_STUCK] = 1.0 if always_stuck else 0.0
    out[R_PERIODS] = periods
    out[R_STATUS] = status
    out[R_RESIDUAL] = res
    out[R_STEPS] = n_steps
    out[R_FLOQUET] = floquet
    out[R_CACHE_MISSES] = cache[6][1]
    out[R_CACHE_LOOKUPS] = cache[6][0]
