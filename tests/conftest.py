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
