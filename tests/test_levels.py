"""Time integration in levels of step (issue 27 item 1, _kernels/levels.py): a stiff model's
period on a coarse grid, each coarse step taken whole where a bound of its fast modes says no
transition and no turning point lies inside it.

The references: the same model on the fine grid alone (steps_per_period at the fine count, which
leaves no levels: the engine as it was, itself checked against the event-driven reference on
the paper's models), and the event-driven reference (tests/reference.py, DOP853) on a beam stiff
enough to get levels and soft enough for an explicit integrator.
"""

import numpy as np
import pytest
import scipy.linalg
from reference import reference_structure_steady_state

import tfd_fast as tfd
from tfd_fast._kernels.levels import COARSE_STEPS, LEVELS_FROM
from tfd_fast._kernels.stepper import step_grid, steps_per_period
from tfd_fast.solvers.packing import packed


def _fine_count(model, omega):
    return steps_per_period(packed(model).ti.rate, omega, 64)


def _assert_same_orbit(a, b, rtol):
    """Amplitudes of every DOF, offsets, the energies and the stuck share of two results."""
    assert a.status == b.status == "ok"
    np.testing.assert_allclose(a.amps, b.amps, rtol=rtol)
    scale = np.abs(b.amps).max()
    np.testing.assert_allclose(a.offsets, b.offsets, rtol=0, atol=rtol * scale)
    for name in ("e_input", "e_viscous", "e_friction", "amp_h1"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=rtol), name
    assert a.stick_fraction == pytest.approx(b.stick_fraction, abs=rtol)


@pytest.mark.parametrize("mu_n0", [0.5, 3.0])
def test_a_stiff_fe_beam_on_levels_is_its_fine_grid_orbit(mu_n0):
    """The 16-DOF FE beam in SI (144,108 fine steps a period at 0.9 of its stuck first mode):
    256 coarse steps, the fine grid's amplitudes, offsets, energies and stuck share within
    1e-8 (measured 3e-11 to 1e-9; both converged to tol 1e-11), slipping part of the period
    (mu_n0 0.5) or most of it (3.0)."""
    beam = tfd.examples.fe_beam(8, mu_n0=mu_n0)
    omega = 0.9 * tfd.linear_modes(beam)[0][0]
    n_fine = _fine_count(beam, omega)
    assert n_fine > LEVELS_FROM
    n_steps, levels = step_grid(packed(beam).ti.rate, omega, 64)
    assert (n_steps, levels > 0) == (COARSE_STEPS, True) and n_steps << levels >= n_fine
    coarse = tfd.steady_state(beam, omega, tol=1e-11)
    fine = tfd.steady_state(beam, omega, tol=1e-11, steps_per_period=n_fine)
    assert coarse.steps_per_period == COARSE_STEPS <= 512 and fine.steps_per_period == n_fine
    assert 0.0 < fine.stick_fraction < 1.0
    _assert_same_orbit(coarse, fine, 1e-8)


@pytest.mark.slow
def test_levels_against_the_event_driven_reference():
    """A 2-element FE beam (4 DOFs) with a stiff contact (kd 1e10 N/m: 23,488 fine steps a
    period, so 256 coarse steps of 128; a model small enough for an explicit integrator at that
    stiffness) against the event-driven reference: amplitudes, energies, stuck share within
    1e-8 (measured 5e-11, 2e-11, 9e-11; the reference's DOP853 takes some 2-3 minutes: slow)."""
    beam = tfd.examples.fe_beam(2, kd=1e10, mu_n0=0.05)
    omega = 0.95 * tfd.linear_modes(beam)[0][0]
    assert step_grid(packed(beam).ti.rate, omega, 64)[1] > 0
    r = tfd.steady_state(beam, omega, tol=1e-11)
    a = beam.arrays()
    ref = reference_structure_steady_state(
        a.M, a.K, a.C, a.force_re + 1j * a.force_im, a.W, a.contact_params, omega
    )
    assert r.status == "ok" and 0.0 < r.stick_fraction < 1.0
    np.testing.assert_allclose(r.amps, ref["amps"], rtol=1e-8)
    assert r.e_input == pytest.approx(ref["e_input"], rel=1e-8)
    assert r.e_viscous == pytest.approx(ref["e_viscous"], rel=1e-8)
    assert r.e_frictions[0] == pytest.approx(ref["e_frictions"][0], rel=1e-8)
    assert r.stick_fraction == pytest.approx(ref["stick_fractions"][0], abs=1e-8)


