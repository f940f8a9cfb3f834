"""Every refusal of the study parser, one mutation of a valid study each (issue 24: about 34
error branches ran in no test): the key the message names and the reason, in one line."""

import pytest

from tfd_fast.errors import StudyError
from tfd_fast.studies import study as st

BASE = """study: s
model: one_dof
method: ti
params: {m: 1.0, c: 0.01, k: 0.9, f0: 1.0, kd: 0.1, mu_n0: 1.0, mu_gamma: 0.1, omega: [0.9, 1.0]}
"""
NO_LOAD = BASE.replace(" mu_n0: 1.0,", "")
TUNABLE = BASE.replace("one_dof", "tunable").replace("mu_gamma: 0.1,", "mu_gamma: 0.1, kd1: 0.01, md: 0.1,")


def _with(text, extra):
    return text + extra


CASES = [
    # top level
    ("[1, 2]\n", None, "is a mapping with keys"),
    (BASE.replace("model: one_dof\n", ""), "model", "missing"),
    (BASE.replace("study: s", "study: a/b"), "study", "must be a plain name"),
    (_with(BASE, "description: 3\n"), "description", "expected text"),
    (_with(BASE, "optimize: {mu_n0: [0.1, 5.0]}\n"), "optimize", "a design study: run it with `tfd optimize"),
    # method
    (BASE.replace("method: ti", "method: 5"), "method", "expected ti, hbm or a list of them"),
    (BASE.replace("method: ti", "method: []"), "method", "expected ti, hbm or a list of them"),
    (BASE.replace("method: ti", "method: [ti, ti]"), "method", "a method is listed twice"),
    (BASE.replace("method: ti", "method: [ti, mode]"), "method", "cannot share a study"),
    # params and their values
    (BASE.replace("params: {", "params: [").replace("1.0]}", "1.0]]"), "params", "expected a mapping"),
    (BASE.replace("mu_n0: 1.0", "mu_n0: []"), "params.mu_n0", "an empty list gives no grid"),
    (BASE.replace("omega: [0.9, 1.0]", "omega: {start: 0.9}"), "params.omega", "a range needs"),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 0.9, stop: 1.0, step: 0.1, num: 3}"),
        "params.omega",
        "exactly one of 'step' or 'num'",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 0.9, stop: 1.0, stride: 0.1}"),
        "params.omega.stride",
        "unknown range key",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 0.9, stop: 1.0, num: 0}"),
        "params.omega.num",
        "must be an integer >= 1",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 1.0, stop: 0.9, num: 3}"),
        "params.omega",
        "empty range",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 1.0, stop: 0.9, step: 0.01}"),
        "params.omega",
        "empty range",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 0.9, stop: 1.0, step: -0.01}"),
        "params.omega.step",
        "must be > 0",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 0.9, stop: 1.0, step: 1.0e-15}"),
        "params.omega.step",
        "must be >=",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 0.9, stop: 0.9000000000000001, num: 3}"),
        "params.omega",
        "are not distinct",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 0.9, stop: 1.0, num: 1, log: true}"),
        "params.omega.num",
        "must be an integer >= 2",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 0.9, stop: 1.0, step: 0.1, log: true}"),
        "params.omega",
        "a log range is",
    ),
    (
        BASE.replace("omega: [0.9, 1.0]", "omega: {start: 1.0, stop: 0.9, num: 3, log: true}"),
        "params.omega",
        "0 < start < stop",
    ),
    (BASE.replace("c: 0.01", "c: {tune: 1.0}"), "params.c", "only md can be tuned"),
    (TUNABLE.replace("md: 0.1", "md: {tune: []}"), "params.md.tune", "an empty list gives no grid"),
    (TUNABLE.replace("md: 0.1", "md: {tune: -1.0}"), "params.md.tune", "a tuning frequency must be > 0"),
    (TUNABLE.replace("md: 0.1", "md: {tune: 1.0, by: 2}"), "params.md", "a tuned mass is written"),
    # cases
    (_with(NO_LOAD, "cases: []\n"), "cases", "expected a non-empty list of cases"),
    (_with(NO_LOAD, "cases: [5]\n"), "cases[0]", "each case is a mapping with a 'name'"),
    (
        _with(NO_LOAD, "cases: [{name: a, mu_n0: 1.0}, {name: a, mu_n0: 2.0}]\n"),
        "cases[1].name",
        "is used twice",
    ),
    (
        _with(
            NO_LOAD.replace(" c: 0.01,", ""),
            "cases: [{name: a, mu_n0: 1.0, c: 0.01}, {name: b, mu_n0: 2.0}]\n",
        ),
        "cases[1]",
        "every case must set the same parameters",
    ),
    (_with(BASE, "cases: [{name: a, mu_n0: 2.0}]\n"), "cases[0].mu_n0", "set in params too"),
    (
        _with(NO_LOAD, "cases: [{name: a, mu_n0: [1.0, 2.0]}]\n"),
        "cases[0].mu_n0",
        "a case holds single values, not axes",
    ),
    # solver
    (_with(BASE, "solver: 5\n"), "solver", "expected a mapping"),
    (_with(BASE, "solver: {harmonics: 3}\n"), "solver.harmonics", "only method hbm or mode reads it"),
    # plot
    (_with(BASE, "plot: 5\n"), "plot", "expected a mapping"),
    (_with(BASE, "plot: {colour: red}\n"), "plot.colour", "unknown plot key"),
    (_with(BASE, "plot: {x: nosuch}\n"), "plot.x", "no column 'nosuch'"),
    (_with(BASE, "plot: {curves: nosuch}\n"), "plot.curves", "no column 'nosuch'"),
    (_with(BASE, "plot: {panels: [nosuch]}\n"), "plot.panels", "no column 'nosuch'"),
    (
        _with(BASE, "plot: {difference: [1.0]}\n"),
        "plot.difference",
        "expected two values of the split column",
    ),
    (_with(BASE, "plot: {fine: curve}\n"), "plot.fine", "the only fine curve is 'branch'"),
    # history
    (_with(BASE, "history: 5\n"), "history", "expected {periods: <int>, every: <int>}"),
    (_with(BASE, "history: {periods: 0, every: 1}\n"), "history.periods", "must be an integer >= 1"),
]


@pytest.mark.parametrize("text,key,reason", CASES, ids=[f"{k}:{r[:28]}" for _, k, r in CASES])
def test_a_bad_study_is_refused_naming_its_key(tmp_path, text, key, reason):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(StudyError) as e:
        st.load(path)
    assert e.value.key == key and reason in e.value.reason and "\n" not in str(e.value)


def test_a_study_file_that_is_not_there_or_not_yaml(tmp_path):
    with pytest.raises(StudyError, match="no such file"):
        st.load(tmp_path / "none.yaml")
    (tmp_path / "bad.yaml").write_text("study: s\nparams: {m: [1.0\n")
    with pytest.raises(StudyError, match=r"YAML syntax error at line \d+, column \d+"):
        st.load(tmp_path / "bad.yaml")
    (tmp_path / "twice.yaml").write_text(BASE + "model: tunable\n")
    with pytest.raises(StudyError, match="given twice, at line 2 and line 5"):
        st.load(tmp_path / "twice.yaml")
    (tmp_path / "folder.yaml").mkdir()
    with pytest.raises(StudyError, match="cannot read"):
        st.load(tmp_path / "folder.yaml")
