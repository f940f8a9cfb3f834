"""Continuation of a harmonic-balance curve: one bordered corrector for every branch.

The curve R(q, omega) = 0 is followed in the scaled unknowns z = (q / Q, omega / W). At a point
z_c with unit tangent t, the corrector solves the bordered system

    R(q, omega) = 0,   t . (z - z_pred) = 0

by Newton from a predictor z_pred (z_c + s t): regular at a fold, where the Jacobian of R alone
is singular. hbm_branch (predictor steps along t with step control) and the peak refinement on
the arc (design.peak: hyperplanes across the branch at a maximum next to a fold) both use it,
as tmdsimpy's Continuation serves any residual.
"""

from __future__ import annotations

import math

import numpy as np

from tfd_fast._kernels import hbm as _k


def bordered_error(dq, q, d_omega, omega, n, H):
    """The estimated relative state error of a Newton step (dq, d_omega) of the bordered system
    (Fourier coefficients and omega) at (q, omega): the coefficients' step relative to the
    response amplitude (_kernels.hbm.step_size), omega's relative to omega."""
    return max(_k.step_size(dq, q, n, H), abs(d_omega) / max(abs(omega), 1e-300))


class StepControl:
    """The predictor's step of a continuation: halved after a failed correction (the
    continuation gives up below ``smallest``), grown by ``growth`` after a successful one that
    took at most ``easy`` corrector iterations (any, where easy is None), up to ``largest``.
    hbm_branch steps in arc length, the nonlinear modes in log amplitude."""

    def __init__(self, step, smallest, largest, growth, easy=None):
        self.step, self.smallest, self.largest = step, smallest, largest
        self.growth, self.easy = growth, easy

    def failed(self) -> bool:
        """Halve the step; False where it fell below the smallest (give up)."""
        self.step *= 0.5
        return self.step >= self.smallest

    def succeeded(self, iterations=0):
        """Grow the step after a correction of ``iterations`` corrector iterations."""
        easy = self.easy is None or iterations <= self.easy
        self.step = min(self.step * (self.growth if easy else 1.0), self.largest)


class Bordered:
    """The bordered harmonic-balance system on z = (q / Q, omega / W) of one structure at H
    harmonics, the contacts' slips at phase 0 starting from s0: its residual, Jacobian and
    d R / d omega (the kernels' buffers), the tangent and the corrector. ``out_c`` holds the
    contacts' outputs (work, stick share, slipped, s start) at the last point evaluated."""

    def __init__(self, structure, sa, H, s0, Q, W):
        n, k = structure.ndof, len(structure.contacts)
        self.sa, self.H, self.s0, self.Q, self.W = sa, H, s0, Q, W
        self.n = n
        self.N = N = n * (2 * H + 1)
        self.ws = _k.workspace(n, k, H)
        self.R, self.J, self.Rw = np.zeros(N), np.zeros((N, N)), np.zeros(N)
        self.jacs = np.zeros((k, 2, 2 * H + 1, 2 * H + 1))
        self.out_c = np.zeros((k, _k.OUT_C_COLUMNS))
        self.scale_z = np.append(np.full(N, Q), W)

    def evaluate(self, q, w):
        """R, J and d R / d omega at (q, w)."""
        _k.residual(self.sa, w, self.H, q, self.s0, self.R, self.jacs, self.out_c, self.ws)
        _k.jacobian(self.sa, w, self.H, self.jacs, self.J)
        _k.omega_derivative(self.sa, w, self.H, q, self.Rw)

    def unscaled(self, z):
        """(q, omega) of the scaled unknowns z."""
        return z[: self.N] * self.Q, z[self.N] * self.W

    def matrix(self, t):
        """[J Q, R_omega W; t]: regular at a fold, where J alone is singular."""
        N = self.N
        A = np.zeros((N + 1, N + 1))
        A[:N, :N] = self.J * self.Q
        A[:N, N] = self.Rw * self.W
        A[N, :] = t
        return A

    def tangent(self, q, w, prev):
        """The unit tangent of the curve at (q, w), oriented along ``prev``."""
        self.evaluate(q, w)
        rhs = np.zeros(self.N + 1)
        rhs[self.N] = 1.0
        t = np.linalg.solve(self.matrix(prev), rhs)
        return t / np.linalg.norm(t)

    def state_error(self, dz, zc):
        """bordered_error of the corrector's Newton step dz (scaled unknowns) to zc."""
        N = self.N
        return bordered_error(
            dz[:N] * self.Q, zc[:N] * self.Q, dz[N] * self.W, zc[N] * self.W, self.n, self.H
        )

    def correct(self, z_pred, t, tol, max_iter):
        """Newton on (R = 0, t . (z - z_pred) = 0) from the predictor: (z, iterations, state
        error, ok). Converged when a step's state_error is <= tol (the step is taken: R and
        out_c are those of the returned z); the arc condition is linear, so every step meets it
        to rounding."""
        zc = z_pred.copy()
        size, it = math.inf, 0
        self.evaluate(*self.unscaled(zc))
        for it in range(1, max_iter + 1):
            F = np.append(self.R, t @ (zc - z_pred))
            try:
                dz = np.linalg.solve(self.matrix(t), F)
            except np.linalg.LinAlgError:
                break
            size = self.state_error(dz, zc)
            zc = zc - dz
            self.evaluate(*self.unscaled(zc))
            if size <= tol:
                return zc, it, size, bool(np.all(np.isfinite(zc)))
        return zc, it, size, False
