"""Steady-state responses by time integration: single points, omega sweeps, time histories.

A thin driver: it validates, packs the model (a Structure, or one of the paper's models through
``to_structure()``) into arrays, calls one nopython kernel for a block of points of a sweep
(_kernels.sweep.sweep_rows, each point by _kernels.shooting.steady_state, seeded from the one
before) and names what comes back: a SteadyState per point, or (sweep_columns, for the runner)
table columns straight from the kernel's arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import lru_cache

import numpy as np

from tfd_fast._kernels import history as _history
from tfd_fast._kernels import shooting as _shooting
from tfd_fast._kernels import sweep as _sweep
from tfd_fast._kernels.integrals import N_MOMENTS
from tfd_fast._kernels.joint import rest_modes
from tfd_fast._kernels.stepper import step_grid
from tfd_fast.errors import is_real
from tfd_fast.schema import (
    GAP_STATES,
    JOINT_STATES,
    OUTPUT_FLOATS,
    TI_MESSAGES,
    TI_STATUSES,
    friction_rows,
)
from tfd_fast.solvers.compiling import announce
from tfd_fast.solvers.packing import TIArrays, packed
from tfd_fast.solvers.settings import TISettings
from tfd_fast.system.model import OneDof, Tunable
from tfd_fast.system.structure import Structure

# kernel status code -> status name (the code is the index in TI_STATUSES)
STATUS = dict(enumerate(TI_STATUSES))
_STATUS_NAMES = np.array(TI_STATUSES, dtype=object)
MESSAGES = TI_MESSAGES


@dataclass(frozen=True)
class SteadyState:
    """One steady periodic response over the period T = 2 pi / omega (DESIGN section 2).

    amp, offset: half the peak-to-peak of x and its mid-point; amp_h1, phase: first harmonic,
    x ~ mean + amp_h1 cos(omega t - phase) (phase in rad); amp_tuner, offset_tuner: the same
    peak-to-peak measures for the tuner y of a Tunable (None for a OneDof or a Structure,
    which have no tuner: see amps, offsets). e_input, e_viscous, e_friction: work of
    the forcing, of the viscous damper and of the joint over one period (e_input = e_viscous +
    e_friction at steady state). stick_fraction: share of the period in STICK; always_stuck: the
    joint never left STICK, so the offset depends on history. periods: periods integrated,
    including the Jacobian's (for hbm: Newton iterations). state, joint_state: the state
    (x, v, s[, y, w]) and joint state at phase 0 of the final period, to seed a neighbouring
    point (``init=``; joint_state None without contacts, and for hbm). residual: the final
    period-map residual (for hbm: the last Newton step; both estimate the state error relative
    to the response amplitude, see settings.py); floquet: the
    largest |Floquet multiplier| of the period map (< 1 for an attracting steady state; NaN
    where it applies but the solver converged without a Jacobian; for hbm, by Hill's method
    from the balance's Jacobian, solvers/hill.py, None where not converged or too large to
    compute). stable: no disturbance grows (ti: the point settled, ok, or repels, unstable;
    hbm: floquet at most 1 + 1e-6), None where not known. steps_per_period: the steps of the
    final period's grid (a stiff model's coarse steps, each of 2^P fine steps where no
    transition lies inside it: _kernels/levels.py; None for hbm).
    method: "ti" (time integration) or "hbm"; harmonics: the harmonic count of hbm (None for
    ti).
    Per DOF and per contact (DESIGN section 7; every model, the paper's included): amps, offsets
    (per DOF, half peak-to-peak and mid-point, in the model's DOF order), e_frictions and
    stick_fractions (per contact, in contact order); amp is amps[response], e_friction the sum
    of e_frictions. joint_states: each contact's joint state at phase 0 of the final period
    (joint_state is the first contact's); stick_fraction is the mean over the contacts and
    always_stuck means that no contact slips. For a Structure, state is (q, v, s) at phase 0.
    A tfd.Gap has no friction work, its stick_fractions entry is the share of the period it is
    pressed, its joint_states entry one of schema.GAP_STATES (pressed_pos, pressed_neg, open),
    and it never makes a point always_stuck (it holds no history). force_means, force_amps_h1
    (per contact): the mean and the first harmonic's amplitude of each contact's force fn_j
    over the period, exact in both methods (ti: integrals along the orbit; hbm: the AFT's
    coefficients); a 2D contact's normal row holds N - n0, so its mean normal force is n0 plus
    that row's entry and the amplitude of N's first harmonic that row's entry.
    """

    omega: float
    amp: float
    offset: float
    amp_h1: float
    phase: float
    amp_tuner: float | None
    offset_tuner: float | None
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
    floquet: float | None
    steps_per_period: int | None
    joint_state: str | None
    state: np.ndarray = field(repr=False)
    method: str = "ti"
    sweep: str = "none"
    harmonics: int | None = None
    amps: np.ndarray | None = field(default=None, repr=False)
    offsets: np.ndarray | None = field(default=None, repr=False)
    e_frictions: np.ndarray | None = field(default=None, repr=False)
    stick_fractions: np.ndarray | None = field(default=None, repr=False)
    joint_states: tuple | None = None
    stable: bool | None = None
    force_means: np.ndarray | None = field(default=None, repr=False)
    force_amps_h1: np.ndarray | None = field(default=None, repr=False)

    @property
    def coefficients(self) -> np.ndarray | None:
        """hbm: the Fourier coefficients of every DOF, shape (n, 2H + 1), rows in the model's DOF
        order: q_i(t) = c[i, 0] + sum_h c[i, 2h - 1] cos(h omega t) + c[i, 2h] sin(h omega t)
        (length units); None for ti (its orbit is time_history's)."""
        if self.method != "hbm" or self.amps is None:
            return None
        n, nb = len(self.amps), 2 * self.harmonics + 1
        return np.array(self.state[: n * nb]).reshape(n, nb)


_STEADY_STATE_FIELDS = frozenset(f.name for f in fields(SteadyState))


def _steady_state_of(values):
    """The SteadyState with these field values (a dict with every field, checked), made without
    the frozen dataclass's __init__: that sets each of its 29 fields through object.__setattr__,
    which was a third of a one-period point's Python time (9 of 30 us). Still frozen: it is
    the same class."""
    if values.keys() != _STEADY_STATE_FIELDS:
        raise TypeError(f"SteadyState fields: {sorted(values.keys() ^ _STEADY_STATE_FIELDS)}")
    r = object.__new__(SteadyState)
    r.__dict__.update(values)
    return r


# the fields of a SteadyState that are one number or word (the columns of to_frame): the
# table's outputs and the solver's account of the point
SCALAR_FIELDS = (
    "omega",
    *OUTPUT_FLOATS,
    "always_stuck",
    "stable",
    "periods",
    "converged",
    "method",
    "harmonics",
    "status",
    "message",
)


def states_frame(states):
    """A DataFrame of steady states, one row each: SCALAR_FIELDS (per-DOF and per-contact
    arrays stay on the states)."""
    import pandas as pd

    return pd.DataFrame([{name: getattr(r, name) for name in SCALAR_FIELDS} for r in states])


def _check_omega(omega):
    if not is_real(omega):
        raise TypeError(f"omega must be a number, got {omega!r}")
    if not (math.isfinite(omega) and omega > 0):
        raise ValueError(f"omega must be finite and > 0, got {omega!r}")
    return float(omega)


def _solver_settings(solver, settings=None):
    """The checked settings (settings.TISettings: ``settings`` with the keywords on top) as the
    dict the driver reads (a copy: the caller may change it). Keywords alone are checked once
    per distinct set (a study's runner passes the same ones for every line)."""
    if settings is None:
        try:
            key = tuple(sorted((name, type(v), v) for name, v in solver.items()))
            hash(key)
        except TypeError:
            key = None  # an unhashable value: TISettings says why it is wrong
        if key is not None:
            return dict(_checked_keywords(key))
    return TISettings.resolve(settings, solver).as_dict()


@lru_cache(maxsize=64)
def _checked_keywords(key):
    """TISettings from keywords as a dict; key: sorted (name, type, value) triples (the type
    keeps True apart from 1, which compare and hash alike)."""
    return TISettings.resolve(None, {name: v for name, _, v in key}).as_dict()


# a converged point with its largest |Floquet multiplier| at least this is neutrally stable
NEUTRAL_FLOQUET = 1.0 - 1e-6
# points of a sweep per kernel call (_kernels.sweep): between calls the runner's stop request
# (an interrupt) is seen, so a thread ends within this many points of it
SWEEP_BLOCK = 32


def _packed(model) -> TIArrays:
    return packed(model).ti


def _seed(pk, init):
    """Augmented state and contact states to start from: rest, or a previous TI result of the
    same model (an HBM result or another model's raises; a non-finite state starts from rest)."""
    n, k = pk.n, pk.k
    z = np.zeros(2 * n + k + 3)
    rest = rest_modes(pk.ks.cp)
    if init is None:
        return z, rest
    if not isinstance(init, SteadyState):
        raise TypeError("init must be a SteadyState from a previous call (or None for rest)")
    if init.method != "ti":
        raise TypeError(
            f"init must be a time-integration result (steady_state, sweep), got a "
            f"{init.method} result: its state is harmonic coefficients, not a state "
            "at phase 0"
        )
    q = init.state
    states = init.joint_states if init.joint_states is not None else (init.joint_state,)
    if q.shape != (2 * n + k,) or len(states) != k:
        raise ValueError(
            f"init is a result of another model: its state has {q.size} entries "
            f"and {len(states)} contact(s), this model needs {2 * n + k} and {k}"
        )
    if not np.all(np.isfinite(q)):
        return z, rest
    z[: 2 * n + k] = q
    names = _state_names(pk.ks.cp)
    return z, np.array([names[j].index(s) for j, s in enumerate(states)], np.int64)


def _state_names(cp):
    """Per contact, the names of its states by code: a Jenkins joint's, or a gap's."""
    return [JOINT_STATES if friction else GAP_STATES for friction in friction_rows(cp)]


def _init_orbit(pk, init):
    """(result vector, friction work per contact, omega) of the orbit ``init`` for the kernel's
    continuation rules (_kernels.sweep.continued_seed: status, amplitude and first harmonic
    read); zeros without one."""
    R = _shooting
    out0, efric0 = np.zeros(R.N_RESULT), np.zeros(pk.k)
    if init is None:
        return out0, efric0, 0.0
    out0[R.R_STATUS] = TI_STATUSES.index(init.status)
    out0[R.R_AMP], out0[R.R_AMP_H1], out0[R.R_PHASE] = init.amp, init.amp_h1, init.phase
    efric0[:] = init.e_frictions
    return out0, efric0, float(init.omega)


def steady_state(
    model: Structure | OneDof | Tunable,
    omega: float,
    *,
    init: SteadyState | None = None,
    settings: TISettings | None = None,
    **solver,
) -> SteadyState:
    """Steady periodic response of ``model`` to its harmonic force at ``omega``, by exact time
    integration and Newton shooting.

    From rest (the first guess is the one-term balance with each contact's describing
    function, seed.rest_seed) or from the final state of a previous result (continuation);
    Newton on the period map with its exact Jacobian.

    Parameters
    ----------
    model : Structure, OneDof or Tunable
        The structure and its contacts (the paper's models through ``to_structure()``).
    omega : float
        The forcing frequency, rad per unit time (> 0).
    init : SteadyState, optional
        A time-integration result of the same model to start from (continuation).
    settings : TISettings, optional
        Solver settings; keywords in ``solver`` go on top of them.
    **solver
        steps_per_period (minimum; raised where the model is stiff), tol (the largest
        |z(T) - z(0)| of the period map over the state, relative to the response amplitude;
        not HBM's tol, see settings.py), max_periods (every integrated period counts), warmup
        (plain periods before Newton when starting from rest).

    Returns
    -------
    SteadyState
        Amplitudes in the model's length unit, energies per period in its work unit; ``status``
        and ``message`` say whether it converged.
    """
    announce("ti")
    pk = _packed(model)
    return _solve(pk, _check_omega(omega), init, _solver_settings(solver, settings), "none")


def _solve(pk, omega, init, s, sweep_label):
    """One point, inputs already checked."""
    return _results(pk, _sweep_raw(pk, [omega], init, s), sweep_label)[0]


@dataclass(frozen=True)
class _Raw:
    """What the kernel wrote along a sweep, one row per visited omega (in visit order): the
    result vectors (_shooting.R_* layout), the final states at phase 0 (augmented, length
    2n + k + 3) and their contact states, the final periods' accumulators (acc_layout), and
    per DOF and contact (_shooting.per_dof) the amplitudes, offsets and stick fractions."""

    omegas: list
    out: np.ndarray
    z: np.ndarray
    modes: np.ndarray
    acc: np.ndarray
    dof: np.ndarray


def _sweep_raw(pk, omegas, init, s, stop=None):
    """Steady states at ``omegas`` (checked floats, in visit order), each seeded from the one
    before (the first from ``init``; after a diverged point, from rest with warm-up), written
    by the kernel into the rows of a _Raw: no Python object per point. ``stop``: a
    threading.Event; once it is set, the remaining points are not computed (None returned)."""
    n, k, m = pk.n, pk.k, len(omegas)
    raw = _Raw(
        list(omegas),
        np.zeros((m, _shooting.N_RESULT)),
        np.zeros((m, 2 * n + k + 3)),
        np.zeros((m, k), np.int64),
        np.zeros((m, pk.layout[5])),
        np.zeros((m, 2 * n + k)),
    )
    z0, modes0 = _seed(pk, init)
    out0, efric0, omega0 = _init_orbit(pk, init)
    # from rest the kernel starts from the describing-function balance (seed.rest_seed);
    # a seed from a neighbouring steady state is already on the branch: no plain warm-up
    warmup0 = s["warmup"] if init is None else 0
    w = np.array(raw.omegas, dtype=np.float64)
    for first in range(0, m, SWEEP_BLOCK):
        if stop is not None and stop.is_set():
            return None
        _sweep.sweep_rows(
            pk.ks,
            pk.resp,
            w,
            pk.rate,
            s["steps_per_period"],
            s["tol"],
            s["max_periods"],
            s["warmup"],
            z0,
            modes0,
            warmup0,
            init is None,
            out0,
            efric0,
            omega0,
            pk.rigid,
            pk.slots,
            first,
            min(first + SWEEP_BLOCK, m),
            raw.out,
            raw.z,
            raw.modes,
            raw.acc,
            raw.dof,
        )
    return raw


_FLOAT_FIELDS = [
    (name, getattr(_shooting, "R_" + name.upper()))
    for name in ("amp", "offset", "amp_h1", "phase", "e_input", "e_viscous", "e_friction", "stick_fraction")
]


def _message(status, always_stuck, neutral):
    """The message of a point: its status's, said more precisely where it converged (neutral:
    its largest |Floquet multiplier| is 1)."""
    message = MESSAGES[status]
    if status == "ok" and always_stuck:
        message = "converged; the joint never slips, so the offset depends on history"
    if status == "ok" and neutral:
        message += (
            "; neutrally stable (|Floquet multiplier| = 1): transients of an undamped motion never die out"
        )
    return message


# _message of every (status code, always stuck, neutral), at index code * 4 + stuck * 2 + neutral
_MESSAGE_TABLE = np.array(
    [
        _message(status, stuck, neutral)
        for status in TI_STATUSES
        for stuck in (False, True)
        for neutral in (False, True)
    ],
    dtype=object,
)


def _ranges(pk, raw):
    """(amps, offsets): per row of a _Raw and DOF, half the peak-to-peak and the mid-point."""
    return raw.dof[:, : pk.n], raw.dof[:, pk.n : 2 * pk.n]


def _message_index(code, stuck, floquet):
    """Index of a point's message in _MESSAGE_TABLE (elementwise for arrays of status codes,
    always-stuck flags and Floquet radii, or for one point's Python numbers)."""
    return code * 4 + stuck * 2 + (floquet >= NEUTRAL_FLOQUET)


def _statuses(out):
    """(status codes, always stuck, messages) of the rows of the kernel's result vectors."""
    R = _shooting
    codes = out[:, R.R_STATUS].astype(np.int64)
    stuck = out[:, R.R_ALWAYS_STUCK] != 0.0
    return codes, stuck, _MESSAGE_TABLE[_message_index(codes, stuck, out[:, R.R_FLOQUET])]


def _force_moments(moments, omegas, k):
    """(mean, first-harmonic amplitude) of each contact's force per point, from the period
    integrals of fn, fn cos, fn sin (rows: points; stepper.acc_layout's moment block)."""
    m = moments.reshape(len(moments), k, N_MOMENTS)
    period_ = (2.0 * np.pi / np.asarray(omegas, dtype=float))[:, None]
    return m[:, :, 0] / period_, 2.0 * np.hypot(m[:, :, 1], m[:, :, 2]) / period_


def _results(pk, raw, sweep="none"):
    """Every point of a _Raw as a SteadyState. The per-DOF and per-contact arrays are taken for
    the whole block at once and each point's scalars read as Python numbers: numpy's per-call
    cost on short arrays would be most of the time of a point (and of a single point's)."""
    R = _shooting
    n, k = pk.n, pk.k
    efric = pk.layout[2]
    # rows of the block's arrays (views: the block is this call's own)
    amps, offsets = _ranges(pk, raw)
    stick_fractions = raw.dof[:, 2 * n :]
    e_frictions = raw.acc[:, efric : efric + k]
    force_means, force_amps = _force_moments(
        raw.acc[:, efric + k : efric + (1 + N_MOMENTS) * k], raw.omegas, k
    )
    states = raw.z[:, : 2 * n + k]
    tuner = amps[:, 1].tolist() if pk.tuner else None  # only a Tunable has the tuner (DOF 1)
    tuner_offsets = offsets[:, 1].tolist() if pk.tuner else None
    points = []
    names = _state_names(pk.ks.cp)
    for i, (o, modes) in enumerate(zip(raw.out.tolist(), raw.modes.tolist())):
        code, stuck = int(o[R.R_STATUS]), o[R.R_ALWAYS_STUCK] != 0.0
        status = STATUS[code]
        joint_states = tuple(names[j][m] for j, m in enumerate(modes))
        points.append(
            _steady_state_of(
                dict(
                    omega=raw.omegas[i],
                    **{name: o[j] for name, j in _FLOAT_FIELDS},
                    amp_tuner=tuner[i] if pk.tuner else None,
                    offset_tuner=tuner_offsets[i] if pk.tuner else None,
                    always_stuck=stuck,
                    periods=int(o[R.R_PERIODS]),
                    converged=status == "ok",
                    status=status,
                    message=_MESSAGE_TABLE[_message_index(code, stuck, o[R.R_FLOQUET])],
                    residual=o[R.R_RESIDUAL],
                    floquet=o[R.R_FLOQUET],
                    steps_per_period=int(o[R.R_STEPS]),
                    joint_state=joint_states[0] if k else None,
                    state=states[i],
                    method="ti",
                    sweep=sweep,
                    harmonics=None,
                    amps=amps[i],
                    offsets=offsets[i],
                    e_frictions=e_frictions[i],
                    stick_fractions=stick_fractions[i],
                    force_means=force_means[i],
                    force_amps_h1=force_amps[i],
                    joint_states=joint_states,
                    stable=_stable_of(status),
                )
            )
        )
    return points


def _sweep_setup(model, omegas, direction, solver, settings):
    """(packed model, solver settings, omegas in visit order), all checked."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    pk = _packed(model)
    s = _solver_settings(solver, settings)
    omegas = _sorted_omegas(omegas)
    return pk, s, omegas[::-1] if direction == "down" else omegas


def _sorted_omegas(omegas):
    """The omegas as checked floats, increasing: at once where they are all finite positive
    float64 (a study's grid), one by one otherwise (naming the first bad one)."""
    try:
        w = np.asarray(omegas)
    except (TypeError, ValueError):
        w = None
    if w is not None and w.dtype == np.float64 and w.ndim == 1 and np.isfinite(w).all() and (w > 0).all():
        return np.sort(w).tolist()
    return sorted(_check_omega(w) for w in omegas)


def sweep(
    model: Structure | OneDof | Tunable,
    omegas,
    *,
    direction: str = "up",
    init: SteadyState | None = None,
    settings: TISettings | None = None,
    **solver,
) -> list[SteadyState]:
    """Steady states along ``omegas``, each seeded from the previous point (continuation).

    Parameters
    ----------
    model : Structure, OneDof or Tunable
        The structure and its contacts (the paper's models through ``to_structure()``).
    omegas : sequence of float
        Forcing frequencies, rad per unit time.
    direction : {"up", "down"}
        "up" visits omegas in increasing order, "down" in decreasing order; up and down sweeps
        can end on different branches where several steady states coexist.
    init : SteadyState, optional
        A result to start the first point from.
    settings, **solver
        As for steady_state.

    Returns
    -------
    list of SteadyState
        In the order visited. A point that diverged does not seed the next one (it restarts
        from rest).
    """
    announce("ti")
    pk, s, omegas = _sweep_setup(model, omegas, direction, solver, settings)
    raw = _sweep_raw(pk, omegas, init, s)
    return _results(pk, raw, direction)


# (column, result index) of the table columns read straight from the kernel's result vector
_RESULT_COLUMNS = _FLOAT_FIELDS + [
    (name, getattr(_shooting, "R_" + name.upper())) for name in ("residual", "floquet")
]


def _stable_of(status):
    """A time-integration point's stability: True where it settled (ok: a run reaches it),
    False where it repels (unstable), None where the period map did not close."""
    return True if status == "ok" else (False if status == "unstable" else None)


def sweep_columns(model, omegas, *, direction="up", stop=None, settings=None, **solver):
    """sweep(model, omegas, ...) as table columns (a dict: omega, schema.OUTPUT_FLOATS,
    always_stuck, converged, periods, steps_per_period, harmonics, status, message), rows in the
    order visited, the same numbers bit for bit but without a SteadyState per point: the
    runner's way, which holds the GIL for only a few microseconds a point. ``stop``: a
    threading.Event that ends the sweep early (None is returned)."""
    announce("ti")
    pk, s, omegas = _sweep_setup(model, omegas, direction, solver, settings)
    raw = _sweep_raw(pk, omegas, None, s, stop)
    if raw is None:
        return None
    R, out = _shooting, raw.out
    cols = {"omega": np.array(raw.omegas), **{name: out[:, i].copy() for name, i in _RESULT_COLUMNS}}
    if pk.tuner:  # the tuner is DOF 1
        amps, offsets = _ranges(pk, raw)
        cols["amp_tuner"], cols["offset_tuner"] = amps[:, 1].copy(), offsets[:, 1].copy()
    else:  # no tuner: null, not a measured 0 (as SteadyState's None)
        cols["amp_tuner"] = cols["offset_tuner"] = [None] * len(omegas)
    codes, stuck, messages = _statuses(out)
    cols.update(
        stable=[_stable_of(name) for name in _STATUS_NAMES[codes]],
        always_stuck=stuck,
        converged=codes == R.OK,
        periods=out[:, R.R_PERIODS].astype(np.int64),
        steps_per_period=out[:, R.R_STEPS].astype(np.int64),
        harmonics=[None] * len(omegas),  # not a harmonic balance
        coefficients=[None] * len(omegas),
        status=_STATUS_NAMES[codes].tolist(),
        message=messages.tolist(),
    )
    return cols


@dataclass(frozen=True)
class TimeHistory:
    """Response sampled on the step grid: t; x, the response DOF; y, the tuner (Tunable; 0
    otherwise); fn, the first contact's joint force; joint_state, its state (codes into
    JOINT_STATES: 0 stick, 1 slip_pos, 2 slip_neg, 3 open). q (every DOF, columns in DOF
    order), fns and joint_states (every contact) hold the whole structure."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    fn: np.ndarray
    joint_state: np.ndarray
    q: np.ndarray | None = field(default=None, repr=False)
    fns: np.ndarray | None = field(default=None, repr=False)
    joint_states: np.ndarray | None = field(default=None, repr=False)


def time_history(
    model: Structure | OneDof | Tunable,
    omega: float,
    periods: int,
    *,
    init: SteadyState | None = None,
    steps_per_period: int = 256,
) -> TimeHistory:
    """Integrate ``periods`` periods from rest (or from ``init``) and sample the step grid.

    Parameters
    ----------
    model : Structure, OneDof or Tunable
        The structure and its contacts (the paper's models through ``to_structure()``).
    omega : float
        The forcing frequency, rad per unit time.
    periods : int
        Forcing periods to integrate (>= 1).
    init : SteadyState, optional
        A time-integration result to start from (its state at phase 0).
    steps_per_period : int
        Samples per period (the integration is exact between them).

    Returns
    -------
    TimeHistory
        The response, joint forces and joint states at each sample.
    """
    announce("history")
    pk = _packed(model)
    omega = _check_omega(omega)
    if not (isinstance(periods, (int, np.integer)) and periods >= 1):
        raise ValueError(f"periods must be an integer >= 1, got {periods!r}")
    _solver_settings({"steps_per_period": steps_per_period})
    n_steps, levels = step_grid(pk.rate, omega, steps_per_period)
    z0, modes0 = _seed(pk, init)
    n, k = pk.n, pk.k
    rec = np.zeros((periods * n_steps + 1, n + 2 * k))
    _history.time_history(
        pk.ks,
        pk.resp,
        omega,
        n_steps,
        levels,
        z0,
        modes0,
        pk.slots,
        rec,
        np.zeros_like(z0),
        np.zeros(k, np.int64),
    )
    t = np.arange(periods * n_steps + 1) * (2.0 * math.pi / omega / n_steps)
    q, fns, states = rec[:, :n].copy(), rec[:, n : n + k].copy(), rec[:, n + k :].astype(np.int8)
    zeros = np.zeros(len(t))
    return TimeHistory(
        t=t,
        x=q[:, pk.resp].copy(),
        y=q[:, 1].copy() if pk.tuner else zeros,
        fn=fns[:, 0].copy() if k else zeros.copy(),
        joint_state=states[:, 0].copy() if k else np.full(len(t), 3, np.int8),
        q=q,
        fns=fns,
        joint_states=states,
    )
