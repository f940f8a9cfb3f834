"""Harmonic balance of a structure with friction contacts (DESIGN 7), in nopython code.

The structure is the tuple ``sa = (M, C, K, force_re, force_im, W, cp)`` of
``Structure.arrays()``: n DOFs, k contacts, float64, C-contiguous (M, C, K n x n; force_re,
force_im length n; W k x n with u = W q; cp k rows of schema's contact columns). The balance is

    M q'' + C q' + K q + W^T fn(W q) = force_re cos(theta) - force_im sin(theta),  theta = omega t

Unknowns Q (length n (2H+1)), DOF-major: Q[i (2H+1) + r] is coefficient r of DOF i in the
basis (1, cos theta, sin theta, ..., cos H theta, sin H theta). A contact's joint displacement
U_j = sum_i W[j, i] Q_i has the same layout, and its force's coefficients come from the exact
AFT of aft.contact_force, one contact at a time (a 2D contact's tangential row, aft2d, reads
its normal row's motion too: joint.partner). The residual R (same layout as Q) is the
balance's coefficient of every basis function. Per contact, ``out_c[j]`` receives (friction work
per cycle, stick share, 1.0 if it ever left STICK, slip at the start of its loop: the next s0,
then its force's mean and first-harmonic cos and sin coefficients: OUT_C_COLUMNS).

The reusable pieces (stable signatures; the nonlinear-modes solver calls them with its own C
and a zero force):
    residual(sa, omega, H, Q, s0, R, jacs, out_c, ws)   R(Q); jacs[j, 0] = d coef_j / d U_j,
                                                         jacs[j, 1] = d coef_j / d U_partner(j)
    jacobian(sa, omega, H, jacs, J)                      dense dR/dQ from jacs
    omega_derivative(sa, omega, H, Q, out)               dR/domega at fixed Q
    damping_action(D, omega, H, Q, out)                  the term of a damping matrix D in R
    workspace(n, k, H)                                   ws for residual
    factor(sa, omega, H, cws) / condensed_solve(...)     J^-1 b through the contact coordinates
    newton(sa, omega, H, Q, s0, tol, max_iter, condensed, out_c, info)
    step_size(step, Q, n, H)                             the estimated relative state error
"""

import math

import numpy as np
from numba import njit

from .aft import MAX_PIECES, contact_force, trig
from .aft2d import contact2d_force
from .dense import solve_panels
from .joint import C_KD, C_LAW, LAW_2D_TANGENT, partner
from .newton import next_trial

# each contact's row of out_c (residual): friction work per cycle, stick share, 1.0 if it ever
# left STICK, the slip at the start of its loop (the next s0), then its force's mean and first
# harmonic's cos and sin coefficients (the AFT's coef[0:3])
OUT_C_COLUMNS = 7

# the Gauss-Jordan pivot below this fraction of the largest entry: the matrix is singular
SINGULAR_PIVOT = 1e-14
# singular values below this fraction of the largest are a neutral direction of the balance
LSTSQ_RCOND = 1e-10


@njit(cache=True)
def harmonic_rows(K, M, C, k_w, m_w, c_w, H, Q, out):
    """out = a linear operator of the form k_w K + m_w M d^2/dtheta^2 + c_w C d/dtheta applied
    to Q: k_w K at h = 0; per harmonic h the cos and sin rows kk a + ch b and -ch a + kk b with
    kk = k_w K - m_w h^2 M and ch = c_w h C. One kernel serves the linear dynamic stiffness
    (linear_forces), its omega derivative (omega_derivative) and a damping matrix's term
    (damping_action)."""
    n = K.shape[0]
    nb = 2 * H + 1
    for i in range(n):
        acc = 0.0
        for m in range(n):
            acc += K[i, m] * Q[m * nb]
        out[i * nb] = k_w * acc
        for h in range(1, H + 1):
            rc = 0.0
            rs = 0.0
            for m in range(n):
                kk = k_w * K[i, m] - m_w * h * h * M[i, m]
                ch = c_w * h * C[i, m]
                a, b = Q[m * nb + 2 * h - 1], Q[m * nb + 2 * h]
                rc += kk * a + ch * b
                rs += -ch * a + kk * b
            out[i * nb + 2 * h - 1] = rc
            out[i * nb + 2 * h] = rs


@njit(cache=True)
def linear_forces(sa, omega, H, Q, R):
    """R = the linear dynamic stiffness applied to Q: K at h = 0; per harmonic h the cos and sin
    rows (K - (h omega)^2 M) a + h omega C b and -h omega C a + (K - (h omega)^2 M) b."""
    harmonic_rows(sa.K, sa.M, sa.C, 1.0, omega * omega, omega, H, Q, R)


