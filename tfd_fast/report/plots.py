"""Figures from result tables only: the ``plot:`` section of the study that made a table says
what to draw, so a user's own study gets its figure without code.

    plot:
      title: "Fig. 11: tuned to omega_b"
      x: omega                       # x column
      panels: [amp, amp_tuner]       # one panel per y column
      curves: mu_n0                  # one curve per value of this column (or a list of columns)
      label: "{} of K"               # optional: the legend entry of a curve, {} its value
      split: method                  # optional: same colour, first value with markers
      difference: [hbm, ti]          # optional (with split): a panel of hbm - ti per curve
      fine: branch                   # optional (hbm tables): the continuation curve of each
                                     # line drawn under the grid's markers
      where: {sweep: up}             # optional filter: column -> value or list of values
      logy: false
      units: dimensionless           # optional: said on every axis
      envelope: period               # optional (time histories): per-cycle extremes over the
      cycles: [1, 10, 200]           #   whole run, and these single cycles beside them
      overlay:                       # optional: curves from other tables in the same folder
        - {table: fig12_1dof, label: "1 dof", where: {mu_n0: 1.0}, panels: [amp]}

Without a plot section (or without ``curves``), every column that tells one omega line of the
table from another (method, sweep, case, any parameter axis) gets its own line. A drawn line never
joins points of different lines: where x repeats inside one, it is split by those columns.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from tfd_fast.run.table import table_metadata
from tfd_fast.schema import PARAM_COLUMNS
from tfd_fast.studies.plot_spec import PLOT_KEYS, PlotError, _as_list, check_spec  # noqa: F401 (re-export)

# the paper's markers, in its order: diamond, square, triangle, circle, star, cross, ...
MARKERS = ["D", "s", "v", "o", "*", "x", "^", "<", ">", "P"]
LABELS = {
    "omega": r"excitation frequency $\omega$",
    "amp": r"blade amplitude $A$",
    "offset": r"blade offset $B$",
    "amp_tuner": r"tuner amplitude $A_d$",
    "offset_tuner": r"tuner offset",
    "amp_h1": r"first harmonic of $x$",
    "mu_n0": r"$\mu N_0$",
    "mu_gamma": r"$\mu\gamma$",
    "md": r"$M_d$",
    "kd1": r"$K_{d1}$",
    "kd": r"$K_d$",
    "c": r"$C$",
    "t": r"time $t$",
    "x": r"blade $x$",
    "y": r"tuner $y$",
    "fn": r"joint force $f_n$",
    "e_friction": r"friction work per cycle",
    "stick_fraction": "share of the period stuck",
    "case": "case",
    "method": "method",
    "damping_ratio": r"damping ratio $\zeta = \xi / (2 \omega)$",
    "mode": "mode",
    "sweep": "sweep",
    "phase_in_cycle": r"time in the cycle $t/T$ (from its start)",
}
# a structure table's own columns (studies/structure.py Layout): the largest DOF amplitude, the
# force scale, and per DOF or contact <quantity>_<name>, said as "<quantity> at <name>"
LABELS.update(
    amp_max="largest DOF amplitude", amp_max_dof="DOF of the largest amplitude", force_scale="force scale"
)
PER_NAME = (
    ("e_friction_", "friction work per cycle"),
    # a gap's is the share it is pressed (studies/structure.py)
    ("stick_fraction_", "share of the period stuck (a gap: pressed)"),
    ("amp_", "amplitude"),
    ("offset_", "offset"),
    ("mu_n0_", r"$\mu N_0$"),
    ("mu_gamma_", r"$\mu\gamma$"),
    ("kd_", r"$K_d$"),
    ("gap_", "gap"),
    ("separated_fraction_", "share of the period separated"),
    ("n_mean_", r"mean normal force $N$"),
    ("n_amp_h1_", r"first harmonic of the normal force $N$"),
    ("kt_", r"$k_t$"),
    ("kn_", r"$k_n$"),
    ("n0_", r"preload $n_0$"),
    ("mu_", r"$\mu$"),
    ("k_", r"stiffness $k$"),
    ("fs_", r"slip force $f_s$"),
    ("chi_", r"$\chi$"),
    ("beta_", r"$\beta$"),
)
# the panels a structure study's plot adds by default for its contacts' laws (after amp): what
# each law has that the Jenkins joint has not
LAW_PANELS = {
    "contact2d": ("separated_fraction_{}", "n_mean_{}"),
    "gap": ("stick_fraction_{}",),
    "iwan": ("e_friction_{}",),
}
# columns that are names or counts: no unit is said on them
UNITLESS = {
    "case",
    "method",
    "sweep",
    "stick_fraction",
    "phase_in_cycle",
    "period",
    "damping_ratio",
    "mode",
    "amp_max_dof",
    "force_scale",
    "response",
}
# the columns that tell one omega line of a table from another
KEY_COLUMNS = ("method", "sweep", "case") + PARAM_COLUMNS[:-1]
DPI = 110


def _filter(df, where):
    for col, want in (where or {}).items():
        if col not in df:
            raise PlotError(f"plot.where: no column {col!r} in the table")
        want = want if isinstance(want, list) else [want]
        df = df[df[col].isin(want)]
    return df


def _label(col, units=None):
    """The axis or legend text of a column: its meaning, and its units where it has them."""
    text = LABELS.get(col)
    prefix = next((p for p, _ in PER_NAME if col.startswith(p)), None) if text is None else None
    if prefix is not None:
        text = f"{dict(PER_NAME)[prefix]} at {col[len(prefix) :]}"
    unitless = col in UNITLESS or prefix in (
        "stick_fraction_",
        "separated_fraction_",
        "mu_gamma_",
        "mu_",
        "chi_",
        "beta_",
    )
    text = text or col
    return f"{text} ({units})" if units and not unitless else text


def _value(v):
    if isinstance(v, float):
        return f"{v:g}"
    return str(v).strip()


def varying(df, x="omega"):
    """The key columns (omega too, unless it is the x axis) that take more than one value."""
    keys = KEY_COLUMNS + (("omega",) if x != "omega" else ())
    return [k for k in keys if k in df and df[k].nunique(dropna=True) > 1]


def _spec(meta, df):
    """The study's plot section over the defaults: one line per omega line of the table."""
    import yaml

    study = yaml.safe_load(meta.get("study_text", "")) or {}
    spec = dict(study.get("plot") or {})
    if "t" in df:
        default = {"x": "t", "panels": ["x"] + (["y"] if meta.get("model") == "tunable" else [])}
    else:
        default = {
            "x": "omega",
            "panels": ["amp"]
            + (["amp_tuner"] if meta.get("model") == "tunable" else [])
            + _law_panels(study, df),
        }
    if "curves" not in spec:
        default["curves"] = varying(_filter(df, spec.get("where")), spec.get("x", default["x"]))
        default["curves"] = default["curves"] or None
    return {**default, **spec}


