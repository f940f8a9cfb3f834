"""The runner: tables with the contract's columns, identical for any --jobs and for the Dask
backend, resumable after kill -9, and never mixed with another study's results."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from conftest import TABLE_KEYS, table, write

from tfd_fast.run import runner
from tfd_fast.schema import DEFAULT_SOLVER
from tfd_fast.studies import study as st

STUDY = """\
study: grid
model: tunable
params:
  m: 1.0
  c: 0.1
  k: 0.9
  f0: 1.0
  kd: 0.05
  kd1: 0.05
  md: {tune: omega_b}
  mu_n0: [0.5, 1.0, 2.0]
  mu_gamma: [0.01, 0.1]
  omega: {start: 0.8, stop: 1.1, num: 16}
solver: {sweep: both, chunk_points: 40}
"""
KEYS = TABLE_KEYS


def tfd(*args, cwd, **kw):
    return subprocess.run(
        [sys.executable, "-m", "tfd_fast.cli", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
        **kw,
    )


@pytest.fixture(scope="module")
def reference_table(tmp_path_factory):
    """One uninterrupted run with --jobs 1."""
    d = tmp_path_factory.mktemp("ref")
    path = write(d / "grid.yaml", STUDY)
    p = tfd("run", path, "--out", d / "out", "--jobs", 1, "--quiet", cwd=d)
    assert p.returncode == 0, p.stderr
    assert "192 points, 0 not converged" in p.stderr
    return d / "out" / "grid.parquet"


def test_columns_types_and_metadata(reference_table):
    df = pd.read_parquet(reference_table)
    assert len(df) == 3 * 2 * 16 * 2
    assert not df.duplicated(KEYS).any()
    for col in (
        "m",
        "c",
        "k",
        "f0",
        "kd",
        "mu_n0",
        "mu_gamma",
        "md",
        "kd1",
        "omega",
        "amp",
        "offset",
        "amp_h1",
        "phase",
        "amp_tuner",
        "offset_tuner",
        "e_input",
        "e_viscous",
        "e_friction",
        "stick_fraction",
    ):
        assert df[col].dtype == "float64", col
    assert df["converged"].dtype == bool and df["always_stuck"].dtype == bool
    assert df["periods"].dtype.kind == "i"
    assert set(df["status"]) == {"ok"} and set(df["sweep"]) == {"up", "down"}
    assert df["md"].iloc[0] == pytest.approx(0.1 / 0.9)
    part = sorted(reference_table.glob("part-*.parquet"))[0]
    meta = json.loads(pq.read_schema(part).metadata[b"tfd_fast"])
    assert "mu_n0: [0.5, 1.0, 2.0]" in meta["study_text"]
    assert set(meta["versions"]) >= {"tfd_fast", "numba", "numpy", "pyarrow"}
    assert meta["solver"]["tol"] == 1e-8


def test_one_dof_table_has_null_tuner(tmp_path):
    text = STUDY.replace("model: tunable", "model: one_dof").replace(
        "  kd1: 0.05\n  md: {tune: omega_b}\n", ""
    )
    s = st.load(write(tmp_path / "g.yaml", text))
    summary = runner.run(s, tmp_path / "out", jobs=1)
    df = pd.read_parquet(summary.table)
    assert df["md"].isna().all() and df["kd1"].isna().all()
    assert df["amp_tuner"].isna().all() and df["offset_tuner"].isna().all()
    assert df["md"].dtype == "float64" and df["amp_tuner"].dtype == "float64"
    assert df["amp"].notna().all()


def test_two_jobs_give_the_identical_table(reference_table, tmp_path):
    path = write(tmp_path / "grid.yaml", STUDY)
    p = tfd("run", path, "--out", tmp_path / "out", "--jobs", 2, "--quiet", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    pd.testing.assert_frame_equal(table(tmp_path / "out" / "grid.parquet"), table(reference_table))


def test_kill_9_then_resume_gives_the_same_table(reference_table, tmp_path):
    path = write(tmp_path / "grid.yaml", STUDY)
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "tfd_fast.cli", "run", str(path), "--out", str(out), "--jobs", "1", "--quiet"],
        cwd=tmp_path,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    parts = out / "grid.parquet"
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None and len(list(parts.glob("part-*.parquet"))) < 2:
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    written = len(list(parts.glob("part-*.parquet")))
    assert 2 <= written < len(runner.chunks(st.load(path))), "the kill came too late to test"
    p = tfd("run", path, "--out", out, "--jobs", 2, "--quiet", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "chunks reused" in p.stderr
    assert not list(parts.glob(".*.tmp"))
    pd.testing.assert_frame_equal(table(parts), table(reference_table))


def test_a_changed_study_is_refused_in_an_old_folder(reference_table, tmp_path):
    path = write(tmp_path / "grid.yaml", STUDY)
    out = tmp_path / "out"
    assert tfd("run", path, "--out", out, "--quiet", cwd=tmp_path).returncode == 0
    write(path, STUDY.replace("[0.5, 1.0, 2.0]", "[0.5, 1.5]"))
    p = tfd("run", path, "--out", out, "--quiet", cwd=tmp_path)
    assert p.returncode == 2 and "refusing to mix" in p.stderr and "Traceback" not in p.stderr
    p = tfd("run", path, "--out", out, "--quiet", "--fresh", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert set(pd.read_parquet(out / "grid.parquet")["mu_n0"]) == {0.5, 1.5}


def test_dask_backend_gives_the_same_table(reference_table, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        s = st.load(write(tmp_path / "grid.yaml", STUDY))
        summary = runner.run(s, tmp_path / "out", backend="dask", scheduler=cluster.scheduler_address)
        # the chunks really ran on the cluster
        assert any("_compute_indexed" in name for name in cluster.scheduler.task_prefixes)
    assert summary.points == 192
    pd.testing.assert_frame_equal(table(summary.table), table(reference_table))


def test_show_summarises_a_table(reference_table, tmp_path):
    p = tfd("show", reference_table, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "192 rows" in p.stdout and "status ok 192" in p.stdout and "tunable" in p.stdout
    p = tfd("show", tmp_path / "nothing.parquet", cwd=tmp_path)
    assert p.returncode == 2 and "no such table" in p.stderr


def test_version():
    p = tfd("--version", cwd=".")
    assert p.returncode == 0 and p.stdout.startswith("tfd-fast ")


def test_hbm_and_ti_in_one_table(tmp_path):
    text = STUDY.replace("params:", "method: [ti, hbm]\nparams:").replace(
        "solver: {sweep: both, chunk_points: 40}", "solver: {harmonics: 5}"
    )
    s = st.load(write(tmp_path / "g.yaml", text))
    table = runner.run(s, tmp_path / "out", jobs=1).table
    df = pd.read_parquet(table)
    assert set(df["method"]) == {"ti", "hbm"} and set(df["status"]) == {"ok"}
    assert set(df[df.method == "hbm"]["harmonics"]) == {5}
    # what does not apply is null, in the column's own type (int64, float64), not 0
    arrow = pq.read_table(table)
    types = {
        name: str(arrow.schema.field(name).type)
        for name in ("harmonics", "steps_per_period", "floquet", "periods")
    }
    assert types == {
        "harmonics": "int64",
        "steps_per_period": "int64",
        "floquet": "double",
        "periods": "int64",
    }
    ti, hb = df.method == "ti", df.method == "hbm"
    assert df[ti]["harmonics"].isna().all() and df[hb]["steps_per_period"].isna().all()
    assert (df[ti]["steps_per_period"] >= DEFAULT_SOLVER["steps_per_period"]).all()
    # hbm's floquet by Hill's method on every converged point, and stable from it; ti's stable
    # from its status
    ok_hb = df[hb & df.converged]
    assert len(ok_hb) and np.isfinite(ok_hb["floquet"]).all()
    assert (ok_hb["stable"] == (ok_hb["floquet"] <= 1 + 1e-6)).all()
    assert (df[ti]["stable"] == (df[ti]["status"] == "ok")).all()
    # the coefficients column rebuilds each hbm orbit (blade, tuner: mean, cos h, sin h); null
    # for ti
    assert df[ti]["coefficients"].isna().all()
    theta = np.linspace(0.0, 2 * np.pi, 100_001)
    h = np.arange(1, 6)
    for _, row in df[hb].iterrows():
        c = np.asarray(row["coefficients"]).reshape(2, 11)
        q = c[:, :1] + c[:, 1::2] @ np.cos(np.outer(h, theta)) + c[:, 2::2] @ np.sin(np.outer(h, theta))
        amps = 0.5 * (q.max(axis=1) - q.min(axis=1))
        assert amps == pytest.approx([row["amp"], row["amp_tuner"]], rel=1e-8)
    method = arrow.column("method").to_pylist()
    floquet = arrow.column("floquet").to_pylist()
    stable = arrow.column("stable").to_pylist()
    converged = arrow.column("converged").to_pylist()
    # null where not known, not NaN
    assert all(
        f is None and s is None
        for f, s, m, c in zip(floquet, stable, method, converged)
        if m == "hbm" and not c
    )
    both = df.pivot_table(index=["mu_n0", "mu_gamma", "omega"], columns="method", values="amp")
    assert ((both["hbm"] - both["ti"]).abs() / both["ti"]).max() < 0.05


def test_the_code_hash_reads_every_wing_of_the_package():
    """A resumed table is reused only by the code that made it: the hash reads every source
    of tfd_fast, the solvers' and kernels' included (it read tfd_fast/run/ alone after the
    layout move, so a changed solver's tables were resumed as if the same)."""
    import tfd_fast

    files = {p.relative_to(runner.PACKAGE_ROOT).as_posix() for p in runner.source_files()}
    assert runner.PACKAGE_ROOT == Path(tfd_fast.__file__).resolve().parent
    for wing in (
        "_kernels/aft.py",
        "solvers/hbm.py",
        "system/structure.py",
        "studies/study.py",
        "run/runner.py",
    ):
        assert wing in files
    assert files == {p.relative_to(runner.PACKAGE_ROOT).as_posix() for p in runner.PACKAGE_ROOT.rglob("*.py")}
