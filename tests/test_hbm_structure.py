"""Harmonic balance of general structures (DESIGN 7): a multi-DOF chain with several contacts
and a phased force against closed forms (never slipping, always open) and against an
independent sampled-AFT balance; the condensed solve against the dense one; a DOF without a
spring to ground; the paper's models through to_structure()."""

import numpy as np
import pytest
from conftest import one_dof, tunable
from hbm_reference import sampled_balance
from scipy.optimize import fsolve

import tfd_fast as tfd

# a chain ground - 0 - 1 - 2 - 3 (springs k_i), Rayleigh damping, a force with a phase per DOF
MASSES = (1.0, 0.8, 1.2, 0.5)
SPRINGS = (1.0, 0.7, 0.9, 0.4)
FORCE = np.array([1.0, 0.5 * np.exp(-0.7j), 0.0, 0.3 * np.exp(2.0j)])


def chain_matrices(masses=MASSES, springs=SPRINGS):
    n = len(masses)
    K = np.zeros((n, n))
    for i, k in enumerate(springs):
        K[i, i] += k
        if i > 0:
            K[i - 1, i - 1] += k
            K[i - 1, i] -= k
            K[i, i - 1] -= k
    M = np.diag(masses)
    return M, K, 0.02 * K + 0.01 * M


def chain(mu_n0=(0.3, 0.2, 0.15), mu_gamma=(0.0, 0.0, 0.2)):
    """Three contacts: DOF 0 to ground, between DOFs 1 and 2, and a weighted one on 3 and 1."""
    M, K, C = chain_matrices()
    w = np.array([0.0, -0.5, 0.0, 1.0])
    contacts = [
        tfd.Contact(0.3, mu_n0[0], mu_gamma[0], dof=0, name="root"),
        tfd.Contact(0.2, mu_n0[1], mu_gamma[1], dofs=(1, 2), name="mid"),
        tfd.Contact(0.25, mu_n0[2], mu_gamma[2], w=w, name="tip"),
    ]
    return tfd.Structure(M, K, C=C, force=FORCE, contacts=contacts, response=3)


def linear_response(structure, omega, springs):
    """Complex amplitudes of the linear structure with contact j replaced by springs[j]."""
    sa = structure.arrays()
    Z = sa.K - omega**2 * sa.M + 1j * omega * sa.C
    for w, kd in zip(sa.W, springs):
        Z = Z + kd * np.outer(w, w)
    return np.linalg.solve(Z, structure.force)


def check_linear(r, z, H):
    assert r.status == "ok", r.message
    assert np.allclose(r.amps, np.abs(z), rtol=1e-10, atol=0)
    assert np.allclose(r.offsets, 0.0, atol=1e-12 * np.max(np.abs(z)))
    Q = r.state[:-3].reshape(4, 2 * H + 1)
    assert np.allclose(Q[:, 1] - 1j * Q[:, 2], z, rtol=0, atol=1e-10 * np.max(np.abs(z)))
    assert np.max(np.abs(Q[:, 3:]), initial=0.0) <= 1e-12 * np.max(np.abs(z))
    assert r.amp == r.amps[3] and r.amp_h1 == pytest.approx(abs(z[3]), rel=1e-10)


@pytest.mark.parametrize("condense", [False, True])
@pytest.mark.parametrize("H", [1, 3])
@pytest.mark.parametrize("omega", [0.35, 0.8, 1.6])
def test_never_slipping_contacts_give_the_linear_response_with_the_joint_springs(omega, H, condense):
    s = chain(mu_n0=(1e4, 1e4, 1e4))
    r = tfd.hbm(s, omega, harmonics=H, condense=condense)
    check_linear(r, linear_response(s, omega, [c.kd for c in s.contacts]), H)
    assert r.always_stuck and "history" in r.message
    assert np.allclose(r.stick_fractions, 1.0, rtol=0, atol=1e-14)
    assert np.all(r.e_frictions == 0.0)
    assert r.e_input == pytest.approx(r.e_viscous, rel=1e-9)


