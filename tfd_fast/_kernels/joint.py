"""The contact laws (DESIGN sections 2 and 10), per contact, as linear algebra: the one place
each law is written down.

In every state of a contact its force, the rate of its internal variable s and both leave
conditions are linear in the contact's own scalars: its displacement u = w . q, its rate
u' = w . q', s, the constant 1 and, for the tangential row of a 2D contact, its partner's normal
displacement v = w_n . q and rate v' (the row right after it: ``partner``; for every other
contact the coefficients of v and v' are 0). This module gives those coefficients; the kernels
assemble from them, for any combination of contact states, the linear ODE of the augmented
state (structure.py, stepper.py) and the scalar functions of time whose roots are the
transitions.

    fn    = F_U u + F_S s + F_1 + F_V v                          (force_coeffs)
    s'    = r u' + r_v v'                                         (slip_rates)
    g_e   = A_U u + A_UD u' + A_S s + A_1 + A_V v + A_VD v' <= 0  while the contact stays in
                                                                  its state (leave_coeffs)

A contact's parameters are its row of StructureArrays.contact_params, columns C_* (schema.py):
the law (C_LAW) and its numbers.
- LAW_JENKINS, the paper's joint (kd, mu_n0, mu_gamma): s the slip; states STICK, SLIP_POS,
  SLIP_NEG, OPEN.
- LAW_GAP and LAW_GAP_TWO_SIDED, a unilateral spring (tfd.Gap: k in C_KD, the gap in C_GAP):
  fn = k max(0, u - gap) (+ k min(0, u + gap) two-sided) + C_OFFSET. It has no memory: s is held
  (r = 0) and never enters its force. Its states reuse the codes: GAP_APART (OPEN), GAP_POS
  (pressed at +gap, SLIP_POS' code), GAP_NEG (pressed at -gap, SLIP_NEG's).
- LAW_2D_NORMAL, the normal row of a 2D contact (tfd.Contact2D): a gap on v with the offset
  -n0, so that fn = N - n0, N = max(0, n0 + kn v); closed is GAP_POS, separated GAP_APART.
- LAW_2D_TANGENT, its tangential row: a Jenkins joint (kt, limit L = mu n0 + mu kn v, the
  normal force's) whose separation and closing are its partner's: when the normal row separates
  it is OPEN (s follows u), when it closes the slider is at u, stuck if |kt u'| <= L' there, else
  slipping along u' (closing_mode; stepper.switch_contact switches the two together).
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
    C_LIMIT_V,
    C_MU_GAMMA,
    C_MU_N0,
    C_OFFSET,
    LAW_2D_NORMAL,
    LAW_2D_TANGENT,
    LAW_GAP,
    LAW_GAP_TWO_SIDED,
)

# a leave condition that never fires
NEVER = (0.0, 0.0, 0.0, -1.0, 0.0, 0.0)


@njit(cache=True, _nrt=False, inline="always")
def is_gap(cp):
    """The contact is a unilateral spring: a tfd.Gap, or the normal row of a 2D contact."""
    law = cp[C_LAW]
    return law == LAW_GAP or law == LAW_GAP_TWO_SIDED or law == LAW_2D_NORMAL


@njit(cache=True, _nrt=False, inline="always")
def is_coupled_normal(cp):
    """The contact is the normal row of a 2D contact: its switches switch the row before it."""
    return cp[C_LAW] == LAW_2D_NORMAL


@njit(cache=True, _nrt=False, inline="always")
def partner(j, cp):
    """The row whose displacement is this contact's v: the next for a 2D tangential row, else
    its own (its coefficients of v are then 0)."""
    return j + 1 if cp[C_LAW] == LAW_2D_TANGENT else j


@njit(cache=True, _nrt=False, inline="always")
def slip_rates(mode, cp):
    """(r, r_v): s' = r u' + r_v v' in each state (DESIGN section 2); a gap holds s. A 2D
    tangential slip s = u -+ L / kt follows the limit L = mu n0 + mu kn v too."""
    if is_gap(cp):
        return 0.0, 0.0
    if cp[C_LAW] == LAW_2D_TANGENT:
        lv_kt = cp[C_LIMIT_V] / cp[C_KD]
        if mode == SLIP_POS:
            return 1.0, -lv_kt
        if mode == SLIP_NEG:
            return 1.0, lv_kt
        if mode == OPEN:
            return 1.0, 0.0
        return 0.0, 0.0
    mu_gamma = cp[C_MU_GAMMA]
    if mode == SLIP_POS:
        return 1.0 - mu_gamma, 0.0
    if mode == SLIP_NEG:
        return 1.0 + mu_gamma, 0.0
    if mode == OPEN:
        return 1.0, 0.0
    return 0.0, 0.0


@njit(cache=True, _nrt=False, inline="always")
def force_coeffs(mode, cp):
    """(F_U, F_S, F_1, F_V): the contact force fn = F_U u + F_S s + F_1 + F_V v in ``mode``."""
    kd = cp[C_KD]
    if is_gap(cp):
        f0 = cp[C_OFFSET]
        if mode == GAP_POS:
            return kd, 0.0, f0 - kd * cp[C_GAP], 0.0
        if mode == GAP_NEG:
            return kd, 0.0, f0 + kd * cp[C_GAP], 0.0
        return 0.0, 0.0, f0, 0.0
    mu_n0, mu_gamma, lv = cp[C_MU_N0], cp[C_MU_GAMMA], cp[C_LIMIT_V]
    if mode == STICK:
        return kd, -kd, 0.0, 0.0
    if mode == SLIP_POS:
        return mu_gamma * kd, 0.0, mu_n0, lv
    if mode == SLIP_NEG:
        return -mu_gamma * kd, 0.0, -mu_n0, -lv
    return 0.0, 0.0, 0.0, 0.0


@njit(cache=True, _nrt=False, inline="always")
def gap_leave_coeffs(mode, event, cp):
    """leave_coeffs of a gap, in force units (k times a length): apart, it presses at +gap
    (event 0: k (u - gap) > 0) or, two-sided, at -gap (event 1: -k (u + gap) > 0); pressed, it
    lets go where that force would change sign (event 0)."""
    k, g = cp[C_KD], cp[C_GAP]
    if mode == GAP_APART:
        if event == 0:
            return k, 0.0, 0.0, -k * g, 0.0, 0.0
        if cp[C_LAW] == LAW_GAP_TWO_SIDED:
            return -k, 0.0, 0.0, -k * g, 0.0, 0.0
        return NEVER
    if event == 1:
        return NEVER
    if mode == GAP_POS:
        return -k, 0.0, 0.0, k * g, 0.0, 0.0
    return k, 0.0, 0.0, k * g, 0.0, 0.0


@njit(cache=True, _nrt=False, inline="always")
def leave_coeffs(mode, event, cp):
    """(A_U, A_UD, A_S, A_1, A_V, A_VD) of leave condition ``event`` (0 or 1) of ``mode``:
    g = A_U u + A_UD u' + A_S s + A_1 + A_V v + A_VD v', and the contact stays in ``mode``
    while g <= 0.

    Jenkins: STICK: fn reaches +L (event 0) or -L (event 1). SLIP_POS / SLIP_NEG: the slip rate
    turns (event 0) or the limit reaches 0, the contact opens (event 1). OPEN: the limit turns
    positive (event 0); event 1 never fires. A 2D tangential row: the same with L = mu n0 +
    mu kn v, its opening and closing its partner's (no event of its own). A gap:
    gap_leave_coeffs.
    """
    if is_gap(cp):
        return gap_leave_coeffs(mode, event, cp)
    kd, mu_n0, mu_gamma, lv = cp[C_KD], cp[C_MU_N0], cp[C_MU_GAMMA], cp[C_LIMIT_V]
    two_d = cp[C_LAW] == LAW_2D_TANGENT
    lu = mu_gamma * kd  # L = mu_n0 + lu u (+ lv v) (unclipped friction limit)
    if mode == STICK:
        if event == 0:
            return kd - lu, 0.0, -kd, -mu_n0, -lv, 0.0
        return -kd - lu, 0.0, kd, -mu_n0, -lv, 0.0
    if mode == SLIP_POS or mode == SLIP_NEG:
        if event == 0:
            # the slip rate r u' + r_v v' turns: -+(u' -+ lv v' / kd) > 0
            sg = 1.0 if mode == SLIP_POS else -1.0
            return 0.0, -sg, 0.0, 0.0, 0.0, lv / kd
        if two_d:
            return NEVER
        return -lu, 0.0, 0.0, -mu_n0, 0.0, 0.0
    if event == 0 and not two_d:
        return lu, 0.0, 0.0, mu_n0, 0.0, 0.0
    return NEVER


@njit(cache=True, _nrt=False, inline="always")
def joint_force(mode, cp, u, ud, s, v, vd):
    """fn and its time derivative fn' in ``mode``."""
    f_u, f_s, f_1, f_v = force_coeffs(mode, cp)
    r, r_v = slip_rates(mode, cp)
    return f_u * u + f_s * s + f_1 + f_v * v, f_u * ud + f_s * (r * ud + r_v * vd) + f_v * vd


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
def limit_of(cp, u, v):
    """The unclipped friction limit of a Jenkins slider at (u, v)."""
    return cp[C_MU_N0] + cp[C_MU_GAMMA] * cp[C_KD] * u + cp[C_LIMIT_V] * v


