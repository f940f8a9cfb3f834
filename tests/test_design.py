"""Design studies (DESIGN 8): located peaks against dense grids and closed forms; optimise."""

import math

import numpy as np
import pytest
from conftest import one_dof, tunable

import tfd_fast as tfd
from tfd_fast.design.peak import PeakError, peak


def dense_peak(model, lo, hi, method, harmonics=1, levels=4):
    """The maximum of amp over omega by nested grids (no optimiser): each level a grid of 201
    points across four steps of the level above, centred on its largest point."""

    def curve(grid, init):
        if method == "hbm":
            rs = tfd.hbm_sweep(model, grid, harmonics=harmonics, init=init, tol=1e-12)
        else:
            rs = tfd.sweep(model, grid, init=init, tol=1e-11)
        ok = [r for r in rs if r.converged]
        assert len(ok) >= 0.98 * len(rs)  # hbm's Newton misses a rare grid point at tol 1e-12
        return ok

    grid = np.linspace(lo, hi, 201)
    best = None
    for _ in range(levels):
        rs = curve(grid, best)
        best = max(rs, key=lambda r: r.amp)
        step = grid[1] - grid[0]
        grid = np.linspace(best.omega - 2 * step, best.omega + 2 * step, 201)
    return best.omega, best.amp


def stuck_closed_form(m, c, k):
    """Peak of f0 / |k - m w^2 + i c w| (f0 = 1): w^2 = k/m - c^2/(2 m^2)."""
    w = math.sqrt(k / m - c**2 / (2 * m**2))
    return w, 1.0 / math.sqrt(c**2 * k / m - c**4 / (4 * m**2))


@pytest.mark.parametrize("method", ["hbm", "ti"])
def test_peak_of_the_stuck_linear_system_matches_its_closed_form(method):
    # mu_n0 = 50 > kd * amp (about 10): the joint never slips, a spring k + kd
    model = one_dof(mu_n0=50.0, mu_gamma=0.0)
    w, a = stuck_closed_form(1.0, 0.01, 0.9 + 0.1)
    r = peak(model, (0.9, 1.1), method=method)
    assert len(r.peaks) == 1 and r.converged
    assert r.omega == pytest.approx(w, abs=1e-6)
    assert r.amp == pytest.approx(a, rel=1e-6)
    assert r.peaks[0].result.always_stuck


@pytest.mark.parametrize("method, harmonics", [("hbm", 1), ("hbm", 5), ("ti", 0)])
def test_peak_matches_a_dense_grid_refined_around_the_maximum(method, harmonics):
    # Fig. 5, mu_n0 = 0.5: the paper's 0.01 grid reads 55.5 off a peak of about 64
    model = one_dof(mu_n0=0.5, mu_gamma=0.6)
    r = peak(model, (0.9, 1.1), method=method, harmonics=max(harmonics, 1))
    w, a = dense_peak(model, 0.94, 0.99, method, max(harmonics, 1))
    assert len(r.peaks) == 1 and r.converged
    assert r.amp == pytest.approx(a, rel=1e-6)
    assert r.omega == pytest.approx(w, abs=1e-6)
    assert r.amp >= a * (1 - 1e-9)  # the located peak is no lower than any grid point


@pytest.mark.parametrize("method", ["hbm", "ti"])
def test_the_tunable_damper_has_two_peaks_each_located(method):
    model = tunable(kd=0.09, kd1=0.01, mu_n0=1.0)
    r = peak(model, (0.6, 1.4), method=method)
    assert len(r.peaks) == 2 and r.converged
    assert r.peaks[0].omega < model.omega_b < r.peaks[1].omega
    for p, (lo, hi) in zip(r.peaks, [(0.7, 0.85), (1.0, 1.2)]):
        w, a = dense_peak(model, lo, hi, method, levels=3)
        assert p.amp == pytest.approx(a, rel=1e-6)
        assert p.omega == pytest.approx(w, abs=1e-5)
    assert r.amp == max(p.amp for p in r.peaks)


