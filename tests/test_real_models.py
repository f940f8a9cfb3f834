"""A user's own model, from file to answer: never silently wrong (issue 24). Each case here
was accepted on 4a2408e and answered `ok` with a wrong number (or a traceback)."""

import math

import numpy as np
import pytest
import scipy.io
import scipy.sparse
from conftest import one_dof

import tfd_fast as tfd
from tfd_fast.errors import ParameterError, StudyError
from tfd_fast.studies import study as st

N = 4


def _beam():
    """A 4-DOF chain as another tool writes it: D for damping, Fex1 a column, W a uint8 column,
    T_tip a row selecting the tip."""
    K = 2 * np.eye(N) - np.eye(N, k=1) - np.eye(N, k=-1)
    W = np.zeros((N, 1), dtype=np.uint8)
    W[1] = 1
    T = np.zeros((1, N))
    T[0, -1] = 1.0
    F = np.zeros((N, 1))
    F[-1] = 0.2
    return dict(M=np.eye(N), K=K, D=0.01 * K, Fex1=F, W=W, T_tip=T)


def test_nlvib_names_column_vectors_and_selection_vectors(tmp_path):
    data = _beam()
    scipy.io.savemat(tmp_path / "beam.mat", data)
    s = tfd.Structure.from_file(
        tmp_path / "beam.mat", [tfd.Contact(5.0, 0.1, w=data["W"])], response=data["T_tip"]
    )
    assert s.source.taken == {"M": "M", "K": "K", "C": "D", "force": "Fex1"}
    assert str(s.source).endswith("M <- 'M', K <- 'K', C <- 'D', force <- 'Fex1'")
    np.testing.assert_array_equal(s.C, data["D"])
    np.testing.assert_array_equal(s.force.real, data["Fex1"].ravel())
    assert s.response == N - 1 and list(s.contacts[0].w) == [0.0, 1.0, 0.0, 0.0]
    r = tfd.hbm(s, 0.5)
    assert r.status == "ok" and r.amp > 0 and r.e_input > 0


def test_a_file_without_a_load_is_refused_naming_its_keys(tmp_path):
    data = _beam()
    np.savez(tmp_path / "m.npz", M=data["M"], K=data["K"])
    with pytest.raises(ParameterError, match=r"no load found .* the file has M, K"):
        tfd.Structure.from_file(tmp_path / "m.npz")
    scipy.io.savemat(tmp_path / "beam.mat", data)
    # names= for M and K only: the load is still looked for (and found as Fex1), never zero
    s = tfd.Structure.from_file(tmp_path / "beam.mat", names={"M": "M", "K": "K"})
    assert np.any(s.force)
    with pytest.raises(ParameterError, match=r"no array named 'Kx' \(the file has M, K, D, Fex1, W, T_tip\)"):
        tfd.Structure.from_file(tmp_path / "beam.mat", names={"K": "Kx"})
    unforced = tfd.Structure.from_file(tmp_path / "m.npz", force=0)  # zero on purpose
    assert not np.any(unforced.force)


def test_a_structure_without_a_force_or_with_c_in_ks_place_is_refused():
    M, K, C = np.eye(2), np.diag([1.0, 2.0]), 0.01 * np.eye(2)
    with pytest.raises(ParameterError, match="needs its load"):
        tfd.Structure(M, K)
    with pytest.raises(TypeError, match="positional"):
        tfd.Structure(M, C, K)  # another tool's (M, D, K) order
    s = tfd.Structure(M, K, C=C, force=[1.0, 0.0], contacts=[tfd.Contact(0.1, 1.0, dof=0, name="tip")])
    with pytest.raises(ParameterError, match="no contact named 'root'; the contacts are tip"):
        s.with_contact("root", kd=1.0)
    with pytest.raises(ParameterError, match="not a DOF name; the DOFs are q0, q1"):
        tfd.Structure(M, K, C=C, force=[1.0, 0.0], response="tip")
    with pytest.raises(ParameterError, match="finite and not all zero"):
        tfd.Structure(M, K, C=C, force=[1.0, 0.0], response=[0.0, 0.0])
    with pytest.raises(ParameterError, match="must have 2 weights"):
        tfd.Structure(M, K, C=C, force=[1.0, 0.0], response=[0.5, 0.5, 0.0])


