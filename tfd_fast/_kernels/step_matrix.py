"""The step matrix Phi = exp(A h) of a combination of contact states (issue 27 item 3).

A combination's A (stepper's module docstring) differs from another's only where a contact's
state differs: its force row fn_j = F_U u + F_S s + F_1 + F_V v enters the v' rows through the
column M^-1 w_j, and its slip rate enters the row s_j' = r u' + r_v v'. Two combinations that
differ in d contacts therefore differ by A' - A = sum_r u_r v_r^T with at most 2 d terms
(rank_terms), and

    exp(A' h) - exp(A h) = int_0^h exp(A' (h - t)) (A' - A) exp(A t) dt
                         = h sum_{i,j} w_ij a_i b_j,   w_ij = i! j! / (i + j + 1)!

with a_i = (A' h)^i u / i! and b_j = v^T (A h)^j / j! (expand both exponentials and integrate
(h - t)^i t^j). Both series are the Taylor series the columns of Phi are built from, of one
vector each, so a new combination next to one in the table costs about 2 d series and
2 d rank-one sums of (nd x D) instead of D series (update_from): the 24-sector disk meets
about a hundred combinations a period, each one contact away from the one before.

Every term is exact to rounding (|A h| <= RHO_MAX, both series summed to 1e-18 of their first
term, as the columns' are), so the update is the full build's matrix to rounding; it adds the
rounding of the table's matrix it starts from, which is itself a build or an update.
"""

import math

import numpy as np
from numba import njit

from .dense import BLAS_FROM, gemm_into, set_identity
from .joint import force_coeffs, partner, slip_rates

# an update is taken where its estimated cost (rank_terms terms, each two series and a
# rank-one sum) is below the full build's (D series) by this factor: near equal costs the full
# build is kept, which also keeps the small models (the paper's) on the build they had
UPDATE_GAIN = 2.0
# terms of a Taylor series of one vector over h at |A h| <= RHO_MAX, for the cost estimate
TYPICAL_TERMS = 20
# The update's rounding is about eps times the entries of the matrix it starts from. Where the
# new matrix's columns are smaller than the old ones' by more than this factor (column_loss: a
# stiff contact that stuck now slips, the 3000-fold contact spring of a chain: 1.2e-14 off
# against 7.5e-17 built whole), the matrix is built whole instead.
UPDATE_LOSS = 4.0


# terms of a Taylor series below this share of its start are dropped (taylor's stop; the start
# of a column's series is a unit vector)
SERIES_STOP = 1e-18

# sums over a state of at least this size are vectorised (REASSOC: LLVM may reorder them, the
# same sums rounded in another order, four to five times faster at 130 to 400 states); the
# paper's models (at most 11 states) keep the order their points are pinned to bit for bit
REASSOC_FROM = 24
REASSOC = {"reassoc", "contract"}


@njit(cache=True, _nrt=False)
def taylor(Av, modes, ks, omega, Z, dt, coef):
    """Fill coef[m] = A^m Z / m! (A the combination whose v' rows are Av); returns how many
    terms matter over an interval dt."""
    if Z.shape[0] >= REASSOC_FROM:
        return taylor_reassoc(Av, modes, ks, omega, Z, dt, coef)
    return taylor_body(Av, modes, ks, omega, Z, dt, coef)


@njit(cache=True, _nrt=False, fastmath=REASSOC)
def taylor_reassoc(Av, modes, ks, omega, Z, dt, coef):
    """taylor with its sums vectorised (REASSOC_FROM)."""
    return taylor_body(Av, modes, ks, omega, Z, dt, coef)


