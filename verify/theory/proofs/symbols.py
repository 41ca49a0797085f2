"""Symbols and named functions shared by the proof checks.

* t, σ > 0, α ≥ 0, β > 0, τ > 0 of Theorems theoremswarm and theoremswarmdouble;
  c (V_ii = c, Definition defswarm item 3); a (Remark Remarksingle2); the default
  R and d of the shipped potential and the radius variable r;
* :func:`as_expr` (a SymPy object for an internal value, never parses strings);
* the generic radial potential's derivatives as named undefined functions:
  :func:`dfun` gives ``V_i_j__d{k}`` for the k-th derivative of ``V_i_j``, and
  SymPy's ``Subs(Derivative(V(r), r), r, ·)`` is mapped to them.
"""

from __future__ import annotations

from fractions import Fraction

import sympy as sp
from sympy.core.function import AppliedUndef

from symbolic import guard

from .bounded import keep


T = sp.Symbol("t", real=True)
SIGMA = sp.Symbol("sigma", positive=True)
ALPHA = sp.Symbol("alpha", nonnegative=True)
BETA = sp.Symbol("beta", positive=True)
TAU = sp.Symbol("tau", positive=True)
CONST = sp.Symbol("c", nonnegative=True)   # V_ii = c (Definition defswarm item 3)
A_COEF = sp.Symbol("a", real=True, nonzero=True)   # Remark Remarksingle2: (a x + g(t))^(2n)

#: law ``adaptive`` (issue 12): the constant gain β* of the augmented function and the rate γ
BETA_STAR = sp.Symbol("beta_star", positive=True)
GAMMA = sp.Symbol("gamma", positive=True)


def edge_beta(i: int, j: int) -> sp.Symbol:
    """The adaptive gain β_ij = β_ji of edge {i, j} (0-based agents; named ``b{i}_{j}``
    with 1-based i < j, so both ends use the same symbol)."""
    a, b = sorted((i, j))
    return sp.Symbol(f"b{a + 1}_{b + 1}", positive=True)


DEFAULT_R = sp.Integer(5)
DEFAULT_D = sp.Rational(1, 2)
RVAR = sp.Symbol("r", positive=True)


def as_expr(x) -> sp.Basic:
    """A SymPy object for an internal value (never parses strings)."""
    if isinstance(x, sp.Basic):
        return x
    if isinstance(x, bool):
        raise TypeError("bool is not an expression")
    if isinstance(x, int):
        return sp.Integer(x)
    if isinstance(x, Fraction):
        return sp.Rational(x.numerator, x.denominator)
    if isinstance(x, float):
        return sp.Float(x)
    raise TypeError(f"not an expression: {type(x).__name__}")


_DERIV: dict[str, tuple[str, int]] = {}


def dfun(base: str, k: int) -> sp.FunctionClass:
    """The k-th derivative of the potential function named ``base``, as an undefined
    function ``base__d{k}`` (k = 0 is the function itself)."""
    if k == 0:
        return sp.Function(base)
    name = f"{base}__d{k}"
    _DERIV[name] = (base, k)
    return sp.Function(name)


def base_and_order(name: str) -> tuple[str, int]:
    return _DERIV.get(name, (name, 0))


def _is_subs_of_derivative(e: sp.Basic) -> bool:
    return (isinstance(e, sp.Subs) and isinstance(e.expr, sp.Derivative)
            and isinstance(e.expr.expr, AppliedUndef) and len(e.variables) == 1
            and len(e.expr.expr.args) == 1 and e.expr.expr.args[0] == e.variables[0])


def _subs_to_func(e: sp.Subs) -> sp.Expr:
    f = e.expr.expr.func
    order = sum(c for _, c in e.expr.variable_count)
    base, k = base_and_order(f.__name__)
    return dfun(base, k + order)(guard.expand(e.point[0], fallback=keep(e.point[0])))
