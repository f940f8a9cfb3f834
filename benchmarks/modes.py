"""Nonlinear modes: cost per amplitude point (H = 1, 5), and the time to a damping curve of 100
amplitudes (with the forced peak synthesised from it) against the forced harmonic balance that
locates the same peak (tfd.peak: continuation in omega, refined by Brent); the synthesised peak's
accuracy against that full HBM peak."""

from dataclasses import replace

import numpy as np

import tfd_fast as tfd

from .common import timings, write

FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.09, kd1=0.01, md=0.111, mu_gamma=0.01)
AMPS = np.geomspace(0.1, 1000.0, 100)
# forcing levels of a design loop: one mode curve serves them all, the forced HBM needs each
FORCES = np.geomspace(0.25, 2.5, 10)
CASES = {  # label: (model, mode, band of the forced peak)
    "one-DOF (Fig. 4 system, mu_n0 1, mu_gamma 0.1)": (
        tfd.OneDof(**FIG4, mu_n0=1.0, mu_gamma=0.1),
        1,
        (0.9, 1.05),
    ),
    "tunable, mode 2 (Fig. 11 system, mu_n0 5)": (tfd.Tunable(**FIG11, mu_n0=5.0), 2, (1.0, 1.2)),
    "tunable, mode 2 (Fig. 11 system, mu_n0 2)": (tfd.Tunable(**FIG11, mu_n0=2.0), 2, (1.0, 1.2)),
}


def _curve(model, mode, H):
    return tfd.nonlinear_mode(model, AMPS, harmonics=H, mode=mode)


def _with_force(model, f0):
    return replace(model, f0=float(f0))


def _case(model, mode, band, H, repeats):
    nm = _curve(model, mode, H)
    t_curve = timings(lambda: _curve(model, mode, H), repeats)
    t_peak = timings(lambda: tfd.mode_peak(nm), repeats)
    t_peaks = timings(
        lambda: [tfd.mode_peak(nm, force=model.to_structure().force * f) for f in FORCES],
        max(1, repeats // 2),
    )
    pk = tfd.mode_peak(nm)
    forced = tfd.peak(model, band, method="hbm", harmonics=H)
    t_forced = timings(lambda: tfd.peak(model, band, method="hbm", harmonics=H), repeats)
    failed = []

    def forced_all():
        failed.clear()
        for f in FORCES:
            try:
                tfd.peak(_with_force(model, f), band, method="hbm", harmonics=H)
            except tfd.PeakError:
                failed.append(float(f))

    t_forced_all = timings(forced_all, max(1, repeats // 2))
    return {
        "points": int(AMPS.size),
        "converged": int(nm.converged.sum()),
        "newton_iterations_mean": float(np.mean(nm.iterations[nm.converged])),
        "curve_seconds": t_curve,
        "peak_seconds": t_peak,
        "peaks_10_forces_seconds": t_peaks,
        "forced_peak_seconds": t_forced,
        "forced_peaks_10_forces_seconds": t_forced_all,
        "forced_steady_states": int(forced.steady_states),
        "forced_peak_failed_at_f0": failed,
        "mode_peak": {"amp": pk.amp, "omega": pk.omega, "status": pk.status},
        "forced_peak": {"amp": forced.amp, "omega": forced.omega, "amp_h1": forced.highest.result.amp_h1},
    }


def run(quick=False):
    repeats = 2 if quick else 5
    for model, mode, _ in CASES.values():  # compile
        tfd.mode_peak(_curve(model, mode, 1))
    table = {}
    for label, (model, mode, band) in CASES.items():
        for H in (1,) if quick else (1, 5):
            table[f"{label}, H = {H}"] = _case(model, mode, band, H, repeats)
    return write(
        "modes",
        {
            "amplitudes": [float(AMPS[0]), float(AMPS[-1]), int(AMPS.size)],
            "forces": FORCES.tolist(),
            "cases": table,
        },
    ), table


def summary(result):
    cases = result["cases"]
    lines = [
        "| nonlinear mode, 100 amplitudes (0.1 to 1000, log-spaced) | ms per amplitude "
        "point | Newton iterations per point | converged |",
        "|---|---|---|---|",
    ]
    for label, c in cases.items():
        lines.append(
            f"| {label} | {1e3 * c['curve_seconds']['median'] / c['points']:.3f} | "
            f"{c['newton_iterations_mean']:.1f} | {c['converged']} of {c['points']} |"
        )
    lines += [
        "",
        "| forced peak | damping curve + synthesised peak | forced HBM, tfd.peak "
        "(steady states) | ratio | 10 forcing levels: curve + 10 peaks | 10 x tfd.peak | "
        "ratio |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, c in cases.items():
        mode = c["curve_seconds"]["median"] + c["peak_seconds"]["median"]
        forced = c["forced_peak_seconds"]["median"]
        mode10 = c["curve_seconds"]["median"] + c["peaks_10_forces_seconds"]["median"]
        forced10 = c["forced_peaks_10_forces_seconds"]["median"]
        fails = (
            f" ({len(c['forced_peak_failed_at_f0'])} raised PeakError)"
            if c["forced_peak_failed_at_f0"]
            else ""
        )
        lines.append(
            f"| {label} | {1e3 * mode:.1f} ms | {1e3 * forced:.1f} ms "
            f"({c['forced_steady_states']}) | {forced / mode:.2f}x | {1e3 * mode10:.1f} ms"
            f" | {1e3 * forced10:.1f} ms{fails} | {forced10 / mode10:.2f}x |"
        )
    lines += [
        "",
        "| peak | synthesised amp_h1 | forced HBM amp_h1 | rel. diff | synthesised omega | forced omega |",
        "|---|---|---|---|---|---|",
    ]
    for label, c in cases.items():
        m, f = c["mode_peak"], c["forced_peak"]
        lines.append(
            f"| {label} | {m['amp']:.6g} | {f['amp_h1']:.6g} | "
            f"{abs(m['amp'] - f['amp_h1']) / f['amp_h1']:.1e} | {m['omega']:.6g} | "
            f"{f['omega']:.6g} |"
        )
    lines += [
        "",
        "Single-mode synthesis is exact for the one-DOF model at H = 1 (the forced "
        "one-term balance is the mode's); for the tunable model and more harmonics it "
        "neglects the other mode and the forced higher harmonics.",
    ]
    return "\n".join(lines)
