"""Forced resonance peaks synthesised from a nonlinear mode (single-nonlinear-mode method).

Near resonance the forced response is taken as the mode at amplitude a, q = Re(a phi(a)
e^{i Omega t}) with phi the mode's first harmonic normalised to 1 at the response DOF. Projected
on phi (modal mass m = phi^H M phi, viscous modal damping c = phi^H C phi, modal force
f = |phi^H F|):

    | m (omega(a)^2 - Omega^2) + i (c Omega + d(a)) | a = f,    d(a) = (xi(a) m - c) omega(a)

d(a) is the friction's share of the mode's damping, rate-independent (the contacts dissipate
per cycle what they dissipate, at any frequency), while the viscous share c Omega scales with
the forcing frequency. For one DOF and one harmonic this is the forced harmonic balance itself,
so the synthesised peak is exact there. The peak is the largest amplitude a at which the
equation has a solution: a^2 min over Omega of |...|^2 = f^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from tfd_fast.solvers.modes import NonlinearMode

# Newton on d|.|^2/dOmega = 0 for the frequency of the least modal impedance
OMEGA_NEWTON_ITER = 30
PEAK_XTOL = 1e-13  # relative amplitude tolerance of the refined peak


@dataclass(frozen=True)
class ModePeak:
    """A synthesised forced peak: ``amp`` (first harmonic of the response DOF), ``omega`` (the
    forcing frequency of the peak), ``status`` ('ok', or 'out_of_range' when the peak lies
    outside the mode's converged amplitudes: NaN then) and ``message``."""

    amp: float
    omega: float
    status: str
    message: str


def _modal(model, amp, shape1, omega, xi, F):
    """(m, c, f, omega, d) of a mode point: amplitude, first-harmonic shape, omega and xi."""
    phi = shape1 / amp
    m = float(np.real(np.conj(phi) @ model.M @ phi))
    c = float(np.real(np.conj(phi) @ model.C @ phi))
    f = float(abs(np.conj(phi) @ F))
    return m, c, f, omega, (xi * m - c) * omega


def least_impedance(m, c, w, d):
    """(Omega, g) with g = min over Omega of (m (w^2 - Omega^2))^2 + (c Omega + d)^2."""
    W = w
    for _ in range(OMEGA_NEWTON_ITER):
        dg = -4.0 * m * m * W * (w * w - W * W) + 2.0 * c * (c * W + d)
        d2g = -4.0 * m * m * (w * w - 3.0 * W * W) + 2.0 * c * c
        if d2g <= 0:
            break
        step = dg / d2g
        W -= step
        if abs(step) <= 1e-15 * w:
            break
    return W, (m * (w * w - W * W)) ** 2 + (c * W + d) ** 2


def _gap(model, amp, shape1, omega, xi, F):
    """a^2 min_Omega |impedance|^2 - f^2 at a mode point (<= 0: the amplitude a is reached),
    and the frequency of the least impedance."""
    m, c, f, w, d = _modal(model, amp, shape1, omega, xi, F)
    W, g = least_impedance(m, c, w, d)
    return amp**2 * g - f * f, W


def _gap_at(nm, i, F):
    return _gap(nm.model, nm.amps[i], nm.shapes[i, 1], nm.omega[i], nm.xi[i], F)


def mode_peak(
    nm: NonlinearMode, force: np.typing.ArrayLike | None = None, *, refine: bool = True
) -> ModePeak:
    """The forced resonance peak of a structure synthesised from its nonlinear mode.

    The forced resonance peak of the structure under ``force`` synthesised from the nonlinear
    mode ``nm`` (single-nonlinear-mode method, see the module). The peak is bracketed between
    two converged amplitudes of the curve, then refined or interpolated (``refine``).

    Parameters
    ----------
    nm : NonlinearMode
        The nonlinear mode of the structure (tfd.nonlinear_mode).
    force : array_like, optional
        The forcing amplitudes, length n (one per DOF), real or complex, force units; default
        the structure's own force (f0 on the blade for the paper's models).
    refine : bool
        True: solve the mode at trial amplitudes (Brent's method) so that the peak carries no
        interpolation error; False: interpolate it linearly in log(amplitude).

    Returns
    -------
    ModePeak
        ``amp`` (first harmonic of the response DOF, length units), ``omega`` (the forcing
        frequency of the peak, rad per unit time), ``status`` ('ok', or 'out_of_range' with NaN
        values when the peak lies outside the mode's converged amplitudes) and ``message``.

    Raises
    ------
    ValueError
        When ``force`` is not a finite vector of length n, or is zero.
    """
    F = np.asarray(nm.model.force if force is None else force, dtype=complex).reshape(-1)
    if F.shape != (nm.model.ndof,) or not np.all(np.isfinite(F)):
        raise ValueError(f"force must be a finite vector of length {nm.model.ndof}")
    if not np.any(F):
        raise ValueError("the force is zero: there is no forced peak")
    ok = [i for i in np.argsort(nm.amps) if nm.status[i] == "ok"]
    if not ok:
        return ModePeak(math.nan, math.nan, "out_of_range", "no converged amplitude")
    gaps = [_gap_at(nm, i, F)[0] for i in ok]
    # the largest reached amplitude followed by one that is not
    cross = [j for j in range(len(ok) - 1) if gaps[j] <= 0 < gaps[j + 1]]
    if not cross:
        where = "above" if gaps[-1] <= 0 else "below"
        ended = where == "above" and len(ok) < len(nm.amps)
        return ModePeak(
            math.nan,
            math.nan,
            "out_of_range",
            f"the peak lies {where} the mode's converged amplitudes "
            f"[{nm.amps[ok[0]]:.4g}, {nm.amps[ok[-1]]:.4g}]"
            + (": the curve ends there (see the mode's messages)" if ended else ": extend amps"),
        )
    j = cross[-1]
    lo, hi = ok[j], ok[j + 1]
    if not refine:
        t = gaps[j] / (gaps[j] - gaps[j + 1])
        a = math.exp((1 - t) * math.log(nm.amps[lo]) + t * math.log(nm.amps[hi]))
        W = (1 - t) * _gap_at(nm, lo, F)[1] + t * _gap_at(nm, hi, F)[1]
        return ModePeak(a, W, "ok", "interpolated between converged amplitudes")
    return _refined(nm, lo, hi, F)


def _refined(nm, lo, hi, F):
    from scipy.optimize import brentq

    from tfd_fast.solvers.modes import mode_point

    cache = {}

    def gap(a):
        if a not in cache:
            p = mode_point(nm, lo, a)
            if p is None:
                raise RuntimeError(f"the mode did not converge at amplitude {a:.6g}")
            cache[a] = _gap(nm.model, a, p["shape"][1], p["omega"], p["xi"], F)
        return cache[a][0]

    a = brentq(gap, nm.amps[lo], nm.amps[hi], xtol=PEAK_XTOL * nm.amps[lo], rtol=1e-15)
    gap(a)
    return ModePeak(float(a), float(cache[a][1]), "ok", "refined: the mode solved at the peak amplitude")
