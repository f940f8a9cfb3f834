"""The runner under faults and at the edges (issue 11): two runs at once, damaged parts, --fresh
beside a user's file, edits that change no number, environment faults, huge grids, duplicate
keys, orphaned workers, hbm's empty interval and harmonic limit. Every failure is one line and
a documented exit status; nothing finished is lost, nothing tfd did not write is deleted."""

import errno
import json
import os
import signal
import socket
import subprocess
import sys
import time
import tracemalloc

import numpy as np
import pandas as pd
import pytest
from conftest import TABLE_KEYS, one_dof, table, write

import tfd_fast as tfd
from tfd_fast import cli
from tfd_fast.run import runner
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
  mu_n0: [0.5, 2.0]
  mu_gamma: 0.01
  omega: {start: 0.8, stop: 1.1, num: 16}
solver: {sweep: both, chunk_points: 16}
"""
KEYS = TABLE_KEYS
ROWS = 2 * 16 * 2


def tfd_run(*args, cwd, env=None, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "tfd_fast.cli", "run", *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


def one_line(p):
    """The run's only stderr line (a failure is one line, no traceback)."""
    lines = [line for line in (p.stdout + p.stderr).splitlines() if line.strip()]
    assert "Traceback" not in p.stderr, p.stderr
    assert len(lines) == 1, lines
    return lines[0]


def main(capsys, *argv):
    """cli.main in this process (to inject faults): (exit status, stderr lines)."""
    status = cli.main([str(a) for a in argv])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return status, lines


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """One uninterrupted run of STUDY (its table, read back)."""
    d = tmp_path_factory.mktemp("reference")
    summary = runner.run(st.load(write(d / "grid.yaml", STUDY)), d / "out", jobs=1)
    assert summary.points == ROWS and summary.not_converged == 0
    return table(summary.table)


# 1. two runs of one study into one folder at the same time


# long enough (several seconds of kernel work, 3072 points at 8192 steps a period) that the
# first run is still going when the second has started its interpreter and looked
SLOW = (
    STUDY.replace("mu_n0: [0.5, 2.0]", "mu_n0: [0.3, 0.5, 1.0, 2.0, 3.0, 5.0]")
    .replace("num: 16", "num: 256")
    .replace("chunk_points: 16", "chunk_points: 64, steps_per_period: 8192")
)


