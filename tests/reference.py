"""Independent, slow-but-exact reference integrator for the friction damper models.

This module is deliberately independent of ``tfd_fast``: it uses only numpy and
scipy and is meant to be the yard-stick the fast engine is compared against.

Physics
-------
Blade coordinate ``x``, damper coordinate ``y`` (``y == 0`` in the one_dof
model).  A Jenkins joint (spring ``kd`` in series with a Coulomb contact) acts
between ``x`` and ``y``::

    u  = x - y                                   joint displacement
    fn = kd * (u - s)                            joint force, s = accumulated slip
    |fn| <= L(u),  L(u) = max(0, mu_n0 + mu_gamma * kd * u)
    m x'' + c x' + k x = f0 cos(omega t) - fn
    md y'' + kd1 y     = fn                      (tunable model only)

Joint states and transitions:

* STICK    : s' = 0.  -> SLIP_POS when fn reaches +L, -> SLIP_NEG when fn reaches -L.
* SLIP_POS : fn = +L(u), s' = u'(1 - mu_gamma).  -> STICK when u' crosses 0
  downward, -> OPEN when L reaches 0.
* SLIP_NEG : fn = -L(u), s' = u'(1 + mu_gamma).  -> STICK when u' crosses 0
  upward, -> OPEN when L reaches 0.
* OPEN     : fn = 0, s = u.  -> SLIP_POS (u' > 0) / SLIP_NEG (u' <= 0) when L
  becomes positive again.

Within every joint state the equations are linear with harmonic forcing and
smooth, so each state is integrated with scipy's DOP853 (rtol 1e-12, atol
0.1 rtol times the response scale of each component), stepped one accepted
step at a time.  Every transition function (linear in the state) is checked
on each step's dense interpolant, including a grazing check (the function
rises through zero and falls back within one step, detected from a sign change
of its derivative), and the first crossing is located with brentq; the
integration then restarts in the new state.  At the start of a new segment the
function of the event that just fired sits at zero; it may only fire again
after it has gone negative (see ``_first_upcrossing``).  All transitions keep
fn continuous.

Why not ``solve_ivp(events=...)``: it only compares signs at step ends, so a
short slip phase inside one step (e.g. the 0.3 % of a period SLIP_NEG phase of
the tunable self-check case, steps ~2.5 % of a period) is silently missed and
the steady state comes out wrong (the period iteration does not even settle).

The steady state is obtained by a warm-up from rest followed by a damped
Newton solve (forward-difference Jacobian, scipy.optimize.root as a second
try, plain period-by-period integration as the last fallback) of the fixed
point of the period map on the continuous state, on a Poincare section placed
in the middle of the longest joint-state segment of the last warm-up period
(so that the section is far from any transition).  If the joint sticks at the
section, the slip s is one of the unknowns; if it slips or is open there, s
follows from u.  If the joint never leaves STICK during the period, s is a
neutral direction: it is kept at its warm-up value, and the warm-up is
continued until the decaying transient can no longer reach the friction
limit, so that the offset equals the limit of the time integration from rest.
The Floquet multipliers of the orbit found are checked (< 1).  One more period
is then integrated from the phase-0 point of the converged orbit, with the
energies and harmonic integrals as extra ODE components and the extrema of x
and y located as roots of x' and y'; all outputs come from that period.

Model is "tunable" iff ``'md' in params``.  The continuous state vector is
``z = (x, x', s)`` for one_dof and ``z = (x, x', y, y', s)`` for tunable.
``|mu_gamma| < 1`` is assumed (the slip direction is then the sign of u').
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq, root

__all__ = [
    "STICK",
    "SLIP_POS",
    "SLIP_NEG",
    "OPEN",
    "STATE_NAMES",
    "reference_steady_state",
    "reference_time_history",
]

STICK, SLIP_POS, SLIP_NEG, OPEN = 0, 1, 2, 3
STATE_NAMES = {STICK: "stick", SLIP_POS: "slip_pos", SLIP_NEG: "slip_neg", OPEN: "open"}

# quadrature components appended to the state in the final period
_Q_EIN, _Q_EVIS, _Q_EFRIC, _Q_XCOS, _Q_XSIN = range(5)
_NQ = 5


class _Model:
    """Piecewise-linear ODE model: dz/dt = A[state] z + b0[state] + b1 cos(omega t)."""

    def __init__(self, params: dict, omega: float, rtol: float):
        self.tunable = "md" in params
        keys = ("m", "c", "k", "f0", "kd", "mu_n0", "mu_gamma") + (("md", "kd1") if self.tunable else ())
        p = {k: float(params[k]) for k in keys}
        self.m, self.c, self.k, self.f0 = p["m"], p["c"], p["k"], p["f0"]
        self.kd, self.mu_n0, self.mu_g = p["kd"], p["mu_n0"], p["mu_gamma"]
        if self.tunable:
            self.md, self.kd1 = p["md"], p["kd1"]
        if not abs(self.mu_g) < 1.0:
            raise ValueError("reference integrator assumes |mu_gamma| < 1")
        if self.kd <= 0.0:
            raise ValueError("kd must be positive")
        self.omega = float(omega)
        self.T = 2.0 * math.pi / self.omega
        self.rtol = float(rtol)

        n = 5 if self.tunable else 3
        self.n = n
        self.ix, self.iv = 0, 1
        if self.tunable:
            self.iy, self.iw, self.i_s = 2, 3, 4
        else:
            self.iy = self.iw = None
            self.i_s = 2
        e = np.eye(n)
        eu = e[0] - (e[2] if self.tunable else 0.0)
        eup = e[1] - (e[3] if self.tunable else 0.0)
        self.eu, self.eup = eu, eup
        kd, mu_g, mu_n0 = self.kd, self.mu_g, self.mu_n0
        # friction limit (linear part): L = lvec.z + mu_n0
        self.lvec = mu_g * kd * eu

        # joint force fn = fa.z + fa0 and slip rate s' = sr.z, per state
        fa = {
            STICK: kd * (eu - e[self.i_s]),
            SLIP_POS: mu_g * kd * eu,
            SLIP_NEG: -mu_g * kd * eu,
            OPEN: np.zeros(n),
        }
        fa0 = {STICK: 0.0, SLIP_POS: mu_n0, SLIP_NEG: -mu_n0, OPEN: 0.0}
        sr = {
            STICK: np.zeros(n),
            SLIP_POS: (1.0 - mu_g) * eup,
            SLIP_NEG: (1.0 + mu_g) * eup,
            OPEN: eup.copy(),
        }
        self.fa, self.fa0 = fa, fa0
        self.A, self.b0 = {}, {}
        for st in (STICK, SLIP_POS, SLIP_NEG, OPEN):
            A = np.zeros((n, n))
            b0 = np.zeros(n)
            A[0, 1] = 1.0
            A[1] = (-self.k * e[0] - self.c * e[1] - fa[st]) / self.m
            b0[1] = -fa0[st] / self.m
            if self.tunable:
                A[2, 3] = 1.0
                A[3] = (fa[st] - self.kd1 * e[2]) / self.md
                b0[3] = fa0[st] / self.md
            A[self.i_s] = sr[st]
            self.A[st], self.b0[st] = A, b0
        self.b1 = np.zeros(n)
        self.b1[1] = self.f0 / self.m

        # transition events: (gvec, g0, direction, new_state); new_state None = by sign of u'
        g_stick = kd * (eu - e[self.i_s])
        self.transitions = {
            STICK: [
                (g_stick - self.lvec, -mu_n0, +1.0, SLIP_POS),
                (g_stick + self.lvec, +mu_n0, -1.0, SLIP_NEG),
            ],
            SLIP_POS: [(eup, 0.0, -1.0, STICK)],
            SLIP_NEG: [(eup, 0.0, +1.0, STICK)],
            OPEN: [],
        }
        if mu_g != 0.0:
            # with mu_gamma == 0 the limit is constant and never changes sign
            self.transitions[SLIP_POS].append((self.lvec, mu_n0, -1.0, OPEN))
            self.transitions[SLIP_NEG].append((self.lvec, mu_n0, -1.0, OPEN))
            self.transitions[OPEN].append((self.lvec, mu_n0, +1.0, None))

        self.set_scale(self._linear_scale_estimate())

    # ------------------------------------------------------------------ scales
    def _linear_scale_estimate(self) -> np.ndarray:
        w = self.omega
        a_open = abs(self.f0 / complex(self.k - self.m * w * w, self.c * w))
        if self.tunable:
            Z = np.array(
                [
                    [complex(self.k + self.kd - self.m * w * w, self.c * w), -self.kd],
                    [-self.kd, self.kd + self.kd1 - self.md * w * w],
                ]
            )
            try:
                a_stick = abs(np.linalg.solve(Z, np.array([self.f0, 0.0]))[0])
            except np.linalg.LinAlgError:
                a_stick = math.inf
        else:
            a_stick = abs(self.f0 / complex(self.k + self.kd - self.m * w * w, self.c * w))
        X = min(a_open, a_stick)
        if not (math.isfinite(X) and X > 0.0):
            X = abs(self.f0) / self.k if self.f0 != 0.0 else 1.0
        sc = np.full(self.n, X)
        sc[1] = w * X
        if self.tunable:
            sc[3] = w * X
        return sc

    def set_scale(self, scale: np.ndarray) -> None:
        """Set the per-component response scale used for atol and Newton scaling."""
        self.scale = np.asarray(scale, dtype=float).copy()
        sc, T = self.scale, self.T
        umax = sc[self.i_s]
        vu = self.omega * umax
        lmax = abs(self.mu_n0) + abs(self.mu_g) * self.kd * umax
        qs = np.empty(_NQ)
        # scale of each quadrature: max |integrand| times the period
        qs[_Q_EIN] = abs(self.f0) * sc[1] * T
        qs[_Q_EVIS] = self.c * sc[1] ** 2 * T
        qs[_Q_EFRIC] = lmax * vu * T
        qs[_Q_XCOS] = qs[_Q_XSIN] = sc[0] * T
        qs = np.maximum(qs, 1e-300)
        self.qscale = qs
        self.atol = 0.1 * self.rtol * self.scale
        self.atol_q = np.concatenate([self.atol, 0.01 * self.rtol * qs])

    # ------------------------------------------------------------ joint helpers
    def limit(self, z) -> float:
        """Linear part of the friction limit, mu_n0 + mu_gamma kd u (may be negative)."""
        return float(self.lvec @ z[: self.n]) + self.mu_n0

    def project_s(self, z: np.ndarray, st: int) -> None:
        """In place: set s to the value implied by a slipping/open joint state."""
        if st == STICK:
            return
        u = float(self.eu @ z[: self.n])
        L = self.limit(z)
        if st == SLIP_POS:
            z[self.i_s] = u - L / self.kd
        elif st == SLIP_NEG:
            z[self.i_s] = u + L / self.kd
        else:
            z[self.i_s] = u

    def fn(self, z, st: int) -> float:
        return float(self.fa[st] @ z[: self.n]) + self.fa0[st]

    def consistent(self, z: np.ndarray, hint: int):
        """Joint state consistent with z, starting from a hint; returns (z, state) (z copied)."""
        z = np.array(z, dtype=float)
        L = self.limit(z)
        up = float(self.eup @ z[: self.n])
        if L <= 0.0:
            st = OPEN
        elif hint == STICK:
            f = self.fn(z, STICK)
            st = SLIP_POS if f > L else SLIP_NEG if f < -L else STICK
        elif hint == SLIP_POS:
            st = SLIP_POS if up >= 0.0 else STICK
            if st == STICK:
                self.project_s(z, SLIP_POS)
        elif hint == SLIP_NEG:
            st = SLIP_NEG if up <= 0.0 else STICK
            if st == STICK:
                self.project_s(z, SLIP_NEG)
        else:  # OPEN hint but the limit is positive: re-close sliding
            st = SLIP_POS if up > 0.0 else SLIP_NEG
        self.project_s(z, st)
        return z, st

    # -------------------------------------------------------------- integrator
    def _rhs(self, st: int, quad: bool):
        A, b0, b1, w = self.A[st], self.b0[st], self.b1, self.omega
        if not quad:

            def f(t, z):
                return A @ z + (b0 + b1 * math.cos(w * t))

            return f

        n, i_s = self.n, self.i_s
        fa, fa0 = self.fa[st], self.fa0[st]
        f0, c = self.f0, self.c

        def fq(t, zz):
            z = zz[:n]
            cw, sw = math.cos(w * t), math.sin(w * t)
            dz = A @ z + (b0 + b1 * cw)
            fn = float(fa @ z) + fa0
            v = z[1]
            x = z[0]
            out = np.empty(n + _NQ)
            out[:n] = dz
            out[n + _Q_EIN] = f0 * cw * v
            out[n + _Q_EVIS] = c * v * v
            out[n + _Q_EFRIC] = fn * dz[i_s]
            out[n + _Q_XCOS] = x * cw
            out[n + _Q_XSIN] = x * sw
            return out

        return fq

    def run(self, z, st, t0, t1, *, quad=False, extrema=False, dense=False, max_switches=100000):
        """Integrate from (t0, z, st) to t1 across joint transitions.

        Each joint state is integrated step by step with scipy's DOP853; after
        every accepted step the transition functions are checked on the step's
        dense interpolant, including a check for a grazing crossing (the
        function rises through zero and falls back within one step), and the
        first crossing is located with brentq.

        Returns a dict with z (end state, with quadratures appended when quad),
        state (end joint state), segments [(ta, tb, state, sol_or_None)], and
        when extrema the candidate extreme values xs, ys.
        """
        n = self.n
        z = np.array(z, dtype=float)
        if quad and z.size == n:
            z = np.concatenate([z, np.zeros(_NQ)])
        atol = self.atol_q if quad else self.atol
        max_step = self.T / 16.0
        segs = []
        xs = [z[0]]
        ys = [z[self.iy]] if self.tunable else [0.0]
        ext_idx = ([self.iv, self.iw] if self.tunable else [self.iv]) if extrema else []
        t = float(t0)
        stall = 0
        nsw = 0
        tiny = 1e-13 * self.T
        while t1 - t > tiny:
            fun = self._rhs(st, quad)
            # h = hv.z + h0 < 0 inside the state; the transition fires when h reaches 0
            H = [(d * g, d * g0, new) for (g, g0, d, new) in self.transitions[st]]
            htol = [1e-9 * (float(np.abs(hv) @ self.scale) + abs(h0)) for hv, h0, _ in H]
            solver = DOP853(fun, t, z, t1, rtol=self.rtol, atol=atol, max_step=max_step)
            pieces = []
            ta, za, fa = t, z, fun(t, z)
            first = True
            fired = None
            while solver.status == "running":
                solver.step()
                if solver.status == "failed":
                    raise RuntimeError(f"DOP853 failed at t={solver.t!r}")
                tb, zb, fb = solver.t, solver.y, solver.f
                sol = _LazyDense(solver)
                best = None
                for j, (hv, h0, _) in enumerate(H):
                    te = _first_upcrossing(sol, fun, hv, h0, n, ta, tb, za, zb, fa, fb, first, htol[j])
                    if te is not None and (best is None or te < best[0]):
                        best = (te, j)
                if best is None:
                    tc, zc, fc = tb, zb, fb
                else:
                    tc = best[0]
                    zc = np.array(sol(tc)) if tc > ta else za
                    fc = fun(tc, zc)
                for i in ext_idx:
                    for tr in _component_roots(sol, fun, i, ta, tc, za, zc, fa, fc):
                        zr = sol(tr)
                        xs.append(zr[0])
                        if self.tunable:
                            ys.append(zr[2])
                if dense:
                    pieces.append((ta, tc, sol.get()))
                if best is not None:
                    fired = best[1]
                    zb, tb = np.array(zc), tc
                    break
                ta, za, fa = tb, np.array(zb), np.array(fb)
                first = False
            zb = np.array(zb)
            xs.append(zb[0])
            if self.tunable:
                ys.append(zb[2])
            segs.append((t, tb, st, _Piecewise(pieces) if dense else None))
            if fired is not None:
                new = H[fired][2]
                if new is None:
                    new = SLIP_POS if float(self.eup @ zb[:n]) > 0.0 else SLIP_NEG
                # s: keep the value implied by the state being left when sticking,
                # else the value implied by the new (slip/open) state
                self.project_s(zb, st if new == STICK else new)
                st = new
                nsw += 1
                if nsw > max_switches:
                    raise RuntimeError("too many joint switches (chattering?)")
                stall = stall + 1 if tb - t < 1e-12 * self.T else 0
                if stall > 20:
                    raise RuntimeError(f"joint state chattering at t={tb!r}")
            z, t = zb, tb
        self.project_s(z, st)
        out = {"z": z, "state": st, "segments": segs}
        if extrema:
            out["xs"], out["ys"] = xs, ys
        return out


_BRENT_RTOL = 4.0 * np.finfo(float).eps


class _LazyDense:
    """Dense output of the solver's last step, built on first use."""

    def __init__(self, solver):
        self.solver = solver
        self.sol = None

    def get(self):
        if self.sol is None:
            self.sol = self.solver.dense_output()
        return self.sol

    def __call__(self, t):
        return self.get()(t)


