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
from collections import namedtuple

import numpy as np
from numba import njit

from ..schema import TI_RESULT, TI_STATUSES
from .dense import copy_vector, eigen_radius, product_into, solve_small
from .joint import (
    C_LIMIT_V,
    C_MU_GAMMA,
    STICK,
    consistent_mode,
    is_coupled_normal,
    is_gap,
    partner,
)
from .stepper import (
    A_EIN,
    A_EVISC,
    A_HC,
    A_HS,
    EXACT_INTEGRALS,
    acc_layout,
    any_period,
    build_rates,
    clear_cache,
    contact_motion,
    couple_tangent,
    new_cache,
    phase_tables,
    sizes,
    stored_energy,
    workspace,
)
from .tangent import clear_powers, consistent_jacobian, dense_rows, tangent_workspace

# result vector layout (steady.py turns it into a SteadyState): the index of each name in
# schema.TI_RESULT; status codes: the index of each name in schema.TI_STATUSES (steady.MESSAGES
# explains each)
(
    R_AMP,
    R_OFFSET,
    R_AMP_H1,
    R_PHASE,
    R_E_INPUT,
    R_E_VISCOUS,
    R_E_FRICTION,
    R_STICK_FRACTION,
    R_ALWAYS_STUCK,
    R_PERIODS,
    R_STATUS,
    R_RESIDUAL,
    R_STEPS,
    R_FLOQUET,
    R_CACHE_MISSES,
    R_CACHE_LOOKUPS,
) = range(len(TI_RESULT))  # the names of TI_RESULT in order (tests/test_layers.py checks)
N_RESULT = len(TI_RESULT)
OK, NOT_CONVERGED, DIVERGED, DRIFT, UNSTABLE, ENERGY_MISMATCH = (
    TI_STATUSES.index(name)
    for name in ("ok", "not_converged", "diverged", "drift", "unstable", "energy_mismatch")
)

# plain periods taken when a Newton step with a fresh Jacobian fails to reduce the residual,
# doubled at each such failure up to MAX_BURST
PLAIN_BURST = 8
MAX_BURST = 512
# a Newton step that does not pay is halved, down to this share, before falling back to plain
# periods (each try costs one period)
MIN_DAMPING = 1.0 / 8.0
# ... and a step (or share of one) pays if it reduces the residual by this share of its size
# (Armijo's sufficient decrease)
ARMIJO = 1e-4
POLISH = 1e-4
# a periodic solution whose largest |Floquet multiplier| exceeds 1 by more than this repels;
# within it of 1 it is neutral (undamped or decoupled motion that never dies out)
UNSTABLE_MARGIN = 1e-6
# an orbit flagged repelling is disturbed by this share of its amplitude and integrated this
# many periods: only if the disturbance grows is it reported unstable
CONFIRM_KICK = 1e-6
CONFIRM_PERIODS = 40
# ... or, where the Jacobian's multiplier is close to 1 (an orbit next to a fold), as many as
# that multiplier needs to grow a kick whose share along its direction may be this small, past
# CONFIRM_GROWTH (at most CONFIRM_MAX_PERIODS): in 40 periods a multiplier of 1.0056 (the
# middle branch of the Fig. 5 fold) grows 1.25 x, and the disturbed run had called it decaying
CONFIRM_SHARE = 1e-2
CONFIRM_MAX_PERIODS = 4000
# ... and grows means past this many kicks: along a neutral direction (a family of orbits: the
# slip of a stuck contact, a free tuner) a kick moves to a neighbour and stays of its own size
CONFIRM_GROWTH = 4.0
# largest Newton step, relative to the current response amplitude
MAX_STEP = 1e6
# the energy balance of the final period, e_input - e_viscous - e_friction = the change of the
# stored energy over it (exact for any trajectory, converged or not), may miss by this share of
# the energies: the period integrals are exact (integrals.py), so a miss is an integration fault
ENERGY_TOL = 1e-9
# a closed period map whose stored energy still changes by more than this share of the energies
# per period is no steady state (the change follows the residual: 3e-5 measured at tol 1e-3)
BALANCE_TOL = 1e-3
# from this many unknowns the largest multiplier comes from LAPACK's eigenvalues (floquet_radius):
# 50 ms against 124-175 ms of 40 squarings at 401 (the 200-DOF chain), about even at 123 (the
# 24-sector disk); the squarings' power stays where a multiplier grows (kick_along reads it)
EIG_FROM = 128
# a weight of a rigid-body mode on a contact below this is no coupling
RIGID_TOUCH = 1e-12


