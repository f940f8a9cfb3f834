"""The contact laws (DESIGN sections 2 and 10), per contact, as linear algebra: the one place
each law is written down.

In every state of a contact its force, the rate of its internal variable s and both leave
conditions are linear in the contact's own scalars: its displacement u = w . q, its rate
u' = w . q', s and the constant 1. This module gives those coefficients; the kernels assemble
from them, for any combination of contact states, the linear ODE of the augmented state
(structure.py, stepper.py) and the scalar functions of time whose roots are the transitions.

    fn    = F_U u + F_S s + F_1                 (force_coeffs)
    s'    = r u'                                 (slip_rate_factor)
    g_e   = A_U u + A_UD u' + A_S s + A_1 <= 0   while the contact stays in its state (leave_coeffs)

A contact's parameters are its row of StructureArrays.contact_params, columns C_*: the law
(C_LAW) and its numbers.
- LAW_JENKINS, the paper's joint (kd, mu_n0, mu_gamma): s the slip; states STICK, SLIP_POS,
  SLIP_NEG, OPEN.
- LAW_GAP and LAW_GAP_TWO_SIDED, a unilateral spring (tfd.Gap: k in C_KD, the gap in C_GAP):
  fn = k max(0, u - gap) (+ k min(0, u + gap) two-sided). It has no memory: s is held (r = 0)
  and never enters its force. Its states reuse the codes: GAP_APART (OPEN), GAP_POS (pressed at
  +gap, SLIP_POS' code), GAP_NEG (pressed at -gap, SLIP_NEG's).
"""

import numpy as np
from numba import njit

# joint states
STICK = 0
SLIP_POS = 1
SLIP_NEG = 2
OPEN = 3
N_MODES = 4
# a gap's states, in the same codes (the combination code counts N_MODES states a contact)
GAP_APART = OPEN
GAP_POS = SLIP_POS
GAP_NEG = SLIP_NEG

# the laws and the columns of a contact's parameter row: the data contract of
# StructureArrays.contact_params (schema.py, which the system layer reads without numba)
from ..schema import (  # noqa: E402
    C_GAP,
    C_KD,
    C_LAW,
    C_MU_GAMMA,
    C_MU_N0,
    LAW_GAP_TWO_SIDED,
    LAW_JENKINS,
)


@njit(cache=True, _nrt=False, inline="always")
def is_gap(cp):
    return cp[C_LAW] != LAW_JENKINS


@njit(cache=True, _nrt=False, inline="always")
def slip_rate_factor(mode, cp):
    """ds/du' in each state: s' = factor * u' (DESIGN section 2); a gap holds s."""
    if is_gap(cp):
        return 0.0
    mu_gamma = cp[C_MU_GAMMA]
    if mode == SLIP_POS:
        return 1.0 - mu_gamma
    if mode == SLIP_NEG:
        return 1.0 + mu_gamma
    if mode == OPEN:
        return 1.0
    return 0.0


@njit(cache=True, _nrt=False, inline="always")
def force_coeffs(mode, cp):
    """(F_U, F_S, F_1): the contact force fn = F_U u + F_S s + F_1 in ``mode``."""
    kd = cp[C_KD]
    if is_gap(cp):
        if mode == GAP_POS:
            return kd, 0.0, -kd * cp[C_GAP]
        if mode == GAP_NEG:
            return kd, 0.0, kd * cp[C_GAP]
        return 0.0, 0.0, 0.0
    mu_n0, mu_gamma = cp[C_MU_N0], cp[C_MU_GAMMA]
    if mode == STICK:
        return kd, -kd, 0.0
    if mode == SLIP_POS:
        return mu_gamma * kd, 0.0, mu_n0
    if mode == SLIP_NEG:
        return -mu_gamma * kd, 0.0, -mu_n0
    return 0.0, 0.0, 0.0


@njit(cache=True, _nrt=False, inline="always")
def gap_leave_coeffs(mode, event, cp):
    """leave_coeffs of a gap, in force units (k times a length): apart, it presses at +gap
    (event 0: k (u - gap) > 0) or, two-sided, at -gap (event 1: -k (u + gap) > 0); pressed, it
    lets go where that force would change sign (event 0)."""
    k, g = cp[C_KD], cp[C_GAP]
    if mode == GAP_APART:
        if event == 0:
            return k, 0.0, 0.0, -k * g
        if cp[C_LAW] == LAW_GAP_TWO_SIDED:
            return -k, 0.0, 0.0, -k * g
        return 0.0, 0.0, 0.0, -1.0
    if event == 1:
        return 0.0, 0.0, 0.0, -1.0
    if mode == GAP_POS:
        return -k, 0.0, 0.0, k * g
    return k, 0.0, 0.0, k * g


