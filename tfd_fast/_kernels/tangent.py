"""The Jacobian of the period map from the exact propagation itself (issue 14 item 2).

Along one period the tangent matrix J = dz(t)/dz_b (z the dynamic state q, v, s; z_b the
unknowns at phase 0) is carried with the state:
- on a stretch of m whole steps in one combination of contact states, J <- Phi^m J (Phi the
  dynamic block of the cached step matrix, stepper.py), by repeated squaring;
- on a piece of a step of length tau, J <- exp(A tau) J, each column by the same Taylor series
  that carries the state (the forcing entries of a column are zero: a perturbation of the
  unknowns does not move the forcing);
- at a located transition of contact j, J <- S J with the saltation matrix
  S = DR + (f+ - DR f-) grad g^T / (grad g . f-), f- and f+ the rates of z just before and just
  after, DR the Jacobian of the reset of s_j (joint.entered_slip). For the Jenkins joint the
  second term vanishes: the joint force is continuous through every transition and so is s'
  (zero where u' turns, r u' on both sides of a stick-slip or open-slip change once the reset
  row DR is applied), so f+ = DR f- and S = DR. The event time still moves with z_b, but the
  flow is continuous across it, which is why no term of it remains.
At the start, J is the Jacobian of shooting.consistent (a slipping contact's s follows its u).
"""

import numpy as np
from numba import njit

from .dense import BLAS_FROM, copy_into, gemm_into, product_into, set_identity
from .joint import STICK, is_gap, partner, slip_rates
from .step_matrix import slip_rows

# terms of the series exp(A tau) J below this size (relative to the largest entry of J) are
# dropped; tau * rate <= stepper.RHO_MAX keeps the series short
SERIES_TOL = 1e-18
SERIES_MAX = 60


# memory allowed to the powers Phi^(2^i) kept per combination (stretch_tangent): 1.1 MiB a
# combination on the chain n = 64 with 4 contacts (8 powers of 132 x 132), 14 MiB on n = 200
# (11 powers of 401 x 401)
POWER_BYTES = 64 * 2**20
# memory allowed to the stretches' whole powers Phi^m, kept per (combination, m) from BLAS_FROM
# states (stretch_tangent): a Newton iteration near convergence meets the stretches of the one
# before, and takes one product each instead of one per bit of m (the 200-DOF chain: 5 stretches
# a period, 22 products; 24 entries of 401 x 401)
STRETCH_BYTES = 32 * 2**20


@njit(cache=True)
def tangent_workspace(nd, D, want, combinations=0, n_steps=0, dense=False):
    """(J, three nd x nd scratch matrices, then the powers table: powers[e, i] = Phi^(2^i) of the
    combination codes[e] (filled[e] of them made), stamps[e] its last use and clock[0] the
    uses, for the stretches of up to n_steps steps of at most ``combinations`` combinations, as
    many as POWER_BYTES allows; whether the model's v' rows are dense, dense_rows, for
    piece_tangent; then the stretch table from BLAS_FROM states: whole[s] = Phi^ms[s] of the
    combination scodes[s], sstamps[s] its last use, as many as STRETCH_BYTES allows); or empty
    arrays (want False: a period without a Jacobian)."""
    m = nd if want else 0
    n_powers = 1  # the bit length of n_steps, the longest stretch
    while (n_steps >> n_powers) > 0:
        n_powers += 1
    fit = POWER_BYTES // (8 * n_powers * max(nd * nd, 1))
    entries = min(combinations, fit) if want else 0
    stretches = 0
    if entries > 0 and nd >= BLAS_FROM:
        stretches = STRETCH_BYTES // (8 * nd * nd)
    return (
        np.zeros((m, m)),
        np.zeros((m, m)),
        np.zeros((m, m)),
        np.zeros((m, m)),
        # left unfilled (a power is written before it is read: filled): numba's zeros would
        # write the whole table, up to POWER_BYTES, on every point
        np.empty((entries, n_powers if entries > 0 else 0, m, m)),
        np.full(entries, -1, np.int64),
        np.zeros(entries, np.int64),
        np.zeros(entries, np.int64),
        np.zeros(1, np.int64),
        np.full(1, dense and want),
        np.empty((stretches, m, m)),
        np.full(stretches, -1, np.int64),
        np.zeros(stretches, np.int64),
        np.zeros(stretches, np.int64),
    )


@njit(cache=True, _nrt=False)
def clear_powers(tg):
    """Forget the powers table's combinations (another omega: another step)."""
    codes = tg[5]
    for e in range(codes.shape[0]):
        codes[e] = -1
        tg[6][e] = 0
        tg[7][e] = 0
    tg[8][0] = 0
    for s in range(tg[11].shape[0]):
        tg[11][s] = -1
        tg[13][s] = 0


