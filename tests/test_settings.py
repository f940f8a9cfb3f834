"""Solver settings (issue 16): frozen dataclasses checked in one place (tfd_fast.solvers.settings), taken
as settings= or keywords by the solvers, and built by the study parsers, so that a bad value
gives the same reason in Python and (one line, exit 2) from the CLI."""

import dataclasses
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from conftest import one_dof

import tfd_fast as tfd
from tfd_fast.schema import DEFAULT_HBM, DEFAULT_MODE, DEFAULT_SOLVER, MAX_HARMONICS
from tfd_fast.solvers.settings import HBMSettings, ModeSettings, SettingError, TISettings, check_harmonics
from tfd_fast.studies import design as design_study
from tfd_fast.studies import study as st

TI_STUDY = """\
study: s
model: one_dof
method: {method}
params: {{m: 1.0, c: 0.01, k: 0.9, f0: 1.0, kd: 0.1, mu_n0: 1.0, mu_gamma: 0.1,
         omega: [0.95, 1.0]}}
solver: {{{solver}}}
"""
DESIGN_STUDY = """\
study: opt
model: one_dof
method: {method}
params: {{m: 1.0, c: 0.01, k: 0.9, f0: 1.0, kd: 0.1, mu_n0: 1.0, mu_gamma: 0.1}}
solver: {{{solver}}}
optimize: {{omega: [0.85, 1.15], vary: {{mu_n0: [0.3, 3.0]}}, grid: 5}}
"""


def test_defaults_are_the_schema_defaults():
    assert TISettings().as_dict() == DEFAULT_SOLVER
    assert HBMSettings().as_dict() == DEFAULT_HBM
    assert ModeSettings().as_dict() == DEFAULT_MODE


def test_settings_are_frozen_and_normalised():
    s = TISettings(steps_per_period=np.int64(128), tol=np.float32(1e-6))
    assert type(s.steps_per_period) is int and type(s.tol) is float and s.steps_per_period == 128
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.tol = 1e-9
    assert HBMSettings(condense=np.bool_(True)).condense is True


# (settings class, the study method and key, the setting, a bad value, the reason)
BAD = [
    (TISettings, "ti", "tol", "tol", 0.0, "must be in (0, 1), got 0.0"),
    (TISettings, "ti", "tol", "tol", 1.5, "must be in (0, 1), got 1.5"),
    (TISettings, "ti", "steps_per_period", "steps_per_period", 4, "must be >= 8, got 4"),
    (TISettings, "ti", "steps_per_period", "steps_per_period", 64.0, "expected an integer, got 64.0"),
    (TISettings, "ti", "max_periods", "max_periods", 0, "must be >= 1, got 0"),
    (TISettings, "ti", "warmup", "warmup", -1, "must be >= 0, got -1"),
    (TISettings, "ti", "warmup", "warmup", True, "expected an integer, got True"),
    (HBMSettings, "hbm", "hbm_tol", "tol", 2.0, "must be in (0, 1), got 2.0"),
]


@pytest.mark.parametrize("kind,method,study_key,key,value,reason", BAD, ids=[f"{b[3]}={b[4]!r}" for b in BAD])
def test_one_reason_in_the_api_and_the_study(tmp_path, kind, method, study_key, key, value, reason):
    """The same SettingError from the dataclass, from the solver's keyword, from settings=,
    and as the study's StudyError on solver.<key>."""
    with pytest.raises(SettingError) as direct:
        kind(**{key: value})
    assert direct.value.key == key and direct.value.reason == reason
    solve = tfd.steady_state if kind is TISettings else tfd.hbm
    with pytest.raises(SettingError) as api:
        solve(one_dof(), 0.97, **{key: value})
    assert str(api.value) == f"{key}: {reason}"
    path = tmp_path / "s.yaml"
    path.write_text(TI_STUDY.format(method=method, solver=f"{study_key}: {value}"))
    with pytest.raises(st.StudyError) as parsed:
        st.load(path)
    assert parsed.value.key == f"solver.{study_key}" and parsed.value.reason == reason
    assert isinstance(api.value, ValueError)  # a bad value: ValueError, as before


