"""Microslip, the Iwan element (issue 28, item 3): Segalman's four-parameter density cut into
Jenkins sliders. Checked against the continuous model's closed forms (themselves checked by
quadrature), and, through the solvers, against the sliders' own exact dissipation by Masing's
rules: sum over the sliders that slip of 4 f_i (a - f_i / k_i) for a cycle of amplitude a."""

import numpy as np
import pytest
from scipy.integrate import quad

import tfd_fast as tfd
from tfd_fast.errors import ParameterError

# (chi, beta): the uniform density, Segalman's lap joint, a density rising with phi, and a
# delta at phi_max
ELEMENTS = [(0.0, 0.0), (-0.5, 0.0), (0.7, 0.0), (-0.5, 0.3)]


def masing(k, f, a):
    """The sliders' (stiffness k_i, slip force f_i, in parallel) dissipation in a cycle of
    amplitude a with one maximum and one minimum a period."""
    phi = f / k
    return float(np.sum(np.where(a > phi, 4.0 * f * (a - phi), 0.0)))


@pytest.mark.parametrize("chi, beta", ELEMENTS)
def test_the_sliders_hold_the_stiffness_and_the_macroslip_force(chi, beta):
    iw = tfd.Iwan(kt=3.0, fs=0.2, chi=chi, beta=beta, sliders=16, dof=0)
    k, f = iw.slider_table()
    assert len(k) == 16 + (beta > 0)
    assert abs(k.sum() - 3.0) <= 1e-14 * 3.0 and abs(f.sum() - 0.2) <= 1e-14 * 0.2
    phi = f / k  # where each slider breaks: ascending, the last at phi_max
    R, S, phi_max = iw.density()
    assert np.all(np.diff(phi) > 0) and phi[-1] <= phi_max * (1 + 1e-14)
    # bins of equal stiffness; beta is the delta's stiffness over the continuous part's
    np.testing.assert_allclose(k[:16], k[0], rtol=1e-13)
    continuous = quad(lambda p: R * p**chi, 0, phi_max, epsabs=0.0, epsrel=1e-12)[0]
    assert S == pytest.approx(beta * continuous, rel=1e-10, abs=0.0)
    if beta > 0:
        assert k[-1] == pytest.approx(S, rel=1e-14) and phi[-1] == pytest.approx(phi_max, rel=1e-14)


@pytest.mark.parametrize("chi, beta", ELEMENTS)
def test_closed_forms_against_quadrature_of_the_density(chi, beta):
    iw = tfd.Iwan(kt=3.0, fs=0.2, chi=chi, beta=beta, dof=0)
    R, S, phi_max = iw.density()
    tight = dict(epsabs=0.0, epsrel=1e-12, limit=200)

    def rho(p):
        return R * p**chi

    # the density's integrals are the parameters
    assert quad(rho, 0, phi_max, **tight)[0] + S == pytest.approx(3.0, rel=1e-10)
    assert quad(lambda p: p * rho(p), 0, phi_max, **tight)[0] + S * phi_max == pytest.approx(0.2, rel=1e-10)
    for a in (0.1 * phi_max, 0.5 * phi_max, phi_max):
        # first loading: the broken sliders hold phi rho, the others u rho
        force = quad(lambda p: min(p, a) * rho(p), 0, phi_max, points=[a], **tight)[0] + S * min(a, phi_max)
        assert iw.backbone(a) == pytest.approx(force, rel=1e-10)
        loss = quad(lambda p: 4.0 * p * (a - p) * rho(p), 0, a, **tight)[0]
        assert iw.dissipation(a) == pytest.approx(loss, rel=1e-9)
    assert iw.backbone(2 * phi_max) == 0.2 and iw.backbone(-2 * phi_max) == -0.2
    assert iw.backbone(-0.3 * phi_max) == -iw.backbone(0.3 * phi_max)
    with pytest.raises(ParameterError, match="below macroslip"):
        iw.dissipation(1.01 * phi_max)
    with pytest.raises(ParameterError, match="an amplitude is >= 0"):
        iw.dissipation(-0.1 * phi_max)


@pytest.mark.parametrize("chi, beta", ELEMENTS)
def test_the_sliders_dissipation_converges_to_the_continuous_elements(chi, beta):
    """More sliders, nearer the continuous model: the error falls at least as 1/N (the bins'
    slip forces sit a bin's width from the amplitude at most)."""
    errors = []
    for sliders in (25, 100, 400):
        iw = tfd.Iwan(kt=3.0, fs=0.2, chi=chi, beta=beta, sliders=sliders, dof=0)
        _, _, phi_max = iw.density()
        a = 0.6 * phi_max
        errors.append(abs(masing(*iw.slider_table(), a) / iw.dissipation(a) - 1))
    # measured: 1/N^2 for chi = 0 (2.2e-3, 1.4e-4, 8.7e-6), about 1/N for chi = -0.5 (4.8e-4, 1.3e-4, 6.7e-6)
    assert errors[2] < 1e-4 and errors[1] < errors[0] / 3 and errors[2] < errors[1] / 3, errors


def _oscillator(iwan, f0=0.05):
    """A one-DOF oscillator (m 1, k 1, c 0.02) held by the Iwan element to ground."""
    return tfd.Structure([[1.0]], [[1.0]], C=[[0.02]], force=[f0], contacts=[iwan])


