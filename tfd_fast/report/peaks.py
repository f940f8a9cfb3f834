"""Resonance peaks of a table's curves, located on the response curve by tfd.peak (design.py),
not read off the table's omega grid, and the harmonic-balance curves the figures draw.

A grid cuts peaks: on the paper's 0.01 grid the Fig. 5 curve of mu N0 = 0.5 reads 55.5, its
peak is 64.5. For each curve (one omega line of a table) ``peaks_table`` locates every local
maximum of the blade amplitude ``amp`` with tfd.peak (DESIGN section 8), the one peak locator:

- harmonic balance: tfd.peak over the curve's omega range, along the continuation branch;
- time integration: tfd.peak on the table's own grid points around each local maximum of the
  grid (five of them), swept in the table's direction, so that the search stays on the branch
  the table's sweep was on; where the re-computed points are not the table's (from rest the
  sweep landed on another branch), on the table's whole grid (its own sweep).

A curve whose largest grid value lies at an end of its range gets an "edge" row (no peak
inside the range). ``hbm_curve`` traces the harmonic-balance curves drawn by the figures
(``branch_table``). Both are kept beside the table as ``<study>.peaks.parquet`` and
``<study>.branch.parquet``, remade when the table changes.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from tfd_fast.design.peak import PeakError, peak
from tfd_fast.run.table import MANIFEST, table_metadata
from tfd_fast.schema import DEFAULT_HBM, PARAM_COLUMNS
from tfd_fast.solvers.hbm import hbm_branch, hbm_sweep
from tfd_fast.solvers.ti import sweep
from tfd_fast.system.model import OneDof, Tunable

# a re-computed grid point must reproduce the table's amp to this (relative) to be its branch
SAME_BRANCH_RTOL = 1e-6
# table points around a TI grid maximum that tfd.peak sweeps (the maximum among them, interior)
TI_WINDOW = 5
CURVE_KEYS = ("method", "sweep", "case") + PARAM_COLUMNS[:-1]
# where the continuation stops early, the rest of the curve in steps of 1/FINE_STEPS of the range
FINE_STEPS = 400


@dataclass(frozen=True)
class PeakRow:
    """A local maximum of amp(omega) on one response curve.

    omega, amp: the located peak; grid_omega, grid_amp: the largest grid point next to it
    (what a reader of the table sees); status: "ok", "edge" (the largest value is at the end
    of the omega range: no peak inside it) or "not_converged" (a refinement point failed:
    the value is the best converged one); evaluations: steady states tfd.peak solved.
    """

    omega: float
    amp: float
    grid_omega: float
    grid_amp: float
    status: str = "ok"
    evaluations: int = 0


def _grid_maxima(amps):
    """Indices of the interior local maxima of a sampled curve (plateaus: their first point)."""
    a = np.asarray(amps, dtype=float)
    return [i for i in range(1, len(a) - 1) if a[i] > a[i - 1] and a[i] >= a[i + 1]]


def _edge_or_none(omegas, amps, found):
    """An "edge" peak when the curve's largest grid value is at an end of the range."""
    j = int(np.argmax(amps))
    if j in (0, len(amps) - 1) and not any(p.amp >= amps[j] for p in found):
        return [PeakRow(omega=omegas[j], amp=amps[j], grid_omega=omegas[j], grid_amp=amps[j], status="edge")]
    return []


def _from_result(result, omegas, amps):
    """tfd.peak's peaks as rows, each beside the largest table point next to it."""
    out = []
    for p in result.peaks:
        g = int(np.argmin(np.abs(omegas - p.omega)))
        window = slice(max(g - 1, 0), g + 2)
        k = window.start + int(np.argmax(amps[window]))
        out.append(
            PeakRow(
                omega=p.omega,
                amp=p.amp,
                grid_omega=omegas[k],
                grid_amp=amps[k],
                status=p.status,
                evaluations=result.steady_states,
            )
        )
    return out


def _peak_or_none(model, band, method, **kw):
    try:
        return peak(model, band, method, **kw)
    except PeakError:  # no interior maximum of the re-computed curve: the edge row says so
        return None


