"""Steps that do not follow the highest mode (issue 27 item 1): a hierarchy of step sizes.

A stiff model (an FE beam in SI: modes 10^4 to 10^6 times faster than the first) needs
h * rate <= stepper.RHO_MAX for the Taylor series that locate transitions and turning points,
millions of steps a period, although the step matrix is exact at any step. Here the period is
cut into a coarse grid (stepper.step_grid: about COARSE_STEPS steps) and every combination of
contact states keeps, besides its fine step matrix exp(A h), the matrices of the steps 2^p h
(levels p = 1..P, by squaring) with what their whole steps need exactly:

- the period integrals as linear forms of the step's start state: the rows
  a' int e^(i omega t) e^(At) dt and a' int e^(At) dt (a the force's, the response DOF's and
  the contact forces' functionals), from the fine step by Gauss-Legendre (exact to rounding
  there: |mu h| <= 1) and doubled level by level ([0, 2 tau] = [0, tau] + e^(A tau) moved
  [0, tau]); the friction work from the end states (a constant slip force), the viscous loss
  from the step's energy balance (stepper.coarse_integrals);
- the eigen decomposition A = V diag(lam) V^-1, which splits the motion over a step of
  level p into a slow part (|lam| 2^p h <= RHO_MAX, smooth on the step as the fine step's whole
  motion is on its own) and a fast part whose size over the step is bounded by
  sum |c . V_i| |y_i| max(1, |e^(lam_i tau)|) (y = V^-1 z).

A step of level p is taken whole where the bound certifies it (certify): every leave
condition's slow part, moved out by twice the bound of its fast part, stays inside at both ends
and passes the fine step's graze screen (may_graze); in a period whose integrals are read, no
DOF's slow velocity changes sign inside it and every DOF either moves monotonically over it (its
slow velocity, less its chord's dip, outruns its fast part's) or has a fast part below EXT_RTOL
of its size. Otherwise its two halves are tried at level p - 1, down to the fine step, where a
transition or turning point is located exactly as before. A transition therefore costs about
2 P steps, and a high mode that moves a contact by less than its distance to the limit causes
no split. Nothing is read from the decomposition: it only bounds.

A combination whose decomposition is not regular (a free mass while a contact slips, the
forcing at a natural frequency) or too ill-conditioned (COND_MAX), or whose friction work is
not linear in the state over a step (a slip force that moves with u, s or v: mu_gamma, a
Contact2D slipping), keeps the fine step (its level flag 0).
"""

import math

import numpy as np
from numba import njit

# the least steps a period of the coarse grid; finer grids (a stiff model) get levels only above
# LEVELS_FROM fine steps, where they pay: measured (a point from rest, fine grid against levels),
# the FE beam with stiffness-proportional damping 0.8x at 3,253 fine steps, 1.8x at 10,358, 3.7x
# at 25,021; with modal damping (its fast modes ring after every transition, so fewer coarse
# steps certify) 0.18-0.59x at 9,904 (0.1-2 %), 0.89-1.6x at 26,102, 1.8-3x at 49,967. The
# paper's models (under 2048) keep their single grid bit for bit.
COARSE_STEPS = 256
LEVELS_FROM = 16384
# the decomposition, which only bounds (no result is read from it), is used up to this
# condition number of V (equilibrated), its y = V^-1 z good to about cond * eps, which the
# bounds add (certify's noise). Clusters of nearly equal eigenvalues make it large without
# making the bound unsafe: their modes' |V_i y_i| overstate what their sum moves (an FE beam's
# overdamped high modes all near -omega_1 / (2 zeta) under stiffness-proportional damping:
# 1.6e8 on 8 elements, 4e10 on 40)
COND_MAX = 1e12
EPS = 2.0**-52
# the fast part's bound, times this, must clear a leave condition's slow part: the bound is
# computed from eigenvectors accurate to cond * eps, and a graze is screened at the fine step's
# quarter-slope margin
BOUND_SAFETY = 2.0
# a whole step of level > 0 widens a DOF's range by its ends: the fast part may put the range
# up to twice its bound beyond them, accepted below this share of the DOF's scale (the
# amplitudes' 1e-8 of issue 27)
EXT_RTOL = 1e-9


