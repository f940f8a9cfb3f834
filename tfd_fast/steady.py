"""Steady-state responses by time integration: single points, omega sweeps, time histories.

A thin driver: it validates, packs the model into arrays, calls one nopython kernel per point
(_kernels.shooting.steady_state) and names what comes back.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ._kernels import history as _history
from ._kernels import shooting as _shooting
from ._kernels.joint import OPEN, STICK
from ._kernels.stepper import steps_per_period as steps_per_period_for
from .model import OneDof, Tunable

STATUS = {_shooting.OK: "ok", _shooting.NOT_CONVERGED: "not_converged",
          _shooting.DIVERGED: "diverged", _shooting.DRIFT: "drift",
          _shooting.UNSTABLE: "unstable", _shooting.ENERGY_MISMATCH: "energy_mismatch"}
MESSAGES = {
    "ok": "converged: period-map residual below tol",
    "not_converged": "period-map residual still above tol after max_periods periods",
    "diverged": "the response became non-finite",
    "drift": "the tuner has no spring (kd1 = 0) and runs away: no periodic steady state",
    "unstable": "a periodic solution, but it repels (largest |Floquet multiplier| > 1): "
                "a run from rest would not settle on it",
    "energy_mismatch": "the period map closes, but the work of the forcing does not match the "
                       "dissipation: no genuine steady state (resonance without damping?)",
}
JOINT_STATES = ("stick", "slip_pos", "slip_neg", "open")

DEFAULT_SOLVER = {"steps_per_period": 256, "tol": 1e-8, "max_periods": 2000, "warmup": 4}


@dataclass(frozen=True)
class SteadyState:
    """One steady periodic response over the period T = 2 pi / omega (DESIGN section 2).

    amp, offset: half the peak-to-peak of x and its mid-point; amp_h1, phase: first harmonic,
    x ~ mean + amp_h1 cos(omega t - phase) (phase in rad); amp_tuner, offset_tuner: the same
    peak-to-peak measures for y (0 for the one-DOF model). e_input, e_viscous, e_friction: work of
    the forcing, of the viscous damper and of the joint over one period (e_input = e_viscous +
    e_friction at steady state). stick_fraction: share of the period in STICK; always_stuck: the
    joint never left STICK, so the offset depends on history. periods: periods integrated,
    including the Jacobian's. state, joint_state: the state (x, v, s[, y, w]) and joint state at
    phase 0 of the final period, to seed a neighbouring point (``init=``). residual: the final
    period-map residual; floquet: the largest |Floquet multiplier| of the period map (< 1 for an
    attracting steady state; NaN where the solver converged without a Jacobian, and for hbm).
    method: "ti" (time integration) or "hbm"; harmonics: the harmonic count of hbm (0 for ti).
    Per DOF and per contact (DESIGN section 7; every model, the paper's included): amps, offsets
    (per DOF, half peak-to-peak and mid-point, in the model's DOF order), e_frictions and
    stick_fractions (per contact, in contact order); amp is amps[response], e_friction the sum
    of e_frictions.
    """

    omega: float
    amp: float
    offset: float
    amp_h1: float
    phase: float
    amp_tuner: float
    offset_tuner: float
    e_input: float
    e_viscous: float
    e_friction: float
    stick_fraction: float
    always_stuck: bool
    periods: int
    converged: bool
    status: str
    message: str
    residual: float
    floquet: float
    steps_per_period: int
    joint_state: str
    state: np.ndarray = field(repr=False)
    method: str = "ti"
    sweep: str = "none"
    harmonics: int = 0
    amps: np.ndarray | None = field(default=None, repr=False)
    offsets: np.ndarray | None = field(default=None, repr=False)
    e_frictions: np.ndarray | None = field(default=None, repr=False)
    stick_fractions: np.ndarray | None = field(default=None, repr=False)


def _check_model(model):
    if not isinstance(model, (OneDof, Tunable)):
        raise TypeError(f"model must be OneDof or Tunable, got {type(model).__name__}")
    return model.to_array(), (8 if isinstance(model, Tunable) else 6)


def _check_omega(omega):
    if isinstance(omega, bool) or not isinstance(omega, (int, float, np.floating, np.integer)):
        raise TypeError(f"omega must be a number, got {omega!r}")
    if not (math.isfinite(omega) and omega > 0):
        raise ValueError(f"omega must be finite and > 0, got {omega!r}")
    return float(omega)


def _solver_settings(solver):
    unknown = set(solver) - set(DEFAULT_SOLVER)
    if unknown:
        raise TypeError(f"unknown solver setting(s) {sorted(unknown)}; known: {sorted(DEFAULT_SOLVER)}")
    s = {**DEFAULT_SOLVER, **solver}
    if not (isinstance(s["steps_per_period"], (int, np.integer)) and s["steps_per_period"] >= 8):
        raise ValueError(f"steps_per_period must be an integer >= 8, got {s['steps_per_period']!r}")
    if not (isinstance(s["tol"], (int, float)) and 0 < s["tol"] < 1):
        raise ValueError(f"tol must be in (0, 1), got {s['tol']!r}")
    for key in ("max_periods", "warmup"):
        if not (isinstance(s[key], (int, np.integer)) and s[key] >= 0):
            raise ValueError(f"{key} must be an integer >= 0, got {s[key]!r}")
    return s


def _seed(model, d, init):
    """Full augmented state and joint state to start from: rest, or a previous result."""
    z = np.zeros(d)
    if init is None:
        return z, (STICK if model.mu_n0 > 0 else OPEN)
    if not isinstance(init, SteadyState):
        raise TypeError("init must be a SteadyState from a previous call (or None for rest)")
    q = init.state
    idx = _shooting.unknowns(d)
    if q.shape != idx.shape or not np.all(np.isfinite(q)):
        return z, (STICK if model.mu_n0 > 0 else OPEN)
    z[idx] = q
    return z, JOINT_STATES.index(init.joint_state)


def steady_state(model, omega, *, init=None, **solver) -> SteadyState:
    """Steady periodic response of ``model`` to f0 cos(omega t).

    From rest (init=None) or from the final state of a previous result (continuation). Solver
    settings: steps_per_period (minimum; raised where the model is stiff), tol (period-map
    residual, scaled by the amplitude), max_periods, warmup (plain periods before Newton when
    starting from rest).
    """
    p, d = _check_model(model)
    return _solve(model, p, d, _check_omega(omega), init, _solver_settings(solver), "none")


def _solve(model, p, d, omega, init, s, sweep_label):
    """One point, inputs already checked (steady_state and sweep share it)."""
    z0, mode0 = _seed(model, d, init)
    out = np.zeros(_shooting.N_RESULT)
    z_out = np.zeros(d)
    # a seed from a neighbouring steady state is already on the branch: no plain warm-up
    warmup = s["warmup"] if init is None else 0
    _shooting.steady_state(p, d, omega, s["steps_per_period"], s["tol"], s["max_periods"],
                           warmup, z0, mode0, out, z_out)
    return _result(omega, out, z_out, d, sweep_label)


_FLOAT_FIELDS = [(name, getattr(_shooting, "R_" + name.upper())) for name in (
    "amp", "offset", "amp_h1", "phase", "amp_tuner", "offset_tuner", "e_input", "e_viscous",
    "e_friction", "stick_fraction")]


def _result(omega, out, z_out, d, sweep="none"):
    R = _shooting
    status = STATUS[int(out[R.R_STATUS])]
    message = MESSAGES[status]
    always_stuck = bool(out[R.R_ALWAYS_STUCK])
    if status == "ok" and always_stuck:
        message = "converged; the joint never slips, so the offset depends on history"
    if status == "ok" and out[R.R_FLOQUET] >= 1.0 - 1e-6:
        message += ("; neutrally stable (|Floquet multiplier| = 1): transients of an "
                    "undamped motion never die out")
    return SteadyState(
        omega=omega, **{name: float(out[i]) for name, i in _FLOAT_FIELDS},
        always_stuck=always_stuck,
        periods=int(out[R.R_PERIODS]), converged=status == "ok", status=status, message=message,
        residual=float(out[R.R_RESIDUAL]), floquet=float(out[R.R_FLOQUET]), steps_per_period=int(out[R.R_STEPS]),
        joint_state=JOINT_STATES[int(out[R.R_MODE])], state=z_out[_shooting.unknowns(d)].copy(),
        sweep=sweep)


def sweep(model, omegas, direction="up", *, init=None, **solver) -> list[SteadyState]:
    """Steady states along ``omegas``, each seeded from the previous point (continuation).

    direction "up" visits omegas in increasing order, "down" in decreasing order; up and down
    sweeps can end on different branches where several steady states coexist. Results come in
    the order visited. A point that diverged does not seed the next one (it restarts from rest).
    """
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    p, d = _check_model(model)
    s = _solver_settings(solver)
    omegas = sorted(_check_omega(w) for w in omegas)
    if direction == "down":
        omegas = omegas[::-1]
    results = []
    seed = init
    for w in omegas:
        r = _solve(model, p, d, w, seed, s, direction)
        results.append(r)
        seed = None if r.status == "diverged" else r
    return results


@dataclass(frozen=True)
class TimeHistory:
    """Response sampled on the step grid: t, x, y (0 for one-DOF), joint force fn, joint state
    (codes into JOINT_STATES: 0 stick, 1 slip_pos, 2 slip_neg, 3 open)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    fn: np.ndarray
    joint_state: np.ndarray


def time_history(model, omega, periods, *, init=None, steps_per_period=256) -> TimeHistory:
    """Integrate ``periods`` forcing periods from rest (or from ``init``) and sample the grid."""
    p, d = _check_model(model)
    omega = _check_omega(omega)
    if not (isinstance(periods, (int, np.integer)) and periods >= 1):
        raise ValueError(f"periods must be an integer >= 1, got {periods!r}")
    _solver_settings({"steps_per_period": steps_per_period})
    n = steps_per_period_for(p, d, omega, steps_per_period)
    z0, mode0 = _seed(model, d, init)
    rec = np.zeros((periods * n + 1, 4))
    _history.time_history(p, d, omega, n, z0, mode0, rec, np.zeros(d))
    t = np.arange(periods * n + 1) * (2.0 * math.pi / omega / n)
    return TimeHistory(t=t, x=rec[:, 0].copy(), y=rec[:, 1].copy(), fn=rec[:, 2].copy(),
                       joint_state=rec[:, 3].astype(np.int8))
