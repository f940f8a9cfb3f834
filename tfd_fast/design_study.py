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

import hashlib
import itertools
import json
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from . import __version__
from .design import PeakError
from .optimize import (DesignError, Robust, _check_bounds, _check_scatter, _Maker, design_chart,
                       optimize)
from .settings import HBMSettings, SettingError, TISettings, check_harmonics
from .study import (MODELS, PARAMS, StudyError, _axis, _checked, _number, _range, _resolve,
                    _suggest)

TOP_KEYS = ("study", "model", "method", "description", "params", "cases", "solver", "optimize",
            "structure", "contacts")
STRUCTURE = "structure"   # model: structure (the structure and contacts sections)
OPTIMIZE_KEYS = ("omega", "vary", "tune", "grid", "search", "seed", "robust", "chart")
ROBUST_KEYS = ("spread", "statistic", "samples", "sampler", "seed")
SOLVER_KEYS = ("harmonics", "hbm_tol", "tol", "steps_per_period", "max_periods", "warmup",
               "trace")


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
    chart: tuple | None       # (parameter, values)
    harmonics: int
    solver: dict
    description: str | None
    source: object = None     # model structure: a structure_study.Source

    def model_for(self, params):
        if self.source is not None:
            return self.source.build(params)
        cls = MODELS[self.model]
        return cls(**{k: params[k] for k in PARAMS[self.model] if k != "omega"})


def load(path) -> DesignStudy:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError:
        raise StudyError(path, None, "no such file") from None
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise StudyError(path, None, f"YAML syntax error{where}") from None
    return parse(doc, text=text, path=path)


def _pair(f, key, value):
    if not isinstance(value, list) or len(value) != 2:
        raise StudyError(f, key, f"expected [lo, hi], got {value!r}")
    lo, hi = (_number(f, f"{key}[{i}]", v) for i, v in enumerate(value))
    return lo, hi


def parse(doc, *, text="", path="<design study>") -> DesignStudy:
    f = path
    if not isinstance(doc, dict):
        raise StudyError(f, None, "a design study is a mapping with keys " + ", ".join(TOP_KEYS))
    for key in doc:
        if key not in TOP_KEYS:
            raise StudyError(f, key, "unknown key" + _suggest(key, TOP_KEYS))
    for key in ("study", "model", "params", "optimize"):
        if key not in doc:
            raise StudyError(f, key, "missing")
    name = doc["study"]
    if not isinstance(name, str) or not name or any(c in name for c in "/\\:") or name.startswith("."):
        raise StudyError(f, "study", f"must be a plain name for the table file, got {name!r}")
    model = doc["model"]
    if model not in MODELS and model != STRUCTURE:
        raise StudyError(f, "model", f"unknown model {model!r}, expected one_dof, tunable or "
                         "structure" + _suggest(model, list(MODELS) + [STRUCTURE]))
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
        tune = _number(f, "optimize.tune", tune)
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
    study = DesignStudy(path=str(path), text=text, name=name, model=model, method=method,
                        runs=runs, omega=omega, vary=vary, tune=tune, grid=grid, search=search,
                        seed=seed or 0,
                        robust=robust, chart=chart, harmonics=harmonics, solver=solver,
                        description=desc if isinstance(desc, str) else None, source=source)
    _check(study, f)
    return study


def _integer(f, key, value, low):
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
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
            extra = " (a design study has no omega axis: the band is optimize.omega)" \
                if key == "omega" else ""
            raise StudyError(f, f"params.{key}", "unknown parameter" + extra + _suggest(key, allowed))
        axes[key] = _axis(f, f"params.{key}", value)
    cases = [(None, {})]
    if doc.get("cases") is not None:
        raw = doc["cases"]
        if not isinstance(raw, list) or not raw:
            raise StudyError(f, "cases", "expected a non-empty list of parameter sets")
        cases = []
        for i, case in enumerate(raw):
            if not isinstance(case, dict) or "name" not in case:
                raise StudyError(f, f"cases[{i}]", "each case is a mapping with a 'name'")
            over = {}
            for p, v in case.items():
                if p == "name":
                    continue
                if p not in allowed:
                    raise StudyError(f, f"cases[{i}].{p}", "unknown case parameter" + _suggest(p, allowed))
                vals = _axis(f, f"cases[{i}].{p}", v)
                if len(vals) != 1:
                    raise StudyError(f, f"cases[{i}].{p}", "a case holds single values, not axes")
                over[p] = vals[0]
            cases.append((str(case["name"]), over))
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
    from .structure_study import parse_source
    from .study import _parse_cases, _parse_params
    source = parse_source(doc, f)
    allowed = source.params
    if "omega" in (doc.get("params") or {}):
        raise StudyError(f, "params.omega", "unknown parameter (a design study has no omega "
                         "axis: the band is optimize.omega)")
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
            (hbm if key == "hbm_tol" else ti)["tol"] = _number(f, f"solver.{key}", value)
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
        raise StudyError(f, "optimize.robust", "expected {spread: {name: [distribution, spread]}, "
                         "statistic: ..., samples: ..., sampler: ..., seed: ...}")
    for key in raw:
        if key not in ROBUST_KEYS:
            raise StudyError(f, f"optimize.robust.{key}", "unknown key" + _suggest(key, ROBUST_KEYS))
    spread = raw["spread"]
    if not isinstance(spread, dict):
        raise StudyError(f, "optimize.robust.spread", "expected {name: [distribution, spread]}")
    try:
        return Robust(**{**raw, "spread": {k: tuple(v) if isinstance(v, list) else v
                                           for k, v in spread.items()}})
    except DesignError as e:
        raise StudyError(f, f"optimize.{e.key}", e.reason) from None


