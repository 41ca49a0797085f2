"""Public evaluator: :class:`Interval`, :class:`IntervalEvaluator`, :func:`compile_interval`
(section 4 of :mod:`symbolic.intervals`).

A SymPy expression (or list of them) is compiled once and run on boxes, in
value mode (rigorous enclosures) or dual mode (value plus Clarke-gradient
enclosure).  See the rigour contract in :mod:`symbolic.intervals`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import NamedTuple

import sympy as sp
from flint import arb, ctx

from .primitives import DEFAULT_PREC, _dn, _is_finite_iv, _ONE_IV, _up, _ZERO_IV
from .compiler import _Compiler
from .box import Box


class Interval(NamedTuple):
    """Closed interval with exact ``arb`` endpoints (possibly infinite)."""

    lo: arb
    hi: arb

    @property
    def is_finite(self) -> bool:
        return _is_finite_iv(self)

    def lower_float(self) -> float:
        """Float <= lo (rounded toward -inf)."""
        return _float_down(self.lo)

    def upper_float(self) -> float:
        """Float >= hi (rounded toward +inf)."""
        return _float_up(self.hi)

    def ball(self) -> arb:
        """An arb ball containing the interval (not finite if unbounded)."""
        if not self.is_finite:
            return arb.nan()
        return self.lo.union(self.hi)

    def contains(self, x) -> bool:
        """True if the number/ball ``x`` certainly lies in the interval."""
        b = x if isinstance(x, arb) else arb(x)
        return bool(self.lo <= b and b <= self.hi)


def _float_up(x: arb) -> float:
    x = _up(x)
    f = float(x)
    if arb(f) < x:
        f = math.nextafter(f, math.inf)
    return f


def _float_down(x: arb) -> float:
    x = _dn(x)
    f = float(x)
    if arb(f) > x:
        f = math.nextafter(f, -math.inf)
    return f


def _as_expr_list(expr_or_exprs) -> tuple[list[sp.Expr], bool]:
    if isinstance(expr_or_exprs, sp.MatrixBase):
        return list(expr_or_exprs), False
    if isinstance(expr_or_exprs, sp.Basic):
        return [expr_or_exprs], True
    if isinstance(expr_or_exprs, (int, float)):
        return [_number(expr_or_exprs)], True
    if isinstance(expr_or_exprs, Iterable):
        out = [_number(e) if isinstance(e, (int, float)) else e for e in expr_or_exprs]
        if not out or not all(isinstance(e, sp.Basic) for e in out):
            raise TypeError("expected SymPy expressions")
        return out, False
    raise TypeError(f"expected a SymPy expression, got {type(expr_or_exprs).__name__}")


def _number(v):
    return sp.Integer(v) if isinstance(v, int) else sp.Float(v)


class IntervalEvaluator:
    """A SymPy expression (or list of them) compiled once for box evaluation.

    ``evaluate`` returns rigorous enclosures (see module docstring);
    ``evaluate_with_gradient`` additionally returns an enclosure of the
    (Clarke) gradient over the box, or None where the expression is not
    known to be Lipschitz on the box (sign/Heaviside/Piecewise switching).
    """

    def __init__(self, expr_or_exprs, symbols: Sequence[sp.Symbol], prec: int = DEFAULT_PREC):
        exprs, scalar = _as_expr_list(expr_or_exprs)
        self.symbols = tuple(symbols)
        if len(set(self.symbols)) != len(self.symbols):
            raise ValueError("symbols must be distinct")
        self.prec = int(prec)
        self.scalar = scalar
        self.exprs = tuple(exprs)
        comp = _Compiler(self.symbols)
        with ctx.workprec(self.prec):
            self._outputs = tuple(comp.reg(e) for e in exprs)
        self._code = tuple(comp.code)

    def __len__(self) -> int:
        return len(self._outputs)

    # -- internal: run on lists of dual inputs (call under workprec) --------
    def _run(self, inputs: list) -> list:
        regs = list(inputs)
        append = regs.append
        for fn, args in self._code:
            append(fn(*[regs[i] for i in args]))
        return [regs[i] for i in self._outputs]

    def _inputs(self, bounds, with_grad: bool) -> list:
        if with_grad:
            return [((arb(lo), arb(hi)), {j: _ONE_IV}) for j, (lo, hi) in enumerate(bounds)]
        return [((arb(lo), arb(hi)), None) for lo, hi in bounds]

    def _bounds(self, box) -> tuple:
        if isinstance(box, Box):
            if box.symbols != self.symbols:
                box = Box.from_mapping({s: box[s] for s in self.symbols})
            return box.bounds
        if isinstance(box, Mapping):
            return tuple((float(box[s][0]), float(box[s][1])) for s in self.symbols)
        bounds = tuple((float(lo), float(hi)) for lo, hi in box)
        if len(bounds) != len(self.symbols):
            raise ValueError("box has the wrong dimension")
        return bounds

    # -- public --------------------------------------------------------------
    def evaluate(self, box) -> Interval | list[Interval]:
        """Rigorous enclosure(s) of the expression(s) over ``box``.

        ``box`` is a :class:`Box`, a mapping symbol -> (lo, hi), or a sequence
        of (lo, hi) in symbol order.  Points are boxes with lo == hi.
        """
        bounds = self._bounds(box)
        with ctx.workprec(self.prec):
            out = [Interval(*v) for v, _ in self._run(self._inputs(bounds, False))]
        return out[0] if self.scalar else out

    def evaluate_ball(self, box) -> arb | list[arb]:
        """Like :meth:`evaluate` but as arb balls (NaN ball if unbounded)."""
        res = self.evaluate(box)
        with ctx.workprec(self.prec):
            if self.scalar:
                return res.ball()
            return [r.ball() for r in res]

    def evaluate_with_gradient(self, box):
        """(enclosure, gradient) per expression; gradient is a tuple of
        Intervals in symbol order, or None if unavailable on this box."""
        bounds = self._bounds(box)
        out = []
        with ctx.workprec(self.prec):
            for v, g in self._run(self._inputs(bounds, True)):
                grad = None
                if g is not None:
                    grad = tuple(Interval(*g.get(j, _ZERO_IV)) for j in range(len(bounds)))
                out.append((Interval(*v), grad))
        return out[0] if self.scalar else out


def compile_interval(expr_or_exprs, symbols: Sequence[sp.Symbol], prec: int = DEFAULT_PREC) -> IntervalEvaluator:
    """Compile ``expr_or_exprs`` over ``symbols`` (pure; see IntervalEvaluator)."""
    return IntervalEvaluator(expr_or_exprs, symbols, prec)