def test_sparse_matrix_market_files(tmp_path):
    data = _beam()
    for key in ("M", "K"):
        scipy.io.mmwrite(tmp_path / f"{key}.mtx", scipy.sparse.csr_matrix(data[key]))
    scipy.io.mmwrite(tmp_path / "force.mtx", data["Fex1"])
    s = tfd.Structure.from_file(tmp_path, [tfd.Contact(5.0, 0.1, dof=1)])
    np.testing.assert_array_equal(s.K, data["K"])
    assert s.source.taken["force"] == "force" and "C" not in s.source.taken


def test_an_undamped_linear_resonance_is_not_ok():
    """c = 0, the contact open: at sqrt(k/m) the response is unbounded; harmonic balance's
    minimum-norm Newton step balanced at amplitude 10 and said ok."""
    model = one_dof(c=0.0, mu_n0=-1.0, mu_gamma=0.0)
    at = tfd.hbm(model, math.sqrt(0.9))
    assert at.status == "not_converged" and "undamped linear resonance" in at.message
    off = tfd.hbm(model, 0.5)  # undamped but off resonance: bounded, f0 / |k - omega^2 m|
    assert off.status == "ok" and off.amp == pytest.approx(1.0 / 0.65, rel=1e-12)


def _structure_study(tmp_path, contacts_key, force=True):
    data = _beam()
    arrays = dict(M=data["M"], K=data["K"], C=data["D"])
    if force:
        arrays["force"] = data["Fex1"].ravel()
    np.savez(tmp_path / "m.npz", **arrays)
    text = (
        "study: s\nmodel: structure\nmethod: ti\nstructure: {file: m.npz}\n"
        "contacts:\n  - {name: tip, dof: 1, kd: 5.0, mu_n0: 0.1}\n"
        f"params:\n  {contacts_key}: [0.1, 0.2]\n  omega: {{start: 0.5, stop: 0.6, num: 2}}\n"
    )
    (tmp_path / "s.yaml").write_text(text)
    return tmp_path / "s.yaml"


def test_studies_refuse_an_unknown_contact_and_a_missing_load(tmp_path):
    with pytest.raises(StudyError, match=r"params.tipx.mu_n0: no contact named 'tipx'; the contacts are tip"):
        st.load(_structure_study(tmp_path, "tipx.mu_n0"))
    with pytest.raises(StudyError, match="m.npz: a Structure needs its load"):
        st.load(_structure_study(tmp_path, "tip.mu_n0", force=False))
    assert st.load(_structure_study(tmp_path, "tip.mu_n0")).name == "s"
    inline = tmp_path / "inline.yaml"
    inline.write_text(
        "study: s\nmodel: structure\nmethod: ti\nstructure: {M: [[1.0]], K: [[1.0]], C: [[0.01]]}\n"
        "contacts:\n  - {name: tip, dof: 0, kd: 5.0, mu_n0: 0.1}\nparams:\n  omega: 0.9\n"
    )
    with pytest.raises(StudyError, match="needs its load"):
        st.load(inline)


def test_tfd_run_on_a_design_study_points_to_tfd_optimize():
    from pathlib import Path

    with pytest.raises(StudyError, match="a design study: run it with `tfd optimize"):
        st.load(Path(__file__).resolve().parents[1] / "studies" / "design_load.yaml")


UNITS = [(1e-6, 1e-3, 0.2), (1e3, 10.0, 50.0), (1.0, 1e3, 1.0)]  # length, time and mass factors