class _Piecewise:
    """Concatenation of step interpolants [(ta, tb, interp)] of one segment."""

    def __init__(self, pieces):
        self.pieces = pieces
        self.tb = np.array([p[1] for p in pieces])

    def __call__(self, t):
        k = int(np.searchsorted(self.tb, t))
        k = min(k, len(self.pieces) - 1)
        return self.pieces[k][2](t)


def _brentq(f, a, b):
    """Root of f in [a, b]; without a sign change (rounding) the endpoint nearer zero."""
    fa, fb = f(a), f(b)
    if fa == 0.0:
        return a
    if fb == 0.0:
        return b
    if (fa > 0.0) == (fb > 0.0):
        return a if abs(fa) <= abs(fb) else b
    return brentq(f, a, b, xtol=1e-16 * max(1.0, abs(a), abs(b)), rtol=_BRENT_RTOL, maxiter=200)


def _first_upcrossing(sol, fun, hv, h0, n, ta, tb, za, zb, fa, fb, first, htol):
    """First t in (ta, tb] where h = hv.z + h0 rises through 0, or None.

    At most one extremum of h per step is assumed (steps are << period).  On the
    first step of a segment h may start on the surface (h(ta) ~ 0, the event that
    just fired on the other side); it may then only fire after h has gone
    negative, which is decided by sampling the step.
    """
    ha = float(hv @ za[:n]) + h0
    hb = float(hv @ zb[:n]) + h0

    def h(t):
        return float(hv @ sol(t)[:n]) + h0

    if first and ha >= -htol:
        if hb < 0.0:
            return None
        ts = np.linspace(ta, tb, 33)[1:-1]
        hs = np.array([h(t) for t in ts])
        if not np.any(hs < 0.0):
            # crossing just after ta, or (ha >= 0) the state is violated right away
            return _brentq(h, ta, ts[0]) if ha < 0.0 else ta
        k = int(np.argmin(hs))
        tl = ts[k]
        for kk in range(k + 1, ts.size):
            if hs[kk] >= 0.0:
                return _brentq(h, tl, ts[kk])
            tl = ts[kk]
        return _brentq(h, tl, tb)
    if hb >= 0.0 and ha < 0.0:
        da = float(hv @ fa[:n])
        db = float(hv @ fb[:n])
        if da < 0.0 < db:  # a minimum first, then up through zero
            tm = _brentq(lambda t: float(hv @ fun(t, sol(t))[:n]), ta, tb)
            return _brentq(h, tm, tb) if h(tm) < 0.0 else _brentq(h, ta, tb)
        if da > 0.0 > db:  # rises through zero before the maximum
            tm = _brentq(lambda t: float(hv @ fun(t, sol(t))[:n]), ta, tb)
            if h(tm) >= 0.0:
                return _brentq(h, ta, tm)
        return _brentq(h, ta, tb)
    if hb < 0.0 and ha < 0.0:
        da = float(hv @ fa[:n])
        db = float(hv @ fb[:n])
        if da > 0.0 > db:  # grazing check: a maximum inside the step
            tm = _brentq(lambda t: float(hv @ fun(t, sol(t))[:n]), ta, tb)
            if h(tm) >= 0.0:
                return _brentq(h, ta, tm)
        return None
    if ha >= 0.0:
        return ta
    return None


