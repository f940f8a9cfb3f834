"""Stability of harmonic-balance points by Hill's method (solvers/hill.py, issue 26): against
closed forms (a stuck joint, a linear structure) and against time integration's Floquet
multipliers of the period map (a fold's three branches, a 2-contact blade)."""

import dataclasses
import math

import numpy as np
import pytest
from conftest import FIG4, tunable
from scipy.linalg import eig

import tfd_fast as tfd
from tfd_fast.schema import jenkins_row
from tfd_fast.solvers import hill


def test_a_stuck_joint_decays_at_the_linear_rate():
    """Stuck, the one-DOF system is linear (k + kd): its disturbances decay as exp(-c t / 2m),
    the multiplier over one period exp(-pi c / (m omega))."""
    omega = 0.97
    r = tfd.hbm(tfd.OneDof(**FIG4, mu_n0=10.0, mu_gamma=0.1), omega, harmonics=3, stability=True)
    assert r.status == "ok" and r.always_stuck
    assert r.floquet == pytest.approx(math.exp(-math.pi * FIG4["c"] / (FIG4["m"] * omega)), rel=1e-12)
    assert r.stable is True


def test_the_exponents_of_a_linear_structure_are_its_eigenvalues():
    """With every contact open the structure is linear: the 2n Floquet exponents are the roots
    s of det(M s^2 + C s + K), each up to a multiple of i omega (H omega above the highest
    mode's 10 rad/s, so each has a copy within omega / 2 of the real axis)."""
    s = tfd.examples.cantilever_blade(dampers=("tip", "mid"), mu_n0=-1.0, damping_ratio=0.05)
    omega, H = 0.9, 12
    r = tfd.hbm(s, omega, harmonics=H, stability=True)
    n = s.ndof
    N = n * (2 * H + 1)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(s.M, s.K), -np.linalg.solve(s.M, s.C)]])
    roots = eig(A, right=False)
    J = np.kron(s.K, np.eye(2 * H + 1)) + np.kron(s.C, hill.derivative_operator(omega, H))
    J += np.kron(s.M, np.linalg.matrix_power(hill.derivative_operator(omega, H), 2))
    lam = hill.floquet_exponents(s.M, s.C, J, omega, H)
    assert J.shape == (N, N) and lam.size == 2 * n
    for root in roots:
        shift = np.round((lam.imag - root.imag) / omega)
        assert np.min(np.abs(lam - (root + 1j * omega * shift))) < 1e-9 * abs(root)
    assert r.floquet == pytest.approx(math.exp(2 * math.pi * roots.real.max() / omega), rel=1e-9)


FOLD = dict(kd=0.05, mu_n0=0.3, mu_gamma=0.6, c=0.01)


def _time_integration_from(model, hb, omega, H):
    """Time integration's steady state seeded with the HBM solution hb of a Tunable (its
    Structure state (x, y, x', y', s) at phase 0)."""
    n = 2 * H + 1
    X, Y = hb.state[:n], hb.state[n : 2 * n]
    x0, y0 = X[0] + X[1::2].sum(), Y[0] + Y[1::2].sum()
    v0 = omega * sum(h * X[2 * h] for h in range(1, H + 1))
    w0 = omega * sum(h * Y[2 * h] for h in range(1, H + 1))
    template = tfd.steady_state(model, omega)
    init = dataclasses.replace(
        template, state=np.array([x0, y0, v0, w0, x0 - y0]), joint_state="stick", joint_states=("stick",)
    )
    return tfd.steady_state(model, omega, init=init)