@njit(cache=True, _nrt=False, inline="always")
def taylor_body(Av, modes, ks, omega, Z, dt, coef):
    """taylor's series, inlined into its two compilations."""
    W, cp = ks.W, ks.cp
    n = Av.shape[0]
    k = W.shape[0]
    nd = 2 * n + k
    D = Z.shape[0]
    scale = 1e-300
    for i in range(D):
        coef[0, i] = Z[i]
        scale = max(scale, abs(Z[i]))
    n_terms = 1
    for m in range(1, coef.shape[0]):
        # coef[m] = A coef[m - 1] / m
        for i in range(n):
            coef[m, i] = coef[m - 1, n + i] / m
            val = 0.0
            for c in range(D):
                val += Av[i, c] * coef[m - 1, c]
            coef[m, n + i] = val / m
        for j in range(k):
            r, r_v = slip_rates(modes[j], cp[j])
            val = 0.0
            if r != 0.0:
                for c in range(n):
                    val += W[j, c] * coef[m - 1, n + c]
            val *= r
            if r_v != 0.0:
                p = partner(j, cp[j])
                acc = 0.0
                for c in range(n):
                    acc += W[p, c] * coef[m - 1, n + c]
                val += r_v * acc
            coef[m, 2 * n + j] = val / m
        coef[m, nd] = 0.0
        coef[m, nd + 1] = -omega * coef[m - 1, nd + 2] / m
        coef[m, nd + 2] = omega * coef[m - 1, nd + 1] / m
        big = 0.0
        for i in range(D):
            big = max(big, abs(coef[m, i]))
        n_terms = m + 1
        if big * dt**m <= SERIES_STOP * scale:
            break
    return n_terms


@njit(cache=True, _nrt=False)
def taylor_eval(coef, n_terms, tau, out):
    """out = sum_m coef[m] tau^m (Horner)."""
    for i in range(out.shape[0]):
        out[i] = coef[n_terms - 1, i]
    for m in range(n_terms - 2, -1, -1):
        for i in range(out.shape[0]):
            out[i] = out[i] * tau + coef[m, i]


@njit(cache=True, _nrt=False)
def build_whole(Phi, Av, modes, ks, omega, h, coef, vecs, series):
    """Phi (nd x D) = the dynamic rows of exp(A h) of the combination ``modes`` (v' rows Av):
    from BLAS_FROM states as one matrix series (build_series), below it column by column
    (build_columns, whose rounding the paper's models keep)."""
    if Phi.shape[1] >= BLAS_FROM:
        build_series(Phi, Av, modes, ks, omega, h, series, coef.shape[0])
    else:
        build_columns(Phi, Av, modes, ks, omega, h, coef, vecs)


@njit(cache=True, _nrt=False)
def build_series(Phi, Av, modes, ks, omega, h, series, max_terms):
    """Phi = the dynamic rows of sum_m (A h)^m / m!: build_columns' series of every column at
    once, T_m = (h / m) A T_(m-1) from T_0 = I, the v' rows of each term one BLAS product (Av
    T, n x D x D: 27 ms against 72 ms column by column on the chain n = 200), summed until
    every column's term is below SERIES_STOP (of its unit start, taylor's stop) or max_terms
    are taken (taylor's). series: the scratch (T, T_next (D x D), Av T (n x D))."""
    W, cp = ks.W, ks.cp
    n, k = Av.shape[0], W.shape[0]
    nd, D = Phi.shape
    T, T_next, AT = series
    set_identity(T)
    for r in range(nd):
        for c in range(D):
            Phi[r, c] = T[r, c]
    for m in range(1, max_terms):
        f = h / m
        gemm_into(AT, Av, T, n, D, D)
        for i in range(n):
            for c in range(D):
                T_next[i, c] = f * T[n + i, c]
                T_next[n + i, c] = f * AT[i, c]
        for j in range(k):
            slip_rows(T_next, T, j, modes[j], cp, W, n, f)
        for c in range(D):
            T_next[nd, c] = 0.0
            T_next[nd + 1, c] = -omega * f * T[nd + 2, c]
            T_next[nd + 2, c] = omega * f * T[nd + 1, c]
        big = 0.0
        for r in range(D):
            for c in range(D):
                big = max(big, abs(T_next[r, c]))
        for r in range(nd):
            for c in range(D):
                Phi[r, c] += T_next[r, c]
        T, T_next = T_next, T
        if big <= SERIES_STOP:
            break


