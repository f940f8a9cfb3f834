"""Harmonic balance: the joint force of an assumed periodic motion, exactly.

The joint displacement of the assumed motion is a trigonometric polynomial in theta = omega t,
u(theta) = U[0] + sum_h U[2h-1] cos(h theta) + U[2h] sin(h theta). Along it the joint law of
DESIGN section 2 is walked from a converged hysteresis loop: every transition is a level
crossing of u (the friction limit reached, the contact opening or closing) or a turning point of
u (the slip ends), located by root-finding on the polynomial. Between transitions the joint force
is alpha + beta u(theta) (stick: kd (u - s); slip: +-(mu_n0 + mu_gamma kd u); open: 0), so its
Fourier coefficients are sums of closed-form integrals over the pieces: no sampling error, no
first-order kinks. The same pieces give the exact Jacobian d(coefficients)/dU (the moving
transition points contribute nothing because the force is continuous there) and the friction
work per cycle, integral of fn ds, in closed form.
"""

import math

import numpy as np
from numba import njit

from .dense import safeguarded_newton
from .joint import (
    C_GAP,
    C_KD,
    C_LAW,
    C_MU_GAMMA,
    C_MU_N0,
    C_OFFSET,
    LAW_GAP_TWO_SIDED,
    OPEN,
    SLIP_NEG,
    SLIP_POS,
    STICK,
    is_gap,
)

SAMPLES_PER_HARMONIC = 32
MAX_PIECES = 512
# the most joint-state switches the walk follows within one sample interval of the period (each
# a root of a trig polynomial); the loop's bound, after which the walk goes to the next sample
MAX_EVENTS_PER_SAMPLE = 16
# a stick whose trial force passes the friction limit by less than this share of the joint's
# force scale (|mu_n0| + kd (|u| + |s|)) only grazes it: it does not slip. A loop whose slip was
# set at its last turning point touches the limit there exactly, so whether it slips again is
# rounding's call, and the slip it would set, a history for every later point of a sweep,
# differs between the same problem in other units; a graze this close changes the force by
# about this share, far below any tol
GRAZE_RTOL = 1e-12
# a root of the walk's polynomials is located to this share of theta's size (a few ulps)
ROOT_RTOL = 1e-15


@njit(cache=True)
def trig(U, H, theta, deriv):
    """u(theta) (deriv = 0) or du/dtheta (deriv = 1) of the coefficient vector U."""
    u, du = trig_both(U, H, theta)
    return u if deriv == 0 else du


@njit(cache=True)
def trig_both(U, H, theta):
    """(u(theta), du/dtheta) of the coefficient vector U, in one pass (one pair of libm calls;
    the harmonics by the angle-addition recurrence)."""
    u, du = U[0], 0.0
    c1, s1 = math.cos(theta), math.sin(theta)
    c, s = c1, s1
    for h in range(1, H + 1):
        u += U[2 * h - 1] * c + U[2 * h] * s
        du += h * (-U[2 * h - 1] * s + U[2 * h] * c)
        c, s = c * c1 - s * s1, s * c1 + c * s1
    return u, du


@njit(cache=True)
def _root(U, H, kind, level, ta, tb, ga):
    """Root in (ta, tb] of g = u - level (kind 0) or u' (kind 1), g(ta) = ga, g(tb) of the
    other sign: bisection safeguarded Newton."""
    lo, hi = ta, tb
    sign_lo = 1.0 if ga > 0.0 else -1.0
    t = 0.5 * (lo + hi)
    for _ in range(100):
        g = trig(U, H, t, kind) - (level if kind == 0 else 0.0)
        dg = trig(U, H, t, 1) if kind == 0 else _second(U, H, t)
        if g * sign_lo > 0.0:
            lo = t
        else:
            hi = t
        if abs(g) <= ROOT_RTOL * (1.0 + abs(t)) * abs(dg):
            # Newton's step is below t's resolution: t is the root. (Stepping anyway lands on
            # the bracket's end t, outside the open bracket, and the safeguard's midpoint then
            # bisects back for ~40 iterations: most of a walk's cost before.)
            return t
        new = safeguarded_newton(t, g, dg, lo, hi)
        if abs(new - t) <= ROOT_RTOL * (1.0 + abs(t)) or hi - lo <= ROOT_RTOL * (1.0 + abs(t)):
            return new
        t = new
    return t


