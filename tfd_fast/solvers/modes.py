"""Nonlinear modes of friction-damped structures: natural frequency and damping ratio against
amplitude (the extended periodic motion concept, Krack 2015; DESIGN section 9).

The unforced structure gets a self-excitation -xi M q' that makes the damped mode periodic:

    M q'' + (C - xi M) q' + K q + sum_j w_j fn_j(w_j . q) = 0

With H harmonics (exact AFT per contact, _kernels/aft.py) the unknowns are the harmonics of q,
omega and xi; a phase condition (the response DOF's first-harmonic sine coefficient is 0) and an
amplitude constraint (its cosine coefficient is the requested amplitude) close the system.
``damping_ratio = xi / (2 omega)``: the viscous damping ratio that dissipates, per cycle, what
the structure's damping and the contacts dissipate together. For one DOF, one harmonic and
mu_gamma = 0 this is the Jenkins describing function of DESIGN section 2:
omega^2 = (k + a1/A)/m and xi = c/m + W/(pi m omega A^2), W the friction work per cycle.

The curve is continued in amplitude from the linear mode at rest (each contact stuck if it is
closed at rest, mu_n0 > 0, else open) through micro-slip to gross slip and separation; each
requested amplitude is reached from the previous one by a secant predictor in log(amplitude)
and Newton, with smaller steps where Newton fails; past a turn of the amplitude in arc length
(mode_arc.py). ``tfd.mode_peak`` (design/synthesis.py) synthesises the forced resonance peak
from the curve (single-nonlinear-mode method).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from tfd_fast._kernels import hbm as _hbm_k
from tfd_fast._kernels import modes as _k
from tfd_fast._kernels.joint import OPEN, rest_modes
from tfd_fast.errors import is_integer, is_real
from tfd_fast.schema import C_GAP, C_KD, C_MU_GAMMA, C_MU_N0, MODE_MESSAGES, friction_rows
from tfd_fast.solvers.compiling import announce
from tfd_fast.solvers.continuation import StepControl
from tfd_fast.solvers.hbm import _check_harmonics
from tfd_fast.solvers.packing import packed, structure_of
from tfd_fast.solvers.settings import ModeSettings
from tfd_fast.system.structure import Structure

if TYPE_CHECKING:
    from tfd_fast.system.model import OneDof, Tunable

# continuation in log(amplitude): the largest step (a factor 2), and the smallest a failed step
# is halved to before the amplitude is reported not converged
MAX_LOG_STEP = math.log(2.0)
MIN_LOG_STEP = 1e-4
# a corrector farther than this from the predictor (omega relatively; the amplitude-normalised
# shape relative to its largest entry) left the branch: the step is retried smaller
JUMP_OMEGA = 0.05
JUMP_SHAPE = 0.25
# the linear start lies well inside the stuck (or open) range: half the first transition
LINEAR_MARGIN = 0.5
# a mode whose response-DOF component is below this share of its largest is not constrainable
MIN_RESPONSE_SHARE = 1e-8


def _check_amps(amps):
    try:
        a = np.atleast_1d(np.asarray(amps, dtype=float))
    except (TypeError, ValueError):
        raise TypeError(f"amps must be a sequence of numbers, got {amps!r}") from None
    if a.ndim != 1 or a.size == 0:
        raise ValueError("amps must be a non-empty 1-D sequence of amplitudes")
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        bad = a[~(np.isfinite(a) & (a > 0))][0]
        raise ValueError(f"amplitudes must be finite and > 0, got {bad!r}")
    return a


def _transition_displacement(cp):
    """How far the contact cp (a contact_params row) moves from rest before it changes state:
    a stuck joint slips, a joint open with a moving limit closes, a gap presses or lets go
    (inf for a gap of 0: one-sided it changes state at any amplitude, two-sided it is the linear
    spring k; either way no amplitude is linear below a bound)."""
    kd, mu_n0, mg = cp[C_KD], cp[C_MU_N0], cp[C_MU_GAMMA]
    if not friction_rows(cp[None])[0]:
        return abs(cp[C_GAP]) if cp[C_GAP] != 0 else math.inf
    if mu_n0 > 0:
        return abs(mu_n0) / ((1 + abs(mg)) * kd)
    return abs(mu_n0 / (mg * kd)) if mg != 0 and mu_n0 != 0 else math.inf


def rest_stiffness(structure):
    """K plus the springs of the contacts closed at rest (a joint stuck, mu_n0 > 0; a gap pressed,
    gap < 0; a 2D contact preloaded, n0 > 0): the linearisation of
    the structure about rest, whose modes the nonlinear modes start from."""
    arr = packed(structure).arrays
    K = arr.K.copy()
    closed = rest_modes(arr.contact_params) != OPEN  # stuck, or a gap pressed at rest
    for j, cp in enumerate(arr.contact_params):
        if closed[j]:
            K += cp[C_KD] * np.outer(arr.W[j], arr.W[j])
    return K


def linear_modes(model: OneDof | Tunable | Structure) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies and mass-normalised mode shapes of the linearisation about rest.

    The linearisation about rest is ``rest_stiffness`` (K plus the joint springs of the
    contacts closed at rest) with the mass matrix M.

    Parameters
    ----------
    model : OneDof, Tunable or Structure
        The structure.

    Returns
    -------
    omegas : numpy.ndarray
        The natural frequencies, ascending, rad per unit time; shape (n,).
    shapes : numpy.ndarray
        The mass-normalised mode shapes, one per column in the order of ``omegas``; shape (n, n).
    """
    from scipy.linalg import eigh

    s = structure_of(model)
    lam, phi = eigh(rest_stiffness(s), s.M)
    return np.sqrt(np.maximum(lam, 0.0)), phi


