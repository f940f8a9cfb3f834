"""Independent, slow-but-exact reference integrator for the 2D (Yang-Menq) friction contact.

This module is deliberately independent of ``tfd_fast``: it uses only numpy and scipy and is
meant as a yard-stick for the fast engine's 2D friction contact (DESIGN section 10).

Physics
-------
A linear structure with ``n`` DOFs ``q``::

    M q'' + C q' + K q = Re(force e^{i omega t}) + sum_j (contact forces of contact j)

(``force`` complex: the load is ``force.real cos(omega t) - force.imag sin(omega t)``).  Each
contact ``(w_t, w_n, kt, kn, mu, n0)`` acts on ``u = w_t . q`` (tangential) and ``v = w_n . q``
(normal, ``v > 0`` presses the contact together):

* normal force ``N = max(0, n0 + kn v)``, acting on the structure as ``-w_n (N - n0)`` (the
  preload ``n0`` is balanced at ``q = 0``; a separated contact feels ``+n0 w_n``);
* tangential force ``f_t`` of a Jenkins slider (spring ``kt`` in series with a Coulomb slider
  of limit ``L = mu N``, slip ``s``), acting on the structure as ``-w_t f_t``.

Contact states (``f_t`` and ``N`` are continuous across every transition):

* STICK: ``s' = 0``, ``f_t = kt (u - s)``; leaves to SLIP_POS when ``f_t - L`` rises through 0,
  to SLIP_NEG when ``-f_t - L`` rises through 0, to SEP when ``n0 + kn v`` falls through 0.
* SLIP_POS: ``f_t = +L``, ``s = u - mu N / kt`` (``s' = u' - mu kn v' / kt``); sticks when
  ``kt u' - L'`` (``L' = mu kn v'``) falls through 0; separates as above.
* SLIP_NEG: ``f_t = -L``, ``s = u + mu N / kt``; sticks when ``kt u' + L'`` rises through 0.
* SEP: ``N = 0``, ``f_t = 0``, ``s = u`` (``s' = u'``); closes when ``n0 + kn v`` rises through 0,
  into STICK if ``|kt u'| <= L'`` at that instant, else into SLIP_POS (``u' > 0``) or SLIP_NEG.

This is the play operator ``f_t = clip(kt (u - s), -L, L)`` with a moving limit written as a
state machine.  All springs are conservative (stored energy ``kn v^2 / 2`` or ``-n0 v`` normal,
``f_t^2 / (2 kt)`` tangential, both continuous), so at steady state the work of the load per
period equals the energy dissipated by C plus the slider work ``int f_t s' dt`` (>= 0).

Method
------
Within each combination of contact states the ODE on ``z = (q, q', s_1..s_m)`` is linear with
harmonic forcing; it is integrated with scipy's DOP853 (rtol 1e-12, atol 1e-3 rtol times the
response scale of each component, max_step T/20), one accepted step at a time.  Every
transition function ``h = hv . z + h0`` of the current state (written so that it always fires
when ``h`` rises through 0; the slip-end functions are velocity-level) is sampled on 9 points of
the step's dense interpolant together with its exact time derivative ``hv . z'`` (the right-hand
side at the interpolated state).  A crossing is a sign change of ``h`` on a sub-interval; a
grazing crossing (``h`` rises towards zero and falls back inside a sub-interval) is found from a
sign change of ``h'`` (+ to -), its root located and ``h`` tested there.  The first crossing of
all functions is located with brentq (xtol ~ 4 eps T) and the integration restarts in the new
state at that instant with the slip ``s`` of the contact projected onto its new state
(``f_t`` continuous).  The reverse function of the transition that just fired (the one that
would undo it) is disarmed until it has passed its first local minimum; any other function
found at zero at a restart fires at once if rising and is disarmed if not.

Steady state: a warm-up from rest (``q = q' = 0``, ``s = 0``, each contact STICK if ``n0 > 0``
else SEP) long enough for the slowest free decay to shrink by ~1e-3 (10 to 200 periods), then a
damped Newton (forward-difference Jacobian, relative step 1e-7 of the response scale) on the
fixed point of the period map on a Poincare section placed in the middle of the longest
state segment of the last warm-up period (so that the map is smooth near the fixed point).
The unknowns are ``q, q'`` and the slip of every contact that sticks at the section; the slip
of a contact slipping or separated there follows from ``u, v``; the slip of a contact that
sticks for the whole period is a neutral direction and is held at its warm-up value.  If Newton
fails, plain period-by-period integration continues until the change per period is below 1e-11
of the response scale.  The largest Floquet multiplier modulus of a forward-difference Jacobian
at the converged point is reported.  One more period is then integrated from the converged
phase-0 state with the energies, the harmonic integrals and the normal-force integrals as extra
ODE components, and the extrema of each DOF and of each ``v`` located as roots of their
derivatives inside each step.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

__all__ = ["STICK", "SLIP_POS", "SLIP_NEG", "SEP", "reference_contact2d_steady_state"]

STICK, SLIP_POS, SLIP_NEG, SEP = 0, 1, 2, 3
_NS = 8  # sub-intervals of each accepted step on which the transition functions are sampled
_EPS = np.finfo(float).eps


class _Budget(Exception):
    """The period budget (max_periods) is spent."""


class _System:
    """Piecewise-linear first-order system dz/dt = A[st] z + b[st] + fc cos(wt) + fs sin(wt)."""

    def __init__(self, M, C, K, force, omega, contacts, rtol, max_periods):
        M = np.atleast_2d(np.asarray(M, dtype=float))
        C = np.atleast_2d(np.asarray(C, dtype=float))
        K = np.atleast_2d(np.asarray(K, dtype=float))
        n = M.shape[0]
        if M.ndim != 2 or M.shape != (n, n) or C.shape != (n, n) or K.shape != (n, n):
            raise ValueError("M, C, K must be n x n")
        if not (np.all(np.isfinite(M)) and np.all(np.isfinite(C)) and np.all(np.isfinite(K))):
            raise ValueError("M, C, K must be finite")
        force = np.atleast_1d(np.asarray(force, dtype=complex)).reshape(-1)
        if force.shape != (n,) or not np.all(np.isfinite(force)):
            raise ValueError("force must be a finite vector of length n")
        omega = float(omega)
        if not (math.isfinite(omega) and omega > 0.0):
            raise ValueError("omega must be positive and finite")
        rtol = float(rtol)
        if not (rtol > 0.0 and rtol < 1e-3):
            raise ValueError("rtol must be in (0, 1e-3)")
        try:
            self.Minv = np.linalg.inv(M)
        except np.linalg.LinAlgError:
            raise ValueError("M must be invertible") from None
        self.n = n
        self.M, self.C, self.K = M, C, K
        self.Fr, self.Fi = force.real.copy(), force.imag.copy()
        self.omega = omega
        self.T = 2.0 * math.pi / omega
        self.rtol = rtol
        self.max_periods = int(max_periods)
        self.periods = 0
        self.max_step = self.T / 20.0
        self.xtol = 4.0 * _EPS * self.T

        cs = []
        for j, c in enumerate(contacts):
            try:
                wt, wn, kt, kn, mu, n0 = c
            except (TypeError, ValueError):
                raise ValueError(f"contact {j}: expected (w_t, w_n, kt, kn, mu, n0)") from None
            wt = np.atleast_1d(np.asarray(wt, dtype=float)).reshape(-1)
            wn = np.atleast_1d(np.asarray(wn, dtype=float)).reshape(-1)
            if wt.shape != (n,) or wn.shape != (n,):
                raise ValueError(f"contact {j}: w_t and w_n must have length n")
            kt, kn, mu, n0 = float(kt), float(kn), float(mu), float(n0)
            if not (np.all(np.isfinite(wt)) and np.all(np.isfinite(wn))):
                raise ValueError(f"contact {j}: w_t, w_n must be finite")
            if not (math.isfinite(kt) and kt > 0.0):
                raise ValueError(f"contact {j}: kt must be positive")
            if not (math.isfinite(kn) and kn > 0.0):
                raise ValueError(f"contact {j}: kn must be positive")
            if not (math.isfinite(mu) and mu >= 0.0):
                raise ValueError(f"contact {j}: mu must be >= 0")
            if not math.isfinite(n0):
                raise ValueError(f"contact {j}: n0 must be finite")
            cs.append((wt, wn, kt, kn, mu, n0))
        self.contacts = cs
        self.m = m = len(cs)
        nz = 2 * n + m
        self.nz = nz
        # quadratures: e_in, e_visc, e_fric (m), int N (m), int q cos (n), int q sin (n)
        self.nq = 2 + 2 * m + 2 * n
        self.fc = np.zeros(nz)
        self.fs = np.zeros(nz)
        self.fc[n : 2 * n] = self.Minv @ self.Fr
        self.fs[n : 2 * n] = -self.Minv @ self.Fi
        # functionals whose extrema are recorded: each q_i, then each v_j
        self.R = np.vstack([np.eye(n)] + [c[1][None, :] for c in cs]) if m else np.eye(n)
        self._sys = {}
        self._fun = {}
        self.set_scale(self._linear_scale())

    # ------------------------------------------------------------------ vectors
    def _qvec(self, w):
        out = np.zeros(self.nz)
        out[: self.n] = w
        return out

    def _pvec(self, w):
        out = np.zeros(self.nz)
        out[self.n : 2 * self.n] = w
        return out

    def rest_states(self):
        return tuple(STICK if c[5] > 0.0 else SEP for c in self.contacts)

    # ------------------------------------------------------------------ systems and states
    def system(self, st):
        """(A, b, FT, ft0, NV, nn0) of the state tuple st (cached): z' = A z + b + forcing,
        f_t = FT z + ft0 and N = NV z + nn0 per contact."""
        got = self._sys.get(st)
        if got is not None:
            return got
        n, m, nz = self.n, self.m, self.nz
        Keff = self.K.copy()
        load = np.zeros(n)
        A = np.zeros((nz, nz))
        A[:n, n : 2 * n] = np.eye(n)
        Sq = np.zeros((n, m))  # structure force from the slips
        FT = np.zeros((m, nz))
        ft0 = np.zeros(m)
        NV = np.zeros((m, nz))
        nn0 = np.zeros(m)
        for j, (c, sj) in enumerate(zip(self.contacts, st)):
            wt, wn, kt, kn, mu, n0 = c
            i_s = 2 * n + j
            if sj == SEP:
                load += n0 * wn
                A[i_s, n : 2 * n] = wt
                continue
            Keff += kn * np.outer(wn, wn)
            NV[j, :n] = kn * wn
            nn0[j] = n0
            if sj == STICK:
                Keff += kt * np.outer(wt, wt)
                Sq[:, j] = kt * wt
                FT[j, :n] = kt * wt
                FT[j, i_s] = -kt
            else:
                sg = 1.0 if sj == SLIP_POS else -1.0
                Keff += sg * mu * kn * np.outer(wt, wn)
                load -= sg * mu * n0 * wt
                FT[j, :n] = sg * mu * kn * wn
                ft0[j] = sg * mu * n0
                A[i_s, n : 2 * n] = wt - sg * (mu * kn / kt) * wn
        A[n : 2 * n, :n] = -self.Minv @ Keff
        A[n : 2 * n, n : 2 * n] = -self.Minv @ self.C
        if m:
            A[n : 2 * n, 2 * n :] = self.Minv @ Sq
        b = np.zeros(nz)
        b[n : 2 * n] = self.Minv @ load
        got = (A, b, FT, ft0, NV, nn0)
        self._sys[st] = got
        return got

    def functions(self, st):
        """Transition functions of state st: (H, h0, owner, target); function i fires when
        H[i] . z + h0[i] rises through 0; contact owner[i] goes to target[i] (-1: closing,
        decided by the closing rule)."""
        got = self._fun.get(st)
        if got is not None:
            return got
        n = self.n
        rows, h0, own, tgt = [], [], [], []
        for j, (c, sj) in enumerate(zip(self.contacts, st)):
            wt, wn, kt, kn, mu, n0 = c
            i_s = 2 * n + j
            if sj == SEP:
                rows.append(self._qvec(kn * wn))  # n0 + kn v rises through 0
                h0.append(n0)
                own.append(j)
                tgt.append(-1)
                continue
            if sj == STICK:
                f = self._qvec(kt * wt)
                f[i_s] = -kt
                lv = self._qvec(mu * kn * wn)
                rows += [f - lv, -f - lv]  # f_t - L, -f_t - L
                h0 += [-mu * n0, -mu * n0]
                own += [j, j]
                tgt += [SLIP_POS, SLIP_NEG]
            elif sj == SLIP_POS:
                rows.append(-self._pvec(kt * wt - mu * kn * wn))  # -(kt u' - L')
                h0.append(0.0)
                own.append(j)
                tgt.append(STICK)
            else:
                rows.append(self._pvec(kt * wt + mu * kn * wn))  # kt u' + L'
                h0.append(0.0)
                own.append(j)
                tgt.append(STICK)
            rows.append(self._qvec(-kn * wn))  # -(n0 + kn v) rises through 0
            h0.append(-n0)
            own.append(j)
            tgt.append(SEP)
        H = np.array(rows).reshape(len(rows), self.nz)
        got = (H, np.array(h0, dtype=float), own, tgt)
        self._fun[st] = got
        return got

    def closing_state(self, j, z):
        """State contact j enters when it closes at z: STICK iff |kt u'| <= mu kn v'."""
        wt, wn, kt, kn, mu, _ = self.contacts[j]
        n = self.n
        up = float(wt @ z[n : 2 * n])
        vp = float(wn @ z[n : 2 * n])
        if abs(kt * up) <= mu * kn * vp:
            return STICK
        return SLIP_POS if up > 0.0 else SLIP_NEG

    def project(self, z, j, sj):
        """In place: the slip of contact j implied by state sj (nothing for STICK)."""
        if sj == STICK:
            return
        wt, wn, kt, kn, mu, n0 = self.contacts[j]
        n = self.n
        u = float(wt @ z[:n])
        if sj == SEP:
            z[2 * n + j] = u
            return
        L = mu * max(0.0, n0 + kn * float(wn @ z[:n]))
        z[2 * n + j] = u - L / kt if sj == SLIP_POS else u + L / kt

    def consistent(self, z, hints):
        """(z, states) consistent with z, starting from the hinted states (z copied)."""
        z = np.array(z, dtype=float)
        n = self.n
        out = []
        for j, (c, h) in enumerate(zip(self.contacts, hints)):
            wt, wn, kt, kn, mu, n0 = c
            N = n0 + kn * float(wn @ z[:n])
            up, vp = float(wt @ z[n : 2 * n]), float(wn @ z[n : 2 * n])
            if N <= 0.0:
                sj = SEP
            elif h == SEP:
                sj = self.closing_state(j, z)
            elif h == STICK:
                f = kt * (float(wt @ z[:n]) - z[2 * n + j])
                L = mu * N
                sj = SLIP_POS if f > L else SLIP_NEG if f < -L else STICK
            elif h == SLIP_POS:
                sj = SLIP_POS if kt * up - mu * kn * vp >= 0.0 else STICK
                self.project(z, j, SLIP_POS)
            else:
                sj = SLIP_NEG if kt * up + mu * kn * vp <= 0.0 else STICK
                self.project(z, j, SLIP_NEG)
            self.project(z, j, sj)
            out.append(sj)
        return z, tuple(out)

    # ------------------------------------------------------------------ scales
    def _linear_scale(self):
        """Rough response scale: the largest of the all-separated and all-stuck linear
        amplitudes plus static offsets, per DOF."""
        n, w = self.n, self.omega
        sq = np.zeros(n)
        for st in {tuple([SEP] * self.m), tuple([STICK] * self.m)}:
            A, b = self.system(st)[:2]
            Keff = -self.M @ A[n : 2 * n, :n]
            load = self.M @ b[n : 2 * n]
            Z = Keff - w * w * self.M + 1j * w * self.C
            try:
                X = np.abs(np.linalg.solve(Z, self.Fr + 1j * self.Fi))
                qs = np.abs(np.linalg.solve(Keff, load))
            except np.linalg.LinAlgError:
                continue
            if np.all(np.isfinite(X + qs)):
                sq = np.maximum(sq, X + qs)
        big = float(np.max(sq)) if sq.size else 0.0
        if not big > 0.0:
            big = 1.0
            sq = np.ones(n)
        sq = np.maximum(sq, 1e-6 * big)
        ss = [max(float(np.abs(c[0]) @ sq), 1e-6 * big) for c in self.contacts]
        return np.concatenate([sq, w * sq, ss])

    def set_scale(self, scale):
        """Response scale per component of z: atol and Newton scaling follow it."""
        n, m, T, w = self.n, self.m, self.T, self.omega
        sc = np.asarray(scale, dtype=float).copy()
        self.scale = sc
        sq, sv = sc[:n], sc[n : 2 * n]
        qs = np.empty(self.nq)
        qs[0] = float(np.abs(self.Fr + 1j * self.Fi) @ sv) * T
        qs[1] = float(sv @ np.abs(self.C) @ sv) * T
        for j, (wt, wn, kt, kn, mu, n0) in enumerate(self.contacts):
            nmax = abs(n0) + kn * float(np.abs(wn) @ sq)
            qs[2 + j] = mu * nmax * w * (float(np.abs(wt) @ sq) + mu * nmax / kt) * T
            qs[2 + m + j] = nmax * T
        qs[2 + 2 * m : 2 + 2 * m + n] = sq * T
        qs[2 + 2 * m + n :] = sq * T
        qs = np.maximum(qs, 1e-300)
        self.qscale = qs
        self.atol = 1e-3 * self.rtol * sc
        self.atol_q = np.concatenate([self.atol, 1e-3 * self.rtol * qs])
        sdz = w * sc
        self.ztol = 1e-10 * sc
        self.dztol = 1e-10 * sdz

    # ------------------------------------------------------------------ right-hand sides
    def rhs(self, st, quad):
        A, b, FT, ft0, NV, nn0 = self.system(st)
        fc, fs, w = self.fc, self.fs, self.omega
        if not quad:

            def f(t, y):
                return A @ y + (b + fc * math.cos(w * t) + fs * math.sin(w * t))

            return f

        n, m, nz = self.n, self.m, self.nz
        Fr, Fi, C = self.Fr, self.Fi, self.C
        size = nz + self.nq
        o = nz + 2 + 2 * m

        def fq(t, y):
            c, s = math.cos(w * t), math.sin(w * t)
            z = y[:nz]
            q, v = z[:n], z[n : 2 * n]
            dz = A @ z + (b + fc * c + fs * s)
            out = np.empty(size)
            out[:nz] = dz
            out[nz] = float(v @ (Fr * c - Fi * s))
            out[nz + 1] = float(v @ (C @ v))
            if m:
                out[nz + 2 : nz + 2 + m] = (FT @ z + ft0) * dz[2 * n :]
                out[nz + 2 + m : o] = NV @ z + nn0
            out[o : o + n] = q * c
            out[o + n :] = q * s
            return out

        return fq

    def dz_samples(self, st, ts, Z):
        """z' at the sample times ts for the states Z (nz x len(ts))."""
        A, b = self.system(st)[:2]
        w = self.omega
        return A @ Z + b[:, None] + np.outer(self.fc, np.cos(w * ts)) + np.outer(self.fs, np.sin(w * ts))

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

    def _scan(self, hv, h0, armed, first, dtol, hf, hdf, ts, h, hd):
        """First time in the step where a transition function rises through zero, or None.

        ``armed[0]`` False: the function may only fire after its first local minimum (it has
        just fired the other way, or sat at zero not rising, at the start of the segment); it
        is armed there (in place).  On the first step of a segment a start slope up to dtol
        counts as not rising (rounding).
        """
        i0 = 0
        if not armed[0]:
            tm = None
            for i in range(_NS):
                if i == 0 and hd[0] > (dtol if first else 0.0):
                    tm, i0 = ts[0], 0
                    break
                if (i == 0 or hd[i] < 0.0) and hd[i + 1] >= 0.0:
                    tm, i0 = self._root(hdf, ts[i], ts[i + 1]), i
                    break
            if tm is None:
                return None
            armed[0] = True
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
    def run(self, z, st, t0, t1, *, quad=False, record=False, max_events=100000):
        """Integrate from (t0, z, states st) to t1 across contact transitions.

        Returns a dict: y (end state, quadratures appended when quad), st (end states),
        segments [(ta, tb, states)], events [(t, contact, old, new)], and when record: rmax,
        rmin (extrema of each q_i and each v_j) and absmax (max |z_i| over the samples).
        """
        n, nz = self.n, self.nz
        y = np.array(z, dtype=float)
        if quad and y.size == nz:
            y = np.concatenate([y, np.zeros(self.nq)])
        st = list(st)
        for j, sj in enumerate(st):
            self.project(y, j, sj)
        atol = self.atol_q if quad else self.atol
        t = float(t0)
        tiny = 1e-14 * self.T
        segs, events = [], []
        rec = None
        if record:
            rz = self.R @ y[:n]
            rec = {"rmax": rz.copy(), "rmin": rz.copy(), "absmax": np.abs(y[:nz])}
        rev = None  # (contact, target) of the function that would undo the last transition
        stall = 0
        while t1 - t > tiny:
            stt = tuple(st)
            H, h0, own, tgt = self.functions(stt)
            nf = H.shape[0]
            scale_abs = np.abs(H) @ self.scale
            htol = 1e-10 * (scale_abs + np.abs(h0))
            dtol = 1e-10 * self.omega * scale_abs
            zc0 = y[:nz]
            hz = H @ zc0 + h0
            hdz = H @ self.rhs(stt, False)(t, zc0)
            armed = [[True] for _ in range(nf)]
            now = None
            for i in range(nf):
                if rev is not None and (own[i], tgt[i]) == rev:
                    armed[i][0] = False
                elif hz[i] > htol[i] or (hz[i] >= 0.0 and hdz[i] > dtol[i]):
                    now = i
                    break
                elif hz[i] >= 0.0:
                    armed[i][0] = False
            if now is None:
                fun = self.rhs(stt, quad)
                fz = self.rhs(stt, False)
                solver = DOP853(fun, t, y, t1, rtol=self.rtol, atol=atol, max_step=self.max_step)
                ta, ya = t, y
                hit = None
                tc, yc = t, y
                first = True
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
                    Zs = Y[:nz]
                    hs = H @ Zs + h0[:, None]
                    hds = H @ self.dz_samples(stt, ts, Zs)
                    best = None
                    for i in range(nf):
                        hv, hc = H[i], h0[i]

                        def hf(tt, hv=hv, hc=hc):
                            return float(hv @ dense(tt)[:nz]) + hc

                        def hdf(tt, hv=hv):
                            zz = dense(tt)[:nz]
                            return float(hv @ fz(tt, zz))

                        ti = self._scan(hv, hc, armed[i], first, dtol[i], hf, hdf, ts, hs[i], hds[i])
                        if ti is not None and (best is None or ti < best[0]):
                            best = (ti, i)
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
                    first = False
            else:
                hit, tc, yc = now, t, y
            segs.append((t, tc, stt))
            stall = stall + 1 if tc - t <= 1e-12 * self.T else 0
            if stall > 50:
                raise RuntimeError(f"contact states chattering at t={tc!r}")
            y, t = np.array(yc, dtype=float), tc
            if hit is None:
                break
            j = own[hit]
            old = st[j]
            new = tgt[hit]
            if new == -1:
                new = self.closing_state(j, y)
            # the slip: kept from the state being left when sticking, else implied by the new
            self.project(y, j, old if new == STICK else new)
            st[j] = new
            for k, sk in enumerate(st):
                if k != j:
                    self.project(y, k, sk)
            events.append((tc, j, old, new))
            rev = (j, -1) if new == SEP else (j, old)
            if len(events) > max_events:
                raise RuntimeError("too many contact transitions")
        for j, sj in enumerate(st):
            self.project(y, j, sj)
        out = {"y": y, "st": tuple(st), "segments": segs, "events": events}
        if record:
            out.update(rec)
        return out

    def _record(self, rec, dense, ta, tc, tb, ts, Y):
        """Extrema of each recorded functional on [ta, tc] (samples and roots of its rate)."""
        n, nz = self.n, self.nz
        if tc <= ta:
            return
        if tc < tb:
            ts = np.linspace(ta, tc, _NS + 1)
            Y2 = np.empty_like(Y)
            Y2[:, 0] = Y[:, 0]
            Y2[:, 1:] = dense(ts[1:])
            Y = Y2
        R = self.R
        rq = R @ Y[:n]
        rv = R @ Y[n : 2 * n]
        rec["absmax"] = np.maximum(rec["absmax"], np.max(np.abs(Y[:nz]), axis=1))
        rec["rmax"] = np.maximum(rec["rmax"], np.max(rq, axis=1))
        rec["rmin"] = np.minimum(rec["rmin"], np.min(rq, axis=1))
        for i in range(R.shape[0]):
            vi = rv[i]
            for k in range(_NS):
                if (vi[k] > 0.0) != (vi[k + 1] > 0.0):
                    r = R[i]
                    tr = self._root(lambda t, r=r: float(r @ dense(t)[n : 2 * n]), ts[k], ts[k + 1])
                    qi = float(r @ dense(tr)[:n])
                    rec["rmax"][i] = max(rec["rmax"][i], qi)
                    rec["rmin"][i] = min(rec["rmin"][i], qi)

    # ------------------------------------------------------------------ period map
    def count(self):
        if self.periods >= self.max_periods:
            raise _Budget()
        self.periods += 1

    def period(self, z, st, **kw):
        """One period from phase 0."""
        self.count()
        return self.run(z, st, 0.0, self.T, **kw)

    def decay_rate(self):
        """Slowest free decay rate of the structure block over the uniform state tuples."""
        n = self.n
        rates = []
        for sj in (STICK, SLIP_POS, SLIP_NEG, SEP):
            A = self.system(tuple([sj] * self.m))[0]
            ev = np.linalg.eigvals(A[: 2 * n, : 2 * n])
            r = float(np.min(-ev.real))
            if r > 0.0:
                rates.append(r)
        return min(rates) if rates else 0.0