@njit(cache=True)
def damping_action(D, omega, H, Q, out):
    """out = the term of a damping matrix D (n x n) in the residual: per harmonic the cos and
    sin rows h omega D b and -h omega D a (d R / d xi = -damping_action(M, ...) for the
    self-excitation -xi M q' of the extended periodic motion concept)."""
    harmonic_rows(D, D, D, 0.0, 0.0, omega, H, Q, out)


@njit(cache=True)
def contact_motion(W, j, X, nb, out, at):
    """out[at:at + nb] = the coefficients of contact j's motion w_j . X (X DOF-major, nb
    coefficients a DOF), skipping the DOFs the contact does not touch."""
    n = W.shape[1]
    for r in range(nb):
        acc = 0.0
        for i in range(n):
            if W[j, i] != 0.0:
                acc += W[j, i] * X[i * nb + r]
        out[at + r] = acc


@njit(cache=True, nogil=True)
def residual(sa, omega, H, Q, s0, R, jacs, out_c, ws):
    """The harmonic balance residual R(Q) (module docstring), jacs[j, 0] = d coef_j / d U_j of
    every contact j and jacs[j, 1] = d coef_j / d U_partner(j) (0 but for a 2D contact's
    tangential row; k x 2 x (2H+1) x (2H+1)), out_c[j] its OUT_C_COLUMNS (work, stick share,
    slipped, s start, its force's mean and first-harmonic cos and sin coefficients). s0: each
    contact's slip to start its loop from (length k). ws: workspace(n, k, H)."""
    W, cp = sa.W, sa.contact_params
    force_re, force_im = sa.force_re, sa.force_im
    n, k = W.shape[1], W.shape[0]
    nb = 2 * H + 1
    U, V, coef, pieces, table = ws
    linear_forces(sa, omega, H, Q, R)
    for j in range(k):
        contact_motion(W, j, Q, nb, U, 0)
        if cp[j, C_LAW] == LAW_2D_TANGENT:
            contact_motion(W, j + 1, Q, nb, V, 0)
            work, stick, slipped, s_start = contact2d_force(
                cp[j], cp[j + 1], U, V, H, s0[j], coef, jacs[j, 0], jacs[j, 1], pieces, table
            )
        else:
            work, stick, slipped, s_start = contact_force(cp[j], U, H, s0[j], coef, jacs[j, 0], pieces, table)
        out_c[j, 0], out_c[j, 1] = work, stick
        out_c[j, 2], out_c[j, 3] = (1.0 if slipped else 0.0), s_start
        out_c[j, 4], out_c[j, 5], out_c[j, 6] = coef[0], coef[1], coef[2]
        for i in range(n):
            if W[j, i] != 0.0:
                for r in range(nb):
                    R[i * nb + r] += W[j, i] * coef[r]
    for i in range(n):
        R[i * nb + 1] -= force_re[i]
        R[i * nb + 2] += force_im[i]  # the sin coefficient of the load is -force_im


@njit(cache=True, nogil=True)
def jacobian(sa, omega, H, jacs, J):
    """Dense dR/dQ: the linear dynamic stiffness plus, per contact j, (w_j w_j^T) (x) jacs[j, 0]
    and, for a 2D contact's tangential row, (w_j w_p^T) (x) jacs[j, 1] (p its normal row)."""
    M, C, K, W, cp = sa.M, sa.C, sa.K, sa.W, sa.contact_params
    n, k = W.shape[1], W.shape[0]
    nb = 2 * H + 1
    J[:, :] = 0.0
    for i in range(n):
        for m in range(n):
            J[i * nb, m * nb] = K[i, m]
            for h in range(1, H + 1):
                kk = K[i, m] - M[i, m] * (h * omega) ** 2
                ch = C[i, m] * h * omega
                r, c = i * nb + 2 * h - 1, m * nb + 2 * h - 1
                J[r, c] = kk
                J[r, c + 1] = ch
                J[r + 1, c] = -ch
                J[r + 1, c + 1] = kk
    for j in range(k):
        _add_contact_block(W, j, j, jacs[j, 0], nb, J)
        if partner(j, cp[j]) != j:
            _add_contact_block(W, j, partner(j, cp[j]), jacs[j, 1], nb, J)