def _pick_mode(mode, omegas):
    """Index of the starting linear mode: ``mode`` an int (1-based, by ascending frequency) or
    {"near": frequency} (the mode of the nearest natural frequency)."""
    n = len(omegas)
    if isinstance(mode, dict):
        if set(mode) != {"near"}:
            raise ValueError(f"mode must be a number 1..{n} or {{'near': frequency}}, got {mode!r}")
        w = mode["near"]
        if not is_real(w) or not (math.isfinite(w) and w > 0):
            raise ValueError(f"mode near: a frequency must be finite and > 0, got {w!r}")
        return int(np.argmin(np.abs(omegas - w)))
    if not is_integer(mode):
        raise TypeError(f"mode must be a mode number 1..{n} (an int) or {{'near': frequency}}, got {mode!r}")
    if not 1 <= mode <= n:
        raise ValueError(
            f"mode number {mode} is out of range: this structure has {n} mode{'s' if n > 1 else ''} (1..{n})"
        )
    return int(mode) - 1


class _Problem:
    """The packed arrays and settings of one nonlinear-mode computation."""

    def __init__(self, s, H, tol, max_iter):
        arr = packed(s).arrays
        self.M, self.C, self.K = arr.M, arr.C, arr.K
        self.W, self.cp = arr.W, arr.contact_params
        zero = np.zeros(s.ndof)  # unforced
        self.sa = arr._replace(force_re=zero, force_im=zero.copy())
        self.n, self.k, self.H, self.resp = s.ndof, len(s.contacts), H, s.response
        self.nh = 2 * H + 1
        self.ia = self.resp * self.nh + 1
        self.tol, self.max_iter = tol, max_iter
        self.ws = _k.workspace(self.n, self.k, H)

    def solve(self, amp, z, s0):
        """Newton at ``amp`` from z (changed in place); returns (ok, iterations, residual: the
        estimated relative state error, contact outputs)."""
        c_out = np.zeros((self.k, _hbm_k.OUT_C_COLUMNS))
        ok, it, res = _k.newton(
            self.sa, self.H, self.resp, float(amp), z, s0, self.tol, self.max_iter, c_out, self.ws
        )
        ok = bool(ok) and bool(np.all(np.isfinite(z))) and z[self.ia] > 0
        return ok, int(it), float(res), c_out

    def normalised(self, amp, z):
        y = z / amp
        y[self.ia : self.ia + 2] = z[self.ia : self.ia + 2]
        return y

    def scaled(self, amp, y):
        z = y * amp
        z[self.ia : self.ia + 2] = y[self.ia : self.ia + 2]
        return z


def _predict(prob, history, amp):
    """Secant predictor in log(amplitude) on the amplitude-normalised unknowns."""
    ((a1, z1, _),) = history[-1:]
    y1 = prob.normalised(a1, z1)
    if len(history) >= 2 and history[-2][0] != a1:
        a0, z0, _ = history[-2]
        y0 = prob.normalised(a0, z0)
        t = (math.log(amp) - math.log(a1)) / (math.log(a1) - math.log(a0))
        y1 = y1 + t * (y1 - y0)
    return prob.scaled(amp, y1)


