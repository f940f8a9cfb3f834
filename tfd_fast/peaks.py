"""Resonance peaks located on the response curve, not read off a table's omega grid.

A grid cuts peaks: on the paper's 0.01 grid the Fig. 5 curve of mu N0 = 0.5 reads 55.5, its
peak is 64.5. For each curve (one omega line of a table) this module finds every local maximum
of the blade amplitude ``amp`` and refines it where d amp / d omega = 0 (or at the kink where a
stuck joint starts to slip, which has no derivative):

- harmonic balance: the curve is traced by pseudo-arc-length continuation (hbm_curve: hbm_branch
  through any fold, natural continuation past a kink where it stops); each local maximum along
  it is refined by a golden-section search in omega,
  each evaluation seeded from the nearest solution already found;
- time integration: each local maximum of the grid is refined the same way between its two
  grid neighbours, each steady state seeded from its neighbour on the side the table's sweep
  came from (so the search stays on the branch the sweep was on).

This is the one place that locates peaks (``locate_hbm``, ``locate_ti``): when ``tfd.peak``
(DESIGN section 8) lands, these two calls are what to swap. ``peaks_table`` and
``branch_table`` compute the peaks and curves of a whole table and keep them beside it as
``<study>.peaks.parquet`` and ``<study>.branch.parquet``, remade when the table changes.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .hbm import hbm, hbm_branch, hbm_sweep
from .model import OneDof, Tunable
from ._table import MANIFEST, table_metadata
from .schema import PARAM_COLUMNS
from .steady import steady_state, sweep

# the located peak's omega is known to this width (absolute; the paper's omega is O(1))
OMEGA_TOL = 1e-7
# golden-section ratio (b - a shrinks by this factor per evaluation)
GOLDEN = (math.sqrt(5.0) - 1.0) / 2.0
# a re-computed grid point must reproduce the table's amp to this (relative) to seed from it
SAME_BRANCH_RTOL = 1e-6
CURVE_KEYS = ("method", "sweep", "case") + PARAM_COLUMNS[:-1]
# where the continuation stops early, the rest of the curve in steps of 1/FINE_STEPS of the range
FINE_STEPS = 400


@dataclass(frozen=True)
class Peak:
    """A local maximum of amp(omega) on one response curve.

    omega, amp: the located peak; grid_omega, grid_amp: the largest grid point next to it
    (what a reader of the table sees); status: "ok", "edge" (the largest value is at the end
    of the omega range: no peak inside it) or "not_converged" (a refinement point failed:
    the value is the best converged one); evaluations: solver calls of the refinement.
    """

    omega: float
    amp: float
    grid_omega: float
    grid_amp: float
    status: str = "ok"
    evaluations: int = 0


def golden_max(f, a, b, tol=OMEGA_TOL):
    """Maximum of a unimodal f on [a, b] by golden-section search: (x, f(x))."""
    c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    fc, fd = f(c), f(d)
    while b - a > tol:
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - GOLDEN * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + GOLDEN * (b - a)
            fd = f(d)
    return (c, fc) if fc >= fd else (d, fd)


def _local_maxima(amps):
    """Indices of the interior local maxima of a sampled curve (plateaus: their first point)."""
    a = np.asarray(amps, dtype=float)
    return [i for i in range(1, len(a) - 1) if a[i] > a[i - 1] and a[i] >= a[i + 1]]


class _Refiner:
    """amp(omega) for a golden-section search; every solution kept to seed the next one."""

    def __init__(self, solve, solved, seed_side):
        self.solve, self.solved, self.side, self.failed = solve, dict(solved), seed_side, False

    def _seed(self, w):
        ws = np.array(sorted(self.solved))
        upstream = ws[ws <= w] if self.side == "below" else ws[ws >= w]
        if self.side == "nearest" or not len(upstream):
            return self.solved[ws[np.argmin(np.abs(ws - w))]]
        return self.solved[upstream.max() if self.side == "below" else upstream.min()]

    def __call__(self, w):
        r = self.solve(w, self._seed(w))
        if not r.converged:
            self.failed = True
            return -math.inf
        self.solved[w] = r
        return r.amp

    def best(self, lo, hi):
        inside = [r for w, r in self.solved.items() if lo <= w <= hi]
        return max(inside, key=lambda r: r.amp)


def _refine(solve, solved, lo, hi, side, grid_omega, grid_amp, before):
    ref = _Refiner(solve, solved, side)
    golden_max(ref, lo, hi)
    r = ref.best(lo, hi)
    return Peak(omega=r.omega, amp=r.amp, grid_omega=grid_omega, grid_amp=grid_amp,
                status="not_converged" if ref.failed else "ok",
                evaluations=len(ref.solved) - before)


def _edge_or_none(omegas, amps, found):
    """An "edge" peak when the curve's largest grid value is at an end of the range."""
    j = int(np.argmax(amps))
    if j in (0, len(amps) - 1) and not any(p.amp >= amps[j] for p in found):
        return [Peak(omega=omegas[j], amp=amps[j], grid_omega=omegas[j], grid_amp=amps[j],
                     status="edge")]
    return []


