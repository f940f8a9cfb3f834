"""Design optimisation (DESIGN section 8): the damper parameters that minimise the resonance peak.

``optimize(model, {"mu_n0": (lo, hi), ...}, omega=(lo, hi))`` minimises the highest located peak
(tfd.peak) of the response DOF in the band over bounded design parameters, with scipy.optimize:
one parameter by a coarse grid and then Brent's bounded method between the best grid point's
neighbours; several by differential evolution whose first population is the best points of a
coarse grid, then a bounded Nelder-Mead polish. Every evaluation is recorded.

Design parameters of the paper's models: any parameter (mu_n0, mu_gamma, kd, kd1, md, c, ...)
and the derived ``kd_split`` (kd1's share of kd1 + kd, the total held), ``kd_total`` (kd1 + kd,
the share held) and ``omega_d`` (the tuning frequency: md = (kd1 + kd) / omega_d^2). With
``tune="omega_b"`` (or a frequency) md follows the tuning rule whenever the springs change.
Of a Structure: ``<contact>.<kd|mu_n0|mu_gamma>``, ``all.<field>`` or the bare field (every
contact; a named contact wins, system.structure.contact_changes), through
Structure.with_contacts, and ``force_scale`` (a factor > 0 on its force, Structure.with_force).
Or any callable ``make(**params) -> model``.

Robust design: ``robust=Robust(spread={"mu": ("uniform", 0.2)}, statistic="worst")`` scatters
named parameters by a relative spread (``mu``, the friction coefficient, scales mu_n0 and
mu_gamma together) over seeded quasi-random samples (scrambled Sobol or Halton) or Gauss
quadrature, always with the nominal point among them, and minimises the statistic of the peak
over the samples: "worst", "mean" or "mean+<k>std".
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from tfd_fast.design.peak import PeakError, PeakSolverError, peak
from tfd_fast.errors import (
    DesignError,  # noqa: F401 (re-export)
    is_integer,
    is_real,
)
from tfd_fast.errors import suggest as _suggest
from tfd_fast.system.model import OneDof, ParameterError, ParameterTypeError, Tunable
from tfd_fast.system.structure import CONTACT_FIELDS, Structure, contact_changes

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable

    import pandas as pd

PAPER_PARAMS = ("m", "c", "k", "f0", "kd", "mu_n0", "mu_gamma", "md", "kd1")
DERIVED = ("kd_split", "kd_total", "omega_d")
FORCE_SCALE = "force_scale"  # a Structure's design parameter: a factor on its force vector
SAMPLERS = ("sobol", "halton", "gauss", "corners")
SEARCHES = ("evolution", "polish")
DISTRIBUTIONS = ("uniform", "normal")
# the cost the optimiser sees for a design whose peak could not be located (recorded as NaN):
# far above any amplitude, finite so that Brent's and Nelder-Mead's arithmetic stays defined
FAILED_COST = 1e12
# coarse grid points per parameter that seed the optimisers
GRID_POINTS = {1: 7, 2: 5, 3: 4}
# Brent's bracket in a design parameter, relative to its bounds' width: at a smooth minimum an
# error h in the parameter costs about h^2 in the peak (at a kink of the curve, about h)
PARAM_XTOL = 1e-3
# differential evolution: generations, population per parameter, and the seed of its mutation
DE_MAXITER = 10
DE_POPSIZE = 5
# Nelder-Mead polish: relative tolerances and evaluations
POLISH_TOL = 1e-6
POLISH_MAXFEV = 60


# ------------------------------------------------------------------------------ the models


@dataclass(frozen=True)
class _Maker:
    """Makes the model of a design point (picklable: it goes to the workers)."""

    base: object
    tune: object = None

    def names(self):
        if callable(self.base) and not isinstance(self.base, (OneDof, Tunable, Structure)):
            return None  # a user function: its keywords are its business
        if isinstance(self.base, Structure):
            names = set(CONTACT_FIELDS) | {FORCE_SCALE}
            for c, fields in self.base.contact_fields.items():
                names |= set(fields) | {f"{c}.{p}" for p in fields}
            return names
        if isinstance(self.base, Tunable):
            return set(PAPER_PARAMS) | set(DERIVED)
        return set(PAPER_PARAMS[:7])

    def __call__(self, values):
        if isinstance(self.base, Structure):
            return _structure_with(self.base, values)
        if isinstance(self.base, (OneDof, Tunable)):
            return _paper_with(self.base, values, self.tune)
        return self.base(**values)


def _paper_with(base, values, tune):
    """A paper model with the design values (derived parameters resolved, see the module)."""
    p = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
    if isinstance(base, Tunable):
        total, share = p["kd1"] + p["kd"], p["kd1"] / (p["kd1"] + p["kd"])
        if "kd_total" in values or "kd_split" in values:
            total = values.get("kd_total", total)
            share = values.get("kd_split", share)
            p["kd1"], p["kd"] = share * total, (1.0 - share) * total
    p.update({k: v for k, v in values.items() if k in PAPER_PARAMS})
    if isinstance(base, Tunable):
        target = values.get("omega_d")
        if target is None and tune is not None and "md" not in values:
            target = math.sqrt(p["k"] / p["m"]) if tune == "omega_b" else float(tune)
        if target is not None:
            p["md"] = (p["kd1"] + p["kd"]) / target**2
    return type(base)(**p)


def _structure_with(base, values):
    s = base.with_contacts(values)
    return _scaled_force(s, values[FORCE_SCALE]) if FORCE_SCALE in values else s


def _scaled_force(structure, scale):
    """The structure with its force multiplied by ``scale`` (> 0: no force, no peak)."""
    if not is_real(scale) or not scale > 0:
        raise ParameterError(FORCE_SCALE, f"force_scale must be > 0, got {scale!r}")
    return structure.with_force(float(scale))


def _scatter(model, factors):
    """The model with parameters multiplied by factors ({name: factor}); ``mu`` scales the
    friction coefficient: mu_n0 and mu_gamma together (of every contact of a Structure)."""
    if not factors:
        return model
    factors = dict(factors)
    if "mu" in factors:
        f = factors.pop("mu")
        factors["mu_n0"] = factors.get("mu_n0", 1.0) * f
        factors["mu_gamma"] = factors.get("mu_gamma", 1.0) * f
    if isinstance(model, Structure):
        changed = contact_changes(model.contact_names, factors, model.contact_fields)
        s = model
        for j, (name, fields) in enumerate(changed.items()):
            if fields:
                s = s.with_contact(
                    j, **{f: getattr(model.contacts[j], f) * factors[key] for f, key in fields.items()}
                )
        return _scaled_force(s, factors[FORCE_SCALE]) if FORCE_SCALE in factors else s
    return dataclasses.replace(model, **{k: getattr(model, k) * f for k, f in factors.items()})


def _model_params(model):
    """The parameters of an evaluated model, as columns."""
    if isinstance(model, Structure):
        return {f"{c.name}.{p}": getattr(c, p) for c in model.contacts for p in c.FIELDS}
    return {f.name: getattr(model, f.name) for f in dataclasses.fields(model)}


# ------------------------------------------------------------------------------ robust design


@dataclass(frozen=True)
class Robust:
    """How the uncertain parameters scatter and what is minimised.

    spread: {name: (distribution, relative spread)}: "uniform" (value x (1 + spread u), u in
    [-1, 1]) or "normal" (x (1 + spread z), z standard normal); names as design parameters, or
    "mu" for the friction coefficient (mu_n0 and mu_gamma together). statistic: "worst", "mean"
    or "mean+<k>std" (e.g. "mean+2std") of the peak over the samples. samples: quasi-random
    points (sobol, halton; rounded up to a power of two for sobol) or Gauss points per parameter
    (gauss: Gauss-Legendre for uniform, Gauss-Hermite for normal); corners: the 2^d corners of
    a uniform spread (samples ignored): the exact worst case wherever the peak is quasi-convex
    in the scattered parameters, as it is in the normal load (a V-shaped performance curve);
    seed: the scrambling seed.
    The nominal point (no scatter) is always sample 0; the statistics include it.
    """

    spread: dict
    statistic: str = "worst"
    samples: int = 8
    sampler: str = "sobol"
    seed: int = 0

    def __post_init__(self):
        if not isinstance(self.spread, dict) or not self.spread:
            raise DesignError("robust.spread", "expected {name: (distribution, spread)}")
        spread = {}
        for name, spec in self.spread.items():
            dist, s = spec if isinstance(spec, (tuple, list)) else ("uniform", spec)
            if dist not in DISTRIBUTIONS:
                raise DesignError(
                    f"robust.spread.{name}",
                    f"unknown distribution {dist!r}, "
                    "expected uniform or normal" + _suggest(dist, DISTRIBUTIONS),
                )
            if not is_real(s) or not 0 < s < 1:
                raise DesignError(f"robust.spread.{name}", f"a relative spread in (0, 1), got {s!r}")
            spread[name] = (dist, float(s))
        object.__setattr__(self, "spread", spread)
        _statistic(self.statistic)
        if self.sampler not in SAMPLERS:
            raise DesignError(
                "robust.sampler",
                f"unknown sampler {self.sampler!r}, expected "
                + ", ".join(SAMPLERS)
                + _suggest(self.sampler, SAMPLERS),
            )
        for key in ("samples", "seed"):
            v = getattr(self, key)
            if not is_integer(v) or v < (key == "samples"):
                raise DesignError(
                    f"robust.{key}", f"expected an integer >= {int(key == 'samples')}, got {v!r}"
                )

    def factors(self):
        """[(weight, {name: factor})], the nominal point first (weight: quadrature weight; equal
        for quasi-random samples)."""
        names = list(self.spread)
        d = len(names)
        if self.sampler == "corners":
            if any(self.spread[n][0] != "uniform" for n in names):
                raise DesignError("robust.sampler", "corners needs uniform spreads")
            pts = [(1.0 / 2**d, list(z)) for z in itertools.product((-1.0, 1.0), repeat=d)]
        elif self.sampler == "gauss":
            nodes = []
            for name in names:
                dist, _ = self.spread[name]
                if dist == "uniform":
                    x, w = np.polynomial.legendre.leggauss(self.samples)
                    nodes.append((x, w / 2))
                else:
                    x, w = np.polynomial.hermite_e.hermegauss(self.samples)
                    nodes.append((x, w / math.sqrt(2 * math.pi)))
            pts = [
                (
                    float(np.prod([nodes[i][1][j] for i, j in enumerate(idx)])),
                    [nodes[i][0][j] for i, j in enumerate(idx)],
                )
                for idx in itertools.product(range(self.samples), repeat=d)
            ]
        else:
            from scipy.stats import norm, qmc

            if self.sampler == "sobol":
                m = max(0, math.ceil(math.log2(self.samples)))
                u = qmc.Sobol(d, scramble=True, seed=self.seed).random_base2(m)
            else:
                u = qmc.Halton(d, scramble=True, seed=self.seed).random(self.samples)
            z = [
                2 * u[:, i] - 1 if self.spread[n][0] == "uniform" else norm.ppf(u[:, i])
                for i, n in enumerate(names)
            ]
            pts = [(1.0 / len(u), [z[i][j] for i in range(d)]) for j in range(len(u))]
        out = [(0.0, {n: 1.0 for n in names})]
        for w, z in pts:
            out.append((w, {n: 1.0 + self.spread[n][1] * float(zi) for n, zi in zip(names, z)}))
        return out


def _statistic(name):
    """(kind, k) of a statistic name: worst, mean, mean+<k>std."""
    if name in ("worst", "mean"):
        return name, 0.0
    m = re.fullmatch(r"mean\+(\d+(?:\.\d*)?)std", str(name))
    if not m:
        raise DesignError(
            "robust.statistic",
            f"unknown statistic {name!r}, expected worst, mean or mean+<k>std (e.g. mean+2std)",
        )
    return "mean_std", float(m.group(1))


def robust_statistic(amps, weights, statistic):
    """The statistic of the peaks ``amps`` (nominal first) with quadrature ``weights`` (the
    nominal's weight 0; quasi-random samples equal weights). NaN if any peak is missing."""
    a = np.asarray(amps, dtype=float)
    if not np.all(np.isfinite(a)):
        return math.nan
    kind, k = _statistic(statistic)
    if kind == "worst":
        return float(np.max(a))
    w = np.asarray(weights, dtype=float)
    if w.sum() <= 0:
        return float(a[0])
    w = w / w.sum()
    mean = float(w @ a)
    if kind == "mean":
        return mean
    return mean + k * math.sqrt(max(float(w @ (a - mean) ** 2), 0.0))


def _seed_kw(fn, seed):
    """scipy >= 1.15 names the seed ``rng``; older versions ``seed``."""
    import inspect

    return {"rng" if "rng" in inspect.signature(fn).parameters else "seed": seed}


# ------------------------------------------------------------------------------ evaluations


def evaluate(maker, values, factors, band, method, harmonics, solver):
    """One located peak of one design point under one scatter sample: a row (a dict)."""
    t0 = time.perf_counter()
    row = {
        "status": "ok",
        "message": "",
        "peak_amp": math.nan,
        "peak_omega": math.nan,
        "n_peaks": 0,
        "peak_amps": [],
        "peak_omegas": [],
        "steady_states": 0,
    }
    try:
        model = _scatter(maker(dict(values)), factors)
        row.update({f"model.{k}": v for k, v in _model_params(model).items()})
        r = peak(model, band, method, harmonics=harmonics, **solver)
    except (ParameterError, ParameterTypeError) as e:
        row.update(status="invalid", message=f"{e.name}: {e}")
    except PeakSolverError as e:  # the solver failed: not a verdict on the band
        row.update(status="failed", message=str(e))
    except PeakError as e:
        row.update(status="no_peak", message=str(e))
    except RuntimeError as e:  # the continuation could not start
        row.update(status="failed", message=str(e))
    else:
        row.update(
            peak_amp=r.amp,
            peak_omega=r.omega,
            n_peaks=len(r.peaks),
            peak_amps=[p.amp for p in r.peaks],
            peak_omegas=[p.omega for p in r.peaks],
            steady_states=r.steady_states,
            status=r.status,
            message="; ".join(p.message for p in r.peaks if not p.converged),
        )
    row["seconds"] = time.perf_counter() - t0
    return row


def _key(values, factors):
    """What decides an evaluation: the design values and the scatter factors (the nominal
    sample, every factor 1, is the model itself: the same key as no scatter)."""
    f = () if all(x == 1.0 for x in factors.values()) else tuple(sorted(factors.items()))
    return tuple(sorted(values.items())), f


class _Evaluator:
    """Evaluates batches of design points (each over the robust samples), in parallel on the
    runner's joblib backends, and records every evaluation."""

    def __init__(self, maker, names, band, method, harmonics, solver, robust, jobs, backend, known=None):
        self.maker, self.names, self.band = maker, names, band
        # evaluations already made, {key: row} (see _key): a design point met again (or the
        # nominal sample of a point the nominal optimisation evaluated) is not solved again
        self.known = dict(known or {})
        # HBM: trace the branch only where the coarse sweeps see a fold (tfd.peak's "auto")
        solver = {"trace": "auto", **solver} if method == "hbm" else dict(solver)
        self.method, self.harmonics, self.solver = method, harmonics, solver
        self.robust = robust
        self.samples = robust.factors() if robust else [(1.0, {})]
        self.statistic = robust.statistic if robust else "worst"
        self.jobs, self.backend = jobs, backend
        self.rows, self.designs = [], 0

    def _map(self, tasks):
        args = (self.band, self.method, self.harmonics, self.solver)
        if self.jobs == 1 or len(tasks) == 1:
            return [evaluate(self.maker, v, f, *args) for v, f in tasks]
        import joblib

        with joblib.parallel_config(backend=self.backend):
            return joblib.Parallel(n_jobs=self.jobs)(
                joblib.delayed(evaluate)(self.maker, v, f, *args) for v, f in tasks
            )

    def costs(self, designs, stage):
        """The cost (the statistic of the peak over the samples) of each design: a list."""
        designs = [dict(zip(self.names, map(float, x))) for x in designs]
        tasks = [(v, f) for v in designs for _, f in self.samples]
        todo = {}
        for v, f in tasks:
            if _key(v, f) not in self.known:
                todo.setdefault(_key(v, f), (v, f))
        for k, row in zip(todo, self._map(list(todo.values()))):
            self.known[k] = {**row, "reused": False}
        seen, rows = set(todo), []
        for v, f in tasks:  # a row solved before this batch: recorded at no cost
            k = _key(v, f)
            row = self.known[k]
            rows.append(row if k in seen else {**row, "reused": True, "steady_states": 0, "seconds": 0.0})
            seen.discard(k)
        out, S = [], len(self.samples)
        for i, v in enumerate(designs):
            mine = rows[i * S : (i + 1) * S]
            amps = [r["peak_amp"] if r["status"] == "ok" else math.nan for r in mine]
            cost = robust_statistic(amps, [w for w, _ in self.samples], self.statistic)
            for j, r in enumerate(mine):
                self.rows.append(
                    {
                        "evaluation": len(self.rows),
                        "design": self.designs,
                        "stage": stage,
                        "sample": j,
                        "weight": self.samples[j][0],
                        **v,
                        **{f"scatter.{k}": f for k, f in self.samples[j][1].items()},
                        **r,
                        "cost": cost,
                    }
                )
            self.designs += 1
            out.append(cost)
        return out

    def cost(self, x, stage):
        c = self.costs([np.atleast_1d(x)], stage)[0]
        return c if math.isfinite(c) else FAILED_COST

    def frame(self):
        import pandas as pd

        return pd.DataFrame(self.rows)


# ------------------------------------------------------------------------------ the optimiser


@dataclass(frozen=True)
class Optimum:
    """The result of optimize.

    params: the best design ({name: value}); peak_amp, peak_omega: its highest located peak at
    nominal conditions; cost: what was minimised (the statistic under scatter for a robust
    design, else peak_amp); evaluations: every evaluation (one row per design point and robust
    sample: stage, the design values, scatter factors, the evaluated model's parameters
    ``model.<name>``, peak_amp, peak_omega, all peaks, steady_states, status, cost);
    steady_states: steady states solved in all. For a robust design also nominal (the nominal
    optimum, an Optimum) and comparison (a DataFrame: both optima at nominal conditions and
    under scatter).
    """

    params: dict
    peak_amp: float
    peak_omega: float
    cost: float
    statistic: str
    evaluations: object = field(repr=False)
    bounds: dict = field(repr=False, default_factory=dict)
    method: str = "hbm"
    harmonics: int = 1
    band: tuple = ()
    robust: Robust | None = None
    nominal: "Optimum | None" = field(repr=False, default=None)
    comparison: object = field(repr=False, default=None)
    seconds: float = 0.0

    @property
    def steady_states(self) -> int:
        return int(self.evaluations["steady_states"].sum())

    @property
    def n_evaluations(self) -> int:
        return len(self.evaluations)

    @property
    def status(self) -> str:
        """The status of the evaluation at the optimum (nominal sample): "ok" where its peaks
        were located."""
        ev = self.evaluations
        best = ev[(ev["sample"] == 0) & (ev["cost"] == self.cost)]
        return str(best["status"].iloc[0]) if len(best) else "ok"

    @property
    def message(self) -> str:
        return (
            f"optimum of {self.n_evaluations} evaluations ({self.steady_states} steady states)"
            if self.status == "ok"
            else "the peaks at the optimum were not all located"
        )

    def to_frame(self):
        """Every evaluation as a DataFrame (``evaluations``)."""
        return self.evaluations


def _check_bounds(maker, params):
    """Validated {name: (lo, hi)}: known names, numbers, lo < hi, a physical model at every
    corner of the box. Raises DesignError naming the parameter."""
    if not isinstance(params, dict) or not params:
        raise DesignError("params", "expected a mapping {name: (lo, hi)} with at least one entry")
    known = maker.names()
    bounds = {}
    for name, b in params.items():
        if known is not None and name not in known:
            raise DesignError(name, "unknown design parameter" + _suggest(name, known))
        try:
            lo, hi = b
        except (TypeError, ValueError):
            raise DesignError(name, f"bounds must be a pair (lo, hi), got {b!r}") from None
        for v in (lo, hi):
            if not is_real(v) or not math.isfinite(v):
                raise DesignError(name, f"bounds must be finite numbers, got {b!r}")
        if not lo < hi:
            raise DesignError(name, f"bounds reversed or empty: lo {lo!r} must be < hi {hi!r}")
        if name == "kd_split" and not 0 < lo < hi < 1:
            raise DesignError(name, f"kd1's share of kd1 + kd must lie in (0, 1), got {b!r}")
        if name in ("kd_total", "omega_d") and lo <= 0:
            raise DesignError(name, f"must be > 0, got the bound {lo!r}")
        bounds[name] = (float(lo), float(hi))
    if known is not None and {"kd_split", "kd_total"} & set(bounds) and {"kd", "kd1"} & set(bounds):
        raise DesignError("kd_split", "give the springs as kd and kd1 or as kd_split/kd_total")
    if known is not None and "omega_d" in bounds and "md" in bounds:
        raise DesignError("omega_d", "give the tuner as md or as omega_d, not both")
    for corner in itertools.product(*bounds.values()):
        values = dict(zip(bounds, corner))
        try:
            maker(values)
        except (ParameterError, ParameterTypeError) as e:
            bad = e.name if e.name in bounds else next(iter(bounds))
            raise DesignError(bad, f"the bounds leave the physical range at {values}: {e}") from None
    return bounds


def _grid(bounds, points=None):
    d = len(bounds)
    n = points or GRID_POINTS.get(d, 3)
    axes = [np.linspace(lo, hi, n) for lo, hi in bounds.values()]
    return [np.array(x) for x in itertools.product(*axes)]


def optimize(
    model: OneDof | Tunable | Structure | Callable[..., OneDof | Tunable | Structure],
    params: dict[str, tuple[float, float]],
    omega: tuple[float, float],
    method: str = "hbm",
    *,
    harmonics: int = 1,
    robust: Robust | dict | None = None,
    tune: str | float | None = None,
    grid: int | None = None,
    search: str = "evolution",
    jobs: int = 1,
    backend: str = "loky",
    seed: int = 0,
    compare: bool = True,
    **solver: object,
) -> Optimum:
    """The design parameters that minimise the highest resonance peak in a band.

    The design parameters in the box ``params`` = {name: (lo, hi)} that minimise the highest
    resonance peak of the response DOF in the band ``omega`` = (lo, hi) (see the module).

    Parameters
    ----------
    model : OneDof, Tunable, Structure or callable
        A OneDof, Tunable or Structure (the design values replace its parameters) or a callable
        ``make(**params)`` returning one.
    params : dict of str to (float, float)
        The design box {name: (lo, hi)}, lo < hi, each bound in the parameter's own units (e.g.
        force units for mu_n0, rad per unit time for omega_d); the names as in the module.
    omega : tuple of float
        ``(lo, hi)``: the band of forcing frequencies in which the peak is located, rad per unit
        time.
    method : {"hbm", "ti"}
        As tfd.peak.
    harmonics : int
        As tfd.peak.
    robust : Robust, dict or None
        A Robust (or a dict of its fields) to minimise a statistic of the peak under scatter;
        None: the peak at nominal conditions.
    tune : "omega_b", float or None
        "omega_b" or a frequency (rad per unit time): md follows the tuning rule (paper Eq. 4)
        as the springs change (the tunable model only).
    grid : int, optional
        Coarse points per parameter (default 7, 5, 4, 3 for 1, 2, 3, more parameters).
    search : {"evolution", "polish"}
        Several parameters: "evolution" (differential evolution seeded by the grid, then a
        polish) or "polish" (the polish from the best grid point only: fewer evaluations, for
        landscapes with one basin).
    jobs : int
        Parallel evaluation: the number of parallel jobs.
    backend : {"loky", "dask"}
        Parallel evaluation: the joblib backend, as tfd run.
    seed : int
        The seed of differential evolution.
    compare : bool
        With ``robust``: the nominal optimum is found too and both are compared
        (``comparison``).
    **solver
        Solver keywords, as tfd.peak.

    Returns
    -------
    Optimum
        The best design (``params``), its highest located peak at nominal conditions
        (``peak_amp``, length units; ``peak_omega``, rad per unit time), the ``cost`` minimised
        and every evaluation (``evaluations``, a DataFrame).

    Raises
    ------
    DesignError
        Bad parameters or bounds.
    PeakError
        No peak in the band anywhere on the coarse grid.
    """
    t0 = time.perf_counter()
    from tfd_fast.design.peak import _check_band

    band = _check_band(omega)
    if isinstance(robust, dict):
        robust = Robust(**robust)
    if robust is not None and not isinstance(robust, Robust):
        raise DesignError("robust", f"expected a Robust, a dict of its fields or None, got {robust!r}")
    if isinstance(model, Structure) and tune is not None:
        raise DesignError("tune", "tuning applies to the tunable model only")
    maker = _Maker(model, tune)
    bounds = _check_bounds(maker, params)
    if robust is not None:
        _check_scatter(maker, bounds, robust)
    if search not in SEARCHES:
        raise DesignError("search", f"expected evolution or polish, got {search!r}")

    def run(robust, known=None):
        ev = _Evaluator(
            maker, list(bounds), band, method, harmonics, solver, robust, int(jobs or 1), backend, known
        )
        return ev, _search(ev, bounds, grid, seed, search)

    if robust is None or not compare:
        ev, best = run(robust)
        return _optimum(ev, bounds, best, t0)
    # the nominal optimum first: its evaluations are the robust search's nominal samples
    nom_ev, nom_best = run(None)
    nominal = _optimum(nom_ev, bounds, nom_best, t0)
    ev, best = run(robust, nom_ev.known)
    ev.costs([np.array([nominal.params[k] for k in bounds])], "compare")
    result = dataclasses.replace(_optimum(ev, bounds, best, t0), nominal=nominal)
    return dataclasses.replace(result, comparison=_comparison(result, ev))


def _check_scatter(maker, bounds, robust):
    """Every corner of the box under the extreme scatter factors must be a physical model."""
    samples = robust.factors()
    lo = {n: min(f[n] for _, f in samples) for n in robust.spread}
    hi = {n: max(f[n] for _, f in samples) for n in robust.spread}
    for name in robust.spread:
        if name != "mu" and maker.names() is not None and name not in maker.names():
            raise DesignError(
                f"robust.spread.{name}", "unknown parameter" + _suggest(name, sorted(maker.names()) + ["mu"])
            )
    for corner in itertools.product(*bounds.values()):
        for ext in itertools.product(*[(lo[n], hi[n]) for n in robust.spread]):
            factors = dict(zip(robust.spread, ext))
            try:
                _scatter(maker(dict(zip(bounds, corner))), factors)
            except (ParameterError, ParameterTypeError) as e:
                raise DesignError(
                    f"robust.spread.{next(iter(robust.spread))}",
                    f"the scatter leaves the physical range: {e}",
                ) from None


def _search(ev, bounds, grid, seed, search):
    """Coarse grid, then Brent (one parameter) or differential evolution and a polish."""
    from scipy.optimize import differential_evolution, minimize_scalar

    pts = _grid(bounds, grid)
    ev.costs(pts[:1], "grid")  # compiles (or loads) the kernels here, before any worker
    costs = ev.costs(pts[1:], "grid") if len(pts) > 1 else []
    costs = [ev.rows[0]["cost"]] + costs
    if not any(math.isfinite(c) for c in costs):
        first = next(r for r in ev.rows if r["status"] != "ok")
        raise PeakError(f"no design of the coarse grid has a located peak: {first['message']}")
    order = np.argsort([c if math.isfinite(c) else math.inf for c in costs])
    lims = list(bounds.values())
    if len(bounds) == 1:
        axis = np.array([p[0] for p in pts])
        i = int(order[0])
        lo, hi = axis[max(i - 1, 0)], axis[min(i + 1, len(axis) - 1)]
        width = lims[0][1] - lims[0][0]
        res = minimize_scalar(
            lambda x: ev.cost(x, "brent"),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": PARAM_XTOL * width},
        )
        return np.array([res.x])
    span = np.array([hi - lo for lo, hi in lims])
    if search == "polish":
        return _polish(ev, pts[int(order[0])], lims, span, math.inf)[0]
    pop = max(DE_POPSIZE * len(bounds), 5)
    init = np.array([pts[i] for i in order[:pop]])
    if len(init) < 5:
        init = np.vstack([init, _grid(bounds, 2)])[: max(len(init), 5)]

    def population(x):  # x: (n_params, S) -> (S,)
        c = ev.costs(list(np.asarray(x).T), "evolution")
        return np.array([v if math.isfinite(v) else FAILED_COST for v in c])

    de = differential_evolution(
        lambda x: population(x),
        lims,
        init=init,
        maxiter=DE_MAXITER,
        polish=False,
        vectorized=True,
        updating="deferred",
        tol=1e-3,
        **_seed_kw(differential_evolution, seed),
    )
    return _polish(ev, de.x, lims, span, de.fun)[0]


def _polish(ev, x0, lims, span, f0):
    """Bounded Nelder-Mead from x0 in units of the bounds' widths; (x, cost) of the better of
    the polish and x0 (whose cost is f0)."""
    from scipy.optimize import minimize

    pol = minimize(
        lambda u: ev.cost(u * span, "polish"),
        np.asarray(x0) / span,
        method="Nelder-Mead",
        bounds=[(lo / s, hi / s) for (lo, hi), s in zip(lims, span)],
        options={"xatol": POLISH_TOL, "fatol": POLISH_TOL, "maxfev": POLISH_MAXFEV},
    )
    return (pol.x * span, pol.fun) if pol.fun <= f0 else (np.asarray(x0), f0)


def _optimum(ev, bounds, x, t0):
    """The best recorded design (the lowest cost of all evaluations, not the optimiser's
    claim), its nominal peak, and the record."""
    df = ev.frame()
    nominal = df[df["sample"] == 0]
    ok = nominal[np.isfinite(nominal["cost"])]
    row = ok.loc[ok["cost"].idxmin()]
    params = {k: float(row[k]) for k in bounds}
    return Optimum(
        params=params,
        peak_amp=float(row["peak_amp"]),
        peak_omega=float(row["peak_omega"]),
        cost=float(row["cost"]),
        statistic=ev.statistic if ev.robust else "peak",
        evaluations=df,
        bounds=dict(bounds),
        method=ev.method,
        harmonics=ev.harmonics,
        band=ev.band,
        robust=ev.robust,
        seconds=time.perf_counter() - t0,
    )


def _comparison(result, ev):
    """Nominal and robust optimum side by side: peak at nominal conditions, statistic under
    scatter, and what each choice costs or saves."""
    import pandas as pd

    df = ev.frame()
    nom = result.nominal
    key = list(result.params)
    mask = np.logical_and.reduce([np.isclose(df[k], nom.params[k], rtol=0, atol=0) for k in key])
    nom_cost = float(df[mask & (df["stage"] == "compare")]["cost"].iloc[0])
    rows = [
        {
            "design": "nominal optimum",
            **nom.params,
            "peak_at_nominal": nom.peak_amp,
            "under_scatter": nom_cost,
        },
        {
            "design": "robust optimum",
            **result.params,
            "peak_at_nominal": result.peak_amp,
            "under_scatter": result.cost,
        },
    ]
    out = pd.DataFrame(rows).set_index("design")
    out.attrs["statistic"] = result.statistic
    out.attrs["cost_at_nominal"] = result.peak_amp - nom.peak_amp
    out.attrs["saving_under_scatter"] = nom_cost - result.cost
    return out


def design_chart(
    model: OneDof | Tunable | Structure | Callable[..., OneDof | Tunable | Structure],
    param: str,
    values: Iterable[float],
    omega: tuple[float, float],
    method: str = "hbm",
    *,
    harmonics: int = 1,
    tune: str | float | None = None,
    jobs: int = 1,
    backend: str = "loky",
    **solver: object,
) -> pd.DataFrame:
    """The damper performance curve: the located highest peak against one design parameter.

    The located highest peak in the band ``omega`` against the design parameter ``param`` at
    ``values`` (e.g. the normal load mu_n0), every other parameter as in ``model``.

    Parameters
    ----------
    model : OneDof, Tunable, Structure or callable
        As optimize: the design values replace its parameters.
    param : str
        The design parameter varied, a name as in optimize's ``params`` (e.g. "mu_n0").
    values : iterable of float
        The values of ``param`` (at least two; in its own units, e.g. force units for mu_n0),
        evaluated in increasing order.
    omega : tuple of float
        ``(lo, hi)``: the band of forcing frequencies, rad per unit time.
    method : {"hbm", "ti"}
        As tfd.peak.
    harmonics : int
        As tfd.peak.
    tune : "omega_b", float or None
        As optimize.
    jobs : int
        As optimize.
    backend : {"loky", "dask"}
        As optimize.
    **solver
        Solver keywords, as tfd.peak.

    Returns
    -------
    pandas.DataFrame
        One row per value (columns as optimize's evaluations); a value whose peak could not be
        located says so in status.
    """
    from tfd_fast.design.peak import _check_band

    band = _check_band(omega)
    values = sorted(float(v) for v in values)
    if len(values) < 2:
        raise DesignError(param, "a chart needs at least two values")
    maker = _Maker(model, tune)
    _check_bounds(maker, {param: (values[0], values[-1])})
    ev = _Evaluator(maker, [param], band, method, harmonics, solver, None, int(jobs or 1), backend)
    ev.costs([np.array([values[0]])], "chart")  # compiles here, before any worker
    ev.costs([np.array([v]) for v in values[1:]], "chart")
    return ev.frame()
