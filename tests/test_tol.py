"""One meaning of ``tol`` (issue 16): the estimated error of the solution's state relative to the
response amplitude, in time integration and harmonic balance alike. The converged state is
checked against the same method re-solved to rounding (tol 1e-13), so that the truncation of
the harmonics does not enter."""

import numpy as np
import pytest
from conftest import one_dof, tunable
from test_hbm_structure import chain

import tfd_fast as tfd

TIGHT = 1e-13
# (model, omega, harmonics): one-DOF at one and five harmonics (gross slip near resonance), the
# tunable system at seven, a four-DOF chain with three contacts at three
CASES = {
    "one-DOF H1": (one_dof(), 0.98, 1),
    "one-DOF H5": (one_dof(mu_n0=0.5, mu_gamma=0.6), 0.97, 5),
    "tunable H7": (tunable(), 0.9, 7),
    "chain H3": (chain(), 1.0, 3),
}


def coefficient_error(r, ref):
    """max |Q - Q_ref| over the Fourier coefficients of every DOF, relative to the response
    amplitude of ref (the largest over the DOFs of sum_h |(a_h, b_h)|, an independent numpy
    form of the solver's scale)."""
    n, H = ref.amps.size, ref.harmonics
    q, q_ref = (x.state[: n * (2 * H + 1)].reshape(n, 2 * H + 1) for x in (r, ref))
    scale = np.max(np.hypot(q_ref[:, 1::2], q_ref[:, 2::2]).sum(axis=1))
    return float(np.max(np.abs(q - q_ref))) / scale


def output_error(r, ref):
    """The response's amplitudes and offsets of every DOF against ref, relative to its largest
    amplitude: a state error both methods report alike."""
    return float(
        max(np.max(np.abs(r.amps - ref.amps)), np.max(np.abs(r.offsets - ref.offsets))) / np.max(ref.amps)
    )


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("tol", [1e-2, 1e-4, 1e-8])
def test_hbm_tol_bounds_the_state_error(name, tol):
    """A point converged to tol lies within tol (times the amplitude) of the re-solved one, and
    the reported residual, the last Newton step, bounds that error (it is the error of the
    iterate before the step; the step leaves a quadratically smaller one)."""
    model, omega, H = CASES[name]
    ref = tfd.hbm(model, omega, harmonics=H, tol=TIGHT)
    r = tfd.hbm(model, omega, harmonics=H, tol=tol)
    assert ref.converged and r.converged
    assert ref.residual <= TIGHT and r.residual <= tol
    err = coefficient_error(r, ref)
    assert err <= tol
    assert err <= r.residual + 1e-14


@pytest.mark.parametrize("name", ["one-DOF H1", "tunable H7", "chain H3"])
@pytest.mark.parametrize("tol", [1e-3, 1e-6])
def test_same_tol_same_meaning_in_ti_and_hbm(name, tol):
    """The same tol given to time integration and to harmonic balance gives both a relative
    state error (amplitudes and offsets of every DOF, against the method re-solved to rounding)
    below tol, and a residual column that bounds the same quantity."""
    model, omega, H = CASES[name]
    errors = {}
    for method, solve in (
        ("ti", lambda **kw: tfd.steady_state(model, omega, **kw)),
        ("hbm", lambda **kw: tfd.hbm(model, omega, harmonics=H, **kw)),
    ):
        ref, r = solve(tol=TIGHT if method == "hbm" else 1e-12), solve(tol=tol)
        assert ref.converged and r.converged and r.residual <= tol
        errors[method] = output_error(r, ref)
    assert errors["ti"] <= tol and errors["hbm"] <= tol, errors


def test_rounding_start_converges_at_once():
    """A linear point (the joint never slips, so the stuck linear guess is the solution) and a
    zero load converge after at most one step, not by looping until max_iter."""
    stuck = tfd.hbm(one_dof(mu_n0=100.0), 0.98, max_iter=3)
    assert stuck.converged and stuck.periods == 1 and stuck.residual < 1e-14
    rest = tfd.hbm(one_dof(f0=0.0), 0.98)
    assert rest.converged and rest.periods == 0 and rest.residual == 0.0 and rest.amp == 0.0


def test_not_converged_says_so():
    """A point Newton cannot finish in max_iter reports not_converged with its last step as the
    estimated error (above tol), never a converged status."""
    r = tfd.hbm(one_dof(), 0.98, max_iter=2, tol=1e-12)
    assert r.status == "not_converged" and not r.converged and r.residual > 1e-12
