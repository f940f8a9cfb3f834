"""Harmonic balance: the exact AFT against closed forms, the one-term method against an
independent check, convergence to time integration with harmonics, and folds."""

import math

import numpy as np
import pytest
from conftest import one_dof, tunable
from hbm_reference import one_term, sampled_contact_force

import tfd_fast as tfd
from tfd_fast._kernels import aft
from tfd_fast.schema import jenkins_row

KD, MU = 0.1, 0.5


def joint_force(A, B=0.0, H=1, mu_n0=MU, mu_gamma=0.0, kd=KD):
    cp = jenkins_row(kd, mu_n0, mu_gamma)
    U = np.zeros(2 * H + 1)
    U[0], U[1] = B, A
    coef, jac = np.zeros_like(U), np.zeros((U.size, U.size))
    pieces, table = aft.workspace(H)
    work, stick, slipped, _ = aft.contact_force(cp, U, H, 0.0, coef, jac, pieces, table)
    return coef, jac, work, stick, slipped


# stuck (A <= mu/kd = 5), partial slip, gross slip (and nearly all-slip at 1000)
@pytest.mark.parametrize("A", [2.0, 4.999, 5.001, 5.5, 8.0, 10.0, 30.0, 1000.0])
def test_jenkins_describing_function(A):
    coef, _, work, _, slipped = joint_force(A)
    if KD * A <= MU:
        a1, b1, W = KD * A, 0.0, 0.0
        assert not slipped
    else:
        beta = math.acos(1 - 2 * MU / (KD * A))
        a1 = KD * A / math.pi * (beta - math.sin(2 * beta) / 2)
        b1 = -4 * MU / math.pi * (1 - MU / (KD * A))
        W = 4 * (KD * A - MU) * MU / KD
    assert coef[1] == pytest.approx(a1, rel=1e-8, abs=1e-12)
    assert coef[2] == pytest.approx(b1, rel=1e-8, abs=1e-12)
    assert abs(coef[0]) < 1e-12
    assert work == pytest.approx(W, rel=1e-8, abs=1e-12)
    # the energy lost per cycle is -pi A b1 (the work of the force along the motion)
    assert work == pytest.approx(-math.pi * A * coef[2], rel=1e-8, abs=1e-12)


@pytest.mark.parametrize("mu_n0,mu_gamma,A", [(1.0, 0.3, 20.0), (1.0, 0.6, 15.0), (2.0, -0.4, 40.0)])
def test_energy_per_cycle_with_coupling(mu_n0, mu_gamma, A):
    assert mu_n0 - abs(mu_gamma) * KD * A > 0  # no separation
    _, _, work, _, slipped = joint_force(A, mu_n0=mu_n0, mu_gamma=mu_gamma)
    W = 4 * (KD * A - mu_n0) * (mu_n0 - mu_gamma**2 * KD * A) / (KD * (1 - mu_gamma**2))
    assert slipped and work == pytest.approx(W, rel=1e-9)


def test_aft_jacobian_matches_finite_differences():
    params = jenkins_row(0.1, 0.5, 0.3)  # kd, mu_n0, mu_gamma
    H = 3
    U = np.array([0.4, 12.0, -3.0, 1.5, 0.7, -0.4, 0.2])
    pieces, table = aft.workspace(H)
    coef, jac = np.zeros(7), np.zeros((7, 7))
    aft.contact_force(params, U, H, 0.0, coef, jac, pieces, table)
    for j in range(7):
        e = np.zeros(7)
        e[j] = 1e-6
        cp, cm, dummy = np.zeros(7), np.zeros(7), np.zeros((7, 7))
        aft.contact_force(params, U + e, H, 0.0, cp, dummy, pieces, table)
        aft.contact_force(params, U - e, H, 0.0, cm, dummy, pieces, table)
        assert np.allclose(jac[:, j], (cp - cm) / 2e-6, rtol=1e-5, atol=1e-8)


# a loop that slips just past its stick range (A = (mu_n0 / kd)(1 + eps)), at phases across one
# of the walk's sample intervals (2 pi / 64 at one harmonic): a slip shorter than a sample
BRIEF_PHASES = np.linspace(0.0, 2.0 * math.pi / 64, 5)


@pytest.mark.parametrize("eps", [1e-3, 1e-4])
@pytest.mark.parametrize("phase", BRIEF_PHASES)
def test_a_slip_shorter_than_a_sample_is_walked(eps, phase):
    """The slip near each turning point lasts about 4 sqrt(eps) rad, inside one sample
    interval; the walk found it only where a sample fell inside it, so the force (and the
    harmonic balance residual) jumped where it first did (issue 26: the Newton stall at
    stick-slip onset). Against the sampled joint law (error about 1e-10 here)."""
    kd, mu_n0, mu_gamma, H = 0.1, 0.5, 0.01, 1
    A = mu_n0 / kd * (1.0 + eps)
    U = np.array([0.0, A * math.cos(phase), A * math.sin(phase)])
    coef, jac = np.zeros(3), np.zeros((3, 3))
    pieces, table = aft.workspace(H)
    _, stick, slipped, _ = aft.contact_force(
        jenkins_row(kd, mu_n0, mu_gamma), U, H, 0.0, coef, jac, pieces, table
    )
    ref = sampled_contact_force(U, H, kd, mu_n0, mu_gamma)
    assert slipped and stick < 1.0
    assert np.max(np.abs(coef - ref)) < 1e-9 * mu_n0


