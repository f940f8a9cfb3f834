"""Exact period integrals (issue 14 item 5, _kernels/integrals.py): the energies and the first
harmonic against the independent event-driven reference (tests/reference.py, the integrals as
extra ODE components at rtol 1e-12), against closed forms of the linear limits, and the energy
balance including the change of the stored energy (the integrity check of shooting.py).

Two kinds of comparison: one period integrated from the reference's own phase-0 state (the
integrals alone, whatever the solver's convergence) and the steady state at default settings
(integrals and convergence together, the DESIGN section 5 target of 1e-8)."""

import math

import numpy as np
import pytest
from conftest import one_dof, tunable
from reference import STATE_NAMES, reference_steady_state, reference_structure_steady_state

import tfd_fast as tfd
from tfd_fast._kernels import shooting, stepper
from tfd_fast._kernels.stepper import steps_per_period as steps_per_period_for
from tfd_fast._kernels.tangent import tangent_workspace
from tfd_fast.solvers.packing import packed
from tfd_fast.system.examples import cantilever_blade

# one period from the same state: the integrals to this share of e_input (the reference's
# quadratures are good to about 1e-12)
PERIOD_RTOL = 1e-10
# the steady state at default settings (tol 1e-8): DESIGN section 5
STEADY_RTOL = 1e-8

STIFF = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=100.0)


def params_of(model):
    return {k: getattr(model, k) for k in model.__dataclass_fields__}


def one_period(model, omega, z0, modes0, n_min=256):
    """Integrate one period from phase 0 at z0 (q, v, s) in the joint states modes0: (period
    integrals, z at the start, z at the end, ks) from the kernel itself."""
    pk = packed(model).ti
    n, k = pk.n, pk.k
    nd = 2 * n + k
    n_steps = steps_per_period_for(pk.rate, omega, n_min)
    cache = stepper.new_cache(pk.ks, pk.slots, 0)
    acc = np.zeros(stepper.acc_layout(n, k)[5])
    Z = np.zeros(nd + 3)
    Z[:nd] = z0
    modes = np.array(modes0, np.int64)
    shooting.phase_zero(Z, nd)
    shooting.consistent(Z, modes, pk.ks)
    start = Z.copy()
    stepper.period(
        Z,
        modes,
        pk.ks,
        pk.resp,
        omega,
        n_steps,
        cache,
        stepper.phase_tables(n_steps),
        stepper.workspace(pk.ks),
        acc,
        np.zeros((0, 1)),
        tangent_workspace(nd, nd + 3, False),
    )
    efric = stepper.acc_layout(n, k)[2]
    T = 2 * math.pi / omega
    a1, b1 = 2 / T * acc[stepper.A_HC], 2 / T * acc[stepper.A_HS]
    out = {
        "e_input": acc[stepper.A_EIN],
        "e_viscous": acc[stepper.A_EVISC],
        "e_frictions": acc[efric : efric + k].copy(),
        "amp_h1": math.hypot(a1, b1),
        "phase": math.atan2(b1, a1),
    }
    return out, start, Z, pk.ks


def paper_state(model, ref):
    """The reference's phase-0 state in the kernel's order (q, v, s) and joint states."""
    z = list(ref["z0"])
    if isinstance(model, tfd.Tunable):  # reference (x, x', y, y', s)
        z = [z[0], z[2], z[1], z[3], z[4]]
    return z, [{v: k for k, v in STATE_NAMES.items()}[ref["joint_state0"]]]


PAPER_PERIODS = [
    pytest.param(one_dof(mu_n0=0.5), 0.98, id="fig4-0.5-0.98"),
    pytest.param(one_dof(mu_n0=1.0, mu_gamma=0.6), 1.04, id="fig4-1.0-1.04"),
    pytest.param(tunable(mu_n0=1.0), 0.95, id="tunable-1.0-0.95"),
    pytest.param(tfd.OneDof(**STIFF, mu_n0=0.1, mu_gamma=0.1), 3.0, id="kd100-3.0"),
    pytest.param(tfd.OneDof(**STIFF, mu_n0=0.05, mu_gamma=0.0), 2.0, id="kd100-2.0"),
]


@pytest.mark.parametrize("model,omega", PAPER_PERIODS)
@pytest.mark.parametrize("n_min", [16, 256])
def test_one_period_integrals_match_the_reference(model, omega, n_min):
    """Exact at any step count: the old trapezoid was off by 1e-5 (16 steps) and 2e-8 (256
    steps, kd = 100 at omega 3) on these periods."""
    ref = reference_steady_state(params_of(model), omega)
    assert ref["n_switches"] >= 2  # the joint slips: pieces and stretches both used
    z0, modes0 = paper_state(model, ref)
    got = one_period(model, omega, z0, modes0, n_min)[0]
    tol = PERIOD_RTOL * abs(ref["e_input"])
    assert abs(got["e_input"] - ref["e_input"]) <= tol
    assert abs(got["e_viscous"] - ref["e_viscous"]) <= tol
    assert abs(got["e_frictions"][0] - ref["e_friction"]) <= tol
    assert got["amp_h1"] == pytest.approx(ref["amp_h1"], rel=PERIOD_RTOL)


