"""Grid -> chunks -> joblib (loky here, dask on a cluster) -> Parquet.

The grid of a Study is cut into chunks of whole omega lines (so continuation runs inside a
worker), a fixed cut that depends on the study alone. Workers return each chunk's rows; the
parent writes every chunk the moment it arrives as its own Parquet file, atomically (write, then
rename), into the table directory ``<out>/<study>.parquet``, which ``pandas.read_parquet`` reads
as one table. A run into a folder that already holds part of the same study computes only the
missing chunks; a folder made by a different study (or another tfd-fast version) is refused.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
import pyarrow as pa
import pyarrow.compute  # noqa: F401  (pa.compute)
import pyarrow.parquet as pq

from . import __version__
from .hbm import hbm_sweep
from .steady import sweep, time_history

MANIFEST = "_tfd_manifest.json"
PARAM_COLUMNS = ("m", "c", "k", "f0", "kd", "mu_n0", "mu_gamma", "md", "kd1", "omega")
OUTPUT_FLOATS = ("amp", "offset", "amp_h1", "phase", "amp_tuner", "offset_tuner", "e_input",
                 "e_viscous", "e_friction", "stick_fraction", "residual", "floquet")
SCHEMA = pa.schema(
    [(name, pa.string()) for name in ("study", "model", "method", "sweep", "case")]
    + [(name, pa.float64()) for name in PARAM_COLUMNS + OUTPUT_FLOATS]
    + [("always_stuck", pa.bool_()), ("converged", pa.bool_()), ("periods", pa.int64()),
       ("steps_per_period", pa.int64()), ("harmonics", pa.int64()), ("status", pa.string()),
       ("message", pa.string())])


# time-history tables (a study with history:): one row per kept grid point
HISTORY_SCHEMA = pa.schema(
    [(name, pa.string()) for name in ("study", "model", "case")]
    + [(name, pa.float64()) for name in PARAM_COLUMNS + ("t", "x", "y", "fn")]
    + [("joint_state", pa.int64()), ("period", pa.int64())])


class RunError(RuntimeError):
    """A run that cannot start or go on (one line for the user)."""


@dataclass(frozen=True)
class Chunk:
    index: int
    first_line: int
    stop_line: int


@dataclass(frozen=True)
class RunSummary:
    table: Path
    points: int
    not_converged: int
    chunks_computed: int
    chunks_reused: int
    seconds: float


def chunks(study):
    """The fixed cut of the grid: whole omega lines, at least study.chunk_points points each."""
    lines_per_chunk = max(1, math.ceil(study.chunk_points / len(study.omega)))
    n = study.n_lines
    return [Chunk(i, a, min(a + lines_per_chunk, n))
            for i, a in enumerate(range(0, n, lines_per_chunk))]


def code_hash():
    """sha256 of tfd-fast's own source files: results of other code are never mixed in."""
    h = hashlib.sha256()
    root = Path(__file__).parent
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def fingerprint(study):
    """What makes two runs the same: the study text, the settings and the code."""
    h = hashlib.sha256()
    h.update(study.text.encode())
    h.update(json.dumps({"solver": study.solver, "chunk_points": study.chunk_points,
                         "hbm": study.hbm, "tfd_fast": __version__,
                         "code": code_hash()}).encode())
    return h.hexdigest()


def metadata(study):
    """Schema metadata: how the table was made."""
    return {"tfd_fast": json.dumps({
        "study": study.name, "model": study.model, "methods": list(study.methods),
        "sweeps": list(study.sweeps), "solver": study.solver, "hbm": study.hbm,
        "history": study.history,
        "study_text": study.text,
        "study_file": study.path, "fingerprint": fingerprint(study),
        "versions": {"tfd_fast": __version__, "code": code_hash(), "numba": numba.__version__,
                     "numpy": np.__version__, "pyarrow": pa.__version__,
                     "python": sys.version.split()[0]}})}


