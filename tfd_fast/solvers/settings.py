"""Solver settings: frozen dataclasses that check themselves, the one place a setting is
validated (DESIGN section 6, as diffrax's ``__check_init__``).

The solvers take them as ``settings=`` or, as before, as keywords (``steady_state(model, omega,
tol=1e-9)``); the study parsers (study.py, design_study.py) build them from a study's
``solver:`` section, so a bad value gives the same reason in the API (a SettingError) and in
the CLI (a StudyError naming the file and ``solver.<key>``, one line, exit 2). Defaults come
from schema.DEFAULT_SOLVER, DEFAULT_HBM and DEFAULT_MODE. Like schema.py this module imports
neither numba nor the kernels (the input layer reads it).

``tol`` has one meaning in every solver: the estimated error of the solution's state, relative
to the response amplitude (the largest amplitude over the DOFs), and each result's ``residual``
reports that estimate, so the column means the same in time-integration and HBM rows. Time
integration estimates it by the period map's mismatch z(T) - z(0) over the state (velocities
relative to omega times the amplitude). Harmonic balance and nonlinear modes solve by Newton and
estimate it by the Newton step: they stop when a step, max |step| over the Fourier coefficients
relative to the largest DOF's sum_h |(a_h, b_h)| (a nonlinear mode's omega relative to omega,
xi to |xi|, at least 1e-6 omega), is at most tol; the step is taken, which leaves an error of
about its square (quadratic convergence), so the default 1e-8 gives states at rounding. The
line search still decides on the force balance residual; a residual that is exactly zero
converges at once.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

from tfd_fast.errors import SettingError, is_integer, is_real  # noqa: F401 (re-export)
from tfd_fast.schema import DEFAULT_HBM, DEFAULT_MODE, DEFAULT_SOLVER, MAX_HARMONICS

# the stepper needs at least this many steps per period (h omega <= pi / 4)
MIN_STEPS_PER_PERIOD = 8


def integer(key, value, low, high=None, why=""):
    """An int (a Python or numpy integer, not a bool) in [low, high]."""
    if not is_integer(value):
        raise SettingError(key, f"expected an integer, got {value!r}")
    if value < low:
        raise SettingError(key, f"must be >= {low}, got {value!r}")
    if high is not None and value > high:
        raise SettingError(key, f"must be at most {high}{why}, got {value!r}")
    return int(value)


def fraction(key, value):
    """A tolerance: a real number in the open interval (0, 1)."""
    if not is_real(value):
        raise SettingError(key, f"expected a number, got {value!r}")
    if not 0 < value < 1:
        raise SettingError(key, f"must be in (0, 1), got {value!r}")
    return float(value)


def check_harmonics(value):
    """The harmonic count of HBM and nonlinear modes: 1 to MAX_HARMONICS."""
    return integer(
        "harmonics",
        value,
        1,
        MAX_HARMONICS,
        " = MAX_HARMONICS (the cost grows as harmonics^3: 400 take 4 to 8 s a point)",
    )


class _Settings:
    """Shared by the settings classes: the check, the merge with keywords, the dict form."""

    def __post_init__(self):
        for f in fields(self):
            object.__setattr__(self, f.name, self._check(f.name, getattr(self, f.name)))

    @classmethod
    def resolve(cls, settings=None, keywords=None):
        """``settings`` (an instance, or None for the defaults) with the ``keywords`` on top;
        an unknown keyword is a TypeError, as for any function."""
        keywords = dict(keywords or {})
        if settings is None:
            settings = cls()
        elif not isinstance(settings, cls):
            raise TypeError(f"settings must be a {cls.__name__}, got {type(settings).__name__}")
        known = [f.name for f in fields(cls)]
        unknown = sorted(set(keywords) - set(known))
        if unknown:
            raise TypeError(f"unknown {cls.WHAT} setting(s) {unknown}; known: {sorted(known)}")
        return replace(settings, **keywords) if keywords else settings

    def as_dict(self):
        # by hand: dataclasses.asdict deep-copies every field, a tenth of a one-DOF point
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class TISettings(_Settings):
    """Settings of time integration (steady_state, sweep).

    steps_per_period: the least steps per period (>= 8; raised where the model is stiff, so
    that h times the fastest rate stays small; where that would be more than 16384 fine steps,
    at least 256 coarse steps, each halved only where a transition or turning point may lie,
    _kernels/levels.py). tol: the period-map residual that ends the
    shooting iteration: the largest |z(T) - z(0)| over the state (displacements and slips
    relative to the response amplitude, velocities to omega times it), in (0, 1). max_periods:
    the most periods integrated, the Jacobian's included (>= 1). warmup: plain periods before
    Newton when starting from rest, from the describing-function seed (>= 0).
    """

    WHAT = "solver"
    steps_per_period: int = DEFAULT_SOLVER["steps_per_period"]
    tol: float = DEFAULT_SOLVER["tol"]
    max_periods: int = DEFAULT_SOLVER["max_periods"]
    warmup: int = DEFAULT_SOLVER["warmup"]

    @staticmethod
    def _check(key, value):
        if key == "tol":
            return fraction(key, value)
        low = {"steps_per_period": MIN_STEPS_PER_PERIOD, "max_periods": 1}.get(key, 0)
        return integer(key, value, low)


@dataclass(frozen=True)
class HBMSettings(_Settings):
    """Settings of harmonic balance (hbm, hbm_sweep, hbm_branch).

    tol: the estimated relative state error that ends Newton: the last Newton step, max |step|
    over the Fourier coefficients relative to the response amplitude (the largest over the DOFs
    of sum_h |(a_h, b_h)|), in (0, 1); the step is taken, so the error left is about its square
    (module docstring). max_iter: Newton iterations from each start (>= 1). condense: solve
    each Newton step through the contact coordinates (True), densely (False), or choose by size (None).
    stability: each converged point's largest |Floquet multiplier| by Hill's method (floquet,
    stable; solvers/hill.py): True, False, or None (the default: on the points of hbm_branch and
    of a study's table, not of hbm and hbm_sweep). It costs a dense eigenproblem of twice the
    unknowns: measured +80 % a point on the paper's models, +140 % on a 3-DOF blade at 5
    harmonics (benchmarks/results/hbm_convergence.json).
    """

    WHAT = "hbm"
    tol: float = DEFAULT_HBM["tol"]
    max_iter: int = DEFAULT_HBM["max_iter"]
    condense: bool | None = DEFAULT_HBM["condense"]
    stability: bool | None = DEFAULT_HBM["stability"]

    @staticmethod
    def _check(key, value):
        if key == "tol":
            return fraction(key, value)
        if key == "max_iter":
            return integer(key, value, 1)
        if value not in (None, True, False):
            raise SettingError(key, f"must be None, True or False, got {value!r}")
        return None if value is None else bool(value)


@dataclass(frozen=True)
class ModeSettings(_Settings):
    """Settings of nonlinear modes (nonlinear_mode).

    tol: the estimated relative state error that ends Newton: the last Newton step, the
    harmonics relative to the response amplitude, omega relative to omega, xi relative to |xi|
    (at least 1e-6 omega, so an undamped mode has one too), in (0, 1). max_iter: Newton iterations per
    amplitude step (>= 1).
    """

    WHAT = "nonlinear_mode"
    tol: float = DEFAULT_MODE["tol"]
    max_iter: int = DEFAULT_MODE["max_iter"]

    @staticmethod
    def _check(key, value):
        return fraction(key, value) if key == "tol" else integer(key, value, 1)