@njit(cache=True)
def _second(U, H, theta):
    acc = 0.0
    for h in range(1, H + 1):
        acc -= h * h * (U[2 * h - 1] * math.cos(h * theta) + U[2 * h] * math.sin(h * theta))
    return acc


@njit(cache=True)
def _limit(cp, u):
    return cp[C_MU_N0] + cp[C_MU_GAMMA] * cp[C_KD] * u


@njit(cache=True)
def _open_level(cp):
    """u where the friction limit crosses zero (only meaningful for mu_gamma != 0)."""
    mg = cp[C_MU_GAMMA]
    return -cp[C_MU_N0] / (mg * cp[C_KD]) if mg != 0.0 else 0.0


@njit(cache=True)
def _leaves(cp, mode, s, u, du):
    """The leave condition of ``mode`` that holds at (u, u'), as (kind, level, next state):
    kind 0 a level crossing of u, 1 a turning point; kind -1 when the joint stays."""
    kd, mu_n0, mg = cp[C_KD], cp[C_MU_N0], cp[C_MU_GAMMA]
    if mode == STICK:
        # the trial force beyond the limit (positive: past it), against rounding in the joint's
        # force scale (computed only past the limit, the rare case)
        past_pos = (1.0 - mg) * kd * u - kd * s - mu_n0
        past_neg = kd * s - mu_n0 - (1.0 + mg) * kd * u
        if past_pos > 0.0 or past_neg > 0.0:
            graze = GRAZE_RTOL * (abs(mu_n0) + kd * (abs(u) + abs(s)))
            if past_pos > graze:
                return 0, (mu_n0 + kd * s) / ((1.0 - mg) * kd), SLIP_POS
            if past_neg > graze:
                return 0, (kd * s - mu_n0) / ((1.0 + mg) * kd), SLIP_NEG
        return -1, 0.0, -1
    if mode == SLIP_POS or mode == SLIP_NEG:
        if _limit(cp, u) <= 0.0:
            return 0, _open_level(cp), OPEN
        if (mode == SLIP_POS and du < 0.0) or (mode == SLIP_NEG and du > 0.0):
            return 1, 0.0, STICK
        return -1, 0.0, -1
    if _limit(cp, u) > 0.0:
        return 0, _open_level(cp), SLIP_POS if du > 0.0 else SLIP_NEG
    return -1, 0.0, -1


@njit(cache=True)
def _may_leave(cp, mode, s, u_lo, u_hi):
    """Whether a stick or an open joint could leave its state for some u in [u_lo, u_hi] (its
    leave conditions are levels of u); a slipping one leaves at a turning point, found as such."""
    if mode != STICK and mode != OPEN:
        return False
    return _leaves(cp, mode, s, u_lo, 0.0)[0] >= 0 or _leaves(cp, mode, s, u_hi, 0.0)[0] >= 0


