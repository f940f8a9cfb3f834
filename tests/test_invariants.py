"""Physics invariants and the integrator's order: energy balance, friction dissipates, the joint
force respects its limit, accuracy independent of the step."""

import numpy as np
import pytest
from conftest import one_dof, tunable
from reference import reference_steady_state

import tfd_fast as tfd

SLIPPING = [
    (one_dof(mu_n0=mu_n0, mu_gamma=g), w)
    for g in (0.0, 0.1, 0.6)
    for mu_n0 in (0.5, 1.0, 2.0)
    for w in (0.92, 0.97, 1.0, 1.04)
] + [(tunable(mu_n0=mu_n0), w) for mu_n0 in (0.3, 1.0, 2.0) for w in (0.8, 0.9, 0.949, 1.0, 1.1)]


@pytest.mark.parametrize("model,omega", SLIPPING)
def test_energy_balance(model, omega):
    r = tfd.steady_state(model, omega)
    assert r.status == "ok", r.message
    assert r.e_friction >= 0.0
    if not r.always_stuck:
        # the balance holds to 3.4e-11 over these points (db347ea); asserted at about 100x
        assert r.e_input == pytest.approx(r.e_viscous + r.e_friction, rel=3e-9)
        assert 0.0 <= r.stick_fraction < 1.0


@pytest.mark.parametrize("model,omega", [(one_dof(mu_n0=0.5, mu_gamma=0.1), 0.98), (tunable(mu_n0=1.0), 0.9)])
def test_accuracy_does_not_depend_on_the_step(model, omega):
    """The steps are exact and so are the period integrals (integrals.py): e_friction, amp_h1
    and amp agree with the event-driven reference at every step count, 16 steps included (the
    trapezoid with a first-order end correction it replaced was off by 1e-5 at 16 steps)."""
    ref = reference_steady_state({k: getattr(model, k) for k in model.__dataclass_fields__}, omega)
    for n in (16, 24, 32, 48, 64, 256):
        r = tfd.steady_state(model, omega, steps_per_period=n, tol=1e-12)
        assert r.e_friction == pytest.approx(ref["e_friction"], rel=1e-9), n
        assert r.amp_h1 == pytest.approx(ref["amp_h1"], rel=1e-9), n
        assert r.amp == pytest.approx(ref["amp"], rel=1e-9), n


def test_time_history_respects_the_joint_law():
    model = one_dof(mu_n0=0.5, mu_gamma=0.6)
    th = tfd.time_history(model, 0.97, 20)
    n = len(th.t)
    assert n == 20 * 256 + 1 and th.t[-1] == pytest.approx(20 * 2 * np.pi / 0.97)
    limit = np.maximum(0.0, 0.5 + 0.6 * 0.1 * (th.x - th.y))
    assert np.all(np.abs(th.fn) <= limit + 1e-12)
    slipping = (th.joint_state == 1) | (th.joint_state == 2)
    assert np.allclose(np.abs(th.fn[slipping]), limit[slipping], rtol=1e-12, atol=1e-12)
    assert set(np.unique(th.joint_state)) >= {0, 1, 2}
    assert np.all(th.fn[th.joint_state == 3] == 0.0)


def test_time_history_reaches_the_steady_state():
    """Plain integration for many periods lands where the shooting solver does."""
    model = tunable(mu_n0=1.0)
    r = tfd.steady_state(model, 0.9)
    th = tfd.time_history(model, 0.9, 150, steps_per_period=512)
    last = slice(-513, None)
    assert 0.5 * (th.x[last].max() - th.x[last].min()) == pytest.approx(r.amp, rel=1e-5)
    assert 0.5 * (th.y[last].max() - th.y[last].min()) == pytest.approx(r.amp_tuner, rel=1e-5)


def test_time_history_from_a_steady_state_is_periodic():
    model = one_dof(mu_n0=1.0, mu_gamma=0.1)
    r = tfd.steady_state(model, 0.99)
    th = tfd.time_history(model, 0.99, 2, init=r)
    assert th.x[0] == pytest.approx(th.x[256], abs=1e-8 * r.amp)
    assert th.x[0] == pytest.approx(th.x[-1], abs=1e-8 * r.amp)


def test_sweep_continuation_matches_pointwise_solves():
    model = one_dof(mu_n0=1.0, mu_gamma=0.1)
    omegas = np.round(np.arange(0.92, 1.0401, 0.01), 2)
    up = tfd.sweep(model, omegas, direction="up")
    down = tfd.sweep(model, omegas, direction="down")
    assert [r.omega for r in up] == sorted(omegas.tolist())
    assert [r.omega for r in down] == sorted(omegas.tolist(), reverse=True)
    assert {r.sweep for r in up} == {"up"} and {r.sweep for r in down} == {"down"}
    for r in up:
        single = tfd.steady_state(model, r.omega)
        assert r.status == "ok"
        assert r.amp == pytest.approx(single.amp, rel=1e-7)
    # seeding from the neighbour costs about what a solve from rest does (from rest the seed is
    # the describing-function balance at this omega, as close as the neighbour's orbit)
    rest = sum(tfd.steady_state(model, w).periods for w in omegas)
    assert sum(r.periods for r in up) <= 1.5 * rest
