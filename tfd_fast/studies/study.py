"""Study files: YAML -> a validated, frozen Study -> the grid of points, one omega line at a time.

A study (DESIGN section 4)::

    study: fig11                  # names the table <out>/<study>.parquet
    model: tunable                # one_dof | tunable
    method: ti                    # ti | hbm | [ti, hbm] | mode (nonlinear modes: params has
                                  # amp, the response amplitudes, instead of omega, and
                                  # optionally mode, the linear mode numbers: [1, 2])
    description: free text        # optional
    params:                       # each a number, a list (a grid axis) or a range
      m: 1.0
      mu_n0: [-0.2, 1, 2, 5, 10]
      md: {tune: omega_b}         # paper Eq. 4: md = (kd1 + kd) / omega_d^2, omega_d = omega_b
      omega: {start: 0.6, stop: 1.4, step: 0.005}    # or {start, stop, num}
    cases:                        # optional: named parameter sets that move together
      - {name: "kd1 = 1 %", kd1: 0.009, md: {tune: omega_b}}
    solver: {steps_per_period: 256, tol: 1.0e-8, max_periods: 2000, warmup: 0, sweep: both,
             chunk_points: 1024,   # least points per chunk (one task, one file)
             harmonics: 1, hbm_tol: 1.0e-8}   # method hbm
    plot: {...}                   # optional, read by the plotting layer only
    history: {periods: 200, every: 4}   # optional: time histories from rest instead of steady
                                        # states (t, x, y, fn, joint state; every 4th step)

The grid is the product of the list axes, the cases and the omega axis. Every problem is
reported as a StudyError naming the file, the key and the reason, before any work is done.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path

from tfd_fast.errors import (
    StudyError,  # noqa: F401 (re-export)
    is_integer,
)
from tfd_fast.errors import suggest as _suggest
from tfd_fast.schema import DEFAULT_SOLVER, HISTORY_SCHEMA, MODE_SCHEMA, PARAMS, SCHEMA
from tfd_fast.solvers.settings import HBMSettings, SettingError, TISettings, check_harmonics, integer
from tfd_fast.studies.grid import Range
from tfd_fast.studies.plot_spec import PlotError, check_spec
from tfd_fast.studies.values import (
    COMMON_TOP_KEYS,
    STRUCTURE,
    STRUCTURE_KEYS,
    axis,
    named_entries,
    number,
    parse_top,
    read_yaml,
)
from tfd_fast.system.model import OneDof, ParameterError, ParameterTypeError, Tunable

MODELS = {"one_dof": OneDof, "tunable": Tunable}
METHODS = ("ti", "hbm", "mode")
# method mode (nonlinear modes): the line axis is the amplitude ``amp`` instead of omega, and
# ``mode`` (the linear mode number at rest, 1-based; default 1) may be an axis
MODE_KEYS = ("amp", "mode", "response")
# the DOF names a mode study's response (the DOF whose amplitude is amp) takes, per model
MODE_RESPONSES = {"one_dof": ("blade",), "tunable": ("blade", "tuner")}
TOP_KEYS = COMMON_TOP_KEYS + ("plot", "history") + STRUCTURE_KEYS
SWEEPS = ("up", "down", "both")
ALL_PARAMS = PARAMS["tunable"]
SOLVER_KEYS = tuple(DEFAULT_SOLVER) + ("sweep", "chunk_points", "harmonics", "hbm_tol")
# solver keys that some methods read and the others ignore (a study must not set what it
# ignores): key -> the methods that read it (a nonlinear mode reads harmonics, not hbm_tol)
KEY_READERS = {**{key: ("ti",) for key in DEFAULT_SOLVER}, "harmonics": ("hbm", "mode"), "hbm_tol": ("hbm",)}
# whole omega lines go into one chunk (one Parquet part, one task) until it holds this many points
DEFAULT_CHUNK_POINTS = 1024


@dataclass(frozen=True)
class Line:
    """One omega line of the grid: fixed parameters (md resolved), a case, method, sweep."""

    index: int
    params: dict
    case: str | None
    method: str
    sweep: str


@dataclass(frozen=True)
class Study:
    """A validated study. ``axes`` maps each parameter (except omega) to its candidate values;
    ``cases`` is a tuple of (name, {param: values}); ``omega`` the frequency axis (for method
    mode: the amplitude axis ``amp``, along which a line is continued). A range axis is a
    grid.Range (values computed on demand), a list axis a tuple."""

    path: str
    text: str
    name: str
    model: str
    methods: tuple
    axes: dict
    cases: tuple
    omega: tuple
    solver: dict
    sweeps: tuple
    chunk_points: int
    hbm: dict
    history: dict | None
    plot: dict | None
    description: str | None
    source: object = None  # model structure: a structure_study.Source

    @property
    def lines_per_method(self):
        n = max(len(self.cases), 1)
        for values in self.axes.values():
            n *= len(values)
        return n

    @property
    def n_lines(self):
        return self.lines_per_method * len(self.methods) * len(self.sweeps)

    @property
    def n_points(self):
        return self.n_lines * len(self.omega)

    def line(self, index):
        """The index-th omega line, decoded by mixed radix (no list of lines is ever built)."""
        per_method = self.lines_per_method
        j, rest = divmod(index, per_method)
        method = self.methods[j // len(self.sweeps)]
        sweep = self.sweeps[j % len(self.sweeps)]
        params = {}
        for key in reversed(list(self.axes)):
            values = self.axes[key]
            rest, k = divmod(rest, len(values))
            params[key] = values[k]
        case = None
        if self.cases:
            name, overrides = self.cases[rest]
            case = name
            params.update(overrides)
        if self.source is not None:
            return Line(index, params, case, method, sweep)
        params = {k: params[k] for k in ALL_PARAMS + ("mode", "response") if k in params}
        return Line(index, _resolve(params), case, method, sweep)

    def model_for(self, params):
        if self.source is not None:
            return self.source.build(params)
        cls = MODELS[self.model]
        return cls(**{k: params[k] for k in PARAMS[self.model] if k != "omega"})


def _resolve(params):
    """md from a tuning rule (paper Eq. 4): md = (kd1 + kd) / omega_d^2."""
    md = params.get("md")
    if isinstance(md, tuple):
        target = md[1]
        omega_d = math.sqrt(params["k"] / params["m"]) if target == "omega_b" else target
        params = {**params, "md": (params["kd1"] + params["kd"]) / omega_d**2}
    return params


def load(path) -> Study:
    """Read and validate a study file; raises StudyError (file, key, reason) on any problem."""
    doc, text = read_yaml(path)
    return parse(doc, text=text, path=Path(path))


def parse(doc, *, text="", path="<study>") -> Study:
    """Validate an already-parsed study mapping (see load). The steps below run in this order,
    so that the first error of a study is the one reported."""
    f = path
    name, model = _parse_top(f, doc)
    source = None
    if model == STRUCTURE:
        from tfd_fast.studies.structure import parse_source

        source = parse_source(doc, f)
    for key in ("structure", "contacts"):
        if key in doc and source is None:
            raise StudyError(f, key, "only for model: structure")
    methods = _parse_methods(f, doc, source)
    is_mode = "mode" in methods
    allowed = source.params if source is not None else _mode_params(model) if is_mode else PARAMS[model]
    axes = _parse_params(f, doc["params"], allowed)
    cases = _parse_cases(f, doc.get("cases"), allowed, axes, source)
    omega = _line_values(f, axes, cases, allowed, source, is_mode)
    if source is not None:
        source.check_axes(f, axes)
        source = source.checked(f, axes, cases)
    if is_mode:
        _check_mode_axis(f, model, axes, cases)
    solver, sweeps, chunk_points, hbm_settings = _parse_solver(f, doc.get("solver") or {}, methods)
    plot = doc.get("plot")
    if plot is not None:
        _check_plot(f, plot, doc.get("history") is not None, is_mode, source)
    history = _parse_history(f, doc.get("history"), methods, source)
    description = doc.get("description")
    if description is not None and not isinstance(description, str):
        raise StudyError(f, "description", "expected text")

    study = Study(
        path=str(path),
        text=text,
        name=name,
        model=model,
        methods=tuple(methods),
        axes=axes,
        cases=tuple(cases),
        omega=omega,
        solver=solver,
        sweeps=sweeps,
        chunk_points=chunk_points,
        hbm=hbm_settings,
        history=history,
        plot=plot,
        description=description,
        source=source,
    )
    _check_physics(study, f)
    return study


def _parse_top(f, doc):
    """The top-level keys: known, the required ones present; (study name, model name)."""
    if isinstance(doc, dict) and "optimize" in doc:
        raise StudyError(
            f, "optimize", f"a design study: run it with `tfd optimize {f}` (tfd run runs grids)"
        )
    return parse_top(f, doc, TOP_KEYS, ("study", "model", "params"), "study", MODELS, (STRUCTURE,))


def _parse_methods(f, doc, source):
    """method: one of METHODS or a list of them, each once; mode alone and not for a structure."""
    methods = doc.get("method", "ti")
    methods = [methods] if isinstance(methods, str) else methods
    if not isinstance(methods, list) or not methods:
        raise StudyError(f, "method", "expected ti, hbm or a list of them")
    for m in methods:
        if m not in METHODS:
            raise StudyError(f, "method", f"unknown method {m!r}" + _suggest(m, METHODS))
    if len(set(methods)) != len(methods):
        raise StudyError(f, "method", "a method is listed twice")
    if "mode" in methods and len(methods) > 1:
        raise StudyError(
            f, "method", "mode (nonlinear modes, along amp) cannot share a study with ti or hbm (along omega)"
        )
    if "mode" in methods and source is not None:
        raise StudyError(
            f,
            "method",
            "method mode is not available for model structure in a "
            "study yet (use tfd.nonlinear_mode on the Structure)",
        )
    return methods


def _parse_params(f, params, allowed):
    """params: {name: value or axis} over the ``allowed`` names -> {name: values}."""
    if not isinstance(params, dict):
        raise StudyError(f, "params", "expected a mapping of parameter names to values")
    axes = {}
    for key, value in params.items():
        if key not in allowed:
            extra = " (one_dof has no tuner)" if key in ALL_PARAMS else ""
            raise StudyError(f, f"params.{key}", "unknown parameter" + extra + _suggest(key, allowed))
        axes[key] = _param_axis(f, f"params.{key}", key, value)
    return axes


def _param_axis(f, key, p, value):
    """The values of parameter p given at ``key``: a mode study's response holds DOF names,
    every other parameter numbers (axis)."""
    return _response_axis(f, key, value) if p == "response" else axis(f, key, value)


def _response_axis(f, key, value):
    """A mode study's response: a DOF name or a list of them (checked against the model's by
    _check_mode_axis)."""
    values = value if isinstance(value, list) else [value]
    if not values or not all(isinstance(v, str) for v in values):
        raise StudyError(f, key, f"expected a DOF name or a list of them (blade, tuner), got {value!r}")
    return tuple(values)


def _parse_cases(f, raw_cases, allowed, axes, source):
    """cases: a list of named parameter sets -> [(name, {parameter: value})]."""
    if raw_cases is None:
        return []
    cases = []
    for _, key, case, cname in named_entries(f, "cases", raw_cases, "case"):
        cases.append((str(cname), _case_overrides(f, key, case, allowed, axes, source)))
    case_keys = set(cases[0][1])
    for i, (cname, overrides) in enumerate(cases):
        # a structure's generator has defaults: its cases may set different arguments
        if set(overrides) != case_keys and source is None:
            raise StudyError(f, f"cases[{i}]", "every case must set the same parameters")
    return cases


def _case_overrides(f, key, case, allowed, axes, source):
    """The parameters one case sets: single values, none of them an axis of params."""
    overrides = {}
    for p, value in case.items():
        if p == "name":
            continue
        if p not in allowed or p in ("omega", "amp"):
            raise StudyError(
                f, f"{key}.{p}", "unknown case parameter" + _suggest(p, [a for a in allowed if a != "omega"])
            )
        if p in axes:
            raise StudyError(f, f"{key}.{p}", "set in params too: give it in one place")
        vals = (
            _param_axis(f, f"{key}.{p}", p, value)
            if source is None or p == "response"
            else source.case_value(f, f"{key}.{p}", p, value)
        )
        if len(vals) != 1:
            raise StudyError(f, f"{key}.{p}", "a case holds single values, not axes")
        overrides[p] = vals[0]
    return overrides


def _line_values(f, axes, cases, allowed, source, is_mode):
    """Every parameter given; the line axis (omega, or amp for a mode study) taken out of
    ``axes``: positive, increasing, distinct."""
    provided = set(axes) | (set(cases[0][1]) if cases else set())
    for key in allowed if source is None else ("omega",):
        if key not in provided and key not in ("mode", "response"):
            raise StudyError(f, f"params.{key}", "missing")
    line_axis = "amp" if is_mode else "omega"
    omega = axes.pop(line_axis)
    if min(_extremes(omega)) <= 0:
        raise StudyError(f, f"params.{line_axis}", f"must be > 0, got {min(_extremes(omega))!r}")
    if not isinstance(omega, Range):  # a Range is increasing and distinct already
        omega = tuple(sorted(set(omega)))
    return omega


def _parse_solver(f, raw_solver, methods):
    """solver: -> (TI settings, sweeps, chunk_points, HBM settings {harmonics, tol}), the
    values checked by settings.py (TISettings, HBMSettings, check_harmonics), as dicts."""
    ti, hbm_tol = {}, {}
    sweep = "up"
    chunk_points = DEFAULT_CHUNK_POINTS
    harmonics = 1
    if not isinstance(raw_solver, dict):
        raise StudyError(f, "solver", "expected a mapping")
    for key, value in raw_solver.items():
        if key not in SOLVER_KEYS:
            raise StudyError(f, f"solver.{key}", "unknown solver setting" + _suggest(key, SOLVER_KEYS))
        readers = KEY_READERS.get(key, methods)
        if not set(readers) & set(methods):
            raise StudyError(
                f,
                f"solver.{key}",
                f"only method {' or '.join(readers)} reads it, "
                f"and this study runs {' and '.join(methods)}: remove it (or add "
                f"{readers[0]} to method)",
            )
        if key == "sweep":
            if value not in SWEEPS:
                raise StudyError(f, "solver.sweep", f"expected up, down or both, got {value!r}")
            sweep = value
        elif key in ("tol", "hbm_tol"):
            (ti if key == "tol" else hbm_tol)["tol"] = number(f, f"solver.{key}", value)
        elif key == "chunk_points":
            chunk_points = _solver_integer(f, key, value)
        elif key == "harmonics":
            harmonics = _solver_integer(f, key, value)
        else:
            ti[key] = value
    solver = _checked(f, TISettings, ti, {}).as_dict()
    hbm_settings = {"harmonics": harmonics, "tol": _checked(f, HBMSettings, hbm_tol, {"tol": "hbm_tol"}).tol}
    sweeps = ("up", "down") if sweep == "both" else (sweep,)
    return solver, sweeps, chunk_points, hbm_settings


def _checked(f, kind, values, keys):
    """kind(**values) (settings.py checks each value), its SettingError as a StudyError on
    solver.<the study's key> (``keys``: setting name -> study key where they differ)."""
    try:
        return kind(**values)
    except SettingError as e:
        raise StudyError(f, f"solver.{keys.get(e.key, e.key)}", e.reason) from None


