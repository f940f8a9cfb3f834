"""tfd.optimize: the optimum against a fine scan, robust statistics, parallel runs, bad input."""

import numpy as np
import pytest
from conftest import one_dof, tunable

import tfd_fast as tfd
from tfd_fast.design.optimize import DesignError, Robust, optimize, robust_statistic
from tfd_fast.design.peak import PeakError

FIG4_BAND = (0.85, 1.15)


def test_optimum_load_of_fig4_matches_a_fine_scan():
    model = one_dof(mu_gamma=0.1)
    o = optimize(model, {"mu_n0": (0.1, 5.0)}, omega=FIG4_BAND, method="hbm", harmonics=1)
    step = 0.01
    scan = np.arange(1.0, 1.5 + step / 2, step)
    peaks = [tfd.peak(one_dof(mu_gamma=0.1, mu_n0=mu), FIG4_BAND).amp for mu in scan]
    i = int(np.argmin(peaks))
    assert 0 < i < len(scan) - 1  # the scan brackets its minimum
    assert o.params["mu_n0"] == pytest.approx(scan[i], abs=step)
    assert o.peak_amp <= peaks[i] * (1 + 1e-9)  # no worse than the scan's best
    assert o.peak_amp >= min(peaks) - 1e-3 * peaks[i]
    assert o.cost == o.peak_amp and o.statistic == "peak"
    ev = o.evaluations
    assert len(ev) == o.n_evaluations and set(ev.stage) == {"grid", "brent"}
    assert (ev.status == "ok").all() and o.steady_states == ev.steady_states.sum()


def test_two_parameters_by_differential_evolution_seeded_from_a_grid():
    model = tunable(kd=0.09, kd1=0.01, mu_n0=1.0)
    o = optimize(
        model, {"mu_n0": (0.2, 3.0), "kd_split": (0.05, 0.5)}, omega=(0.6, 1.4), method="ti", tune="omega_b"
    )
    ev = o.evaluations
    assert {"grid", "evolution", "polish"} <= set(ev.stage)
    assert o.cost <= ev[ev.stage == "grid"].cost.min()
    best = ev.loc[ev.cost.idxmin()]
    # kd1 + kd held at 0.1 and the tuner tuned to omega_b at every evaluation
    assert best["model.kd1"] + best["model.kd"] == pytest.approx(0.1)
    assert best["model.md"] == pytest.approx(0.1 / 0.9)
    assert o.peak_amp == pytest.approx(
        tfd.peak(
            tfd.Tunable(**{k[6:]: best[k] for k in ev.columns if k.startswith("model.")}),
            (0.6, 1.4),
            method="ti",
        ).amp,
        rel=1e-9,
    )


def test_robust_statistics_are_reproducible_and_the_worst_case_is_no_better_than_nominal():
    model = one_dof(mu_gamma=0.1)
    robust = Robust(spread={"mu": ("uniform", 0.2)}, statistic="worst", samples=4, seed=3)
    kw = dict(omega=FIG4_BAND, robust=robust, grid=5)
    a = optimize(model, {"mu_n0": (0.3, 3.0)}, **kw)
    b = optimize(model, {"mu_n0": (0.3, 3.0)}, **kw, compare=False)
    cols = ["mu_n0", "scatter.mu", "peak_amp", "cost"]
    n = len(b.evaluations)
    assert a.evaluations[cols].iloc[:n].equals(b.evaluations[cols])
    other = Robust(spread={"mu": ("uniform", 0.2)}, samples=4, seed=4).factors()
    assert other != robust.factors() and other[0] == robust.factors()[0]
    # worst case >= nominal, for every design evaluated
    ev = a.evaluations
    nominal = ev[ev["sample"] == 0].set_index("design").peak_amp
    assert (ev.groupby("design").cost.first() >= nominal - 1e-12).all()
    cmp = a.comparison
    assert list(cmp.index) == ["nominal optimum", "robust optimum"]
    assert cmp.loc["nominal optimum", "under_scatter"] >= cmp.loc["nominal optimum", "peak_at_nominal"]
    assert cmp.loc["robust optimum", "peak_at_nominal"] >= a.nominal.peak_amp * (1 - 1e-6)
    assert cmp.loc["robust optimum", "under_scatter"] <= cmp.loc["nominal optimum", "under_scatter"] * (
        1 + 1e-6
    )
    # the scattered models: mu scales mu_n0 and mu_gamma together
    row = ev[ev["sample"] == 1].iloc[0]
    assert row["model.mu_gamma"] == pytest.approx(0.1 * row["scatter.mu"])
    assert row["model.mu_n0"] == pytest.approx(row["mu_n0"] * row["scatter.mu"])


def test_statistics_of_known_samples():
    amps, w = [2.0, 1.0, 3.0], [0.0, 0.5, 0.5]
    assert robust_statistic(amps, w, "worst") == 3.0
    assert robust_statistic(amps, w, "mean") == 2.0
    assert robust_statistic(amps, w, "mean+2std") == pytest.approx(2.0 + 2 * 1.0)
    assert np.isnan(robust_statistic([1.0, np.nan], [0, 1], "worst"))


