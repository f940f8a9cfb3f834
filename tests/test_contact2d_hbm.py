"""tfd.Contact2D in harmonic balance (issue 28 item 4): the exact AFT of the tangential force
along (u, v) (_kernels/aft2d.py) against a sampled return map of the law and its Jacobians
against central differences; hbm against the closed forms and against time integration (which
tests/test_contact2d_reference.py checks against the event-driven reference); branches, peaks,
nonlinear modes and studies."""

import math

import numpy as np
import pytest
from test_contact2d import C2, FORCE, K2, M2, SEPARATING, linear, pad, two_dof

import tfd_fast as tfd
from tfd_fast._kernels import aft, aft2d
from tfd_fast.schema import contact2d_rows

H = 5
NB = 2 * H + 1


def poly(*terms):
    """Coefficients of sum a cos(h t) + b sin(h t) (terms (h, a, b); h = 0: the mean a)."""
    U = np.zeros(NB)
    for h, a, b in terms:
        if h == 0:
            U[0] = a
        else:
            U[2 * h - 1], U[2 * h] = a, b
    return U


# (kt, kn, mu, n0), U, V: orbits that stick, slip both ways, separate and close (into stick and
# into slip), and one that never separates
MOTIONS = {
    "separates": (
        (1.0, 2.0, 0.5, 0.3),
        poly((1, 1.0, 0.0), (2, 0.1, 0.2)),
        poly((0, 0.1, 0), (1, 0.4, 0.3), (3, 0.05, 0.0)),
    ),
    "closes_stuck": (
        (1.0, 2.0, 0.5, 0.3),
        poly((1, 0.05, 0.3), (3, 0.02, 0.0)),
        poly((0, 0.0, 0), (1, 0.5, 0.0)),
    ),
    "closed": ((2.0, 1.0, 0.3, 1.0), poly((1, 1.0, 0.5), (2, 0.0, 0.1)), poly((1, 0.3, -0.2), (2, 0.1, 0.0))),
    "harmonics": (
        (1.0, 5.0, 0.8, 0.5),
        poly((1, 0.7, 0.0), (3, 0.2, 0.1), (5, 0.05, 0.02)),
        poly((1, 0.2, 0.1), (2, 0.05, 0.1), (4, 0.03, 0.0)),
    ),
}


def aft2d_force(params, U, V, s0=None):
    t, nrm = contact2d_rows(*params)
    coef, ju, jv = np.zeros(NB), np.zeros((NB, NB)), np.zeros((NB, NB))
    pieces, table = aft.workspace(H)
    if s0 is None:  # the loop's own slip, as a sweep's next call would start from
        s0 = aft2d.contact2d_force(t, nrm, U, V, H, 0.0, coef, ju, jv, pieces, table)[3]
    out = aft2d.contact2d_force(t, nrm, U, V, H, s0, coef, ju, jv, pieces, table)
    return coef.copy(), ju.copy(), jv.copy(), out


def sampled_law(params, U, V, samples, periods=3):
    """The law by a return map on ``samples`` points a period (an independent discretisation:
    open: f = 0 and the slider at u; closing between two samples: the slider at u where v
    crosses the level, by linear interpolation; else the trial force kt (u - s) clipped to
    mu N), and its Fourier coefficients over the last period by the rectangle rule; the friction
    work by the trapezoidal rule along s."""
    kt, kn, mu, n0 = params
    t = 2.0 * np.pi * np.arange(periods * samples) / samples
    h = np.arange(1, H + 1)
    cos, sin = np.cos(np.outer(t, h)), np.sin(np.outer(t, h))
    u = U[0] + cos @ U[1::2] + sin @ U[2::2]
    v = V[0] + cos @ V[1::2] + sin @ V[2::2]
    f = np.zeros_like(u)
    s = u[0]
    work = 0.0
    for i in range(u.size):
        N = n0 + kn * v[i]
        s_old = s
        if N <= 0.0:
            s = u[i]
        else:
            N_before = n0 + kn * v[i - 1]
            if i > 0 and N_before <= 0.0:  # closed since the last sample: s at the closing
                x = -N_before / (N - N_before)
                s = s_old = u[i - 1] + x * (u[i] - u[i - 1])
            trial = kt * (u[i] - s)
            if abs(trial) > mu * N:
                f[i] = math.copysign(mu * N, trial)
                s = u[i] - f[i] / kt
            else:
                f[i] = trial
        if i >= (periods - 1) * samples:
            work += 0.5 * (f[i] + f[i - 1]) * (s - s_old)  # the trapezoid along s
    last = slice((periods - 1) * samples, None)
    coef = np.zeros(NB)
    coef[0] = f[last].mean()
    coef[1::2] = 2.0 * (cos[last] * f[last, None]).mean(axis=0)
    coef[2::2] = 2.0 * (sin[last] * f[last, None]).mean(axis=0)
    return coef, work


