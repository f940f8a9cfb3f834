"""Where the kernels' compiled machine code is kept: a folder named by their sources (issue 25).

numba's ``cache=True`` checks only the source file of the function it loads: a kernel that
inlined a callee from another file keeps the callee's old machine code after that file changes
(a stale "division by zero" from an old poly_root was seen). Here every kernel's cache lives in
a folder named by a hash of every source the kernels compile from (all of ``_kernels/``, and
``schema.py``, whose names they read), numba's version and Python's: an edit anywhere makes a
new folder, so a compiled kernel is reused only by the exact sources it came from.

The folder is ``$NUMBA_CACHE_DIR/tfd-fast-<key>`` where that variable is set, else
``_kernels/__pycache__/tfd-fast-<key>``, else (a read-only install) the user's cache folder.
``install()`` puts the locator in front of numba's own; it runs on the first import of a kernel
module (``_kernels/__init__.py``), before any kernel is decorated.
"""

import functools
import glob
import hashlib
import os
import sys
from pathlib import Path

import numba
from numba.core import caching

KERNELS = Path(__file__).resolve().parent
# the files the kernels' machine code depends on
SOURCES = (*sorted(KERNELS.glob("*.py")), KERNELS.parent / "schema.py")
# numba renamed its locator classes (no leading underscore) in 0.61
_InTree = getattr(caching, "InTreeCacheLocator", None) or caching._InTreeCacheLocator
_Impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl


@functools.lru_cache(maxsize=1)
def source_key() -> str:
    """A hash of every kernel source, numba's version and Python's (16 hex digits)."""
    h = hashlib.sha256()
    h.update(f"numba {numba.__version__}, python {sys.version}".encode())
    for path in SOURCES:
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _candidates():
    """The cache folders to try, in order (the first that can be written is used)."""
    name = f"tfd-fast-{source_key()}"
    if numba.config.CACHE_DIR:
        return [os.path.join(numba.config.CACHE_DIR, name)]
    user = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return [str(KERNELS / "__pycache__" / name), os.path.join(user, "tfd-fast", name)]


@functools.lru_cache(maxsize=1)
def cache_dir() -> str | None:
    """The writable folder of this source key, or None (numba then compiles without a cache)."""
    for path in _candidates():
        try:
            os.makedirs(path, exist_ok=True)
            probe = os.path.join(path, f".probe-{os.getpid()}")
            open(probe, "w").close()
            os.remove(probe)
            return path
        except OSError:
            continue
    return None


def is_compiled(module: str, function: str) -> bool:
    """Whether the kernel ``function`` of ``_kernels/<module>.py`` has machine code in this
    source key's folder (a first run compiles it)."""
    folder = cache_dir()
    return folder is not None and bool(glob.glob(os.path.join(folder, f"{module}.{function}-*.nbi")))


class KernelCacheLocator(_InTree):
    """numba's in-tree locator, pointed at the folder of the kernels' source key; only for
    functions defined in ``_kernels/`` (a user's own numba code keeps numba's locators)."""

    def __init__(self, py_func, py_file):
        super().__init__(py_func, py_file)
        self._cache_path = cache_dir()

    @classmethod
    def from_function(cls, py_func, py_file):
        if Path(py_file).resolve().parent != KERNELS or cache_dir() is None:
            return None
        return super().from_function(py_func, py_file)


def install():
    """Put KernelCacheLocator first among numba's cache locators (once)."""
    if KernelCacheLocator not in _Impl._locator_classes:
        _Impl._locator_classes.insert(0, KernelCacheLocator)
