"""Nonlinear modes (extended periodic motion concept) against closed forms, independent linear
references, the forced harmonic balance (single-mode synthesis), and their contracts."""

import math

import numpy as np
import pytest
from conftest import one_dof, tunable
from scipy.optimize import brentq, minimize_scalar

import tfd_fast as tfd

M, C, K, KD, MU = 1.0, 0.01, 0.9, 0.1, 1.0
# from fully stuck (A < mu/kd = 10) through the slip onset to deep gross slip
AMPS = np.concatenate([np.logspace(-1, 4, 41), [9.999, 10.001, 10.5]])


def jenkins_mode(A, m=M, c=C, k=K, kd=KD, mu=MU):
    """omega and damping ratio of the one-term mode from the Jenkins describing function
    (DESIGN 2): m omega^2 A = k A + a1; xi m omega A = c omega A - b1 = c omega A + W/(pi A)."""
    if kd * A <= mu:
        a1, W = kd * A, 0.0
    else:
        beta = math.acos(1 - 2 * mu / (kd * A))
        a1 = kd * A / math.pi * (beta - math.sin(2 * beta) / 2)
        W = 4 * mu * (A - mu / kd)
    w = math.sqrt((k + a1 / A) / m)
    xi = c / m + W / (math.pi * m * w * A * A)
    return w, xi / (2 * w), W


def test_one_term_mode_is_the_jenkins_describing_function():
    model = one_dof(mu_n0=MU, mu_gamma=0.0)
    r = tfd.nonlinear_mode(model, AMPS, harmonics=1)
    assert all(s == "ok" for s in r.status)
    ref = np.array([jenkins_mode(A) for A in AMPS])
    np.testing.assert_allclose(r.omega, ref[:, 0], rtol=1e-8)
    np.testing.assert_allclose(r.damping_ratio, ref[:, 1], rtol=1e-8)
    np.testing.assert_allclose(r.e_friction, ref[:, 2], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(r.damping_ratio, r.xi / (2 * r.omega), rtol=1e-15)
    assert r.always_stuck[AMPS < MU / KD].all() and not r.always_stuck[AMPS > MU / KD].any()
    # amplitudes are reported in the order given, whatever order they come in
    shuffled = tfd.nonlinear_mode(model, AMPS[::-1], harmonics=1)
    np.testing.assert_allclose(shuffled.omega[::-1], r.omega, rtol=1e-12)


def _imaginary_axis_mode(Mm, Cm, Km, omega_guess):
    """Independent linear reference: the xi for which M q'' + (C - xi M) q' + K q = 0 has an
    eigenvalue on the imaginary axis near omega_guess, from the companion matrix."""
    n = Mm.shape[0]

    def eig(xi):
        A = np.block(
            [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(Mm, Km), -np.linalg.solve(Mm, Cm - xi * Mm)]]
        )
        lam = np.linalg.eigvals(A)
        lam = lam[lam.imag > 0]
        return lam[np.argmin(abs(lam.imag - omega_guess))]

    xi = brentq(lambda x: eig(x).real, -1.0, 1.0, xtol=1e-15)
    return eig(xi).imag, xi / (2 * eig(xi).imag)


@pytest.mark.parametrize("H", [1, 3])
def test_linear_limits_one_dof(H):
    stuck = tfd.nonlinear_mode(one_dof(mu_n0=1e6, mu_gamma=0.0), [0.1, 10.0, 1e3], harmonics=H)
    w = math.sqrt((K + KD) / M)
    np.testing.assert_allclose(stuck.omega, w, rtol=1e-12)
    np.testing.assert_allclose(stuck.damping_ratio, C / (2 * M * w), rtol=1e-10)
    assert stuck.always_stuck.all() and np.all(stuck.e_friction == 0)
    open_ = tfd.nonlinear_mode(one_dof(mu_n0=-0.5, mu_gamma=0.0), [0.1, 10.0, 1e3], harmonics=H)
    w = math.sqrt(K / M)
    np.testing.assert_allclose(open_.omega, w, rtol=1e-12)
    np.testing.assert_allclose(open_.damping_ratio, C / (2 * M * w), rtol=1e-10)
    assert np.all(open_.e_friction == 0)