@njit(cache=True, _nrt=False, inline="always")
def slip_rows(nxt, term, j, mode, cp, W, n, f):
    """Row s_j of nxt = f (A term)'s, s_j' = r w_j . v + r_v w_p . v over term's columns (the
    matrix series here, the tangent's series: tangent.a_times), its sums in the order the
    tangent's rounding is pinned to (r_v != 0 only where r = 1: a 2D tangential slip)."""
    r, r_v = slip_rates(mode, cp[j])
    row = 2 * n + j
    cols = term.shape[1]
    for c in range(cols):
        nxt[row, c] = 0.0
    if r == 0.0:
        return
    for l in range(n):
        w = W[j, l]
        if w != 0.0:
            for c in range(cols):
                nxt[row, c] += w * term[n + l, c]
    for c in range(cols):
        nxt[row, c] = f * r * nxt[row, c]
    if r_v != 0.0:
        # a 2D tangential slip follows its partner's normal rate too
        p = partner(j, cp[j])
        for l in range(n):
            w = W[p, l]
            if w != 0.0:
                for c in range(cols):
                    nxt[row, c] += f * r_v * w * term[n + l, c]


@njit(cache=True, _nrt=False)
def build_columns(Phi, Av, modes, ks, omega, h, coef, vecs):
    """Phi (nd x D) = the dynamic rows of exp(A h), column c the Taylor series of exp(A h) e_c."""
    nd, D = Phi.shape
    unit, work = vecs[0], vecs[1]
    for c in range(D):
        for r in range(D):
            unit[r] = 0.0
        unit[c] = 1.0
        nt = taylor(Av, modes, ks, omega, unit, h, coef)
        taylor_eval(coef, nt, h, work)
        for r in range(nd):
            Phi[r, c] = work[r]


@njit(cache=True, _nrt=False)
def taylor_rows(Av, code, ks, omega, v, dt, coef, top):
    """Fill coef[m] = v^T A^m / m! (a row vector; A the combination whose v' rows are Av and
    whose contact states the code holds, stepper.combination_code); returns how many terms
    matter over dt. The transpose of taylor: A's rows are q' = v, the v' rows Av,
    s_j' = r_j w_j . v + r_v w_p . v, COS' = -omega SIN, SIN' = omega COS.

    Summed until every column's term is below 1e-18 of top[c], the larger of that column's
    largest term and the top[c] given (add_term: the size of a term that would move Phi's
    column by its own size): the columns are Phi's, in the units of their state (a displacement, a velocity,
    ONE), which differ by far more than the 1e-18 of taylor's one scale (the slip force's column
    against a stiffness's in SI); the given floor keeps the columns a banded structure reaches late, tiny
    against Phi's, from being resolved to their own 1e-18 (35 terms against 16 on the disk)."""
    W, cp = ks.W, ks.cp
    n = Av.shape[0]
    k = W.shape[0]
    nd = 2 * n + k
    D = v.shape[0]
    for c in range(D):
        coef[0, c] = v[c]
        top[c] = max(abs(v[c]), top[c])
    n_terms = 1
    for m in range(1, coef.shape[0]):
        for c in range(D):
            coef[m, c] = 0.0
        for i in range(n):
            coef[m, n + i] += coef[m - 1, i]
            b = coef[m - 1, n + i]
            if b != 0.0:
                for c in range(D):
                    coef[m, c] += b * Av[i, c]
        for j in range(k):
            b = coef[m - 1, 2 * n + j]
            if b == 0.0:
                continue
            r, r_v = slip_rates(mode_of(code, j), cp[j])
            p = partner(j, cp[j])
            for c in range(n):
                coef[m, n + c] += b * (r * W[j, c] + r_v * W[p, c])
        coef[m, nd + 2] -= omega * coef[m - 1, nd + 1]
        coef[m, nd + 1] += omega * coef[m - 1, nd + 2]
        resolved = True
        hm = dt**m
        for c in range(D):
            coef[m, c] /= m
            term = abs(coef[m, c]) * hm
            top[c] = max(top[c], term)
            resolved = resolved and term <= 1e-18 * top[c]
        n_terms = m + 1
        if resolved:
            break
    return n_terms