@njit(cache=True, _nrt=False, inline="always")
def largest_abs(B):
    big = 0.0
    for i in range(B.shape[0]):
        for c in range(B.shape[1]):
            big = max(big, abs(B[i, c]))
    return big


@njit(cache=True)
def spectral_radius(B):
    """Largest |eigenvalue| of B (overwritten), by repeated squaring."""
    n = B.shape[0]
    nb = largest_abs(B)
    if nb == 0.0:
        return 0.0
    log_norm = math.log(nb)
    B /= nb
    power = 1.0
    C = np.zeros((n, n))
    for _ in range(40):
        product_into(C, B, B, n)
        nb = largest_abs(C)
        if nb == 0.0:
            return 0.0
        # B = C / nb, no temporary
        inv = 1.0 / nb
        for i in range(n):
            for c in range(n):
                B[i, c] = C[i, c] * inv
        log_norm = 2.0 * log_norm + math.log(nb)
        power *= 2.0
    return math.exp(log_norm / power)


@njit(cache=True)
def floquet_radius(Jac, held, neutral, rigid):
    """(largest |multiplier|, B) of the period map D P = Jac + I with the neutral directions
    left out: the held slips (rows and columns dropped) and the neutral rigid-body directions
    (projected out; rigid rows are orthonormal). B ends as a high power of D P scaled to its
    largest entry: the projector on the growing directions, whose column c is the share of a
    kick along state c that grows (kick_along). From EIG_FROM unknowns a stable map's
    multiplier comes from its eigenvalues instead, and B is left unscaled (not read there)."""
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
    if nq >= EIG_FROM:
        radius = eigen_radius(B.copy())
        if radius <= 1.0 + UNSTABLE_MARGIN:
            return radius, B
    return spectral_radius(B), B


@njit(cache=True, _nrt=False)
def phase_zero(Z, nd):
    Z[nd] = 1.0
    Z[nd + 1] = 1.0
    Z[nd + 2] = 0.0


@njit(cache=True, _nrt=False)
def consistent(Z, modes, ks):
    """Make every contact's state and slip consistent with Z (joint.consistent_mode)."""
    W, cp = ks.W, ks.cp
    n = ks.MinvK.shape[0]
    for j in range(modes.shape[0]):
        u, ud = contact_motion(W, Z, n, j)
        v, vd = contact_motion(W, Z, n, partner(j, cp[j]))
        modes[j], Z[2 * n + j] = consistent_mode(modes[j], cp[j], u, ud, Z[2 * n + j], v, vd)
    for j in range(modes.shape[0]):
        if is_coupled_normal(cp[j]):
            # a 2D contact is open or closed as its normal row says (its tangential row's own
            # test, mu (n0 + kn v) <= 0, can round the other way on the level)
            couple_tangent(Z, modes, j, ks)


@njit(cache=True, _nrt=False)
def response_scale(acc, n):
    """The largest half peak-to-peak of any DOF over the period."""
    qmax = acc_layout(n, 0)[0]
    scale = 0.0
    for i in range(n):
        scale = max(scale, 0.5 * (acc[qmax + i] - acc[qmax + n + i]))
    return max(scale, 1e-300)


@njit(cache=True, _nrt=False, inline="always")
def unit(i, n, scale, omega):
    """The size that state entry i is measured against: the response amplitude for
    displacements and slips, omega times it for velocities."""
    return scale * omega if n <= i < 2 * n else scale


@njit(cache=True, _nrt=False)
def finite(Z):
    for i in range(Z.shape[0]):
        if not math.isfinite(Z[i]):
            return False
    return True


