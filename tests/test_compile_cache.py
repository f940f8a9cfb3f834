"""The compiled kernels are reused only by the sources they came from, and a first run says it
compiles (issue 25)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# a caller in aft.py of a callee in dense.py (safeguarded_newton, inlined into it)
PROBE = """
import json, math
import numpy as np
from tfd_fast._kernels import _cache, aft
root = aft._root(np.array([0.0, 1.0, 0.0]), 1, 0, 0.0, 0.1, 3.0, math.cos(0.1))
stats = aft._root.stats
print(json.dumps({"root": root, "hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values()), "folder": _cache.cache_dir()}))
"""


def _probe(package):
    out = subprocess.run(
        [sys.executable, "-c", PROBE],
        capture_output=True,
        text=True,
        check=True,
        cwd=package,
        env={"PYTHONPATH": str(package), "PATH": "/usr/bin:/bin", "HOME": str(package)},
    )
    import json

    return json.loads(out.stdout.strip().splitlines()[-1])


def test_an_edited_callee_recompiles_its_caller(tmp_path):
    """Editing a callee's file (dense.py) makes its caller in another file (aft.py) compile
    anew: numba's own cache checks only the caller's file and would load the stale code."""
    shutil.copytree(ROOT / "tfd_fast", tmp_path / "tfd_fast", ignore=shutil.ignore_patterns("__pycache__"))
    first = _probe(tmp_path)
    again = _probe(tmp_path)
    assert first["misses"] == 1 and again["hits"] == 1 and again["misses"] == 0
    assert again["folder"] == first["folder"] and again["root"] == first["root"]
    assert abs(first["root"] - 1.5707963267948966) < 1e-12  # cos has its root at pi/2
    dense = tmp_path / "tfd_fast" / "_kernels" / "dense.py"
    text = dense.read_text()
    # the callee now steps to the bracket's lower end: the caller's root moves off pi/2
    edited = text.replace("    return new\n", "    return lo + 1e-3 * (hi - lo)\n")
    assert edited != text
    dense.write_text(edited)
    after = _probe(tmp_path)
    assert after["folder"] != first["folder"]
    assert after["misses"] == 1 and after["hits"] == 0
    assert after["root"] != first["root"]


def test_a_solver_announces_compiling_once(monkeypatch, caplog):
    """Where the cache lacks the kernels, the first call of a solver kind says so in one line
    (the tfd_fast logger: on stderr unless the application set up logging, as here pytest
    has), once a process; where it has them, nothing. The subprocess test below reads stderr."""
    import logging

    from tfd_fast.solvers import compiling

    monkeypatch.setattr(compiling, "_announced", set())
    monkeypatch.setattr(compiling._cache, "is_compiled", lambda module, function: False)
    with caplog.at_level(logging.INFO, logger="tfd_fast"):
        compiling.announce("hbm")
        compiling.announce("hbm")
        monkeypatch.setattr(compiling._cache, "is_compiled", lambda module, function: True)
        compiling.announce("ti")
    assert [r.getMessage() for r in caplog.records] == [
        f"compiling the harmonic-balance kernels, first run only, about {compiling.KERNELS['hbm'][2]} s"
    ]


def test_every_entry_kernel_that_says_compiled_is_one_numba_caches():
    """After the first call of each solver kind its entries' machine code is in the cache: an
    entry that is inlined (never cached on its own) would announce compiling on every run."""
    import tfd_fast as tfd
    from tfd_fast.solvers import compiling

    blade = tfd.OneDof(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_n0=1.0, mu_gamma=0.1)
    tfd.steady_state(blade, 0.98)
    tfd.time_history(blade, 0.98, 1)
    tfd.hbm(blade, 0.98)
    tfd.nonlinear_mode(blade, [0.5])
    missing = [(m, f) for _, entries, _ in compiling.KERNELS.values() for m, f in entries]
    assert [e for e in missing if not compiling._cache.is_compiled(*e)] == []


@pytest.mark.slow
def test_the_first_call_says_it_compiles(tmp_path):
    """With no machine code for the current sources, the first solver call says so on stderr in
    one line; the next process, which finds the code, says nothing."""
    script = (
        "import tfd_fast as tfd\n"
        "tfd.hbm(tfd.OneDof(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_n0=1.0, mu_gamma=0.1), 0.98)\n"
    )
    env = {"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin", "NUMBA_CACHE_DIR": str(tmp_path)}
    cold = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True)
    lines = [line for line in cold.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("tfd: compiling the harmonic-balance kernels, first run")
    warm = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True)
    assert warm.stderr.strip() == ""