def _component_roots(sol, fun, i, ta, tc, za, zc, fa, fc):
    """Roots of z_i in [ta, tc] (extrema of x and y); up to two per step."""
    if tc <= ta:
        return []
    pa, pc = za[i], zc[i]

    def p(t):
        return sol(t)[i]

    roots = [ta] if pa == 0.0 else []
    if pa * pc < 0.0:
        roots.append(_brentq(p, ta, tc))
    elif pa * pc > 0.0 and fa[i] * fc[i] < 0.0:
        # an extremum of z_i inside the step: z_i may dip through zero and back
        tm = _brentq(lambda t: fun(t, sol(t))[i], ta, tc)
        if p(tm) * pa <= 0.0:
            roots.append(_brentq(p, ta, tm))
            roots.append(_brentq(p, tm, tc))
    return roots


def _rest(model: _Model):
    z = np.zeros(model.n)
    st = STICK if model.mu_n0 > 0.0 else OPEN
    return z, st


def _scale_from_period(model: _Model, z, st) -> np.ndarray:
    """Response scales (max |component|) from one densely sampled period."""
    r = model.run(z, st, 0.0, model.T, dense=True)
    cols = []
    for ta, tb, _, sol in r["segments"]:
        if tb > ta:
            cols.extend(sol(t) for t in np.linspace(ta, tb, 17))
    Zs = np.array(cols).T
    Z = np.abs(Zs).max(axis=1)
    if model.tunable:
        D = max(Z[0], Z[2])
        Vel = max(Z[1], Z[3])
        umax = float(np.abs(Zs[0] - Zs[2]).max())
    else:
        D, Vel, umax = Z[0], Z[1], Z[0]
    if not D > 0.0:
        return model.scale
    sc = np.empty(model.n)
    sc[0] = max(Z[0], 1e-6 * D)
    sc[1] = max(Z[1], 1e-6 * Vel, 1e-6 * model.omega * D)
    if model.tunable:
        sc[2] = max(Z[2], 1e-6 * D)
        sc[3] = max(Z[3], 1e-6 * Vel, 1e-6 * model.omega * D)
    sc[model.i_s] = max(Z[model.i_s], umax, 1e-6 * D)
    return sc


