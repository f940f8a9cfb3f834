"""Figures of design studies: the design chart (the peak against a parameter, the damper
performance curve) and the optimiser's evaluations. Drawn from the results' tables only."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tfd_fast.report.plots import LABELS, MARKERS

FORMATS = ("png", "svg")
LABELS_DESIGN = {
    **LABELS,
    "peak_amp": r"highest peak of $A$ in the band",
    "kd_split": r"$K_{d1} / (K_{d1} + K_{d2})$",
    "kd_total": r"$K_{d1} + K_{d2}$",
    "omega_d": r"tuning frequency $\omega_d$",
}


def _save(fig, folder, stem):
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / f"{stem}.{fmt}" for fmt in FORMATS]
    for p in paths:
        fig.savefig(p, dpi=110)
    plt.close(fig)
    return paths


def _mark(ax, x, y, marker, color, size, label):
    """One optimum on a chart: a marker with a black edge, labelled."""
    ax.plot([x], [y], marker, color=color, ms=size, mec="k", label=label)


def plot_design(study, results, folder):
    """The chart figure (if the study has a chart) and the evaluations figure (if it
    optimises); returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    paths = []
    if study.chart:
        paths += _chart_figure(study, results, folder)
    if study.vary:
        paths += _evaluations_figure(study, results, folder)
    return paths


# a chart of fewer points than this is drawn as points: a line between two designs would claim
# a curve nobody computed
MIN_CURVE_POINTS = 5


def _chart_figure(study, results, folder):
    import matplotlib.pyplot as plt

    key = study.chart[0]
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, r in enumerate(results):
        if r.chart is None:
            continue
        df = r.chart[r.chart.status == "ok"].sort_values(key)
        c = colours[i % len(colours)]
        few = len(df) < MIN_CURVE_POINTS  # a handful of designs: points, not a curve
        ax.plot(
            df[key],
            df.peak_amp,
            color=c,
            ls="none" if few else "-",
            marker=MARKERS[i % len(MARKERS)],
            ms=6 if few else 3,
            markevery=max(1, len(df) // 20),
            label=r.run.label,
        )
        o = r.optimum
        if o is not None and list(o.params) == [key]:
            nominal = o.nominal or o
            _mark(ax, nominal.params[key], nominal.peak_amp, "*", c, 12, f"optimum {nominal.peak_amp:.4g}")
            if o.nominal is not None:
                x = o.params[key]
                ax.plot([x, x], [o.peak_amp, o.cost], "-", color=c, lw=2)
                _mark(ax, x, o.cost, "v", c, 8, f"robust optimum: {o.statistic} {o.cost:.4g}")
    ax.set_xlabel(LABELS_DESIGN.get(key, key))
    ax.set_ylabel(LABELS_DESIGN["peak_amp"])
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2 if len(results) > 3 else 1)
    ax.set_title(
        f"{study.name}: damper performance curve, band {study.omega[0]:g}-{study.omega[1]:g}", fontsize=10
    )
    fig.tight_layout()
    return _save(fig, folder, f"{study.name}_chart")


def _evaluations_figure(study, results, folder):
    import matplotlib.pyplot as plt

    runs = [r for r in results if r.optimum is not None]
    names = list(study.vary)
    n = len(runs)
    cols = min(n, 3)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    for ax, r in zip(axes.flat, runs):
        ev = r.optimum.evaluations
        ev = ev[(ev["sample"] == 0) & np.isfinite(ev["cost"])]
        if len(names) == 1:
            for j, (stage, g) in enumerate(ev.groupby("stage", sort=False)):
                ax.plot(g[names[0]], g["cost"], MARKERS[j % len(MARKERS)], ms=4, label=stage)
            ax.set_xlabel(LABELS_DESIGN.get(names[0], names[0]))
            ax.set_ylabel(r.optimum.statistic if r.optimum.robust else "peak")
        else:
            sc = ax.scatter(ev[names[0]], ev[names[1]], c=ev["cost"], s=10, cmap="viridis_r")
            fig.colorbar(sc, ax=ax, label=r.optimum.statistic)
            ax.set_xlabel(LABELS_DESIGN.get(names[0], names[0]))
            ax.set_ylabel(LABELS_DESIGN.get(names[1], names[1]))
        p = r.optimum.params
        ax.plot(
            *[[p[k]] for k in names[:2]],
            *([[r.optimum.cost]] if len(names) == 1 else []),
            "*",
            color="r",
            ms=12,
            mec="k",
            label="optimum",
        )
        ax.set_title(r.run.label, fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    fig.suptitle(f"{study.name}: every evaluation", fontsize=10)
    fig.tight_layout()
    return _save(fig, folder, f"{study.name}_evaluations")
