"""The user's own structure: any linear structure with any number of Jenkins contacts (DESIGN 7).

    M q'' + C q' + K q + sum_j w_j fn_j = Re(force * exp(i omega t))
    u_j = w_j . q,  fn_j the Jenkins joint force of contact j (DESIGN section 2, per contact)

``Structure`` holds the matrices and the contacts and checks them once, here; every kernel reads
the packed arrays of ``Structure.arrays()`` and nothing else. The paper's models are Structures
too: ``OneDof(...).to_structure()`` and ``Tunable(...).to_structure()`` (model.py).
Units are any consistent set, as for the paper's models.
"""

from __future__ import annotations

import math
from dataclasses import KW_ONLY, dataclass, field, replace
from pathlib import Path
from typing import ClassVar

import numpy as np

from tfd_fast.errors import ParameterError, ParameterTypeError, is_integer, is_real, suggest
from tfd_fast.schema import C_LAW, LAW_2D_NORMAL, LAW_2D_TANGENT, N_PARAMS, StructureArrays, jenkins_row

# relative tolerance of the symmetry and semi-definiteness checks: a reduced FE model written to
# a file in single precision is symmetric to about 1e-7 of its largest entry
SYMMETRY_RTOL = 1e-6
# M is positive definite where its smallest eigenvalue is above this share of its largest entry:
# far above the eigensolver's rounding (n eps of the scale), far below a real model's spread (an
# FE beam's rotary inertias in SI: 7.5e-8 of its largest entry at 40 elements, refused by
# SYMMETRY_RTOL before); a massless DOF's zero eigenvalue stays refused
DEFINITE_RTOL = 1e-12
MATRIX_NAMES = ("M", "K", "C", "force")
# a contact's parameters, each settable per contact as "<contact>.<field>"
CONTACT_FIELDS = ("kd", "mu_n0", "mu_gamma")
# "all.<field>" (or the bare "<field>") sets the field of every contact
ALL_CONTACTS = "all"


def contact_changes(contact_names, values, fields=None):
    """The one ``<contact>.<field>`` rule of studies, design parameters and scatter: each key
    of ``values`` is ``<contact>.<field>`` (that contact), ``all.<field>`` or a bare
    ``<field>`` (every contact that has the field); a named contact wins over ``all`` and the
    bare field, whatever the order. Keys that are no contact field are left out. ``fields``:
    {contact: its fields} (default: every contact a Jenkins contact, CONTACT_FIELDS; a gap's
    are Gap.FIELDS). Returns {contact: {field: key}}, the key that sets each field;
    ParameterError naming the known contacts for an unknown one, or the contact's fields for a
    field it lacks."""
    names = tuple(contact_names)
    fields = {name: CONTACT_FIELDS for name in names} if fields is None else fields
    known = set(CONTACT_FIELDS).union(*fields.values())
    changes = {name: {} for name in names}
    keys = [(key, *key.rpartition(".")[::2]) for key in values if key.rpartition(".")[2] in known]
    # every contact's keys first, then the named ones, which so overwrite them
    for key, contact, part in sorted(keys, key=lambda k: k[1] not in ("", ALL_CONTACTS)):
        if contact in ("", ALL_CONTACTS):
            for name in names:
                if part in fields[name]:
                    changes[name][part] = key
        elif contact not in names:
            raise unknown_contact(key, contact, names)
        elif part not in fields[contact]:
            raise ParameterError(
                key, f"{contact} has no field {part}: its fields are {', '.join(fields[contact])}"
            )
        else:
            changes[contact][part] = key
    return changes


def unknown_contact(key, contact, names):
    """The ParameterError (named ``key``) for a contact name that is none of ``names``."""
    return ParameterError(
        key,
        f"no contact named {contact!r}; the contacts are "
        + (", ".join(names) or "none")
        + suggest(contact, names),
    )


