"""The law blocks' registry and the one definition of each smoothing block.

A smoothing block replaces every sgn of a law by σ(a/ε) (docs/design.md, "Laws as
data").  It is plain symbolic data, read by every consumer; none of them branches on a
block's name:

* ``sigma``: σ(y) as a SymPy expression in :data:`Y` — odd, |σ| ≤ 1, σ(y) → sgn(y) as
  |y| → ∞, σ(0) = 0.  The C control layer prints it (``NAME_smooth``, with the kernels'
  printer: literals, float and the run-time ε come from there), symbolic.numeric
  lambdifies it, the proof steps use it as written.
* ``kappa``: κ with |y| − y·σ(y/ε) ≤ κε for every real y: the Ẇ residual βNmκε of the
  boundary-layer step (Eq. sgnnorm outside the layer), and what ``compare --epsilon``
  quotes.
* ``gap_majorant``: f(y, ε) ≥ y − y·σ(y/ε) on y ≥ 0 (the gap is even in y), with the
  reason in ``majorant_reason``; the checker's step ``law.smooth_gap`` takes the sup of f
  over y ≥ 0 and compares it with κε.
* ``formula``, ``information``, ``proof_needs``: the words the C comments, ``compare``'s
  "uses" and the checker print.

A new smoothing block is one module of this package that calls :func:`register`
(``symbolic/law/boundary_*.py``); :mod:`symbolic.law` imports every module of the
package, so nothing else lists it.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

#: the argument of σ: y = a/ε
Y = sp.Symbol("y", real=True)
#: y ≥ 0 in the gap majorant
Y_NONNEG = sp.Symbol("y", nonnegative=True)
#: the boundary-layer width ε in the gap majorant
EPS = sp.Symbol("epsilon", positive=True)


@dataclass(frozen=True)
class Smoothing:
    """One boundary-layer block (module docstring)."""

    name: str              # the block name in law.blocks: "boundary-sat"
    short: str             # Law.smoothing: "sat"
    sigma: sp.Expr         # σ(Y)
    kappa: sp.Expr         # κ (exact)
    gap_majorant: sp.Expr  # f(Y_NONNEG, EPS) ≥ y − y σ(y/ε) for y ≥ 0
    majorant_reason: str
    formula: str           # σ in words, for comments and reports
    proof_needs: str
    information: str = "as the sign placement it smooths"

    def at(self, a: sp.Expr, eps) -> sp.Expr:
        """σ(a/ε) as a SymPy expression."""
        return self.sigma.xreplace({Y: a / eps})


_SMOOTHING: dict[str, Smoothing] = {}


def register(block: Smoothing) -> Smoothing:
    """Add a smoothing block to the registry (by its name); a name given twice is a
    programming error."""
    if block.name in _SMOOTHING or any(b.short == block.short for b in _SMOOTHING.values()):
        raise ValueError(f"smoothing block {block.name!r} registered twice")
    if not block.name.startswith("boundary-"):
        raise ValueError(f"smoothing block {block.name!r}: names start with 'boundary-'")
    _SMOOTHING[block.name] = block
    return block


def smoothings() -> tuple[Smoothing, ...]:
    """Every registered smoothing block, in name order (deterministic)."""
    return tuple(_SMOOTHING[k] for k in sorted(_SMOOTHING))


def smoothing(short_or_name: str) -> Smoothing:
    """The block named ``boundary-X`` or ``X``."""
    key = short_or_name if short_or_name.startswith("boundary-") else f"boundary-{short_or_name}"
    return _SMOOTHING[key]


# --- structural blocks: sign placements and modifiers --------------------------------

@dataclass(frozen=True)
class Structural:
    """A sign placement (``kind`` "placement", at most one per law) or a modifier
    (``adaptive``, ``weighted``).  ``apply(program, law)`` returns the
    :class:`~symbolic.law.program.LawProgram` with the block's change; ``state`` the
    slots it adds to z_i; ``dynamics`` the spec dynamics it accepts; ``order`` its place
    in the canonical ``Law.blocks``; ``text`` a phrase (``str.format`` with the law's
    ``epsilon`` / ``gamma``) for comments and reports."""

    name: str
    kind: str
    order: int
    apply: object                  # Callable[[LawProgram, Law], LawProgram]
    text: str
    proof_needs: str
    information: str
    dynamics: tuple[str, ...] = ("single", "double")
    state: tuple = ()
    needs_edges: str = ""          # why it needs per-edge sign terms ("": it does not)


_STRUCTURAL: dict[str, Structural] = {}


def register_structural(block: Structural) -> Structural:
    if block.name in _STRUCTURAL or block.name in _SMOOTHING:
        raise ValueError(f"law block {block.name!r} registered twice")
    _STRUCTURAL[block.name] = block
    return block


def structural(name: str) -> Structural:
    return _STRUCTURAL[name]


def structurals(kind: str | None = None) -> tuple[Structural, ...]:
    """The structural blocks (of ``kind``), in their canonical order."""
    return tuple(sorted((b for b in _STRUCTURAL.values() if kind in (None, b.kind)),
                        key=lambda b: (b.order, b.name)))
