"""Studies of the user's own structure (model: structure): the grid, the built Structures, the
columns, and every kind of bad input refused with one line naming file, key and reason, exit 2."""

from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.sparse
from conftest import write

from tfd_fast import cli
from tfd_fast.run import runner
from tfd_fast.solvers.ti import SteadyState
from tfd_fast.studies import study as st
from tfd_fast.system.examples import bladed_disk, cantilever_blade

INLINE = """\
study: inline
model: structure
structure:
  M: [[1.0, 0.0], [0.0, 0.111]]
  K: [[0.9, 0.0], [0.0, 0.01]]
  C: [[0.1, 0.0], [0.0, 0.0]]
  force: [1.0, 0.0]
  dof_names: [blade, tuner]
contacts:
  - {name: joint, dofs: [blade, tuner], kd: 0.09, mu_gamma: 0.01}
params:
  joint.mu_n0: [1.0, 2.0]
  force_scale: [1.0, 2.0]
  omega: {start: 0.8, stop: 1.0, num: 3}
"""

BLADE = """\
study: blade
model: structure
method: [ti, hbm]
structure: {example: cantilever_blade, damping_ratio: 0.05}
params:
  tip.mu_n0: [0.2, 0.5]
  omega: {start: 0.9, stop: 1.1, num: 3}
cases:
  - {name: tip damper, tuner: false}
  - {name: tunable, tuner: true, kd1: 0.003}
"""

DISK = """\
study: disk
model: structure
structure: {example: bladed_disk, n_sectors: 4, engine_order: 1, seed: 3}
params:
  mistuning: [0.0, 0.05]
  all.mu_n0: 0.5
  upd0.kd: 0.2
  omega: {start: 0.9, stop: 1.0, num: 2}
"""

TUNABLE = """\
study: t
model: one_dof
params: {m: 1.0, c: 0.1, k: 0.9, f0: 1.0, kd: 0.1, mu_n0: 1.0, mu_gamma: 0.0, omega: 1.0}
"""

FILE = """\
study: from_file
model: structure
structure: {file: blade.npz, dof_names: [inner, mid, tip], response: tip}
contacts:
  - {name: tip, dof: tip, kd: 0.03, mu_n0: 0.5}
params:
  omega: 1.0
"""


def blade_file(tmp_path, name="blade.npz", **changes):
    s = cantilever_blade(dampers=())
    arrays = {"M": s.M, "K": s.K, "C": s.C, "force": s.force} | changes
    path = tmp_path / name
    if name.endswith(".npz"):
        np.savez(path, **arrays)
    elif name.endswith(".mat"):
        scipy.io.savemat(path, arrays)
    else:
        path.mkdir()
        for key, a in arrays.items():
            a = np.asarray(a)
            scipy.io.mmwrite(
                path / f"{key}.mtx", scipy.sparse.coo_matrix(a) if a.ndim == 2 else a.reshape(-1, 1)
            )
    return s


def test_inline_matrices_are_the_paper_tunable_model(tmp_path):
    s = st.load(write(tmp_path, INLINE))
    assert s.n_lines == 4 and s.n_points == 12
    assert s.source.layout.dofs == ("blade", "tuner") and s.source.layout.contacts == ("joint",)
    seen = set()
    for i in range(s.n_lines):
        line = s.line(i)
        m = s.model_for(line.params)
        a = m.arrays()
        np.testing.assert_array_equal(a.W, [[1.0, -1.0]])
        assert a.contact_params[0, :3].tolist() == [0.09, line.params["joint.mu_n0"], 0.01]
        assert a.force_re.tolist() == [line.params["force_scale"], 0.0]
        seen.add((line.params["joint.mu_n0"], line.params["force_scale"]))
    assert seen == {(1.0, 1.0), (1.0, 2.0), (2.0, 1.0), (2.0, 2.0)}


def test_example_with_cases_and_contact_axes(tmp_path):
    s = st.load(write(tmp_path, BLADE))
    assert s.n_lines == 2 * 2 * 2 and s.methods == ("ti", "hbm")
    assert s.source.layout.dofs == ("inner", "mid", "tip", "tuner")
    structures = {s.line(i).case: s.model_for(s.line(i).params) for i in range(4)}
    assert structures["tip damper"].ndof == 3 and structures["tunable"].ndof == 4
    t = structures["tunable"].arrays()
    assert t.K[3, 3] == 0.003 and t.M[3, 3] == pytest.approx((0.003 + 0.03) / 1.0)
    assert {s.line(i).params["tip.mu_n0"] for i in range(4)} == {0.2, 0.5}