def test_hbm_peak_of_the_tunable_design_matches_time_integration():
    """The paper's headline tunable case (issue 26): both peaks by one-term HBM converge and
    sit on time integration's (measured 2e-9 in amplitude, 1e-8 in omega apart)."""
    model = tfd.Tunable(
        m=1.0,
        c=0.1,
        k=0.9,
        f0=1.0,
        kd=0.09,
        kd1=0.01,
        md=tfd.tuned_md(math.sqrt(0.9), 0.1),
        mu_n0=2.0,
        mu_gamma=0.01,
    )
    by_hbm = tfd.peak(model, (0.6, 1.4), method="hbm", harmonics=1)
    by_ti = tfd.peak(model, (0.6, 1.4), method="ti")
    assert [p.status for p in by_hbm.peaks] == ["ok", "ok"] == [p.status for p in by_ti.peaks]
    for a, b in zip(by_hbm.peaks, by_ti.peaks):
        assert a.amp == pytest.approx(b.amp, rel=1e-7)
        assert a.omega == pytest.approx(b.omega, rel=1e-6)


FIG45 = [
    (mu_n0, g, w) for g in (0.1, 0.6) for mu_n0 in (-0.2, 0.1, 0.5, 1.0, 2.0, 5.0) for w in (0.92, 0.97, 1.04)
]


@pytest.mark.parametrize("mu_n0,mu_gamma,omega", FIG45)
def test_one_term_matches_an_independent_root_solve(mu_n0, mu_gamma, omega):
    model = one_dof(mu_n0=mu_n0, mu_gamma=mu_gamma)
    r = tfd.hbm(model, omega, harmonics=1)
    assert r.status == "ok", r.message
    A, B = one_term(1.0, 0.01, 0.9, 1.0, 0.1, mu_n0, mu_gamma, omega, r.amp_h1)
    assert r.amp_h1 == pytest.approx(A, rel=1e-6)
    assert abs(r.offset - B) <= 1e-6 * A
    assert r.e_input == pytest.approx(r.e_viscous + r.e_friction, rel=1e-8)


def harmonics_errors(model, omega, harmonics):
    ti = tfd.steady_state(model, omega)
    return [abs(tfd.hbm(model, omega, harmonics=H).amp - ti.amp) / ti.amp for H in harmonics]


@pytest.mark.parametrize(
    "model,omega",
    [
        (one_dof(mu_n0=1.0, mu_gamma=0.1), 0.98),
        (one_dof(mu_n0=0.5, mu_gamma=0.6), 0.97),
        (tunable(mu_n0=1.0), 0.9),
    ],
)
def test_more_harmonics_converge_to_time_integration(model, omega):
    errs = harmonics_errors(model, omega, [1, 3, 7, 15])
    assert errs[-1] < 1e-4 and errs[-1] < errs[0] / 10, errs


def test_one_term_error_grows_with_coupling():
    """The paper's remark on Figs. 6 and 7: HBM and time integration part as mu_gamma grows."""

    def worst(mu_gamma):
        model = one_dof(mu_n0=1.0, mu_gamma=mu_gamma)
        return max(harmonics_errors(model, w, [1])[0] for w in (0.94, 0.97, 1.0, 1.03))

    weak, strong = worst(0.01), worst(0.6)
    assert strong > 3 * weak, (weak, strong)


def test_linear_limit():
    r = tfd.hbm(one_dof(mu_n0=-1.0, mu_gamma=0.0), 0.97, harmonics=3)
    X = 1.0 / (0.9 - 0.97**2 + 0.01j * 0.97)
    assert r.amp == pytest.approx(abs(X), rel=1e-10) and r.e_friction == 0.0


def test_always_stuck_is_flagged():
    r = tfd.hbm(one_dof(mu_n0=50.0), 0.97, harmonics=3)
    assert r.status == "ok" and r.always_stuck and "history" in r.message


FOLD = dict(kd=0.05, mu_n0=0.3, mu_gamma=0.6, c=0.01)


