"""Small dense linear algebra by hand: solve_small (Gaussian elimination, for the Newton steps
of the time integration: the paper's points are pinned bit for bit to its rounding, the offset
of a stuck orbit to its Newton path), solve_panels (the same elimination in panels of columns,
for harmonic balance and nonlinear modes, whose systems are larger) and, for kernels compiled
without the numba runtime (_nrt=False: no reference counts, no allocation), copies and
products: numba's matmul needs the runtime, and a slice assignment the runtime's allocator (for
its overlap check). Products of BLAS_FROM states or more go to BLAS all the same (product_into,
gemm_into), through numba's own dgemm binding called from an intrinsic."""

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.core.extending import intrinsic, overload
from numba.np.linalg import _LAPACK, ensure_blas, ensure_lapack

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


# products of matrices of at least this order go to BLAS (product_into): on this 2-core machine
# dgemm runs 3x the hand loop at order 132 (the chain n = 64 with 4 contacts) and 4x at 404 (n =
# 200); below it the hand loop's rounding is kept (the paper's models, at most 11 states, stay
# bit for bit: stepper.REASSOC_FROM draws the same line)
BLAS_FROM = 24


def gemm_into(out, a, b, rows, inner, cols):
    """out[:rows, :cols] = a[:rows, :inner] b[:inner, :cols] by BLAS dgemm (2-D C-contiguous
    float64 arrays); in compiled kernels through _dgemm, here (NUMBA_DISABLE_JIT) by numpy."""
    out[:rows, :cols] = a[:rows, :inner] @ b[:inner, :cols]


@overload(gemm_into)
def _gemm_into_compiled(out, a, b, rows, inner, cols):
    return lambda out, a, b, rows, inner, cols: _dgemm(out, a, b, rows, inner, cols)


@intrinsic
def _dgemm(typingctx, out, a, b, rows, inner, cols):
    """gemm_into compiled: numba's own binding of scipy's dgemm, numba_xxgemm, resolved by name
    so that the cached machine code stays valid. Needs no runtime (no allocation): callable from
    kernels compiled with _nrt=False. (A matrix-vector product gains nothing: the stepper's hand
    loop, memory-bound, runs as fast as dgemv at order 401.)"""
    for arg in (out, a, b):
        if not (isinstance(arg, types.Array) and arg.ndim == 2 and arg.layout == "C"):
            return None
        if arg.dtype != types.float64:
            return None
    ensure_blas()

    def codegen(context, builder, sig, args):
        char = ir.IntType(8)
        void_p = char.as_pointer()
        data, lead = [], []
        for ty, value in zip(sig.args[:3], args[:3]):
            ary = context.make_array(ty)(context, builder, value)
            data.append(builder.bitcast(ary.data, void_p))
            lead.append(cgutils.unpack_tuple(builder, ary.shape, 2)[1])  # lda: the row length
        one = cgutils.alloca_once_value(builder, context.get_constant(types.float64, 1.0))
        zero = cgutils.alloca_once_value(builder, context.get_constant(types.float64, 0.0))
        rows, inner, cols = args[3:]
        no_trans = ir.Constant(char, ord("n"))
        # read column-major, out, a and b are their transposes: out^T = b^T a^T, dgemm on (b, a)
        call_args = (
            ir.Constant(char, ord("d")),
            no_trans,
            no_trans,
            cols,
            rows,
            inner,
            builder.bitcast(one, void_p),
            data[2],
            lead[2],
            data[1],
            lead[1],
            builder.bitcast(zero, void_p),
            data[0],
            lead[0],
        )
        fnty = ir.FunctionType(ir.IntType(32), [v.type for v in call_args])
        builder.call(cgutils.get_or_insert_function(builder.module, fnty, "numba_xxgemm"), call_args)
        return context.get_dummy_value()

    return types.none(out, a, b, types.intp, types.intp, types.intp), codegen


@njit(cache=True, _nrt=False, inline="always")
def product_into(out, A, B, m):
    """out[:m, :m] = A[:m, :m] B[:m, :m]: by BLAS from order BLAS_FROM, else by hand (matmul_into,
    whose rounding the small models keep)."""
    if m >= BLAS_FROM:
        gemm_into(out, A, B, m, m, m)
    else:
        matmul_into(out, A, B, m)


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
        if not _pivot(A, b, col, big):
            return False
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
    _back_substitute(A, b)
    return True


@njit(cache=True, inline="always")
def _back_substitute(A, b):
    """b = U^-1 b in place, U the upper triangle of A (both solves' last step)."""
    for r in range(b.shape[0] - 1, -1, -1):
        acc = b[r]
        for c in range(r + 1, b.shape[0]):
            acc -= A[r, c] * b[c]
        b[r] = acc / A[r, r]


@njit(cache=True, inline="always")
def _pivot(A, b, col, big):
    """Partial pivoting at column col: the row (col or below) of the largest |A[r, col]| swapped
    into row col, in A and b; False if that entry is below SINGULAR of big."""
    n = b.shape[0]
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
    return True