def _solver_integer(f, key, value):
    """An integer solver setting of the study (chunk_points >= 1; harmonics: 1 to
    MAX_HARMONICS, as settings.check_harmonics has it)."""
    try:
        return check_harmonics(value) if key == "harmonics" else integer(key, value, 1)
    except SettingError as e:
        raise StudyError(f, f"solver.{key}", e.reason) from None


def _check_plot(f, plot, is_history, is_mode, source):
    """plot: drawable from the columns of the table this study writes."""
    if not isinstance(plot, dict):
        raise StudyError(f, "plot", "expected a mapping")
    columns = (HISTORY_SCHEMA if is_history else MODE_SCHEMA if is_mode else SCHEMA).names
    if source is not None:
        columns = columns + [name for name, _ in source.layout.fields()]
    try:
        check_spec(plot, columns)
    except PlotError as e:
        key, _, reason = str(e).partition(": ")
        raise StudyError(f, key, reason) from None


# history: defaults (periods integrated from rest; every how many grid points one is kept)
HISTORY_DEFAULTS = (("periods", 100), ("every", 1))


def _parse_history(f, history, methods, source):
    """history: {periods, every} (defaults filled in) of a TI study of a paper model, or None."""
    if history is None:
        return None
    if not isinstance(history, dict) or set(history) - {"periods", "every"}:
        raise StudyError(f, "history", "expected {periods: <int>, every: <int>}")
    for key, default in HISTORY_DEFAULTS:
        v = history.get(key, default)
        if not is_integer(v) or v < 1:
            raise StudyError(f, f"history.{key}", f"must be an integer >= 1, got {v!r}")
        history = {**history, key: v}
    if methods != ["ti"]:
        raise StudyError(f, "method", "time histories come from time integration (ti)")
    if source is not None:
        raise StudyError(
            f, "history", "time histories of a structure are not written to tables yet: use tfd.time_history"
        )
    return history


