"""Study files: the grid they describe, and every kind of bad input refused by `tfd run` before
any work, with one line naming the file and the key, exit status 2, no traceback, no table."""

import math
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml
from conftest import write

from tfd_fast.schema import MAX_HARMONICS
from tfd_fast.studies import study as st

GOOD = """\
study: s
model: tunable
method: ti
params:
  m: 1.0
  c: 0.1
  k: 0.9
  f0: 1.0
  kd: 0.05
  kd1: 0.05
  md: 0.111
  mu_n0: [0.5, 2.0]
  mu_gamma: 0.01
  omega: {start: 0.9, stop: 1.0, step: 0.05}
"""


def test_grid_is_the_product_of_the_axes(tmp_path):
    s = st.load(write(tmp_path, GOOD))
    assert s.omega == (0.9, 0.95, 1.0)  # stop included when on the grid
    assert s.n_lines == 2 and s.n_points == 6
    assert [s.line(i).params["mu_n0"] for i in range(2)] == [0.5, 2.0]


def test_ranges_by_num_and_sweep_both(tmp_path):
    text = GOOD.replace("{start: 0.9, stop: 1.0, step: 0.05}", "{start: 0.9, stop: 1.0, num: 5}")
    text += "solver: {sweep: both, steps_per_period: 128}\n"
    s = st.load(write(tmp_path, text))
    assert s.omega == pytest.approx((0.9, 0.925, 0.95, 0.975, 1.0))
    assert s.sweeps == ("up", "down") and s.n_lines == 4
    assert s.solver["steps_per_period"] == 128
    assert {s.line(i).sweep for i in range(4)} == {"up", "down"}


def test_cases_and_tuned_mass(tmp_path):
    text = GOOD.replace("  kd1: 0.05\n  md: 0.111\n", "  md: {tune: omega_b}\n")
    text += textwrap.dedent("""\
        cases:
          - {name: soft, kd1: 0.01}
          - {name: stiff, kd1: 0.2}
        """)
    s = st.load(write(tmp_path, text))
    assert s.n_lines == 4
    lines = [s.line(i) for i in range(4)]
    assert {line.case for line in lines} == {"soft", "stiff"}
    for line in lines:
        p = line.params
        # paper Eq. 4: omega_d = sqrt((kd1 + kd)/md) lands on omega_b = sqrt(k/m)
        assert math.sqrt((p["kd1"] + p["kd"]) / p["md"]) == pytest.approx(math.sqrt(0.9 / 1.0))


def test_tune_to_a_number(tmp_path):
    text = GOOD.replace("md: 0.111", "md: {tune: 1.2}")
    p = st.load(write(tmp_path, text)).line(0).params
    assert p["md"] == pytest.approx(0.1 / 1.2**2)


BAD = [
    ("unknown_key", GOOD + "colour: blue\n", "colour", "unknown key"),
    ("near_name", GOOD.replace("method: ti", "metod: ti"), "metod", "did you mean 'method'"),
    ("unknown_model", GOOD.replace("model: tunable", "model: three_dof"), "model", "unknown model"),
    ("missing_param", GOOD.replace("  c: 0.1\n", ""), "params.c", "missing"),
    ("string_number", GOOD.replace("m: 1.0", "m: heavy"), "params.m", "expected a number"),
    ("nan", GOOD.replace("f0: 1.0", "f0: .nan"), "params.f0", "finite"),
    ("infinity", GOOD.replace("f0: 1.0", "f0: .inf"), "params.f0", "finite"),
    ("negative_mass", GOOD.replace("m: 1.0", "m: -1.0"), "params.m", "m must be > 0"),
    ("coupling_too_big", GOOD.replace("mu_gamma: 0.01", "mu_gamma: 1.0"), "params.mu_gamma", "< 1"),
    ("zero_step", GOOD.replace("step: 0.05", "step: 0.0"), "params.omega.step", "> 0"),
    ("empty_range", GOOD.replace("start: 0.9, stop: 1.0", "start: 1.2, stop: 1.0"), "params.omega", "empty"),
    ("tunable_without_md", GOOD.replace("  md: 0.111\n", ""), "params.md", "missing"),
    ("tunable_without_kd1", GOOD.replace("  kd1: 0.05\n", ""), "params.kd1", "missing"),
    (
        "one_dof_with_tuner",
        GOOD.replace("model: tunable", "model: one_dof"),
        "params.kd1",
        "one_dof has no tuner",
    ),
    ("bad_sweep", GOOD + "solver: {sweep: sideways}\n", "solver.sweep", "up, down or both"),
    ("unknown_solver", GOOD + "solver: {tolerance: 1.0e-9}\n", "solver.tolerance", "did you mean 'tol'"),
    ("negative_omega", GOOD.replace("start: 0.9", "start: -0.1"), "params.omega", "> 0"),
    ("unknown_method", GOOD.replace("method: ti", "method: rk4"), "method", "unknown method"),
    ("bad_list_item", GOOD.replace("[0.5, 2.0]", "[0.5, two]"), "params.mu_n0[1]", "expected a number"),
]