# solve_panels eliminates PANEL columns at a time: the rows below take the panel's PANEL updates in
# one pass (a quarter of the passes over the trailing matrix: 1.9x at n = 264, the 24-sector
# disk's condensed system at H = 5; 1.8x at n = 528)
PANEL = 4


@njit(cache=True)
def solve_panels(A, b):
    """Solve A x = b in place (Gaussian elimination, partial pivoting); False if singular, as
    solve_small, faster on large systems (the harmonic balance's Newton steps).

    The columns are eliminated in panels of PANEL (the LU factors stay in A): within a panel each
    column first takes the panel's earlier columns (left-looking), is pivoted and scaled; then the
    panel's rows of U to the right take the panel's earlier rows, and every row below the panel
    takes the panel's PANEL updates in one pass, through 1-D views indexed from 0 so that LLVM
    vectorises it. b takes each update as its column is eliminated."""
    n = b.shape[0]
    big = np.max(np.abs(A)) + 1e-300
    for j0 in range(0, n, PANEL):
        e = min(j0 + PANEL, n)
        for p in range(j0, e):
            if not _panel_column(A, b, j0, p, big):
                return False
        if e < n:
            _panel_rows(A, j0, e)
            _trailing_update(A, j0, e)
    _back_substitute(A, b)
    return True


@njit(cache=True)
def _panel_column(A, b, j0, p, big):
    """Column p of the panel from j0: the panel's earlier columns' updates, the pivot (rows
    swapped in A and b), the multipliers below it and their update of b. False if the pivot is
    below SINGULAR of the largest entry."""
    n = b.shape[0]
    for q in range(j0, p):
        u = A[q, p]
        for r in range(q + 1, n):
            A[r, p] -= A[r, q] * u
    if not _pivot(A, b, p, big):
        return False
    d = 1.0 / A[p, p]
    for r in range(p + 1, n):
        A[r, p] *= d
        b[r] -= A[r, p] * b[p]
    return True


@njit(cache=True)
def _panel_rows(A, j0, e):
    """The panel's rows of U right of it (columns >= e) take the panel's earlier rows."""
    m = A.shape[0] - e
    for p in range(j0 + 1, e):
        row = A[p, e:]
        for q in range(j0, p):
            f = A[p, q]
            upper = A[q, e:]
            for c in range(m):
                row[c] -= f * upper[c]


@njit(cache=True)
def _trailing_update(A, j0, e):
    """Every row below a whole panel (rows, columns >= e = j0 + PANEL) takes the panel's updates
    in one pass (only the last panel can be narrower, and nothing is below it)."""
    n = A.shape[0]
    m = n - e
    u0, u1, u2, u3 = A[j0, e:], A[j0 + 1, e:], A[j0 + 2, e:], A[j0 + 3, e:]
    for r in range(e, n):
        f0, f1, f2, f3 = A[r, j0], A[r, j0 + 1], A[r, j0 + 2], A[r, j0 + 3]
        row = A[r, e:]
        for c in range(m):
            row[c] -= (f0 * u0[c] + f1 * u1[c]) + (f2 * u2[c] + f3 * u3[c])


@njit(cache=True, _nrt=False, inline="always")
def safeguarded_newton(x, f, df, lo, hi):
    """The Newton step from x for a root bracketed in (lo, hi), f and df its value and slope
    there; the bracket's midpoint where the step leaves the bracket or the slope is 0."""
    new = x - f / df if df != 0.0 else 0.5 * (lo + hi)
    if not (lo < new < hi):
        new = 0.5 * (lo + hi)
    return new


# numba's own binding of LAPACK's real dgeev (numba's np.linalg.eigvals refuses a real matrix
# with complex eigenvalues under numpy < 2.5: a Floquet multiplier pair is one)
ensure_lapack()
_rgeev = _LAPACK().numba_ez_rgeev(types.float64)
_KIND = ord("d")
_NO_VECTORS = ord("N")


def eigen_radius(B):
    """Largest |eigenvalue| of the square B (overwritten); nan where LAPACK's dgeev does not
    converge. In compiled kernels through _eigen_radius (dgeev on B read as its transpose, C
    order, which has the same eigenvalues), here (NUMBA_DISABLE_JIT) by numpy."""
    try:
        return float(np.abs(np.linalg.eigvals(B)).max(initial=0.0))
    except np.linalg.LinAlgError:
        return np.nan


@overload(eigen_radius)
def _eigen_radius_compiled(B):
    return lambda B: _eigen_radius(B)


@njit(cache=True)
def _eigen_radius(B):
    """eigen_radius compiled: numba's own binding of dgeev, numba_ez_rgeev."""
    n = B.shape[0]
    wr = np.empty(n)
    wi = np.empty(n)
    vl = np.empty(1)
    vr = np.empty(1)
    info = _rgeev(
        _KIND, _NO_VECTORS, _NO_VECTORS, n, B.ctypes, n, wr.ctypes, wi.ctypes, vl.ctypes, 1, vr.ctypes, 1
    )
    # the arrays went as bare pointers: read after the call, so that they live through it
    if info != 0 or vl.shape[0] + vr.shape[0] == 0:
        return np.nan
    big = 0.0
    for i in range(n):
        big = max(big, np.hypot(wr[i], wi[i]))
    return big