@pytest.mark.parametrize("omega", [1.05, 1.2, 1.5])
def test_time_integration_dissipates_what_the_sliders_do(omega):
    iw = tfd.Iwan(kt=1.0, fs=0.1, chi=-0.5, beta=0.2, sliders=8, dof=0, name="root")
    model = _oscillator(iw)
    assert model.contact_names == tuple(f"root_{i}" for i in range(9))
    r = tfd.steady_state(model, omega)
    assert r.status == "ok"
    expected = masing(*iw.slider_table(), r.amp)
    assert 0 < expected  # some sliders slip: microslip, not all stuck
    assert abs(r.e_friction - expected) <= 1e-12 * r.e_input  # measured <= 2e-14
    assert abs(r.e_input - r.e_viscous - r.e_friction) <= 1e-11 * r.e_input  # 1.2e-13


@pytest.mark.parametrize("omega", [1.05, 1.2])
def test_harmonic_balance_of_the_element(omega):
    """The exact AFT dissipates, for its truncated motion, what the sliders do; at 25
    harmonics its amplitude is time integration's."""
    iw = tfd.Iwan(kt=1.0, fs=0.1, chi=-0.5, beta=0.2, sliders=8, dof=0)
    model = _oscillator(iw)
    hb = tfd.hbm(model, omega, harmonics=25)
    ti = tfd.steady_state(model, omega)
    assert hb.status == "ok"
    assert abs(hb.e_friction - masing(*iw.slider_table(), hb.amp)) <= 1e-12 * hb.e_input  # 6e-15
    assert abs(hb.amp - ti.amp) <= 2e-6 * ti.amp  # 1.5e-7


def test_one_slider_is_the_jenkins_contact():
    one = _oscillator(tfd.Iwan(kt=1.0, fs=0.1, chi=0.4, sliders=1, dof=0))
    jenkins = _oscillator(tfd.Contact(kd=1.0, mu_n0=0.1, dof=0))
    np.testing.assert_array_equal(one.arrays().contact_params, jenkins.arrays().contact_params)
    assert tfd.steady_state(one, 1.1).amp == tfd.steady_state(jenkins, 1.1).amp


def test_bad_elements_are_refused():
    with pytest.raises(ParameterError, match="chi must be > -1"):
        tfd.Iwan(kt=1.0, fs=0.1, chi=-1.0, dof=0)
    with pytest.raises(ParameterError, match="kt and fs must be > 0"):
        tfd.Iwan(kt=1.0, fs=0.0, dof=0)
    with pytest.raises(ParameterError, match="sliders must be an integer >= 1"):
        tfd.Iwan(kt=1.0, fs=0.1, sliders=0, dof=0)
    with pytest.raises(ParameterError, match="exactly one of w, dof, dofs"):
        tfd.Iwan(kt=1.0, fs=0.1)


STUDY = """
study: microslip
model: structure
method: [ti, hbm]
structure:
  M: [[1.0]]
  K: [[1.0]]
  C: [[0.02]]
  force: [0.05]
contacts:
  - {name: root, law: iwan, dof: 0, kt: 1.0, chi: -0.5, beta: 0.2, sliders: 8}
params:
  omega: [1.05, 1.2]
  root.fs: [0.05, 0.1]
solver: {harmonics: 25}
"""


def test_a_study_with_an_iwan_contact(tmp_path):
    """law: iwan in a study: its fields as axes and columns, its sliders' columns, its friction
    work summed; the same points as the API's."""
    import pandas as pd

    from tfd_fast.run import runner
    from tfd_fast.studies import study as st

    (tmp_path / "s.yaml").write_text(STUDY)
    df = pd.read_parquet(runner.run(st.load(tmp_path / "s.yaml"), tmp_path / "out", jobs=1).table)
    assert len(df) == 8 and set(df["status"]) == {"ok"}
    assert set(df["fs_root"]) == {0.05, 0.1} and set(df["sliders_root"]) == {8.0}
    sliders = [f"e_friction_root_{i}" for i in range(9)]
    np.testing.assert_allclose(df["e_friction_root"], df[sliders].sum(axis=1), rtol=1e-14)
    np.testing.assert_allclose(df["e_friction_root"], df["e_friction"], rtol=1e-12)
    row = df[(df.method == "ti") & (df.omega == 1.2) & (df.fs_root == 0.1)].iloc[0]
    iw = tfd.Iwan(kt=1.0, fs=0.1, chi=-0.5, beta=0.2, sliders=8, dof=0, name="root")
    assert row["amp"] == tfd.steady_state(_oscillator(iw), 1.2).amp


@pytest.mark.parametrize(
    "edit, where, message",
    [
        ("  root.fs: [0.05, 0.1]", "params.root.kd", "root has no field kd: its fields are kt, fs"),
        ("law: iwan", "contacts[0].law", "unknown law 'iwun'; the laws are jenkins, iwan"),
        ("kt: 1.0", "contacts[0].kd", r"unknown contact key \(law iwan\)"),
        ("sliders: 8", "contacts[0].sliders", "sliders must be an integer >= 1"),
    ],
)
def test_bad_iwan_studies_are_refused(tmp_path, edit, where, message):
    from tfd_fast.errors import StudyError
    from tfd_fast.studies import study as st

    new = {
        "  root.fs: [0.05, 0.1]": "  root.fs: [0.05, 0.1]\n  root.kd: 2.0",
        "law: iwan": "law: iwun",
        "kt: 1.0": "kt: 1.0, kd: 1.0",
        "sliders: 8": "sliders: 0",
    }[edit]
    (tmp_path / "s.yaml").write_text(STUDY.replace(edit, new))
    with pytest.raises(StudyError, match=message) as e:
        st.load(tmp_path / "s.yaml")
    assert where in str(e.value)
