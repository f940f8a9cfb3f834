"""Self-checks of the independent gap reference integrator (tests/reference_gap.py).

They compare the reference against closed forms, so that it can be trusted as the yard-stick
for the fast engine's gap (contact stop) elements:

* gap never reached             -> the free linear oscillator;
* two-sided gap of size 0       -> always pressed on one side: linear with k + k_gap;
* interference gap never opening -> linear with k + k_gap about the static offset (and, for
  a two-sided interference gap, both stops pressed: k + 2 k_gap about 0);
* genuinely nonlinear cases (1-DOF near resonance, 2-DOF chain with a gap on q0 - q1) ->
  energy balance per period, a stable orbit, one contact per period, the amplitude between
  the free and the permanently stiffened linear amplitudes, and (1-DOF) the fixed point
  confirmed by a brute-force integration of the non-smooth right-hand side;
* grazing contact (penetration 1e-6 of the amplitude, inside one integrator step) -> detected,
  with the contact time share of the closed form.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.dirname(__file__))
from reference_gap import reference_gap_steady_state  # noqa: E402

M1, C1, K1 = 1.0, 0.05, 1.0
W1 = 0.8
RTOL = 1e-9


def _lin(k, w=W1, m=M1, c=C1, f=1.0):
    """Complex amplitude X of the 1-DOF linear response q = Re(X e^{i w t})."""
    return f / complex(k - m * w * w, c * w)


def _one_dof(gaps, f=1.0, w=W1):
    return reference_gap_steady_state([[M1]], [[C1]], [[K1]], [f], w, gaps)


def _check_linear(r, X, mean=0.0):
    """amp, mean and first harmonics equal the linear closed form X (about `mean`)."""
    a = abs(X)
    assert r["status"] == "ok", r["status"]
    assert r["amp"][0] == pytest.approx(a, rel=RTOL, abs=0.0)
    assert 0.5 * (r["qmax"][0] + r["qmin"][0]) == pytest.approx(mean, abs=RTOL * max(a, abs(mean)))
    assert abs(r["hc"][0] - X.real) <= RTOL * a
    assert abs(r["hs"][0] + X.imag) <= RTOL * a
    # energy: e_in = e_visc = pi c w |X|^2
    e = math.pi * C1 * W1 * a * a
    assert r["e_in"] == pytest.approx(e, rel=RTOL)
    assert r["e_visc"] == pytest.approx(e, rel=RTOL)
    assert r["floquet"] < 1.0


def test_gap_far_away_is_the_free_oscillator():
    X = _lin(K1)
    r = _one_dof([([1.0], 2.0, 100.0 * abs(X), False)])
    print(f"\n  far gap: amp={r['amp'][0]!r} closed form {abs(X)!r}, periods={r['periods']}")
    _check_linear(r, X)
    assert r["closed_fraction"][0] == 0.0
    assert r["transitions"][0] == 0


def test_two_sided_zero_gap_is_linear_with_added_stiffness():
    kg = 2.0
    X = _lin(K1 + kg)
    r = _one_dof([([1.0], kg, 0.0, True)])
    print(f"\n  two-sided gap 0: amp={r['amp'][0]!r} closed form {abs(X)!r}")
    _check_linear(r, X)
    # pressed on one side or the other all the time; the sides swap twice a period
    assert r["closed_fraction"][0] == pytest.approx(1.0, abs=1e-12)
    assert r["transitions"][0] == 2


def test_interference_gap_never_opening_is_linear_about_the_static_offset():
    kg, gap, f = 2.0, -0.5, 0.1
    # element force -kg (u - gap) = -kg u + kg gap: stiffness kg, constant load kg gap
    q_s = kg * gap / (K1 + kg)  # = -1/3
    X = _lin(K1 + kg, f=f)
    assert abs(X) < 0.5 * abs(q_s - gap)  # it never opens: u - gap = 1/6 +- 0.04
    r = _one_dof([([1.0], kg, gap, False)], f=f)
    print(f"\n  interference: amp={r['amp'][0]!r} ({abs(X)!r}), mean={0.5 * (r['qmax'][0] + r['qmin'][0])!r}")
    _check_linear(r, X, mean=q_s)
    assert r["closed_fraction"][0] == 1.0
    assert r["transitions"][0] == 0


def test_two_sided_interference_presses_both_stops():
    # two-sided gap -0.5: both stops press for |u| < 0.5; their constant loads cancel and the
    # stiffnesses add (k + 2 kg), so with small forcing the response is linear about 0
    kg, f = 2.0, 0.1
    X = _lin(K1 + 2.0 * kg, f=f)
    r = _one_dof([([1.0], kg, -0.5, True)], f=f)
    _check_linear(r, X, mean=0.0)
    assert r["closed_fraction"][0] == 1.0
    assert r["transitions"][0] == 0


# the nonlinear 1-DOF case: m=1, c=0.05, k=1, force 1, omega=1 (linear resonance),
# one-sided gap at 0.5 * the free linear amplitude (20): gap = 10, k_gap = 10
NL1 = dict(omega=1.0, kg=10.0)
# the 2-DOF chain: M = I, K = [[2, -1], [-1, 1]], C = 0.05 K, force (0, 1) on q1, omega=0.6,
# one-sided gap on u = q0 - q1 at 0.5 * its free linear amplitude, k_gap = 5
NL2 = dict(omega=0.6, kg=5.0)


def _nl1():
    w, kg = NL1["omega"], NL1["kg"]
    X, Xs = _lin(K1, w=w), _lin(K1 + kg, w=w)
    gap = 0.5 * abs(X)
    r = _one_dof([([1.0], kg, gap, False)], w=w)
    return r, np.array([abs(X)]), np.array([abs(Xs)]), gap


def _nl2():
    w, kg = NL2["omega"], NL2["kg"]
    M = np.eye(2)
    K = np.array([[2.0, -1.0], [-1.0, 1.0]])
    C = 0.05 * K
    F = np.array([0.0, 1.0], dtype=complex)
    wv = np.array([1.0, -1.0])
    X = np.linalg.solve(K - w * w * M + 1j * w * C, F)
    Xs = np.linalg.solve(K + kg * np.outer(wv, wv) - w * w * M + 1j * w * C, F)
    gap = 0.5 * abs(wv @ X)
    r = reference_gap_steady_state(M, C, K, F, w, [(wv, kg, gap, False)])
    return r, np.abs(X), np.abs(Xs), gap


@pytest.mark.parametrize("case", [_nl1, _nl2], ids=["1dof", "2dof_chain"])
def test_nonlinear_energy_balance_and_physical_bracket(case):
    r, a_free, a_stiff, gap = case()
    resid = abs(r["e_in"] - r["e_visc"])
    print(
        f"\n  {case.__name__}: gap={gap!r} amp={r['amp'].tolist()!r} qmax={r['qmax'].tolist()!r} "
        f"qmin={r['qmin'].tolist()!r} e_in={r['e_in']!r} |e_in-e_visc|/e_in={resid / r['e_in']:.3g} "
        f"closed={r['closed_fraction'][0]!r} floquet={r['floquet']!r} periods={r['periods']}"
    )
    assert r["status"] == "ok", r["status"]
    assert r["e_in"] > 0.0
    assert resid <= 1e-8 * r["e_in"]
    assert r["floquet"] < 1.0
    assert r["transitions"][0] == 2
    assert 0.0 < r["closed_fraction"][0] < 1.0
    lo, hi = np.minimum(a_free, a_stiff), np.maximum(a_free, a_stiff)
    assert np.all(lo < r["amp"]) and np.all(r["amp"] < hi), (lo, r["amp"], hi)


def test_nonlinear_fixed_point_by_brute_force():
    """The 1-DOF nonlinear orbit, integrated once more over a period with the non-smooth
    right-hand side (max(0, q - gap) inside, tiny fixed max_step, no event handling): it
    returns to its start and has the same extrema."""
    r, _, _, gap = _nl1()
    w, kg = NL1["omega"], NL1["kg"]
    T = 2.0 * math.pi / w

    def f(t, y):
        q, v = y
        return [v, (math.cos(w * t) - C1 * v - K1 * q - kg * max(0.0, q - gap)) / M1]

    s = solve_ivp(
        f, (0.0, T), r["z0"], method="DOP853", rtol=1e-13, atol=1e-13, max_step=2e-3, dense_output=True
    )
    assert s.success
    scale = np.array([r["qmax"][0], w * r["qmax"][0]])
    assert np.all(np.abs(s.y[:, -1] - r["z0"]) <= 1e-9 * scale)
    # extrema: roots of q' on a fine grid, refined by the dense output
    t = np.linspace(0.0, T, 4001)
    v = s.sol(t)[1]
    ext = []
    for i in np.nonzero(np.sign(v[:-1]) != np.sign(v[1:]))[0]:
        a, b = t[i], t[i + 1]
        for _ in range(60):
            c = 0.5 * (a + b)
            if np.sign(s.sol(c)[1]) == np.sign(s.sol(a)[1]):
                a = c
            else:
                b = c
        ext.append(s.sol(0.5 * (a + b))[0])
    assert max(ext) == pytest.approx(r["qmax"][0], rel=1e-9)
    assert min(ext) == pytest.approx(r["qmin"][0], rel=1e-9)


def test_grazing_contact_is_detected():
    # forcing for a free linear amplitude of exactly 1.0; a stop 1e-6 below the peak
    f = abs(complex(K1 - M1 * W1 * W1, C1 * W1))
    assert abs(_lin(K1, f=f)) == pytest.approx(1.0, rel=1e-15)
    delta = 1e-6
    r = _one_dof([([1.0], 1.0, 1.0 - delta, False)], f=f)
    print(
        f"\n  grazing: amp={r['amp'][0]!r} qmax={r['qmax'][0]!r} closed={r['closed_fraction'][0]!r} "
        f"transitions={r['transitions'][0]}"
    )
    assert r["status"] == "ok", r["status"]
    assert r["transitions"][0] == 2
    # the share of the period above 1 - delta for an amplitude-1 sine, arccos(1 - delta) / pi
    # (the contact force ~1e-6 barely changes the orbit)
    assert r["closed_fraction"][0] == pytest.approx(math.acos(1.0 - delta) / math.pi, rel=1e-2)
    assert r["qmax"][0] > 1.0 - delta