@njit(cache=True, _nrt=False, inline="always")
def entered_slip(mode, cp, u, s, v):
    """The slip s that makes fn continuous on entering ``mode`` at (u, v) (STICK and a gap
    keep s)."""
    if is_gap(cp):
        return s
    limit = limit_of(cp, u, v)
    if mode == SLIP_POS:
        return u - limit / cp[C_KD]
    if mode == SLIP_NEG:
        return u + limit / cp[C_KD]
    if mode == OPEN:
        return u
    return s


@njit(cache=True, _nrt=False, inline="always")
def closing_mode(cp, ud, vd):
    """The state a 2D tangential row enters where its partner closes (its force 0, the slider
    at u): stuck if |kt u'| <= L' = mu kn v', else slipping along u'."""
    if abs(cp[C_KD] * ud) <= cp[C_LIMIT_V] * vd:
        return STICK
    return SLIP_POS if ud > 0.0 else SLIP_NEG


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
    / 2 two-sided), and the work of its constant force, C_OFFSET u."""
    k, g = cp[C_KD], cp[C_GAP]
    e = 0.5 * k * max(0.0, u - g) ** 2 + cp[C_OFFSET] * u
    if cp[C_LAW] == LAW_GAP_TWO_SIDED:
        e += 0.5 * k * min(0.0, u + g) ** 2
    return e


@njit(cache=True, _nrt=False)
def consistent_mode(mode, cp, u, ud, s, v, vd):
    """(state, s): the contact state that (u, u', s; v, v') admits, given the hinted ``mode``,
    and the slip made consistent with it. Used where a state did not come from a located
    transition: from rest, from a seed, after a Newton update."""
    if is_gap(cp):
        return gap_mode(mode, cp, u), s
    limit = limit_of(cp, u, v)
    if limit <= 0.0:
        mode = OPEN
    elif mode == OPEN:
        if cp[C_LAW] == LAW_2D_TANGENT:
            mode = closing_mode(cp, ud, vd)
            return mode, u if mode == STICK else entered_slip(mode, cp, u, s, v)
        mode = SLIP_POS if ud > 0.0 else SLIP_NEG
    elif mode == STICK:
        fn = cp[C_KD] * (u - s)
        if fn > limit:
            mode = SLIP_POS
        elif fn < -limit:
            mode = SLIP_NEG
    return mode, entered_slip(mode, cp, u, s, v)


@njit(cache=True, _nrt=False, inline="always")
def holds(mode, cp):
    """The contact holds in ``mode``: a Jenkins slider sticks, a gap is pressed (the share of
    the period the results report per contact as stick_fractions)."""
    if is_gap(cp):
        return mode != GAP_APART
    return mode == STICK


@njit(cache=True)
def rest_modes(contact_params):
    """Contact states at rest (u = v = 0, s = 0): a Jenkins slider STICK where its limit is
    positive (mu_n0 > 0), else OPEN; a gap pressed where its gap is negative (an interference
    fit; a 2D contact's normal row where n0 > 0)."""
    k = contact_params.shape[0]
    modes = np.zeros(k, np.int64)
    for j in range(k):
        cp = contact_params[j]
        if is_gap(cp):
            modes[j] = gap_mode(GAP_APART, cp, 0.0)
        else:
            modes[j] = STICK if cp[C_MU_N0] > 0.0 else OPEN
    return modes
