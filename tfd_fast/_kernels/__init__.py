"""Nopython kernels: the joint law, the exact stepper, the period map and its fixed point.

Nothing here knows about models, YAML or files: plain floats and arrays in, arrays out.

Kernels that allocate nothing are compiled with ``_nrt=False`` (numba's runtime off): numba
otherwise increments and decrements an atomic reference count for every array argument of every
call, which cost more than the arithmetic of a small model (a split step 16.8 -> 6.3 us; the
option and its use for exactly this are numba's own, numba issue 2350). Such a kernel cannot
allocate, nor assign an array to a slice (dense.py copies by hand). The few helpers of the step
loop are ``inline="always"``: a call that passes the kernel's tuples of arrays copies them.

Compile time (issue 25): numba links every callee's machine-code module into its caller's and
optimises the whole again, so each separately compiled layer of a call chain optimises all the
code below it once more. The layers of the shooting solver with one caller each
(shooting.steady_state, iterate, take_period, stability, confirm_unstable) are therefore
``inline="always"`` too: the first steady state compiled in 88 s with them as layers, 66 s
inlined (same run-time speed). Inlining the harmonic balance's single-caller helpers the same way
made its first call slower (24 -> 31 s: the AFT's walk grew inside every residual), so they stay.

BLAS threads (dense.product_into, step_matrix.build_series): the kernels call scipy's BLAS for
products of 24 states or more, each of a few milliseconds at most. BLAS's own threads there
spin on the second core for a few per cent (the 24-sector disk's 51-point study: 17.0 s on one
job with 34 s of CPU) and fight the grid's own workers for it (18.1 s on two jobs, against
10.7 s before the products went to BLAS), so the BLAS loaded here is limited to one thread, for
this process (threadpoolctl; raise it again with threadpoolctl.threadpool_limits where wanted).
"""

import scipy.linalg  # noqa: F401  (loads the BLAS the kernels call, so that its limit holds)
from threadpoolctl import threadpool_limits

from . import _cache

# before any kernel is decorated: the compiled code is kept by the hash of the sources
_cache.install()
threadpool_limits(limits=1, user_api="blas")
