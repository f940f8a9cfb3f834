"""tfd.Gap, the unilateral spring (issue 28 item 2, DESIGN section 10): closed forms, the
independent event-driven reference (tests/reference_gap.py), energy balance, the same answer in
other units, harmonic balance converging to the time integration, the exact AFT Jacobian, and
refusals."""

import math
import os
import sys

import numpy as np
import pytest

import tfd_fast as tfd
from tfd_fast._kernels import aft
from tfd_fast.schema import gap_row

sys.path.insert(0, os.path.dirname(__file__))
from reference_gap import reference_gap_steady_state  # noqa: E402

M1, C1, K1, F1 = 1.0, 0.05, 1.0, 1.0


def _linear(k, omega, m=M1, c=C1, f=F1):
    """Complex amplitude of m q'' + c q' + k q = f cos(omega t)."""
    return f / complex(k - m * omega * omega, c * omega)


def _oscillator(k_gap, gap, two_sided=False, *, m=M1, c=C1, k=K1, f=F1):
    return tfd.Structure(
        M=[[m]], K=[[k]], C=[[c]], force=[f], contacts=[tfd.Gap(k_gap, gap, two_sided=two_sided, dof=0)]
    )


def _chain(k_gap, gap):
    """The reference's 2-DOF chain with a one-sided gap on q0 - q1 (its self-check's case 4)."""
    K = np.array([[2.0, -1.0], [-1.0, 1.0]])
    return tfd.Structure(
        M=np.eye(2), K=K, C=0.05 * K, force=[0.0, 1.0], contacts=[tfd.Gap(k_gap, gap, dofs=(0, 1))]
    )


# ------------------------------------------------------------------------------ closed forms


@pytest.mark.parametrize("method", ["ti", "hbm"])
def test_a_gap_never_reached_is_the_linear_response(method):
    omega = 0.8
    a = abs(_linear(K1, omega))
    s = _oscillator(10.0, 100.0 * a)
    r = tfd.steady_state(s, omega) if method == "ti" else tfd.hbm(s, omega, harmonics=5)
    assert r.status == "ok"
    assert r.amp == pytest.approx(a, rel=1e-10)
    assert r.stick_fractions[0] == 0.0  # never pressed


@pytest.mark.parametrize("method", ["ti", "hbm"])
def test_a_two_sided_gap_of_zero_is_a_linear_spring(method):
    omega = 0.8
    s = _oscillator(2.0, 0.0, two_sided=True)
    r = tfd.steady_state(s, omega) if method == "ti" else tfd.hbm(s, omega, harmonics=5)
    assert r.status == "ok"
    assert r.amp == pytest.approx(abs(_linear(K1 + 2.0, omega)), rel=1e-10)
    assert r.offset == pytest.approx(0.0, abs=1e-10 * r.amp)


@pytest.mark.parametrize("method", ["ti", "hbm"])
def test_an_interference_fit_that_never_opens_is_linear_about_its_offset(method):
    # gap -0.5: pressed at rest, the static offset k_gap gap / (k + k_gap) = -1/3; a motion of
    # amplitude ~0.2 never lets go
    omega, k_gap, gap = 0.8, 2.0, -0.5
    s = _oscillator(k_gap, gap, f=0.1)
    r = tfd.steady_state(s, omega) if method == "ti" else tfd.hbm(s, omega, harmonics=5)
    assert r.status == "ok"
    assert r.amp == pytest.approx(abs(_linear(K1 + k_gap, omega, f=0.1)), rel=1e-10)
    assert r.offset == pytest.approx(k_gap * gap / (K1 + k_gap), rel=1e-10)
    assert r.stick_fractions[0] == pytest.approx(1.0, abs=1e-12)