@njit(cache=True, _nrt=False, inline="always")
def may_graze(ga, gb, ma, mb):
    """Could g, inside at both ends of a step (ga, gb <= 0) with slopes*h ma, mb, have poked
    outside in between? A cheap screen: the maximum of the quadratic through the end slopes,
    with a margin of a quarter of the slopes (the cubic term it misses is of relative size
    omega h, a few per cent)."""
    if ma <= 0.0 or mb >= 0.0:
        return False
    t_star = ma / (ma - mb)
    return ga + 0.5 * ma * t_star > -0.25 * (ma - mb)


@njit(cache=True)
def level_sizes(n_fine, n_min):
    """(n_coarse, P): the step grid of a period that needs ``n_fine`` fine steps (rate * h <=
    RHO_MAX): where that is at most LEVELS_FROM, the single grid (n_fine, 0); else
    max(n_min, COARSE_STEPS) coarse steps of 2^P fine steps each, 2^P the least power of two
    that makes them no longer than the fine step."""
    if n_fine <= LEVELS_FROM:
        return n_fine, 0
    n_coarse = max(n_min, COARSE_STEPS)
    p = 0
    while (n_coarse << p) < n_fine:
        p += 1
    return n_coarse, p


@njit(cache=True)
def norm1(M):
    """The largest column sum of |M| (complex)."""
    best = 0.0
    for c in range(M.shape[1]):
        s = 0.0
        for r in range(M.shape[0]):
            s += abs(M[r, c])
        best = max(best, s)
    return best


@njit(cache=True)
def equilibrated_condition(V, Vi):
    """The 1-norm condition number of V with its rows, then its columns, scaled to a largest
    entry of 1: how far y = V^-1 z can be trusted whatever the states' units (V's columns mix
    displacements with velocities some 10^6 times larger in a stiff model)."""
    D = V.shape[0]
    rs = np.zeros(D)
    for r in range(D):
        for c in range(D):
            rs[r] = max(rs[r], abs(V[r, c]))
    cs = np.zeros(D)
    for c in range(D):
        for r in range(D):
            cs[c] = max(cs[c], abs(V[r, c]) / rs[r])
    Ve = np.empty_like(V)
    Vie = np.empty_like(Vi)
    for r in range(D):
        for c in range(D):
            Ve[r, c] = V[r, c] / (rs[r] * cs[c])
            # the inverse of diag(1/rs) V diag(1/cs) is diag(cs) V^-1 diag(rs)
            Vie[r, c] = Vi[r, c] * cs[r] * rs[c]
    return norm1(Ve) * norm1(Vie)


@njit(cache=True)
def level_zero_forms(PhiG, weights, nodes, h, omega, Fa, k):
    """The fine step's forms by Gauss-Legendre on exp(A t) at its nodes (PhiG[g] = exp(A t_g),
    D x D): the harmonic rows int (a . z) e^(i omega t) of the functionals Fa (their real and
    imaginary parts), and the plain rows int (a . z) of the contact forces (Fa rows 3..3+k)."""
    D = PhiG.shape[1]
    nr = Fa.shape[0]
    R_re = np.zeros((nr, D))
    R_im = np.zeros((nr, D))
    R0 = np.zeros((k, D))
    for g in range(nodes.shape[0]):
        w = weights[g] * h
        t = nodes[g] * h
        FP = np.dot(Fa, PhiG[g])
        R_re += (w * math.cos(omega * t)) * FP
        R_im += (w * math.sin(omega * t)) * FP
        R0 += w * FP[3 : 3 + k]
    return R_re, R_im, R0


