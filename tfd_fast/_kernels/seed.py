"""The first guess of a steady state by time integration: from rest, the one-term harmonic
balance with each contact replaced by its describing function (rest_seed); along a sweep, the
balance where it follows the previous orbit's branch (branch_seed), or the linear orbit
(linear_orbit). shooting.steady_state then solves the period map from it."""

import math

import numpy as np
from numba import njit

from .dense import solve_small
from .joint import (
    C_GAP,
    C_KD,
    C_LAW,
    C_MU_GAMMA,
    C_MU_N0,
    C_OFFSET,
    GAP_APART,
    LAW_GAP_TWO_SIDED,
    OPEN,
    SLIP_NEG,
    SLIP_POS,
    STICK,
    gap_mode,
    is_gap,
    rest_modes,
)
from .shooting import OK
from .stepper import (
    sizes,
)

# the seed from rest (rest_seed): at most this many fixed-point iterations of the describing
# functions, each moving the stiffnesses this share of the way, until no contact amplitude moves
# by more than DF_TOL of itself
DF_ITERATIONS = 30
DF_RELAX = 0.5
DF_TOL = 1e-3
# along a sweep, a slipping point's seed is the balance where it follows the previous orbit's
# branch (branch_seed): at the previous omega within this share of its first harmonic (the
# one-term balance is within 1e-3 to 2e-2 of it on the paper's grids, another branch tens of
# percent away), moving by less than this share to the next omega (the lightly damped Fig. 4
# resonance moves by up to 1.5 between its grid points)
BRANCH_TOL = 0.05
BRANCH_JUMP = 2.0


@njit(cache=True)
def rest_seed(ks, omega, z):
    """(joint states, may close) of the first guess from rest, its state (at phase 0) into z:
    the one-term balance (describing_balance), each contact's state and slip at phase 0 read
    off its loop (loop_state). It may close where it is linear (every contact closed at rest
    sticks and every open one stays open: the seed is the orbit itself); not where the linear
    system is singular (undamped resonance: z stays at rest).

    A seed on the stuck resonance of a damper that slips would be far from the orbit (and can
    settle on a stuck orbit with a drifted offset); the describing function starts Newton near
    the stick-slip orbit."""
    n = ks.MinvK.shape[0]
    z[:] = 0.0
    modes = rest_modes(ks.cp)
    X, x0 = np.zeros(2 * n), np.zeros(n)
    P = np.zeros((4, 5))
    if not describing_balance(ks, omega, X, x0, P):
        return modes, False
    return modes, balance_state(ks, omega, X, x0, z, modes, P)


@njit(cache=True, _nrt=False)
def linear_orbit(ks, status, amp, e_frictions, z, modes, tol):
    """A converged orbit (status code, response amplitude, friction work per contact, state z
    at phase 0 in ``modes``) that is one rest_seed gives where it is linear: every contact in
    its state at rest, none slipped (no friction work: a slip of any length does some), and
    every stuck one without an offset (its slip within tol of the response amplitude of 0,
    the seed's; a stuck orbit's offset is history). Continuation from such an orbit reaches
    the seed's orbit wherever that is linear too."""
    if status != OK:
        return False
    W, cp = ks.W, ks.cp
    n = W.shape[1]
    for j in range(modes.shape[0]):
        if is_gap(cp[j]):
            return False  # its state at phase 0 does not say whether it pressed or let go
        closed = cp[j, C_MU_N0] > 0.0
        if modes[j] != (STICK if closed else OPEN) or e_frictions[j] != 0.0:
            return False
        if closed and not abs(z[2 * n + j]) <= tol * amp:
            return False
    return True


@njit(cache=True, _nrt=False)
def slipping_orbit(ks, status, e_frictions):
    """A converged orbit (status code, friction work per contact) in which every contact that
    is closed at rest slipped: a slipping loop forgets where it started, so the orbit carries
    no offset of history."""
    if status != OK:
        return False
    cp = ks.cp
    for j in range(e_frictions.shape[0]):
        if cp[j, C_MU_N0] > 0.0 and not e_frictions[j] > 0.0:
            return False
    return True


