"""Design studies from YAML: ``tfd optimize study.yaml`` (DESIGN section 8).

A design study is a study (study.py) whose ``params`` are the base design and whose
``optimize:`` section says what to find::

    study: design_load
    model: one_dof                 # one_dof | tunable | structure
    method: hbm                    # hbm | ti (one method)
    params: {m: 1.0, c: 0.01, k: 0.9, f0: 1.0, kd: 0.1, mu_n0: 1.0, mu_gamma: [0.1, 0.6]}
    cases: [...]                   # optional, as in studies; lists and cases give one run each
    solver: {harmonics: 1}
    optimize:
      omega: [0.85, 1.15]          # the band whose highest peak is minimised
      vary: {mu_n0: [0.1, 5.0]}    # design parameters and bounds (optional with chart)
      tune: omega_b                # optional: md follows paper Eq. 4 as the springs change
      grid: 9                      # optional: coarse points per parameter
      search: evolution            # optional (several parameters): evolution | polish
      seed: 0                      # optional: differential evolution
      robust: {spread: {mu: [uniform, 0.2]}, statistic: worst, samples: 8, sampler: sobol, seed: 0}
      chart: {mu_n0: {start: 0.1, stop: 5.0, num: 50}}   # optional: the peak against a parameter

``model: structure`` takes the ``structure:`` (and ``contacts:``) sections of a structure study
(structure_study.py parses them); its params and cases are a structure study's without omega
(``<contact>.<kd|mu_n0|mu_gamma>``, ``all.<field>``, ``force_scale``, generator arguments); its
design and chart parameters are ``<contact>.<field>``, the bare field (every contact) and
``force_scale`` (a factor on the run's force).

Writes ``<out>/<study>.parquet`` (every evaluation, one row per design point and sample, with
the run's labels; the same ``tfd_fast`` provenance metadata as a study's table),
``<out>/<study>_chart.parquet`` (the chart's located peaks), ``<out>/<study>.md`` and
``<out>/<study>.json`` (the optimum of every run; nominal against robust), and figures in
``<out>/figures/``. Bad input stops before any work: StudyError (file, key, reason).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

from tfd_fast.design.optimize import DesignError, Robust, _check_bounds, _check_scatter, _Maker
from tfd_fast.errors import StudyError, is_integer
from tfd_fast.errors import suggest as _suggest
from tfd_fast.solvers.settings import HBMSettings, SettingError, TISettings, check_harmonics
from tfd_fast.studies.study import MODELS, PARAMS, _checked, _resolve
from tfd_fast.studies.values import (
    COMMON_TOP_KEYS,
    STRUCTURE,
    STRUCTURE_KEYS,
    axis,
    named_entries,
    number,
    parse_top,
    read_yaml,
    value_range,
)

TOP_KEYS = COMMON_TOP_KEYS + ("optimize",) + STRUCTURE_KEYS
OPTIMIZE_KEYS = ("omega", "vary", "tune", "grid", "search", "seed", "robust", "chart")
ROBUST_KEYS = ("spread", "statistic", "samples", "sampler", "seed")
SOLVER_KEYS = ("harmonics", "hbm_tol", "tol", "steps_per_period", "max_periods", "warmup", "trace")


@dataclass(frozen=True)
class Run:
    """One optimisation (and chart) of a design study: a label and the base parameters."""

    label: str
    params: dict


@dataclass(frozen=True)
class DesignStudy:
    path: str
    text: str
    name: str
    model: str
    method: str
    runs: tuple
    omega: tuple
    vary: dict
    tune: object
    grid: int | None
    search: str
    seed: int
    robust: Robust | None
    chart: tuple | None  # (parameter, values)
    harmonics: int
    solver: dict
    description: str | None
    source: object = None  # model structure: a structure_study.Source

    def model_for(self, params):
        if self.source is not None:
            return self.source.build(params)
        cls = MODELS[self.model]
        return cls(**{k: params[k] for k in PARAMS[self.model] if k != "omega"})


def load(path) -> DesignStudy:
    """Read and validate a design study file; StudyError (file, key, reason) on any problem."""
    doc, text = read_yaml(path)
    return parse(doc, text=text, path=Path(path))


def _pair(f, key, value):
    if not isinstance(value, list) or len(value) != 2:
        raise StudyError(f, key, f"expected [lo, hi], got {value!r}")
    lo, hi = (number(f, f"{key}[{i}]", v) for i, v in enumerate(value))
    return lo, hi


def parse(doc, *, text="", path="<design study>") -> DesignStudy:
    f = path
    name, model = parse_top(
        f, doc, TOP_KEYS, ("study", "model", "params", "optimize"), "design study", MODELS, (STRUCTURE,)
    )
    for key in ("structure", "contacts"):
        if key in doc and model != STRUCTURE:
            raise StudyError(f, key, "only for model: structure")
    method = doc.get("method", "hbm")
    if method not in ("hbm", "ti"):
        raise StudyError(f, "method", f"expected hbm or ti (one method), got {method!r}")
    source = None
    if model == STRUCTURE:
        source, runs = _structure_runs(f, doc)
    else:
        runs = _runs(f, doc, model)
    harmonics, solver = _solver(f, doc.get("solver") or {}, method)
    opt = doc["optimize"]
    if not isinstance(opt, dict):
        raise StudyError(f, "optimize", "expected a mapping with keys " + ", ".join(OPTIMIZE_KEYS))
    for key in opt:
        if key not in OPTIMIZE_KEYS:
            raise StudyError(f, f"optimize.{key}", "unknown key" + _suggest(key, OPTIMIZE_KEYS))
    if "omega" not in opt:
        raise StudyError(f, "optimize.omega", "missing: the band [lo, hi] of the peak")
    omega = _pair(f, "optimize.omega", opt["omega"])
    if not 0 < omega[0] < omega[1]:
        raise StudyError(f, "optimize.omega", f"the band must satisfy 0 < lo < hi, got {list(omega)}")
    if "vary" not in opt and "chart" not in opt:
        raise StudyError(f, "optimize", "nothing to do: give vary (an optimisation), chart, or both")
    vary = {}
    raw = opt.get("vary") or {}
    if not isinstance(raw, dict):
        raise StudyError(f, "optimize.vary", "expected {parameter: [lo, hi]}")
    for key, value in raw.items():
        vary[key] = _pair(f, f"optimize.vary.{key}", value)
    tune = opt.get("tune")
    if tune is not None and tune != "omega_b":
        tune = number(f, "optimize.tune", tune)
        if tune <= 0:
            raise StudyError(f, "optimize.tune", f"a tuning frequency must be > 0, got {tune!r}")
    if tune is not None and model != "tunable":
        raise StudyError(f, "optimize.tune", "only the tunable model has a tuner to tune")
    search = opt.get("search", "evolution")
    if search not in ("evolution", "polish"):
        raise StudyError(f, "optimize.search", f"expected evolution or polish, got {search!r}")
    grid, seed = (_integer(f, f"optimize.{k}", opt.get(k), low) for k, low in (("grid", 2), ("seed", 0)))
    robust = _robust(f, opt.get("robust"))
    chart = _chart(f, opt.get("chart"))
    desc = doc.get("description")
    study = DesignStudy(
        path=str(path),
        text=text,
        name=name,
        model=model,
        method=method,
        runs=runs,
        omega=omega,
        vary=vary,
        tune=tune,
        grid=grid,
        search=search,
        seed=seed or 0,
        robust=robust,
        chart=chart,
        harmonics=harmonics,
        solver=solver,
        description=desc if isinstance(desc, str) else None,
        source=source,
    )
    _check(study, f)
    return study


def _integer(f, key, value, low):
    if value is None:
        return None
    if not is_integer(value) or value < low:
        raise StudyError(f, key, f"expected an integer >= {low}, got {value!r}")
    return value


def _runs(f, doc, model):
    allowed = [p for p in PARAMS[model] if p != "omega"]
    params = doc["params"]
    if not isinstance(params, dict):
        raise StudyError(f, "params", "expected a mapping of parameter names to values")
    axes = {}
    for key, value in params.items():
        if key not in allowed:
            extra = (
                " (a design study has no omega axis: the band is optimize.omega)" if key == "omega" else ""
            )
            raise StudyError(f, f"params.{key}", "unknown parameter" + extra + _suggest(key, allowed))
        axes[key] = axis(f, f"params.{key}", value)
    cases = [(None, {})]
    if doc.get("cases") is not None:
        cases = []
        for _, where, case, name in named_entries(f, "cases", doc["cases"], "case"):
            over = {}
            for p, v in case.items():
                if p == "name":
                    continue
                if p not in allowed:
                    raise StudyError(f, f"{where}.{p}", "unknown case parameter" + _suggest(p, allowed))
                vals = axis(f, f"{where}.{p}", v)
                if len(vals) != 1:
                    raise StudyError(f, f"{where}.{p}", "a case holds single values, not axes")
                over[p] = vals[0]
            cases.append((str(name), over))
    runs = []
    multi = [k for k, v in axes.items() if len(v) > 1]
    for values in itertools.product(*axes.values()):
        for cname, over in cases:
            p = {**dict(zip(axes, values)), **over}
            missing = [k for k in allowed if k not in p]
            if missing:
                raise StudyError(f, f"params.{missing[0]}", "missing")
            label = ", ".join([f"{k} = {p[k]:g}" for k in multi] + ([cname.strip()] if cname else []))
            runs.append(Run(label or "design", _resolve({k: p[k] for k in allowed})))
    return tuple(runs)


def _structure_runs(f, doc):
    """model structure: the Source (structure_study's parser) and one Run per combination of
    the params axes and the cases, as a structure study's lines without the omega axis."""
    from tfd_fast.studies.structure import parse_source
    from tfd_fast.studies.study import _parse_cases, _parse_params

    source = parse_source(doc, f)
    allowed = source.params
    if "omega" in (doc.get("params") or {}):
        raise StudyError(
            f,
            "params.omega",
            "unknown parameter (a design study has no omega axis: the band is optimize.omega)",
        )
    axes = _parse_params(f, doc["params"], allowed)
    cases = _parse_cases(f, doc.get("cases"), allowed, axes, source)
    if any("omega" in over for _, over in cases):
        raise StudyError(f, "cases", "a case sets no omega: the band is optimize.omega")
    source.check_axes(f, axes)
    source = source.checked(f, axes, cases)
    multi = [k for k, v in axes.items() if len(v) > 1]
    runs = []
    for values in itertools.product(*axes.values()):
        for cname, over in cases or [(None, {})]:
            p = {**dict(zip(axes, values)), **over}
            label = ", ".join([f"{k} = {p[k]:g}" for k in multi] + ([cname.strip()] if cname else []))
            runs.append(Run(label or "design", p))
    return source, tuple(runs)


def _solver(f, raw, method):
    """solver: -> (harmonics, the settings of the method as keywords of peak/optimize), each
    value checked by settings.py; the other method's settings are checked and not passed."""
    if not isinstance(raw, dict):
        raise StudyError(f, "solver", "expected a mapping")
    harmonics, ti, hbm = 1, {}, {}
    for key, value in raw.items():
        if key not in SOLVER_KEYS:
            raise StudyError(f, f"solver.{key}", "unknown solver setting" + _suggest(key, SOLVER_KEYS))
        if key == "harmonics":
            try:
                harmonics = check_harmonics(value)
            except SettingError as e:
                raise StudyError(f, "solver.harmonics", e.reason) from None
        elif key == "trace":
            if value not in ("branch", "auto"):
                raise StudyError(f, "solver.trace", f"expected branch or auto, got {value!r}")
        elif key in ("hbm_tol", "tol"):
            (hbm if key == "hbm_tol" else ti)["tol"] = number(f, f"solver.{key}", value)
        else:
            ti[key] = value
    _checked(f, TISettings, ti, {})
    _checked(f, HBMSettings, hbm, {"tol": "hbm_tol"})
    solver = hbm if method == "hbm" else ti
    if method == "hbm" and "trace" in raw:
        solver["trace"] = raw["trace"]
    return harmonics, solver


def _robust(f, raw):
    if raw is None:
        return None
    if not isinstance(raw, dict) or "spread" not in raw:
        raise StudyError(
            f,
            "optimize.robust",
            "expected {spread: {name: [distribution, spread]}, "
            "statistic: ..., samples: ..., sampler: ..., seed: ...}",
        )
    for key in raw:
        if key not in ROBUST_KEYS:
            raise StudyError(f, f"optimize.robust.{key}", "unknown key" + _suggest(key, ROBUST_KEYS))
    spread = raw["spread"]
    if not isinstance(spread, dict):
        raise StudyError(f, "optimize.robust.spread", "expected {name: [distribution, spread]}")
    try:
        return Robust(
            **{**raw, "spread": {k: tuple(v) if isinstance(v, list) else v for k, v in spread.items()}}
        )
    except DesignError as e:
        raise StudyError(f, f"optimize.{e.key}", e.reason) from None


def _chart(f, raw):
    if raw is None:
        return None
    if not isinstance(raw, dict) or len(raw) != 1:
        raise StudyError(
            f,
            "optimize.chart",
            "expected one parameter and its values, e.g. {mu_n0: {start: 0.1, stop: 5, num: 50}}",
        )
    ((key, spec),) = raw.items()
    values = (
        value_range(f, f"optimize.chart.{key}", spec)
        if isinstance(spec, dict)
        else axis(f, f"optimize.chart.{key}", spec)
    )
    if len(set(values)) < 2:
        raise StudyError(f, f"optimize.chart.{key}", "a chart needs at least two values")
    return key, tuple(sorted(set(values)))


def _check(study, f):
    """Build every run's model and check the bounds, the chart and the scatter before any work."""
    for run in study.runs:
        try:
            base = study.model_for(run.params)
        except StudyError:
            raise
        except (ValueError, TypeError) as e:
            raise StudyError(f, f"params.{getattr(e, 'name', '')}", str(e)) from None
        maker = _Maker(base, study.tune)
        try:
            if study.vary:
                _check_bounds(maker, study.vary)
            if study.robust is not None and study.vary:
                _check_scatter(maker, study.vary, study.robust)
            if study.chart:
                key, values = study.chart
                _check_bounds(maker, {key: (min(values), max(values))})
        except DesignError as e:
            where = (
                "optimize.chart"
                if study.chart and e.key == study.chart[0] and e.key not in study.vary
                else "optimize.vary"
            )
            raise StudyError(f, f"{where}.{e.key}", e.reason) from None


# ------------------------------------------------------------------------------ running
