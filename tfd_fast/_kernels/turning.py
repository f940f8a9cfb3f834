"""A DOF's turning point inside a whole step from its own row series (issue 27 item 2).

Where a DOF's velocity v_q changes sign inside a step, its extremum widens the DOF's range
(stepper.quiet_step). The whole state's Taylor series over the step gives it exactly but costs
n x D a term: on the 200-DOF chain a period has about 330 such steps, half of a plain period.
Only v_q's and q's polynomials are needed, and their coefficients are rows of the matrix
series applied to the step's start Z:

    v_q(t) = sum_m c_m t^m,   c_m = r_m . Z,   r_m = e_(n+q)^T A^m / m!,
    q(t)   = Z_q + sum_(m >= 1) c_(m-1) t^m / m       (row q of A is e_(n+q)^T).

The rows r_m depend on the combination of contact states and on omega only (not on h nor on
Z), so they are kept per (slot of the step-matrix table, DOF) and extended on demand: a DOF
that turns again in the same combination, later in the period or in the Newton iterations
after it, costs the dot products c_m = r_m . Z (D each) instead of the whole series. Each
coefficient is the whole series' (A^m Z / m!)_(n+q) summed in another order: the same
polynomial to rounding.

The series is cut where a term's bound sum_c |r_m,c Z_c| h^m drops below SERIES_STOP of the
largest term's bound (in v_q's own units: the same stop in any units). The table holds
TURN_BYTES; where it is full, or a row series needs more than ROW_TERMS terms, the caller falls
back on the whole state's series. Models below TURN_FROM states keep the whole series (the
paper's models and their rounding).
"""

import numpy as np
from numba import njit

from .joint import partner, slip_rates
from .step_matrix import SERIES_STOP

# states from which turning points take the kept rows (below, the whole series, whose rounding
# the paper's models keep)
TURN_FROM = 24
# the most terms a kept row series holds: at |A h| <= RHO_MAX = 0.5 the chain's rows stop at 15
ROW_TERMS = 20
# bytes the rows of one step-matrix table may take (the 200-DOF chain: 520 rows of 65 KB, about
# two combinations' worth of its 200 DOFs)
TURN_BYTES = 32 * 2**20


@njit(cache=True)
def turn_table(slots, n, D):
    """The rows table for a step-matrix table of ``slots`` combinations: (rows (E, ROW_TERMS,
    D), terms filled per entry (E,), entry of (slot, DOF) (slots, n), next free entry (1,));
    empty (E = 0) below TURN_FROM states."""
    E = 0
    if D >= TURN_FROM:
        E = min(slots * n, TURN_BYTES // (8 * ROW_TERMS * D))
    index = np.full((slots if E > 0 else 0, n), -1, np.int64)
    # rows are written before they are read (turn_value): np.empty, not 32 MiB of zeros a point
    return (np.empty((E, ROW_TERMS, D)), np.zeros(E, np.int64), index, np.zeros(1, np.int64))


@njit(cache=True, _nrt=False)
def clear_turns(tt):
    """Forget every kept row (another omega: the forcing's rows rotate with it)."""
    index, free = tt[2], tt[3]
    for s in range(index.shape[0]):
        for q in range(index.shape[1]):
            index[s, q] = -1
    free[0] = 0


@njit(cache=True, _nrt=False)
def forget_slot(tt, slot):
    """The slot now holds another combination: its rows no longer apply (their entries stay
    taken until clear_turns; the table then falls back sooner, never reads a stale row)."""
    index = tt[2]
    if index.shape[0] == 0:
        return
    for q in range(index.shape[1]):
        index[slot, q] = -1


@njit(cache=True, _nrt=False)
def next_row(r, out, Av, modes, ks, omega, m):
    """out = r A / m for the combination ``modes`` (v' rows Av): q' = v, v' = Av, s_j' = r w_j . v
    + r_v w_p . v, the forcing's (1, cos, sin) rotating at omega (stepper's A)."""
    W, cp = ks.W, ks.cp
    n = Av.shape[0]
    k = W.shape[0]
    nd = 2 * n + k
    D = out.shape[0]
    for c in range(D):
        out[c] = 0.0
    for i in range(n):
        out[n + i] = r[i]
    for i in range(n):
        ri = r[n + i]
        if ri != 0.0:
            for c in range(D):
                out[c] += ri * Av[i, c]
    for j in range(k):
        rs = r[2 * n + j]
        if rs == 0.0:
            continue
        rate, rate_v = slip_rates(modes[j], cp[j])
        if rate != 0.0:
            for c in range(n):
                out[n + c] += rs * rate * W[j, c]
        if rate_v != 0.0:
            p = partner(j, cp[j])
            for c in range(n):
                out[n + c] += rs * rate_v * W[p, c]
    out[nd + 1] += omega * r[nd + 2]
    out[nd + 2] -= omega * r[nd + 1]
    inv = 1.0 / m
    for c in range(D):
        out[c] *= inv


@njit(cache=True, _nrt=False)
def row_entry(tt, slot, q, n):
    """The entry of (slot, DOF q), taken (its first row e_(n+q)) if new; -1 if the table is full."""
    rows, filled, index, free = tt
    e = index[slot, q]
    if e >= 0:
        return e
    e = free[0]
    if e >= rows.shape[0]:
        return -1
    free[0] += 1
    index[slot, q] = e
    for c in range(rows.shape[2]):
        rows[e, 0, c] = 0.0
    rows[e, 0, n + q] = 1.0
    filled[e] = 1
    return e


@njit(cache=True, _nrt=False)
def v_series(tt, e, Av, modes, ks, omega, Z, h, c):
    """c[m] = r_m . Z, the coefficients of v_q over the step, rows extended as needed; returns
    how many terms matter over h (0 if ROW_TERMS do not reach SERIES_STOP)."""
    rows, filled = tt[0], tt[1]
    D = Z.shape[0]
    largest = 0.0
    for m in range(ROW_TERMS):
        if m >= filled[e]:
            next_row(rows[e, m - 1], rows[e, m], Av, modes, ks, omega, m)
            filled[e] = m + 1
        val = 0.0
        bound = 0.0
        for i in range(D):
            t = rows[e, m, i] * Z[i]
            val += t
            bound += abs(t)
        c[m] = val
        bound *= h**m
        largest = max(largest, bound)
        if m > 0 and bound <= SERIES_STOP * largest:
            return m + 1
    return 0


@njit(cache=True, _nrt=False)
def turn_series(tt, slot, q, Av, modes, ks, omega, Z, h, c):
    """c[m] = the coefficients of v_q over the step [0, h] from Z in the combination of
    ``slot`` (kept rows, taken or extended as needed); returns how many matter, 0 where the
    kept rows cannot give them (the table is full, or ROW_TERMS do not reach the stop: the
    caller takes the whole series)."""
    e = row_entry(tt, slot, q, Av.shape[0])
    if e < 0:
        return 0
    return v_series(tt, e, Av, modes, ks, omega, Z, h, c)