def _in_units(model, lam, tau, mu):
    """The paper's model written in other units: x' = lam x, t' = tau t, m' = mu m."""
    force, stiffness = mu * lam / tau**2, mu / tau**2
    p = dict(
        m=mu * model.m,
        c=mu / tau * model.c,
        k=stiffness * model.k,
        f0=force * model.f0,
        kd=stiffness * model.kd,
        mu_n0=force * model.mu_n0,
        mu_gamma=model.mu_gamma,
    )
    if isinstance(model, tfd.Tunable):
        return tfd.Tunable(md=mu * model.md, kd1=stiffness * model.kd1, **p)
    return tfd.OneDof(**p)


@pytest.mark.parametrize("units", UNITS)
def test_the_same_answer_in_other_units(units):
    """Fig. 4 (one-DOF) and Fig. 11 (tunable) in other units: time integration, harmonic balance
    and nonlinear modes agree with the dimensionless answers after scaling, statuses equal
    (modes failed in the first unit system on 4a2408e: an unscaled pivot test)."""
    lam, tau, mu = units
    fig04 = one_dof(mu_n0=1.0)
    fig11 = tfd.Tunable(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.09, kd1=0.01, md=0.111, mu_n0=1.0, mu_gamma=0.01)
    for base in (fig04, fig11):
        other = _in_units(base, lam, tau, mu)
        for omega in (0.8, 0.98):
            for solve in (tfd.steady_state, tfd.hbm):
                a, b = solve(base, omega), solve(other, omega / tau)
                assert a.status == b.status == "ok"
                assert b.amp / lam == pytest.approx(a.amp, rel=1e-9)
                assert b.e_friction / (mu * lam**2 / tau**2) == pytest.approx(
                    a.e_friction, rel=1e-8, abs=1e-12
                )
        amps = np.array([0.5, 5.0])
        a, b = tfd.nonlinear_mode(base, amps), tfd.nonlinear_mode(other, amps * lam)
        # the same statuses (Fig. 11's mode 1 stops at slip onset in any units: issue 26)
        assert a.status == b.status and a.status[0] == "ok"
        ok = np.array(a.status) == "ok"
        np.testing.assert_allclose(b.omega[ok] * tau, a.omega[ok], rtol=1e-9)
        np.testing.assert_allclose(b.damping_ratio[ok], a.damping_ratio[ok], rtol=1e-8)


def test_tfd_show_on_a_structure_table(tmp_path, capsys):
    """tfd show on a structure study's table (columns per contact, no mu_n0 or mode column):
    a KeyError traceback on 4a2408e."""
    from tfd_fast import cli
    from tfd_fast.run import runner

    text = (
        "study: blade\nmodel: structure\nmethod: ti\n"
        "structure: {example: cantilever_blade, damping_ratio: 0.02}\n"
        "params:\n  tip.mu_n0: [0.2, 1.0]\n  omega: {start: 0.9, stop: 1.1, num: 3}\n"
    )
    (tmp_path / "blade.yaml").write_text(text)
    runner.run(st.load(tmp_path / "blade.yaml"), tmp_path / "out", jobs=1)
    assert cli.main(["show", str(tmp_path / "out" / "blade.parquet")]) == 0
    out = capsys.readouterr().out
    assert "6 rows" in out and "peak   amp" in out


