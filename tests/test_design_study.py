"""Design studies from YAML: tfd optimize, its tables, summary and figures; bad input."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import tfd_fast as tfd
from tfd_fast.report.design_report import run_design_study as run_design
from tfd_fast.studies.design import load, parse
from tfd_fast.studies.study import StudyError

STUDY = """\
study: opt
model: one_dof
method: hbm
params: {m: 1.0, c: 0.01, k: 0.9, f0: 1.0, kd: 0.1, mu_n0: 1.0, mu_gamma: 0.1}
solver: {harmonics: 1}
optimize:
  omega: [0.85, 1.15]
  vary: {mu_n0: [0.3, 3.0]}
  grid: 5
  robust: {spread: {mu: [uniform, 0.2]}, statistic: worst, sampler: corners}
  chart: {mu_n0: {start: 0.5, stop: 2.5, num: 5}}
"""


def tfd_cli(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "tfd_fast.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def test_tfd_optimize_writes_evaluations_chart_summary_and_figures(tmp_path):
    path = tmp_path / "opt.yaml"
    path.write_text(STUDY)
    p = tfd_cli("optimize", path, "--out", tmp_path / "out", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    out = tmp_path / "out"
    ev = pd.read_parquet(out / "opt.parquet")
    chart = pd.read_parquet(out / "opt_chart.parquet")
    meta = tfd.table_metadata(out / "opt.parquet")
    assert meta["study"] == "opt" and meta["study_text"] == STUDY and meta["kind"] == "design"
    assert set(meta["versions"]) >= {"tfd_fast", "code", "numba", "numpy"}
    assert {"grid", "brent", "compare"} <= set(ev.stage) and (ev.run == "design").all()
    assert sorted(chart.mu_n0) == [0.5, 1.0, 1.5, 2.0, 2.5] and (chart.status == "ok").all()
    summary = json.loads((out / "opt.json").read_text())
    run = summary["runs"][0]
    best = ev[ev["sample"] == 0].cost.min()
    assert run["optimum"]["cost"] == pytest.approx(best)
    assert run["nominal_under_scatter"] >= run["nominal_optimum"]["peak_amp"]
    md = (out / "opt.md").read_text()
    assert f"{run['optimum']['peak_amp']:.6g}" in md and "robust saves under scatter" in md
    for name in ("opt_chart", "opt_evaluations"):
        for ext in ("png", "svg"):
            assert (out / "figures" / f"{name}.{ext}").is_file()
    # tfd show summarises the design tables too (tests/test_show.py: the other kinds)
    for table in ("opt.parquet", "opt_chart.parquet"):
        shown = tfd_cli("show", out / table, cwd=tmp_path)
        assert shown.returncode == 0 and re.search(r"\d+ rows", shown.stdout), shown.stderr
    # the chart's located peaks are tfd.peak's
    row = chart[chart.mu_n0 == 1.0].iloc[0]
    assert row.peak_amp == pytest.approx(
        tfd.peak(tfd.OneDof(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_n0=1.0, mu_gamma=0.1), (0.85, 1.15)).amp,
        rel=1e-9,
    )


def test_axes_and_cases_give_one_run_each(tmp_path):
    text = STUDY.replace("mu_gamma: 0.1}", "mu_gamma: [0.1, 0.6]}").replace(
        "  robust: {spread: {mu: [uniform, 0.2]}, statistic: worst, sampler: corners}\n", ""
    )
    study = parse(__import__("yaml").safe_load(text), text=text, path="x.yaml")
    assert [r.label for r in study.runs] == ["mu_gamma = 0.1", "mu_gamma = 0.6"]
    tunable = parse(
        {
            "study": "t",
            "model": "tunable",
            "method": "ti",
            "params": {
                "m": 1,
                "c": 0.1,
                "k": 0.9,
                "f0": 1,
                "md": {"tune": "omega_b"},
                "mu_n0": 2.0,
                "mu_gamma": 0.01,
            },
            "cases": [{"name": "a", "kd1": 0.01, "kd": 0.09}, {"name": "b", "kd1": 0.02, "kd": 0.18}],
            "optimize": {"omega": [0.6, 1.4], "vary": {"mu_n0": [0.5, 3.0]}, "tune": "omega_b"},
        },
        path="t.yaml",
    )
    assert [r.label for r in tunable.runs] == ["a", "b"]
    assert tunable.runs[1].params["md"] == pytest.approx(0.2 / 0.9)


BAD = [
    (
        "optimize:\n  omega: [0.85, 1.15]\n  vary: {mu_n: [0.1, 5.0]}\n",
        "optimize.vary.mu_n: unknown design parameter (did you mean 'mu_n0'?)",
    ),
    (
        "optimize:\n  omega: [0.85, 1.15]\n  vary: {mu_n0: [5.0, 0.1]}\n",
        "optimize.vary.mu_n0: bounds reversed",
    ),
    (
        "optimize:\n  omega: [0.85, 1.15]\n  vary: {mu_gamma: [0.5, 1.5]}\n",
        "optimize.vary.mu_gamma: the bounds leave the physical range",
    ),
    (
        "optimize:\n  omega: [1.15, 0.85]\n  vary: {mu_n0: [0.1, 5.0]}\n",
        "optimize.omega: the band must satisfy 0 < lo < hi",
    ),
    (
        "optimize:\n  omega: [0.85, 1.15]\n  vary: {mu_n0: [0.1, 5.0]}\n"
        "  robust: {spread: {mu: [gauss, 0.2]}}\n",
        "optimize.robust.spread.mu: unknown distribution",
    ),
    (
        "optimize:\n  omega: [0.85, 1.15]\n  varry: {mu_n0: [0.1, 5.0]}\n",
        "optimize.varry: unknown key (did you mean 'vary'?)",
    ),
    (
        "optimize:\n  omega: [0.5, 0.8]\n  vary: {mu_n0: [0.5, 2.0]}\n  grid: 3\n",
        "no design of the coarse grid has a located peak",
    ),
]


@pytest.mark.parametrize("section, message", BAD)
def test_bad_design_studies_stop_with_one_line_and_exit_2(tmp_path, section, message):
    head = STUDY.split("optimize:")[0]
    path = tmp_path / "bad.yaml"
    path.write_text(head + section)
    p = tfd_cli("optimize", path, "--out", tmp_path / "out", cwd=tmp_path)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and lines[0].startswith("tfd: error:")
    assert "Traceback" not in p.stderr


def test_bad_input_is_a_study_error_in_the_api(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(STUDY.replace("vary: {mu_n0: [0.3, 3.0]}", "vary: {mu_n0: [3.0, 0.3]}"))
    with pytest.raises(StudyError, match="optimize.vary.mu_n0: bounds reversed"):
        load(path)
    path.write_text(
        STUDY.split("optimize:")[0] + "optimize:\n  omega: [0.5, 0.8]\n"
        "  vary: {mu_n0: [0.5, 2.0]}\n  grid: 3\n"
    )
    with pytest.raises(StudyError, match="run 'design': no design of the coarse grid"):
        run_design(load(path), tmp_path / "out")


# ------------------------------------------------------------------ model: structure

STRUCTURE_STUDY = """\
study: blade
model: structure
method: hbm
structure: {example: cantilever_blade, damping_ratio: 0.02}
params: {tip.mu_n0: 0.5}
solver: {harmonics: 1}
optimize:
  omega: [0.8, 1.3]
  chart: {tip.mu_n0: [0.7, 200.0]}