@pytest.mark.parametrize("H", [1, 3])
def test_linear_limits_tunable(H):
    """Stuck: both modes of K + the joint spring, with the (non-proportional) viscous damping;
    open: the blade mode of K alone (the tuner's own mode does not move the blade)."""
    model = tunable(mu_n0=1e6, mu_gamma=0.0, kd=0.09, kd1=0.01)
    s = model.to_structure()
    w_stuck = np.sqrt(np.linalg.eigvals(np.linalg.solve(s.M, s.K + 0.09 * np.array([[1, -1], [-1, 1]]))).real)
    for mode in (1, 2):
        r = tfd.nonlinear_mode(model, [0.01, 1.0], harmonics=H, mode=mode)
        ref_w, ref_zeta = _imaginary_axis_mode(
            s.M, s.C, s.K + 0.09 * np.array([[1, -1], [-1, 1]]), np.sort(w_stuck)[mode - 1]
        )
        np.testing.assert_allclose(r.omega, ref_w, rtol=1e-10)
        np.testing.assert_allclose(r.damping_ratio, ref_zeta, rtol=1e-8)
    r = tfd.nonlinear_mode(tunable(mu_n0=-1.0, mu_gamma=0.0), [0.01, 100.0], harmonics=H, mode=2)
    w = math.sqrt(0.9)
    np.testing.assert_allclose(r.omega, w, rtol=1e-12)
    np.testing.assert_allclose(r.damping_ratio, 0.1 / (2 * w), rtol=1e-10)


def test_convergence_with_harmonics():
    """omega and the damping ratio settle as harmonics are added (weak and strong coupling)."""
    for mu_gamma in (0.1, 0.6):
        model = one_dof(mu_n0=0.5, mu_gamma=mu_gamma)
        amps = [8.0, 30.0]
        ref = tfd.nonlinear_mode(model, amps, harmonics=15)
        errs = []
        for H in (1, 3, 7):
            r = tfd.nonlinear_mode(model, amps, harmonics=H)
            errs.append(
                max(
                    np.max(abs(r.omega / ref.omega - 1)), np.max(abs(r.damping_ratio / ref.damping_ratio - 1))
                )
            )
        assert errs[0] > errs[1] > errs[2]
        assert errs[2] < 2e-4 and errs[0] > 10 * errs[2]


def _hbm_peak(model):
    """The forced one-term HBM peak, located by a bounded maximisation over omega."""
    grid = tfd.hbm_sweep(model, np.arange(0.9, 1.06, 0.004), harmonics=1)
    i = int(np.argmax([h.amp_h1 for h in grid]))
    res = minimize_scalar(
        lambda w: -tfd.hbm(model, w, harmonics=1, init=grid[i], tol=1e-13).amp_h1,
        bracket=(grid[i - 1].omega, grid[i].omega, grid[i + 1].omega),
        tol=1e-12,
    )
    return -res.fun, res.x


@pytest.mark.parametrize("mu_n0, mu_gamma", [(1.0, 0.0), (1.0, 0.1), (0.5, 0.6)])
def test_synthesised_peak_is_the_forced_hbm_peak_at_one_harmonic(mu_n0, mu_gamma):
    model = one_dof(mu_n0=mu_n0, mu_gamma=mu_gamma)
    nm = tfd.nonlinear_mode(model, np.logspace(-1, 3, 41), harmonics=1)
    pk = tfd.mode_peak(nm)
    amp, omega = _hbm_peak(model)
    assert pk.status == "ok"
    assert pk.amp == pytest.approx(amp, rel=1e-9)
    assert pk.omega == pytest.approx(omega, abs=1e-6)
    rough = tfd.mode_peak(nm, refine=False)
    assert rough.amp == pytest.approx(amp, rel=3e-2)
    # doubling the force: the peak follows without a new curve
    pk2 = tfd.mode_peak(nm, [2.0])
    assert pk2.amp == pytest.approx(_hbm_peak(one_dof(mu_n0=mu_n0, mu_gamma=mu_gamma, f0=2.0))[0], rel=1e-9)
    assert tfd.mode_peak(nm, [1e-9]).status == "out_of_range"