def locate_ti(model, omegas, amps, direction="up", **solver):
    """Located peaks of a time-integration curve sampled at ``omegas`` (sorted, evenly spaced)
    with values ``amps`` (the table's, swept in ``direction``); solver: steady_state settings.
    One peak per interior local maximum of the grid: tfd.peak's peak nearest to it."""
    omegas, amps = np.asarray(omegas, float), np.asarray(amps, float)
    n, out, full = len(omegas), [], None
    for i in _grid_maxima(amps):
        j0 = min(max(i - TI_WINDOW // 2, 0), max(n - TI_WINDOW, 0))
        window = slice(j0, min(j0 + TI_WINDOW, n))
        w = omegas[window]
        again = [r.amp for r in sweep(model, list(w), direction=direction, **solver)]
        if len(w) == TI_WINDOW and all(
            abs(x - a) <= SAME_BRANCH_RTOL * abs(a) for x, a in zip(again, amps[window])
        ):
            r = _peak_or_none(model, (w[0], w[-1]), "ti", direction=direction, coarse=TI_WINDOW, **solver)
        else:  # from rest it landed elsewhere: the table's own sweep of the whole grid
            if full is None:
                full = (
                    _peak_or_none(
                        model,
                        (omegas[0], omegas[-1]),
                        "ti",
                        direction=direction,
                        coarse=max(n, TI_WINDOW),
                        **solver,
                    )
                    or False
                )
            r = full or None
        found = _from_result(r, omegas, amps) if r is not None else []
        if found:
            out.append(min(found, key=lambda p: abs(p.omega - omegas[i])))
    return out + _edge_or_none(omegas, amps, out)


def locate_hbm(model, omegas, amps, harmonics=1, tol=DEFAULT_HBM["tol"]):
    """Located peaks of a harmonic-balance curve (grid ``omegas``, ``amps`` from the table):
    tfd.peak along the continuation branch over the grid's range."""
    omegas, amps = np.asarray(omegas, float), np.asarray(amps, float)
    r = _peak_or_none(model, (omegas[0], omegas[-1]), "hbm", harmonics=harmonics, tol=tol, trace="branch")
    out = _from_result(r, omegas, amps) if r is not None else []
    return out + _edge_or_none(omegas, amps, out)


@dataclass(frozen=True)
class Curve:
    """A harmonic-balance response curve: points in arc-length order, the indices of folds,
    and how many leading points came from the continuation (hbm_branch); the rest, where it
    stopped at a non-smooth point of the curve, from natural continuation on a fine step."""

    points: list
    turning_points: list
    n_branch: int


def hbm_curve(model, omega_start, omega_stop, harmonics=1, tol=DEFAULT_HBM["tol"]):
    """The response curve from omega_start to omega_stop: hbm_branch through its folds; where
    the continuation stops early (a kink, e.g. a stuck joint starting to slip), the rest by
    hbm_sweep from its last point on steps of 1/FINE_STEPS of the range."""
    try:
        br = hbm_branch(model, omega_start, omega_stop, harmonics=harmonics, tol=tol)
        pts, turning = list(br.points), list(br.turning_points)
    except RuntimeError:  # no solution at omega_start: the sweep alone
        pts, turning = [], []
    n_branch = len(pts)
    last = pts[-1].omega if pts else omega_start
    if last < omega_stop:
        n = max(2, math.ceil((omega_stop - last) / (omega_stop - omega_start) * FINE_STEPS))
        fill = np.linspace(last, omega_stop, n + 1)[1 if pts else 0 :]
        seed = pts[-1] if pts else None
        pts += [r for r in hbm_sweep(model, fill, harmonics=harmonics, init=seed, tol=tol) if r.converged]
    return Curve(points=pts, turning_points=turning, n_branch=n_branch)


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
    hbm_tol = meta.get("hbm", {}).get("tol", DEFAULT_HBM["tol"])
    peak_rows, branch_rows = [], []
    for g in _curves(df):
        first = g.iloc[0]
        keys = {k: first[k] for k in ("study", "model") + CURVE_KEYS if k in g}
        model = _model(first)
        w, a = g.omega.to_numpy(), g.amp.to_numpy()
        if first["method"] == "hbm":
            found = locate_hbm(model, w, a, int(first["harmonics"]), hbm_tol)
            branch = hbm_curve(model, w[0], w[-1], int(first["harmonics"]), tol=hbm_tol)
            for i, p in enumerate(branch.points):
                branch_rows.append(
                    {
                        **keys,
                        "omega": p.omega,
                        "amp": p.amp,
                        "offset": p.offset,
                        "amp_tuner": p.amp_tuner if model.ndof == 2 else None,
                        "always_stuck": p.always_stuck,
                        "turning": i in branch.turning_points,
                        "point": i,
                        "how": "branch" if i < branch.n_branch else "sweep",
                    }
                )
        else:
            found = locate_ti(model, w, a, first["sweep"], **solver)
        for p in found:
            peak_rows.append(
                {
                    **keys,
                    "omega": p.omega,
                    "amp": p.amp,
                    "grid_omega": p.grid_omega,
                    "grid_amp": p.grid_amp,
                    "status": p.status,
                    "evaluations": p.evaluations,
                }
            )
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
