"""Harmonic balance: the tangential force of a 2D friction contact (tfd.Contact2D), exactly.

The contact's tangential row sees its own displacement u(theta) and the normal displacement
v(theta) of the next row (its partner), both trigonometric polynomials of the assumed motion.
Its law (DESIGN section 10): a Jenkins slider of stiffness kt whose limit L(v) = mu (n0 + kn v)
= mu_n0 + lv v (the row's C_MU_N0 and C_LIMIT_V) follows the normal motion; separated (v at or
below v_sep = -n0/kn, the normal row's level) the force is 0 and the slider follows u; closing,
it is stuck at u if |kt u'| <= lv v', else it slips along u'.

Every transition is a level crossing or a turning point of one of three polynomials:
p_pos = kt u - lv v (stuck: kt (u - s) reaches +L where p_pos = kt s + mu_n0; a positive slip's
rate s' = p_pos' / kt ends where p_pos turns), p_neg = kt u + lv v (the same for the negative
side) and v (separation and closing at v_sep). The walk cuts a sample interval at a turning
point of one of them where a level is within its reach (as aft.walk), so a level crossed and
crossed back within an interval shows at a part's end. Between transitions the force is alpha + beta_u u +
beta_v v (stuck: kt (u - s); slipping: +-(mu_n0 + lv v); separated: 0), integrated on the basis
in closed form (aft._basis_integrals). The force is continuous at every transition, so the
moving transition points add nothing to the Jacobian; a stuck piece's s adds its own: s set at a
slip's end (s = u -+ L/kt where p turns: ds/dU = phi, ds/dV = -+ lv/kt phi) or at a closing
(s = u(t_c), t_c moving with v: ds/dU = phi, ds/dV = -(u'/v') phi).
"""

import math

import numpy as np
from numba import njit

from .aft import (
    GRAZE_RTOL,
    MAX_EVENTS_PER_SAMPLE,
    SAMPLES_PER_HARMONIC,
    _basis_integrals,
    _normalise,
    _root,
    _turning_reach,
    basis_at,
    normalise_rows,
    project,
    trig_both,
)
from .joint import C_GAP, C_KD, C_LIMIT_V, C_MU_N0, OPEN, SLIP_NEG, SLIP_POS, STICK

# the polynomials' rows in the walk's P table
P_POS, P_NEG, P_V = 0, 1, 2
# a pieces row's sigma_set of a stick entered by closing (its s is u at the closing); +-1: set
# at the end of a slip in that direction; 0: the seed (t_set NaN)
SET_BY_CLOSING = 2.0
# the walk's next state at a closing: stick or slip, decided there
CLOSING = -2


@njit(cache=True)
def _polynomials(cp, U, V, P):
    """P[P_POS] = kt U - lv V, P[P_NEG] = kt U + lv V, P[P_V] = V (coefficient vectors)."""
    kt, lv = cp[C_KD], cp[C_LIMIT_V]
    for r in range(U.shape[0]):
        P[P_POS, r] = kt * U[r] - lv * V[r]
        P[P_NEG, r] = kt * U[r] + lv * V[r]
        P[P_V, r] = V[r]


