"""Tests that kill the mutations which survived the default suite on 4a2408e (issue 24, "Tests
that can fail"): a column dropped from the table, an unknown case key dropped, a loosened peak
refinement."""

import pyarrow as pa
import pytest
from conftest import one_dof

import tfd_fast as tfd
from tfd_fast import schema
from tfd_fast.errors import StudyError
from tfd_fast.studies import design, study

# README "Columns of a steady-state table", written out: the contract, not the code's own list
STEADY_COLUMNS = [
    ("study", "string"),
    ("model", "string"),
    ("method", "string"),
    ("sweep", "string"),
    ("case", "string"),
    ("m", "double"),
    ("c", "double"),
    ("k", "double"),
    ("f0", "double"),
    ("kd", "double"),
    ("mu_n0", "double"),
    ("mu_gamma", "double"),
    ("md", "double"),
    ("kd1", "double"),
    ("omega", "double"),
    ("amp", "double"),
    ("offset", "double"),
    ("amp_h1", "double"),
    ("phase", "double"),
    ("amp_tuner", "double"),
    ("offset_tuner", "double"),
    ("e_input", "double"),
    ("e_viscous", "double"),
    ("e_friction", "double"),
    ("stick_fraction", "double"),
    ("residual", "double"),
    ("floquet", "double"),
    ("always_stuck", "bool"),
    ("stable", "bool"),
    ("converged", "bool"),
    ("periods", "int64"),
    ("steps_per_period", "int64"),
    ("harmonics", "int64"),
    ("coefficients", "list<item: double>"),
    ("status", "string"),
    ("message", "string"),
]


def test_the_steady_state_table_has_the_readme_columns():
    assert [(f.name, str(f.type)) for f in schema.SCHEMA] == STEADY_COLUMNS
    assert all(isinstance(f.type, pa.DataType) for f in schema.SCHEMA)


PAPER = "study: s\nmodel: one_dof\nmethod: ti\nparams: {m: 1.0, c: 0.01, k: 0.9, f0: 1.0, kd: 0.1, "
PAPER += "mu_gamma: 0.1, omega: 0.98}\ncases:\n  - {name: a, mu_n0: 0.5, colour: blue}\n"
STRUCTURE = "study: s\nmodel: structure\nmethod: ti\nstructure: {example: cantilever_blade}\n"
STRUCTURE += "params: {omega: 1.0}\ncases:\n  - {name: a, tip.mu_n0: 0.5, colour: blue}\n"
DESIGN = "study: s\nmodel: one_dof\nmethod: hbm\nparams: {m: 1.0, c: 0.01, k: 0.9, f0: 1.0, kd: 0.1, "
DESIGN += "mu_n0: 1.0}\ncases:\n  - {name: a, mu_gamma: 0.1, colour: blue}\n"
DESIGN += "optimize: {omega: [0.85, 1.15], vary: {mu_n0: [0.1, 5.0]}}\n"


@pytest.mark.parametrize(
    "text,loader",
    [(PAPER, study), (STRUCTURE, study), (DESIGN, design)],
    ids=["paper", "structure", "design"],
)
def test_an_unknown_case_key_is_refused(tmp_path, text, loader):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(StudyError, match=r"cases\[0\]\.colour: unknown case parameter"):
        loader.load(path)


def test_a_located_time_integration_peak_is_the_steady_state_there_to_its_tolerance():
    """tfd.peak by time integration refines with the steady states' tol at 1e-11: its peak is
    the steady state at its omega solved at 1e-12 to 1e-9 (a refinement at tol 1e-6 misses by
    about 1e-6), and no point of the curve nearby is higher."""
    model = one_dof(mu_n0=1.0)
    r = tfd.peak(model, (0.9, 1.1), method="ti")
    assert r.status == "ok"
    at = tfd.steady_state(model, r.omega, tol=1e-12)
    assert r.amp == pytest.approx(at.amp, rel=1e-9)
    for dw in (-1e-4, 1e-4):
        assert tfd.steady_state(model, r.omega + dw, init=at, tol=1e-12).amp <= r.amp * (1 + 1e-9)


def test_a_resumed_part_with_too_few_rows_is_computed_again(tmp_path):
    """A part of the right study and code (its fingerprint matches) that holds fewer rows than
    its chunk is not kept by a resume: it is said to be damaged and its chunk is computed again,
    so the table holds every point."""
    import pyarrow.parquet as pq

    from tfd_fast.run import runner, table

    path = tmp_path / "s.yaml"
    path.write_text(
        "study: s\nmodel: one_dof\nmethod: ti\nparams: {m: 1.0, c: 0.01, k: 0.9, f0: 1.0, kd: 0.1, "
        "mu_n0: [0.5, 1.0], mu_gamma: 0.1, omega: {start: 0.9, stop: 1.0, num: 4}}\n"
        "solver: {chunk_points: 4}\n"
    )
    s = study.load(path)
    first = runner.run(s, tmp_path / "out", jobs=1)
    parts = table.part_indices(first.table)
    assert len(parts) == 2
    part = parts[1]
    full = pq.read_table(part)
    pq.write_table(full.slice(0, 2).replace_schema_metadata(full.schema.metadata), part)
    lines = []
    runner.run(s, tmp_path / "out", jobs=1, log=lines.append)
    assert any("is damaged: holds 2 rows, not 4" in line for line in lines), lines
    assert len(runner.load_table(tmp_path / "out", "s")) == 8  # every point
