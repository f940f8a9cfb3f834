"""The example structures: their matrices against closed forms and symmetry arguments."""

import math

import numpy as np
import pytest
import scipy.linalg

from tfd_fast.system.examples import blade_matrices, bladed_disk, cantilever_blade, mistuning_pattern
from tfd_fast.system.model import ParameterError


def frequencies(M, K):
    return np.sqrt(np.clip(scipy.linalg.eigh(K, M, eigvals_only=True), 0, None))


def test_blade_stiffness_is_the_inverse_cantilever_flexibility():
    # a unit tip load on a cantilever deflects its tip by L^3 / (3 EI) and the mid-span
    # node (x = 2L/3) by x^2 (3L - x) / (6 EI): the ratio is (4/9)(7/3)/6 / (1/3) = 14/27
    M, K = blade_matrices(mass=2.0, omega_1=1.5)
    deflection = np.linalg.solve(K, [0.0, 0.0, 1.0])
    assert deflection[1] / deflection[2] == pytest.approx(14 / 27, rel=1e-12)
    assert deflection[0] / deflection[2] == pytest.approx((1 / 9) * (3 - 1 / 3) / 2, rel=1e-12)
    np.testing.assert_allclose(np.diag(M), [2 / 3, 2 / 3, 1 / 3])
    assert frequencies(M, K)[0] == pytest.approx(1.5, rel=1e-12)


def test_tip_damper_blade():
    s = cantilever_blade()
    a = s.arrays()
    for name in ("M", "K", "C"):
        np.testing.assert_array_equal(getattr(a, name), getattr(a, name).T)
    assert s.dof_names == ("inner", "mid", "tip") and s.contact_names == ("tip",)
    np.testing.assert_array_equal(a.W, [[0, 0, 1]])
    np.testing.assert_array_equal(a.force_re, [0, 0, 1])
    assert s.dof_names[s.response] == "tip"
    # the first mode's damping ratio: phi C phi / (2 omega phi M phi)
    w2, V = scipy.linalg.eigh(a.K, a.M)
    phi = V[:, 0]
    assert phi @ a.C @ phi / (2 * math.sqrt(w2[0]) * phi @ a.M @ phi) == pytest.approx(0.02)
    two = cantilever_blade(dampers=("tip", "mid"))
    assert two.contact_names == ("tip", "mid")
    np.testing.assert_array_equal(two.arrays().W, [[0, 0, 1], [0, 1, 0]])


def test_tuned_blade_sticks_at_the_first_bending_frequency():
    s = cantilever_blade(tuner=True, kd=0.027, kd1=0.003)
    a = s.arrays()
    assert s.dof_names == ("inner", "mid", "tip", "tuner")
    np.testing.assert_array_equal(a.W, [[0, 0, 1, -1]])
    bare = frequencies(a.M[:3, :3], a.K[:3, :3])[0]
    assert bare == pytest.approx(1.0, rel=1e-12)
    md, kd1, kd = a.M[3, 3], a.K[3, 3], a.contact_params[0, 0]
    assert math.sqrt((kd1 + kd) / md) == pytest.approx(bare, rel=1e-12)  # paper Eq. 4
    assert a.C[3].tolist() == [0.0] * 4 and a.force_re[3] == 0.0
    # stuck, the tuner is an absorber at omega_1: the blade's tip barely moves there
    Ks = a.K + kd * np.outer(a.W[0], a.W[0])
    x = np.linalg.solve(Ks - bare**2 * a.M, a.force_re)
    x_bare = np.linalg.solve(a.K[:3, :3] - 0.99**2 * a.M[:3, :3], a.force_re[:3])
    assert abs(x[2]) < 1e-2 * abs(x_bare[2])


def test_tuner_with_given_mass_and_bad_dampers():
    assert cantilever_blade(tuner=True, md=0.05).M[3, 3] == 0.05
    with pytest.raises(ParameterError) as e:
        cantilever_blade(dampers=("root",))
    assert e.value.name == "dampers"


