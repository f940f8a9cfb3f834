"""Accuracy against cost: the error of amp against the event-driven reference (tests/reference.py,
DOP853 with located transitions and a shooting fixed point, good to about 1e-10) versus the wall
time per converged point, for tfd-fast (time integration, HBM), scipy (events, tanh) and the
peer HBM tool pyHarm (its own virtual environment; see peer_pyharm.py)."""

import math
import sys
import time
from pathlib import Path

import numpy as np

import tfd_fast as tfd

from . import common, scipy_rivals
from .common import write

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference import reference_steady_state  # noqa: E402

FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1, mu_gamma=0.1)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.09, kd1=0.01, md=0.111, mu_gamma=0.01)
POINTS = [
    ("one_dof", {**FIG4, "mu_n0": 1.0}, 0.98),
    ("one_dof", {**FIG4, "mu_n0": 0.5}, 0.96),
    ("tunable", {**FIG11, "mu_n0": 1.0}, 0.9),
]
# the peer has a constant normal load: its points are the Fig. 4 system with mu_gamma = 0
PEER_POINTS = [(mu, w) for w in (0.94, 0.98, 1.02) for mu in (0.5, 1.0, 2.0)]


def _model(kind, p):
    return (tfd.Tunable if kind == "tunable" else tfd.OneDof)(**p)


def _time(fn, repeats):
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), out


def _row(method, setting, kind, omega, seconds, amp, truth):
    return {
        "method": method,
        "setting": setting,
        "model": kind,
        "omega": omega,
        "seconds": seconds,
        "amp": amp,
        "error": abs(amp - truth) / truth,
    }


def measure(points, quick):
    rows = []
    repeats = 3 if quick else 7
    for kind, p, omega in points:
        truth = reference_steady_state(p, omega)["amp"]
        model = _model(kind, p)
        tfd.steady_state(model, omega)
        for steps in (32, 256):
            for tol in (1e-4, 1e-8) if quick else (1e-3, 1e-4, 1e-5, 1e-6, 1e-8, 1e-10):
                t, r = _time(lambda: tfd.steady_state(model, omega, steps_per_period=steps, tol=tol), repeats)
                rows.append(
                    _row(f"tfd-fast TI ({steps} steps/period)", f"tol {tol:g}", kind, omega, t, r.amp, truth)
                )
        for H in (1, 7) if quick else (1, 3, 7, 15):
            tfd.hbm(model, omega, harmonics=H)
            t, r = _time(lambda: tfd.hbm(model, omega, harmonics=H), repeats)
            rows.append(_row("tfd-fast HBM", f"H = {H}", kind, omega, t, r.amp, truth))
        periods = 40 if quick else 150
        for method in ("DOP853",) if quick else ("RK45", "DOP853", "LSODA"):
            for rtol in (1e-6,) if quick else (1e-4, 1e-6, 1e-8, 1e-10):
                t, r = _time(
                    lambda: scipy_rivals.events_steady(p, omega, periods, method, rtol, samples=4096), 1
                )
                rows.append(
                    _row(
                        f"scipy solve_ivp {method} + events",
                        f"rtol {rtol:g}",
                        kind,
                        omega,
                        t,
                        r["amp"],
                        truth,
                    )
                )
        for eps in (1e-1,) if quick else (1e-1, 1e-2, 1e-3):
            t, r = _time(
                lambda: scipy_rivals.tanh_steady(p, omega, periods, eps, "LSODA", 1e-8, samples=4096), 1
            )
            rows.append(
                _row("scipy LSODA, tanh-regularised joint", f"eps {eps:g}", kind, omega, t, r["amp"], truth)
            )
    return rows