@njit(cache=True, _nrt=False)
def residual(z1, zb, nq, n, scale, omega):
    res = 0.0
    for j in range(nq):
        res = max(res, abs(z1[j] - zb[j]) / unit(j, n, scale, omega))
    return res


@njit(cache=True, _nrt=False)
def neutral_directions(acc, modes_b, ks, rigid, held, neutral):
    """Which slips are held (contact stuck all period) and which rigid-body directions are
    neutral (they move only contacts that slip or stay open with a constant limit)."""
    n, k, nd, D = sizes(ks)
    cp = ks.cp
    ntrans = acc_layout(n, k)[4]
    for i in range(held.shape[0]):
        held[i] = False
    all_stuck = k > 0
    for j in range(k):
        stuck = modes_b[j] == STICK and acc[ntrans + j] == 0.0
        # a gap's s is no state of its law (never in its force, never moving): held too
        held[2 * n + j] = stuck or is_gap(cp[j])
        all_stuck = all_stuck and stuck
    for r in range(rigid.shape[0]):
        neutral[r] = True
        for j in range(k):
            moving_limit = cp[j, C_MU_GAMMA] != 0.0 or cp[j, C_LIMIT_V] != 0.0
            if abs(rigid[r, 2 * n + j]) > RIGID_TOUCH and (held[2 * n + j] or moving_limit):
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
def confirm_periods(floquet):
    """The periods a disturbed run needs to see the Jacobian's multiplier ``floquet`` (> 1)
    grow a kick CONFIRM_SHARE of which lies along it past CONFIRM_GROWTH."""
    need = math.log(CONFIRM_GROWTH / CONFIRM_SHARE) / math.log(floquet)
    return int(min(max(CONFIRM_PERIODS, math.ceil(need)), CONFIRM_MAX_PERIODS))


@njit(cache=True, inline="always")
def confirm_unstable(z1, modes1, ks, resp, omega, n_steps, scale, sv, periods, kick):
    """(grows, multiplier): disturb the orbit by CONFIRM_KICK of its amplitude (kick_along:
    at the response DOF, or where that does not reach the growing directions, along them) and
    integrate ``periods`` periods (confirm_periods); near grazing the Jacobian of the non-smooth
    map can mislead. sv: the point's Solver (its step-matrix table, tables, work arrays and
    spare state); kick: floquet_radius's projector on the growing directions."""
    n, k, nd, D = sizes(ks)
    zj, mj = sv.zj, sv.mj
    zj[:] = z1
    kick_along(zj, kick, resp, nd, n, scale, omega)
    mj[:] = modes1
    consistent(zj, mj, ks)
    for _ in range(periods):
        any_period(zj, mj, ks, resp, omega, n_steps, sv.cache, sv.tabs, sv.ws, sv.acc_fd, sv.no_rec, sv.no_tg)
        phase_zero(zj, nd)
    gap = residual(zj, z1, nd, n, scale, omega)
    if gap > CONFIRM_GROWTH * CONFIRM_KICK:
        return True, math.nan
    return False, (max(gap, 1e-300) / CONFIRM_KICK) ** (1.0 / periods)


@njit(cache=True, _nrt=False)
def kick_along(z, P, resp, nd, n, scale, omega):
    """z += a disturbance of CONFIRM_KICK of the response scale: at the response DOF, as ever,
    where CONFIRM_SHARE of that kick grows (column resp of the growing directions' projector P,
    against its largest, in the state's units); else along P's largest column (a growing mode
    that the response DOF's kick misses: a 2D contact's normal DOF, uncoupled from its
    tangential one, repels while the tangential DOF settles)."""
    best, size_resp = 0, 0.0
    size_best = 0.0
    for c in range(nd):
        size = 0.0
        for i in range(nd):
            size = max(size, abs(P[i, c]) * unit(c, n, scale, omega) / unit(i, n, scale, omega))
        if c == resp:
            size_resp = size
        if size > size_best:
            best, size_best = c, size
    if size_resp >= CONFIRM_SHARE * size_best:
        z[resp] += CONFIRM_KICK * scale
        return
    big = 0.0
    for i in range(nd):
        big = max(big, abs(P[i, best]) / unit(i, n, scale, omega))
    for i in range(nd):
        z[i] += CONFIRM_KICK * P[i, best] / big