def structure_reference(structure, omega):
    a = structure.arrays()
    return reference_structure_steady_state(
        a.M, a.K, a.C, a.force_re + 1j * a.force_im, a.W, a.contact_params, omega
    )


def test_one_period_of_a_two_contact_blade_matches_the_reference():
    blade = cantilever_blade(dampers=("tip", "mid"), mu_n0=0.1, mu_gamma=0.2)
    ref = structure_reference(blade, 0.95)
    assert np.all(ref["stick_fractions"] < 1.0)
    got = one_period(blade, 0.95, ref["z0"], ref["modes0"])[0]
    tol = PERIOD_RTOL * abs(ref["e_input"])
    assert abs(got["e_input"] - ref["e_input"]) <= tol
    assert abs(got["e_viscous"] - ref["e_viscous"]) <= tol
    np.testing.assert_allclose(got["e_frictions"], ref["e_frictions"], rtol=0, atol=tol)


STEADY_POINTS = [
    pytest.param(one_dof(mu_n0=mu_n0), omega, id=f"fig4-{mu_n0}-{omega}")
    for mu_n0 in (0.5, 1.0, 2.0)
    for omega in (0.96, 1.04)
] + [
    pytest.param(tunable(mu_n0=0.3), 0.9, id="tunable-0.3-0.9"),
    pytest.param(tunable(mu_n0=1.0), 0.9, id="tunable-1.0-0.9"),
    pytest.param(tfd.OneDof(**STIFF, mu_n0=0.1, mu_gamma=0.1), 3.0, id="kd100-3.0"),
    pytest.param(tfd.OneDof(**STIFF, mu_n0=0.05, mu_gamma=0.0), 2.0, id="kd100-2.0"),
]


@pytest.mark.parametrize("model,omega", STEADY_POINTS)
def test_steady_energies_at_default_settings_match_the_reference(model, omega):
    r = tfd.steady_state(model, omega)
    ref = reference_steady_state(params_of(model), omega)
    assert r.status == "ok", r.message
    tol = STEADY_RTOL * abs(ref["e_input"])
    for name in ("e_input", "e_viscous", "e_friction"):
        assert abs(getattr(r, name) - ref[name]) <= tol, name
    # the periodic balance follows the solver's residual, not the integrals: about 1e-10 here
    assert abs(r.e_input - r.e_viscous - r.e_friction) <= 1e-9 * r.e_input


def test_steady_energies_of_a_blade_with_three_contacts_match_the_reference():
    blade = cantilever_blade(dampers=("tip", "mid", "inner"), mu_n0=0.4)
    r = tfd.steady_state(blade, 1.05)
    ref = structure_reference(blade, 1.05)
    assert r.status == "ok", r.message
    tol = STEADY_RTOL * abs(ref["e_input"])
    assert abs(r.e_input - ref["e_input"]) <= tol
    assert abs(r.e_viscous - ref["e_viscous"]) <= tol
    np.testing.assert_allclose(r.e_frictions, ref["e_frictions"], rtol=0, atol=tol)


@pytest.mark.parametrize(
    "model,omega",
    [
        (one_dof(mu_n0=0.5, mu_gamma=0.1), 0.98),
        (one_dof(mu_n0=2.0, mu_gamma=0.6), 1.0),
        (tunable(mu_n0=0.3), 1.1),
        (tfd.OneDof(**STIFF, mu_n0=0.1, mu_gamma=0.0), 0.98),
        (cantilever_blade(dampers=("tip", "mid"), mu_n0=0.1, mu_gamma=0.2), 0.95),
    ],
)
def test_energy_balance_per_point_to_rounding(model, omega):
    """Converged to rounding (tol 1e-12), e_input = e_viscous + e_friction to 1e-10."""
    r = tfd.steady_state(model, omega, tol=1e-12)
    assert r.status == "ok", r.message
    assert abs(r.e_input - r.e_viscous - r.e_friction) <= 1e-10 * r.e_input


