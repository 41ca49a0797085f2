"""Canonical form and "reduces to 0" for the proof checks.

"Reduces to 0" (:func:`is_equal`) first compares both sides as Laurent polynomials
over their atoms (:mod:`verify.theory.proofs.fast`: exact expansion, sgn made odd
structurally, sgn(−y) → −sgn(y), x·x⁻¹ = 1); if they differ, :func:`canon` (Subs of
derivatives of V become named functions, sgn made odd, ``expand``) followed by
``cancel``/``trigsimp`` decides (this path also knows sqrt(P)² = P).  sgn terms are
otherwise left symbolic.

Every expansion and simplification goes through :mod:`symbolic.guard`: a canonical form
whose expansion overran its limits keeps the unexpanded term (still an identity, so a
comparison can only fail to reduce; such a form is not memoised), and a simplification
that overran decides nothing ("not reduced").  Past the command's budget
:class:`symbolic.guard.Undecided` stops the step (:mod:`.bounded`).
"""

from __future__ import annotations

import sympy as sp

from symbolic import guard

from .bounded import attempt, stop_if_exhausted
from .fast import poly_equal
from .symbols import as_expr, _is_subs_of_derivative, _subs_to_func


_SIGN: dict = {}


def _canon_sign(e: sp.Expr) -> sp.Expr:
    hit = _SIGN.get(e)
    if hit is not None:
        return hit
    arg, done = attempt(guard.expand, e.args[0])
    if arg.could_extract_minus_sign():
        neg, ok = attempt(guard.expand, -arg)
        out, done = -sp.sign(neg), done and ok
    else:
        out = sp.sign(arg)
    if done:
        _SIGN[e] = out
    return out


_CANON: dict = {}


def _fix_signs(out):
    if out.has(sp.sign):
        signs = {a: _canon_sign(a) for a in out.atoms(sp.sign)}
        if any(v != k for k, v in signs.items()):
            out = out.xreplace(signs)
    return out


def tidy(expr):
    """Subs of derivatives of V become named functions and sgn arguments are made
    canonical (sgn(−y) → −sgn(y)); no global expansion."""
    if isinstance(expr, sp.MatrixBase):
        return sp.ImmutableMatrix(expr.shape[0], expr.shape[1], [tidy(e) for e in expr])
    out = as_expr(expr)
    if out.has(sp.Subs):
        out = out.replace(_is_subs_of_derivative, _subs_to_func)
    return _fix_signs(out)


def canon(expr):
    """Canonical form used for 'reduces to 0': :func:`tidy`, then ``expand``."""
    if isinstance(expr, sp.MatrixBase):
        return sp.ImmutableMatrix(expr.shape[0], expr.shape[1], [canon(e) for e in expr])
    expr = as_expr(expr)
    hit = _CANON.get(expr)
    if hit is not None:
        return hit
    out = tidy(expr)
    out, done = attempt(guard.expand, out)
    if out.has(sp.sign):
        out2 = _fix_signs(out)
        if out2 is not out:
            out, ok = attempt(guard.expand, out2)
            done = done and ok
    if len(_CANON) > 200000:   # pragma: no cover - bound the memo
        _CANON.clear()
    if done:
        _CANON[expr] = out
    return out


def clear_memos() -> None:
    """Forget the memoised canonical forms (:func:`verify.theory.proofs.bounded.clear_memos`)."""
    _CANON.clear()
    _SIGN.clear()


def is_zero(expr) -> bool:
    e = canon(expr)
    if isinstance(e, sp.MatrixBase):
        return all(_scalar_zero(x) for x in e)
    return _scalar_zero(e)


def is_equal(lhs, rhs, fast_only: bool = False) -> bool:
    """lhs − rhs reduces to 0 (polynomial view first, then the full canonical form
    unless ``fast_only``)."""
    if isinstance(lhs, sp.MatrixBase):
        if lhs.shape != rhs.shape:
            return False
        return all(is_equal(a, b, fast_only) for a, b in zip(lhs, rhs))
    if _fast_poly_equal(lhs, rhs):
        return True
    return False if fast_only else full_equal(lhs, rhs)


def _fast_poly_equal(lhs, rhs) -> bool:
    return poly_equal(as_expr(lhs), as_expr(rhs))


#: sides larger than this (SymPy count_ops, both together) are not expanded by
#: :func:`full_equal`: the expansion of, e.g., Ẇ1 for a quartic cost (about 2800
#: operations) took minutes and its result, far above the 1500 operations that
#: :func:`_scalar_zero` still simplifies, could only help by being 0 outright.  Such a
#: relation is left to sampling ("numerical"), never called proved.
FULL_EQUAL_OPS = 2000


def full_equal(lhs, rhs) -> bool:
    """The slow path: full canonical forms (sqrt kept, so r² = P is used), then cheap
    rational / trigonometric simplification (not for sides above
    :data:`FULL_EQUAL_OPS` operations: False)."""
    if isinstance(lhs, sp.MatrixBase):
        return all(full_equal(a, b) for a, b in zip(lhs, rhs))
    if sp.count_ops(lhs) + sp.count_ops(rhs) > FULL_EQUAL_OPS:
        return False
    d = canon(lhs) - canon(rhs)
    return _scalar_zero(d) or is_zero(d)


def _scalar_zero(e: sp.Expr) -> bool:
    """0 structurally, or after cheap rational / trigonometric simplification (sgn,
    |·|, max terms stay symbolic: only tiny such expressions are simplified)."""
    if e == 0:
        return True
    ops = sp.count_ops(e)
    if e.has(sp.sign, sp.Abs, sp.Max, sp.Min):
        return ops < 30 and _reduces(guard.simplify, e)
    if e.has(sp.Subs) or ops > 1500:
        return False
    try:
        c = guard.together(e, fallback=_undecided)
        c = None if c is None else guard.cancel(c, fallback=_undecided)
        if c is None:
            return False
        if c == 0:
            return True
        if c.has(sp.sin, sp.cos, sp.tan, sp.exp, sp.sinh, sp.cosh, sp.tanh) and ops < 600:
            t = guard.trigsimp(c, fallback=_undecided)
            return t is not None and canon(t) == 0
    except (sp.PolynomialError, TypeError):  # pragma: no cover
        return False
    return False


def _undecided(unknown):
    """A decision's fallback: not reduced (None), or Undecided past the command's budget."""
    stop_if_exhausted(unknown)
    return None


def _reduces(op, e) -> bool:
    """``op(e) == 0`` (guarded); a call that overran decides nothing: False."""
    r = op(e, fallback=_undecided)
    return r is not None and r == 0
