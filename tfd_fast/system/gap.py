"""Impact across a gap: a unilateral spring (issue 28, item 2; DESIGN section 10).

A snubber, a shroud or a stop meets the structure only once the motion closes a clearance:

    u = w . q,   force on the structure  -w k max(0, u - gap)            (one-sided)
                                         -w k max(0, u - gap) - w k min(0, u + gap)   (two-sided)

so the element is a linear spring k while pressed and nothing while apart. It has no memory
(no slip), and its force is continuous in q: only the slope jumps where u crosses +-gap. A
negative one-sided gap is an interference fit, pressed at rest (the static force -w k (-gap)
is then part of the load the structure carries). The law is piecewise linear in the state, so
every solver keeps it exact: the time integration locates each contact and release inside its
step (_kernels/joint.py writes the law once), the harmonic balance integrates the pieces between
the crossings of u = +-gap in closed form (_kernels/aft.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from tfd_fast.errors import ParameterError, ParameterTypeError
from tfd_fast.schema import gap_row
from tfd_fast.system.structure import _number, check_placement, placement_weights


@dataclass(frozen=True, eq=False)
class Gap:
    """A unilateral spring on u = w . q: force -w k max(0, u - gap) (DESIGN section 10).

    k         : the stiffness while pressed (force per length), > 0.
    gap       : the clearance (length): the element presses once u > gap; negative is an
                interference fit, pressed at rest (one-sided only).
    two_sided : also a stop at u = -gap, force -w k min(0, u + gap); gap = 0 two-sided is
                the linear spring k (needs gap >= 0).
    Where it acts, exactly one of ``w``, ``dof``, ``dofs`` (as tfd.Contact), and ``name``.

    Results read its pressed share of the period where a friction contact's reads its stuck
    share (``stick_fractions``); a gap does no friction work.
    """

    FIELDS: ClassVar[tuple] = ("k", "gap")  # what <contact>.<field> may set

    k: float
    gap: float
    two_sided: bool = False
    w: np.ndarray | None = None
    dof: int | None = None
    dofs: tuple[int, int] | None = None
    name: str | None = None

    def __post_init__(self):
        for pname in ("k", "gap"):
            object.__setattr__(self, pname, _number(pname, getattr(self, pname)))
        if self.k <= 0:
            raise ParameterError("k", f"a gap's stiffness k must be > 0, got {self.k!r}")
        if not isinstance(self.two_sided, (bool, np.bool_)):
            raise ParameterTypeError("two_sided", f"two_sided must be true or false, got {self.two_sided!r}")
        object.__setattr__(self, "two_sided", bool(self.two_sided))
        if self.two_sided and self.gap < 0:
            raise ParameterError(
                "gap",
                "a two-sided gap needs gap >= 0 (both stops pressing at once is not a clearance), "
                f"got {self.gap!r}",
            )
        check_placement(self)

    def weights(self, n: int) -> np.ndarray:
        """The weight vector w (length n) with u = w . q."""
        return placement_weights(self, n)

    def params_row(self) -> np.ndarray:
        """The element's row of StructureArrays.contact_params (_kernels/joint.py)."""
        return gap_row(self.k, self.gap, self.two_sided)
