"""The seed from rest (seed.rest_seed): the describing function of a Jenkins joint with a
normal load that varies with its displacement (mu_gamma), and the state on its loop at phase 0,
against the exact alternating frequency-time walk of the harmonic balance (_kernels/aft.py: the
joint law followed along the motion, a separate implementation); and how close the seed starts
Newton to the orbit."""

import math

import numpy as np
import pytest
from conftest import one_dof

import tfd_fast as tfd
from tfd_fast._kernels import aft, seed, shooting
from tfd_fast._kernels.joint import STICK
from tfd_fast.schema import jenkins_row
from tfd_fast.solvers.packing import packed


def loops(count, seed):
    """(kd, mu_n0, mu_gamma, a, u0) of loops that slip: closed at both ends, opening at one,
    open at rest and closing at one (mu_n0 < 0), mu_gamma of either sign, about a mean
    displacement."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        kd, mu_n0 = rng.uniform(0.05, 2.0), rng.uniform(-1.0, 2.0)
        mu_gamma = rng.uniform(-0.6, 0.6)
        u0 = rng.uniform(-0.5, 0.5) * abs(mu_n0) / kd
        limit = mu_n0 + mu_gamma * kd * u0
        if limit > 0.0:
            a = rng.uniform(1.05, 12.0) * limit / kd  # kd a > limit: it slips
        else:  # closes where the limit's growth over the motion outweighs it
            a = rng.uniform(1.05, 12.0) * -limit / (abs(mu_gamma) * kd)
        yield kd, mu_n0, mu_gamma, a, u0


def aft_walk(kd, mu_n0, mu_gamma, U):
    """(coefficients of the force's mean, cos, sin; pieces; their count) of the walk along
    u = U[0] + U[1] cos(theta) + U[2] sin(theta)."""
    coef, jac = np.zeros(3), np.zeros((3, 3))
    pieces, table = aft.workspace(1)
    cp = jenkins_row(kd, mu_n0, mu_gamma)
    aft.contact_force(cp, U, 1, 0.0, coef, jac, pieces, table)
    return coef, pieces, aft.walk(cp, U, 1, 0.0, pieces)


def test_describing_function_is_the_walks_first_harmonic_and_mean():
    checked = 0
    for kd, mu_n0, mu_gamma, a, u0 in loops(400, 1):
        coef, _, _ = aft_walk(kd, mu_n0, mu_gamma, np.array([u0, a, 0.0]))
        k_re, k_im, k_mean, f_mean = seed.jenkins_df(
            jenkins_row(kd, mu_n0, mu_gamma), a, u0, np.zeros((4, 5))
        )
        # u = u0 + a cos: the force's cos coefficient is k_re a, its sin coefficient -k_im a
        assert k_re * a == pytest.approx(coef[1], abs=1e-12 * kd * a)
        assert -k_im * a == pytest.approx(coef[2], abs=1e-12 * kd * a)
        assert k_mean * u0 + f_mean == pytest.approx(coef[0], abs=1e-12 * kd * a)
        checked += 1
    assert checked > 300


def test_describing_function_without_mu_gamma_is_the_jenkins_closed_form():
    kd, mu_n0, a = 0.1, 1.0, 20.0
    beta = math.acos(1.0 - 2.0 * mu_n0 / (kd * a))
    k_re, k_im, _, f_mean = seed.jenkins_df(jenkins_row(kd, mu_n0, 0.0), a, 0.0, np.zeros((4, 5)))
    assert k_re == pytest.approx(kd * (beta - math.sin(2.0 * beta) / 2.0) / math.pi, rel=1e-13)
    assert k_im == pytest.approx(4.0 * mu_n0 * (1.0 - mu_n0 / (kd * a)) / (math.pi * a), rel=1e-13)
    assert f_mean == pytest.approx(0.0, abs=1e-15)


def test_loop_state_at_phase_0_is_the_walks():
    rng = np.random.default_rng(2)
    states = set()
    for kd, mu_n0, mu_gamma, a, u0 in loops(300, 3):
        phi = rng.uniform(0.0, 2.0 * math.pi)
        u_re, u_im = a * math.cos(phi), a * math.sin(phi)
        # u(t) = u0 + Re((u_re + i u_im) e^{i omega t}) = u0 + u_re cos - u_im sin
        _, pieces, count = aft_walk(kd, mu_n0, mu_gamma, np.array([u0, u_re, -u_im]))
        # the walk's pieces cover the second of two periods from u's largest sample: phase 0
        # is the first multiple of 2 pi in it
        zero = 2.0 * math.pi * math.ceil(pieces[0, 0] / (2.0 * math.pi))
        row = next(p for p in pieces[:count] if p[0] <= zero < p[1])
        mode, s = seed.loop_state(u_re, u_im, u0, jenkins_row(kd, mu_n0, mu_gamma), np.zeros((4, 5)))
        if min(abs(zero - row[0]), abs(row[1] - zero)) < 1e-9:
            continue  # at a transition: either side is right
        assert mode == int(row[2])
        if mode == STICK:
            assert s == pytest.approx(row[3], abs=1e-12 * a)
        states.add(mode)
    assert len(states) == 4  # stick, both slips and open all met


@pytest.mark.parametrize("mu_n0", [0.1, 0.5, 1.0])
@pytest.mark.parametrize("omega", [0.92, 0.96, 1.0, 1.04])
def test_the_seed_starts_newton_near_the_stick_slip_orbit(mu_n0, omega):
    """The Fig. 4 system (mu_gamma 0.1): the first period from the seed is within 5e-3 of the
    response amplitude (without mu_gamma and the mean in the describing function, 6e-3 to
    0.1 on these points)."""
    model = one_dof(mu_n0=mu_n0, mu_gamma=0.1)
    pk = packed(model).ti
    z = np.zeros(2 * pk.n + pk.k + 3)
    modes, _ = seed.rest_seed(pk.ks, omega, z)
    z1, modes1 = z.copy(), modes.copy()
    shooting.consistent(z, modes, pk.ks)
    shooting.consistent(z1, modes1, pk.ks)
    shooting.period_map(pk.ks, pk.resp, omega, 64, pk.slots, z1, modes1, np.zeros((0, 0)))
    amp = tfd.steady_state(model, omega).amp
    assert np.max(np.abs(z1[:3] - z[:3])) / amp < 5e-3


def test_a_sweep_takes_the_balance_only_on_the_previous_orbits_branch():
    """branch_seed: the balance at the next omega seeds a slipping point only where, at the
    previous omega, it is the previous orbit's first harmonic (within BRANCH_TOL)."""
    model = one_dof(mu_n0=0.5, mu_gamma=0.1)
    pk = packed(model).ti
    prev = tfd.steady_state(model, 0.96)
    assert prev.status == "ok" and not prev.always_stuck
    z = np.zeros(2 * pk.n + pk.k + 3)
    modes = np.zeros(pk.k, np.int64)
    took = seed.branch_seed(pk.ks, pk.resp, 0.96, prev.amp_h1, prev.phase, 0.97, z, modes)
    assert took
    # the balance at 0.97 is the seed from rest there
    z_rest = np.zeros_like(z)
    modes_rest, _ = seed.rest_seed(pk.ks, 0.97, z_rest)
    assert np.array_equal(z, z_rest) and np.array_equal(modes, modes_rest)
    # an orbit of another branch (twice the amplitude, or another phase): continuation instead
    for amp_h1, phase in ((2.0 * prev.amp_h1, prev.phase), (prev.amp_h1, prev.phase + 0.1)):
        assert not seed.branch_seed(pk.ks, pk.resp, 0.96, amp_h1, phase, 0.97, z, modes)