@njit(cache=True, _nrt=False)
def power_entry(code, tg):
    """The powers table's entry of the combination ``code`` (taken over from the least recently
    used one, emptied, if it has none); -1 where there is no table or code < 0 (a matrix not
    of the table: a level's step)."""
    codes, filled, stamps, clock = tg[5], tg[6], tg[7], tg[8]
    if code < 0 or codes.shape[0] == 0:
        return -1
    clock[0] += 1
    e, found = table_entry(codes, codes, code, code, stamps, clock[0])
    if not found:
        filled[e] = 0
    return e


@njit(cache=True, _nrt=False, inline="always")
def table_entry(codes, keys, code, key, stamps, stamp):
    """(entry, found) in a table keyed by (codes, keys): the entry of (code, key), stamped; else
    the least recently used one, taken over for it (found False: its contents are to be made).
    The powers table keys by its codes alone (keys = codes), the stretch table by (code, m)."""
    oldest = 0
    for e in range(codes.shape[0]):
        if codes[e] == code and keys[e] == key:
            stamps[e] = stamp
            return e, True
        if stamps[e] < stamps[oldest]:
            oldest = e
    codes[oldest] = code
    keys[oldest] = key
    stamps[oldest] = stamp
    return oldest, False


@njit(cache=True, _nrt=False, inline="always")
def a_times(term, nxt, Av, W, cp, modes, n, nd, f, AT, dense):
    """nxt = f A term for the dynamic block of the combination ``modes`` (q' = v, v' = Av,
    s_j' = r_j w_j . v; term and nxt nd x nd), row by row so that the inner loops run along
    contiguous rows and skip the zeros of a sparse structure; where Av is ``dense``
    (dense_rows) the v' rows are one BLAS product into AT (n x nd at least)."""
    if dense:
        gemm_into(AT, Av, term, n, nd, nd)
    for i in range(n):
        for c in range(nd):
            nxt[i, c] = f * term[n + i, c]
        if dense:
            for c in range(nd):
                nxt[n + i, c] = f * AT[i, c]
            continue
        for c in range(nd):
            nxt[n + i, c] = 0.0
        for l in range(nd):
            a = Av[i, l]
            if a != 0.0:
                for c in range(nd):
                    nxt[n + i, c] += a * term[l, c]
        for c in range(nd):
            nxt[n + i, c] = f * nxt[n + i, c]
    for j in range(nd - 2 * n):
        slip_rows(nxt, term, j, modes[j], cp, W, n, f)


# the v' rows' product goes to BLAS where at least this share of Av's dynamic block is nonzero
# (and from BLAS_FROM states): BLAS runs the dense product 10-20 times faster a flop than the
# hand loop, which skips the zeros (a chain's tridiagonal rows: 1.5x slower a point through BLAS
# on n = 64 with 4 contacts; a dense reduced model of the same size 1.9x faster)
DENSE_SHARE = 1.0 / 8.0


@njit(cache=True, _nrt=False)
def dense_rows(Av, nd):
    """Whether the product with Av's dynamic block (its first nd columns) goes to BLAS: a
    property of the model, taken once per Solver (shooting.Solver_for) from one combination's
    rows (the contacts change a few entries, not the pattern)."""
    n = Av.shape[0]
    if nd < BLAS_FROM:
        return False
    nonzero = 0
    for i in range(n):
        for c in range(nd):
            if Av[i, c] != 0.0:
                nonzero += 1
    return nonzero >= DENSE_SHARE * n * nd


@njit(cache=True, _nrt=False)
def piece_tangent(tg, Av, modes, ks, tau):
    """J <- exp(A tau) J over a piece of a step in the combination ``modes`` (Av: its v' rows),
    as the series sum_m (A tau)^m J / m! of the dynamic block of A (q' = v, v' = Av,
    s_j' = r_j w_j . v), each term from the one before."""
    J, term, nxt, AT = tg[0], tg[1], tg[2], tg[3]
    W, cp = ks.W, ks.cp
    n = Av.shape[0]
    nd = J.shape[0]
    dense = tg[9][0]
    copy_into(term, J)
    size = 1e-300
    for i in range(nd):
        for c in range(nd):
            size = max(size, abs(J[i, c]))
    for m in range(1, SERIES_MAX):
        a_times(term, nxt, Av, W, cp, modes, n, nd, tau / m, AT, dense)
        big = 0.0
        for i in range(nd):
            for c in range(nd):
                J[i, c] += nxt[i, c]
                big = max(big, abs(nxt[i, c]))
        term, nxt = nxt, term
        if big <= SERIES_TOL * size:
            break


@njit(cache=True, _nrt=False)
def consistent_jacobian(modes, ks, J):
    """J = the Jacobian of shooting.consistent at the unknowns, for the states it settled on:
    the identity, except that a contact that is not stuck has s_j = (ds/du) w_j . q (+ (ds/dv)
    w_p . q for a 2D tangential row)."""
    W, cp = ks.W, ks.cp
    n = W.shape[1]
    set_identity(J)
    for j in range(modes.shape[0]):
        if modes[j] == STICK or is_gap(cp[j]):
            continue
        r = 2 * n + j
        J[r, r] = 0.0
        slope, slope_v = slip_rates(modes[j], cp[j])
        p = partner(j, cp[j])
        for c in range(n):
            J[r, c] = slope * W[j, c]
            if slope_v != 0.0:
                J[r, c] += slope_v * W[p, c]