def mode_multiplicities(freqs, rtol=1e-9):
    groups = []
    for f in np.sort(freqs):
        if groups and abs(f - groups[-1][0]) <= rtol * max(f, 1.0):
            groups[-1].append(f)
        else:
            groups.append([f])
    return [len(g) for g in groups]


@pytest.mark.parametrize("n", [4, 7, 24])
def test_tuned_disk_modes_come_in_nodal_diameter_pairs(n):
    s = bladed_disk(n)
    a = s.arrays()
    for name in ("M", "K", "C"):
        np.testing.assert_array_equal(getattr(a, name), getattr(a, name).T)
    counts = mode_multiplicities(frequencies(a.M, a.K))
    singles = 2 * (1 + (n % 2 == 0))  # nodal diameters 0 and (n even) n/2, two families
    assert counts.count(1) == singles and counts.count(2) == (2 * n - singles) // 2
    # the closed form per nodal diameter h: the sector's 2 x 2 problem with the disk spring
    # k_g + 2 k_c (1 - cos(2 pi h / n))
    expected = []
    for h in range(n):
        kdisk = 5.0 + 2 * 10.0 * (1 - math.cos(2 * math.pi * h / n))
        expected += list(frequencies(np.diag([2.0, 1.0]), np.array([[kdisk + 1, -1], [-1, 1]])))
    np.testing.assert_allclose(np.sort(frequencies(a.M, a.K)), np.sort(expected), rtol=1e-10)


def test_engine_order_force_is_a_travelling_wave_on_the_blades():
    n, eo = 24, 3
    s = bladed_disk(n, engine_order=eo, f0=2.0)
    f = s.force
    np.testing.assert_array_equal(f[0::2], 0)
    np.testing.assert_allclose(np.abs(f[1::2]), 2.0)
    np.testing.assert_allclose(f[3] / f[1], np.exp(-2j * np.pi * eo / n))
    # the tuned disk's linear response to it is the same wave: blade i+1 lags blade i
    a = s.arrays()
    q = np.linalg.solve(a.K - 0.9**2 * a.M + 0.9j * a.C, f)
    np.testing.assert_allclose(q[3::2], q[1:-2:2] * np.exp(-2j * np.pi * eo / n), rtol=1e-10)


def test_disk_contacts():
    s = bladed_disk(4)
    W = s.arrays().W
    assert s.contact_names == ("upd0", "upd1", "upd2", "upd3")
    np.testing.assert_array_equal(W[3], [0, -1, 0, 0, 0, 0, 0, 1])  # blade3 - blade0
    W = bladed_disk(4, damper="disk").arrays().W
    np.testing.assert_array_equal(W[1], [0, 0, -1, 1, 0, 0, 0, 0])  # blade1 - disk1
    assert bladed_disk(4).ndof == 8 and bladed_disk(24).arrays().W.shape == (24, 48)


def test_mistuning_is_seeded_and_scales_the_blade_stiffness():
    p = mistuning_pattern(24, seed=5)
    assert p.mean() == pytest.approx(0, abs=1e-12) and p.std() == pytest.approx(1)
    np.testing.assert_array_equal(p, mistuning_pattern(24, seed=5))
    assert not np.allclose(p, mistuning_pattern(24, seed=6))
    s = bladed_disk(24, mistuning=0.05, seed=5)
    K = s.arrays().K
    kb = -np.array([K[2 * i, 2 * i + 1] for i in range(24)])
    np.testing.assert_allclose(kb, 1.0 + 0.05 * p, rtol=1e-12)
    np.testing.assert_array_equal(s.arrays().C, bladed_disk(24).arrays().C)
    # mistuning splits the nodal-diameter pairs
    assert mode_multiplicities(frequencies(s.M, s.K)).count(2) == 0
    with pytest.raises(ParameterError) as e:
        bladed_disk(4, mistuning=[0.1, 0.2])
    assert e.value.name == "mistuning"
    with pytest.raises(ParameterError):
        bladed_disk(2)