@njit(cache=True)
def build_levels(slot, lv, Phi0, PhiG, A, Fa, Gv, weights, nodes, h, omega, n, k, nd, linear_work, rho):
    """Fill the level arrays ``lv`` (stepper.new_cache) of one slot from the fine step matrix
    Phi0 (D x D), exp(A t) at the Gauss-Legendre nodes PhiG, A itself, the
    functionals Fa (f_re . v, f_im . v, q_resp, fn_j) and the leave conditions' vectors Gv
    (2k x D). linear_work: every slipping contact's force is constant (its friction work over a
    step follows from the end states)."""
    LPhi, LRre, LRim, LR0, Lam, LV, LVi, LGam, Ldec, Lnf, Lok, Lnoise = lv[:12]
    LaV, LaGam, Lmdec = lv[13:16]
    P = LPhi.shape[1]
    R_re, R_im, R0 = level_zero_forms(PhiG, weights, nodes, h, omega, Fa, k)
    Phi = Phi0.copy()
    tau = h
    for p in range(P):
        # [0, 2 tau] = [0, tau] + [tau, 2 tau], the second the first moved by exp(A tau) (and the
        # forcing's phase by omega tau)
        c, s = math.cos(omega * tau), math.sin(omega * tau)
        Re_P = np.dot(R_re, Phi)
        Im_P = np.dot(R_im, Phi)
        R_re = R_re + c * Re_P - s * Im_P
        R_im = R_im + s * Re_P + c * Im_P
        R0 = R0 + np.dot(R0, Phi)
        Phi = np.dot(Phi, Phi)
        tau *= 2.0
        LPhi[slot, p] = Phi[:nd]
        LRre[slot, p] = R_re
        LRim[slot, p] = R_im
        LR0[slot, p] = R0
    lam, V, regular = eigen_basis(A, n, nd, omega)
    order = np.argsort(-np.abs(lam))
    lam = lam[order]
    V = np.ascontiguousarray(V[:, order])
    Vi = np.linalg.inv(V)
    cond = equilibrated_condition(V, Vi)
    Lok[slot] = 1 if (regular and linear_work and np.isfinite(cond) and cond <= COND_MAX) else 0
    Lnoise[slot] = cond * EPS
    Lam[slot] = lam
    LV[slot] = V
    LVi[slot] = Vi
    LGam[slot] = np.dot(Gv.astype(np.complex128), V)
    # the magnitudes the bounds sum (certify), taken once
    LaV[slot] = np.abs(V)
    LaGam[slot] = np.abs(LGam[slot])
    tau = h
    for p in range(P + 1):
        nf = 0
        for i in range(lam.shape[0]):
            Ldec[slot, p, i] = np.exp(lam[i] * tau)
            Lmdec[slot, p, i] = max(1.0, abs(Ldec[slot, p, i]))
            if abs(lam[i]) * tau > rho:
                nf += 1
        Lnf[slot, p] = nf
        tau *= 2.0


