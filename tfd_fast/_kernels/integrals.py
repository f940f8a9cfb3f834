"""Exact period integrals along the exact trajectory of stepper.py.

Every integrand is a sum of products of two linear functionals of the augmented state Z:

    input      (f_re . v) COS - (f_im . v) SIN
    viscous    v . (C v)
    harmonic   x_resp COS,   x_resp SIN             (x_resp: the response DOF)
    friction   fn_j (r_j u_j'),  fn_j = F_U u_j + F_S s_j + F_1 ONE   per contact (joint.py)
    moments    fn_j ONE,  fn_j COS,  fn_j SIN                          per contact

Inside one combination of contact states Z(t0 + t) = sum_m coef[m] t^m (stepper.taylor), so each
factor is a polynomial a(t) = sum_m a_m t^m and a product a(t) b(t) has the coefficients
c_p = sum_{i+l=p} a_i b_l.

- A piece [0, tau] of a step split at transitions: the Gauss-Legendre rule of stepper.py
  (piece_integrals), exact to rounding for such integrands.
- A stretch of whole steps h between transitions, summed by the composite trapezoidal rule: the
  Euler-Maclaurin end sum S = sum_q B_2q / (2q) h^2q c_(2q-1) at each end, so that
  int = trapezoid + S(start) - S(end) (f^(2q-1) = (2q-1)! c_(2q-1)), computed here as the
  weighted sum sum_{i,l} a_i b_l w[i + l] over the factors' coefficients. The integrand is a sum of
  exponentials e^(mu t) with |mu h| <= 2 RHO_MAX = 1 < 2 pi (stepper.steps_per_period), where the
  series converges by a factor (|mu h| / 2 pi)^2 <= 0.026 per term; END_TERMS terms leave
  < 1e-16 of one step's integral. A stretch costs two end sums, not work per step.

The factors are held in a table P (integral_table), row m their coefficient m scaled by h^m, so
that nothing overflows whatever the time unit; the weights absorb the rest.
"""

import numpy as np
from numba import njit

from .joint import force_coeffs, partner, slip_rates

# integrands (columns of stepper's ints rows): input, viscous, x cos, x sin of the response DOF,
# then friction per contact, then per contact the moments of its force: fn_j, fn_j cos, fn_j sin
# (its mean and first harmonic; a 2D contact's normal force N - n0 from its normal row's)
I_EIN, I_EVISC, I_HC, I_HS = range(4)
N_FIXED_INT = 4
N_MOMENTS = 3

# columns of the factor table P (row m: Taylor order m): the weight w[m], f_re . v, f_im . v,
# COS, SIN, x_resp, then per contact fn_j and r_j u_j', then the n velocities and the n entries
# of C v
P_W, P_FRE, P_FIM, P_COS, P_SIN, P_X = range(6)
P_CONTACTS = 6
# Euler-Maclaurin end sums: B_2q / (2q) for q = 1..END_TERMS (Bernoulli numbers B_2q)
END_WEIGHTS = np.array(
    [
        1.0 / 12.0,
        -1.0 / 120.0,
        1.0 / 252.0,
        -1.0 / 240.0,
        1.0 / 132.0,
        -691.0 / 32760.0,
        1.0 / 12.0,
        -3617.0 / 8160.0,
        43867.0 / 14364.0,
        -174611.0 / 6600.0,
    ]
)
END_TERMS = END_WEIGHTS.shape[0]


@njit(cache=True)
def integral_table(n, k, terms):
    """The factor table P for n DOFs, k contacts and up to ``terms`` Taylor coefficients."""
    return np.zeros((2 * terms, P_CONTACTS + 2 * k + 2 * n))


@njit(cache=True, _nrt=False)
def stretch_moved(z, z_start):
    """Whether the stretch from z_start to z has any step in it: an empty stretch (a split step
    right after another) has no trapezoid and no end correction."""
    for c in range(z.shape[0]):
        if z_start[c] != z[c]:
            return True
    return False