@pytest.mark.parametrize("below", [1e-2, 1e-4])
def test_a_grazing_slip_is_not_missed(below):
    """The 8-element beam with its contact's limit just below the largest force of its stuck
    orbit (by 1e-2 and 1e-4 of it): the contact slips for a sliver of the period, which the
    coarse steps' bounds must find as the fine grid does (same stuck share and friction work
    within 1e-8 of the input work; the always-stuck orbit 1e-4 above the limit stays stuck)."""
    beam = tfd.examples.fe_beam(8, mu_n0=1e6)
    omega = 0.9 * tfd.linear_modes(beam)[0][0]
    stuck = tfd.steady_state(beam, omega)
    assert stuck.always_stuck and stuck.stick_fraction == pytest.approx(1.0, abs=1e-12)
    # the stuck orbit is linear: its force is its mean plus its first harmonic
    peak = abs(stuck.force_means[0]) + stuck.force_amps_h1[0]
    n_fine = _fine_count(beam, omega)
    for limit, slips in ((peak * (1.0 - below), True), (peak * (1.0 + 1e-4), False)):
        model = tfd.examples.fe_beam(8, mu_n0=limit)
        coarse = tfd.steady_state(model, omega, tol=1e-11)
        fine = tfd.steady_state(model, omega, tol=1e-11, steps_per_period=n_fine)
        assert coarse.status == fine.status == "ok"
        assert (coarse.stick_fraction < 1.0) is (fine.stick_fraction < 1.0) is slips
        assert coarse.stick_fraction == pytest.approx(fine.stick_fraction, abs=1e-8)
        assert coarse.e_friction == pytest.approx(fine.e_friction, abs=1e-8 * fine.e_input)
        np.testing.assert_allclose(coarse.amps, fine.amps, rtol=1e-8)


def _modally_damped_beam(n_elements, mu_n0, zeta_high):
    """The FE beam with modal damping, as a reduced FE model often has: 0.5 % in the first mode,
    ``zeta_high`` in every other, C = M V diag(2 zeta_i w_i) V^T M (V from eigh(K, M),
    mass-normalised). Its high modes ring after every transition."""
    beam = tfd.examples.fe_beam(n_elements, mu_n0=mu_n0)
    a = beam.arrays()
    w2, V = scipy.linalg.eigh(a.K, a.M)
    zeta = np.full(w2.size, zeta_high)
    zeta[0] = 0.005
    C = a.M @ V @ np.diag(2.0 * zeta * np.sqrt(w2)) @ V.T @ a.M
    return tfd.Structure(
        a.M,
        a.K,
        C=0.5 * (C + C.T),
        force=a.force_re,
        contacts=beam.contacts,
        dof_names=beam.dof_names,
        response=beam.dof_names[beam.response],
    )


def _stick_intervals(model, result, omega, n_steps):
    """Stick intervals a period of ``result``'s orbit, sampled on the grid of n_steps."""
    stuck = (
        tfd.time_history(model, omega, 1, init=result, steps_per_period=n_steps).joint_state[:n_steps] == 0
    )
    return int(np.count_nonzero(stuck & ~np.roll(stuck, 1)))


