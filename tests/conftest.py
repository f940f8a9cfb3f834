"""Shared models (the paper's systems: Figs. 4-7 one-DOF, Fig. 11 tunable) and study helpers."""

import textwrap

import pandas as pd
import pytest

import tfd_fast as tfd

FIG4 = dict(m=1.0, c=0.01, k=0.9, f0=1.0, kd=0.1)
FIG11 = dict(m=1.0, c=0.1, k=0.9, f0=1.0, kd=0.05, kd1=0.05, md=0.111, mu_gamma=0.01)


def one_dof(**kw):
    return tfd.OneDof(**{**FIG4, "mu_n0": 1.0, "mu_gamma": 0.1, **kw})


def tunable(**kw):
    return tfd.Tunable(**{**FIG11, "mu_n0": 1.0, **kw})


@pytest.fixture
def fig4():
    return one_dof


@pytest.fixture
def fig11():
    return tunable


# the columns that identify a row of a paper-model table
TABLE_KEYS = ["method", "sweep", "mu_n0", "mu_gamma", "omega"]


def write(path, text, name="s.yaml"):
    """A study file with the dedented ``text``: at ``path``, or ``path / name`` if ``path`` is a
    folder (pytest's tmp_path)."""
    if path.is_dir():
        path = path / name
    path.write_text(textwrap.dedent(text))
    return path


def table(path):
    """A paper-model table read back, in a fixed row order (TABLE_KEYS)."""
    return pd.read_parquet(path).sort_values(TABLE_KEYS).reset_index(drop=True)


def assert_drawn_from(fig, values, min_lines=1, what="", derived=lambda ax: False):
    """Check a figure through its matplotlib objects (issue 24: not by its file's size): it has
    at least ``min_lines`` drawn lines (or scatters) of two or more finite points, labelled
    axes, and the points drawn are ``values`` (a table's numbers), to rounding: a figure drawn
    from the wrong column or with no data fails. Axes for which
    ``derived(ax)`` is true (a panel of differences) are checked for data, not for its source."""
    import numpy as np

    values = np.asarray(values, dtype=float).ravel()
    known = np.concatenate(([-np.inf], np.unique(values[np.isfinite(values)]), [np.inf]))
    lines = 0
    for ax in fig.axes:
        # lines, and the points of a scatter, of two or more finite points
        drawn = [(ln.get_label(), np.asarray(ln.get_ydata(), float)) for ln in ax.get_lines()]
        drawn += [
            (c.get_label(), np.asarray(c.get_offsets(), float).reshape(-1, 2)[:, 1]) for c in ax.collections
        ]
        drawn = [(label, y[np.isfinite(y)]) for label, y in drawn if np.isfinite(y).sum() >= 2]
        if not drawn:
            continue
        if derived(ax):
            lines += len(drawn)
            continue
        for label, y in drawn:
            i = np.searchsorted(known, y)
            nearest = np.minimum(abs(known[i] - y), abs(known[i - 1] - y))
            assert np.all(nearest <= 1e-12 * np.maximum(abs(y), 1e-300)), (what, ax.get_title(), label)
            lines += 1
    assert lines >= min_lines, f"{lines} lines drawn"
    assert any(ax.get_xlabel() for ax in fig.axes) and any(ax.get_ylabel() for ax in fig.axes), "no labels"
