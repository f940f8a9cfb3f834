"""Self-checks of the independent 2D friction-contact reference (tests/reference_contact2d.py).

They compare the reference against closed forms and independent code paths, so that it can be
trusted as the yard-stick for the fast engine's 2D (Yang-Menq) friction contact:

* never separating, v identically 0 (the normal on an extra uncoupled, unforced DOF) -> the
  classic 1-DOF Jenkins joint with the constant limit mu n0: its symmetric steady state
  computed here semi-analytically (matrix exponentials, one stick and one slip phase per
  half period), and the hysteresis loop area 4 L (a - L / kt);
* separated all the time (n0 < 0, never reaching closure) -> the linear structure under the
  static load n0 w_n;
* never slipping (mu huge) and never separating -> the linear structure with kt w_t w_t^T and
  kn w_n w_n^T added (two contacts: one such, one always separated);
* a genuinely coupled 2-DOF case that separates, sticks and slips within one period -> energy
  balance, a stable orbit, the normal part against the gap reference (tests/reference_gap.py,
  same physics for the normal DOF, other code), and the fixed point confirmed by an event-free
  fixed-step integration of the play-operator form of the law (f_t = clip(kt (u - s), -L, L),
  return mapping of s after every step);
* a grazing separation (separated for 4.5e-4 of the period) -> detected, with the closed-form
  separated time share.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq, root

sys.path.insert(0, os.path.dirname(__file__))
from reference_contact2d import reference_contact2d_steady_state as ref  # noqa: E402

TOL_LIN = 1e-9


def _energy_resid(r):
    return abs(r["e_in"] - r["e_visc"] - float(np.sum(r["e_friction"]))) / r["e_in"]


# ---------------------------------------------------------------------- 1. the Jenkins joint
# DOF 0: m x'' + c x' + k x + f_J = f cos(w t); DOF 1 (v): uncoupled, unforced, own stiffness.
JK = dict(m=1.0, c=0.05, k=1.0, f=1.0, w=1.1, kt=1.0, kn=2.0, mu=0.25, n0=1.2)


def _jenkins_closed_form(m, c, k, f, w, kt, L):
    """Symmetric steady state of m x'' + c x' + k x + f_J = f cos(w t), f_J a Jenkins joint
    (spring kt, slider limit L), with one stick and one slip phase per half period.

    The half period starting at the end of the negative slip: STICK from (t0, x = -a, x' = 0,
    f_J = -L) until x = -a + 2 L / kt (t1), then SLIP_POS (f_J = +L) until t0 + T/2, where
    x = a and x' = 0 (half-wave symmetry).  Each phase is linear with harmonic forcing and is
    propagated exactly with a matrix exponential; (t0, a) solve the two end conditions.
    Returns (a, t0, t1, state(t) for t in [t0, t0 + T/2]).
    """
    T = 2.0 * math.pi / w

    def gen(kk, h):
        # Y = (x, x', cos wt, sin wt, 1): m x'' + c x' + kk x = f cos(wt) + h
        return np.array(
            [
                [0.0, 1.0, 0.0, 0.0, 0.0],
                [-kk / m, -c / m, f / m, 0.0, h / m],
                [0.0, 0.0, 0.0, -w, 0.0],
                [0.0, 0.0, w, 0.0, 0.0],
                [0.0, 0.0, 0.0, 0.0, 0.0],
            ]
        )

    def prop(G, t0, y, dt):
        Y = np.array([y[0], y[1], math.cos(w * t0), math.sin(w * t0), 1.0])
        return (expm(G * dt) @ Y)[:2]

    def phases(t0, a):
        Gs, Gp = gen(k + kt, kt * (-a + L / kt)), gen(k, -L)
        xt = -a + 2.0 * L / kt
        dts = np.linspace(0.0, 0.5 * T, 257)
        E = expm(Gs * dts[1])
        Y = np.array([-a, 0.0, math.cos(w * t0), math.sin(w * t0), 1.0])
        for i in range(1, dts.size):
            Y = E @ Y
            if Y[0] >= xt:
                d1 = brentq(
                    lambda d: prop(Gs, t0, (-a, 0.0), d)[0] - xt, dts[i - 1], dts[i], xtol=1e-15, rtol=8.9e-16
                )
                t1 = t0 + d1
                y1 = prop(Gs, t0, (-a, 0.0), d1)
                return Gs, Gp, t1, y1
        return None

    def resid(p):
        t0, a = p
        ph = phases(t0, a)
        if ph is None:
            return [1e3, 1e3]
        _, Gp, t1, y1 = ph
        y2 = prop(Gp, t1, y1, t0 + 0.5 * T - t1)
        return [y2[0] - a, y2[1] / w]

    X = f / complex(k - m * w * w, c * w)
    p0 = [(math.pi - np.angle(X)) / w, abs(X)]  # the free linear response's minimum
    sol = root(resid, p0, method="hybr", options={"xtol": 1e-14})
    t0, a = sol.x
    assert np.max(np.abs(resid(sol.x))) < 1e-13 * a
    Gs, Gp, t1, y1 = phases(t0, a)

    def state(t):
        if t <= t1:
            return prop(Gs, t0, (-a, 0.0), t - t0)
        return prop(Gp, t1, y1, t - t1)

    # the motion is what was assumed: x rises through the whole half period (no early slip
    # end), so that in STICK |f_J| <= L and in SLIP_POS s' = x' > 0
    for t in np.linspace(t0, t0 + 0.5 * T, 401)[1:-1]:
        assert state(t)[1] > 0.0
    return a, t0, t1, state


def test_never_separating_is_the_jenkins_joint():
    p = JK
    L = p["mu"] * p["n0"]
    M = np.eye(2) * p["m"]
    C = np.eye(2) * p["c"]
    K = np.eye(2) * p["k"]
    r = ref(M, C, K, [p["f"], 0.0], p["w"], [([1.0, 0.0], [0.0, 1.0], p["kt"], p["kn"], p["mu"], p["n0"])])
    a, t0, t1, state = _jenkins_closed_form(p["m"], p["c"], p["k"], p["f"], p["w"], p["kt"], L)
    T = 2.0 * math.pi / p["w"]
    # phase 0 from the closed form (the second half period is the first one negated)
    tn = math.ceil(t0 / T) * T
    x0 = state(tn) if tn - t0 <= 0.5 * T else -state(tn - 0.5 * T)
    print(
        f"\n  jenkins: amp={r['amp'][0]!r} closed form {a!r}; z0={r['z0'].tolist()!r} closed form x, x' "
        f"{x0.tolist()!r}; e_friction={r['e_friction'][0]!r} loop {4 * L * (r['amp'][0] - L / p['kt'])!r} "
        f"stick={r['stick_fraction'][0]!r} ({2 * (t1 - t0) / T!r}) periods={r['periods']} "
        f"energy resid={_energy_resid(r):.3g}"
    )
    assert r["status"] == "ok", r["status"]
    assert r["amp"][0] == pytest.approx(a, rel=1e-8, abs=0.0)
    assert 0.5 * (r["qmax"][0] + r["qmin"][0]) == pytest.approx(0.0, abs=1e-8 * a)
    assert abs(r["z0"][0] - x0[0]) <= 1e-8 * a
    assert abs(r["z0"][2] - x0[1]) <= 1e-8 * a * p["w"]
    # v identically 0: the normal force is n0 all period, never separated
    assert r["amp"][1] <= 1e-10 * a
    assert r["n_mean"][0] == pytest.approx(p["n0"], rel=1e-10)
    assert r["n_amp"][0] <= 1e-9 * p["n0"]
    assert r["separated_fraction"][0] == 0.0
    # two stick and two slip phases a period, of the closed-form durations
    assert r["transitions"][0] == 4
    assert r["stick_fraction"][0] == pytest.approx(2.0 * (t1 - t0) / T, rel=1e-8)
    # the hysteresis loop of the measured joint motion: 4 L (a_u - L / kt)
    a_u = r["amp"][0]
    assert r["e_friction"][0] == pytest.approx(4.0 * L * (a_u - L / p["kt"]), rel=1e-9)
    assert _energy_resid(r) <= 1e-9
    assert r["floquet"] < 1.0
    assert r["residual"] < 5e-11


# ---------------------------------------------------------------------- 2. and 3. linear limits
M2 = np.diag([1.0, 1.5])
K2 = np.array([[1.0, 0.2], [0.2, 2.0]])
C2 = 0.05 * K2 + 0.01 * np.eye(2)
F2 = np.array([1.0, 0.3 * np.exp(0.5j)])
W2 = 0.8
WT = np.array([1.0, 0.2])
WN = np.array([0.1, 1.0])


def _check_linear(r, X, qs):
    """amp, mean, first harmonics and energies equal the linear response qs + Re(X e^{iwt})."""
    assert r["status"] == "ok", r["status"]
    a = np.abs(X)
    big = float(np.max(a))
    assert np.all(np.abs(r["amp"] - a) <= TOL_LIN * big), (r["amp"], a)
    assert np.all(np.abs(0.5 * (r["qmax"] + r["qmin"]) - qs) <= TOL_LIN * (big + np.max(np.abs(qs))))
    assert np.all(np.abs(r["hc"] - X.real) <= TOL_LIN * big)
    assert np.all(np.abs(r["hs"] + X.imag) <= TOL_LIN * big)
    e = math.pi * W2 * float(np.real(np.conj(X) @ C2 @ X))
    assert r["e_in"] == pytest.approx(e, rel=TOL_LIN)
    assert r["e_visc"] == pytest.approx(e, rel=TOL_LIN)
    assert np.all(np.abs(r["e_friction"]) <= 1e-12 * e)
    assert r["floquet"] < 1.0
    assert r["residual"] < 5e-11


def test_separated_all_period_is_the_linear_structure():
    kn, n0 = 2.0, -1.0
    X = np.linalg.solve(K2 - W2 * W2 * M2 + 1j * W2 * C2, F2)
    qs = np.linalg.solve(K2, n0 * WN)  # a separated contact feels +n0 w_n
    # n0 + kn v stays well below 0 on the linear orbit
    vmax = float(WN @ qs) + abs(WN @ X)
    assert n0 + kn * vmax < -0.5
    r = ref(M2, C2, K2, F2, W2, [(WT, WN, 1.0, kn, 0.5, n0)])
    print(
        f"\n  separated: amp={r['amp'].tolist()!r} closed form {np.abs(X).tolist()!r}, periods={r['periods']}"
    )
    _check_linear(r, X, qs)
    assert r["separated_fraction"][0] == 1.0
    assert r["stick_fraction"][0] == 0.0
    assert r["transitions"][0] == 0
    assert r["n_mean"][0] == 0.0
    assert r["n_amp"][0] == 0.0


def test_never_slipping_never_separating_is_linear_with_added_stiffness():
    # contact A: mu huge (never slips), n0 large (never separates): kt w_t w_t^T + kn w_n w_n^T;
    # contact B: always separated: the static load n0_B w_nB
    ktA, knA, n0A = 1.5, 3.0, 5.0
    wtB, wnB, knB, n0B = np.array([0.0, 1.0]), np.array([1.0, -0.3]), 1.0, -4.0
    Keff = K2 + ktA * np.outer(WT, WT) + knA * np.outer(WN, WN)
    X = np.linalg.solve(Keff - W2 * W2 * M2 + 1j * W2 * C2, F2)
    qs = np.linalg.solve(Keff, n0B * wnB)
    vA, vB = WN @ X, wnB @ X
    assert n0A + knA * (float(WN @ qs) - abs(vA)) > 1.0
    assert n0B + knB * (float(wnB @ qs) + abs(vB)) < -1.0
    r = ref(M2, C2, K2, F2, W2, [(WT, WN, ktA, knA, 1e6, n0A), (wtB, wnB, 0.7, knB, 0.4, n0B)])
    print(f"\n  stuck: amp={r['amp'].tolist()!r} closed form {np.abs(X).tolist()!r}, periods={r['periods']}")
    _check_linear(r, X, qs)
    assert r["stick_fraction"].tolist() == [1.0, 0.0]
    assert r["separated_fraction"].tolist() == [0.0, 1.0]
    assert r["transitions"].tolist() == [0, 0]
    NA = n0A + knA * float(WN @ qs)
    assert r["n_mean"][0] == pytest.approx(NA, rel=TOL_LIN)
    assert r["n_amp"][0] == pytest.approx(knA * abs(vA), rel=TOL_LIN)
    assert r["n_mean"][1] == 0.0


# ---------------------------------------------------------------------- 4. the coupled case
# DOF 0 tangential (m 1, k 1, c 0.05), DOF 1 normal (m 1, k 2, c 0.05), both forced;
# w_t = e0, w_n = e1, kt 1, kn 2, mu 0.5, n0 0.4, omega 0.8
CP = dict(w=0.8, kt=1.0, kn=2.0, mu=0.5, n0=0.4)
M4 = np.eye(2)
C4 = 0.05 * np.eye(2)
K4 = np.diag([1.0, 2.0])
F4 = np.array([1.0, 0.8 * np.exp(0.5j)])

_CACHE = {}


def _coupled(n0=CP["n0"]):
    key = ("coupled", n0)
    if key not in _CACHE:
        p = CP
        _CACHE[key] = ref(M4, C4, K4, F4, p["w"], [([1.0, 0.0], [0.0, 1.0], p["kt"], p["kn"], p["mu"], n0)])
    return _CACHE[key]


def test_coupled_separates_sticks_and_slips_with_energy_balance():
    r = _coupled()
    print(
        f"\n  coupled: amp={r['amp'].tolist()!r} qmax={r['qmax'].tolist()!r} qmin={r['qmin'].tolist()!r} "
        f"hc={r['hc'].tolist()!r} hs={r['hs'].tolist()!r} e_in={r['e_in']!r} e_visc={r['e_visc']!r} "
        f"e_friction={r['e_friction'].tolist()!r} stick={r['stick_fraction'].tolist()!r} "
        f"separated={r['separated_fraction'].tolist()!r} n_mean={r['n_mean'].tolist()!r} "
        f"n_amp={r['n_amp'].tolist()!r} transitions={r['transitions'].tolist()!r} "
        f"floquet={r['floquet']!r} periods={r['periods']} residual={r['residual']:.3g} "
        f"energy resid={_energy_resid(r):.3g} z0={r['z0'].tolist()!r} states0={r['states0']!r}"
    )
    assert r["status"] == "ok", r["status"]
    assert r["e_in"] > 0.0
    assert _energy_resid(r) <= 1e-8
    assert r["e_friction"][0] > 0.0
    assert r["floquet"] < 1.0
    assert r["residual"] < 1e-9
    assert r["transitions"][0] >= 4
    assert 0.0 < r["separated_fraction"][0] < 1.0
    assert 0.0 < r["stick_fraction"][0] < 1.0
    assert r["stick_fraction"][0] + r["separated_fraction"][0] < 1.0  # it slips too
    # N is the positive part of n0 + kn v: it reaches 0, so n_amp is half its peak
    n_peak = CP["n0"] + CP["kn"] * r["qmax"][1]
    assert r["n_amp"][0] == pytest.approx(0.5 * n_peak, rel=1e-10)
    assert 0.0 < r["n_mean"][0] < n_peak


def test_coupled_normal_part_against_the_gap_reference():
    """The normal DOF does not feel the tangential force (w_t = e0, w_n = e1, K diagonal): it
    is the 1-DOF oscillator with a one-sided stop, which tests/reference_gap.py computes by
    other code: v = y + d with d = n0 / k1 the static offset of the separated contact's load,
    the stop pressed for y > -(d + n0 / kn)."""
    from reference_gap import reference_gap_steady_state

    r = _coupled()
    n0, kn, k1 = CP["n0"], CP["kn"], K4[1, 1]
    d = n0 / k1
    g = reference_gap_steady_state(
        [[1.0]], [[C4[1, 1]]], [[k1]], [F4[1]], CP["w"], [([1.0], kn, -(d + n0 / kn), False)]
    )
    assert g["status"] == "ok", g["status"]
    a = g["amp"][0]
    assert r["amp"][1] == pytest.approx(a, rel=1e-9)
    assert r["qmax"][1] == pytest.approx(g["qmax"][0] + d, abs=1e-9 * a)
    assert r["qmin"][1] == pytest.approx(g["qmin"][0] + d, abs=1e-9 * a)
    assert r["hc"][1] == pytest.approx(g["hc"][0], abs=1e-9 * a)
    assert r["hs"][1] == pytest.approx(g["hs"][0], abs=1e-9 * a)
    assert r["separated_fraction"][0] == pytest.approx(1.0 - g["closed_fraction"][0], abs=1e-9)


def _play_operator_period(z0, nsteps):
    """One period of the coupled case from z0 = (x, y, x', y', s), classic RK4 at a fixed step
    with s frozen within each step and f_t = clip(kt (x - s), -L, L), L = mu max(0, n0 + kn y),
    then the return mapping of s (no events, no state machine).  Returns the end state, the
    slider work sum f_t ds, the shares of steps stuck (s unchanged, N > 0) and separated, and
    the extrema of x and y over the steps."""
    w, kt, kn, mu, n0 = CP["w"], CP["kt"], CP["kn"], CP["mu"], CP["n0"]
    c0, c1, k0, k1 = C4[0, 0], C4[1, 1], K4[0, 0], K4[1, 1]
    a0, b0, a1, b1 = F4[0].real, -F4[0].imag, F4[1].real, -F4[1].imag
    T = 2.0 * math.pi / w
    dt = T / nsteps
    x, y, xd, yd, s = (float(v) for v in z0)

    def acc(t, x, y, xd, yd):
        cw, sw = math.cos(w * t), math.sin(w * t)
        N = n0 + kn * y
        N = N if N > 0.0 else 0.0
        L = mu * N
        ft = min(max(kt * (x - s), -L), L)
        return a0 * cw + b0 * sw - c0 * xd - k0 * x - ft, a1 * cw + b1 * sw - c1 * yd - k1 * y - (N - n0)

    ef, nstick, nsep = 0.0, 0, 0
    xmax = xmin = x
    ymax = ymin = y
    for i in range(nsteps):
        t = i * dt
        h = 0.5 * dt
        p1, q1 = acc(t, x, y, xd, yd)
        p2, q2 = acc(t + h, x + h * xd, y + h * yd, xd + h * p1, yd + h * q1)
        p3, q3 = acc(t + h, x + h * (xd + h * p1), y + h * (yd + h * q1), xd + h * p2, yd + h * q2)
        p4, q4 = acc(t + dt, x + dt * (xd + h * p2), y + dt * (yd + h * q2), xd + dt * p3, yd + dt * q3)
        x += dt * (xd + dt * (p1 + p2 + p3) / 6.0)
        y += dt * (yd + dt * (q1 + q2 + q3) / 6.0)
        xd += dt * (p1 + 2.0 * p2 + 2.0 * p3 + p4) / 6.0
        yd += dt * (q1 + 2.0 * q2 + 2.0 * q3 + q4) / 6.0
        N = n0 + kn * y
        L = mu * N if N > 0.0 else 0.0
        ft = kt * (x - s)
        sn = x - L / kt if ft > L else (x + L / kt if ft < -L else s)
        ef += min(max(ft, -L), L) * (sn - s)
        nstick += sn == s and N > 0.0
        nsep += N <= 0.0
        s = sn
        xmax, xmin, ymax, ymin = max(xmax, x), min(xmin, x), max(ymax, y), min(ymin, y)
    return np.array([x, y, xd, yd, s]), ef, nstick / nsteps, nsep / nsteps, (xmax, xmin, ymax, ymin)


def test_coupled_fixed_point_by_event_free_play_operator_integration():
    r = _coupled()
    z0 = r["z0"]
    zT, ef, fst, fsep, (xmax, xmin, ymax, ymin) = _play_operator_period(z0, 40000)
    scale = np.array([r["amp"][0], r["amp"][1], CP["w"] * r["amp"][0], CP["w"] * r["amp"][1], r["amp"][0]])
    d = np.abs(zT - z0) / scale
    print(
        f"\n  play operator: |z(T) - z0|/scale={d.tolist()!r} e_friction={ef!r} ({r['e_friction'][0]!r}) "
        f"stick={fst!r} ({r['stick_fraction'][0]!r}) separated={fsep!r} ({r['separated_fraction'][0]!r})"
    )
    # not exact (the slip is corrected once a step, the law is non-smooth): loose tolerances
    assert np.all(d <= 1e-6)
    assert ef == pytest.approx(r["e_friction"][0], rel=1e-4)
    assert fst == pytest.approx(r["stick_fraction"][0], abs=1e-3)
    assert fsep == pytest.approx(r["separated_fraction"][0], abs=1e-3)
    assert xmax == pytest.approx(r["qmax"][0], abs=1e-6 * r["amp"][0])
    assert xmin == pytest.approx(r["qmin"][0], abs=1e-6 * r["amp"][0])
    assert ymax == pytest.approx(r["qmax"][1], abs=1e-6 * r["amp"][1])
    assert ymin == pytest.approx(r["qmin"][1], abs=1e-6 * r["amp"][1])


def _play_operator_general(M, C, K, F, w, contacts, z0, nsteps):
    """The play-operator integration of test_coupled_fixed_point_... for any structure and
    contacts (numpy per step): one period from z0 = (q, q', s); returns z(T), the slider work
    per contact, and the extrema of q over the steps."""
    n = M.shape[0]
    Wt = np.array([c[0] for c in contacts], dtype=float)
    Wn = np.array([c[1] for c in contacts], dtype=float)
    kt, kn, mu, n0 = (np.array([c[i] for c in contacts], dtype=float) for i in (2, 3, 4, 5))
    Minv = np.linalg.inv(M)
    dt = 2.0 * math.pi / w / nsteps
    q, p, s = z0[:n].copy(), z0[n : 2 * n].copy(), z0[2 * n :].copy()

    def acc(t, q, p):
        N = np.maximum(0.0, n0 + kn * (Wn @ q))
        ft = np.clip(kt * (Wt @ q - s), -mu * N, mu * N)
        f = F.real * math.cos(w * t) - F.imag * math.sin(w * t) - C @ p - K @ q - Wn.T @ (N - n0) - Wt.T @ ft
        return Minv @ f

    ef = np.zeros(len(contacts))
    qmax, qmin = q.copy(), q.copy()
    h = 0.5 * dt
    for i in range(nsteps):
        t = i * dt
        a1 = acc(t, q, p)
        a2 = acc(t + h, q + h * p, p + h * a1)
        a3 = acc(t + h, q + h * (p + h * a1), p + h * a2)
        a4 = acc(t + dt, q + dt * (p + h * a2), p + dt * a3)
        q = q + dt * (p + dt * (a1 + a2 + a3) / 6.0)
        p = p + dt * (a1 + 2.0 * a2 + 2.0 * a3 + a4) / 6.0
        L = mu * np.maximum(0.0, n0 + kn * (Wn @ q))
        ft = np.clip(kt * (Wt @ q - s), -L, L)
        sn = Wt @ q - ft / kt
        ef += ft * (sn - s)
        s = sn
        qmax, qmin = np.maximum(qmax, q), np.minimum(qmin, q)
    return np.concatenate([q, p, s]), ef, qmax, qmin


def test_two_coupled_contacts_against_event_free_play_operator_integration():
    """Two contacts on non-orthogonal weights (the friction force moves the normal DOF and the
    normal force the tangential one), both separating, sticking and slipping: energy balance,
    and the fixed point against the event-free play-operator integration (loosely)."""
    w = 0.7
    F = np.array([1.0, 0.6 * np.exp(0.5j)])
    cs = [([1.0, 0.3], [0.4, 1.0], 1.0, 2.0, 0.6, 0.3), ([0.5, -1.0], [1.0, 0.2], 0.7, 1.0, 0.3, 0.2)]
    r = ref(M2, C2, K2, F, w, cs)
    print(
        f"\n  two contacts: amp={r['amp'].tolist()!r} e_friction={r['e_friction'].tolist()!r} "
        f"stick={r['stick_fraction'].tolist()!r} separated={r['separated_fraction'].tolist()!r} "
        f"transitions={r['transitions'].tolist()!r} floquet={r['floquet']!r} "
        f"energy resid={_energy_resid(r):.3g}"
    )
    assert r["status"] == "ok", r["status"]
    assert _energy_resid(r) <= 1e-8
    assert np.all(r["e_friction"] > 0.0)
    assert np.all((0.0 < r["separated_fraction"]) & (r["separated_fraction"] < 1.0))
    assert np.all(r["stick_fraction"] > 0.0)
    assert np.all(r["stick_fraction"] + r["separated_fraction"] < 1.0)
    zT, ef, qmax, qmin = _play_operator_general(M2, C2, K2, F, w, cs, r["z0"], 14000)
    amp = r["amp"]
    scale = np.concatenate([amp, w * amp, [float(np.abs(c[0]) @ amp) for c in cs]])
    d = np.abs(zT - r["z0"]) / scale
    print(f"  play operator: |z(T) - z0|/scale={d.tolist()!r} e_friction={ef.tolist()!r}")
    # first order in the step (1e-4 at 14000 steps a period): loose
    assert np.all(d <= 3e-4)
    assert np.all(np.abs(ef / r["e_friction"] - 1.0) <= 1e-3)
    assert np.all(np.abs(qmax - r["qmax"]) <= 1e-4 * amp)
    assert np.all(np.abs(qmin - r["qmin"]) <= 1e-4 * amp)


# ---------------------------------------------------------------------- 5. grazing separation
def test_grazing_separation_is_detected():
    # closed all the time, v is linear: V = F1 / (k1 + kn - w^2 + i c w), and n0 + kn v has the
    # minimum n0 - kn |V|; n0 1e-6 below kn |V| makes the contact separate for a share
    # arccos(1 - 1e-6) / pi = 4.5e-4 of the period (the separated dynamics differ only in
    # the jerk of v at the switch)
    p = CP
    eps = 1e-6
    V = F4[1] / complex(K4[1, 1] + p["kn"] - p["w"] ** 2, C4[1, 1] * p["w"])
    n0 = p["kn"] * abs(V) * (1.0 - eps)
    r = _coupled(n0)
    share = math.acos(1.0 - eps) / math.pi
    print(
        f"\n  grazing: n0={n0!r} separated={r['separated_fraction'].tolist()!r} (closed form {share!r}) "
        f"stick={r['stick_fraction'].tolist()!r} transitions={r['transitions'].tolist()!r} "
        f"amp={r['amp'].tolist()!r} e_friction={r['e_friction'].tolist()!r} n_mean={r['n_mean'].tolist()!r} "
        f"n_amp={r['n_amp'].tolist()!r} floquet={r['floquet']!r} energy resid={_energy_resid(r):.3g}"
    )
    assert r["status"] == "ok", r["status"]
    assert 0.0 < r["separated_fraction"][0] < 1e-3
    assert r["separated_fraction"][0] == pytest.approx(share, rel=1e-3)
    # slip+ -> stick -> slip- -> separated -> slip- -> stick -> (slip+): the separation and
    # the closure are counted besides the 4 stick/slip changes of the case without separation
    assert r["transitions"][0] == 6
    assert _energy_resid(r) <= 1e-8
    assert r["floquet"] < 1.0
    assert r["residual"] < 1e-9
    # the normal DOF is (to ~1e-6) the always-closed linear response
    assert r["amp"][1] == pytest.approx(abs(V), rel=1e-5)


# ---------------------------------------------------------------------- input and status
def test_bad_input_raises_and_budget_is_reported():
    c = ([1.0, 0.0], [0.0, 1.0], 1.0, 2.0, 0.5, 0.4)
    with pytest.raises(ValueError):
        ref(M4, C4, K4, F4, -1.0, [c])
    with pytest.raises(ValueError):
        ref(M4, C4, K4, F4[:1], 0.8, [c])
    with pytest.raises(ValueError):
        ref(M4, C4, K4, F4, 0.8, [([1.0, 0.0], [0.0, 1.0], 0.0, 2.0, 0.5, 0.4)])
    with pytest.raises(ValueError):
        ref(M4, C4, K4, F4, 0.8, [([1.0, 0.0], [0.0, 1.0], 1.0, 2.0, -0.5, 0.4)])
    with pytest.raises(ValueError):
        ref(M4, C4, K4, F4, 0.8, [([1.0, 0.0, 0.0], [0.0, 1.0], 1.0, 2.0, 0.5, 0.4)])
    r = ref(M4, C4, K4, F4, 0.8, [c], max_periods=12)
    assert r["status"].startswith("not converged"), r["status"]