def peer(quick):
    """pyHarm on the constant-load system, and tfd-fast HBM at equal harmonics on it."""
    try:
        from .peer_pyharm import run_peer
    except ImportError as e:
        return {"ok": False, "stage": "import", "reason": f"benchmarks/peer_pyharm.py: {e}"}, []
    out = run_peer()
    if not out.get("ok"):
        return out, []
    rows, compare = [], []
    for pt in out["points"]:
        p = {**FIG4, "mu_gamma": 0.0, "mu_n0": pt["mu_n0"]}
        truth = reference_steady_state(p, pt["omega"])["amp"]
        setting = f"H = {pt['harmonics']}, {pt['samples']} samples"
        if pt.get("converged"):
            rows.append(
                _row(
                    f"pyHarm {out.get('pyharm_version', '')} HBM".strip(),
                    setting,
                    "one_dof",
                    pt["omega"],
                    pt["seconds_median"],
                    pt["amp"],
                    truth,
                )
            )
        model = tfd.OneDof(**p)
        tfd.hbm(model, pt["omega"], harmonics=pt["harmonics"])
        t, r = _time(lambda: tfd.hbm(model, pt["omega"], harmonics=pt["harmonics"]), 5)
        rows.append(
            _row(
                "tfd-fast HBM (constant load)",
                f"H = {pt['harmonics']}",
                "one_dof",
                pt["omega"],
                t,
                r.amp,
                truth,
            )
        )
        compare.append(
            {
                **{k: pt[k] for k in ("omega", "mu_n0", "harmonics", "samples")},
                "pyharm_amp": pt.get("amp"),
                "tfd_amp": r.amp,
                "amp_rel_diff": (abs(pt["amp"] - r.amp) / r.amp) if pt.get("amp") else None,
                "pyharm_seconds": pt.get("seconds_median"),
                "tfd_seconds": t,
                "ratio": (pt["seconds_median"] / t) if pt.get("seconds_median") else None,
                "converged": pt.get("converged"),
                "message": pt.get("message", ""),
            }
        )
    for kind_mu, w in PEER_POINTS:
        p = {**FIG4, "mu_gamma": 0.0, "mu_n0": kind_mu}
        truth = reference_steady_state(p, w)["amp"]
        model = tfd.OneDof(**p)
        tfd.steady_state(model, w)
        t, r = _time(lambda: tfd.steady_state(model, w), 5)
        rows.append(_row("tfd-fast TI (constant load)", "tol 1e-8", "one_dof", w, t, r.amp, truth))
    return {k: v for k, v in out.items() if k != "points"} | {"compare": compare}, rows


def front(rows, method):
    """(error, seconds) of a method's Pareto front: the fastest time for each error level."""
    pts = sorted((r["error"], r["seconds"]) for r in rows if r["method"] == method)
    out, best = [], math.inf
    for e, t in pts:
        if t < best:
            out.append((max(e, 1e-16), t))
            best = t
    return out


def time_at(front_pts, error):
    """Time the front needs to reach ``error`` (log-log interpolation; None if never)."""
    ok = [(e, t) for e, t in front_pts if e <= error]
    if not ok:
        return None
    return min(t for e, t in ok)


def ratios(rows, reference_method, rivals):
    """Median over each rival's points of t_rival / t_tfd at the rival's own error."""
    tf = front(rows, reference_method)
    out = {}
    for rival in rivals:
        rs = []
        for r in rows:
            if r["method"] != rival:
                continue
            t_tfd = time_at(tf, r["error"])
            if t_tfd:
                rs.append(r["seconds"] / t_tfd)
        out[rival] = float(np.median(rs)) if rs else None
    return out


def targets_measured(rows, peer_info):
    """The two targets of the benchmark issue, as medians over the peer's points."""
    if not peer_info.get("ok"):
        return {}
    ti = front(rows, "tfd-fast TI (constant load)")
    h7 = [
        r["seconds"] / t
        for r in rows
        if r["method"].startswith("pyHarm")
        and r["setting"].startswith("H = 7,")
        and (t := time_at(ti, r["error"]))
    ]
    by_config = {}
    for c in peer_info["compare"]:
        if c["ratio"] is not None:
            by_config.setdefault(f"H = {c['harmonics']}, {c['samples']} samples", []).append(c["ratio"])
    return {
        "ti_over_peer_7h_at_equal_error": float(np.median(h7)) if h7 else None,
        "peer_7h_errors": [
            r["error"] for r in rows if r["method"].startswith("pyHarm") and r["setting"].startswith("H = 7,")
        ],
        "hbm_over_peer_by_config": {k: float(np.median(v)) for k, v in by_config.items()},
        "max_amp_rel_diff_by_config": {
            k: float(
                max(
                    c["amp_rel_diff"]
                    for c in peer_info["compare"]
                    if f"H = {c['harmonics']}, {c['samples']} samples" == k and c["amp_rel_diff"] is not None
                )
            )
            for k in by_config
        },
    }


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = list(dict.fromkeys(r["method"] for r in rows))
    fig, ax = plt.subplots(figsize=(8, 5.5))
    markers = "osD^v<>PX*hx"
    for i, m in enumerate(methods):
        pts = [(r["seconds"], max(r["error"], 1e-13)) for r in rows if r["method"] == m]
        t, e = zip(*pts)
        ax.loglog(t, e, markers[i % len(markers)], ms=5, label=m, alpha=0.8)
        fr = front(rows, m)
        if len(fr) > 1:
            ax.loglog([p[1] for p in fr], [p[0] for p in fr], "-", lw=0.8, color=ax.lines[-1].get_color())
    ax.set_xlabel("wall time per converged point [s]")
    ax.set_ylabel("relative error of amp against the event-driven reference")
    ax.set_title("Accuracy against cost (Fig. 4 and Fig. 11 systems; 2-core Xeon, one core)")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run(quick=False):
    rows = measure(POINTS[:1] if quick else POINTS, quick)
    peer_info, peer_rows = (
        ({"ok": False, "stage": "skipped", "reason": "--quick"}, []) if quick else peer(quick)
    )
    rows += peer_rows
    rivals = [m for m in dict.fromkeys(r["method"] for r in rows) if not m.startswith("tfd-fast")]
    result = {
        "targets": {"ti_over_peer_7h_at_1e-5": 100, "tfd_hbm_over_peer_equal_h": 10},
        "rows": rows,
        "peer": peer_info,
        "ratios_vs_tfd_ti_256": ratios(rows, "tfd-fast TI (256 steps/period)", rivals),
        "ratios_vs_tfd_ti_const_load": ratios(
            rows, "tfd-fast TI (constant load)", [m for m in rivals if m.startswith("pyHarm")]
        ),
        "targets_measured": targets_measured(rows, peer_info),
    }
    common.RESULTS.mkdir(parents=True, exist_ok=True)
    plot(rows, common.RESULTS / "accuracy_cost.png")
    return write("accuracy", result), result