def table_metadata(path):
    """How a table was made: the ``tfd_fast`` schema metadata of a table file or folder, as a
    dict (study, model, methods, sweeps, solver, study_text, versions, ...); {} if absent."""
    path = Path(path)
    first = path if path.is_file() else min(path.glob("part-*.parquet"), default=None)
    if first is None:
        first = min(path.rglob("*.parquet"), default=None)
    if first is None:
        raise FileNotFoundError(f"{path}: no Parquet file in it")
    meta = pq.read_schema(first).metadata or {}
    return json.loads(meta[b"tfd_fast"]) if b"tfd_fast" in meta else {}



def load_table(results, study):
    """The table ``<results>/<study>.parquet`` as a DataFrame, or an error that says which
    study to run to make it."""
    import pandas as pd
    path = Path(results) / f"{study}.parquet"
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: run `tfd run studies/{study}.yaml --out "
                                f"{results}` (or `make paper` for the paper's tables)")
    return pd.read_parquet(path)


def compute_history_chunk(study, chunk):
    """Time histories from rest for the lines of one chunk, every ``every``-th grid point."""
    cols = {name: [] for name in HISTORY_SCHEMA.names}
    periods, every = study.history["periods"], study.history["every"]
    for index in range(chunk.first_line, chunk.stop_line):
        line = study.line(index)
        model = study.model_for(line.params)
        for w in study.omega:
            th = time_history(model, w, periods, steps_per_period=study.solver["steps_per_period"])
            keep = slice(None, None, every)
            n = len(th.t[keep])
            steps = (len(th.t) - 1) // periods
            cols["study"] += [study.name] * n
            cols["model"] += [study.model] * n
            cols["case"] += [line.case] * n
            for name in PARAM_COLUMNS[:-1]:
                cols[name] += [line.params.get(name)] * n
            cols["omega"] += [w] * n
            for name in ("t", "x", "y", "fn"):
                cols[name] += getattr(th, name)[keep].tolist()
            cols["joint_state"] += th.joint_state[keep].astype(int).tolist()
            # the closing sample t = periods T belongs to the last period
            cols["period"] += np.minimum(np.arange(len(th.t))[keep] // steps, periods - 1).tolist()
    return pa.Table.from_pydict(cols, schema=HISTORY_SCHEMA)


def compute_chunk(study, chunk):
    """Rows of one chunk as a pyarrow Table (runs in a worker)."""
    if study.history:
        return compute_history_chunk(study, chunk)
    cols = {name: [] for name in SCHEMA.names}
    omegas = study.omega
    for index in range(chunk.first_line, chunk.stop_line):
        line = study.line(index)
        model = study.model_for(line.params)
        if line.method == "hbm":
            results = hbm_sweep(model, omegas, study.hbm["harmonics"], direction=line.sweep,
                                tol=study.hbm["tol"])
        else:
            results = sweep(model, omegas, direction=line.sweep, **study.solver)
        for r in results:
            cols["study"].append(study.name)
            cols["model"].append(study.model)
            cols["method"].append(line.method)
            cols["sweep"].append(line.sweep)
            cols["case"].append(line.case)
            for name in PARAM_COLUMNS[:-1]:
                cols[name].append(line.params.get(name))
            cols["omega"].append(r.omega)
            for name in OUTPUT_FLOATS + ("always_stuck", "converged", "periods",
                                         "steps_per_period", "harmonics", "status", "message"):
                cols[name].append(getattr(r, name))
            if study.model == "one_dof":   # no tuner: null, not a measured 0
                cols["amp_tuner"][-1] = cols["offset_tuner"][-1] = None
    return pa.Table.from_pydict(cols, schema=SCHEMA)


def _part_name(index):
    return f"part-{index:06d}.parquet"


def _write_atomic(path, write):
    tmp = path.with_name("." + path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def _open_table_dir(study, out, fresh):
    table = Path(out) / f"{study.name}.parquet"
    fp = fingerprint(study)
    if table.exists() and fresh:
        shutil.rmtree(table) if table.is_dir() else table.unlink()
    if table.exists():
        manifest = table / MANIFEST
        try:
            old = json.loads(manifest.read_text())["fingerprint"]
        except (OSError, ValueError, KeyError):
            old = None
        if old != fp:
            raise RunError(f"{table} holds results of a different study or tfd-fast code; "
                           "refusing to mix them (use --fresh to start afresh)")
    else:
        table.mkdir(parents=True)
        _write_atomic(table / MANIFEST, lambda p: p.write_text(json.dumps(
            {"fingerprint": fp, "study": study.name, "tfd_fast": __version__}, indent=1)))
    for stale in table.glob(".*.tmp"):
        stale.unlink()  # a write that a kill interrupted
    return table


def _warm_up(study):
    """Compile (or load) the kernels once in the parent, before workers read the cache."""
    line = study.line(0)
    model = study.model_for(line.params)
    sweep(model, study.omega[:1], max_periods=2)
    if "hbm" in study.methods:
        hbm_sweep(model, study.omega[:1], study.hbm["harmonics"], max_iter=1)


def _dask_client(jobs, backend, scheduler):
    """A Dask client for the dask backend (None for loky): the given scheduler, or a local one."""
    if backend == "loky":
        return None
    if backend != "dask":
        raise RunError(f"unknown backend {backend!r}, expected loky or dask")
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise RunError("the dask backend needs dask.distributed: pip install 'tfd-fast[dask]'") from None
    if scheduler:
        client = Client(scheduler)
    else:
        client = Client(LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                     dashboard_address=None))
    return client


def run(study, out="results", *, jobs=None, backend="loky", scheduler=None, fresh=False,
        progress=None):
    """Run ``study`` into ``<out>/<study>.parquet``; resumes where an earlier run stopped.

    jobs: worker processes (default: the core count). backend: "loky" (this machine) or "dask"
    (``scheduler`` = "tcp://HOST:PORT" of a running cluster; a local cluster without it).
    progress: a callable(points_done, points_total) or None.
    """
    import joblib
    t0 = time.perf_counter()
    jobs = jobs or os.cpu_count() or 1
    table = _open_table_dir(study, out, fresh)
    all_chunks = chunks(study)
    done = {int(p.name[5:11]) for p in table.glob("part-*.parquet")}
    todo = [c for c in all_chunks if c.index not in done]
    n_omega = len(study.omega)
    points_total = study.n_points
    points_done = sum((c.stop_line - c.first_line) * n_omega for c in all_chunks if c.index in done)
    if progress:
        progress(points_done, points_total)
    meta = metadata(study)
    not_converged = 0
    if todo:
        _warm_up(study)
        client = _dask_client(jobs, backend, scheduler)
        try:
            # joblib registers its dask backend only through parallel_config
            with joblib.parallel_config(backend=backend):
                parallel = joblib.Parallel(n_jobs=jobs, return_as="generator_unordered")
                results = parallel(joblib.delayed(_compute_indexed)(study, c) for c in todo)
            for index, rows in results:
                rows = rows.replace_schema_metadata(meta)
                _write_atomic(table / _part_name(index),
                              lambda p, rows=rows: pq.write_table(rows, p))
                points_done += _chunk_points(study, index, all_chunks)
                if "converged" in rows.column_names:
                    not_converged += _count_not_converged(rows.column("converged"))
                if progress:
                    progress(points_done, points_total)
        finally:
            if client is not None:
                cluster = getattr(client, "cluster", None)
                client.close()
                if cluster is not None:
                    cluster.close()
    for c in all_chunks:
        if c.index in done and not study.history:
            conv = pq.read_table(table / _part_name(c.index), columns=["converged"]).column(0)
            not_converged += _count_not_converged(conv)
    return RunSummary(table=table, points=points_total, not_converged=not_converged,
                      chunks_computed=len(todo), chunks_reused=len(done),
                      seconds=time.perf_counter() - t0)


def _chunk_points(study, index, all_chunks):
    """Grid points (not rows: a time history has many) of chunk ``index``."""
    c = all_chunks[index]
    return (c.stop_line - c.first_line) * len(study.omega)


def _compute_indexed(study, chunk):
    return chunk.index, compute_chunk(study, chunk)


def _count_not_converged(column):
    return int(len(column) - pa.compute.sum(column).as_py()) if len(column) else 0
