"""A DOF's turning point from its kept row series (issue 27 item 2, _kernels/turning.py): the
rows' coefficients against the whole state's Taylor series, a period's DOF ranges against the
whole series', the same cut in other units, and rows forgotten with their combination."""

import math

import numpy as np
import pytest
from test_step_matrix import MODELS, OMEGA, jenkins_chain, step_of, walk

import tfd_fast as tfd
from tfd_fast._kernels import shooting, stepper, turning
from tfd_fast._kernels.step_matrix import taylor
from tfd_fast.solvers.ti import _state_names


def random_state(D, nd, seed):
    rng = np.random.default_rng(seed)
    Z = rng.standard_normal(D)
    Z[nd] = 1.0
    c = rng.uniform(0, 2 * math.pi)
    Z[nd + 1], Z[nd + 2] = math.cos(c), math.sin(c)
    return Z


def v_by_rows(cache, slot, q, modes, pk, omega, Z, h):
    c = np.zeros(turning.ROW_TERMS + 1)
    nt = turning.turn_series(cache[11], slot, q, cache[3][slot], modes, pk.ks, omega, Z, h, c)
    return c, nt


@pytest.mark.parametrize("make, states", MODELS)
def test_kept_rows_give_the_whole_series_velocity(make, states):
    s = make()
    pk, h = step_of(s, OMEGA, 64)
    n, nd, D = pk.n, 2 * pk.n + pk.k, 2 * pk.n + pk.k + 3
    assert D >= turning.TURN_FROM
    cache = stepper.new_cache(pk.ks, 64, 0)
    coef = np.zeros((stepper.TAYLOR_MAX, D))
    ts = np.linspace(0.0, h, 7)
    for i, modes in enumerate(walk(states, len(states), 12, seed=5)):
        slot = stepper.lookup(modes, cache, pk.ks, OMEGA, h)
        Z = random_state(D, nd, i)
        nt_whole = taylor(cache[3][slot], modes, pk.ks, OMEGA, Z, h, coef)
        for q in (0, n // 2, n - 1):
            # twice: built, then from the kept rows
            for _ in range(2):
                c, nt = v_by_rows(cache, slot, q, modes, pk, OMEGA, Z, h)
                assert 0 < nt <= turning.ROW_TERMS
                rows = [sum(c[m] * t**m for m in range(nt)) for t in ts]
                whole = [sum(coef[m, n + q] * t**m for m in range(nt_whole)) for t in ts]
                size = sum(abs(coef[m, n + q]) * h**m for m in range(nt_whole))
                assert np.abs(np.subtract(rows, whole)).max() <= 1e-14 * size


def test_the_rows_series_is_cut_alike_in_other_units():
    """K and the contacts 1e6 times stiffer, omega 1e3 times higher: the same motion in another
    time unit; the row series is cut at the same term and its coefficients scale by the unit."""
    base, scaled = jenkins_chain(), jenkins_chain(K_scale=1e6)
    pk0, h0 = step_of(base, OMEGA, 64)
    pk1, h1 = step_of(scaled, OMEGA * 1e3, 64)
    c0, c1 = stepper.new_cache(pk0.ks, 64, 0), stepper.new_cache(pk1.ks, 64, 0)
    n, D = 16, 2 * 16 + 4 + 3
    units = np.concatenate([np.ones(n), 1e3 * np.ones(n), np.ones(4), np.ones(3)])
    for i, modes in enumerate(walk([(0, 1, 2)] * 4, 4, 8, seed=6)):
        s0 = stepper.lookup(modes, c0, pk0.ks, OMEGA, h0)
        s1 = stepper.lookup(modes, c1, pk1.ks, OMEGA * 1e3, h1)
        Z = random_state(D, 2 * n + 4, i)
        for q in (3, 15):
            a, nt0 = v_by_rows(c0, s0, q, modes, pk0, OMEGA, Z, h0)
            b, nt1 = v_by_rows(c1, s1, q, modes, pk1, OMEGA * 1e3, units * Z, h1)
            assert nt0 == nt1
            scale = np.array([1e3 * 1e3**m for m in range(nt0)])
            np.testing.assert_allclose(b[:nt0] / scale, a[:nt0], rtol=1e-10, atol=1e-14 * np.abs(a).max())


def test_a_periods_ranges_from_kept_rows_are_the_whole_series_ranges():
    """One period of the 16-DOF chain from its steady state, its turning points from the kept
    rows and, in a table without rows (the paper's sizes' path), from the whole state's series:
    the same DOF ranges to rounding."""
    s = jenkins_chain()
    pk, _ = step_of(s, OMEGA, 64)
    r = tfd.steady_state(s, OMEGA)
    names = _state_names(pk.ks.cp)
    start = np.array([names[j].index(x) for j, x in enumerate(r.joint_states)], np.int64)
    n, k, nd, D = stepper.sizes(pk.ks)
    n_steps = stepper.steps_per_period(pk.rate, OMEGA, 64)
    ranges = []
    for with_rows in (True, False):
        sv = shooting.Solver_for(pk.ks, n_steps, 0, pk.slots, pk.rigid.shape[0], pk.layout[5])
        cache = sv.cache if with_rows else sv.cache[:11] + (turning.turn_table(1, n, 0),)
        Z = np.zeros(D)
        Z[:nd] = r.state
        modes = start.copy()
        shooting.set_from(Z, modes, Z, modes, pk.ks)
        stepper.any_period(
            Z, modes, pk.ks, pk.resp, OMEGA, n_steps, cache, sv.tabs, sv.ws, sv.acc, sv.no_rec, sv.no_tg
        )
        if with_rows:
            assert cache[11][3][0] > 0  # turning points were taken from kept rows
        qmax, qmin = stepper.acc_layout(n, k)[:2]
        ranges.append((sv.acc[qmax : qmax + n].copy(), sv.acc[qmin : qmin + n].copy()))
    width = ranges[1][0] - ranges[1][1]
    for a, b in zip(ranges[0], ranges[1]):
        assert np.abs(a - b).max() <= 1e-13 * width.max()


def test_rows_are_forgotten_with_their_combination_and_at_another_omega():
    s = jenkins_chain()
    pk, h = step_of(s, OMEGA, 64)
    cache = stepper.new_cache(pk.ks, 2, 0)  # two slots: the third combination evicts one
    tt = cache[11]
    combos = [np.array(m, np.int64) for m in ((0, 0, 0, 0), (1, 0, 0, 0), (1, 1, 0, 0))]
    slots = [stepper.lookup(m, cache, pk.ks, OMEGA, h) for m in combos[:2]]
    Z = random_state(2 * 16 + 4 + 3, 2 * 16 + 4, 0)
    for m, slot in zip(combos[:2], slots):
        v_by_rows(cache, slot, 4, m, pk, OMEGA, Z, h)
    assert (tt[2][slots, 4] >= 0).all()
    victim = stepper.lookup(combos[2], cache, pk.ks, OMEGA, h)
    assert tt[2][victim, 4] == -1
    assert tt[2][[s for s in slots if s != victim], 4] >= 0
    stepper.clear_cache(cache)
    assert (tt[2] == -1).all() and tt[3][0] == 0
