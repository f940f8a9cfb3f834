"""Time integration of general structures (DESIGN 7): n DOFs, k Jenkins contacts.

Against the independent event-driven n-DOF reference (tests/reference.py), closed forms of the
linear limits on a chain with several contacts and a phased force, the energy balance per point
with every contact, and the neutral directions of a DOF without spring to ground.
"""

import numpy as np
import pytest
from conftest import tunable
from reference import reference_steady_state, reference_structure_steady_state

import tfd_fast as tfd
from tfd_fast.system.examples import bladed_disk, cantilever_blade

AMP_RTOL = 1e-6


def reference_of(structure, omega):
    a = structure.arrays()
    return reference_structure_steady_state(
        a.M, a.K, a.C, a.force_re + 1j * a.force_im, a.W, a.contact_params, omega
    )


def check_against_reference(structure, omega):
    r = tfd.steady_state(structure, omega)
    ref = reference_of(structure, omega)
    assert r.status == "ok", r.message
    assert ref["change"] < 1e-9
    np.testing.assert_allclose(r.amps, ref["amps"], rtol=AMP_RTOL)
    scale = np.max(ref["amps"])
    slips = ref["stick_fractions"] < 1.0
    if np.all(slips):  # a stuck contact's offsets depend on history
        np.testing.assert_allclose(r.offsets, ref["offsets"], atol=AMP_RTOL * scale)
    np.testing.assert_allclose(r.e_frictions, ref["e_frictions"], rtol=1e-5, atol=1e-8 * ref["e_input"])
    np.testing.assert_allclose(r.stick_fractions, ref["stick_fractions"], atol=1e-6)
    assert r.amp == r.amps[structure.response]
    assert r.e_friction == pytest.approx(np.sum(r.e_frictions), rel=1e-12)
    # energy balance with every contact
    assert abs(r.e_input - r.e_viscous - np.sum(r.e_frictions)) <= 1e-8 * r.e_input
    assert np.all(r.e_frictions >= -1e-12 * r.e_input)
    return r, ref


BLADE_CASES = [
    pytest.param(cantilever_blade(), 1.0, id="blade-tip"),
    pytest.param(cantilever_blade(dampers=("tip", "mid")), 1.0, id="blade-tip-mid"),
    # both contacts slip: a contact that never slips holds any constant slip, and with
    # mu_gamma != 0 the offset that slip sets changes the other limits, so amplitudes would
    # depend on history
    pytest.param(
        cantilever_blade(dampers=("tip", "mid"), mu_n0=0.1, mu_gamma=0.2), 0.95, id="blade-two-coupled"
    ),
]


@pytest.mark.parametrize("structure,omega", BLADE_CASES)
def test_blade_matches_event_driven_reference(structure, omega):
    check_against_reference(structure, omega)


def test_bladed_disk_matches_event_driven_reference():
    check_against_reference(bladed_disk(4, engine_order=1), 1.0)


@pytest.mark.slow
@pytest.mark.parametrize(
    "structure,omega",
    [
        (cantilever_blade(), 0.9),
        (cantilever_blade(), 1.1),
        (cantilever_blade(tuner=True), 1.0),
        (cantilever_blade(tuner=True, mu_gamma=0.1), 0.97),
        (cantilever_blade(dampers=("tip", "mid", "inner"), mu_n0=0.4), 1.05),
        (bladed_disk(4, engine_order=1, mistuning=0.05), 1.0),
        (bladed_disk(4, engine_order=2, mu_gamma=0.1, damper="disk"), 0.95),
        (bladed_disk(4, engine_order=1, mistuning=0.05), 1.1),
    ],
)
def test_more_structures_match_event_driven_reference(structure, omega):
    check_against_reference(structure, omega)


# ---------------------------------------------------------------------------- closed forms
def chain(mu_n0, mu_gamma=0.0):
    """4 masses in a chain on springs, three contacts (two to ground, one between DOFs), a
    force with a phase per DOF."""
    M = np.diag([1.0, 0.8, 1.2, 0.5])
    k = [1.0, 0.7, 0.9, 0.6]
    K = np.zeros((4, 4))
    K[0, 0] = k[0]
    for i in range(1, 4):
        K[i - 1 : i + 1, i - 1 : i + 1] += k[i] * np.array([[1, -1], [-1, 1]])
    C = 0.02 * K + 0.01 * M
    force = np.array([1.0, 0.5j, 0.0, -0.3 + 0.4j])
    contacts = [
        tfd.Contact(0.3, mu_n0, mu_gamma, dof=1, name="a"),
        tfd.Contact(0.2, mu_n0, mu_gamma, dofs=(2, 0), name="b"),
        tfd.Contact(0.4, mu_n0, mu_gamma, w=[0.0, 0.0, 0.5, 1.0], name="c"),
    ]
    return tfd.Structure(M, K, C=C, force=force, contacts=contacts, response=3)


def linear_response(structure, omega, stuck):
    a = structure.arrays()
    K = a.K + (a.W.T * a.contact_params[:, 0]) @ a.W if stuck else a.K
    force = a.force_re + 1j * a.force_im
    return np.linalg.solve(K - omega**2 * a.M + 1j * omega * a.C, force), a