def test_the_middle_branch_of_a_fold_is_unstable_as_time_integration_says():
    """The three coexisting solutions of the tunable fold at omega = 0.8 (7 harmonics): Hill's
    largest multiplier against the period map's, seeded with each (measured: 0.9411 / 0.9391,
    0.98366962 / 0.98366962, 1.1735 / 1.1835)."""
    model, omega, H = tunable(**FOLD), 0.8, 7
    branch = tfd.hbm_branch(model, 0.7, 0.9, harmonics=H)
    sols = sorted(branch.solutions_at(omega), key=lambda r: r.amp)
    assert len(sols) == 3
    for hb in sols:
        ti = _time_integration_from(model, hb, omega, H)
        assert ti.amp == pytest.approx(hb.amp, rel=1e-3)
        assert hb.stable is ti.stable
        assert hb.floquet == pytest.approx(ti.floquet, rel=2e-2)
    assert [hb.stable for hb in sols] == [True, True, False]
    # about the fold the verdict changes at the turning points only (a saddle-node fold)
    fold = [i for i, p in enumerate(branch.points) if 0.75 <= p.omega <= 0.82]
    flips = [i for i in fold[1:] if branch.points[i].stable != branch.points[i - 1].stable]
    assert len(flips) == 2
    for i, t in zip(flips, branch.turning_points):
        assert abs(i - t) <= 1


def test_a_multiplier_above_one_where_the_period_map_has_one_too():
    """Beyond the fold (omega 0.862 to 0.875) the upper branch's linearisation has a multiplier
    just above 1: Hill 1.0118 at 0.8678, the period map's Jacobian 1.0271. Both call the point
    unstable (time integration's confirming run, now as long as a multiplier this close to 1
    needs, sees the disturbance grow; its 40 periods had called it neutrally stable)."""
    model, H = tunable(**FOLD), 7
    branch = tfd.hbm_branch(model, 0.7, 0.9, harmonics=H)
    hb = min((p for p in branch.points if p.amp > 4.8), key=lambda p: abs(p.omega - 0.8678))
    ti = _time_integration_from(model, hb, hb.omega, H)
    assert ti.status == "unstable" and ti.stable is False and ti.floquet > 1.0
    assert hb.floquet == pytest.approx(ti.floquet, rel=3e-2) and hb.floquet > 1.0
    assert hb.stable is False


@pytest.mark.parametrize("omega", [0.9, 1.0, 1.1, 1.2])
def test_a_two_contact_blade_against_the_period_map(omega):
    """Stuck (0.9, 1.2) and slipping (1.0, 1.1): measured 0.8697 / 0.8697, 0.7600 / 0.7637,
    0.8067 / 0.8085, 0.9006 / 0.9006 (Hill at 7 harmonics / time integration)."""
    s = tfd.examples.cantilever_blade(dampers=("tip", "mid"), mu_n0=0.5, mu_gamma=0.3)
    hb = tfd.hbm(s, omega, harmonics=7, stability=True)
    ti = tfd.steady_state(s, omega)
    assert hb.status == ti.status == "ok"
    assert hb.stable is True is ti.stable
    assert hb.floquet == pytest.approx(ti.floquet, abs=1e-2)


def test_stability_is_computed_where_asked_and_along_branches():
    """hbm and hbm_sweep judge stability on request (it costs more than the point); a branch,
    its solutions_at, and a study's table (tests/test_runner.py) by default."""
    model = tunable(**FOLD)
    assert tfd.hbm(model, 0.8, harmonics=3).stable is None
    assert all(r.stable is not None for r in tfd.hbm_sweep(model, [0.7, 0.75], harmonics=3, stability=True))
    branch = tfd.hbm_branch(model, 0.7, 0.75, harmonics=3)
    assert all(isinstance(p.floquet, float) for p in branch.points)
    assert tfd.hbm_branch(model, 0.7, 0.75, harmonics=3, stability=False).points[-1].floquet is None


def test_too_large_or_unconverged_points_carry_no_verdict():
    assert hill.is_stable(None) is None and hill.is_stable(math.nan) is None
    assert hill.is_stable(1.0 + 0.5 * hill.STABLE_MARGIN) is True
    assert hill.is_stable(1.0 + 2 * hill.STABLE_MARGIN) is False
    M = np.eye(hill.HILL_MAX_UNKNOWNS)
    assert hill.largest_multiplier(M, M, np.eye(3 * hill.HILL_MAX_UNKNOWNS), 1.0, 1) is None