def locate_ti(model, omegas, amps, direction="up", **solver):
    """Located peaks of a time-integration curve sampled at ``omegas`` (sorted) with values
    ``amps`` (the table's, swept in ``direction``); solver: steady_state settings."""
    omegas, amps = np.asarray(omegas, float), np.asarray(amps, float)
    side = "below" if direction == "up" else "above"
    full = None
    out = []
    for i in _local_maxima(amps):
        trio = list(omegas[i - 1:i + 2])
        results = sweep(model, trio, direction=direction, **solver)
        got = {r.omega: r for r in results}
        if abs(got[omegas[i]].amp - amps[i]) > SAME_BRANCH_RTOL * amps[i]:
            # from rest it landed elsewhere: follow the table's own sweep to get there
            full = full or {r.omega: r for r in sweep(model, list(omegas), direction=direction,
                                                        **solver)}
            got = {w: full[w] for w in trio}
        out.append(_refine(lambda w, seed: steady_state(model, w, init=seed, **solver), got,
                           trio[0], trio[2], side, omegas[i], amps[i], len(got)))
    return out + _edge_or_none(omegas, amps, out)


@dataclass(frozen=True)
class Curve:
    """A harmonic-balance response curve: points in arc-length order, the indices of folds,
    and how many leading points came from the continuation (hbm_branch); the rest, where it
    stopped at a non-smooth point of the curve, from natural continuation on a fine step."""

    points: list
    turning_points: list
    n_branch: int


def hbm_curve(model, omega_start, omega_stop, harmonics=1, tol=1e-10):
    """The response curve from omega_start to omega_stop: hbm_branch through its folds; where
    the continuation stops early (a kink, e.g. a stuck joint starting to slip), the rest by
    hbm_sweep from its last point on steps of 1/FINE_STEPS of the range."""
    try:
        br = hbm_branch(model, omega_start, omega_stop, harmonics=harmonics, tol=tol)
        pts, turning = list(br.points), list(br.turning_points)
    except RuntimeError:       # no solution at omega_start: the sweep alone
        pts, turning = [], []
    n_branch = len(pts)
    last = pts[-1].omega if pts else omega_start
    if last < omega_stop:
        n = max(2, math.ceil((omega_stop - last) / (omega_stop - omega_start) * FINE_STEPS))
        fill = np.linspace(last, omega_stop, n + 1)[1 if pts else 0:]
        seed = pts[-1] if pts else None
        pts += [r for r in hbm_sweep(model, fill, harmonics=harmonics, init=seed, tol=tol)
                if r.converged]
    return Curve(points=pts, turning_points=turning, n_branch=n_branch)


def locate_hbm(model, omegas, amps, harmonics=1, tol=1e-10, curve=None):
    """Located peaks of a harmonic-balance curve (grid ``omegas``, ``amps`` from the table)
    and the curve (hbm_curve) they were found on: (peaks, curve)."""
    omegas, amps = np.asarray(omegas, float), np.asarray(amps, float)
    branch = curve or hbm_curve(model, omegas[0], omegas[-1], harmonics, tol=tol)
    pts = branch.points
    out = []
    for j in _local_maxima([p.amp for p in pts]):
        near = pts[j - 1:j + 2]
        lo, hi = sorted((near[0].omega, near[2].omega))
        g = int(np.argmin(np.abs(omegas - pts[j].omega)))
        window = slice(max(g - 1, 0), g + 2)
        k = window.start + int(np.argmax(amps[window]))
        if any(t in (j - 1, j, j + 1) for t in branch.turning_points):
            out.append(Peak(omega=pts[j].omega, amp=pts[j].amp, grid_omega=omegas[k],
                            grid_amp=amps[k]))   # at a fold: the branch point itself
            continue
        solved = {p.omega: p for p in near}
        out.append(_refine(lambda w, seed: hbm(model, w, harmonics=harmonics, init=seed, tol=tol),
                           solved, lo, hi, "nearest", omegas[k], amps[k], len(solved)))
    return out + _edge_or_none(omegas, amps, out), branch