def _jumped(prob, amp, z_pred, z):
    """True when Newton landed far from the predictor: on another branch (a neighbouring mode)
    rather than further along this one."""
    ia = prob.ia
    if abs(z[ia] - z_pred[ia]) > JUMP_OMEGA * abs(z_pred[ia]):
        return True
    y, y_pred = prob.normalised(amp, z), prob.normalised(amp, z_pred)
    y[ia : ia + 2] = y_pred[ia : ia + 2] = 0.0
    # 1: the response DOF's first harmonic in these units (its place holds omega, xi)
    return np.max(np.abs(y - y_pred)) > JUMP_SHAPE * max(1.0, np.max(np.abs(y_pred)))


def _advance(prob, history, amp):
    """Continue from history[-1] (the last converged (amp, z, s0)) to ``amp`` in steps of at
    most MAX_LOG_STEP, halving a failed step (Newton failed, or jumped off the branch) down to
    MIN_LOG_STEP. Appends every converged point to history; returns (ok, z, iterations,
    residual, contact outputs) at ``amp``."""
    step = StepControl(MAX_LOG_STEP, MIN_LOG_STEP, MAX_LOG_STEP, 2.0)
    while True:
        a_last = history[-1][0]
        gap = math.log(amp) - math.log(a_last)
        trial = amp if abs(gap) <= step.step else a_last * math.exp(math.copysign(step.step, gap))
        z_pred = _predict(prob, history, trial)
        z = z_pred.copy()
        ok, it, res, c_out = prob.solve(trial, z, history[-1][2].copy())
        if ok and not _jumped(prob, trial, z_pred, z):
            if trial != a_last:
                history.append((trial, z.copy(), c_out[:, 3].copy()))
                del history[:-2]
            if trial == amp:
                return True, z, it, res, c_out
            step.succeeded()
            continue
        if not step.failed():
            return False, z, it, res, c_out


def _past_the_turn(prob, history, amp, omega_scale):
    """Newton at ``amp`` from where the arc-length continuation (mode_arc) passes it again;
    (ok, z, iterations, residual, contact outputs, message). On success history restarts there."""
    from tfd_fast.solvers.mode_arc import past_the_turn

    seed, turned_at = past_the_turn(prob, history, amp, omega_scale)
    turn = f"; the curve turns back at amplitude {turned_at:.6g}" if turned_at else ""
    if seed is None:
        return False, history[-1][1], 0, math.inf, np.zeros((prob.k, _hbm_k.OUT_C_COLUMNS)), turn
    z = seed[0].copy()
    ok, it, res, c_out = prob.solve(amp, z, seed[1].copy())
    if not ok:
        return False, z, it, res, c_out, turn
    history[:] = [(amp, z.copy(), c_out[:, 3].copy())]
    where = f" at amplitude {turned_at:.6g}" if turned_at else ""
    return (
        True,
        z,
        it,
        res,
        c_out,
        f"{MODE_MESSAGES['ok']}; reached past a turn of the curve{where} (arc length)",
    )


def _start(prob, s, idx, amp_first):
    """The linear mode at rest as the first converged point of the continuation."""
    omegas, phi = linear_modes(s)
    shape = phi[:, idx]
    if abs(shape[prob.resp]) <= MIN_RESPONSE_SHARE * np.max(np.abs(shape)):
        raise ValueError(
            f"mode {idx + 1} does not move the response DOF "
            f"{s.dof_names[prob.resp]!r}: its amplitude cannot be prescribed there "
            "(choose another response DOF)"
        )
    if omegas[idx] <= 0:
        raise ValueError(f"mode {idx + 1} is a rigid-body mode (zero frequency): it does not oscillate")
    shape = shape / shape[prob.resp]
    xi = float(shape @ prob.C @ shape / (shape @ prob.M @ shape))
    a_lin = amp_first
    for j, cp in enumerate(prob.cp):
        u = abs(prob.W[j] @ shape)
        transition = _transition_displacement(cp)
        if u > 0:
            a_lin = min(a_lin, LINEAR_MARGIN * transition / u)
    z = np.zeros(prob.n * prob.nh)
    for i in range(prob.n):
        z[i * prob.nh + 1] = a_lin * shape[i]
    z[prob.ia], z[prob.ia + 1] = omegas[idx], xi
    ok, _, res, c_out = prob.solve(a_lin, z, np.zeros(prob.k))
    if not ok:
        raise RuntimeError(
            f"the linear mode {idx + 1} did not converge as a nonlinear mode at "
            f"amplitude {a_lin:.3g} (residual {res:.2g})"
        )
    return [(a_lin, z.copy(), c_out[:, 3].copy())], omegas[idx], xi / (2 * omegas[idx]), shape