def test_disk_mistuning_axis_and_all_contacts(tmp_path):
    s = st.load(write(tmp_path, DISK))
    assert s.n_lines == 2
    by_spread = {s.line(i).params["mistuning"]: s.model_for(s.line(i).params) for i in range(2)}
    np.testing.assert_array_equal(by_spread[0.05].K, bladed_disk(4, mistuning=0.05, seed=3).K)
    np.testing.assert_array_equal(by_spread[0.0].K, bladed_disk(4).K)
    p = by_spread[0.0].arrays().contact_params
    assert p[:, 1].tolist() == [0.5] * 4 and p[:, 0].tolist() == [0.2, 0.1, 0.1, 0.1]


@pytest.mark.parametrize("name", ["blade.npz", "blade.mat", "blade_mtx"])
def test_structure_from_a_file(tmp_path, name):
    ref = blade_file(tmp_path, name)
    s = st.load(write(tmp_path, FILE.replace("blade.npz", name)))
    m = s.model_for(s.line(0).params)
    np.testing.assert_allclose(m.K, ref.K, rtol=1e-15)
    np.testing.assert_array_equal(m.arrays().W, [[0, 0, 1]])
    assert m.response == 2 and m.dof_names == ("inner", "mid", "tip")


def test_a_changed_data_file_changes_the_fingerprint(tmp_path):
    blade_file(tmp_path)
    path = write(tmp_path, FILE)
    before = runner.fingerprint(st.load(path))
    s = cantilever_blade(dampers=())
    np.savez(tmp_path / "blade.npz", M=s.M, K=2 * s.K, force=s.force.real)
    assert runner.fingerprint(st.load(path)) != before


def fake_sweep(model, omegas, direction="up", **kw):
    """Stands in for the solver: per-DOF and per-contact values that say where they came from."""
    n, k = model.ndof, len(model.contacts)
    out = []
    for w in omegas:
        amps = w + np.arange(n)
        out.append(
            SteadyState(
                omega=w,
                amp=amps[model.response],
                offset=0.0,
                amp_h1=0.0,
                phase=0.0,
                amp_tuner=-1.0,
                offset_tuner=-1.0,
                e_input=0.0,
                e_viscous=0.0,
                e_friction=0.0,
                stick_fraction=0.0,
                always_stuck=False,
                periods=1,
                converged=True,
                status="ok",
                message="",
                residual=0.0,
                floquet=0.0,
                steps_per_period=8,
                joint_state="stick",
                state=np.zeros(1),
                amps=amps,
                offsets=-amps,
                e_frictions=10 + np.arange(k),
                stick_fractions=np.full(k, 0.25),
            )
        )
    return out


