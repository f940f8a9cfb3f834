"""A new combination's step matrix updated from its nearest neighbour in the table (issue 27
item 3, _kernels/step_matrix.py): the rank of A' - A it assumes, and the matrix it gives
against scipy's expm of the event-driven reference's own A and against the full build."""

import math

import numpy as np
import pytest
from scipy.linalg import expm
from test_ti_kernels import augmented_matrix

import tfd_fast as tfd
from tfd_fast._kernels import step_matrix, stepper
from tfd_fast._kernels.joint import GAP_APART, GAP_POS, OPEN, SLIP_NEG, SLIP_POS, STICK
from tfd_fast.solvers.packing import packed


def chain(n, contacts, K_scale=1.0, M_scale=1.0):
    """n masses in a line, grounded at the first; K_scale: the stiffness unit."""
    K = np.zeros((n, n))
    for i in range(n):
        K[i, i] += 1.0
        if i > 0:
            K[i - 1, i - 1] += 1.0
            K[i - 1, i] -= 1.0
            K[i, i - 1] -= 1.0
    M = M_scale * np.diag(1.0 + 0.1 * np.arange(n))
    C = (0.02 * K + 0.01 * M) * math.sqrt(K_scale)  # the same damping ratios in any units
    force = np.zeros(n, complex)
    force[-1] = K_scale
    return tfd.Structure(M, K_scale * K, C=C, force=force, contacts=contacts)


def jenkins_chain(K_scale=1.0):
    """16 DOFs, four Jenkins contacts (one with mu_gamma, one between two DOFs)."""
    return chain(
        16,
        [
            tfd.Contact(0.3 * K_scale, 0.05 * K_scale, 0.0, dof=15),
            tfd.Contact(0.2 * K_scale, 0.04 * K_scale, 0.2, dof=10),
            tfd.Contact(0.4 * K_scale, 0.03 * K_scale, 0.0, dofs=(5, 6)),
            tfd.Contact(0.5 * K_scale, 0.02 * K_scale, -0.1, dof=2),
        ],
        K_scale,
    )


def mixed_chain():
    """16 DOFs: a Jenkins joint, a two-sided gap and a Contact2D (two rows)."""
    return chain(
        16,
        [
            tfd.Contact(0.3, 0.05, 0.1, dof=15),
            tfd.Gap(0.8, 0.01, two_sided=True, dof=12),
            tfd.Contact2D(kt=0.5, kn=1.0, mu=0.4, n0=0.3, dof_t=8, dof_n=4),
        ],
    )


# each model with its contacts' states (the mixed chain's 2D contact is two rows)
MODELS = [
    (jenkins_chain, [(STICK, SLIP_POS, SLIP_NEG)] * 4),
    (
        mixed_chain,
        [
            (STICK, SLIP_POS, SLIP_NEG),
            (GAP_APART, GAP_POS, SLIP_NEG),
            (STICK, SLIP_POS, SLIP_NEG, OPEN),
            (GAP_POS, GAP_APART),
        ],
    ),
]


def step_of(structure, omega, n_steps):
    pk = packed(structure).ti
    return pk, 2 * math.pi / omega / n_steps


OMEGA = 0.3


def walked(make, states, steps, seed):
    """The model, its kernel arrays, its step at OMEGA, one table, and per combination of a
    random walk (walk) the combination and its slot, looked up in the walk's order."""
    s = make()
    pk, h = step_of(s, OMEGA, 64)
    cache = stepper.new_cache(pk.ks, 128, 0)
    for modes in walk(states, len(states), steps, seed):
        yield s, pk, h, cache, modes, stepper.lookup(modes, cache, pk.ks, OMEGA, h)


def walk(states, k, steps, seed):
    """A random walk over combinations, one contact changing a step (states[j]: contact j's)."""
    rng = np.random.default_rng(seed)
    modes = np.array([s[0] for s in states], np.int64)
    out = []
    for _ in range(steps):
        j = rng.integers(k)
        modes = modes.copy()
        modes[j] = rng.choice([m for m in states[j] if m != modes[j]])
        out.append(modes)
    return out


def state_error(P, Q, n, k, units=None, samples=8):
    """Largest difference of P z and Q z over random states z of unit size (q, v, s, ONE, COS,
    SIN; ``units`` their units in Q's model), each block (q, v, s) relative to its own largest
    entry: the step matrices' difference as it acts on the motion (a column that is zero in
    one, the slip force's while stuck, is rounding in the other)."""
    rng = np.random.default_rng(0)
    D = P.shape[1]
    units = np.ones(D) if units is None else units
    blocks = (slice(0, n), slice(n, 2 * n), slice(2 * n, 2 * n + k))
    worst = 0.0
    for _ in range(samples):
        z = rng.standard_normal(D)
        z[2 * n + k] = 1.0
        a, b = P @ z, (Q @ (units * z)) / units[: P.shape[0]]
        for bl in blocks:
            worst = max(worst, np.abs(a[bl] - b[bl]).max() / np.abs(a[bl]).max())
    return worst