@dataclass(frozen=True, eq=False)
class NonlinearMode:
    """A nonlinear mode: per requested amplitude (first harmonic of the response DOF, in the
    order given) the natural frequency ``omega`` (rad per unit time), ``xi`` (the
    self-excitation, 1/time) and ``damping_ratio = xi / (2 omega)``;

    shapes: complex, (amplitudes, H + 1, n): shapes[i, 0] the offsets, shapes[i, h] = a_h - i b_h,
            so that q = Re(sum_h shapes[i, h] exp(i h omega t)); the response DOF's first
            harmonic is the amplitude (real).
    amps_dof, offsets: half peak-to-peak and mean of each DOF over the period, (amplitudes, n).
    e_frictions: friction work per cycle per contact, (amplitudes, k); e_friction its sum;
    e_viscous: the viscous work per cycle; e_input: what the self-excitation puts in per cycle
            (= e_viscous + e_friction at convergence).
    stick_fractions: share of the period each contact sticks; always_stuck: no contact slipped.
    status, message, residual, iterations: per amplitude; status 'ok' or 'not_converged'.
    mode: the starting linear mode (1-based); omega_linear, shape_linear: that undamped linear
    mode at rest (shape normalised to 1 at the response DOF); damping_ratio_linear its modal
    viscous damping ratio phi^T C phi / (2 omega phi^T M phi) (exact for proportional damping;
    the small-amplitude ``damping_ratio`` is exact for any C).
    """

    model: Structure
    harmonics: int
    mode: int
    amps: np.ndarray
    omega: np.ndarray
    xi: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray
    amps_dof: np.ndarray
    offsets: np.ndarray
    e_frictions: np.ndarray
    e_friction: np.ndarray
    e_viscous: np.ndarray
    e_input: np.ndarray
    stick_fractions: np.ndarray
    always_stuck: np.ndarray
    status: tuple
    message: tuple
    residual: np.ndarray
    iterations: np.ndarray
    omega_linear: float
    damping_ratio_linear: float
    shape_linear: np.ndarray
    states: tuple  # per amplitude (z, s0): seeds for refinement (peak)
    solver: dict

    @property
    def converged(self) -> np.ndarray:
        return np.array([st == "ok" for st in self.status])

    @property
    def coefficients(self) -> np.ndarray:
        """The shapes as real Fourier coefficients, (amplitudes, n, 2H + 1), in the layout of
        SteadyState.coefficients: per DOF the mean, then cos h and sin h of h omega t for
        h = 1..H (a_h = Re shapes[:, h], b_h = -Im shapes[:, h]); NaN where not converged."""
        a, n, H = self.amps.size, self.model.ndof, self.harmonics
        out = np.empty((a, n, 2 * H + 1))
        out[:, :, 0] = self.shapes[:, 0].real.reshape(a, n)
        out[:, :, 1::2] = self.shapes[:, 1:].real.transpose(0, 2, 1)
        out[:, :, 2::2] = -self.shapes[:, 1:].imag.transpose(0, 2, 1)
        return out

    def to_frame(self):
        """One row per amplitude: amp, omega, xi, damping_ratio, e_friction, e_friction_<contact>,
        e_viscous, stick_fraction_<contact>, amp_<dof>, status, message, residual."""
        import pandas as pd

        cols = {
            "amp": self.amps,
            "omega": self.omega,
            "xi": self.xi,
            "damping_ratio": self.damping_ratio,
            "e_friction": self.e_friction,
            "e_viscous": self.e_viscous,
        }
        for j, name in enumerate(self.model.contact_names):
            cols[f"e_friction_{name}"] = self.e_frictions[:, j]
            cols[f"stick_fraction_{name}"] = self.stick_fractions[:, j]
        for i, name in enumerate(self.model.dof_names):
            cols[f"amp_{name}"] = self.amps_dof[:, i]
        cols.update(
            always_stuck=self.always_stuck,
            status=list(self.status),
            message=list(self.message),
            residual=self.residual,
        )
        return pd.DataFrame(cols)


