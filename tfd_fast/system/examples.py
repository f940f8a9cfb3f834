"""Example structures a damper designer would start from (DESIGN section 7), as Structures.

    cantilever_blade()               3 lumped masses on a cantilever, a friction damper at the tip
    cantilever_blade(tuner=True)     the same blade with the tunable damper at the tip, tuned to
                                     the blade's first bending mode (paper Eq. 4)
    bladed_disk(24, engine_order=3)  24 sectors (a disk DOF and a blade DOF each), an
                                     under-platform damper per blade, a travelling-wave force
    bladed_disk(24, mistuning=0.02)  the same with seeded random blade-stiffness mistuning
    fe_beam(8)                       a clamped FE beam in SI units (16 DOFs), a contact near the
                                     clamp: a user's reduced model (save_nlvib_mat writes it as
                                     another tool does)

The matrices come from a few physical parameters (written out below), never from hand-typed
arrays, so that the tests, the benchmarks and the example studies all use the same models.
Units are any consistent set; the defaults put the first resonance near omega = 1 as in the
paper's dimensionless models.
"""

from __future__ import annotations

import math

import numpy as np

from tfd_fast.errors import ParameterError, ParameterTypeError, is_integer, is_real
from tfd_fast.system.structure import Contact, Structure

# the cantilever's nodes at x/L = 1/3, 2/3, 1; a uniform beam lumped onto them puts a third of
# its mass on each inner node and a sixth on the tip (the root's sixth sits on the clamp)
BLADE_NODES = (1 / 3, 2 / 3, 1.0)
BLADE_MASS_SHARES = (1 / 3, 1 / 3, 1 / 6)
BLADE_DOFS = ("inner", "mid", "tip")
DAMPER_KINDS = ("neighbours", "disk")


