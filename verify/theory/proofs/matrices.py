"""Matrix helpers of the compact (stacked) forms: Kronecker product, Π = I_N − (1/N)11ᵀ,
stacking, dot products, componentwise sgn and the 1- and 2-norms.
"""

from __future__ import annotations

from typing import Iterable

import sympy as sp

from symbolic import guard

from .bounded import keep


_KRON: dict = {}


def kron(a: sp.MatrixBase, b: sp.MatrixBase) -> sp.ImmutableMatrix:
    """a ⊗ b (cached: the factors are small constant matrices)."""
    key = (sp.ImmutableMatrix(a), sp.ImmutableMatrix(b))
    hit = _KRON.get(key)
    if hit is None:
        A, B = key
        rows = []
        for i in range(A.rows):
            for k in range(B.rows):
                rows.append([A[i, j] * B[k, l] for j in range(A.cols) for l in range(B.cols)])
        hit = _KRON[key] = sp.ImmutableMatrix(rows)
    return hit


def Pi(N: int) -> sp.ImmutableMatrix:
    """Π = I_N − (1/N) 1 1ᵀ."""
    return sp.ImmutableMatrix(sp.eye(N) - sp.ones(N, N) / N)


def stack(vectors: Iterable[sp.MatrixBase]) -> sp.ImmutableMatrix:
    rows = []
    for vec in vectors:
        rows.extend(list(vec))
    return sp.ImmutableMatrix(rows)


def dot(a, b) -> sp.Expr:
    return sum((p * q for p, q in zip(a, b)), sp.S.Zero)


def sgn_vec(vec) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix([sp.sign(e) for e in vec])


def norm1(vec) -> sp.Expr:
    return sum((sp.Abs(e) for e in vec), sp.S.Zero)


def norm2sq(vec) -> sp.Expr:
    return sum((e ** 2 for e in vec), sp.S.Zero)


#: above this many operations the sum of squares under ‖·‖₂ is not expanded (for a
#: non-quadratic cost, expanding ‖(Π⊗I)Φ‖₂² took minutes and changes no verdict: the
#: value is the same expression, and the checks compare it by identity or numerically)
EXPAND_OPS = 400


def norm2(vec) -> sp.Expr:
    """‖vec‖₂ as sqrt of the expanded sum of squares (one canonical form: SymPy would
    otherwise turn sqrt(y²) into |y| in some places and not in others); a large sum of
    several squares (more than :data:`EXPAND_OPS` operations) is kept unexpanded."""
    sq = norm2sq(vec)
    if sq.is_Add and sp.count_ops(sq) > EXPAND_OPS:
        return sp.sqrt(sq)
    return sp.sqrt(guard.expand(sq, fallback=keep(sq)))
