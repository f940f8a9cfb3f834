"""A friction contact with a normal direction: the Yang-Menq 2D element (issue 28, item 1;
DESIGN section 10).

An under-platform or wedge damper's normal load follows the normal relative motion, and the
contact separates:

    u = w_t . q (tangential), v = w_n . q (normal, v > 0 presses the contact together)
    N = max(0, n0 + kn v), acting on the structure as -w_n (N - n0)  (the preload n0 balanced at
    q = 0: a separated contact feels +n0 w_n, the load that presses it back)
    tangential: a Jenkins slider (spring kt, slip s) with the limit L = mu N, acting as -w_t f_t;
    stuck while |f_t| < L, slipping while the slider moves (kt u' >= L' on slip+, <= -L' on
    slip-), separated (N = 0: f_t = 0, the slider follows u); it closes with f_t = 0 and the
    slider at u, stuck if |kt u'| <= L' at that instant, else slipping along u'.

The kernels hold the element as two rows (schema.contact2d_rows, _kernels/joint.py): the
tangential one, named after the element, a Jenkins slider whose limit follows v, and right after
it the normal one, ``<name>_n``, a gap on v with the constant force -n0; the normal row's
separation and closing switch the tangential row with it. Every state and transition is exact
in the time integration and in the harmonic balance's AFT (_kernels/aft2d.py). Results per
row: the tangential's e_frictions entry is the friction work and its stick_fractions entry the
share stuck; the normal's stick_fractions entry is the share closed (1 - the separated share).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from tfd_fast.errors import ParameterError
from tfd_fast.schema import contact2d_rows
from tfd_fast.system.structure import _number, check_placement, placement_weights


@dataclass(frozen=True, eq=False)
class ContactRow:
    """One kernel row of an element made of several (a tfd.Contact2D's tangential or normal
    part): its parameter row, where it acts, and the element it belongs to. The element's
    fields are set through its first row (its name: ``<name>.n0``), which reads them from the
    element (Structure.with_contact rebuilds both rows); the other rows have none."""

    row: tuple
    w: np.ndarray | None = None
    dof: int | None = None
    dofs: tuple[int, int] | None = None
    name: str | None = None
    element: object = None
    first: bool = True

    def __post_init__(self):
        check_placement(self)

    @property
    def FIELDS(self) -> tuple:  # noqa: N802 (the name every contact's fields go by)
        return type(self.element).FIELDS if self.element is not None and self.first else ()

    def __getattr__(self, field):
        # an element field read through its row (design parameters' current values)
        element = self.__dict__.get("element")
        if element is not None and self.__dict__.get("first") and field in type(element).FIELDS:
            return getattr(element, field)
        raise AttributeError(field)

    def weights(self, n: int) -> np.ndarray:
        return placement_weights(self, n)

    def params_row(self) -> np.ndarray:
        return np.array(self.row, dtype=float)


@dataclass(frozen=True, eq=False)
class Contact2D:
    """A friction contact with a normal direction (Yang-Menq; DESIGN section 10).

    kt : tangential stiffness (force per length), > 0.
    kn : normal stiffness, > 0.
    mu : friction coefficient, > 0 (the limit is mu N).
    n0 : the preload (force): the normal force at q = 0; negative is a clearance, open at rest
         until v > -n0 / kn.
    Tangential direction: exactly one of ``w_t``, ``dof_t``, ``dofs_t``; normal: one of
    ``w_n``, ``dof_n``, ``dofs_n`` (as tfd.Contact's w, dof, dofs). name: the tangential row's
    name in results (the normal row is ``<name>_n``; unnamed, the two rows are numbered as any
    unnamed contact, c<j> and c<j + 1>).
    """

    FIELDS: ClassVar[tuple] = ("kt", "kn", "mu", "n0")  # what <name>.<field> may set

    kt: float
    kn: float
    mu: float
    n0: float
    w_t: np.ndarray | None = None
    dof_t: int | None = None
    dofs_t: tuple[int, int] | None = None
    w_n: np.ndarray | None = None
    dof_n: int | None = None
    dofs_n: tuple[int, int] | None = None
    name: str | None = None

    def __post_init__(self):
        for pname in ("kt", "kn", "mu", "n0"):
            object.__setattr__(self, pname, _number(pname, getattr(self, pname)))
        for pname in ("kt", "kn"):
            if getattr(self, pname) <= 0:
                raise ParameterError(pname, f"{pname} must be > 0, got {getattr(self, pname)!r}")
        if self.mu <= 0:
            # mu = 0 has no stuck state (its stick region has no inside): a frictionless
            # contact is its normal part alone, a tfd.Gap with a preload
            raise ParameterError("mu", f"the friction coefficient mu must be > 0, got {self.mu!r}")
        self.contacts()  # checks both placements and the name

    def contacts(self) -> tuple:
        """The element's two kernel rows: tangential (``name``), then normal (``name_n``)."""
        t_row, n_row = contact2d_rows(self.kt, self.kn, self.mu, self.n0)
        named = self.name is not None
        return (
            _row(t_row, self.w_t, self.dof_t, self.dofs_t, self.name, "t", self, True),
            _row(
                n_row,
                self.w_n,
                self.dof_n,
                self.dofs_n,
                f"{self.name}_n" if named else None,
                "n",
                self,
                False,
            ),
        )


def _row(row, w, dof, dofs, name, which, element, first):
    try:
        return ContactRow(tuple(row), w=w, dof=dof, dofs=dofs, name=name, element=element, first=first)
    except ParameterError as e:
        raise ParameterError(f"{e.name}_{which}", str(e).replace(e.name, f"{e.name}_{which}", 1)) from None