@njit(cache=True)
def _walk_part(cp, U, H, pieces, n, second, mode, s, t_set, sigma_set, t_start, ta, tb, u_b, du_b):
    """The joint law along (ta, tb], a part of the walk on which u is monotonic: every switch
    whose condition holds at tb, located and applied in turn; the pieces that end in the second
    period go to ``pieces``; u_b, du_b are u and u' at tb. Returns the walk's new (n, mode, s,
    t_set, sigma_set, t_start, ta)."""
    for _ in range(MAX_EVENTS_PER_SAMPLE):
        kind, level, nxt = _leaves(cp, mode, s, u_b, du_b)
        if kind < 0:
            break
        off = level if kind == 0 else 0.0
        ga = trig(U, H, ta, kind) - off
        gb = (u_b if kind == 0 else du_b) - off
        te = _root(U, H, kind, level, ta, tb, ga) if ga * gb < 0.0 else ta
        if te > second and n < pieces.shape[0]:
            pieces[n, 0], pieces[n, 1], pieces[n, 2] = max(t_start, second), te, mode
            pieces[n, 3], pieces[n, 4], pieces[n, 5] = s, t_set, sigma_set
            n += 1
        # switch at te with the joint force continuous
        ue = trig(U, H, te, 0)
        if nxt == STICK:
            sigma_set = 1.0 if mode == SLIP_POS else -1.0
            s = ue - sigma_set * _limit(cp, ue) / cp[C_KD]
            t_set = te
        elif nxt == OPEN:
            s = ue
        mode = nxt
        t_start = te
        ta = te
    return n, mode, s, t_set, sigma_set, t_start, tb


@njit(cache=True)
def walk(cp, U, H, s0, pieces):
    """The joint law of the contact ``cp`` (kd, mu_n0, mu_gamma) along u(theta) over two
    periods from the largest sample of u.

    The second period's pieces go to ``pieces`` rows (theta_a, theta_b, state, s, theta_set,
    sigma_set): theta_set is the turning point where the slip s of a STICK piece was set by a
    slip in direction sigma_set (NaN when s is still the seed s0: the loop never slipped).
    Returns the number of pieces. The walk starts in STICK with slip s0 (OPEN if the limit is
    not positive there); one period is enough for any loop that slips to forget the start.
    """
    N = SAMPLES_PER_HARMONIC * max(H, 2)
    two_pi = 2.0 * math.pi
    # u and u' on the sample grid, once: the walk's 2N samples from t0 (a grid point) are the
    # grid's, taken around the period (three evaluations of the polynomial a sample before)
    grid_u, grid_du = np.empty(N), np.empty(N)
    i0 = 0
    for i in range(N):
        grid_u[i], grid_du[i] = trig_both(U, H, two_pi * i / N)
        if grid_u[i] > grid_u[i0]:
            i0 = i
    t0 = two_pi * i0 / N
    umax = grid_u[i0]
    s = s0
    mode = STICK if _limit(cp, umax) > 0.0 else OPEN
    if mode == OPEN:
        s = umax
    t_set, sigma_set = math.nan, 0.0
    second = t0 + two_pi
    n = 0
    t_start = t0
    ta = t0
    ua, da = umax, grid_du[i0]
    reach = _turning_reach(U, H, N)
    for i in range(1, 2 * N + 1):
        t_sample = t0 + two_pi * i / N
        ub, db = grid_u[(i0 + i) % N], grid_du[(i0 + i) % N]
        # a turning point of u inside the sample interval ends a first part: u is monotonic on
        # each part, so a level crossed and crossed back within the interval (a slip shorter
        # than a sample) shows at the part's end; checked at the sample ends alone it is
        # missed, and the force jumps where the slip first spans a sample end. Only where a
        # level within reach of the ends' values could be crossed (a stick or an opening)
        t_turn = t_sample
        if da * db < 0.0 and _may_leave(cp, mode, s, min(ua, ub) - reach, max(ua, ub) + reach):
            t_turn = _root(U, H, 1, 0.0, ta, t_sample, da)
        ua, da = ub, db
        for part in range(2):
            if part == 0 and t_turn == t_sample:
                continue
            if part == 0:
                tb, u_b, du_b = t_turn, trig(U, H, t_turn, 0), trig(U, H, t_turn, 1)
            else:
                tb, u_b, du_b = t_sample, ub, db
            if _leaves(cp, mode, s, u_b, du_b)[0] < 0:  # the joint stays: most parts
                ta = tb
                continue
            n, mode, s, t_set, sigma_set, t_start, ta = _walk_part(
                cp, U, H, pieces, n, second, mode, s, t_set, sigma_set, t_start, ta, tb, u_b, du_b
            )
    if n < pieces.shape[0]:
        pieces[n, 0], pieces[n, 1], pieces[n, 2] = max(t_start, second), t0 + 2.0 * two_pi, mode
        pieces[n, 3], pieces[n, 4], pieces[n, 5] = s, t_set, sigma_set
        n += 1
    return n


