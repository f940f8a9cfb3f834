"""Design studies: the cost of one located peak (HBM with 1 and 5 harmonics, TI) and of a whole
optimisation against a grid search of equal accuracy (target: >= 10x fewer steady states).

The grid search is the paper's way: a grid of mu_n0, on each an omega grid (one-term HBM by
natural continuation), the peak read off the grid, the optimum the lowest of those peaks. Its
error against the reference optimum (tfd.optimize with a 1e-8 bracket) is measured on grids of
growing size; the optimiser's own error likewise. The ratio is reported at the smallest
measured grid as accurate as the optimiser, or, where no measured grid is, as a lower bound:
the largest grid's steady states over the optimiser's (that grid still less accurate).
"""

import importlib
import math

import numpy as np

import tfd_fast as tfd

from .common import stats, timings, write

opt = importlib.import_module("tfd_fast.design.optimize")  # the package's ``optimize`` is the function

FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.09, kd1=0.01, md=0.111, mu_gamma=0.01)
BAND = (0.85, 1.15)
BOUNDS = (0.1, 5.0)
PEAK_CASES = {
    "one-DOF, Fig. 5 system (mu_n0 0.5, mu_gamma 0.6), band 0.85-1.15": (
        tfd.OneDof(**FIG4, mu_n0=0.5, mu_gamma=0.6),
        BAND,
    ),
    "tunable, Fig. 11 system (mu_n0 1, two peaks), band 0.6-1.4": (
        tfd.Tunable(**FIG11, mu_n0=1.0),
        (0.6, 1.4),
    ),
}
PEAK_METHODS = (
    ("hbm", 1, "branch"),
    ("hbm", 1, "auto"),
    ("hbm", 5, "branch"),
    ("hbm", 5, "auto"),
    ("ti", 0, "branch"),
)
GRIDS = (9, 17, 33, 65, 129, 257)


def one_peak(repeats):
    out = {}
    for label, (model, band) in PEAK_CASES.items():
        rows = {}
        for method, H, trace in PEAK_METHODS:

            def call():
                return tfd.peak(model, band, method=method, harmonics=max(H, 1), trace=trace)

            r = call()  # compile
            key = f"{method} H={H}" + (f" ({trace})" if method == "hbm" else "")
            rows[key] = {
                "seconds": timings(call, repeats),
                "steady_states": r.steady_states,
                "peaks": [[p.omega, p.amp] for p in r.peaks],
                "status": r.status,
            }
        out[label] = rows
    return out


def grid_search(n):
    """The paper's way on an n x n grid: (optimum peak, mu_n0, steady states)."""
    best = (math.inf, None)
    omegas = np.linspace(*BAND, n)
    for mu in np.linspace(*BOUNDS, n):
        rs = tfd.hbm_sweep(tfd.OneDof(**FIG4, mu_n0=float(mu), mu_gamma=0.1), omegas, harmonics=1)
        peak = max(r.amp for r in rs if r.converged)
        best = min(best, (peak, float(mu)))
    return best[0], best[1], n * n


def optimisation(grids):
    model = tfd.OneDof(**FIG4, mu_n0=1.0, mu_gamma=0.1)
    xtol = opt.PARAM_XTOL
    try:
        opt.PARAM_XTOL = 1e-8
        ref = tfd.optimize(model, {"mu_n0": BOUNDS}, BAND)
    finally:
        opt.PARAM_XTOL = xtol
    runs = [tfd.optimize(model, {"mu_n0": BOUNDS}, BAND) for _ in range(3)]
    o = runs[-1]
    err = abs(o.peak_amp - ref.peak_amp) / ref.peak_amp
    rows = []
    for n in grids:
        import time

        t0 = time.perf_counter()
        amp, mu, states = grid_search(n)
        rows.append(
            {
                "n": n,
                "steady_states": states,
                "seconds": time.perf_counter() - t0,
                "peak": amp,
                "mu_n0": mu,
                "rel_error": abs(amp - ref.peak_amp) / ref.peak_amp,
            }
        )
    equal = next((r for r in rows if r["rel_error"] <= err), None)
    return {
        "reference": {"mu_n0": ref.params["mu_n0"], "peak": ref.peak_amp},
        "optimizer": {
            "mu_n0": o.params["mu_n0"],
            "peak": o.peak_amp,
            "rel_error": err,
            "evaluations": o.n_evaluations,
            "steady_states": o.steady_states,
            "seconds": stats([r.seconds for r in runs]),
        },
        "grid_search": rows,
        "ratio": (equal or rows[-1])["steady_states"] / o.steady_states,
        "ratio_is_lower_bound": equal is None,
    }


def run(quick=False):
    repeats = 2 if quick else 5
    result = {
        "targets": {"steady_state_ratio": 10.0},
        "one_peak": one_peak(repeats),
        "optimisation": optimisation(GRIDS[:3] if quick else GRIDS),
    }
    return write("design", result), result


def summary(result):
    lines = ["| one located peak | steady states | median time | peaks (omega, amp) |", "|---|---|---|---|"]
    for label, rows in result["one_peak"].items():
        for key, r in rows.items():
            pk = "; ".join(f"{w:.6g}, {a:.6g}" for w, a in r["peaks"])
            lines.append(
                f"| {label}: {key} | {r['steady_states']} | {1e3 * r['seconds']['median']:.1f} ms | {pk} |"
            )
    o = result["optimisation"]
    lines += [
        "",
        "| Fig. 4 system, best mu_n0 in [0.1, 5], one-term HBM | steady states | time "
        "| optimum peak | rel. error |",
        "|---|---|---|---|---|",
        f"| tfd.optimize (grid of 7, Brent) | {o['optimizer']['steady_states']} | "
        f"{o['optimizer']['seconds']['median']:.2f} s | {o['optimizer']['peak']:.8g} | "
        f"{o['optimizer']['rel_error']:.1e} |",
    ]
    for r in o["grid_search"]:
        lines.append(
            f"| grid search {r['n']} x {r['n']} | {r['steady_states']} | "
            f"{r['seconds']:.2f} s | {r['peak']:.8g} | {r['rel_error']:.1e} |"
        )
    bound = "at least " if o["ratio_is_lower_bound"] else ""
    met = "met" if o["ratio"] >= result["targets"]["steady_state_ratio"] else "not met"
    lines += [
        "",
        f"Steady states, grid search of equal accuracy / tfd.optimize: {bound}"
        f"{o['ratio']:.0f}x (target >= 10x: {met}); reference optimum mu_n0 = "
        f"{o['reference']['mu_n0']:.8g}, peak {o['reference']['peak']:.10g}.",
    ]
    return "\n".join(lines)