@njit(cache=True, _nrt=False)
def rigid_offset(z, rigid):
    """The largest |position along a rigid-body direction| of z (its q and s part)."""
    big = 0.0
    for r in range(rigid.shape[0]):
        acc = 0.0
        for i in range(rigid.shape[1]):
            acc += rigid[r, i] * z[i]
        big = max(big, abs(acc))
    return big


# everything one steady state works in, made once per point: the step-matrix table, phase
# tables, the stepper's scratch, the tangent (with and without), accumulators, Newton arrays
Solver = namedtuple(
    "Solver",
    (
        "cache",
        "tabs",
        "ws",
        "tg",
        "no_tg",
        "acc",
        "acc_fd",
        "no_rec",
        "jac",
        "F",
        "A",
        "rhs",
        "held",
        "neutral",
        "zj",
        "mj",
    ),
)


@njit(cache=True)
def Solver_for(ks, n_steps, levels, slots, nr, n_acc):
    """The Solver workspace of one point on the grid (n_steps, levels) of stepper.step_grid (nr
    rigid-body directions, n_acc accumulators)."""
    n, k, nd, D = sizes(ks)
    cache = new_cache(ks, slots, levels)
    # the tangent's powers table, for the combinations of the table (a stiff model's levels
    # take their own powers: none)
    combinations = 0 if levels > 0 else cache[0].shape[0]
    # whether the tangent's series take their v' rows from BLAS: from the all-stuck rows
    Av, WAv = np.zeros((n, D)), np.zeros((k, D))
    build_rates(np.zeros(k, np.int64), ks, Av, WAv)
    return Solver(
        cache,
        phase_tables(n_steps),
        workspace(ks),
        tangent_workspace(nd, D, True, combinations, n_steps, dense_rows(Av, nd)),
        tangent_workspace(nd, D, False),
        np.zeros(n_acc),
        np.zeros(n_acc),
        np.zeros((0, 1)),
        np.zeros((nd, nd)),
        np.zeros(nd),
        np.zeros((nd + nr, nd + nr)),
        np.zeros(nd + nr),
        np.zeros(nd, np.bool_),
        np.zeros(max(nr, 1), np.bool_),
        np.zeros(D),
        np.zeros(k, np.int64),
    )


