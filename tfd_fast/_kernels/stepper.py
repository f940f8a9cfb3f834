"""Exact fixed-step integration of one forcing period of a structure with k Jenkins contacts.

Augmented state Z (length D = 2n + k + 3), the forcing itself a state:

    q (n)  v = q' (n)  s (k slips)  ONE  COS  SIN

For a combination of contact states (one joint state per contact) the motion is the linear ODE
Z' = A Z with

    q' = v
    v' = M^-1 (-K q - C v - sum_j w_j fn_j + force_re COS - force_im SIN),  fn_j linear (joint.py)
    s_j' = r_j (w_j . v),   COS' = -omega SIN,   SIN' = omega COS

so a full step of size h is Phi = exp(A h), computed when the combination (code sum_j mode_j
4^j) is first met and kept in a bounded least-recently-used table (4^k combinations cannot all
be stored for large k); step_matrix.py builds it column by column, or, on a model large enough,
updates it from the table's nearest combination through the rank-one terms of A' - A. When a
leave condition of any contact changes sign inside a step, the trajectory inside that step is
the Taylor series of exp(A tau) Z, a polynomial in tau whose projections on each contact's
leave conditions are root-found to machine precision; the step is split at the earliest root,
that contact changes state, and the step continues in the new combination (several contacts
may change in one step). Extrema of every DOF are located the same way (roots of q_i'), so the
amplitudes are exact to rounding.

The period integrals (energies, first harmonic of the response DOF) are exact to rounding: on a
piece of a step split at transitions, a Gauss-Legendre rule on the piece's Taylor polynomial
(piece_integrals, GL_NODES); on a stretch of whole steps between transitions (integrals.py), the
trapezoidal rule with the Euler-Maclaurin end corrections summed to convergence from the Taylor
coefficients at the two ends, a cost per stretch, not per step.
"""

import math

import numpy as np
from numba import njit

from .dense import copy_into, copy_vector, product_into, safeguarded_newton
from .integrals import (
    I_EIN,
    I_EVISC,
    I_HC,
    I_HS,
    N_FIXED_INT,
    N_MOMENTS,
    end_sums,
    integral_table,
    stretch_moved,
)
from .joint import (
    GAP_APART,
    OPEN,
    closing_mode,
    entered_slip,
    force_coeffs,
    gap_energy,
    holds,
    is_coupled_normal,
    is_gap,
    joint_force,
    leave_coeffs,
    next_mode,
    partner,
    slip_rates,
)
from .levels import build_levels, certify, level_sizes, may_graze
from .step_matrix import (
    REASSOC,
    REASSOC_FROM,
    UPDATE_LOSS,
    build_whole,
    column_loss,
    rank_terms,
    scratch,
    taylor,
    taylor_eval,
    update_from,
    update_pays,
)
from .tangent import coupled_saltation, piece_tangent, saltation, stretch_tangent
from .turning import clear_turns, forget_slot, turn_series, turn_table

# largest h * (fastest rate) for which the Taylor series is used; keeps it short and exact
RHO_MAX = 0.5
TAYLOR_MAX = 40
# transitions located inside one step before the rest of the step is taken as it comes
MAX_EVENTS_PER_STEP = 16
EVENTS_PER_CONTACT = 4
# memory allowed to the table of step matrices (bytes): bounds the cached combinations
CACHE_BYTES = 32 * 2**20

# Gauss-Legendre rule on [0, 1] for the integrals over a piece of a split step. The integrand is
# a sum of exponentials e^(mu t) with |mu tau| <= 2 RHO_MAX = 1 (a product of two factors of the
# trajectory, steps_per_period), where the 7-point rule's error, tau^15 (7!)^4 / (15 (14!)^3)
# max |f^(14)|, is below 1e-19 of the piece's integral: exact to rounding
_GL_X, _GL_W = np.polynomial.legendre.leggauss(7)
GL_NODES = 0.5 * (1.0 + _GL_X)
GL_WEIGHTS = 0.5 * _GL_W

# the law row of a contact (law_row): leave conditions 0 and 1, six coefficients each (A_U,
# A_UD, A_S, A_1, A_V, A_VD at 6 e ...), then these
L_EVENT = 6
L_R, L_FU, L_FS, L_F1, L_FV, L_RV, L_HOLDS = 12, 13, 14, 15, 16, 17, 18
N_LAW = 19

# the element of workspace() that switches the period integrals and the time stuck on (1) or
# off (0: for periods whose integrals are not read, Newton's iterations; the state, the extrema
# and the transition counts are the same bit for bit either way)
EXACT_INTEGRALS = 8

# period accumulators: fixed part, then per DOF (max, min) and per contact (friction work, the
# force's moments, time stuck, transitions); see acc_layout
A_EIN, A_EVISC, A_HC, A_HS, A_NTRANS = range(5)
N_FIXED_ACC = 5


@njit(cache=True, _nrt=False)
def acc_layout(n, k):
    """Offsets in the accumulator vector: (qmax, qmin, e_fric, t_stick, n_trans, size). Right
    after the k friction works come the contacts' force moments (integrals.N_MOMENTS a contact:
    the integrals of fn_j, fn_j cos and fn_j sin over the period at e_fric + k + 3 j + m), in
    the order of the integrand columns, so that one block of columns maps to one block here."""
    qmax = N_FIXED_ACC
    qmin = qmax + n
    efric = qmin + n
    tstick = efric + (1 + N_MOMENTS) * k
    ntrans = tstick + k
    return qmax, qmin, efric, tstick, ntrans, ntrans + k


@njit(cache=True, _nrt=False)
def steps_per_period(rate, omega, n_min):
    """The step count: at least ``n_min`` and small enough that h * rate <= RHO_MAX."""
    period_ = 2.0 * math.pi / omega
    n = int(math.ceil(period_ * max(rate, omega) / RHO_MAX))
    return max(n, n_min)


@njit(cache=True)
def step_grid(rate, omega, n_min):
    """(n_steps, levels): the grid of a period, n_steps steps of 2^levels fine steps each, the
    fine step no longer than steps_per_period's (levels.level_sizes: 0 unless the model is
    stiff)."""
    return level_sizes(steps_per_period(rate, omega, n_min), n_min)


@njit(cache=True, _nrt=False)
def sizes(ks):
    """(n, k, nd, D): DOFs, contacts, dynamic and augmented state sizes."""
    n = ks.MinvK.shape[0]
    k = ks.W.shape[0]
    return n, k, 2 * n + k, 2 * n + k + 3


@njit(cache=True, _nrt=False)
def combination_code(modes):
    code = 0
    for j in range(modes.shape[0] - 1, -1, -1):
        code = 4 * code + modes[j]
    return code


@njit(cache=True, _nrt=False)
def build_rates(modes, ks, Av, WAv):
    """Av: the v' rows of A (n x D) for the contact states ``modes``; WAv = W Av (u'' rows)."""
    MinvK, MinvC, MinvWT, mfre, mfim, W, cp = ks.MinvK, ks.MinvC, ks.MinvWT, ks.mfre, ks.mfim, ks.W, ks.cp
    n, k, nd, D = sizes(ks)
    Av[:, :] = 0.0
    for r in range(n):
        for c in range(n):
            Av[r, c] = -MinvK[r, c]
            Av[r, n + c] = -MinvC[r, c]
        Av[r, nd + 1] = mfre[r]
        Av[r, nd + 2] = -mfim[r]
    for j in range(k):
        f_u, f_s, f_1, f_v = force_coeffs(modes[j], cp[j])
        p = partner(j, cp[j])
        for r in range(n):
            b = MinvWT[r, j]
            if b == 0.0:
                continue
            if f_u != 0.0:
                for c in range(n):
                    Av[r, c] -= b * f_u * W[j, c]
            if f_v != 0.0:
                for c in range(n):
                    Av[r, c] -= b * f_v * W[p, c]
            Av[r, 2 * n + j] -= b * f_s
            Av[r, nd] -= b * f_1
    # W is sparse (a contact weighs a DOF or a few): only its nonzero entries are summed, in
    # the same order (a zero's product adds nothing): k x D x n multiply-adds otherwise, a fifth
    # of the 24-sector disk's point (sampled), which meets some 270 new combinations
    WAv[:, :] = 0.0
    for j in range(k):
        for r in range(n):
            w = W[j, r]
            if w == 0.0:
                continue
            for c in range(D):
                WAv[j, c] += w * Av[r, c]


