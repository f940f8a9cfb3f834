"""tfd.Contact2D, the friction contact with a normal direction (issue 28 item 1, DESIGN section
10), in time integration: closed forms, the exact Jacobian of the period map through separation
and closing, energy balance, the same answer in other units, and refusals. The independent
event-driven reference (tests/reference_contact2d.py) is compared in
test_contact2d_reference.py."""

import numpy as np
import pytest
from test_tangent import map_and_jacobian

import tfd_fast as tfd

M2, K2, C2 = np.eye(2), np.diag([1.0, 2.0]), np.diag([0.05, 0.05])
# DOF 0 tangential, DOF 1 normal, both forced (the normal load out of phase)
FORCE = np.array([1.0, 0.8 * np.exp(0.5j)])


def pad(n0=0.3, kt=1.0, kn=2.0, mu=0.5):
    return tfd.Contact2D(kt=kt, kn=kn, mu=mu, n0=n0, dof_t=0, dof_n=1, name="pad")


def two_dof(contact, force=FORCE):
    return tfd.Structure(M=M2, K=K2, C=C2, force=force, contacts=[contact])


def linear(K, omega, force=FORCE, M=M2, C=C2):
    return np.abs(np.linalg.solve(K - omega**2 * M + 1j * omega * C, force))


# ------------------------------------------------------------------------------ closed forms


@pytest.mark.parametrize("omega", [0.8, 1.0, 1.2])
def test_a_contact_whose_normal_motion_is_nil_is_the_jenkins_joint(omega):
    # the normal DOF is neither forced nor coupled: v = 0, N = n0, the limit mu n0
    s2 = two_dof(pad(n0=1.0, kt=0.5, mu=0.4), force=[1.0, 0.0])
    s1 = tfd.Structure(M=[[1.0]], K=[[1.0]], C=[[0.05]], force=[1.0], contacts=[tfd.Contact(0.5, 0.4, dof=0)])
    a, b = tfd.steady_state(s2, omega), tfd.steady_state(s1, omega)
    assert a.status == b.status == "ok"
    assert a.amps[0] == pytest.approx(b.amp, rel=1e-10) and a.amps[1] <= 1e-15 * a.amps[0]
    assert a.e_frictions[0] == pytest.approx(b.e_friction, rel=1e-10)
    assert a.stick_fractions[1] == pytest.approx(1.0, abs=1e-12)  # never separates


@pytest.mark.parametrize("omega", [0.8, 1.3])
def test_a_contact_open_all_the_period_is_the_bare_structure(omega):
    # n0 = -5: the normal motion (amplitude ~0.3) never reaches v = 5 / kn
    s = two_dof(pad(n0=-5.0))
    r = tfd.steady_state(s, omega)
    assert r.status == "ok"
    np.testing.assert_allclose(r.amps, linear(K2, omega), rtol=1e-10)
    assert r.e_friction == 0.0 and r.stick_fractions[1] == 0.0


@pytest.mark.parametrize("omega", [0.8, 1.3])
def test_a_contact_that_neither_slips_nor_separates_adds_its_springs(omega):
    # mu large, n0 far above the normal motion: stuck and closed all the period
    s = two_dof(pad(n0=50.0, mu=10.0))
    r = tfd.steady_state(s, omega)
    assert r.status == "ok"
    np.testing.assert_allclose(r.amps, linear(K2 + np.diag([1.0, 2.0]), omega), rtol=1e-10)
    assert r.e_friction == 0.0
    np.testing.assert_allclose(r.stick_fractions, [1.0, 1.0], atol=1e-12)


# ---------------------------------------------------------------- separation, stick and slip

SEPARATING = [(0.3, 0.8), (0.3, 1.0), (0.3, 1.2), (0.6, 1.2)]


@pytest.mark.parametrize("n0, omega", SEPARATING)
def test_a_separating_contact_balances_its_energy(n0, omega):
    r = tfd.steady_state(two_dof(pad(n0=n0)), omega)
    assert r.status == "ok"
    assert 0.0 < r.stick_fractions[0] < 1.0  # sticks and slips
    assert 0.0 < r.stick_fractions[1] < 1.0  # closed and separated
    assert r.e_frictions[0] > 0.0 and r.e_frictions[1] == 0.0
    assert r.e_input == pytest.approx(r.e_viscous + r.e_friction, rel=1e-10)


@pytest.mark.parametrize("n0, omega", SEPARATING)
def test_the_exact_jacobian_through_separation_and_closing(n0, omega):
    model = two_dof(pad(n0=n0))
    r = tfd.steady_state(model, omega)
    J, J_fd = map_and_jacobian(model, omega, r, eps=1e-5)
    # the normal row's s is held (no state of its law): its column is the identity in both
    np.testing.assert_allclose(J, J_fd, atol=1e-6 * max(1.0, np.abs(J_fd).max()))


def test_the_same_contact_in_other_units_gives_the_same_answer():
    # lengths x 1e3, forces x 1e3 (stiffnesses unchanged)
    L = 1e3
    a = tfd.steady_state(two_dof(pad(n0=0.3)), 1.0, tol=1e-11)
    b = tfd.steady_state(
        tfd.Structure(M=M2, K=K2, C=C2, force=FORCE * L, contacts=[pad(n0=0.3 * L)]), 1.0, tol=1e-11
    )
    assert a.status == b.status == "ok"
    np.testing.assert_allclose(b.amps / L, a.amps, rtol=1e-9)
    np.testing.assert_allclose(b.e_frictions / L**2, a.e_frictions, rtol=1e-8)
    np.testing.assert_allclose(b.stick_fractions, a.stick_fractions, atol=1e-9)


def test_the_rows_are_named_and_time_history_records_them():
    s = two_dof(pad(n0=0.3))
    assert s.contact_names == ("pad", "pad_n")
    th = tfd.time_history(s, 1.0, 2)
    assert set(np.unique(th.joint_states[:, 1])) == {1, 3}  # closed and separated
    # separated, the tangential force is 0 and the normal row's force is -n0 (N = 0)
    apart = th.joint_states[:, 1] == 3
    assert np.all(th.fns[apart, 0] == 0.0) and np.all(th.joint_states[apart, 0] == 3)
    np.testing.assert_allclose(th.fns[apart, 1], -0.3)


# -------------------------------------------------------------------------------- refusals


@pytest.mark.parametrize(
    "kwargs, where",
    [
        (dict(kt=0.0), "kt"),
        (dict(kn=-1.0), "kn"),
        (dict(mu=-0.1), "mu"),
        (dict(mu=0.0), "mu"),
        (dict(dof_n=None), "w_n"),
        (dict(dof_t=None), "w_t"),
    ],
)
def test_bad_contacts_are_refused(kwargs, where):
    args = dict(kt=1.0, kn=2.0, mu=0.5, n0=0.3, dof_t=0, dof_n=1)
    with pytest.raises(tfd.ParameterError, match=where):
        tfd.Contact2D(**{**args, **kwargs})


def test_its_linear_modes_at_rest_hold_both_springs():
    w, _ = tfd.linear_modes(two_dof(pad(n0=0.3)))
    np.testing.assert_allclose(w, np.sqrt([2.0, 4.0]), rtol=1e-12)


def test_a_row_of_a_2d_contact_alone_is_refused():
    tangent, normal = pad().contacts()
    for contacts in ([tangent], [normal], [normal, tangent]):
        with pytest.raises(tfd.ParameterError, match="out of its pair"):
            tfd.Structure(M=M2, K=K2, force=[1.0, 0.0], contacts=contacts)
