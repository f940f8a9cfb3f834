"""Microslip: the Iwan element, Jenkins sliders in parallel on one direction (issue 28, item 3).

A flat contact slips partly before it slips whole: its outer rim slides while the centre
sticks. Iwan's model writes that as a continuum of Jenkins elements (a spring in series with a
Coulomb slider) acting in parallel on the same joint displacement u, each slider breaking at its
own displacement phi; rho(phi) d phi is the stiffness of the elements that break in
(phi, phi + d phi), so their slip force is phi rho(phi) d phi. Segalman's four-parameter density
(D. J. Segalman, "A four-parameter Iwan model for lap-type joints", J. Appl. Mech. 72, 2005):

    rho(phi) = R phi^chi  on 0 < phi < phi_max,  plus  S delta(phi - phi_max),

set by the stuck stiffness K_T = integral of rho, the force of macroslip F_S = integral of
phi rho (every slider slipping), the exponent chi (-1 < chi; 0 is the uniform density, the
classic Iwan model) and beta = S / (the continuous part's stiffness). Then

    phi_max = F_S (1 + beta) / (K_T (beta + (chi + 1) / (chi + 2)))
    R = F_S (chi + 1) / (phi_max^(chi + 2) (beta + (chi + 1) / (chi + 2)))
    S = F_S beta / (phi_max (beta + (chi + 1) / (chi + 2)))

and, below macroslip, the closed forms this module checks the sliders against: the backbone
(first loading) F(u) = R u^(chi+2) / (chi+2) + R u (phi_max^(chi+1) - u^(chi+1)) / (chi+1) + S u,
and the energy dissipated in a cycle of amplitude a (any waveform with one maximum and one
minimum a period, by Masing's rules) D(a) = 4 R a^(chi+3) / ((chi+2)(chi+3)).

tfd-fast integrates the element as ``sliders`` Jenkins contacts (tfd.Contact with mu_gamma = 0),
exactly: each slider's stick, slip and their transitions are those of the Jenkins joint, in
every solver. The continuous part is cut into bins of equal stiffness (equal shares of
phi^(chi+1)); each bin's slider has the bin's stiffness and the bin's slip force (so the sum of
the stiffnesses is K_T and of the slip forces F_S, exactly), and the delta is one more slider.
The discrete element's own dissipation, sum_i 4 f_i (a - phi_i) over the sliders that slip
(phi_i = f_i / k_i < a), converges to D(a) as the sliders increase.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tfd_fast.errors import ParameterError, ParameterTypeError, is_integer
from tfd_fast.system.structure import Contact, _number

# the sliders of the continuous part by default: the discrete dissipation is then 0.4 % below the
# continuous element's at 0.6 of the macroslip displacement (chi = -0.5; tests/test_iwan.py)
DEFAULT_SLIDERS = 20


@dataclass(frozen=True, eq=False)
class Iwan:
    """Segalman's four-parameter Iwan element on u = w . q, as ``sliders`` Jenkins contacts.

    kt      : K_T, the stiffness while every slider sticks (force per length), > 0.
    fs      : F_S, the force at which every slider slips (macroslip), > 0.
    chi     : the density's exponent, > -1: the micro-slip dissipation grows as a^(3 + chi)
              (default -0.5, Segalman's lap joints; 0 is the uniform density, the classic Iwan
              model).
    beta    : the stiffness of the sliders that break last, at phi_max, as a share of the
              others', >= 0 (0: none).
    sliders : the sliders of the continuous part (one more where beta > 0); one slider with
              beta = 0 is Contact(kd=kt, mu_n0=fs), whatever chi.
    w, dof, dofs : where it acts, as for Contact.
    name    : its name; its sliders are the contacts ``<name>_0``, ``<name>_1``, ...
    """

    kt: float
    fs: float
    chi: float = -0.5
    beta: float = 0.0
    sliders: int = DEFAULT_SLIDERS
    w: np.ndarray | None = None
    dof: int | None = None
    dofs: tuple[int, int] | None = None
    name: str = "iwan"

    def __post_init__(self):
        for pname in ("kt", "fs", "chi", "beta"):
            object.__setattr__(self, pname, _number(pname, getattr(self, pname)))
        if not (self.kt > 0 and self.fs > 0):
            raise ParameterError("kt", f"kt and fs must be > 0, got kt={self.kt!r}, fs={self.fs!r}")
        if not self.chi > -1:
            raise ParameterError("chi", f"chi must be > -1 (the density's integral), got {self.chi!r}")
        if self.beta < 0:
            raise ParameterError("beta", f"beta must be >= 0, got {self.beta!r}")
        if not is_integer(self.sliders) or self.sliders < 1:
            raise ParameterError("sliders", f"sliders must be an integer >= 1, got {self.sliders!r}")
        if not isinstance(self.name, str):
            raise ParameterTypeError("name", f"an Iwan element's name must be a string, got {self.name!r}")
        Contact(1.0, 1.0, w=self.w, dof=self.dof, dofs=self.dofs)  # checks where it acts

    def density(self) -> tuple[float, float, float]:
        """(R, S, phi_max) of the density rho = R phi^chi on (0, phi_max) + S delta(phi_max)."""
        chi, beta = self.chi, self.beta
        ratio = beta + (chi + 1.0) / (chi + 2.0)
        phi_max = self.fs * (1.0 + beta) / (self.kt * ratio)
        R = self.fs * (chi + 1.0) / (phi_max ** (chi + 2.0) * ratio)
        S = self.fs * beta / (phi_max * ratio)
        return R, S, phi_max

    def slider_table(self) -> tuple[np.ndarray, np.ndarray]:
        """(stiffness, slip force) of each slider: the continuous part in ``sliders`` bins of
        equal stiffness, then the delta's slider where beta > 0."""
        _, S, phi_max = self.density()
        stiffness = self.kt / (1.0 + self.beta)  # of the continuous part
        strength = self.fs - S * phi_max  # its slip forces' sum
        # bin edges at equal shares t of phi^(chi + 1), the continuous stiffness below phi; the
        # share of the slip force below phi is t^((chi + 2) / (chi + 1))
        t = np.arange(self.sliders + 1) / self.sliders
        k = stiffness * np.diff(t)
        f = strength * np.diff(t ** ((self.chi + 2.0) / (self.chi + 1.0)))
        if self.beta > 0:
            k, f = np.append(k, S), np.append(f, S * phi_max)
        return k, f

    def slider_names(self) -> tuple[str, ...]:
        """The sliders' contact names, ``<name>_<i>``, in slider_table's order."""
        return tuple(f"{self.name}_{i}" for i in range(self.sliders + (self.beta > 0)))

    def contacts(self) -> tuple[Contact, ...]:
        """The sliders as Jenkins contacts (mu_gamma = 0), named as slider_names."""
        where = dict(w=self.w, dof=self.dof, dofs=self.dofs)
        return tuple(
            Contact(float(ki), float(fi), 0.0, **where, name=name)
            for name, ki, fi in zip(self.slider_names(), *self.slider_table())
        )

    def backbone(self, u: float) -> float:
        """The continuous element's force on first loading from rest to the displacement u
        (a number; odd in u, F_S past phi_max)."""
        R, S, phi_max = self.density()
        a = abs(_number("u", u))
        if a >= phi_max:
            return math.copysign(self.fs, u)
        c1, c2 = self.chi + 1.0, self.chi + 2.0
        return math.copysign(R * a**c2 / c2 + R * a * (phi_max**c1 - a**c1) / c1 + S * a, u)

    def dissipation(self, a: float) -> float:
        """The continuous element's energy dissipated in a cycle of amplitude a (half the range
        of u), below macroslip (a <= phi_max)."""
        R, _, phi_max = self.density()
        a = _number("a", a)
        if a < 0:
            raise ParameterError("a", f"an amplitude is >= 0, got {a!r}")
        if a > phi_max:
            raise ParameterError("a", f"the closed form holds below macroslip, a <= {phi_max:g}")
        c2, c3 = self.chi + 2.0, self.chi + 3.0
        return 4.0 * R * a**c3 / (c2 * c3)
