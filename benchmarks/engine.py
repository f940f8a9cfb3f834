"""Core engine: kernel steps per second per core, and time and periods per converged point on the
paper's Fig. 4 and Fig. 11 grids, from rest and with continuation (issue 2, DESIGN section 5)."""

import numpy as np

import tfd_fast as tfd
from tfd_fast._kernels import history
from tfd_fast._kernels.joint import rest_modes
from tfd_fast.solvers.packing import packed

from .common import stats, timings, write

FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_gamma=0.1)
FIG4_MU_N0 = (-0.2, 0.1, 0.5, 1.0, 2.0, 5.0)
FIG4_OMEGA = np.round(np.arange(0.92, 1.0401, 0.01), 2)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_gamma=0.01)
FIG11_MU_N0 = (-0.2, 1.0, 2.0, 5.0, 10.0)
FIG11_OMEGA = np.round(np.arange(0.6, 1.4001, 0.02), 2)

# configurations that visit every joint state (stick, both slips and open) each period
THROUGHPUT = {
    "one_dof": (tfd.OneDof(**{**FIG4, "mu_n0": 0.1, "mu_gamma": 0.6}), 0.97),
    "tunable": (tfd.Tunable(**{**FIG11, "mu_n0": 0.1, "mu_gamma": 0.6}), 0.9),
}


def free_run_args(model):
    """The general kernel's inputs for a model (a Structure, or a paper model through
    to_structure()): kernel arrays, response DOF, rest state and contact states, table size."""
    pk = packed(model).ti
    z = np.zeros(2 * pk.n + pk.k + 3)
    return pk.ks, pk.resp, z, rest_modes(pk.ks.cp), pk.slots


def throughput(periods, repeats):
    out = {}
    for name, (model, omega) in THROUGHPUT.items():
        ks, resp, z, modes0, slots = free_run_args(model)
        n = 256
        z_out = np.zeros_like(z)
        history.free_run(ks, resp, omega, n, 2, z, modes0, slots, z_out)  # compile / load
        t = timings(lambda: history.free_run(ks, resp, omega, n, periods, z, modes0, slots, z_out), repeats)
        transitions = history.free_run(ks, resp, omega, n, periods, z, modes0, slots, z_out)
        out[name] = {
            "steps": periods * n,
            "seconds": t,
            "steps_per_s": periods * n / t["median"],
            "transitions_per_period": transitions / periods,
        }
    return out


def per_point(model_of, mu_n0s, omegas, repeats):
    """Median time and periods per point from rest, and per point along up-sweeps."""
    medians, periods, statuses = [], [], {}
    for mu_n0 in mu_n0s:
        model = model_of(mu_n0)
        for w in omegas:
            t = timings(lambda: tfd.steady_state(model, float(w)), repeats)
            r = tfd.steady_state(model, float(w))
            medians.append(t["median"])
            periods.append(r.periods)
            statuses[r.status] = statuses.get(r.status, 0) + 1
    sweep_t, sweep_periods = [], []
    for mu_n0 in mu_n0s:
        model = model_of(mu_n0)
        t = timings(lambda: tfd.sweep(model, omegas, direction="up"), repeats)
        sweep_t.append(t["median"] / len(omegas))
        sweep_periods += [r.periods for r in tfd.sweep(model, omegas, direction="up")]
    return {
        "points": len(medians),
        "status_counts": statuses,
        "from_rest": {
            "seconds_per_point": stats(medians),
            "periods_per_point": {
                "median": float(np.median(periods)),
                "mean": float(np.mean(periods)),
                "max": int(np.max(periods)),
            },
        },
        "continuation": {
            "seconds_per_point": stats(sweep_t),
            "periods_per_point": {
                "median": float(np.median(sweep_periods)),
                "mean": float(np.mean(sweep_periods)),
                "max": int(np.max(sweep_periods)),
            },
        },
    }


