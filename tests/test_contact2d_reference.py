"""tfd.Contact2D's time integration against the independent event-driven reference
(tests/reference_contact2d.py: DOP853 per contact state, transitions located with grazing
checks): orbits that stick, slip, separate and close in one period, a grazing separation, and a
repelling orbit whose growing mode lives in the normal DOF alone; and a study with a contact2d
contact."""

import os
import sys

import numpy as np
import pytest

import tfd_fast as tfd

sys.path.insert(0, os.path.dirname(__file__))
from reference_contact2d import reference_contact2d_steady_state  # noqa: E402

M2, K2, C2 = np.eye(2), np.diag([1.0, 2.0]), 0.05 * np.eye(2)
FORCE = np.array([1.0, 0.8 * np.exp(0.5j)])
# the normal DOF's linear amplitude: a preload 2 |V| (1 - 1e-6) separates for 4.5e-4 of a period
V = 0.8 * np.exp(0.5j) / (2 + 2 - 0.64 + 0.04j)
GRAZING = 2.0 * abs(V) * (1 - 1e-6)


@pytest.mark.parametrize(
    "n0, omega",
    [(0.4, 0.8), (0.3, 1.0), (0.3, 1.2), (0.6, 1.2), (GRAZING, 0.8), (0.4, 1.2)],
    ids=["slip-stick-separate", "near resonance", "above", "short separation", "grazing", "repelling"],
)
def test_time_integration_matches_the_event_driven_reference(n0, omega):
    pad = tfd.Contact2D(kt=1.0, kn=2.0, mu=0.5, n0=n0, dof_t=0, dof_n=1, name="pad")
    r = tfd.steady_state(tfd.Structure(M=M2, K=K2, C=C2, force=FORCE, contacts=[pad]), omega)
    ref = reference_contact2d_steady_state(
        M2, C2, K2, FORCE, omega, [(np.array([1.0, 0.0]), np.array([0.0, 1.0]), 1.0, 2.0, 0.5, n0)]
    )
    # the same status: at (0.4, 1.2) the normal DOF repels by a period-doubling (multiplier
    # -1.029), which a kick at the tangential response DOF alone does not reach
    assert (r.status == "ok") == (ref["status"] == "ok") and r.status in ("ok", "unstable")
    assert r.floquet == pytest.approx(ref["floquet"], rel=1e-4)
    np.testing.assert_allclose(r.amps, ref["amp"], rtol=1e-8)
    np.testing.assert_allclose(r.e_frictions[0], ref["e_friction"][0], rtol=1e-8)
    assert r.stick_fractions[0] == pytest.approx(ref["stick_fraction"][0], abs=1e-8)
    assert 1.0 - r.stick_fractions[1] == pytest.approx(ref["separated_fraction"][0], abs=1e-8)
    assert r.e_input == pytest.approx(ref["e_in"], rel=1e-8)
    # the normal force's mean: its normal row's force is N - n0 (the reference integrates N)
    assert n0 + r.force_means[1] == pytest.approx(ref["n_mean"][0], rel=1e-8)


PAD_STUDY = """
study: pad
model: structure
method: ti
structure:
  M: [[1.0, 0.0], [0.0, 1.0]]
  K: [[1.0, 0.0], [0.0, 2.0]]
  C: [[0.05, 0.0], [0.0, 0.05]]
  force: [1.0, 0.7021]
  force_im: [0.0, 0.3835]
  dof_names: [slide, press]
contacts:
  - {name: pad, law: contact2d, dof_t: slide, dof_n: press, kt: 1.0, kn: 2.0, mu: 0.5}
params:
  omega: [0.8, 1.0]
  pad.n0: [0.3, 0.6]
"""


def test_a_study_with_a_contact2d_contact(tmp_path):
    import pandas as pd

    from tfd_fast.run import runner
    from tfd_fast.studies import study as st

    (tmp_path / "s.yaml").write_text(PAD_STUDY)
    df = pd.read_parquet(runner.run(st.load(tmp_path / "s.yaml"), tmp_path / "out", jobs=1).table)
    assert len(df) == 4 and set(df["status"]) == {"ok"}  # 2 omegas x 2 preloads, swept up
    assert set(df["n0_pad"]) == {0.3, 0.6} and set(df["kn_pad"]) == {2.0}
    assert "kd_pad" not in df.columns and "kt_pad_n" not in df.columns
    np.testing.assert_allclose(df["separated_fraction_pad"], 1.0 - df["stick_fraction_pad_n"])
    assert (df["n_mean_pad"] > 0.0).all() and (df["n_amp_h1_pad"] > 0.0).all()
    assert (df["e_friction_pad_n"] == 0.0).all()
    row = df[(df.omega == 1.0) & (df.n0_pad == 0.3)].iloc[0]
    s = tfd.Structure(
        M=M2,
        K=K2,
        C=C2,
        force=[1.0, 0.7021 + 0.3835j],
        contacts=[tfd.Contact2D(kt=1.0, kn=2.0, mu=0.5, n0=0.3, dof_t=0, dof_n=1, name="pad")],
    )
    r = tfd.steady_state(s, 1.0)
    assert row["amp"] == pytest.approx(r.amp, rel=1e-9)
    assert row["separated_fraction_pad"] == pytest.approx(1.0 - r.stick_fractions[1], abs=1e-9)
    assert row["n_mean_pad"] == pytest.approx(0.3 + r.force_means[1], rel=1e-9)
    assert row["n_amp_h1_pad"] == pytest.approx(r.force_amps_h1[1], rel=1e-9)
    assert row["separated_fraction_pad"] > 0.0


@pytest.mark.parametrize(
    "edit, where, message",
    [
        ("kn: 2.0, ", "contacts[0].kn", "missing"),
        ("dof_n: press", "contacts[0].dof_n", "no DOF named"),
    ],
)
def test_bad_contact2d_studies_are_refused(tmp_path, edit, where, message):
    from tfd_fast.errors import StudyError
    from tfd_fast.studies import study as st

    replacement = {"kn: 2.0, ": "", "dof_n: press": "dof_n: pres"}
    (tmp_path / "s.yaml").write_text(PAD_STUDY.replace(edit, replacement[edit]))
    with pytest.raises(StudyError, match=message) as e:
        st.load(tmp_path / "s.yaml")
    assert where in str(e.value)