def _chart(f, raw):
    if raw is None:
        return None
    if not isinstance(raw, dict) or len(raw) != 1:
        raise StudyError(f, "optimize.chart", "expected one parameter and its values, "
                         "e.g. {mu_n0: {start: 0.1, stop: 5, num: 50}}")
    (key, spec), = raw.items()
    values = _range(f, f"optimize.chart.{key}", spec) if isinstance(spec, dict) else \
        _axis(f, f"optimize.chart.{key}", spec)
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
            where = "optimize.chart" if study.chart and e.key == study.chart[0] and \
                e.key not in study.vary else "optimize.vary"
            raise StudyError(f, f"{where}.{e.key}", e.reason) from None


# ------------------------------------------------------------------------------ running


@dataclass(frozen=True)
class DesignRun:
    """What one run of a design study found: the Optimum (or None: chart only) and the chart."""

    run: Run
    optimum: object
    chart: object


def metadata(study):
    """Schema metadata as a study table's (runner.metadata): how the table was made."""
    import numba
    import pyarrow as pa

    from .runner import code_hash
    h = hashlib.sha256()
    h.update(study.text.encode())
    structure = study.source.fingerprint() if study.source is not None else None
    h.update(json.dumps({"tfd_fast": __version__, "code": code_hash(),
                         "structure": structure}).encode())
    return {"tfd_fast": json.dumps({
        "study": study.name, "model": study.model, "methods": [study.method], "sweeps": [],
        "solver": study.solver, "hbm": {"harmonics": study.harmonics}, "history": None,
        "kind": "design", "study_text": study.text, "study_file": study.path,
        "structure": structure,
        "fingerprint": h.hexdigest(),
        "versions": {"tfd_fast": __version__, "code": code_hash(), "numba": numba.__version__,
                     "numpy": np.__version__, "pyarrow": pa.__version__,
                     "python": sys.version.split()[0]}})}


def run_design(study, out="results", *, jobs=1, backend="loky", scheduler=None, log=None):
    """Run every run of ``study`` (optimisation and chart), write the tables, the summary and
    the figures into ``out``; returns the list of DesignRun. API errors (a band with no peak)
    come back as StudyError naming the run."""
    from .runner import _dask_client
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    client = _dask_client(jobs, backend, scheduler)
    kw = dict(method=study.method, harmonics=study.harmonics, tune=study.tune, jobs=jobs,
              backend=backend, **study.solver)
    results = []
    try:
        for run in study.runs:
            t0 = time.perf_counter()
            model = study.model_for(run.params)
            try:
                opt = optimize(model, study.vary, study.omega, robust=study.robust,
                               grid=study.grid, search=study.search, seed=study.seed, **kw) \
                    if study.vary else None
                chart = design_chart(model, *study.chart, study.omega, **kw) \
                    if study.chart else None
            except (DesignError, PeakError) as e:
                raise StudyError(study.path, f"run '{run.label}'", str(e)) from None
            results.append(DesignRun(run, opt, chart))
            if log:
                found = (f"peak {opt.peak_amp:.6g} at {_fmt_params(opt.params)} "
                         f"({opt.n_evaluations} evaluations)") if opt else "chart"
                log(f"{study.name} [{run.label}]: {found}, {time.perf_counter() - t0:.1f} s")
    finally:
        if client is not None:
            client.close()
    write_outputs(study, results, out)
    return results


def _fmt_params(params):
    return ", ".join(f"{k} = {v:.6g}" for k, v in params.items())


def _labelled(study, results, attr):
    import pandas as pd
    frames = []
    for r in results:
        df = getattr(r, attr) if attr == "chart" else (r.optimum.evaluations if r.optimum else None)
        if df is None:
            continue
        df = df.copy()
        df.insert(0, "run", r.run.label)
        df.insert(0, "study", study.name)
        frames.append(df)
    return pd.concat(frames, ignore_index=True) if frames else None