@njit(cache=True, _nrt=False, inline="always")
def leave_coeffs(mode, event, cp):
    """(A_U, A_UD, A_S, A_1) of leave condition ``event`` (0 or 1) of ``mode``:
    g = A_U u + A_UD u' + A_S s + A_1, and the contact stays in ``mode`` while g <= 0.

    Jenkins: STICK: fn reaches +L (event 0) or -L (event 1). SLIP_POS / SLIP_NEG: the slip rate
    turns (event 0) or the limit reaches 0, the contact opens (event 1). OPEN: the limit turns
    positive (event 0); event 1 never fires. A gap: gap_leave_coeffs.
    """
    if is_gap(cp):
        return gap_leave_coeffs(mode, event, cp)
    kd, mu_n0, mu_gamma = cp[C_KD], cp[C_MU_N0], cp[C_MU_GAMMA]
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
    f_u, f_s, f_1 = force_coeffs(mode, cp)
    return f_u * u + f_s * s + f_1, (f_u + f_s * slip_rate_factor(mode, cp)) * ud


@njit(cache=True, _nrt=False, inline="always")
def next_mode(mode, event, ud, cp):
    """The state entered when ``event`` of ``mode`` fires (u' = ud at that instant)."""
    if is_gap(cp):
        if mode == GAP_APART:
            return GAP_POS if event == 0 else GAP_NEG
        return GAP_APART
    if mode == STICK:
        return SLIP_POS if event == 0 else SLIP_NEG
    if mode == OPEN:
        # a re-closing contact slides in the direction of motion
        return SLIP_POS if ud > 0.0 else SLIP_NEG
    return STICK if event == 0 else OPEN


@njit(cache=True, _nrt=False, inline="always")
def entered_slip(mode, cp, u, s):
    """The slip s that makes fn continuous on entering ``mode`` at u (STICK and a gap keep s)."""
    if is_gap(cp):
        return s
    limit = cp[C_MU_N0] + cp[C_MU_GAMMA] * cp[C_KD] * u
    if mode == SLIP_POS:
        return u - limit / cp[C_KD]
    if mode == SLIP_NEG:
        return u + limit / cp[C_KD]
    if mode == OPEN:
        return u
    return s


@njit(cache=True, _nrt=False)
def gap_mode(mode, cp, u):
    """The state of a gap at u; on a stop's level exactly, the hinted ``mode`` where it is one
    of the two that meet there (the force is the same either way)."""
    g = cp[C_GAP]
    two_sided = cp[C_LAW] == LAW_GAP_TWO_SIDED
    if u > g or (u == g and mode == GAP_POS):
        return GAP_POS
    if two_sided and (u < -g or (u == -g and mode == GAP_NEG)):
        return GAP_NEG
    return GAP_APART


@njit(cache=True, _nrt=False, inline="always")
def gap_energy(cp, u):
    """The energy stored in a gap's spring at u: k max(0, u - gap)^2 / 2 (+ k min(0, u + gap)^2
    / 2 two-sided)."""
    k, g = cp[C_KD], cp[C_GAP]
    e = 0.5 * k * max(0.0, u - g) ** 2
    if cp[C_LAW] == LAW_GAP_TWO_SIDED:
        e += 0.5 * k * min(0.0, u + g) ** 2
    return e


@njit(cache=True, _nrt=False)
def consistent_mode(mode, cp, u, ud, s):
    """(state, s): the contact state that (u, u', s) admits, given the hinted ``mode``, and the
    slip made consistent with it. Used where a state did not come from a located transition:
    from rest, from a seed, after a Newton update."""
    if is_gap(cp):
        return gap_mode(mode, cp, u), s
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


@njit(cache=True, _nrt=False, inline="always")
def holds(mode, cp):
    """The contact holds in ``mode``: a Jenkins joint sticks, a gap is pressed (the share of
    the period the results report per contact as stick_fractions)."""
    if is_gap(cp):
        return mode != GAP_APART
    return mode == STICK


@njit(cache=True)
def rest_modes(contact_params):
    """Contact states at rest (u = 0, s = 0): a Jenkins joint STICK where mu_n0 > 0, else OPEN;
    a gap pressed where its gap is negative (an interference fit)."""
    k = contact_params.shape[0]
    modes = np.zeros(k, np.int64)
    for j in range(k):
        cp = contact_params[j]
        if is_gap(cp):
            modes[j] = gap_mode(GAP_APART, cp, 0.0)
        else:
            modes[j] = STICK if cp[C_MU_N0] > 0.0 else OPEN
    return modes
