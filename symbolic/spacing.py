"""The desired spacings d_ij of Definition defswarm from the ``[swarm]`` table.

One of (mutually exclusive, one is required):

* ``spacing = 0.5``: the same d for every pair (the paper's single d);
* ``spacing = [[0, d_12, ...], ...]``: the full symmetric N x N table of d_ij, zero
  diagonal, every off-diagonal entry in (0, R);
* ``formation = [[c_11, ..., c_1m], ...]``: N reference positions c_i (m coordinates),
  d_ij = ‖c_i − c_j‖ rounded to :data:`DIGITS` significant digits (a rigid formation,
  up to translation, rotation and reflection).

Errors are :class:`SpacingError` (``symbolic.spec`` turns them into ``SpecError``) whose
key is the spec entry (``swarm.spacing[2][5]``, 0-based list positions as in TOML; the
message gives the 1-based agents).  Tables and formations are limited to
:data:`MAX_PAIR_AGENTS` agents (the table has N² entries).
"""

from __future__ import annotations

import math
from typing import Any

#: a formation's d_ij = ‖c_i − c_j‖ are rounded to DIGITS significant digits, so equal
#: sides written with rounded coordinates (cos 60° = 0.5, sin 60° = 0.8660254037844386)
#: give equal d_ij (one defswarm check per distinct value, one value per side length)
DIGITS = 12

#: the largest N with a per-pair table (N² entries are stored and handed to the C)
MAX_PAIR_AGENTS = 1000

Table = tuple[tuple[float, ...], ...]


class SpacingError(ValueError):
    def __init__(self, key: str, message: str):
        self.key, self.message = key, message
        super().__init__(f"{key}: {message}")