class _Section:
    """Poincare section at phase t_s with the free coordinates of the period map."""

    def __init__(self, model: _Model, t_s: float, state: int, mode: str, z_ref):
        self.model, self.t_s, self.state, self.mode = model, t_s, state, mode
        self.z_ref = np.array(z_ref, dtype=float)
        n = model.n
        if mode == "full":
            self.free = np.arange(n)
        else:  # 'fixed_s' (joint never leaves STICK) or 'derived' (slip/open at the section)
            self.free = np.array([i for i in range(n) if i != model.i_s])
        self.sc = model.scale[self.free]
        self.nevals = 0

    def to_z(self, xi):
        z = self.z_ref.copy()
        z[self.free] = np.asarray(xi) * self.sc
        return self.model.consistent(z, self.state)

    def xi_of(self, z):
        return np.asarray(z)[self.free] / self.sc

    def G(self, xi):
        """Scaled period-map residual P(xi) - xi."""
        z, st = self.to_z(xi)
        self.nevals += 1
        r = self.model.run(z, st, self.t_s, self.t_s + self.model.T)
        return self.xi_of(r["z"]) - np.asarray(xi)

    def jac(self, xi, F=None, h=1e-6):
        xi = np.asarray(xi, dtype=float)
        if F is None:
            F = self.G(xi)
        J = np.empty((F.size, xi.size))
        for j in range(xi.size):
            xp = xi.copy()
            hj = h * max(1.0, abs(xi[j]))
            xp[j] += hj
            J[:, j] = (self.G(xp) - F) / hj
        return J


def _newton(sec: _Section, xi0, *, max_iter=30, ftol=1e-13, xtol=1e-11):
    """Damped Newton with forward-difference Jacobian on the scaled period map."""
    xi = np.array(xi0, dtype=float)
    F = sec.G(xi)
    nF = float(np.max(np.abs(F)))
    for _ in range(max_iter):
        if nF < ftol:
            return xi, nF, True
        J = sec.jac(xi, F)
        dx = np.linalg.lstsq(J, -F, rcond=None)[0]
        lam = 1.0
        for _ in range(8):
            xt = xi + lam * dx
            Ft = sec.G(xt)
            nFt = float(np.max(np.abs(Ft)))
            if nFt < nF or nFt < 1e3 * ftol:
                break
            lam *= 0.5
        else:
            return xi, nF, nF < 1e-8
        step = float(np.max(np.abs(lam * dx)))
        xi, F, nF = xt, Ft, nFt
        if step < xtol:
            return xi, nF, True
    return xi, nF, nF < 1e-9


def _scipy_root(sec: _Section, xi0):
    res = root(
        sec.G, np.array(xi0, dtype=float), jac=lambda x: sec.jac(x), method="hybr", options={"xtol": 1e-13}
    )
    F = sec.G(res.x)
    nF = float(np.max(np.abs(F)))
    return res.x, nF, nF < 1e-9


def _plain(model: _Model, z, st, max_periods=20000, tol=5e-11, n_quiet=5):
    """Plain integration, period by period from phase 0, until z(T) == z(0).

    Converged when the scaled change over one period stays below tol for
    n_quiet consecutive periods (the per-period integration noise is ~1e-12).
    """
    quiet = 0
    for p in range(max_periods):
        r = model.run(z, st, 0.0, model.T)
        d = float(np.max(np.abs((r["z"] - z) / model.scale)))
        z, st = r["z"], r["state"]
        quiet = quiet + 1 if d < tol else 0
        if quiet >= n_quiet:
            return z, st, p + 1, True
    return z, st, max_periods, False