@njit(cache=True)
def basis_at(j, t):
    """The basis function j (1, cos 1, sin 1, ..., cos H, sin H) at t."""
    if j == 0:
        return 1.0
    h = (j + 1) // 2
    return math.cos(h * t) if j % 2 == 1 else math.sin(h * t)


@njit(cache=True)
def _basis_integrals(H, ta, tb, out):
    """out[j, k] = integral over [ta, tb] of phi_j * phi_k for the basis (1, cos 1, sin 1, ...,
    cos H, sin H): a (2H+1)^2 table, from cos and sin of n ta, n tb (n <= 2H) by recurrence."""
    n = 2 * H + 1
    C = np.empty((2, n))
    S = np.empty((2, n))
    for e, t in enumerate((ta, tb)):
        c1, s1 = math.cos(t), math.sin(t)
        C[e, 0], S[e, 0] = 1.0, 0.0
        for w in range(1, n):
            C[e, w] = C[e, w - 1] * c1 - S[e, w - 1] * s1
            S[e, w] = S[e, w - 1] * c1 + C[e, w - 1] * s1
    for j in range(n):
        for k in range(j, n):
            out[j, k] = out[k, j] = _pair(j, k, ta, tb, C, S)


@njit(cache=True)
def _prim(kind, w, e, t, C, S):
    """Primitive of cos(w t) (kind 0) or sin(w t) (kind 1) at the end e (0: ta, 1: tb) of the
    piece, t its value; w may be 0 or negative (C, S hold cos and sin of |w| t)."""
    if w == 0:
        return t if kind == 0 else 0.0
    a = abs(w)
    if kind == 0:
        return S[e, a] / a  # sin(w t)/w is even in w
    return -C[e, a] / w  # -cos(w t)/w is odd in w


@njit(cache=True)
def _pair(j, k, ta, tb, C, S):
    """integral of phi_j phi_k over [ta, tb] (phi_0 = 1, phi_{2h-1} = cos h, phi_{2h} = sin h)."""
    hj = (j + 1) // 2
    hk = (k + 1) // 2
    cj = j == 0 or j % 2 == 1  # cosine (or constant)
    ck = k == 0 or k % 2 == 1

    def span(kind, w):
        return _prim(kind, w, 1, tb, C, S) - _prim(kind, w, 0, ta, C, S)

    if cj and ck:  # cos a cos b = (cos(a-b) + cos(a+b))/2
        return 0.5 * (span(0, hj - hk) + span(0, hj + hk)) if (j or k) else tb - ta
    if (not cj) and (not ck):  # sin a sin b = (cos(a-b) - cos(a+b))/2
        return 0.5 * (span(0, hj - hk) - span(0, hj + hk))
    if not cj:  # sin a cos b = (sin(a+b) + sin(a-b))/2, a = hj
        return 0.5 * (span(1, hj + hk) + span(1, hj - hk))
    # cos a sin b = (sin(a+b) - sin(a-b))/2, b = hk
    return 0.5 * (span(1, hj + hk) - span(1, hj - hk))


