"""The Jenkins friction joint (DESIGN section 2), per contact, as linear algebra: the one place
the joint law is written down.

In every joint state the joint force, the slip rate and both leave conditions are linear in the
contact's own scalars: its displacement u = w . q, its rate u' = w . q', its slip s and the
constant 1. This module gives those coefficients; the kernels assemble from them, for any
combination of contact states, the linear ODE of the augmented state (structure.py, stepper.py)
and the scalar functions of time whose roots are the transitions.

    fn    = F_U u + F_S s + F_1                 (force_coeffs)
    s'    = r u'                                 (slip_rate_factor)
    g_e   = A_U u + A_UD u' + A_S s + A_1 <= 0   while the joint stays in its state (leave_coeffs)

Contact parameters are rows (kd, mu_n0, mu_gamma) of StructureArrays.contact_params.
"""

import numpy as np
from numba import njit

# joint states
STICK = 0
SLIP_POS = 1
SLIP_NEG = 2
OPEN = 3
N_MODES = 4

# columns of the contact parameter rows
C_KD, C_MU_N0, C_MU_GAMMA = 0, 1, 2


@njit(cache=True, _nrt=False, inline="always")
def slip_rate_factor(mode, mu_gamma):
    """ds/du' in each joint state: s' = factor * u' (DESIGN section 2)."""
    if mode == SLIP_POS:
        return 1.0 - mu_gamma
    if mode == SLIP_NEG:
        return 1.0 + mu_gamma
    if mode == OPEN:
        return 1.0
    return 0.0


@njit(cache=True, _nrt=False, inline="always")
def force_coeffs(mode, kd, mu_n0, mu_gamma):
    """(F_U, F_S, F_1): the joint force fn = F_U u + F_S s + F_1 in ``mode``."""
    if mode == STICK:
        return kd, -kd, 0.0
    if mode == SLIP_POS:
        return mu_gamma * kd, 0.0, mu_n0
    if mode == SLIP_NEG:
        return -mu_gamma * kd, 0.0, -mu_n0
    return 0.0, 0.0, 0.0


@njit(cache=True, _nrt=False, inline="always")
def leave_coeffs(mode, event, kd, mu_n0, mu_gamma):
    """(A_U, A_UD, A_S, A_1) of leave condition ``event`` (0 or 1) of ``mode``:
    g = A_U u + A_UD u' + A_S s + A_1, and the joint stays in ``mode`` while g <= 0.

    STICK: fn reaches +L (event 0) or -L (event 1). SLIP_POS / SLIP_NEG: the slip rate turns
    (event 0) or the limit reaches 0, the contact opens (event 1). OPEN: the limit turns
    positive (event 0); event 1 never fires.
    """
    lu = mu_gamma * kd  # L = mu_n0 + lu u (unclipped friction limit)
    if mode == STICK:
        if event == 0:
            return kd - lu, 0.0, -kd, -mu_n0
        return -kd - lu, 0.0, kd, -mu_n0
    if mode == SLIP_POS or mode == SLIP_NEG:
        if event == 0:
            return 0.0, (-1.0 if mode == SLIP_POS else 1.0), 0.0, 0.0
        return -lu, 0.0, 0.0, -mu_n0
    if event == 0:
        return lu, 0.0, 0.0, mu_n0
    return 0.0, 0.0, 0.0, -1.0


@njit(cache=True, _nrt=False, inline="always")
def joint_force(mode, cp, u, ud, s):
    """fn and its time derivative fn' in ``mode``."""
    f_u, f_s, f_1 = force_coeffs(mode, cp[C_KD], cp[C_MU_N0], cp[C_MU_GAMMA])
    return f_u * u + f_s * s + f_1, (f_u + f_s * slip_rate_factor(mode, cp[C_MU_GAMMA])) * ud


@njit(cache=True, _nrt=False, inline="always")
def next_mode(mode, event, ud):
    """The state entered when ``event`` of ``mode`` fires (u' = ud at that instant)."""
    if mode == STICK:
        return SLIP_POS if event == 0 else SLIP_NEG
    if mode == OPEN:
        # a re-closing contact slides in the direction of motion
        return SLIP_POS if ud > 0.0 else SLIP_NEG
    return STICK if event == 0 else OPEN


@njit(cache=True, _nrt=False, inline="always")
def entered_slip(mode, cp, u, s):
    """The slip s that makes fn continuous on entering ``mode`` at u (STICK keeps s)."""
    limit = cp[C_MU_N0] + cp[C_MU_GAMMA] * cp[C_KD] * u
    if mode == SLIP_POS:
        return u - limit / cp[C_KD]
    if mode == SLIP_NEG:
        return u + limit / cp[C_KD]
    if mode == OPEN:
        return u
    return s


@njit(cache=True, _nrt=False)
def consistent_mode(mode, cp, u, ud, s):
    """(state, s): the joint state that (u, u', s) admits, given the hinted ``mode``, and the
    slip made consistent with it. Used where a state did not come from a located transition:
    from rest, from a seed, after a Newton update."""
    limit = cp[C_MU_N0] + cp[C_MU_GAMMA] * cp[C_KD] * u
    if limit <= 0.0:
        mode = OPEN
    elif mode == OPEN:
        mode = SLIP_POS if ud > 0.0 else SLIP_NEG
    elif mode == STICK:
        fn = cp[C_KD] * (u - s)
        if fn > limit:
            mode = SLIP_POS
        elif fn < -limit:
            mode = SLIP_NEG
    return mode, entered_slip(mode, cp, u, s)


@njit(cache=True)
def rest_modes(contact_params):
    """Joint states at rest (u = 0, s = 0): STICK where mu_n0 > 0, else OPEN."""
    k = contact_params.shape[0]
    modes = np.zeros(k, np.int64)
    for j in range(k):
        modes[j] = STICK if contact_params[j, C_MU_N0] > 0.0 else OPEN
    return modes
