"""The sweep grid: ``--grid 'beta=1:40:20,alpha=0:10:5'`` parsed into :class:`Axis`
values (``numpy.linspace(START, STOP, COUNT)`` per name), checked against the spec, and
expanded into grid points; the sweep's input errors :class:`SweepError` /
:class:`GridError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np


GRID_NAMES = ("beta", "alpha", "tau")


class SweepError(ValueError):
    """Bad sweep input (the message names the option or file); exit 2 from the CLI."""


class GridError(SweepError):
    """A bad --grid token (the message names it)."""



@dataclass(frozen=True)
class Axis:
    name: str
    values: tuple[float, ...]


def parse_grid(text: str) -> tuple[Axis, ...]:
    """``'beta=1:40:20,alpha=0:10:5'`` → axes; each token is name=start:stop:count with
    ``numpy.linspace(start, stop, count)`` values (stop included).  Raises GridError
    naming the bad token."""
    if not isinstance(text, str) or not text.strip():
        raise GridError("--grid: expected NAME=START:STOP:COUNT[,...], got an empty grid")
    axes: list[Axis] = []
    for raw in text.split(","):
        tok = raw.strip()
        if not tok:
            raise GridError(f"--grid: empty token in {text!r} (stray comma?)")
        name, eq, rng = tok.partition("=")
        name = name.strip()
        if not eq:
            raise GridError(f"--grid: token {tok!r} is not NAME=START:STOP:COUNT")
        if name not in GRID_NAMES:
            raise GridError(f"--grid: token {tok!r}: unknown name {name!r} "
                            f"(sweepable: {', '.join(GRID_NAMES)})")
        if any(a.name == name for a in axes):
            raise GridError(f"--grid: token {tok!r}: {name} appears twice")
        parts = rng.split(":")
        if len(parts) != 3:
            raise GridError(f"--grid: token {tok!r}: expected {name}=START:STOP:COUNT")
        try:
            start, stop = float(parts[0]), float(parts[1])
        except ValueError:
            raise GridError(f"--grid: token {tok!r}: START and STOP must be numbers") from None
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise GridError(f"--grid: token {tok!r}: START and STOP must be finite")
        try:
            count = int(parts[2])
        except ValueError:
            raise GridError(f"--grid: token {tok!r}: COUNT must be an integer >= 1, "
                            f"got {parts[2]!r}") from None
        if count < 1:
            raise GridError(f"--grid: token {tok!r}: COUNT must be an integer >= 1, got {count}")
        if count == 1 and start != stop:
            raise GridError(f"--grid: token {tok!r}: COUNT = 1 needs START = STOP")
        values = tuple(float(v) for v in np.linspace(start, stop, count))
        low = min(values)
        if name == "alpha" and low < 0:
            raise GridError(f"--grid: token {tok!r}: alpha must be >= 0")
        if name in ("beta", "tau") and low <= 0:
            raise GridError(f"--grid: token {tok!r}: {name} must be > 0")
        axes.append(Axis(name, values))
    return tuple(axes)


def check_axes(axes: Sequence[Axis], problem) -> None:
    """Grid names that the spec's dynamics cannot take (names the token's name)."""
    for a in axes:
        if a.name == "tau" and problem.dynamics != "single":
            raise GridError("--grid: tau is only used by the single integrator "
                            f"(spec {problem.name!r} is {problem.dynamics})")
        if a.name == "alpha" and problem.dynamics == "double" and min(a.values) <= 0:
            raise GridError("--grid: alpha must be > 0 for the double integrator (Eq. uswarm)")


def grid_points(axes: Sequence[Axis], problem) -> list[dict]:
    """Cartesian product (first axis slowest) as {alpha, beta, tau} dicts, the spec's
    gains filling the names not in the grid."""
    g = problem.gains
    base = {"alpha": float(g.alpha), "beta": float(g.beta),
            "tau": None if g.tau is None else float(g.tau)}
    pts = [dict(base)]
    for a in axes:
        pts = [{**p, a.name: v} for p in pts for v in a.values]
    return pts