def test_columns_per_dof_and_contact(tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "sweep", fake_sweep)
    monkeypatch.setattr(
        runner, "hbm_sweep", lambda m, w, *, harmonics, direction, tol, stability: fake_sweep(m, w)
    )
    s = st.load(write(tmp_path, BLADE))
    df = runner.compute_chunk(s, runner.chunks(s)[0]).to_pandas()
    assert len(df) == s.n_points
    for col in (
        "force_scale",
        "damping_ratio",
        "tuner",
        "kd_tip",
        "mu_n0_tip",
        "mu_gamma_tip",
        "amp_inner",
        "amp_mid",
        "amp_tip",
        "offset_tip",
        "e_friction_tip",
        "stick_fraction_tip",
    ):
        assert col in df, col
    assert "amp_tuner" in df and df.columns.tolist().count("amp_tuner") == 1
    np.testing.assert_array_equal(df.amp_inner, df.omega)
    np.testing.assert_array_equal(df.amp_tip, df.omega + 2)
    np.testing.assert_array_equal(df.amp, df.amp_tip)
    np.testing.assert_array_equal(df.offset_mid, -(df.omega + 1))
    assert (df.e_friction_tip == 10).all() and (df.stick_fraction_tip == 0.25).all()
    tip, tuned = df[df.case == "tip damper"], df[df.case == "tunable"]
    assert tip.amp_tuner.isna().all() and tip.kd1.isna().all() and tip.md.isna().all()
    np.testing.assert_array_equal(tuned.amp_tuner, tuned.omega + 3)
    assert (tuned.kd1 == 0.003).all() and (tuned.damping_ratio == 0.05).all()
    assert set(df.tuner) == {False, True} and set(df.method) == {"ti", "hbm"}
    np.testing.assert_array_equal(df.mu_n0, df.mu_n0_tip)  # one contact: shared
    assert df.m.isna().all() and (df.kd == 0.03).all()
    assert df.dtypes["mu_n0_tip"] == "float64" and df.dtypes["amp_tip"] == "float64"
    # every DOF's amplitude and offset in list columns too, in the layout's DOF order (the
    # tuner's null where a case has none)
    amps, offsets = np.stack(df.amps), np.stack(df.offsets)
    np.testing.assert_array_equal(amps[:, :3], df[["amp_inner", "amp_mid", "amp_tip"]].to_numpy())
    np.testing.assert_array_equal(offsets[:, :3], df[["offset_inner", "offset_mid", "offset_tip"]].to_numpy())
    np.testing.assert_array_equal(amps[:, 3], df.amp_tuner.to_numpy(dtype=float))


BIG = """study: big
model: structure
method: hbm
structure: {example: fe_beam, n_elements: 33}
params:
  omega: [80.0, 90.0]
solver: {harmonics: 1}
"""


def test_a_model_of_many_dofs_keeps_them_in_list_columns(tmp_path):
    import pyarrow.parquet as pq

    from tfd_fast.run.table import table_metadata
    from tfd_fast.studies.structure import MAX_NAMED_DOFS
    from tfd_fast.system.examples import fe_beam

    s = st.load(write(tmp_path, BIG))
    table = runner.run(s, tmp_path / "out", jobs=1).table
    df = pq.read_table(table).to_pandas()
    model = fe_beam(n_elements=33)
    assert model.ndof == 66 > MAX_NAMED_DOFS
    # no 132 per-DOF columns: the two lists, in the order the metadata names
    assert not [c for c in df.columns if c.startswith(("amp_w", "offset_w"))]
    assert table_metadata(table)["dof_names"] == list(model.dof_names)
    import tfd_fast as tfd

    for _, row in df.iterrows():
        r = tfd.hbm(model, row.omega, harmonics=1)
        np.testing.assert_allclose(row.amps, r.amps, rtol=1e-9)
        np.testing.assert_allclose(row.offsets, r.offsets, rtol=1e-9, atol=1e-12 * r.amps.max())
        assert row.amp_max == pytest.approx(r.amps.max(), rel=1e-9)


def test_paper_columns_are_null_where_contacts_differ(tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "sweep", fake_sweep)
    s = st.load(write(tmp_path, DISK))
    df = runner.compute_chunk(s, runner.chunks(s)[0]).to_pandas()
    assert df.kd.isna().all() and (df.mu_n0 == 0.5).all()
    assert (df.kd_upd0 == 0.2).all() and (df.kd_upd3 == 0.1).all()
    assert set(df.mistuning) == {0.0, 0.05} and (df.n_sectors == 4).all()
    assert (df.e_friction_upd3 == 13).all() and (df.amp_blade3 == df.omega + 7).all()
    assert (df.amp_max == df.omega + 7).all() and set(df.amp_max_dof) == {"blade3"}


def no_reason(text, old, new):
    assert old in text, old
    return text.replace(old, new)


