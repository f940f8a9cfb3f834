"""Harmonic balance: the one-term Figs. 4 + 5 grid (156 points), a 7-harmonic sweep of the
tunable model, and the convergence of the HBM amplitude to time integration with harmonics."""

import numpy as np

import tfd_fast as tfd

from .common import timings, write

FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1)
MU_N0 = (-0.2, 0.1, 0.5, 1.0, 2.0, 5.0)
OMEGA = np.round(np.arange(0.92, 1.0401, 0.01), 2)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_gamma=0.01)
HARMONICS = (1, 3, 5, 7, 9, 11, 13, 15)
CASES = {
    "weak coupling (one-DOF, mu_gamma 0.1, mu_n0 1, omega 0.98)": (
        tfd.OneDof(**FIG4, mu_n0=1.0, mu_gamma=0.1),
        0.98,
    ),
    "strong coupling (one-DOF, mu_gamma 0.6, mu_n0 0.5, omega 0.97)": (
        tfd.OneDof(**FIG4, mu_n0=0.5, mu_gamma=0.6),
        0.97,
    ),
    "tunable (Fig. 11 system, mu_n0 1, omega 0.9)": (tfd.Tunable(**FIG11, mu_n0=1.0), 0.9),
}


def one_term_grid():
    statuses = {}
    for g in (0.1, 0.6):
        for mu in MU_N0:
            for r in tfd.hbm_sweep(tfd.OneDof(**FIG4, mu_n0=mu, mu_gamma=g), OMEGA, harmonics=1):
                statuses[r.status] = statuses.get(r.status, 0) + 1
    return statuses


def tunable_sweep():
    model = tfd.Tunable(**FIG11, mu_n0=1.0)
    return tfd.hbm_sweep(model, np.round(np.arange(0.6, 1.4001, 0.01), 2), harmonics=7)


def run(quick=False):
    repeats = 2 if quick else 5
    one_term_grid()
    tunable_sweep()  # compile
    statuses = one_term_grid()
    t_grid = timings(one_term_grid, repeats)
    t_sweep = timings(tunable_sweep, repeats)
    n_sweep = len(tunable_sweep())
    table = {}
    for label, (model, omega) in CASES.items():
        ti = tfd.steady_state(model, omega)
        table[label] = {
            str(H): abs(tfd.hbm(model, omega, harmonics=H).amp - ti.amp) / ti.amp
            for H in (HARMONICS[:3] if quick else HARMONICS)
        }
    result = {
        "targets": {"one_term_grid_seconds": 1.0},
        "one_term_grid": {"points": 156, "seconds": t_grid, "status_counts": statuses},
        "tunable_7_harmonics": {"points": n_sweep, "seconds": t_sweep},
        "convergence": table,
    }
    return write("hbm", result), result


def summary(result):
    g, s = result["one_term_grid"], result["tunable_7_harmonics"]
    ok = "met" if g["seconds"]["median"] < 1.0 else "not met"
    lines = [
        "| harmonic balance | measured | target | |",
        "|---|---|---|---|",
        f"| one-term Figs. 4 + 5 grid, {g['points']} points (natural continuation) | "
        f"{g['seconds']['median'] * 1e3:.0f} ms | well under 1 s | {ok} |",
        f"| 7-harmonic sweep of the tunable model, {s['points']} points | "
        f"{s['seconds']['median'] * 1e3:.0f} ms ({s['seconds']['median'] / s['points'] * 1e3:.2f} "
        "ms per point) | | |",
        "",
        "|amp_hbm - amp_ti| / amp_ti against the number of harmonics:",
        "",
    ]
    conv = result["convergence"]
    hs = list(next(iter(conv.values())))
    lines.append("| case | " + " | ".join(f"H = {h}" for h in hs) + " |")
    lines.append("|---|" + "---|" * len(hs))
    for label, row in conv.items():
        lines.append(f"| {label} | " + " | ".join(f"{row[h]:.1e}" for h in hs) + " |")
    return "\n".join(lines)