@njit(cache=True)
def eigen_basis(A, n, nd, omega):
    """(lam, V, regular): eigenvalues and eigenvectors of the augmented A (D x D), built from
    the structure's own block (q, v: LAPACK's eig of 2n x 2n) so that the repeated eigenvalues
    of the other states stay apart exactly: a slip s_j that A feeds (s' = r w . v) but that
    feeds nothing is e_s with lam 0; an input (a stuck s_j, ONE: lam 0; the forcing COS -+ i
    SIN: lam +-i omega) is that state plus the structure's response to it, (lam - A11)^-1 A12;
    a structural mode carries the slips it feeds, A21 x / lam. regular: False where the
    structure's block has a zero eigenvalue (a free mass: defective with the slips it feeds),
    a state both feeds and is fed, or an input's lam is an eigenvalue of the block."""
    D = A.shape[0]
    m = 2 * n
    A11 = np.ascontiguousarray(A[:m, :m]).astype(np.complex128)
    lam = np.zeros(D, np.complex128)
    V = np.zeros((D, D), np.complex128)
    regular = True
    mu, X = np.linalg.eig(A11)
    fed = np.zeros(D, np.bool_)
    feeds = np.zeros(D, np.bool_)
    for j in range(m, nd):
        for c in range(m):
            if A[j, c] != 0.0:
                fed[j] = True
            if A[c, j] != 0.0:
                feeds[j] = True
        regular = regular and not (fed[j] and feeds[j])
    for c in range(m):
        if A[c, nd] != 0.0:
            feeds[nd] = True
        if A[c, nd + 1] != 0.0 or A[c, nd + 2] != 0.0:
            feeds[nd + 1] = True
            feeds[nd + 2] = True
    scale = 0.0
    for i in range(m):
        scale = max(scale, abs(mu[i]))
    for i in range(m):
        lam[i] = mu[i]
        if abs(mu[i]) <= 1e-13 * scale:
            regular = False
        for r in range(m):
            V[r, i] = X[r, i]
        for j in range(m, nd):
            if fed[j] and mu[i] != 0.0:
                acc = 0j
                for c in range(m):
                    acc += A[j, c] * X[c, i]
                V[j, i] = acc / mu[i]
    # the other states: lam and the state's unit (COS -+ i SIN for the forcing)
    for c in range(m, D):
        V[c, c] = 1.0
    lam[nd + 1] = 1j * omega
    lam[nd + 2] = -1j * omega
    V[nd + 2, nd + 1] = -1j
    V[nd + 1, nd + 2] = 1.0
    V[nd + 2, nd + 2] = 1j
    V[nd + 1, nd + 1] = 1.0
    for c in range(m, D):
        if not feeds[c]:
            continue
        # the structure's response to the input: (lam - A11) x = A12 e
        rhs = np.zeros(m, np.complex128)
        for r in range(m):
            for l in range(m, D):
                rhs[r] += A[r, l] * V[l, c]
        Mx = -A11.copy()
        for r in range(m):
            Mx[r, r] += lam[c]
        for i in range(m):
            if abs(mu[i] - lam[c]) <= 1e-13 * max(scale, abs(lam[c])):
                regular = False
        if not regular:
            break
        x = np.linalg.solve(Mx, rhs)
        for r in range(m):
            V[r, c] = x[r]
        if lam[c] != 0.0:
            for j in range(m, nd):
                if fed[j]:
                    acc = 0j
                    for l in range(m):
                        acc += A[j, l] * x[l]
                    V[j, c] = acc / lam[c]
    return lam, V, regular


@njit(cache=True)
def certify(Z, znew, gm, y, w, lv, slot, p, n, k, h, omega, acc, qmax, qmin, ranges):
    """0 if the whole step of level p (length h) of the table's ``slot`` (its level arrays
    ``lv``: build_levels) from Z to znew can be taken: no contact can have left its state (else
    1); where the DOFs' ranges are read (``ranges``: a period whose integrals are read), also no
    DOF's slow part turns inside it (else 2) and every DOF's range over it is its ends' (it
    moves monotonically) or within 2 EXT_RTOL of its scale of them (else 3). Newton's other
    periods read the ranges only as the residual's scale, to which the ends' range is as good
    (within (omega h)^2 / 8). gm: the leave conditions (rows 0, 1) and their rates times h
    (rows 2, 3) at Z and znew; y (2 x D, complex), w (D): scratch for the modal coordinates
    (modal_coordinates). The decomposition's relative error (cond * eps, the slot's noise)
    widens every bound. The ranges are the caller's to widen by znew."""
    V, Vi, lam, Gam = lv[5][slot], lv[6][slot], lv[4][slot], lv[7][slot]
    dec, nf, noise = lv[8][slot, p], lv[9][slot, p], lv[11][slot]
    aV, aGam, mdec = lv[13][slot], lv[14][slot], lv[15][slot, p]
    # only the fast modes' coordinates enter, but where a DOF's range needs its slow part
    modal_coordinates(Z, Vi, dec, mdec, y, w, 0, nf)
    for e in range(2 * k):
        f0 = 0.0
        f1 = 0.0
        r0 = 0.0
        r1 = 0.0
        bound = 0.0
        for i in range(nf):
            a = Gam[e, i] * y[0, i]
            b = Gam[e, i] * y[1, i]
            f0 += a.real
            f1 += b.real
            r0 += (a * lam[i]).real
            r1 += (b * lam[i]).real
            bound += aGam[e, i] * w[i]
        bound = BOUND_SAFETY * bound * (1.0 + noise)
        gs0 = gm[0, e] - f0 + bound
        gs1 = gm[1, e] - f1 + bound
        if gs0 > 0.0 or gs1 > 0.0 or may_graze(gs0, gs1, gm[2, e] - h * r0, gm[3, e] - h * r1):
            return 1
    if not ranges:
        return 0
    slow_known = False
    for q in range(n):
        bound = 0.0
        v_bound = 0.0
        v0 = Z[n + q]
        v1 = znew[n + q]
        for i in range(nf):
            bound += aV[q, i] * w[i]
            v_bound += aV[n + q, i] * w[i]
            v0 -= (V[n + q, i] * y[0, i]).real
            v1 -= (V[n + q, i] * y[1, i]).real
        scale = dof_scale(acc, qmax, qmin, Z, znew, n, q, omega)
        # a turning point of the slow part (or one the decomposition's noise on the fast part
        # may hide): located at the fine step, exactly
        margin = BOUND_SAFETY * noise * v_bound
        if v0 * v1 <= 0.0 or min(abs(v0), abs(v1)) <= margin:
            return 2
        if bound * (1.0 + noise) > EXT_RTOL * scale:
            if not slow_known:
                modal_coordinates(Z, Vi, dec, mdec, y, w, nf, Z.shape[0])
                slow_known = True
            if not moves_monotonically(aV, w, lam, nf, n, q, h, v0, v1, v_bound, noise):
                return 3
    return 0


