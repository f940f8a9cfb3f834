"""Grid -> chunks -> threads (one machine), or joblib (loky processes, dask on a cluster) -> Parquet.

The grid of a Study is cut into chunks of whole omega lines (so continuation runs inside a
worker), a fixed cut that depends on the study alone. The threads backend (the default) hands
the lines themselves to a thread pool, since the kernels release the GIL; loky and dask
workers compute whole chunks. Either way the parent writes every chunk the moment its rows are
complete as its own Parquet file, atomically (write, then
rename), into the table directory ``<out>/<study>.parquet``, which ``pandas.read_parquet`` reads
as one table. A run into a folder that already holds part of the same study computes only the
missing chunks; a folder made by a different study (or another tfd-fast version) is refused.
"""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path

import numba
import numpy as np
import pyarrow as pa
import pyarrow.compute  # noqa: F401  (pa.compute)
import pyarrow.parquet as pq

from tfd_fast import __version__
from tfd_fast.errors import RunError  # noqa: F401 (re-export)
from tfd_fast.run import table as _table
from tfd_fast.run.table import MANIFEST, EnvironmentFault, TableBusy, TableError, load_table, table_metadata  # noqa: F401 (re-export)  # noqa: F401 (re-export)
from tfd_fast.schema import (
    HISTORY_SCHEMA,
    MODE_FLOATS,
    MODE_SCHEMA,
    OUTPUT_FLOATS,  # noqa: F401
    PARAM_COLUMNS,
    schema_for,
)
from tfd_fast.solvers.hbm import hbm_sweep
from tfd_fast.solvers.ti import sweep, sweep_columns, time_history
from tfd_fast.studies.study import canonical

# the largest grid run() starts unless told otherwise (tfd run --max-points)
DEFAULT_MAX_POINTS = 10**8
# the longest omega line run() starts: a line is one task (continuation runs along it), held in
# its worker's memory until written, about 2.2 kB a point (216 MiB measured for 1e5 points)
MAX_LINE_POINTS = 10**5
# the calibration before a run: up to this many points of the first line
CALIBRATION_POINTS = 8
# a loky worker checks this often (s) whether the tfd process that started it is still there
WATCHDOG_SECONDS = 0.5
# the threads backend keeps this many lines per thread queued or running: enough that no thread
# waits while the parent writes a part, few enough that rows waiting for the rest of their chunk
# stay small
LINES_PER_THREAD = 4
BACKENDS = ("threads", "loky", "dask")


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
    chunks_repaired: int = 0