@njit(cache=True, _nrt=False, inline="always")
def mode_of(code, j):
    """Contact j's state in the combination ``code`` (stepper.combination_code)."""
    return (code >> (2 * j)) & 3


@njit(cache=True, _nrt=False, inline="always")
def changes(old, new, cp):
    """(force row changes, slip rate changes) of a contact going from state old to new: A' - A's
    rank-one terms for it (update_from)."""
    f1, f0 = force_coeffs(new, cp), force_coeffs(old, cp)
    r1, r0 = slip_rates(new, cp), slip_rates(old, cp)
    force = f1[0] != f0[0] or f1[1] != f0[1] or f1[2] != f0[2] or f1[3] != f0[3]
    return force, r1[0] != r0[0] or r1[1] != r0[1]


@njit(cache=True, _nrt=False)
def rank_terms(code_from, modes, cp):
    """How many rank-one terms A' - A has (update_from's add_term calls), A' the combination
    ``modes`` and A the one with code ``code_from``: per contact in another state, one where
    its force row changes and one where its slip rate does."""
    terms = 0
    for j in range(modes.shape[0]):
        force, rate = changes(mode_of(code_from, j), modes[j], cp[j])
        terms += int(force) + int(rate)
    return terms


@njit(cache=True, _nrt=False)
def update_pays(terms, n, k):
    """Whether an update with ``terms`` rank-one terms costs less than the full build by the
    factor UPDATE_GAIN: D series of n x D products against, per term, two such series and a
    rank-one sum over the nd x D matrix."""
    nd = 2 * n + k
    D = nd + 3
    full = D * n * D * TYPICAL_TERMS
    update = terms * (2 * n * D + nd * D) * TYPICAL_TERMS
    return terms > 0 and UPDATE_GAIN * update < full


@njit(cache=True, _nrt=False)
def add_term(Phi, Av_new, modes, Av_old, code_old, ks, omega, h, u, v, work):
    """Phi += int_0^h exp(A' (h - t)) u v^T exp(A t) dt (the module docstring's double sum).
    work: (3 TAYLOR_MAX + 1, D) scratch (the two series, the rows g_i, one row)."""
    nd, D = Phi.shape
    rows = (work.shape[0] - 1) // 3
    ca, cb, g, top = work[:rows], work[rows : 2 * rows], work[2 * rows : 3 * rows], work[3 * rows]
    na = taylor(Av_new, modes, ks, omega, u, h, ca)
    # a term b of v's series changes column c of Phi by about h |u| |b[c]|: below 1e-18 of the
    # column's size where |b[c]| <= 1e-18 |Phi[:, c]| / (h |u|)
    u_max = 0.0
    for r in range(u.shape[0]):
        u_max = max(u_max, abs(u[r]))
    if u_max == 0.0:
        return
    for c in range(D):
        top[c] = 0.0
    for r in range(nd):
        for c in range(D):
            top[c] = max(top[c], abs(Phi[r, c]))
    for c in range(D):
        top[c] /= h * u_max
    nb = taylor_rows(Av_old, code_old, ks, omega, v, h, cb, top)
    hi = h  # h^(i + 1): the i-th term's power of h and the integral's h
    for i in range(na):
        # g_i = h^(i + 1) sum_j w_ij h^j coef_b[j], w_i0 = 1 / (i + 1),
        # w_i,j+1 = w_ij (j + 1) / (i + j + 2)
        for c in range(D):
            g[i, c] = 0.0
        w = 1.0 / (i + 1)
        hj = hi
        for j in range(nb):
            s = w * hj
            for c in range(D):
                g[i, c] += s * cb[j, c]
            w *= (j + 1) / (i + j + 2)
            hj *= h
        hi *= h
    # Phi += sum_i coef_a[i] g_i, row by row: a row of Phi and the g_i stay in the cache
    for r in range(nd):
        for i in range(na):
            a = ca[i, r]
            if a != 0.0:
                for c in range(D):
                    Phi[r, c] += a * g[i, c]