@njit(cache=True, _nrt=False, inline="always")
def modal_coordinates(Z, Vi, dec, mdec, y, w, lo, hi):
    """For the modes lo..hi - 1: y[0] = (V^-1 Z)_i, y[1] = y[0] e^(lam_i h) (the step's end),
    w = |y_i| max(1, |e^(lam_i h)|), the mode's largest size over the step."""
    D = Z.shape[0]
    for i in range(lo, hi):
        acc_y = 0j
        for c in range(D):
            acc_y += Vi[i, c] * Z[c]
        y[0, i] = acc_y
        y[1, i] = acc_y * dec[i]
        w[i] = abs(acc_y) * mdec[i]


@njit(cache=True, _nrt=False, inline="always")
def moves_monotonically(aV, w, lam, nf, n, q, h, v0, v1, v_bound, noise):
    """Whether DOF q's velocity keeps its sign over the step of length h, so that its range
    over the step is its ends' whatever its fast part (a ringing mode rings for many coarse steps
    after a transition; its share of the DOF is above EXT_RTOL for most of them, but moves it
    monotonically wherever the slow velocity outruns it). v0, v1: the slow part's velocity at the
    ends (of one sign), v_bound: the fast part's velocity bound over the step, w the modes' sizes
    (modal_coordinates, the slow ones' too). The slow velocity lies within its chord's dip of
    the chord: h^2 / 8 max |v_s''|, and v_s'' = sum lam_i^2 V_i y_i e^(lam_i t) over the slow
    modes."""
    dip = 0.0
    for i in range(nf, aV.shape[1]):
        dip += (lam[i].real ** 2 + lam[i].imag ** 2) * h * h * aV[n + q, i] * w[i]
    dip *= 0.125 * (1.0 + noise)
    return min(abs(v0), abs(v1)) - dip > BOUND_SAFETY * (1.0 + 2.0 * noise) * v_bound


@njit(cache=True, _nrt=False, inline="always")
def dof_scale(acc, qmax, qmin, Z, znew, n, q, omega):
    """The size of DOF q: its range so far, or what a motion at omega through either end
    would have as its amplitude (the range is empty at the period's start)."""
    return max(
        acc[qmax + q] - acc[qmin + q],
        math.hypot(Z[q], Z[n + q] / omega),
        math.hypot(znew[q], znew[n + q] / omega),
    )