BAD = [
    (
        "wrong_shape",
        no_reason(INLINE, "K: [[0.9, 0.0], [0.0, 0.01]]", "K: [[0.9, 0, 0], [0, 0.01, 0], [0, 0, 1]]"),
        "structure.K",
        "must be 2 x 2 like M",
    ),
    (
        "not_symmetric",
        no_reason(INLINE, "M: [[1.0, 0.0], [0.0, 0.111]]", "M: [[1.0, 0.1], [0.0, 0.111]]"),
        "structure.M",
        "not symmetric",
    ),
    (
        "M_not_definite",
        no_reason(INLINE, "M: [[1.0, 0.0], [0.0, 0.111]]", "M: [[1.0, 0.0], [0.0, 0.0]]"),
        "structure.M",
        "M is not positive definite",
    ),
    (
        "K_indefinite",
        no_reason(INLINE, "[0.0, 0.01]]\n", "[0.0, -0.01]]\n"),
        "structure.K",
        "K is not positive semi-definite",
    ),
    (
        "C_not_symmetric",
        no_reason(INLINE, "C: [[0.1, 0.0], [0.0, 0.0]]", "C: [[0.1, 0.05], [0.0, 0.0]]"),
        "structure.C",
        "not symmetric",
    ),
    (
        "force_length",
        no_reason(INLINE, "force: [1.0, 0.0]", "force: [1.0, 0.0, 2.0]"),
        "structure.force",
        "length 2",
    ),
    (
        "matrix_text",
        no_reason(INLINE, "M: [[1.0, 0.0], [0.0, 0.111]]", "M: heavy"),
        "structure.M",
        "expected numbers",
    ),
    (
        "w_length",
        no_reason(INLINE, "dofs: [blade, tuner]", "w: [1.0, -1.0, 0.0]"),
        "contacts[0].w",
        "length 2",
    ),
    (
        "w_all_zero",
        no_reason(INLINE, "dofs: [blade, tuner]", "w: [0.0, 0.0]"),
        "contacts[0].w",
        "not all zero",
    ),
    (
        "unknown_dof",
        no_reason(INLINE, "dofs: [blade, tuner]", "dofs: [blade, tunr]"),
        "contacts[0].dofs",
        "did you mean 'tuner'",
    ),
    ("contact_kd_missing", no_reason(INLINE, "kd: 0.09, ", ""), "contacts[0].kd", "missing"),
    (
        "contact_unknown_key",
        no_reason(INLINE, "kd: 0.09", "kd: 0.09, friction: 0.3"),
        "contacts[0].friction",
        "unknown contact key",
    ),
    (
        "contact_axis_value",
        no_reason(INLINE, "  force_scale:", "  joint.kd: [0.1, -0.1]\n  force_scale:"),
        "params.joint.kd",
        "kd must be > 0",
    ),
    (
        "no_such_contact",
        no_reason(DISK, "upd0.kd: 0.2", "upd9.kd: 0.2"),
        "params.upd9.kd",
        "no contact named 'upd9'",
    ),
    (
        "unknown_param",
        no_reason(INLINE, "force_scale:", "forcescale:"),
        "params.forcescale",
        "did you mean 'force_scale'",
    ),
    (
        "contacts_for_example",
        DISK + "contacts: [{name: x, dof: 0, kd: 1, mu_n0: 1}]\n",
        "contacts",
        "places its own contacts",
    ),
    (
        "unknown_example",
        no_reason(DISK, "example: bladed_disk", "example: bladed_disc"),
        "structure.example",
        "did you mean 'bladed_disk'",
    ),
    (
        "unknown_argument",
        no_reason(DISK, "n_sectors: 4", "n_sector: 4"),
        "structure.n_sector",
        "did you mean 'n_sectors'",
    ),
    (
        "bad_argument",
        no_reason(DISK, "n_sectors: 4", "n_sectors: 2"),
        "structure.n_sectors",
        "n_sectors must be an integer >= 3",
    ),
    (
        "bad_argument_axis",
        no_reason(DISK, "[0.0, 0.05]", "[0.0, 1.5]"),
        "params.mistuning",
        "blade stiffness <= 0",
    ),
    ("bad_argument_case", BLADE.replace("kd1: 0.003", "kd1: -1.0"), "cases[1].kd1", "kd1 must be >= 0"),
    (
        "tune_rule",
        no_reason(BLADE, "tip.mu_n0: [0.2, 0.5]", "md: {tune: omega_b}"),
        "params.md",
        "model tunable",
    ),
    (
        "no_structure",
        no_reason(DISK, "structure: {example: bladed_disk, n_sectors: 4, engine_order: 1, seed: 3}\n", ""),
        "structure",
        "needs a structure",
    ),
    (
        "two_sources",
        no_reason(FILE, "{file: blade.npz,", "{file: blade.npz, example: bladed_disk,"),
        "structure",
        "exactly one of",
    ),
    ("structure_for_tunable", TUNABLE + "contacts: []\n", "contacts", "only for model: structure"),
    ("missing_file", no_reason(FILE, "blade.npz", "nothere.npz"), "structure.file", "no such file"),
    ("history", BLADE + "history: {periods: 10}\n", "history", "not written to tables"),
]


