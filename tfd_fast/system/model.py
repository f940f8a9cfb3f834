"""The two damper models of the paper as frozen, self-checking parameter sets.

Both share one friction joint (a Jenkins element: spring ``kd`` in series with a Coulomb contact
whose limit ``L(u) = max(0, mu_n0 + mu_gamma * kd * u)`` follows the joint displacement u).
Units are any consistent set; the paper uses dimensionless values (m = 1, k = 0.9, f0 = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from tfd_fast.errors import ParameterError, ParameterTypeError, is_real  # noqa: F401 (re-export)
from tfd_fast.system.structure import Contact, Packable, Structure


def _check(obj, positive=(), non_negative=()):
    for f in fields(obj):
        value = getattr(obj, f.name)
        if not is_real(value):
            raise ParameterTypeError(f.name, f"{f.name} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ParameterError(f.name, f"{f.name} must be finite, got {value!r}")
        object.__setattr__(obj, f.name, float(value))
    for name in positive:
        if getattr(obj, name) <= 0:
            raise ParameterError(name, f"{name} must be > 0, got {getattr(obj, name)!r}")
    for name in non_negative:
        if getattr(obj, name) < 0:
            raise ParameterError(name, f"{name} must be >= 0, got {getattr(obj, name)!r}")
    if abs(obj.mu_gamma) >= 1:
        raise ParameterError(
            "mu_gamma", f"|mu_gamma| must be < 1 (the slip law degenerates), got {obj.mu_gamma!r}"
        )


@dataclass(frozen=True, kw_only=True)
class _Blade(Packable):
    """What both models share: the blade, the forcing and the friction joint."""

    m: float
    c: float
    k: float
    f0: float
    kd: float
    mu_n0: float
    mu_gamma: float

    @property
    def omega_b(self) -> float:
        """Natural frequency of the bare blade, sqrt(k/m) (rad per time unit)."""
        return math.sqrt(self.k / self.m)


@dataclass(frozen=True, kw_only=True)
class OneDof(_Blade):
    """Blade with the conventional friction damper (paper Fig. 1, Eq. 1).

    m, c, k : blade modal mass, viscous damping, stiffness.
    f0      : forcing amplitude of f0 cos(omega t).
    kd      : joint (blade-damper interface) stiffness.
    mu_n0   : friction limit at zero joint displacement (mu N0); negative means open at rest.
    mu_gamma: coupling of the friction limit to the joint displacement (mu gamma), |mu_gamma| < 1.
    """

    model = "one_dof"
    ndof = 1

    def __post_init__(self):
        _check(self, positive=("m", "k", "kd"), non_negative=("c",))

    def to_structure(self):
        """This model as a ``Structure``: DOF 0 the blade, the joint to ground (w = e_0)."""
        return Structure(
            [[self.m]],
            [[self.k]],
            C=[[self.c]],
            force=[self.f0],
            contacts=(Contact(self.kd, self.mu_n0, self.mu_gamma, dof=0, name="joint"),),
            dof_names=("blade",),
            response=0,
        )


@dataclass(frozen=True, kw_only=True)
class Tunable(_Blade):
    """Blade with the tunable friction damper (paper Fig. 9, Eqs. 5 and 6).

    As OneDof, plus the tuner: mass ``md`` on a spring ``kd1`` to ground (paper Md, Kd1);
    ``kd`` is the joint spring between blade and tuner (paper Kd2).
    """

    md: float
    kd1: float

    model = "tunable"
    ndof = 2

    def __post_init__(self):
        _check(self, positive=("m", "k", "kd", "md"), non_negative=("c", "kd1"))

    def to_structure(self):
        """This model as a ``Structure``: DOF 0 the blade, DOF 1 the tuner (md, kd1 to ground),
        the joint between them (w = e_0 - e_1, u = x - y)."""
        return Structure(
            np.diag([self.m, self.md]),
            np.diag([self.k, self.kd1]),
            C=np.diag([self.c, 0.0]),
            force=[self.f0, 0.0],
            contacts=(Contact(self.kd, self.mu_n0, self.mu_gamma, dofs=(0, 1), name="joint"),),
            dof_names=("blade", "tuner"),
            response=0,
        )

    @property
    def omega_d(self) -> float:
        """Tuning frequency of the stuck tuner, sqrt((kd1 + kd)/md) (paper Eq. 4)."""
        return math.sqrt((self.kd1 + self.kd) / self.md)


def tuned_md(omega_d: float, kd_total: float) -> float:
    """Tuner mass that puts the stuck-tuner frequency on ``omega_d`` (paper Eq. 4).

    md = kd_total / omega_d**2.

    Parameters
    ----------
    omega_d : float
        The tuning frequency sqrt((kd1 + kd)/md), rad per unit time; finite and > 0.
    kd_total : float
        kd1 + kd (the paper's Kd1 + Kd2): the tuner spring to ground plus the joint spring,
        stiffness units (force per length unit); finite and > 0.

    Returns
    -------
    float
        The tuner mass md, mass units.

    Raises
    ------
    ValueError
        When ``omega_d`` or ``kd_total`` is not finite and > 0.
    """
    if not (math.isfinite(omega_d) and omega_d > 0):
        raise ValueError(f"omega_d must be finite and > 0, got {omega_d!r}")
    if not (math.isfinite(kd_total) and kd_total > 0):
        raise ValueError(f"kd1 + kd must be finite and > 0, got {kd_total!r}")
    return kd_total / omega_d**2