@pytest.mark.parametrize("condense", [False, True])
@pytest.mark.parametrize("H", [1, 3])
@pytest.mark.parametrize("omega", [0.35, 0.8, 1.6])
def test_always_open_contacts_give_the_response_of_K_alone(omega, H, condense):
    s = chain(mu_n0=(-1.0, -1.0, -1.0), mu_gamma=(0.0, 0.0, 0.0))
    r = tfd.hbm(s, omega, harmonics=H, condense=condense)
    check_linear(r, linear_response(s, omega, [0.0, 0.0, 0.0]), H)
    assert not r.always_stuck and np.all(r.stick_fractions == 0.0) and r.e_friction == 0.0


SLIPPING = [(0.45, 1), (0.45, 5), (0.62, 3), (0.9, 5), (1.3, 3)]


@pytest.mark.parametrize("omega,H", SLIPPING)
def test_condensed_and_dense_newton_agree(omega, H):
    s = chain()
    dense = tfd.hbm(s, omega, harmonics=H, condense=False)
    cond = tfd.hbm(s, omega, harmonics=H, condense=True)
    assert dense.status == cond.status == "ok"
    assert not dense.always_stuck and np.any(dense.stick_fractions < 1.0)
    assert np.allclose(cond.state, dense.state, rtol=0, atol=1e-9 * np.max(np.abs(dense.state)))
    assert np.allclose(cond.e_frictions, dense.e_frictions, rtol=1e-9, atol=1e-14)


@pytest.mark.parametrize("omega,H", SLIPPING)
def test_energy_balance_with_every_contact(omega, H):
    r = tfd.hbm(chain(), omega, harmonics=H)
    assert r.status == "ok" and np.all(r.e_frictions >= 0.0)
    assert r.e_friction == pytest.approx(float(np.sum(r.e_frictions)), rel=1e-14)
    assert r.e_input == pytest.approx(r.e_viscous + r.e_friction, rel=1e-8)


def solve_sampled(s, omega, H, Q0):
    sa = s.arrays()

    def f(q):
        return sampled_balance(
            sa.M, sa.C, sa.K, s.force, sa.W, sa.contact_params, omega, H, q, samples=40_000
        )

    q, info, ier, msg = fsolve(f, Q0, full_output=True, xtol=1e-12)
    assert np.max(np.abs(f(q))) <= 1e-9 * np.max(np.abs(s.force)), msg
    return q


@pytest.mark.parametrize("omega,H", [(0.45, 3), (0.9, 3)])
def test_multi_contact_balance_matches_an_independent_sampled_aft(omega, H):
    """The multi-DOF, multi-contact balance (phased force, mu_gamma != 0 on one contact)
    solved by scipy on an AFT of its own (predictor-and-clip on 40,000 samples a period)."""
    s = chain()
    r = tfd.hbm(s, omega, harmonics=H)
    N = 4 * (2 * H + 1)
    q = solve_sampled(s, omega, H, r.state[:N] * 1.01)
    assert np.max(np.abs(q - r.state[:N])) <= 2e-5 * np.max(np.abs(q))


def free_damper(mu_n0, mu_gamma):
    """The chain with a fifth DOF, a damper mass on no spring, held only by its contact to
    DOF 3: K is singular (the static position of DOF 4 is set by the contact alone)."""
    M, K, C = chain_matrices(MASSES + (0.1,), SPRINGS + (0.0,))
    contacts = [tfd.Contact(0.3, 0.3, 0.0, dof=0), tfd.Contact(0.2, mu_n0, mu_gamma, dofs=(3, 4))]
    return tfd.Structure(M, K, C=C, force=np.append(FORCE, 0.0), contacts=contacts, response=3)


