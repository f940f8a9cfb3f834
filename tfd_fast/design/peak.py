"""Design studies (DESIGN section 8): resonance peaks located, not read off a grid.

``peak(model, (omega_lo, omega_hi))`` finds every local maximum over omega of the response DOF's
amplitude ``amp`` inside the band and refines each by Brent's method to a bracket of 1e-10
omega, so that amp and omega hold to 1e-6 (tests/test_design.py: closed forms, nested grids):

- method "hbm": the response curve is traced by pseudo-arc-length continuation (hbm_branch, so
  folds are followed, not jumped), started at the largest point of a coarse natural sweep so
  that the arc length is scaled by the peak's size; each local maximum of amp along the curve is
  refined on the curve by Brent's method: in omega where the curve is single-valued around the
  maximum, in the arc length of a bordered system (R(q, omega) = 0, t . (z - z_i) = s) where a
  turning point lies next to it. trace="auto" traces the branch only where a coarse down sweep
  disagrees with the up sweep (a fold), else refines on the up sweep's points.
- method "ti": an up (or down) sweep of steady states on a coarse grid, each seeded by its
  neighbour (continuation); each interior local maximum is bracketed by its grid neighbours and
  refined by Brent's method on steady states seeded from the nearest grid point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from tfd_fast.errors import PeakError, PeakSolverError  # noqa: F401 (re-export)
from tfd_fast.solvers import hbm as _hbm
from tfd_fast.solvers.continuation import Bordered
from tfd_fast.solvers.packing import packed
from tfd_fast.solvers.ti import SteadyState, steady_state, sweep

if TYPE_CHECKING:
    from tfd_fast.system.model import OneDof, Tunable
    from tfd_fast.system.structure import Structure

METHODS = ("hbm", "ti")
TRACES = ("branch", "auto")
# up and down sweeps on the same state: amplitudes within this (else a fold lies between)
SAME_STATE_RTOL = 1e-6
# coarse points of the first look at the band (the natural sweep of hbm, the sweep of ti): a
# resonance of the paper's systems spans several of them, so no interior peak is missed
COARSE_POINTS = {"hbm": 21, "ti": 81}
# Brent stops when the bracket is this small relative to omega: the amplitude is flat at a peak,
# so 1e-10 in omega puts omega within about 1e-8 and amp within rounding of the maximum
OMEGA_XTOL = 1e-10
# steady states while refining (tol: the estimated relative state error): TI tighter than its
# default 1e-8, so that amp is flat to rounding at the peak; HBM at its default 1e-8 already is
# (its last Newton step leaves an error of about the square of that)
REFINE_TOL = {"ti": 1e-11, "hbm": 1e-8}


def _refine(solver, method):
    """The solver keywords of a peak's refinement: tol at most REFINE_TOL[method], whether the
    caller's tol came as a keyword or in settings= (a TISettings or HBMSettings)."""
    given = solver.get("tol", getattr(solver.get("settings"), "tol", 1.0))
    return {**solver, "tol": min(given, REFINE_TOL[method])}


# a local maximum must stand out of the curve by this share of its largest amplitude (rounding
# wiggles do not; a resonance stands out by far more)
PEAK_PROMINENCE = 1e-7


@dataclass(frozen=True)
class Peak:
    """One local maximum over omega of the response amplitude.

    omega: where (rad per time unit); amp: the response DOF's amplitude there (half peak-to-peak,
    as SteadyState.amp); result: the SteadyState at the peak (all outputs of DESIGN 2);
    converged: every steady state of the refinement converged (else status/message say which).
    """

    omega: float
    amp: float
    result: SteadyState = field(repr=False)
    status: str = "ok"
    message: str = "located: Brent's method on the response curve"

    @property
    def converged(self) -> bool:
        return self.status == "ok"