@njit(cache=True, nogil=True, inline="always")
def steady_state(
    ks,
    resp,
    omega,
    n_steps,
    tol,
    max_periods,
    warmup,
    seed_closes,
    z0,
    modes0,
    rigid,
    sv,
    out,
    z_out,
    modes_out,
    acc_out,
    dof_out,
):
    """Converged steady state at ``omega`` from the seed ``z0`` (length D) in the contact states
    ``modes0`` (sweep.py chooses it), after ``warmup`` plain periods. seed_closes: the seed may
    be the orbit itself (the describing-function balance where it is linear, rest_seed), so
    that its first period is integrated with its integrals rather than twice.

    ks: the structure's kernel arrays (steady.py); resp: the response DOF; rigid: orthonormal
    rigid-body directions in the unknowns (rows of length 2n + k); sv: the Solver workspace
    (Solver_for, for n_steps; the points of a sweep share it, the step matrices are cleared
    here). Writes the result vector (R_* layout) to ``out``, the final state at phase 0
    to ``z_out``, its contact states to ``modes_out`` and the final period's accumulators
    (stepper.acc_layout) to ``acc_out``. ``tol`` bounds the period-map residual
    |z(T) - z(0)|, scaled by the response amplitude (velocities by omega times it).
    ``max_periods`` counts every integrated period.
    """
    clear_cache(sv.cache)
    clear_powers(sv.tg)
    sv.ws[EXACT_INTEGRALS][0] = 0.0  # exact integrals near convergence only (iterate)
    zb = z0.copy()
    modes_b = modes0.copy()
    set_from(zb, modes_b, zb, modes_b, ks)
    for _ in range(warmup):
        plain_period(zb, modes_b, ks, resp, omega, n_steps, sv)
    offset_start = rigid_offset(zb, rigid)
    z1 = zb.copy()
    modes1 = modes_b.copy()
    status, periods, res, floquet, scale = iterate(
        ks,
        resp,
        omega,
        n_steps,
        tol,
        max_periods - warmup,
        zb,
        modes_b,
        z1,
        modes1,
        rigid,
        sv,
        seed_closes and warmup == 0,
    )
    # a run that moved along a rigid-body direction by more than the response amplitude runs
    # away: no periodic steady state, whether it did not settle or Newton found an orbit out
    # there (a free tuner parked where its contact opened, or stuck with the offset it walked
    # to): integration from the start walks off (the tuner with kd1 = 0 and mu_gamma != 0 of
    # test_status flies away with its contact open), so such an orbit is not the one reached
    moved = rigid.shape[0] > 0 and abs(rigid_offset(z1, rigid) - offset_start) > scale
    if moved and (status == NOT_CONVERGED or status == OK):
        status = DRIFT
    if status != DIVERGED and sv.ws[EXACT_INTEGRALS][0] == 0.0:
        # the final period again, now with its integrals exact (the iterations read only the
        # state and the extrema: the same trajectory, bit for bit)
        sv.ws[EXACT_INTEGRALS][0] = 1.0
        z1[:] = zb
        modes1[:] = modes_b
        plain_period(z1, modes1, ks, resp, omega, n_steps, sv)
        if not finite(sv.acc):
            # the integrals overflow where the state did not (the iterations do not take them)
            status = DIVERGED
    if status == OK:
        status = energy_check(sv.acc, ks, scale, zb, z1)
    results(
        sv.acc,
        ks,
        resp,
        omega,
        tol,
        modes_b,
        status,
        warmup + periods,
        res,
        floquet,
        n_steps,
        sv.cache,
        out,
        dof_out,
    )
    z_out[:] = z1
    modes_out[:] = modes1
    acc_out[:] = sv.acc


