"""A word while the kernels compile, and compiling them ahead of use (issue 25).

The first call of a solver with no machine code for the current kernel sources (see
_kernels/_cache.py) compiles its kernels first. ``announce`` says so once a process, through the
``tfd_fast`` logger, which writes to stderr unless the user configured it otherwise: the CLI and a
notebook show "tfd: compiling the time-integration kernels, first run only, about N s".
``warmup`` compiles every kernel ahead of use (``tfd warmup``).
"""

from __future__ import annotations

import logging
import sys

from tfd_fast._kernels import _cache

LOG = logging.getLogger("tfd_fast")

# what each solver compiles: its name in the message, the entry kernels (module, function)
# whose cached machine code means the rest is cached too, and about the seconds its first call
# compiles for with an empty cache on the project's 2-core machine (tfd warmup, the two groups
# in two processes at once: the time-integration group 66 s, the harmonic-balance and mode
# group 43 s; the time-history kernels compile with the first group). An entry must be compiled
# on its own (not inline="always"), or the message would say "compiling" on every run
KERNELS = {
    "ti": ("time-integration", (("sweep", "sweep_rows"),), 70),
    "history": ("time-history", (("history", "time_history"),), 10),
    "hbm": ("harmonic-balance", (("hbm", "newton"),), 40),
    "modes": ("nonlinear-mode", (("modes", "newton"),), 15),
}
_announced = set()


class _Stderr(logging.StreamHandler):
    """A handler that writes to whatever sys.stderr is when it writes (pytest and notebooks
    replace it after import)."""

    def __init__(self):
        super().__init__()
        self.setFormatter(logging.Formatter("tfd: %(message)s"))

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):  # StreamHandler.__init__ sets it; the property always reads stderr
        pass


def _shown_by_default():
    """The tfd_fast logger says INFO on stderr unless the application set up logging."""
    if not LOG.handlers and not logging.getLogger().handlers:
        LOG.addHandler(_Stderr())
        LOG.setLevel(logging.INFO)
        LOG.propagate = False


def _compile(kind):
    """Call every solver of one kind once on small models, so that its kernels compile (in
    a worker process); returns kind."""
    import tfd_fast as tfd
    from tfd_fast.system.examples import cantilever_blade

    _announced.update(KERNELS)  # the progress bar says what compiles
    blade = tfd.OneDof(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_n0=1.0, mu_gamma=0.1)
    structure = cantilever_blade()  # 3 DOFs: the harmonic balance through the contacts
    if kind == "ti":
        tfd.steady_state(blade, 0.98)
        tfd.sweep(blade, [0.97, 0.98])
        tfd.time_history(blade, 0.98, 1)
    else:
        tfd.hbm(blade, 0.98)
        tfd.hbm(structure, 1.0, harmonics=3)
        tfd.hbm_branch(blade, 0.95, 1.0)
        tfd.nonlinear_mode(blade, [0.5, 1.0])
    return kind


def warmup(jobs=2, progress=True) -> float:
    """Compile every kernel ahead of use: the time-integration and the harmonic-balance (and
    mode) kernels, in ``jobs`` processes at once; a progress bar on stderr. Returns the
    seconds taken (about 0 where everything was compiled already)."""
    import time
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from tqdm import tqdm

    t0 = time.perf_counter()
    groups = {"ti": ("ti", "history"), "hbm": ("hbm", "modes")}
    todo = [
        g
        for g, kinds in groups.items()
        if not all(_cache.is_compiled(m, f) for k in kinds for m, f in KERNELS[k][1])
    ]
    with tqdm(
        total=len(todo),
        desc="tfd: compiling kernels",
        unit="group",
        disable=not (progress and todo),
        file=sys.stderr,
    ) as bar:
        if jobs > 1 and len(todo) > 1:
            with ProcessPoolExecutor(min(jobs, len(todo))) as pool:
                for done in as_completed([pool.submit(_compile, g) for g in todo]):
                    bar.set_postfix_str(done.result())
                    bar.update()
        else:
            for g in todo:
                bar.set_postfix_str(_compile(g))
                bar.update()
    return time.perf_counter() - t0


def announce(kind):
    """Say once a process that the ``kind`` kernels (a key of KERNELS) are about to compile,
    if their machine code for the current sources is not in the cache."""
    if kind in _announced:
        return
    _announced.add(kind)
    what, entries, seconds = KERNELS[kind]
    if all(_cache.is_compiled(module, function) for module, function in entries):
        return
    _shown_by_default()
    LOG.info(f"compiling the {what} kernels, first run only, about {seconds} s")