# ---------------------------------------------------------------------- the Poincare section
class _Section:
    """Period map on the section at phase t_s, on the free (scaled) coordinates."""

    def __init__(self, sys, t_s, st_s, z_s, free):
        self.sys, self.t_s, self.st_s = sys, float(t_s), tuple(st_s)
        self.z_ref = np.array(z_s, dtype=float)
        self.free = np.asarray(free, dtype=int)
        self.sc = sys.scale[self.free]

    def to_z(self, x):
        z = self.z_ref.copy()
        z[self.free] = np.asarray(x) * self.sc
        return self.sys.consistent(z, self.st_s)

    def x_of(self, z):
        return np.asarray(z)[self.free] / self.sc

    def P(self, x):
        z, st = self.to_z(x)
        self.sys.count()
        r = self.sys.run(z, st, self.t_s, self.t_s + self.sys.T)
        return self.x_of(r["y"])

    def jac(self, x, Px, h=1e-7):
        """Forward-difference Jacobian of P (scaled variables, step h)."""
        k = self.free.size
        J = np.empty((k, k))
        for i in range(k):
            xp = np.array(x, dtype=float)
            xp[i] += h
            J[:, i] = (self.P(xp) - Px) / h
        return J


def _choose_section(sys, z, st, segs):
    """Section in the middle of the longest state segment of the period from (z, st) at
    phase 0 with segments segs; returns a _Section."""
    n, m = sys.n, sys.m
    lengths = [tb - ta for ta, tb, _ in segs]
    k = int(np.argmax(lengths))
    ta, tb, _ = segs[k]
    pure = all(s_ == segs[0][2] for _, _, s_ in segs)
    if pure:
        t_s, z_s, st_s = 0.0, np.array(z), tuple(st)
    else:
        t_s = 0.5 * (ta + tb)
        rr = sys.run(z, st, 0.0, t_s)
        z_s, st_s = rr["y"], rr["st"]
    free = list(range(2 * n))
    for j in range(m):
        stuck_all = all(s_[j] == STICK for _, _, s_ in segs)
        if st_s[j] == STICK and not stuck_all:
            free.append(2 * n + j)
    return _Section(sys, t_s, st_s, z_s, free)


