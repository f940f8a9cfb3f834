"""`tfd show` summarises a table of every study kind in studies/ (issue 24: it failed with a
KeyError on the structure tables): a grid, a time history, nonlinear modes, a structure study
(examples and the FE beam), each from its study in studies/ reduced to a few points. The design
studies' tables are shown in tests/test_design_study.py."""

import re
from pathlib import Path

import pytest

from tfd_fast import cli
from tfd_fast.run import runner
from tfd_fast.studies import study as st

ROOT = Path(__file__).resolve().parents[1]
# each study's text, reduced: fewer frequencies, periods or amplitudes
REDUCED = {
    "fig04": lambda t: t.replace("step: 0.01}", "step: 0.04}"),
    "fig10": lambda t: t.replace("periods: 200", "periods: 5").replace(
        "cycles: [1, 5, 20, 50, 200]", "cycles: [1, 5]"
    ),
    "fig04_modes": lambda t: t.replace("num: 81", "num: 5"),
    "fe_beam": lambda t: t.replace("step: 1.0}", "step: 20.0}"),
    "blade_tip_damper": lambda t: re.sub(r"step: 0\.00(25|5)", "step: 0.05", t).replace(
        "step: 0.01}", "step: 0.05}"
    ),
}


@pytest.mark.parametrize("name", sorted(REDUCED))
def test_show_summarises_every_kind_of_table(name, tmp_path, capsys):
    path = tmp_path / f"{name}.yaml"
    path.write_text(REDUCED[name]((ROOT / "studies" / f"{name}.yaml").read_text()))
    table = runner.run(st.load(path), tmp_path / "out", jobs=1).table
    capsys.readouterr()
    assert cli.main(["show", str(table)]) == 0
    out = capsys.readouterr()
    assert re.search(r"\d+ rows", out.out) and "Traceback" not in out.err, (out.out, out.err)
