"""The hand-written dense solves of the Newton steps (_kernels/dense.solve_small, and
solve_panels, eliminated in panels of PANEL columns) against LAPACK's (numpy.linalg.solve), and
their singular refusal; the products (product_into: BLAS from BLAS_FROM, by hand below)
against numpy's."""

import math

import numpy as np
import pytest
from numba import njit

from tfd_fast._kernels.dense import BLAS_FROM, PANEL, eigen_radius, product_into, solve_panels, solve_small


@njit(_nrt=False)
def _product_without_runtime(out, A, B, m):
    product_into(out, A, B, m)


@pytest.mark.parametrize("m", [1, 5, BLAS_FROM - 1, BLAS_FROM, 67, 132])
@pytest.mark.parametrize("extra", [0, 3])
def test_products_match_numpy_on_the_leading_block(m, extra):
    # the stepper multiplies the dynamic block of a larger step matrix: rows longer than m
    rng = np.random.default_rng(m + extra)
    A, B = rng.standard_normal((m + extra, m + extra)), rng.standard_normal((m + extra, m + extra))
    out = np.full((m + extra, m + extra), 7.0)
    _product_without_runtime(out, A, B, m)
    expected = A[:m, :m] @ B[:m, :m]
    np.testing.assert_allclose(out[:m, :m], expected, rtol=0, atol=1e-13 * m * np.abs(expected).max())
    # nothing outside the block is written
    assert np.all(out[m:, :] == 7.0) and np.all(out[:, m:] == 7.0)


SOLVES = [solve_small, solve_panels]


@pytest.mark.parametrize("solve", SOLVES)
@pytest.mark.parametrize("n", [1, 2, 3, PANEL, PANEL + 1, 2 * PANEL - 1, 2 * PANEL, 13, 66, 131])
def test_it_solves_as_lapack_does(n, solve):
    rng = np.random.default_rng(n)
    A, b = rng.standard_normal((n, n)), rng.standard_normal(n)
    x = np.linalg.solve(A, b)
    A1, b1 = A.copy(), b.copy()
    assert solve(A1, b1)
    # a random matrix's condition number is ~n: the solution to ~n^2 ulps
    np.testing.assert_allclose(b1, x, rtol=0, atol=1e-12 * np.abs(x).max())


@pytest.mark.parametrize("solve", SOLVES)
def test_it_pivots_past_a_zero_diagonal(solve):
    A = np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 3.0], [4.0, 5.0, 0.0]])
    b = np.array([1.0, 2.0, 3.0])
    x = b.copy()
    assert solve(A.copy(), x)
    np.testing.assert_allclose(A @ x, b, rtol=1e-14)


@pytest.mark.parametrize("solve", SOLVES)
@pytest.mark.parametrize("n", [3, 10, 17])
def test_a_singular_matrix_is_refused(n, solve):
    rng = np.random.default_rng(n)
    A = rng.standard_normal((n, n))
    A[:, n - 1] = 2.0 * A[:, 0] - A[:, 1]  # a column the others make
    assert not solve(A, np.ones(n))


@pytest.mark.parametrize("n", [2, 7, 130])
def test_the_eigen_radius_is_numpys_largest_eigenvalue(n):
    """Real matrices with complex pairs (rotations) and a real dominant eigenvalue or a pair."""
    rng = np.random.default_rng(n)
    for _ in range(3):
        B = rng.standard_normal((n, n)) / math.sqrt(n)
        expected = np.abs(np.linalg.eigvals(B)).max()
        assert eigen_radius(B.copy()) == pytest.approx(expected, rel=1e-12)
    rotation = np.array([[0.0, 2.0], [-2.0, 0.0]])
    assert eigen_radius(rotation) == pytest.approx(2.0, rel=1e-14)


def test_the_floquet_radius_of_a_large_map_is_its_eigenvalues():
    """From EIG_FROM unknowns a stable map's multiplier comes from LAPACK, an unstable one's
    from the squarings: both the largest |eigenvalue| of D P with the held states dropped."""
    from tfd_fast._kernels.shooting import EIG_FROM, floquet_radius

    n = EIG_FROM + 3
    rng = np.random.default_rng(1)
    for size in (0.7, 1.3):
        DP = size * rng.standard_normal((n, n)) / math.sqrt(n)
        held = np.zeros(n, bool)
        held[5] = True
        kept = ~held
        expected = np.abs(np.linalg.eigvals(DP[np.ix_(kept, kept)])).max()
        radius, _ = floquet_radius(DP - np.eye(n), held, np.zeros(1, bool), np.zeros((0, n)))
        assert radius == pytest.approx(expected, rel=1e-9)