@pytest.mark.parametrize("name,text,key,reason", BAD, ids=[b[0] for b in BAD])
def test_bad_structure_study_is_refused(tmp_path, capsys, name, text, key, reason):
    path = write(tmp_path, text, f"{name}.yaml")
    if name == "history":
        path.write_text(path.read_text().replace("method: [ti, hbm]", "method: ti"))
    refused(tmp_path, capsys, path, key, reason)


def refused(tmp_path, capsys, path, key, reason):
    with pytest.raises(st.StudyError) as err:
        st.load(path)
    assert err.value.key == key, str(err.value)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(lines) == 1, lines
    assert str(path) in lines[0] and f": {key}: " in lines[0] and reason in lines[0], lines[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "file,arrays,key,reason",
    [
        ("blade.npz", {"K": np.triu(np.ones((3, 3)))}, "structure.file", "blade.npz: K is not symmetric"),
        ("blade.mat", {"M": -np.eye(3)}, "structure.file", "blade.mat: M is not positive definite"),
        ("blade_mtx", {"force": np.ones(4)}, "structure.file", "force must be a finite vector of length 3"),
    ],
)
def test_bad_matrices_in_a_file(tmp_path, capsys, file, arrays, key, reason):
    blade_file(tmp_path, file, **arrays)
    refused(tmp_path, capsys, write(tmp_path, FILE.replace("blade.npz", file)), key, reason)


def test_a_mat_file_without_the_named_arrays(tmp_path, capsys):
    blade_file(tmp_path, "blade.mat")
    text = FILE.replace("{file: blade.npz,", "{file: blade.mat, names: {M: Mr, K: Kr},")
    refused(tmp_path, capsys, write(tmp_path, text), "structure.names.M", "no array named 'Mr'")
    s = cantilever_blade()
    scipy.io.savemat(tmp_path / "other.mat", {"Mx": s.M, "K": s.K})
    refused(
        tmp_path,
        capsys,
        write(tmp_path, FILE.replace("blade.npz", "other.mat"), "o.yaml"),
        "structure.file",
        "no M matrix (looked for M, mass, Mr, M_red, MM; the file has Mx, K)",
    )
    # another tool's name for the mass matrix is recognised; the missing load is then refused
    scipy.io.savemat(tmp_path / "other.mat", {"Mass": s.M, "K": s.K})
    refused(
        tmp_path,
        capsys,
        write(tmp_path, FILE.replace("blade.npz", "other.mat"), "o.yaml"),
        "structure.file",
        "other.mat: a Structure needs its load",
    )


# -- end to end: the example studies through the solvers ------------------------------------------

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def example_table(tmp_path, name, replace=()):
    text = (ROOT / "studies" / f"{name}.yaml").read_text()
    for old, new in replace:
        text = no_reason(text, old, new)
    path = write(tmp_path, text, f"{name}.yaml")
    return runner.load_table(runner.run(st.load(path), tmp_path, jobs=1).table.parent, name)


def linear_amps(structure, omega, stuck):
    """|q| of the linear response: every contact stuck (K + sum kd w w^T) or open (K alone)."""
    a = structure.arrays()
    K = a.K + (sum(p[0] * np.outer(w, w) for p, w in zip(a.contact_params, a.W)) if stuck else 0)
    return np.abs(np.linalg.solve(K - omega**2 * a.M + 1j * omega * a.C, structure.force))


