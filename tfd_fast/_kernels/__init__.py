"""Nopython kernels: the joint law, the exact stepper, the period map and its fixed point.

Nothing here knows about models, YAML or files: plain floats and arrays in, arrays out.

Kernels that allocate nothing are compiled with ``_nrt=False`` (numba's runtime off): numba
otherwise increments and decrements an atomic reference count for every array argument of every
call, which cost more than the arithmetic of a small model (a split step 16.8 -> 6.3 us; the
option and its use for exactly this are numba's own, numba issue 2350). Such a kernel cannot
allocate, nor assign an array to a slice (dense.py copies by hand). The few helpers of the step
loop are ``inline="always"``: a call that passes the kernel's tuples of arrays copies them.
"""

from . import _cache

# before any kernel is decorated: the compiled code is kept by the hash of the sources
_cache.install()
