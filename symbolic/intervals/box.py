"""Boxes and results: :class:`Box` (ordered frozen ``symbol -> (lo, hi)``) and
:class:`BoundResult` (section 5 of :mod:`symbolic.intervals`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class Box:
    """Ordered axis-aligned box: ``symbols[i]`` ranges over ``bounds[i]``."""

    symbols: tuple
    bounds: tuple

    def __post_init__(self):
        syms = tuple(self.symbols)
        bnds = tuple((float(lo), float(hi)) for lo, hi in self.bounds)
        if len(syms) != len(bnds):
            raise ValueError("symbols and bounds differ in length")
        if len(set(syms)) != len(syms):
            raise ValueError("symbols must be distinct")
        for s, (lo, hi) in zip(syms, bnds):
            if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
                raise ValueError(f"bad bounds for {s}: ({lo}, {hi})")
        object.__setattr__(self, "symbols", syms)
        object.__setattr__(self, "bounds", bnds)

    @classmethod
    def from_mapping(cls, mapping: Mapping) -> "Box":
        return cls(tuple(mapping), tuple(mapping[s] for s in mapping))

    def __getitem__(self, sym) -> tuple[float, float]:
        try:
            return self.bounds[self.symbols.index(sym)]
        except ValueError:
            raise KeyError(sym) from None

    def __len__(self) -> int:
        return len(self.symbols)

    def as_dict(self) -> dict:
        return dict(zip(self.symbols, self.bounds))

    def widths(self) -> tuple[float, ...]:
        return tuple(hi - lo for lo, hi in self.bounds)

    def midpoint(self) -> dict:
        """Float midpoint (a point of the box), as symbol -> float."""
        return dict(zip(self.symbols, _midpoint(self.bounds)))

    def split(self) -> tuple["Box", "Box"]:
        """Bisect along the widest dimension; the halves share the cut face."""
        halves = _split(self.bounds)
        if halves is None:
            raise ValueError("box cannot be split further")
        return tuple(Box(self.symbols, h) for h in halves)


def _midpoint(bounds) -> tuple[float, ...]:
    return tuple(lo if lo == hi else min(max(0.5 * lo + 0.5 * hi, lo), hi) for lo, hi in bounds)


def _split(bounds, j: int | None = None):
    if j is None:
        j = max(range(len(bounds)), key=lambda i: bounds[i][1] - bounds[i][0], default=None)
    if j is None:
        return None
    lo, hi = bounds[j]
    mid = 0.5 * lo + 0.5 * hi
    if not lo < mid < hi:
        return None
    left, right = list(bounds), list(bounds)
    left[j], right[j] = (lo, mid), (mid, hi)
    return tuple(left), tuple(right)


def _as_box(box) -> Box:
    if isinstance(box, Box):
        return box
    if isinstance(box, Mapping):
        return Box.from_mapping(box)
    raise TypeError("box must be a Box or a mapping symbol -> (lo, hi)")


@dataclass(frozen=True)
class BoundResult:
    """Outcome of :func:`maximize` / :func:`minimize`.

    maximize: ``upper`` is a rigorous upper bound on the max (``inf`` if it
    could not be bounded); ``lower`` is a rounded-down value attained at
    ``argmax``.  minimize: ``lower`` is the rigorous bound on the min and
    ``upper`` the value attained at ``argmax`` (which then holds the
    minimiser).  ``gap = upper - lower`` (float arithmetic, informational).
    ``budget``: the search stopped because the command's budget
    (:func:`symbolic.guard.budget`) ran out; the bounds are then the sound partial
    result at that point (``converged`` is False).
    """

    upper: float
    lower: float
    argmax: dict
    boxes: int
    converged: bool
    gap: float
    budget: bool = False

    @property
    def point(self) -> dict:
        """Alias for ``argmax`` (the minimiser for :func:`minimize`)."""
        return self.argmax