def summary(result):
    lines = [
        "![accuracy against cost](accuracy_cost.png)",
        "",
        "Time ratio at equal error, rival / tfd-fast time integration (256 steps/period), "
        "median over the rival's settings:",
        "",
        "| rival | ratio |",
        "|---|---|",
    ]
    for rival, ratio in result["ratios_vs_tfd_ti_256"].items():
        lines.append(f"| {rival} | {'n/a (never as accurate)' if ratio is None else f'{ratio:.0f}x'} |")
    peer = result["peer"]
    lines.append("")
    if not peer.get("ok"):
        lines.append(f"Peer (pyHarm): did not run: stage `{peer.get('stage')}`: {peer.get('reason')}")
    else:
        lines += [
            "Peer (pyHarm) on the constant-load Fig. 4 system, against tfd-fast HBM at equal harmonics:",
            "",
            "| omega | mu N0 | H | samples | pyHarm amp | tfd-fast amp | "
            "rel. diff | pyHarm s | tfd-fast s | ratio |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for c in peer["compare"]:

            def f(v, fmt):
                return "—" if v is None else format(v, fmt)

            lines.append(
                f"| {c['omega']} | {c['mu_n0']} | {c['harmonics']} | {c['samples']} | "
                f"{f(c['pyharm_amp'], '.6g')} | {c['tfd_amp']:.6g} | "
                f"{f(c['amp_rel_diff'], '.1e')} | {f(c['pyharm_seconds'], '.4f')} | "
                f"{c['tfd_seconds']:.5f} | {f(c['ratio'], '.0f')} |"
            )
        r = result["ratios_vs_tfd_ti_const_load"]
        lines += [
            "",
            "tfd-fast time integration against pyHarm at equal error (constant load): "
            + ", ".join(f"{k}: {'n/a' if v is None else f'{v:.0f}x'}" for k, v in r.items()),
        ]
    t, m = result["targets"], result.get("targets_measured") or {}
    lines += ["", "| target | measured (median over the peer's points) | |", "|---|---|---|"]
    v = m.get("ti_over_peer_7h_at_equal_error")
    errs = m.get("peer_7h_errors") or [float("nan")]
    lines.append(
        f"| tfd-fast time integration >= {t['ti_over_peer_7h_at_1e-5']}x faster than the "
        f"peer's 7-harmonic HBM at equal error (the peer's errors: {min(errs):.0e} to "
        f"{max(errs):.0e}) | {'n/a' if v is None else f'{v:.0f}x'} | "
        f"{'met' if v and v >= t['ti_over_peer_7h_at_1e-5'] else 'not met'} |"
    )
    for config, ratio in (m.get("hbm_over_peer_by_config") or {}).items():
        diff = m["max_amp_rel_diff_by_config"][config]
        lines.append(
            f"| tfd-fast HBM >= {t['tfd_hbm_over_peer_equal_h']}x faster than the peer, "
            f"{config} (amplitudes agree to {diff:.0e}) | {ratio:.0f}x | "
            f"{'met' if ratio >= t['tfd_hbm_over_peer_equal_h'] else 'not met'} |"
        )
    lines += [
        "",
        "tfd-fast's HBM has no time samples (its alternating frequency-time step is "
        "exact, piece by piece), so 'equal samples' compares it with the peer at each of "
        "the peer's sample counts; the peer's amplitudes approach tfd-fast's as its samples "
        "grow.",
    ]
    return "\n".join(lines)


# --- period integrals ---------------------------------------------------------------------------
STIFF = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=100.0, mu_gamma=0.1)
FIG11_PAPER = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_gamma=0.01)
ENERGY_POINTS = (
    [("one_dof", {**FIG4, "mu_n0": mu}, w) for mu in (0.5, 1.0, 2.0) for w in (0.96, 0.98, 1.04)]
    + [("tunable", {**FIG11_PAPER, "mu_n0": mu}, w) for mu in (0.3, 1.0) for w in (0.9, 0.95)]
    + [("one_dof", {**STIFF, "mu_n0": mu}, w) for mu, w in ((0.1, 3.0), (0.1, 10.0), (0.5, 3.0), (0.5, 10.0))]
)


