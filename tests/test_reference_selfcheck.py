"""Self-checks of the independent reference integrator (tests/reference.py).

These compare the reference against closed forms, so that the reference can be
trusted as the yard-stick for the fast engine:

* contact always open  -> linear oscillator (blade alone), y stays 0;
* contact always stuck -> linear 1-DOF / 2-DOF system with the joint spring;
* slipping cases       -> energy balance per period, Jenkins hysteresis loop
  energy from the response extrema, agreement of the Newton fixed point with a
  plain time integration from rest, |fn| <= L along the time history;
* time histories from rest of the linear cases -> exact transient solution.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest
from scipy.linalg import expm

sys.path.insert(0, os.path.dirname(__file__))
from reference import reference_steady_state, reference_time_history  # noqa: E402

ONE = dict(m=1.0, c=0.01, k=0.9, kd=0.1, f0=1.0, mu_n0=0.5, mu_gamma=0.1)
TUN = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_n0=1.0, mu_gamma=0.01)

OPEN_ONE = dict(ONE, mu_n0=-1.0, mu_gamma=0.0)
OPEN_TUN = dict(TUN, mu_n0=-1.0, mu_gamma=0.0)
STUCK_ONE = dict(ONE, mu_n0=1000.0)
STUCK_TUN = dict(TUN, mu_n0=1000.0)

AMP_RTOL = 1e-9


def _report(name, w, r):
    print(
        f"\n  {name} omega={w}: {r['seconds']:.3f} s, method={r['method']}, "
        f"residual={r['residual']:.1e}, amp={r['amp']:.12g}"
    )


def _rel(a, b):
    return abs(a - b) / abs(b)


def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _open_amp(p, w):
    return p["f0"] / complex(p["k"] - p["m"] * w * w, p["c"] * w)


def _stuck_one(p, w):
    return p["f0"] / complex(p["k"] + p["kd"] - p["m"] * w * w, p["c"] * w)


def _stuck_tun(p, w):
    Z = np.array(
        [
            [complex(p["k"] + p["kd"] - p["m"] * w * w, p["c"] * w), -p["kd"]],
            [-p["kd"], p["kd"] + p["kd1"] - p["md"] * w * w],
        ]
    )
    X, Y = np.linalg.solve(Z, np.array([p["f0"], 0.0]))
    return X, Y


def _check_linear(r, X, w, p, *, stuck):
    amp = abs(X)
    assert _rel(r["amp"], amp) < AMP_RTOL
    assert _rel(r["amp_h1"], amp) < AMP_RTOL
    # x = |X| cos(w t + arg X) = amp cos(w t - phase)
    assert abs(_wrap(r["phase"] + np.angle(X))) < 1e-9
    assert abs(r["offset"]) < 1e-9 * amp
    e_visc = math.pi * p["c"] * w * amp * amp
    assert _rel(r["e_viscous"], e_visc) < 1e-8
    assert _rel(r["e_input"], e_visc) < 1e-8
    assert abs(r["e_friction"]) < 1e-12 * e_visc
    assert r["stick_fraction"] == (1.0 if stuck else 0.0)
    assert r["residual"] < 1e-9


@pytest.mark.parametrize("w", [0.8, 0.95, 1.1])
def test_open_contact_one_dof(w):
    r = reference_steady_state(OPEN_ONE, w)
    _report("open one_dof", w, r)
    _check_linear(r, _open_amp(OPEN_ONE, w), w, OPEN_ONE, stuck=False)
    assert r["amp_tuner"] == 0.0
    # the closed form really discriminates: the stuck answer is far off
    assert _rel(r["amp"], abs(_stuck_one(OPEN_ONE, w))) > 1e-2


@pytest.mark.parametrize("w", [0.8, 0.95, 1.1])
def test_open_contact_tunable(w):
    r = reference_steady_state(OPEN_TUN, w)
    _report("open tunable", w, r)
    _check_linear(r, _open_amp(OPEN_TUN, w), w, OPEN_TUN, stuck=False)
    # y is decoupled and starts at rest: it stays 0 (up to Newton round-off)
    assert abs(r["amp_tuner"]) < 1e-12 * r["amp"] and abs(r["offset_tuner"]) < 1e-12 * r["amp"]
    assert abs(r["z0"][2]) < 1e-12 * r["amp"] and abs(r["z0"][3]) < 1e-12 * r["amp"]


@pytest.mark.parametrize("w", [0.8, 1.0, 1.2])
def test_stuck_one_dof(w):
    r = reference_steady_state(STUCK_ONE, w)
    _report("stuck one_dof", w, r)
    _check_linear(r, _stuck_one(STUCK_ONE, w), w, STUCK_ONE, stuck=True)
    assert _rel(r["amp"], abs(_open_amp(STUCK_ONE, w))) > 1e-2


@pytest.mark.parametrize("w", [0.6, 0.95, 1.2])
def test_stuck_tunable(w):
    r = reference_steady_state(STUCK_TUN, w)
    _report("stuck tunable", w, r)
    X, Y = _stuck_tun(STUCK_TUN, w)
    _check_linear(r, X, w, STUCK_TUN, stuck=True)
    assert _rel(r["amp_tuner"], abs(Y)) < AMP_RTOL
    assert abs(r["offset_tuner"]) < 1e-9 * abs(Y)


def _jenkins_loop_energy(p, u_max, u_min):
    """Dissipation of one Jenkins loop between u_min and u_max (no open phase):
    stick after each reversal until |fn| = L(u), then slip to the next reversal."""
    kd, n0, g = p["kd"], p["mu_n0"], p["mu_gamma"]

    def L(u):
        return n0 + g * kd * u

    def intL(a, b):
        return n0 * (b - a) + 0.5 * g * kd * (b * b - a * a)

    s1 = u_max - L(u_max) / kd  # slip at the top (SLIP_POS end)
    u_b = (s1 - n0 / kd) / (1.0 + g)  # stick until fn = -L(u)
    s2 = u_min + L(u_min) / kd  # slip at the bottom (SLIP_NEG end)
    u_a = (s2 + n0 / kd) / (1.0 - g)  # stick until fn = +L(u)
    return (1.0 + g) * intL(u_min, u_b) + (1.0 - g) * intL(u_a, u_max)


SLIPPING = [("one_dof", ONE, 0.98), ("tunable", TUN, 0.95)]


@pytest.mark.parametrize("name,p,w", SLIPPING, ids=[s[0] for s in SLIPPING])
def test_energy_balance_slipping(name, p, w):
    r = reference_steady_state(p, w)
    _report(f"slipping {name}", w, r)
    print(f"  {r}")
    assert r["e_friction"] > 0.0
    assert r["e_viscous"] > 0.0
    bal = r["e_input"] - r["e_viscous"] - r["e_friction"]
    assert abs(bal) < 1e-8 * abs(r["e_input"])
    assert 0.0 < r["stick_fraction"] < 1.0
    assert r["n_switches"] == 4
    assert r["residual"] < 1e-9
    assert r["max_multiplier"] < 1.0
    if name == "one_dof":
        # u = x: the loop energy follows from the extrema of x alone
        e_loop = _jenkins_loop_energy(p, r["offset"] + r["amp"], r["offset"] - r["amp"])
        assert _rel(r["e_friction"], e_loop) < 1e-9


def test_steady_state_is_warmup_independent():
    a = reference_steady_state(ONE, 0.98, warmup_periods=10)
    b = reference_steady_state(ONE, 0.98, warmup_periods=60)
    for k in ("amp", "amp_h1", "e_friction", "stick_fraction"):
        assert _rel(a[k], b[k]) < 1e-9
    assert abs(a["offset"] - b["offset"]) < 1e-9 * a["amp"]


def _L(p, u):
    return np.maximum(0.0, p["mu_n0"] + p["mu_gamma"] * p["kd"] * u)


def test_newton_matches_time_integration_from_rest():
    """The fixed point must be the attractor reached from rest (grazing-prone case:
    the SLIP_NEG phase lasts ~0.3 % of the period)."""
    w = 0.95
    r = reference_steady_state(TUN, w)
    N = 300
    t, x, y, fn = reference_time_history(TUN, w, N, samples_per_period=16)
    assert t[-1] == pytest.approx(N * 2 * math.pi / w, rel=1e-15)
    x0, _, y0, _, _ = r["z0"]
    assert abs(x[-1] - x0) < 1e-8 * r["amp_tuner"]
    assert abs(y[-1] - y0) < 1e-8 * r["amp_tuner"]
    L = _L(TUN, x - y)
    assert np.all(np.abs(fn) <= L * (1.0 + 1e-9) + 1e-12)
    # the last period of the plain integration has the same amplitudes (sampled)
    last = slice(-17, None)
    assert abs(0.5 * (y[last].max() - y[last].min()) - r["amp_tuner"]) < 2e-2 * r["amp_tuner"]


def test_time_history_open_one_dof_closed_form():
    p, w = OPEN_ONE, 0.9
    t, x, y, fn = reference_time_history(p, w, 5)
    X = _open_amp(p, w)
    m, c, k = p["m"], p["c"], p["k"]
    sig = c / (2 * m)
    wd = math.sqrt(k / m - sig * sig)
    C1 = -X.real
    C2 = (w * X.imag + sig * C1) / wd
    exact = (X * np.exp(1j * w * t)).real + np.exp(-sig * t) * (C1 * np.cos(wd * t) + C2 * np.sin(wd * t))
    assert np.max(np.abs(x - exact)) < 1e-9 * np.max(np.abs(exact))
    assert np.all(y == 0.0) and np.all(fn == 0.0)


def test_time_history_stuck_tunable_closed_form():
    """Linear 2-DOF from rest: z(t) = zp(t) + expm(A t) (z(0) - zp(0))."""
    p, w = STUCK_TUN, 0.8
    m, c, k, kd, kd1, md = (p[q] for q in ("m", "c", "k", "kd", "kd1", "md"))
    A = np.array(
        [[0, 1, 0, 0], [-(k + kd) / m, -c / m, kd / m, 0], [0, 0, 0, 1], [kd / md, 0, -(kd + kd1) / md, 0]],
        dtype=float,
    )
    b = np.array([0, p["f0"] / m, 0, 0], dtype=complex)
    Zp = np.linalg.solve(1j * w * np.eye(4) - A, b)
    t, x, y, fn = reference_time_history(p, w, 4, samples_per_period=64)
    zh0 = -Zp.real
    exact = np.array([(Zp * np.exp(1j * w * ti)).real + expm(A * ti) @ zh0 for ti in t])
    scale = np.max(np.abs(exact[:, 2]))
    assert np.max(np.abs(x - exact[:, 0])) < 1e-9 * scale
    assert np.max(np.abs(y - exact[:, 2])) < 1e-9 * scale
    assert np.max(np.abs(fn - kd * (exact[:, 0] - exact[:, 2]))) < 1e-9 * kd * scale


def test_all_stick_offset_is_from_rest_limit():
    """All-stick steady state: s is neutral, so the offset is set by the slips of the
    transient from rest (here the last one is in period ~37, after the warm-up).
    The reference must give the limit of the time integration from rest, and the
    stuck linear solution around the static offset (k + kd) x_off = kd s."""
    p, w = ONE, 1.1
    r = reference_steady_state(p, w)
    _report("all-stick one_dof", w, r)
    assert r["stick_fraction"] == 1.0 and r["n_switches"] == 0 and r["e_friction"] == 0.0
    s = r["z0"][2]
    assert abs(r["offset"] - p["kd"] * s / (p["k"] + p["kd"])) < 1e-9 * r["amp"]
    assert _rel(r["amp"], abs(_stuck_one(p, w))) < AMP_RTOL
    t, x, y, fn = reference_time_history(p, w, 80, samples_per_period=1)
    s_plain = x[-1] - fn[-1] / p["kd"]
    assert abs(s_plain - s) < 1e-9 * r["amp"]
    assert abs(s) > 1e-3 * r["amp"]  # (the check is not trivial: s != 0)