@njit(cache=True)
def describing_balance(ks, omega, X, x0, P):
    """X (Re, Im of every DOF's first harmonic) and x0 (their means) of the one-term harmonic
    balance with each contact that is closed at rest replaced by its describing function
    (jenkins_df: stuck, the spring kd; slipping, the stiffness and damping of its hysteresis
    loop at its amplitude and mean, mu_gamma included, and the loop's mean force), the mean
    from the static balance of those mean forces (mean_response); a few relaxed fixed-point
    iterations from every contact stuck. False if the linear system is singular."""
    W, cp = ks.W, ks.cp
    n, k, nd, D = sizes(ks)
    # per contact: first-harmonic stiffness, the stiffness and force of the mean, amplitude, mean
    df = np.zeros((6, k))
    k_re, k_im, k_mean, f_mean, amp, u0 = df[0], df[1], df[2], df[3], df[4], df[5]
    for j in range(k):
        if is_gap(cp[j]):
            k_re[j], k_im[j], k_mean[j], f_mean[j] = gap_df(cp[j], 0.0, 0.0)
        elif cp[j, C_MU_N0] > 0.0:
            k_re[j] = k_mean[j] = cp[j, C_KD]
    # a structure that is free without its contacts (a tuner without kd1) has no mean in the
    # seed: the drift check measures the walk along its rigid-body directions from the seed
    anchored = mean_response(ks, np.zeros(k), np.zeros(k), x0)
    x0[:] = 0.0
    for it in range(DF_ITERATIONS):
        if not linear_response(ks, omega, k_re, k_im, X):
            return False
        if not (anchored and mean_response(ks, k_mean, f_mean, x0)):
            x0[:] = 0.0
        moved = 0.0
        same = True  # no describing function changed: the next solve would repeat this one
        # relaxed: near a resonance the plain iteration overshoots back and forth
        w = 1.0 if it == 0 else DF_RELAX
        for j in range(k):
            if not may_close(cp[j]):
                continue
            u_re, u_im = contact_phasor(W, X, n, j)
            a = math.hypot(u_re, u_im)
            mean = contact_mean(W, x0, j)
            moved = max(moved, (abs(a - amp[j]) + abs(mean - u0[j])) / max(a, 1e-300))
            amp[j], u0[j] = a, mean
            kr, ki, km, fm = gap_df(cp[j], a, mean) if is_gap(cp[j]) else jenkins_df(cp[j], a, mean, P)
            same = same and kr == k_re[j] and ki == k_im[j] and km == k_mean[j] and fm == f_mean[j]
            k_re[j] = (1.0 - w) * k_re[j] + w * kr
            k_im[j] = (1.0 - w) * k_im[j] + w * ki
            k_mean[j] = (1.0 - w) * k_mean[j] + w * km
            f_mean[j] = (1.0 - w) * f_mean[j] + w * fm
        if moved <= DF_TOL or same:
            break
    return True


@njit(cache=True, _nrt=False)
def balance_state(ks, omega, X, x0, z, modes, P):
    """z (at phase 0) and ``modes`` of the balance (X, x0): q(t) = x0 + Re(X e^{i omega t}),
    the state and slip of each contact that may close off its loop (loop_state). Returns
    whether it is linear: every contact closed at rest sticks (from rest, never slipping) and
    every open one stays open (sticks)."""
    W, cp = ks.W, ks.cp
    n, k, nd, D = sizes(ks)
    for c in range(D):
        z[c] = 0.0
    for i in range(n):
        z[i] = x0[i] + X[i]
        z[n + i] = -omega * X[n + i]
    linear = True
    for j in range(k):
        if may_close(cp[j]):
            u_re, u_im = contact_phasor(W, X, n, j)
            mean = contact_mean(W, x0, j)
            modes[j], z[2 * n + j] = loop_state(u_re, u_im, mean, cp[j], P)
            linear = linear and sticks(cp[j], math.hypot(u_re, u_im), mean)
    return linear