def _mode_params(model):
    """The parameters of a nonlinear-mode study: the model's, with amp in place of omega."""
    return tuple(p for p in PARAMS[model] if p != "omega") + MODE_KEYS


def _check_mode_axis(f, model, axes, cases):
    """Mode numbers are whole numbers 1..(the model's DOF count); a response is one of the
    model's DOF names (in params or in a case)."""
    ndof = 2 if model == "tunable" else 1
    for v in axes.get("mode", ()):
        if v != int(v) or not 1 <= v <= ndof:
            raise StudyError(f, "params.mode", f"a mode number of {model} is 1..{ndof}, got {v!r}")
    known = MODE_RESPONSES[model]
    given = [("params.response", v) for v in axes.get("response", ())]
    given += [(f"cases.{name}.response", o["response"]) for name, o in cases if "response" in o]
    for key, v in given:
        if v not in known:
            raise StudyError(
                f, key, f"unknown DOF {v!r}: {model} has " + ", ".join(known) + _suggest(v, known)
            )


def _extremes(values):
    """The smallest and largest of an axis's values (a tuning rule stands for itself)."""
    if isinstance(values, Range):
        return values.extremes()
    if all(isinstance(v, float) for v in values):
        return (min(values), max(values))
    return tuple(values)


def _check_physics(study, f):
    """Build the model of every combination of the axes' extremes: non-physical values stop
    here. The model checks bounds of single parameters (and md from a tuning rule grows with
    kd1 + kd), so the extremes decide, and a grid of 1e9 lines costs no more than one of 2."""
    if study.source is not None:
        return  # built by Source.checked, which knows where each value came from
    combos = itertools.product(*(_extremes(v) for v in study.axes.values()))
    keys = list(study.axes)
    for values in combos:
        for cname, overrides in study.cases or [(None, {})]:
            params = _resolve({**dict(zip(keys, values)), **overrides})
            try:
                study.model_for(params)
            except (ParameterError, ParameterTypeError) as e:
                if cname is not None and e.name in overrides:
                    where = f"cases[{[c[0] for c in study.cases].index(cname)}].{e.name}"
                else:
                    where = f"params.{e.name}"
                raise StudyError(f, where, str(e)) from None


