"""Kernel unit tests of the general time integrator: the table of step matrices (computed when a
combination is first met, least recently used evicted), the per-contact transition location
(a graze inside a step, two contacts changing in one step)."""

import math

import numpy as np
import pytest
from reference import _Structure, reference_structure_steady_state
from scipy.linalg import expm

import tfd_fast as tfd
from tfd_fast._kernels import stepper
from tfd_fast.solvers.packing import packed


def three_contacts():
    M = np.diag([1.0, 0.8, 1.2])
    K = np.array([[2.0, -1.0, 0.0], [-1.0, 2.0, -1.0], [0.0, -1.0, 1.0]])
    contacts = [
        tfd.Contact(0.3, 0.5, 0.1, dof=0),
        tfd.Contact(0.2, 0.4, -0.2, dofs=(2, 1)),
        tfd.Contact(0.4, 0.3, 0.0, w=[0.5, 0.0, 1.0]),
    ]
    return tfd.Structure(M, K, C=0.02 * K, force=[1.0, 0.5j, -0.2], contacts=contacts)


def augmented_matrix(structure, modes, omega):
    """A of Z' = A Z for (q, v, s, ONE, COS, SIN), from the reference's own assembly."""
    a = structure.arrays()
    ref = _Structure(a.M, a.K, a.C, a.force_re + 1j * a.force_im, a.W, a.contact_params, omega, 1e-12)
    A, b0, bc, bs = ref.system(list(modes))
    N = A.shape[0]
    full = np.zeros((N + 3, N + 3))
    full[:N, :N] = A
    full[:N, N], full[:N, N + 1], full[:N, N + 2] = b0, bc, bs
    full[N + 1, N + 2] = -omega
    full[N + 2, N + 1] = omega
    return full


def test_step_matrices_are_exact_and_cached_least_recently_used():
    s = three_contacts()
    pk = packed(s).ti
    omega, n_steps = 1.3, 64
    h = 2 * math.pi / omega / n_steps
    cache = stepper.new_cache(pk.ks, 2, 0)
    codes, stamps, Phi, Av, WAv, LC, meta = cache[:7]

    def look(modes):
        return stepper.lookup(np.array(modes, np.int64), cache, pk.ks, omega, h)

    a = look([0, 0, 0])
    b = look([1, 3, 2])
    assert meta[1] == 2 and a != b
    assert look([0, 0, 0]) == a and meta[1] == 2  # a hit: nothing computed
    c = look([2, 1, 0])  # full: evicts [1, 3, 2], the LRU
    assert c == b and meta[1] == 3
    assert look([0, 0, 0]) == a and meta[1] == 3
    assert look([1, 3, 2]) == c and meta[1] == 4  # evicted, so computed again
    for modes in ([0, 0, 0], [1, 3, 2]):
        slot = look(modes)
        exact = expm(augmented_matrix(s, modes, omega) * h)
        np.testing.assert_allclose(Phi[slot], exact[: 2 * 3 + 3], rtol=0, atol=1e-13)
    assert meta[1] == 4


def test_cache_size_bounds_memory_for_many_contacts():
    assert stepper.cache_slots(2, 1) == 4  # every combination of one contact
    slots = stepper.cache_slots(48, 24)
    assert 2 <= slots < 4**24
    per_slot = 8 * (2 * 48 + 24 + 3) * (2 * 48 + 24 + 48 + 24)
    assert slots * per_slot <= stepper.CACHE_BYTES


def test_first_crossing_finds_a_graze_inside_the_step():
    d_buf = np.zeros(8)
    # g = -1e-3 + t - t^2: inside at both ends of [0, 1], outside in between
    a = np.array([-1e-3, 1.0, -1.0])
    tau = stepper.first_crossing(a, 3, 1.0, -1e-3, d_buf)
    assert tau == pytest.approx((1 - math.sqrt(1 - 4e-3)) / 2, rel=1e-12)
    # g = -0.3 + t - t^2 peaks at -0.05: no crossing
    assert stepper.first_crossing(np.array([-0.3, 1.0, -1.0]), 3, 1.0, -0.3, d_buf) == math.inf
    # an ordinary crossing: g = -0.5 + t
    assert stepper.first_crossing(np.array([-0.5, 1.0]), 2, 1.0, 0.5, d_buf) == pytest.approx(0.5, rel=1e-15)


def twin_dampers():
    """Two nearly equal blades on a weak coupling, each with a damper to ground whose limits
    differ by 1e-4: both contacts change state within a small part of one step."""
    M = np.eye(2)
    K = np.array([[0.9 + 0.01, -0.01], [-0.01, 0.9 + 0.01]])
    contacts = [tfd.Contact(0.1, 0.5, 0.0, dof=0), tfd.Contact(0.1, 0.5001, 0.0, dof=1)]
    return tfd.Structure(M, K, C=0.02 * np.eye(2), force=[1.0, 1.0], contacts=contacts)


def test_two_contacts_changing_in_one_step():
    s = twin_dampers()
    th = tfd.time_history(s, 0.98, 30, steps_per_period=16)
    changed = np.diff(th.joint_states.astype(int), axis=0) != 0
    assert np.any(changed.all(axis=1)), "no step in which both contacts changed state"
    coarse = tfd.steady_state(s, 0.98, steps_per_period=16)
    fine = tfd.steady_state(s, 0.98, steps_per_period=1024)
    assert coarse.status == fine.status == "ok"
    np.testing.assert_allclose(coarse.amps, fine.amps, rtol=1e-10)
    a = s.arrays()
    ref = reference_structure_steady_state(a.M, a.K, a.C, a.force_re + 0j, a.W, a.contact_params, 0.98)
    np.testing.assert_allclose(coarse.amps, ref["amps"], rtol=1e-6)
    np.testing.assert_allclose(coarse.stick_fractions, ref["stick_fractions"], atol=1e-6)
