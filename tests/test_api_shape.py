"""One shape of API (issue 16): direction, harmonics and the solver settings are keyword-only
with the same names across sweep, hbm, hbm_sweep, hbm_branch, nonlinear_mode, peak; fields
that do not apply are None; a seed of the wrong kind raises instead of restarting from rest."""

import inspect

import numpy as np
import pytest
from conftest import one_dof, tunable

import tfd_fast as tfd

OMEGAS = [0.95, 0.97, 0.99]


@pytest.mark.parametrize(
    "call",
    [
        lambda: tfd.hbm_sweep(one_dof(), OMEGAS, "down"),  # "down" is not harmonics
        lambda: tfd.hbm_sweep(one_dof(), OMEGAS, 3),
        lambda: tfd.hbm(one_dof(), 0.97, 3),
        lambda: tfd.hbm_branch(one_dof(), 0.9, 1.0, 3),
        lambda: tfd.sweep(one_dof(), OMEGAS, "down"),
        lambda: tfd.nonlinear_mode(one_dof(), [1.0, 2.0], 3),
        lambda: tfd.peak(one_dof(), (0.9, 1.1), "hbm", 3),
    ],
    ids=[
        "hbm_sweep_direction",
        "hbm_sweep_harmonics",
        "hbm",
        "hbm_branch",
        "sweep",
        "nonlinear_mode",
        "peak",
    ],
)
def test_direction_and_harmonics_are_keyword_only(call):
    with pytest.raises(TypeError, match="positional argument"):
        call()


def test_the_same_names_mean_the_same_thing():
    """direction and harmonics are keyword-only wherever they appear in the public API."""
    from tfd_fast.design.optimize import design_chart

    for f in (
        tfd.sweep,
        tfd.hbm,
        tfd.hbm_sweep,
        tfd.hbm_branch,
        tfd.nonlinear_mode,
        tfd.peak,
        tfd.optimize,
        design_chart,
    ):
        params = inspect.signature(f).parameters
        for key in ("direction", "harmonics", "init", "mode"):
            if key in params:
                assert params[key].kind is inspect.Parameter.KEYWORD_ONLY, (f.__name__, key)
    assert inspect.signature(tfd.sweep).parameters["direction"].default == "up"
    assert inspect.signature(tfd.hbm_sweep).parameters["direction"].default == "up"


def test_keywords_give_the_same_down_sweep():
    """hbm_sweep(..., direction="down") visits omegas in decreasing order, as sweep does."""
    down = tfd.hbm_sweep(one_dof(), OMEGAS, direction="down", harmonics=1)
    assert [r.omega for r in down] == OMEGAS[::-1]
    assert all(r.sweep == "down" for r in down)
    ti = tfd.sweep(one_dof(), OMEGAS, direction="down", steps_per_period=64)
    assert [r.omega for r in ti] == OMEGAS[::-1]


def test_hbm_result_has_no_placeholder_joint_state():
    """An HBM result has no time-integrated joint state at phase 0: joint_state is None."""
    r = tfd.hbm(one_dof(), 0.97, harmonics=3)
    assert r.converged and r.joint_state is None and r.joint_states is None


def test_hbm_seed_to_time_integration_raises():
    """An HBM result given as init to steady_state, sweep or time_history raises a TypeError
    that says why (it used to restart from rest without a word)."""
    seed = tfd.hbm(one_dof(), 0.97, harmonics=3)
    with pytest.raises(TypeError, match="time-integration result"):
        tfd.steady_state(one_dof(), 0.97, init=seed)
    with pytest.raises(TypeError, match="time-integration result"):
        tfd.sweep(one_dof(), OMEGAS, init=seed)
    with pytest.raises(TypeError, match="time-integration result"):
        tfd.time_history(one_dof(), 0.97, 2, init=seed)


def test_seed_of_another_model_raises():
    """A TI result of a one-DOF model seeding a tunable model (other state size) raises."""
    seed = tfd.steady_state(one_dof(), 0.97, steps_per_period=64)
    with pytest.raises(ValueError, match="another model"):
        tfd.steady_state(tunable(), 0.97, init=seed, steps_per_period=64)


def test_a_good_seed_is_still_used():
    """A TI seed of the same model is taken (no warm-up: fewer periods than from rest)."""
    cold = tfd.steady_state(one_dof(), 0.97, steps_per_period=64)
    warm = tfd.steady_state(one_dof(), 0.97, init=cold, steps_per_period=64)
    assert warm.converged and warm.periods < cold.periods
    assert warm.amp == pytest.approx(cold.amp, rel=1e-6)
    with pytest.raises(TypeError, match="result of hbm"):
        tfd.hbm(one_dof(), 0.97, harmonics=1, init=cold)
    assert np.isfinite(warm.amp)