@pytest.mark.parametrize("case", sorted(MOTIONS))
def test_the_exact_aft_is_the_limit_of_the_sampled_law(case):
    params, U, V = MOTIONS[case]
    coef, _, _, (work, _, slipped, _) = aft2d_force(params, U, V)
    assert slipped
    scale = np.max(np.abs(coef))
    # the sampled law converges to the AFT: measured 2e-7 to 1.3e-6, 3e-8 to 5e-8, 1.5e-9 to
    # 6e-9 of the force at 2^11, 2^13, 2^15 samples; the work within 3e-8
    errors = []
    for samples in (2**11, 2**13, 2**15):
        c, w = sampled_law(params, U, V, samples)
        errors.append(np.max(np.abs(c - coef)) / scale)
    assert errors[2] < 2e-8 and errors[2] < 0.25 * errors[1] < 0.0625 * errors[0]
    assert w == pytest.approx(work, rel=1e-6)


@pytest.mark.parametrize("case", sorted(MOTIONS))
def test_the_aft_jacobians_match_central_differences(case):
    params, U, V = MOTIONS[case]
    _, ju, jv, (*_, s_start) = aft2d_force(params, U, V)
    eps = 1e-6
    for X, jac, which in ((U, ju, "u"), (V, jv, "v")):
        fd = np.zeros((NB, NB))
        for j in range(NB):
            Xp, Xm = X.copy(), X.copy()
            Xp[j] += eps
            Xm[j] -= eps
            args_p = (params, Xp, V, s_start) if which == "u" else (params, U, Xp, s_start)
            args_m = (params, Xm, V, s_start) if which == "u" else (params, U, Xm, s_start)
            fd[:, j] = (aft2d_force(*args_p)[0] - aft2d_force(*args_m)[0]) / (2 * eps)
        np.testing.assert_allclose(jac, fd, atol=1e-6 * np.max(np.abs(fd)), err_msg=which)


def _against_sampled(params, U, V, samples=2**15):
    coef, _, _, (work, *_) = aft2d_force(params, U, V)
    c, w = sampled_law(params, U, V, samples)
    return np.max(np.abs(c - coef)) / np.max(np.abs(coef)), work, w


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_slip_just_before_a_separation_in_one_sample_interval(sign):
    # a small stuck force of either sign whose limit reaches it, and then zero, within one
    # sample interval: both slip conditions hold at the interval's end (the limit is below 0
    # there), and the earliest, not the first listed, is the slip
    params, v_sep, a = (1.0, 2.0, 0.5, 0.3), -0.15, 0.3
    dt = 2.0 * math.pi / (aft.SAMPLES_PER_HARMONIC * H)
    phi, b = dt / 2.0, dt / 4.0 * a / 2.0
    V = poly((0, v_sep, 0), (1, a * math.cos(phi), a * math.sin(phi)))
    U = poly((1, sign * b * math.sin(phi), -sign * b * math.cos(phi)))
    error, work, w = _against_sampled(params, U, V)
    assert error < 1e-6 and work > 0.0 and work == pytest.approx(w, rel=1e-3)


