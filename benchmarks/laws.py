"""Contact laws (issue 28): the cost of a point by time integration and harmonic balance for each
law (the Jenkins joint, the Iwan element of 20 sliders, a one- and a two-sided gap) on a
one-DOF oscillator and the 3-DOF cantilever blade, and for a 2D contact that separates
(tfd.Contact2D on a tangential and a normal DOF); and the exact AFT of a gap and of a 2D contact
against an NLvib-style sampled AFT (the law at N equally spaced samples of the period, projected
on the harmonics) at equal cost: the error of the force's coefficients where the two cost the
same, and the samples the sampled one needs for 1e-6.

``python -m benchmarks laws``.
"""

import dataclasses
import math
import time

import numpy as np
from numba import njit

import tfd_fast as tfd
from tfd_fast._kernels import aft, aft2d
from tfd_fast.schema import contact2d_rows, gap_row

from .common import timings, write

OMEGAS = np.linspace(0.8, 1.2, 21)
LAWS = ("jenkins", "iwan", "gap", "gap two-sided")


def _element(law, where):
    """The law's element on ``where`` (dof=...), sized for a unit-force, unit-stiffness system:
    every law changes the resonance visibly at f = 1."""
    if law == "jenkins":
        return tfd.Contact(0.3, 0.5, **where, name="c")
    if law == "iwan":
        return tfd.Iwan(kt=0.3, fs=0.5, sliders=20, **where, name="c")
    if law == "gap":
        return tfd.Gap(3.0, 2.0, **where, name="c")
    return tfd.Gap(3.0, 2.0, two_sided=True, **where, name="c")


def _models(law):
    one = tfd.Structure(M=[[1.0]], K=[[1.0]], C=[[0.05]], force=[1.0], contacts=[_element(law, {"dof": 0})])
    blade = tfd.examples.cantilever_blade()
    # the blade's tip contact replaced by the law's element (its tip force 1, its first mode 1)
    blade = dataclasses.replace(blade, contacts=(_element(law, {"dof": 2}),))
    return {"one-DOF": one, "3-DOF blade": blade}


def _per_point(fn, repeats):
    t = timings(fn, repeats)
    return {k: (v / OMEGAS.size if k != "repeats" else v) for k, v in t.items()}


def _pad():
    """DOF 0 tangential, DOF 1 normal, both forced: the contact sticks, slips and separates in
    every period over OMEGAS (tests/test_contact2d.py's case)."""
    pad = tfd.Contact2D(kt=1.0, kn=2.0, mu=0.5, n0=0.3, dof_t=0, dof_n=1, name="pad")
    return tfd.Structure(
        M=np.eye(2),
        K=np.diag([1.0, 2.0]),
        C=np.diag([0.05, 0.05]),
        force=[1.0, 0.8 * np.exp(0.5j)],
        contacts=[pad],
    )


def _blade_pad():
    """The 3-DOF blade with a platform: a fourth DOF, the platform's normal motion (unit mass on a
    spring of 2, forced out of phase with the tip), pressed against the tip by a Contact2D
    (tangential: the tip; normal: the platform), so the tip's damper sticks, slips and
    separates."""
    blade = tfd.examples.cantilever_blade()
    n = blade.ndof
    M, K, C = (np.zeros((n + 1, n + 1)) for _ in range(3))
    M[:n, :n], K[:n, :n], C[:n, :n] = blade.M, blade.K, blade.C
    M[n, n], K[n, n], C[n, n] = 1.0, 2.0, 0.05
    force = np.append(blade.force, 0.5 * np.exp(0.5j))
    pad = tfd.Contact2D(kt=0.3, kn=2.0, mu=0.5, n0=0.3, dof_t=n - 1, dof_n=n, name="pad")
    return tfd.Structure(M=M, K=K, C=C, force=force, contacts=[pad], response=n - 1)


