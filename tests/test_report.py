"""The claims report's verdicts follow from the numbers they show: a claim with a failing part is
"partly" (some parts hold) or "refuted" (none), never "confirmed"."""

import pytest

from tfd_fast.report import claims as report
from tfd_fast.report.claims import CONFIRMED, PARTLY, REFUTED

# Fig. 5 as the paper's 0.01 grid reads it (issue 15): the peak rises from 0.5 to 1 and the
# lowest is at 2; the located peaks fall from 0.1 to 1
FIG5_GRID = {0.1: 63.77, 0.5: 55.5, 1.0: 56.47, 2.0: 39.23, 5.0: 52.02}
FIG5_LOCATED = {0.1: 69.15, 0.5: 64.46, 1.0: 57.85, 2.0: 39.82, 5.0: 52.26}


def test_verdict_is_a_function_of_the_checked_parts():
    assert report.verdict([("a", True), ("b", True)]) == CONFIRMED
    assert report.verdict([("a", True), ("b", False)]) == PARTLY
    assert report.verdict([("a", False), ("b", False)]) == REFUTED
    with pytest.raises(ValueError):
        report.verdict([])


def test_an_optimum_claim_with_a_failing_part_is_not_confirmed():
    row = report.optimum_load_claim("fig05", 0.6, FIG5_GRID, FIG5_GRID)
    assert row["verdict"] == PARTLY
    assert [ok for _, ok in row["parts"]] == [False, True, True]
    assert "55.5 / 55.5, 1: 56.47 / 56.47" in row["numbers"]


def test_verdicts_are_based_on_the_located_peak_shown_beside_the_grid_value():
    row = report.optimum_load_claim("fig05", 0.6, FIG5_GRID, FIG5_LOCATED)
    assert row["verdict"] == CONFIRMED
    assert "0.5: 55.5 / 64.46" in row["numbers"]
    # the lowest peak at an end of the load range: no optimum inside it
    rising = {mu: a for mu, a in zip(FIG5_LOCATED, (10, 20, 30, 40, 50))}
    assert report.optimum_load_claim("x", 0.6, rising, rising)["verdict"] == PARTLY
    falling = {mu: a for mu, a in zip(FIG5_LOCATED, (50, 40, 30, 20, 10))}
    row = report.optimum_load_claim("x", 0.6, falling, falling)
    assert row["verdict"] == PARTLY and [ok for _, ok in row["parts"]] == [True, False, False]


def test_the_located_optimum_decides_where_the_optimum_lies():
    """Fig. 5: the sampled loads put the lowest peak at 2, but the optimum tfd.optimize locates
    is at 2.37 (DESIGN.md), beyond 2, where the paper says the peak already rises: not confirmed."""
    row = report.optimum_load_claim("fig05", 0.6, FIG5_GRID, FIG5_LOCATED, optimum=2.370)
    assert row["verdict"] == PARTLY and [ok for _, ok in row["parts"]] == [True, True, False]
    assert "it is at 2.37" in row["numbers"]
    inside = report.optimum_load_claim("fig05", 0.6, FIG5_GRID, FIG5_LOCATED, optimum=1.6)
    assert inside["verdict"] == CONFIRMED


def test_size_and_cycle_claims_with_one_failing_part_are_partly():
    sizes = [("1 %", 30.9, 31.9), ("6 %", 14.2, 14.4), ("11 %", 11.2, 14.5)]
    row = report.size_claim(sizes, (27.9, 27.95))
    assert row["verdict"] == PARTLY and "11 % below 6 %: no" in row["numbers"]
    assert report.cycles_claim(51, 200, 8)["verdict"] == PARTLY
    assert report.cycles_claim(170, 200, 8)["verdict"] == CONFIRMED
    assert report.cycles_claim(None, 200, 8)["verdict"] == REFUTED


def test_fig11_claims_check_every_peak():
    two = {1.0: ((6.3, 4.3), (6.4, 4.4)), 2.0: ((10.1, 7.0), (10.2, 9.5)), 5.0: ((12.2, 9.1), (12.2, 9.1))}
    row = report.slip_lowers_claim(two)
    assert row["verdict"] == PARTLY  # mu N0 = 2's upper peak is above mu N0 = 5's
    assert "mu N0 = 2, upper peak below mu N0 = 5's: no" in row["numbers"]
    assert report.below_bare_claim(two, (10.0, 10.15))["verdict"] == PARTLY
    assert report.best_load_claim({0.5: (5.0, 5.0), 2.0: (10.1, 10.2)})["verdict"] == REFUTED
    row = report.stuck_peak_claim("fig04", 0.92, [1.0], 1.0, 0.9983, 1.0)
    assert row["verdict"] == PARTLY


def test_bare_blade_peak_closed_form_against_a_dense_scan():
    import numpy as np

    w = np.linspace(0.9, 1.0, 200001)
    a = 1.0 / np.sqrt((0.9 - w**2) ** 2 + (0.01 * w) ** 2)
    assert report.bare_peak(1.0, 0.01, 0.9, 1.0) == pytest.approx(a.max(), rel=1e-9)