@njit(cache=True)
def branch_seed(ks, resp, omega_prev, amp_h1, phase, omega, z, modes):
    """The balance at omega as the seed (z, modes) of a point continued from a slipping orbit
    at omega_prev whose response's first harmonic is amp_h1 cos(omega t - phase), where it
    follows that orbit's branch and is the closer seed; returns whether it is taken: at
    omega_prev the balance is that harmonic to within BRANCH_TOL (its own error), it moves by
    more than that error from omega_prev to omega (the orbit moves about as far: the previous
    orbit would be the farther seed) and by less than BRANCH_JUMP (no fold of its own
    between), and every closed contact slips in it at omega (a stuck contact's offset would be
    history, which the balance does not know)."""
    W, cp = ks.W, ks.cp
    n, k, nd, D = sizes(ks)
    X, x0 = np.zeros(2 * n), np.zeros(n)
    P = np.zeros((4, 5))
    if not describing_balance(ks, omega_prev, X, x0, P):
        return False
    # x ~ a1 cos + b1 sin = Re((a1 - i b1) e^{i omega t})
    re_prev, im_prev = X[resp], X[n + resp]
    off = math.hypot(re_prev - amp_h1 * math.cos(phase), im_prev + amp_h1 * math.sin(phase))
    if not off <= BRANCH_TOL * amp_h1:
        return False
    if not describing_balance(ks, omega, X, x0, P):
        return False
    moves = math.hypot(X[resp] - re_prev, X[n + resp] - im_prev) / math.hypot(re_prev, im_prev)
    if not off / amp_h1 < moves <= BRANCH_JUMP:
        return False
    for j in range(k):
        if cp[j, C_MU_N0] > 0.0:
            u_re, u_im = contact_phasor(W, X, n, j)
            kd, mu, g = loop_limit(cp[j], contact_mean(W, x0, j))
            if not (mu > 0.0 and kd * math.hypot(u_re, u_im) > mu):
                return False
    balance_state(ks, omega, X, x0, z, modes, P)
    return True


@njit(cache=True, _nrt=False)
def contact_phasor(W, X, n, j):
    """(Re, Im) of the contact's complex displacement U = w_j . X (X: Re, Im of the DOFs)."""
    u_re, u_im = 0.0, 0.0
    for c in range(n):
        u_re += W[j, c] * X[c]
        u_im += W[j, c] * X[n + c]
    return u_re, u_im


@njit(cache=True, _nrt=False, inline="always")
def contact_mean(W, x0, j):
    """The contact's mean displacement w_j . x0."""
    u0 = 0.0
    for c in range(x0.shape[0]):
        u0 += W[j, c] * x0[c]
    return u0


@njit(cache=True, _nrt=False, inline="always")
def loop_limit(cp, u0):
    """(kd, mu, g) of a Jenkins joint cp about its mean displacement u0: its slip limit there,
    mu = mu_n0 + g u0, and its slope g = mu_gamma kd (the limit is mu + g (u - u0))."""
    g = cp[C_MU_GAMMA] * cp[C_KD]
    return cp[C_KD], cp[C_MU_N0] + g * u0, g


@njit(cache=True, _nrt=False, inline="always")
def may_close(cp):
    """The contact is closed at rest, or its limit grows with its displacement (mu_gamma), so
    that a large enough motion closes it; a gap always may."""
    return is_gap(cp) or cp[C_MU_N0] > 0.0 or cp[C_MU_GAMMA] != 0.0


@njit(cache=True, _nrt=False, inline="always")
def sticks(cp, a, u0):
    """A Jenkins joint driven at amplitude a about u0 from rest (slip 0) keeps its state: closed
    at rest, its force kd (u - u0) stays within the limit at both ends of the motion; open at
    rest, its limit stays below 0 over the motion. A gap keeps its state where neither stop's
    level lies inside the motion."""
    if is_gap(cp):
        return gap_mode(GAP_APART, cp, u0 + a) == gap_mode(GAP_APART, cp, u0 - a)
    kd, mu, g = loop_limit(cp, u0)
    if cp[C_MU_N0] <= 0.0:
        return mu + abs(g) * a <= 0.0
    return kd * a <= mu - abs(g) * a