def _number(name, value):
    if not is_real(value):
        raise ParameterTypeError(name, f"{name} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ParameterError(name, f"{name} must be finite, got {value!r}")
    return float(value)


def _frozen(a):
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a


def check_placement(element):
    """Check where a contact element acts (exactly one of its w, dof, dofs) and its name, and
    freeze its weight vector: one check for every law (tfd.Contact, tfd.Gap)."""
    given = [x is not None for x in (element.w, element.dof, element.dofs)]
    if sum(given) != 1:
        raise ParameterError("w", "a contact needs exactly one of w, dof, dofs")
    if element.w is not None:
        w = np.asarray(element.w)
        if w.ndim == 2 and 1 in w.shape:  # a column or row of a file (MATLAB's W(:, j))
            w = w.reshape(-1)
        if w.dtype.kind not in "biuf":
            raise ParameterTypeError("w", f"contact weight w must be numbers, got dtype {w.dtype}")
        object.__setattr__(element, "w", _frozen(w.astype(float)))
    if element.dofs is not None:
        i, j = element.dofs
        if i == j:
            raise ParameterError("dofs", f"dofs must name two different DOFs, got {element.dofs}")
        object.__setattr__(element, "dofs", (int(i), int(j)))
    if element.name is not None and not isinstance(element.name, str):
        raise ParameterTypeError("name", f"a contact name must be a string, got {element.name!r}")


def placement_weights(element, n):
    """The weight vector w (length n) with u = w . q of a contact element."""
    if element.w is not None:
        if element.w.shape != (n,):
            raise ParameterError("w", f"contact weight w must have length {n}, got shape {element.w.shape}")
        if not np.all(np.isfinite(element.w)) or not np.any(element.w):
            raise ParameterError("w", "contact weight w must be finite and not all zero")
        return np.array(element.w)
    w = np.zeros(n)
    for key, i, sign in (
        [("dof", element.dof, 1.0)]
        if element.dof is not None
        else [("dofs", element.dofs[0], 1.0), ("dofs", element.dofs[1], -1.0)]
    ):
        if not (isinstance(i, (int, np.integer)) and 0 <= i < n):
            raise ParameterError(key, f"contact {key} {i!r} is not a DOF index in 0..{n - 1}")
        w[i] = sign
    return w


@dataclass(frozen=True, eq=False)
class Contact:
    """One Jenkins friction contact: spring ``kd`` in series with a Coulomb slider (DESIGN 2).

    kd       : joint (contact) stiffness, > 0.
    mu_n0    : friction limit at zero joint displacement (mu N0); negative means open at rest.
    mu_gamma : coupling of the friction limit to the joint displacement, |mu_gamma| < 1.
    Where it acts, exactly one of:
    w        : weight vector, u = w . q (length n);
    dof      : i, meaning w = e_i (a contact to ground);
    dofs     : (i, j), meaning w = e_i - e_j (a contact between two DOFs).
    name     : the contact's name in results and columns (default ``c<index>``).
    """

    FIELDS: ClassVar[tuple] = CONTACT_FIELDS  # what <contact>.<field> may set

    kd: float
    mu_n0: float
    mu_gamma: float = 0.0
    w: np.ndarray | None = None
    dof: int | None = None
    dofs: tuple[int, int] | None = None
    name: str | None = None

    def __post_init__(self):
        for pname in ("kd", "mu_n0", "mu_gamma"):
            object.__setattr__(self, pname, _number(pname, getattr(self, pname)))
        if self.kd <= 0:
            raise ParameterError("kd", f"kd must be > 0, got {self.kd!r}")
        if abs(self.mu_gamma) >= 1:
            raise ParameterError(
                "mu_gamma", f"|mu_gamma| must be < 1 (the slip law degenerates), got {self.mu_gamma!r}"
            )
        check_placement(self)

    def weights(self, n: int) -> np.ndarray:
        """The weight vector w (length n) with u = w . q."""
        return placement_weights(self, n)

    def params_row(self) -> np.ndarray:
        """The contact's row of StructureArrays.contact_params (_kernels/joint.py)."""
        return jenkins_row(self.kd, self.mu_n0, self.mu_gamma)


def _response_index(response, names):
    """The response of ``response``: a DOF index, a DOF name, a selection vector that picks one
    DOF with weight 1 (a file's T_tip), or else a weight vector (returned as a float array: the
    response is the weighted sum of the DOFs, see _in_response_coordinates)."""
    n = len(names)
    if isinstance(response, str):
        if response not in names:
            raise ParameterError(
                "response",
                f"response {response!r} is not a DOF name; the DOFs are "
                + ", ".join(names)
                + suggest(response, names),
            )
        return names.index(response)
    if not isinstance(response, (bool, int, np.integer)) and np.ndim(response) >= 1:
        if np.iscomplexobj(response):
            raise ParameterTypeError("response", "a response vector must be real weights, got complex ones")
        try:
            t = np.asarray(response, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ParameterTypeError("response", "a response vector must be real numbers") from None
        if t.shape != (n,):
            raise ParameterError(
                "response",
                f"a response vector must have {n} weights, one a DOF, got shape {np.shape(response)}",
            )
        if not np.all(np.isfinite(t)) or not np.any(t):
            raise ParameterError("response", "a response vector's weights must be finite and not all zero")
        picked = np.flatnonzero(t)
        if len(picked) == 1 and t[picked[0]] == 1.0:
            return int(picked[0])
        return t
    return response


# the name of the coordinate that a weighted response replaces (see _in_response_coordinates)
RESPONSE_DOF_NAME = "response"
# the largest weight of a response vector, |T_r|, within this factor of 1: the coordinate y
# replaces q_r in the model, and a y in other units than q_r (T_r = 1e6: micrometres of a model
# in metres) would make the model's rows of such different size that the solvers' tests
# relative to its largest entries (singular pivots, neutral directions) misread it (seen from
# 1e4 on: a false neutral direction in HBM, 7e-8 errors in TI)
RESPONSE_WEIGHT_RANGE = 1e3


def _in_response_coordinates(T, M, C, K, force, contacts, names):
    """The model in coordinates p in which the response y = T . q is one of them: p = q but for
    the DOF r of the largest |T_r|, which becomes y (q = S p; S is the identity but for its row
    r, which gives q_r = (y - sum_{j != r} T_j q_j) / T_r, entries of size <= 1 / |T_r|).

    The same motion in other coordinates: M, C, K -> S^T (.) S, force -> S^T force, each
    contact's w -> w S, so every energy, contact force and slip is unchanged, and the response
    DOF r is y itself: its amplitude, extremes and harmonics are those of the weighted sum,
    exact in every solver. Returns (M, C, K, force, contacts, names, r); names[r] becomes
    RESPONSE_DOF_NAME."""
    n = len(T)
    r = int(np.argmax(np.abs(T)))
    if RESPONSE_DOF_NAME in names:
        raise ParameterError(
            "response",
            f"a DOF is named {RESPONSE_DOF_NAME!r}: the model is in the coordinates of a weighted "
            "response already; give the weights over the DOFs of the matrices you started from "
            "(or name that DOF otherwise)",
        )
    if not 1.0 / RESPONSE_WEIGHT_RANGE <= abs(T[r]) <= RESPONSE_WEIGHT_RANGE:
        raise ParameterError(
            "response",
            f"the largest response weight is {T[r]:g}: a response in other units than the DOFs "
            f"(within a factor {RESPONSE_WEIGHT_RANGE:g} of 1 taken); give the weights divided by "
            f"{abs(T[r]):g} and multiply the amplitudes by it",
        )
    S = np.eye(n)
    S[r, :] = -T / T[r]
    S[r, r] = 1.0 / T[r]

    def congruent(A):
        B = S.T @ A @ S
        return 0.5 * (B + B.T)  # symmetric to the last bit, as the solvers take it

    contacts = tuple(replace(c, w=c.weights(n) @ S, dof=None, dofs=None) for c in contacts)
    names = names[:r] + (RESPONSE_DOF_NAME,) + names[r + 1 :]
    return congruent(M), congruent(C), congruent(K), S.T @ force, contacts, names, r


def _check_pairs(contacts):
    """A 2D contact's kernel rows come as its pair, tangential then normal (the kernels read the
    tangential row's normal motion from the row after it): refuse rows out of their pair."""
    laws = [int(c.params_row()[C_LAW]) for c in contacts] + [None]
    for j, law in enumerate(laws[:-1]):
        tangent_alone = law == LAW_2D_TANGENT and laws[j + 1] != LAW_2D_NORMAL
        normal_alone = law == LAW_2D_NORMAL and (j == 0 or laws[j - 1] != LAW_2D_TANGENT)
        if tangent_alone or normal_alone:
            raise ParameterError(
                "contacts",
                f"contact {contacts[j].name!r} is one row of a 2D contact out of its pair: pass the "
                "tfd.Contact2D itself",
            )


class Packable:
    """A model that a solver may attach its packed arrays to (solvers.packing, attribute
    ``_packed``): pickled without them, so a worker packs anew instead of receiving them."""

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_packed", None)
        return state


def _square(name, a, n=None):
    try:
        a = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise ParameterTypeError(name, f"{name} must be a real matrix") from None
    if a.ndim == 0 and n in (None, 1):
        a = a.reshape(1, 1)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ParameterError(name, f"{name} must be a square matrix, got shape {a.shape}")
    if n is not None and a.shape[0] != n:
        raise ParameterError(name, f"{name} must be {n} x {n} like M, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ParameterError(name, f"{name} has non-finite entries")
    scale = np.max(np.abs(a)) if a.size else 0.0
    if np.max(np.abs(a - a.T), initial=0.0) > SYMMETRY_RTOL * scale:
        raise ParameterError(name, f"{name} is not symmetric")
    return a


def _check_definite(name, a, strict):
    scale = np.max(np.abs(a))
    eig = np.linalg.eigvalsh(a)
    if strict and not (eig[0] > DEFINITE_RTOL * scale > 0):
        raise ParameterError(name, f"{name} is not positive definite (smallest eigenvalue {eig[0]:.3g})")
    if not strict and eig[0] < -SYMMETRY_RTOL * scale:
        raise ParameterError(name, f"{name} is not positive semi-definite (smallest eigenvalue {eig[0]:.3g})")


@dataclass(frozen=True, eq=False)
class Structure(Packable):
    """A linear structure with friction contacts (DESIGN section 7).

    M, K, C : n x n mass, stiffness and viscous damping matrices (M symmetric positive definite;
              K, C symmetric positive semi-definite; C = 0 when omitted).
    force   : length-n forcing amplitude, real or complex: the load is Re(force e^{i omega t}),
              so a complex entry carries a phase (engine-order travelling waves). Zero if omitted
              (nonlinear modes need no force).
    contacts: the Jenkins contacts (``Contact``; a ``tfd.Iwan`` microslip element stands for its
              sliders, contacts named ``<name>_<i>``); names default to c0, c1, ...
    dof_names: a name per DOF for results and columns (default q0, q1, ...).
    response: the DOF (index or name) whose response is ``amp``; or a vector of n weights T
              (NLvib's T_tip): the response is then y = T . q, and the Structure holds the model
              in coordinates where y replaces the DOF r of the largest |T_r| (named "response";
              the other DOFs unchanged; M, K, C, force and the contacts' w transformed to match,
              so energies, contact forces and every other DOF's results are those of the model
              given). A contact's w given later is over these coordinates.
    """

    M: np.ndarray
    K: np.ndarray
    _: KW_ONLY
    C: np.ndarray | None = None
    force: np.ndarray | None = None
    contacts: tuple = ()
    dof_names: tuple | None = None
    response: int | str = 0
    model: str = field(default="structure", init=False)

    def __post_init__(self):
        M = _square("M", self.M)
        n = M.shape[0]
        K = _square("K", self.K, n)
        C = np.zeros((n, n)) if self.C is None else _square("C", self.C, n)
        _check_definite("M", M, strict=True)
        _check_definite("K", K, strict=False)
        _check_definite("C", C, strict=False)
        if self.force is None:
            raise ParameterError(
                "force",
                "a Structure needs its load: force=<a vector of length n> (force=0 on purpose "
                "for an unforced structure, e.g. its nonlinear modes)",
            )
        force = np.asarray(self.force)
        if force.ndim == 0 and force == 0:  # force=0: unforced on purpose
            force = np.zeros(n, complex)
        if force.ndim == 2 and 1 in force.shape:  # a column of a file (MATLAB's Fex)
            force = force.reshape(-1)
        if force.dtype.kind not in "iufc":
            raise ParameterTypeError("force", "force must be a real or complex vector")
        force = force.astype(complex).reshape(-1) if force.ndim <= 1 else force
        if force.shape != (n,) or not np.all(np.isfinite(force)):
            raise ParameterError(
                "force", f"force must be a finite vector of length {n}, got shape {np.shape(self.force)}"
            )
        names = tuple(f"q{i}" for i in range(n)) if self.dof_names is None else tuple(self.dof_names)
        if len(names) != n or len(set(names)) != n or not all(isinstance(s, str) for s in names):
            raise ParameterError("dof_names", f"dof_names must be {n} distinct strings")
        contacts = self._named_contacts(n)
        response = _response_index(self.response, names)
        if isinstance(response, np.ndarray):  # a weighted sum of DOFs
            M, C, K, force, contacts, names, response = _in_response_coordinates(
                response, M, C, K, force, contacts, names
            )
        if not is_integer(response) or not 0 <= response < n:
            raise ParameterError(
                "response", f"response must be a DOF index in 0..{n - 1} or a DOF name, got {self.response!r}"
            )
        for name, value in (("M", M), ("K", K), ("C", C), ("force", force)):
            object.__setattr__(self, name, _frozen(value))
        object.__setattr__(self, "contacts", contacts)
        object.__setattr__(self, "dof_names", names)
        object.__setattr__(self, "response", int(response))

    def _named_contacts(self, n):
        # an element made of Jenkins contacts (tfd.Iwan: its sliders) stands for them; known by
        # its contacts() rather than imported (iwan.py builds on this module)
        contacts = tuple(
            s
            for c in self.contacts
            for s in (c.contacts() if callable(getattr(c, "contacts", None)) else (c,))
        )
        # every law's element packs itself (params_row) and says where it acts (weights)
        if not all(callable(getattr(c, "params_row", None)) for c in contacts):
            raise ParameterTypeError(
                "contacts", "contacts must be a list of tfd.Contact, tfd.Gap, tfd.Contact2D or tfd.Iwan"
            )
        named = tuple(c if c.name is not None else replace(c, name=f"c{j}") for j, c in enumerate(contacts))
        names = [c.name for c in named]
        if len(set(names)) != len(names):
            raise ParameterError("contacts", f"contact names must be distinct, got {names}")
        for c in named:
            c.weights(n)  # checks length, indices and all-zero weights
        _check_pairs(named)
        return named

    @property
    def ndof(self) -> int:
        """The number of DOFs n."""
        return self.M.shape[0]

    @property
    def contact_names(self) -> tuple:
        return tuple(c.name for c in self.contacts)

    @property
    def contact_fields(self) -> dict:
        """{contact: the fields of its law} (Contact.FIELDS, Gap.FIELDS)."""
        return {c.name: c.FIELDS for c in self.contacts}

    def arrays(self) -> StructureArrays:
        """The packed arrays every kernel reads (see StructureArrays)."""
        n = self.ndof
        W = np.array([c.weights(n) for c in self.contacts]).reshape(len(self.contacts), n)
        params = np.array([c.params_row() for c in self.contacts]).reshape(-1, N_PARAMS)
        return StructureArrays(
            np.array(self.M),
            np.array(self.C),
            np.array(self.K),
            np.ascontiguousarray(self.force.real),
            np.ascontiguousarray(self.force.imag),
            W,
            params,
        )

    def with_contact(self, contact: int | str, **changes) -> "Structure":
        """A copy with the named (or numbered) contact's parameters changed, e.g.
        ``s.with_contact("tip", mu_n0=2.0)``."""
        if isinstance(contact, str) and contact not in self.contact_names:
            raise unknown_contact("contact", contact, self.contact_names)
        j = self.contact_names.index(contact) if isinstance(contact, str) else int(contact)
        contacts = list(self.contacts)
        element = getattr(contacts[j], "element", None)
        if element is not None:  # an element of several rows (tfd.Contact2D): rebuilt whole
            name = self.contact_names[j]
            if not contacts[j].first:
                raise ParameterError(
                    str(contact), f"{name} is a row of an element: change it through its first row"
                )
            unknown = sorted(set(changes) - set(type(element).FIELDS))
            if unknown:
                raise ParameterError(
                    str(contact),
                    f"{name} has no field {unknown[0]}: its fields are {', '.join(type(element).FIELDS)}",
                )
            rows = replace(element, **changes).contacts()
            contacts[j : j + len(rows)] = rows
        else:
            contacts[j] = replace(contacts[j], **changes)
        return replace(self, contacts=tuple(contacts))

    def with_contacts(self, values) -> "Structure":
        """A copy with contact parameters changed by ``values`` ({key: value}, keys as in
        contact_changes: ``<contact>.<field>``, ``all.<field>`` or a bare field)."""
        s = self
        for name, fields in contact_changes(self.contact_names, values, self.contact_fields).items():
            if fields:
                s = s.with_contact(name, **{f: values[key] for f, key in fields.items()})
        return s

    def with_force(self, scale: float) -> "Structure":
        """A copy with the force multiplied by ``scale``."""
        return replace(self, force=self.force * _number("force_scale", scale))

    @classmethod
    def from_file(cls, path, contacts=(), *, names=None, force=None, **kwargs) -> "Structure":
        """Read a reduced model from a file and place ``contacts`` on it.

        Parameters
        ----------
        path : str or Path
            A .npz or MATLAB .mat file, or a folder of Matrix Market files (<key>.mtx).
        contacts : sequence of Contact
            The friction contacts (a contact's ``w=`` may be a file's column, e.g. ``W[:, j]``).
        names : dict, optional
            The file's key for each role ({"M": "Mr", "K": "Kr", "C": ..., "force": ...}); a
            role not given is looked for under the names other tools write (FILE_KEYS: NLvib's
            M, D, K, Fex / Fex1, FE exports' mass / stiffness / damping).
        force : array_like, optional
            The load, in place of any the file holds (``force=0``: unforced on purpose); a
            file without a load and no ``force=`` is refused, never read as zero.
        **kwargs
            dof_names, response (an index, a DOF name, or a selection or weight vector such as
            the file's ``T_tip``), as for Structure.

        Returns
        -------
        Structure
            Its ``source`` says which key it took for each role and which roles are absent.
        """
        arrays, source = read_matrices(path, names)
        if force is not None:
            arrays["force"] = force
        elif "force" not in arrays:
            raise ParameterError(
                "force",
                f"{path}: no load found (looked for {', '.join(FILE_KEYS['force'])}; the file has "
                f"{', '.join(source.keys)}): give names={{'force': ...}}, or force=0 for an unforced model",
            )
        s = cls(
            arrays["M"],
            arrays["K"],
            C=arrays.get("C"),
            force=arrays["force"],
            contacts=tuple(contacts),
            **kwargs,
        )
        object.__setattr__(s, "source", source)
        return s


# the keys other tools write for each role of a reduced model, tried in this order (exact names
# first, then the same names case-insensitively)
FILE_KEYS = {
    "M": ("M", "mass", "Mr", "M_red", "MM"),
    "K": ("K", "stiffness", "Kr", "K_red", "KK"),
    "C": ("C", "D", "damping", "Cr", "D_red"),
    "force": ("force", "Fex1", "Fex", "f", "F", "fex"),
}
# the largest matrix read from a sparse file: dense kernels beyond it would not fit a point's time
MAX_DOFS = 2000


@dataclass(frozen=True)
class FileSource:
    """Where a Structure.from_file model came from: the file, the key taken for each role
    ({role: key}), the file's keys. str(): one line, the roles absent included."""

    path: str
    taken: dict
    keys: tuple

    def __str__(self):
        roles = ", ".join(f"{role} <- {key!r}" for role, key in self.taken.items())
        absent = [role for role in FILE_KEYS if role not in self.taken]
        return f"{self.path}: {roles}" + (f"; absent: {', '.join(absent)}" if absent else "")


def file_arrays(path):
    """{key: array} of a .npz, a .mat or a folder of .mtx files (sparse matrices as dense, up to
    MAX_DOFS); FileNotFoundError for a missing one."""
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or folder")
    if path.is_dir():
        from scipy.io import mmread

        raw = {p.stem: mmread(p) for p in sorted(path.glob("*.mtx"))}
    elif path.suffix == ".npz":
        with np.load(path) as f:
            raw = {key: f[key] for key in f.files}
    elif path.suffix == ".mat":
        from scipy.io import loadmat

        raw = {key: v for key, v in loadmat(path).items() if not key.startswith("__")}
    else:
        raise ParameterError(
            "file", f"{path}: unknown file type {path.suffix!r} (use .npz, .mat or a folder of .mtx files)"
        )
    for key, v in raw.items():
        if hasattr(v, "toarray"):
            if max(v.shape) > MAX_DOFS:
                raise ParameterError(
                    key,
                    f"{path}: {key} is a sparse {v.shape[0]} x {v.shape[1]} matrix; "
                    f"tfd-fast takes reduced models of up to {MAX_DOFS} DOFs (reduce it first)",
                )
            raw[key] = v.toarray()
    return raw


def read_matrices(path, names=None):
    """The arrays of a reduced model's file by role (M, K and, where present, C and force) and
    its FileSource.

    Raises FileNotFoundError for a missing file, ParameterError (name = the role) for a file
    without M or K or without a key ``names`` gives, listing the file's keys.
    """
    return matrices_of(path, file_arrays(path), names)


def matrices_of(path, raw, names=None):
    """read_matrices of the arrays ``raw`` that file_arrays read from ``path``."""
    path = Path(path)
    keys = tuple(raw)
    unknown = set(names or {}) - set(FILE_KEYS)
    if unknown:
        raise ParameterError(
            "names", f"names: unknown role {sorted(unknown)[0]!r} (roles: {', '.join(FILE_KEYS)})"
        )
    taken = {}
    lower = {k.lower(): k for k in keys}
    for role, aliases in FILE_KEYS.items():
        if names and role in names:
            if names[role] not in raw:
                raise ParameterError(
                    role, f"{path}: no array named {names[role]!r} (the file has {', '.join(keys)})"
                )
            taken[role] = names[role]
            continue
        found = [a for a in aliases if a in raw] or [lower[a.lower()] for a in aliases if a.lower() in lower]
        if found:
            taken[role] = found[0]
    for role in ("M", "K"):
        if role not in taken:
            raise ParameterError(
                role,
                f"{path}: no {role} matrix (looked for {', '.join(FILE_KEYS[role])}; "
                f"the file has {', '.join(keys) or 'no arrays'}): give names={{{role!r}: ...}}",
            )
    arrays = {role: np.asarray(raw[key]) for role, key in taken.items()}
    if "force" in arrays:
        arrays["force"] = arrays["force"].reshape(-1)
    return arrays, FileSource(str(path), taken, keys)