def _positive(name, value):
    if not is_real(value):
        raise ParameterTypeError(name, f"{name} must be a number, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(name, f"{name} must be finite and > 0, got {value!r}")
    return float(value)


def _cantilever_flexibility(nodes):
    """Static flexibility of a massless Euler-Bernoulli cantilever (EI = L = 1) at ``nodes``:
    a_ij = x_i^2 (3 x_j - x_i) / 6 for x_i <= x_j (deflection at x_i of a unit load at x_j)."""
    x = np.asarray(nodes, float)
    lo, hi = np.minimum.outer(x, x), np.maximum.outer(x, x)
    return lo**2 * (3 * hi - lo) / 6


def blade_matrices(mass=1.0, omega_1=1.0):
    """M and K of the bare 3-DOF lumped cantilever blade (DOFs inner, mid, tip: transverse
    deflections at x/L = 1/3, 2/3, 1; rotations condensed out).

    mass: the beam's total mass; omega_1: its first bending frequency (rad per time unit), which
    fixes EI / L^3. Returns (M, K); K is the inverse of the cantilever flexibility, scaled so that
    the lowest eigenfrequency of (K, M) is omega_1.
    """
    mass, omega_1 = _positive("mass", mass), _positive("omega_1", omega_1)
    M = mass * np.diag(BLADE_MASS_SHARES)
    K = np.linalg.inv(_cantilever_flexibility(BLADE_NODES))
    K = 0.5 * (K + K.T)
    lowest = _lowest_eigenvalue(K, M)
    return M, K * (omega_1**2 / lowest)


def _lowest_eigenvalue(K, M):
    # M is diagonal and positive here: symmetric scaling M^-1/2 K M^-1/2 keeps eigvalsh usable
    s = 1 / np.sqrt(np.diag(M))
    return float(np.linalg.eigvalsh(K * np.outer(s, s))[0])


def cantilever_blade(
    *,
    tuner=False,
    dampers=("tip",),
    mass=1.0,
    omega_1=1.0,
    damping_ratio=0.02,
    f0=1.0,
    kd=0.03,
    mu_n0=0.5,
    mu_gamma=0.0,
    kd1=0.003,
    md=None,
) -> Structure:
    """A 3-DOF lumped cantilever blade with friction dampers (see ``blade_matrices``).

    tuner=False: a friction damper from each DOF named in ``dampers`` (of inner, mid, tip) to
      ground; contact j is named after its DOF (``tip``, ``mid``). DOFs inner, mid, tip.
    tuner=True: the tip damper is the paper's tunable damper: a fourth DOF ``tuner`` of mass md
      on a spring kd1 to ground, joined to the tip by the Jenkins contact ``tip`` (w = e_tip -
      e_tuner). md defaults to (kd1 + kd) / omega_1^2, which puts the stuck tuner's frequency
      on the blade's first bending mode (paper Eq. 4). Other ``dampers`` go to ground.
    damping_ratio: viscous damping of the first bending mode; C = (2 damping_ratio / omega_1) K
      (stiffness-proportional, so higher modes are damped more; the tuner has none).
    f0: amplitude of the tip force f0 cos(omega t). kd, mu_n0, mu_gamma: every contact's joint
      stiffness, friction limit at rest and its coupling (DESIGN section 2); kd is the joint
      spring (paper Kd2) of the tunable damper. The response DOF is the tip.

    Defaults: mass 1 and omega_1 = 1 give the first mode a tip-normalised modal mass and
    stiffness of 0.273; kd = 0.03 and md = 0.033 are about 11 % of them, the paper's ratios.
    """
    M, K = blade_matrices(mass, omega_1)
    zeta = float(damping_ratio)
    if not (math.isfinite(zeta) and zeta >= 0):
        raise ParameterError("damping_ratio", f"damping_ratio must be >= 0, got {damping_ratio!r}")
    C = (2 * zeta / omega_1) * K
    dampers = (dampers,) if isinstance(dampers, str) else tuple(dampers)
    for d in dampers:
        if d not in BLADE_DOFS:
            raise ParameterError("dampers", f"a damper sits on one of {BLADE_DOFS}, got {d!r}")
    if len(set(dampers)) != len(dampers):
        raise ParameterError("dampers", f"a DOF is named twice in dampers {dampers}")
    names = BLADE_DOFS
    force = np.array([0.0, 0.0, f0])
    if tuner:
        kd1 = float(kd1)
        if not (math.isfinite(kd1) and kd1 >= 0):
            raise ParameterError("kd1", f"kd1 must be >= 0, got {kd1!r}")
        md = (kd1 + kd) / omega_1**2 if md is None else _positive("md", md)
        M, K, C = (np.pad(a, ((0, 1), (0, 1))) for a in (M, K, C))
        M[3, 3], K[3, 3] = md, kd1
        names, force = names + ("tuner",), np.append(force, 0.0)
    tip = BLADE_DOFS.index("tip")
    contacts = tuple(
        Contact(kd, mu_n0, mu_gamma, dofs=(tip, 3), name="tip")
        if tuner and d == "tip"
        else Contact(kd, mu_n0, mu_gamma, dof=BLADE_DOFS.index(d), name=d)
        for d in dampers
    )
    return Structure(M, K, C=C, force=force, contacts=contacts, dof_names=names, response="tip")


def mistuning_pattern(n_sectors, seed=0) -> np.ndarray:
    """The seeded random mistuning pattern: n_sectors standard-normal draws (numpy
    default_rng(seed)), shifted to zero mean and scaled to unit standard deviation, so that a
    spread s gives blade stiffnesses k_b (1 + s p_i) with mean k_b and relative deviation s."""
    n = int(n_sectors)
    p = np.random.default_rng(seed).standard_normal(n)
    p -= p.mean()
    sd = p.std()
    return p / sd if sd > 0 else p


def bladed_disk(
    n_sectors,
    *,
    engine_order=1,
    mistuning=None,
    seed=0,
    blade_mass=1.0,
    blade_stiffness=1.0,
    disk_mass=2.0,
    disk_stiffness=5.0,
    coupling=10.0,
    damping_ratio=0.01,
    f0=1.0,
    kd=0.1,
    mu_n0=0.5,
    mu_gamma=0.0,
    damper="neighbours",
) -> Structure:
    """A lumped bladed disk of n_sectors (>= 3) identical sectors, 2 n_sectors DOFs.

    Sector i has a disk DOF ``disk<i>`` (mass disk_mass, spring disk_stiffness to ground, a
    spring ``coupling`` to the disk DOFs of sectors i - 1 and i + 1, cyclically) and a blade DOF
    ``blade<i>`` (mass blade_mass on a spring blade_stiffness_i to its disk DOF). DOF order:
    disk0, blade0, disk1, blade1, ...; the response is blade0.

    damper: one under-platform damper per blade, contact ``upd<i>``, kd, mu_n0, mu_gamma each:
      "neighbours": between the platforms of blade i and blade i + 1 (u = q_blade_i -
      q_blade_{i+1}), the usual place of an under-platform damper; "disk": between blade i and
      its disk DOF (u = q_blade_i - q_disk_i).
    engine_order: the travelling-wave force f0 cos(omega t - 2 pi EO i / N) on blade i, written as
      the complex amplitude f0 exp(-2 pi i EO i / N) (Re(force e^{i omega t}), DESIGN section 7).
      In the tuned disk it excites only the modes of nodal diameter EO mod N (or N - that).
    mistuning: None (tuned), a relative spread s (blade_stiffness_i = blade_stiffness (1 + s p_i),
      p = mistuning_pattern(n_sectors, seed)), or a sequence of n_sectors relative deviations.
    damping_ratio: C = (2 damping_ratio / omega_b) K_tuned, omega_b = sqrt(blade_stiffness /
      blade_mass) (stiffness-proportional damping of the tuned disk; mistuning changes K only).
    """
    if not is_integer(n_sectors) or n_sectors < 3:
        raise ParameterError("n_sectors", f"n_sectors must be an integer >= 3, got {n_sectors!r}")
    if not is_integer(engine_order):
        raise ParameterTypeError("engine_order", f"engine_order must be an integer, got {engine_order!r}")
    if damper not in DAMPER_KINDS:
        raise ParameterError("damper", f"damper must be one of {DAMPER_KINDS}, got {damper!r}")
    n = int(n_sectors)
    mb, kb = _positive("blade_mass", blade_mass), _positive("blade_stiffness", blade_stiffness)
    deviation = _deviations(n, mistuning, seed)
    M = np.diag(np.tile([_positive("disk_mass", disk_mass), mb], n))
    K_tuned = _disk_stiffness(n, kb * np.ones(n), float(disk_stiffness), float(coupling))
    K = _disk_stiffness(n, kb * (1 + deviation), float(disk_stiffness), float(coupling))
    zeta = float(damping_ratio)
    if not (math.isfinite(zeta) and zeta >= 0):
        raise ParameterError("damping_ratio", f"damping_ratio must be >= 0, got {damping_ratio!r}")
    C = (2 * zeta / math.sqrt(kb / mb)) * K_tuned
    force = np.zeros(2 * n, complex)
    force[1::2] = f0 * np.exp(-2j * np.pi * int(engine_order) * np.arange(n) / n)
    contacts = tuple(
        Contact(
            kd,
            mu_n0,
            mu_gamma,
            name=f"upd{i}",
            dofs=(2 * i + 1, 2 * ((i + 1) % n) + 1) if damper == "neighbours" else (2 * i + 1, 2 * i),
        )
        for i in range(n)
    )
    names = tuple(f"{part}{i}" for i in range(n) for part in ("disk", "blade"))
    return Structure(M, K, C=C, force=force, contacts=contacts, dof_names=names, response="blade0")


def _deviations(n, mistuning, seed):
    """Relative blade-stiffness deviations of the n blades (see bladed_disk)."""
    if mistuning is None:
        return np.zeros(n)
    if np.ndim(mistuning) == 0:
        if not is_real(mistuning):
            raise ParameterTypeError(
                "mistuning", f"mistuning must be a number or a sequence, got {mistuning!r}"
            )
        deviation = float(mistuning) * mistuning_pattern(n, seed)
    else:
        deviation = np.asarray(mistuning, float).reshape(-1)
        if deviation.shape != (n,):
            raise ParameterError("mistuning", f"mistuning must hold {n} deviations, got {deviation.size}")
    if not np.all(np.isfinite(deviation)) or np.any(deviation <= -1):
        raise ParameterError("mistuning", "mistuning leaves a blade stiffness <= 0 or non-finite")
    return deviation


def _disk_stiffness(n, k_blades, k_ground, k_coupling):
    """Stiffness of the lumped disk: DOF 2i disk i, 2i + 1 blade i."""
    if not (k_ground >= 0 and k_coupling >= 0) or not math.isfinite(k_ground + k_coupling):
        raise ParameterError("disk_stiffness", "disk_stiffness and coupling must be >= 0")
    K = np.zeros((2 * n, 2 * n))
    for i in range(n):
        d, b, d_next = 2 * i, 2 * i + 1, 2 * ((i + 1) % n)
        for (p, q), k in (((d, b), k_blades[i]), ((d, d_next), k_coupling)):
            K[p, p] += k
            K[q, q] += k
            K[p, q] -= k
            K[q, p] -= k
        K[d, d] += k_ground
    return K


# Euler-Bernoulli beam elements: two nodes, (deflection, rotation) at each (4 DOFs)
BEAM_NODE_DOFS = 2


def _beam_element(EI, rhoA, le):
    """The element stiffness and consistent mass matrices of an Euler-Bernoulli beam element of
    length le (DOFs w1, theta1, w2, theta2; SI: N/m, kg)."""
    k = (
        EI
        / le**3
        * np.array(
            [
                [12, 6 * le, -12, 6 * le],
                [6 * le, 4 * le**2, -6 * le, 2 * le**2],
                [-12, -6 * le, 12, -6 * le],
                [6 * le, 2 * le**2, -6 * le, 4 * le**2],
            ]
        )
    )
    m = (
        rhoA
        * le
        / 420
        * np.array(
            [
                [156, 22 * le, 54, -13 * le],
                [22 * le, 4 * le**2, 13 * le, -3 * le**2],
                [54, 13 * le, 156, -22 * le],
                [-13 * le, -3 * le**2, -22 * le, 4 * le**2],
            ]
        )
    )
    return k, m


def fe_beam(
    n_elements: int = 8,
    *,
    length: float = 0.5,
    width: float = 0.04,
    thickness: float = 0.004,
    youngs_modulus: float = 210e9,
    density: float = 7850.0,
    damping_ratio: float = 0.005,
    contact_node: int = 2,
    kd: float = 5e7,
    mu_n0: float = 1.0,
    mu_gamma: float = 0.0,
    tip_force: float = 0.2,
) -> Structure:
    """A clamped Euler-Bernoulli beam in SI units, as a user's reduced FE model: ``n_elements``
    equal elements, a deflection and a rotation at each free node (2 n_elements DOFs, named
    w1, t1, ..., the tip's deflection the response), consistent mass, stiffness-proportional
    damping giving ``damping_ratio`` in the first bending mode, a Jenkins contact to ground on
    the deflection of node ``contact_node`` (kd in N/m, mu_n0 in N), a force ``tip_force`` (N)
    on the tip's deflection. The defaults: a 0.5 m x 40 mm x 4 mm steel strip, first bending
    mode near 85 rad/s free; its stiffest modes are some 10^4 times faster."""
    if not is_integer(n_elements) or n_elements < 2:
        raise ParameterError("n_elements", f"n_elements must be an integer >= 2, got {n_elements!r}")
    if not (isinstance(contact_node, (int, np.integer)) and 1 <= contact_node <= n_elements):
        raise ParameterError(
            "contact_node", f"contact_node must be a node in 1..{n_elements}, got {contact_node!r}"
        )
    EI = _positive("youngs_modulus", youngs_modulus) * width * thickness**3 / 12
    rhoA = _positive("density", density) * _positive("width", width) * _positive("thickness", thickness)
    le = _positive("length", length) / n_elements
    size = BEAM_NODE_DOFS * (n_elements + 1)
    K, M = np.zeros((size, size)), np.zeros((size, size))
    k, m = _beam_element(EI, rhoA, le)
    for e in range(n_elements):
        s = slice(BEAM_NODE_DOFS * e, BEAM_NODE_DOFS * e + 4)
        K[s, s] += k
        M[s, s] += m
    K, M = K[BEAM_NODE_DOFS:, BEAM_NODE_DOFS:], M[BEAM_NODE_DOFS:, BEAM_NODE_DOFS:]  # the clamp
    omega_1 = math.sqrt(_lowest_eigenvalue(K, M))
    C = 2 * _positive("damping_ratio", damping_ratio) / omega_1 * K
    n = K.shape[0]
    force = np.zeros(n)
    force[n - BEAM_NODE_DOFS] = tip_force
    names = tuple(f"{kind}{i}" for i in range(1, n_elements + 1) for kind in ("w", "t"))
    contact = Contact(kd, mu_n0, mu_gamma, dof=BEAM_NODE_DOFS * (contact_node - 1), name="root")
    return Structure(M, K, C=C, force=force, contacts=(contact,), dof_names=names, response=f"w{n_elements}")


def save_nlvib_mat(structure: Structure, path) -> None:
    """Write ``structure`` as another vibration tool (NLvib) writes a reduced model to a MATLAB
    file: M, D (damping), K, Fex1 (a column), W (a column per contact) and T_tip (a row
    selecting the response DOF)."""
    import scipy.io

    a = structure.arrays()
    T = np.zeros((1, structure.ndof))
    T[0, structure.response] = 1.0
    scipy.io.savemat(
        path, {"M": a.M, "D": a.C, "K": a.K, "Fex1": a.force_re.reshape(-1, 1), "W": a.W.T.copy(), "T_tip": T}
    )
