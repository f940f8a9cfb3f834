"""The friction joint (Jenkins element with a displacement-dependent limit) as linear algebra.

In every joint state the equations of motion are linear with harmonic forcing. The kernels carry
an augmented state ``Z`` in which the forcing is itself a state (``cos``, ``sin`` of omega t and a
constant 1), so each joint state is a homogeneous linear ODE ``Z' = M Z`` that is integrated
exactly. Layout of ``Z`` (d = 6 for the one-DOF model, 8 for the tunable one):

    X V S [Y W] ONE COS SIN

x, v: blade displacement and velocity; s: accumulated slip; y, w: tuner displacement and
velocity; the first d - 3 entries are the dynamic state, the last three the forcing. The joint force, the friction limit and every transition condition are linear
functionals of ``Z``, stored as vectors, so events are roots of scalar functions of time.
"""
import numpy as np
from numba import njit

# joint states
STICK = 0
SLIP_POS = 1
SLIP_NEG = 2
OPEN = 3
N_MODES = 4

# positions in the augmented state
X = 0
V = 1
S = 2
Y = 3
W = 4

# positions in the parameter vector (model.PARAM_NAMES)
P_M, P_C, P_K, P_F0, P_KD, P_MU_N0, P_MU_GAMMA, P_MD, P_KD1 = range(9)


@njit(cache=True, inline="always")
def slip_rate_factor(mode, mu_gamma):
    """ds/du' in each joint state: s' = factor * u' (DESIGN section 2)."""
    if mode == SLIP_POS:
        return 1.0 - mu_gamma
    if mode == SLIP_NEG:
        return 1.0 + mu_gamma
    if mode == OPEN:
        return 1.0
    return 0.0


@njit(cache=True)
def mode_data(p, d, omega):
    """Matrices and functionals of the four joint states for parameters ``p`` at ``omega``.

    Returns (M, F, G, Lf): M[mode] the system matrix (Z' = M Z); F[mode] the joint force
    functional (fn = F[mode] . Z); G[mode, e] the two leave-conditions, written so that the joint
    stays in ``mode`` while G[mode, e] . Z <= 0; Lf the unclipped friction limit
    mu_n0 + mu_gamma kd u.
    """
    m, c, k, f0 = p[P_M], p[P_C], p[P_K], p[P_F0]
    kd, mu_n0, mu_gamma, md, kd1 = p[P_KD], p[P_MU_N0], p[P_MU_GAMMA], p[P_MD], p[P_KD1]
    tunable = d == 8
    ONE, COS, SIN = d - 3, d - 2, d - 1
    M = np.zeros((N_MODES, d, d))
    F = np.zeros((N_MODES, d))
    G = np.zeros((N_MODES, 2, d))
    Lf = np.zeros(d)
    Lf[ONE] = mu_n0
    Lf[X] = mu_gamma * kd
    if tunable:
        Lf[Y] = -mu_gamma * kd
    # joint force per state
    F[STICK, X] = kd
    F[STICK, S] = -kd
    if tunable:
        F[STICK, Y] = -kd
    F[SLIP_POS, :] = Lf
    F[SLIP_NEG, :] = -Lf
    for mode in range(N_MODES):
        A = M[mode]
        A[X, V] = 1.0
        A[V, X] = -k / m
        A[V, V] = -c / m
        A[V, COS] = f0 / m
        A[V, :] -= F[mode] / m
        A[COS, SIN] = -omega
        A[SIN, COS] = omega
        r = slip_rate_factor(mode, mu_gamma)
        A[S, V] = r
        if tunable:
            A[S, W] = -r
            A[Y, W] = 1.0
            A[W, Y] = -kd1 / md
            A[W, :] += F[mode] / md
    # leave conditions, each <= 0 inside the state
    G[STICK, 0, :] = F[STICK] - Lf          # fn reaches +L
    G[STICK, 1, :] = -F[STICK] - Lf         # fn reaches -L
    G[SLIP_POS, 0, V] = -1.0                # u' turns negative
    G[SLIP_NEG, 0, V] = 1.0                 # u' turns positive
    if tunable:
        G[SLIP_POS, 0, W] = 1.0
        G[SLIP_NEG, 0, W] = -1.0
    G[SLIP_POS, 1, :] = -Lf                 # limit reaches 0: contact opens
    G[SLIP_NEG, 1, :] = -Lf
    G[OPEN, 0, :] = Lf                      # limit turns positive: contact closes
    G[OPEN, 1, ONE] = -1.0                  # (no second way out)
    return M, F, G, Lf


@njit(cache=True)
def dot(a, b):
    acc = 0.0
    for i in range(a.shape[0]):
        acc += a[i] * b[i]
    return acc


@njit(cache=True)
def joint_rate(Z, d):
    """u' = x' - y'."""
    if d == 8:
        return Z[V] - Z[W]
    return Z[V]


@njit(cache=True)
def next_mode(mode, event, Z, d):
    """The state entered when ``event`` (0 or 1) of ``mode`` fires."""
    if mode == STICK:
        return SLIP_POS if event == 0 else SLIP_NEG
    if mode == OPEN:
        return SLIP_POS if joint_rate(Z, d) > 0.0 else SLIP_NEG
    return STICK if event == 0 else OPEN


@njit(cache=True)
def enter_mode(Z, mode, p, d):
    """Make the slip ``s`` of Z exactly consistent with ``mode`` (fn continuous at a switch)."""
    u = Z[X] - Z[Y] if d == 8 else Z[X]
    limit = p[P_MU_N0] + p[P_MU_GAMMA] * p[P_KD] * u
    if mode == SLIP_POS:
        Z[S] = u - limit / p[P_KD]
    elif mode == SLIP_NEG:
        Z[S] = u + limit / p[P_KD]
    elif mode == OPEN:
        Z[S] = u


@njit(cache=True)
def consistent_mode(Z, mode, p, d):
    """The joint state that ``Z`` admits, given the hinted ``mode``; fixes ``s`` to match.

    Used at the start of a period (from rest, from a seed, or after a Newton update), where the
    state need not have come from a located transition.
    """
    u = Z[X] - Z[Y] if d == 8 else Z[X]
    limit = p[P_MU_N0] + p[P_MU_GAMMA] * p[P_KD] * u
    if limit <= 0.0:
        mode = OPEN
    elif mode == STICK or mode == OPEN:
        fn = p[P_KD] * (u - Z[S])
        if mode == OPEN:
            # re-closing contact slides in the direction of motion
            mode = SLIP_POS if joint_rate(Z, d) > 0.0 else SLIP_NEG
        elif fn > limit:
            mode = SLIP_POS
        elif fn < -limit:
            mode = SLIP_NEG
    enter_mode(Z, mode, p, d)
    return mode