def _newton(sec, x, ftol=1e-11, max_iter=25):
    """Damped Newton on P(x) = x; returns (x, residual, converged, J at the last point)."""
    Px = sec.P(x)
    g = Px - x
    err = float(np.max(np.abs(g)))
    for _ in range(max_iter):
        if err < ftol:
            return x, err, True
        J = sec.jac(x, Px) - np.eye(x.size)
        try:
            dx = np.linalg.solve(J, -g)
        except np.linalg.LinAlgError:
            return x, err, False
        if not np.all(np.isfinite(dx)):
            return x, err, False
        lam = 1.0
        while True:
            xn = x + lam * dx
            Pn = sec.P(xn)
            gn = Pn - xn
            errn = float(np.max(np.abs(gn)))
            if errn < (1.0 - 0.1 * lam) * err or errn < ftol:
                break
            lam *= 0.5
            if lam < 1.0 / 64.0:
                return x, err, False
        x, Px, g, err = xn, Pn, gn, errn
    return x, err, err < ftol


def _plain(sys, z, st, tol=1e-11):
    """Period-by-period integration from phase 0 until the scaled change per period < tol."""
    sc = sys.scale
    while True:
        r = sys.period(z, st)
        zn, st = r["y"], r["st"]
        d = float(np.max(np.abs(zn - z) / sc))
        z = zn
        if d < tol:
            return z, st, r["segments"]