def test_cli_refuses_a_bad_setting_in_one_line(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(TI_STUDY.format(method="ti", solver="steps_per_period: 4"))
    p = subprocess.run(
        [sys.executable, "-m", "tfd_fast.cli", "run", str(path), "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        timeout=300,
    )
    lines = [line for line in (p.stdout + p.stderr).splitlines() if line.strip()]
    assert p.returncode == 2 and len(lines) == 1 and "Traceback" not in p.stderr
    assert "solver.steps_per_period: must be >= 8, got 4" in lines[0]


def test_harmonics_have_one_check():
    """hbm, nonlinear_mode and the study parser refuse the same harmonic counts."""
    assert check_harmonics(np.int32(3)) == 3
    for bad, reason in (
        (0, "must be >= 1"),
        (MAX_HARMONICS + 1, f"at most {MAX_HARMONICS}"),
        (2.0, "expected an integer"),
    ):
        for call in (
            lambda: tfd.hbm(one_dof(), 0.97, harmonics=bad),
            lambda: tfd.nonlinear_mode(one_dof(), [1.0], harmonics=bad),
            lambda: st._parse_solver("s.yaml", {"harmonics": bad}, ["hbm"]),
        ):
            with pytest.raises(ValueError, match=reason):
                call()


def test_settings_object_and_keywords_agree():
    """settings= gives what the same keywords give; keywords override the object's fields."""
    m = one_dof(mu_n0=0.5)
    kw = tfd.steady_state(m, 0.97, steps_per_period=64, tol=1e-9)
    obj = tfd.steady_state(m, 0.97, settings=TISettings(steps_per_period=64, tol=1e-9))
    over = tfd.steady_state(m, 0.97, settings=TISettings(steps_per_period=64), tol=1e-9)
    assert kw.amp == obj.amp == over.amp and kw.periods == obj.periods == over.periods
    loose = tfd.steady_state(m, 0.97, settings=TISettings(steps_per_period=64, tol=1e-3))
    assert loose.periods < kw.periods  # the object's tol is used, not the default
    h_kw = tfd.hbm(m, 0.97, harmonics=3, max_iter=1)
    h_obj = tfd.hbm(m, 0.97, harmonics=3, settings=HBMSettings(max_iter=1))
    assert h_kw.periods == h_obj.periods == 1 and h_kw.amp == h_obj.amp
    sw = tfd.hbm_sweep(m, [0.96, 0.97], harmonics=3, settings=HBMSettings(tol=1e-12))
    assert [r.amp for r in sw][1] == pytest.approx(tfd.hbm(m, 0.97, harmonics=3).amp, rel=1e-9)


def test_settings_of_the_wrong_kind_or_name_raise():
    with pytest.raises(TypeError, match="settings must be a TISettings"):
        tfd.steady_state(one_dof(), 0.97, settings=HBMSettings())
    with pytest.raises(TypeError, match="settings must be a HBMSettings"):
        tfd.hbm(one_dof(), 0.97, settings={"tol": 1e-9})
    with pytest.raises(TypeError, match="unknown solver setting"):
        tfd.sweep(one_dof(), [0.97], max_iter=3)
    with pytest.raises(TypeError, match="unknown hbm setting"):
        tfd.hbm_branch(one_dof(), 0.9, 1.0, warmup=3)
    with pytest.raises(TypeError, match="unknown nonlinear_mode setting"):
        tfd.nonlinear_mode(one_dof(), [1.0], steps_per_period=64)


def test_the_study_holds_the_checked_settings(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(
        TI_STUDY.format(method="[ti, hbm]", solver="tol: 1.0e-9, steps_per_period: 128, hbm_tol: 1.0e-11")
    )
    s = st.load(path)
    assert s.solver == TISettings(tol=1e-9, steps_per_period=128).as_dict()
    assert s.hbm == {"harmonics": 1, "tol": HBMSettings(tol=1e-11).tol}


@pytest.mark.parametrize(
    "method,solver,key,reason",
    [
        ("ti", "steps_per_period: 4", "solver.steps_per_period", "must be >= 8, got 4"),
        ("hbm", "hbm_tol: 0.0", "solver.hbm_tol", "must be in (0, 1), got 0.0"),
        ("hbm", "harmonics: 101", "solver.harmonics", "at most 100"),
        ("hbm", "max_periods: 0", "solver.max_periods", "must be >= 1, got 0"),
    ],
)
def test_design_studies_use_the_same_checks(tmp_path, method, solver, key, reason):
    """A design study's solver: is checked by the same classes, for either method (a setting
    of the other method is checked, not passed on)."""
    path = tmp_path / "opt.yaml"
    path.write_text(textwrap.dedent(DESIGN_STUDY.format(method=method, solver=solver)))
    with pytest.raises(st.StudyError) as e:
        design_study.load(path)
    assert e.value.key == key and reason in e.value.reason


def test_design_study_passes_only_its_method_settings(tmp_path):
    path = tmp_path / "opt.yaml"
    path.write_text(
        DESIGN_STUDY.format(
            method="hbm", solver="harmonics: 3, hbm_tol: 1.0e-11, tol: 1.0e-7, steps_per_period: 64"
        )
    )
    d = design_study.load(path)
    assert d.harmonics == 3 and d.solver == {"tol": 1e-11}


def test_peak_refinement_reads_tol_from_settings_too():
    """peak tightens tol to REFINE_TOL for its refinement, but keeps a tighter tol of the
    caller's, given as a keyword or inside settings=."""
    from tfd_fast.design.peak import REFINE_TOL, _refine

    assert _refine({}, "ti")["tol"] == REFINE_TOL["ti"]
    assert _refine({"tol": 1e-13}, "ti")["tol"] == 1e-13
    assert _refine({"settings": TISettings(tol=1e-13)}, "ti")["tol"] == 1e-13
    assert _refine({"settings": HBMSettings(tol=1e-6)}, "hbm")["tol"] == REFINE_TOL["hbm"]