def _costs(repeats):
    table = {}
    models = {"2-DOF pad, contact2d": _pad(), "3-DOF blade + platform, contact2d": _blade_pad()}
    for law in LAWS:
        for label, model in _models(law).items():
            models[f"{label}, {law}"] = model
    for name, model in models.items():
        tfd.sweep(model, OMEGAS[:2])  # compile, outside the timing
        tfd.hbm_sweep(model, OMEGAS[:2], harmonics=5)
        ti = tfd.sweep(model, OMEGAS)
        row = {
            "ti": _per_point(lambda m=model: tfd.sweep(m, OMEGAS), repeats),
            "ti_ok": sum(p.status in ("ok", "unstable") for p in ti),
        }
        for H in (5, 15):
            hb = tfd.hbm_sweep(model, OMEGAS, harmonics=H)
            row[f"hbm_H{H}"] = _per_point(lambda m=model, h=H: tfd.hbm_sweep(m, OMEGAS, harmonics=h), repeats)
            row[f"hbm_H{H}_ok"] = sum(p.status == "ok" for p in hb)
        table[name] = row
    return table


@njit(cache=True)
def sampled_gap_force(k, gap, U, H, N, cos_tab, sin_tab, coef):
    """The NLvib way: u at N samples (cos_tab, sin_tab: cos and sin of h theta_i, N x H), the
    force there, its coefficients by the discrete Fourier sums (the trapezoid rule)."""
    coef[:] = 0.0
    for i in range(N):
        u = U[0]
        for h in range(H):
            u += U[2 * h + 1] * cos_tab[i, h] + U[2 * h + 2] * sin_tab[i, h]
        _add_sample(coef, k * max(0.0, u - gap), cos_tab, sin_tab, i, H)
    _fourier_sums(coef, N, H)


@njit(cache=True)
def _add_sample(coef, f, cos_tab, sin_tab, i, H):
    """coef += the sample i's force f times each basis function there."""
    coef[0] += f
    for h in range(H):
        coef[2 * h + 1] += f * cos_tab[i, h]
        coef[2 * h + 2] += f * sin_tab[i, h]


@njit(cache=True)
def _fourier_sums(coef, N, H):
    """The sums of N samples as Fourier coefficients (the trapezoid rule)."""
    coef[0] /= N
    for r in range(1, 2 * H + 1):
        coef[r] *= 2.0 / N


@njit(cache=True)
def sampled_2d_force(kt, kn, mu, n0, U, V, H, N, cos_tab, sin_tab, coef):
    """The sampled AFT of a 2D contact's tangential force: u, v at N samples, the law by a
    return map (open: f = 0, the slider at u; else the trial kt (u - s) clipped to mu N) over two
    periods (the first forgets the start), the second's discrete Fourier sums."""
    coef[:] = 0.0
    s = 0.0
    for p in range(2):
        for i in range(N):
            u, v = U[0], V[0]
            for h in range(H):
                u += U[2 * h + 1] * cos_tab[i, h] + U[2 * h + 2] * sin_tab[i, h]
                v += V[2 * h + 1] * cos_tab[i, h] + V[2 * h + 2] * sin_tab[i, h]
            limit = mu * (n0 + kn * v)
            f = 0.0
            if limit <= 0.0:
                s = u
            else:
                f = kt * (u - s)
                if abs(f) > limit:
                    f = math.copysign(limit, f)
                    s = u - f / kt
            if p == 1:
                _add_sample(coef, f, cos_tab, sin_tab, i, H)
    _fourier_sums(coef, N, H)


def _median_seconds(fn, n_calls):
    best = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n_calls):
            fn()
        best.append((time.perf_counter() - t0) / n_calls)
    return float(np.median(best))


def _motion(H, seed):
    """A motion with H harmonics: unit first harmonic, a decaying random spectrum above."""
    rng = np.random.default_rng(seed)
    U = np.zeros(2 * H + 1)
    U[1] = 1.0
    U[3:] = 0.1 * rng.standard_normal(2 * H - 2) / np.repeat(np.arange(2, H + 1), 2) ** 2
    return U