def test_a_stiff_stop_at_zero_is_a_stop():
    # a stop at u = 0, 1e4 and 1e6 times the structure's stiffness: the motion stays on its side
    # to within the stop's compliance, whose penetration falls as 1/sqrt(k) (the impact's
    # speed over the stop's frequency), and the stop does no work (it is elastic)
    omega = 1.5
    tops = []
    for k_gap in (1e4, 1e6):
        r = tfd.steady_state(_oscillator(k_gap, 0.0), omega)
        assert r.status == "ok"
        tops.append(r.offset + r.amp)
        assert 0.0 < tops[-1] <= 0.05 * r.amp
        assert r.e_friction == 0.0
        assert r.e_input == pytest.approx(r.e_viscous, rel=1e-8)
    assert tops[0] / tops[1] == pytest.approx(10.0, rel=0.05)


# ------------------------------------------------------------------- the independent reference


@pytest.mark.parametrize(
    "case",
    [
        dict(omega=1.0, k_gap=10.0, gap=10.0),  # near resonance, gap half the free amplitude
        dict(omega=0.8, k_gap=10.0, gap=0.5 * abs(_linear(K1, 0.8))),
        dict(omega=1.2, k_gap=3.0, gap=0.3, two_sided=True),
        dict(omega=0.5, k_gap=1e4, gap=0.0),  # a stiff stop, six changes a period
        dict(omega=0.8, k_gap=1e4, gap=0.0),  # an unstable orbit (multiplier 1.95): both say so
    ],
)
def test_time_integration_matches_the_event_driven_reference(case):
    two = case.get("two_sided", False)
    s = _oscillator(case["k_gap"], case["gap"], two)
    r = tfd.steady_state(s, case["omega"])
    ref = reference_gap_steady_state(
        [[M1]], [[C1]], [[K1]], [F1], case["omega"], [(np.array([1.0]), case["k_gap"], case["gap"], two)]
    )
    assert (r.status == "ok") == (ref["status"] == "ok") and r.status in ("ok", "unstable")
    assert r.floquet == pytest.approx(ref["floquet"], rel=1e-3)
    assert r.amp == pytest.approx(ref["amp"][0], rel=1e-6)
    assert r.offset == pytest.approx(0.5 * (ref["qmax"][0] + ref["qmin"][0]), abs=1e-6 * r.amp)
    assert r.amp_h1 == pytest.approx(math.hypot(ref["hc"][0], ref["hs"][0]), rel=1e-6)
    assert r.stick_fractions[0] == pytest.approx(ref["closed_fraction"][0], abs=1e-6)
    # energy balance: the gap is elastic
    assert r.e_input == pytest.approx(r.e_viscous, rel=1e-9)
    assert r.e_input == pytest.approx(ref["e_in"], rel=1e-6)


@pytest.mark.parametrize("omega, k_gap", [(0.45, 5.0), (0.75, 5.0), (0.6, 1.0)])
def test_a_relative_gap_in_a_chain_matches_the_reference(omega, k_gap):
    # the gap at half the linear |q0 - q1| (at omega = 0.6 with k_gap = 5 two stable orbits
    # coexist, and each solver's start picks its own: not a point to compare)
    K = np.array([[2.0, -1.0], [-1.0, 1.0]])
    lin = np.linalg.solve(K - omega**2 * np.eye(2) + 1j * omega * 0.05 * K, [0.0, 1.0])
    gap = 0.5 * abs(lin[0] - lin[1])
    r = tfd.steady_state(_chain(k_gap, gap), omega)
    ref = reference_gap_steady_state(
        np.eye(2), 0.05 * K, K, [0.0, 1.0], omega, [(np.array([1.0, -1.0]), k_gap, gap, False)]
    )
    assert ref["status"] == "ok" and r.status == "ok"
    np.testing.assert_allclose(r.amps, ref["amp"], rtol=1e-6)
    assert r.stick_fractions[0] == pytest.approx(ref["closed_fraction"][0], abs=1e-6)
    assert r.e_input == pytest.approx(r.e_viscous, rel=1e-9)


