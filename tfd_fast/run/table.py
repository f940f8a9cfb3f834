"""The table folder ``<out>/<study>.parquet`` on disk: its lock, its manifest, its parts, and
reading a table and its metadata back (no numba, no physics: plots and reports read this).

Only one run works on a table at a time: the OS file lock (``fcntl.flock``) on ``_tfd.lock`` in
the folder. The kernel releases it when the holding process ends, however it ends (kill -9
included), so a stale lock never blocks; the file's text (pid, host, start time) only names the
holder in the refusal. tfd deletes only the files it writes (``TFD_FILE``); a folder that holds
anything else is never emptied by ``--fresh``.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import re
import socket
import time
from pathlib import Path
from typing import TYPE_CHECKING

import pyarrow.parquet as pq

from tfd_fast.errors import EnvironmentFault, TableBusy, TableError  # noqa: F401 (re-export)

if TYPE_CHECKING:
    import pandas as pd

MANIFEST = "_tfd_manifest.json"
LOCK = "_tfd.lock"
# the manifest's format: 2 fingerprints the parsed study (1, unnamed, fingerprinted its text)
MANIFEST_FORMAT = 2
PART = re.compile(r"part-(\d{6})\.parquet")
# every name tfd writes into a table folder: parts, their temporary files, manifest, lock
TFD_FILE = re.compile(r"\.?part-\d{6}\.parquet(\.tmp)?|\.?_tfd_manifest\.json(\.tmp)?|_tfd\.lock")


def fault(action, path, err):
    """An EnvironmentFault from an OSError, in one line."""
    reason = err.strerror or str(err)
    return EnvironmentFault(
        f"cannot {action} {path}: {reason} (errno {err.errno}"
        f"{', ' + errno.errorcode[err.errno] if err.errno in errno.errorcode else ''})"
    )


class TableLock:
    """The exclusive lock of one table folder, held from ``acquire`` to ``release``."""

    def __init__(self, table: Path):
        self.path = table / LOCK
        self.fd = None

    def acquire(self):
        """Take the lock at once or raise TableBusy naming the holder. The folder may vanish
        between open and lock (a run that computed nothing removes it): then try again."""
        while True:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except FileNotFoundError:
                continue
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 1000, 0).decode(errors="replace").strip()
                os.close(fd)
                raise TableBusy(
                    f"{self.path.parent} is in use by another tfd run "
                    f"({_describe(holder)}); wait for it to finish, or stop it "
                    "(its finished chunks are kept) and run again"
                ) from None
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # we locked a file that was removed meanwhile
        self.fd = fd
        note = json.dumps(
            {
                "pid": os.getpid(),
                "host": socket.gethostname(),
                "started": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
            }
        )
        os.ftruncate(fd, 0)
        os.pwrite(fd, note.encode() + b"\n", 0)

    def release(self, remove=False):
        """Let go of the lock (removing the lock file first if ``remove``)."""
        if self.fd is None:
            return
        if remove:
            self.path.unlink(missing_ok=True)
        os.close(self.fd)
        self.fd = None


def _describe(holder):
    try:
        h = json.loads(holder)
        return f"pid {h['pid']} on {h['host']}, started {h['started']}"
    except (ValueError, KeyError, TypeError):
        return "it has not written its name yet"


def foreign_files(table: Path):
    """Names in the table folder that tfd did not write, sorted."""
    return sorted(p.name for p in table.iterdir() if not TFD_FILE.fullmatch(p.name) or p.is_dir())


def delete_own_files(table: Path):
    """--fresh: delete tfd's parts, temporary files and manifest (not the lock: it is held)."""
    for p in table.iterdir():
        if TFD_FILE.fullmatch(p.name) and p.name != LOCK and p.is_file():
            p.unlink()


def read_manifest(table: Path):
    """The manifest as a dict, or None if there is none (or it is unreadable)."""
    try:
        return json.loads((table / MANIFEST).read_text())
    except (OSError, ValueError):
        return None


def part_indices(table: Path):
    """{chunk index: path} of the part files in the folder."""
    out = {}
    for p in table.glob("part-*.parquet"):
        m = PART.fullmatch(p.name)
        if m:
            out[int(m.group(1))] = p
    return out


def table_metadata(path: str | os.PathLike[str]) -> dict:
    """How a table was made: the ``tfd_fast`` schema metadata of a table file or folder.

    Parameters
    ----------
    path : str or path-like
        A table's Parquet file, or its folder ``<out>/<study>.parquet`` (read from its first
        part file, else from the first Parquet file beneath it).

    Returns
    -------
    dict
        The metadata (study, model, methods, sweeps, solver, study_text, versions, ...); {} if
        absent.

    Raises
    ------
    FileNotFoundError
        When the folder holds no Parquet file.
    """
    path = Path(path)
    first = path if path.is_file() else min(path.glob("part-*.parquet"), default=None)
    if first is None:
        first = min(path.rglob("*.parquet"), default=None)
    if first is None:
        raise FileNotFoundError(f"{path}: no Parquet file in it")
    meta = pq.read_schema(first).metadata or {}
    return json.loads(meta[b"tfd_fast"]) if b"tfd_fast" in meta else {}


def load_table(results: str | os.PathLike[str], study: str) -> pd.DataFrame:
    """The table ``<results>/<study>.parquet`` as a DataFrame.

    Parameters
    ----------
    results : str or path-like
        The results folder (``--out`` of tfd run) that holds the table.
    study : str
        The study's name: its table is ``<results>/<study>.parquet``.

    Returns
    -------
    pandas.DataFrame
        The table.

    Raises
    ------
    FileNotFoundError
        When the table is missing: an error that says which study to run to make it.
    """
    import pandas as pd

    path = Path(results) / f"{study}.parquet"
    if not path.exists():
        raise FileNotFoundError(
            f"{path} is missing: run `tfd run studies/{study}.yaml --out "
            f"{results}` (or `make paper` for the paper's tables)"
        )
    return pd.read_parquet(path)