@njit(cache=True, _nrt=False)
def update_from(Phi, Phi_old, Av_new, modes, Av_old, code_old, ks, omega, h, u, v, work):
    """Phi = exp(A' h) (dynamic rows) from Phi_old = exp(A h) of the combination code_old, by
    the rank-one terms of A' - A (module docstring); u, v: D-vectors of scratch."""
    MinvWT, W, cp = ks.MinvWT, ks.W, ks.cp
    n, k = MinvWT.shape[0], W.shape[0]
    nd, D = Phi.shape
    for r in range(nd):
        for c in range(D):
            Phi[r, c] = Phi_old[r, c]
    for j in range(k):
        old = mode_of(code_old, j)
        force, rate = changes(old, modes[j], cp[j])
        p = partner(j, cp[j])
        if force:
            fu1, fs1, f11, fv1 = force_coeffs(modes[j], cp[j])
            fu0, fs0, f10, fv0 = force_coeffs(old, cp[j])
            # v' rows: -M^-1 w_j (the change of fn_j's row)
            u[:] = 0.0
            v[:] = 0.0
            for r in range(n):
                u[n + r] = MinvWT[r, j]
            for c in range(n):
                v[c] = -((fu1 - fu0) * W[j, c] + (fv1 - fv0) * W[p, c])
            v[2 * n + j] = -(fs1 - fs0)
            v[nd] = -(f11 - f10)
            add_term(Phi, Av_new, modes, Av_old, code_old, ks, omega, h, u, v, work)
        if rate:
            r1, rv1 = slip_rates(modes[j], cp[j])
            r0, rv0 = slip_rates(old, cp[j])
            # the row s_j' = r w_j . v + r_v w_p . v
            u[:] = 0.0
            v[:] = 0.0
            u[2 * n + j] = 1.0
            for c in range(n):
                v[n + c] = (r1 - r0) * W[j, c] + (rv1 - rv0) * W[p, c]
            add_term(Phi, Av_new, modes, Av_old, code_old, ks, omega, h, u, v, work)


@njit(cache=True, _nrt=False)
def column_loss(Phi, Phi_old, top_old, top_new):
    """The largest ratio over the columns of Phi_old's largest entry to Phi's (at least 1; inf
    where a column of Phi is 0 and Phi_old's is not); top_old, top_new: D-vectors of scratch."""
    nd, D = Phi.shape
    for c in range(D):
        top_old[c] = 0.0
        top_new[c] = 0.0
    for r in range(nd):
        for c in range(D):
            top_old[c] = max(top_old[c], abs(Phi_old[r, c]))
            top_new[c] = max(top_new[c], abs(Phi[r, c]))
    loss = 1.0
    for c in range(D):
        if top_old[c] > loss * top_new[c]:
            loss = math.inf if top_new[c] == 0.0 else top_old[c] / top_new[c]
    return loss


@njit(cache=True)
def scratch(n, D, taylor_max):
    """update_from's scratch (u, v, and add_term's work rows) and build_series' (two D x D terms
    and an n x D product; empty below BLAS_FROM states, which build column by column)."""
    m = D if D >= BLAS_FROM else 0
    series = (np.empty((m, m)), np.empty((m, m)), np.empty((n if m else 0, m)))
    return np.zeros((2, D)), np.zeros((3 * taylor_max + 1, D)), series