def test_a_separation_exactly_at_a_sample_is_located_there():
    # v = v_sep at theta = 0, a grid point, going down: the contact opens there, not a sample
    # interval earlier
    params, v_sep = (1.0, 2.0, 0.5, 0.3), -0.15
    U = poly((1, 0.4, 0.2), (2, 0.05, 0.0))
    for shift in (0.0, 1e-13):
        error, work, w = _against_sampled(params, U, poly((0, v_sep + shift, 0), (1, 0.0, -0.3)))
        assert error < 2e-8 and work == pytest.approx(w, rel=1e-6)


def test_the_cross_jacobian_is_zero_where_the_normal_load_is_fixed_and_stuck():
    # stuck all period and never separating: f = kt (u - s), no dependence on v
    params, U, V = (1.0, 1.0, 5.0, 10.0), poly((1, 0.1, 0.0)), poly((1, 0.1, 0.0))
    coef, ju, jv, (work, stick, slipped, _) = aft2d_force(params, U, V, s0=0.0)
    assert not slipped and stick == 1.0 and work == 0.0
    assert np.max(np.abs(jv)) == 0.0
    np.testing.assert_allclose(ju, np.eye(NB), atol=1e-14)


# ------------------------------------------------------------------ hbm against closed forms


@pytest.mark.parametrize("omega", [0.8, 1.0, 1.2])
def test_hbm_of_a_contact_whose_normal_motion_is_nil_is_the_jenkins_hbm(omega):
    s2 = two_dof(pad(n0=1.0, kt=0.5, mu=0.4), force=[1.0, 0.0])
    s1 = tfd.Structure(M=[[1.0]], K=[[1.0]], C=[[0.05]], force=[1.0], contacts=[tfd.Contact(0.5, 0.4, dof=0)])
    a, b = tfd.hbm(s2, omega, harmonics=7), tfd.hbm(s1, omega, harmonics=7)
    assert a.status == b.status == "ok"
    assert a.amps[0] == pytest.approx(b.amp, rel=1e-10) and a.amps[1] <= 1e-15 * a.amps[0]
    assert a.e_frictions[0] == pytest.approx(b.e_friction, rel=1e-10)
    assert a.stick_fractions[0] == pytest.approx(b.stick_fraction, abs=1e-10)


@pytest.mark.parametrize("omega", [0.8, 1.3])
def test_hbm_of_a_contact_open_all_the_period_is_the_bare_structure(omega):
    r = tfd.hbm(two_dof(pad(n0=-5.0)), omega, harmonics=5)
    assert r.status == "ok"
    np.testing.assert_allclose(r.amps, linear(K2, omega), rtol=1e-10)
    assert r.e_friction == 0.0 and r.stick_fractions[1] == 0.0


@pytest.mark.parametrize("omega", [0.8, 1.3])
def test_hbm_of_a_contact_that_neither_slips_nor_separates_adds_its_springs(omega):
    r = tfd.hbm(two_dof(pad(n0=50.0, mu=10.0)), omega, harmonics=5)
    assert r.status == "ok"
    np.testing.assert_allclose(r.amps, linear(K2 + np.diag([1.0, 2.0]), omega), rtol=1e-10)
    np.testing.assert_allclose(r.stick_fractions, [1.0, 1.0], atol=1e-12)


# ------------------------------------------------------------------- hbm against time integration


@pytest.mark.parametrize("n0, omega", SEPARATING)
def test_hbm_converges_to_the_time_integration(n0, omega):
    s = two_dof(pad(n0=n0))
    ti = tfd.steady_state(s, omega)
    errors = []
    for harmonics in (5, 15, 45):
        r = tfd.hbm(s, omega, harmonics=harmonics, stability=True)
        assert r.status == "ok"
        errors.append(np.max(np.abs(r.amps / ti.amps - 1.0)))
    # measured 1e-4, 5e-6, 5e-8 to 1.4e-7 (the separation's kink converges as H^-2 or faster)
    assert errors[2] < 1e-6 and errors[2] < errors[1] < errors[0]
    assert r.e_friction == pytest.approx(ti.e_friction, rel=1e-6)
    np.testing.assert_allclose(r.stick_fractions, ti.stick_fractions, atol=1e-5)
    # Hill's method through the exact AFT Jacobians (the cross term included) is the period map's
    assert r.floquet == pytest.approx(ti.floquet, rel=1e-8)