@njit(cache=True, inline="always")
def iterate(ks, resp, omega, n_steps, tol, max_periods, zb, modes_b, z1, modes1, rigid, sv, exact_first):
    """Newton on P(z) - z = 0 from zb, with the exact Jacobian of the period map carried along
    the same period (tangent.py): one period per iteration. A step that does not pay is halved
    (down to MIN_DAMPING), then falls back to a burst of plain periods, longer each time, so
    that a stubborn point ends as plain integration (which settles on any attractor). z1,
    modes1 end as the last image; exact_first: the first period has its integrals exact (it
    may be the last). Returns (status, periods, residual, floquet, scale)."""
    n, k, nd, D = sizes(ks)
    z_good = zb.copy()  # the image of the last iterate before a Newton step
    z_prev = zb.copy()  # ... and that iterate
    modes_good = modes_b.copy()
    lam = 1.0  # the share of the Newton step taken
    burst = PLAIN_BURST
    res_prev = math.inf
    plain_left = 0
    stepped = False  # the last update of zb was a Newton step (or a share of one)
    polished = False
    periods = 0
    res = math.inf
    while True:
        with_jac = plain_left == 0
        # the integrals only in a period likely to be the last (a converged period without them
        # is integrated again with them, which costs more than integrals taken in vain): after
        # a residual r below tol, or below sqrt(POLISH tol), where a Newton step (converging
        # quadratically, r -> about r^2 along the paper's grids) leaves one below POLISH tol
        likely_last = exact_first if periods == 0 else res <= max(tol, math.sqrt(POLISH * tol))
        sv.ws[EXACT_INTEGRALS][0] = 1.0 if likely_last else 0.0
        ok, res, scale, all_stuck = take_period(
            ks, resp, omega, n_steps, zb, modes_b, z1, modes1, with_jac, rigid, sv
        )
        periods += 1
        if not ok:
            return DIVERGED, periods, res, math.nan, scale
        # Below tol after a Newton step, one more step (one period) takes the error from about
        # tol / (1 - floquet) to rounding: the residual alone understates it.
        if res <= tol and not (stepped and not polished and res > POLISH * tol and with_jac):
            if not with_jac:
                return OK, periods, res, math.nan, scale
            status, floquet, extra = stability(
                z1, modes1, ks, resp, omega, n_steps, sv, rigid, all_stuck, scale
            )
            return status, periods + extra, res, floquet, scale
        if periods >= max_periods:
            return NOT_CONVERGED, periods, res, math.nan, scale
        polished = polished or res <= tol
        if stepped and not res <= (1.0 - ARMIJO * lam) * res_prev and lam > MIN_DAMPING:
            # the step did not pay: try half of it from the same iterate
            lam *= 0.5
            for i in range(nd):
                zb[i] = z_prev[i] + lam * sv.rhs[i]
            set_from(zb, modes_b, zb, modes_good, ks)
            continue
        if stepped and not res <= (1.0 - ARMIJO * lam) * res_prev:
            # nor did its halves: back to where plain integration had got to, then a burst
            set_from(zb, modes_b, z_good, modes_good, ks)
            plain_left, burst, stepped, res_prev = burst, min(2 * burst, MAX_BURST), False, math.inf
            continue
        stepped = False
        z_prev[:] = zb
        if not with_jac or not newton_update(zb, z1, sv.tg[0], sv, rigid, n, scale, omega):
            # a plain period, or no sensible Newton step (singular, or a leap no physical
            # response makes: resonance without damping): carry on from the image
            if with_jac:
                plain_left, burst = burst, min(2 * burst, MAX_BURST)
            else:
                plain_left -= 1
            res_prev = math.inf
            set_from(zb, modes_b, z1, modes1, ks)
            continue
        if not finite(zb):
            return DIVERGED, periods, res, math.nan, scale
        z_good[:] = z1
        modes_good[:] = modes1
        res_prev, lam, stepped = res, 1.0, True
        set_from(zb, modes_b, zb, modes1, ks)


@njit(cache=True, inline="always")
def take_period(ks, resp, omega, n_steps, zb, modes_b, z1, modes1, with_jac, rigid, sv):
    """z1 = P(zb) (with the Jacobian in sv.tg[0] if with_jac); returns (finite, residual,
    response scale, every contact stuck all period), the neutral directions set in sv."""
    n, k, nd, D = sizes(ks)
    copy_vector(z1, zb)
    copy_vector(modes1, modes_b)
    if with_jac:
        consistent_jacobian(modes_b, ks, sv.tg[0])
    any_period(
        z1,
        modes1,
        ks,
        resp,
        omega,
        n_steps,
        sv.cache,
        sv.tabs,
        sv.ws,
        sv.acc,
        sv.no_rec,
        sv.tg if with_jac else sv.no_tg,
    )
    phase_zero(z1, nd)
    if not (finite(z1) and finite(sv.acc)):
        return False, math.inf, 1e-300, False
    scale = response_scale(sv.acc, n)
    res = residual(z1, zb, nd, n, scale, omega)
    all_stuck = neutral_directions(sv.acc, modes_b, ks, rigid, sv.held, sv.neutral)
    return True, res, scale, all_stuck


@njit(cache=True, _nrt=False)
def set_from(zb, modes_b, z, modes, ks):
    """zb, modes_b = z, modes at phase 0, made consistent (z may be zb itself)."""
    for i in range(zb.shape[0]):
        zb[i] = z[i]
    for j in range(modes_b.shape[0]):
        modes_b[j] = modes[j]
    phase_zero(zb, sizes(ks)[2])
    consistent(zb, modes_b, ks)


@njit(cache=True)
def plain_period(z, modes, ks, resp, omega, n_steps, sv):
    """One period without the Jacobian, in place, back at phase 0."""
    any_period(z, modes, ks, resp, omega, n_steps, sv.cache, sv.tabs, sv.ws, sv.acc, sv.no_rec, sv.no_tg)
    phase_zero(z, sizes(ks)[2])