def _point(prob, amp, z, c_out):
    """Outputs at one converged (or last-iterate) point."""
    n, nh, H = prob.n, prob.nh, prob.H
    Q = z.copy()
    omega, xi = float(z[prob.ia]), float(z[prob.ia + 1])
    Q[prob.ia], Q[prob.ia + 1] = amp, 0.0
    blocks = Q.reshape(n, nh)
    shape = np.empty((H + 1, n), complex)
    shape[0] = blocks[:, 0]
    shape[1:] = (blocks[:, 1::2] - 1j * blocks[:, 2::2]).T
    ext = np.array([_hbm_k.extrema(blocks[i].copy(), H) for i in range(n)])
    h2 = np.arange(1, H + 1) ** 2
    a, b = blocks[:, 1::2], blocks[:, 2::2]

    def quad(A):  # sum_h h^2 (a_h.A a_h + b_h.A b_h)
        return float(np.sum(h2 * (np.einsum("ih,ij,jh->h", a, A, a) + np.einsum("ih,ij,jh->h", b, A, b))))

    return dict(
        omega=omega,
        xi=xi,
        shape=shape,
        amps_dof=0.5 * (ext[:, 1] - ext[:, 0]),
        offsets=0.5 * (ext[:, 1] + ext[:, 0]),
        e_frictions=c_out[:, 0].copy(),
        stick=c_out[:, 1].copy(),
        # a gap always reports slipped (it holds no history): the friction contacts' say
        slipped=bool(np.any(c_out[friction_rows(prob.cp), 2])),
        e_viscous=math.pi * omega * quad(prob.C),
        e_input=math.pi * omega * xi * quad(prob.M),
    )


def mode_point(nm, i, amp):
    """The outputs (as _point) of the mode ``nm`` at a new amplitude ``amp``, continued from
    its converged i-th amplitude; None if the continuation fails."""
    prob = _Problem(nm.model, nm.harmonics, nm.solver["tol"], nm.solver["max_iter"])
    z, s0 = nm.states[i]
    history = [(float(nm.amps[i]), z.copy(), s0.copy())]
    ok, z, _, _, c_out = _advance(prob, history, float(amp))
    return _point(prob, float(amp), z, c_out) if ok else None


def _settings(solver, settings=None):
    """The checked settings (settings.ModeSettings) as the dict NonlinearMode.solver holds."""
    return ModeSettings.resolve(settings, solver).as_dict()