def test_the_update_pays_on_these_models_and_not_on_the_paper_sizes():
    # the tests below exercise the update (16 DOFs, two terms a contact) ...
    assert step_matrix.update_pays(2, 16, 4) and step_matrix.update_pays(4, 16, 4)
    # ... the paper's one- to three-DOF models keep the full build (their points are pinned)
    assert not step_matrix.update_pays(2, 2, 1) and not step_matrix.update_pays(2, 3, 2)


def test_updated_step_matrices_are_exp_of_the_references_A():
    s = jenkins_chain()
    omega = 0.3
    pk, h = step_of(s, omega, 64)
    cache = stepper.new_cache(pk.ks, 64, 0)
    states = [(STICK, SLIP_POS, SLIP_NEG)] * 4
    for modes in walk(states, 4, 30, seed=1):
        slot = stepper.lookup(modes, cache, pk.ks, omega, h)
        exact = expm(augmented_matrix(s, modes, omega) * h)[: 2 * 16 + 4]
        assert state_error(exact, cache[2][slot], 16, 4) < 1e-12
    assert cache[6][1] == len({tuple(m) for m in walk(states, 4, 30, seed=1)})


def test_a_combination_met_inside_a_split_step_gets_its_matrix_only_when_a_whole_step_needs_it():
    """stepper.find_slot (a split step's pieces) makes a combination's v' rows and law, not its
    Phi; stepper.lookup makes Phi, updated only from neighbours whose Phi is made (an unmade
    one's is np.empty's garbage): every matrix of a walk whose every other combination was only
    found is exp(A h) once looked up, and the found ones are not made before."""
    s = jenkins_chain()
    pk, h = step_of(s, OMEGA, 64)
    cache = stepper.new_cache(pk.ks, 64, 0)
    codes, made = cache[0], cache[9][12]
    combos = walk([(STICK, SLIP_POS, SLIP_NEG)] * 4, 4, 30, seed=5)
    looked_up = set()  # 30 steps, 64 slots: nothing is evicted
    for i, modes in enumerate(combos):
        code = stepper.combination_code(modes)
        if i % 2 == 0:
            slot = stepper.find_slot(modes, cache, pk.ks)
            assert bool(made[slot] == codes[slot]) == (code in looked_up)
        else:
            slot = stepper.lookup(modes, cache, pk.ks, OMEGA, h)
            looked_up.add(code)
            assert made[slot] == codes[slot]
    for modes in combos[::2]:
        slot = stepper.lookup(modes, cache, pk.ks, OMEGA, h)
        exact = expm(augmented_matrix(s, modes, OMEGA) * h)[: 2 * 16 + 4]
        assert made[slot] == codes[slot] and state_error(exact, cache[2][slot], 16, 4) < 1e-12


@pytest.mark.parametrize("make, states", MODELS)
def test_updated_step_matrices_equal_the_full_build(make, states):
    for s, pk, h, cache, modes, slot in walked(make, states, 40, seed=2):
        alone = stepper.new_cache(pk.ks, 2, 0)  # an empty table: the full build
        full = alone[2][stepper.lookup(modes, alone, pk.ks, OMEGA, h)]
        assert state_error(full, cache[2][slot], 16, pk.k) < 1e-12


def dense_A(cache, slot, structure, omega):
    """The combination's whole A from the table's v' rows and law rows (L_R, L_RV)."""
    a = structure.arrays()
    n, k = a.W.shape[1], a.W.shape[0]
    Av, LC = cache[3][slot], cache[5][slot]
    D = 2 * n + k + 3
    A = np.zeros((D, D))
    A[:n, n : 2 * n] = np.eye(n)
    A[n : 2 * n] = Av
    for j in range(k):
        p = j + 1 if LC[j, stepper.L_RV] != 0.0 else j
        A[2 * n + j, n : 2 * n] = LC[j, stepper.L_R] * a.W[j] + LC[j, stepper.L_RV] * a.W[p]
    A[D - 2, D - 1] = -omega
    A[D - 1, D - 2] = omega
    return A