def against_scipy(n_points, repeats):
    """tfd-fast against the event-driven scipy reference (tests/reference.py, DOP853 with
    located events, rtol 1e-12) on Fig. 4 points, both converged to about 1e-10 in amp."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from reference import reference_steady_state

    rows = []
    picks = [(mu, w) for mu in (0.5, 1.0, 2.0) for w in (0.94, 0.98, 1.02)][:n_points]
    for mu_n0, w in picks:
        params = {**FIG4, "mu_n0": mu_n0}
        model = tfd.OneDof(**params)
        t_tfd = timings(lambda: tfd.steady_state(model, w), repeats)["median"]
        t_ref = timings(lambda: reference_steady_state(params, w), 1)["median"]
        r, ref = tfd.steady_state(model, w), reference_steady_state(params, w)
        rows.append(
            {
                "mu_n0": mu_n0,
                "omega": w,
                "tfd_seconds": t_tfd,
                "scipy_seconds": t_ref,
                "ratio": t_ref / t_tfd,
                "amp_rel_diff": abs(r.amp - ref["amp"]) / ref["amp"],
            }
        )
    ratios = [row["ratio"] for row in rows]
    return {
        "points": rows,
        "median_ratio": float(np.median(ratios)),
        "median_tfd_seconds": float(np.median([r["tfd_seconds"] for r in rows])),
        "median_scipy_seconds": float(np.median([r["scipy_seconds"] for r in rows])),
        "max_amp_rel_diff": float(max(r["amp_rel_diff"] for r in rows)),
    }


def run(quick=False):
    repeats = 3 if quick else 7
    result = {
        "targets": {
            "one_dof_steps_per_s": 5e7,
            "tunable_steps_per_s": 3e7,
            "scipy_ratio": 1000,
            "one_dof_seconds_per_point": 2e-4,
            "tunable_seconds_per_point": 5e-4,
        },
        "throughput": throughput(200 if quick else 4000, repeats),
        "fig4_grid": per_point(lambda mu: tfd.OneDof(**FIG4, mu_n0=mu), FIG4_MU_N0, FIG4_OMEGA, repeats),
        "fig11_grid": per_point(
            lambda mu: tfd.Tunable(**FIG11, mu_n0=mu),
            FIG11_MU_N0,
            FIG11_OMEGA[::4] if quick else FIG11_OMEGA,
            repeats,
        ),
        "scipy": against_scipy(2 if quick else 9, repeats),
    }
    return write("engine", result), result


def summary(result):
    t = result["throughput"]
    f4, f11 = result["fig4_grid"], result["fig11_grid"]
    tg = result["targets"]

    def met(value, target, smaller_better=False):
        ok = value <= target if smaller_better else value >= target
        return "met" if ok else "not met"

    lines = [
        "| engine | measured | target (DESIGN 5) | |",
        "|---|---|---|---|",
        f"| one-DOF kernel, steps/s per core (all joint states) | {t['one_dof']['steps_per_s']:.3g} "
        f"| {tg['one_dof_steps_per_s']:.0e} | {met(t['one_dof']['steps_per_s'], tg['one_dof_steps_per_s'])} |",
        f"| tunable kernel, steps/s per core | {t['tunable']['steps_per_s']:.3g} "
        f"| {tg['tunable_steps_per_s']:.0e} | {met(t['tunable']['steps_per_s'], tg['tunable_steps_per_s'])} |",
    ]
    for label, g, target in (
        ("Fig. 4 grid (one-DOF)", f4, tg["one_dof_seconds_per_point"]),
        ("Fig. 11 grid (tunable)", f11, tg["tunable_seconds_per_point"]),
    ):
        rest = g["from_rest"]["seconds_per_point"]["median"]
        cont = g["continuation"]["seconds_per_point"]["median"]
        lines.append(
            f"| {label}, median ms per converged point from rest "
            f"({g['points']} points, {g['from_rest']['periods_per_point']['median']:.0f} "
            f"periods) | {rest * 1e3:.3f} | {target * 1e3:.1f} | {met(rest, target, True)} |"
        )
        lines.append(
            f"| {label}, ms per point along an up-sweep "
            f"({g['continuation']['periods_per_point']['median']:.0f} periods) "
            f"| {cont * 1e3:.3f} | {target * 1e3:.1f} | {met(cont, target, True)} |"
        )
    sc = result["scipy"]
    lines.append(
        f"| Fig. 4 points, tests/reference.py (scipy DOP853, located events and Newton "
        f"shooting: a stronger baseline than plain solve_ivp) / tfd-fast, median time "
        f"ratio ({len(sc['points'])} points; {sc['median_scipy_seconds']:.2f} s vs "
        f"{sc['median_tfd_seconds'] * 1e3:.3f} ms; amp agrees to {sc['max_amp_rel_diff']:.1e}) "
        f"| {sc['median_ratio']:.0f}x | {tg['scipy_ratio']}x against solve_ivp with events: "
        "see the accuracy benchmark | |"
    )
    return "\n".join(lines)
