"""The paper end to end on reduced studies (coarse omega): YAML -> runner -> Parquet -> figures
-> claims report, the same path as `make paper`."""

import re
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from conftest import assert_drawn_from

from tfd_fast.report import paper, plots
from tfd_fast.report.claims import CONFIRMED, PARTLY, REFUTED
from tfd_fast.report.claims import verdict as verdict_of


def coarse(text):
    text = re.sub(r"step: 0\.00(25|5)", "step: 0.04", text)
    text = text.replace("step: 0.01}", "step: 0.03}")
    return text.replace("periods: 200", "periods: 80")


def test_paper_end_to_end_on_coarse_studies(tmp_path):
    studies = tmp_path / "studies"
    studies.mkdir()
    for name in paper.PAPER_STUDIES:
        src = (Path(__file__).resolve().parents[1] / "studies" / f"{name}.yaml").read_text()
        (studies / f"{name}.yaml").write_text(coarse(src))
    out = tmp_path / "results"
    lines = []
    timings, rows = paper.run_paper(studies, out, jobs=1, log=lines.append)
    assert len(lines) == len(paper.PAPER_STUDIES) + 1
    numbers = np.concatenate(
        [pd.read_parquet(p).select_dtypes("number").to_numpy().ravel() for p in out.glob("*.parquet")]
    )
    for name in paper.PAPER_STUDIES:
        table = pd.read_parquet(out / f"{name}.parquet")
        # every point of every study converged (issue 26: fig11_modes' tuner mode stalled at
        # slip onset, 154 rows not_converged)
        assert len(table) > 0
        if "status" in table:  # a time history (fig10) has none
            assert (table.status == "ok").all(), (name, table.status.value_counts())
        for ext in ("png", "svg"):
            assert (out / "figures" / f"{name}.{ext}").is_file()
        # the figure, through its matplotlib objects: its curves are the table's numbers
        # (or those of its companion tables: a continuation curve, an overlay; difference
        # panels are a - b of the table's curves)
        fig = plots.figure(out / f"{name}.parquet")
        assert_drawn_from(fig, numbers, what=name, derived=lambda ax: "$-$" in ax.get_ylabel())
        plt.close(fig)
    report = (out / "REPORT.md").read_text()
    assert len(rows) >= 12
    for r in rows:
        assert r["verdict"] in (CONFIRMED, PARTLY, REFUTED)
        assert r["numbers"] and r["numbers"] in report
        # the verdict follows from the checks its line shows: a failing part is never confirmed
        assert r["verdict"] == verdict_of(r["parts"])
        for text, ok in r["parts"]:
            assert f"{text}: {'yes' if ok else 'no'}" in r["numbers"]
        if not all(ok for _, ok in r["parts"]):
            assert r["verdict"] != CONFIRMED
    for name in paper.LOCATED:
        peaks = pd.read_parquet(out / f"{name}.peaks.parquet")
        assert len(peaks) and (peaks.amp >= peaks.grid_amp * (1 - 1e-8)).all()

    # the claims that hold on any grid: the stuck absorber and the tuner's large motion
    def verdict(start):
        return next(r["verdict"] for r in rows if r["claim"].startswith(start))

    assert verdict("mu N0 = 5 and 10 are almost identical") == CONFIRMED
    assert verdict("The tuner moves with much higher amplitude") == CONFIRMED

    # tfd report rewrites REPORT.md from the tables alone (the same claims)
    from tfd_fast import cli

    (out / "REPORT.md").unlink()
    assert cli.main(["report", str(out)]) == 0
    assert (out / "REPORT.md").read_text() == report


def test_tfd_report_and_make_paper_refuse_in_one_line(tmp_path, capsys):
    """Issue 24: tfd report on a folder without the tables, and the paper job on a folder
    without the studies, each say what is missing in one line and exit 2."""
    from tfd_fast import cli
    from tfd_fast.report import paper as paper_job

    assert cli.main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "tfd run studies/" in err
    assert (
        paper_job.main(["--studies", str(tmp_path / "none"), "--out", str(tmp_path / "out"), "--no-design"])
        == 2
    )
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("paper: error: ")


def test_tfd_plot_command(tmp_path):
    import subprocess
    import sys

    study = tmp_path / "s.yaml"
    study.write_text(
        "study: s\nmodel: one_dof\nmethod: [ti, hbm]\n"
        "params: {m: 1, c: 0.01, k: 0.9, f0: 1, kd: 0.1, mu_n0: [0.5, 2], mu_gamma: 0.1,\n"
        "         omega: {start: 0.9, stop: 1.1, num: 9}}\n"
        "plot: {x: omega, panels: [amp, e_friction], curves: mu_n0, split: method}\n"
    )

    def tfd(*args):
        return subprocess.run(
            [sys.executable, "-m", "tfd_fast.cli", *map(str, args)],
            capture_output=True,
            text=True,
            cwd=tmp_path,
            timeout=300,
        )

    assert tfd("run", study, "--out", tmp_path / "out", "--quiet").returncode == 0
    p = tfd("plot", tmp_path / "out" / "s.parquet", "--out", tmp_path / "fig.svg")
    assert p.returncode == 0, p.stderr
    svg = (tmp_path / "fig.svg").read_text()
    assert "mu N_0" in svg or "0.5" in svg
    # a plot section naming a column no table has stops the run before any work, one line
    study.write_text(study.read_text().replace("e_friction", "energy"))
    p = tfd("run", study, "--out", tmp_path / "out2", "--quiet")
    assert p.returncode == 2 and "plot.panels" in p.stderr and "energy" in p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "out2").exists()


NO_PLOT_SECTION = """\
study: s
model: one_dof
method: [ti, hbm]
params: {m: 1, c: 0.01, k: 0.9, f0: 1, kd: 0.1, mu_gamma: 0.1,
         omega: {start: 0.9, stop: 1.1, num: 7}}
cases:
  - {name: light, mu_n0: 0.5}
  - {name: heavy, mu_n0: 2.0}
solver: {sweep: both}
"""


def _drawn(ax):
    return [line for line in ax.get_lines() if len(line.get_xdata()) > 1]


def test_plot_without_a_plot_section_gives_each_line_of_the_table_its_own_line(tmp_path):
    import matplotlib.pyplot as plt
    import numpy as np

    from tfd_fast.report import plots
    from tfd_fast.run import runner
    from tfd_fast.studies import study as st

    path = tmp_path / "s.yaml"
    path.write_text(NO_PLOT_SECTION)
    table = runner.run(st.load(path), tmp_path / "out", jobs=1).table
    fig = plots.figure(table)
    lines = _drawn(fig.axes[0])
    assert len(lines) == 2 * 2 * 2  # cases x methods x sweep directions
    labels = {line.get_label() for line in lines}
    assert len(labels) == 8 and all("sweep = " in lab and "method = " in lab for lab in labels)
    for line in lines:  # no zig-zag: each line runs once along omega
        assert np.all(np.diff(line.get_xdata()) > 0)
    plt.close(fig)
    # a plot section that names fewer curves than the table has lines: still no zig-zag
    path.write_text(NO_PLOT_SECTION + "plot: {curves: case}\n")
    table = runner.run(st.load(path), tmp_path / "out2", jobs=1).table
    fig = plots.figure(table)
    lines = _drawn(fig.axes[0])
    assert len(lines) == 8 and all(np.all(np.diff(line.get_xdata()) > 0) for line in lines)
    assert {line.get_label() for line in lines if not line.get_label().startswith("_")} == {"light", "heavy"}
    plt.close(fig)