def run_tfd(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "tfd_fast.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


@pytest.mark.parametrize("name,text,key,reason", BAD, ids=[b[0] for b in BAD])
def test_bad_study_is_refused_before_any_work(tmp_path, name, text, key, reason):
    path = write(tmp_path, text, f"{name}.yaml")
    with pytest.raises(st.StudyError) as err:
        st.load(path)
    assert err.value.key == key
    p = run_tfd("run", path, "--out", tmp_path / "out", cwd=tmp_path)
    lines = [line for line in (p.stdout + p.stderr).splitlines() if line.strip()]
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert len(lines) == 1, lines
    assert str(path) in lines[0] and key in lines[0] and reason in lines[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "text,reason", [(None, "no such file"), ("study: [unclosed\n", "YAML syntax error at line")]
)
def test_unreadable_study(tmp_path, text, reason):
    path = tmp_path / "broken.yaml"
    if text is not None:
        path.write_text(text)
    p = run_tfd("run", path, "--out", tmp_path / "out", cwd=tmp_path)
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert reason in p.stderr and str(path) in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "path",
    sorted(
        p.name
        for p in (Path(__file__).resolve().parents[1] / "studies").glob("*.yaml")
        if "optimize" not in yaml.safe_load(p.read_text())
    ),
)
def test_every_shipped_study_parses(path):
    """Each study in studies/ (the design studies, with an optimize: section, have their own
    parser) loads: a merge that makes a shipped study invalid (fig04_modes, fig11_modes with
    solver.harmonics) fails here."""
    st.load(Path(__file__).resolve().parents[1] / "studies" / path)


def test_parse_steps():
    """study.parse's named steps on their own: integer settings and their bounds, history
    defaults, the line axis taken out of the axes."""
    f = "s.yaml"
    assert st._solver_integer(f, "harmonics", 5) == 5
    for key, bad in (
        ("harmonics", 0),
        ("harmonics", MAX_HARMONICS + 1),
        ("steps_per_period", 7),
        ("max_periods", True),
        ("warmup", 1.5),
        ("chunk_points", 0),
        ("tol", 1.0),
    ):
        with pytest.raises(st.StudyError) as e:
            st._parse_solver(f, {key: bad}, ["ti", "hbm"])
        assert e.value.key == f"solver.{key}"
    assert st._parse_history(f, None, ["ti"], None) is None
    assert st._parse_history(f, {"every": 3}, ["ti"], None) == {"every": 3, "periods": 100}
    with pytest.raises(st.StudyError, match="time integration"):
        st._parse_history(f, {}, ["hbm"], None)
    axes = {"m": (1.0,), "omega": (0.9, 0.8, 0.9)}
    allowed = ("m", "omega")
    assert st._line_values(f, axes, [], allowed, None, False) == (0.8, 0.9)
    assert "omega" not in axes
    solver, sweeps, chunk, hbm = st._parse_solver(f, {"sweep": "both", "harmonics": 3}, ["ti", "hbm"])
    assert sweeps == ("up", "down") and hbm == {"harmonics": 3, "tol": 1e-8}
    assert solver == st.DEFAULT_SOLVER and chunk == st.DEFAULT_CHUNK_POINTS