@pytest.mark.parametrize("make, states", MODELS)
def test_rank_terms_bound_the_rank_of_the_change_of_A(make, states):
    seen = []
    for s, pk, h, cache, modes, slot in walked(make, states, 25, seed=3):
        A = dense_A(cache, slot, s, OMEGA)
        for old_modes, A_old in seen:
            code_old = stepper.combination_code(old_modes)
            terms = step_matrix.rank_terms(code_old, modes, pk.ks.cp)
            changed = int(np.sum(old_modes != modes))
            assert np.linalg.matrix_rank(A - A_old) <= terms <= 2 * changed
        seen.append((modes, A))


def test_updates_in_other_units_give_the_same_matrices():
    """K and the contacts in units 1e6 times larger (a stiffness in N/m against N/mm): the
    dimensionless step matrix (time in units of h) is the same."""
    omega = 0.3
    base, scaled = jenkins_chain(), jenkins_chain(K_scale=1e6)
    pk0, h0 = step_of(base, omega, 64)
    pk1, h1 = step_of(scaled, omega * 1e3, 64)
    c0, c1 = stepper.new_cache(pk0.ks, 64, 0), stepper.new_cache(pk1.ks, 64, 0)
    n = 16
    # q, v, s, ONE scale: q and s as displacement, v by the time unit, ONE by the force unit
    units = np.concatenate([np.ones(n), 1e3 * np.ones(n), np.ones(4), [1.0, 1.0, 1.0]])
    for modes in walk([(STICK, SLIP_POS, SLIP_NEG)] * 4, 4, 20, seed=4):
        P0 = c0[2][stepper.lookup(modes, c0, pk0.ks, omega, h0)]
        P1 = c1[2][stepper.lookup(modes, c1, pk1.ks, omega * 1e3, h1)]
        assert state_error(P0, P1, n, 4, units) < 1e-12


def test_a_stiff_contact_that_slips_again_is_built_whole():
    """A contact spring 3000 times the chain's: from its stuck combination to one where it slips,
    the new matrix's columns are far smaller than the old one's, where the update would keep the
    old one's rounding (1.2e-14 off against 7.5e-17 built whole): step_matrix.UPDATE_LOSS builds
    such a matrix whole, and every one of the walk is exp(A h) to 1e-15."""
    s = chain(
        32,
        [tfd.Contact(3000.0, 0.5, 0.0, dof=d, name=f"c{j}") for j, d in enumerate((31, 21, 10, 0))],
    )
    omega = 0.3
    pk, h = step_of(s, omega, 4096)  # h * rate <= RHO_MAX with the stuck springs
    cache = stepper.new_cache(pk.ks, 128, 0)
    for modes in walk([(STICK, SLIP_POS, SLIP_NEG)] * 4, 4, 40, seed=1):
        slot = stepper.lookup(modes, cache, pk.ks, omega, h)
        exact = expm(augmented_matrix(s, modes, omega) * h)[: 2 * 32 + 4]
        assert state_error(exact, cache[2][slot], 32, 4) < 2e-15


@pytest.mark.parametrize("make, states", MODELS)
@pytest.mark.parametrize("scale", [1.0, 1e6])
def test_the_matrix_series_is_the_column_build_and_exp(make, states, scale):
    """From BLAS_FROM states a step matrix is built whole as one matrix series (build_series,
    its v' rows by BLAS) rather than column by column (build_columns): the same matrix for every
    contact law's states, in any units (the stiffness and the step 1e6 and 1e-3 times larger:
    each column's series stops at its unit start), and the Jenkins chain's is expm's of the
    reference's A (test_updated_step_matrices_are_exp_of_the_references_A's)."""
    s = make() if scale == 1.0 else make(K_scale=scale) if make is jenkins_chain else make()
    omega = OMEGA * math.sqrt(scale)
    pk, h = step_of(s, omega, 64)
    n, k = pk.n, pk.k
    nd, D = 2 * n + k, 2 * n + k + 3
    assert D >= step_matrix.BLAS_FROM
    coef, vecs = np.zeros((stepper.TAYLOR_MAX, D)), np.zeros((2, D))
    series = step_matrix.scratch(n, D, stepper.TAYLOR_MAX)[2]
    Av, WAv = np.zeros((n, D)), np.zeros((k, D))
    for modes in walk(states, len(states), 12, seed=5):
        stepper.build_rates(modes, pk.ks, Av, WAv)
        by_series, by_columns = np.zeros((nd, D)), np.zeros((nd, D))
        step_matrix.build_series(by_series, Av, modes, pk.ks, omega, h, series, stepper.TAYLOR_MAX)
        step_matrix.build_columns(by_columns, Av, modes, pk.ks, omega, h, coef, vecs)
        assert state_error(by_columns, by_series, n, k) < 1e-14
        if make is jenkins_chain:
            exact = expm(augmented_matrix(s, modes, omega) * h)[:nd]
            assert state_error(exact, by_series, n, k) < 1e-13
