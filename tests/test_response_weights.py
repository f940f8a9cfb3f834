"""A response that is a weighted sum of DOFs (NLvib's T_tip: response=T), issue 24: the model is
solved in coordinates where y = T . q replaces one DOF, so every solver's amp is that of y,
exactly. Checked against independent answers: the linear receptance's closed form, a finely
sampled y(t) of the same motion solved with a plain DOF response, and the invariants (energies,
the other DOFs' results) of that same motion."""

import dataclasses

import numpy as np
import pandas as pd
import pytest
import scipy.io

import tfd_fast as tfd
from tfd_fast.errors import ParameterError, ParameterTypeError, StudyError
from tfd_fast.run import runner
from tfd_fast.studies import study as st
from tfd_fast.system.examples import cantilever_blade

# weights over the blade's three DOFs (inner, mid, tip): not a selection, the tip's the largest
T = np.array([0.3, -0.2, 0.9])
SAMPLES = 200_001  # of a period, for the sampled extremes of y(t) (error ~ 1e-10 of amp)


def _weighted(structure, weights=T, contacts=None):
    return tfd.Structure(
        structure.M,
        structure.K,
        C=structure.C,
        force=structure.force,
        contacts=structure.contacts if contacts is None else contacts,
        dof_names=structure.dof_names,
        response=weights,
    )


def _trig(coefficients, theta):
    """Values at theta of the trigonometric polynomials (rows: a0, a1, b1, a2, b2, ...)."""
    H = (coefficients.shape[1] - 1) // 2
    v = np.outer(coefficients[:, 0], np.ones_like(theta))
    for h in range(1, H + 1):
        v += np.outer(coefficients[:, 2 * h - 1], np.cos(h * theta))
        v += np.outer(coefficients[:, 2 * h], np.sin(h * theta))
    return v


def test_the_response_coordinate_replaces_the_dof_of_the_largest_weight():
    blade = cantilever_blade()
    w = _weighted(blade)
    assert w.dof_names == ("inner", "mid", "response") and w.response == 2
    # the same motion: q = S p, so S^T M S etc.; the contact's w follows (w S)
    S = np.eye(3)
    S[2] = [-T[0] / T[2], -T[1] / T[2], 1 / T[2]]
    np.testing.assert_allclose(w.M, S.T @ blade.M @ S, rtol=1e-14, atol=0)
    np.testing.assert_allclose(w.contacts[0].w, blade.contacts[0].weights(3) @ S, rtol=1e-14)
    # a selection with weight 1 stays a plain index (no change of coordinates)
    plain = _weighted(blade, weights=[0.0, 1.0, 0.0])
    assert plain.response == 1 and plain.dof_names == blade.dof_names
    np.testing.assert_array_equal(plain.M, blade.M)


@pytest.mark.parametrize("omega", [0.7, 1.0, 1.4])
def test_linear_response_of_a_weighted_sum_is_the_receptances(omega):
    """No contact: |T . q^| with q^ = (K - omega^2 M + i omega C)^-1 force, in closed form."""
    blade = cantilever_blade()
    linear = _weighted(blade, contacts=())
    q = np.linalg.solve(blade.K - omega**2 * blade.M + 1j * omega * blade.C, blade.force)
    exact = abs(T @ q)
    for r in (tfd.steady_state(linear, omega), tfd.hbm(linear, omega, harmonics=3)):
        assert r.status == "ok"
        assert abs(r.amp - exact) <= 1e-12 * exact  # measured 1e-14


@pytest.mark.parametrize("omega", [0.9, 1.0, 1.1])
def test_hbm_amp_is_the_extreme_of_the_weighted_sum_of_the_same_motion(omega):
    """With friction: the weighted response's amp equals the half range of T . q(t), q(t) from
    the same structure solved with a plain response DOF (sampled finely); energies and the
    other DOFs' amplitudes are those of that motion."""
    blade = cantilever_blade()
    plain = tfd.hbm(blade, omega, harmonics=9)
    weighted = tfd.hbm(_weighted(blade), omega, harmonics=9)
    assert plain.status == weighted.status == "ok"
    y = T @ _trig(plain.coefficients, np.linspace(0.0, 2 * np.pi, SAMPLES))
    assert abs(weighted.amp - 0.5 * (y.max() - y.min())) <= 1e-9 * weighted.amp  # sampling: 4e-11
    assert weighted.amps[2] == weighted.amp
    np.testing.assert_allclose(weighted.amps[:2], plain.amps[:2], rtol=1e-11)  # measured 1e-13
    for name in ("e_input", "e_friction", "e_viscous"):
        assert abs(getattr(weighted, name) - getattr(plain, name)) <= 1e-11 * plain.e_input