def test_gauss_quadrature_samples_integrate_the_spread():
    r = Robust(spread={"mu_n0": ("normal", 0.1)}, sampler="gauss", samples=5)
    f = r.factors()
    assert f[0] == (0.0, {"mu_n0": 1.0}) and len(f) == 6
    w = np.array([x[0] for x in f[1:]])
    x = np.array([x[1]["mu_n0"] for x in f[1:]])
    assert w.sum() == pytest.approx(1.0) and w @ x == pytest.approx(1.0)
    assert w @ (x - 1) ** 2 == pytest.approx(0.1**2)


def test_parallel_evaluations_give_the_same_optimum():
    model = one_dof(mu_gamma=0.1)
    a = optimize(model, {"mu_n0": (0.3, 3.0)}, omega=FIG4_BAND, grid=5, jobs=1)
    b = optimize(model, {"mu_n0": (0.3, 3.0)}, omega=FIG4_BAND, grid=5, jobs=2)
    assert a.params == b.params and a.peak_amp == b.peak_amp


@pytest.mark.parametrize(
    "params, match",
    [
        ({"mu_n": (0.1, 5.0)}, "mu_n: unknown design parameter.*did you mean 'mu_n0'"),
        ({"mu_n0": (5.0, 0.1)}, "mu_n0: bounds reversed"),
        ({"mu_gamma": (0.5, 1.2)}, "mu_gamma: the bounds leave the physical range"),
        ({"kd": (-0.1, 0.1)}, "kd: the bounds leave the physical range"),
        ({"kd_split": (0.1, 0.5)}, "kd_split: unknown design parameter"),  # one_dof has no tuner
        ({"mu_n0": (0.1,)}, "mu_n0: bounds must be a pair"),
        ({}, "params"),
    ],
)
def test_bad_design_parameters_are_clear_errors(params, match):
    with pytest.raises(DesignError, match=match):
        optimize(one_dof(), params, omega=FIG4_BAND)


def test_bad_tunable_bounds_and_scatter_are_clear_errors():
    with pytest.raises(DesignError, match="kd_split: kd1's share"):
        optimize(tunable(), {"kd_split": (0.0, 1.5)}, omega=(0.6, 1.4))
    with pytest.raises(DesignError, match="robust.spread.mu: the scatter leaves"):
        optimize(
            one_dof(), {"mu_gamma": (0.5, 0.9)}, omega=FIG4_BAND, robust={"spread": {"mu": ("uniform", 0.2)}}
        )
    with pytest.raises(DesignError, match="robust.statistic"):
        Robust(spread={"mu": 0.2}, statistic="median")


def test_a_band_with_no_peak_anywhere_is_a_clear_error():
    with pytest.raises(PeakError, match="no design of the coarse grid has a located peak"):
        optimize(one_dof(), {"mu_n0": (0.5, 2.0)}, omega=(0.5, 0.8), grid=3)


def test_contact_parameters_of_a_structure_as_design_variables():
    from tfd_fast.system.examples import cantilever_blade

    s = cantilever_blade(dampers=("tip",))
    band = (0.8, 1.2)
    o = optimize(s, {"tip.mu_n0": (0.05, 2.0)}, omega=band, grid=7)
    step = 0.01
    scan = np.arange(0.6, 0.9 + step / 2, step)
    peaks = [tfd.peak(s.with_contact("tip", mu_n0=mu), band, trace="auto").amp for mu in scan]
    i = int(np.argmin(peaks))
    assert 0 < i < len(scan) - 1
    assert o.params["tip.mu_n0"] == pytest.approx(scan[i], abs=step)
    assert o.peak_amp <= peaks[i] * (1 + 1e-9)
    assert (o.evaluations["model.tip.mu_n0"] == o.evaluations["tip.mu_n0"]).all()
    with pytest.raises(DesignError, match="tip.mu_n: unknown design parameter"):
        optimize(s, {"tip.mu_n": (0.1, 1.0)}, omega=band)
    with pytest.raises(DesignError, match="tip.kd: the bounds leave the physical range"):
        optimize(s, {"tip.kd": (-0.1, 0.1)}, omega=band)


def test_design_chart_of_a_structure_is_the_located_peak_per_value():
    from tfd_fast.design.optimize import design_chart
    from tfd_fast.system.examples import cantilever_blade

    s = cantilever_blade(dampers=("tip",))
    chart = design_chart(s, "tip.mu_n0", [0.2, 0.7, 2.0], (0.8, 1.2))
    assert list(chart["tip.mu_n0"]) == [0.2, 0.7, 2.0] and (chart.status == "ok").all()
    for mu, amp in zip(chart["tip.mu_n0"], chart.peak_amp):
        ref = tfd.peak(s.with_contact("tip", mu_n0=mu), (0.8, 1.2), trace="auto")
        assert amp == pytest.approx(ref.amp, rel=1e-12)
    # the damper performance curve dips between a light and a stuck contact
    assert chart.peak_amp.iloc[1] < min(chart.peak_amp.iloc[0], chart.peak_amp.iloc[2])
