"""Past a turn of a nonlinear mode's amplitude: pseudo-arc-length continuation of the mode.

nonlinear_mode continues a mode in the prescribed amplitude a of its response DOF. Where the
curve turns back in a (a tongue of an internal resonance, say: the Fig. 11 tuner mode at
mu_n0 = 0.1, where 3 omega meets the blade's frequency), Newton at larger a from the last
point fails. The curve itself goes on: this module follows it in arc length through the turns
until a passes the requested amplitude again, and hands that crossing to Newton at the
requested amplitude (modes.nonlinear_mode, issue 26).

The unknowns are u = (y / d, log a): y the amplitude-normalised unknowns (the harmonics over a,
omega and xi), d their scales (1 for the harmonics, the linear frequency for omega and xi), so
every entry is dimensionless and of order one. The corrector solves R = 0 with t . (u - u_pred)
= 0 (bordered, regular at the turn); dR / d log a by a central difference of the residual.
"""

from __future__ import annotations

import math

import numpy as np

from tfd_fast._kernels import modes as _k
from tfd_fast._kernels.hbm import OUT_C_COLUMNS
from tfd_fast.solvers.continuation import StepControl

# arc-length steps in u (dimensionless): the first, the largest, the smallest before giving up
ARC_DS, ARC_MAX_DS, ARC_MIN_DS = 0.02, 0.2, 1e-5
# the most arc steps spent looking for the next requested amplitude (the Fig. 11 tuner mode's
# tongue at mu_n0 = 0.1 takes about 60), and how far below the turn the amplitude may fall
# before the search gives up (a curve that turned back for good: the tuner mode by the blade)
ARC_MAX_STEPS = 400
ARC_MAX_FALL = math.log(10.0)
# corrector Newton iterations per step; a step that took at most ARC_EASY lets the next grow
ARC_ITERATIONS, ARC_EASY = 12, 4
# the central difference of R in log a: a relative step where rounding and truncation balance
LOG_A_STEP = 1e-6


class ModeArc:
    """The bordered system of one nonlinear-mode problem (modes._Problem) in u = (y / d, log a)."""

    def __init__(self, prob, omega_scale):
        self.prob = prob
        N = prob.n * prob.nh
        self.N = N
        self.d = np.ones(N)
        self.d[prob.ia : prob.ia + 2] = omega_scale
        self.R, self.J = np.zeros(N), np.zeros((N, N))
        self.c_out = np.zeros((prob.k, OUT_C_COLUMNS))
        # the central difference's residuals and scratch, made once (matrix runs every iteration)
        self.R_up, self.R_down = np.zeros(N), np.zeros(N)
        self.J_scratch, self.c_scratch = np.zeros((N, N)), np.zeros((prob.k, OUT_C_COLUMNS))

    def z_of(self, u):
        """(z, a) of u."""
        a = math.exp(u[self.N])
        return self.prob.scaled(a, u[: self.N] * self.d), a

    def u_of(self, z, a):
        return np.append(self.prob.normalised(a, z) / self.d, math.log(a))

    def _residual(self, z, a, s0, R, J, c_out):
        p = self.prob
        _k.residual(p.sa, p.H, p.resp, a, z, s0, R, J, c_out, p.ws)

    def matrix(self, u, s0, t):
        """R at u and [dR/du; t] (the harmonics' columns of dR/dz times a, omega's and xi's
        times their scales; dR/d log a by a central difference)."""
        z, a = self.z_of(u)
        self._residual(z, a, s0, self.R, self.J, self.c_out)
        N, p = self.N, self.prob
        col = np.full(N, a)
        col[p.ia : p.ia + 2] = 1.0
        A = np.zeros((N + 1, N + 1))
        A[:N, :N] = self.J * (col * self.d)
        for sign, out in ((1.0, self.R_up), (-1.0, self.R_down)):
            u2 = u.copy()
            u2[N] += sign * LOG_A_STEP
            self._residual(*self.z_of(u2), s0, out, self.J_scratch, self.c_scratch)
        A[:N, N] = (self.R_up - self.R_down) / (2.0 * LOG_A_STEP)
        A[N] = t
        return A

    def tangent(self, u, s0, prev):
        """The unit tangent at u, oriented along prev."""
        rhs = np.zeros(self.N + 1)
        rhs[self.N] = 1.0
        t = np.linalg.solve(self.matrix(u, s0, prev), rhs)
        return t / np.linalg.norm(t)

    def correct(self, u_pred, s0, t, tol):
        """Newton on (R = 0, t . (u - u_pred) = 0): (u, ok)."""
        u = u_pred.copy()
        for _ in range(ARC_ITERATIONS):
            A = self.matrix(u, s0, t)
            try:
                du = np.linalg.solve(A, np.append(self.R, t @ (u - u_pred)))
            except np.linalg.LinAlgError:
                return u, False, ARC_ITERATIONS
            u = u - du
            if not np.all(np.isfinite(u)):
                return u, False, ARC_ITERATIONS
            if np.max(np.abs(du)) <= tol:
                return u, True, _
        return u, False, ARC_ITERATIONS


def past_the_turn(prob, history, amp, omega_scale):
    """From the last converged point of history (a, z, s0), follow the curve in arc length until
    its amplitude passes ``amp`` going up; then a seed (z at amp, s0) for Newton at amp, or None
    where the continuation ends first. Also the largest amplitude the curve turned back at."""
    arc = ModeArc(prob, omega_scale)
    a0, z0, s0 = history[-1]
    u = arc.u_of(z0, a0)
    target = math.log(amp)
    direction = np.zeros(arc.N + 1)
    direction[arc.N] = 1.0
    t = arc.tangent(u, s0, direction)
    step = StepControl(ARC_DS, ARC_MIN_DS, ARC_MAX_DS, 1.5, ARC_EASY)
    turned_at = None
    for _ in range(ARC_MAX_STEPS):
        u_new, ok, iterations = arc.correct(u + step.step * t, s0, t, prob.tol)
        if not ok:
            if not step.failed():
                return None, turned_at
            continue
        s0 = arc.c_out[:, 3].copy()
        if u[arc.N] < target <= u_new[arc.N]:  # passing amp going up: the seed there
            share = (target - u[arc.N]) / (u_new[arc.N] - u[arc.N])
            y = (u[: arc.N] + share * (u_new[: arc.N] - u[: arc.N])) * arc.d
            return (prob.scaled(amp, y), s0), turned_at
        t_new = arc.tangent(u_new, s0, t)
        if t_new[arc.N] * t[arc.N] < 0 and t[arc.N] > 0:
            turned_at = max(turned_at or 0.0, math.exp(u_new[arc.N]))
        if turned_at and u_new[arc.N] < math.log(turned_at) - ARC_MAX_FALL:
            return None, turned_at
        u, t = u_new, t_new
        step.succeeded(iterations)
    return None, turned_at
