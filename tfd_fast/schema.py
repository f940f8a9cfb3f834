"""Every name tfd-fast shares between its layers, in one place: parameter names, output names,
statuses and their messages, solver defaults and limits, and the Parquet schemas of the tables.

The study parser (input), the solvers (steady.py, hbm.py, modes.py, their kernels) and the
output layers (runner.py, report.py, plots.py) all read these; adding an output column is an
edit here (and in the code that computes it), not in five lists. This module imports neither
numba nor the kernels, so the input and output layers can use it without loading the physics.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pyarrow as pa

# --- parameters: the paper's symbols (DESIGN section 1); omega is the line axis ------------------
PARAMS = {
    "one_dof": ("m", "c", "k", "f0", "kd", "mu_n0", "mu_gamma", "omega"),
    "tunable": ("m", "c", "k", "f0", "kd", "mu_n0", "mu_gamma", "md", "kd1", "omega"),
}
# every parameter column of a table (the tunable model's: a one-DOF row has null md, kd1)
PARAM_COLUMNS = PARAMS["tunable"]

# --- time integration (shooting): the kernel's result vector, in this order ----------------------
# _kernels/shooting.py takes its R_* indices from this tuple; steady.py reads them back
TI_RESULT = (
    "amp",
    "offset",
    "amp_h1",
    "phase",
    "e_input",
    "e_viscous",
    "e_friction",
    "stick_fraction",
    "always_stuck",
    "periods",
    "status",
    "residual",
    "steps",
    "floquet",
    "cache_misses",
    "cache_lookups",
)
# TI statuses, in the order of the kernel's status codes (code = index)
TI_STATUSES = ("ok", "not_converged", "diverged", "drift", "unstable", "energy_mismatch")
TI_MESSAGES = {
    "ok": "converged: period-map residual below tol",
    "not_converged": "period-map residual still above tol after max_periods periods",
    "diverged": "the response became non-finite",
    "drift": "a DOF without spring to ground (a tuner with kd1 = 0) runs away: no periodic steady state",
    "unstable": "a periodic solution, but it repels (largest |Floquet multiplier| > 1): "
    "a run from rest would not settle on it",
    "energy_mismatch": "the period map closes, but the work of the forcing does not match the "
    "dissipation: no genuine steady state (resonance without damping?)",
}
# a contact's state in a time history, in the order of the kernel's codes (_kernels/joint.py)
JOINT_STATES = ("stick", "slip_pos", "slip_neg", "open")
# a gap's states by the same codes (_kernels/joint.py GAP_*; code 0 is no state of a gap)
GAP_STATES = (None, "pressed_pos", "pressed_neg", "open")
# defaults of the solver settings (settings.TISettings, HBMSettings, ModeSettings check them)
DEFAULT_SOLVER = {"steps_per_period": 64, "tol": 1e-8, "max_periods": 2000, "warmup": 0}

# --- harmonic balance ---------------------------------------------------------------------------
DEFAULT_HBM = {"tol": 1e-8, "max_iter": 50, "condense": None, "stability": None}
# The most harmonics accepted. The dense Newton system grows as harmonics^3; measured per point
# (2-core Xeon, warm, one-DOF / tunable): 50 harmonics 0.03 s, 100: 0.56 / 0.70 s, 400: 3.9 /
# 8.5 s. Beyond 15 harmonics amp changes by < 3e-7 on the paper's systems (benchmarks hbm).
MAX_HARMONICS = 100
HBM_MESSAGES = {
    "ok": "converged: the last Newton step (the estimated state error) is below tol, relative "
    "to the response amplitude",
    "not_converged": "Newton on the harmonic balance did not converge from any start",
}

# --- nonlinear modes ----------------------------------------------------------------------------
DEFAULT_MODE = {"tol": 1e-8, "max_iter": 40}
MODE_MESSAGES = {
    "ok": "converged: the last Newton step (the estimated state error) is below tol, relative "
    "to the response amplitude (omega, xi: to their size)",
    "not_converged": "Newton did not converge at this amplitude (the curve may end or fold "
    "here, or the step from the last converged amplitude was too large)",
    "diverged": "the harmonic balance became non-finite",
}

# --- tables -------------------------------------------------------------------------------------
OUTPUT_FLOATS = (
    "amp",
    "offset",
    "amp_h1",
    "phase",
    "amp_tuner",
    "offset_tuner",
    "e_input",
    "e_viscous",
    "e_friction",
    "stick_fraction",
    "residual",
    "floquet",
)
# every table's last columns: how the point ended and why
VERDICT_COLUMNS = [("status", pa.string()), ("message", pa.string())]
SCHEMA = pa.schema(
    [(name, pa.string()) for name in ("study", "model", "method", "sweep", "case")]
    + [(name, pa.float64()) for name in PARAM_COLUMNS + OUTPUT_FLOATS]
    + [
        ("always_stuck", pa.bool_()),
        ("stable", pa.bool_()),
        ("converged", pa.bool_()),
        ("periods", pa.int64()),
        ("steps_per_period", pa.int64()),
        ("harmonics", pa.int64()),
        # hbm: every DOF's Fourier coefficients, DOF-major (SteadyState.coefficients); null for ti
        ("coefficients", pa.list_(pa.float64())),
    ]
    + VERDICT_COLUMNS
)

# time-history tables (a study with history:): one row per kept grid point
HISTORY_SCHEMA = pa.schema(
    [(name, pa.string()) for name in ("study", "model", "case")]
    + [(name, pa.float64()) for name in PARAM_COLUMNS + ("t", "x", "y", "fn")]
    + [("joint_state", pa.int64()), ("period", pa.int64())]
)

# nonlinear-mode tables (method mode): one row per amplitude of each line. amp is the prescribed
# first harmonic of the line's response DOF (the response column: blade by default, or tuner);
# amp_peak its half peak-to-peak; amp_blade, amp_tuner the blade's and the tuner's; peak_amp,
# peak_omega the forced peak (the response DOF's first harmonic) for the line's f0 synthesised
# from the whole curve (the same on every row of a line)
MODE_FLOATS = (
    "amp",
    "omega",
    "xi",
    "damping_ratio",
    "e_friction",
    "e_viscous",
    "stick_fraction",
    "amp_peak",
    "amp_blade",
    "amp_tuner",
    "peak_amp",
    "peak_omega",
    "residual",
)
MODE_SCHEMA = pa.schema(
    [(name, pa.string()) for name in ("study", "model", "method", "case")]
    + [(name, pa.float64()) for name in PARAM_COLUMNS[:-1]]
    + [("mode", pa.int64()), ("response", pa.string())]
    + [(name, pa.float64()) for name in MODE_FLOATS]
    + [
        ("always_stuck", pa.bool_()),
        ("converged", pa.bool_()),
        ("iterations", pa.int64()),
        ("harmonics", pa.int64()),
        # every DOF's Fourier coefficients, DOF-major (NonlinearMode.coefficients); null where
        # not converged
        ("coefficients", pa.list_(pa.float64())),
    ]
    + VERDICT_COLUMNS
)


def schema_for(study):
    """The table schema of a study: SCHEMA, plus for model structure its per-DOF and per-contact
    columns (structure_study.Layout)."""
    if study.source is None:
        return SCHEMA
    return pa.schema(list(SCHEMA) + [pa.field(n, t) for n, t in study.source.layout.fields()])


# ------------------------------------------------------------- the kernels' arrays, by name


# a contact's row of StructureArrays.contact_params: its law and its numbers. A Jenkins joint
# (tfd.Contact) fills kd, mu_n0, mu_gamma; a gap (tfd.Gap) its stiffness in C_KD, its gap in
# C_GAP. A 2D friction contact (tfd.Contact2D) is two rows, the tangential one and right after
# it the normal one: the tangential row a Jenkins joint whose limit follows the normal motion v
# (C_KD kt, C_MU_N0 mu n0, C_LIMIT_V mu kn: L = mu (n0 + kn v)), the normal row a gap on v
# (C_KD kn, C_GAP -n0 / kn) with the constant force C_OFFSET = -n0 (N - n0 acts, N = max(0, n0 +
# kn v)). _kernels/joint.py writes each law's physics once, on these rows.
LAW_JENKINS = 0
LAW_GAP = 1
LAW_GAP_TWO_SIDED = 2
LAW_2D_TANGENT = 3
LAW_2D_NORMAL = 4
C_KD, C_MU_N0, C_MU_GAMMA, C_LAW, C_GAP, C_LIMIT_V, C_OFFSET = 0, 1, 2, 3, 4, 5, 6
N_PARAMS = 7


def friction_rows(contact_params):
    """Which rows are Jenkins sliders (a tfd.Contact, or a 2D contact's tangential row), the rest
    being gaps (a tfd.Gap, or a 2D contact's normal row): their states are JOINT_STATES, they
    stick, slip and hold history."""
    return np.isin(np.asarray(contact_params)[:, C_LAW], (LAW_JENKINS, LAW_2D_TANGENT))


def partner_row(j, contact_params):
    """The row whose displacement is row j's v: the next for a 2D contact's tangential row,
    else j itself (_kernels/joint.partner, for Python callers)."""
    return j + 1 if contact_params[j, C_LAW] == LAW_2D_TANGENT else j


def jenkins_row(kd, mu_n0, mu_gamma=0.0):
    """The parameter row of a Jenkins joint (Structure.arrays, and tests that call a kernel)."""
    row = np.zeros(N_PARAMS)
    row[C_KD], row[C_MU_N0], row[C_MU_GAMMA], row[C_LAW] = kd, mu_n0, mu_gamma, LAW_JENKINS
    return row


def gap_row(k, gap, two_sided=False):
    """The parameter row of a gap (tfd.Gap)."""
    row = np.zeros(N_PARAMS)
    row[C_KD], row[C_GAP], row[C_LAW] = k, gap, LAW_GAP_TWO_SIDED if two_sided else LAW_GAP
    return row


def contact2d_rows(kt, kn, mu, n0):
    """The two parameter rows (tangential, normal) of a 2D friction contact (tfd.Contact2D)."""
    t, nrm = np.zeros(N_PARAMS), np.zeros(N_PARAMS)
    t[C_KD], t[C_MU_N0], t[C_LIMIT_V], t[C_LAW] = kt, mu * n0, mu * kn, LAW_2D_TANGENT
    nrm[C_KD], nrm[C_GAP], nrm[C_OFFSET], nrm[C_LAW] = kn, -n0 / kn, -n0, LAW_2D_NORMAL
    return t, nrm


class StructureArrays(NamedTuple):
    """What the kernels read (float64, C-contiguous): n DOFs, k contacts.

    M, C, K: n x n; force_re, force_im: the real and imaginary parts of ``force``
    (Re(force e^{i omega t}) = force_re cos(omega t) - force_im sin(omega t));
    W: k x n contact weights (u = W q); contact_params: k x N_PARAMS, a row per contact: its law and its
    numbers (_kernels/joint.py: columns kd, mu_n0, mu_gamma, law, gap).
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    force_re: np.ndarray
    force_im: np.ndarray
    W: np.ndarray
    contact_params: np.ndarray


class StepArrays(NamedTuple):
    """What the time-integration kernels read (float64, C-contiguous; solvers.packing makes
    it): M^-1 K, M^-1 C (n x n), M^-1 W^T (n x k), M^-1 force_re and M^-1 force_im (mfre,
    mfim), W (k x n), the contact parameters cp (k x N_PARAMS, as StructureArrays'), C, force_re and
    force_im (f_re, f_im), M and K (the stored energy of the energy check)."""

    MinvK: np.ndarray
    MinvC: np.ndarray
    MinvWT: np.ndarray
    mfre: np.ndarray
    mfim: np.ndarray
    W: np.ndarray
    cp: np.ndarray
    C: np.ndarray
    f_re: np.ndarray
    f_im: np.ndarray
    M: np.ndarray
    K: np.ndarray
