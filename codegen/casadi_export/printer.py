"""SymPy expressions of a :class:`~symbolic.law.program.LawProgram` printed as CasADi
``SX``: the same role as the C layer's printer (:mod:`codegen.c.printer`), for the
CasADi target.  A dispatch over SymPy node types, never over law blocks: the sign
placeholder ``SGN`` becomes the law's sign function given by the caller, every other
node its CasADi operation.  A node with no CasADi counterpart raises
:class:`codegen.ExportError` naming the law and the node.
"""

from __future__ import annotations

import functools
import math
from typing import Callable, Mapping

import casadi as ca
import sympy as sp

from codegen import ExportError

#: SymPy function classes -> the CasADi function of one SX argument
_UNARY: dict[type, Callable] = {
    sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp, sp.log: ca.log,
    sp.tanh: ca.tanh, sp.atan: ca.atan, sp.sinh: ca.sinh, sp.cosh: ca.cosh,
    sp.Abs: ca.fabs, sp.sign: ca.sign, sp.asin: ca.asin, sp.acos: ca.acos,
}

_RELATIONS: dict[type, Callable] = {
    sp.StrictLessThan: lambda a, b: a < b, sp.LessThan: lambda a, b: a <= b,
    sp.StrictGreaterThan: lambda a, b: a > b, sp.GreaterThan: lambda a, b: a >= b,
}


class CasadiPrinter:
    """``expr -> SX`` with ``names`` mapping SymPy symbols to SX (or numbers) and
    ``sign`` the law's sign function (applied to the SX argument of ``SGN``);
    ``what`` names the law in errors."""

    def __init__(self, names: Mapping[sp.Symbol, object], sign: Callable, sgn: sp.Function,
                 what: str):
        self.names, self.sign, self.sgn, self.what = dict(names), sign, sgn, what

    def __call__(self, e: sp.Basic):
        return self._print(e)

    def _fail(self, e, why: str):
        raise ExportError(f"{self.what}: the CasADi target cannot print {why} "
                          f"({type(e).__name__}: {sp.sstr(e)})")

    def _print(self, e):
        if isinstance(e, sp.Symbol):
            if e not in self.names:
                self._fail(e, f"the symbol {e} (not an input of the exported Function)")
            v = self.names[e]
            return v if isinstance(v, ca.SX) else ca.SX(float(v))
        if e is sp.pi:
            return ca.SX(math.pi)
        if e is sp.E:
            return ca.SX(math.e)
        if isinstance(e, sp.Number):
            if not e.is_finite:
                self._fail(e, "a non-finite constant")
            return ca.SX(float(e))
        if isinstance(e, sp.Add):
            acc = self._print(e.args[0])
            for a in e.args[1:]:
                acc = acc + self._print(a)
            return acc
        if isinstance(e, sp.Mul):
            acc = self._print(e.args[0])
            for a in e.args[1:]:
                acc = acc * self._print(a)
            return acc
        if isinstance(e, sp.Pow):
            base, ex = e.args
            if ex.is_Integer:
                return ca.constpow(self._print(base), float(ex))
            if ex == sp.S.Half:
                return ca.sqrt(self._print(base))
            return ca.power(self._print(base), self._print(ex))
        if isinstance(e, sp.Piecewise):
            return self._piecewise(e)
        if isinstance(e, sp.Function) and e.func == self.sgn:
            return self.sign(self._print(e.args[0]))
        if isinstance(e, sp.Function) and type(e) in _UNARY and len(e.args) == 1:
            return _UNARY[type(e)](self._print(e.args[0]))
        return self._fail(e, "this expression")

    def _cond(self, c):
        if c is sp.true:
            return ca.SX(1.0)
        if c is sp.false:
            return ca.SX(0.0)
        if type(c) in _RELATIONS:
            return _RELATIONS[type(c)](self._print(c.lhs), self._print(c.rhs))
        if isinstance(c, (sp.And, sp.Or)):
            op = ca.logic_and if isinstance(c, sp.And) else ca.logic_or
            return functools.reduce(op, [self._cond(a) for a in c.args])
        if isinstance(c, sp.Not):
            return ca.logic_not(self._cond(c.args[0]))
        return self._fail(c, "this condition")

    def _piecewise(self, e: sp.Piecewise):
        """Nested ``if_else`` from the last piece backwards (the first true piece wins,
        as in SymPy); a piecewise without a final ``True`` piece is NaN outside."""
        acc = ca.SX(math.nan)
        for expr, cond in reversed(e.args):
            acc = ca.if_else(self._cond(cond), self._print(expr), acc)
        return acc