def test_a_grazing_contact_is_not_missed():
    # the free amplitude is 1; the stop at 1 - 1e-6 is touched for 4.5e-4 of the period, well
    # inside one step
    omega = 0.8
    f = 1.0 / abs(_linear(K1, omega))
    gap = 1.0 - 1e-6
    r = tfd.steady_state(_oscillator(1.0, gap, f=f), omega)
    ref = reference_gap_steady_state([[M1]], [[C1]], [[K1]], [f], omega, [(np.array([1.0]), 1.0, gap, False)])
    assert r.status == "ok"
    assert r.stick_fractions[0] > 0.0
    assert r.stick_fractions[0] == pytest.approx(ref["closed_fraction"][0], rel=1e-3)
    assert r.amp == pytest.approx(ref["amp"][0], rel=1e-9)


def test_the_same_problem_in_other_units_gives_the_same_answer():
    # lengths in mm instead of m (x 1e3), forces in mN (x 1e3): stiffness per length unchanged,
    # mass and damping likewise; the amplitude scales by 1e3, the energies by 1e6
    omega, k_gap, gap = 0.8, 10.0, 1.3
    r = tfd.steady_state(_oscillator(k_gap, gap), omega)
    L = 1e3
    r_mm = tfd.steady_state(_oscillator(k_gap, gap * L, f=F1 * L), omega)
    assert r_mm.status == r.status == "ok"
    assert r_mm.amp / L == pytest.approx(r.amp, rel=1e-10)
    assert r_mm.e_input / L**2 == pytest.approx(r.e_input, rel=1e-10)
    h, h_mm = (
        tfd.hbm(_oscillator(k_gap, gap), omega, harmonics=9),
        tfd.hbm(_oscillator(k_gap, gap * L, f=F1 * L), omega, harmonics=9),
    )
    assert h_mm.amp / L == pytest.approx(h.amp, rel=1e-10)


# ------------------------------------------------------------------------- harmonic balance


