"""The exact Jacobian of the period map (_kernels/tangent.py): against central differences of
the map itself, on orbits that stick, slip and switch inside the period, and the Floquet
multiplier of a stuck (linear) orbit against its closed form."""

import math

import numpy as np
import pytest

import tfd_fast as tfd
from tfd_fast._kernels import shooting
from tfd_fast._kernels.stepper import steps_per_period
from tfd_fast.solvers.packing import packed
from tfd_fast.solvers.ti import _state_names
from tfd_fast.system.examples import cantilever_blade

FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_gamma=0.1)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_gamma=0.01)
# central differences of the map at this step (relative to the state's size) are good to
# about 1e-9: the map's rounding is ~1e-15, and the curvature term eps^2 is below it
EPS = 1e-4


def map_and_jacobian(model, omega, result, eps=EPS):
    """(J exact, J by central differences) of the period map at a converged state (every
    contact law: the states by each contact's names, solvers.ti._state_names)."""
    pk = packed(model).ti
    n_steps = steps_per_period(pk.rate, omega, 256)
    nd = 2 * pk.n + pk.k
    z = np.zeros(nd + 3)
    z[:nd] = result.state
    names = _state_names(pk.ks.cp)
    modes = np.array([names[j].index(s) for j, s in enumerate(result.joint_states)], np.int64)

    def image(zz, J):
        zz, mm = zz.copy(), modes.copy()
        shooting.period_map(pk.ks, pk.resp, omega, n_steps, pk.slots, zz, mm, J)
        return zz[:nd]

    J = np.zeros((nd, nd))
    image(z, J)
    size = max(np.abs(result.state).max(), 1e-3)
    J_fd = np.zeros((nd, nd))
    for j in range(nd):
        h = eps * size
        zp, zm = z.copy(), z.copy()
        zp[j] += h
        zm[j] -= h
        J_fd[:, j] = (image(zp, np.zeros((0, 0))) - image(zm, np.zeros((0, 0)))) / (2 * h)
    return J, J_fd


