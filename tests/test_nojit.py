"""The kernels are plain Python too: same numbers with NUMBA_DISABLE_JIT=1."""

import json
import os
import subprocess
import sys

import pytest
from conftest import one_dof

import tfd_fast as tfd

SCRIPT = """
import json, sys
sys.path.insert(0, "tests")
import tfd_fast as tfd
from conftest import one_dof
r = tfd.steady_state(one_dof(mu_n0=0.5, mu_gamma=0.1), 0.98, steps_per_period=16)
print(json.dumps([r.status, r.amp, r.e_friction]))
"""


def test_kernels_run_without_jit():
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], env=env, cwd=root, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr
    status, amp, e_friction = json.loads(out.stdout.strip().splitlines()[-1])
    r = tfd.steady_state(one_dof(mu_n0=0.5, mu_gamma=0.1), 0.98, steps_per_period=16)
    assert status == r.status == "ok"
    assert amp == pytest.approx(r.amp, rel=1e-9)
    assert e_friction == pytest.approx(r.e_friction, rel=1e-9)


# the kernels' own tests: the integrals, the time-integration kernels, the tangent, the AFT
KERNEL_TESTS = (
    "tests/test_integrals.py",
    "tests/test_ti_kernels.py",
    "tests/test_tangent.py",
    "tests/test_dense.py::test_the_eigen_radius_is_numpys_largest_eigenvalue",
    "tests/test_hbm.py::test_jenkins_describing_function",
    "tests/test_hbm.py::test_energy_per_cycle_with_coupling",
    "tests/test_hbm.py::test_aft_jacobian_matches_finite_differences",
)


def test_the_kernel_tests_pass_as_plain_python_warning_clean():
    """Issue 24: the kernels' tests again with NUMBA_DISABLE_JIT=1 (the kernels' Python is what
    coverage and a debugger see), every warning an error."""
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-W", "error", *KERNEL_TESTS],
        env=env,
        cwd=root,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert " passed" in out.stdout and "failed" not in out.stdout