@njit(cache=True)
def new_cache(ks, slots, levels):
    """The table of step matrices: (codes, stamps, Phi, Av, WAv, LC, meta, coef, vecs, lv,
    series, turns); LC
    the joint law's coefficients per contact (law_row), meta = clock, misses, levels; coef and
    vecs the scratch of a miss (Taylor coefficients, two state vectors); lv the arrays of the
    coarser steps (levels.build_levels; empty without levels): per slot and level the step
    matrix, the harmonic rows (real, imaginary), the contact forces' rows,
    then per slot the eigenvalues, V, V^-1, the leave conditions along V, e^(lam h) and the
    fast-mode count per level (0..levels), whether the levels may be used, the relative
    error of the decomposition's y (levels.certify's noise), per slot (with levels or not)
    the combination's code for which Phi (and the levels) were made (ensure_phi,
    ensure_levels), and |V|, |leave conditions along V|,
    max(1, |e^(lam h)|) per level (the magnitudes certify's bounds sum). With levels the
    table holds fewer combinations, as many as CACHE_BYTES allows (at least 2). series: the
    scratch of a whole build (step_matrix.scratch); turns: the DOFs' kept row series
    (turning.turn_table)."""
    n, k, nd, D = sizes(ks)
    P = levels
    if P > 0:
        per_slot = 8 * (P * nd * D + 2 * P * (3 + k) * D + P * k * D + D * (nd + n + k))
        per_slot += 16 * (D + 2 * D * D + 2 * k * D + (P + 1) * D) + 8 * (P + 3)
        per_slot += 8 * (D * D + 2 * k * D + (P + 1) * D)
        slots = max(2, min(slots, CACHE_BYTES // per_slot))
    ls = slots if P > 0 else 0
    codes = np.full(slots, -1, np.int64)
    stamps = np.zeros(slots, np.int64)
    meta = np.zeros(3, np.int64)
    meta[2] = P
    lv = (
        np.zeros((ls, P, nd, D)),
        np.zeros((ls, P, 3 + k, D)),
        np.zeros((ls, P, 3 + k, D)),
        np.zeros((ls, P, k, D)),
        np.zeros((ls, D), np.complex128),
        np.zeros((ls, D, D), np.complex128),
        np.zeros((ls, D, D), np.complex128),
        np.zeros((ls, 2 * k, D), np.complex128),
        np.zeros((ls, P + 1, D), np.complex128),
        np.zeros((ls, P + 1), np.int64),
        np.zeros(ls, np.int64),
        np.zeros(ls),
        np.full(slots, -1, np.int64),
        np.zeros((ls, D, D)),
        np.zeros((ls, 2 * k, D)),
        np.zeros((ls, P + 1, D)),
    )
    # the per-slot arrays are written whole before they are read (build_rates and law_row on a
    # miss, build_columns or update_from where Phi is made): left unfilled, only the slots a point meets are
    # touched (np.zeros filled the 32 MiB table, 20 ms a point on the 24-sector disk)
    return (
        codes,
        stamps,
        np.empty((slots, nd, D)),
        np.empty((slots, n, D)),
        np.empty((slots, k, D)),
        np.empty((slots, k, N_LAW)),
        meta,
        np.zeros((TAYLOR_MAX, D)),
        np.zeros((2, D)),
        lv,
        scratch(n, D, TAYLOR_MAX),
        turn_table(slots, n, D),
    )


@njit(cache=True, _nrt=False)
def clear_cache(cache):
    """Empty the step-matrix table (new_cache) for another omega: its matrices hold one h, and
    so do its levels (none is built)."""
    codes, stamps, meta, built = cache[0], cache[1], cache[6], cache[9][12]
    for i in range(codes.shape[0]):
        codes[i] = -1
        stamps[i] = 0
    for i in range(built.shape[0]):
        built[i] = -1
    meta[0] = 0
    meta[1] = 0
    clear_turns(cache[11])


def cache_slots(n, k):
    """How many combinations the table holds: all 4^k where they fit in CACHE_BYTES."""
    nd, D = 2 * n + k, 2 * n + k + 3
    per_slot = 8 * D * (nd + n + k)
    return int(max(2, min(4 ** min(k, 30), CACHE_BYTES // per_slot)))


@njit(cache=True, _nrt=False)
def lookup(modes, cache, ks, omega, h):
    """Slot of the combination ``modes`` in the table with its step matrix Phi = exp(A h) made
    (find_slot, ensure_phi); in a table with levels, ensure_levels makes Phi with the levels."""
    slot = find_slot(modes, cache, ks)
    # a stiff model (a table with levels, meta[2] > 0) keeps the full build: its energies weigh
    # the state's share in the highest modes by their stiffness (the 40-element FE beam's by
    # 1e14 times the first mode's), where the update's rounding, relative to the rank-one terms
    # (a 5e7 N/m contact) rather than to Phi's entries, left the period's energy balance 5e-8
    # off, an energy_mismatch (1.4e-9 built whole)
    if cache[6][2] == 0:
        ensure_phi(slot, modes, cache, ks, omega, h)
    return slot


@njit(cache=True, _nrt=False)
def find_slot(modes, cache, ks):
    """Slot of the combination ``modes`` in the table; on a miss its v' rows and joint law are
    made, evicting the least recently used combination when the table is full, and not its
    Phi: a combination met only inside a split step, by its Taylor series, never needs it (the
    24-sector disk: all but 8 of the 251 a point meets)."""
    codes, stamps, Av, WAv, LC, meta = cache[0], cache[1], cache[3], cache[4], cache[5], cache[6]
    code = combination_code(modes)
    meta[0] += 1
    for i in range(codes.shape[0]):
        if codes[i] == code:
            stamps[i] = meta[0]
            return i
    meta[1] += 1
    cp = ks.cp
    victim = 0
    for i in range(codes.shape[0]):
        if stamps[i] < stamps[victim]:
            victim = i
    codes[victim] = code
    stamps[victim] = meta[0]
    forget_slot(cache[11], victim)
    build_rates(modes, ks, Av[victim], WAv[victim])
    for j in range(modes.shape[0]):
        law_row(modes[j], cp[j], LC[victim, j])
    return victim


@njit(cache=True, _nrt=False)
def ensure_phi(slot, modes, cache, ks, omega, h):
    """Make the slot's Phi (a table without levels) unless it is made for its combination
    ``modes``: updated from the nearest combination whose Phi is made (fewest rank-one terms
    apart, step_matrix.update_from) where that pays, else built column by column."""
    codes, stamps, Phi, Av, coef, vecs, built = (
        cache[0],
        cache[1],
        cache[2],
        cache[3],
        cache[7],
        cache[8],
        cache[9][12],
    )
    if built[slot] == codes[slot]:
        return
    n, k = sizes(ks)[:2]
    parent, terms = nearest(codes, stamps, built, modes, ks.cp)
    if parent >= 0 and not update_pays(terms, n, k):
        parent = -1
    uv, work, series = cache[10]
    if parent >= 0:
        update_from(
            Phi[slot],
            Phi[parent],
            Av[slot],
            modes,
            Av[parent],
            codes[parent],
            ks,
            omega,
            h,
            uv[0],
            uv[1],
            work,
        )
    if parent < 0 or column_loss(Phi[slot], Phi[parent], uv[0], uv[1]) > UPDATE_LOSS:
        build_whole(Phi[slot], Av[slot], modes, ks, omega, h, coef, vecs, series)
    built[slot] = codes[slot]


@njit(cache=True, _nrt=False)
def nearest(codes, stamps, built, modes, cp):
    """(slot, terms): the slot with its Phi made (built) whose combination is fewest rank-one
    terms from ``modes`` (the most recently used among equals) and that count; slot -1 if
    there is none."""
    best, best_terms = -1, 1 << 30
    for i in range(codes.shape[0]):
        if codes[i] < 0 or built[i] != codes[i]:
            continue
        t = rank_terms(codes[i], modes, cp)
        if t < best_terms or (t == best_terms and stamps[i] > stamps[best]):
            best, best_terms = i, t
    return best, best_terms


@njit(cache=True)
def ensure_levels(slot, modes, cache, ks, omega, h, resp):
    """Build the slot's Phi and its levels (build_slot_levels) unless they are built: exp(A t)
    whole (forcing rows too) at h and at the Gauss-Legendre nodes, column by column as
    step_matrix.build_columns takes Phi (lookup leaves it to this in a table with levels)."""
    codes, Phi, Av, coef, lv = cache[0], cache[2], cache[3], cache[7], cache[9]
    built = lv[12]
    if built[slot] == codes[slot]:
        return
    built[slot] = codes[slot]
    n, k, nd, D = sizes(ks)
    Phi0 = np.zeros((D, D))
    PhiG = np.zeros((GL_NODES.shape[0], D, D))
    unit = np.zeros(D)
    work = np.zeros(D)
    for c in range(D):
        unit[:] = 0.0
        unit[c] = 1.0
        nt = taylor(Av[slot], modes, ks, omega, unit, h, coef)
        taylor_eval(coef, nt, h, work)
        Phi0[:, c] = work
        Phi[slot, :, c] = work[:nd]
        for g in range(GL_NODES.shape[0]):
            taylor_eval(coef, nt, GL_NODES[g] * h, work)
            PhiG[g, :, c] = work
    build_slot_levels(slot, cache, ks, modes, omega, h, resp, Phi0, PhiG)


@njit(cache=True)
def build_slot_levels(slot, cache, ks, modes, omega, h, resp, Phi0, PhiG):
    """The coarser steps' arrays of a slot (levels.build_levels) from its fine step: the
    combination's A whole, the functionals of the period integrals and of the leave
    conditions as vectors on Z."""
    n, k, nd, D = sizes(ks)
    Av, LC = cache[3][slot], cache[5][slot]
    W, cp = ks.W, ks.cp
    A = np.zeros((D, D))
    for i in range(n):
        A[i, n + i] = 1.0
        for c in range(D):
            A[n + i, c] = Av[i, c]
    for j in range(k):
        r, r_v = slip_rates(modes[j], cp[j])
        p = partner(j, cp[j])
        for c in range(n):
            A[2 * n + j, n + c] = r * W[j, c] + r_v * W[p, c]
    A[nd + 1, nd + 2] = -omega
    A[nd + 2, nd + 1] = omega
    # the functionals f_re . v, f_im . v, q_resp, fn_j; the leave conditions' vectors
    Fa = np.zeros((3 + k, D))
    Gv = np.zeros((2 * k, D))
    linear_work = True
    for i in range(n):
        Fa[0, n + i] = ks.f_re[i]
        Fa[1, n + i] = ks.f_im[i]
    Fa[2, resp] = 1.0
    for j in range(k):
        row = LC[j]
        p = partner(j, cp[j])
        for c in range(n):
            Fa[3 + j, c] = row[L_FU] * W[j, c] + row[L_FV] * W[p, c]
        Fa[3 + j, 2 * n + j] = row[L_FS]
        Fa[3 + j, nd] = row[L_F1]
        if (row[L_R] != 0.0 or row[L_RV] != 0.0) and (
            row[L_FU] != 0.0 or row[L_FS] != 0.0 or row[L_FV] != 0.0
        ):
            linear_work = False
        for e in range(2):
            b = L_EVENT * e
            for c in range(n):
                Gv[2 * j + e, c] = row[b] * W[j, c] + row[b + 4] * W[p, c]
                Gv[2 * j + e, n + c] = row[b + 1] * W[j, c] + row[b + 5] * W[p, c]
            Gv[2 * j + e, 2 * n + j] = row[b + 2]
            Gv[2 * j + e, nd] = row[b + 3]
    build_levels(
        slot, cache[9], Phi0, PhiG, A, Fa, Gv, GL_WEIGHTS, GL_NODES, h, omega, n, k, nd, linear_work, RHO_MAX
    )


@njit(cache=True, _nrt=False)
def poly_root(a, n_terms, dt):
    """Root in (0, dt] of sum a[m] tau^m, given p(0) <= 0 < p(dt): safeguarded Newton."""
    lo, hi = 0.0, dt
    p0 = a[0]
    p1 = 0.0
    for m in range(n_terms - 1, -1, -1):
        p1 = p1 * dt + a[m]
    # secant start; where rounding left no sign change on the polynomial, the middle
    tau = dt * (-p0) / (p1 - p0) if p0 < 0.0 < p1 else 0.5 * dt
    for _ in range(100):
        p = 0.0
        dp = 0.0
        for m in range(n_terms - 1, -1, -1):
            dp = dp * tau + p
            p = p * tau + a[m]
        if p > 0.0:
            hi = tau
        else:
            lo = tau
        new = safeguarded_newton(tau, p, dp, lo, hi)
        if abs(new - tau) <= 1e-16 * dt or hi - lo <= 1e-15 * dt:
            return new
        tau = new
    return tau


@njit(cache=True, _nrt=False)
def first_crossing(a, n_terms, dt, g_end, d_buf):
    """Earliest tau in (0, dt] where the polynomial g(tau) = sum a[m] tau^m, inside (<= 0) at
    0, crosses to > 0; inf if it does not. Catches a crossing and return within the interval
    (a graze: g' > 0 at 0 and < 0 at dt, and g > 0 at its maximum)."""
    if g_end > 0.0:
        return poly_root(a, n_terms, dt)
    if n_terms < 2 or a[1] <= 0.0:
        return math.inf
    slope_end = 0.0
    size = 0.0
    for m in range(n_terms - 1, 0, -1):
        slope_end = slope_end * dt + m * a[m]
    for m in range(n_terms):
        size += abs(a[m]) * dt**m
    if slope_end >= 0.0:
        return math.inf
    for m in range(n_terms - 1):
        d_buf[m] = -(m + 1) * a[m + 1]
    t_max = poly_root(d_buf, n_terms - 1, dt)
    g_max = 0.0
    for m in range(n_terms - 1, -1, -1):
        g_max = g_max * t_max + a[m]
    if g_max <= 1e-12 * size:
        return math.inf
    return poly_root(a, n_terms, t_max)


@njit(cache=True, _nrt=False, inline="always")
def contact_motion(W, z, n, j):
    """u_j = w_j . q and u_j' = w_j . v at z."""
    u = 0.0
    ud = 0.0
    for c in range(n):
        u += W[j, c] * z[c]
        ud += W[j, c] * z[n + c]
    return u, ud


@njit(cache=True, _nrt=False)
def law_row(mode, cp, row):
    """The law of one contact in ``mode`` as numbers (joint.py), so that the step loop needs no
    branches: leave conditions 0 and 1 (A_U, A_UD, A_S, A_1, A_V, A_VD each, at L_EVENT e), slip
    rates (L_R, L_RV), force coefficients (L_FU, L_FS, L_F1, L_FV), and 1 where the state counts
    to the contact's stuck (a gap: pressed) share (L_HOLDS, joint.holds)."""
    for e in range(2):
        a = leave_coeffs(mode, e, cp)
        for i in range(L_EVENT):
            row[L_EVENT * e + i] = a[i]
    row[L_R], row[L_RV] = slip_rates(mode, cp)
    row[L_FU], row[L_FS], row[L_F1], row[L_FV] = force_coeffs(mode, cp)
    row[L_HOLDS] = 1.0 if holds(mode, cp) else 0.0


@njit(cache=True, _nrt=False, inline="always")
def leave_state(z, LC, W, WAv, n, k, h, gm, ig, im):
    """Leave conditions gm[ig, 2j + e] and their rates times h, gm[im, 2j + e], at z for every
    contact (LC: the law rows of the current combination)."""
    D = z.shape[0]
    o = L_EVENT
    for j in range(k):
        u, ud = contact_motion(W, z, n, j)
        udd = 0.0
        if LC[j, 1] != 0.0 or LC[j, o + 1] != 0.0:
            for c in range(D):
                udd += WAv[j, c] * z[c]
        s = z[2 * n + j]
        r = LC[j, L_R]
        gm[ig, 2 * j] = LC[j, 0] * u + LC[j, 1] * ud + LC[j, 2] * s + LC[j, 3]
        gm[im, 2 * j] = h * ((LC[j, 0] + LC[j, 2] * r) * ud + LC[j, 1] * udd)
        gm[ig, 2 * j + 1] = LC[j, o] * u + LC[j, o + 1] * ud + LC[j, o + 2] * s + LC[j, o + 3]
        gm[im, 2 * j + 1] = h * ((LC[j, o] + LC[j, o + 2] * r) * ud + LC[j, o + 1] * udd)
        if LC[j, 4] != 0.0 or LC[j, 5] != 0.0 or LC[j, o + 4] != 0.0 or LC[j, o + 5] != 0.0:
            # a 2D tangential row's terms in its partner's normal motion v (row j + 1)
            v, vd = contact_motion(W, z, n, j + 1)
            vdd = 0.0
            for c in range(D):
                vdd += WAv[j + 1, c] * z[c]
            r_v = LC[j, L_RV]
            for e in range(2):
                b = o * e
                gm[ig, 2 * j + e] += LC[j, b + 4] * v + LC[j, b + 5] * vd
                gm[im, 2 * j + e] += h * ((LC[j, b + 2] * r_v + LC[j, b + 4]) * vd + LC[j, b + 5] * vdd)


@njit(cache=True, _nrt=False, inline="always")
def integrands(z, LC, W, C, f_re, f_im, n, k, resp, out, io):
    """Integrands of the period integrals at z: input (force . v), viscous (v C v), x cos and
    x sin of the response DOF, friction fn_j s_j' per contact, then the moments fn_j, fn_j cos,
    fn_j sin per contact."""
    nd = 2 * n + k
    cs, sn = z[nd + 1], z[nd + 2]
    fv_re = 0.0
    fv_im = 0.0
    vcv = 0.0
    for i in range(n):
        vi = z[n + i]
        fv_re += f_re[i] * vi
        fv_im += f_im[i] * vi
        acc = 0.0
        for c in range(n):
            acc += C[i, c] * z[n + c]
        vcv += vi * acc
    out[io, I_EIN] = fv_re * cs - fv_im * sn
    out[io, I_EVISC] = vcv
    out[io, I_HC] = z[resp] * cs
    out[io, I_HS] = z[resp] * sn
    for j in range(k):
        r = LC[j, L_R]
        u, ud = contact_motion(W, z, n, j)
        fn = LC[j, L_FU] * u + LC[j, L_FS] * z[2 * n + j] + LC[j, L_F1]
        if LC[j, L_FV] == 0.0 and LC[j, L_RV] == 0.0:
            work = fn * r * ud
        else:
            # a 2D tangential row: its force and slip rate follow its partner's v (row j + 1)
            v, vd = contact_motion(W, z, n, j + 1)
            fn = fn + LC[j, L_FV] * v
            work = fn * (r * ud + LC[j, L_RV] * vd)
        out[io, N_FIXED_INT + j] = 0.0 if r == 0.0 else work
        m = N_FIXED_INT + k + N_MOMENTS * j
        out[io, m], out[io, m + 1], out[io, m + 2] = fn, fn * cs, fn * sn


@njit(cache=True, _nrt=False)
def piece_integrals(coef, nt, tau, LC, ks, resp, zg, ints, io, it):
    """ints[io]: the integrals over [0, tau] of every integrand along the Taylor polynomial
    coef[:nt] in the combination whose law rows are LC, by the Gauss-Legendre rule (GL_NODES;
    zg a state vector and ints[it] scratch)."""
    n, k = ks.MinvK.shape[0], ks.W.shape[0]
    W, C, f_re, f_im = ks.W, ks.C, ks.f_re, ks.f_im
    for c in range(ints.shape[1]):
        ints[io, c] = 0.0
    for g in range(GL_NODES.shape[0]):
        taylor_eval(coef, nt, GL_NODES[g] * tau, zg)
        integrands(zg, LC, W, C, f_re, f_im, n, k, resp, ints, it)
        w = GL_WEIGHTS[g] * tau
        for c in range(ints.shape[1]):
            ints[io, c] += w * ints[it, c]


@njit(cache=True, _nrt=False)
def extrema_inside(coef, n_terms, a_buf, za, zb, dt, n, work, acc, qmax, qmin):
    """Widen the DOF ranges by each turning point inside [0, dt] (where q_i' changes sign)."""
    found = False
    for i in range(n):
        if za[n + i] * zb[n + i] < 0.0:
            for m in range(n_terms):
                a_buf[m] = coef[m, n + i] if za[n + i] < 0.0 else -coef[m, n + i]
            tau = poly_root(a_buf, n_terms, dt)
            # q_i at tau, by Horner on its own coefficients
            val = coef[n_terms - 1, i]
            for m in range(n_terms - 2, -1, -1):
                val = val * tau + coef[m, i]
            widen(acc, qmax + i, qmin + i, val)
            found = True
    return found


@njit(cache=True, _nrt=False, inline="always")
def widen(acc, i_max, i_min, v):
    if v > acc[i_max]:
        acc[i_max] = v
    if v < acc[i_min]:
        acc[i_min] = v


@njit(cache=True)
def workspace(ks):
    """Scratch arrays for period(): Taylor coefficients, state vectors, per-contact values,
    the factor table of the period integrals (integrals.py), the start of the current stretch,
    the switch of the period integrals (EXACT_INTEGRALS: 1 on, 0 off)."""
    n, k, nd, D = sizes(ks)
    ni = N_FIXED_INT + (1 + N_MOMENTS) * k
    return (
        np.zeros((TAYLOR_MAX, D)),
        np.zeros((3, D)),
        np.zeros((6, TAYLOR_MAX)),
        np.zeros((4, 2 * k)),
        np.zeros((4, ni)),
        np.zeros(max(n, 1)),
        integral_table(n, k, TAYLOR_MAX),
        np.zeros(D),
        np.ones(1),
    )


@njit(cache=True, _nrt=False)
def record_row(rec, row, z, modes, ks):
    """rec row: q (n), fn (k), joint state (k)."""
    W, cp = ks.W, ks.cp
    n, k, nd, D = sizes(ks)
    for i in range(n):
        rec[row, i] = z[i]
    for j in range(k):
        u, ud = contact_motion(W, z, n, j)
        v, vd = contact_motion(W, z, n, partner(j, cp[j]))
        rec[row, n + j], _ = joint_force(modes[j], cp[j], u, ud, z[2 * n + j], v, vd)
        rec[row, n + k + j] = modes[j]


@njit(cache=True, _nrt=False, inline="always")
def set_phase(z, nd, i, cos_tab, sin_tab):
    z[nd] = 1.0
    z[nd + 1] = cos_tab[i]
    z[nd + 2] = sin_tab[i]


@njit(cache=True)
def phase_tables(n_steps):
    cos_tab = np.cos(2.0 * math.pi * np.arange(n_steps + 1) / n_steps)
    sin_tab = np.sin(2.0 * math.pi * np.arange(n_steps + 1) / n_steps)
    cos_tab[n_steps] = 1.0
    sin_tab[n_steps] = 0.0
    return cos_tab, sin_tab


@njit(cache=True, _nrt=False)
def start_stretch(z, modes, ks, resp, Av, WAv, LC, omega, h, ws, ia):
    """At the start of a smooth stretch: leave conditions (rows ia, 2 + ia of ws[3]), and where
    the integrals are taken (ws[EXACT_INTEGRALS]) the integrands (row ia of ws[4]); z is kept
    (ws[7]) for close_stretch."""
    gm, ints, z_start = ws[3], ws[4], ws[7]
    n, k, nd, D = sizes(ks)
    W, C, f_re, f_im = ks.W, ks.C, ks.f_re, ks.f_im
    leave_state(z, LC, W, WAv, n, k, h, gm, ia, 2 + ia)
    if ws[EXACT_INTEGRALS][0] == 0.0:
        return  # a period whose integrals are not read: only the state and the extrema
    integrands(z, LC, W, C, f_re, f_im, n, k, resp, ints, ia)
    for c in range(D):
        z_start[c] = z[c]


@njit(cache=True, _nrt=False)
def close_stretch(z, modes, ks, resp, Av, omega, h, ws, acc, efric):
    """End correction S(start) - S(end) of the stretch of whole steps that ends at z, if it has
    any steps (integrals.end_sums: its trapezoid plus this is the exact integral). Returns the
    number of terms of the Taylor series of z over h left in ws[0] (split_step starts from it),
    0 if none was computed."""
    coef, ints, P, z_start = ws[0], ws[4], ws[6], ws[7]
    if ws[EXACT_INTEGRALS][0] == 0.0 or not stretch_moved(z, z_start):
        return 0
    nt = taylor(Av, modes, ks, omega, z_start, h, coef)
    end_sums(coef, nt, h, modes, ks, resp, P, ints, 2)
    nt = taylor(Av, modes, ks, omega, z, h, coef)
    end_sums(coef, nt, h, modes, ks, resp, P, ints, 3)
    add_integrals(acc, efric, ints, 2, 3, 1.0)
    return nt


@njit(cache=True, _nrt=False)
def add_integrals(acc, efric, f, ia, ib, w):
    """acc += w * (f[ia] - f[ib]) for the fixed integrals; friction per contact to
    acc[efric + j]."""
    acc[A_EIN] += w * (f[ia, I_EIN] - f[ib, I_EIN])
    acc[A_EVISC] += w * (f[ia, I_EVISC] - f[ib, I_EVISC])
    acc[A_HC] += w * (f[ia, I_HC] - f[ib, I_HC])
    acc[A_HS] += w * (f[ia, I_HS] - f[ib, I_HS])
    for j in range(f.shape[1] - N_FIXED_INT):
        acc[efric + j] += w * (f[ia, N_FIXED_INT + j] - f[ib, N_FIXED_INT + j])


@njit(cache=True, _nrt=False, inline="always")
def add_trapezoid(acc, efric, f, ia, ib, h):
    """acc += h (f[ia] + f[ib]) / 2 for the fixed integrals; friction per contact to
    acc[efric + j]."""
    for c in range(N_FIXED_INT):  # A_EIN..A_HS line up with I_EIN..I_HS
        acc[c] += 0.5 * h * (f[ia, c] + f[ib, c])
    for j in range(f.shape[1] - N_FIXED_INT):
        acc[efric + j] += 0.5 * h * (f[ia, N_FIXED_INT + j] + f[ib, N_FIXED_INT + j])


@njit(cache=True, _nrt=False, inline="always")
def add_row(acc, efric, f, io):
    """acc += f[io] for the fixed integrals; friction per contact to acc[efric + j]."""
    for c in range(N_FIXED_INT):  # A_EIN..A_HS line up with I_EIN..I_HS
        acc[c] += f[io, c]
    for j in range(f.shape[1] - N_FIXED_INT):
        acc[efric + j] += f[io, N_FIXED_INT + j]


@njit(cache=True, _nrt=False)
def earliest_event(coef, nt, left, z_end, modes, W, cp, n, k, bufs):
    """(tau, contact, event) of the earliest leave condition crossed in (0, left] along the
    Taylor polynomial coef; (left, -1, -1) if none."""
    a_buf, d_buf, pu, pud, pv, pvd = bufs[0], bufs[1], bufs[2], bufs[3], bufs[4], bufs[5]
    tau, ev_j, ev_e = left, -1, -1
    for j in range(k):
        projected = False
        for e in range(2):
            a_u, a_ud, a_s, a_1, a_v, a_vd = leave_coeffs(modes[j], e, cp[j])
            on_v = a_v != 0.0 or a_vd != 0.0
            if a_u == 0.0 and a_ud == 0.0 and a_s == 0.0 and not on_v:
                continue  # a constant: never crosses (it is < 0 where the state is valid)
            if not projected:
                project(coef, nt, W, j, n, pu, pud)
                p = partner(j, cp[j])
                if p != j:
                    project(coef, nt, W, p, n, pv, pvd)
                projected = True
            for mm in range(nt):
                a_buf[mm] = a_u * pu[mm] + a_ud * pud[mm] + a_s * coef[mm, 2 * n + j]
            a_buf[0] += a_1
            u_e, ud_e = contact_motion(W, z_end, n, j)
            g_end = a_u * u_e + a_ud * ud_e + a_s * z_end[2 * n + j] + a_1
            if on_v:
                for mm in range(nt):
                    a_buf[mm] += a_v * pv[mm] + a_vd * pvd[mm]
                v_e, vd_e = contact_motion(W, z_end, n, partner(j, cp[j]))
                g_end += a_v * v_e + a_vd * vd_e
            t_e = first_crossing(a_buf, nt, left, g_end, d_buf)
            if t_e < tau:
                tau, ev_j, ev_e = t_e, j, e
    return tau, ev_j, ev_e


@njit(cache=True, _nrt=False, inline="always")
def project(coef, nt, W, j, n, pu, pud):
    """pu, pud: the Taylor coefficients of u_j = w_j . q and u_j' = w_j . v."""
    for mm in range(nt):
        acc_u = 0.0
        acc_ud = 0.0
        for c in range(n):
            acc_u += W[j, c] * coef[mm, c]
            acc_ud += W[j, c] * coef[mm, n + c]
        pu[mm] = acc_u
        pud[mm] = acc_ud


@njit(cache=True, _nrt=False)
def switch_contact(z, modes, j, e, ks):
    """Contact j leaves its state by event e at z: new state, fn kept continuous. The normal row
    of a 2D contact switches its tangential row (j - 1) with it: separated, the slider follows
    u; closed, it is at u, stuck or slipping by joint.closing_mode. Returns the row it switched
    too (-1 if none)."""
    W, cp = ks.W, ks.cp
    n = ks.MinvK.shape[0]
    u, ud = contact_motion(W, z, n, j)
    v, vd = contact_motion(W, z, n, partner(j, cp[j]))
    modes[j] = next_mode(modes[j], e, ud, cp[j])
    z[2 * n + j] = entered_slip(modes[j], cp[j], u, z[2 * n + j], v)
    if not is_coupled_normal(cp[j]):
        return -1
    couple_tangent(z, modes, j, ks)
    return j - 1


@njit(cache=True, _nrt=False, inline="always")
def couple_tangent(z, modes, j, ks):
    """The tangential row (j - 1) of the 2D contact whose normal row is j, in the state the
    normal row's says: separated, OPEN with the slider at u; closed while it was OPEN, closing
    with the slider at u (no tangential force where the normal force is 0), stuck or slipping by
    joint.closing_mode; else as it is."""
    W, cp = ks.W, ks.cp
    n = ks.MinvK.shape[0]
    t = j - 1
    u_t, ud_t = contact_motion(W, z, n, t)
    if modes[j] == GAP_APART:
        modes[t], z[2 * n + t] = OPEN, u_t
    elif modes[t] == OPEN:
        modes[t] = closing_mode(cp[t], ud_t, contact_motion(W, z, n, j)[1])
        z[2 * n + t] = u_t


@njit(cache=True, _nrt=False, inline="always")
def stick_time(acc, tstick, LC, dt):
    """The time each contact holds (its law row's L_HOLDS), dt more."""
    for j in range(LC.shape[0]):
        if LC[j, L_HOLDS] != 0.0:
            acc[tstick + j] += dt


@njit(cache=True, _nrt=False, inline="always")
def widen_all(acc, qmax, qmin, z, n):
    for i in range(n):
        widen(acc, qmax + i, qmin + i, z[i])


@njit(cache=True, _nrt=False)
def split_step(Z, modes, ks, resp, omega, h, slot, cache, ws, acc, tg):
    """Integrate one step of length h from Z through every transition inside it, in place;
    returns the slot of the final combination (its Phi not necessarily made: ensure_phi). If
    tg[0] is not empty, the tangent J = tg[0] follows the step (tangent.py)."""
    n, k, nd, D = sizes(ks)
    Av, LC = cache[3], cache[5]
    coef, vecs, bufs, ints = ws[0], ws[1], ws[2], ws[4]
    znew, zs, work = vecs[0], vecs[1], vecs[2]
    W, cp = ks.W, ks.cp
    qmax, qmin, efric, tstick, ntrans, _ = acc_layout(n, k)
    nt_z = close_stretch(Z, modes, ks, resp, Av[slot], omega, h, ws, acc, efric)
    left = h
    max_events = MAX_EVENTS_PER_STEP + EVENTS_PER_CONTACT * k
    for n_ev in range(max_events + 1):
        # the first piece's series (Z over h) where close_stretch left it, else computed
        nt = nt_z if n_ev == 0 and nt_z > 0 else taylor(Av[slot], modes, ks, omega, Z, left, coef)
        taylor_eval(coef, nt, left, znew)
        tau, ev_j, ev_e = left, -1, -1
        if n_ev < max_events:
            tau, ev_j, ev_e = earliest_event(coef, nt, left, znew, modes, W, cp, n, k, bufs)
        if ev_j >= 0:
            taylor_eval(coef, nt, tau, zs)
        else:
            for c in range(D):
                zs[c] = znew[c]
        # the piece [0, tau] in the current combination
        LCs, Ac = LC[slot], Av[slot]
        extrema_inside(coef, nt, bufs[0], Z, zs, tau, n, work, acc, qmax, qmin)
        if ws[EXACT_INTEGRALS][0] != 0.0:
            piece_integrals(coef, nt, tau, LCs, ks, resp, work, ints, 0, 1)
            add_row(acc, efric, ints, 0)
            stick_time(acc, tstick, LCs, tau)
        for c in range(D):
            Z[c] = zs[c]
        widen_all(acc, qmax, qmin, Z, n)
        left -= tau
        tangent = tg[0].shape[0] > 0
        if tangent:
            piece_tangent(tg, Ac, modes, ks, tau)
        if ev_j < 0:
            break
        coupled = switch_contact(Z, modes, ev_j, ev_e, ks)
        acc[A_NTRANS] += 1.0
        acc[ntrans + ev_j] += 1.0
        if coupled >= 0:
            acc[ntrans + coupled] += 1.0
        slot = find_slot(modes, cache, ks)
        if tangent:
            saltation(tg[0], modes[ev_j], ev_j, ks)
            if coupled >= 0:
                ud_t = contact_motion(W, Z, n, coupled)[1]
                vd = contact_motion(W, Z, n, ev_j)[1]
                coupled_saltation(tg[0], modes[coupled], coupled, ks, ud_t, vd)
        if left <= 0.0:
            break
    return slot


@njit(cache=True, _nrt=False, inline="always")
def propagate(P, Z, znew, nd, i, cos_tab, sin_tab):
    """znew = Phi Z over the whole step i of the grid in one combination (P: its Phi)."""
    if nd + 3 >= REASSOC_FROM:
        propagate_reassoc(P, Z, znew, nd, i, cos_tab, sin_tab)
    else:
        propagate_body(P, Z, znew, nd, i, cos_tab, sin_tab)


@njit(cache=True, _nrt=False, fastmath=REASSOC)
def propagate_reassoc(P, Z, znew, nd, i, cos_tab, sin_tab):
    """propagate with its sums vectorised (step_matrix.REASSOC_FROM)."""
    propagate_body(P, Z, znew, nd, i, cos_tab, sin_tab)


@njit(cache=True, _nrt=False, inline="always")
def propagate_body(P, Z, znew, nd, i, cos_tab, sin_tab):
    """propagate's product, inlined into its two compilations."""
    for r in range(nd):
        val = P[r, nd] + P[r, nd + 1] * cos_tab[i] + P[r, nd + 2] * sin_tab[i]
        for c in range(nd):
            val += P[r, c] * Z[c]
        znew[r] = val
    set_phase(znew, nd, i + 1, cos_tab, sin_tab)


@njit(cache=True, _nrt=False, inline="always")
def stays_quiet(znew, LCs, W, WA, n, k, h, gm, ia, ib):
    """The leave conditions and their rates at the step's end znew (rows ib and 2 + ib of gm);
    True if no contact can have left its state inside the step: every condition still inside
    and none could have poked outside between the ends (may_graze)."""
    leave_state(znew, LCs, W, WA, n, k, h, gm, ib, 2 + ib)
    for c in range(2 * k):
        if gm[ib, c] > 0.0 or may_graze(gm[ia, c], gm[ib, c], gm[2 + ia, c], gm[2 + ib, c]):
            return False
    return True


@njit(cache=True, _nrt=False, inline="always")
def quiet_step(Z, znew, modes, ks, resp, slot, cache, omega, h, ws, acc, ia, ib, exact):
    """Z = znew at the end of a step without transitions in the combination of ``slot``: the
    extrema (turning points inside the step located) and, if ``exact`` (the period's integrals
    are read), the trapezoid of the period integrals (integrands at znew into row ib of ws[4];
    the stretch's end correction comes in close_stretch) and the time stuck."""
    n, k, nd, D = sizes(ks)
    W, C, f_re, f_im = ks.W, ks.C, ks.f_re, ks.f_im
    Ac, LCs = cache[3][slot], cache[5][slot]
    ints = ws[4]
    qmax, qmin, efric, tstick, ntrans, _ = acc_layout(n, k)
    if exact:
        integrands(znew, LCs, W, C, f_re, f_im, n, k, resp, ints, ib)
        add_trapezoid(acc, efric, ints, ia, ib, h)
        stick_time(acc, tstick, LCs, h)
    if any_turn(Z, znew, n) and not turns_from_rows(Z, znew, modes, ks, slot, cache, omega, h, ws, acc):
        # the whole state's series gives every turning point of the step
        nt = taylor(Ac, modes, ks, omega, Z, h, ws[0])
        extrema_inside(ws[0], nt, ws[2][0], Z, znew, h, n, ws[1][2], acc, qmax, qmin)
    copy_vector(Z, znew)
    widen_all(acc, qmax, qmin, Z, n)


@njit(cache=True, _nrt=False, inline="always")
def any_turn(Z, znew, n):
    """Whether a DOF turns inside the step from Z to znew (its velocity changes sign)."""
    for q in range(n):
        if Z[n + q] * znew[n + q] < 0.0:
            return True
    return False


@njit(cache=True, _nrt=False)
def turns_from_rows(Z, znew, modes, ks, slot, cache, omega, h, ws, acc):
    """Widen the ranges of the DOFs that turn inside the step by their turning points from
    their kept row series (turning.py); False where the whole series is to give them: below
    TURN_FROM states, where the table is full, or where more than one of them has no kept rows
    yet (a row's first build costs about what the whole series costs: the 24-sector disk's
    blades turn together, 24 in one step, each in a combination met once a period)."""
    tt = cache[11]
    n, k = sizes(ks)[:2]
    if tt[0].shape[0] == 0:
        return False
    new = 0
    for q in range(n):
        if Z[n + q] * znew[n + q] < 0.0 and tt[2][slot, q] < 0:
            new += 1
    if new > 1:
        return False
    qmax, qmin = acc_layout(n, k)[:2]
    c, a = ws[2][0], ws[2][1]
    for q in range(n):
        if not Z[n + q] * znew[n + q] < 0.0:
            continue
        nt = turn_series(tt, slot, q, cache[3][slot], modes, ks, omega, Z, h, c)
        if nt == 0:
            return False
        sign = 1.0 if Z[n + q] < 0.0 else -1.0
        for m in range(nt):
            a[m] = sign * c[m]
        tau = poly_root(a, nt, h)
        # q by Horner on its coefficients Z_q, c_(m-1) / m (m = 1 .. nt)
        val = c[nt - 1] / nt
        for m in range(nt - 1, 0, -1):
            val = val * tau + c[m - 1] / m
        widen(acc, qmax + q, qmin + q, val * tau + Z[q])
    return True


@njit(cache=True, _nrt=False, inline="always")
def start_period(Z, n, k, acc):
    """Accumulators empty, the DOF ranges at Z."""
    qmax, qmin = acc_layout(n, k)[:2]
    for c in range(acc.shape[0]):
        acc[c] = 0.0
    for i in range(n):
        acc[qmax + i] = Z[i]
        acc[qmin + i] = Z[i]


@njit(cache=True)
def any_period(Z, modes, ks, resp, omega, n_steps, cache, tabs, ws, acc, rec, tg):
    """period(), or level_period() where the table has levels (a stiff model's grid)."""
    if cache[6][2] > 0:
        level_period(Z, modes, ks, resp, omega, n_steps, cache, ws, acc, rec, tg)
    else:
        period(Z, modes, ks, resp, omega, n_steps, cache, tabs, ws, acc, rec, tg)


@njit(cache=True, _nrt=False)
def period(Z, modes, ks, resp, omega, n_steps, cache, tabs, ws, acc, rec, tg):
    """Integrate one forcing period from phase 0, in place on Z and the contact states modes.

    Z must be consistent with ``modes`` (shooting.consistent) and at phase 0. ``cache`` comes
    from new_cache (step matrices for this omega and n_steps), ``tabs`` from phase_tables,
    ``ws`` from workspace. acc (acc_layout) receives the period integrals, the extrema of every
    DOF, per contact the friction work, time stuck and transitions. rec, if it has n_steps + 1
    rows, receives q, fn and the joint states at every grid point. tg from
    tangent.tangent_workspace: if its J = tg[0] is not empty, J (set by the caller, e.g. to
    tangent.consistent_jacobian) is carried along to dz(T)/dz_b.

    A step is taken whole (Phi Z) where no contact can leave its state inside it, else split
    at its transitions (split_step); the integrals' trapezoid over a stretch of whole steps is
    made exact at the stretch's ends (start_stretch, close_stretch).
    """
    n, k, nd, D = sizes(ks)
    h = 2.0 * math.pi / omega / n_steps
    Phi, Av, WAv, LC = cache[2], cache[3], cache[4], cache[5]
    cos_tab, sin_tab = tabs
    W, gm, znew = ks.W, ws[3], ws[1][0]
    efric = acc_layout(n, k)[2]
    # where the integrals are not read (Newton's iterations), only the state and the extrema
    exact = ws[EXACT_INTEGRALS][0] != 0.0
    start_period(Z, n, k, acc)
    record = rec.shape[0] > n_steps
    if record:
        record_row(rec, 0, Z, modes, ks)
    slot = lookup(modes, cache, ks, omega, h)
    # the current combination's arrays, taken again only where a split step changed it
    P, Ac, WA, LCs = Phi[slot], Av[slot], WAv[slot], LC[slot]
    tangent = tg[0].shape[0] > 0
    pending = 0  # whole steps of the current stretch not yet applied to the tangent
    ia = 0  # row of the step's start in gm and ints; 1 - ia its end
    start_stretch(Z, modes, ks, resp, Ac, WA, LCs, omega, h, ws, ia)
    for i in range(n_steps):
        ib = 1 - ia
        propagate(P, Z, znew, nd, i, cos_tab, sin_tab)
        if stays_quiet(znew, LCs, W, WA, n, k, h, gm, ia, ib):
            quiet_step(Z, znew, modes, ks, resp, slot, cache, omega, h, ws, acc, ia, ib, exact)
            pending += 1
            ia = ib
        else:
            if tangent and pending > 0:
                stretch_tangent(P, pending, tg, cache[0][slot])
            pending = 0
            slot = split_step(Z, modes, ks, resp, omega, h, slot, cache, ws, acc, tg)
            ensure_phi(slot, modes, cache, ks, omega, h)
            P, Ac, WA, LCs = Phi[slot], Av[slot], WAv[slot], LC[slot]
            # back on the grid, where the forcing phase is known exactly
            set_phase(Z, nd, i + 1, cos_tab, sin_tab)
            ia = 0
            start_stretch(Z, modes, ks, resp, Ac, WA, LCs, omega, h, ws, ia)
        if record:
            record_row(rec, i + 1, Z, modes, ks)
    close_stretch(Z, modes, ks, resp, Ac, omega, h, ws, acc, efric)
    if tangent and pending > 0:
        stretch_tangent(P, pending, tg, cache[0][slot])


@njit(cache=True, _nrt=False, inline="always")
def phase_at(z, nd, j, n_fine):
    """The forcing entries of z at fine grid point j of n_fine (the phase tables' arithmetic:
    at a coarse point, their values)."""
    z[nd] = 1.0
    if j == n_fine:
        z[nd + 1] = 1.0
        z[nd + 2] = 0.0
    else:
        z[nd + 1] = math.cos(2.0 * math.pi * j / n_fine)
        z[nd + 2] = math.sin(2.0 * math.pi * j / n_fine)


@njit(cache=True, _nrt=False, inline="always")
def propagate_at(P, Z, znew, nd, j, steps, n_fine):
    """znew = Phi Z over ``steps`` fine steps from fine grid point j (P: that step's matrix)."""
    for r in range(nd):
        val = 0.0
        for c in range(Z.shape[0]):
            val += P[r, c] * Z[c]
        znew[r] = val
    phase_at(znew, nd, j + steps, n_fine)


@njit(cache=True, _nrt=False, inline="always")
def harmonic_row(LRre, LRim, f, Z, c0, s0):
    """(int (a . z) cos, int (a . z) sin) over a whole step from Z for the functional f of a
    level's harmonic rows, the step starting at the phase (c0, s0) = (cos, sin)."""
    a = 0.0
    b = 0.0
    for c in range(Z.shape[0]):
        a += LRre[f, c] * Z[c]
        b += LRim[f, c] * Z[c]
    return c0 * a - s0 * b, s0 * a + c0 * b


@njit(cache=True, _nrt=False)
def stored_energy(z, ks):
    """Kinetic, strain and joint-spring energy at z: v M v / 2 + q K q / 2 + sum_j kd_j (u_j -
    s_j)^2 / 2 (the joint force is kd (u - s) in every joint state), a gap's its spring's
    (joint.gap_energy)."""
    n, k, nd, D = sizes(ks)
    W, cp, M, K = ks.W, ks.cp, ks.M, ks.K
    e = 0.0
    for i in range(n):
        for c in range(n):
            e += 0.5 * (z[n + i] * M[i, c] * z[n + c] + z[i] * K[i, c] * z[c])
    for j in range(k):
        u, ud = contact_motion(W, z, n, j)
        if is_gap(cp[j]):
            e += gap_energy(cp[j], u)
        else:
            e += 0.5 * cp[j, 0] * (u - z[2 * n + j]) ** 2
    return e


@njit(cache=True, _nrt=False)
def coarse_integrals(Z, znew, lv, slot, p, LCs, ks, acc, tau):
    """acc += the period integrals over a whole step of level p (its forms lv, levels.py) from
    Z to znew; the time each contact holds."""
    n, k, nd, D = sizes(ks)
    LRre, LRim, LR0 = lv[1][slot, p - 1], lv[2][slot, p - 1], lv[3][slot, p - 1]
    W, cp = ks.W, ks.cp
    efric, tstick = acc_layout(n, k)[2:4]
    c0, s0 = Z[nd + 1], Z[nd + 2]
    ein_re = harmonic_row(LRre, LRim, 0, Z, c0, s0)[0]
    ein_im = harmonic_row(LRre, LRim, 1, Z, c0, s0)[1]
    acc[A_EIN] += ein_re - ein_im
    hc, hs = harmonic_row(LRre, LRim, 2, Z, c0, s0)
    acc[A_HC] += hc
    acc[A_HS] += hs
    work = 0.0
    for j in range(k):
        m = efric + k + N_MOMENTS * j
        mean = 0.0
        for c in range(D):
            mean += LR0[j, c] * Z[c]
        fc, fs = harmonic_row(LRre, LRim, 3 + j, Z, c0, s0)
        acc[m] += mean
        acc[m + 1] += fc
        acc[m + 2] += fs
        r, r_v = LCs[j, L_R], LCs[j, L_RV]
        if r != 0.0 or r_v != 0.0:
            # a constant slip force (levels.build_levels refuses the others): its work is the
            # force times the slip
            p_ = partner(j, cp[j])
            du = 0.0
            dv = 0.0
            for c in range(n):
                du += W[j, c] * (znew[c] - Z[c])
                dv += W[p_, c] * (znew[c] - Z[c])
            acc[efric + j] += LCs[j, L_F1] * (r * du + r_v * dv)
            work += LCs[j, L_F1] * (r * du + r_v * dv)
    # the viscous loss from the energy balance of the step, exact within one combination (the
    # contact forces do work on the stored energy and the friction work only): a Gramian of
    # v C v, whose entries grow with the stiffest mode, loses digits to cancellation on a
    # slow state (1e-8 on an FE beam), the stored energy does not
    acc[A_EVISC] += ein_re - ein_im - work - (stored_energy(znew, ks) - stored_energy(Z, ks))
    stick_time(acc, tstick, LCs, tau)


@njit(cache=True)
def coarse_step(Z, znew, y, w, slot, p, j, n_fine, hf, omega, ks, cache, gm, acc, exact):
    """Take the whole step of level p from fine grid point j if levels.certify allows it (Z
    becomes its end, the ranges and, if ``exact``, the integrals follow); False if not, Z as
    it was."""
    n, k, nd, D = sizes(ks)
    WAv, LC, lv = cache[4], cache[5], cache[9]
    qmax, qmin = acc_layout(n, k)[:2]
    propagate_at(lv[0][slot, p - 1], Z, znew, nd, j, 1 << p, n_fine)
    tau = hf * (1 << p)
    leave_state(Z, LC[slot], ks.W, WAv[slot], n, k, tau, gm, 0, 2)
    leave_state(znew, LC[slot], ks.W, WAv[slot], n, k, tau, gm, 1, 3)
    why = certify(Z, znew, gm, y, w, lv, slot, p, n, k, tau, omega, acc, qmax, qmin, exact)
    if why != 0:
        return False
    if exact:
        coarse_integrals(Z, znew, lv, slot, p, LC[slot], ks, acc, tau)
    copy_vector(Z, znew)
    widen_all(acc, qmax, qmin, Z, n)
    return True


@njit(cache=True)
def level_tangent(tg, P0, LP, m):
    """J <- exp(A m h) J for m fine steps of one combination: P0 its fine step matrix, LP its
    levels' (LP[b - 1] the step of 2^b fine steps), one product per bit of m below the top
    level, the top level's repeated squaring for the rest."""
    if m == 0:
        return
    levels = LP.shape[0]
    top = m >> levels
    if top > 0:
        stretch_tangent(LP[levels - 1], top, tg, -1)
    J, Jt = tg[0], tg[1]
    nd = J.shape[0]
    for b in range(levels):
        if (m >> b) & 1:
            product_into(Jt, P0 if b == 0 else LP[b - 1], J, nd)
            copy_into(J, Jt)


@njit(cache=True)
def level_period(Z, modes, ks, resp, omega, n_steps, cache, ws, acc, rec, tg):
    """period() on a grid of n_steps coarse steps of 2^P fine steps (the table's levels, P > 0):
    each coarse step is taken whole where levels.certify says no transition (and, where the
    integrals are read, no turning point and no fast mode that could widen a DOF's range by
    EXT_RTOL) lies inside it, else as its two halves one level down, and at the fine level as
    period() takes a step (whole, or split at its transitions). The fine steps between
    coarser ones form stretches as in period() (their integrals' end corrections, their
    tangent by repeated squaring)."""
    n, k, nd, D = sizes(ks)
    P = cache[6][2]
    n_fine = n_steps << P
    hf = 2.0 * math.pi / omega / n_fine
    Phi, Av, WAv, LC, lv = cache[2], cache[3], cache[4], cache[5], cache[9]
    LPhi, Lok = lv[0], lv[10]
    W, gm, znew = ks.W, ws[3], ws[1][0]
    efric = acc_layout(n, k)[2]
    exact = ws[EXACT_INTEGRALS][0] != 0.0
    tangent = tg[0].shape[0] > 0
    start_period(Z, n, k, acc)
    record = rec.shape[0] > n_steps
    if record:
        record_row(rec, 0, Z, modes, ks)
    slot = lookup(modes, cache, ks, omega, hf)
    ensure_levels(slot, modes, cache, ks, omega, hf, resp)
    # certify's scratch: the modal coordinates at the step's ends and the modes' sizes
    y = np.zeros((2, D), np.complex128)
    w = np.zeros(D)
    # the tangent's pending steps: their combination and how many fine steps they make (the
    # steps of one combination commute: one product of its levels' matrices, level_tangent)
    pend_slot = slot
    pend_fine = 0
    in_stretch = False
    ia = 0
    # each level leaves at most one half waiting
    stack = np.zeros((P + 2, 2), np.int64)
    for i in range(n_steps):
        top = 0
        stack[0, 0] = P
        stack[0, 1] = i << P
        while top >= 0:
            p, j = stack[top, 0], stack[top, 1]
            top -= 1
            if p > 0:
                if Lok[slot] == 1:
                    if in_stretch:
                        close_stretch(Z, modes, ks, resp, Av[slot], omega, hf, ws, acc, efric)
                        in_stretch = False
                    if coarse_step(Z, znew, y, w, slot, p, j, n_fine, hf, omega, ks, cache, gm, acc, exact):
                        if tangent:
                            if pend_slot != slot:
                                level_tangent(tg, Phi[pend_slot], LPhi[pend_slot], pend_fine)
                                pend_slot, pend_fine = slot, 0
                            pend_fine += 1 << p
                        continue
                # its two halves one level down (a combination without levels: down to its
                # fine steps)
                half = 1 << (p - 1)
                stack[top + 1, 0], stack[top + 1, 1] = p - 1, j + half
                stack[top + 2, 0], stack[top + 2, 1] = p - 1, j
                top += 2
                continue
            # a fine step, as period() takes it
            if tangent and pend_slot != slot:
                level_tangent(tg, Phi[pend_slot], LPhi[pend_slot], pend_fine)
                pend_slot, pend_fine = slot, 0
            if not in_stretch:
                ia = 0
                start_stretch(Z, modes, ks, resp, Av[slot], WAv[slot], LC[slot], omega, hf, ws, ia)
                in_stretch = True
            ib = 1 - ia
            propagate_at(Phi[slot], Z, znew, nd, j, 1, n_fine)
            if stays_quiet(znew, LC[slot], W, WAv[slot], n, k, hf, gm, ia, ib):
                quiet_step(Z, znew, modes, ks, resp, slot, cache, omega, hf, ws, acc, ia, ib, exact)
                pend_fine += 1
                ia = ib
            else:
                if tangent:
                    level_tangent(tg, Phi[pend_slot], LPhi[pend_slot], pend_fine)
                slot = split_step(Z, modes, ks, resp, omega, hf, slot, cache, ws, acc, tg)
                ensure_levels(slot, modes, cache, ks, omega, hf, resp)
                pend_slot, pend_fine = slot, 0
                phase_at(Z, nd, j + 1, n_fine)
                ia = 0
                start_stretch(Z, modes, ks, resp, Av[slot], WAv[slot], LC[slot], omega, hf, ws, ia)
        if record:
            record_row(rec, i + 1, Z, modes, ks)
    if in_stretch:
        close_stretch(Z, modes, ks, resp, Av[slot], omega, hf, ws, acc, efric)
    if tangent:
        level_tangent(tg, Phi[pend_slot], LPhi[pend_slot], pend_fine)