def _model(row):
    keys = ("m", "c", "k", "f0", "kd", "mu_n0", "mu_gamma")
    if row["model"] == "tunable":
        return Tunable(**{k: float(row[k]) for k in keys + ("md", "kd1")})
    return OneDof(**{k: float(row[k]) for k in keys})


def _curves(df, where=None):
    for col, want in (where or {}).items():
        df = df[df[col].isin(want if isinstance(want, list) else [want])]
    keys = [k for k in CURVE_KEYS if k in df]
    for _, g in df.groupby(keys, dropna=False, sort=True):
        yield g.sort_values("omega")


def _source(table):
    """What the derived tables depend on: the table's fingerprint and parts."""
    table = Path(table)
    fp = json.loads((table / MANIFEST).read_text())["fingerprint"] if table.is_dir() else ""
    parts = sorted(p.name for p in table.glob("part-*.parquet")) if table.is_dir() else []
    return json.dumps({"fingerprint": fp, "parts": parts})


def _cached(path, source):
    if not path.exists():
        return None
    import pyarrow.parquet as pq
    meta = pq.read_schema(path).metadata or {}
    return pd.read_parquet(path) if meta.get(b"tfd_source", b"").decode() == source else None


def _write(df, path, source):
    import pyarrow as pa
    import pyarrow.parquet as pq
    t = pa.Table.from_pandas(df, preserve_index=False)
    t = t.replace_schema_metadata({**(t.schema.metadata or {}), b"tfd_source": source.encode()})
    tmp = path.with_name("." + path.name + ".tmp")
    pq.write_table(t, tmp)
    tmp.replace(path)


def _compute(table):
    """Peak rows and branch rows of every steady-state curve of a table."""
    table = Path(table)
    df = pd.read_parquet(table)
    meta = table_metadata(table)
    solver = {k: meta["solver"][k] for k in ("steps_per_period", "tol", "max_periods", "warmup")}
    hbm_tol = meta.get("hbm", {}).get("tol", 1e-10)
    peak_rows, branch_rows = [], []
    for g in _curves(df):
        first = g.iloc[0]
        keys = {k: first[k] for k in ("study", "model") + CURVE_KEYS if k in g}
        model = _model(first)
        w, a = g.omega.to_numpy(), g.amp.to_numpy()
        if first["method"] == "hbm":
            found, branch = locate_hbm(model, w, a, int(first["harmonics"]), hbm_tol)
            for i, p in enumerate(branch.points):
                branch_rows.append({**keys, "omega": p.omega, "amp": p.amp, "offset": p.offset,
                                    "amp_tuner": p.amp_tuner if model.ndof == 2 else None,
                                    "always_stuck": p.always_stuck,
                                    "turning": i in branch.turning_points, "point": i,
                                    "how": "branch" if i < branch.n_branch else "sweep"})
        else:
            found = locate_ti(model, w, a, first["sweep"], **solver)
        for p in found:
            peak_rows.append({**keys, "omega": p.omega, "amp": p.amp, "grid_omega": p.grid_omega,
                              "grid_amp": p.grid_amp, "status": p.status,
                              "evaluations": p.evaluations})
    return pd.DataFrame(peak_rows), pd.DataFrame(branch_rows)


def _derived(table, suffix, fresh=False):
    table = Path(table)
    source = _source(table)
    peaks_path = table.with_name(table.stem + ".peaks.parquet")
    branch_path = table.with_name(table.stem + ".branch.parquet")
    wanted = {"peaks": peaks_path, "branch": branch_path}[suffix]
    got = None if fresh else _cached(wanted, source)
    if got is not None:
        return got
    peaks, branch = _compute(table)
    _write(peaks, peaks_path, source)
    _write(branch, branch_path, source)
    return {"peaks": peaks, "branch": branch}[suffix]


def peaks_table(table, fresh=False):
    """The located peaks of every curve of ``table`` (a steady-state table): one row per peak
    with the curve's keys, omega, amp (located), grid_omega, grid_amp, status, evaluations.
    Kept as <study>.peaks.parquet beside the table; remade when the table changes (or
    ``fresh``)."""
    return _derived(table, "peaks", fresh)


def branch_table(table):
    """The continuation curves of the harmonic-balance lines of ``table`` (omega, amp, offset,
    amp_tuner, always_stuck, turning: a fold there; point: index along the curve; how:
    "branch" for continuation, "sweep" where it stopped early, see hbm_curve). Kept as
    <study>.branch.parquet beside the table (empty for a time-integration table)."""
    return _derived(table, "branch")