@pytest.mark.parametrize("omega", [0.95, 1.0])
def test_time_integration_of_a_weighted_response(omega):
    """TI: the same motion as the plain model (energies, other DOFs) and its amp equals
    harmonic balance's of the weighted sum at 31 harmonics (5e-8 here)."""
    blade = cantilever_blade()
    plain = tfd.steady_state(blade, omega)
    weighted = tfd.steady_state(_weighted(blade), omega)
    assert plain.status == weighted.status == "ok"
    np.testing.assert_allclose(weighted.amps[:2], plain.amps[:2], rtol=1e-12)  # measured 4e-14
    assert abs(weighted.e_friction - plain.e_friction) <= 1e-12 * plain.e_input
    hb = tfd.hbm(_weighted(blade), omega, harmonics=31)
    assert abs(weighted.amp - hb.amp) <= 1e-6 * hb.amp  # measured 5e-8


def test_nonlinear_mode_of_a_weighted_response_is_at_that_amplitude():
    """The amplitude a mode is asked at is the first harmonic of y: without contacts the mode
    is the plain matrices' first linear mode phi (its frequency and shape from eigh), scaled
    so that |T . phi| is the amplitude asked; the other DOFs' amplitudes follow from that."""
    import scipy.linalg

    blade = cantilever_blade()
    lam, phi = scipy.linalg.eigh(blade.K, blade.M)
    shape = phi[:, 0] / abs(T @ phi[:, 0])  # y of amplitude 1
    nm = tfd.nonlinear_mode(_weighted(blade, contacts=()), [0.5, 2.0], harmonics=3)
    assert list(nm.status) == ["ok", "ok"]
    np.testing.assert_allclose(nm.omega, np.sqrt(lam[0]), rtol=1e-9)
    np.testing.assert_allclose(nm.amps_dof[:, 2], [0.5, 2.0], rtol=1e-9)
    np.testing.assert_allclose(nm.amps_dof[:, :2], np.outer([0.5, 2.0], np.abs(shape[:2])), rtol=1e-8)


def test_a_weighted_structure_stays_consistent_and_is_not_weighted_twice():
    blade = cantilever_blade()
    w = _weighted(blade)
    # a changed contact or force on the weighted model is that change on the plain one
    changed = w.with_contact("tip", mu_n0=0.8).with_force(1.5)
    reference = _weighted(cantilever_blade(mu_n0=0.8, f0=1.5))
    a, b = tfd.hbm(changed, 1.0, harmonics=5), tfd.hbm(reference, 1.0, harmonics=5)
    assert a.status == b.status == "ok" and abs(a.amp - b.amp) <= 1e-12 * b.amp
    with pytest.raises(ParameterError, match="coordinates of a weighted response already"):
        dataclasses.replace(w, response=T)
    with pytest.raises(ParameterError, match=r"largest response weight is 1e\+06.* divided by 1e\+06"):
        _weighted(blade, weights=[0.0, 0.0, 1e6])
    with pytest.raises(ParameterTypeError, match="real weights"):
        _weighted(blade, weights=[0.0, 0.0, 1.0 + 1j])
    with pytest.raises(ParameterError, match="finite and not all zero"):
        _weighted(blade, weights=[0.0, np.nan, 1.0])


def test_a_weighted_response_from_a_file_and_a_study(tmp_path):
    blade = cantilever_blade()
    data = dict(M=blade.M, K=blade.K, D=blade.C, Fex1=blade.force.real.reshape(-1, 1), T_tip=T.reshape(1, -1))
    scipy.io.savemat(tmp_path / "blade.mat", data)
    s = tfd.Structure.from_file(tmp_path / "blade.mat", blade.contacts, response=data["T_tip"])
    reference = tfd.hbm(_weighted(blade), 1.0, harmonics=5)
    assert tfd.hbm(s, 1.0, harmonics=5).amp == pytest.approx(reference.amp, rel=1e-12)
    study = f"""
study: weighted
model: structure
method: hbm
structure:
  file: blade.mat
  response: T_tip
contacts:
  - {{name: tip, dof: 2, kd: {blade.contacts[0].kd}, mu_n0: {blade.contacts[0].mu_n0}, mu_gamma: 0.0}}
params:
  omega: [1.0]
solver: {{harmonics: 5}}
"""
    (tmp_path / "w.yaml").write_text(study)
    assert blade.contacts[0].mu_gamma == 0.0 and list(blade.contacts[0].weights(3)) == [0, 0, 1]
    df = pd.read_parquet(runner.run(st.load(tmp_path / "w.yaml"), tmp_path / "out", jobs=1).table)
    assert df["amp"].iloc[0] == pytest.approx(reference.amp, rel=1e-12)
    assert df["amp_response"].iloc[0] == df["amp"].iloc[0]
    (tmp_path / "bad.yaml").write_text(study.replace("response: T_tip", "response: T_root"))
    with pytest.raises(StudyError, match="'T_root' is neither a DOF name .* nor a vector of length 3"):
        st.load(tmp_path / "bad.yaml")