"""


def test_the_design_chart_of_a_structure_from_yaml_locates_its_peaks(tmp_path):
    """tfd optimize on model: structure: the chart's located peaks against a dense grid refined
    around the maximum (slipping contact) and against the linear system with the joint spring
    (mu_n0 = 200: the contact never slips)."""
    from test_design import dense_peak, stuck_frf_peak

    from tfd_fast.system.examples import cantilever_blade

    path = tmp_path / "blade.yaml"
    path.write_text(STRUCTURE_STUDY)
    p = tfd_cli("optimize", path, "--out", tmp_path / "out", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    out = tmp_path / "out"
    chart = pd.read_parquet(out / "blade_chart.parquet").set_index("tip.mu_n0")
    assert (chart.status == "ok").all()
    assert tfd.table_metadata(out / "blade_chart.parquet")["structure"]["example"] == "cantilever_blade"
    for ext in ("png", "svg"):
        assert (out / "figures" / f"blade_chart.{ext}").is_file()
    w, a = dense_peak(cantilever_blade(damping_ratio=0.02, mu_n0=0.7), 0.8, 1.3, "hbm", levels=3)
    assert chart.loc[0.7, "peak_amp"] == pytest.approx(a, rel=1e-6)
    assert chart.loc[0.7, "peak_omega"] == pytest.approx(w, abs=1e-5)
    w, a = stuck_frf_peak(cantilever_blade(damping_ratio=0.02, mu_n0=200.0), 0.8, 1.3)
    assert chart.loc[200.0, "peak_amp"] == pytest.approx(a, rel=1e-6)
    assert chart.loc[200.0, "peak_omega"] == pytest.approx(w, abs=1e-6)


def test_a_structure_design_optimises_contact_parameters_and_the_force_scale(tmp_path):
    text = STRUCTURE_STUDY.replace(
        "  chart: {tip.mu_n0: [0.7, 200.0]}\n", "  vary: {tip.mu_n0: [0.2, 2.0]}\n  grid: 5\n"
    ).replace("params: {tip.mu_n0: 0.5}", "params: {tip.mu_n0: 0.5, force_scale: [1.0, 2.0]}")
    study = parse(__import__("yaml").safe_load(text), text=text, path="blade.yaml")
    assert [r.label for r in study.runs] == ["force_scale = 1", "force_scale = 2"]
    res = run_design(study, tmp_path / "out")
    one, two = (r.optimum for r in res)
    # friction is rate-independent: twice the force wants twice the normal load, twice the peak
    assert two.params["tip.mu_n0"] == pytest.approx(2 * one.params["tip.mu_n0"], rel=2e-3)
    assert two.peak_amp == pytest.approx(2 * one.peak_amp, rel=1e-6)
    from test_design import stuck_frf_peak

    from tfd_fast.design.optimize import design_chart
    from tfd_fast.system.examples import cantilever_blade

    stuck = cantilever_blade(damping_ratio=0.02, mu_n0=200.0)  # linear: the peak scales with f
    chart = design_chart(stuck, "force_scale", [0.5, 2.0], (0.8, 1.3))
    _, a = stuck_frf_peak(stuck, 0.8, 1.3)
    assert list(chart.peak_amp) == pytest.approx([0.5 * a, 2.0 * a], rel=1e-6)


STRUCTURE_BAD = [
    (
        "vary: {tipp.mu_n0: [0.1, 2.0]}",
        "optimize.vary.tipp.mu_n0: unknown design parameter (did you mean 'tip.mu_n0'?)",
    ),
    ("vary: {tip.mu_n1: [0.1, 2.0]}", "optimize.vary.tip.mu_n1: unknown design parameter"),
    ("vary: {tip.mu_n0: [2.0, 0.1]}", "optimize.vary.tip.mu_n0: bounds reversed"),
    ("vary: {tip.kd: [-0.01, 0.05]}", "optimize.vary.tip.kd: the bounds leave the physical range"),
    ("vary: {force_scale: [0.0, 2.0]}", "optimize.vary.force_scale: the bounds leave the physical range"),
    ("chart: {tip.mu_gamma: [0.5, 1.5]}", "optimize.chart.tip.mu_gamma: the bounds leave the physical range"),
    (
        "vary: {tip.mu_n0: [0.1, 2.0]}\n  grid: 3\n  omega: [0.3, 0.6]",
        "no design of the coarse grid has a located peak",
    ),
]


@pytest.mark.parametrize("section, message", STRUCTURE_BAD)
def test_bad_structure_design_studies_stop_with_one_line_and_exit_2(tmp_path, section, message):
    text = STRUCTURE_STUDY.replace("  chart: {tip.mu_n0: [0.7, 200.0]}", "  " + section)
    if "omega: [0.3" in section:
        text = text.replace("  omega: [0.8, 1.3]\n", "")
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    p = tfd_cli("optimize", path, "--out", tmp_path / "out", cwd=tmp_path)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tfd: error:") and "bad.yaml" in lines[0]
    assert message in lines[0]


def test_bad_structure_params_name_the_key(tmp_path):
    for params, message in [
        ("{tipp.mu_n0: 0.5}", "params.tipp.mu_n0: no contact named 'tipp'"),
        ("{tip.mu_n0: 0.5, omega: 1.0}", "params.omega: unknown parameter"),
        ("{tip.mu_n0: 0.5, tip.kd: -1.0}", "params.tip.kd: kd must be > 0"),
    ]:
        text = STRUCTURE_STUDY.replace("params: {tip.mu_n0: 0.5}", f"params: {params}")
        with pytest.raises(StudyError, match=message.replace(".", r"\.")):
            parse(__import__("yaml").safe_load(text), text=text, path="bad.yaml")


@pytest.mark.parametrize(
    "path",
    sorted(
        p.name
        for p in (Path(__file__).resolve().parents[1] / "studies").glob("*.yaml")
        if "optimize" in __import__("yaml").safe_load(p.read_text())
    ),
)
def test_every_shipped_design_study_loads(path):
    """Each design study in studies/ (an optimize: section; test_study leaves them out) passes
    the design loader."""
    study = load(Path(__file__).resolve().parents[1] / "studies" / path)
    assert study.runs and (study.vary or study.chart)