def test_continuation_passes_a_fold_and_finds_coexisting_solutions():
    """The tunable model with light damping and strong coupling folds below omega_d: the
    curve is traced through both turning points, and the coexisting solutions at one omega are
    the ones time integration reaches by sweeping up and down."""
    model = tunable(**FOLD)
    branch = tfd.hbm_branch(model, 0.7, 0.9, harmonics=7)
    assert branch.points[-1].omega >= 0.9
    assert len(branch.turning_points) >= 2
    sols = sorted(r.amp for r in branch.solutions_at(0.8))
    assert len(sols) == 3
    up = [r for r in tfd.sweep(model, np.arange(0.74, 0.8001, 0.005), direction="up")][-1]
    down = [r for r in tfd.sweep(model, np.arange(0.8, 0.8601, 0.005)[::-1], direction="down")][-1]
    assert up.omega == pytest.approx(0.8) and down.omega == pytest.approx(0.8)
    # each sweep of the time integration lands on one of the coexisting solutions (the third
    # is the unstable one between them), and they are not the same one
    match_up = [i for i, a in enumerate(sols) if abs(up.amp - a) <= 1e-3 * a]
    match_down = [i for i, a in enumerate(sols) if abs(down.amp - a) <= 1e-3 * a]
    assert len(match_up) == 1 and len(match_down) == 1 and match_up != match_down
    # natural continuation (hbm_sweep) lands on one of the branch's solutions at each omega
    for r in tfd.hbm_sweep(model, [0.78, 0.79, 0.8], harmonics=7, direction="up"):
        assert r.converged and any(abs(r.amp - b.amp) <= 1e-6 * b.amp for b in branch.solutions_at(r.omega))


def test_hbm_refuses_bad_input():
    with pytest.raises(ValueError, match="harmonics"):
        tfd.hbm(one_dof(), 1.0, harmonics=0)
    with pytest.raises(TypeError, match="unknown hbm setting"):
        tfd.hbm(one_dof(), 1.0, harmonics=1, steps_per_period=64)


def test_time_integration_finds_the_middle_branch_unstable():
    """Seeded with the HBM's middle solution of the fold, the shooting solver converges onto it
    and calls it unstable (a disturbance grows), while the outer two are attracting."""
    import dataclasses

    model = tunable(**FOLD)
    branch = tfd.hbm_branch(model, 0.7, 0.9, harmonics=7)
    sols = sorted(branch.solutions_at(0.8), key=lambda r: r.amp)
    template = tfd.steady_state(model, 0.8)
    found = {}
    for hb in sols:
        H, n = 7, 15
        X, Y = hb.state[:n], hb.state[n : 2 * n]
        x0, y0 = X[0] + X[1::2].sum(), Y[0] + Y[1::2].sum()
        v0 = 0.8 * sum(h * X[2 * h] for h in range(1, H + 1))
        w0 = 0.8 * sum(h * Y[2 * h] for h in range(1, H + 1))
        # the TI state of a Structure is (q, v, s) at phase 0: (x, y, x', y', s)
        init = dataclasses.replace(
            template, state=np.array([x0, y0, v0, w0, x0 - y0]), joint_state="stick", joint_states=("stick",)
        )
        r = tfd.steady_state(model, 0.8, init=init)
        found[round(hb.amp, 2)] = (r.status, r.amp, r.floquet)
    middle = sorted(sols, key=lambda r: r.amp)[-1].amp  # the unstable one is the largest here
    status, amp, floquet = found[round(middle, 2)]
    assert status == "unstable" and floquet > 1.05
    assert amp == pytest.approx(middle, rel=1e-3)
    assert sum(s == "ok" for s, _, _ in found.values()) >= 1


def test_branch_corrector_steps():
    """hbm_branch's named steps: the tangent is a unit vector, the corrector started on a
    converged point of the curve accepts it after one step of rounding size, and one started
    off the curve converges back onto it (the last step within tol, the arc condition held)."""
    from tfd_fast.solvers.continuation import Bordered
    from tfd_fast.solvers.packing import packed

    model = tunable()
    first = tfd.hbm(model, 0.75, harmonics=3)
    structure, sa = packed(model).structure, packed(model).arrays
    N = structure.ndof * 7
    q = first.state[:N].copy()
    Q = float(np.max(np.abs(q)))
    b = Bordered(structure, sa, 3, first.state[N:].copy(), Q, 0.2)
    t = b.tangent(q, 0.75, np.append(np.zeros(N), 1.0))
    assert np.linalg.norm(t) == pytest.approx(1.0) and t[N] != 0.0
    z = np.append(q, 0.75) / b.scale_z
    zc, it, size, ok = b.correct(z, t, 1e-8, 12)
    assert ok and it == 1 and size < 1e-12
    zc, it, size, ok = b.correct(z + 0.01 * t, t, 1e-8, 12)
    assert ok and 1 < it < 12 and size <= 1e-8
    assert abs(t @ (zc - (z + 0.01 * t))) <= 1e-12
    again = tfd.hbm(model, zc[N] * b.W, harmonics=3, init=first)
    assert np.allclose(again.state[:N], zc[:N] * Q, rtol=1e-6, atol=1e-9 * Q)