@pytest.mark.parametrize("n0, omega", SEPARATING[:2])
def test_the_contact_forces_moments_agree_between_the_methods(n0, omega):
    s = two_dof(pad(n0=n0))
    ti, hb = tfd.steady_state(s, omega), tfd.hbm(s, omega, harmonics=45)
    # TI integrates fn, fn cos, fn sin along the orbit; HBM reads the AFT's coefficients
    np.testing.assert_allclose(hb.force_means, ti.force_means, rtol=1e-5)
    np.testing.assert_allclose(hb.force_amps_h1, ti.force_amps_h1, rtol=1e-5)
    assert ti.force_means[1] > 0.0  # separating lifts the mean normal force above n0


@pytest.mark.parametrize("method", ["ti", "hbm"])
def test_the_moments_of_a_contact_that_neither_slips_nor_separates(method):
    # both springs linear: the normal force's first harmonic is kn |V1|, the tangential kt |U1|,
    # the normal mean 0 (N's mean is n0); the exact linear response gives U1, V1
    s = two_dof(pad(n0=50.0, mu=10.0))
    omega = 1.3
    r = tfd.steady_state(s, omega) if method == "ti" else tfd.hbm(s, omega, harmonics=5)
    q1 = np.linalg.solve(K2 + np.diag([1.0, 2.0]) - omega**2 * M2 + 1j * omega * C2, FORCE)
    np.testing.assert_allclose(r.force_amps_h1, [1.0 * abs(q1[0]), 2.0 * abs(q1[1])], rtol=1e-9)
    assert abs(r.force_means[1]) <= 1e-9 * r.force_amps_h1[1]


def test_a_jenkins_joints_force_moments_agree_between_the_methods():
    one = tfd.OneDof(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_n0=1.0, mu_gamma=0.1)
    ti, hb = tfd.steady_state(one, 0.98), tfd.hbm(one, 0.98, harmonics=45)
    np.testing.assert_allclose(hb.force_amps_h1, ti.force_amps_h1, rtol=1e-5)
    np.testing.assert_allclose(hb.force_means, ti.force_means, rtol=1e-5)


def chain_with_pad(n=5):
    """A chain of n DOFs on springs, a 2D contact between DOF 1 (tangential) and a relative
    normal motion of DOFs 3 and 4."""
    K = 2.0 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    K[-1, -1] = 1.0
    w_n = np.zeros(n)
    w_n[3], w_n[4] = 1.0, -1.0
    force = np.zeros(n, complex)
    force[1], force[4] = 0.5, 0.6 * np.exp(1.0j)
    contact = tfd.Contact2D(kt=0.5, kn=1.5, mu=0.5, n0=0.1, dof_t=1, w_n=w_n, name="pad")
    return tfd.Structure(M=np.eye(n), K=K + 0.2 * np.eye(n), C=0.03 * K, force=force, contacts=[contact])


def test_the_condensed_solve_takes_the_cross_term():
    s = chain_with_pad()
    dense = tfd.hbm(s, 0.9, harmonics=9, condense=False)
    condensed = tfd.hbm(s, 0.9, harmonics=9, condense=True)
    assert dense.status == condensed.status == "ok"
    assert 0.0 < dense.stick_fractions[1] < 1.0  # it separates
    np.testing.assert_allclose(
        condensed.state, dense.state, rtol=1e-9, atol=1e-11 * np.abs(dense.state).max()
    )
    # one Newton solve through the contact coordinates is the dense one (Newton alone would
    # reach the same state with a Jacobian that missed the cross term, only slower)
    from tfd_fast._kernels import hbm as kernels
    from tfd_fast.solvers.hbm import _balance_jacobian, _contact_jacobians
    from tfd_fast.solvers.packing import packed

    H = 9
    sa = packed(s).arrays
    N = s.ndof * (2 * H + 1)
    q, out_c = dense.state[:N], np.zeros((2, kernels.OUT_C_COLUMNS))
    out_c[:, 3] = dense.state[N:]
    J = _balance_jacobian(sa, 0.9, H, q, out_c)
    b = np.random.default_rng(0).standard_normal(N)
    cws = kernels.condensed_workspace(s.ndof, 2, H)
    assert kernels.factor(sa, 0.9, H, cws)
    x = np.zeros(N)
    assert kernels.condensed_solve(sa, H, _contact_jacobians(sa, 0.9, H, q, out_c), cws, b.copy(), x)
    np.testing.assert_allclose(x, np.linalg.solve(J, b), rtol=0, atol=1e-10 * np.abs(x).max())
    ti = tfd.steady_state(s, 0.9)
    assert ti.status == "ok"
    np.testing.assert_allclose(dense.amps, ti.amps, rtol=2e-3)