def dense_structure(n=12):
    """A chain of n unit masses turned by a random rotation: every entry of K and C nonzero (a
    reduced FE model's), two contacts; 2n + 2 >= BLAS_FROM states, so that the tangent's products
    (tangent.dense_rows, dense.product_into) go to BLAS."""
    K = 2.0 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    K[-1, -1] = 1.0
    Q, _ = np.linalg.qr(np.random.default_rng(7).standard_normal((n, n)))
    K = Q.T @ K @ Q
    K = 0.5 * (K + K.T)
    force = Q.T @ np.eye(n)[-1]
    contacts = [tfd.Contact(0.3, 0.02, 0.1, dof=n - 1), tfd.Contact(0.2, 0.03, 0.0, dof=n // 2)]
    return tfd.Structure(np.eye(n), K, C=0.02 * K + 0.01 * np.eye(n), force=force, contacts=contacts)


def test_the_dense_structure_takes_the_blas_products():
    from tfd_fast._kernels.dense import BLAS_FROM
    from tfd_fast._kernels.tangent import dense_rows

    pk = packed(dense_structure()).ti
    n, nd = pk.n, 2 * pk.n + pk.k
    Av = np.zeros((n, nd + 3))  # the v' rows: -M^-1 K, -M^-1 C (the contacts' columns aside)
    Av[:, :n], Av[:, n : 2 * n] = -pk.ks.MinvK, -pk.ks.MinvC
    assert nd >= BLAS_FROM and dense_rows(Av, nd)
    # a chain's tridiagonal rows keep the hand loop, which skips their zeros
    Av[:, :n] = np.eye(n) + np.eye(n, k=1) + np.eye(n, k=-1)
    Av[:, n : 2 * n] = 0.0
    assert not dense_rows(Av, nd)


CASES = [
    ("one-DOF slipping", tfd.OneDof(**FIG4, mu_n0=1.0), 0.96),
    ("one-DOF strong coupling", tfd.OneDof(**{**FIG4, "mu_gamma": 0.6}, mu_n0=0.1), 0.97),
    ("tunable", tfd.Tunable(**FIG11, mu_n0=1.0), 0.9),
    ("3-DOF blade, two contacts", cantilever_blade(dampers=("tip", "mid"), mu_n0=0.05), 1.0),
]


@pytest.mark.parametrize("name,model,omega", CASES, ids=[c[0] for c in CASES])
def test_exact_jacobian_matches_central_differences(name, model, omega):
    r = tfd.steady_state(model, omega)
    assert r.status == "ok"
    assert r.stick_fraction < 0.999, "the case must slip, or the saltations go untested"
    J, J_fd = map_and_jacobian(model, omega, r)
    assert np.abs(J - J_fd).max() <= 1e-7 * max(1.0, np.abs(J_fd).max())


@pytest.mark.parametrize("omega", [0.2, 0.3])
def test_the_dense_structures_jacobian_through_blas_matches_central_differences(omega):
    """The dense structure (its tangent's products through BLAS). Differences at 1e-6 of the
    state: at EPS (1e-4) its perturbed periods cross a near-graze (the differences, not the
    Jacobian, are off: 1e-6 to 5e-2 at EPS, 1e-9 at 1e-6, alike before the products went to
    BLAS)."""
    model = dense_structure()
    r = tfd.steady_state(model, omega)
    assert r.status == "ok" and r.stick_fraction < 0.999
    J, J_fd = map_and_jacobian(model, omega, r, eps=1e-6)
    assert np.abs(J - J_fd).max() <= 1e-7 * max(1.0, np.abs(J_fd).max())


def test_floquet_multiplier_of_a_stuck_orbit_is_exp_of_its_decay():
    """Stuck, the one-DOF system is linear with spring k + kd: both multipliers have modulus
    exp(-c T / 2m) (the held slip, a neutral direction, is left out)."""
    model = tfd.OneDof(**FIG4, mu_n0=50.0)
    omega = 0.9
    r = tfd.steady_state(model, omega)
    assert r.status == "ok" and r.always_stuck
    T = 2 * math.pi / omega
    assert r.floquet == pytest.approx(math.exp(-FIG4["c"] / (2 * FIG4["m"]) * T), rel=1e-9)


def test_floquet_multiplier_of_an_open_orbit_is_that_of_the_bare_system():
    model = tfd.Tunable(**FIG11, mu_n0=-0.2)  # the contact is open: tuner and blade decouple
    omega = 1.1
    r = tfd.steady_state(model, omega)
    assert r.status == "ok"
    T = 2 * math.pi / omega
    # the blade decays at c / 2m; the undamped tuner is neutral (a free oscillation) and the
    # slip follows u: the largest multiplier is the tuner's, 1
    assert r.floquet == pytest.approx(1.0, abs=1e-9)
    assert r.floquet >= math.exp(-FIG11["c"] / 2 * T)


@pytest.mark.parametrize("mu_n0,omega", [(0.5, 3.0), (0.1, 10.0)])
def test_from_rest_a_stiff_slipping_damper_finds_the_orbit_rest_leads_to(mu_n0, omega):
    """kd = 100 puts the stuck resonance at 10.04. Seeded with the stuck response there, Newton
    settled on a stuck orbit with a drifted offset (or an unstable one at omega 3); the seed now
    opens a contact the stuck response would pull past its limit, and the solver lands on the
    orbit that integration from rest (the event-driven reference) reaches."""
    from reference import reference_steady_state

    params = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=100.0, mu_n0=mu_n0, mu_gamma=0.1)
    r = tfd.steady_state(tfd.OneDof(**params), omega)
    ref = reference_steady_state(params, omega)
    assert r.status == "ok"
    assert r.amp == pytest.approx(ref["amp"], rel=1e-6)


def test_a_sweep_keeps_no_powers_of_the_omega_before():
    """Along a sweep the points share one tangent workspace, whose powers table keeps each
    combination's Phi^(2^i) for one step h (stretch_tangent): it is emptied at every omega, as
    the step matrices are. A power kept from the omega before would give a wrong Jacobian there:
    a wrong Floquet multiplier (and a slower Newton). Each point of the sweep (a 6-sector disk:
    30 states, through BLAS) has the multiplier and the orbit of its own solve from rest."""
    disk = tfd.examples.bladed_disk(6, engine_order=1)
    omegas = [0.96, 0.98, 1.0, 1.02]
    swept = tfd.sweep(disk, omegas, tol=1e-10)
    for r in swept:
        alone = tfd.steady_state(disk, r.omega, tol=1e-10)
        assert r.status == alone.status == "ok"
        assert r.floquet == pytest.approx(alone.floquet, rel=1e-6)
        np.testing.assert_allclose(r.amps, alone.amps, rtol=1e-8)


def test_kept_stretch_powers_are_the_powers_of_the_step_matrix():
    """From BLAS_FROM states a stretch's P^m is kept per (combination, m) and a stretch met
    again takes one product: J <- P^m J against numpy's matrix power, made and then kept, for
    several m of one combination and for another combination."""
    from tfd_fast._kernels.tangent import stretch_tangent, tangent_workspace

    nd = 30
    rng = np.random.default_rng(3)
    tg = tangent_workspace(nd, nd + 3, True, 4, 1024)
    assert tg[10].shape[0] > 0
    for code in (5, 9):
        # a step matrix's dynamic block: a contraction (its powers stay of order one)
        Q = np.linalg.qr(rng.standard_normal((nd, nd)))[0]
        P = rng.standard_normal((nd, nd + 3))
        P[:, :nd] = 0.995 * Q
        Pd = P[:, :nd]
        for m in (2, 7, 300, 7):
            J0 = rng.standard_normal((nd, nd))
            tg[0][:] = J0
            stretch_tangent(P, m, tg, code)
            expected = np.linalg.matrix_power(Pd, m) @ J0
            assert np.abs(tg[0] - expected).max() <= 1e-11 * np.abs(expected).max()
    assert set(tg[12][tg[11] >= 0]) == {2, 7, 300}
