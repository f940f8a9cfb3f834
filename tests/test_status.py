"""Results are never silently wrong: every failure mode has its own status and message."""

import math

import pytest
from conftest import one_dof, tunable

import tfd_fast as tfd


def test_not_converged_when_out_of_periods():
    r = tfd.steady_state(one_dof(mu_n0=0.5), 0.98, max_periods=2, warmup=0)
    assert r.status == "not_converged" and not r.converged
    assert r.residual > 1e-8 and "max_periods" in r.message


def test_diverged_on_overflow():
    r = tfd.steady_state(tfd.OneDof(m=1, c=0, k=1, f0=1e300, kd=0.1, mu_n0=-1, mu_gamma=0), 1.0)
    assert r.status == "diverged" and not r.converged
    assert "non-finite" in r.message


def test_undamped_resonance_is_not_a_steady_state():
    r = tfd.steady_state(tfd.OneDof(m=1, c=0, k=1, f0=1, kd=0.1, mu_n0=-1, mu_gamma=0), 1.0)
    assert r.status != "ok" and not r.converged


def test_tuner_without_spring_drifts():
    # kd1 = 0 with coupling: the friction limit is asymmetric and the tuner runs away
    model = tunable(kd=0.1, kd1=0.0, mu_n0=0.5, mu_gamma=0.3)
    r = tfd.steady_state(model, 1.2, max_periods=400)
    assert r.status == "drift" and not r.converged
    assert "kd1 = 0" in r.message


def test_attracting_steady_state_reports_its_floquet_multiplier():
    r = tfd.steady_state(one_dof(mu_n0=0.5, mu_gamma=0.1), 0.98)
    assert r.status == "ok"
    assert 0.0 < r.floquet < 1.0 or math.isnan(r.floquet)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"m": -1.0}, "m must be > 0"),
        ({"k": 0.0}, "k must be > 0"),
        ({"kd": 0.0}, "kd must be > 0"),
        ({"c": -0.1}, "c must be >= 0"),
        ({"mu_gamma": 1.0}, "mu_gamma"),
        ({"mu_gamma": -1.5}, "mu_gamma"),
        ({"f0": float("nan")}, "f0 must be finite"),
        ({"mu_n0": float("inf")}, "mu_n0 must be finite"),
    ],
)
def test_models_refuse_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        one_dof(**kwargs)


def test_tunable_refuses_bad_tuner():
    with pytest.raises(ValueError, match="md must be > 0"):
        tunable(md=0.0)
    with pytest.raises(ValueError, match="kd1 must be >= 0"):
        tunable(kd1=-0.01)
    with pytest.raises(TypeError, match="md must be a number"):
        tunable(md="heavy")
    with pytest.raises(TypeError):
        tfd.Tunable(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, mu_n0=1.0, mu_gamma=0.01, md=0.1)


def test_models_are_frozen_and_derive_frequencies():
    model = tunable(md=0.111)
    with pytest.raises(Exception):
        model.m = 2.0
    assert model.omega_b == pytest.approx(math.sqrt(0.9))
    assert model.omega_d == pytest.approx(math.sqrt(0.1 / 0.111))
    with pytest.raises(ValueError):
        tfd.tuned_md(omega_d=0.0, kd_total=0.1)


@pytest.mark.parametrize("omega", [0.0, -1.0, float("nan"), "fast"])
def test_bad_omega(omega):
    with pytest.raises((ValueError, TypeError), match="omega"):
        tfd.steady_state(one_dof(), omega)


@pytest.mark.parametrize(
    "solver,match",
    [
        ({"tol": 0.0}, "tol"),
        ({"steps_per_period": 4}, "steps"),
        ({"max_periods": -1}, "max_periods"),
        ({"tolerance": 1e-9}, "unknown solver"),
    ],
)
def test_bad_solver_settings(solver, match):
    with pytest.raises((ValueError, TypeError), match=match):
        tfd.steady_state(one_dof(), 1.0, **solver)


def test_sweep_refuses_unknown_direction():
    with pytest.raises(ValueError, match="direction"):
        tfd.sweep(one_dof(), [0.9, 1.0], direction="sideways")