def test_blade_study_end_to_end(tmp_path):
    df = example_table(tmp_path, "blade_tip_damper", [("step: 0.01}", "step: 0.05}")])
    assert set(df.status) == {"ok"} and len(df) == 2 * 3 * 11
    np.testing.assert_array_equal(df.amp, df.amp_tip)  # the response DOF
    np.testing.assert_allclose(df.e_friction, df.e_friction_tip, rtol=1e-12)
    # mu_n0 = 5 never slips on the plain tip damper: the linear response of K + kd e_tip e_tip^T
    stuck = df[(df.case == "tip damper") & (df.mu_n0_tip == 5.0)]
    assert stuck.always_stuck.all()
    blade = cantilever_blade(damping_ratio=0.02)
    for _, row in stuck.iterrows():
        ref = linear_amps(blade, row.omega, stuck=True)
        np.testing.assert_allclose(row[["amp_inner", "amp_mid", "amp_tip"]].to_numpy(float), ref, rtol=1e-6)
    # the stuck tuner is an absorber at the first bending mode: the tip stands still there
    tuned = df[(df.case == "tunable damper") & (df.mu_n0_tip == 5.0) & (df.omega == 1.0)]
    assert len(tuned) == 1 and tuned.amp_tip.iloc[0] < 1e-6 * stuck.amp_tip.max()
    assert tuned.amp_tuner.iloc[0] > 1.0 and df[df.case == "tip damper"].amp_tuner.isna().all()


def test_disk_study_end_to_end_ti_and_hbm(tmp_path):
    df = example_table(
        tmp_path,
        "bladed_disk",
        [
            ("n_sectors: 24, engine_order: 3", "n_sectors: 4, engine_order: 1"),
            ("method: hbm", "method: [ti, hbm]"),
            ("harmonics: 3", "harmonics: 9"),
            ("step: 0.005}", "step: 0.02}"),
        ],
    )
    assert set(df.status) == {"ok"} and set(df.method) == {"ti", "hbm"}
    blades = [f"amp_blade{i}" for i in range(4)]
    # a travelling wave on the tuned disk: every blade moves alike (cyclic symmetry)
    tuned = df[df.mistuning == 0.0][blades].to_numpy()
    np.testing.assert_allclose(tuned, tuned[:, :1].repeat(4, axis=1), rtol=1e-6)
    spread = df[df.mistuning == 0.05][blades].to_numpy()
    assert (spread.max(axis=1) / spread.min(axis=1)).max() > 1.01  # mistuning localises
    np.testing.assert_allclose(
        df.amp_max, df[blades + [f"amp_disk{i}" for i in range(4)]].max(axis=1), rtol=1e-12
    )
    e_sum = df[[f"e_friction_upd{i}" for i in range(4)]].sum(axis=1)
    np.testing.assert_allclose(df.e_friction, e_sum, rtol=1e-9, atol=1e-12)
    both = df.pivot_table(index=["mistuning", "omega"], columns="method", values="amp_max")
    assert ((both.hbm - both.ti).abs() / both.ti).max() < 1e-2  # HBM (H = 9) ~ TI


def test_the_paper_model_as_inline_matrices_gives_the_tunable_table(tmp_path):
    # the paper's Fig. 11 model written out as M, K, C and a contact, against model: tunable
    paper = write(
        tmp_path,
        """\
        study: paper
        model: tunable
        method: [ti, hbm]
        params: {m: 1.0, c: 0.1, k: 0.9, f0: 1.0, kd: 0.09, kd1: 0.01, md: 0.111,
                 mu_n0: [0.5, 2.0], mu_gamma: 0.01, omega: {start: 0.8, stop: 1.0, num: 7}}
        """,
        "paper.yaml",
    )
    inline = write(
        tmp_path,
        INLINE.replace("inline", "mine")
        .replace("  force_scale: [1.0, 2.0]\n", "")
        .replace("[1.0, 2.0]", "[0.5, 2.0]")
        .replace("num: 3", "num: 7")
        .replace("model: structure", "model: structure\nmethod: [ti, hbm]"),
        "mine.yaml",
    )
    a = runner.load_table(runner.run(st.load(paper), tmp_path, jobs=1).table.parent, "paper")
    b = runner.load_table(runner.run(st.load(inline), tmp_path, jobs=1).table.parent, "mine")
    keys = ["method", "mu_n0", "omega"]
    a, b = a.sort_values(keys).reset_index(drop=True), b.sort_values(keys).reset_index(drop=True)
    assert (a.status == b.status).all() and len(a) == 2 * 2 * 7
    for col in ("amp", "offset", "amp_tuner", "e_friction", "stick_fraction"):
        np.testing.assert_allclose(b[col], a[col], rtol=1e-9, atol=1e-12, err_msg=col)
    np.testing.assert_array_equal(b.amp_blade, b.amp)
    np.testing.assert_array_equal(b.mu_n0_joint, b.mu_n0)