def test_harmonic_balance_converges_to_the_time_integration():
    omega, k_gap = 0.8, 10.0
    s = _oscillator(k_gap, 0.5 * abs(_linear(K1, omega)))
    ti = tfd.steady_state(s, omega)
    errors = [abs(tfd.hbm(s, omega, harmonics=H).amp / ti.amp - 1.0) for H in (3, 9, 27)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-4


def test_gap_aft_jacobian_matches_finite_differences():
    H = 3
    U = np.array([0.4, 1.2, -0.3, 0.15, 0.07, -0.04, 0.02])
    pieces, table = aft.workspace(H)
    for cp in (gap_row(3.0, 0.5), gap_row(3.0, 0.3, two_sided=True)):
        coef, jac = np.zeros(7), np.zeros((7, 7))
        aft.contact_force(cp, U, H, 0.0, coef, jac, pieces, table)
        for j in range(7):
            e = np.zeros(7)
            e[j] = 1e-7
            cplus, cminus, dummy = np.zeros(7), np.zeros(7), np.zeros((7, 7))
            aft.contact_force(cp, U + e, H, 0.0, cplus, dummy, pieces, table)
            aft.contact_force(cp, U - e, H, 0.0, cminus, dummy, pieces, table)
            np.testing.assert_allclose(jac[:, j], (cplus - cminus) / 2e-7, rtol=1e-6, atol=1e-8)


def test_gap_aft_against_dense_quadrature():
    # the exact pieces against the force sampled densely (midpoint rule, error ~ 1/N^2)
    H = 2
    U = np.array([0.1, 1.0, 0.4, -0.2, 0.1])
    pieces, table = aft.workspace(H)
    for cp, two in ((gap_row(2.0, 0.6), False), (gap_row(2.0, 0.6, two_sided=True), True)):
        coef, jac = np.zeros(5), np.zeros((5, 5))
        _, pressed, _, _ = aft.contact_force(cp, U, H, 0.0, coef, jac, pieces, table)
        N = 200_000
        t = (np.arange(N) + 0.5) * 2 * np.pi / N
        basis = [np.ones(N)] + [f(h * t) for h in range(1, H + 1) for f in (np.cos, np.sin)]
        u = sum(c * b for c, b in zip(U, basis, strict=True))
        fn = 2.0 * np.maximum(0.0, u - 0.6) + (2.0 * np.minimum(0.0, u + 0.6) if two else 0.0)
        ref = [fn.mean()] + [2 * (fn * b).mean() for b in basis[1:]]
        np.testing.assert_allclose(coef, ref, atol=1e-8)
        closed = (u > 0.6) | ((u < -0.6) if two else False)
        assert pressed == pytest.approx(closed.mean(), abs=1e-4)


def test_the_branch_of_a_hardening_stop_folds_and_time_integration_agrees():
    # a stop at a tenth of the linear resonance amplitude bends the resonance to higher
    # frequency: the branch turns back twice; on its stable parts the time integration from the
    # branch's neighbourhood lands on the same orbit
    s = _oscillator(3.0, 2.0)
    b = tfd.hbm_branch(s, 0.8, 1.6, harmonics=9)
    assert b.complete and len(b.turning_points) >= 2
    frame = b.to_frame()
    assert (frame.status == "ok").all()
    i = int(frame.amp.idxmax())
    assert frame.amp[i] > 1.5 * abs(_linear(K1 + 3.0, frame.omega[i]))  # bent over
    ok_stable = frame[(frame.stable == True) & (frame.omega > 1.2)]  # noqa: E712
    w = float(ok_stable.omega.iloc[len(ok_stable) // 2])
    on_branch = [p for p in b.solutions_at(w) if p.stable]
    ti = tfd.steady_state(s, w)
    assert any(p.amp == pytest.approx(ti.amp, rel=1e-3) for p in on_branch)


# -------------------------------------------------------------------------------- refusals


@pytest.mark.parametrize(
    "kwargs, where",
    [
        (dict(k=0.0, gap=1.0, dof=0), "k"),
        (dict(k=-1.0, gap=1.0, dof=0), "k"),
        (dict(k=1.0, gap=math.nan, dof=0), "gap"),
        (dict(k=1.0, gap=-0.1, two_sided=True, dof=0), "gap"),
        (dict(k=1.0, gap=0.1, two_sided="yes", dof=0), "two_sided"),
        (dict(k=1.0, gap=0.1), "w"),
        (dict(k=1.0, gap=0.1, dof=0, dofs=(0, 1)), "w"),
    ],
)
def test_bad_gaps_are_refused(kwargs, where):
    with pytest.raises((tfd.ParameterError, TypeError)) as e:
        tfd.Gap(**kwargs)
    assert where in str(e.value)


def test_a_gap_on_a_dof_the_structure_lacks_is_refused():
    with pytest.raises(tfd.ParameterError, match="dof"):
        tfd.Structure(M=[[1.0]], K=[[1.0]], force=[1.0], contacts=[tfd.Gap(1.0, 0.1, dof=3)])


def test_a_gap_states_are_named_and_seed_the_next_point():
    omega = 0.8
    s = _oscillator(10.0, 0.5 * abs(_linear(K1, omega)))
    r = tfd.steady_state(s, omega)
    assert r.joint_states[0] in ("pressed_pos", "open")
    again = tfd.steady_state(s, omega, init=r)
    assert again.status == "ok" and again.amp == pytest.approx(r.amp, rel=1e-9)
    assert not r.always_stuck


GAP_STUDY = """
study: stop
model: structure
method: [ti, hbm]
structure:
  M: [[1.0]]
  K: [[1.0]]
  C: [[0.05]]
  force: [1.0]
  dof_names: [tip]
contacts:
  - {name: stop, law: gap, dof: tip, k: 10.0, two_sided: false}
params:
  omega: [0.6, 1.0]
  stop.gap: [0.5, 2.0]
solver: {harmonics: 15}
"""


def test_a_study_with_a_gap_contact(tmp_path):
    """law: gap in a study: its fields as axes and columns (in place of the Jenkins ones), its
    pressed share; the same points as the API's."""
    import pandas as pd

    from tfd_fast.run import runner
    from tfd_fast.studies import study as st

    (tmp_path / "s.yaml").write_text(GAP_STUDY)
    table = runner.run(st.load(tmp_path / "s.yaml"), tmp_path / "out", jobs=1).table
    df = pd.read_parquet(table)
    assert len(df) == 8 and set(df["status"]) == {"ok"}
    assert set(df["gap_stop"]) == {0.5, 2.0} and set(df["k_stop"]) == {10.0}
    assert "kd_stop" not in df.columns and df["kd"].isna().all()
    assert (df["e_friction_stop"] == 0.0).all()
    row = df[(df.method == "ti") & (df.omega == 1.0) & (df.gap_stop == 0.5)].iloc[0]
    r = tfd.steady_state(_oscillator(10.0, 0.5), 1.0)
    # the study sweeps omega (each point continued from the last): the same orbit to tol
    assert row["amp"] == pytest.approx(r.amp, rel=1e-9)
    assert row["stick_fraction_stop"] == pytest.approx(r.stick_fractions[0], abs=1e-9)
    assert row["stick_fraction_stop"] > 0.0
    # the default plot adds the gap's panel, its pressed share
    from tfd_fast.report.plots import figure

    labels = [ax.get_ylabel() for ax in figure(table).axes]
    assert any("pressed" in t and "stop" in t for t in labels)


@pytest.mark.parametrize(
    "edit, where, message",
    [
        ("  stop.gap: [0.5, 2.0]", "contacts[0].gap", "missing"),
        ("two_sided: false", "contacts[0].two_sided", "two_sided must be true or false"),
        ("k: 10.0", "contacts[0].kd", r"unknown contact key \(law gap\)"),
        ("k: 10.0", "contacts[0].k", "k must be > 0"),
    ],
)
def test_bad_gap_studies_are_refused(tmp_path, edit, where, message):
    from tfd_fast.errors import StudyError
    from tfd_fast.studies import study as st

    replacement = {
        "  stop.gap: [0.5, 2.0]": "  stop.k: [1.0, 2.0]",
        "two_sided: false": "two_sided: 3",
        "contacts[0].kd": "kd: 10.0",
        "contacts[0].k": "k: -1.0",
    }
    text = GAP_STUDY.replace(edit, replacement.get(where, replacement.get(edit, edit)))
    (tmp_path / "s.yaml").write_text(text)
    with pytest.raises(StudyError, match=message) as e:
        st.load(tmp_path / "s.yaml")
    assert where in str(e.value)


def test_harmonic_balance_sees_the_period_doubling_instability_of_a_stop():
    # near 0.8 a stop at gap 2 repels by a real negative multiplier (time integration and the
    # reference: 1.8146); Hill's exponents sit on the edge of the strip, Im = +-omega/2, as two
    # conjugate pairs, each one multiplier: counted once each, the growing one is found
    s = _oscillator(10.0, 2.0)
    ti = tfd.steady_state(s, 0.8)
    assert ti.status == "unstable"
    for H in (5, 15):
        h = tfd.hbm(s, 0.8, harmonics=H, stability=True)
        assert h.stable is False
        assert h.floquet == pytest.approx(ti.floquet, rel=1e-2)


def _bilinear_backbone(A, k_gap, gap):
    """(omega, first-harmonic amplitude) of the free undamped oscillation of m = k = 1 with a
    stop k_gap at u = gap reaching u = A > gap: closed-form pieces (the stiff arc about its own
    equilibrium, the soft arc about 0, matched at u = gap), the harmonic by dense quadrature."""
    ue, w1 = k_gap * gap / (1 + k_gap), math.sqrt(1 + k_gap)
    t1 = math.acos((gap - ue) / (A - ue)) / w1  # from the top to the stop's level
    B = math.hypot(gap, w1 * (A - ue) * math.sin(w1 * t1))  # the soft arc's amplitude
    phi0 = math.acos(gap / B)
    T = 2 * t1 + 2 * (math.pi - phi0)
    t = (np.arange(400_000) + 0.5) * T / 400_000
    tt = np.where(t > T / 2, t - T, t)
    stiff = np.abs(tt) < t1
    u = np.where(stiff, ue + (A - ue) * np.cos(w1 * tt), B * np.cos(phi0 + (t - t1)))
    w = 2 * math.pi / T
    return w, math.hypot(2 * np.mean(u * np.cos(w * t)), 2 * np.mean(u * np.sin(w * t)))


def test_the_nonlinear_mode_of_a_stop_is_the_bilinear_backbone():
    k_gap, gap = 3.0, 1.0
    s = tfd.Structure(M=[[1.0]], K=[[1.0]], force=0, contacts=[tfd.Gap(k_gap, gap, dof=0)])
    ref = [_bilinear_backbone(A, k_gap, gap) for A in (1.2, 1.5, 2.0, 3.0)]
    m = tfd.nonlinear_mode(s, [a for _, a in ref], harmonics=21)
    assert all(st == "ok" for st in m.status)
    np.testing.assert_allclose(m.omega, [w for w, _ in ref], rtol=3e-7)
    # below the stop it is the linear mode
    low = tfd.nonlinear_mode(s, [0.5], harmonics=5)
    assert low.omega[0] == pytest.approx(1.0, rel=1e-12)


def test_peak_and_optimize_take_a_gap():
    s = tfd.Structure(
        M=[[1.0]], K=[[1.0]], C=[[0.05]], force=[1.0], contacts=[tfd.Gap(3.0, 2.0, dof=0, name="stop")]
    )
    by_hbm = tfd.peak(s, (0.8, 1.6), method="hbm", harmonics=9).peaks[0]
    by_ti = tfd.peak(s, (0.8, 1.6), method="ti").peaks[0]
    assert by_hbm.omega == pytest.approx(by_ti.omega, rel=1e-4)
    assert by_hbm.amp == pytest.approx(by_ti.amp, rel=1e-4)
    # the design parameter <contact>.gap: the optimum's peak is no higher than the box's ends'
    best = tfd.optimize(s, {"stop.gap": (1.0, 4.0)}, (0.8, 1.6), method="hbm", harmonics=5, grid=4)
    assert 1.0 <= best.params["stop.gap"] <= 4.0
    for g in (1.0, 4.0):
        end = tfd.peak(s.with_contact("stop", gap=g), (0.8, 1.6), method="hbm", harmonics=5).peaks[0]
        assert best.peak_amp <= end.amp * (1 + 1e-9)


def test_a_gap_field_is_set_by_name_and_a_jenkins_field_refused():
    s = tfd.Structure(M=[[1.0]], K=[[1.0]], force=[1.0], contacts=[tfd.Gap(3.0, 2.0, dof=0, name="stop")])
    assert s.with_contacts({"stop.gap": 0.5}).contacts[0].gap == 0.5
    assert s.with_contacts({"all.k": 7.0}).contacts[0].k == 7.0
    assert s.with_contacts({"all.kd": 7.0}).contacts[0].k == 3.0  # no kd: all. leaves it
    with pytest.raises(tfd.ParameterError, match="stop has no field kd: its fields are k, gap"):
        s.with_contacts({"stop.kd": 1.0})


def test_a_study_sets_every_gap_through_all(tmp_path):
    # all.gap sets the field of every contact that has it, the entry's own value beside it
    import pandas as pd

    from tfd_fast.run import runner
    from tfd_fast.studies import study as st

    text = GAP_STUDY.replace("k: 10.0, two_sided: false", "k: 10.0, gap: 9.0, two_sided: false")
    text = text.replace("  stop.gap: [0.5, 2.0]", "  all.gap: [0.5, 2.0]")
    text = text.replace("method: [ti, hbm]", "method: ti").replace("solver: {harmonics: 15}\n", "")
    (tmp_path / "s.yaml").write_text(text)
    df = pd.read_parquet(runner.run(st.load(tmp_path / "s.yaml"), tmp_path / "out", jobs=1).table)
    assert set(df["gap_stop"]) == {0.5, 2.0}
    assert df.groupby("gap_stop")["amp"].nunique().sum() == 4  # every line its own response