@njit(cache=True, _nrt=False)
def loop_pieces(kd, mu, g, a, P):
    """The shaken-down hysteresis loop of a Jenkins joint (spring kd, slip limit mu + g u with
    g >= 0 and mu + g a > 0: closed at the top) under u = a cos(theta), theta from u's maximum,
    as pieces of its joint force alpha + beta cos(theta): rows (theta_a, theta_b, state,
    alpha, beta) of P in order over [0, 2 pi); returns their count, 0 if it never slips
    (kd a <= mu: after at most one slip it sticks for good). From the top it sticks (the force
    falls from the limit it slipped at) until the force meets minus the limit, slips down to the
    bottom (or until the limit vanishes, then is open until the limit comes back, and slips up
    from there), sticks again and slips up to the top. The force is continuous at every change
    (kd >= g: a stuck force stays below the limit it left)."""
    if not kd * a > mu:
        return 0
    two_pi = 2.0 * math.pi
    ga = g * a
    t1 = math.acos(((kd - g) * a - 2.0 * mu) / ((kd + g) * a))
    P[0, 0], P[0, 1], P[0, 2], P[0, 3], P[0, 4] = 0.0, t1, STICK, mu + ga - kd * a, kd * a
    if mu > ga:  # closed at the bottom
        t2 = two_pi - math.acos((2.0 * mu - (kd + g) * a) / ((kd - g) * a))
        P[1, 0], P[1, 1], P[1, 2], P[1, 3], P[1, 4] = t1, math.pi, SLIP_NEG, -mu, -ga
        P[2, 0], P[2, 1], P[2, 2], P[2, 3], P[2, 4] = math.pi, t2, STICK, kd * a - mu + ga, kd * a
        P[3, 0], P[3, 1], P[3, 2], P[3, 3], P[3, 4] = t2, two_pi, SLIP_POS, mu, ga
    else:  # open where the limit mu + g u is not positive
        t_open = math.acos(-mu / ga)
        P[1, 0], P[1, 1], P[1, 2], P[1, 3], P[1, 4] = t1, t_open, SLIP_NEG, -mu, -ga
        P[2, 0], P[2, 1], P[2, 2], P[2, 3], P[2, 4] = t_open, two_pi - t_open, OPEN, 0.0, 0.0
        P[3, 0], P[3, 1], P[3, 2], P[3, 3], P[3, 4] = two_pi - t_open, two_pi, SLIP_POS, mu, ga
    return 4


@njit(cache=True, _nrt=False)
def jenkins_df(cp, a, u0, P):
    """(k_re, k_im, k_mean, f_mean): the describing function of the Jenkins joint cp driven at
    u = u0 + a cos(theta): the complex stiffness of its force's first harmonic, and its mean
    force as k_mean u0 + f_mean. Stuck: the spring kd (k_mean kd, f_mean 0); open all the
    motion: 0;
    slipping: the exact integrals of the pieces of its loop (loop_pieces; P its scratch), the
    mean as f_mean. A negative g is the mirror image (u -> -u) of a positive one: the same
    first harmonic, the mean reversed."""
    kd, mu, g = loop_limit(cp, u0)
    if mu + abs(g) * a <= 0.0:
        return 0.0, 0.0, 0.0, 0.0  # open all the motion
    m = loop_pieces(kd, mu, abs(g), a, P)
    if m == 0:
        return kd, 0.0, kd, 0.0
    f_0, f_cos, f_sin = 0.0, 0.0, 0.0
    for p in range(m):
        ta, tb, alpha, beta = P[p, 0], P[p, 1], P[p, 3], P[p, 4]
        sa, sb, ca, cb = math.sin(ta), math.sin(tb), math.cos(ta), math.cos(tb)
        f_0 += alpha * (tb - ta) + beta * (sb - sa)
        f_cos += alpha * (sb - sa) + 0.5 * beta * (tb - ta + sb * cb - sa * ca)
        f_sin += alpha * (ca - cb) + 0.5 * beta * (sb * sb - sa * sa)
    f_mean = f_0 / (2.0 * math.pi)
    return f_cos / (math.pi * a), -f_sin / (math.pi * a), 0.0, f_mean if g >= 0.0 else -f_mean


@njit(cache=True, _nrt=False, inline="always")
def _stop_df(k, d, a):
    """(k_re, mean, k_mean) of a stop k max(0, u - gap) under u - gap = d + a cos(theta): the
    first-harmonic stiffness, the mean force and its slope d mean / d u0, in closed form (pressed
    on |theta| < theta_c, cos(theta_c) = -d / a)."""
    c = -d / a if a > 0.0 else (-math.inf if d > 0.0 else math.inf)
    if c >= 1.0:
        return 0.0, 0.0, 0.0
    if c <= -1.0:
        return k, k * d, k
    tc = math.acos(c)
    sc = math.sqrt(1.0 - c * c)
    mean = k * (d * tc + a * sc) / math.pi
    k_re = k * (2.0 * d * sc + a * (tc + sc * c)) / (math.pi * a)
    return k_re, mean, k * tc / math.pi


