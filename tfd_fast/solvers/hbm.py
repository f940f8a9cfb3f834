"""Harmonic balance (paper section 2.3 and beyond): single points, omega sweeps, and
pseudo-arc-length continuation through turning points.

harmonics=1 is the paper's one-term method, x = A cos(omega t - psi) + B with the joint force's
first harmonic and mean; more harmonics converge to the time-integration steady state. The joint
force comes from an exact alternating frequency-time step (see _kernels/aft.py): the hysteresis
loop along the assumed motion, with every transition located, integrated piece by piece.

Every model goes through one general path (DESIGN 7): the paper's models as their
``to_structure()``, a ``Structure`` with n DOFs and k contacts as it is. The unknowns are the
Fourier coefficients of every DOF; each contact's AFT runs on its own joint displacement
u_j = w_j . q. For a structure with many DOFs per contact, each Newton step is solved through
the contact coordinates (the linear receptance per harmonic, a system of size k (2H+1)), which
gives the same steps as the dense solve (``condense`` setting: None chooses by size).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tfd_fast._kernels import hbm as _k
from tfd_fast.schema import DEFAULT_HBM, HBM_MESSAGES, MAX_HARMONICS, friction_rows, partner_row  # noqa: F401 (re-export)
from tfd_fast.solvers.compiling import announce
from tfd_fast.solvers.continuation import Bordered, StepControl
from tfd_fast.solvers.hill import is_stable, largest_multiplier
from tfd_fast.solvers.packing import NEUTRAL_RTOL, packed, structure_of
from tfd_fast.solvers.settings import HBMSettings, check_harmonics
from tfd_fast.solvers.ti import SteadyState, _check_omega, states_frame
from tfd_fast.system.model import OneDof, Tunable
from tfd_fast.system.structure import Structure


def _settings(solver, settings=None):
    """The checked settings (settings.HBMSettings: ``settings`` with the keywords on top)."""
    return HBMSettings.resolve(settings, solver)


# the harmonic count, 1 to MAX_HARMONICS (modes.py and design.py check it here too)
_check_harmonics = check_harmonics


# the Newton steps go through the contact coordinates (condensed_solve) when the structure has
# at least this many DOFs per contact and this many DOFs: measured (benchmarks hbm_structures)
# as fast or faster from the 3-DOF blade up (5x on the 24-sector disk at H = 5); the paper's
# one- and two-DOF models keep the dense solve
CONDENSE_DOFS_PER_CONTACT = 2
CONDENSE_MIN_DOFS = 3


def _condensed(sa, condense):
    n, k = sa.W.shape[1], sa.W.shape[0]
    if condense is None:
        return k > 0 and n >= CONDENSE_DOFS_PER_CONTACT * k and n >= CONDENSE_MIN_DOFS
    return bool(condense) and k > 0


def _padded(q, n, H_low, H):
    """The coefficients q of H_low harmonics as H harmonics (the higher ones 0)."""
    out = np.zeros((n, 2 * H + 1))
    out[:, : 2 * H_low + 1] = q.reshape(n, 2 * H_low + 1)
    return out.reshape(-1)


def _solve(sa, omega, H, init, s):
    """Newton from the seed (if any), then from the linear solutions with every contact stuck,
    open and sliding (spring kd |mu_gamma|); the first that converges. Where none does, from
    the solution at H // 2 harmonics (itself found this way): where stick-slip excites modes
    above the linear starts' harmonic, the lower truncation's orbit is the nearer start (the
    FE beam's stiff contact at 9 harmonics). Else the best."""
    q, info, out_c, ok = _newton_from_starts(sa, omega, H, init, s)
    if ok or H == 1:
        return q, info, out_c, ok
    q_low, _, out_low, ok_low = _solve(sa, omega, H // 2, None, s)
    if not ok_low:
        return q, info, out_c, ok
    n = sa.W.shape[1]
    q2, info2, out2, ok2 = _newton_from_starts(
        sa, omega, H, (_padded(q_low, n, H // 2, H), out_low[:, 3]), s, linear=False
    )
    return (q2, info2, out2, ok2) if ok2 or info2[1] < info[1] else (q, info, out_c, ok)


def _newton_from_starts(sa, omega, H, init, s, linear=True):
    """Newton from init (if any) and, with ``linear``, the linear solutions (_solve)."""
    n, k = sa.W.shape[1], sa.W.shape[0]
    N = n * (2 * H + 1)
    cp = sa.contact_params
    starts = [] if init is None else [init]
    for stiffness in (cp[:, 0], np.zeros(k), cp[:, 0] * np.abs(cp[:, 2])) if linear else ():
        q = np.zeros(N)
        _k.linear_guess(sa, omega, H, np.ascontiguousarray(stiffness), q)
        starts.append((q, np.zeros(k)))
    condensed = _condensed(sa, s.condense)
    best = None
    out_c = np.zeros((k, _k.OUT_C_COLUMNS))
    info = np.zeros(2)
    for q0, s0 in starts:
        q = np.array(q0, dtype=float)
        if q.shape != (N,) or np.shape(s0) != (k,):
            continue
        ok = _k.newton(sa, omega, H, q, np.array(s0, dtype=float), s.tol, s.max_iter, condensed, out_c, info)
        if ok:
            return q, info.copy(), out_c.copy(), True
        if best is None or info[1] < best[1][1]:
            best = (q, info.copy(), out_c.copy())
    return best[0], best[1], best[2], False


def _neutral(sa, omega, H, q, out_c):
    """Whether the static stiffness at the solution, K + sum_j (d f0_j / d u0_j) w_j w_j^T, is
    singular: a DOF without a spring to ground feels no restoring mean force (its contacts
    slip with mu_gamma = 0, or are open), so its offset is neutral."""
    jacs = _contact_jacobians(sa, omega, H, q, out_c)
    k = sa.W.shape[0]
    # the contacts' static stiffness in their coordinates: own rows, and a 2D contact's
    # tangential row along its normal row
    D0 = np.diag(jacs[:, 0, 0, 0])
    for j in range(k):
        p = partner_row(j, sa.contact_params)
        if p != j:
            D0[j, p] += jacs[j, 1, 0, 0]
    Ks = sa.K + sa.W.T @ D0 @ sa.W
    eig = np.abs(np.linalg.eigvals(Ks))
    return bool(eig.min() <= NEUTRAL_RTOL * eig.max())


# a balance whose dR/dQ has a singular value below this share of its largest is singular ...
SINGULAR_RTOL = 1e-10
# ... in a direction the force excites where the force has this share of its size along it
EXCITED_SHARE = 1e-6
# a solution dissipates nothing where the viscous and friction work per cycle are below this
# share of pi |force| |amplitude| (the work scale of the load)
LOSSLESS_RTOL = 1e-12


def _work_scale(sa, amps):
    """The size of the load's work per cycle over pi: the largest |force| entry times the
    largest DOF amplitude."""
    return float(np.max(np.abs(sa.force_re) + np.abs(sa.force_im), initial=0.0)) * float(
        np.max(amps, initial=0.0)
    )


def _contact_jacobians(sa, omega, H, q, out_c):
    """Each contact's d coef / d U at the solution q, and a 2D contact's tangential row's
    along its normal row's U (k x 2 x (2H+1) x (2H+1), _kernels/hbm.residual)."""
    n, k = sa.W.shape[1], sa.W.shape[0]
    jacs = np.zeros((k, 2, 2 * H + 1, 2 * H + 1))
    _k.residual(
        sa,
        omega,
        H,
        q.copy(),
        out_c[:, 3].copy(),
        np.zeros(q.size),
        jacs,
        np.zeros((k, _k.OUT_C_COLUMNS)),
        _k.workspace(n, k, H),
    )
    return jacs


def _balance_jacobian(sa, omega, H, q, out_c):
    """dR/dQ of the balance at q (the contacts' exact AFT Jacobians included)."""
    N = q.size
    J = np.zeros((N, N))
    _k.jacobian(sa, omega, H, _contact_jacobians(sa, omega, H, q, out_c), J)
    return J


def _forced_singular(sa, omega, H, q, out_c, J):
    """Whether the balance at q is singular in a direction the force excites: an undamped
    linear resonance (nothing dissipates: viscous damping and every contact's friction work
    nil), where no bounded periodic response exists and Newton's minimum-norm step only looks
    converged. Relative tests: the smallest singular value of dR/dQ against the largest, the
    force's share along its left null vector (J: the balance's Jacobian at q)."""
    nb = 2 * H + 1
    F = np.zeros(q.size)
    F[1::nb], F[2::nb] = sa.force_re, -sa.force_im
    U, s, _ = np.linalg.svd(J)
    return bool(s[-1] <= SINGULAR_RTOL * s[0] and abs(U[:, -1] @ F) > EXCITED_SHARE * np.linalg.norm(F))


def _result(model, structure, sa, omega, H, q, info, out_c, converged, sweep="none", stability=False):
    """The SteadyState of the balance's solution q (floquet and stable by Hill's method where
    ``stability`` and converged; else None)."""
    n = structure.ndof
    nb = 2 * H + 1
    lo, hi = np.zeros(n), np.zeros(n)
    _k.dof_extrema(q, n, H, lo, hi)
    amps, offsets = 0.5 * (hi - lo), 0.5 * (hi + lo)
    blocks = q.reshape(n, nb)
    a, b = blocks[:, 1::2], blocks[:, 2::2]  # n x H cos and sin coefficients
    h = np.arange(1, H + 1)
    # work of the load Re(force e^{i theta}) along q: pi (force_re . b_1 + force_im . a_1)
    e_input = math.pi * float(sa.force_re @ b[:, 0] + sa.force_im @ a[:, 0])
    C = sa.C
    e_viscous = (
        omega
        * math.pi
        * float(np.sum(h**2 * (np.einsum("ih,ij,jh->h", a, C, a) + np.einsum("ih,ij,jh->h", b, C, b))))
    )
    r = structure.response
    free = packed(model).free
    finite = bool(np.all(np.isfinite(q)))
    status = "ok" if converged and finite else ("diverged" if not finite else "not_converged")
    # a friction contact that never left STICK holds an offset of history (a gap has none)
    friction = friction_rows(sa.contact_params)
    always_stuck = bool(np.any(friction)) and not bool(np.any(out_c[friction, 2]))
    # nothing dissipates (relative to the work scale of the load along the response)
    lossless = e_viscous + float(np.sum(out_c[:, 0])) <= LOSSLESS_RTOL * math.pi * _work_scale(sa, amps)
    J = _balance_jacobian(sa, omega, H, q, out_c) if status == "ok" and (lossless or stability) else None
    if status == "ok" and lossless and _forced_singular(sa, omega, H, q, out_c, J):
        status = "not_converged"
    floquet = largest_multiplier(sa.M, sa.C, J, omega, H) if status == "ok" and stability else None
    message = HBM_MESSAGES.get(status, "the harmonic balance became non-finite")
    if status == "not_converged" and lossless and converged:
        message = (
            "an undamped linear resonance: nothing dissipates and the balance is singular "
            "in a direction the force excites, so no bounded periodic response exists "
            "(add damping, or move omega off the resonance)"
        )
    if status == "ok" and always_stuck:
        message = "converged; the joint never slips, so the offset depends on history"
    elif status == "ok" and free and _neutral(sa, omega, H, q, out_c):
        message = (
            "converged; the balance has a neutral direction (a DOF without a spring to "
            "ground whose contacts slip with mu_gamma = 0 or are open), so its offset "
            "depends on history"
        )
    # the paper's tuner (DOF 1 of a Tunable); a OneDof or Structure has none: None
    tuner = isinstance(model, Tunable)
    amp_tuner, offset_tuner = (float(amps[1]), float(offsets[1])) if tuner else (None, None)
    e_frictions, stick_fractions = out_c[:, 0].copy(), out_c[:, 1].copy()
    return SteadyState(
        omega=omega,
        amp=float(amps[r]),
        offset=float(offsets[r]),
        amp_h1=math.hypot(a[r, 0], b[r, 0]),
        phase=math.atan2(b[r, 0], a[r, 0]),
        amp_tuner=amp_tuner,
        offset_tuner=offset_tuner,
        e_input=e_input,
        e_viscous=e_viscous,
        e_friction=float(np.sum(e_frictions)),
        # the friction contacts' mean (a gap's entry is its share pressed)
        stick_fraction=float(np.mean(stick_fractions[friction])) if np.any(friction) else None,
        always_stuck=always_stuck,
        periods=int(info[0]),
        converged=status == "ok",
        status=status,
        message=message,
        residual=float(info[1]),
        floquet=floquet,
        steps_per_period=None,
        joint_state=None,
        state=np.append(q, out_c[:, 3]),
        method="hbm",
        sweep=sweep,
        harmonics=H,
        amps=amps,
        offsets=offsets,
        e_frictions=e_frictions,
        stick_fractions=stick_fractions,
        stable=is_stable(floquet),
        force_means=out_c[:, 4].copy(),
        force_amps_h1=np.hypot(out_c[:, 5], out_c[:, 6]),
    )


def _point(model, omega, H, seed, s, sweep="none"):
    pk = packed(model)
    structure, sa = pk.structure, pk.arrays
    q, info, out_c, ok = _solve(sa, omega, H, seed, s)
    return _result(model, structure, sa, omega, H, q, info, out_c, ok, sweep, bool(s.stability))


def _seed(init, H, n, k):
    """(harmonic coefficients, slips) to start Newton from, or None: a previous HBM result of
    the same model and harmonics (a time-integration result, another model's or another
    harmonic count's raises; a non-finite one starts from the linear solutions)."""
    if init is None:
        return None
    if not isinstance(init, SteadyState):
        raise TypeError(
            "init must be a result of hbm(), hbm_sweep() or hbm_branch() (or None), "
            f"got {type(init).__name__}"
        )
    if init.method != "hbm":
        raise TypeError(
            f"init must be a result of hbm() (harmonic balance), got a {init.method} "
            "result: its state is a state at phase 0, not harmonic coefficients"
        )
    if init.harmonics != H or init.state.shape != (n * (2 * H + 1) + k,):
        raise ValueError(
            f"init is a result of another model or harmonic count ({init.harmonics} "
            f"harmonics, {init.state.size} unknowns); this one needs {H} harmonics, "
            f"{n * (2 * H + 1) + k} unknowns"
        )
    if np.all(np.isfinite(init.state)):
        return init.state[: init.state.size - k], init.state[init.state.size - k :]
    return None


def hbm(
    model: Structure | OneDof | Tunable,
    omega: float,
    *,
    harmonics: int = 1,
    init: SteadyState | None = None,
    settings: HBMSettings | None = None,
    **solver,
) -> SteadyState:
    """Harmonic-balance steady state of ``model`` at ``omega`` (an exact alternating
    frequency-time step per contact, Newton with backtracking).

    Parameters
    ----------
    model : Structure, OneDof or Tunable
        As for steady_state.
    omega : float
        Forcing frequency (rad per unit time).
    harmonics : int
        Harmonics of the balance (the offset and 1..harmonics).
    init : SteadyState, optional
        A previous hbm result of the same model and harmonics (continuation); otherwise
        Newton starts from the linear solutions with the contacts stuck, open and sliding.
    settings : HBMSettings, optional
        Solver settings; keywords in ``solver`` go on top of them.
    **solver
        tol (the largest residual of the balance of forces over the Fourier coefficients,
        relative to the largest load amplitude; not the time integration's tol, see
        settings.py), max_iter, condense (None: through the contact coordinates when there are
        at least 2 DOFs per contact and 3 DOFs; True, False to choose), stability (True: each
        converged point's floquet, the largest |Floquet multiplier| by Hill's method, and
        stable; None, the default, or False: None, and cheaper; hbm_branch computes it unless
        False).

    Returns
    -------
    SteadyState
        ``periods`` reports the Newton iterations. Per DOF: amps, offsets (length units); per
        contact: e_frictions (work per cycle), stick_fractions (stick_fraction is their mean).
        A balance reached only because nothing dissipates at an undamped linear resonance is
        ``not_converged``. ``floquet`` and ``stable`` say whether a disturbance grows (Hill's
        method, solvers/hill.py).
    """
    announce("hbm")
    structure = structure_of(model)
    omega = _check_omega(omega)
    H = _check_harmonics(harmonics)
    s = _settings(solver, settings)
    return _point(model, omega, H, _seed(init, H, structure.ndof, len(structure.contacts)), s)


def hbm_sweep(
    model: Structure | OneDof | Tunable,
    omegas,
    *,
    harmonics: int = 1,
    direction: str = "up",
    init: SteadyState | None = None,
    settings: HBMSettings | None = None,
    **solver,
) -> list[SteadyState]:
    """hbm at each of ``omegas`` in the sweep direction, each point seeded from the previous
    (natural continuation: at a fold it jumps to the other branch, as a slow sweep would).
    For curves with folds, hbm_branch traces through the turning points.

    Parameters
    ----------
    model : Structure, OneDof or Tunable
        As for steady_state.
    omegas : sequence of float
        Forcing frequencies, rad per unit time.
    harmonics, init, settings, **solver
        As for hbm.
    direction : {"up", "down"}
        The order in which the frequencies are visited.

    Returns
    -------
    list of SteadyState
        In the order visited.
    """
    announce("hbm")
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    structure = structure_of(model)
    H = _check_harmonics(harmonics)
    s = _settings(solver, settings)
    n, k = structure.ndof, len(structure.contacts)
    omegas = sorted(_check_omega(w) for w in omegas)
    if direction == "down":
        omegas = omegas[::-1]
    out, seed = [], _seed(init, H, n, k)
    for w in omegas:
        r = _point(model, w, H, seed, s, direction)
        out.append(r)
        seed = _seed(r, H, n, k) if r.converged else None
    return out


@dataclass(frozen=True)
class Branch:
    """A response curve traced by pseudo-arc-length continuation.

    points: the solutions in arc-length order; turning_points: indices into points where the
    curve turns back in omega (folds); complete: the curve reached omega_stop (else message
    says where and why it stopped); solutions_at(omega): every point of the curve at omega.
    """

    points: list
    turning_points: list
    model: object
    harmonics: int
    complete: bool = True
    message: str = "reached omega_stop"

    @property
    def status(self) -> str:
        """ "ok" where the curve reached omega_stop, else "not_converged" (message says why)."""
        return "ok" if self.complete else "not_converged"

    def to_frame(self):
        """The points as a DataFrame (solvers.ti.SCALAR_FIELDS, plus ``turning``: a fold)."""
        df = states_frame(self.points)
        df["turning"] = [i in set(self.turning_points) for i in range(len(self.points))]
        return df

    def solutions_at(self, omega, **solver):
        """All solutions of the branch at ``omega`` (more than one where the curve folds), with
        their stability unless ``stability=False``."""
        solver = {"stability": True, **solver}
        out = []
        for i in range(len(self.points) - 1):
            a, b = self.points[i], self.points[i + 1]
            if (a.omega - omega) * (b.omega - omega) <= 0 and a.omega != b.omega:
                seed = a if abs(a.omega - omega) < abs(b.omega - omega) else b
                r = hbm(self.model, omega, harmonics=self.harmonics, init=seed, **solver)
                if r.converged and not any(abs(r.amp - o.amp) <= 1e-6 * r.amp for o in out):
                    out.append(r)
        return out


# hbm_branch: Newton iterations of the bordered corrector from one predictor before the step is
# halved
CORRECTOR_ITERATIONS = 12
# a corrector that converged in at most FAST_CORRECTOR iterations lets the step grow by
# STEP_GROWTH (up to MAX_DS); a failed one halves it (down to MIN_DS)
FAST_CORRECTOR = 4
STEP_GROWTH = 1.5
# arc-length steps, as fractions of the scaled curve: the default start, the largest, the smallest
DEFAULT_DS, MAX_DS, MIN_DS = 1.0 / 200, 1.0 / 20, 1.0 / 20000


def hbm_branch(
    model: Structure | OneDof | Tunable,
    omega_start: float,
    omega_stop: float,
    *,
    harmonics: int = 1,
    ds: float | None = None,
    max_points: int = 5000,
    settings: HBMSettings | None = None,
    **solver,
) -> Branch:
    """Trace the response curve from omega_start to omega_stop through its turning points.

    Arc length is measured in (q / Q, omega / W) with Q the start's response size and W the
    omega range; the step adapts to the corrector's effort (continuation.Bordered, which stays
    regular at a fold, where the Jacobian alone is singular).

    Parameters
    ----------
    model : Structure, OneDof or Tunable
        As for steady_state.
    omega_start, omega_stop : float
        The ends of the curve, rad per unit time.
    harmonics, settings, **solver
        As for hbm.
    ds : float, optional
        The first arc-length step as a share of the scaled curve (default 1/200); it adapts
        between 1/20 and 1/20000.
    max_points : int
        The most points traced.

    Returns
    -------
    Branch
        The points in arc-length order, the folds, and whether omega_stop was reached
        (``status``, ``message``).
    """
    announce("hbm")
    H = _check_harmonics(harmonics)
    s = _settings(solver, settings)
    pk = packed(model)
    structure, sa = pk.structure, pk.arrays
    w0, w1 = _check_omega(omega_start), _check_omega(omega_stop)
    if w0 == w1:
        raise ValueError(
            f"omega_start and omega_stop are both {w0!r}: an empty interval has no "
            "curve to trace (hbm() gives the single point)"
        )
    stability = s.stability is not False  # on by default along a branch (its folds)
    first = hbm(model, w0, harmonics=H, settings=s, stability=stability)
    if not first.converged:
        raise RuntimeError(f"no harmonic balance solution at omega_start = {w0}: {first.message}")
    N = structure.ndof * (2 * H + 1)
    q = first.state[:N].copy()
    Q = float(np.max(np.abs(q))) or 1.0  # a zero response (no force): any scale, none is right
    b = Bordered(structure, sa, H, first.state[N:].copy(), Q, abs(w1 - w0))
    direction = math.copysign(1.0, w1 - w0)
    z = np.append(q, w0) / b.scale_z
    t = b.tangent(q, w0, np.append(np.zeros(N), direction))
    points, turning = [first], []
    step = StepControl(ds or DEFAULT_DS, MIN_DS, MAX_DS, STEP_GROWTH, FAST_CORRECTOR)
    message = f"stopped after max_points = {max_points} points"
    while len(points) < max_points:
        zc, it, size, ok = b.correct(z + step.step * t, t, s.tol, CORRECTOR_ITERATIONS)
        if not ok:
            if not step.failed():
                message = (
                    f"the corrector failed at omega = {z[N] * b.W:.6g} even with the "
                    "smallest step (a non-smooth point of the curve?)"
                )
                break
            continue
        qc, wc = zc[:N] * Q, zc[N] * b.W
        b.s0 = b.out_c[:, 3].copy()
        info = np.array([it, size])
        points.append(
            _result(model, structure, sa, wc, H, qc, info, b.out_c.copy(), True, "branch", stability)
        )
        t_new = b.tangent(qc, wc, t)
        if t_new[N] * t[N] < 0:
            turning.append(len(points) - 1)
        z, t = zc, t_new
        step.succeeded(it)
        if (wc - w1) * direction >= 0:
            message = "reached omega_stop"
            break
    complete = (points[-1].omega - w1) * direction >= 0
    return Branch(
        points=points, turning_points=turning, model=model, harmonics=H, complete=complete, message=message
    )
