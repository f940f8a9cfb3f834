"""Stability of a harmonic-balance solution by Hill's method.

A disturbance p(t) e^{lambda t} of the periodic solution, p with the solution's period and the
same Fourier layout as the unknowns (per DOF: mean, cos 1, sin 1, ..., cos H, sin H of
theta = omega t), obeys the linearised balance

    (J + lambda A1 + lambda^2 A2) P = 0,   A1 = 2 M (x) D + C (x) I,   A2 = M (x) I,

J the harmonic-balance Jacobian dR/dQ at the solution (the contacts' exact AFT Jacobians
included), D the time derivative d/dt on one DOF's coefficients (omega h [[0, 1], [-1, 0]] on
harmonic h) and (x) the Kronecker product in the unknowns' DOF-major order. The quadratic
eigenproblem has 2 n (2H + 1) roots: the 2 n Floquet exponents of the solution and their copies
shifted by i h omega. The exponents are the 2 n roots closest to the real axis (Lazarus and
Thomas 2010): the contacts' Jacobians are those of periodic disturbances (a stick's slip s is
set at the last turning point; a disturbance e^{lambda t} would scale it by e^{-lambda dt}),
exact as lambda -> 0, so the copy of smallest |lambda| is the one they describe best; the rule
that picks the eigenvectors lowest in the harmonics instead gave 0.890 where the period map
gives 0.809 on a slipping blade. A mode above about H omega has no copy near the axis (the
truncation does not shift it that far): pick H with H omega above the modes that matter. The
largest |Floquet multiplier| is exp(2 pi max Re(lambda) / omega), the number time integration
reports as ``floquet`` from its period map; tests/test_hill.py checks the two against each
other.
"""

from __future__ import annotations

import math

import numpy as np

# the dense eigenproblem has 2 N unknowns (N = n (2H + 1)) and costs about (2 N)^3: above this N
# the stability is not computed (None)
HILL_MAX_UNKNOWNS = 400
# an exponent within this share of omega of Im = omega/2 is on the edge of the fundamental strip
# (the truncation moves it off by 2e-6 at H = 15 on a stop, tests/test_gap.py),
# and its conjugate within this share of its size the same multiplier (_fundamental)
EDGE_RTOL = 1e-3
PAIR_RTOL = 1e-9
# a multiplier within this share of 1 is neutral, not growing (time integration's margin, the
# kernels' UNSTABLE_MARGIN): a stuck joint's offset or a free DOF's position has multiplier 1
STABLE_MARGIN = 1e-6


def derivative_operator(omega, H):
    """d/dt on one DOF's Fourier coefficients (mean, cos 1, sin 1, ...): (2H + 1) square."""
    nb = 2 * H + 1
    D = np.zeros((nb, nb))
    for h in range(1, H + 1):
        D[2 * h - 1, 2 * h] = h * omega
        D[2 * h, 2 * h - 1] = -h * omega
    return D


def floquet_exponents(M, C, J, omega, H):
    """The 2 n Floquet exponents (complex, 1/time) of the periodic solution whose
    harmonic-balance Jacobian at omega is J (n (2H + 1) square, DOF-major)."""
    n, nb = M.shape[0], 2 * H + 1
    N = n * nb
    eye = np.eye(nb)
    A1 = np.kron(2.0 * M, derivative_operator(omega, H)) + np.kron(C, eye)
    Minv = np.kron(np.linalg.inv(M), eye)
    companion = np.zeros((2 * N, 2 * N))
    companion[:N, N:] = np.eye(N)
    companion[N:, :N] = -Minv @ J
    companion[N:, N:] = -Minv @ A1
    lam = np.linalg.eigvals(companion)
    return _fundamental(lam[np.argsort(np.abs(lam.imag), kind="stable")], omega, 2 * n)


def _fundamental(lam, omega, count):
    """The first ``count`` exponents of ``lam`` (sorted by |Im|) that are distinct modulo
    i omega. An exponent on the strip's edge, Im = +-omega/2 (a real negative multiplier: a
    period-doubling), appears as a conjugate pair sigma +- i omega/2 that is one multiplier
    (the two differ by i omega); counted twice it would push the other exponent of the edge out
    (a 1-DOF stop: both pairs at +-omega/2, the growing one left out, 0.37 for 1.81)."""
    chosen = []
    for lam_i in lam:
        if len(chosen) == count:
            break
        on_edge = abs(abs(lam_i.imag) - 0.5 * omega) <= EDGE_RTOL * omega
        if on_edge and any(abs(c - np.conj(lam_i)) <= PAIR_RTOL * (abs(lam_i) + omega) for c in chosen):
            continue
        chosen.append(lam_i)
    return np.array(chosen)


def largest_multiplier(M, C, J, omega, H):
    """The largest |Floquet multiplier| over one period, exp(2 pi max Re(lambda) / omega); None
    where the eigenproblem is too large (HILL_MAX_UNKNOWNS) or not finite."""
    if M.shape[0] * (2 * H + 1) > HILL_MAX_UNKNOWNS or not np.all(np.isfinite(J)):
        return None
    lam = floquet_exponents(M, C, J, omega, H)
    return math.exp(2.0 * math.pi * float(np.max(lam.real)) / omega)


def is_stable(floquet):
    """True where no disturbance grows (the largest |multiplier| at most 1 + STABLE_MARGIN),
    False where one does, None where the multiplier is not known."""
    if floquet is None or not math.isfinite(floquet):
        return None
    return floquet <= 1.0 + STABLE_MARGIN
