"""Small dense linear algebra by hand, for kernels compiled without the numba runtime
(_nrt=False: no reference counts, no allocation): numba's matmul would need scipy's BLAS, and a
slice assignment the runtime's allocator (for its overlap check)."""
from numba import njit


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