@njit(cache=True)
def newton_update(zb, z1, J, sv, rigid, n, scale, omega):
    """zb += the Newton step of P(z) - z = 0 (J = DP at zb); False, zb untouched, if the step is
    singular or larger than MAX_STEP response amplitudes."""
    nq = zb.shape[0] - 3
    Jac, F = sv.jac, sv.F
    # solved in units of the state's own sizes (unit): the displacements' and the velocities'
    # entries otherwise differ by the time unit squared, and the elimination's singularity test,
    # relative to the largest entry, depended on the units (the FE beam in micrometres and
    # milliseconds fell back to plain periods: 141 periods a point against 7 in SI)
    for i in range(nq):
        ui = unit(i, n, scale, omega)
        F[i] = (z1[i] - zb[i]) / ui
        for c in range(nq):
            Jac[i, c] = J[i, c] * (unit(c, n, scale, omega) / ui)
        Jac[i, i] -= 1.0
    if not newton_step(Jac, F, sv.held, sv.neutral, rigid, sv.A, sv.rhs):
        return False
    step_size = 0.0
    for i in range(nq):
        step_size = max(step_size, abs(sv.rhs[i]))
    if not step_size <= MAX_STEP:
        return False
    for i in range(nq):
        sv.rhs[i] *= unit(i, n, scale, omega)  # the step in the state's units: iterate damps it
        zb[i] += sv.rhs[i]
    return True


@njit(cache=True, inline="always")
def stability(z1, modes1, ks, resp, omega, n_steps, sv, rigid, all_stuck, scale):
    """(status, |largest Floquet multiplier|, periods spent) of a converged orbit, from the
    exact Jacobian of its last period (sv.tg[0]). A multiplier above 1 is confirmed by a
    disturbed run: near grazing the map is not smooth and its Jacobian can mislead."""
    nq = sizes(ks)[2]
    Jac = sv.jac
    J = sv.tg[0]
    for i in range(nq):
        for c in range(nq):
            Jac[i, c] = J[i, c]
        Jac[i, i] -= 1.0
    floquet, growing = floquet_radius(Jac, sv.held, sv.neutral, rigid)
    # a stuck orbit is linear and damped, never repelling
    if not (floquet > 1.0 + UNSTABLE_MARGIN) or all_stuck:
        return OK, floquet, 0
    periods = confirm_periods(floquet)
    grows, mult = confirm_unstable(z1, modes1, ks, resp, omega, n_steps, scale, sv, periods, growing)
    if grows:
        return UNSTABLE, floquet, periods
    # it decayed: the multiplier it shows is the better estimate
    return OK, mult, periods


@njit(cache=True, _nrt=False)
def energy_check(acc, ks, scale, z_start, z_end):
    """OK, or ENERGY_MISMATCH where the work of the forcing over the period from z_start to z_end
    does not match the dissipation plus the change of the stored energy (an integration fault),
    or the stored energy still changes (no genuine steady state), measured against the energies
    or against the work the force could do over the response where they all vanish (a blade
    held still by a tuned absorber)."""
    n, k, nd, D = sizes(ks)
    efric = acc_layout(n, k)[2]
    e_fric = 0.0
    for j in range(k):
        e_fric += acc[efric + j]
    f_re, f_im = ks.f_re, ks.f_im
    force = 0.0
    for i in range(n):
        force += f_re[i] ** 2 + f_im[i] ** 2
    stored = stored_energy(z_end, ks) - stored_energy(z_start, ks)
    balance = acc[A_EIN] - acc[A_EVISC] - e_fric
    size = max(abs(acc[A_EIN]) + acc[A_EVISC] + abs(e_fric), math.pi * math.sqrt(force) * scale)
    size += 1e-300
    if abs(balance - stored) > ENERGY_TOL * size or abs(balance) > BALANCE_TOL * size:
        return ENERGY_MISMATCH
    return OK


