"""A model as the kernels read it: packed once per model, held by the model (issue 23).

Every solver turns its model (a Structure, or one of the paper's models through
``to_structure()``) into arrays here and nowhere else. The pack is computed on first use and
kept on the model object itself (models are immutable: their arrays are read-only), so a model
that the user drops takes its pack with it: no cache keeps a user's model alive. A pickled model
(to a worker) travels without its pack and packs anew there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.linalg

from tfd_fast._kernels.stepper import acc_layout, cache_slots
from tfd_fast.errors import ParameterError
from tfd_fast.schema import C_LIMIT_V, StepArrays, StructureArrays
from tfd_fast.system.model import OneDof, Tunable
from tfd_fast.system.structure import Structure

# a rigid-body mode is an eigenvector of K with an eigenvalue below this share of the largest
RIGID_RTOL = 1e-12
# contact-state combinations are coded in an int64 as sum_j mode_j 4^j
MAX_CONTACTS = 31
# a static stiffness eigenvalue below this fraction of the largest is a neutral direction (HBM)
NEUTRAL_RTOL = 1e-9
# the attribute of a model that holds its pack
_ATTRIBUTE = "_packed"


@dataclass(frozen=True)
class TIArrays:
    """The model as the time-integration kernels read it: ks (the structure's arrays, see
    _kernel_arrays), the response DOF, the rigid-body directions, the fastest rate (1/time) of
    any contact-state combination, the size of the step-matrix table and the accumulator layout
    (stepper.acc_layout: qmax, qmin, efric, tstick, ntrans, size), taken once."""

    structure: Structure
    ks: tuple
    resp: int
    rigid: np.ndarray
    rate: float
    slots: int
    tuner: bool
    layout: tuple

    @property
    def n(self):
        return self.structure.ndof

    @property
    def k(self):
        return len(self.structure.contacts)


class Packed:
    """One model's arrays for every solver, each part computed on first use.

    structure: the model as a Structure; tuner: the model is the paper's Tunable (DOF 1 is its
    tuner); arrays: Structure.arrays() as float64 C-contiguous arrays (what the HBM and mode
    kernels read); load_scale: the largest load amplitude (the HBM residual's scale); free: the
    static stiffness is singular (a DOF without a spring to ground); ti: TIArrays.
    """

    def __init__(self, structure, tuner):
        self.structure, self.tuner = structure, tuner

    @cached_property
    def arrays(self):
        return StructureArrays(*(np.ascontiguousarray(a, dtype=float) for a in self.structure.arrays()))

    @cached_property
    def load_scale(self):
        return float(np.max(np.abs(self.structure.force), initial=0.0)) + 1e-300

    @cached_property
    def free(self):
        eig = np.linalg.eigvalsh(self.arrays[2])
        return bool(eig[0] <= NEUTRAL_RTOL * max(eig[-1], 1e-300))

    @cached_property
    def ti(self) -> TIArrays:
        structure = self.structure
        n, k = structure.ndof, len(structure.contacts)
        if k > MAX_CONTACTS:
            raise ParameterError(
                "contacts", f"time integration handles up to {MAX_CONTACTS} contacts, got {k}"
            )
        a = structure.arrays()
        return TIArrays(
            structure,
            _kernel_arrays(a),
            structure.response,
            _rigid_directions(a),
            _fastest_rate(a),
            cache_slots(n, k),
            self.tuner,
            tuple(int(i) for i in acc_layout(n, k)),
        )


def packed(model) -> Packed:
    """The pack of ``model`` (a Structure, OneDof or Tunable), made on first use and held by
    the model; TypeError for anything else."""
    pk = getattr(model, _ATTRIBUTE, None)
    if pk is None:
        if not isinstance(model, (OneDof, Tunable, Structure)):
            raise TypeError(f"model must be a Structure, OneDof or Tunable, got {type(model).__name__}")
        structure = model if isinstance(model, Structure) else model.to_structure()
        pk = Packed(structure, isinstance(model, Tunable))
        object.__setattr__(model, _ATTRIBUTE, pk)  # the models are frozen dataclasses
    return pk


def structure_of(model) -> Structure:
    """``model`` as a Structure (the paper's models through to_structure(), packed once)."""
    return packed(model).structure


def _kernel_arrays(a):
    """schema.StepArrays: what the time-integration kernels read, all float64 and
    C-contiguous."""
    Minv = np.linalg.inv(a.M)
    arrays = (
        Minv @ a.K,
        Minv @ a.C,
        Minv @ a.W.T,
        Minv @ a.force_re,
        Minv @ a.force_im,
        a.W,
        a.contact_params,
        a.C,
        a.force_re,
        a.force_im,
        a.M,
        a.K,
    )
    # fresh writable copies: a read-only array would be another numba type (another compile)
    return StepArrays(*(np.array(x, dtype=np.float64, order="C") for x in arrays))


def _rigid_directions(a):
    """Orthonormal rigid-body directions of K in the unknowns (q, v, s): (phi, 0, W phi)."""
    n, k = a.M.shape[0], a.W.shape[0]
    lam, vec = np.linalg.eigh(a.K)
    null = vec[:, lam <= RIGID_RTOL * max(abs(lam).max(), 1e-300)]
    dirs = np.zeros((null.shape[1], 2 * n + k))
    dirs[:, :n] = null.T
    dirs[:, 2 * n :] = (a.W @ null).T
    if len(dirs):
        dirs = np.linalg.qr(dirs.T)[0].T
    return np.ascontiguousarray(dirs)


def _fastest_rate(a):
    """An upper bound of the fastest rate in any contact-state combination: the highest
    frequency with every contact stuck (the stiffest case) or the fastest viscous decay."""
    kd = a.contact_params[:, 0]
    K_stuck = a.K + (a.W.T * kd) @ a.W
    lv = a.contact_params[:, C_LIMIT_V]
    for j in np.flatnonzero(lv):
        # a 2D tangential row's slip force +-mu kn v along w_t: a non-symmetric term whose size
        # mu kn (w_t w_t^T + w_n w_n^T) / 2 bounds
        K_stuck = K_stuck + 0.5 * abs(lv[j]) * (np.outer(a.W[j], a.W[j]) + np.outer(a.W[j + 1], a.W[j + 1]))
    lam_k = scipy.linalg.eigh(K_stuck, a.M, eigvals_only=True)[-1]
    lam_c = scipy.linalg.eigh(a.C, a.M, eigvals_only=True)[-1]
    return float(max(math.sqrt(max(lam_k, 0.0)), lam_c))