def _period_outputs(model: _Model, z0, st0) -> dict:
    """Integrate one period from phase 0 with quadratures and extrema events."""
    T, n = model.T, model.n
    r = model.run(z0, st0, 0.0, T, quad=True, extrema=True)
    zq = r["z"]
    q = zq[n:]
    xs, ys = np.array(r["xs"]), np.array(r["ys"])
    a = 2.0 / T * q[_Q_XCOS]
    b = 2.0 / T * q[_Q_XSIN]
    t_stick = sum(tb - ta for ta, tb, st, _ in r["segments"] if st == STICK)
    zT = zq[:n].copy()
    out = {
        "amp": 0.5 * (xs.max() - xs.min()),  # (cast to float below)
        "offset": 0.5 * (xs.max() + xs.min()),
        "amp_h1": math.hypot(a, b),
        "phase": math.atan2(b, a),
        "amp_tuner": 0.5 * (ys.max() - ys.min()) if model.tunable else 0.0,
        "offset_tuner": 0.5 * (ys.max() + ys.min()) if model.tunable else 0.0,
        "e_input": float(q[_Q_EIN]),
        "e_viscous": float(q[_Q_EVIS]),
        "e_friction": float(q[_Q_EFRIC]),
        "stick_fraction": t_stick / T,
        "residual": float(np.max(np.abs((zT - np.asarray(z0)) / model.scale))),
        "n_switches": len(r["segments"]) - 1,
    }
    return {k: (v if isinstance(v, int) else float(v)) for k, v in out.items()}


def _choose_section(model: _Model, z, st, segs):
    """Poincare section in the middle of the longest joint-state segment of a period.

    z, st: state at the end of that period (phase 0).  Returns (t_s, state, mode, z_s):
    mode 'full' (STICK at the section, the joint slips elsewhere: (x, x', [y, y'], s)),
    'fixed_s' (the joint never leaves STICK: s is neutral and kept fixed) or
    'derived' (slip/open at the section: s follows from u).
    """
    lengths = [tb - ta for ta, tb, _, _ in segs]
    j = int(np.argmax(lengths))
    ta, tb, st_sec, _ = segs[j]
    pure = all(s_ == st_sec for _, _, s_, _ in segs)
    if pure:
        t_s, z_s, st_s = 0.0, z, st
    else:
        t_s = 0.5 * (ta + tb)
        rr = model.run(z, st, 0.0, t_s)
        z_s, st_s = rr["z"], rr["state"]
    if st_s == STICK:
        mode = "fixed_s" if pure else "full"
    else:
        mode = "derived"
    return t_s, st_s, mode, z_s


def _solve_section(model: _Model, t_s, st_s, mode, z_s):
    """Fixed point of the period map on a section: Newton, then scipy.optimize.root."""
    sec = _Section(model, t_s, st_s, mode, z_s)
    xi, ok, method = sec.xi_of(z_s), False, "newton"
    try:
        xi, nF, ok = _newton(sec, xi)
        if not ok:
            method = "scipy-root"
            xi, nF, ok = _scipy_root(sec, xi)
    except (RuntimeError, ValueError, np.linalg.LinAlgError):
        ok = False
    return sec, xi, ok, method


def _stick_margin(model: _Model, z0) -> float:
    """min over one period of L(u) - |fn| along the all-stick orbit from z0 (phase 0);
    -inf if the orbit leaves STICK."""
    r = model.run(z0, STICK, 0.0, model.T, dense=True)
    if len(r["segments"]) != 1 or r["state"] != STICK:
        return -math.inf
    sol = r["segments"][0][3]
    Z = np.array([sol(t) for t in np.linspace(0.0, model.T, 257)]).T
    u = model.eu @ Z
    fn = model.fa[STICK] @ Z
    return float(np.min(model.mu_n0 + model.mu_g * model.kd * u - np.abs(fn)))


def _march_stuck(model: _Model, z, st, zstar, margin, max_periods=5000):
    """Plain periods from (z, st) at phase 0 towards the all-stick orbit zstar.

    Returns (settled, z, st, segs): settled once the distance to zstar is too
    small for the joint force to reach the friction limit again (then s can no
    longer change); otherwise (a slip occurred) the state after the slipping
    stretch and the segments of its last period, for a new section choice.
    """
    n, w = model.n, model.omega
    # lowest free frequency of the stuck system (displacement amplitude ~ velocity / w_lo)
    K = (
        np.diag([model.k + model.kd])
        if not model.tunable
        else np.array([[model.k + model.kd, -model.kd], [-model.kd, model.kd + model.kd1]])
    )
    Mm = np.diag([model.m] if not model.tunable else [model.m, model.md])
    w_lo = min(w, float(np.sqrt(np.min(np.linalg.eigvals(np.linalg.solve(Mm, K)).real))))
    dis = [0, 2] if model.tunable else [0]
    vel = [1, 3] if model.tunable else [1]
    slipping = 0
    segs = None
    for _ in range(max_periods):
        if slipping == 0 and margin > 0.0:
            dz = np.asarray(z[:n]) - np.asarray(zstar[:n])
            d = float(np.sum(np.abs(dz[dis])) + np.sum(np.abs(dz[vel])) / w_lo)
            if 4.0 * model.kd * d < margin:
                return True, z, st, segs
        r = model.run(z, st, 0.0, model.T)
        z, st, segs = r["z"], r["state"], r["segments"]
        if len(segs) > 1 or st != STICK:
            slipping += 1
            if slipping > 20:
                return False, z, st, segs
        elif slipping:
            return False, z, st, segs
    return False, z, st, segs