def test_fields_that_do_not_apply_are_none():
    """None where a field does not apply (not 0 or a placeholder): amp_tuner, offset_tuner
    without a tuner (OneDof, Structure) in TI and HBM; harmonics of TI; steps_per_period of
    HBM, and floquet and stable of HBM without stability. A Tunable keeps its tuner values, TI
    keeps a float floquet (NaN only where it applies but no Jacobian was made)."""
    structure = one_dof().to_structure()
    for model in (one_dof(), structure):
        ti = tfd.steady_state(model, 0.97, steps_per_period=64)
        hb = tfd.hbm(model, 0.97, harmonics=3)
        assert ti.converged and hb.converged
        assert ti.amp_tuner is ti.offset_tuner is hb.amp_tuner is hb.offset_tuner is None
        assert ti.harmonics is None and isinstance(ti.steps_per_period, int)
        assert isinstance(ti.floquet, float)
        assert hb.steps_per_period is None and hb.harmonics == 3
        assert hb.floquet is None and hb.stable is None and ti.stable is True
        judged = tfd.hbm(model, 0.97, harmonics=3, stability=True)
        assert isinstance(judged.floquet, float) and judged.stable is True and judged.amp == hb.amp
    tun = tunable()
    ti, hb = tfd.steady_state(tun, 0.95, steps_per_period=64), tfd.hbm(tun, 0.95, harmonics=3)
    assert ti.amp_tuner == ti.amps[1] > 0 and hb.amp_tuner == hb.amps[1] > 0
    assert ti.offset_tuner == ti.offsets[1] and hb.offset_tuner == hb.offsets[1]


def test_time_integration_seed_to_hbm_raises():
    """A TI result (or anything but an HBM result) as init to hbm or hbm_sweep: TypeError."""
    ti = tfd.steady_state(one_dof(), 0.97, steps_per_period=64)
    for call in (
        lambda s: tfd.hbm(one_dof(), 0.97, harmonics=3, init=s),
        lambda s: tfd.hbm_sweep(one_dof(), OMEGAS, harmonics=3, init=s),
    ):
        with pytest.raises(TypeError, match="got a ti result"):
            call(ti)
        with pytest.raises(TypeError, match="got ndarray"):
            call(ti.state)


def test_hbm_seed_of_another_model_or_harmonic_count_raises():
    """An HBM seed with other harmonics or another model's unknowns raises ValueError (it used
    to be dropped without a word); a seed of the same model and harmonics is taken."""
    h3 = tfd.hbm(one_dof(), 0.97, harmonics=3)
    with pytest.raises(ValueError, match="another model or harmonic count"):
        tfd.hbm(one_dof(), 0.97, harmonics=5, init=h3)
    with pytest.raises(ValueError, match="another model or harmonic count"):
        tfd.hbm_sweep(tunable(), OMEGAS, harmonics=3, init=h3)
    again = tfd.hbm(one_dof(), 0.97, harmonics=3, init=h3)
    assert again.converged and again.periods <= 1 and again.amp == pytest.approx(h3.amp, rel=1e-9)


def test_nonlinear_mode_takes_no_seed():
    """nonlinear_mode continues from the linear mode; it has no init to give a wrong seed."""
    assert "init" not in inspect.signature(tfd.nonlinear_mode).parameters
    with pytest.raises(TypeError, match="unknown nonlinear_mode setting"):
        tfd.nonlinear_mode(one_dof(), [1.0], init=tfd.hbm(one_dof(), 0.97))


def test_one_result_vocabulary():
    """Every solver's result says how it ended (status, message: one, or one per point of a
    nonlinear mode), and a result of many points gives a table (to_frame) whose rows are its
    points with the same names as a SteadyState."""
    model = one_dof(mu_n0=1.0)
    single = [
        tfd.steady_state(model, 0.98),
        tfd.hbm(model, 0.98),
        tfd.peak(model, (0.9, 1.1)),
        tfd.hbm_branch(model, 0.9, 1.05),
    ]
    for r in single:
        assert isinstance(r.status, str) and r.status == "ok", type(r).__name__
        assert isinstance(r.message, str) and r.message, type(r).__name__
    many = [single[3], tfd.nonlinear_mode(model, [0.5, 1.0])]
    assert many[1].status == ("ok", "ok") and all(many[1].message)
    branch, mode = (r.to_frame() for r in many)
    assert len(branch) == len(many[0].points) and {"omega", "amp", "status", "message"} <= set(branch)
    assert list(branch.amp) == [p.amp for p in many[0].points]
    assert len(mode) == 2 and {"omega", "damping_ratio", "status", "message"} <= set(mode)
    assert list(mode.status) == ["ok", "ok"] and list(branch.status) == ["ok"] * len(branch)
    peaks = single[2].to_frame()
    assert list(peaks.omega) == [p.omega for p in single[2].peaks]
