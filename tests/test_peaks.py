"""Located peaks of a table's curves (tfd_fast/peaks.py, by tfd.peak) against a dense grid around
them: the peak of a curve, not the largest value of a coarse grid."""

import numpy as np
import pytest
from conftest import one_dof

import tfd_fast as tfd
from tfd_fast.report.peaks import hbm_curve, locate_hbm, locate_ti

PAPER_GRID = np.round(np.arange(0.92, 1.04 + 1e-9, 0.01), 10)


def dense_max(results):
    best = max(results, key=lambda r: r.amp)
    return best.omega, best.amp


def test_hbm_peak_of_fig5_is_the_dense_grid_peak_not_the_paper_grid_value():
    """Fig. 5, mu N0 = 0.5: 55.5 on the paper's 0.01 grid; the curve peaks near 64."""
    blade = one_dof(mu_n0=0.5, mu_gamma=0.6)
    grid = tfd.hbm_sweep(blade, PAPER_GRID, harmonics=1)
    amps = np.array([r.amp for r in grid])
    peaks = locate_hbm(blade, PAPER_GRID, amps, harmonics=1)
    (p,) = [p for p in peaks if p.status == "ok"]
    assert p.grid_amp == pytest.approx(amps.max()) and p.amp > p.grid_amp + 5
    dense_w = np.linspace(p.omega - 1e-3, p.omega + 1e-3, 1001)  # step 2e-6
    w, a = dense_max(tfd.hbm_sweep(blade, dense_w, harmonics=1, init=grid[4]))
    assert abs(p.omega - w) <= 2e-6
    assert p.amp >= a * (1 - 1e-12) and p.amp - a <= 1e-7 * a
    branch = hbm_curve(blade, PAPER_GRID[0], PAPER_GRID[-1], harmonics=1)
    assert branch.n_branch == len(branch.points) > 4 * len(PAPER_GRID)  # no fold, no kink


def test_ti_peaks_of_a_two_peak_curve_match_a_dense_sweep(fig11):
    """The tuned absorber (Fig. 11 system, mu N0 = 2): two peaks, each found to the dense grid's
    accuracy from a grid of step 0.01."""
    model = fig11(mu_n0=2.0, kd=0.09, kd1=0.01)
    omegas = np.round(np.arange(0.70, 1.25 + 1e-9, 0.01), 10)
    amps = np.array([r.amp for r in tfd.sweep(model, omegas)])
    peaks = [p for p in locate_ti(model, omegas, amps) if p.amp > 0.5 * amps.max()]
    assert len(peaks) == 2
    for p in peaks:
        assert p.status == "ok" and p.amp >= p.grid_amp
        dense_w = np.linspace(p.omega - 5e-4, p.omega + 5e-4, 201)  # step 5e-6
        w, a = dense_max(tfd.sweep(model, dense_w))
        assert abs(p.omega - w) <= 5e-6
        # each steady state is converged to tol = 1e-8: amp carries noise of that size
        assert p.amp >= a * (1 - 1e-8) and p.amp - a <= 1e-6 * a


def test_a_curve_rising_to_the_end_of_its_range_has_an_edge_peak_only():
    blade = one_dof(mu_n0=1.0)
    omegas = np.linspace(0.5, 0.8, 7)
    amps = np.array([r.amp for r in tfd.sweep(blade, omegas)])
    (p,) = locate_ti(blade, omegas, amps)
    assert p.status == "edge" and p.omega == 0.8 and p.amp == amps[-1]


def test_ti_peaks_follow_each_sweep_to_its_fold():
    """Where three steady states coexist (the fold of README 'Folds'), the up sweep's peak is
    the upper fold and the down sweep's the lower one, as the 7-harmonic continuation puts
    them; from rest the refinement would land on the other branch, so it follows the sweep."""
    model = tfd.Tunable(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_n0=0.3, mu_gamma=0.6)
    branch = tfd.hbm_branch(model, 0.75, 0.85, harmonics=7)
    folds = sorted(branch.points[i].omega for i in branch.turning_points)
    assert len(folds) == 2
    omegas = np.round(np.arange(0.74, 0.86 + 1e-9, 0.005), 10)
    for direction, fold in (("up", folds[1]), ("down", folds[0])):
        rs = sorted(tfd.sweep(model, omegas, direction=direction), key=lambda r: r.omega)
        amps = np.array([r.amp for r in rs])
        (p,) = [p for p in locate_ti(model, omegas, amps, direction) if p.status != "edge"]
        assert abs(p.omega - fold) < 2e-3 and p.amp > p.grid_amp