@dataclass(frozen=True)
class PeakResult:
    """The resonance peaks of a model in a band (tfd.peak).

    peaks: every interior local maximum, in increasing omega; amp, omega: the highest of them
    (what a designer minimises); band: (omega_lo, omega_hi); method, harmonics: how they were
    computed; steady_states: steady states solved in all (continuation points, sweep points,
    refinement points), the cost measure of the benchmarks.
    """

    peaks: tuple
    band: tuple
    method: str
    harmonics: int
    steady_states: int

    @property
    def highest(self) -> Peak:
        return max(self.peaks, key=lambda p: p.amp)

    @property
    def amp(self) -> float:
        return self.highest.amp

    @property
    def omega(self) -> float:
        return self.highest.omega

    @property
    def status(self) -> str:
        return "ok" if all(p.converged for p in self.peaks) else "not_converged"

    @property
    def converged(self) -> bool:
        return self.status == "ok"

    @property
    def message(self) -> str:
        """Why a peak is not ok, or that every peak was located."""
        bad = [p.message for p in self.peaks if not p.converged]
        return "; ".join(bad) if bad else f"{len(self.peaks)} peak(s) located on the response curve"

    def to_frame(self):
        """The peaks as a DataFrame: omega, amp, status, message, one row each."""
        import pandas as pd

        return pd.DataFrame(
            [{"omega": p.omega, "amp": p.amp, "status": p.status, "message": p.message} for p in self.peaks]
        )


