"""results/DESIGN.md from reduced design studies: the same path as make paper."""

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
from conftest import assert_drawn_from

from tfd_fast.report import design_plots, paper
from tfd_fast.report.design_report import DESIGN_STUDIES, run_design_studies, write_design_report

ROBUST = "  robust: {spread: {mu: [uniform, 0.2]}, statistic: worst, sampler: corners}\n"


def reduced(name, text):
    text = re.sub(r"num: 25}", "num: 4}", text)
    if name != "design_load":
        text = text.replace(ROBUST, "")  # the scatter on the cheap study only
    if name == "design_size":
        text = re.sub(r"  - \{name: \" ?(6|11|16|21|26) %\".*\n", "", text)
    if name == "design_split":
        text = text.replace("grid: 5", "grid: 3")
    return text


def test_design_report_answers_the_papers_questions(tmp_path, monkeypatch):
    root = Path(__file__).resolve().parents[1] / "studies"
    studies = tmp_path / "studies"
    studies.mkdir()
    for name in DESIGN_STUDIES:
        (studies / f"{name}.yaml").write_text(reduced(name, (root / f"{name}.yaml").read_text()))
    out = tmp_path / "results"
    drawn = {}  # the figures, by file stem, as they are saved
    save = design_plots._save

    def keep(fig, folder, stem):
        drawn[stem] = fig
        return save(fig, folder, stem)

    monkeypatch.setattr(design_plots, "_save", keep)
    timings = run_design_studies(studies, out, jobs=1, log=lambda line: None)
    path = write_design_report(out, timings)
    text = path.read_text()
    for head in (
        "## 1. The best normal load",
        "## 2. The tunable damper at Kd1 + Kd2 = 0.1",
        "## 3. The tuner's size",
        "## 4. The same under a +-20 % friction scatter",
    ):
        assert head in text
    load = json.loads((out / "design_load.json").read_text())
    for run in load["runs"]:
        o, r = run["nominal_optimum"], run["optimum"]
        assert f"{o['params']['mu_n0']:.5g}" in text and f"{o['peak_amp']:.6g}" in text
        assert f"mu_n0 = {r['params']['mu_n0']:.4g}" in text and f"{r['cost']:.4g}" in text
        assert f"{run['saving_under_scatter']:.3g}" in text
    size = json.loads((out / "design_size.json").read_text())
    assert [r["run"].strip() for r in size["runs"]] == ["1 %", "31 %"]
    assert size["runs"][1]["optimum"]["peak_amp"] < size["runs"][0]["optimum"]["peak_amp"]
    split = json.loads((out / "design_split.json").read_text())
    assert f"{split['runs'][0]['optimum']['params']['mu_n0']:.5g}" in text  # no scatter here
    for name in ("design_load_chart", "design_split_evaluations", "design_size_chart"):
        assert (out / "figures" / f"{name}.png").exists()
    # the figures through their matplotlib objects: the charts' curves and the evaluations'
    # points are the tables' numbers (the robust optimum's bar reaches the evaluations' cost)
    for stem, fig in drawn.items():
        study = stem.rsplit("_", 1)[0]
        numbers = [
            pd.read_parquet(p).select_dtypes("number").to_numpy().ravel()
            for p in out.glob(f"{study}*.parquet")
        ]
        assert_drawn_from(fig, np.concatenate(numbers))
    # make paper runs them only where the studies folder holds them
    assert paper.run_paper.__defaults__[-1] is None
    # a second make paper reuses the tables its studies and this code made (issue 24); a
    # study whose text changed runs again
    lines = []
    again = run_design_studies(studies, out, jobs=1, log=lines.append)
    assert set(again.values()) == {0.0} and all(" reused: " in line for line in lines)
    split_yaml = studies / "design_split.yaml"
    split_yaml.write_text(split_yaml.read_text() + "# changed\n")
    lines = []
    again = run_design_studies(studies, out, jobs=1, log=lines.append)
    assert [n for n, line in zip(DESIGN_STUDIES, lines) if " reused: " not in line] == ["design_split"]