@njit(cache=True)
def _conditions(cp, v_sep, mode, s, val, der, out):
    """The leave conditions of ``mode`` that hold at a point where the polynomials have values
    val and derivatives der, into out rows (polynomial, kind: 0 a level / 1 a turning point,
    level, next state); returns their count (at most 3: out has 3 rows). Separation comes first:
    where two hold at the same point the contact opens (a stick whose force is 0 as the load
    vanishes)."""
    m = 0
    if mode == OPEN:
        if val[P_V] > v_sep:
            out[0, 0], out[0, 1], out[0, 2], out[0, 3] = P_V, 0, v_sep, CLOSING
            m = 1
        return m
    # strictly below: a separation that lands exactly on a part's end is located at that end
    # by the next part (ga = 0), not at the start of this one
    if val[P_V] < v_sep:
        out[0, 0], out[0, 1], out[0, 2], out[0, 3] = P_V, 0, v_sep, OPEN
        m = 1
    kt, mu_n0, lv = cp[C_KD], cp[C_MU_N0], cp[C_LIMIT_V]
    if mode == STICK:
        past_pos = val[P_POS] - kt * s - mu_n0
        past_neg = kt * s - mu_n0 - val[P_NEG]
        if past_pos > 0.0 or past_neg > 0.0:
            # the joint's force scale, kt |u| + lv |v| + mu_n0 + kt |s| (u from p_pos, p_neg)
            u = 0.5 * (val[P_POS] + val[P_NEG]) / kt
            graze = GRAZE_RTOL * (abs(mu_n0) + kt * (abs(u) + abs(s)) + lv * abs(val[P_V]))
            # both may hold where the part ends separated (the limit below 0 there): each is
            # located and the earliest wins
            if past_pos > graze:
                out[m, 0], out[m, 1], out[m, 2], out[m, 3] = P_POS, 0, kt * s + mu_n0, SLIP_POS
                m += 1
            if past_neg > graze:
                out[m, 0], out[m, 1], out[m, 2], out[m, 3] = P_NEG, 0, kt * s - mu_n0, SLIP_NEG
                m += 1
    elif mode == SLIP_POS and der[P_POS] < 0.0:
        out[m, 0], out[m, 1], out[m, 2], out[m, 3] = P_POS, 1, 0.0, STICK
        m += 1
    elif mode == SLIP_NEG and der[P_NEG] > 0.0:
        out[m, 0], out[m, 1], out[m, 2], out[m, 3] = P_NEG, 1, 0.0, STICK
        m += 1
    return m


@njit(cache=True)
def _evaluate(P, H, t, val, der):
    for p in range(3):
        val[p], der[p] = trig_both(P[p], H, t)


@njit(cache=True)
def _switch(cp, P, H, te, mode, nxt, s, t_set, sigma_set, val, der):
    """The state after the switch of ``mode`` to ``nxt`` at te (the force continuous):
    (mode, s, t_set, sigma_set)."""
    kt, mu_n0, lv = cp[C_KD], cp[C_MU_N0], cp[C_LIMIT_V]
    _evaluate(P, H, te, val, der)
    u = 0.5 * (val[P_POS] + val[P_NEG]) / kt
    du = 0.5 * (der[P_POS] + der[P_NEG]) / kt
    if nxt == STICK:  # a slip ends: the slider stays where the limit left it
        sigma_set = 1.0 if mode == SLIP_POS else -1.0
        s = u - sigma_set * (mu_n0 + lv * val[P_V]) / kt
        t_set = te
    elif nxt == OPEN:
        s = u
    elif nxt == CLOSING:  # closing with the slider at u: stuck unless the tangential rate wins
        s = u
        if abs(kt * du) <= lv * der[P_V]:
            nxt, t_set, sigma_set = STICK, te, SET_BY_CLOSING
        else:
            nxt = SLIP_POS if du > 0.0 else SLIP_NEG
    return nxt, s, t_set, sigma_set


@njit(cache=True)
def _walk_part(cp, v_sep, P, H, pieces, n, second, state, ta, tb, val_b, der_b, scratch):
    """The law along (ta, tb], a part on which the three polynomials are monotonic (val_b, der_b:
    their values and derivatives at tb): every switch whose condition holds at tb, the earliest
    first, located and applied in turn; the pieces that end in the second period go to
    ``pieces``. state = [mode, s, t_set, sigma_set, t_start] is updated in place; returns the new
    piece count."""
    cond, val_a, der_a = scratch
    evaluated = False  # val_a, der_a at ta: computed when a condition holds, then by each switch
    for _ in range(MAX_EVENTS_PER_SAMPLE):
        mode, s = int(state[0]), state[1]
        m = _conditions(cp, v_sep, mode, s, val_b, der_b, cond)
        if m == 0:
            break
        if not evaluated:
            _evaluate(P, H, ta, val_a, der_a)
            evaluated = True
        te, nxt = math.inf, -1
        for c in range(m):
            p, kind, level = int(cond[c, 0]), int(cond[c, 1]), cond[c, 2]
            ga = (val_a[p] - level) if kind == 0 else der_a[p]
            gb = (val_b[p] - level) if kind == 0 else der_b[p]
            t = _root(P[p], H, kind, level, ta, tb, ga) if ga * gb < 0.0 else ta
            if t < te:
                te, nxt = t, int(cond[c, 3])
        if te > second and n < pieces.shape[0]:
            pieces[n, 0], pieces[n, 1], pieces[n, 2] = max(state[4], second), te, mode
            pieces[n, 3], pieces[n, 4], pieces[n, 5] = s, state[2], state[3]
            n += 1
        nxt, s, t_set, sigma_set = _switch(cp, P, H, te, mode, nxt, s, state[2], state[3], val_a, der_a)
        state[0], state[1], state[2], state[3], state[4] = nxt, s, t_set, sigma_set, te
        ta = te
    return n