def test_weights_and_split_contacts_chain_through_W():
    """A contact with weight w = 2 e_0 is the joint (4 kd, 2 mu_n0) on the blade; two half
    contacts are one whole: checks the chaining of the AFT through W (and its Jacobian)."""
    amps = [1.0, 30.0, 300.0]
    ref = tfd.nonlinear_mode(one_dof(kd=0.4, mu_n0=2.0, mu_gamma=0.1), amps, harmonics=3)
    weighted = tfd.Structure([[M]], [[K]], C=[[C]], force=0, contacts=[tfd.Contact(KD, MU, 0.1, w=[2.0])])
    r = tfd.nonlinear_mode(weighted, amps, harmonics=3)
    np.testing.assert_allclose(r.omega, ref.omega, rtol=1e-10)
    np.testing.assert_allclose(r.damping_ratio, ref.damping_ratio, rtol=1e-9)
    halves = tfd.Structure(
        [[M]],
        [[K]],
        C=[[C]],
        force=0,
        contacts=[tfd.Contact(0.2, 1.0, 0.1, dof=0), tfd.Contact(0.2, 1.0, 0.1, dof=0)],
    )
    r = tfd.nonlinear_mode(halves, amps, harmonics=3)
    np.testing.assert_allclose(r.omega, ref.omega, rtol=1e-10)
    np.testing.assert_allclose(r.e_frictions.sum(axis=1), ref.e_friction, rtol=1e-9)
    np.testing.assert_allclose(r.e_frictions[:, 0], r.e_frictions[:, 1], rtol=1e-12)


def test_energy_balance_and_shapes():
    r = tfd.nonlinear_mode(tunable(mu_n0=1.0), np.logspace(-1, 2, 13), harmonics=5, mode=2)
    assert all(s == "ok" for s in r.status)
    np.testing.assert_allclose(r.e_input, r.e_viscous + r.e_friction, rtol=1e-8)
    assert np.all(r.e_friction >= 0)
    np.testing.assert_allclose(r.shapes[:, 1, 0], r.amps, rtol=1e-14)  # phase and amplitude
    assert r.shapes.shape == (13, 6, 2)
    df = r.to_frame()
    assert {"amp", "omega", "damping_ratio", "e_friction_joint", "amp_tuner", "status"} <= set(df)


def test_fold_in_the_response_amplitude_is_reported_not_jumped():
    """The tuner mode of the Fig. 11 system moves the blade at most about 4.3: beyond that the
    blade-amplitude continuation must stop (not jump to the other mode); prescribing the tuner
    amplitude follows the mode all the way to the free tuner."""
    model = tunable(kd=0.09, kd1=0.01, mu_n0=1.0)
    amps = np.logspace(-1, 1.5, 30)
    r = tfd.nonlinear_mode(model, amps, harmonics=1, mode=1)
    ok = np.array([s == "ok" for s in r.status])
    first_bad = int(np.argmin(ok))
    assert 0 < first_bad < len(amps) and not ok[first_bad:].any()
    assert np.all(r.omega[ok] < 0.83) and np.isnan(r.omega[~ok]).all()
    assert "stopped at amplitude" in r.message[-1]
    t = tfd.nonlinear_mode(model, np.logspace(-1, 3, 30), harmonics=1, mode=1, response="tuner")
    assert all(s == "ok" for s in t.status)
    assert t.omega[-1] == pytest.approx(math.sqrt(0.01 / 0.111), rel=2e-2)  # tuner slips freely


def test_mode_selection():
    model = tunable(kd=0.09, kd1=0.01, mu_n0=1.0)
    w = tfd.linear_modes(model)[0]
    r = tfd.nonlinear_mode(model, [0.01], mode={"near": 1.2})
    assert r.mode == 2 and r.omega_linear == pytest.approx(w[1])
    assert tfd.nonlinear_mode(model, [0.01], mode=1).omega[0] == pytest.approx(w[0], rel=1e-2)