def _law_panels(study, df):
    """The default panels of the study's contacts' laws (LAW_PANELS), those the table has."""
    out = []
    for c in study.get("contacts") or ():
        if isinstance(c, dict):
            for pattern in LAW_PANELS.get(c.get("law"), ()):
                col = pattern.format(c.get("name"))
                if col in df and col not in out:
                    out.append(col)
    return out


def _lines(g, x, keys):
    """g cut into lines along x: by the key columns that vary inside it (never a zig-zag)."""
    split = [k for k in varying(g, x) if k not in keys] if g[x].duplicated().any() else []
    parts = [g] if not split else [sg for _, sg in g.groupby(split, dropna=False, sort=True)]
    return [p.sort_values(x) for p in parts]


def _groups(df, curves):
    cols = _as_list(curves)
    if not cols:
        return [(None, df)]
    key = cols[0] if len(cols) == 1 else cols
    return list(df.groupby(key, sort=True, dropna=False))


def _curve_label(spec, value):
    cols = _as_list(spec.get("curves"))
    if not cols:
        return None
    values = value if isinstance(value, tuple) else (value,)
    if spec.get("label"):
        return spec["label"].replace("{}", ", ".join(_value(v) for v in values))
    return ", ".join(_value(v) if c == "case" else f"{_label(c)} = {_value(v)}" for c, v in zip(cols, values))