# Each pair brackets, within 1e-6 of mu_n0 (N), where the fine grid's orbit of the 12-element beam
# (26,102 fine steps a period) with 2 % modal damping above its first mode gains a transition
# pair (found by bisection on the fine grid): a ringing peak of the stuck contact's force (its
# high modes) just reaching the limit, a slip of about one fine step below the upper value; and
# the slip's velocity, ringing, just reaching zero, a stick of about one fine step above the
# lower. With each, the stuck share's tolerance: a stick just born at a velocity's tangency moves
# with the square root of the state's error (both orbits converged to tol 1e-11: measured 5e-8
# apart there, 2e-9 at the force's graze), while the pair it adds moves the share by 4.7e-5.
RINGING_GRAZES = {
    "force reaches the limit": ((7.463275146484376, 7.4632812500000005), 1e-8),
    "slip velocity reaches zero": ((4.000495910644531, 4.000499725341797), 1e-6),
}


@pytest.mark.parametrize("graze", RINGING_GRAZES)
def test_a_ringing_high_mode_that_just_reaches_the_limit_is_not_missed(graze):
    """Where a ringing high mode just reaches a transition (RINGING_GRAZES), on both sides of it
    the coarse steps' orbit is the fine grid's: the stuck share (the transition pair that one
    side has and the other lacks moves it by 2.5e-5 and 4.7e-5: measured, so a missed pair
    shows), the friction work within 1e-8 of the input's, every DOF's amplitude 1e-8 (measured
    2e-11 and 2e-10). With the fast modes' bound left out of certify's leave conditions the
    force's graze is 1e-4 off in the stuck share (checked by hand: a mutation)."""
    (brackets, share_tol), shares = RINGING_GRAZES[graze], []
    for mu_n0 in brackets:
        beam = _modally_damped_beam(12, mu_n0, 0.02)
        omega = 0.9 * tfd.linear_modes(beam)[0][0]
        n_fine = _fine_count(beam, omega)
        coarse = tfd.steady_state(beam, omega, tol=1e-11)
        fine = tfd.steady_state(beam, omega, tol=1e-11, steps_per_period=n_fine)
        assert coarse.steps_per_period == COARSE_STEPS and fine.steps_per_period == n_fine > LEVELS_FROM
        assert coarse.status == fine.status == "ok"
        assert coarse.stick_fraction == pytest.approx(fine.stick_fraction, abs=share_tol)
        assert coarse.e_friction == pytest.approx(fine.e_friction, abs=1e-8 * fine.e_input)
        np.testing.assert_allclose(coarse.amps, fine.amps, rtol=1e-8)
        shares.append((fine.stick_fraction, _stick_intervals(beam, fine, omega, n_fine)))
    # the premise: the two sides' fine orbits differ by a transition pair a half period
    (share_lo, sticks_lo), (share_hi, sticks_hi) = shares
    assert abs(sticks_lo - sticks_hi) == 2 and abs(share_lo - share_hi) > 20 * share_tol


def test_a_sweep_on_levels_is_its_points_from_rest():
    """Along a sweep the points share one step-matrix table, emptied at every omega with its
    levels (a level built at the omega before, for its step, was once kept when the same
    combination came back in the same slot: wrong coarse steps at the third point). Each point
    of the sweep is the steady state from rest at its omega (amplitudes, energies 1e-8)."""
    beam = tfd.examples.fe_beam(8, mu_n0=0.2)
    omegas = [70.0, 86.0, 102.0, 118.0]
    swept = tfd.sweep(beam, omegas, tol=1e-11)
    for r in swept:
        alone = tfd.steady_state(beam, r.omega, tol=1e-11)
        _assert_same_orbit(r, alone, 1e-8)


def test_the_stiffest_beam_balances_its_energy():
    """The 40-element FE beam (80 DOFs, 83.8 million fine steps a period: no fine grid to compare
    with) closes its period's energy balance, which weighs the state's share in the highest modes
    by their stiffness (1e14 times the first mode's): its step matrices updated from a
    neighbouring combination (step_matrix.update_from) left it 5e-8 off, an energy_mismatch."""
    beam = tfd.examples.fe_beam(40)
    omega = 0.9 * float(tfd.linear_modes(beam)[0][0])
    # "ok" includes shooting.energy_check: input - viscous - friction = the change of the stored
    # energy over the period, to 1e-9 of the energies
    assert tfd.steady_state(beam, omega).status == "ok"
