"""Figures from result tables only: the ``plot:`` section of the study that made a table says
what to draw, so a user's own study gets its figure without code.

    plot:
      title: "Fig. 11: tuned to omega_b"
      x: omega                       # x column
      panels: [amp, amp_tuner]       # one panel per y column
      curves: mu_n0                  # one curve per value of this column (the paper's markers)
      split: method                  # optional: same colour, first value with markers
      where: {sweep: up}             # optional filter: column -> value or list of values
      logy: false
      overlay:                       # optional: curves from other tables in the same folder
        - {table: fig12_1dof, label: "1 dof", where: {mu_n0: 1.0}, panels: [amp]}
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from .runner import table_metadata

# the paper's markers, in its order: diamond, square, triangle, circle, star, cross, ...
MARKERS = ["D", "s", "v", "o", "*", "x", "^", "<", ">", "P"]
LABELS = {"omega": r"excitation frequency $\omega$", "amp": r"blade amplitude $A$",
          "offset": r"blade offset $B$", "amp_tuner": r"tuner amplitude $A_d$",
          "offset_tuner": r"tuner offset", "amp_h1": r"first harmonic of $x$",
          "mu_n0": r"$\mu N_0$", "mu_gamma": r"$\mu\gamma$", "md": r"$M_d$", "kd1": r"$K_{d1}$",
          "kd": r"$K_d$", "t": r"time $t$", "x": r"blade $x$", "y": r"tuner $y$",
          "fn": r"joint force $f_n$", "e_friction": r"friction work per cycle",
          "stick_fraction": "share of the period stuck", "case": "case", "method": "method",
          "damping_ratio": r"damping ratio $\zeta = \xi / (2 \omega)$", "mode": "mode"}
PLOT_KEYS = {"title", "x", "panels", "curves", "split", "where", "logy", "overlay", "sharey",
             "logx", "labels"}


class PlotError(ValueError):
    """A plot section that cannot be drawn (names the key)."""


def _filter(df, where):
    for col, want in (where or {}).items():
        if col not in df:
            raise PlotError(f"plot.where: no column {col!r} in the table")
        want = want if isinstance(want, list) else [want]
        df = df[df[col].isin(want)]
    return df


def _label(col):
    return LABELS.get(col, col)


def _value(v):
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def check_spec(spec, columns):
    unknown = set(spec) - PLOT_KEYS
    if unknown:
        raise PlotError(f"plot.{sorted(unknown)[0]}: unknown plot key; known: {sorted(PLOT_KEYS)}")
    for key in ("x", "curves", "split"):
        if spec.get(key) is not None and spec[key] not in columns:
            raise PlotError(f"plot.{key}: no column {spec[key]!r} in the table")
    for col in spec.get("panels", []):
        if col not in columns:
            raise PlotError(f"plot.panels: no column {col!r} in the table")


def plot_table(table, out=None, formats=("png", "svg")):
    """Draw the figure of a table from its study's plot section; returns the files written.

    ``out``: a file path (its suffix picks the format) or None for <table folder>/figures/
    <study>.png and .svg.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import yaml

    table = Path(table)
    meta = table_metadata(table)
    study = yaml.safe_load(meta.get("study_text", "")) or {}
    spec = study.get("plot") or {}
    df = pd.read_parquet(table)
    spec = {"x": "omega", "panels": ["amp"] + (["amp_tuner"] if meta.get("model") == "tunable"
                                               and "amp_tuner" in df else []),
            "curves": "mu_n0" if "mu_n0" in df and df["mu_n0"].notna().any() else None,
            **spec}
    check_spec(spec, df.columns)
    df = _filter(df, spec.get("where"))
    panels = spec["panels"]
    fig, axes = plt.subplots(len(panels), 1, figsize=(6.4, 3.4 * len(panels)), squeeze=False,
                             sharex=True)
    curves = spec.get("curves")
    groups = [(None, df)] if not curves else list(df.groupby(curves, sort=True))
    split = spec.get("split")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, col in zip(axes[:, 0], panels):
        for i, (value, g) in enumerate(groups):
            colour, marker = colours[i % len(colours)], MARKERS[i % len(MARKERS)]
            parts = [(None, g)] if not split else list(g.groupby(split, sort=False))
            for j, (sval, sg) in enumerate(parts):
                sg = sg.sort_values(spec["x"])
                label = _label(curves) + " = " + _value(value) if curves else None
                if split:
                    label = f"{label}, {sval}" if label else str(sval)
                style = dict(color=colour, lw=1.2 if curves else 0.6)
                if j == 0 and curves:
                    style.update(marker=marker, ms=4, markevery=max(1, len(sg) // 25))
                else:
                    style.update(ls="--")
                ax.plot(sg[spec["x"]], sg[col], label=label, **style)
        for k, ov in enumerate(spec.get("overlay") or []):
            other = table.parent / f"{ov['table']}.parquet"
            if not other.exists():
                raise PlotError(f"plot.overlay: table {other} is missing: run studies/"
                                f"{ov['table']}.yaml first")
            if col not in ov.get("panels", [col]):
                continue
            odf = _filter(pd.read_parquet(other), ov.get("where")).sort_values(spec["x"])
            ax.plot(odf[spec["x"]], odf[col], color="k", lw=1.0, ls=[":", "-.", "--"][k % 3],
                    marker=MARKERS[(len(groups) + k) % len(MARKERS)], ms=3,
                    markevery=max(1, len(odf) // 25), label=ov.get("label", ov["table"]))
        ax.set_ylabel((spec.get("labels") or {}).get(col) or _label(col))
        if spec.get("logy"):
            ax.set_yscale("log")
        if spec.get("logx"):
            ax.set_xscale("log")
        ax.grid(True, alpha=0.3)
        if curves or split or spec.get("overlay"):
            ax.legend(fontsize=7, ncol=2 if len(groups) > 4 else 1)
    axes[-1, 0].set_xlabel((spec.get("labels") or {}).get(spec["x"]) or _label(spec["x"]))
    fig.suptitle(spec.get("title", meta.get("study", table.stem)), fontsize=10)
    fig.tight_layout()
    if out is None:
        folder = table.parent / "figures"
        folder.mkdir(parents=True, exist_ok=True)
        paths = [folder / f"{meta.get('study', table.stem)}.{fmt}" for fmt in formats]
    else:
        paths = [Path(out)]
        paths[0].parent.mkdir(parents=True, exist_ok=True)
    for path in paths:
        fig.savefig(path, dpi=110)
    plt.close(fig)
    return paths