def _write_table(df, path, meta):
    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pandas(df, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    tmp = path.with_name("." + path.name + ".tmp")
    pq.write_table(table, tmp)
    tmp.replace(path)


def summary(study, results):
    """The summary as a JSON-ready dict: per run the optimum, its peaks and, for a robust
    design, the nominal optimum beside it."""
    runs = []
    for r in results:
        entry = {"run": r.run.label, "params": r.run.params}
        o = r.optimum
        if o is not None:
            entry["optimum"] = _optimum_entry(o)
            if o.nominal is not None:
                entry["nominal_optimum"] = _optimum_entry(o.nominal)
                c = o.comparison
                entry["nominal_under_scatter"] = float(c.loc["nominal optimum", "under_scatter"])
                entry["cost_at_nominal"] = float(c.attrs["cost_at_nominal"])
                entry["saving_under_scatter"] = float(c.attrs["saving_under_scatter"])
        if r.chart is not None:
            key = study.chart[0]
            ch = r.chart[r.chart.status == "ok"]
            if len(ch):
                best = ch.loc[ch.peak_amp.idxmin()]
                entry["chart_best"] = {key: float(best[key]), "peak_amp": float(best.peak_amp)}
        runs.append(entry)
    return {"study": study.name, "model": study.model, "method": study.method,
            "harmonics": study.harmonics if study.method == "hbm" else None,
            "band": list(study.omega), "vary": {k: list(v) for k, v in study.vary.items()},
            "robust": None if study.robust is None else {
                "spread": {k: list(v) for k, v in study.robust.spread.items()},
                "statistic": study.robust.statistic, "samples": study.robust.samples,
                "sampler": study.robust.sampler, "seed": study.robust.seed},
            "runs": runs}


def _optimum_entry(o):
    ev = o.evaluations
    row = ev[(ev["sample"] == 0) & np.isclose(ev["cost"], o.cost, rtol=0, atol=0)]
    peaks = [] if not len(row) else [{"omega": float(w), "amp": float(a)} for w, a in
                                      zip(row.iloc[0].peak_omegas, row.iloc[0].peak_amps)]
    return {"params": o.params, "peak_amp": o.peak_amp, "peak_omega": o.peak_omega,
            "cost": o.cost, "statistic": o.statistic, "peaks": peaks,
            "evaluations": o.n_evaluations, "steady_states": o.steady_states,
            "seconds": round(o.seconds, 3)}


def markdown(study, data):
    """The summary as markdown."""
    lines = [f"# {study.name}", ""]
    if study.description:
        lines += [study.description, ""]
    how = f"{study.method}" + (f", {study.harmonics} harmonic(s)" if study.method == "hbm" else "")
    lines += [f"Model {study.model}, {how}; the highest peak in omega = {study.omega[0]:g} .. "
              f"{study.omega[1]:g} minimised over "
              + (", ".join(f"{k} in [{lo:g}, {hi:g}]" for k, (lo, hi) in study.vary.items())
                 or "(chart only)") + ".", ""]
    if study.robust is not None:
        r = study.robust
        lines += ["Robust design: " + ", ".join(f"{k} {d} +-{100 * s:g} %" for k, (d, s) in
                                                r.spread.items())
                  + f"; statistic {r.statistic} over "
                  + ("the ends of the spread" if r.sampler == "corners" else
                     f"{r.sampler} samples (seed {r.seed})") + " and the nominal point.", ""]
    if study.vary:
        head = "| run | optimum | peak (nominal) | at omega |"
        sep = "|---|---|---|---|"
        if study.robust is not None:
            head += f" {study.robust.statistic} under scatter | nominal optimum | its peak | its {study.robust.statistic} under scatter | robust costs at nominal | robust saves under scatter |"
            sep += "---|---|---|---|---|---|"
        lines += [head, sep]
        for e in data["runs"]:
            o = e.get("optimum")
            if o is None:
                continue
            row = (f"| {e['run']} | {_fmt_params(o['params'])} | {o['peak_amp']:.6g} | "
                   f"{o['peak_omega']:.6g} |")
            if "nominal_optimum" in e:
                n = e["nominal_optimum"]
                row += (f" {o['cost']:.6g} | {_fmt_params(n['params'])} | {n['peak_amp']:.6g} | "
                        f"{e['nominal_under_scatter']:.6g} | {e['cost_at_nominal']:+.4g} | "
                        f"{e['saving_under_scatter']:+.4g} |")
            lines.append(row)
        lines.append("")
    if study.chart:
        key = study.chart[0]
        lines += [f"Design chart: the highest peak against {key} "
                  f"({len(study.chart[1])} values, {min(study.chart[1]):g} .. "
                  f"{max(study.chart[1]):g}); the lowest per run:", ""]
        for e in data["runs"]:
            if "chart_best" in e:
                b = e["chart_best"]
                lines.append(f"- {e['run']}: {b['peak_amp']:.6g} at {key} = {b[key]:.6g}")
        lines.append("")
    return "\n".join(lines) + "\n"


def write_outputs(study, results, out):
    out = Path(out)
    meta = metadata(study)
    paths = []
    ev = _labelled(study, results, "evaluations")
    if ev is not None:
        _write_table(ev, out / f"{study.name}.parquet", meta)
        paths.append(out / f"{study.name}.parquet")
    ch = _labelled(study, results, "chart")
    if ch is not None:
        _write_table(ch, out / f"{study.name}_chart.parquet", meta)
        paths.append(out / f"{study.name}_chart.parquet")
    data = summary(study, results)
    (out / f"{study.name}.json").write_text(json.dumps(data, indent=1, default=float))
    (out / f"{study.name}.md").write_text(markdown(study, data))
    from .design_plots import plot_design
    paths += plot_design(study, results, out / "figures")
    return paths