def _check_band(band):
    try:
        lo, hi = (float(x) for x in band)
    except (TypeError, ValueError):
        raise PeakError(f"the band must be a pair (omega_lo, omega_hi), got {band!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo < hi):
        raise PeakError(f"the band must satisfy 0 < omega_lo < omega_hi, got ({lo!r}, {hi!r})")
    return lo, hi


def _local_maxima(amps):
    """Indices of the interior local maxima of amps (a plateau counts once, at its middle) that
    stand out of the curve by PEAK_PROMINENCE of its largest value (rounding wiggles do not)."""
    from scipy.signal import find_peaks  # imported on use: scipy.signal is slow to import

    a = np.asarray(amps, dtype=float)
    idx, _ = find_peaks(a, prominence=PEAK_PROMINENCE * float(np.max(np.abs(a))))
    return [int(i) for i in idx]


def _brent(f, lo, hi):
    """Where f is largest on [lo, hi], by Brent's bounded method."""
    from scipy.optimize import minimize_scalar

    def cost(x):  # a point that failed counts as amplitude 0, below every real one
        v = f(x)
        return -v if math.isfinite(v) else 0.0

    res = minimize_scalar(
        cost,
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": OMEGA_XTOL * max(abs(lo), abs(hi)), "maxiter": 200},
    )
    return float(res.x)


def _no_peak(model, band, curve):
    w = np.array([r.omega for r in curve])
    a = np.array([r.amp for r in curve])
    i = int(np.argmax(a))
    if not a[i] > 0:
        return PeakError(
            f"no resonance peak in the band ({band[0]:g}, {band[1]:g}): the response is zero "
            "at every frequency (the model has no force)"
        )
    edge = "upper" if abs(w[i] - band[1]) < abs(w[i] - band[0]) else "lower"
    return PeakError(
        f"no resonance peak of amp in the band ({band[0]:g}, {band[1]:g}): the "
        f"amplitude grows towards the band's {edge} edge (largest {a[i]:.6g} at "
        f"omega = {w[i]:.6g}); widen or move the band"
    )


def peak(
    model: OneDof | Tunable | Structure,
    band: tuple[float, float],
    method: str = "hbm",
    *,
    harmonics: int = 1,
    direction: str = "up",
    coarse: int | None = None,
    trace: str = "branch",
    **solver: object,
) -> PeakResult:
    """The resonance peaks of ``model``'s response DOF in ``band`` = (omega_lo, omega_hi).

    Every interior local maximum over omega of the response DOF's amplitude in the band is
    located and refined by Brent's method (see the module).

    Parameters
    ----------
    model : OneDof, Tunable or Structure
        The system whose response DOF is examined.
    band : tuple of float
        ``(omega_lo, omega_hi)``: the band of forcing frequencies searched, rad per unit time,
        with 0 < omega_lo < omega_hi.
    method : {"hbm", "ti"}
        "hbm": harmonic balance with ``harmonics`` harmonics, along the continuation branch;
        "ti": time integration, seeded by a sweep in ``direction``.
    harmonics : int
        Method "hbm": the number of harmonics of the harmonic balance.
    direction : {"up", "down"}
        Method "ti": the direction of the seeding sweep; where steady states coexist, the peak
        is the one of the sweep's branch.
    coarse : int, optional
        Points of the first look at the band (at least 5); default 21 for hbm, 81 for ti.
    trace : {"branch", "auto"}
        Method "hbm": "branch" traces the whole curve by arc-length continuation; "auto" only
        where a coarse down sweep disagrees with the up sweep (a fold), else refines on the up
        sweep's points (fewer states; a fold narrower than the coarse spacing goes unseen).
    **solver
        Further keywords: solver settings of hbm (method "hbm") or steady_state (method "ti").

    Returns
    -------
    PeakResult
        ``peaks``: every interior local maximum, in increasing omega; ``amp`` (length units,
        half peak-to-peak) and ``omega`` (rad per unit time): the highest of them; with the band,
        method, harmonics and the steady states solved in all.

    Raises
    ------
    PeakError
        When the band holds no interior local maximum (or an argument is invalid).
    """
    lo, hi = _check_band(band)
    if method not in METHODS:
        raise PeakError(f"method must be 'hbm' or 'ti', got {method!r}")
    n = COARSE_POINTS[method] if coarse is None else int(coarse)
    if n < 5:
        raise PeakError(f"coarse must be an integer >= 5, got {coarse!r}")
    grid = np.linspace(lo, hi, n)
    if method == "hbm":
        if trace not in TRACES:
            raise PeakError(f"trace must be 'branch' or 'auto', got {trace!r}")
        peaks, cost = _peaks_hbm(model, (lo, hi), grid, _hbm._check_harmonics(harmonics), solver, trace)
        H = int(harmonics)
    else:
        if direction not in ("up", "down"):
            raise PeakError(f"direction must be 'up' or 'down', got {direction!r}")
        peaks, cost = _peaks_ti(model, (lo, hi), grid, direction, solver)
        H = 0
    return PeakResult(
        peaks=tuple(sorted(peaks, key=lambda p: p.omega)),
        band=(lo, hi),
        method=method,
        harmonics=H,
        steady_states=cost,
    )


class _Counter:
    """Counts steady states and remembers those that did not converge (``final``: a failure
    that a retry may still mend is recorded by the retry's outcome)."""

    def __init__(self):
        self.n = 0
        self.failed = []

    def __call__(self, r, final=True):
        self.n += 1
        if final and not r.converged:
            self.failed.append(r)
        return r


# a refinement point that fails from its seed is retried by natural continuation from the
# nearest converged point in this many steps
RETRY_STEPS = 2


def _brent_on_curve(solve_one, seg, count):
    """Brent's method in omega on [seg[0].omega, seg[2].omega] around the maximum seg[1]; each
    steady state seeded from the nearest converged one (the segment's and the refinement's own,
    so it stays on this curve), and where that fails, continued there in RETRY_STEPS steps."""
    done = [r for r in seg if r.converged]
    cache = {}

    def solve(w):
        seed = min(done, key=lambda r: abs(r.omega - w))
        r = count(solve_one(w, seed), final=False)
        if not r.converged:
            for wi in np.linspace(seed.omega, w, RETRY_STEPS + 1)[1:]:
                seed = count(solve_one(float(wi), seed), final=False)
                if not seed.converged:
                    break
            r = seed if seed.converged and seed.omega == w else r
            if not r.converged:
                count.failed.append(r)
        if r.converged:
            done.append(r)
        cache[w] = r
        return r.amp if r.converged else -math.inf

    lo, hi = sorted((seg[0].omega, seg[2].omega))
    w = _brent(solve, lo, hi)
    if w not in cache:
        solve(w)
    return cache[w]


def _peak_from(best, count, before):
    """A Peak from the best refined state; not ok if a refinement state failed."""
    bad = count.failed[before:]
    if bad or not best.converged:
        worst = bad[0] if bad else best
        return Peak(
            best.omega,
            best.amp,
            best,
            worst.status,
            f"a steady state of the refinement did not converge at omega = "
            f"{worst.omega:.9g}: {worst.message}",
        )
    return Peak(best.omega, best.amp, best)


# ---------------------------------------------------------------------------- time integration


def _peaks_ti(model, band, grid, direction, solver):
    count = _Counter()
    curve = [count(r) for r in sweep(model, grid, direction=direction, **solver)]
    curve.sort(key=lambda r: r.omega)
    refine = _refine(solver, "ti")

    def refine_one(seg):
        return _brent_on_curve(lambda w, seed: steady_state(model, w, init=seed, **refine), seg, count)

    return _refined_peaks(model, band, curve, count, refine_one), count.n


def _refined_peaks(model, band, curve, count, refine_one):
    """The Peak of each interior maximum of ``curve``, refined by ``refine_one`` from the
    maximum and its two neighbours; PeakError where the curve has none."""
    maxima = _local_maxima([r.amp for r in curve])
    if not maxima:
        raise _no_peak(model, band, curve)
    peaks = []
    for i in maxima:
        before = len(count.failed)
        peaks.append(_peak_from(refine_one(curve[i - 1 : i + 2]), count, before))
    return peaks


# ---------------------------------------------------------------------------- harmonic balance


def _single_valued(model, grid, H, solver, count, up):
    """The coarse up sweep where a down sweep lands on the same states at every point (no
    fold at the coarse grid's resolution), else None."""
    if not all(r.converged for r in up):
        return None
    down = [count(r) for r in _hbm.hbm_sweep(model, grid, harmonics=H, direction="down", **solver)][::-1]
    same = all(d.converged and abs(d.amp - u.amp) <= SAME_STATE_RTOL * abs(u.amp) for u, d in zip(up, down))
    return up if same else None


def _peaks_hbm(model, band, grid, H, solver, trace):
    """Peaks along the HBM continuation branch (see the module docstring)."""
    count = _Counter()
    coarse = [count(r) for r in _hbm.hbm_sweep(model, grid, harmonics=H, **solver)]
    ok = [r for r in coarse if r.converged]
    if not ok:
        raise PeakSolverError(
            f"no harmonic balance solution converged in the band ({band[0]:g}, {band[1]:g})"
        )
    curve = _single_valued(model, grid, H, solver, count, coarse) if trace == "auto" else None
    if curve is None:
        start = max(ok, key=lambda r: r.amp).omega
        curve = _ordered_curve(model, start, band, H, solver, count)
    refine = _refine(solver, "hbm")

    def refine_one(seg):
        w = [r.omega for r in seg]
        if (w[1] - w[0]) * (w[2] - w[1]) > 0:  # single-valued in omega around the maximum
            return _refine_omega(model, seg, H, refine, count)
        return _refine_arc(model, seg, H, refine, count)

    return _refined_peaks(model, band, curve, count, refine_one), count.n


def _ordered_curve(model, start, band, H, solver, count):
    """The response curve from band[0] to band[1] in arc-length order: two branches traced from
    ``start`` (the largest coarse point), so that hbm_branch scales its arc length by the
    peak's size and takes few steps; both begin at the same solution, so they join."""
    parts = []
    for stop in band:
        if stop == start:
            continue
        # the branch is only the way to the peaks: its points' Hill stability (on by default
        # along a branch, a dense eigenproblem of 2 n (2H + 1) a point: 92 % of a peak's time
        # on the 16-DOF FE beam) is never read
        br = _hbm.hbm_branch(model, start, stop, harmonics=H, **{**solver, "stability": False})
        count.n += len(br.points)
        if not br.complete:
            raise PeakSolverError(
                f"the continuation from omega = {start:.6g} towards {stop:.6g} stopped: {br.message}"
            )
        parts.append(br.points[::-1] if stop < start else br.points)
    if len(parts) == 1:
        return parts[0]
    return parts[0] + parts[1][1:]


def _refine_omega(model, seg, H, solver, count):
    """Brent in omega between the neighbours of a maximum on a single-valued piece of the
    branch (harmonic balance)."""
    return _brent_on_curve(lambda w, seed: _hbm.hbm(model, w, harmonics=H, init=seed, **solver), seg, count)


# Newton iterations of the bordered corrector (hbm_branch uses hbm.CORRECTOR_ITERATIONS = 12
# from a predictor; from a point of the branch a few more make room for the tighter tolerance)
ARC_NEWTON_ITER = 30
# re-centrings of the arc-length refinement when the maximum lies at its bracket's end
ARC_RECENTRE = 8


class _Arc:
    """The branch around a centre z_c (scaled z = (q / Q, omega / W), continuation.Bordered)
    cut by hyperplanes t . (z - z_c) = s across its tangent t at z_c: each cut is one corrector
    solve from the predictor z_c + s t."""

    def __init__(self, model, seg, H, tol, count):
        pk = packed(model)
        self.structure, self.sa = pk.structure, pk.arrays
        self.model, self.H, self.tol, self.count = model, H, tol, count
        N = self.N = self.structure.ndof * (2 * H + 1)
        z = [np.append(r.state[:N], r.omega) for r in seg]
        Q = float(np.max(np.abs(z[1][:N]))) or 1.0  # a zero response: any scale (none is right)
        W = max(abs(seg[2].omega - seg[0].omega), abs(seg[1].omega - seg[0].omega), 1e-9 * seg[1].omega)
        self.system = Bordered(self.structure, self.sa, H, np.array(seg[1].state[N:], dtype=float), Q, W)
        self.scale = self.system.scale_z
        self.ends = tuple(zi / self.scale for zi in (z[0], z[2]))

    def centre(self, zc, direction):
        """Put the centre at zc with the branch's tangent there, oriented along direction."""
        self.zc, self.t = zc, self.system.tangent(*self.system.unscaled(zc), direction)

    def solve(self, s):
        """The branch point on the hyperplane s; a SteadyState (converged or not) and z.
        Converged when a Newton step's estimated relative state error (the Fourier
        coefficients' step relative to the response amplitude, omega's relative to omega) is
        at most tol; the step is taken."""
        z, it, size, ok = self.system.correct(self.zc + s * self.t, self.t, self.tol, ARC_NEWTON_ITER)
        q, w = self.system.unscaled(z)
        r = _hbm._result(
            self.model,
            self.structure,
            self.sa,
            w,
            self.H,
            q,
            np.array([it, size]),
            self.system.out_c.copy(),
            ok,
            sweep="branch",
        )
        return self.count(r), z


def _refine_arc(model, seg, H, solver, count):
    """Brent in the arc length around a maximum that sits next to a turning point (omega is no
    parameter there): hyperplanes across the branch's tangent at the best point so far; where
    the maximum lies at the bracket's end, the bracket moves there and the search goes on."""
    arc = _Arc(model, seg, H, solver.get("tol", _hbm.DEFAULT_HBM["tol"]), count)
    z0, z2 = arc.ends
    zc = np.append(seg[1].state[: arc.N], seg[1].omega) / arc.scale
    arc.centre(zc, z2 - z0)
    half = 0.5 * max(abs(arc.t @ (z2 - zc)), abs(arc.t @ (z0 - zc)))
    best = seg[1]
    for _ in range(ARC_RECENTRE):
        cache = {}

        def f(s):
            r, z = arc.solve(s)
            cache[s] = (r, z)
            return r.amp if r.converged else -math.inf

        s = _brent(f, -half, half)
        r, z = cache[s] if s in cache else (f(s), cache[s])[1]
        if not r.converged or r.amp < best.amp:
            break
        best = r
        if abs(s) < 0.9 * half:  # inside the bracket: the maximum
            break
        arc.centre(z, arc.t)
    return best