@njit(cache=True)
def _add_contact_block(W, j, p, jac, nb, J):
    """J += (w_j w_p^T) (x) jac: row j's force coefficients along the motion of row p."""
    n = W.shape[1]
    for i in range(n):
        if W[j, i] == 0.0:
            continue
        for m in range(n):
            if W[p, m] == 0.0:
                continue
            w = W[j, i] * W[p, m]
            for r in range(nb):
                for c in range(nb):
                    J[i * nb + r, m * nb + c] += w * jac[r, c]


@njit(cache=True, nogil=True)
def omega_derivative(sa, omega, H, Q, out):
    """dR/domega at fixed Q (only the linear dynamic stiffness depends on omega):
    -2 h^2 omega M and h C per harmonic."""
    harmonic_rows(sa.K, sa.M, sa.C, 0.0, 2.0 * omega, 1.0, H, Q, out)


@njit(cache=True)
def workspace(n, k, H):
    """Scratch for residual: a contact's U (and a 2D contact's normal V) and coefficients, the
    AFT pieces and integrals."""
    nb = 2 * H + 1
    return np.zeros(nb), np.zeros(nb), np.zeros(nb), np.zeros((MAX_PIECES, 6)), np.zeros((nb, nb))


@njit(cache=True)
def _lu(A, piv):
    """A = P L U in place by Gaussian elimination with partial pivoting (L unit lower, below
    the diagonal; U on and above; piv[i] the row swapped with row i); False when a pivot falls
    below SINGULAR_PIVOT of the largest entry. A third of an inverse's work, and none where a
    row has nothing to eliminate (a banded matrix, a chain's: O(n^2))."""
    n = A.shape[0]
    big = 0.0
    for i in range(n):
        for j in range(n):
            big = max(big, abs(A[i, j]))
    for col in range(n):
        p = col
        for r in range(col + 1, n):
            if abs(A[r, col]) > abs(A[p, col]):
                p = r
        if not abs(A[p, col]) > SINGULAR_PIVOT * big:
            return False
        piv[col] = p
        if p != col:
            for c in range(n):
                A[col, c], A[p, c] = A[p, c], A[col, c]
        d = 1.0 / A[col, col]
        pivot_row = A[col, col + 1 :]  # 1-D views indexed from 0: vectorised (dense.solve_small)
        m = n - col - 1
        for r in range(col + 1, n):
            f = A[r, col] * d
            A[r, col] = f
            if f != 0.0:
                row = A[r, col + 1 :]
                for c in range(m):
                    row[c] -= f * pivot_row[c]
    return True


@njit(cache=True)
def _lu_solve(LU, piv, b):
    """b = A^-1 b in place, for A = LU, piv of _lu."""
    n = b.shape[0]
    for i in range(n):
        p = piv[i]
        if p != i:
            b[i], b[p] = b[p], b[i]
    for i in range(n):
        acc = b[i]
        for m in range(i):
            acc -= LU[i, m] * b[m]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for m in range(i + 1, n):
            acc -= LU[i, m] * b[m]
        b[i] = acc / LU[i, i]


@njit(cache=True)
def _dynamic_stiffness(sa, omega, h, shift, Z):
    """Z = K - (h omega)^2 M + i h omega C (n x n complex), plus, where shift, the stuck joint
    springs sum_j kd_j w_j w_j^T (used at h = 0, where K alone may be singular)."""
    M, C, K, W, cp = sa.M, sa.C, sa.K, sa.W, sa.contact_params
    n = M.shape[0]
    for i in range(n):
        for m in range(n):
            Z[i, m] = complex(K[i, m] - M[i, m] * (h * omega) ** 2, C[i, m] * h * omega)
    if shift:
        for j in range(W.shape[0]):
            for i in range(n):
                for m in range(n):
                    Z[i, m] += cp[j, C_KD] * W[j, i] * W[j, m]


@njit(cache=True)
def condensed_workspace(n, k, H):
    """Scratch of factor / condensed_solve: the LU factors of each harmonic's dynamic stiffness
    Z_h (H+1, n, n) and their row swaps (H+1, n), P = Z_h^-1 W^T (H+1, n, k) complex, the real
    contact receptance Gr (k(2H+1) square), the condensed matrix T and an n-vector."""
    nb = 2 * H + 1
    return (
        np.zeros((H + 1, n, n), np.complex128),
        np.zeros((H + 1, n, k), np.complex128),
        np.zeros((k * nb, k * nb)),
        np.zeros((k * nb, k * nb)),
        np.zeros((H + 1, n), np.int64),
        np.zeros(n, np.complex128),
    )


