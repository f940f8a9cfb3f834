"""The plot: section of a study, checked against a table's columns before anything runs.

The study parser (input) checks a plot section here; plots.py (output) draws it. Neither layer
imports the other, and this module imports nothing of tfd-fast's physics.
"""

from __future__ import annotations

from tfd_fast.errors import PlotError  # noqa: F401 (re-export)

# the keys a plot: section may hold (README "Plots")
PLOT_KEYS = {
    "title",
    "x",
    "panels",
    "curves",
    "split",
    "where",
    "logy",
    "overlay",
    "sharey",
    "label",
    "difference",
    "fine",
    "units",
    "envelope",
    "cycles",
    "logx",
    "labels",
}


def _as_list(cols):
    return [] if cols is None else ([cols] if isinstance(cols, str) else list(cols))


def check_spec(spec, columns):
    """Raise PlotError (naming the key) if the plot section ``spec`` cannot be drawn from a
    table with these ``columns``."""
    unknown = set(spec) - PLOT_KEYS
    if unknown:
        raise PlotError(f"plot.{sorted(unknown)[0]}: unknown plot key; known: {sorted(PLOT_KEYS)}")
    for key in ("x", "split", "envelope"):
        if spec.get(key) is not None and spec[key] not in columns:
            raise PlotError(f"plot.{key}: no column {spec[key]!r} in the table")
    for col in _as_list(spec.get("curves")):
        if col not in columns:
            raise PlotError(f"plot.curves: no column {col!r} in the table")
    for col in spec.get("panels", []):
        if col not in columns:
            raise PlotError(f"plot.panels: no column {col!r} in the table")
    diff = spec.get("difference")
    if diff is not None and (not spec.get("split") or not isinstance(diff, list) or len(diff) != 2):
        raise PlotError("plot.difference: expected two values of the split column, [a, b], and a split")
    if spec.get("fine") not in (None, "branch"):
        raise PlotError("plot.fine: the only fine curve is 'branch' (harmonic-balance continuation)")
