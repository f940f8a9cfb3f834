"""The threads backend (the default of tfd run, issue 14 item 4): the same table, byte for byte,
for any job count and as loky's; Ctrl-C ends a threaded run with exit status 130, keeping the
finished chunks. And the paths it rests on: the sweep kernel seeds each point as a chain of
steady_state calls does, and the runner's columns from the kernel's arrays are the sweep's
results."""

import signal
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from conftest import TABLE_KEYS, one_dof, tunable, write

import tfd_fast as tfd
from tfd_fast.run import runner
from tfd_fast.schema import OUTPUT_FLOATS
from tfd_fast.studies import study as st

STUDY = """\
study: grid
model: tunable
method: [ti, hbm]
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
solver: {sweep: both, chunk_points: 40, harmonics: 3}
"""
KEYS = TABLE_KEYS


def parts(table):
    """{part name: its bytes}."""
    return {p.name: p.read_bytes() for p in sorted(table.glob("part-*.parquet"))}


def test_any_job_count_and_loky_give_the_same_parts_byte_for_byte(tmp_path):
    s = st.load(write(tmp_path / "grid.yaml", STUDY))
    got = {}
    for backend, jobs in (("threads", 1), ("threads", 2), ("threads", 3), ("loky", 2)):
        summary = runner.run(s, tmp_path / f"{backend}{jobs}", jobs=jobs, backend=backend)
        assert summary.points == 3 * 2 * 16 * 2 * 2 and summary.not_converged == 0
        got[backend, jobs] = parts(summary.table)
    reference = got["threads", 1]
    assert len(reference) == len(runner.chunks(s)) == 8  # 24 lines, 3 a chunk
    for key, value in got.items():
        assert value == reference, key


def _bits(x):
    return np.asarray(x, dtype=np.float64).view(np.int64)


def _same_result(a, b):
    for name in (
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
        "residual",
        "floquet",
    ):
        assert _bits(getattr(a, name)) == _bits(getattr(b, name)), name
    for name in ("state", "amps", "offsets", "e_frictions", "stick_fractions"):
        assert np.array_equal(_bits(getattr(a, name)), _bits(getattr(b, name))), name
    for name in ("status", "message", "periods", "steps_per_period", "joint_states", "always_stuck", "sweep"):
        assert getattr(a, name) == getattr(b, name), name


def three_contacts():
    M = np.diag([1.0, 0.8, 1.2])
    K = np.array([[1.7, -0.7, 0.0], [-0.7, 1.6, -0.9], [0.0, -0.9, 0.9]])
    contacts = [
        tfd.Contact(0.3, 0.4, 0.1, dof=1),
        tfd.Contact(0.2, 0.3, 0.05, dofs=(2, 0)),
        tfd.Contact(0.4, 0.5, 0.0, w=[0.0, 0.5, 1.0]),
    ]
    return tfd.Structure(
        M, K, C=0.02 * K + 0.01 * M, force=np.array([1.0, 0.5j, 0.0]), contacts=contacts, response=2
    )


@pytest.mark.parametrize(
    "model", [one_dof(mu_n0=0.5), tunable(), three_contacts()], ids=["one_dof", "tunable", "three_contacts"]
)
@pytest.mark.parametrize("direction", ["up", "down"])
def test_the_sweep_kernel_seeds_each_point_as_a_chain_of_steady_states(model, direction):
    """sweep() seeds in nopython code (_kernels.sweep); steady_state(init=) in Python."""
    omegas = np.linspace(0.7, 1.3, 7)
    results = tfd.sweep(model, omegas, direction=direction, steps_per_period=64)
    prev = None
    for r in results:
        one = tfd.steady_state(model, r.omega, init=prev, steps_per_period=64)
        _same_result(r, replace(one, sweep=direction))
        prev = None if one.status == "diverged" else one
    assert [r.omega for r in results] == sorted(omegas.tolist(), reverse=direction == "down")


def test_the_runners_columns_are_the_sweeps_results(tmp_path):
    """One line through the runner's column path (steady.sweep_columns) against sweep()."""
    s = st.load(
        write(
            tmp_path / "grid.yaml",
            STUDY.replace("method: [ti, hbm]", "method: ti").replace(", harmonics: 3", ""),
        )
    )
    for index in (0, s.n_lines - 1):  # an up and a down sweep
        line = s.line(index)
        df = runner.compute_chunk(s, runner.Chunk(0, index, index + 1)).to_pandas()
        results = tfd.sweep(s.model_for(line.params), s.omega, direction=line.sweep, **s.solver)
        assert len(df) == len(results) == 16
        for name in ("omega",) + OUTPUT_FLOATS:
            assert np.array_equal(_bits(df[name]), _bits([getattr(r, name) for r in results])), name
        for name in (
            "always_stuck",
            "converged",
            "periods",
            "steps_per_period",
            "harmonics",
            "status",
            "message",
        ):
            # a null cell (TI's harmonics) reads back from pandas as NaN
            got = [None if isinstance(x, float) and x != x else x for x in df[name].tolist()]
            assert got == [getattr(r, name) for r in results], name
        assert set(df["sweep"]) == {line.sweep} and set(df["mu_n0"]) == {line.params["mu_n0"]}


SLOW = (
    STUDY.replace("method: [ti, hbm]", "method: ti")
    .replace("mu_n0: [0.5, 1.0, 2.0]", "mu_n0: [0.3, 0.5, 1.0, 2.0, 3.0, 5.0]")
    .replace("num: 16", "num: 64")
    .replace("chunk_points: 40, harmonics: 3", "chunk_points: 64, steps_per_period: 2048")
)


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT as Ctrl-C")
def test_ctrl_c_stops_a_threaded_run_with_130_and_the_rerun_completes_it(tmp_path):
    path = write(tmp_path / "grid.yaml", SLOW)
    out = tmp_path / "out"
    table = out / "grid.parquet"
    cmd = [
        sys.executable,
        "-m",
        "tfd_fast.cli",
        "run",
        str(path),
        "--out",
        str(out),
        "--jobs",
        "2",
        "--quiet",
    ]
    proc = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None and not list(table.glob("part-*")):
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=120)  # a hang guard, not a timing
    finally:
        proc.kill()
    kept = parts(table)
    assert proc.returncode == 130, err
    assert "interrupted; finished chunks are kept" in err and "Traceback" not in err, err
    total = len(runner.chunks(st.load(path)))
    assert 1 <= len(kept) < total, "the interrupt came too late to test"
    assert not list(table.glob(".*.tmp"))
    again = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert f"{len(kept)} chunks reused" in again.stderr
    assert all(parts(table)[name] == data for name, data in kept.items())
    df = pd.read_parquet(table)
    assert len(df) == 6 * 2 * 64 * 2 and not df.duplicated(KEYS).any()
    # the resumed table is an uninterrupted run's
    whole = runner.run(st.load(path), tmp_path / "whole", jobs=1)
    assert parts(table) == parts(whole.table)


def test_the_kernels_blas_runs_on_one_thread():
    """The kernels' BLAS products (from 24 states) run on one thread: BLAS's own threads fought
    the grid's workers for the cores (a 51-point study of the 24-sector disk took 18.1 s on two
    jobs against 17.0 s on one; 8.4 s against 12.9 s with BLAS on one thread)."""
    import threadpoolctl

    import tfd_fast._kernels  # noqa: F401  (the limit is set where the kernels load)

    blas = [lib for lib in threadpoolctl.threadpool_info() if lib["user_api"] == "blas"]
    assert blas and all(lib["num_threads"] == 1 for lib in blas)