@njit(cache=True)
def contact_force(cp, U, H, s0, coef, jac, pieces, table):
    """Fourier coefficients of the joint force fn of one contact cp = (kd, mu_n0, mu_gamma)
    along its joint displacement u = U (coef, the same layout as U, normalised so that
    fn ~ coef[0] + sum coef[2h-1] cos + coef[2h] sin) and their Jacobian jac = d coef / d U.

    s0: the slip to start the walk from (it matters only for a loop that never slips).
    Returns (friction work per cycle, integral of fn ds; stick share of the period; whether the
    joint ever left STICK; the slip s at the start, to seed the next call). A gap (gap_force):
    no work, its pressed share, True (it has no history), s0.
    """
    if is_gap(cp):
        return 0.0, gap_force(cp, U, H, coef, jac, pieces.reshape(pieces.size), table), True, s0
    kd, mu_n0, mg = cp[C_KD], cp[C_MU_N0], cp[C_MU_GAMMA]
    n = 2 * H + 1
    n_pieces = walk(cp, U, H, s0, pieces)
    coef[:] = 0.0
    jac[:, :] = 0.0
    work = 0.0
    t_stick = 0.0
    slipped = False
    for q in range(n_pieces):
        ta, tb, mode = pieces[q, 0], pieces[q, 1], int(pieces[q, 2])
        s, t_set, sigma = pieces[q, 3], pieces[q, 4], pieces[q, 5]
        if tb <= ta:
            continue
        if mode == OPEN:
            slipped = True
            continue
        if mode == STICK:
            alpha, beta = -kd * s, kd
            t_stick += tb - ta
        else:
            sg = 1.0 if mode == SLIP_POS else -1.0
            alpha, beta = sg * mu_n0, sg * mg * kd
            slipped = True
            ua, ub = trig(U, H, ta, 0), trig(U, H, tb, 0)
            # integral of fn ds = (1 -+ mg) integral of +-(mu_n0 + mg kd u) du
            work += (1.0 - sg * mg) * sg * (mu_n0 * (ub - ua) + 0.5 * mg * kd * (ub * ub - ua * ua))
        _add_piece(H, ta, tb, alpha, beta, U, table, coef, jac)
        if mode == STICK and not math.isnan(t_set):
            # s was set at the turning point t_set: s = u(t) -+ L(u(t))/kd, so ds/dU_j =
            # (1 -+ mg) phi_j(t_set) (u' = 0 there, so the point's own motion drops out)
            for j in range(n):
                dsdu = (1.0 - sigma * mg) * basis_at(j, t_set)
                for k in range(n):
                    jac[k, j] -= kd * dsdu * table[0, k]
    _normalise(coef, jac)
    s_start = pieces[0, 3] if n_pieces > 0 else s0
    return work, t_stick / (2.0 * math.pi), slipped, s_start


@njit(cache=True)
def _add_piece(H, ta, tb, alpha, beta, U, table, coef, jac):
    """coef += the projections of fn = alpha + beta u(theta) over [ta, tb] on the basis, jac +=
    their derivatives by U (the piece's ends move with U, but fn is continuous there: they add
    nothing)."""
    _basis_integrals(H, ta, tb, table)
    project(H, alpha, beta, U, table, coef, jac)


@njit(cache=True)
def project(H, alpha, beta, X, table, coef, jac):
    """coef += the basis projections of alpha + beta x(theta) over the piece whose basis
    integrals are ``table``, jac += beta table (d coef / d X)."""
    n = 2 * H + 1
    for k in range(n):
        acc = alpha * table[0, k]
        for j in range(n):
            acc += beta * X[j] * table[j, k]
            jac[k, j] += beta * table[j, k]
        coef[k] += acc


@njit(cache=True)
def _normalise(coef, jac):
    """The integrals over the period as Fourier coefficients: the constant by 1/(2 pi), the
    harmonics by 1/pi."""
    coef[0] *= 1.0 / (2.0 * math.pi)
    for k in range(1, coef.shape[0]):
        coef[k] *= 1.0 / math.pi
    normalise_rows(jac)


@njit(cache=True)
def normalise_rows(jac):
    """The rows of a Jacobian of the integrals over the period as those of Fourier coefficients
    (_normalise)."""
    n = jac.shape[0]
    for k in range(n):
        f = 1.0 / (2.0 * math.pi) if k == 0 else 1.0 / math.pi
        for j in range(n):
            jac[k, j] *= f