def test_peak_through_a_fold():
    # the tunable model's fold (README: turns at omega = 0.812 and 0.790 with 7 harmonics): the
    # peak sits next to the upper turning point, where omega is no parameter of the curve
    model = tfd.Tunable(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_n0=0.3, mu_gamma=0.6)
    r = peak(model, (0.7, 0.9), method="hbm", harmonics=7)
    br = tfd.hbm_branch(model, 0.7, 0.85, harmonics=7)
    assert br.turning_points and br.complete
    fold = br.points[br.turning_points[0]].omega
    # reference: every solution of the curve on nested omega grids up to the fold
    grid = np.linspace(fold - 0.01, fold, 81)
    for _ in range(4):
        top = max((s for w in grid for s in br.solutions_at(w, tol=1e-12)), key=lambda s: s.amp)
        step = grid[1] - grid[0]
        grid = np.linspace(top.omega - 2 * step, min(top.omega + 2 * step, fold), 81)
    assert len(r.peaks) == 1 and r.converged
    assert r.amp >= top.amp * (1 - 1e-9)
    assert r.amp == pytest.approx(top.amp, rel=1e-6)
    assert r.omega == pytest.approx(top.omega, abs=1e-6)
    assert abs(r.omega - fold) < 1e-3  # it is the peak next to the fold


@pytest.mark.parametrize("method", ["hbm", "ti"])
def test_a_band_without_a_peak_is_a_clear_error(method):
    with pytest.raises(PeakError, match="no resonance peak.*upper edge"):
        peak(one_dof(), (0.5, 0.8), method=method)


@pytest.mark.parametrize("band", [(1.1, 0.9), (0.0, 1.0), (0.9,), "x"])
def test_a_bad_band_is_a_clear_error(band):
    with pytest.raises(PeakError, match="band"):
        peak(one_dof(), band)


def stuck_frf_peak(structure, lo, hi, levels=5):
    """Peak of the response DOF's |X(omega)| of the structure with every contact a spring kd
    (linear algebra on nested grids: independent of the steady-state solvers)."""
    sa = structure.arrays()
    K = sa.K + sum(c[0] * np.outer(w, w) for c, w in zip(sa.contact_params, sa.W))
    f = structure.force
    r = structure.response

    def amp(w):
        return abs(np.linalg.solve(K - w**2 * sa.M + 1j * w * sa.C, f)[r])

    grid = np.linspace(lo, hi, 401)
    for _ in range(levels):
        a = [amp(w) for w in grid]
        i = int(np.argmax(a))
        step = grid[1] - grid[0]
        grid = np.linspace(grid[i] - 2 * step, grid[i] + 2 * step, 401)
    return grid[200], a[i]


@pytest.mark.parametrize("method", ["hbm", "ti"])
def test_peak_of_a_stuck_structure_matches_its_frequency_response(method):
    from tfd_fast.system.examples import cantilever_blade

    s = cantilever_blade(dampers=("tip",), mu_n0=200.0)  # never slips: a spring kd at the tip
    w, a = stuck_frf_peak(s, 0.8, 1.3)
    r = peak(s, (0.8, 1.3), method=method)
    assert len(r.peaks) == 1 and r.converged and r.peaks[0].result.always_stuck
    assert r.amp == pytest.approx(a, rel=1e-6)
    assert r.omega == pytest.approx(w, abs=1e-6)


def test_peaks_of_a_structure_with_a_tunable_damper_match_a_dense_grid():
    from tfd_fast.system.examples import cantilever_blade

    s = cantilever_blade(tuner=True)
    r = peak(s, (0.7, 1.3), method="hbm")
    assert len(r.peaks) == 2 and r.converged
    for p, (lo, hi) in zip(r.peaks, [(0.72, 0.82), (0.95, 1.05)]):
        w, a = dense_peak(s, lo, hi, "hbm", levels=3)
        assert p.amp == pytest.approx(a, rel=1e-6)
        assert p.omega == pytest.approx(w, abs=1e-5)