@pytest.mark.parametrize("amps", [[0.0], [1.0, -2.0], [math.nan], [], [math.inf]])
def test_bad_amplitudes(amps):
    with pytest.raises(ValueError, match="amplitude"):
        tfd.nonlinear_mode(one_dof(), amps)


def test_bad_modes_and_settings():
    with pytest.raises(ValueError, match="out of range.*2 modes"):
        tfd.nonlinear_mode(tunable(), [1.0], mode=3)
    with pytest.raises(ValueError, match="out of range"):
        tfd.nonlinear_mode(one_dof(), [1.0], mode=0)
    with pytest.raises(TypeError, match="near"):
        tfd.nonlinear_mode(one_dof(), [1.0], mode=1.0)
    with pytest.raises(ValueError, match="near"):
        tfd.nonlinear_mode(one_dof(), [1.0], mode={"near": -1.0})
    with pytest.raises(ValueError, match="does not move the response DOF"):
        tfd.nonlinear_mode(tunable(mu_n0=-1.0, mu_gamma=0.0), [1.0], mode=1)
    with pytest.raises(ValueError, match="harmonics"):
        tfd.nonlinear_mode(one_dof(), [1.0], harmonics=0)
    with pytest.raises(TypeError, match="unknown nonlinear_mode setting"):
        tfd.nonlinear_mode(one_dof(), [1.0], tolerance=1e-8)
    with pytest.raises(TypeError, match="Structure, OneDof or Tunable"):
        tfd.nonlinear_mode("blade", [1.0])


MODE_STUDY = """study: m
model: tunable
method: mode
params: {m: 1, c: 0.1, k: 0.9, f0: 1, kd: 0.09, kd1: 0.01, md: 0.111, mu_n0: [-0.2, 1.0],
         mu_gamma: 0.01, mode: [1, 2], amp: {start: 0.1, stop: 100, num: 7, log: true}}
solver: {harmonics: 3}
plot: {x: amp, panels: [omega, damping_ratio], curves: mu_n0, split: mode, logx: true}
"""


def test_mode_study_to_parquet(tmp_path):
    import pandas as pd

    from tfd_fast.run.runner import run
    from tfd_fast.studies.study import parse

    study = parse(__import__("yaml").safe_load(MODE_STUDY), text=MODE_STUDY)
    assert study.omega == pytest.approx(np.logspace(-1, 2, 7), rel=1e-12)
    summary = run(study, tmp_path, jobs=1)
    df = pd.read_parquet(summary.table)
    assert len(df) == 2 * 2 * 7
    assert {"amp", "omega", "damping_ratio", "e_friction", "status", "mode", "peak_amp"} <= set(df)
    # the open tuner's own mode does not move the blade: rows that say so, not numbers
    none = df[(df.mu_n0 == -0.2) & (df["mode"] == 1)]
    assert (none.status == "no_mode").all() and none.omega.isna().all()
    line = df[(df.mu_n0 == 1.0) & (df["mode"] == 2)].sort_values("amp")
    direct = tfd.nonlinear_mode(
        tunable(kd=0.09, kd1=0.01, mu_n0=1.0), line.amp.to_numpy(), harmonics=3, mode=2
    )
    np.testing.assert_allclose(line.omega, direct.omega, rtol=1e-12)
    np.testing.assert_allclose(line.damping_ratio, direct.damping_ratio, rtol=1e-12)
    assert (line.status == "ok").all()
    # the coefficients: (blade, tuner) x (mean, cos 1, sin 1, ...); the blade's cos 1 is the
    # prescribed amplitude, its sin 1 the phase condition's 0; null where there is no mode
    coef = np.stack(line.coefficients.to_numpy()).reshape(len(line), 2, 7)
    np.testing.assert_allclose(coef, direct.coefficients, rtol=1e-12, atol=0)
    np.testing.assert_allclose(coef[:, 0, 1], line.amp, rtol=1e-14)
    assert np.all(coef[:, 0, 2] == 0.0) and none.coefficients.isna().all()
    import matplotlib.pyplot as plt
    from conftest import assert_drawn_from

    from tfd_fast.report.plots import figure, plot_table

    assert plot_table(summary.table, tmp_path / "f.png")[0].is_file()
    fig = figure(summary.table)
    assert_drawn_from(fig, df.select_dtypes("number").to_numpy())
    plt.close(fig)