def test_an_fe_beam_in_si_units_from_another_tools_file(tmp_path):
    """examples.fe_beam: its first bending frequency is the clamped beam's closed form
    (1.8751^2 sqrt(EI / (rho A L^4))) to the FE discretisation's error; written as NLvib writes
    it and read back, harmonic balance and the nonlinear mode work in SI units, the mode from
    the stuck linear mode (the contact spring added) through microslip to gross slip."""
    import scipy.linalg

    from tfd_fast.system.examples import fe_beam, save_nlvib_mat

    beam = fe_beam(8)
    EI, rhoA = 210e9 * 0.04 * 0.004**3 / 12, 7850 * 0.04 * 0.004
    w = np.sqrt(scipy.linalg.eigh(beam.K, beam.M, eigvals_only=True))
    assert w[0] == pytest.approx(1.8751**2 * math.sqrt(EI / (rhoA * 0.5**4)), rel=1e-4)
    save_nlvib_mat(beam, tmp_path / "beam.mat")
    data = scipy.io.loadmat(tmp_path / "beam.mat")
    s = tfd.Structure.from_file(
        tmp_path / "beam.mat", [tfd.Contact(5e7, 1.0, w=data["W"])], response=data["T_tip"]
    )
    assert s.response == beam.response and str(s.source).endswith("force <- 'Fex1'")
    r = tfd.hbm(s, 80.0, harmonics=5)
    assert r.status == "ok" and r.amp == pytest.approx(tfd.hbm(beam, 80.0, harmonics=5).amp, rel=1e-12)
    stuck = np.sqrt(
        scipy.linalg.eigh(
            beam.K + 5e7 * np.outer(s.contacts[0].w, s.contacts[0].w), beam.M, eigvals_only=True
        )
    )[0]
    nm = tfd.nonlinear_mode(s, [1e-7, 1e-5, 1e-4, 1e-3], harmonics=3)
    assert nm.status == ("ok",) * 4
    assert nm.omega[0] == pytest.approx(stuck, rel=1e-6) and nm.omega[-1] < nm.omega[-2] < stuck
    assert nm.damping_ratio[2] > 10 * nm.damping_ratio[0]


def test_the_peak_of_an_unforced_model_says_it_has_no_force():
    s = tfd.Structure(
        np.eye(1), 0.9 * np.eye(1), C=0.01 * np.eye(1), force=0, contacts=[tfd.Contact(0.1, 1.0, dof=0)]
    )
    with pytest.raises(tfd.PeakError, match="the model has no force"):
        tfd.peak(s, (0.9, 1.1))


@pytest.mark.parametrize("units", UNITS)
def test_sweeps_branches_peaks_and_optima_in_other_units(units):
    """The same in other units for the continuation solvers, the peak locator and the optimiser
    (tfd.peak's omega tolerance had an absolute floor of 1: in slow time units it was 1e-8
    off)."""
    lam, tau, mu = units
    force = mu * lam / tau**2
    fig04 = one_dof(mu_n0=1.0)
    fig11 = tfd.Tunable(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.09, kd1=0.01, md=0.111, mu_n0=1.0, mu_gamma=0.01)
    for base in (fig04, fig11):
        other = _in_units(base, lam, tau, mu)
        w = np.linspace(0.9, 1.0, 4)
        for a, b in (
            (tfd.sweep(base, w), tfd.sweep(other, w / tau)),
            (tfd.hbm_sweep(base, w, harmonics=3), tfd.hbm_sweep(other, w / tau, harmonics=3)),
        ):
            assert [r.status for r in a] == [r.status for r in b]
            np.testing.assert_allclose([r.amp / lam for r in b], [r.amp for r in a], rtol=1e-9)
        a, b = tfd.hbm_branch(base, 0.8, 1.1), tfd.hbm_branch(other, 0.8 / tau, 1.1 / tau)
        assert a.status == b.status == "ok" and len(a.points) == len(b.points)
        np.testing.assert_allclose([r.amp / lam for r in b.points], [r.amp for r in a.points], rtol=1e-9)
        for method in ("ti", "hbm"):
            a, b = (
                tfd.peak(base, (0.6, 1.4), method=method),
                tfd.peak(other, (0.6 / tau, 1.4 / tau), method=method),
            )
            assert a.status == b.status == "ok"
            assert b.amp / lam == pytest.approx(a.amp, rel=1e-9) and b.omega * tau == pytest.approx(
                a.omega, rel=1e-9
            )
        a = tfd.optimize(base, {"mu_n0": (0.1, 5.0)}, omega=(0.85, 1.15))
        b = tfd.optimize(other, {"mu_n0": (0.1 * force, 5.0 * force)}, omega=(0.85 / tau, 1.15 / tau))
        assert b.params["mu_n0"] / force == pytest.approx(a.params["mu_n0"], rel=1e-9)
        assert b.peak_amp / lam == pytest.approx(a.peak_amp, rel=1e-9)