@pytest.mark.parametrize("condense", [False, True])
def test_a_dof_without_spring_to_ground_held_by_a_stuck_contact(condense):
    """K is singular at h = 0; the condensation adds the stuck joint springs to K there (and
    takes them out of the contact part): the damper sticks, its offset set by the slip s0."""
    s = free_damper(0.6, 0.3)
    assert np.linalg.matrix_rank(s.K) == 4
    r = tfd.hbm(s, 0.8, harmonics=3, condense=condense)
    assert r.status == "ok" and r.stick_fractions[1] == pytest.approx(1.0, abs=1e-14)
    assert r.stick_fractions[0] < 1.0
    q = solve_sampled(s, 0.8, 3, r.state[:35] * 1.01)
    assert np.max(np.abs(q - r.state[:35])) <= 2e-5 * np.max(np.abs(q))


@pytest.mark.parametrize("mu_gamma", [0.0, 0.3])
@pytest.mark.parametrize("condense", [False, True])
def test_a_free_damper_that_slips_has_a_neutral_offset(mu_gamma, condense):
    """A slipping free damper feels no restoring mean force with mu_gamma = 0 (its offset is
    free: ok, with the neutral direction named); with mu_gamma != 0 its mean force pushes it
    away until the contact opens (DESIGN 2: drift to separation), and it floats where the
    contact just separates at the extreme of u (the walk sees the grazing touch, shorter than
    a sample, so the solution sits on the separation point, held there one-sidedly: no
    neutral direction). The dense and condensed solves agree."""
    s = free_damper(0.3, mu_gamma)
    r = tfd.hbm(s, 0.8, harmonics=3, condense=condense)
    ref = tfd.hbm(s, 0.8, harmonics=3, condense=not condense)
    assert r.status == ref.status == "ok", r.message
    assert r.amps == pytest.approx(ref.amps, rel=1e-8)
    assert r.e_input == pytest.approx(r.e_viscous + r.e_friction, rel=1e-8)
    if mu_gamma:
        kd, mu_n0 = s.contacts[1].kd, s.contacts[1].mu_n0
        u_max = r.amps[3] + r.offsets[3] - r.offsets[4]  # the damper (DOF 4) does not move
        assert r.stick_fractions[1] == 0.0 and abs(r.e_frictions[1]) < 1e-12 * r.e_input
        assert r.amps[4] < 1e-12 * r.amps[3]
        assert u_max == pytest.approx(-mu_n0 / (mu_gamma * kd), rel=1e-4)
    else:
        assert "neutral direction" in r.message
        assert 0.0 < r.stick_fractions[1] < 1.0 and r.e_frictions[1] > 0.0


def test_tuner_without_spring():
    """kd1 = 0: the tunable model's tuner has no spring to ground; HBM still converges."""
    r = tfd.hbm(tunable(kd1=0.0, mu_n0=1.0), 0.9, harmonics=5)
    assert r.status == "ok", r.message
    assert r.e_input == pytest.approx(r.e_viscous + r.e_friction, rel=1e-8)


def test_paper_models_through_structures_match():
    """hbm of the paper's models and of their to_structure() give the same numbers."""
    for model, omega, H in ((one_dof(mu_n0=0.5, mu_gamma=0.6), 0.97, 3), (tunable(mu_n0=1.0), 0.9, 5)):
        a, b = tfd.hbm(model, omega, harmonics=H), tfd.hbm(model.to_structure(), omega, harmonics=H)
        assert a.status == b.status == "ok"
        assert np.array_equal(a.state, b.state) and a.amp == b.amp
        assert np.array_equal(a.amps, b.amps) and a.amps[0] == a.amp
        assert b.amp_tuner is None and a.e_frictions.shape == (1,)
        if model.ndof == 2:
            assert a.amp_tuner == a.amps[1]


def test_fields_per_dof_and_contact():
    s = chain()
    r = tfd.hbm(s, 0.9, harmonics=3)
    assert r.amps.shape == r.offsets.shape == (4,)
    assert r.e_frictions.shape == r.stick_fractions.shape == (3,)
    assert r.stick_fraction == pytest.approx(float(np.mean(r.stick_fractions)))
    assert r.amp == r.amps[s.response] and r.amp_tuner is None and r.offset_tuner is None
    hb = tfd.hbm_sweep(s, [0.88, 0.9, 0.92], harmonics=3)
    assert [x.status for x in hb] == ["ok"] * 3
    assert hb[1].amps == pytest.approx(r.amps, rel=1e-9)