@pytest.mark.parametrize(
    "change, key, reason",
    [
        (("mode: [1, 2]", "mode: [1, 3]"), "params.mode", "1..2"),
        (("method: mode", "method: [mode, hbm]"), "method", "cannot share"),
        (("amp: {", "omega: {"), "params.omega", "unknown parameter"),
        (("num: 7, log: true", "num: 7, log: yes, step: 1"), "params.amp", "log range"),
        (("start: 0.1", "start: -0.1"), "params.amp", "0 < start"),
    ],
)
def test_bad_mode_study(change, key, reason):
    from tfd_fast.studies.study import StudyError, parse

    text = MODE_STUDY.replace(*change)
    with pytest.raises(StudyError, match=reason) as e:
        parse(__import__("yaml").safe_load(text), text=text)
    assert e.value.key == key


def test_mode_kernels_run_without_jit():
    import json
    import os
    import subprocess
    import sys

    script = (
        "import json, tfd_fast as tfd\n"
        "m = tfd.Tunable(m=1, c=0.1, k=0.9, f0=1, kd=0.09, kd1=0.01, md=0.111, mu_n0=1.0,"
        " mu_gamma=0.01)\n"
        "r = tfd.nonlinear_mode(m, [0.5, 8.0, 20.0], harmonics=2, mode=2)\n"
        "print(json.dumps([list(r.status), r.omega.tolist(), r.damping_ratio.tolist()]))\n"
    )
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    out = subprocess.run(
        [sys.executable, "-c", script],
        env={**os.environ, "NUMBA_DISABLE_JIT": "1"},
        cwd=root,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr
    status, omega, zeta = json.loads(out.stdout.strip().splitlines()[-1])
    r = tfd.nonlinear_mode(tunable(kd=0.09, kd1=0.01, mu_n0=1.0), [0.5, 8.0, 20.0], harmonics=2, mode=2)
    assert status == list(r.status) == ["ok"] * 3
    np.testing.assert_allclose(omega, r.omega, rtol=1e-10)
    np.testing.assert_allclose(zeta, r.damping_ratio, rtol=1e-8)


def test_curves_are_self_similar_in_the_load():
    """For mu_n0 > 0 the joint law scales with mu_n0 (L = mu_n0 (1 + mu_gamma kd u / mu_n0)):
    the mode at amplitude 2 A under 2 mu_n0 is the mode at A under mu_n0, separation included."""
    amps = np.geomspace(0.5, 2000.0, 15)
    a = tfd.nonlinear_mode(one_dof(mu_n0=1.0, mu_gamma=0.1), amps, harmonics=5)
    b = tfd.nonlinear_mode(one_dof(mu_n0=2.0, mu_gamma=0.1), 2 * amps, harmonics=5)
    assert all(s == "ok" for s in a.status + b.status)
    np.testing.assert_allclose(b.omega, a.omega, rtol=1e-10)
    np.testing.assert_allclose(b.damping_ratio, a.damping_ratio, rtol=1e-8)
    np.testing.assert_allclose(b.e_friction, 4 * a.e_friction, rtol=1e-8)
    assert np.any(a.stick_fractions[:, 0] < 0.2)  # deep slip reached


def _chain(mu_n0):
    """A 3-DOF lumped cantilever, non-proportional damping, a tip damper to ground and a
    contact between DOFs 1 and 2."""
    Mm = np.diag([1.0, 0.8, 0.5])
    Km = np.array([[3.0, -1.5, 0.0], [-1.5, 2.5, -1.0], [0.0, -1.0, 1.0]])
    Cm = np.diag([0.02, 0.0, 0.01])
    contacts = [
        tfd.Contact(0.3, mu_n0, 0.1, dof=2, name="tip"),
        tfd.Contact(0.2, 2 * mu_n0, 0.0, dofs=(1, 2), name="mid"),
    ]
    return tfd.Structure(
        Mm, Km, C=Cm, force=0, contacts=contacts, dof_names=("root", "mid", "tip"), response="tip"
    )


@pytest.mark.parametrize("mode", [1, 2, 3])
def test_structure_modes(mode):
    stuck = _chain(1e6)
    Kst = stuck.K + 0.3 * np.diag([0, 0, 1.0]) + 0.2 * np.outer([0, 1, -1], [0, 1, -1])
    w_lin = np.sqrt(np.linalg.eigvals(np.linalg.solve(stuck.M, Kst)).real)
    ref = _imaginary_axis_mode(stuck.M, stuck.C, Kst, np.sort(w_lin)[mode - 1])
    r = tfd.nonlinear_mode(stuck, [0.01, 1.0], harmonics=3, mode=mode)
    np.testing.assert_allclose(r.omega, ref[0], rtol=1e-10)
    np.testing.assert_allclose(r.damping_ratio, ref[1], rtol=1e-8)
    s = _chain(0.05)
    r = tfd.nonlinear_mode(s, np.geomspace(0.01, 10.0, 16), harmonics=3, mode=mode)
    ok = r.converged
    assert ok[:8].all()
    np.testing.assert_allclose(r.e_input[ok], r.e_viscous[ok] + r.e_friction[ok], rtol=1e-8)
    assert np.all(r.e_frictions[ok] >= 0) and r.e_frictions.shape == (16, 2)
    assert (r.omega[ok][-1] < r.omega[0]) and r.damping_ratio[ok].max() > 2 * r.damping_ratio[0]


RESPONSE_STUDY = """study: r
model: tunable
method: mode
params: {m: 1, c: 0.1, k: 0.9, f0: 1, kd: 0.09, kd1: 0.01, md: 0.111, mu_n0: 1.0, mu_gamma: 0.01,
         amp: {start: 0.1, stop: 100, num: 7, log: true}}
cases:
  - {name: tuner mode, mode: 1, response: tuner}
  - {name: blade mode, mode: 2, response: blade}
solver: {harmonics: 3}
"""


def test_a_mode_study_continues_each_mode_in_its_own_response(tmp_path):
    """Mode 1 of the Fig. 11 system is the tuner's: by the blade's amplitude its curve turns
    back as the tuner slips (fig11_modes' rows beyond did not converge, issue 26); by the tuner's
    amplitude (response: tuner) it is continued through slip. The table says which DOF amp
    prescribes and carries both DOFs' amplitudes."""
    import pandas as pd

    from tfd_fast.run.runner import run
    from tfd_fast.studies.study import parse

    study = parse(__import__("yaml").safe_load(RESPONSE_STUDY), text=RESPONSE_STUDY)
    df = pd.read_parquet(run(study, tmp_path, jobs=1).table)
    assert (df.status == "ok").all()
    tuner = df[df.case == "tuner mode"].sort_values("amp")
    assert set(tuner.response) == {"tuner"} and set(df[df.case == "blade mode"].response) == {"blade"}
    direct = tfd.nonlinear_mode(
        tunable(kd=0.09, kd1=0.01, mu_n0=1.0), tuner.amp.to_numpy(), harmonics=3, response="tuner"
    )
    np.testing.assert_allclose(tuner.omega, direct.omega, rtol=1e-12)
    coef = np.stack(tuner.coefficients.to_numpy()).reshape(len(tuner), 2, 7)
    np.testing.assert_allclose(coef[:, 1, 1], tuner.amp, rtol=1e-14)  # the tuner's cos 1
    np.testing.assert_allclose(tuner.amp_blade, direct.amps_dof[:, 0], rtol=1e-12)
    np.testing.assert_allclose(tuner.amp_tuner, direct.amps_dof[:, 1], rtol=1e-12)
    # the blade's amplitude rises and falls again along the tuner's curve: the turn
    blade = tuner.amp_blade.to_numpy()
    assert 0 < np.argmax(blade) < len(blade) - 1


@pytest.mark.parametrize(
    "value,match", [("tip", "unknown DOF 'tip': tunable has blade, tuner"), (3, "expected a DOF name")]
)
def test_a_mode_study_refuses_an_unknown_response(value, match):
    from tfd_fast.errors import StudyError
    from tfd_fast.studies.study import parse

    text = RESPONSE_STUDY.replace("response: tuner", f"response: {value}")
    with pytest.raises(StudyError, match=match):
        parse(__import__("yaml").safe_load(text), text=text)


@pytest.mark.parametrize("mu_n0", [1.0, 2.0, 5.0])
def test_the_tuner_mode_past_slip_onset_synthesises_the_forced_tuner_peak(mu_n0):
    """fig11_modes' mode 1, continued in the tuner's amplitude through slip (issue 26): the
    forced peak synthesised from it (single-nonlinear-mode method, the tuner's first harmonic)
    against the forced HBM peak of the tuner, 5 harmonics. The synthesis neglects the other
    mode: measured 2.6, 1.5, 0.8 % low in amplitude and 1.9, 1.1, 0.2 % in omega."""
    import dataclasses

    from tfd_fast.design.synthesis import mode_peak

    model = tunable(kd=0.09, kd1=0.01, md=0.111, mu_n0=mu_n0)
    nm = tfd.nonlinear_mode(model, np.logspace(-1, 2, 61), harmonics=5, mode=1, response="tuner")
    assert all(s == "ok" for s in nm.status)
    synth = mode_peak(nm)
    forced = tfd.peak(
        dataclasses.replace(model.to_structure(), response="tuner"), (0.6, 0.95), method="hbm", harmonics=5
    )
    (p,) = forced.peaks
    assert synth.status == p.status == "ok"
    assert synth.amp == pytest.approx(p.amp, rel=5e-2) and synth.amp < p.amp
    assert synth.omega == pytest.approx(p.omega, rel=3e-2)


def test_a_mode_is_followed_past_a_turn_of_its_amplitude():
    """The Fig. 11 tuner mode at mu_n0 = 0.1 by the tuner's amplitude (fig11_modes): where 3
    omega meets the blade's frequency (a 3:1 internal resonance) the curve turns back in the
    amplitude at about 32 and comes out of the tongue again; arc-length continuation follows it
    (issue 26: the rows beyond 31.6 were not_converged). The point beyond is the solution Newton
    finds there from an independent start (the converged orbit at 31.6 scaled up)."""
    from dataclasses import replace

    from tfd_fast.solvers import modes as M

    model = tunable(kd=0.09, kd1=0.01, md=0.111, mu_n0=0.1)
    amps = np.logspace(-1, 2, 61)
    nm = tfd.nonlinear_mode(model, amps, harmonics=5, mode=1, response="tuner")
    assert all(s == "ok" for s in nm.status)
    past = [i for i, m in enumerate(nm.message) if "reached past a turn of the curve at amplitude" in m]
    assert past == [51]
    turned = float(nm.message[51].split("a turn of the curve at amplitude ")[1].split(" ")[0])
    assert amps[50] < turned < amps[51]
    # Newton at 100 from the orbit at 31.6 scaled to 100 (no continuation)
    s = replace(M.structure_of(model), response="tuner")
    prob = M._Problem(s, 5, 1e-10, 40)
    z, s0 = nm.states[50]
    z = prob.scaled(100.0, prob.normalised(amps[50], z))
    ok, _, _, _ = prob.solve(100.0, z, s0.copy())
    assert ok and z[prob.ia] == pytest.approx(nm.omega[-1], rel=1e-9)


def test_a_curve_that_turns_back_for_good_says_where():
    """By the blade's amplitude the tuner mode turns back at about 4.41 (mu_n0 = 1) and never
    comes back: the amplitudes beyond say where it turned."""
    nm = tfd.nonlinear_mode(tunable(kd=0.09, kd1=0.01, md=0.111, mu_n0=1.0), [0.5, 5.0], harmonics=3, mode=1)
    assert nm.status == ("ok", "not_converged")
    assert "the curve turns back at amplitude 4.41" in nm.message[1]