def _finite(x: Any, key: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise SpacingError(key, f"must be a finite number, got {x!r}")
    return float(x)


def _rows(value: Any, key: str, N: int, cols: int, what: str) -> list[list]:
    if not isinstance(value, list) or len(value) != N:
        got = f"{len(value)} rows" if isinstance(value, list) else type(value).__name__
        raise SpacingError(key, f"must be a list of {N} rows (one per agent) of {cols} {what}, "
                                f"got {got}")
    for a, row in enumerate(value):
        if not isinstance(row, list) or len(row) != cols:
            got = f"{len(row)} entries" if isinstance(row, list) else type(row).__name__
            raise SpacingError(f"{key}[{a}]", f"must be a list of {cols} {what} (agent {a + 1}), "
                                              f"got {got}")
    if N > MAX_PAIR_AGENTS:
        raise SpacingError(key, f"at most {MAX_PAIR_AGENTS} agents have per-pair spacings, "
                                f"got {N}; use a scalar spacing")
    return value


def _check_range(v: float, R: float, key: str, a: int, b: int) -> None:
    if v <= 0:
        raise SpacingError(key, f"d_{a + 1},{b + 1} = {v:g} must be > 0 (agents {a + 1} and "
                                f"{b + 1})")
    if v >= R:
        raise SpacingError(key, f"d_{a + 1},{b + 1} = {v:g} must be smaller than swarm.radius "
                                f"(agents {a + 1} and {b + 1}: d_ij = {v:g} >= R = {R:g})")


def table_spacing(value: list, N: int, R: float, key: str = "swarm.spacing") -> Table:
    """The N x N table of a ``spacing`` list: zero diagonal, symmetric, 0 < d_ij < R."""
    rows = _rows(value, key, N, N, "numbers")
    vals = [[_finite(x, f"{key}[{a}][{b}]") for b, x in enumerate(row)]
            for a, row in enumerate(rows)]
    for a in range(N):
        if vals[a][a] != 0:
            raise SpacingError(f"{key}[{a}][{a}]", f"the diagonal must be 0 (d_{a + 1},{a + 1}), "
                                                    f"got {vals[a][a]:g}")
        for b in range(a + 1, N):
            if vals[a][b] != vals[b][a]:
                raise SpacingError(f"{key}[{b}][{a}]",
                                   f"the table must be symmetric: d_{b + 1},{a + 1} = "
                                   f"{vals[b][a]!r} differs from d_{a + 1},{b + 1} = "
                                   f"{vals[a][b]!r} ({key}[{a}][{b}])")
            _check_range(vals[a][b], R, f"{key}[{a}][{b}]", a, b)
    return tuple(tuple(row) for row in vals)


def formation_spacing(value: list, N: int, m: int, R: float,
                      key: str = "swarm.formation") -> tuple[Table, Table]:
    """(positions, d_ij table) of a ``formation`` list: d_ij = ‖c_i − c_j‖ in (0, R)."""
    rows = _rows(value, key, N, m, "coordinates")
    pos = tuple(tuple(_finite(x, f"{key}[{a}][{k}]") for k, x in enumerate(row))
                for a, row in enumerate(rows))
    table = [[0.0] * N for _ in range(N)]
    for a in range(N):
        for b in range(a + 1, N):
            v = float(f"{math.dist(pos[a], pos[b]):.{DIGITS}g}")
            if v == 0:
                raise SpacingError(f"{key}[{b}]", f"agents {a + 1} and {b + 1} have the same "
                                                  f"reference position {list(pos[b])} "
                                                  f"({key}[{a}] and {key}[{b}]): d_ij = 0")
            if not math.isfinite(v):
                raise SpacingError(f"{key}[{b}]", f"the distance of agents {a + 1} and {b + 1} "
                                                  f"overflows")
            _check_range(v, R, f"{key}[{b}]", a, b)
            table[a][b] = table[b][a] = v
    return pos, tuple(tuple(row) for row in table)


def smallest(table: Table) -> float:
    """The smallest off-diagonal d_ij (``Swarm.d`` of a table)."""
    N = len(table)
    return min(table[a][b] for a in range(N) for b in range(N) if a != b)


def distinct(table: Table) -> tuple[float, ...]:
    """The distinct off-diagonal values, ascending."""
    N = len(table)
    return tuple(sorted({table[a][b] for a in range(N) for b in range(a + 1, N)}))


def pairs_of(table: Table, value: float) -> tuple[tuple[int, int], ...]:
    """The pairs (i, j), 1-based, i < j, whose d_ij is ``value``."""
    N = len(table)
    return tuple((a + 1, b + 1) for a in range(N) for b in range(a + 1, N)
                 if table[a][b] == value)


def pairs_text(pairs, limit: int = 4) -> str:
    """"(1, 2), (1, 3) and 5 more pairs"."""
    shown = ", ".join(f"({i}, {j})" for i, j in pairs[:limit])
    return shown + (f" and {len(pairs) - limit} more pairs" if len(pairs) > limit else "")


def parse_spacing(sw: dict, N: int, m: int, R: float
                  ) -> tuple[float, Table | None, Table | None]:
    """(d, pairs, formation) of the ``[swarm]`` table ``sw`` (see the module docstring)."""
    has_s, has_f = "spacing" in sw, "formation" in sw
    if has_s and has_f:
        raise SpacingError("swarm.formation", "give either swarm.spacing or swarm.formation, "
                                              "not both")
    if not has_s and not has_f:
        raise SpacingError("swarm.spacing", "missing (a number, an N x N table of d_ij, or "
                                            "swarm.formation reference positions)")
    if has_f:
        pos, table = formation_spacing(sw["formation"], N, m, R)
        return smallest(table), table, pos
    v = sw["spacing"]
    if isinstance(v, list):
        table = table_spacing(v, N, R)
        return smallest(table), table, None
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SpacingError("swarm.spacing", f"must be a number or an N x N table, got "
                                            f"{type(v).__name__}")
    d = _finite(v, "swarm.spacing")
    if d <= 0:
        raise SpacingError("swarm.spacing", f"must be > 0, got {d:g}")
    if d >= R:
        raise SpacingError("swarm.spacing", f"must be smaller than swarm.radius (d={d:g} >= "
                                            f"R={R:g})")
    return d, None, None


def spacing_toml(swarm, float_text) -> list[str]:
    """The ``spacing`` / ``formation`` lines of ``[swarm]`` (``float_text(v, key)`` writes a
    number exactly)."""
    def rows(name, table):
        return [f"{name} = ["] + [
            "    [" + ", ".join(float_text(v, f"swarm.{name}[{a}]") for v in row) + "],"
            for a, row in enumerate(table)] + ["]"]
    if swarm.formation is not None:
        return rows("formation", swarm.formation)
    if swarm.pairs is not None:
        return rows("spacing", swarm.pairs)
    return [f"spacing = {float_text(swarm.d, 'swarm.spacing')}"]


def spacing_text(swarm, N: int) -> str:
    """``d = 0.5``, or the distinct d_ij and how many pairs have each:
    ``d_ij per pair (formation): 1 (12 pairs), 1.732 (6 pairs), 2 (3 pairs)``."""
    if swarm.uniform:
        return f"d = {swarm.d:g}"
    table = swarm.spacing_matrix(N)
    vals = distinct(table)
    counts = [len(pairs_of(table, v)) for v in vals[:6]]
    shown = ", ".join(f"{v:.4g} ({n} pair{'' if n == 1 else 's'})" for v, n in zip(vals, counts))
    more = f", ... ({len(vals) - 6} more values)" if len(vals) > 6 else ""
    src = "formation" if swarm.formation is not None else "table"
    return f"d_ij per pair ({src}): {shown}{more}"