@njit(cache=True)
def factor(sa, omega, H, cws):
    """The linear receptances of the condensation at omega, for condensed_solve: per harmonic
    h, the LU factors of Z_h = K - (h omega)^2 M + i h omega C, at h = 0 with the stuck joint
    springs added to K (a DOF without a spring to ground makes K singular; the springs are
    taken back out of the contact part in condensed_solve, so the solve is exact);
    P_h = Z_h^-1 W^T and the contact receptance G_h = W P_h, written as the real map Gr of
    contact coefficients. False when some Z_h is singular (an undamped resonance hit exactly)."""
    W = sa.W
    k, n = W.shape[0], W.shape[1]
    nb = 2 * H + 1
    Zlu, P, Gr, _, piv, col = cws
    Gr[:, :] = 0.0
    for h in range(H + 1):
        _dynamic_stiffness(sa, omega, h, h == 0, Zlu[h])
        if not _lu(Zlu[h], piv[h]):
            return False
        for j in range(k):
            for i in range(n):
                col[i] = W[j, i]
            _lu_solve(Zlu[h], piv[h], col)
            for i in range(n):
                P[h, i, j] = col[i]
        for j in range(k):
            for m in range(k):
                g = 0j
                for i in range(n):
                    g += W[j, i] * P[h, i, m]
                if h == 0:
                    Gr[j * nb, m * nb] = g.real
                else:
                    r, c = j * nb + 2 * h - 1, m * nb + 2 * h - 1
                    # (a, b) out of (cos, sin) in: z_out = g (fc - i fs), a = Re, b = -Im
                    Gr[r, c], Gr[r, c + 1] = g.real, g.imag
                    Gr[r + 1, c], Gr[r + 1, c + 1] = -g.imag, g.real
    return True


@njit(cache=True)
def _apply_receptance(cws, H, b, y, n):
    """y = A'^-1 b for full-coordinate vectors b, y (harmonic by harmonic, complex form)."""
    Zlu, _, _, _, piv, col = cws
    nb = 2 * H + 1
    for i in range(n):
        col[i] = b[i * nb]
    _lu_solve(Zlu[0], piv[0], col)
    for i in range(n):
        y[i * nb] = col[i].real
    for h in range(1, H + 1):
        for i in range(n):
            col[i] = complex(b[i * nb + 2 * h - 1], -b[i * nb + 2 * h])
        _lu_solve(Zlu[h], piv[h], col)
        for i in range(n):
            y[i * nb + 2 * h - 1], y[i * nb + 2 * h] = col[i].real, -col[i].imag


@njit(cache=True)
def condensed_solve(sa, H, jacs, cws, b, x):
    """x = J^-1 b with J = dR/dQ, through a system of size k (2H+1) in the contact coordinates:
    J = A' + W^T D' W (A' the linear part with the h = 0 joint springs, D' = jacs less those
    springs; block diagonal but for a 2D contact's tangential row's block along its normal row,
    jacs[j, 1]), so by the Woodbury identity x = y - A'^-1 W^T D' z, y = A'^-1 b,
    (I + G D') z = W y. Needs factor(sa, omega, H, cws) at this omega. False if singular."""
    W, cp = sa.W, sa.contact_params
    k, n = W.shape[0], W.shape[1]
    nb = 2 * H + 1
    _, P, Gr, T, _, _ = cws
    _apply_receptance(cws, H, b, x, n)  # x = y for now
    if k == 0:
        return True
    z = np.zeros(k * nb)
    for j in range(k):
        contact_motion(W, j, x, nb, z, j * nb)
    for j in range(k):
        for r in range(nb):
            h = (r + 1) // 2
            lo, hi = (0, 1) if h == 0 else (2 * h - 1, 2 * h + 1)
            for m in range(k):
                for c in range(nb):
                    acc = 1.0 if (j == m and r == c) else 0.0
                    for q in range(lo, hi):
                        d = jacs[m, 0, q, c] - (cp[m, C_KD] if q == 0 and c == 0 else 0.0)
                        acc += Gr[j * nb + r, m * nb + q] * d
                    T[j * nb + r, m * nb + c] = acc
    for m in range(k):
        if partner(m, cp[m]) != m:
            _add_cross_receptance(Gr, jacs[m, 1], m, partner(m, cp[m]), k, nb, T)
    if not solve_panels(T, z):
        return False
    v = np.zeros((k, nb))
    for m in range(k):
        p = partner(m, cp[m])
        for q in range(nb):
            acc = 0.0
            for c in range(nb):
                d = jacs[m, 0, q, c] - (cp[m, C_KD] if q == 0 and c == 0 else 0.0)
                acc += d * z[m * nb + c]
            if p != m:  # a 2D contact's tangential force along its normal motion
                for c in range(nb):
                    acc += jacs[m, 1, q, c] * z[p * nb + c]
            v[m, q] = acc
    for i in range(n):
        acc = 0.0
        for m in range(k):
            acc += P[0, i, m].real * v[m, 0]
        x[i * nb] -= acc
        for h in range(1, H + 1):
            accc = 0j
            for m in range(k):
                accc += P[h, i, m] * complex(v[m, 2 * h - 1], -v[m, 2 * h])
            x[i * nb + 2 * h - 1] -= accc.real
            x[i * nb + 2 * h] += accc.imag
    return True