def _aft_versus_sampled(H, law):
    """Exact against sampled AFT along a motion with H harmonics: a stop k max(0, u - gap)
    pressed for about a fifth of the period, or a 2D contact (tfd.Contact2D's tangential force)
    whose normal motion is out of phase, so it sticks, slips both ways and separates."""
    U = _motion(H, H)
    pieces, table = aft.workspace(H)
    coef, jac = np.zeros(2 * H + 1), np.zeros((2 * H + 1, 2 * H + 1))
    if law == "gap":
        k, gap = 3.0, 0.6
        cp = gap_row(k, gap)
        exact = lambda: aft.contact_force(cp, U, H, 0.0, coef, jac, pieces, table)  # noqa: E731
        sampled = lambda N, ct, st, out: sampled_gap_force(k, gap, U, H, N, ct, st, out)  # noqa: E731
    else:
        kt, kn, mu, n0 = 1.0, 2.0, 0.5, 0.3
        V = 0.5 * np.roll(_motion(H, H + 1), 1)  # the sin and cos swapped: a quarter out of phase
        V[0] = 0.1
        cp_t, cp_n = contact2d_rows(kt, kn, mu, n0)
        jac_v = np.zeros_like(jac)
        exact = lambda: aft2d.contact2d_force(cp_t, cp_n, U, V, H, 0.0, coef, jac, jac_v, pieces, table)  # noqa: E731
        sampled = lambda N, ct, st, out: sampled_2d_force(kt, kn, mu, n0, U, V, H, N, ct, st, out)  # noqa: E731
    exact()
    t_exact = _median_seconds(exact, 2000)
    ref = coef.copy()  # tests/test_gap.py, tests/test_contact2d_hbm.py check it against quadrature
    rows = []
    for N in [2**m for m in range(4, 17)]:
        theta = 2 * math.pi * np.arange(N) / N
        hs = np.arange(1, H + 1)
        ct, st = np.cos(np.outer(theta, hs)), np.sin(np.outer(theta, hs))
        out = np.zeros(2 * H + 1)
        run = lambda N=N, ct=ct, st=st, out=out: sampled(N, ct, st, out)  # noqa: E731
        run()
        t = _median_seconds(run, max(20, 200_000 // N))
        err = float(np.max(np.abs(out - ref)) / np.max(np.abs(ref)))
        rows.append({"samples": N, "seconds": t, "error": err})
    cheaper = [r for r in rows if r["seconds"] <= t_exact]
    at_cost = cheaper[-1] if cheaper else rows[0]
    needed = next((r["samples"] for r in rows if r["error"] <= 1e-6), None)
    return {
        "law": law,
        "harmonics": H,
        "exact_seconds": t_exact,
        "sampled": rows,
        "at_equal_cost": at_cost,
        "samples_for_1e-6": needed,
    }


def run(quick=False):
    repeats = 1 if quick else 3
    payload = {
        "omegas": [float(OMEGAS[0]), float(OMEGAS[-1]), int(OMEGAS.size)],
        "costs": _costs(repeats),
        "aft": [
            _aft_versus_sampled(H, law) for law in ("gap", "contact2d") for H in ((5,) if quick else (5, 15))
        ],
    }
    return write("laws", payload), payload


def summary(result):
    lines = [
        f"Per point along a sweep of {result['omegas'][2]} omegas in [{result['omegas'][0]}, "
        f"{result['omegas'][1]}] (median of repeats), ms:",
        "",
        "| model, law | TI | HBM H 5 | HBM H 15 | converged (TI / H 5 / H 15) |",
        "|---|---|---|---|---|",
    ]
    n = result["omegas"][2]
    for label, r in result["costs"].items():
        lines.append(
            f"| {label} | {1e3 * r['ti']['median']:.3g} | {1e3 * r['hbm_H5']['median']:.3g} | "
            f"{1e3 * r['hbm_H15']['median']:.3g} | {r['ti_ok']} / {r['hbm_H5_ok']} / {r['hbm_H15_ok']} of {n} |"
        )
    lines += [
        "",
        "Exact AFT against a sampled AFT (the law at N samples, discrete Fourier sums):",
        "",
        "| law | H | exact, us a call | sampled at equal cost: N, its error | samples for 1e-6 |",
        "|---|---|---|---|---|",
    ]
    for a in result["aft"]:
        e = a["at_equal_cost"]
        lines.append(
            f"| {a.get('law', 'gap')} | {a['harmonics']} | {1e6 * a['exact_seconds']:.2f} | "
            f"{e['samples']}, {e['error']:.1e} | "
            f"{a['samples_for_1e-6']} |"
        )
    return "\n".join(lines)