@njit(cache=True)
def _turning_reach(U, H, N):
    """How far u at a turning point inside a sample interval (N samples a period) can lie from
    the ends' values: |u''| <= curvature = sum h^2 |U_h|, so within curvature L^2 / 2."""
    curvature = 0.0
    for h in range(1, H + 1):
        curvature += h * h * math.hypot(U[2 * h - 1], U[2 * h])
    return 0.5 * curvature * (2.0 * math.pi / N) ** 2


@njit(cache=True)
def _level_crossings(U, H, levels, n_levels, times):
    """The times in [0, 2 pi) where u(theta) crosses one of the levels, into ``times`` (sorted);
    returns their count. Each sample interval is cut at a turning point of u where a level is
    within u's reach there (|u''| L^2 / 2, as in walk), so that u is monotonic on each part and a
    level crossed and crossed back inside one interval is found."""
    N = SAMPLES_PER_HARMONIC * max(H, 2)
    two_pi = 2.0 * math.pi
    reach = _turning_reach(U, H, N)
    m = 0
    ta = 0.0
    ua, da = trig_both(U, H, ta)
    for i in range(1, N + 1):
        tb = two_pi * i / N
        ub, db = trig_both(U, H, tb)
        lo, hi = min(ua, ub) - reach, max(ua, ub) + reach
        near = False
        for q in range(n_levels):
            near = near or lo <= levels[q] <= hi
        parts_t = (ta, tb, tb)
        parts_u = (ua, ub, ub)
        if near and da * db < 0.0:
            t_turn = _root(U, H, 1, 0.0, ta, tb, da)
            parts_t = (ta, t_turn, tb)
            parts_u = (ua, trig(U, H, t_turn, 0), ub)
        for p in range(2):
            pa, pb = parts_t[p], parts_t[p + 1]
            if pb <= pa:
                continue
            for q in range(n_levels):
                ga, gb = parts_u[p] - levels[q], parts_u[p + 1] - levels[q]
                # a level met exactly at a part's end counts once, from the side it is left to
                if (ga <= 0.0) != (gb <= 0.0) and m < times.shape[0]:
                    times[m] = _root(U, H, 0, levels[q], pa, pb, ga)
                    m += 1
        ta, ua, da = tb, ub, db
    times[:m].sort()
    return m


@njit(cache=True)
def gap_force(cp, U, H, coef, jac, times, table):
    """Fourier coefficients of a gap's force fn = k max(0, u - gap) (+ k min(0, u + gap)
    two-sided) along u = U, and their Jacobian, as contact_force: between the crossings of the
    stops' levels (_level_crossings, into ``times``) fn is 0 or k (u -+ gap), integrated in
    closed form. Returns the share of the period it is pressed."""
    k, g = cp[C_KD], cp[C_GAP]
    two_sided = cp[C_LAW] == LAW_GAP_TWO_SIDED
    m = _level_crossings(U, H, (g, -g), 2 if two_sided else 1, times)
    coef[:] = 0.0
    jac[:, :] = 0.0
    two_pi = 2.0 * math.pi
    pressed = 0.0
    for q in range(m + 1):
        ta = times[q - 1] if q > 0 else 0.0
        tb = times[q] if q < m else two_pi
        if tb <= ta:
            continue
        um = trig(U, H, 0.5 * (ta + tb), 0)
        if um > g:
            _add_piece(H, ta, tb, -k * g, k, U, table, coef, jac)
            pressed += tb - ta
        elif two_sided and um < -g:
            _add_piece(H, ta, tb, k * g, k, U, table, coef, jac)
            pressed += tb - ta
    _normalise(coef, jac)
    coef[0] += cp[C_OFFSET]  # a constant force (a 2D contact's normal row: -n0)
    return pressed / two_pi


@njit(cache=True)
def workspace(H):
    """Scratch for contact_force: the pieces table and the basis integral table."""
    return np.zeros((MAX_PIECES, 6)), np.zeros((2 * H + 1, 2 * H + 1))