@pytest.mark.parametrize("stuck", [True, False])
@pytest.mark.parametrize("omega", [0.3, 0.9, 1.4, 2.2])
def test_chain_linear_limits(stuck, omega):
    structure = chain(mu_n0=1e4) if stuck else chain(mu_n0=-1.0)
    X, a = linear_response(structure, omega, stuck)
    r = tfd.steady_state(structure, omega)
    assert r.status == "ok", r.message
    np.testing.assert_allclose(r.amps, np.abs(X), rtol=1e-9)
    np.testing.assert_allclose(r.offsets, 0.0, atol=1e-9 * np.abs(X).max())
    x = X[structure.response]  # q ~ Re(X e^{i omega t}) = |X| cos(omega t + arg X)
    assert r.amp_h1 == pytest.approx(abs(x), rel=1e-9)
    assert np.angle(np.exp(1j * (r.phase + np.angle(x)))) == pytest.approx(0.0, abs=1e-9)
    e_visc = np.pi * omega**2 * np.real(np.conj(X) @ a.C @ X) / omega
    assert r.e_viscous == pytest.approx(e_visc, rel=1e-9)
    assert r.e_input == pytest.approx(e_visc, rel=1e-9)
    assert np.all(np.abs(r.e_frictions) <= 1e-12 * r.e_input)
    if stuck:
        np.testing.assert_allclose(r.stick_fractions, 1.0, atol=1e-12)
        assert r.always_stuck and r.joint_states == ("stick",) * 3
    else:
        assert r.joint_states == ("open",) * 3 and not r.always_stuck


# ----------------------------------------------------------------- the paper's models, DOF 0
def test_paper_models_fill_the_per_dof_and_per_contact_fields():
    one = tfd.steady_state(tfd.OneDof(m=1, c=0.01, k=0.9, f0=1, kd=0.1, mu_n0=0.5, mu_gamma=0.1), 0.98)
    assert one.amps.shape == (1,) and one.amps[0] == one.amp and one.offsets[0] == one.offset
    assert one.e_frictions[0] == one.e_friction and one.stick_fractions[0] == one.stick_fraction
    tun = tfd.steady_state(tunable(mu_n0=1.0), 0.95)
    assert tun.amps.shape == (2,) and tun.amps[0] == tun.amp and tun.amps[1] == tun.amp_tuner
    assert tun.offsets[1] == tun.offset_tuner and tun.e_frictions[0] == tun.e_friction
    via = tfd.steady_state(tunable(mu_n0=1.0).to_structure(), 0.95)
    np.testing.assert_array_equal(via.amps, tun.amps)
    assert via.e_friction == tun.e_friction and via.status == tun.status


# ------------------------------------------------------------------ neutral directions
def params_of(model):
    return {k: getattr(model, k) for k in model.__dataclass_fields__}


@pytest.mark.parametrize("mu_n0,omega", [(5.0, 0.7), (10.0, 1.3), (2.0, 1.0)])
def test_tuner_without_spring_stuck_is_ok(mu_n0, omega):
    """kd1 = 0: the stuck tuner with its joint is a damped linear system (the slip is the
    neutral direction, held): a periodic orbit, found by Newton, equal to the reference."""
    model = tunable(kd1=0.0, kd=0.1, mu_n0=mu_n0)
    r = tfd.steady_state(model, omega)
    ref = reference_steady_state(params_of(model), omega)
    assert r.status == "ok", r.message
    assert r.always_stuck and r.periods < 50  # Newton, not hundreds of plain periods
    assert r.amp == pytest.approx(ref["amp"], rel=AMP_RTOL)
    assert r.amp_tuner == pytest.approx(ref["amp_tuner"], rel=AMP_RTOL)


def test_tuner_without_spring_slipping_with_constant_limit_is_ok():
    """kd1 = 0 and mu_gamma = 0: translating the tuner (with its slip) is a symmetry, so the
    slipping orbits form a family; the bordered Newton system picks one, and its amplitudes
    are the reference's."""
    model = tunable(kd1=0.0, kd=0.1, mu_n0=0.3, mu_gamma=0.0)
    r = tfd.steady_state(model, 1.0)
    assert r.status == "ok", r.message
    assert not r.always_stuck and r.stick_fraction < 1.0
    ref = reference_steady_state(params_of(model), 1.0)
    assert r.amp == pytest.approx(ref["amp"], rel=AMP_RTOL)
    assert r.amp_tuner == pytest.approx(ref["amp_tuner"], rel=AMP_RTOL)
    assert 0.0 <= r.floquet < 1.0


def test_free_runaway_is_drift():
    """kd1 = 0 with mu_gamma != 0: the limit is asymmetric, the tuner walks: drift, not ok."""
    r = tfd.steady_state(tunable(kd=0.1, kd1=0.0, mu_n0=0.5, mu_gamma=0.3), 1.2, max_periods=400)
    assert r.status == "drift"


def test_time_history_of_a_structure_records_every_dof_and_contact():
    s = cantilever_blade(dampers=("tip", "mid"))
    th = tfd.time_history(s, 1.0, 3, steps_per_period=64)
    rows = len(th.t)
    assert (rows - 1) % 3 == 0 and rows > 3 * 64  # raised: the blade's higher modes are fast
    assert th.q.shape == (rows, 3) and th.fns.shape == (rows, 2)
    assert th.joint_states.shape == (rows, 2)
    np.testing.assert_array_equal(th.x, th.q[:, 2])
    np.testing.assert_array_equal(th.fn, th.fns[:, 0])