@pytest.mark.parametrize("n_min", [16, 256])
@pytest.mark.parametrize("omega", [0.5, 0.98, 3.0])
def test_linear_stuck_system_closed_form(omega, n_min):
    """Never slips (mu_n0 huge): m x'' + c x' + (k + kd) x = f0 cos(omega t), so x = X cos(omega t
    - phase) and e_viscous = e_input = pi c omega X^2, the first harmonic X at that phase. One
    stretch wraps the period (no transition): the trapezoid alone, spectrally accurate."""
    m, c, k, f0, kd = 1.0, 0.01, 0.9, 1.0, 0.1
    model = tfd.OneDof(m=m, c=c, k=k, f0=f0, kd=kd, mu_n0=1e6, mu_gamma=0.0)
    H = f0 / complex(k + kd - m * omega**2, c * omega)
    X, phase = abs(H), -np.angle(H)
    z0 = [X * math.cos(phase), omega * X * math.sin(phase), 0.0]
    got, start, end, ks = one_period(model, omega, z0, [0], n_min)
    exact = math.pi * c * omega * X**2
    assert got["e_viscous"] == pytest.approx(exact, rel=1e-12)
    assert got["e_input"] == pytest.approx(exact, rel=1e-12)
    assert got["e_frictions"][0] == 0.0
    assert got["amp_h1"] == pytest.approx(X, rel=1e-12)
    assert got["phase"] == pytest.approx(phase, abs=1e-12)


@pytest.mark.parametrize("n_min", [16, 256])
def test_linear_transient_closed_form(n_min):
    """The open joint (mu_n0 < 0) from rest: a transient, so nothing cancels between the two
    ends of the period, against the closed form of int c x'^2 and int f0 cos(omega t) x' for
    x = the free decay plus the forced response."""
    m, c, k, f0, omega = 1.0, 0.3, 2.0, 1.0, 0.7
    model = tfd.OneDof(m=m, c=c, k=k, f0=f0, kd=0.1, mu_n0=-1.0, mu_gamma=0.0)
    got, start, end, ks = one_period(model, omega, [0.0, 0.0, 0.0], [3], n_min)
    # x(t) = Re(H e^{i omega t}) + Re(a e^{lam t}), x(0) = x'(0) = 0
    H = f0 / complex(k - m * omega**2, c * omega)
    lam = complex(-c / (2 * m), math.sqrt(k / m - (c / (2 * m)) ** 2))
    # solve Re(H) + 2 Re(a) = 0 and Re(i omega H) + 2 Re(lam a) = 0 for a (complex)
    A = np.array([[2.0, 0.0], [2 * lam.real, -2 * lam.imag]])
    ar, ai = np.linalg.solve(A, [-H.real, -(1j * omega * H).real])
    a = complex(ar, ai)
    T = 2 * math.pi / omega
    t = np.linspace(0.0, T, 200001)
    v = (1j * omega * H * np.exp(1j * omega * t)).real + 2 * (lam * a * np.exp(lam * t)).real
    w = np.full(t.size, 2.0)  # Simpson weights on a fine grid: a check of the algebra
    w[0] = w[-1] = 1.0
    w[1:-1:2] = 4.0
    simpson = lambda f: float(np.dot(w, f)) * (t[1] - t[0]) / 3.0  # noqa: E731
    assert abs(2 * (lam * a).real + (1j * omega * H).real) < 1e-14
    assert got["e_viscous"] == pytest.approx(simpson(c * v * v), rel=1e-11)
    assert got["e_input"] == pytest.approx(simpson(f0 * np.cos(omega * t) * v), rel=1e-11)


def test_energy_check_catches_a_wrong_integral():
    """The integrity check: e_input - e_viscous - e_friction equals the change of the stored
    energy over any period, converged or not (here a transient from rest), to rounding; a
    viscous work off by 1e-7 is flagged."""
    model = one_dof(mu_n0=0.5, mu_gamma=0.1)
    pk = packed(model).ti
    got, start, end, ks = one_period(model, 0.98, [0.0, 0.0, 0.0], [0])
    acc = np.zeros(stepper.acc_layout(1, 1)[5])
    efric = stepper.acc_layout(1, 1)[2]
    acc[stepper.A_EIN], acc[stepper.A_EVISC] = got["e_input"], got["e_viscous"]
    acc[efric] = got["e_frictions"][0]
    stored = shooting.stored_energy(end, ks) - shooting.stored_energy(start, ks)
    balance = got["e_input"] - got["e_viscous"] - got["e_frictions"][0]
    assert abs(balance - stored) <= 1e-12 * got["e_input"]
    assert abs(balance) > 1e-2 * got["e_input"]  # far from periodic: a transient
    scale = 1e-300  # measured against the energies alone
    # from rest the stored energy grows: no steady state, whatever the integrals
    assert shooting.energy_check(acc, pk.ks, scale, start, end) == shooting.ENERGY_MISMATCH
    # the same period with the start taken as its end's image: balance = stored change = 0
    acc[stepper.A_EIN] = got["e_viscous"] + got["e_frictions"][0]
    assert shooting.energy_check(acc, pk.ks, scale, end, end) == shooting.OK
    acc[stepper.A_EVISC] *= 1.0 + 1e-7
    assert shooting.energy_check(acc, pk.ks, scale, end, end) == shooting.ENERGY_MISMATCH