@njit(cache=True)
def _cuts(cp, v_sep, P, H, state, ta, tb, a, b, reach, cuts):
    """The turning points in (ta, tb) where a polynomial's derivative changes sign between the
    ends (a, b: the grid's values and derivatives there) and a level of the state's could be
    crossed and crossed back within its reach there (reach[p]: |p''| L^2 / 2, as aft.walk's):
    v's separation level in any state, p_pos's and p_neg's stick limits while stuck. Sorted into
    cuts; returns their count. (A slip's end is a turning point, located as such; a stick entered
    inside the interval has its force far from both limits but where N is nearly 0, and there v's
    level is near.)"""
    m = 0
    mode, s = int(state[0]), state[1]
    kt, mu_n0 = cp[C_KD], cp[C_MU_N0]
    for p in range(3):
        if a[1, p] * b[1, p] >= 0.0:
            continue
        if p == P_V:
            level = v_sep
        elif mode != STICK:
            continue
        else:
            level = kt * s + mu_n0 if p == P_POS else kt * s - mu_n0
        if min(a[0, p], b[0, p]) - reach[p] <= level <= max(a[0, p], b[0, p]) + reach[p]:
            cuts[m] = _root(P[p], H, 1, 0.0, ta, tb, a[1, p])
            m += 1
    cuts[:m].sort()
    return m


@njit(cache=True)
def walk(cp, v_sep, U, V, H, s0, pieces, P):
    """The law of the 2D contact's tangential row cp along (u, v) = (U, V) over two periods from
    the sample of least v; the second period's pieces go to ``pieces`` rows (theta_a, theta_b,
    state, s, theta_set, sigma_set) as aft.walk's (sigma_set SET_BY_CLOSING: s set at a closing
    at theta_set). The walk starts separated where v <= v_sep there, else stuck with slip s0.
    Returns the number of pieces."""
    N = SAMPLES_PER_HARMONIC * max(H, 2)
    two_pi = 2.0 * math.pi
    _polynomials(cp, U, V, P)
    grid = np.empty((N, 2, 3))
    i0 = 0
    for i in range(N):
        for p in range(3):
            grid[i, 0, p], grid[i, 1, p] = trig_both(P[p], H, two_pi * i / N)
        if grid[i, 0, P_V] < grid[i0, 0, P_V]:
            i0 = i
    t0 = two_pi * i0 / N
    state = np.empty(5)
    if grid[i0, 0, P_V] <= v_sep:
        state[0], state[1] = OPEN, 0.5 * (grid[i0, 0, P_POS] + grid[i0, 0, P_NEG]) / cp[C_KD]
    else:
        state[0], state[1] = STICK, s0
    state[2], state[3], state[4] = math.nan, 0.0, t0
    second = t0 + two_pi
    scratch = (np.empty((3, 4)), np.empty(3), np.empty(3))
    val_c, der_c = np.empty(3), np.empty(3)
    cuts = np.empty(4)
    reach = np.empty(3)
    for p in range(3):
        reach[p] = _turning_reach(P[p], H, N)
    n = 0
    ta = t0
    for i in range(1, 2 * N + 1):
        t_sample = t0 + two_pi * i / N
        a, b = grid[(i0 + i - 1) % N], grid[(i0 + i) % N]
        m = _cuts(cp, v_sep, P, H, state, ta, t_sample, a, b, reach, cuts)
        for part in range(m):
            _evaluate(P, H, cuts[part], val_c, der_c)
            n = _walk_part(cp, v_sep, P, H, pieces, n, second, state, ta, cuts[part], val_c, der_c, scratch)
            ta = cuts[part]
        n = _walk_part(cp, v_sep, P, H, pieces, n, second, state, ta, t_sample, b[0], b[1], scratch)
        ta = t_sample
    if n < pieces.shape[0]:
        pieces[n, 0], pieces[n, 1], pieces[n, 2] = max(state[4], second), t0 + 2.0 * two_pi, state[0]
        pieces[n, 3], pieces[n, 4], pieces[n, 5] = state[1], state[2], state[3]
        n += 1
    return n