def reference_steady_state(
    params: dict, omega: float, *, warmup_periods: int = 30, rtol: float = 1e-12
) -> dict:
    """Exact (event-driven) periodic steady state of the friction damper model.

    Parameters
    ----------
    params : dict with m, c, k, f0, kd, mu_n0, mu_gamma, and md, kd1 for the
        tunable model (the model is tunable iff ``'md' in params``).
    omega : excitation frequency; period T = 2 pi / omega, phase 0 at t = 0 mod T.
    warmup_periods : periods integrated from rest before the fixed-point solve.
    rtol : solve_ivp relative tolerance (atol = 0.1 rtol times the response scale).

    Returns
    -------
    dict with
      amp, offset            (max x - min x)/2, (max x + min x)/2 over the period
      amp_h1, phase          first harmonic: x ~ mean + amp_h1 cos(omega t - phase)
      amp_tuner, offset_tuner  same as amp/offset for y (0 for one_dof)
      e_input, e_viscous, e_friction  int f0 cos(wt) x', int c x'^2, int fn s' over the period
      stick_fraction         time share of the period in STICK
      residual               max_i |z_i(T) - z_i(0)| / scale_i of the final period
      z0                     steady state at phase 0: [x, x', s] or [x, x', y, y', s]
      joint_state0           joint state at phase 0 ('stick', 'slip_pos', 'slip_neg', 'open')
      method                 'newton', 'scipy-root' or 'plain' (fallback: plain integration)
      max_multiplier         largest |Floquet multiplier| of the Newton orbit (nan for 'plain';
                             the neutral s direction of an all-stick orbit is excluded)
      n_switches             number of joint transitions in the period
      seconds                wall time of this call
    """
    t_start = time.perf_counter()
    model = _Model(params, omega, rtol)
    T = model.T
    z, st = _rest(model)
    for _ in range(max(int(warmup_periods) - 1, 0)):
        r = model.run(z, st, 0.0, T)
        z, st = r["z"], r["state"]
    # rescale tolerances from the response itself
    model.set_scale(_scale_from_period(model, z, st))
    r = model.run(z, st, 0.0, T)
    segs = r["segments"]
    z, st = r["z"], r["state"]

    method, sec, xi, ok, mult = None, None, None, False, math.nan
    for _outer in range(10):
        t_s, st_s, mode, z_s = _choose_section(model, z, st, segs)
        sec, xi, ok, method = _solve_section(model, t_s, st_s, mode, z_s)
        if ok and mode == "fixed_s":
            # all-stick orbit: s is neutral and stays at its warm-up value, unless the
            # decaying transient still makes the joint slip; march on from the warm-up
            # state until the transient can no longer reach the friction limit
            zstar = sec.to_z(xi)[0]
            margin = _stick_margin(model, zstar)
            settled, z, st, segs = _march_stuck(model, z, st, zstar, margin)
            if not settled:
                ok = False
                continue
        break

    if ok:
        # Floquet multipliers of the orbit found: it must be the attracting one
        try:
            J = sec.jac(xi)
            mult = float(np.max(np.abs(np.linalg.eigvals(J + np.eye(J.shape[0])))))
        except (RuntimeError, ValueError, np.linalg.LinAlgError):
            mult = math.nan
        if not mult < 1.0 + 1e-4:  # (undamped open tuner: multiplier 1)
            ok = False

    if ok:
        z_s, st_s = sec.to_z(xi)
        rr = model.run(z_s, st_s, t_s, T)  # to the next phase 0
        z0, st0 = rr["z"], rr["state"]
    else:
        z0, st0, _, ok = _plain(model, z, st)
        method = "plain"
        if not ok:
            raise RuntimeError("reference steady state did not converge")

    out = _period_outputs(model, z0, st0)
    out["z0"] = [float(v) for v in z0]
    out["joint_state0"] = STATE_NAMES[st0]
    out["method"] = method
    out["max_multiplier"] = mult
    out["seconds"] = time.perf_counter() - t_start
    return out


def reference_time_history(
    params: dict, omega: float, periods: float, *, samples_per_period: int = 256, rtol: float = 1e-12
):
    """Time history from rest (x = x' = y = y' = 0, s = 0), exact event-driven.

    Returns ``(t, x, y, fn)`` numpy arrays sampled uniformly with
    ``samples_per_period`` samples per period T = 2 pi / omega, from t = 0 to
    t = periods * T inclusive (y is identically 0 for the one_dof model).
    """
    model = _Model(params, omega, rtol)
    T = model.T
    t_end = float(periods) * T
    nsamp = int(round(float(periods) * samples_per_period)) + 1
    t = np.linspace(0.0, t_end, nsamp)
    x = np.zeros(nsamp)
    y = np.zeros(nsamp)
    fn = np.zeros(nsamp)
    z, st = _rest(model)
    segs = []
    tp = 0.0
    while t_end - tp > 1e-13 * T:
        t1 = min(tp + T, t_end)
        r = model.run(z, st, tp, t1, dense=True)
        segs.extend(r["segments"])
        z, st, tp = r["z"], r["state"], t1
    k = 0
    for i, ti in enumerate(t):
        while k < len(segs) - 1 and ti > segs[k][1]:
            k += 1
        _, _, s_, sol = segs[k]
        zi = sol(ti)
        x[i] = zi[0]
        if model.tunable:
            y[i] = zi[2]
        fn[i] = model.fn(zi, s_)
    return t, x, y, fn


# ============================================================================
# n DOFs, k contacts
# ============================================================================
#
# The structure of DESIGN section 7, written out here again from the physics (no tfd_fast):
#
#     M q'' + C q' + K q + sum_j w_j fn_j = Re(force e^{i omega t}),  u_j = w_j . q
#
# each contact j a Jenkins element of section 2 with its own (kd, mu_n0, mu_gamma). State
# z = (q, q', s) (2n + k). Integrated with scipy's DOP853 (rtol 1e-11, max_step T/200),
# stepped one accepted step at a time: every leave condition of every contact is checked on
# each step's dense interpolant, with the crossing-and-return (graze) check of
# _first_upcrossing, and the earliest crossing of any contact is located with brentq; that
# contact changes state and the integration restarts. The steady state: plain periods from
# rest, then Newton on the period map at phase 0 (forward differences, least squares so that
# the neutral slips of stuck contacts do not matter), then plain periods until the change over
# the last cycles is below settle_tol ("settled by the change over the last cycles").

_N_STRUCT_STEP = 200


