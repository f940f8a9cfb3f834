"""Harmonic balance (paper section 2.3 and beyond): single points, omega sweeps, and
pseudo-arc-length continuation through turning points.

harmonics=1 is the paper's one-term method, x = A cos(omega t - psi) + B with the joint force's
first harmonic and mean; more harmonics converge to the time-integration steady state. The joint
force comes from an exact alternating frequency-time step (see _kernels/aft.py): the hysteresis
loop along the assumed motion, with every transition located, integrated piece by piece.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ._kernels import hbm as _k
from .steady import SteadyState, _check_model, _check_omega

DEFAULT_HBM = {"tol": 1e-10, "max_iter": 50}
# The most harmonics accepted. The dense Newton system grows as harmonics^3; measured per point
# (2-core Xeon, warm, one-DOF / tunable): 50 harmonics 0.03 s, 100: 0.56 / 0.70 s, 400: 3.9 /
# 8.5 s. Beyond 15 harmonics amp changes by < 3e-7 on the paper's systems (benchmarks hbm).
MAX_HARMONICS = 100
HBM_MESSAGES = {
    "ok": "converged: harmonic balance residual below tol (relative to f0)",
    "not_converged": "Newton on the harmonic balance did not converge from any start",
}


def _settings(solver):
    unknown = set(solver) - set(DEFAULT_HBM)
    if unknown:
        raise TypeError(f"unknown hbm setting(s) {sorted(unknown)}; known: {sorted(DEFAULT_HBM)}")
    s = {**DEFAULT_HBM, **solver}
    if not (isinstance(s["tol"], (int, float)) and 0 < s["tol"] < 1):
        raise ValueError(f"tol must be in (0, 1), got {s['tol']!r}")
    if not (isinstance(s["max_iter"], (int, np.integer)) and s["max_iter"] >= 1):
        raise ValueError(f"max_iter must be an integer >= 1, got {s['max_iter']!r}")
    return s


def _check_harmonics(harmonics):
    if isinstance(harmonics, bool) or not isinstance(harmonics, (int, np.integer)) or harmonics < 1:
        raise ValueError(f"harmonics must be an integer >= 1, got {harmonics!r}")
    if harmonics > MAX_HARMONICS:
        raise ValueError(f"harmonics must be at most MAX_HARMONICS = {MAX_HARMONICS} (the cost "
                         f"grows as harmonics^3: 400 take 4 to 8 s a point), got {harmonics!r}")
    return int(harmonics)


def _linear_guess(model, p, d, omega, H, stiffness):
    """The steady state with the joint replaced by a spring ``stiffness`` (kd: stuck, 0: open)."""
    n = 2 * H + 1
    N = n * (2 if d == 8 else 1)
    A = np.zeros((N, N))
    _k.linear_part(p, d, omega, H, A)
    for i in range(n):
        A[i, i] += stiffness
        if d == 8:
            A[i, n + i] -= stiffness
            A[n + i, i] -= stiffness
            A[n + i, n + i] += stiffness
    rhs = np.zeros(N)
    rhs[1] = model.f0
    try:
        return np.linalg.solve(A, rhs)
    except np.linalg.LinAlgError:
        return np.zeros(N)


def _solve(model, omega, H, init, s):
    p, d = _check_model(model)
    n = 2 * H + 1
    N = n * (2 if d == 8 else 1)
    ws = _k.workspace(d, H)
    info = np.zeros(6)
    starts = []
    if init is not None:
        starts.append((init[0], init[1]))
    for stiffness in (model.kd, 0.0, model.kd * abs(model.mu_gamma)):
        starts.append((_linear_guess(model, p, d, omega, H, stiffness), 0.0))
    best = None
    for q0, s0 in starts:
        q = np.array(q0, dtype=float)
        if q.shape != (N,):
            continue
        ok = _k.newton(p, d, omega, H, q, s0, s["tol"], s["max_iter"], ws, info)
        if ok:
            return q, info.copy(), True
        if best is None or info[1] < best[1][1]:
            best = (q, info.copy())
    return best[0], best[1], False


def _result(model, omega, H, q, info, converged, sweep="none"):
    n = 2 * H + 1
    d = 8 if model.ndof == 2 else 6
    x = q[:n]
    lo, hi = _k.extrema(x, H)
    if d == 8:
        y = q[n:2 * n]
        ylo, yhi = _k.extrema(y, H)
    else:
        ylo = yhi = 0.0
    h = np.arange(1, H + 1)
    a, b = x[1::2], x[2::2]
    e_input = math.pi * model.f0 * x[2]
    e_viscous = model.c * omega * math.pi * float(np.sum(h**2 * (a**2 + b**2)))
    finite = bool(np.all(np.isfinite(q)))
    status = "ok" if converged and finite else ("diverged" if not finite else "not_converged")
    always_stuck = not bool(info[4])
    message = HBM_MESSAGES.get(status, "the harmonic balance became non-finite")
    if status == "ok" and always_stuck:
        message = "converged; the joint never slips, so the offset depends on history"
    return SteadyState(
        omega=omega, amp=0.5 * (hi - lo), offset=0.5 * (hi + lo),
        amp_h1=math.hypot(x[1], x[2]), phase=math.atan2(x[2], x[1]),
        amp_tuner=0.5 * (yhi - ylo), offset_tuner=0.5 * (yhi + ylo), e_input=e_input,
        e_viscous=e_viscous, e_friction=float(info[2]), stick_fraction=float(info[3]),
        always_stuck=always_stuck, periods=int(info[0]), converged=status == "ok",
        status=status, message=message, residual=float(info[1]), floquet=math.nan,
        steps_per_period=0, joint_state="stick", state=np.append(q, info[5]), method="hbm",
        sweep=sweep, harmonics=H)


def hbm(model, omega, harmonics=1, *, init=None, **solver) -> SteadyState:
    """Harmonic-balance steady state of ``model`` at ``omega`` with ``harmonics`` harmonics.

    init: a previous hbm result with the same harmonics (continuation); otherwise Newton
    starts from the linear solutions with the joint stuck, open and sliding. Settings: tol (the
    residual relative to f0), max_iter. ``periods`` reports the Newton iterations.
    """
    _check_model(model)
    omega = _check_omega(omega)
    H = _check_harmonics(harmonics)
    s = _settings(solver)
    seed = None
    if init is not None:
        if not isinstance(init, SteadyState) or init.method != "hbm":
            raise TypeError("init must be a result of hbm() (or None)")
        if init.harmonics == H and np.all(np.isfinite(init.state)):
            seed = (init.state[:-1], float(init.state[-1]))
    q, info, ok = _solve(model, omega, H, seed, s)
    return _result(model, omega, H, q, info, ok)


def hbm_sweep(model, omegas, harmonics=1, direction="up", *, init=None, **solver):
    """hbm at each of ``omegas`` in the sweep direction, each point seeded from the previous
    (natural continuation: at a fold it jumps to the other branch, as a slow sweep would).
    For curves with folds, hbm_branch traces through the turning points."""
    if direction not in ("up", "down"):
        raise ValueError(f"direction must be 'up' or 'down', got {direction!r}")
    omegas = sorted(_check_omega(w) for w in omegas)
    if direction == "down":
        omegas = omegas[::-1]
    out, seed = [], init
    for w in omegas:
        r = replace(hbm(model, w, harmonics, init=seed, **solver), sweep=direction)
        out.append(r)
        seed = r if r.converged else None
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

    def solutions_at(self, omega, **solver):
        """All solutions of the branch at ``omega`` (more than one where the curve folds)."""
        out = []
        for i in range(len(self.points) - 1):
            a, b = self.points[i], self.points[i + 1]
            if (a.omega - omega) * (b.omega - omega) <= 0 and a.omega != b.omega:
                seed = a if abs(a.omega - omega) < abs(b.omega - omega) else b
                r = hbm(self.model, omega, self.harmonics, init=seed, **solver)
                if r.converged and not any(abs(r.amp - o.amp) <= 1e-6 * r.amp for o in out):
                    out.append(r)
        return out


def hbm_branch(model, omega_start, omega_stop, harmonics=1, *, ds=None, max_points=5000,
               **solver) -> Branch:
    """Trace the response curve from omega_start to omega_stop through its turning points.

    Arc length is measured in (q / Q, omega / W) with Q the start's response size and W the
    omega range; the step adapts to the corrector's effort, from ``ds`` (default 1/200 of
    the range) between 1/20 and 1/20000 of it.
    """
    H = _check_harmonics(harmonics)
    s = _settings(solver)
    p, d = _check_model(model)
    w0, w1 = _check_omega(omega_start), _check_omega(omega_stop)
    if w0 == w1:
        raise ValueError(f"omega_start and omega_stop are both {w0!r}: an empty interval has no "
                         "curve to trace (hbm() gives the single point)")
    first = hbm(model, w0, H, **solver)
    if not first.converged:
        raise RuntimeError(f"no harmonic balance solution at omega_start = {w0}: {first.message}")
    q = first.state[:-1].copy()
    s0 = float(first.state[-1])
    N = q.size
    Q = max(float(np.max(np.abs(q))), 1e-12)
    W = abs(w1 - w0)
    direction = math.copysign(1.0, w1 - w0)
    ds = ds or 1.0 / 200
    ws = _k.workspace(d, H)
    R = np.zeros(N)
    J = np.zeros((N, N))
    Rw = np.zeros(N)
    info = np.zeros(6)
    scale = np.append(np.full(N, Q), W)

    def tangent(q, w, prev):
        _k.residual(p, d, w, H, q, s0, R, J, ws)
        _k.omega_derivative(p, d, w, H, q, Rw)
        A = np.zeros((N + 1, N + 1))
        A[:N, :N] = J * Q
        A[:N, N] = Rw * W
        A[N, :] = prev
        rhs = np.zeros(N + 1)
        rhs[N] = 1.0
        t = np.linalg.solve(A, rhs)
        return t / np.linalg.norm(t)

    z = np.append(q, w0) / scale
    t = tangent(q, w0, np.append(np.zeros(N), direction))
    points, turning = [first], []
    message = f"stopped after max_points = {max_points} points"
    while len(points) < max_points:
        z_pred = z + ds * t
        zc = z_pred.copy()
        ok = False
        for it in range(12):
            qc, wc = zc[:N] * Q, zc[N] * W
            out = _k.residual(p, d, wc, H, qc, s0, R, J, ws)
            _k.omega_derivative(p, d, wc, H, qc, Rw)
            F = np.append(R, t @ (zc - z_pred))
            if np.max(np.abs(R)) / abs(model.f0) <= s["tol"] and abs(F[-1]) <= 1e-12:
                ok = True
                break
            A = np.zeros((N + 1, N + 1))
            A[:N, :N] = J * Q
            A[:N, N] = Rw * W
            A[N, :] = t
            try:
                zc = zc - np.linalg.solve(A, F)
            except np.linalg.LinAlgError:
                break
        if not ok or not np.all(np.isfinite(zc)):
            ds *= 0.5
            if ds < 1.0 / 20000:
                message = (f"the corrector failed at omega = {z[N] * W:.6g} even with the "
                           "smallest step (a non-smooth point of the curve?)")
                break
            continue
        qc, wc = zc[:N] * Q, zc[N] * W
        s0 = float(out[3])
        info[:] = (it, np.max(np.abs(R)) / abs(model.f0), out[0], out[1], 1.0 if out[2] else 0.0, out[3])
        r = _result(model, wc, H, qc, info, True, sweep="branch")
        t_new = tangent(qc, wc, t)
        if t_new[N] * t[N] < 0:
            turning.append(len(points))
        points.append(r)
        z, t = zc, t_new
        ds = min(ds * (1.5 if it <= 4 else 1.0), 1.0 / 20)
        if (wc - w1) * direction >= 0:
            message = "reached omega_stop"
            break
    complete = (points[-1].omega - w1) * direction >= 0
    return Branch(points=points, turning_points=turning, model=model, harmonics=H,
                  complete=complete, message=message)