@njit(cache=True, _nrt=False)
def gap_df(cp, a, u0):
    """(k_re, k_im, k_mean, f_mean): the describing function of the gap cp under
    u = u0 + a cos(theta), the mean force as k_mean u0 + f_mean: each stop by _stop_df, the stop
    at -gap the mirror image (u -> -u) of the one at +gap. No hysteresis: k_im = 0."""
    k, g = cp[C_KD], cp[C_GAP]
    k_re, mean, k_mean = _stop_df(k, u0 - g, a)
    if cp[C_LAW] == LAW_GAP_TWO_SIDED:
        kr_n, mean_n, km_n = _stop_df(k, -u0 - g, a)
        k_re, mean, k_mean = k_re + kr_n, mean - mean_n, k_mean + km_n
    return k_re, 0.0, k_mean, mean - k_mean * u0 + cp[C_OFFSET]


@njit(cache=True, _nrt=False)
def loop_state(u_re, u_im, u0, cp, P):
    """(joint state, slip) at phase 0 on the loop (loop_pieces) of the contact's motion
    u = u0 + |U| cos(omega t + phi), U = u_re + i u_im: theta = phi from u's maximum. A stuck
    piece holds the slip that makes its force kd (u - s) (that of a slipping or open one is
    set by consistent()). A gap's state is that of u at phase 0 (its s is held: 0)."""
    if is_gap(cp):
        return gap_mode(GAP_APART, cp, u0 + u_re), 0.0
    kd, mu, g = loop_limit(cp, u0)
    a = math.hypot(u_re, u_im)
    if mu + abs(g) * a <= 0.0:
        return OPEN, 0.0
    m = loop_pieces(kd, mu, abs(g), a, P)
    if m == 0:
        return STICK, 0.0
    theta = math.atan2(u_im, u_re)
    if g < 0.0:
        theta += math.pi  # the mirror image: u -> -u is theta -> theta + pi
    theta %= 2.0 * math.pi
    p = 0
    while p < m - 1 and theta >= P[p, 1]:
        p += 1
    mode = int(P[p, 2])
    if mode != STICK:
        if g < 0.0 and mode != OPEN:
            mode = SLIP_NEG if mode == SLIP_POS else SLIP_POS
        return mode, 0.0
    # alpha + beta cos(theta) = kd (a cos(theta) - s') for the slip s' about u0
    s_rel = -P[p, 3] / kd
    return STICK, u0 + (-s_rel if g < 0.0 else s_rel)


@njit(cache=True)
def mean_response(ks, k_mean, f_mean, x0):
    """x0, the static displacement under the contacts' mean forces k_mean_j u0_j + f_mean_j:
    (M^-1 K + sum_j M^-1 w_j k_mean_j w_j^T) x0 = -sum_j M^-1 w_j f_mean_j. False if
    singular (a free body)."""
    MinvK, MinvWT, W = ks.MinvK, ks.MinvWT, ks.W
    n, k = MinvK.shape[0], W.shape[0]
    A = np.zeros((n, n))
    for r in range(n):
        x0[r] = 0.0
        for c in range(n):
            acc = MinvK[r, c]
            for j in range(k):
                acc += MinvWT[r, j] * k_mean[j] * W[j, c]
            A[r, c] = acc
        for j in range(k):
            x0[r] -= MinvWT[r, j] * f_mean[j]
    return solve_small(A, x0)


@njit(cache=True)
def linear_response(ks, omega, k_re, k_im, X):
    """X = (Re, Im) of the complex amplitude of the linear system with a complex spring
    k_re + i k_im per contact (0 for an open one): (M^-1 K' - omega^2 I + i (omega M^-1 C +
    M^-1 K'')) X = M^-1 (f_re + i f_im), K' and K'' the springs summed over the contacts, as a
    real 2n system. False if singular (undamped resonance)."""
    MinvK, MinvC, MinvWT, mfre, mfim, W = ks.MinvK, ks.MinvC, ks.MinvWT, ks.mfre, ks.mfim, ks.W
    n, k, nd, D = sizes(ks)
    A = np.zeros((2 * n, 2 * n))
    for r in range(n):
        for c in range(n):
            kst = MinvK[r, c]
            kim = omega * MinvC[r, c]
            for j in range(k):
                kst += MinvWT[r, j] * k_re[j] * W[j, c]
                kim += MinvWT[r, j] * k_im[j] * W[j, c]
            A[r, c] = kst
            A[n + r, n + c] = kst
            A[r, n + c] = -kim
            A[n + r, c] = kim
        A[r, r] -= omega * omega
        A[n + r, n + r] -= omega * omega
        X[r] = mfre[r]
        X[n + r] = mfim[r]
    return solve_small(A, X)