@njit(cache=True, _nrt=False)
def stretch_tangent(P, m, tg, code):
    """J <- P^m J for a stretch of m whole steps in one combination (P: its step matrix, the
    dynamic block used; code: its combination_code, -1 for a matrix the powers table does not
    keep), by repeated squaring: about 2 log2(m) products instead of m. The squares P^(2^i) are
    kept in the powers table (tangent_workspace), so that later stretches of the combination,
    in this period and in the Newton iterations after it, take only the products with J (the
    same products in the same order: the same J bit for bit). From BLAS_FROM states P^m itself
    is kept too (the stretch table), and a stretch met again takes one product."""
    J, Jt = tg[0], tg[1]
    nd = J.shape[0]
    e = power_entry(code, tg)
    if e >= 0 and m > 1 and tg[10].shape[0] > 0:
        s, made = table_entry(tg[11], tg[12], code, m, tg[13], tg[8][0])
        if not made:
            power_into(tg[10][s], P, m, tg, e)
        product_into(Jt, tg[10][s], J, nd)
        copy_into(J, Jt)
        return
    R, R2, powers = tg[2], tg[3], tg[4]
    if e < 0:
        copy_into(R, P)  # copy_into copies the destination's shape: P's dynamic block
    i = 0
    while True:
        if m & 1:
            if e >= 0:
                square(tg, e, i, P)
            product_into(Jt, R if e < 0 else powers[e, i], J, nd)
            copy_into(J, Jt)
        m >>= 1
        if m == 0:
            return
        if e < 0:
            product_into(R2, R, R, nd)
            copy_into(R, R2)
        i += 1


@njit(cache=True, _nrt=False, inline="always")
def square(tg, e, i, P):
    """Make the powers table's P^(2^i) of entry e where it is not yet: each square from the one
    below it, in order (the same products whenever they are made)."""
    powers, filled = tg[4], tg[6]
    if filled[e] == 0:
        copy_into(powers[e, 0], P)  # copy_into copies the destination's shape: P's dynamic block
        filled[e] = 1
    while filled[e] <= i:
        f = filled[e]
        product_into(powers[e, f], powers[e, f - 1], powers[e, f - 1], powers.shape[2])
        filled[e] = f + 1


@njit(cache=True, _nrt=False)
def power_into(out, P, m, tg, e):
    """out = P^m, the product of the squares P^(2^i) of m's bits (the powers table's entry e,
    made as needed); out must not be one of them."""
    powers, R = tg[4], tg[2]
    first = True
    i = 0
    while m > 0:
        if m & 1:
            square(tg, e, i, P)
            if first:
                copy_into(out, powers[e, i])
                first = False
            else:
                product_into(R, powers[e, i], out, out.shape[0])
                copy_into(out, R)
        m >>= 1
        i += 1


@njit(cache=True, _nrt=False)
def saltation(J, new_mode, j, ks):
    """J <- S J at a transition of contact j into ``new_mode``: S = DR, the Jacobian of the
    reset of s_j (joint.entered_slip: ds/dq = r w_j + r_v w_p, its slip rates' factors; the
    identity where the contact sticks, and for a gap)."""
    cp = ks.cp
    if new_mode == STICK or is_gap(cp[j]):
        # a gap's force is continuous where it presses or lets go and its s is held: S = I
        return
    slope, slope_v = slip_rates(new_mode, cp[j])
    _reset_row(J, j, partner(j, cp[j]), slope, slope_v, ks)


@njit(cache=True, _nrt=False, inline="always")
def _reset_row(J, j, p, slope, slope_v, ks):
    """Row s_j of J <- (slope w_j + slope_v w_p) . (q rows of J)."""
    W = ks.W
    n = W.shape[1]
    r = 2 * n + j
    for col in range(J.shape[0]):
        acc = 0.0
        for c in range(n):
            acc += W[j, c] * J[c, col]
        J[r, col] = slope * acc
        if slope_v != 0.0:
            acc = 0.0
            for c in range(n):
                acc += W[p, c] * J[c, col]
            J[r, col] += slope_v * acc


@njit(cache=True, _nrt=False)
def coupled_saltation(J, new_mode, t, ks, ud, vd):
    """J <- S J for the tangential row t of a 2D contact switched by its normal row t + 1
    (stepper.switch_contact; u' = ud, v' = vd there): its slider reset to u (separated, or
    closing stuck) or to u -+ L / kt (closing slipping, L = 0 there), S = DR, and for a closing
    into stick also the event's term, (f+ - DR f-) grad g^T / (grad g . f-) with g the normal's
    kn v + n0: s' jumps from u' to 0 there, so row s_t gains -(u' / v') w_n."""
    if new_mode == STICK:
        _reset_row(J, t, t + 1, 1.0, -ud / vd if vd != 0.0 else 0.0, ks)
    else:
        saltation(J, new_mode, t, ks)