def test_the_same_problem_in_other_units_gives_the_same_answer():
    # lengths in mm (x 1000), forces in mN (x 1000): stiffnesses stay, n0 and force scale
    base = two_dof(pad(n0=0.3))
    scaled = tfd.Structure(
        M=M2,
        K=K2,
        C=C2,
        force=1e3 * FORCE,
        contacts=[tfd.Contact2D(kt=1.0, kn=2.0, mu=0.5, n0=300.0, dof_t=0, dof_n=1, name="pad")],
    )
    a, b = tfd.hbm(base, 1.0, harmonics=9), tfd.hbm(scaled, 1.0, harmonics=9)
    assert a.status == b.status == "ok" and a.periods == b.periods
    np.testing.assert_allclose(b.amps, 1e3 * a.amps, rtol=1e-10)
    np.testing.assert_allclose(b.stick_fractions, a.stick_fractions, atol=1e-10)


# ------------------------------------------------- branches, peaks, nonlinear modes, studies


def test_the_branch_through_the_resonance_matches_time_integration():
    s = two_dof(pad(n0=0.3))
    b = tfd.hbm_branch(s, 0.8, 1.2, harmonics=15)
    assert b.status == "ok"
    top = max(b.points, key=lambda p: p.amp)
    ti = tfd.steady_state(s, top.omega)
    assert top.amp == pytest.approx(ti.amp, rel=1e-4)
    assert all(p.stable is not None for p in b.points)


def test_peak_by_hbm_agrees_with_time_integration():
    s = two_dof(pad(n0=0.3))
    by_hbm = tfd.peak(s, (0.9, 1.1), method="hbm", harmonics=15)
    by_ti = tfd.peak(s, (0.9, 1.1), method="ti")
    (p,), (q,) = [x for x in by_hbm.peaks if x.status == "ok"], [x for x in by_ti.peaks if x.status == "ok"]
    assert p.omega == pytest.approx(q.omega, rel=1e-4) and p.amp == pytest.approx(q.amp, rel=1e-4)


def test_its_fields_are_design_parameters():
    s = two_dof(pad(n0=0.3))
    assert s.contact_fields == {"pad": ("kt", "kn", "mu", "n0"), "pad_n": ()}
    changed = s.with_contacts({"pad.n0": 0.6, "pad.kt": 2.0})
    rebuilt = two_dof(pad(n0=0.6, kt=2.0))
    np.testing.assert_array_equal(changed.arrays().contact_params, rebuilt.arrays().contact_params)
    with pytest.raises(tfd.ParameterError, match="pad_n has no field n0"):
        s.with_contacts({"pad_n.n0": 0.6})
    with pytest.raises(tfd.ParameterError, match="pad_n is a row of an element"):
        s.with_contact("pad_n", n0=0.6)
    with pytest.raises(tfd.ParameterError, match="pad has no field kd"):
        s.with_contact("pad", kd=0.6)
    best = tfd.optimize(s, {"pad.n0": (0.1, 1.0)}, omega=(0.9, 1.1), method="hbm", harmonics=3)
    # the optimum's peak is the peak of the model at the optimum (by the same method)
    at = tfd.peak(s.with_contacts(best.params), (0.9, 1.1), method="hbm", harmonics=3)
    assert best.peak_amp == pytest.approx(max(p.amp for p in at.peaks), rel=1e-6)
    assert best.peak_amp <= max(p.amp for p in tfd.peak(s, (0.9, 1.1), method="hbm", harmonics=3).peaks)


