"""C99 printer of the SymPy kernels and of the shared control layer's law blocks
(subclasses SymPy's :class:`C99CodePrinter`).

Decisions (each keeps the output exact to the double, free of ``pow`` for integer
exponents and valid ``-std=c99 -pedantic`` C):

* The spec's real type (:class:`codegen.c.real.Real`, one file for double and float):
  numbers print as its literals, ``NAME_REAL_C(<decimal>)``
  (:func:`codegen.c.literals.real_literal`): an Integer ``2`` as ``NAME_REAL_C(2.0)``, a
  Rational ``p/q`` as the shortest decimal that reads back as the double nearest to
  ``p/q`` and as the float nearest to it (usually Python's
  ``repr(float(Fraction(p, q)))``), e.g. ``1/5`` -> ``NAME_REAL_C(0.2)``; the sign
  stays outside the macro.  A Rational coefficient of a product prints as one literal
  (``NAME_REAL_C(0.2)*x[0]``), never as a quotient.  Floats print the same way.  Every
  <math.h> call is the spec's macro (``NAME_SQRT``, ``NAME_FABS``, ``NAME_POW``; the
  float or the double function), the sign cast ``(name_real)``.
* ``b**n`` for integer ``n``: ``b*b*...*b`` (``1.0/(b*b)`` for ``n < 0``); the body
  builder (:mod:`codegen.sympy.body`) makes ``b`` a temporary first and turns
  large ``n`` into repeated squaring, so the chain is short.  ``b**(1/2)`` ->
  ``sqrt(b)``, ``b**(-1/2)`` -> ``1.0/sqrt(b)``, ``b**(k + 1/2)`` -> ``b*...*b*sqrt(b)``
  (in the macros above).  Every other exponent prints as ``pow(b, e)``.
* ``sign(a)`` -> ``((name_real)((a > 0) - (a < 0)))``: branch free, sgn(0) = 0 (and
  sgn(NaN) = 0, since comparisons with NaN are false).
* ``Abs`` -> ``fabs``; ``Piecewise`` -> nested ternaries ``((c) ? (a) : (b))``.
* In a float build (``-DNAME_FLOAT``) the same text has float literals and float
  calls, so no operand is promoted to double.
* Constants such as ``pi`` are folded before printing (never ``M_PI``, which is not
  C99); any left over print as literals.
* Every Symbol must be in the name map given to the printer (argument elements
  ``x[0]`` or temporaries); an unknown symbol or function raises
  :class:`~codegen.CodegenError` instead of printing something that would not
  compile.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Mapping

import sympy as sp
from sympy.printing.c import C99CodePrinter, known_functions_C99
from sympy.printing.precedence import PRECEDENCE, precedence

from codegen import CodegenError
from codegen.c.literals import MATH_FUNCTIONS, double_literal  # noqa: F401 (re-exported)
from codegen.c.real import Real

_MUL = PRECEDENCE["Mul"]
_ATOM = PRECEDENCE["Atom"]


class TvswarmC99Printer(C99CodePrinter):
    """C99 printer with the conventions above.  ``names`` maps SymPy symbols to
    their C spelling (``x[0]``, ``tmp3``, ``t``); ``real`` is the spelling of the
    spec's real type (:class:`codegen.c.real.Real`)."""

    printmethod = "_tvswarm_c99"

    def __init__(self, names: Mapping[sp.Symbol, str], settings: dict | None = None, *,
                 real: Real):
        # order="none": terms in SymPy's canonical argument order (deterministic,
        # hash-seed independent, and much faster than sorting every Add again);
        # user_functions: SymPy's C name of each math function -> the spec's macro
        s = {"strict": True, "order": "none",
             "user_functions": {k: real.fn(c) for k, c in known_functions_C99.items()
                                if isinstance(c, str) and c in MATH_FUNCTIONS}}
        s.update(settings or {})
        super().__init__(s)
        self._names = dict(names)
        self._real = real
        self._lit = real.literal

    # -- entry point ---------------------------------------------------------------

    def expr(self, e: sp.Basic) -> str:
        """Print one expression (no statement, no assignment)."""
        try:
            return self._print(e)
        except CodegenError:
            raise
        except Exception as exc:  # PrintMethodNotImplementedError and friends
            raise CodegenError(f"cannot print {type(e).__name__} expression as C: {exc}".split("\n")[0]) from None

    # -- precedence of what we print ----------------------------------------------

    def _prec(self, item) -> int:
        """Precedence of the C text we emit for ``item`` (integer powers are printed
        as products, so they bind like a Mul, not like a Pow)."""
        if isinstance(item, sp.Pow):
            e = item.exp
            if e.is_Rational and e == sp.Rational(1, 2):
                return _ATOM  # sqrt(b)
            if e.is_Integer or (e.is_Rational and e.q == 2):
                return _MUL
            return _ATOM  # pow(b, e)
        if isinstance(item, (sp.Rational, sp.Float)) and item < 0:
            return PRECEDENCE["Add"]
        if isinstance(item, sp.Piecewise) or isinstance(item, sp.sign):
            return _ATOM  # printed fully parenthesised
        return precedence(item)

    def _is_product_pow(self, item) -> bool:
        """Powers we print as a product or quotient (``b*b``, ``1.0/(b*b)``,
        ``b*sqrt(b)``)."""
        if not isinstance(item, sp.Pow):
            return False
        e = item.exp
        return (e.is_Integer and e != 1) or (e.is_Rational and e.q == 2 and e != sp.Rational(1, 2))

    def parenthesize(self, item, level, strict=False):
        # A power printed as a product is always bracketed as an operand: SymPy's
        # Mul printer compares against the precedence of the *whole* product, which
        # is that of an Add when the coefficient is negative (``-a/b**2`` must not
        # become ``-a/b*b``).
        if self._is_product_pow(item):
            return "(%s)" % self._print(item)
        p = self._prec(item)
        if p < level or (not strict and p <= level):
            return "(%s)" % self._print(item)
        return self._print(item)

    # -- atoms -----------------------------------------------------------------------

    def _print_Symbol(self, expr):
        try:
            return self._names[expr]
        except KeyError:
            raise CodegenError(f"symbol {expr.name!r} has no C name in this function "
                               f"(free symbol left in a generated expression)") from None

    _print_Dummy = _print_Symbol

    def _print_Integer(self, expr):
        return self._lit(int(expr))

    def _print_Rational(self, expr):
        return self._lit(Fraction(int(expr.p), int(expr.q)))

    def _print_Float(self, expr):
        return self._lit(float(expr))

    def _print_Zero(self, expr):
        return self._lit(0)

    def _print_One(self, expr):
        return self._lit(1)

    def _print_NegativeOne(self, expr):
        return self._lit(-1)

    def _print_Half(self, expr):
        return self._lit(Fraction(1, 2))

    def _print_NumberSymbol(self, expr):
        return self._lit(float(expr.evalf(40)))

    _print_Pi = _print_NumberSymbol
    _print_Exp1 = _print_NumberSymbol
    _print_GoldenRatio = _print_NumberSymbol
    _print_EulerGamma = _print_NumberSymbol
    _print_Catalan = _print_NumberSymbol

    def _print_not_finite(self, expr):
        raise CodegenError(f"the derivation contains {expr} (not a finite number); "
                           f"check the cost for a singularity")

    _print_Infinity = _print_not_finite
    _print_NegativeInfinity = _print_not_finite
    _print_ComplexInfinity = _print_not_finite
    _print_NaN = _print_not_finite

    def _print_ImaginaryUnit(self, expr):
        raise CodegenError("the derivation is complex-valued (contains I)")

    def _print_BooleanTrue(self, expr):
        return "1"

    def _print_BooleanFalse(self, expr):
        return "0"

    # -- operators ------------------------------------------------------------------

    def _print_Mul(self, expr):
        c, rest = expr.as_coeff_Mul()
        if c.is_Rational and not c.is_Integer and rest is not sp.S.One:
            # print the Rational coefficient as one literal in SymPy's own layout
            # (numerator/denominator split): a marker symbol stands in for it
            marker = sp.Dummy("c")
            self._names[marker] = self._lit(Fraction(abs(int(c.p)), int(c.q)))
            try:
                head = (sp.S.NegativeOne, marker) if c < 0 else (marker,)
                return super()._print_Mul(sp.Mul(*head, *sp.Mul.make_args(rest), evaluate=False))
            finally:
                del self._names[marker]
        return super()._print_Mul(expr)

    def _chain(self, base, n: int) -> str:
        b = self._print(base) if self._prec(base) >= _ATOM or base.is_Symbol else "(%s)" % self._print(base)
        return "*".join([b] * n)

    def _print_Pow(self, expr):
        b, e = expr.base, expr.exp
        if e.is_Integer:
            n = int(e)
            one = self._lit(1)
            if n == 0:
                return one
            if n == 1:
                return self._print(b)
            if n > 0:
                return self._chain(b, n)
            if n == -1:
                return "%s/%s" % (one, self.parenthesize(b, _MUL))
            return "%s/(%s)" % (one, self._chain(b, -n))
        if e.is_Rational and e.q == 2:
            n = int(e.p)
            root = "%s(%s)" % (self._real.fn("sqrt"), self._print(b))
            k = (abs(n) - 1) // 2
            body = root if k == 0 else "%s*%s" % (self._chain(b, k), root)
            one = self._lit(1)
            return body if n > 0 else ("%s/%s" % (one, body) if k == 0 else "%s/(%s)" % (one, body))
        return "%s(%s, %s)" % (self._real.fn("pow"), self._print(b), self._print(e))

    def _print_sign(self, expr):
        a = expr.args[0]
        inner = self.parenthesize(a, PRECEDENCE["Relational"] + 1, strict=True) \
            if not (a.is_Symbol or a.is_Number) else self._print(a)
        return "((%s)((%s > 0) - (%s < 0)))" % (self._real.ctype, inner, inner)

    def _print_Abs(self, expr):
        return "%s(%s)" % (self._real.fn("fabs"), self._print(expr.args[0]))

    def _print_Piecewise(self, expr):
        pairs = expr.args
        if pairs[-1].cond != sp.true:
            raise CodegenError("Piecewise without a default (True) branch")
        text = "(%s)" % self._print(pairs[-1].expr)
        for e, c in reversed(pairs[:-1]):
            text = "((%s) ? (%s) : %s)" % (self._print(c), self._print(e), text)
        return text

    def _print_Relational(self, expr):
        op = expr.rel_op
        if op not in ("<", "<=", ">", ">=", "==", "!="):
            raise CodegenError(f"relation {op} has no C spelling")
        return "%s %s %s" % (self._print(expr.lhs), op, self._print(expr.rhs))

    def _print_Function(self, expr):
        name = type(expr).__name__
        if name == "DiracDelta":
            raise CodegenError("the derivation contains DiracDelta (a cost that is not twice "
                               "differentiable, e.g. abs(...) in the Hessian); Assumption as1 "
                               "requires a twice differentiable cost")
        return super()._print_Function(expr)