def _ti_seed(model, hb, omega, H, kd, mu_n0, mu_gamma):
    """A one-DOF model's time-integration state (x, v, s) and joint state at phase 0 of the HBM
    orbit hb: the joint law walked along it (aft.walk) gives the slip and the state there."""
    from tfd_fast._kernels import aft
    from tfd_fast.schema import JOINT_STATES

    X = hb.state[: 2 * H + 1]
    pieces = np.zeros((512, 6))
    n = aft.walk(jenkins_row(kd, mu_n0, mu_gamma), X.copy(), H, hb.state[2 * H + 1], pieces)
    # the walk's second period spans (t0 + 2 pi, t0 + 4 pi): phase 0 is 4 pi or 2 pi there
    row = next(r for r in pieces[:n] for theta in (2 * math.pi, 4 * math.pi) if r[0] <= theta <= r[1])
    state = JOINT_STATES[int(row[2])]
    x0 = X[0] + X[1::2].sum()
    v0 = omega * sum(h * X[2 * h] for h in range(1, H + 1))
    template = tfd.steady_state(model, omega)
    return dataclasses.replace(
        template, state=np.array([x0, v0, row[3]]), joint_state=state, joint_states=(state,)
    )


def test_the_fig5_fold_outer_branches_stable_the_middle_one_left_by_time_integration():
    """Fig. 5 (one-DOF, mu_n0 = 2, mu_gamma = 0.6, 7 harmonics): the three solutions between the
    folds. The outer two against the period map's multipliers (measured 0.99075 / 0.99069,
    0.99257 / 0.99251); the middle one unstable (Hill 1.00563, the period map 1.00567), which
    time integration confirms by leaving it: from the orbit disturbed by 1e-3 it settles on the
    lower branch within 3000 periods. (steady_state called it ok with a multiplier of 0.904
    before: its confirming run of 40 periods was too short to see a multiplier this close to 1
    grow.)"""
    kd, mu_n0, mu_gamma, H = 0.1, 2.0, 0.6, 7
    model = tfd.OneDof(**FIG4 | {"kd": kd}, mu_n0=mu_n0, mu_gamma=mu_gamma)
    branch = tfd.hbm_branch(model, 0.9, 1.1, harmonics=H)
    assert len(branch.turning_points) == 2
    omega = 0.5 * sum(branch.points[i].omega for i in branch.turning_points)
    low, middle, high = sorted(branch.solutions_at(omega), key=lambda r: r.amp)
    assert [low.stable, middle.stable, high.stable] == [True, False, True]
    for hb in (low, high):
        ti = tfd.steady_state(model, omega, init=_ti_seed(model, hb, omega, H, kd, mu_n0, mu_gamma))
        assert ti.status == "ok" and ti.amp == pytest.approx(hb.amp, rel=1e-4)
        assert hb.floquet == pytest.approx(ti.floquet, rel=1e-3)
    seed = _ti_seed(model, middle, omega, H, kd, mu_n0, mu_gamma)
    ti = tfd.steady_state(model, omega, init=seed)
    assert ti.status == "unstable" and ti.stable is False
    assert ti.amp == pytest.approx(middle.amp, rel=1e-4) and middle.floquet == pytest.approx(
        ti.floquet, rel=1e-3
    )
    seed = dataclasses.replace(seed, state=seed.state * np.array([1.001, 1.0, 1.0]))
    th = tfd.time_history(model, omega, 3000, init=seed)
    last = th.t >= th.t[-1] - 2 * math.pi / omega
    amp = 0.5 * (th.x[last].max() - th.x[last].min())
    assert amp == pytest.approx(low.amp, rel=1e-3) or amp == pytest.approx(high.amp, rel=1e-3)