def _canonical_values(values):
    if isinstance(values, Range):
        return {"range": values.spec()}
    return [list(v) if isinstance(v, tuple) else v for v in values]


def canonical(study) -> dict:
    """What decides a study's table, in a canonical form (JSON-ready, exact floats): the model,
    methods, sweeps, every parameter's values, the cases, omega, the solver settings, the
    history, the chunk size, and the order of the axes with several values (it orders the
    lines, and so the chunks). Not comments, layout, the order of single values, the
    description or the plot section: edits of those change no number."""
    return {
        "study": study.name,
        "model": study.model,
        "methods": list(study.methods),
        "sweeps": list(study.sweeps),
        "params": {k: _canonical_values(v) for k, v in sorted(study.axes.items())},
        "axis_order": [k for k, v in study.axes.items() if len(v) > 1],
        "cases": [[name, dict(sorted(over.items()))] for name, over in study.cases],
        "omega": _canonical_values(study.omega),
        "solver": dict(sorted(study.solver.items())),
        "hbm": dict(sorted(study.hbm.items())),
        "history": dict(sorted(study.history.items())) if study.history else None,
        "chunk_points": study.chunk_points,
        # model structure: the matrices (or the data file's sha256), contacts, generator
        "structure": study.source.fingerprint() if study.source is not None else None,
    }