@njit(cache=True)
def _add_cross_receptance(Gr, jac, m, p, k, nb, T):
    """T[:, p's block] += Gr[:, m's block] jac: the term of row m's force along row p's motion
    (a 2D contact's tangential row along its normal row) in I + G D' (Gr is block diagonal in
    the harmonics, so only the cos and sin of one harmonic meet)."""
    for j in range(k):
        for r in range(nb):
            h = (r + 1) // 2
            lo, hi = (0, 1) if h == 0 else (2 * h - 1, 2 * h + 1)
            for c in range(nb):
                acc = 0.0
                for q in range(lo, hi):
                    acc += Gr[j * nb + r, m * nb + q] * jac[q, c]
                T[j * nb + r, p * nb + c] += acc


@njit(cache=True, nogil=True)
def linear_guess(sa, omega, H, stiffness, Q):
    """Q of the linear steady state with contact j replaced by a spring stiffness[j] (kd_j:
    stuck, 0: open): only the first harmonic is loaded. False when that system is singular."""
    W, force_re, force_im = sa.W, sa.force_re, sa.force_im
    k, n = W.shape[0], W.shape[1]
    nb = 2 * H + 1
    Z = np.zeros((n, n), np.complex128)
    piv = np.zeros(n, np.int64)
    _dynamic_stiffness(sa, omega, 1, False, Z)
    for j in range(k):
        for i in range(n):
            for m in range(n):
                Z[i, m] += stiffness[j] * W[j, i] * W[j, m]
    Q[:] = 0.0
    if not _lu(Z, piv):
        return False
    x = np.zeros(n, np.complex128)
    for i in range(n):
        x[i] = complex(force_re[i], force_im[i])
    _lu_solve(Z, piv, x)
    for i in range(n):
        Q[i * nb + 1], Q[i * nb + 2] = x[i].real, -x[i].imag
    return True


@njit(cache=True)
def _step(sa, omega, H, jacs, R, step, J, cws, condensed):
    """The Newton step, step = -J^-1 R, dense or through the contact coordinates. Where that
    system is singular (a neutral direction: a DOF without a spring to ground whose contacts
    slip with mu_gamma = 0, or have opened, feels no restoring mean force, so its offset is
    free), the minimum-norm least-squares step, which leaves the neutral offset where it is.
    False: no step."""
    if condensed:
        for i in range(R.shape[0]):
            R[i] = -R[i]
        ok = condensed_solve(sa, H, jacs, cws, R, step)
        for i in range(R.shape[0]):
            R[i] = -R[i]
        if ok:
            return True
        J = np.zeros((R.shape[0], R.shape[0]))
    else:
        jacobian(sa, omega, H, jacs, J)
        step[:] = -R
        if solve_panels(J, step):
            return True
    jacobian(sa, omega, H, jacs, J)  # solve_panels overwrote it
    x, _, rank, _ = np.linalg.lstsq(J, -R, LSTSQ_RCOND)
    step[:] = x
    return rank > 0 and np.all(np.isfinite(x))


@njit(cache=True, nogil=True)
def amplitude_scale(Q, n, H):
    """The response amplitude the state error is measured against: the largest over the DOFs
    of sum_h |(a_h, b_h)|, the amplitude bound of the DOF's trigonometric polynomial (its
    amplitude exactly at one harmonic; the offset is left out, as time integration leaves it
    out of its response amplitude)."""
    nb = 2 * H + 1
    big = 0.0
    for i in range(n):
        acc = 0.0
        for h in range(1, H + 1):
            acc += math.hypot(Q[i * nb + 2 * h - 1], Q[i * nb + 2 * h])
        big = max(big, acc)
    return big