@njit(cache=True)
def _slip_work(sg, mu_n0, lv, kt, U, V, H, ta, tb, table):
    """Integral of f ds over a slipping piece, f = sg (mu_n0 + lv v), s = u - f / kt:
    integral of f du (the v u' term through the basis table of the piece) - [f^2] / (2 kt)."""
    ua, ub = trig_both(U, H, ta)[0], trig_both(U, H, tb)[0]
    va, vb = trig_both(V, H, ta)[0], trig_both(V, H, tb)[0]
    v_du = 0.0
    for j in range(2 * H + 1):
        for h in range(1, H + 1):
            # u' = sum_h h (-a_h sin + b_h cos)
            v_du += V[j] * h * (U[2 * h] * table[j, 2 * h - 1] - U[2 * h - 1] * table[j, 2 * h])
    fa, fb = sg * (mu_n0 + lv * va), sg * (mu_n0 + lv * vb)
    return sg * (mu_n0 * (ub - ua) + lv * v_du) - (fb * fb - fa * fa) / (2.0 * kt)


@njit(cache=True)
def _stuck_slip_terms(cp, U, V, H, t_set, sigma, table, jac_u, jac_v):
    """The Jacobian of a stuck piece's force -kt s through s (set at t_set): jac -= kt ds/dX
    (x) the piece's integral of each basis function."""
    kt, lv = cp[C_KD], cp[C_LIMIT_V]
    n = 2 * H + 1
    if sigma == SET_BY_CLOSING:
        du, dv = trig_both(U, H, t_set)[1], trig_both(V, H, t_set)[1]
        ds_dv = -du / dv
    else:
        ds_dv = -sigma * lv / kt
    for j in range(n):
        phi = basis_at(j, t_set)
        for k in range(n):
            jac_u[k, j] -= kt * phi * table[0, k]
            jac_v[k, j] -= kt * ds_dv * phi * table[0, k]


@njit(cache=True)
def contact2d_force(cp, cp_n, U, V, H, s0, coef, jac_u, jac_v, pieces, table):
    """Fourier coefficients of a 2D contact's tangential force along its tangential motion U and
    normal motion V (the normal row cp_n gives the separation level), as aft.contact_force's,
    with jac_u = d coef / d U and jac_v = d coef / d V. Returns (friction work per cycle,
    integral of f ds; stuck share of the period; whether it ever left STICK; the slip at the
    start, to seed the next call)."""
    kt, mu_n0, lv = cp[C_KD], cp[C_MU_N0], cp[C_LIMIT_V]
    P = np.empty((3, U.shape[0]))
    n_pieces = walk(cp, cp_n[C_GAP], U, V, H, s0, pieces, P)
    coef[:] = 0.0
    jac_u[:, :] = 0.0
    jac_v[:, :] = 0.0
    work, t_stick, slipped = 0.0, 0.0, False
    for q in range(n_pieces):
        ta, tb, mode = pieces[q, 0], pieces[q, 1], int(pieces[q, 2])
        if tb <= ta:
            continue
        if mode == OPEN:
            slipped = True
            continue
        _basis_integrals(H, ta, tb, table)
        if mode == STICK:
            t_stick += tb - ta
            project(H, -kt * pieces[q, 3], kt, U, table, coef, jac_u)
            if not math.isnan(pieces[q, 4]):
                _stuck_slip_terms(cp, U, V, H, pieces[q, 4], pieces[q, 5], table, jac_u, jac_v)
        else:
            sg = 1.0 if mode == SLIP_POS else -1.0
            slipped = True
            project(H, sg * mu_n0, sg * lv, V, table, coef, jac_v)
            work += _slip_work(sg, mu_n0, lv, kt, U, V, H, ta, tb, table)
    _normalise(coef, jac_u)
    normalise_rows(jac_v)
    s_start = pieces[0, 3] if n_pieces > 0 else s0
    return work, t_stick / (2.0 * math.pi), slipped, s_start