def _energy_error(got, ref):
    """Largest error of e_input, e_viscous, e_friction, relative to e_input."""
    fric = got["e_friction"] if "e_friction" in got else float(np.sum(got["e_frictions"]))
    return max(
        abs(got["e_input"] - ref["e_input"]),
        abs(got["e_viscous"] - ref["e_viscous"]),
        abs(fric - ref["e_friction"]),
    ) / abs(ref["e_input"])


def energy_rows(points):
    """Per point: the energy error of the steady state at default settings against the
    reference, of one period integrated from the reference's own state (the integrals alone),
    and the periodic balance |e_input - e_viscous - e_friction| / e_input."""
    from test_integrals import one_period, paper_state

    rows = []
    for kind, p, omega in points:
        ref = reference_steady_state(p, omega)
        model = _model(kind, p)
        r = tfd.steady_state(model, omega)
        z0, modes0 = paper_state(model, ref)
        period_ = one_period(model, omega, z0, modes0)[0]
        rows.append(
            {
                "model": kind,
                "params": p,
                "omega": omega,
                "status": r.status,
                "transitions": ref["n_switches"],
                "steady_error": _energy_error(
                    {k: getattr(r, k) for k in ("e_input", "e_viscous", "e_friction")}, ref
                ),
                "period_error": _energy_error(period_, ref),
                "amp_error": abs(r.amp - ref["amp"]) / ref["amp"],
                "balance": abs(r.e_input - r.e_viscous - r.e_friction) / r.e_input,
            }
        )
    return rows


def run_energies(quick=False):
    rows = energy_rows(ENERGY_POINTS[:3] if quick else ENERGY_POINTS)
    return write("accuracy_energies", {"target": 1e-8, "rows": rows}), {"rows": rows}


def summary_energies(result):
    rows = result["rows"]
    lines = [
        "Period integrals (energies) against the event-driven reference (tests/reference.py, "
        "the integrals as ODE components at rtol 1e-12), relative to e_input, at default "
        "settings (256 steps per period at least, tol 1e-8); `period`: one period from the "
        "reference's own phase-0 state (the integrals alone), `steady`: the steady state "
        "(integrals and the solver's convergence).",
        "",
        "| model | omega | mu_n0 | kd | transitions | period error | steady error | amp error "
        "| periodic balance |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        p = r["params"]
        lines.append(
            f"| {r['model']} | {r['omega']} | {p['mu_n0']} | {p['kd']} | "
            f"{r['transitions']} | {r['period_error']:.1e} | {r['steady_error']:.1e} | "
            f"{r['amp_error']:.1e} | {r['balance']:.1e} |"
        )
    worst_period = max(r["period_error"] for r in rows)
    worst_steady = max(r["steady_error"] for r in rows)
    met = sum(r["steady_error"] <= result.get("target", 1e-8) for r in rows)
    lines += [
        "",
        f"Largest error: one period {worst_period:.1e}, steady state {worst_steady:.1e}; "
        f"{met} of {len(rows)} steady states within the target 1e-8 (DESIGN section 5). "
        "A steady-state error above the period error is the solver's (amp error "
        "alongside: convergence at tol 1e-8, or, where amp is off by more than 1e-6, "
        "another orbit than the reference's), not the integrals.",
    ]
    return "\n".join(lines)


class _Energies:
    run = staticmethod(run_energies)
    summary = staticmethod(summary_energies)


energies = _Energies()