def coupled(n0, mu=0.5):
    """Two DOFs coupled by a spring, the 2D contact across them, so both modes move both."""
    K = np.array([[1.5, -0.5], [-0.5, 2.5]])
    c = tfd.Contact2D(kt=1.0, kn=2.0, mu=mu, n0=n0, dof_t=0, dof_n=1, name="pad")
    return tfd.Structure(M=M2, K=K, C=C2, force=[1.0, 0.0], contacts=[c])


def test_nonlinear_modes_at_the_closed_forms():
    amps = [0.05, 0.5]
    # never touching (n0 < 0 beyond the motion): the bare structure's modes
    w_open = np.sqrt(np.linalg.eigvalsh(coupled(-50.0).K))
    m = tfd.nonlinear_mode(coupled(-50.0), amps, harmonics=5)
    np.testing.assert_allclose(m.omega, w_open[0], rtol=1e-10)
    # stuck and closed: both springs added
    w_stuck = np.sqrt(np.linalg.eigvalsh(coupled(0.0).K + np.diag([1.0, 2.0])))
    m = tfd.nonlinear_mode(coupled(500.0, mu=10.0), amps, harmonics=5)
    np.testing.assert_allclose(m.omega, w_stuck[0], rtol=1e-10)


def test_a_nonlinear_mode_that_slips_and_separates_softens_between_them():
    s = coupled(0.05)
    w_open = np.sqrt(np.linalg.eigvalsh(s.K))[0]
    w_stuck = np.sqrt(np.linalg.eigvalsh(s.K + np.diag([1.0, 2.0])))[0]
    m = tfd.nonlinear_mode(s, [0.01, 0.3, 3.0, 30.0], harmonics=9)
    assert all(st == "ok" for st in m.status)
    assert np.all(np.diff(m.omega) < 0.0)  # softening as it slips and opens
    assert w_open < m.omega[-1] < m.omega[0] <= w_stuck * (1 + 1e-9)
    assert np.all(m.damping_ratio[1:] > m.damping_ratio_linear)  # friction dissipates


PAD_HBM_STUDY = """
study: pad_hbm
model: structure
method: [ti, hbm]
solver: {harmonics: 15}
structure:
  M: [[1.0, 0.0], [0.0, 1.0]]
  K: [[1.0, 0.0], [0.0, 2.0]]
  C: [[0.05, 0.0], [0.0, 0.05]]
  force: [1.0, 0.7021]
  force_im: [0.0, 0.3835]
  dof_names: [slide, press]
contacts:
  - {name: pad, law: contact2d, dof_t: slide, dof_n: press, kt: 1.0, kn: 2.0, mu: 0.5, n0: 0.3}
params:
  omega: [0.8, 1.2]
"""


def test_a_study_with_a_contact2d_by_both_methods(tmp_path):
    import pandas as pd

    from tfd_fast.run import runner
    from tfd_fast.studies import study as st

    (tmp_path / "s.yaml").write_text(PAD_HBM_STUDY)
    table = runner.run(st.load(tmp_path / "s.yaml"), tmp_path / "out", jobs=1).table
    df = pd.read_parquet(table)
    assert len(df) == 4 and set(df["status"]) == {"ok"}
    for omega in (0.8, 1.2):
        ti, hb = (df[(df.omega == omega) & (df.method == m)].iloc[0] for m in ("ti", "hbm"))
        assert hb["amp"] == pytest.approx(ti["amp"], rel=1e-4)
        assert hb["separated_fraction_pad"] == pytest.approx(ti["separated_fraction_pad"], abs=1e-3)
        assert 0.0 < hb["separated_fraction_pad"] < 1.0
        assert hb["n_mean_pad"] == pytest.approx(ti["n_mean_pad"], rel=1e-4)
        assert hb["n_amp_h1_pad"] == pytest.approx(ti["n_amp_h1_pad"], rel=1e-4)

    # the default plot adds the law's panels: the separated share and the mean normal force
    from tfd_fast.report.plots import figure

    fig = figure(table)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert any("separated at pad" in t for t in labels) and any("mean normal force" in t for t in labels)
