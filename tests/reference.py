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

Within every joint state the equations are linear with harmonic forcing, so
each state is integrated with ``scipy.integrate.solve_ivp`` (DOP853, tight
tolerances) and every transition is located exactly by a terminal event,
after which the integration restarts in the new state.  Event directions are
chosen so that the event that just fired (which sits at zero at the start of
the new segment) cannot re-trigger.

The steady state is obtained by a short warm-up from rest followed by a Newton
solve of the fixed point of the period map on the continuous state, on a
Poincare section placed in the middle of the longest joint-state segment of
the last warm-up period (so that the section is far from any transition).
One more period is then integrated from the phase-0 point of the converged
orbit, and all outputs are taken from that period.

Model is "tunable" iff ``'md' in params``.  The continuous state vector is
``z = (x, x', s)`` for one_dof and ``z = (x, x', y, y', s)`` for tunable.
``|mu_gamma| < 1`` is assumed (the slip direction is then the sign of u').
"""

from __future__ import annotations

import math
import time

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import root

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
        p = {k: float(v) for k, v in params.items()}
        self.tunable = "md" in params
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
        X = max(self.scale[0], self.scale[self.i_s], self.scale[self.iy] if self.tunable else 0.0)
        E = max(abs(self.f0) * X * math.pi, 1e-300)
        qs = np.empty(_NQ)
        qs[_Q_EIN] = qs[_Q_EVIS] = qs[_Q_EFRIC] = E
        qs[_Q_XCOS] = qs[_Q_XSIN] = X * self.T
        self.qscale = qs
        self.atol = 0.1 * self.rtol * self.scale
        self.atol_q = np.concatenate([self.atol, 0.1 * self.rtol * qs])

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

    @staticmethod
    def _lin_event(gvec, g0, direction, terminal, n):
        def ev(t, z):
            return float(gvec @ z[:n]) + g0

        ev.terminal = terminal
        ev.direction = direction
        return ev

    @staticmethod
    def _comp_event(i):
        def ev(t, z):
            return z[i]

        ev.terminal = False
        ev.direction = 0.0
        return ev

    def run(self, z, st, t0, t1, *, quad=False, extrema=False, dense=False, max_switches=100000):
        """Integrate from (t0, z, st) to t1 across joint transitions.

        Returns a dict with z (end state, with quadratures appended when quad),
        state (end joint state), segments [(ta, tb, state, sol_or_None)], and
        when extrema the candidate extreme values xs, ys.
        """
        n = self.n
        z = np.array(z, dtype=float)
        if quad and z.size == n:
            z = np.concatenate([z, np.zeros(_NQ)])
        atol = self.atol_q if quad else self.atol
        max_step = self.T / 32.0
        segs = []
        xs, ys = [z[0]], [z[self.iy]] if self.tunable else [0.0]
        t = float(t0)
        stall = 0
        nsw = 0
        tiny = 1e-13 * self.T
        while t1 - t > tiny:
            trans = self.transitions[st]
            events = [self._lin_event(g, g0, d, True, n) for (g, g0, d, _) in trans]
            k_ext = len(events)
            if extrema:
                events.append(self._comp_event(self.iv))
                if self.tunable:
                    events.append(self._comp_event(self.iw))
            sol = solve_ivp(
                self._rhs(st, quad),
                (t, t1),
                z,
                method="DOP853",
                rtol=self.rtol,
                atol=atol,
                events=events if events else None,
                dense_output=dense,
                max_step=max_step,
            )
            if not sol.success:
                raise RuntimeError(f"solve_ivp failed: {sol.message}")
            tb = float(sol.t[-1])
            zb = np.array(sol.y[:, -1])
            if extrema:
                for ye in sol.y_events[k_ext]:
                    xs.append(ye[0])
                if self.tunable:
                    for ye in sol.y_events[k_ext + 1]:
                        ys.append(ye[self.iy])
                xs.append(zb[0])
                if self.tunable:
                    ys.append(zb[self.iy])
            segs.append((t, tb, st, sol.sol if dense else None))
            if sol.status == 1:
                fired = [j for j in range(k_ext) if len(sol.t_events[j]) > 0]
                if len(fired) != 1:
                    raise RuntimeError("ambiguous terminal event")
                new = trans[fired[0]][3]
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


def _rest(model: _Model):
    z = np.zeros(model.n)
    st = STICK if model.mu_n0 > 0.0 else OPEN
    return z, st


def _scale_from_period(model: _Model, z, st) -> np.ndarray:
    """Response scales (max |component|) from one densely sampled period."""
    r = model.run(z, st, 0.0, model.T, dense=True)
    zs = []
    for ta, tb, _, sol in r["segments"]:
        if tb > ta:
            zs.append(sol(np.linspace(ta, tb, 17)))
    Z = np.abs(np.concatenate(zs, axis=1)).max(axis=1)
    n = model.n
    if model.tunable:
        D = max(Z[0], Z[2])
        Vel = max(Z[1], Z[3])
        umax = float(np.abs(np.concatenate(zs, axis=1)[0] - np.concatenate(zs, axis=1)[2]).max())
    else:
        D, Vel, umax = Z[0], Z[1], Z[0]
    if not D > 0.0:
        return model.scale
    sc = np.empty(n)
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
    res = root(sec.G, np.array(xi0, dtype=float), jac=lambda x: sec.jac(x), method="hybr",
               options={"xtol": 1e-13})
    F = sec.G(res.x)
    nF = float(np.max(np.abs(F)))
    return res.x, nF, nF < 1e-9


def _plain(model: _Model, z, st, max_periods=20000, tol=1e-12):
    """Plain integration, period by period from phase 0, until z(T) == z(0)."""
    for p in range(max_periods):
        r = model.run(z, st, 0.0, model.T)
        d = float(np.max(np.abs((r["z"] - z) / model.scale)))
        z, st = r["z"], r["state"]
        if d < tol:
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
        "amp": 0.5 * (xs.max() - xs.min()),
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
    return out


def reference_steady_state(params: dict, omega: float, *, warmup_periods: int = 30,
                           rtol: float = 1e-12) -> dict:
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
      method                 'newton', 'scipy-root' or 'plain'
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

    # Poincare section in the middle of the longest segment of the last period
    lengths = [tb - ta for ta, tb, _, _ in segs]
    j = int(np.argmax(lengths))
    ta, tb, st_sec, _ = segs[j]
    pure = all(s_ == st_sec for _, _, s_, _ in segs)
    if pure:
        t_s = 0.0
        z_s, st_s = z, st
    else:
        t_s = 0.5 * (ta + tb)
        rr = model.run(z, st, 0.0, t_s)
        z_s, st_s = rr["z"], rr["state"]
    if st_s == STICK:
        mode = "fixed_s" if pure else "full"
    else:
        mode = "derived"

    method = None
    xi = None
    for attempt in range(2):
        sec = _Section(model, t_s, st_s, mode, z_s)
        try:
            xi, nF, ok = _newton(sec, sec.xi_of(z_s))
            method = "newton"
            if not ok:
                xi, nF, ok = _scipy_root(sec, xi)
                method = "scipy-root"
        except (RuntimeError, np.linalg.LinAlgError):
            ok = False
        if ok and mode == "fixed_s":
            # check the neutral direction: with s fixed the orbit must really stay stuck
            zc, stc = sec.to_z(xi)
            rr = model.run(zc, stc, t_s, t_s + T)
            if abs(rr["z"][model.i_s] - zc[model.i_s]) > 1e-10 * model.scale[model.i_s]:
                mode, z_s, st_s = "full", zc, stc
                continue
        break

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
    out["seconds"] = time.perf_counter() - t_start
    return out


def reference_time_history(params: dict, omega: float, periods: float, *,
                           samples_per_period: int = 256, rtol: float = 1e-12):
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
        fn[i] = model.fn(zi, s_) if s_ != OPEN else 0.0
    return t, x, y, fn