@njit(cache=True, nogil=True)
def step_size(step, Q, n, H):
    """The estimated relative state error of Q given its Newton step: max |step| over the
    Fourier coefficients relative to the response amplitude (amplitude_scale of Q, or of the
    step where Q is smaller: a start at rest). 0 for a zero step."""
    big = 0.0
    for i in range(step.shape[0]):
        big = max(big, abs(step[i]))
    if big == 0.0:
        return 0.0
    return big / max(amplitude_scale(Q, n, H), amplitude_scale(step, n, H), 1e-300)


@njit(cache=True, nogil=True)
def newton(sa, omega, H, Q, s0, tol, max_iter, condensed, out_c, info):
    """Newton with backtracking (Armijo on max |R|) on R(Q) = 0, in place on Q; each contact's
    loop starts from s0[j]. condensed: solve each step through the contact coordinates
    (condensed_solve) instead of the dense Jacobian. Converged when the Newton step from the
    current Q has step_size <= tol: that size estimates the relative error of Q, and the step
    (taken where the line search accepts it, whole near the solution) leaves a quadratically
    smaller one; a zero residual converges at once. info receives (Newton steps computed, the
    last step_size: the estimated relative state error, inf when none was computed); out_c the
    contacts' (work, stick share, slipped, s start) at the final Q. Returns converged."""
    W = sa.W
    k, n = W.shape[0], W.shape[1]
    nb = 2 * H + 1
    N = n * nb
    ws = workspace(n, k, H)
    R, R_try, Q_try, step = np.zeros(N), np.zeros(N), np.zeros(N), np.zeros(N)
    jacs, jacs_try = np.zeros((k, 2, nb, nb)), np.zeros((k, 2, nb, nb))
    out_try = np.zeros((k, OUT_C_COLUMNS))
    J = np.zeros((N, N)) if not condensed else np.zeros((1, 1))
    # the condensation's receptances, empty for the dense solve
    cws = condensed_workspace(n if condensed else 0, k if condensed else 0, H)
    residual(sa, omega, H, Q, s0, R, jacs, out_c, ws)
    norm = np.max(np.abs(R))
    it = 0
    size = 0.0 if norm == 0.0 else math.inf
    converged = norm == 0.0
    if condensed and not converged and not factor(sa, omega, H, cws):
        max_iter = 0
    while not converged and it < max_iter:
        it += 1
        if not _step(sa, omega, H, jacs, R, step, J, cws, condensed):
            break
        size = step_size(step, Q, n, H)
        lam, accepted = 1.0, False
        while lam > 0.0:
            Q_try[:] = Q + lam * step
            residual(sa, omega, H, Q_try, s0, R_try, jacs_try, out_try, ws)
            lam, accepted, norm_try = next_trial(R_try, norm, lam, size, tol)
        if accepted:
            Q[:] = Q_try
            R[:] = R_try
            jacs[:, :, :, :] = jacs_try
            out_c[:, :] = out_try
            norm = norm_try
        # a step within tol: Q is that close, whether or not the step was kept
        converged = size <= tol
        if not accepted:
            break
    info[0] = it
    info[1] = size
    return converged


@njit(cache=True, nogil=True)
def dof_extrema(Q, n, H, lo, hi):
    """(min, max) of every DOF's trigonometric polynomial, into lo and hi (length n)."""
    nb = 2 * H + 1
    for i in range(n):
        lo[i], hi[i] = extrema(Q[i * nb : (i + 1) * nb], H)


@njit(cache=True)
def extrema(U, H):
    """(min, max) of the trigonometric polynomial U: dense samples, refined by Newton."""
    N = 64 * max(H, 1)
    lo, hi = math.inf, -math.inf
    t_lo, t_hi = 0.0, 0.0
    for i in range(N):
        t = 2.0 * math.pi * i / N
        u = trig(U, H, t, 0)
        if u < lo:
            lo, t_lo = u, t
        if u > hi:
            hi, t_hi = u, t
    for which in range(2):
        t = t_lo if which == 0 else t_hi
        for _ in range(20):
            du = trig(U, H, t, 1)
            d2 = 0.0
            for h in range(1, H + 1):
                d2 -= h * h * (U[2 * h - 1] * math.cos(h * t) + U[2 * h] * math.sin(h * t))
            if d2 == 0.0:
                break
            dt = du / d2
            t -= dt
            if abs(dt) < 1e-14:
                break
        u = trig(U, H, t, 0)
        if which == 0:
            lo = min(lo, u)
        else:
            hi = max(hi, u)
    return lo, hi
