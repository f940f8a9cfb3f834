"""Run a design study (studies/design.py parses it): every run's optimisation and chart, into
``<out>/<study>.parquet`` (every evaluation), ``<out>/<study>_chart.parquet`` (the chart's
located peaks) and ``<out>/<study>.json`` (the optimum of every run; nominal against robust),
with the same ``tfd_fast`` provenance metadata as a study's table. report/design_report.py
writes the markdown and the figures from the results.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tfd_fast import __version__
from tfd_fast.design.optimize import design_chart, optimize
from tfd_fast.errors import DesignError, PeakError, StudyError
from tfd_fast.studies.design import Run  # noqa: F401 (a DesignRun's run)


@dataclass(frozen=True)
class DesignRun:
    """What one run of a design study found: the Optimum (or None: chart only) and the chart."""

    run: Run
    optimum: object
    chart: object


def metadata(study):
    """Schema metadata as a study table's (runner.metadata): how the table was made."""

    from tfd_fast.run.runner import code_hash, versions

    h = hashlib.sha256()
    h.update(study.text.encode())
    structure = study.source.fingerprint() if study.source is not None else None
    h.update(json.dumps({"tfd_fast": __version__, "code": code_hash(), "structure": structure}).encode())
    return {
        "tfd_fast": json.dumps(
            {
                "study": study.name,
                "model": study.model,
                "methods": [study.method],
                "sweeps": [],
                "solver": study.solver,
                "hbm": {"harmonics": study.harmonics},
                "history": None,
                "kind": "design",
                "study_text": study.text,
                "study_file": study.path,
                "structure": structure,
                "fingerprint": h.hexdigest(),
                "versions": versions(),
            }
        )
    }


def run_design(study, out="results", *, jobs=1, backend="loky", scheduler=None, log=None):
    """Run every run of ``study`` (optimisation and chart), write the tables and the JSON
    summary into ``out``; returns the list of DesignRun (report.design_report.run_design_study
    adds the markdown and the figures). API errors (a band with no peak)
    come back as StudyError naming the run."""
    from tfd_fast.run.runner import _dask_client

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    client = _dask_client(jobs, backend, scheduler)
    kw = dict(
        method=study.method,
        harmonics=study.harmonics,
        tune=study.tune,
        jobs=jobs,
        backend=backend,
        **study.solver,
    )
    results = []
    try:
        for run in study.runs:
            t0 = time.perf_counter()
            model = study.model_for(run.params)
            try:
                opt = (
                    optimize(
                        model,
                        study.vary,
                        study.omega,
                        robust=study.robust,
                        grid=study.grid,
                        search=study.search,
                        seed=study.seed,
                        **kw,
                    )
                    if study.vary
                    else None
                )
                chart = design_chart(model, *study.chart, study.omega, **kw) if study.chart else None
            except (DesignError, PeakError) as e:
                raise StudyError(study.path, f"run '{run.label}'", str(e)) from None
            results.append(DesignRun(run, opt, chart))
            if log:
                found = (
                    (
                        f"peak {opt.peak_amp:.6g} at {format_params(opt.params)} "
                        f"({opt.n_evaluations} evaluations)"
                    )
                    if opt
                    else "chart"
                )
                log(f"{study.name} [{run.label}]: {found}, {time.perf_counter() - t0:.1f} s")
    finally:
        if client is not None:
            client.close()
    write_tables(study, results, out)
    return results


def format_params(params):
    """'name = value, ...' of a design point, for logs and summaries."""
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
    return {
        "study": study.name,
        "model": study.model,
        "method": study.method,
        "harmonics": study.harmonics if study.method == "hbm" else None,
        "band": list(study.omega),
        "vary": {k: list(v) for k, v in study.vary.items()},
        "robust": None
        if study.robust is None
        else {
            "spread": {k: list(v) for k, v in study.robust.spread.items()},
            "statistic": study.robust.statistic,
            "samples": study.robust.samples,
            "sampler": study.robust.sampler,
            "seed": study.robust.seed,
        },
        "runs": runs,
    }


def _optimum_entry(o):
    ev = o.evaluations
    row = ev[(ev["sample"] == 0) & np.isclose(ev["cost"], o.cost, rtol=0, atol=0)]
    peaks = (
        []
        if not len(row)
        else [
            {"omega": float(w), "amp": float(a)}
            for w, a in zip(row.iloc[0].peak_omegas, row.iloc[0].peak_amps)
        ]
    )
    return {
        "params": o.params,
        "peak_amp": o.peak_amp,
        "peak_omega": o.peak_omega,
        "cost": o.cost,
        "statistic": o.statistic,
        "peaks": peaks,
        "evaluations": o.n_evaluations,
        "steady_states": o.steady_states,
        "seconds": round(o.seconds, 3),
    }


def write_tables(study, results, out):
    """The evaluations and chart tables and the JSON summary; (paths, summary dict)."""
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
    return paths, data
