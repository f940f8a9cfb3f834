"""Independent, slow-but-exact reference integrator for linear structures with gap (stop) elements.

This module is deliberately independent of ``tfd_fast``: it uses only numpy and scipy and is
meant as a yard-stick for the fast engine's contact (gap) elements.

Physics
-------
A linear structure with ``n`` DOFs ``q``::

    M q'' + C q' + K q = Re(force e^{i omega t}) + sum_j g_j(q)

(``force`` complex, so the load is ``force.real cos(omega t) - force.imag sin(omega t)``).
Each gap ``(w, k, gap, two_sided)`` acts on ``u = w . q`` with the force on the structure::

    g(q) = -w k max(0, u - gap)                      one-sided: a stop at u = +gap
    g(q) = -w k max(0, u - gap) - w k min(0, u + gap)   two-sided: stops at +gap and -gap

``gap`` may be zero or negative (interference: pressed at rest; for two-sided with gap < 0 both
stops press at once for |u| < -gap, which the formula defines without ambiguity).  The force is
continuous in q; only its slope jumps at u = gap (and u = -gap).  The gap springs are
conservative, so at steady state the work of the load per period equals the energy dissipated
by C (``e_in == e_visc``), which the self-checks use.

Internally every gap is split into one or two *stops*, ``(w, k, s, gap)`` with ``s = +1`` (the
stop at +gap) or ``s = -1`` (the stop at -gap), each pressed iff ``s u - gap > 0`` and then
adding the force ``-w k s (s u - gap)``: a stiffness ``k w w^T`` and a constant load
``k s gap w``.

Method
------
Within each combination of stop states the ODE is linear with harmonic forcing, and it is
integrated with scipy's DOP853 (rtol 1e-12, atol 1e-3 rtol times the response scale of each
component), one accepted step at a time.  After each step, every transition function (for a
stop: ``h = d (s u - gap)`` with ``d = +1`` when apart, ``-1`` when pressed, so that the
transition is always ``h`` rising through 0) is sampled on the step's dense interpolant at 9
points together with its time derivative ``h' = d s w . q'`` (exact from the interpolated
velocity).  A crossing is a sign change of ``h`` on a sub-interval; a grazing contact (``h``
rises towards zero and falls back inside the sub-interval) is found from a sign change of
``h'`` (+ to -): its root is located and ``h`` is tested there.  The first crossing of all
functions is located with brentq to machine precision and the integration restarts in the new
state at that instant.  The function that just fired sits at zero at the restart; it is
disarmed until it has passed its first local minimum (the root of ``h'`` going - to +), i.e.
until it has moved away from zero and turned back, so it cannot re-fire at the restart point
yet a short contact/separation right after the restart is still caught.  Another function found
at zero at a restart (simultaneous events, e.g. a two-sided gap of size 0 where leaving one stop
is reaching the other) fires at once if it is rising, and is disarmed like the fired one if it
is falling.

Why not ``solve_ivp(events=...)``: it compares the signs of the event functions at step ends
only, so a contact that begins and ends inside one step (grazing: a 1e-6 penetration of a unit
amplitude lasts ~1e-3 of a period, the steps are ~1/30 of a period) is silently missed.

Steady state: a warm-up from rest (q = q' = 0, stop states from u = 0) of enough periods for
the slowest free decay to shrink by ~1e-3 (10 to 200 periods), then Newton on the fixed point
of the period map P(z) = z, z = (q, q') at phase 0 (forward-difference Jacobian, relative step
1e-7 of the response scale, step halving on the scaled max-norm residual).  The stop states at
phase 0 are a function of z (pressed iff ``s u - gap > 0``), so P is a function of z alone; as
the gap force is continuous the period map is C^1 away from grazing orbits.  If Newton fails,
plain period-by-period integration is continued until the change per period is below 1e-11 of
the response scale.  The Floquet multipliers are the eigenvalues of a forward-difference
Jacobian of P at the converged point (largest modulus reported).  One more period is then
integrated from the converged phase-0 state with the energies and first-harmonic integrals as
extra ODE components, and the extrema of each DOF located as roots of ``q_i'`` inside each step
(and at segment ends).

Outputs (see ``reference_gap_steady_state``) are numpy arrays / floats; non-convergence is
reported in ``status``, never raised.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

__all__ = ["reference_gap_steady_state"]

_NS = 8  # sub-intervals of each accepted step on which the transition functions are sampled
_EPS = np.finfo(float).eps


class _Budget(Exception):
    """The period budget (max_periods) is spent."""


class _GapSystem:
    """Piecewise-linear first-order system dz/dt = A[st] z + b[st] + fc cos(wt) + fs sin(wt)."""

    def __init__(self, M, C, K, force, omega, gaps, rtol, max_periods):
        M = np.atleast_2d(np.asarray(M, dtype=float))
        C = np.atleast_2d(np.asarray(C, dtype=float))
        K = np.atleast_2d(np.asarray(K, dtype=float))
        n = M.shape[0]
        if M.shape != (n, n) or C.shape != (n, n) or K.shape != (n, n):
            raise ValueError("M, C, K must be n x n")
        force = np.atleast_1d(np.asarray(force, dtype=complex)).reshape(-1)
        if force.shape != (n,):
            raise ValueError("force must have length n")
        self.n = n
        self.M, self.C, self.K = M, C, K
        self.Fr, self.Fi = force.real.copy(), force.imag.copy()
        self.force = force
        self.omega = float(omega)
        if not self.omega > 0.0:
            raise ValueError("omega must be positive")
        self.T = 2.0 * math.pi / self.omega
        self.rtol = float(rtol)
        self.max_periods = int(max_periods)
        self.periods = 0
        self.max_step = self.T / 20.0
        self.xtol = 4.0 * _EPS * self.T

        # stops: (w, k, s, gap, gap index)
        self.stops = []
        self.gap_stops = []
        for gi, g in enumerate(gaps):
            w, kg, gp, two = g
            w = np.atleast_1d(np.asarray(w, dtype=float)).reshape(-1)
            if w.shape != (n,):
                raise ValueError(f"gap {gi}: w must have length n")
            kg, gp = float(kg), float(gp)
            if not kg > 0.0:
                raise ValueError(f"gap {gi}: k must be positive")
            idx = [len(self.stops)]
            self.stops.append((w, kg, 1.0, gp, gi))
            if bool(two):
                idx.append(len(self.stops))
                self.stops.append((w, kg, -1.0, gp, gi))
            self.gap_stops.append(idx)
        self.ns = len(self.stops)

        self.Minv = np.linalg.inv(M)
        nz = 2 * n
        self.nz = nz
        self.nq = 2 + 2 * n  # e_in, e_visc, int q cos, int q sin
        self.fc = np.zeros(nz)
        self.fs = np.zeros(nz)
        self.fc[n:] = self.Minv @ self.Fr
        self.fs[n:] = -self.Minv @ self.Fi
        self._sys = {}
        self.set_scale(self._linear_scale())

    # ------------------------------------------------------------------ systems and states
    def system(self, st):
        """(A, b) of the stop-state tuple st (cached)."""
        got = self._sys.get(st)
        if got is None:
            n = self.n
            Keff = self.K.copy()
            load = np.zeros(n)
            for on, (w, kg, s, gp, _) in zip(st, self.stops):
                if on:
                    Keff += kg * np.outer(w, w)
                    load += kg * s * gp * w
            A = np.zeros((2 * n, 2 * n))
            A[:n, n:] = np.eye(n)
            A[n:, :n] = -self.Minv @ Keff
            A[n:, n:] = -self.Minv @ self.C
            b = np.zeros(2 * n)
            b[n:] = self.Minv @ load
            got = (A, b, Keff, load)
            self._sys[st] = got
        return got

    def state_of(self, z):
        """Stop states consistent with z: pressed iff s u - gap > 0 (at 0: iff s u' > 0)."""
        n = self.n
        out = []
        for w, _, s, gp, _ in self.stops:
            h = s * float(w @ z[:n]) - gp
            out.append(bool(h > 0.0 or (h == 0.0 and s * float(w @ z[n : 2 * n]) > 0.0)))
        return tuple(out)

    def functions(self, st):
        """Transition functions h = hv . q + h0 (fire when h rises through 0) of state st."""
        H = []
        for on, (w, _, s, gp, _) in zip(st, self.stops):
            d = -1.0 if on else 1.0
            H.append((d * s * w, -d * gp))
        return H

    # ------------------------------------------------------------------ scales
    def _linear_scale(self):
        """Rough response scale: free linear amplitude plus the static offset of stops pressed
        at rest, per DOF."""
        n, w = self.n, self.omega
        Z = self.K - w * w * self.M + 1j * w * self.C
        try:
            X = np.abs(np.linalg.solve(Z, self.force))
        except np.linalg.LinAlgError:
            X = np.full(n, np.inf)
        st0 = self.state_of(np.zeros(2 * n))
        _, _, Keff, load = self.system(st0)
        try:
            qs = np.abs(np.linalg.solve(Keff, load))
        except np.linalg.LinAlgError:
            qs = np.zeros(n)
        gps = [abs(g[3]) for g in self.stops]
        sq = X + qs
        if not np.all(np.isfinite(sq)):
            sq = np.full(n, max([1.0] + gps))
        big = float(np.max(sq)) if sq.size else 0.0
        if not big > 0.0:
            big = max([1.0] + gps)
        sq = np.maximum(sq, 1e-6 * big)
        return np.concatenate([sq, w * sq])

    def set_scale(self, scale):
        """Response scale per component of z: atol and Newton scaling follow it."""
        n, T = self.n, self.T
        sc = np.asarray(scale, dtype=float).copy()
        self.scale = sc
        sq, sv = sc[:n], sc[n:]
        qs = np.empty(self.nq)
        qs[0] = float(np.abs(self.force) @ sv) * T
        qs[1] = float(sv @ np.abs(self.C) @ sv) * T
        qs[2 : 2 + n] = sq * T
        qs[2 + n :] = sq * T
        qs = np.maximum(qs, 1e-300)
        self.qscale = qs
        self.atol = 1e-3 * self.rtol * sc
        self.atol_q = np.concatenate([self.atol, 1e-3 * self.rtol * qs])

    # ------------------------------------------------------------------ right-hand sides
    def rhs(self, st, quad):
        A, b, _, _ = self.system(st)
        fc, fs, w = self.fc, self.fs, self.omega
        if not quad:

            def f(t, y):
                return A @ y + (b + fc * math.cos(w * t) + fs * math.sin(w * t))

            return f

        n, nz = self.n, self.nz
        Fr, Fi, C = self.Fr, self.Fi, self.C
        size = nz + self.nq

        def fq(t, y):
            c, s = math.cos(w * t), math.sin(w * t)
            z = y[:nz]
            q, v = z[:n], z[n:]
            out = np.empty(size)
            out[:nz] = A @ z + (b + fc * c + fs * s)
            out[nz] = float(v @ (Fr * c - Fi * s))
            out[nz + 1] = float(v @ (C @ v))
            out[nz + 2 : nz + 2 + n] = q * c
            out[nz + 2 + n :] = q * s
            return out

        return fq

    # ------------------------------------------------------------------ root helpers
    def _root(self, f, a, b):
        """Root of f in [a, b]; without a sign change (rounding) the endpoint nearer zero."""
        fa, fb = f(a), f(b)
        if fa == 0.0:
            return a
        if fb == 0.0:
            return b
        if (fa > 0.0) == (fb > 0.0):
            return a if abs(fa) <= abs(fb) else b
        return brentq(f, a, b, xtol=self.xtol, rtol=4.0 * _EPS, maxiter=300)

    def _scan(self, j, hv, h0, armed, dense, ts, Y):
        """First time in the step where transition function j rises through zero, or None.

        ``armed[j]`` False: the function may only fire after its first local minimum (it has
        just fired, or sat at zero falling, at the start of the segment); it is armed there.
        """
        n = self.n
        h = hv @ Y[:n] + h0
        hd = hv @ Y[n : 2 * n]

        def hf(t):
            return float(hv @ dense(t)[:n]) + h0

        def hdf(t):
            return float(hv @ dense(t)[n : 2 * n])

        # h < 0 at the scan start ta (armed); each sub-interval [ta, tb] is checked in turn
        i0 = 0
        if not armed[j]:
            tm = None
            for i in range(_NS):
                if i == 0 and (hd[0] > 0.0 or (hd[0] == 0.0 and hd[1] > 0.0)):
                    tm, i0 = ts[0], 0
                    break
                if hd[i] < 0.0 <= hd[i + 1]:
                    tm, i0 = self._root(hdf, ts[i], ts[i + 1]), i
                    break
            if tm is None:
                return None
            armed[j] = True
            hm = hf(tm)
            if hm >= 0.0:
                return tm
            ta, hda = tm, hdf(tm)
        else:
            if h[0] >= 0.0:
                return ts[0]
            ta, hda = ts[0], hd[0]
        for i in range(i0, _NS):
            tb, hb, hdb = ts[i + 1], h[i + 1], hd[i + 1]
            if tb > ta:
                if hb >= 0.0:
                    return self._root(hf, ta, tb)
                if hda > 0.0 > hdb:  # a maximum inside: grazing check
                    tm = self._root(hdf, ta, tb)
                    if hf(tm) >= 0.0:
                        return self._root(hf, ta, tm)
            ta, hda = tb, hdb
        return None

    # ------------------------------------------------------------------ integrator
    def run(self, z, t0, t1, *, quad=False, record=False, max_events=100000):
        """Integrate from (t0, z) to t1 across stop transitions (stop states from z).

        Returns a dict: y (end state, quadratures appended when quad), segments
        [(ta, tb, state)], events [(t, stop)], and when record: qmax, qmin (extrema of each
        DOF) and absmax (max |z_i| over the samples).
        """
        n, nz = self.n, self.nz
        y = np.array(z, dtype=float)
        if quad and y.size == nz:
            y = np.concatenate([y, np.zeros(self.nq)])
        st = list(self.state_of(y[:nz]))
        atol = self.atol_q if quad else self.atol
        t = float(t0)
        tiny = 1e-14 * self.T
        segs, events = [], []
        rec = None
        if record:
            rec = {"qmax": y[:n].copy(), "qmin": y[:n].copy(), "absmax": np.abs(y[:nz])}
        htol = [1e-10 * (float(np.abs(w) @ self.scale[:n]) + abs(gp)) for w, _, _, gp, _ in self.stops]
        fired = None
        stall = 0
        while t1 - t > tiny:
            stt = tuple(st)
            H = self.functions(stt)
            armed = [True] * self.ns
            now = None
            q, v = y[:n], y[n:nz]
            for j, (hv, h0) in enumerate(H):
                hj, hdj = float(hv @ q) + h0, float(hv @ v)
                if j == fired:
                    armed[j] = False
                elif hj >= 0.0:
                    if hdj > 0.0 or hj > htol[j]:
                        now = j
                        break
                    armed[j] = False
            if now is None:
                fun = self.rhs(stt, quad)
                solver = DOP853(fun, t, y, t1, rtol=self.rtol, atol=atol, max_step=self.max_step)
                ta, ya = t, y
                hit = None
                tc, yc = t, y
                while solver.status == "running":
                    solver.step()
                    if solver.status == "failed":
                        raise RuntimeError(f"DOP853 failed at t={solver.t!r}")
                    tb, yb = solver.t, solver.y.copy()
                    dense = solver.dense_output()
                    ts = np.linspace(ta, tb, _NS + 1)
                    Y = np.empty((y.size, _NS + 1))
                    Y[:, 0], Y[:, -1] = ya, yb
                    Y[:, 1:-1] = dense(ts[1:-1])
                    best = None
                    for j, (hv, h0) in enumerate(H):
                        tj = self._scan(j, hv, h0, armed, dense, ts, Y)
                        if tj is not None and (best is None or tj < best[0]):
                            best = (tj, j)
                    if best is None:
                        tc, yc = tb, yb
                    else:
                        tc = best[0]
                        yc = ya.copy() if tc <= ta else (yb if tc >= tb else np.asarray(dense(tc)))
                    if record:
                        self._record(rec, dense, ta, tc, tb, ts, Y)
                    if best is not None:
                        hit = best[1]
                        break
                    ta, ya = tb, yb
            else:
                hit, tc, yc = now, t, y
            segs.append((t, tc, stt))
            stall = stall + 1 if tc - t <= 1e-12 * self.T else 0
            if stall > 50:
                raise RuntimeError(f"stop states chattering at t={tc!r}")
            y, t = np.array(yc, dtype=float), tc
            if hit is None:
                break
            st[hit] = not st[hit]
            events.append((tc, hit))
            fired = hit
            if len(events) > max_events:
                raise RuntimeError("too many stop transitions")
        out = {"y": y, "segments": segs, "events": events}
        if record:
            out.update(rec)
        return out

    def _record(self, rec, dense, ta, tc, tb, ts, Y):
        """Extrema of each DOF on [ta, tc]: sample values and roots of q_i' (from dense)."""
        n, nz = self.n, self.nz
        if tc <= ta:
            return
        if tc < tb:
            ts = np.linspace(ta, tc, _NS + 1)
            Y2 = np.empty_like(Y)
            Y2[:, 0] = Y[:, 0]
            Y2[:, 1:] = dense(ts[1:])
            Y = Y2
        rec["absmax"] = np.maximum(rec["absmax"], np.max(np.abs(Y[:nz]), axis=1))
        rec["qmax"] = np.maximum(rec["qmax"], np.max(Y[:n], axis=1))
        rec["qmin"] = np.minimum(rec["qmin"], np.min(Y[:n], axis=1))
        for i in range(n):
            vi = Y[n + i]
            for k in range(_NS):
                if (vi[k] > 0.0) != (vi[k + 1] > 0.0):
                    tr = self._root(lambda t, i=i: float(dense(t)[n + i]), ts[k], ts[k + 1])
                    qi = float(dense(tr)[i])
                    rec["qmax"][i] = max(rec["qmax"][i], qi)
                    rec["qmin"][i] = min(rec["qmin"][i], qi)

    # ------------------------------------------------------------------ period map
    def period(self, z, **kw):
        if self.periods >= self.max_periods:
            raise _Budget()
        self.periods += 1
        return self.run(z, 0.0, self.T, **kw)

    def P(self, z):
        return self.period(z)["y"][: self.nz]

    def decay_rate(self):
        """Slowest free decay rate, over the free system and the all-pressed system."""
        rates = []
        for st in {tuple([False] * self.ns), tuple([True] * self.ns)}:
            A = self.system(st)[0]
            rates.append(float(np.min(-np.linalg.eigvals(A).real)))
        return min(rates)


# ---------------------------------------------------------------------- steady state
def _jacobian(sys, z, Pz, h=1e-7):
    """Forward-difference Jacobian of P at z, in scaled variables (z / scale)."""
    sc = sys.scale
    nz = sys.nz
    J = np.empty((nz, nz))
    for i in range(nz):
        zp = z.copy()
        zp[i] += h * sc[i]
        J[:, i] = (sys.P(zp) - Pz) / (h * sc[i]) * sc[i] / sc
    return J


def _newton(sys, z, ftol=1e-11, max_iter=25):
    """Damped Newton on P(z) = z; returns (z, residual, converged)."""
    sc = sys.scale
    Pz = sys.P(z)
    g = (Pz - z) / sc
    err = float(np.max(np.abs(g)))
    for _ in range(max_iter):
        if err < ftol:
            return z, err, True
        J = _jacobian(sys, z, Pz) - np.eye(sys.nz)
        try:
            dx = np.linalg.solve(J, -g)
        except np.linalg.LinAlgError:
            return z, err, False
        lam = 1.0
        while True:
            zn = z + lam * dx * sc
            Pn = sys.P(zn)
            gn = (Pn - zn) / sc
            errn = float(np.max(np.abs(gn)))
            if errn < (1.0 - 0.1 * lam) * err or errn < ftol:
                break
            lam *= 0.5
            if lam < 1.0 / 64.0:
                return z, err, False
        z, Pz, g, err = zn, Pn, gn, errn
    return z, err, err < ftol


def _plain(sys, z, tol=1e-11):
    """Period-by-period integration until the change per period is < tol (scaled)."""
    sc = sys.scale
    while True:
        zn = sys.P(z)
        d = float(np.max(np.abs(zn - z) / sc))
        z = zn
        if d < tol:
            return z, d


def _nan_result(n, ng, periods, status):
    nan = np.full(n, np.nan)
    return {
        "qmax": nan.copy(),
        "qmin": nan.copy(),
        "amp": nan.copy(),
        "e_in": math.nan,
        "e_visc": math.nan,
        "hc": nan.copy(),
        "hs": nan.copy(),
        "closed_fraction": np.full(ng, np.nan),
        "transitions": np.full(ng, -1, dtype=int),
        "floquet": math.nan,
        "periods": periods,
        "status": status,
        "z0": np.full(2 * n, np.nan),
        "residual": math.nan,
    }


def reference_gap_steady_state(M, C, K, force, omega, gaps, *, rtol=1e-12, max_periods=4000) -> dict:
    """Periodic steady state of ``M q'' + C q' + K q = Re(force e^{i omega t}) + gap forces``.

    ``gaps``: sequence of ``(w, k, gap, two_sided)`` (see the module docstring).  Returns a dict:

    * ``qmax``, ``qmin`` (n,): max and min of each DOF over the steady period; ``amp`` (n,):
      ``0.5 (qmax - qmin)``;
    * ``e_in``: work of the external load over one period; ``e_visc``: energy dissipated by C
      over one period (equal at steady state);
    * ``hc``, ``hs`` (n,): first-harmonic coefficients, ``(omega/pi) int_0^T q_i cos(omega t)``
      and likewise with sin, t = 0 the phase of the force;
    * ``closed_fraction`` (n_gaps,): share of the period each gap is pressed (either side);
    * ``transitions`` (n_gaps,): number of state changes of each gap per period (simultaneous
      switches of both stops of a two-sided gap count once);
    * ``floquet``: largest modulus of the Floquet multipliers of the orbit found;
    * ``periods``: periods integrated in all; ``status``: ``'ok'`` or what failed;
    * ``z0`` (2n,): the converged phase-0 state (q, q'); ``residual``: max scaled |P(z0) - z0|.
    """
    sys = _GapSystem(M, C, K, force, omega, gaps, rtol, max_periods)
    n, ng, nz = sys.n, len(sys.gap_stops), sys.nz
    status = "ok"
    z = np.zeros(nz)
    try:
        # warm-up from rest
        sigma = sys.decay_rate()
        if sigma > 0.0:
            nw = int(min(200, max(10, math.ceil(math.log(1e3) / (sigma * sys.T)))))
        else:
            nw = 10
        nw = max(1, min(nw, sys.max_periods // 4))
        for _ in range(nw - 1):
            z = sys.P(z)
        r = sys.period(z, record=True)
        z = r["y"][:nz]
        sc = r["absmax"].copy()
        big_q = max(float(np.max(sc[:n])), 1e-300)
        big_v = max(float(np.max(sc[n:])), 1e-300)
        sc[:n] = np.maximum(sc[:n], 1e-6 * big_q)
        sc[n:] = np.maximum(sc[n:], 1e-6 * big_v)
        if not np.all(sc > 1e-290):
            sc = sys.scale
        sys.set_scale(sc)

        zs, err, ok = _newton(sys, z)
        if not ok:
            zs, err = _plain(sys, zs if np.all(np.isfinite(zs)) else z)
        z = zs
        Pz = sys.P(z)
        res = float(np.max(np.abs(Pz - z) / sys.scale))
        J = _jacobian(sys, z, Pz)
        floq = float(np.max(np.abs(np.linalg.eigvals(J))))
        if not floq < 1.0:
            status = f"unstable orbit: largest Floquet multiplier {floq:.6g} >= 1"
    except _Budget:
        status = f"not converged within max_periods={sys.max_periods}"
        floq, res = math.nan, math.nan
    except (RuntimeError, np.linalg.LinAlgError) as e:
        return _nan_result(n, ng, sys.periods, f"failed: {e}")

    # the output period, from the converged phase-0 state
    try:
        sys.max_periods = sys.periods + 1
        out = sys.period(z, quad=True, record=True)
    except (RuntimeError, _Budget) as e:
        return _nan_result(n, ng, sys.periods, f"failed in the output period: {e}")
    y = out["y"]
    T, w = sys.T, sys.omega
    closed = np.zeros(ng)
    trans = np.zeros(ng, dtype=int)
    long_segs = [(ta, tb, st) for ta, tb, st in out["segments"] if tb - ta > 1e-12 * T]
    for g, idx in enumerate(sys.gap_stops):
        closed[g] = sum(tb - ta for ta, tb, st in out["segments"] if any(st[j] for j in idx)) / T
        seq = [tuple(st[j] for j in idx) for _, _, st in long_segs]
        if seq:
            trans[g] = sum(1 for a, b in zip(seq, seq[1:]) if a != b) + (seq[-1] != seq[0])
    qmax, qmin = out["qmax"], out["qmin"]
    return {
        "qmax": qmax,
        "qmin": qmin,
        "amp": 0.5 * (qmax - qmin),
        "e_in": float(y[nz]),
        "e_visc": float(y[nz + 1]),
        "hc": (w / math.pi) * y[nz + 2 : nz + 2 + n],
        "hs": (w / math.pi) * y[nz + 2 + n : nz + 2 + 2 * n],
        "closed_fraction": closed,
        "transitions": trans,
        "floquet": floq,
        "periods": sys.periods,
        "status": status,
        "z0": np.array(z),
        "residual": res,
    }