def test_the_figure_of_a_structure_study_says_what_its_columns_mean(tmp_path):
    """Through the figure's matplotlib objects (issue 24): per-DOF and per-contact columns are
    labelled by meaning (amplitude at tip, not amp_tip; mu N0 at tip, not mu_n0_tip), and the
    tuner panel lists only the cases that have a tuner."""
    import matplotlib.pyplot as plt

    from tfd_fast.report.plots import figure

    s = st.load(Path(__file__).parents[1] / "studies" / "blade_tip_damper.yaml")
    fig = figure(runner.run(s, tmp_path, jobs=1).table)
    tip, tuner = fig.axes[:2]
    assert tip.get_ylabel() == "amplitude at tip" and tuner.get_ylabel() == "tuner amplitude $A_d$"
    texts = [t.get_text() for ax in (tip, tuner) for t in ax.get_legend().get_texts()]
    assert texts and all(r"$\mu N_0$ at tip = " in t for t in texts)
    assert not any("amp_tip" in t or "mu_n0_tip" in t for t in texts + [tip.get_ylabel()])
    in_tuner = [t.get_text() for t in tuner.get_legend().get_texts()]
    assert len(tuner.lines) == 3 and all(t.endswith("tunable damper") for t in in_tuner)
    assert len(tip.lines) == 6
    plt.close(fig)


def test_a_figure_of_many_curves_says_how_many_instead_of_a_legend(tmp_path):
    """120 curves (issue 24: tfd plot buried the figure under its legend): no legend, a line
    that says how many curves there are; a few curves keep their legend."""
    import matplotlib.pyplot as plt

    from tfd_fast.report.plots import MAX_LEGEND_ENTRIES, figure

    def drawn(loads):
        text = (
            "study: many\nmodel: one_dof\nmethod: ti\nparams: {m: 1.0, c: 0.01, k: 0.9, f0: 1.0, kd: 0.1, "
            f"mu_gamma: 0.1, mu_n0: {{start: 0.1, stop: 5.0, num: {loads}}}, omega: [0.95, 1.0]}}\n"
        )
        fig = figure(
            runner.run(
                st.load(write(tmp_path / f"m{loads}.yaml", text)), tmp_path / f"o{loads}", jobs=1
            ).table
        )
        ax = fig.axes[0]
        out = (len(ax.lines), ax.get_legend(), [t.get_text() for t in ax.texts])
        plt.close(fig)
        return out

    lines, legend, texts = drawn(120)
    assert (
        lines == 120
        and legend is None
        and texts == ["120 curves, too many to name (plot: where: or curves: select fewer)"]
    )
    lines, legend, texts = drawn(4)
    assert lines == 4 and len(legend.get_texts()) == 4 <= MAX_LEGEND_ENTRIES and texts == []


def test_a_figure_says_when_its_curves_coincide(tmp_path):
    """Stuck at both loads the curves lie on one another (issue 24: conventional's four curves
    looked like one); a figure whose curves differ says nothing."""
    import matplotlib.pyplot as plt

    from tfd_fast.report.plots import figure

    def texts(loads):
        text = (
            "study: same\nmodel: one_dof\nmethod: ti\nparams: {m: 1.0, c: 0.1, k: 0.9, f0: 1.0, kd: 0.1, "
            f"mu_gamma: 0.01, mu_n0: {loads}, omega: [0.9, 0.95, 1.0]}}\n"
        )
        name = "s" + str(len(tmp_path.name)) + "".join(str(int(v)) for v in loads)
        fig = figure(
            runner.run(st.load(write(tmp_path / f"{name}.yaml", text)), tmp_path / name, jobs=1).table
        )
        out = [t.get_text() for t in fig.axes[0].texts]
        plt.close(fig)
        return out

    (said,) = texts([20.0, 40.0])
    assert said.startswith("the 2 curves coincide (within ")
    assert texts([0.1, 40.0]) == []
