"""An independent one-term harmonic balance check (slow is fine): the joint force of
x = B + A cos(phi) by brute force (the elastic-predictor-and-clip rule on a fine sample grid,
two periods, the second kept), and the amplitude as a scalar root of the balance equation with
B from the static equation. Shares no code with tfd_fast."""

import math

import numpy as np
from numba import njit
from scipy.optimize import brentq

SAMPLES = 200_000


@njit(cache=True)
def sampled_force(A, B, kd, mu_n0, mu_gamma, n):
    """(mean, cos, sin) Fourier coefficients of fn along u = B + A cos(phi), phi from 0."""
    s = 0.0
    fn = 0.0
    c0 = c1 = s1 = 0.0
    for i in range(2 * n):
        phi = 2.0 * math.pi * i / n
        u = B + A * math.cos(phi)
        limit = max(0.0, mu_n0 + mu_gamma * kd * u)
        trial = kd * (u - s)
        if trial > limit:
            fn = limit
            s = u - fn / kd
        elif trial < -limit:
            fn = -limit
            s = u - fn / kd
        else:
            fn = trial
        if i >= n:
            c0 += fn
            c1 += fn * math.cos(phi)
            s1 += fn * math.sin(phi)
    return c0 / n, 2.0 * c1 / n, 2.0 * s1 / n


def one_term(m, c, k, f0, kd, mu_n0, mu_gamma, omega, A_guess):
    """The one-term amplitude A near A_guess (and B): A is a root of
    ((k - m w^2) A + a_f)^2 + (c w A - b_f)^2 = f0^2, B of k B + F0(A, B) = 0."""

    def offset(A):
        def g(B):
            return k * B + sampled_force(A, B, kd, mu_n0, mu_gamma, SAMPLES)[0]

        lo, hi = -A - 10.0, A + 10.0
        return brentq(g, lo, hi, xtol=1e-13) if g(lo) * g(hi) < 0 else 0.0

    def balance(A):
        B = offset(A)
        _, a_f, b_f = sampled_force(A, B, kd, mu_n0, mu_gamma, SAMPLES)
        return ((k - m * omega**2) * A + a_f) ** 2 + (c * omega * A - b_f) ** 2 - f0**2

    for width in (1e-4, 1e-3, 1e-2, 5e-2):
        lo, hi = A_guess * (1 - width), A_guess * (1 + width)
        if balance(lo) * balance(hi) < 0:
            A = brentq(balance, lo, hi, xtol=1e-12 * A_guess)
            return A, offset(A)
    return math.nan, math.nan


@njit(cache=True)
def _sampled_contact(U, H, kd, mu_n0, mu_gamma, n, out):
    """Fourier coefficients (tfd layout: mean, cos 1, sin 1, ...) of the joint force along the
    trigonometric polynomial U, by the elastic-predictor-and-clip rule on n samples a period,
    two periods from rest, the second kept (rectangle rule)."""
    s = 0.0
    out[:] = 0.0
    for i in range(2 * n):
        phi = 2.0 * math.pi * i / n
        u = U[0]
        for h in range(1, H + 1):
            u += U[2 * h - 1] * math.cos(h * phi) + U[2 * h] * math.sin(h * phi)
        limit = max(0.0, mu_n0 + mu_gamma * kd * u)
        fn = kd * (u - s)
        if fn > limit:
            fn = limit
            s = u - fn / kd
        elif fn < -limit:
            fn = -limit
            s = u - fn / kd
        if i >= n:
            out[0] += fn / n
            for h in range(1, H + 1):
                out[2 * h - 1] += 2.0 * fn * math.cos(h * phi) / n
                out[2 * h] += 2.0 * fn * math.sin(h * phi) / n


def sampled_balance(M, C, K, force, W, params, omega, H, Q, samples=SAMPLES):
    """The harmonic balance residual of M q'' + C q' + K q + W^T fn(W q) = Re(force e^{i wt})
    for Q (n x (2H+1), rows [mean, a_1, b_1, ...], q = mean + sum a_h cos + b_h sin), with every
    contact's force sampled (no code shared with tfd_fast): the linear part in complex form."""
    n = M.shape[0]
    Q = np.asarray(Q).reshape(n, 2 * H + 1)
    R = np.zeros_like(Q)
    R[:, 0] = K @ Q[:, 0]
    for h in range(1, H + 1):
        z = Q[:, 2 * h - 1] - 1j * Q[:, 2 * h]  # q_h = Re(z e^{i h theta})
        f = (K - (h * omega) ** 2 * M + 1j * h * omega * C) @ z
        R[:, 2 * h - 1], R[:, 2 * h] = f.real, -f.imag
    R[:, 1] -= np.real(force)
    R[:, 2] += np.imag(force)
    U = W @ Q
    coef = np.zeros(2 * H + 1)
    for j, (kd, mu_n0, mu_gamma) in enumerate(np.asarray(params)[:, :3]):  # the Jenkins columns
        _sampled_contact(np.ascontiguousarray(U[j]), H, kd, mu_n0, mu_gamma, samples, coef)
        R += np.outer(W[j], coef)
    return R.reshape(-1)


def sampled_contact_force(U, H, kd, mu_n0, mu_gamma, samples=SAMPLES):
    """The Fourier coefficients (mean, cos 1, sin 1, ...) of one contact's force along the
    trigonometric polynomial U, sampled (_sampled_contact)."""
    out = np.zeros(2 * H + 1)
    _sampled_contact(np.ascontiguousarray(U, dtype=float), H, kd, mu_n0, mu_gamma, samples, out)
    return out