@njit(cache=True, _nrt=False, inline="always")
def factors(coef, nt, dt, modes, ks, resp, P):
    """Rows m < nt of P: the factors of the integrands as polynomials in t / dt, from the
    Taylor coefficients coef[:nt] of Z (ks: the kernel arrays of stepper.py)."""
    W, cp, C, f_re, f_im = ks.W, ks.cp, ks.C, ks.f_re, ks.f_im
    n = f_re.shape[0]
    k = W.shape[0]
    nd = 2 * n + k
    iv, icv = P_CONTACTS + 2 * k, P_CONTACTS + 2 * k + n
    power = 1.0
    for m in range(nt):
        fre = 0.0
        fim = 0.0
        for i in range(n):
            fre += f_re[i] * coef[m, n + i]
            fim += f_im[i] * coef[m, n + i]
            cv = 0.0
            for c in range(n):
                cv += C[i, c] * coef[m, n + c]
            P[m, iv + i] = power * coef[m, n + i]
            P[m, icv + i] = power * cv
        P[m, P_FRE] = power * fre
        P[m, P_FIM] = power * fim
        P[m, P_COS] = power * coef[m, nd + 1]
        P[m, P_SIN] = power * coef[m, nd + 2]
        P[m, P_X] = power * coef[m, resp]
        for j in range(k):
            f_u, f_s, f_1, f_v = force_coeffs(modes[j], cp[j])
            r, r_v = slip_rates(modes[j], cp[j])
            u = 0.0
            ud = 0.0
            for c in range(n):
                u += W[j, c] * coef[m, c]
                ud += W[j, c] * coef[m, n + c]
            P[m, P_CONTACTS + 2 * j] = power * (f_u * u + f_s * coef[m, 2 * n + j] + f_1 * coef[m, nd])
            P[m, P_CONTACTS + 2 * j + 1] = power * r * ud
            if f_v != 0.0 or r_v != 0.0:
                # a 2D tangential row: its force and slip rate follow its partner's v
                p = partner(j, cp[j])
                v = 0.0
                vd = 0.0
                for c in range(n):
                    v += W[p, c] * coef[m, c]
                    vd += W[p, c] * coef[m, n + c]
                P[m, P_CONTACTS + 2 * j] += power * f_v * v
                P[m, P_CONTACTS + 2 * j + 1] += power * r_v * vd
        power *= dt


@njit(cache=True, _nrt=False, inline="always")
def weighted_sums(P, nt, n_w, n, k, out, io):
    """out[io, integrand] = sum over i, l < nt with i + l < n_w odd of a_i b_l w[i + l] for
    each integrand's factors (a, b) in P, weights w in column P_W (the even i + l weigh 0).
    One pass over the pairs (i, l) for every integrand."""
    iv, icv = P_CONTACTS + 2 * k, P_CONTACTS + 2 * k + n
    ein = 0.0
    hc = 0.0
    hs = 0.0
    visc = 0.0
    mom = N_FIXED_INT + k
    for c in range(N_FIXED_INT, mom + N_MOMENTS * k):
        out[io, c] = 0.0
    for i in range(min(nt, n_w)):
        fre, fim, x = P[i, P_FRE], P[i, P_FIM], P[i, P_X]
        for l in range((i + 1) % 2, min(nt, n_w - i), 2):
            w = P[i + l, P_W]
            cs, sn = w * P[l, P_COS], w * P[l, P_SIN]
            ein += fre * cs - fim * sn
            hc += x * cs
            hs += x * sn
            vcv = 0.0
            for c in range(n):
                vcv += P[i, iv + c] * P[l, icv + c]
            visc += w * vcv
            for j in range(k):
                fn = w * P[i, P_CONTACTS + 2 * j]
                out[io, N_FIXED_INT + j] += fn * P[l, P_CONTACTS + 2 * j + 1]
                m = mom + N_MOMENTS * j
                if l == 0:  # ONE is the constant polynomial
                    out[io, m] += fn
                out[io, m + 1] += fn * P[l, P_COS]
                out[io, m + 2] += fn * P[l, P_SIN]
    out[io, I_EIN] = ein
    out[io, I_EVISC] = visc
    out[io, I_HC] = hc
    out[io, I_HS] = hs


@njit(cache=True, _nrt=False, inline="always")
def end_sums(coef, nt, h, modes, ks, resp, P, out, io):
    """out[io]: the Euler-Maclaurin end sum S = sum_q B_2q / (2q) h^2q f^(2q-1) / (2q-1)! of every
    integrand at the point whose Taylor coefficients are coef[:nt] (trapezoid + S(start) - S(end)
    is the exact integral over a stretch of whole steps h)."""
    n = ks.MinvK.shape[0]
    k = ks.W.shape[0]
    factors(coef, nt, h, modes, ks, resp, P)
    n_w = 2 * END_TERMS
    for q in range(END_TERMS):
        P[2 * q, P_W] = 0.0
        P[2 * q + 1, P_W] = END_WEIGHTS[q] * h
    weighted_sums(P, nt, n_w, n, k, out, io)
