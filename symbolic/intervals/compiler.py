"""Compiler: SymPy tree -> straight-line program of dual-interval closures
(section 3 of :mod:`symbolic.intervals`).

One handler per SymPy node class, registered in a dispatch table with
``@_handles``; common subexpressions are compiled once into one register.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Callable

import sympy as sp
from flint import arb, fmpq, fmpz

from .logistic import logistic_groups
from .primitives import _ball_iv, _EMPTY, _iv_mul, _UNDEF, _UNDEF_D, _ZERO
from .dual import (
    _c_and,
    _c_not,
    _c_or,
    _d_add,
    _d_exp,
    _d_log,
    _d_logistic_pow,
    _d_max,
    _d_min,
    _d_mul,
    _d_mul2,
    _d_piecewise,
    _d_powi,
    _d_powq,
    _heaviside_value,
    _lift,
    _locally_constant,
    _RELATIONS,
    _scale,
    _UNARY_OPS,
)


_HANDLERS: dict[type, Callable[["_Compiler", sp.Basic], int]] = {}
_LOOKUP_CACHE: dict[type, Callable] = {}


def _handles(*classes):
    def deco(fn):
        for cls in classes:
            _HANDLERS[cls] = fn
        return fn

    return deco


def _handler_for(cls: type):
    try:
        return _LOOKUP_CACHE[cls]
    except KeyError:
        pass
    for base in cls.__mro__:
        if base in _HANDLERS:
            _LOOKUP_CACHE[cls] = _HANDLERS[base]
            return _HANDLERS[base]
    raise TypeError(f"unsupported SymPy node type {cls.__name__!r}")


class _Compiler:
    def __init__(self, symbols: Sequence[sp.Symbol]):
        self.n_inputs = len(symbols)
        self.slots = {s: i for i, s in enumerate(symbols)}
        self.code: list[tuple[Callable, tuple[int, ...]]] = []
        self.memo: dict[sp.Basic, int] = {}

    def reg(self, expr: sp.Basic) -> int:
        """Register holding ``expr`` (common subexpressions compiled once)."""
        try:
            return self.memo[expr]
        except KeyError:
            pass
        r = _handler_for(type(expr))(self, expr)
        self.memo[expr] = r
        return r

    def emit(self, fn: Callable, *args: int) -> int:
        self.code.append((fn, args))
        return self.n_inputs + len(self.code) - 1

    def const(self, iv) -> int:
        value = (iv, _EMPTY)
        return self.emit(lambda: value)


def _float_to_arb(x: sp.Float) -> arb:
    """The binary value of a finite SymPy Float as an arb ball, through the public
    exact conversion ``sp.Rational(x)`` = p / 2**k (a Float is a dyadic rational):
    ``arb(fmpq)`` rounds outward only when p is wider than the working precision
    (``arb ** negative fmpz`` would not be exact even then)."""
    if not x.is_finite:
        raise TypeError(f"unsupported SymPy node type 'Float' (special value {x})")
    r = sp.Rational(x)
    return arb(fmpq(int(r.p), int(r.q)))   # exact unless p has more bits than ctx.prec


@_handles(sp.Symbol)
def _h_symbol(c: _Compiler, e: sp.Symbol) -> int:
    try:
        return c.slots[e]
    except KeyError:
        raise ValueError(f"symbol {e} is not one of the box symbols") from None


def _rational_iv(e: sp.Rational):
    if e.q == 1:
        return _ball_iv(arb(fmpz(int(e.p))))
    return _ball_iv(arb(fmpz(int(e.p))) / arb(fmpz(int(e.q))))


@_handles(sp.Rational)  # includes Integer
def _h_rational(c, e):
    return c.const(_rational_iv(e))


@_handles(sp.Float)
def _h_float(c, e):
    return c.const(_ball_iv(_float_to_arb(e)))


_CONSTANTS = {
    type(sp.pi): lambda: arb.pi(),
    type(sp.E): lambda: arb.const_e(),
    type(sp.EulerGamma): lambda: arb.const_euler(),
    type(sp.Catalan): lambda: arb.const_catalan(),
    type(sp.GoldenRatio): lambda: (1 + arb(5).sqrt()) / 2,
}


@_handles(*_CONSTANTS)
def _h_number_symbol(c, e):
    return c.const(_ball_iv(_CONSTANTS[type(e)]()))


@_handles(sp.Add)
def _h_add(c, e):
    return c.emit(_d_add, *[c.reg(a) for a in e.args])


def _d_cmul(civ):
    """Multiplication by a constant interval (cheaper than the general rule)."""

    def op(u):
        uv, ug = u
        if uv is _UNDEF:
            return _UNDEF_D
        v = _iv_mul(civ, uv)
        if ug is None:
            return (v, None)
        return (v, _scale(civ, ug) if ug else _EMPTY)

    return op


@_handles(sp.Mul)
def _h_mul(c, e):
    coeff, rest = e.as_coeff_Mul()
    if coeff is not sp.S.One and rest is not sp.S.One and isinstance(coeff, sp.Rational):
        civ = _rational_iv(coeff)
        return c.emit(_d_cmul(civ), c.reg(rest))
    regs = _logistic_regs(c, e)
    if regs is not None:
        return regs[0] if len(regs) == 1 else c.emit(_d_mul, *regs)
    return c.emit(_d_mul, *[c.reg(a) for a in e.args])


def _logistic_regs(c, e):
    """Registers of the factors of ``e`` with each e^{ju} (1 + e^u)^-k group as one
    σ(u)^a σ(−u)^b (:mod:`.logistic`: u enters once, so the enclosure is tight), or
    None when ``e`` has no such factor."""
    found = logistic_groups(e)
    if found is None:
        return None
    groups, rest = found
    regs = [c.emit(_d_logistic_pow(a, b), c.reg(u)) for u, a, b in groups if a or b]
    return regs + [c.reg(f) for f in rest] or [c.const(_rational_iv(sp.S.One))]


@_handles(sp.Pow)
def _h_pow(c, e):
    base, ex = e.args
    if isinstance(ex, sp.Float):
        ex = sp.Rational(ex)  # exact binary value of the float exponent
    if isinstance(ex, sp.Integer):
        regs = _logistic_regs(c, e) if ex < 0 else None
        if regs is not None and len(regs) == 1:
            return regs[0]
        return c.emit(_d_powi(int(ex)), c.reg(base))
    if isinstance(ex, sp.Rational):
        return c.emit(_d_powq(int(ex.p), int(ex.q)), c.reg(base))
    # symbolic exponent: b**w = exp(w*log(b)), real only for b > 0
    return c.emit(_d_pow_general, c.reg(base), c.reg(ex))


def _d_pow_general(b, w):
    """b**w for a non-constant exponent: exp(w*log(b)); undefined unless b > 0."""
    if b[0] is _UNDEF or not b[0][0] > _ZERO:
        return _UNDEF_D
    return _d_exp(_d_mul2(w, _d_log(b)))


@_handles(*_UNARY_OPS)
def _h_unary(c, e):
    if len(e.args) != 1:
        raise TypeError(f"unsupported SymPy node type {type(e).__name__!r} with {len(e.args)} args")
    op = next(_UNARY_OPS[b] for b in type(e).__mro__ if b in _UNARY_OPS)
    return c.emit(op, c.reg(e.args[0]))


@_handles(sp.Heaviside)
def _h_heaviside(c, e):
    h0 = e.args[1] if len(e.args) > 1 else sp.Rational(1, 2)
    if not isinstance(h0, sp.Rational):  # Integer is a Rational
        raise TypeError(f"unsupported SymPy node type 'Heaviside' with H(0) = {h0}")
    h0_iv = _rational_iv(h0)
    return c.emit(_lift(_heaviside_value(h0_iv), _locally_constant), c.reg(e.args[0]))


@_handles(sp.Max)
def _h_max(c, e):
    return c.emit(_d_max, *[c.reg(a) for a in e.args])


@_handles(sp.Min)
def _h_min(c, e):
    return c.emit(_d_min, *[c.reg(a) for a in e.args])


@_handles(*_RELATIONS)
def _h_relation(c, e):
    return c.emit(_RELATIONS[type(e)], c.reg(e.lhs), c.reg(e.rhs))


@_handles(type(sp.true))
def _h_true(c, e):
    return c.emit(lambda: True)


@_handles(type(sp.false))
def _h_false(c, e):
    return c.emit(lambda: False)


@_handles(sp.And)
def _h_and(c, e):
    return c.emit(_c_and, *[c.reg(a) for a in e.args])


@_handles(sp.Or)
def _h_or(c, e):
    return c.emit(_c_or, *[c.reg(a) for a in e.args])


@_handles(sp.Not)
def _h_not(c, e):
    return c.emit(_c_not, c.reg(e.args[0]))


@_handles(sp.Piecewise)
def _h_piecewise(c, e):
    conds = [pair.cond for pair in e.args]
    exhaustive = conds[-1] == sp.true or sp.Or(*conds) == sp.true
    regs: list[int] = []
    for pair in e.args:
        regs += [c.reg(pair.expr), c.reg(pair.cond)]
    return c.emit(_d_piecewise(bool(exhaustive)), *regs)