class _Structure:
    """Piecewise-linear ODE of a structure with k Jenkins contacts, per combination of states."""

    def __init__(self, M, K, C, force, W, contact_params, omega, rtol):
        self.M, self.K, self.C = (np.asarray(a, float) for a in (M, K, C))
        self.n = self.M.shape[0]
        self.W = np.asarray(W, float).reshape(-1, self.n)
        self.k = self.W.shape[0]
        # (kd, mu_n0, mu_gamma) per Jenkins contact: the first three columns of the engine's
        # contact_params rows, or those three alone
        self.cp = np.asarray(contact_params, float).reshape(self.k, -1)[:, :3]
        force = np.asarray(force, complex)
        self.f_re, self.f_im = force.real.copy(), force.imag.copy()
        self.omega = float(omega)
        self.T = 2.0 * math.pi / self.omega
        self.rtol = rtol
        self.Minv = np.linalg.inv(self.M)
        self.N = 2 * self.n + self.k
        self._cache = {}
        self.atol = np.full(self.N, 1e-14)

    # --------------------------------------------------------------- joint law
    def limit(self, j, z):
        kd, mu_n0, mu_g = self.cp[j]
        return mu_n0 + mu_g * kd * float(self.W[j] @ z[: self.n])

    def fn_vec(self, j, st):
        """(a, a0): fn_j = a . z + a0 in state st."""
        n, N = self.n, self.N
        kd, mu_n0, mu_g = self.cp[j]
        a = np.zeros(N)
        if st == STICK:
            a[:n] = kd * self.W[j]
            a[2 * n + j] = -kd
            return a, 0.0
        if st == OPEN:
            return a, 0.0
        sign = 1.0 if st == SLIP_POS else -1.0
        a[:n] = sign * mu_g * kd * self.W[j]
        return a, sign * mu_n0

    def slip_rate(self, j, st):
        kd, mu_n0, mu_g = self.cp[j]
        return {STICK: 0.0, SLIP_POS: 1.0 - mu_g, SLIP_NEG: 1.0 + mu_g, OPEN: 1.0}[st]

    def system(self, modes):
        """(A, b0, bc, bs): z' = A z + b0 + bc cos(wt) + bs sin(wt)."""
        key = tuple(modes)
        if key in self._cache:
            return self._cache[key]
        n, N = self.n, self.N
        A = np.zeros((N, N))
        b0 = np.zeros(N)
        A[:n, n : 2 * n] = np.eye(n)
        rows = np.zeros((n, N))
        rows[:, :n] = -self.K
        rows[:, n : 2 * n] = -self.C
        for j, st in enumerate(modes):
            a, a0 = self.fn_vec(j, st)
            rows -= np.outer(self.W[j], a)
            b0[n : 2 * n] -= self.Minv @ (self.W[j] * a0)
            A[2 * n + j, n : 2 * n] = self.slip_rate(j, st) * self.W[j]
        A[n : 2 * n] = self.Minv @ rows
        bc = np.zeros(N)
        bs = np.zeros(N)
        bc[n : 2 * n] = self.Minv @ self.f_re
        bs[n : 2 * n] = -self.Minv @ self.f_im
        self._cache[key] = (A, b0, bc, bs)
        return self._cache[key]

    def leave(self, j, st):
        """[(hv, h0, new)]: contact j leaves st when hv . z + h0 rises through 0."""
        n, N = self.n, self.N
        kd, mu_n0, mu_g = self.cp[j]
        lv = np.zeros(N)
        lv[:n] = mu_g * kd * self.W[j]  # L = lv . z + mu_n0
        vel = np.zeros(N)
        vel[n : 2 * n] = self.W[j]  # u' = vel . z
        out = []
        if st == STICK:
            f, _ = self.fn_vec(j, STICK)
            out = [(f - lv, -mu_n0, SLIP_POS), (-f - lv, -mu_n0, SLIP_NEG)]
        elif st in (SLIP_POS, SLIP_NEG):
            out = [(-vel if st == SLIP_POS else vel, 0.0, STICK)]
            if mu_g != 0.0:
                out.append((-lv, -mu_n0, OPEN))
        elif mu_g != 0.0:
            out = [(lv, mu_n0, None)]
        return out

    def enter(self, z, j, st):
        """In place: s_j consistent with entering st (fn continuous)."""
        n = self.n
        kd = self.cp[j, 0]
        u = float(self.W[j] @ z[:n])
        L = self.limit(j, z)
        if st == SLIP_POS:
            z[2 * n + j] = u - L / kd
        elif st == SLIP_NEG:
            z[2 * n + j] = u + L / kd
        elif st == OPEN:
            z[2 * n + j] = u

    def consistent(self, z, modes):
        z = np.array(z, float)
        modes = list(modes)
        n = self.n
        for j in range(self.k):
            L = self.limit(j, z)
            up = float(self.W[j] @ z[n : 2 * n])
            st = modes[j]
            if L <= 0.0:
                st = OPEN
            elif st == STICK:
                f = float(self.fn_vec(j, STICK)[0] @ z)
                st = SLIP_POS if f > L else SLIP_NEG if f < -L else STICK
            elif st == OPEN:
                st = SLIP_POS if up > 0.0 else SLIP_NEG
            modes[j] = st
            self.enter(z, j, st)
        return z, modes

    # -------------------------------------------------------------- integrator
    def rhs(self, modes, quad):
        A, b0, bc, bs = self.system(modes)
        w, N, n = self.omega, self.N, self.n
        if not quad:
            return lambda t, z: A @ z + b0 + bc * math.cos(w * t) + bs * math.sin(w * t)
        fns = [self.fn_vec(j, st) for j, st in enumerate(modes)]
        f_re, f_im, C = self.f_re, self.f_im, self.C

        def fq(t, zz):
            z = zz[:N]
            cw, sw = math.cos(w * t), math.sin(w * t)
            dz = A @ z + b0 + bc * cw + bs * sw
            v = z[n : 2 * n]
            out = np.empty(N + 2 + self.k)
            out[:N] = dz
            out[N] = float((f_re * cw - f_im * sw) @ v)
            out[N + 1] = float(v @ C @ v)
            for j, (a, a0) in enumerate(fns):
                out[N + 2 + j] = (float(a @ z) + a0) * dz[2 * n + j]
            return out

        return fq

    def run(self, z, modes, t0, t1, *, quad=False, extrema=False):
        """Integrate from (t0, z, modes) to t1 across every contact's transitions. Returns
        (z, modes, t_stick per contact, candidate extrema per DOF (lists) or None)."""
        N, n = self.N, self.n
        z = np.array(z, float)
        modes = list(modes)
        if quad and z.size == N:
            z = np.concatenate([z, np.zeros(2 + self.k)])
        atol = np.concatenate([self.atol, np.full(2 + self.k, 1e-14)]) if quad else self.atol
        max_step = self.T / _N_STRUCT_STEP
        ext = [[z[i]] for i in range(n)] if extrema else None
        t_stick = np.zeros(self.k)
        t = float(t0)
        tiny = 1e-13 * self.T
        switches = 0
        while t1 - t > tiny:
            fun = self.rhs(modes, quad)
            H = [(hv, h0, j, new) for j, st in enumerate(modes) for hv, h0, new in self.leave(j, st)]
            htol = [1e-9 * (float(np.abs(hv[:N]) @ np.abs(z[:N])) + abs(h0) + 1e-300) for hv, h0, _, _ in H]
            solver = DOP853(fun, t, z, t1, rtol=self.rtol, atol=atol, max_step=max_step)
            ta, za, fa = t, z, fun(t, z)
            first = True
            fired = None
            while solver.status == "running":
                solver.step()
                if solver.status == "failed":
                    raise RuntimeError(f"DOP853 failed at t={solver.t!r}")
                tb, zb, fb = solver.t, solver.y, solver.f
                sol = _LazyDense(solver)
                best = None
                for i, (hv, h0, _, _) in enumerate(H):
                    hvp = np.concatenate([hv, np.zeros(zb.size - N)])
                    te = _first_upcrossing(sol, fun, hvp, h0, zb.size, ta, tb, za, zb, fa, fb, first, htol[i])
                    if te is not None and (best is None or te < best[0]):
                        best = (te, i)
                if best is None:
                    tc, zc, fc = tb, zb, fb
                else:
                    tc = best[0]
                    zc = np.array(sol(tc)) if tc > ta else za
                    fc = fun(tc, zc)
                if extrema:
                    for i in range(n):
                        for tr in _component_roots(sol, fun, n + i, ta, tc, za, zc, fa, fc):
                            ext[i].append(sol(tr)[i])
                        ext[i].append(zc[i])
                t_stick += np.array([tc - ta if st == STICK else 0.0 for st in modes])
                ta, za, fa = tc, np.array(zc), np.array(fc)
                first = False
                if best is not None:
                    fired = best[1]
                    break
            z, t = np.array(za), ta
            if fired is not None:
                _, _, j, new = H[fired]
                if new is None:
                    new = SLIP_POS if float(self.W[j] @ z[n : 2 * n]) > 0.0 else SLIP_NEG
                if new != STICK:
                    self.enter(z, j, new)
                modes[j] = new
                switches += 1
                if switches > 100000:
                    raise RuntimeError("too many contact switches (chattering?)")
        return z, modes, t_stick, ext


