"""Small dense linear algebra by hand: solve_small (Gaussian elimination, for the Newton steps
of every solver) and, for kernels compiled without the numba runtime (_nrt=False: no reference
counts, no allocation), copies and products: numba's matmul would need scipy's BLAS, and a
slice assignment the runtime's allocator (for its overlap check)."""

import numpy as np
from numba import njit

# pivots below this share of the largest entry make the Newton matrix singular (resonance at
# c = 0; a neutral direction not bordered)
SINGULAR = 1e-8


@njit(cache=True, _nrt=False, inline="always")
def set_identity(J):
    """J = I (square)."""
    for r in range(J.shape[0]):
        for c in range(J.shape[1]):
            J[r, c] = 1.0 if r == c else 0.0


@njit(cache=True, _nrt=False, inline="always")
def copy_into(dst, src):
    """dst = src (2-D), element by element."""
    for r in range(dst.shape[0]):
        for c in range(dst.shape[1]):
            dst[r, c] = src[r, c]


@njit(cache=True, _nrt=False, inline="always")
def matmul_into(out, A, B, m):
    """out = A[:m, :m] B[:m, :m], row by row: the inner loop runs along contiguous rows of B (and
    skips the zeros of A), each entry summed in the order of l as a dot product would."""
    for r in range(m):
        for c in range(m):
            out[r, c] = 0.0
        for l in range(m):
            a = A[r, l]
            if a != 0.0:
                for c in range(m):
                    out[r, c] += a * B[l, c]


@njit(cache=True, _nrt=False, inline="always")
def copy_vector(dst, src):
    """dst = src (1-D), element by element."""
    for i in range(dst.shape[0]):
        dst[i] = src[i]


@njit(cache=True)
def solve_small(A, b):
    """Solve A x = b in place (Gaussian elimination, partial pivoting); False if singular."""
    n = b.shape[0]
    big = np.max(np.abs(A)) + 1e-300
    for col in range(n):
        piv = col
        for r in range(col + 1, n):
            if abs(A[r, col]) > abs(A[piv, col]):
                piv = r
        if abs(A[piv, col]) <= SINGULAR * big:
            return False
        if piv != col:
            for c in range(n):
                A[col, c], A[piv, c] = A[piv, c], A[col, c]
            b[col], b[piv] = b[piv], b[col]
        # the update of each row below through 1-D views indexed from 0: LLVM then vectorises
        # it (3x at n = 264, the 24-sector disk's condensed system at H = 5); the column below
        # the pivot is never read again, so it is left as it is
        pivot_row = A[col, col + 1 :]
        m = n - col - 1
        for r in range(col + 1, n):
            f = A[r, col] / A[col, col]
            row = A[r, col + 1 :]
            for c in range(m):
                row[c] -= f * pivot_row[c]
            b[r] -= f * b[col]
    for r in range(n - 1, -1, -1):
        acc = b[r]
        for c in range(r + 1, n):
            acc -= A[r, c] * b[c]
        b[r] = acc / A[r, r]
    return True


@njit(cache=True, _nrt=False, inline="always")
def safeguarded_newton(x, f, df, lo, hi):
    """The Newton step from x for a root bracketed in (lo, hi), f and df its value and slope
    there; the bracket's midpoint where the step leaves the bracket or the slope is 0."""
    new = x - f / df if df != 0.0 else 0.5 * (lo + hi)
    if not (lo < new < hi):
        new = 0.5 * (lo + hi)
    return new