def _nan_result(n, m, nz, periods, status):
    nan = np.full(n, np.nan)
    nm = np.full(m, np.nan)
    return {
        "qmax": nan.copy(),
        "qmin": nan.copy(),
        "amp": nan.copy(),
        "e_in": math.nan,
        "e_visc": math.nan,
        "e_friction": nm.copy(),
        "hc": nan.copy(),
        "hs": nan.copy(),
        "stick_fraction": nm.copy(),
        "separated_fraction": nm.copy(),
        "n_mean": nm.copy(),
        "n_amp": nm.copy(),
        "transitions": np.full(m, -1, dtype=int),
        "floquet": math.nan,
        "periods": periods,
        "residual": math.nan,
        "z0": np.full(nz, np.nan),
        "states0": (),
        "status": status,
    }


def reference_contact2d_steady_state(
    M, C, K, force, omega, contacts, *, rtol=1e-12, max_periods=4000
) -> dict:
    """Periodic steady state of ``M q'' + C q' + K q = Re(force e^{i omega t}) + contact forces``.

    ``contacts``: sequence of ``(w_t, w_n, kt, kn, mu, n0)`` (see the module docstring).
    Returns a dict (numpy arrays per DOF (n,) or per contact (m,), floats otherwise):

    * ``qmax``, ``qmin``, ``amp = 0.5 (qmax - qmin)``: extrema of each DOF over the period;
    * ``e_in``: work of the load per period; ``e_visc``: dissipated by C; ``e_friction`` (m,):
      dissipated by each slider, ``int f_t s' dt`` (at steady state
      ``e_in == e_visc + sum(e_friction)``);
    * ``hc``, ``hs`` (n,): ``(omega/pi) int_0^T q_i cos(omega t) dt`` and likewise with sin;
    * ``stick_fraction``, ``separated_fraction`` (m,): share of the period in STICK / SEP;
    * ``n_mean``, ``n_amp`` (m,): mean of N over the period and half its peak-to-peak;
    * ``transitions`` (m,): state changes of each contact per period;
    * ``floquet``: largest Floquet multiplier modulus (the neutral slips of contacts stuck all
      period excluded); ``periods``: periods integrated in all; ``residual``: max scaled
      ``|z(T) - z(0)|`` of the output period; ``z0`` (2n + m,): the converged phase-0 state
      ``(q, q', s)``; ``states0``: the contact states at phase 0;
    * ``status``: ``'ok'``, ``'unstable orbit: ...'``, ``'not converged ...'`` or
      ``'failed: ...'`` (non-convergence is reported, never raised; bad input raises
      ValueError).
    """
    sys = _System(M, C, K, force, omega, contacts, rtol, max_periods)
    n, m, nz = sys.n, sys.m, sys.nz
    status = "ok"
    z = np.zeros(nz)
    st = sys.rest_states()
    floq, res = math.nan, math.nan
    try:
        sigma = sys.decay_rate()
        if sigma > 0.0:
            nw = int(min(200, max(10, math.ceil(math.log(1e3) / (sigma * sys.T)))))
        else:
            nw = 10
        nw = max(1, min(nw, sys.max_periods // 4))
        for _ in range(nw - 1):
            r = sys.period(z, st)
            z, st = r["y"], r["st"]
        r = sys.period(z, st, record=True)
        sc = r["absmax"].copy()
        big_q = max(float(np.max(sc[:n])), 1e-300)
        big_v = max(float(np.max(sc[n : 2 * n])), 1e-300)
        sc[:n] = np.maximum(sc[:n], 1e-6 * big_q)
        sc[n : 2 * n] = np.maximum(sc[n : 2 * n], 1e-6 * big_v)
        for j, c in enumerate(sys.contacts):
            sc[2 * n + j] = max(sc[2 * n + j], float(np.abs(c[0]) @ sc[:n]), 1e-6 * big_q)
        if np.all(np.isfinite(sc)) and np.all(sc > 1e-290):
            sys.set_scale(sc)
        z, st = r["y"], r["st"]
        # the last warm-up period again on the final scale: its segments place the section
        r = sys.period(z, st)
        sec = _choose_section(sys, z, st, r["segments"])
        z, st = r["y"], r["st"]
        x, err, ok = _newton(sec, sec.x_of(sec.z_ref))
        if ok:
            zs, sts = sec.to_z(x)
            sys.count()
            rr = sys.run(zs, sts, sec.t_s, sys.T)
            z0, st0 = rr["y"], rr["st"]
            # a fixed point with held slips must also return the held slips
            sys.count()
            chk = sys.run(z0, st0, 0.0, sys.T)
            if float(np.max(np.abs(chk["y"] - z0) / sys.scale)) > 1e-9:
                ok = False
        if not ok:
            z0, st0, segs = _plain(sys, z, st)
            sec = _choose_section(sys, z0, st0, segs)
            x = sec.x_of(sec.z_ref)
        Px = sec.P(x)
        J = sec.jac(x, Px)
        floq = float(np.max(np.abs(np.linalg.eigvals(J)))) if J.size else 0.0
        if not floq < 1.0:
            status = f"unstable orbit: largest Floquet multiplier {floq:.6g} >= 1"
        z, st = z0, st0
    except _Budget:
        status = f"not converged within max_periods={sys.max_periods}"
    except (RuntimeError, np.linalg.LinAlgError) as e:
        return _nan_result(n, m, nz, sys.periods, f"failed: {e}")

    # the output period, from the converged phase-0 state
    try:
        sys.max_periods = sys.periods + 1
        out = sys.period(z, st, quad=True, record=True)
    except (RuntimeError, _Budget) as e:
        return _nan_result(n, m, nz, sys.periods, f"failed in the output period: {e}")
    y = out["y"]
    T, w = sys.T, sys.omega
    res = float(np.max(np.abs(y[:nz] - z) / sys.scale))
    segs = out["segments"]
    long_segs = [(ta, tb, s_) for ta, tb, s_ in segs if tb - ta > 1e-12 * T]
    stick = np.zeros(m)
    sep = np.zeros(m)
    trans = np.zeros(m, dtype=int)
    n_max = np.zeros(m)
    n_min = np.zeros(m)
    for j, c in enumerate(sys.contacts):
        stick[j] = sum(tb - ta for ta, tb, s_ in segs if s_[j] == STICK) / T
        sep[j] = sum(tb - ta for ta, tb, s_ in segs if s_[j] == SEP) / T
        seq = [s_[j] for _, _, s_ in long_segs]
        if seq:
            trans[j] = sum(1 for a, b in zip(seq, seq[1:]) if a != b) + (seq[-1] != seq[0])
        kn, n0 = c[3], c[5]
        n_max[j] = max(0.0, n0 + kn * out["rmax"][n + j])
        n_min[j] = max(0.0, n0 + kn * out["rmin"][n + j])
    o = nz + 2 + 2 * m
    qmax, qmin = out["rmax"][:n].copy(), out["rmin"][:n].copy()
    return {
        "qmax": qmax,
        "qmin": qmin,
        "amp": 0.5 * (qmax - qmin),
        "e_in": float(y[nz]),
        "e_visc": float(y[nz + 1]),
        "e_friction": y[nz + 2 : nz + 2 + m].copy(),
        "hc": (w / math.pi) * y[o : o + n],
        "hs": (w / math.pi) * y[o + n : o + 2 * n],
        "stick_fraction": stick,
        "separated_fraction": sep,
        "n_mean": y[nz + 2 + m : o] / T,
        "n_amp": 0.5 * (n_max - n_min),
        "transitions": trans,
        "floquet": floq,
        "periods": sys.periods,
        "residual": res,
        "z0": np.array(z),
        "states0": tuple(int(s_) for s_ in st),
        "status": status,
    }