def _structure_in_units(s, lam, tau, mu):
    """A Structure written in other units: q' = lam q, t' = tau t, m' = mu m (W is a pure
    selection, so it stays)."""
    import dataclasses

    stiffness, force = mu / tau**2, mu * lam / tau**2
    contacts = [dataclasses.replace(c, kd=stiffness * c.kd, mu_n0=force * c.mu_n0) for c in s.contacts]
    return dataclasses.replace(
        s,
        M=mu * s.M,
        C=mu / tau * s.C,
        K=stiffness * s.K,
        force=force * np.asarray(s.force),
        contacts=contacts,
    )


def _structures():
    """The 3-DOF blade with two dampers (one coupled), and the FE beam in SI units with omega
    near its stuck first mode (168 rad/s)."""
    blade = tfd.examples.cantilever_blade(dampers=("tip", "mid"), mu_n0=0.5, mu_gamma=0.3)
    beam = tfd.examples.fe_beam(8, mu_n0=0.5)
    w1 = tfd.linear_modes(beam)[0][0]
    return [(blade, (0.9, 1.05), (2.0, 20.0)), (beam, (0.97 * w1, 1.0 * w1), (2e-6, 2e-5))]


@pytest.mark.parametrize("units", UNITS)
def test_structures_and_time_histories_in_other_units(units):
    """A 3-DOF blade and the FE beam in other units (the beam in SI and, with UNITS[0], in
    micrometres and milliseconds): steady states, time histories, harmonic balance with its
    stability and coefficients, and nonlinear modes agree after scaling, statuses equal."""
    lam, tau, mu = units
    work = mu * lam**2 / tau**2
    for base, omegas, amps in _structures():
        other = _structure_in_units(base, lam, tau, mu)
        for omega in omegas:
            # tol 1e-11: at the default 1e-8 two converged runs differ by about tol (4e-9 on the
            # beam), whatever the units
            a, b = tfd.steady_state(base, omega, tol=1e-11), tfd.steady_state(other, omega / tau, tol=1e-11)
            assert a.status == b.status == "ok"
            # and at the same cost: the Newton step solved in the state's own units (in
            # micrometres and milliseconds the beam took 141 periods a point against 7). Not to
            # the period: with numpy 2.4 / scipy 1.17 the blade at omega = 1.05 / 10 (one ulp
            # above 0.105) takes 17 periods against 5 (0.105 itself and the next six ulps: 5),
            # its second period from the first Newton step meeting another contact-state
            # sequence at the phase-0 section (a stick share of 0.3681 against 0.3694): a path
            # that rounding picks, in any units, not a cost of the units
            assert b.periods <= 4 * a.periods and a.periods <= 4 * b.periods, (a.periods, b.periods)
            np.testing.assert_allclose(b.amps / lam, a.amps, rtol=1e-9)
            np.testing.assert_allclose(b.e_frictions / work, a.e_frictions, rtol=1e-8, atol=1e-12 * a.e_input)
            a, b = (
                tfd.hbm(base, omega, harmonics=3, stability=True),
                tfd.hbm(other, omega / tau, harmonics=3, stability=True),
            )
            assert a.status == b.status == "ok" and a.stable is b.stable is True
            np.testing.assert_allclose(
                b.coefficients / lam, a.coefficients, rtol=1e-9, atol=1e-12 * np.abs(a.coefficients).max()
            )
            assert b.floquet == pytest.approx(a.floquet, rel=1e-9)
        ha = tfd.time_history(base, omegas[0], 2)
        hb = tfd.time_history(other, omegas[0] / tau, 2)
        np.testing.assert_allclose(hb.t / tau, ha.t, rtol=1e-12)
        # relative to the largest displacement (measured 1.4e-11 on the beam)
        assert np.max(np.abs(hb.q / lam - ha.q)) <= 1e-9 * np.abs(ha.q).max()
        np.testing.assert_array_equal(hb.joint_states, ha.joint_states)
        a, b = (
            tfd.nonlinear_mode(base, np.array(amps), harmonics=3),
            tfd.nonlinear_mode(other, np.array(amps) * lam, harmonics=3),
        )
        assert a.status == b.status
        ok = np.array(a.status) == "ok"
        assert ok.any()
        np.testing.assert_allclose(b.omega[ok] * tau, a.omega[ok], rtol=1e-9)
        np.testing.assert_allclose(b.damping_ratio[ok], a.damping_ratio[ok], rtol=1e-8)