def nonlinear_mode(
    model: OneDof | Tunable | Structure,
    amps: np.typing.ArrayLike,
    *,
    harmonics: int = 1,
    mode: int | dict = 1,
    response: int | str | None = None,
    settings: ModeSettings | None = None,
    **solver: object,
) -> NonlinearMode:
    """The nonlinear mode of ``model`` (OneDof, Tunable or Structure) at the amplitudes ``amps``.

    Amplitudes are continued in ascending order. Where Newton fails at the next amplitude (the
    curve turns back in the response amplitude: an internal resonance's tongue, say), the curve
    is followed in arc length (mode_arc.py) until its amplitude passes the requested one again,
    and the point there says so in its message. Where that fails too (the curve turns back for
    good, or ends) that amplitude and all larger ones are reported 'not_converged' with NaN
    values and a message that says where the continuation stopped and where the curve turned.

    Parameters
    ----------
    model : OneDof, Tunable or Structure
        The structure whose mode is computed.
    amps : array_like
        First-harmonic amplitudes of the response DOF, length units (> 0; any order, reported
        in the order given).
    harmonics : int
        The number of harmonics H.
    mode : int or dict
        The linear mode at rest it starts from, by number (1-based, in ascending frequency; a
        Tunable has 2) or {"near": frequency} (a frequency in rad per unit time).
    response : int, str or None
        The DOF (index or name) whose amplitude is prescribed (default: the structure's
        response DOF; for the paper's models the blade).
    settings : ModeSettings, optional
        The settings (settings.ModeSettings, or as keywords): tol (the estimated state error,
        as for hbm: Newton stops when its step is at most tol, the harmonics relative to the
        response amplitude, omega relative to omega, xi relative to |xi| (at least 1e-6
        omega); default 1e-8), max_iter (Newton iterations per step).
    **solver
        The settings as keywords (tol, max_iter), on top of ``settings``.

    Returns
    -------
    NonlinearMode
        Per amplitude, in the order given: the natural frequency ``omega`` (rad per unit time),
        ``xi``, ``damping_ratio``, the shapes and energies, status and message; ``residual``
        reports the last step's relative size per amplitude.
    """
    announce("modes")
    s = structure_of(model)
    if response is not None:
        s = replace(s, response=response)
    a = _check_amps(amps)
    H = _check_harmonics(harmonics)
    settings = _settings(solver, settings)
    idx = _pick_mode(mode, linear_modes(s)[0])
    prob = _Problem(s, H, settings["tol"], settings["max_iter"])
    order = np.argsort(a, kind="stable")
    history, w_lin, zeta_lin, shape_lin = _start(prob, s, idx, float(a[order[0]]))
    points = [None] * a.size
    stopped = None
    for i in order:
        if stopped is None:
            ok, z, it, res, c_out = _advance(prob, history, float(a[i]))
            message = MODE_MESSAGES["ok"]
            if not ok:  # the curve may turn back in the amplitude: follow it in arc length
                ok, z, it, res, c_out, message = _past_the_turn(prob, history, float(a[i]), w_lin)
            if ok:
                points[i] = (
                    "ok",
                    it,
                    res,
                    _point(prob, float(a[i]), z, c_out),
                    z.copy(),
                    history[-1][2].copy(),
                    message,
                )
                continue
            stopped = history[-1][0]
            status = "not_converged" if np.all(np.isfinite(z)) else "diverged"
            message = f"{MODE_MESSAGES[status]}; the last converged amplitude is {stopped:.6g}{message}"
            points[i] = (status, it, res, None, None, None, message)
        else:
            points[i] = (
                "not_converged",
                0,
                math.nan,
                None,
                None,
                None,
                f"not reached: the continuation stopped at amplitude {stopped:.6g}",
            )
    return _collect(s, H, idx, a, points, w_lin, zeta_lin, shape_lin, settings)


def _collect(s, H, idx, a, points, w_lin, zeta_lin, shape_lin, settings):
    n, k = s.ndof, len(s.contacts)
    blank = dict(
        omega=math.nan,
        xi=math.nan,
        shape=np.full((H + 1, n), complex(math.nan)),
        amps_dof=np.full(n, math.nan),
        offsets=np.full(n, math.nan),
        e_frictions=np.full(k, math.nan),
        stick=np.full(k, math.nan),
        slipped=True,
        e_viscous=math.nan,
        e_input=math.nan,
    )
    P = [p[3] if p[3] is not None else blank for p in points]
    stack = lambda key: np.array([p[key] for p in P])  # noqa: E731
    omega, xi = stack("omega"), stack("xi")
    status = tuple(p[0] for p in points)
    stuck = np.array([not p["slipped"] for p in P])
    messages = tuple(
        "converged; no contact slips: the linear mode of the stuck joints"
        if st == "ok" and st_stuck and k
        else msg
        for st, st_stuck, msg in zip(status, stuck, (p[6] for p in points))
    )
    e_fr = stack("e_frictions").reshape(a.size, k)
    return NonlinearMode(
        model=s,
        harmonics=H,
        mode=idx + 1,
        amps=a,
        omega=omega,
        xi=xi,
        damping_ratio=xi / (2 * omega),
        shapes=stack("shape"),
        amps_dof=stack("amps_dof"),
        offsets=stack("offsets"),
        e_frictions=e_fr,
        e_friction=e_fr.sum(axis=1),
        e_viscous=stack("e_viscous"),
        e_input=stack("e_input"),
        stick_fractions=stack("stick").reshape(a.size, k),
        always_stuck=stuck,
        status=status,
        message=messages,
        residual=np.array([p[2] for p in points]),
        iterations=np.array([p[1] for p in points]),
        omega_linear=float(w_lin),
        damping_ratio_linear=float(zeta_lin),
        shape_linear=shape_lin,
        states=tuple((p[4], p[5]) for p in points),
        solver=settings,
    )
