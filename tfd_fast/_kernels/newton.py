"""The damped Newton of the harmonic-balance and nonlinear-mode solvers: one backtracking rule.

Both solvers take a Newton step and try it whole, then halved, until the largest residual
falls by Armijo's sufficient decrease. ``next_trial`` says, after each trial, what comes next.
"""

import math

import numpy as np
from numba import njit

# a trial step pays if it reduces max |R| by this share of the step's fraction (Armijo)
ARMIJO_SLOPE = 1e-4
# the smallest fraction of the Newton step tried: 30 trials, 1 down to 2^-29
MIN_FRACTION = 0.5**29


@njit(cache=True, nogil=True)
def next_trial(R_try, norm, lam, size, tol):
    """After trying the fraction ``lam`` of a Newton step whose residual there is ``R_try``
    (``norm``: max |R| at the current point; ``size``: the step's estimated relative state
    error): (the next fraction to try, 0 to stop; the trial accepted; its max |R|).

    Accepted on sufficient decrease. Within tol no halving: at rounding no step decreases R
    (the halvings would cost a residual each), so the whole step is kept where it does not
    increase R. Otherwise halve, down to MIN_FRACTION."""
    norm_try = np.max(np.abs(R_try))
    if math.isfinite(norm_try) and norm_try < (1.0 - ARMIJO_SLOPE * lam) * norm:
        return 0.0, True, norm_try
    if size <= tol:
        return 0.0, math.isfinite(norm_try) and norm_try <= norm, norm_try
    lam *= 0.5
    return (lam if lam >= MIN_FRACTION else 0.0), False, norm_try