class Chunks(Sequence):
    """The chunks of a study, each made from its index on demand (no list of them is built)."""

    def __init__(self, n_lines, lines_per_chunk):
        self.n_lines, self.lines_per_chunk = n_lines, lines_per_chunk

    def __len__(self):
        return -(-self.n_lines // self.lines_per_chunk)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        i = i + len(self) if i < 0 else i
        if not 0 <= i < len(self):
            raise IndexError("chunk index out of range")
        a = i * self.lines_per_chunk
        return Chunk(i, a, min(a + self.lines_per_chunk, self.n_lines))


def chunks(study):
    """The fixed cut of the grid: whole omega lines, at least study.chunk_points points each."""
    return Chunks(study.n_lines, max(1, math.ceil(study.chunk_points / len(study.omega))))


def versions():
    """The versions a table was made with: the package, its code, numba, numpy, pyarrow and
    Python (a table's metadata; a changed code hash means the table is recomputed)."""
    return {
        "tfd_fast": __version__,
        "code": code_hash(),
        "numba": numba.__version__,
        "numpy": np.__version__,
        "pyarrow": pa.__version__,
        "python": sys.version.split()[0],
    }


@functools.lru_cache(maxsize=1)
def code_hash():
    """sha256 of tfd-fast's own source files: results of other code are never mixed in. Taken
    once a process (it reads every source file; a run asks for it four times), as the process
    runs the code it imported at its start."""
    h = hashlib.sha256()
    for path in source_files():
        h.update(str(path.relative_to(PACKAGE_ROOT)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


# the tfd_fast package (this file is tfd_fast/run/runner.py): every wing's sources count
PACKAGE_ROOT = Path(__file__).resolve().parents[1]


def source_files():
    """Every Python source of the tfd_fast package, sorted: what code_hash reads."""
    return sorted(PACKAGE_ROOT.rglob("*.py"))


def fingerprint(study):
    """What makes two runs the same: the parsed study (study.canonical: what changes numbers,
    not comments or layout) and the code."""
    h = hashlib.sha256()
    h.update(
        json.dumps(
            {"study": canonical(study), "tfd_fast": __version__, "code": code_hash()}, sort_keys=True
        ).encode()
    )
    return h.hexdigest()


def metadata(study):
    """Schema metadata: how the table was made."""
    return {
        "tfd_fast": json.dumps(
            {
                "study": study.name,
                "model": study.model,
                "methods": list(study.methods),
                "sweeps": list(study.sweeps),
                "solver": study.solver,
                "hbm": study.hbm,
                "history": study.history,
                "study_text": study.text,
                "study_file": study.path,
                "fingerprint": fingerprint(study),
                **(
                    {"structure": study.source.fingerprint(), "dof_names": list(study.source.layout.dofs)}
                    if study.source is not None
                    else {}
                ),
                "versions": versions(),
            }
        )
    }


def _history_line(study, index):
    """Time histories from rest for one line, every ``every``-th grid point."""
    cols = {name: [] for name in HISTORY_SCHEMA.names}
    periods, every = study.history["periods"], study.history["every"]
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
    return cols


def _mode_line(model, amps, H, mode, response="blade"):
    """The MODE_FLOATS and status columns of one line; a mode that cannot be started (it does
    not move the blade, say) gives rows of NaN with status no_mode and the reason."""
    from tfd_fast.design.synthesis import mode_peak
    from tfd_fast.solvers.modes import nonlinear_mode

    n = len(amps)
    try:
        nm = nonlinear_mode(model, amps, harmonics=H, mode=mode, response=response)
    except (ValueError, RuntimeError) as e:
        out = {name: [math.nan] * n for name in MODE_FLOATS}
        out.update(
            amp=list(amps),
            always_stuck=[False] * n,
            converged=[False] * n,
            iterations=[0] * n,
            coefficients=[None] * n,
            status=["no_mode"] * n,
            message=[str(e)] * n,
        )
        return out
    try:
        pk = mode_peak(nm)
        peak = (pk.amp, pk.omega)
    except (RuntimeError, ValueError):  # no force, or the refinement left the curve
        peak = (math.nan, math.nan)
    tuner = nm.amps_dof[:, 1] if nm.amps_dof.shape[1] > 1 else np.full(n, np.nan)
    out = {
        "amp": nm.amps,
        "omega": nm.omega,
        "xi": nm.xi,
        "damping_ratio": nm.damping_ratio,
        "e_friction": nm.e_friction,
        "e_viscous": nm.e_viscous,
        "stick_fraction": nm.stick_fractions.mean(axis=1),
        "amp_peak": nm.amps_dof[:, nm.model.response],
        "amp_blade": nm.amps_dof[:, 0],  # DOF 0 of the paper's models
        "amp_tuner": tuner,
        "peak_amp": np.full(n, peak[0]),
        "peak_omega": np.full(n, peak[1]),
        "residual": nm.residual,
        "always_stuck": nm.always_stuck,
        "converged": nm.converged,
        "iterations": nm.iterations,
        "status": nm.status,
        "message": nm.message,
    }
    cols = {k: list(np.asarray(v).tolist()) for k, v in out.items()}
    flat = nm.coefficients.reshape(n, -1)
    cols["coefficients"] = [row.tolist() if ok else None for row, ok in zip(flat, nm.converged)]
    return cols


def _mode_line_columns(study, index):
    """The nonlinear mode of one line: its curve over the amp axis."""
    cols = {name: [] for name in MODE_SCHEMA.names}
    H = study.hbm["harmonics"]
    n = len(study.omega)
    line = study.line(index)
    mode = int(line.params.get("mode", 1))
    response = line.params.get("response", "blade")
    rows = _mode_line(study.model_for(line.params), study.omega, H, mode, response)
    for name, value in (
        ("study", study.name),
        ("model", study.model),
        ("method", "mode"),
        ("case", line.case),
        ("mode", mode),
        ("response", response),
        ("harmonics", H),
    ):
        cols[name] += [value] * n
    for name in PARAM_COLUMNS[:-1]:
        cols[name] += [line.params.get(name)] * n
    for name, values in rows.items():
        cols[name] += values
    return cols


# the table columns of a steady state that are its own outputs (not the line's keys)
_OUTPUTS = OUTPUT_FLOATS + (
    "always_stuck",
    "stable",
    "converged",
    "periods",
    "steps_per_period",
    "harmonics",
    "coefficients",
    "status",
    "message",
)


def _steady_line(study, index, stop=None):
    """The steady states of one line (None if ``stop`` ended it). Time integration of the
    paper's models goes from the kernel's arrays to the columns (steady.sweep_columns); hbm and
    model structure (its extra columns) go through a SteadyState per point."""
    line = study.line(index)
    model = study.model_for(line.params)
    n = len(study.omega)
    params = line.params if study.source is None else study.source.paper_columns(model, line.params)
    cols = {
        "study": _Same(study.name, n),
        "model": _Same(study.model, n),
        "method": _Same(line.method, n),
        "sweep": _Same(line.sweep, n),
        "case": _Same(line.case, n),
        **{name: _Same(params.get(name), n) for name in PARAM_COLUMNS[:-1]},
    }
    if line.method == "ti" and study.source is None:
        out = sweep_columns(model, _omega_array(study.omega), direction=line.sweep, stop=stop, **study.solver)
        if out is None:
            return None
        cols.update(out)
    else:
        _result_columns(study, line, model, cols)
    return cols


@functools.lru_cache(maxsize=8)
def _omega_array(omega):
    """A study's omega axis as a float64 array, made once (not once a line); read-only, as
    every thread shares it."""
    w = np.array(omega, dtype=np.float64)
    w.flags.writeable = False
    return w


def _output(result, name):
    """A steady state's value in the column ``name`` (the coefficients flattened, DOF-major)."""
    value = getattr(result, name)
    return value.ravel().tolist() if name == "coefficients" and value is not None else value


def _result_columns(study, line, model, cols):
    """The output columns of one line from a SteadyState per point, into ``cols``."""
    if line.method == "hbm":
        results = hbm_sweep(
            model,
            study.omega,
            harmonics=study.hbm["harmonics"],
            direction=line.sweep,
            tol=study.hbm["tol"],
            stability=True,
        )
    else:
        results = sweep(model, study.omega, direction=line.sweep, **study.solver)
    cols["omega"] = [r.omega for r in results]
    for r in results:
        extra = {} if study.source is None else study.source.extra_columns(model, line.params, r)
        for name in _OUTPUTS:
            cols.setdefault(name, []).append(extra.pop(name) if name in extra else _output(r, name))
        for name, value in extra.items():
            cols.setdefault(name, []).append(value)


def line_columns(study, index, stop=None):
    """The columns of omega line ``index`` (a dict: name -> list or array; None if the
    threading.Event ``stop`` ended the line early)."""
    if study.history:
        return _history_line(study, index)
    if study.methods == ("mode",):
        return _mode_line_columns(study, index)
    return _steady_line(study, index, stop)


@dataclass(frozen=True)
class _Same:
    """A line's column that holds one value on all its n rows (a parameter, the sweep)."""

    value: object
    n: int


def _join(study, lines):
    """One chunk's pyarrow Table from its lines' columns (lists, arrays or _Same), in line
    order: one conversion a column for the whole chunk, not one a line (each costs a few
    microseconds), and a _Same column from its values alone, not a Python object a row."""
    schema = (
        HISTORY_SCHEMA if study.history else MODE_SCHEMA if study.methods == ("mode",) else schema_for(study)
    )
    cols = {}
    for name in schema.names:
        parts = [line[name] for line in lines]
        if all(isinstance(part, np.ndarray) for part in parts):
            cols[name] = np.concatenate(parts)
        elif all(isinstance(part, _Same) for part in parts):
            rows = np.repeat(np.arange(len(parts)), [part.n for part in parts])
            cols[name] = pa.array([part.value for part in parts], type=schema.field(name).type).take(rows)
        else:
            cols[name] = list(
                itertools.chain.from_iterable(
                    part.tolist()
                    if isinstance(part, np.ndarray)
                    else [part.value] * part.n
                    if isinstance(part, _Same)
                    else part
                    for part in parts
                )
            )
    return pa.Table.from_pydict(cols, schema=schema)


def compute_chunk(study, chunk):
    """Rows of one chunk as a pyarrow Table (runs in a worker): its lines' rows, in order."""
    return _join(study, [line_columns(study, i) for i in range(chunk.first_line, chunk.stop_line)])


def _part_name(index):
    return f"part-{index:06d}.parquet"


def _write_atomic(path, write):
    tmp = path.with_name("." + path.name + ".tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    except OSError as e:
        try:
            tmp.unlink(missing_ok=True)
        except OSError:
            pass
        raise _table.fault("write", path, e) from None
    except BaseException:
        # an interrupt (Ctrl-C reaches the parent, which writes the parts) mid-write: no
        # half-written part is left behind; the chunk is computed again on resume
        tmp.unlink(missing_ok=True)
        raise


@dataclass
class _Folder:
    """A locked table folder; ``created``: this run made it (and --out, if ``created_out``)."""

    table: Path
    lock: _table.TableLock
    created: bool
    created_out: bool

    def close(self, failed=False):
        """Release the lock; after a failure that left no part, remove what this run made."""
        empty = failed and self.created and not _table.part_indices(self.table)
        if empty:
            for p in self.table.iterdir():
                if _table.TFD_FILE.fullmatch(p.name) and p.name != _table.LOCK:
                    p.unlink(missing_ok=True)
        self.lock.release(remove=empty)
        if empty:
            for folder in (self.table, self.table.parent) if self.created_out else (self.table,):
                try:
                    folder.rmdir()
                except OSError:
                    break  # not empty: another run is starting in it


def _open_table_dir(study, out, fresh):
    """Lock ``<out>/<study>.parquet`` (made if missing) and check that it holds this study."""
    out = Path(out)
    table = out / f"{study.name}.parquet"
    if out.exists() and not out.is_dir():
        raise EnvironmentFault(f"--out {out} is a file, not a folder")
    if table.exists() and not table.is_dir():
        raise RunError(f"{table} is a file, not a tfd table folder: move it away or choose another --out")
    folder = _Folder(table, _table.TableLock(table), not table.exists(), not out.exists())
    try:
        folder.lock.acquire()
    except OSError as e:
        raise _table.fault("create" if folder.created else "lock", table, e) from None
    try:
        _check_table_dir(study, table, fresh)
    except BaseException:
        folder.close(failed=True)
        raise
    return folder


def _check_table_dir(study, table, fresh):
    fp = fingerprint(study)
    try:
        if fresh:
            foreign = _table.foreign_files(table)
            if foreign:
                raise RunError(
                    f"{table} holds files tfd did not write ({', '.join(foreign[:3])}"
                    f"{', ...' if len(foreign) > 3 else ''}); --fresh deletes only "
                    "tfd's own files: move those away first"
                )
            _table.delete_own_files(table)
        manifest = _table.read_manifest(table)
        if manifest is None and set(os.listdir(table)) - {_table.LOCK}:
            if _table.foreign_files(table):
                raise RunError(
                    f"{table} is not a tfd table (no {MANIFEST} in it): refusing to "
                    "write into it; move it away or choose another --out"
                )
            raise RunError(
                f"{table} holds parts without a {MANIFEST}; refusing to mix them "
                "(use --fresh to start afresh)"
            )
        if manifest is None:
            _write_atomic(
                table / MANIFEST,
                lambda p: p.write_text(
                    json.dumps(
                        {
                            "fingerprint": fp,
                            "format": _table.MANIFEST_FORMAT,
                            "study": study.name,
                            "tfd_fast": __version__,
                        },
                        indent=1,
                    )
                ),
            )
        elif manifest.get("format") != _table.MANIFEST_FORMAT:
            raise RunError(
                f"{table} was made by an older tfd-fast (it fingerprinted the study's "
                "text); refusing to mix them (use --fresh to start afresh)"
            )
        elif manifest.get("fingerprint") != fp:
            raise RunError(
                f"{table} holds results of a different study or tfd-fast code; "
                "refusing to mix them (use --fresh to start afresh)"
            )
        for stale in table.glob(".*.tmp"):
            if _table.TFD_FILE.fullmatch(stale.name):
                stale.unlink()  # a write that a kill interrupted
    except OSError as e:
        raise _table.fault("use", table, e) from None


def _check_part(study, path, chunk, fp):
    """(None, not-converged count) for a sound part; (why it is not, 0) otherwise."""
    try:
        if path.stat().st_size == 0:
            return "empty (zero bytes)", 0
        meta = pq.read_metadata(path)
        info = json.loads((meta.metadata or {}).get(b"tfd_fast", b"{}"))
        if info.get("fingerprint") != fp:
            return "made by another study or tfd-fast code", 0
        expected = (chunk.stop_line - chunk.first_line) * len(study.omega)
        if study.history:
            return None, 0
        if meta.num_rows != expected:
            return f"holds {meta.num_rows} rows, not {expected}", 0
        conv = pq.read_table(path, columns=["converged"]).column(0)
        return None, _count_not_converged(conv)
    except (OSError, ValueError, KeyError, pa.ArrowException) as e:
        first = str(e).splitlines()[0] if str(e) else type(e).__name__
        return f"unreadable ({first})", 0


def _sound_parts(study, table, all_chunks, log):
    """{chunk index: not-converged count} of the parts a resume can keep, and how many were
    damaged (truncated, zero bytes, unreadable: deleted, so their chunks are computed again)."""
    fp = fingerprint(study)
    done, damaged = {}, 0
    for index, path in sorted(_table.part_indices(table).items()):
        if index >= len(all_chunks):
            continue
        why, not_converged = _check_part(study, path, all_chunks[index], fp)
        if why is None:
            done[index] = not_converged
            continue
        damaged += 1
        log(f"{path} is damaged: {why}; its chunk is computed again")
        try:
            path.unlink()
        except OSError as e:
            raise _table.fault("delete the damaged part", path, e) from None
    return done, damaged


def _warm_up(study):
    """Compile (or load) the kernels once in the parent, before workers read the cache."""
    line = study.line(0)
    model = study.model_for(line.params)
    if study.methods == ("mode",):
        _mode_line(model, study.omega[:2], study.hbm["harmonics"], 1)
        return
    # only the methods the study runs: a time-integration point of a stiff FE model costs
    # minutes (steps follow its highest mode) where its harmonic balance costs milliseconds
    if "ti" in study.methods or study.history:
        sweep(model, study.omega[:1], max_periods=2)
    if "hbm" in study.methods:
        hbm_sweep(model, study.omega[:1], harmonics=study.hbm["harmonics"], max_iter=1)


def _calibrate(study):
    """(seconds per grid point, points timed): a short sweep of the first line of each method
    (a time history: one point), weighted by the methods' shares of the grid."""
    k = min(CALIBRATION_POINTS, len(study.omega))
    omegas = study.omega[:k]
    costs, timed = [], 0
    for j, method in enumerate(study.methods):
        line = study.line(j * study.lines_per_method * len(study.sweeps))
        model = study.model_for(line.params)
        t = time.perf_counter()
        if study.history:
            time_history(
                model, omegas[0], study.history["periods"], steps_per_period=study.solver["steps_per_period"]
            )
            n = 1
        elif method == "hbm":
            n = len(hbm_sweep(model, omegas, harmonics=study.hbm["harmonics"], tol=study.hbm["tol"]))
        else:
            n = len(sweep(model, omegas, **study.solver))
        costs.append((time.perf_counter() - t) / n)
        timed += n
    return sum(costs) / len(costs), timed


def _duration(seconds):
    if seconds < 120:
        return f"{seconds:.2g} s" if seconds < 10 else f"{seconds:.0f} s"
    return f"{seconds / 60:.0f} min" if seconds < 7200 else f"{seconds / 3600:.1f} h"


def _check_size(study, max_points):
    n = study.n_points
    if n > max_points:
        raise RunError(
            f"{study.name}: {n:,} points ({study.n_lines:,} lines of "
            f"{len(study.omega):,} omegas) is above the limit of {int(max_points):,} "
            f"points; raise it with --max-points {n} (max_points= in Python) if you "
            "mean it"
        )
    if len(study.omega) > MAX_LINE_POINTS:
        raise RunError(
            f"{study.name}: omega has {len(study.omega):,} points, above the "
            f"{MAX_LINE_POINTS:,} of one line (a line is computed in one piece, "
            "about 2 kB a point in memory): use a coarser omega step, or split the "
            "omega range into several studies"
        )


def _dask_client(jobs, backend, scheduler):
    """A Dask client for the dask backend (None for the others): the given scheduler, or a local
    one."""
    if backend != "dask":
        return None
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise RunError("the dask backend needs dask.distributed: pip install 'tfd-fast[dask]'") from None
    if scheduler:
        try:
            return Client(scheduler)
        except (OSError, TimeoutError) as e:
            first = str(e).splitlines()[0] if str(e) else type(e).__name__
            raise EnvironmentFault(f"cannot reach the Dask scheduler at {scheduler}: {first}") from None
    return Client(LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True, dashboard_address=None))


def _close_client(client):
    if client is not None:
        cluster = getattr(client, "cluster", None)
        client.close()
        if cluster is not None:
            cluster.close()


def run(
    study,
    out="results",
    *,
    jobs=None,
    backend="threads",
    scheduler=None,
    fresh=False,
    progress=None,
    max_points=DEFAULT_MAX_POINTS,
    log=None,
):
    """Run ``study`` into ``<out>/<study>.parquet``; resumes where an earlier run stopped.

    jobs: threads or worker processes (default: the core count). backend: "threads" (this
    machine, in this process), "loky" (this machine, worker processes) or "dask"
    (``scheduler`` = "tcp://HOST:PORT" of a running cluster; a local cluster without it). The
    table is the same, bit for bit, for every backend and job count.
    progress: a callable(points_done, points_total) or None. max_points: a larger grid is
    refused (RunError). log: a callable(line) for one-line notices (the plan with its time
    estimate, damaged parts recomputed), or None.

    Raises RunError (bad input, a table of another study), TableBusy (another run holds the
    table), EnvironmentFault (the folder cannot be written, the disk is full, the scheduler
    is out of reach). Finished chunks are always kept; a run that failed before its first chunk
    leaves no folder behind.
    """
    t0 = time.perf_counter()
    jobs = jobs or os.cpu_count() or 1
    if backend not in BACKENDS:
        raise RunError(f"unknown backend {backend!r}, expected one of {', '.join(BACKENDS)}")
    _check_size(study, max_points)
    folder = _open_table_dir(study, out, fresh)
    try:
        summary = _run_in(folder.table, study, jobs, backend, scheduler, progress, log or (lambda line: None))
    except BaseException:
        folder.close(failed=True)
        raise
    folder.close()
    return RunSummary(**{**summary, "seconds": time.perf_counter() - t0})


def _run_in(table, study, jobs, backend, scheduler, progress, log):
    all_chunks = chunks(study)
    done, damaged = _sound_parts(study, table, all_chunks, log)
    points_total = study.n_points
    points_done = sum(_chunk_points(study, i, all_chunks) for i in done)
    if progress:
        progress(points_done, points_total)
    n_todo = len(all_chunks) - len(done)
    not_converged, computed = sum(done.values()), 0
    if n_todo:
        client = _dask_client(jobs, backend, scheduler)
        try:
            _warm_up(study)
            # a thread takes one line at a time, a worker process one chunk
            tasks = (points_total - points_done) // len(study.omega) if backend == "threads" else n_todo
            _log_plan(
                study, all_chunks, points_total - points_done, tasks, jobs if client is None else client, log
            )
            meta = metadata(study)
            todo = (c for c in all_chunks if c.index not in done)
            compute = (
                _compute_threads(study, todo, jobs)
                if backend == "threads"
                else _compute(study, todo, jobs, backend)
            )
            with closing(compute) as finished:  # an interrupt anywhere stops the workers
                for index, rows in finished:
                    _write_part(table, index, rows, meta, computed + len(done))
                    computed += 1
                    points_done += _chunk_points(study, index, all_chunks)
                    if "converged" in rows.column_names:
                        not_converged += _count_not_converged(rows.column("converged"))
                    if progress:
                        progress(points_done, points_total)
        finally:
            _close_client(client)
    return dict(
        table=table,
        points=points_total,
        not_converged=not_converged,
        chunks_computed=computed,
        chunks_reused=len(done),
        chunks_repaired=damaged,
    )


def _log_plan(study, all_chunks, points_todo, tasks, workers, log):
    """One line before the work: the grid's size and the time a short calibration predicts."""
    if not isinstance(workers, int):  # a Dask client: the cluster's workers
        workers = len(workers.scheduler_info().get("workers", {})) or 1
    per_point, timed = _calibrate(study)
    workers = min(workers, tasks)
    log(
        f"{study.name}: {study.n_points:,} points in {len(all_chunks):,} chunks, "
        f"{points_todo:,} to compute on {workers} worker(s): about "
        f"{_duration(per_point * points_todo / workers)} (from {timed} calibration points)"
    )


# how often a threaded run looks for a Ctrl-C while its threads compute (seconds)
INTERRUPT_POLL_SECONDS = 0.1


def _compute(study, todo, jobs, backend):
    """(chunk index, rows) for each chunk of ``todo``, in the order they finish."""
    import joblib

    parent = os.getpid() if backend == "loky" else None
    # joblib registers its dask backend only through parallel_config
    with joblib.parallel_config(backend=backend):
        parallel = joblib.Parallel(n_jobs=jobs, return_as="generator_unordered")
        return parallel(joblib.delayed(_compute_indexed)(study, c, parent) for c in todo)


def _compute_threads(study, todo, jobs):
    """(chunk index, rows) for each chunk of ``todo`` as its rows are complete, from ``jobs``
    threads of this process (the kernels release the GIL). A task is one line, not one chunk,
    so every thread is busy until the last lines; a chunk's rows are its lines' in line order,
    as compute_chunk's. Closing the generator (an interrupt, an error) stops the threads: each
    ends its line within steady.SWEEP_BLOCK points (time integration; other lines run to their
    end) and is joined before this returns.

    Ctrl-C (SIGINT, in the main thread) only asks: it is raised as KeyboardInterrupt here,
    between waits. Raised where the signal lands, it could land inside concurrent.futures'
    wait while that holds a future's lock, and the pool's shutdown then waited for ever (one
    interrupted run in three, under load)."""
    lines = ((c, i) for c in todo for i in range(c.first_line, c.stop_line))
    stop = threading.Event()
    interrupted = threading.Event()
    held = {}  # chunk index -> {line index: its columns} of the chunks not complete yet

    def on_sigint(signum, frame):
        interrupted.set()
        stop.set()

    # in the main thread, where Ctrl-C is not ignored (a background job's is)
    main = threading.current_thread() is threading.main_thread()
    previous = signal.getsignal(signal.SIGINT) if main else signal.SIG_IGN
    if previous is not signal.SIG_IGN:
        signal.signal(signal.SIGINT, on_sigint)
        if previous is None:  # installed outside Python: put Python's back after
            previous = signal.default_int_handler
    try:
        with ThreadPoolExecutor(jobs, thread_name_prefix="tfd-line") as pool:
            running = {}

            def submit():
                for c, i in itertools.islice(lines, jobs * LINES_PER_THREAD - len(running)):
                    running[pool.submit(line_columns, study, i, stop)] = (c, i)

            try:
                submit()
                while running:
                    if interrupted.is_set():
                        raise KeyboardInterrupt
                    done, _ = wait(running, timeout=INTERRUPT_POLL_SECONDS, return_when=FIRST_COMPLETED)
                    if interrupted.is_set():
                        # a line that saw the stop ended without its columns (None)
                        raise KeyboardInterrupt
                    complete = []
                    for f in done:
                        c, i = running.pop(f)
                        got = held.setdefault(c.index, {})
                        got[i] = f.result()
                        if len(got) == c.stop_line - c.first_line:
                            del held[c.index]
                            complete.append((c.index, _join(study, [got[j] for j in sorted(got)])))
                    submit()
                    yield from complete
                if interrupted.is_set():
                    raise KeyboardInterrupt
            finally:
                stop.set()
                for f in running:
                    f.cancel()
    finally:
        if previous is not signal.SIG_IGN:
            signal.signal(signal.SIGINT, previous)


def _write_part(table, index, rows, meta, kept):
    rows = rows.replace_schema_metadata(meta)
    # dictionary encoding only where values repeat (the string columns): tried on the float
    # columns too, it is work the main thread does while the workers compute
    strings = [f.name for f in rows.schema if pa.types.is_string(f.type)]
    try:
        _write_atomic(table / _part_name(index), lambda p: pq.write_table(rows, p, use_dictionary=strings))
    except EnvironmentFault as e:
        if kept:
            raise EnvironmentFault(
                f"{e}; the {kept} chunks finished before are kept: run the same command again to resume"
            ) from None
        raise


def _chunk_points(study, index, all_chunks):
    """Grid points (not rows: a time history has many) of chunk ``index``."""
    c = all_chunks[index]
    return (c.stop_line - c.first_line) * len(study.omega)


def _compute_indexed(study, chunk, parent=None):
    _watch_parent(parent)
    return chunk.index, compute_chunk(study, chunk)


_watched_parent = None


def _watch_parent(parent):
    """In a loky worker, a child of the tfd process ``parent``: end this process within
    WATCHDOG_SECONDS of the parent's end, however it ended (after a kill -9 of the parent,
    loky's workers would otherwise compute on for minutes). Nothing in the parent itself
    (--jobs 1) or in a Dask worker (not our child)."""
    global _watched_parent
    if parent is None or _watched_parent == parent or os.getppid() != parent:
        return
    _watched_parent = parent

    def watch():
        while os.getppid() == parent:
            time.sleep(WATCHDOG_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="tfd-watch-parent", daemon=True).start()


def _count_not_converged(column):
    return int(len(column) - pa.compute.sum(column).as_py()) if len(column) else 0