@njit(cache=True, _nrt=False)
def results(acc, ks, resp, omega, tol, modes_b, status, periods, res, floquet, n_steps, cache, out, dof):
    """The result vector of the final period, and its per-DOF and per-contact row dof
    (per_dof); the friction work per contact stays in acc."""
    n, k, nd, D = sizes(ks)
    qmax, qmin, efric, tstick, ntrans, _ = acc_layout(n, k)
    T = 2.0 * math.pi / omega
    per_dof(acc, n, k, omega, dof)
    out[R_AMP] = dof[resp]
    out[R_OFFSET] = dof[n + resp]
    a1 = 2.0 / T * acc[A_HC]
    b1 = 2.0 / T * acc[A_HS]
    out[R_AMP_H1] = math.hypot(a1, b1)
    out[R_PHASE] = math.atan2(b1, a1)
    out[R_E_INPUT] = acc[A_EIN]
    out[R_E_VISCOUS] = acc[A_EVISC]
    e_fric = 0.0
    t_stick = 0.0
    friction_contacts = 0
    all_held = True
    for j in range(k):
        e_fric += acc[efric + j]
        if is_gap(ks.cp[j]):
            continue  # a gap has no history (nor a stuck share): it neither makes nor breaks always_stuck
        t_stick += acc[tstick + j]
        # A period whose friction work is below tol of the input is stuck to within the
        # solver's tolerance: Newton can land on the edge of the stuck family (any constant
        # slip is steady), where a vanishing slip per period remains. Its offset depends on
        # history like any other.
        never_slips = modes_b[j] == STICK and acc[ntrans + j] == 0.0
        barely_slips = acc[tstick + j] >= 0.99 * T and acc[efric + j] <= tol * abs(acc[A_EIN])
        friction_contacts += 1
        all_held = all_held and (never_slips or barely_slips)
    always_stuck = friction_contacts > 0 and all_held
    out[R_E_FRICTION] = e_fric
    # the friction contacts' mean (a gap's share is its share pressed: per contact only)
    out[R_STICK_FRACTION] = t_stick / T / max(friction_contacts, 1)
    out[R_ALWAYS_STUCK] = 1.0 if always_stuck else 0.0
    out[R_PERIODS] = periods
    out[R_STATUS] = status
    out[R_RESIDUAL] = res
    out[R_STEPS] = n_steps
    out[R_FLOQUET] = floquet
    out[R_CACHE_MISSES] = cache[6][1]
    out[R_CACHE_LOOKUPS] = cache[6][0]


@njit(cache=True, _nrt=False)
def per_dof(acc, n, k, omega, row):
    """row = each DOF's amplitude (half its peak-to-peak) and offset (the mid-point), then each
    contact's stick fraction, from a final period's accumulators acc (stepper.acc_layout)."""
    qmax, qmin, efric, tstick = acc_layout(n, k)[:4]
    for i in range(n):
        row[i] = 0.5 * (acc[qmax + i] - acc[qmin + i])
        row[n + i] = 0.5 * (acc[qmax + i] + acc[qmin + i])
    period_ = 2.0 * math.pi / omega
    for j in range(k):
        row[2 * n + j] = acc[tstick + j] / period_


@njit(cache=True)
def period_map(ks, resp, omega, n_steps, slots, z, modes, J):
    """One period of the period map from the unknowns z (length 2n + k + 3, phase entries
    ignored) in the contact states ``modes``, in place; if J is nd x nd it receives the exact
    Jacobian dz(T)/dz (tangent.py), consistent() included. For tests and callers that iterate
    the map themselves."""
    n, k, nd, D = sizes(ks)
    sv = Solver_for(ks, n_steps, 0, slots, 0, acc_layout(n, k)[5])
    phase_zero(z, nd)
    consistent(z, modes, ks)
    tg = sv.no_tg
    if J.shape[0] == nd:
        tg = (J,) + sv.tg[1:]
        consistent_jacobian(modes, ks, J)
    any_period(z, modes, ks, resp, omega, n_steps, sv.cache, sv.tabs, sv.ws, sv.acc, sv.no_rec, tg)
    phase_zero(z, nd)