def _struct_outputs(model, z0, modes0):
    """Outputs of one period from phase 0: amps, offsets per DOF; energies; stick fractions."""
    T, N = model.T, model.N
    z, modes, t_stick, ext = model.run(z0, modes0, 0.0, T, quad=True, extrema=True)
    hi = np.array([max(e) for e in ext])
    lo = np.array([min(e) for e in ext])
    q = z[N:]
    return {
        "amps": 0.5 * (hi - lo),
        "offsets": 0.5 * (hi + lo),
        "e_input": float(q[0]),
        "e_viscous": float(q[1]),
        "e_frictions": q[2:].copy(),
        "stick_fractions": t_stick / T,
        "z0": np.array(z0[:N]),
        "modes0": list(modes0),
    }


def reference_structure_steady_state(
    M,
    K,
    C,
    force,
    W,
    contact_params,
    omega,
    *,
    warmup_periods=20,
    rtol=1e-11,
    settle_tol=1e-10,
    settle_periods=3,
    max_periods=4000,
) -> dict:
    """Event-driven periodic steady state of a structure with k Jenkins contacts.

    M, K, C: n x n; force: length-n complex amplitude (load Re(force e^{i omega t}));
    W: k x n contact weights (u = W q); contact_params: k x 3 rows (kd, mu_n0, mu_gamma).
    Returns a dict: amps, offsets (per DOF), e_input, e_viscous, e_frictions,
    stick_fractions (per contact), z0 and modes0 (the state at phase 0), change (the largest
    scaled change of the state over each of the last settle_periods periods), method
    ('newton' or 'plain'), periods and seconds.
    """
    t_start = time.perf_counter()
    model = _Structure(M, K, C, force, W, contact_params, omega, rtol)
    N, T = model.N, model.T
    z = np.zeros(N)
    modes = [STICK if p[1] > 0.0 else OPEN for p in model.cp]
    periods = 0
    for _ in range(warmup_periods):
        z, modes, _, _ = model.run(z, modes, 0.0, T)
        periods += 1
    scale = _struct_scale(model, z, modes)
    model.atol = 0.01 * rtol * scale
    method = "newton"
    try:
        z, modes, used = _struct_newton(model, z, modes, scale)
        periods += used
    except (RuntimeError, np.linalg.LinAlgError):
        method = "plain"
    quiet = 0
    changes = []
    while quiet < settle_periods:
        z1, modes1, _, _ = model.run(z, modes, 0.0, T)
        periods += 1
        change = float(np.max(np.abs(z1 - z) / scale))
        changes.append(change)
        quiet = quiet + 1 if change < settle_tol else 0
        if quiet == 0 and method == "newton" and len(changes) > 20:
            method = "plain"
        z, modes = z1, modes1
        if periods > max_periods:
            raise RuntimeError(f"reference did not settle (last change {change:.2e})")
    out = _struct_outputs(model, z, modes)
    out.update(
        change=max(changes[-settle_periods:]),
        method=method,
        periods=periods,
        seconds=time.perf_counter() - t_start,
    )
    return out


def _struct_scale(model, z, modes):
    """Per-component scale of the state: the range over one sampled period, floored."""
    n, T = model.n, model.T
    zs = [z]
    zc, mc = z, modes
    for i in range(16):
        zc, mc, _, _ = model.run(zc, mc, i * T / 16, (i + 1) * T / 16)
        zs.append(zc)
    Z = np.abs(np.array(zs)).max(axis=0)
    D = max(Z[:n].max(), 1e-300)
    sc = np.maximum(Z, 1e-6 * D)
    sc[n : 2 * n] = np.maximum(sc[n : 2 * n], 1e-6 * model.omega * D)
    sc[:n] = np.maximum(sc[:n], 1e-3 * D)
    sc[n : 2 * n] = np.maximum(sc[n : 2 * n], 1e-3 * model.omega * D)
    sc[2 * n :] = np.maximum(sc[2 * n :], 1e-3 * D)
    return sc


def _struct_newton(model, z, modes, scale, max_iter=12, h=1e-7):
    """Damped Newton on the scaled period map at phase 0; least squares (neutral slips)."""
    T, N = model.T, model.N
    used = 0

    def G(x, hint):
        zz, mm = model.consistent(x * scale, hint)
        z1, m1, _, _ = model.run(zz, mm, 0.0, T)
        return z1 / scale - zz / scale, zz, mm, m1

    x = z / scale
    F, zz, mm, m1 = G(x, modes)
    used += 1
    for _ in range(max_iter):
        nF = float(np.max(np.abs(F)))
        if nF < 1e-12:
            return zz, mm, used
        J = np.empty((N, N))
        for c in range(N):
            xp = x.copy()
            xp[c] += h
            J[:, c] = (G(xp, mm)[0] - F) / h
            used += 1
        dx = np.linalg.lstsq(J, -F, rcond=1e-10)[0]
        lam = 1.0
        for _ in range(6):
            Ft, zt, mt, m1t = G(x + lam * dx, mm)
            used += 1
            if np.max(np.abs(Ft)) < nF:
                break
            lam *= 0.5
        else:
            raise RuntimeError("reference Newton stalled")
        x, F, zz, mm = zt / scale, Ft, zt, mt
    if float(np.max(np.abs(F))) < 1e-9:
        return zz, mm, used
    raise RuntimeError("reference Newton did not converge")
