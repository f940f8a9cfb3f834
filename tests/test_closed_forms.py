"""Linear limits against closed forms: contact always open, joint always stuck."""

import numpy as np
import pytest
from conftest import one_dof, tunable

import tfd_fast as tfd

OMEGAS = [0.8, 0.92, 0.949, 0.97, 1.0, 1.04, 1.3]


def linear_one_dof(m, c, k, f0, omega):
    return f0 / (k - m * omega**2 + 1j * c * omega)


def linear_tunable(m, c, k, f0, kd, md, kd1, omega):
    a = np.array([[k + kd - m * omega**2 + 1j * c * omega, -kd], [-kd, kd + kd1 - md * omega**2]])
    return np.linalg.solve(a, np.array([f0, 0.0]))


def assert_linear(r, X, Y, c, omega):
    assert r.status == "ok", r.message
    assert r.amp == pytest.approx(abs(X), rel=1e-9)
    assert r.amp_h1 == pytest.approx(abs(X), rel=1e-9)
    assert abs(r.offset) <= 1e-9 * abs(X)
    # x ~ |X| cos(omega t + arg X) = amp_h1 cos(omega t - phase)
    assert np.angle(np.exp(1j * (r.phase + np.angle(X)))) == pytest.approx(0.0, abs=1e-9)
    if Y is None:  # a one-DOF model has no tuner: None, not a measured 0
        assert r.amp_tuner is None and r.offset_tuner is None
    else:
        assert r.amp_tuner == pytest.approx(abs(Y), rel=1e-9, abs=1e-12)
    e_visc = np.pi * c * omega * abs(X) ** 2
    assert r.e_viscous == pytest.approx(e_visc, rel=1e-9)
    assert r.e_input == pytest.approx(e_visc, rel=1e-9)
    assert abs(r.e_friction) <= 1e-12 * r.e_input


@pytest.mark.parametrize("omega", OMEGAS)
def test_one_dof_always_open(omega):
    model = one_dof(mu_n0=-1.0, mu_gamma=0.0)
    r = tfd.steady_state(model, omega)
    assert_linear(r, linear_one_dof(1.0, 0.01, 0.9, 1.0, omega), None, 0.01, omega)
    assert r.stick_fraction == 0.0 and not r.always_stuck


@pytest.mark.parametrize("omega", OMEGAS)
def test_one_dof_always_stuck(omega):
    model = one_dof(mu_n0=1e3, mu_gamma=0.1)
    r = tfd.steady_state(model, omega)
    assert_linear(r, linear_one_dof(1.0, 0.01, 0.9 + 0.1, 1.0, omega), None, 0.01, omega)
    assert r.always_stuck and r.stick_fraction == pytest.approx(1.0, abs=1e-12)
    assert "history" in r.message


@pytest.mark.parametrize("omega", OMEGAS)
def test_tunable_always_open(omega):
    # an open joint leaves the tuner at rest: the bare blade remains
    model = tunable(mu_n0=-1.0, mu_gamma=0.0)
    r = tfd.steady_state(model, omega)
    assert_linear(r, linear_one_dof(1.0, 0.1, 0.9, 1.0, omega), 0.0, 0.1, omega)
    assert r.offset_tuner == 0.0


@pytest.mark.parametrize("omega", OMEGAS)
def test_tunable_always_stuck(omega):
    model = tunable(mu_n0=1e4, mu_gamma=0.01)
    r = tfd.steady_state(model, omega)
    X, Y = linear_tunable(1.0, 0.1, 0.9, 1.0, 0.05, 0.111, 0.05, omega)
    assert_linear(r, X, Y, 0.1, omega)
    assert r.always_stuck


def test_tuned_absorber_cancels_the_blade():
    """Stuck tuner tuned to omega_b (paper Eq. 4): the blade is still, the tuner carries f0/kd."""
    md = tfd.tuned_md(omega_d=np.sqrt(0.9), kd_total=0.1)
    assert md == pytest.approx(0.1 / 0.9)
    model = tunable(mu_n0=1e4, md=md)
    assert model.omega_d == pytest.approx(model.omega_b)
    r = tfd.steady_state(model, model.omega_b)
    assert r.amp <= 1e-9
    assert r.amp_tuner == pytest.approx(1.0 / 0.05, rel=1e-9)
