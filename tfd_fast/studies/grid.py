"""Range axes of a study, computed on demand: a grid axis of 1e9 values costs a few bytes.

A study's ``{start, stop, step}`` and ``{start, stop, num}`` ranges become ``Range`` objects:
immutable sequences of floats whose values are computed from the index, bit for bit the values
the study always had (``round(start + i * step, 12)``; ``numpy.linspace(start, stop, num)[i]``).
Slices come back as tuples; only what is asked for is ever built.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

# values of a step range are rounded to this many decimals, so 0.92 + 3 * 0.01 reads 0.95
STEP_DECIMALS = 12
# iteration builds values in blocks of this many (memory stays a few hundred kB)
BLOCK = 1 << 15


class Range(Sequence):
    """The values of a range axis, increasing.

    kind "step": value i is round(start + i * step, STEP_DECIMALS), n of them;
    kind "num": value i is numpy.linspace(start, stop, n)[i].
    """

    __slots__ = ("kind", "start", "stop", "step", "n")

    def __init__(self, kind, start, stop, step, n):
        if kind not in ("step", "num"):
            raise ValueError(f"kind must be 'step' or 'num', got {kind!r}")
        self.kind, self.start, self.stop, self.step, self.n = kind, start, stop, step, int(n)

    def spec(self):
        """The range as written (what decides its values): a dict for fingerprints."""
        if self.kind == "step":
            return {"start": self.start, "step": self.step, "n": self.n}
        return {"start": self.start, "stop": self.stop, "num": self.n}

    def __len__(self):
        return self.n

    def _block(self, a, b):
        """Values a..b-1 as float64, computed exactly as the whole array would be."""
        i = np.arange(a, b)
        if self.kind == "step":
            return np.round(self.start + self.step * i, STEP_DECIMALS)
        if self.n == 1:
            return np.full(len(i), self.start)
        # numpy.linspace, element by element (numpy 1.26 - 2.x)
        div = self.n - 1
        delta = self.stop - self.start
        step = delta / div
        y = i.astype(np.float64)
        y = y / div * delta if step == 0 else y * step
        y += self.start
        if b == self.n and b > a:
            y[-1] = self.stop
        return y

    def __getitem__(self, k):
        if isinstance(k, slice):
            a, b, s = k.indices(self.n)
            if s == 1:
                return tuple(self._block(a, max(a, b)).tolist())
            return tuple(self[j] for j in range(a, b, s))
        k = int(k)
        if k < 0:
            k += self.n
        if not 0 <= k < self.n:
            raise IndexError("Range index out of range")
        return float(self._block(k, k + 1)[0])

    def __iter__(self):
        for a in range(0, self.n, BLOCK):
            yield from self._block(a, min(a + BLOCK, self.n)).tolist()

    def __reversed__(self):
        for b in range(self.n, 0, -BLOCK):
            yield from reversed(self._block(max(0, b - BLOCK), b).tolist())

    def __eq__(self, other):
        if isinstance(other, Range):
            return self.spec() == other.spec() and self.kind == other.kind
        if isinstance(other, (tuple, list)):
            return len(other) == self.n and all(a == b for a, b in zip(self, other))
        return NotImplemented

    def __hash__(self):
        return hash((self.kind, self.start, self.stop, self.step, self.n))

    def __repr__(self):
        return f"Range({self.kind!r}, {self.start!r}, {self.stop!r}, {self.step!r}, {self.n})"

    def extremes(self):
        """The first and last values (the smallest and the largest)."""
        return (self[0], self[-1])