def test_branch_of_a_structure_agrees_with_points():
    s = chain()
    branch = tfd.hbm_branch(s, 0.8, 1.0, harmonics=3)
    assert branch.complete
    for p in branch.points[1::7]:
        r = tfd.hbm(s, p.omega, harmonics=3, init=p)
        assert r.status == "ok" and r.amps == pytest.approx(p.amps, rel=1e-7)


def test_hbm_refuses_other_models():
    with pytest.raises(TypeError, match="Structure"):
        tfd.hbm(object(), 1.0, harmonics=1)
    with pytest.raises(ValueError, match="condense"):
        tfd.hbm(chain(), 1.0, harmonics=1, condense="yes")


@pytest.mark.parametrize(
    "case,omega", [("blade_tip", 1.0), ("blade_tip_mid", 1.05), ("blade_tuner", 1.0), ("disk_4", 1.0)]
)
def test_more_harmonics_converge_to_time_integration_on_structures(case, omega):
    """HBM with 15 harmonics against the time integration (struct-ti's exact stepper and
    shooting) on the example structures: every DOF's amplitude."""
    from tfd_fast.system.examples import bladed_disk, cantilever_blade

    s = {
        "blade_tip": lambda: cantilever_blade(),
        "blade_tip_mid": lambda: cantilever_blade(dampers=("tip", "mid")),
        "blade_tuner": lambda: cantilever_blade(tuner=True),
        "disk_4": lambda: bladed_disk(4, engine_order=1),
    }[case]()
    ti = tfd.steady_state(s, omega)
    assert ti.status == "ok" and not ti.always_stuck
    errs = [np.max(np.abs(tfd.hbm(s, omega, harmonics=H).amps - ti.amps) / ti.amps) for H in (1, 15)]
    assert errs[1] < 2e-5 and errs[1] < errs[0] / 10, errs


NOJIT = """
import json, sys
sys.path.insert(0, "tests")
import tfd_fast as tfd
from test_hbm_structure import chain
out = [list(tfd.hbm(chain(), 0.9, harmonics=2, condense=c).amps) for c in (False, True)]
print(json.dumps(out))
"""


def test_structure_kernels_run_without_jit():
    import json
    import os
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run(
        [sys.executable, "-c", NOJIT], env=env, cwd=root, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr
    dense, cond = json.loads(out.stdout.strip().splitlines()[-1])
    r = tfd.hbm(chain(), 0.9, harmonics=2)
    assert np.allclose(dense, r.amps, rtol=1e-9) and np.allclose(cond, r.amps, rtol=1e-9)


def test_the_coefficients_rebuild_the_orbit():
    """SteadyState.coefficients (n x (2H + 1), per DOF the mean, cos h, sin h) satisfy the
    independent sampled balance, and the orbit rebuilt from them has the reported amplitudes."""
    s, omega, H = chain(), 0.9, 3
    r = tfd.hbm(s, omega, harmonics=H)
    c = r.coefficients
    assert r.status == "ok" and c.shape == (s.ndof, 2 * H + 1)
    sa = s.arrays()
    R = sampled_balance(sa.M, sa.C, sa.K, s.force, sa.W, sa.contact_params, omega, H, c, samples=40_000)
    assert np.max(np.abs(R)) <= 1e-6 * np.max(np.abs(s.force))  # the sampled AFT's own error
    theta = np.linspace(0.0, 2 * np.pi, 200_001)
    h = np.arange(1, H + 1)
    q = c[:, :1] + c[:, 1::2] @ np.cos(np.outer(h, theta)) + c[:, 2::2] @ np.sin(np.outer(h, theta))
    np.testing.assert_allclose(0.5 * (q.max(axis=1) - q.min(axis=1)), r.amps, rtol=1e-9)
    assert tfd.steady_state(s, omega).coefficients is None
