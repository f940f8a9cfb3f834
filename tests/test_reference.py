"""tfd-fast against the independent event-driven scipy reference (tests/reference.py).

At default settings, asserted at about 40x what the default set achieves (issue 24; measured at
db347ea, largest over its 66 points): amp 7.5e-11 relative (amp_tuner 1.8e-12), offset 7.1e-13 of
amp where the joint slips (an always-stuck point's offset depends on history), stick fraction
1.4e-11, friction work 7.2e-9 relative (the reference's quadrature of it). The default set spans
the issue's grid; `make test-slow` adds finer omega lines.
"""

import numpy as np
import pytest
from conftest import one_dof, tunable
from reference import reference_steady_state

import tfd_fast as tfd

ONE_DOF_POINTS = [
    (one_dof(mu_n0=mu_n0, mu_gamma=g), w)
    for g in (0.0, 0.1, 0.6)
    for mu_n0 in (0.5, 1.0, 2.0)
    for w in (0.92, 0.96, 0.98, 1.0, 1.04)
]
# the tunable system of Fig. 11 with kd = kd1 = 0.05, md = 0.111: omega_b = 0.9487 is the blade's
# anti-resonance (the tuner absorbs the forcing); 0.949 sits on it
TUNABLE_POINTS = [
    (tunable(mu_n0=mu_n0), w) for mu_n0 in (0.3, 1.0, 2.0) for w in (0.8, 0.9, 0.949, 0.95, 1.0, 1.1)
]
# slip phases shorter than one step of the default grid (256 per period): missed unless the
# integrator looks for a crossing and return inside a step
GRAZING_POINTS = [(tunable(mu_n0=mu_n0), 0.95) for mu_n0 in (1.00022, 1.00024, 1.00026)]
SLOW_POINTS = [
    (one_dof(mu_n0=mu_n0, mu_gamma=g), float(w))
    for g in (0.0, 0.3, 0.6)
    for mu_n0 in (0.1, 0.5, 1.0, 2.0, 5.0)
    for w in np.arange(0.9, 1.0801, 0.015)
] + [(tunable(mu_n0=mu_n0), float(w)) for mu_n0 in (0.3, 1.0, 2.0, 5.0) for w in np.arange(0.6, 1.401, 0.04)]


AMP_RTOL = 3e-9
OFFSET_TOL = 3e-11  # of amp
STICK_TOL = 5e-10
E_FRICTION_RTOL = 3e-7


def params_of(model):
    return {k: getattr(model, k) for k in model.__dataclass_fields__}


def check(model, omega):
    r = tfd.steady_state(model, omega)
    ref = reference_steady_state(params_of(model), omega)
    assert r.status == "ok", r.message
    assert r.amp == pytest.approx(ref["amp"], rel=AMP_RTOL)
    if isinstance(model, tfd.Tunable):
        assert r.amp_tuner == pytest.approx(ref["amp_tuner"], rel=AMP_RTOL)
    stuck = r.always_stuck or ref["stick_fraction"] == 1.0
    assert r.always_stuck == (ref["stick_fraction"] == 1.0)
    if not stuck:
        assert abs(r.offset - ref["offset"]) <= OFFSET_TOL * ref["amp"]
        if isinstance(model, tfd.Tunable):
            assert abs(r.offset_tuner - ref["offset_tuner"]) <= OFFSET_TOL * ref["amp_tuner"]
        assert r.stick_fraction == pytest.approx(ref["stick_fraction"], abs=STICK_TOL)
        assert r.e_friction == pytest.approx(ref["e_friction"], rel=E_FRICTION_RTOL)
    return r, ref


@pytest.mark.parametrize("model,omega", ONE_DOF_POINTS + TUNABLE_POINTS + GRAZING_POINTS)
def test_matches_event_driven_reference(model, omega):
    check(model, omega)


@pytest.mark.slow
@pytest.mark.parametrize("model,omega", SLOW_POINTS)
def test_matches_event_driven_reference_on_fine_lines(model, omega):
    check(model, omega)


def test_a_first_order_scheme_would_fail_at_the_anti_resonance():
    """The point of the exact stepper: at omega_b the blade barely moves, and the answer hangs on
    the few located transitions; the reference and tfd-fast still agree there (6.6e-11 at 32 and
    at 2048 steps a period), while the step count changes nothing."""
    model = tunable(mu_n0=1.0)
    coarse = tfd.steady_state(model, 0.949, steps_per_period=32)
    fine = tfd.steady_state(model, 0.949, steps_per_period=2048)
    ref = reference_steady_state(params_of(model), 0.949)
    for r in (coarse, fine):
        assert r.amp == pytest.approx(ref["amp"], rel=AMP_RTOL)