@pytest.mark.parametrize("units", UNITS[:2])
def test_a_study_through_tfd_run_in_other_units(units, tmp_path):
    """The same study written in other units through the runner (ti and hbm lines): the tables
    agree after scaling, statuses and stability equal."""
    import pandas as pd

    from tfd_fast.run import runner

    lam, tau, mu = units
    stiffness, force = mu / tau**2, mu * lam / tau**2

    def study(name, m, c, k, f0, kd, mu_n0, w):
        text = (
            f"study: {name}\nmodel: one_dof\nmethod: [ti, hbm]\nparams: {{m: {m!r}, c: {c!r}, k: {k!r}, "
            f"f0: {f0!r}, kd: {kd!r}, mu_n0: [{mu_n0[0]!r}, {mu_n0[1]!r}], mu_gamma: 0.1, "
            f"omega: {{start: {w[0]!r}, stop: {w[1]!r}, num: 9}}}}\nsolver: {{harmonics: 3}}\n"
        )
        (tmp_path / f"{name}.yaml").write_text(text)
        return pd.read_parquet(runner.run(st.load(tmp_path / f"{name}.yaml"), tmp_path / name, jobs=1).table)

    a = study("base", 1.0, 0.01, 0.9, 1.0, 0.1, (0.5, 2.0), (0.92, 1.04))
    b = study(
        "other",
        mu,
        0.01 * mu / tau,
        0.9 * stiffness,
        force,
        0.1 * stiffness,
        (0.5 * force, 2.0 * force),
        (0.92 / tau, 1.04 / tau),
    )
    assert len(a) == len(b) == 2 * 2 * 9
    assert list(a.status) == list(b.status) and set(a.status) == {"ok"}
    assert list(a.stable) == list(b.stable)
    np.testing.assert_allclose(b.amp / lam, a.amp, rtol=1e-9)
    np.testing.assert_allclose(b.omega * tau, a.omega, rtol=1e-12)
    np.testing.assert_allclose(b.e_friction / (mu * lam**2 / tau**2), a.e_friction, rtol=1e-8, atol=1e-12)


@pytest.mark.parametrize("harmonics", [9, 10, 25])
def test_hbm_on_the_fe_beam_converges_at_any_harmonic_count(harmonics):
    """The FE beam's stiff contact slipping at 3 N, 110 rad/s: Newton from the linear starts
    failed at 9, 10 and 25 harmonics (issue 26; the stick-slip transitions excite modes above
    the starts' harmonic), and converges from the solution at half the harmonics. Within the
    truncation of time integration's answer (measured 0.05 % at 9 and 10, 1.0 % at 25)."""
    beam = tfd.examples.fe_beam(8, mu_n0=3.0)
    ti = tfd.steady_state(beam, 110.0)
    hb = tfd.hbm(beam, 110.0, harmonics=harmonics)
    assert hb.status == ti.status == "ok"
    assert hb.amp == pytest.approx(ti.amp, rel=3e-2)