def _style(i):
    import matplotlib.pyplot as plt

    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    return colours[i % len(colours)], MARKERS[i % len(MARKERS)]


def _branch_lines(fine, spec, value):
    """The continuation curve(s) of one curve value, in arc-length order (folds kept)."""
    cols = _as_list(spec.get("curves"))
    f = fine
    for c, v in zip(cols, value if isinstance(value, tuple) else (value,)):
        f = f[f[c].isna()] if pd.isna(v) else f[f[c] == v]
    rest = [k for k in varying(f, spec["x"]) if k not in cols]
    parts = [f] if not rest else [g for _, g in f.groupby(rest, dropna=False, sort=True)]
    return [p.sort_values("point") for p in parts]


def _draw_curves(ax, groups, spec, col, fine):
    x, split = spec["x"], spec.get("split")
    used = _as_list(spec.get("curves")) + _as_list(split)
    for i, (value, g) in enumerate(groups):
        colour, marker = _style(i)
        label = _curve_label(spec, value)
        parts = [(None, g)] if not split else list(g.groupby(split, sort=False))
        for j, (sval, sg) in enumerate(parts):
            if sg[col].isna().all():  # the column does not apply here (a case without a tuner)
                continue
            lab = label if not split else (f"{label}, {sval}" if label else str(sval))
            for k, line in enumerate(_lines(sg, x, used)):
                style = dict(
                    color=colour, lw=1.2 if label else 0.8, label=lab if k == 0 and fine is None else None
                )
                if fine is not None:  # the grid's points, on the continuation curve
                    style.update(ls="none", marker=marker, ms=4)
                elif j == 0 and label is not None:
                    style.update(marker=marker, ms=4, markevery=max(1, len(line) // 25))
                elif split:
                    style.update(ls="--")
                ax.plot(line[x], line[col], **style)
        if fine is not None:
            for line in _branch_lines(fine, spec, value):
                ax.plot(line[x], line[col], color=colour, lw=1.0)
            ax.plot([], [], color=colour, lw=1.0, marker=marker, ms=4, label=label)


# curves closer than this share of the panel's largest value lie on one another
COINCIDE_RTOL = 1e-3


def _say_coincident(ax, groups, spec, col):
    """Where every curve of the panel lies on the others (the same x values, y within
    COINCIDE_RTOL of the largest), a line says so: otherwise only the last drawn shows."""
    if len(groups) < 2:
        return
    x = spec["x"]
    ys = [g.sort_values(x)[[x, col]].dropna() for _, g in groups]
    if any(len(y) != len(ys[0]) or not np.array_equal(y[x].to_numpy(), ys[0][x].to_numpy()) for y in ys):
        return
    values = np.array([y[col].to_numpy() for y in ys])
    big = np.max(np.abs(values), initial=0.0)
    spread = float(np.max(values.max(axis=0) - values.min(axis=0), initial=0.0))
    if big > 0 and spread <= COINCIDE_RTOL * big:
        ax.text(
            0.99,
            0.02,
            f"the {len(groups)} curves coincide (within {spread / big:.1g} of the largest value)",
            transform=ax.transAxes,
            fontsize=7,
            ha="right",
            va="bottom",
        )


# a legend of more entries than this would bury the curves: the panel says how many there are
MAX_LEGEND_ENTRIES = 16


def _legend(ax, n_groups):
    """The panel's legend, or, past MAX_LEGEND_ENTRIES, a line saying how many curves it has."""
    n = len(ax.get_legend_handles_labels()[1])
    if n > MAX_LEGEND_ENTRIES:
        ax.text(
            0.01,
            0.98,
            f"{n} curves, too many to name (plot: where: or curves: select fewer)",
            transform=ax.transAxes,
            fontsize=7,
            va="top",
        )
    elif n:
        ax.legend(fontsize=7, ncol=2 if n_groups > 4 else 1)


def _draw_difference(ax, groups, spec, col):
    """One curve per group of (col at split value a) - (col at split value b), same x."""
    (a, b), split, x = spec["difference"], spec["split"], spec["x"]
    for i, (value, g) in enumerate(groups):
        colour, marker = _style(i)
        keys = [x] + [k for k in varying(g, x) if k not in _as_list(spec.get("curves")) + [split]]
        both = g[g[split] == a].merge(g[g[split] == b], on=keys, suffixes=("_a", "_b"))
        for k, line in enumerate(_lines(both, x, keys)):
            ax.plot(
                line[x],
                line[col + "_a"] - line[col + "_b"],
                color=colour,
                lw=1.0,
                marker=marker,
                ms=3,
                markevery=max(1, len(line) // 25),
            )
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel(f"{a} $-$ {b}:\n{_label(col, spec.get('units'))}", fontsize=9)


def _draw_overlays(ax, table, spec, col, n_groups):
    for k, ov in enumerate(spec.get("overlay") or []):
        other = table.parent / f"{ov['table']}.parquet"
        if not other.exists():
            raise PlotError(f"plot.overlay: table {other} is missing: run studies/{ov['table']}.yaml first")
        if col not in ov.get("panels", [col]):
            continue
        odf = _filter(pd.read_parquet(other), ov.get("where")).sort_values(spec["x"])
        ax.plot(
            odf[spec["x"]],
            odf[col],
            color="k",
            lw=1.0,
            ls=[":", "-.", "--"][k % 3],
            marker=MARKERS[(n_groups + k) % len(MARKERS)],
            ms=3,
            markevery=max(1, len(odf) // 25),
            label=ov.get("label", ov["table"]),
        )


def _log_axis(ax):
    """Log y axis with plain decade labels (0.1, 1, 10: no mathtext, a third cheaper to draw)."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    ax.set_yscale("log")
    ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    ax.yaxis.set_minor_formatter(NullFormatter())


def _curves_figure(table, df, spec):
    import matplotlib.pyplot as plt

    panels, units = spec["panels"], spec.get("units")
    rows = [(c, "curves") for c in panels]
    rows += [(c, "difference") for c in panels] if spec.get("difference") else []
    heights = [3.4 if kind == "curves" else 2.1 for _, kind in rows]
    fig, axes = plt.subplots(
        len(rows),
        1,
        figsize=(6.4, sum(heights)),
        squeeze=False,
        sharex=True,
        gridspec_kw={"height_ratios": heights},
    )
    groups = _groups(df, spec.get("curves"))
    fine = None
    if spec.get("fine"):
        from tfd_fast.report.peaks import branch_table

        fine = _filter(branch_table(table), spec.get("where"))
    for ax, (col, kind) in zip(axes[:, 0], rows):
        if kind == "difference":
            _draw_difference(ax, groups, spec, col)
        else:
            _draw_curves(ax, groups, spec, col, fine)
            _say_coincident(ax, groups, spec, col)
            _draw_overlays(ax, table, spec, col, len(groups))
            ax.set_ylabel((spec.get("labels") or {}).get(col) or _label(col, units))
            if spec.get("logy"):
                _log_axis(ax)
            if spec.get("logx"):
                ax.set_xscale("log")
            _legend(ax, len(groups))
        ax.grid(True, alpha=0.3)
    axes[-1, 0].set_xlabel((spec.get("labels") or {}).get(spec["x"]) or _label(spec["x"], units))
    return fig


def _history_figure(df, spec):
    """Time histories: per-cycle extremes over the whole run (left), single cycles (right)."""
    import matplotlib.pyplot as plt

    x, by, units = spec["x"], spec["envelope"], spec.get("units")
    panels, cycles = spec["panels"], list(spec.get("cycles") or [])
    fig, axes = plt.subplots(
        len(panels),
        2,
        figsize=(10.0, 3.2 * len(panels)),
        squeeze=False,
        sharex="col",
        gridspec_kw={"width_ratios": [1.7, 1.0]},
    )
    runs = _groups(df, spec.get("curves"))
    cmap = plt.get_cmap("viridis")
    for row, col in enumerate(panels):
        env, one = axes[row]
        for i, (value, g) in enumerate(runs):
            colour, _ = _style(i)
            per = g.groupby(by).agg(t0=(x, "min"), t1=(x, "max"), lo=(col, "min"), hi=(col, "max"))
            env.fill_between(per.t0, per.lo, per.hi, step="post", color=colour, alpha=0.3, lw=0)
            for edge in ("lo", "hi"):
                env.plot(
                    per.t0,
                    per[edge],
                    drawstyle="steps-post",
                    color=colour,
                    lw=0.8,
                    label=(_curve_label(spec, value) or "extremes per cycle") if edge == "hi" else None,
                )
            period = 2 * math.pi / float(g.omega.iloc[0])
            for k, n in enumerate(cycles):
                shade = cmap(k / max(len(cycles) - 1, 1) * 0.85)
                c = g[g[by] == n - 1].sort_values(x)
                if not len(c):
                    continue
                env.axvspan(per.t0[n - 1], per.t1[n - 1], color=shade, alpha=0.7, lw=0)
                one.plot(
                    (c[x] - c[x].iloc[0]) / period,
                    c[col],
                    color=shade,
                    lw=1.2,
                    ls=["-", "--", ":"][i % 3],
                    label=f"cycle {n}" if i == 0 else None,
                )
        env.set_ylabel(_label(col, units))
        for ax in (env, one):
            ax.grid(True, alpha=0.3)
        if cycles:
            one.legend(fontsize=7)
    axes[0, 0].set_title("extremes of each cycle, whole run (shaded: the cycles at right)", fontsize=9)
    axes[0, 1].set_title("single cycles", fontsize=9)
    axes[-1, 0].set_xlabel(_label(x, units))
    axes[-1, 1].set_xlabel(_label("phase_in_cycle"))
    return fig


def figure(table):
    """The matplotlib Figure of a table, drawn from its study's plot section."""
    import matplotlib

    matplotlib.use("Agg")
    table = Path(table)
    meta = table_metadata(table)
    df = pd.read_parquet(table)
    spec = _spec(meta, df)
    check_spec(spec, df.columns)
    df = _filter(df, spec.get("where"))
    fig = _history_figure(df, spec) if spec.get("envelope") else _curves_figure(table, df, spec)
    fig.suptitle(spec.get("title", meta.get("study", table.stem)), fontsize=10)
    _margins(fig, top=0.75 if spec.get("envelope") else 0.45)
    return fig


def _margins(fig, top):
    """Fixed margins in inches (tight_layout would cost a third of the drawing time): room for
    two-line y labels at left, the x label below, the title (and panel titles) above."""
    w, h = fig.get_size_inches()
    rows = fig.axes[0].get_gridspec().nrows
    fig.subplots_adjust(
        left=1.05 / w,
        right=1 - 0.15 / w,
        bottom=0.55 / h,
        top=1 - top / h,
        hspace=0.25 * rows / max(h - 1.05 - 0.25 * rows, 1.0),
        wspace=0.6 / w * 2,
    )


def plot_table(table, out=None, formats=("png", "svg")):
    """Draw the figure of a table from its study's plot section; returns the files written.

    ``out``: a file path (its suffix picks the format) or None for <table folder>/figures/
    <study>.png and .svg.
    """
    import matplotlib.pyplot as plt

    table = Path(table)
    fig = figure(table)
    if out is None:
        folder = table.parent / "figures"
        folder.mkdir(parents=True, exist_ok=True)
        name = table_metadata(table).get("study", table.stem)
        paths = [folder / f"{name}.{fmt}" for fmt in formats]
    else:
        paths = [Path(out)]
        paths[0].parent.mkdir(parents=True, exist_ok=True)
    for path in paths:
        fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return paths