def test_a_second_run_stops_at_once_naming_the_first_and_a_killed_run_blocks_nobody(tmp_path):
    path = write(tmp_path / "grid.yaml", SLOW)
    out = tmp_path / "out"
    first = subprocess.Popen(
        [sys.executable, "-m", "tfd_fast.cli", "run", str(path), "--out", str(out), "--jobs", "1", "--quiet"],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    lock = out / "grid.parquet" / "_tfd.lock"
    deadline = time.time() + 120
    while (
        time.time() < deadline
        and first.poll() is None
        and not list((out / "grid.parquet").glob("part-*.parquet"))
    ):
        time.sleep(0.02)
    try:
        second = tfd_run(path, "--out", out, "--jobs", 1, "--quiet", cwd=tmp_path)
        first_running = first.poll() is None
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    assert second.returncode == 4, second.stderr  # cli.EXIT_BUSY
    assert first_running, "the first run ended too soon to test"
    line = one_line(second)
    assert "in use by another tfd run" in line and f"pid {first.pid}" in line
    # the killed run's lock file stays, with its pid: the kernel released its lock all the same
    assert f'"pid": {first.pid}' in lock.read_text()
    third = tfd_run(path, "--out", out, "--jobs", 2, "--quiet", cwd=tmp_path)
    assert third.returncode == 0, third.stderr
    df = pd.read_parquet(out / "grid.parquet")
    assert len(df) == 6 * 256 * 2 and not df.duplicated(KEYS).any()


# 2. a truncated or zero-byte part (a crash of the disk, not of tfd)


def test_damaged_parts_are_recomputed_and_the_run_says_so(reference, tmp_path):
    path = write(tmp_path / "grid.yaml", STUDY)
    out = tmp_path / "out"
    assert tfd_run(path, "--out", out, "--jobs", 1, "--quiet", cwd=tmp_path).returncode == 0
    parts = sorted((out / "grid.parquet").glob("part-*.parquet"))
    assert len(parts) == 4
    data = parts[1].read_bytes()
    parts[1].write_bytes(data[: len(data) // 2])  # truncated
    parts[2].write_bytes(b"")  # zero bytes
    p = tfd_run(path, "--out", out, "--jobs", 1, "--quiet", cwd=tmp_path)
    assert p.returncode == 0 and "Traceback" not in p.stderr, p.stderr
    damaged = [line for line in p.stderr.splitlines() if "is damaged" in line]
    assert len(damaged) == 2 and parts[1].name in damaged[0] and "zero bytes" in damaged[1]
    assert "2 chunks reused, 2 damaged parts recomputed" in p.stderr
    pd.testing.assert_frame_equal(table(out / "grid.parquet"), reference)


# 3. --fresh deletes only what tfd wrote


def test_fresh_refuses_a_folder_holding_a_users_file(tmp_path):
    path = write(tmp_path / "grid.yaml", STUDY)
    out = tmp_path / "out"
    assert tfd_run(path, "--out", out, "--jobs", 1, "--quiet", cwd=tmp_path).returncode == 0
    notes = out / "grid.parquet" / "notes.txt"
    notes.write_text("my notes")
    p = tfd_run(path, "--out", out, "--fresh", "--quiet", cwd=tmp_path)
    line = one_line(p)
    assert p.returncode == cli.EXIT_BAD_INPUT
    assert "notes.txt" in line and "did not write" in line
    assert notes.read_text() == "my notes"
    assert len(list((out / "grid.parquet").glob("part-*.parquet"))) == 4


# 4. edits that change no number keep the table


EDITED = """\
# the same study, written differently
study: grid
model: tunable
solver:
  sweep: both           # up and down
  chunk_points: 16
params:
  omega: {num: 16, start: 0.8, stop: 1.1}
  mu_n0:
    - 0.5
    - 2
  f0: 1
  m: 1.0
  c: 0.1
  k: 0.9
  kd: 0.05
  kd1: 5.0e-2
  mu_gamma: 0.01
  md: {tune: omega_b}
description: only words and layout changed
"""


def test_comment_and_layout_edits_resume_and_the_text_stays_in_the_metadata(tmp_path):
    path = write(tmp_path / "grid.yaml", STUDY)
    out = tmp_path / "out"
    assert tfd_run(path, "--out", out, "--jobs", 1, "--quiet", cwd=tmp_path).returncode == 0
    write(path, EDITED)
    p = tfd_run(path, "--out", out, "--jobs", 1, "--quiet", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "4 chunks reused" in p.stderr
    assert "mu_n0: [0.5, 2.0]" in tfd.table_metadata(out / "grid.parquet")["study_text"]


def test_the_fingerprint_follows_what_changes_the_numbers(tmp_path):
    def fp(text):
        return runner.fingerprint(st.load(write(tmp_path / "s.yaml", text)))

    base = fp(STUDY)
    assert fp(EDITED) == base
    assert fp(STUDY.replace("0.01\n", "0.02\n")) != base  # a parameter
    assert fp(STUDY.replace("sweep: both", "sweep: up")) != base  # a solver setting
    assert fp(STUDY.replace("chunk_points: 16", "chunk_points: 32")) != base  # the cut
    two_axes = STUDY.replace("mu_gamma: 0.01", "mu_gamma: [0.01, 0.1]")
    swapped = two_axes.replace(
        "  mu_n0: [0.5, 2.0]\n  mu_gamma: [0.01, 0.1]\n", "  mu_gamma: [0.01, 0.1]\n  mu_n0: [0.5, 2.0]\n"
    )
    assert fp(swapped) != fp(two_axes)  # the order of two axes orders the lines and chunks


def test_a_table_of_the_old_text_fingerprint_is_refused_in_one_line(tmp_path):
    path = write(tmp_path / "grid.yaml", STUDY)
    old = tmp_path / "out" / "grid.parquet"
    old.mkdir(parents=True)
    (old / "_tfd_manifest.json").write_text(
        json.dumps({"fingerprint": "0" * 64, "study": "grid", "tfd_fast": "0.1.0"})
    )
    p = tfd_run(path, "--out", tmp_path / "out", "--quiet", cwd=tmp_path)
    assert p.returncode == cli.EXIT_BAD_INPUT and "older tfd-fast" in one_line(p)


# 5. environment faults: one line, exit status 3, finished chunks kept, no empty folder


def test_out_is_a_file(tmp_path):
    path = write(tmp_path / "grid.yaml", STUDY)
    (tmp_path / "out").write_text("not a folder")
    p = tfd_run(path, "--out", tmp_path / "out", "--quiet", cwd=tmp_path)
    assert p.returncode == cli.EXIT_ENVIRONMENT and "is a file, not a folder" in one_line(p)


def test_a_read_only_output_folder(tmp_path, monkeypatch, capsys):
    path = write(tmp_path / "grid.yaml", STUDY)

    def read_only(self, *args, **kwargs):
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(self))

    monkeypatch.setattr("pathlib.Path.mkdir", read_only)
    status, lines = main(capsys, "run", path, "--out", tmp_path / "out", "--jobs", 1, "--quiet")
    assert status == cli.EXIT_ENVIRONMENT and len(lines) == 1
    assert "Read-only file system" in lines[0] and "grid.parquet" in lines[0]
    assert not (tmp_path / "out").exists()


def test_a_full_disk_keeps_the_chunks_written_before(reference, tmp_path, monkeypatch, capsys):
    path = write(tmp_path / "grid.yaml", STUDY)
    out = tmp_path / "out"
    real, calls = runner.pq.write_table, []

    def fills_up(rows, where, **kwargs):
        calls.append(where)
        if len(calls) > 2:
            with open(where, "wb") as f:
                f.write(b"PAR1 half a part")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(rows, where, **kwargs)

    monkeypatch.setattr(runner.pq, "write_table", fills_up)
    status, lines = main(capsys, "run", path, "--out", out, "--jobs", 1, "--quiet")
    assert status == cli.EXIT_ENVIRONMENT
    failed = [line for line in lines if "error" in line]
    assert len(failed) == 1 and "No space left on device" in failed[0]
    assert "the 2 chunks finished before are kept" in failed[0]
    table_dir = out / "grid.parquet"
    assert len(list(table_dir.glob("part-*.parquet"))) == 2 and not list(table_dir.glob(".*.tmp"))
    monkeypatch.setattr(runner.pq, "write_table", real)
    status, lines = main(capsys, "run", path, "--out", out, "--jobs", 1, "--quiet")
    assert status == 0 and "2 chunks reused" in lines[-1]
    pd.testing.assert_frame_equal(table(table_dir), reference)


def test_an_unreachable_scheduler(tmp_path):
    pytest.importorskip("distributed")
    path = write(tmp_path / "grid.yaml", STUDY)
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    p = tfd_run(
        path,
        "--out",
        tmp_path / "out",
        "--backend",
        "dask",
        "--scheduler",
        f"tcp://127.0.0.1:{port}",
        "--quiet",
        cwd=tmp_path,
        env={"DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s"},
    )
    assert p.returncode == cli.EXIT_ENVIRONMENT, p.stderr
    assert "Traceback" not in p.stderr
    errors = [line for line in p.stderr.splitlines() if line.startswith("tfd: error")]
    assert len(errors) == 1 and f"127.0.0.1:{port}" in errors[0]
    assert not (tmp_path / "out").exists()


# 6. size: nothing materialised, a count and an estimate first, a limit


HUGE_AXIS = STUDY.replace("num: 16", "num: 1000000000")
HUGE_GRID = STUDY.replace("mu_n0: [0.5, 2.0]", "mu_n0: {start: 0.1, stop: 5.0, num: 100000}").replace(
    "num: 16}", "num: 10000}"
)


@pytest.mark.parametrize(
    "text,points", [(HUGE_AXIS, 2 * 2 * 10**9), (HUGE_GRID, 2 * 10**9)], ids=["1e9_axis", "1e5_x_1e4_grid"]
)
def test_a_huge_grid_costs_no_memory_and_is_refused_with_the_way_to_raise_the_limit(tmp_path, text, points):
    path = write(tmp_path / "grid.yaml", text)
    tracemalloc.start()
    try:
        s = st.load(path)
        cut = runner.chunks(s)
        last = cut[len(cut) - 1]
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert s.n_points == points and last.stop_line == s.n_lines
    assert peak < 2e6, f"{peak / 1e6:.0f} MB to read the study"
    p = tfd_run(path, "--out", tmp_path / "out", "--quiet", cwd=tmp_path)
    line = one_line(p)
    assert p.returncode == cli.EXIT_BAD_INPUT
    assert f"{points:,} points" in line and f"--max-points {points}" in line
    assert not (tmp_path / "out").exists()


def test_an_omega_line_too_long_for_one_task_is_refused_even_above_max_points(tmp_path):
    path = write(tmp_path / "grid.yaml", HUGE_AXIS)
    p = tfd_run(path, "--out", tmp_path / "out", "--max-points", "1e10", "--quiet", cwd=tmp_path)
    line = one_line(p)
    assert p.returncode == cli.EXIT_BAD_INPUT and "1,000,000,000 points" in line
    assert "coarser omega step" in line and not (tmp_path / "out").exists()


def test_a_run_tells_its_size_and_time_before_it_starts(tmp_path):
    path = write(tmp_path / "grid.yaml", STUDY)
    p = tfd_run(path, "--out", tmp_path / "out", "--jobs", 1, "--quiet", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    first = p.stderr.splitlines()[0]
    assert first.startswith("tfd: grid: 64 points in 4 chunks, 64 to compute on 1 worker(s)")
    assert "about" in first and "calibration points" in first
    p = tfd_run(path, "--out", tmp_path / "other", "--max-points", 63, "--quiet", cwd=tmp_path)
    assert p.returncode == cli.EXIT_BAD_INPUT and "--max-points 64" in one_line(p)


@pytest.mark.parametrize(
    "spec",
    [
        (0.7, 1.3, 0.005, None),
        (0.92, 1.0, 0.01, None),
        (0.6, 1.4, 0.005, None),
        (-0.2, 10.0, 0.1, None),
        (0.8, 1.1, None, 16),
        (0.6, 1.4, None, 161),
        (1.0, 1.0, None, 1),
        (1e-3, 7.0, None, 99991),
    ],
)
def test_range_values_are_those_of_the_whole_array(spec):
    """The lazy axis against numpy building the whole axis (as the study always did)."""
    from tfd_fast.studies.grid import Range

    start, stop, step, num = spec
    if step is not None:
        n = int(np.floor((stop - start) / step * (1 + 1e-12) + 1e-9)) + 1
        whole, axis = np.round(start + step * np.arange(n), 12), Range("step", start, stop, step, n)
    else:
        whole, axis = np.linspace(start, stop, num), Range("num", start, stop, None, num)
    assert tuple(axis) == tuple(whole.tolist())
    assert [axis[i] for i in range(len(axis))] == whole.tolist()
    assert axis[3:7] == tuple(whole[3:7].tolist()) and axis[-1] == whole[-1]
    assert list(reversed(axis)) == whole[::-1].tolist()


# 7. duplicate keys; solver keys the method ignores


@pytest.mark.parametrize(
    "text,key,reason",
    [
        (STUDY.replace("  c: 0.1\n", "  c: 0.1\n  m: 2.0\n"), "params.m", "at line 4 and line 6"),
        (STUDY + "model: one_dof\n", "model", "at line 2 and line 15"),
        (STUDY + "solver: {harmonics: 3}\n", "solver", "at line 14 and line 15"),
        (
            STUDY.replace("chunk_points: 16", "chunk_points: 16, harmonics: 3"),
            "solver.harmonics",
            "only method hbm or mode reads it",
        ),
        (
            STUDY.replace("model: tunable", "model: tunable\nmethod: hbm").replace(
                "chunk_points: 16", "chunk_points: 16, steps_per_period: 512"
            ),
            "solver.steps_per_period",
            "only method ti reads it",
        ),
        (
            STUDY.replace("model: tunable", "model: tunable\nmethod: hbm").replace(
                "chunk_points: 16", "harmonics: 101"
            ),
            "solver.harmonics",
            "at most 100",
        ),
    ],
    ids=[
        "duplicate_param",
        "duplicate_top_key",
        "duplicate_section",
        "harmonics_with_ti",
        "steps_with_hbm",
        "too_many_harmonics",
    ],
)
def test_duplicate_and_ignored_keys_are_refused_in_one_line(tmp_path, text, key, reason):
    path = write(tmp_path / "s.yaml", text)
    with pytest.raises(st.StudyError) as err:
        st.load(path)
    assert err.value.key == key and reason in err.value.reason
    p = tfd_run(path, "--out", tmp_path / "out", cwd=tmp_path)
    line = one_line(p)
    assert p.returncode == cli.EXIT_BAD_INPUT and key in line and reason in line


# 8. the workers end with their parent


def _children(pid):
    """Every descendant process of ``pid`` (from /proc)."""
    parents = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    parents[int(entry)] = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                pass
    found, todo = set(), [pid]
    while todo:
        p = todo.pop()
        kids = {c for c, parent in parents.items() if parent == p} - found
        found |= kids
        todo += kids
    return found


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_workers_die_within_seconds_of_a_kill_9_of_the_run(tmp_path):
    """loky's worker processes (the threads backend, the default, has none to orphan)."""
    path = write(tmp_path / "grid.yaml", SLOW)
    out = tmp_path / "out" / "grid.parquet"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tfd_fast.cli",
            "run",
            str(path),
            "--out",
            str(tmp_path / "out"),
            "--jobs",
            "2",
            "--backend",
            "loky",
            "--quiet",
        ],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None and not list(out.glob("part-*")):
            time.sleep(0.02)
        workers = _children(proc.pid)
        assert proc.poll() is None and len(workers) >= 2, "the run ended too soon to test"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    deadline = time.time() + 5
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    survivors = [w for w in workers if _alive(w)]
    for w in survivors:
        os.kill(w, signal.SIGKILL)
    assert not survivors, f"{len(survivors)} of {len(workers)} worker processes outlived the run"


# 9. harmonic balance at the edges


def test_hbm_branch_refuses_an_empty_interval():
    with pytest.raises(ValueError, match="empty interval"):
        tfd.hbm_branch(one_dof(), 0.9, 0.9, harmonics=1)


def test_hbm_refuses_more_harmonics_than_its_limit():
    from tfd_fast.solvers.hbm import MAX_HARMONICS

    assert MAX_HARMONICS == 100
    with pytest.raises(ValueError, match="at most 100 = MAX_HARMONICS"):
        tfd.hbm(one_dof(), 0.98, harmonics=MAX_HARMONICS + 1)
    with pytest.raises(ValueError, match="at most"):
        tfd.hbm_branch(one_dof(), 0.9, 1.0, harmonics=1000)
