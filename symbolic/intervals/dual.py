"""Dual intervals: forward-mode interval differentiation (section 2 of :mod:`symbolic.intervals`).

A dual interval is ``(value interval, gradient)`` where gradient is a dict
``{input index: interval}`` (missing = exactly zero), or None when no valid
gradient enclosure is available (value-only runs, discontinuities).  Gradient
rules are those of the Clarke generalised gradient, e.g. ``d|u| = [-1, 1] du``
where ``u`` may vanish, so the mean-value theorem of Lebourg applies to the
Lipschitz functions this can produce.  Also the three-valued conditions
(True / False / None = unknown) used by ``Piecewise``.
"""

from __future__ import annotations

from typing import Callable

import sympy as sp
from flint import arb

from .primitives import (
    _ball_iv,
    _EMPTY,
    _iv_abs,
    _iv_acos,
    _iv_add,
    _iv_asin,
    _iv_asinh,
    _iv_atan,
    _iv_cosh,
    _iv_exp,
    _iv_inv,
    _iv_log,
    _iv_logistic_pow,
    _iv_mul,
    _iv_neg,
    _iv_powi,
    _iv_powq,
    _iv_rsqrt,
    _iv_sign,
    _iv_sincos,
    _iv_sinh,
    _iv_sqrt,
    _iv_sub,
    _iv_tan,
    _iv_tanh,
    _max2,
    _min2,
    _MONE,
    _ONE,
    _ONE_IV,
    _strictly_nonzero,
    _TWO,
    _UNDEF,
    _UNDEF_D,
    _UNIT_IV,
    _ZERO,
    _ZERO_IV,
)


def _scale(fp, grad):
    return {k: _iv_mul(fp, g) for k, g in grad.items()}


def _grad_add(grads):
    if any(g is None for g in grads):
        return None
    out: dict = {}
    for g in grads:
        for k, gk in g.items():
            out[k] = _iv_add(out[k], gk) if k in out else gk
    return out


def _grad_hull(grads):
    """Interval hull of several gradients (Clarke gradient of max/min)."""
    if any(g is None for g in grads):
        return None
    if len(grads) == 1:
        return grads[0]
    keys = set().union(*grads)
    return {
        k: _hull_many([g.get(k, _ZERO_IV) for g in grads]) for k in keys
    }


def _hull_many(ivs):
    return (min(a[0] for a in ivs), max(a[1] for a in ivs))


def _lift(value_fn, deriv_fn):
    """Unary dual op from a value enclosure and a derivative rule.

    ``deriv_fn(u, f_u)`` returns an enclosure of f' over ``u`` (it may use the
    already computed value enclosure ``f_u``), or None if f is not
    differentiable/Lipschitz there.
    """

    def op(u):
        uv, ug = u
        if uv is _UNDEF:
            return _UNDEF_D
        v = value_fn(uv)
        if v is _UNDEF:
            return _UNDEF_D
        if ug is None:
            return (v, None)
        if not ug:
            return (v, _EMPTY)
        fp = deriv_fn(uv, v)
        return (v, None if fp is None else _scale(fp, ug))

    return op


def _any_undef(xs) -> bool:
    return any(x[0] is _UNDEF for x in xs)


def _d_add(*xs):
    if _any_undef(xs):
        return _UNDEF_D
    v = xs[0][0]
    for x in xs[1:]:
        v = _iv_add(v, x[0])
    return (v, _grad_add([x[1] for x in xs]))


def _d_mul2(a, b):
    va, ga = a
    vb, gb = b
    if va is _UNDEF or vb is _UNDEF:
        return _UNDEF_D
    v = _iv_mul(va, vb)
    if ga is None or gb is None:
        return (v, None)
    out = _scale(vb, ga)
    for k, g in gb.items():
        t = _iv_mul(va, g)
        out[k] = _iv_add(out[k], t) if k in out else t
    return (v, out)


def _d_mul(*xs):
    acc = xs[0]
    for x in xs[1:]:
        acc = _d_mul2(acc, x)
    return acc


def _d_neg(a):
    v, g = a
    if v is _UNDEF:
        return _UNDEF_D
    return (_iv_neg(v), None if g is None else {k: _iv_neg(t) for k, t in g.items()})


def _d_max(*xs):
    if _any_undef(xs):
        return _UNDEF_D
    lo = max(x[0][0] for x in xs)
    hi = max(x[0][1] for x in xs)
    active = [x for x in xs if x[0][1] >= lo]  # could attain the max somewhere
    return ((lo, hi), _grad_hull([x[1] for x in active]))


def _d_min(*xs):
    if _any_undef(xs):
        return _UNDEF_D
    lo = min(x[0][0] for x in xs)
    hi = min(x[0][1] for x in xs)
    active = [x for x in xs if x[0][0] <= hi]
    return ((lo, hi), _grad_hull([x[1] for x in active]))


def _sign_iv(u):
    if u[0] > _ZERO:
        return _ONE_IV
    if u[1] < _ZERO:
        return (_MONE, _MONE)
    return _UNIT_IV  # Clarke gradient of |.| at 0


def _locally_constant(u, _v):
    return _ZERO_IV if _strictly_nonzero(u) else None


def _heaviside_value(h0):
    def op(a):
        a0, a1 = a
        if a0 > _ZERO:
            return _ONE_IV
        if a1 < _ZERO:
            return _ZERO_IV
        parts = [h0]
        if a1 > _ZERO:
            parts.append(_ONE_IV)
        if a0 < _ZERO:
            parts.append(_ZERO_IV)
        return _hull_many(parts)

    return op


_d_abs = _lift(_iv_abs, lambda u, v: _sign_iv(u))
_d_sqr = _lift(lambda a: _iv_powi(a, 2), lambda u, v: _iv_mul((_TWO, _TWO), u))
_d_sqrt = _lift(_iv_sqrt, lambda u, v: _iv_inv(_iv_mul((_TWO, _TWO), v)))
_d_rsqrt = _lift(
    _iv_rsqrt, lambda u, v: _iv_mul((arb(-0.5), arb(-0.5)), _iv_powi(v, 3))
)
_d_inv = _lift(_iv_inv, lambda u, v: _iv_neg(_iv_powi(v, 2)))
_d_exp = _lift(_iv_exp, lambda u, v: v)
_d_log = _lift(_iv_log, lambda u, v: _iv_inv(u))


def _d_sin(u):
    uv, ug = u
    if uv is _UNDEF:
        return _UNDEF_D
    s, c = _iv_sincos(uv)
    if ug is None:
        return (s, None)
    return (s, _scale(c, ug) if ug else _EMPTY)


def _d_cos(u):
    uv, ug = u
    if uv is _UNDEF:
        return _UNDEF_D
    s, c = _iv_sincos(uv)
    if ug is None:
        return (c, None)
    return (c, _scale(_iv_neg(s), ug) if ug else _EMPTY)


def _tanh_deriv(u, v):
    lo, hi = _iv_sub(_ONE_IV, _iv_powi(v, 2))
    return (_max2(lo, _ZERO), _min2(hi, _ONE))


def _asin_deriv(u, v):
    return _iv_rsqrt(_iv_sub(_ONE_IV, _iv_powi(u, 2)))


_UNARY_OPS: dict[type, Callable] = {
    sp.exp: _d_exp,
    sp.log: _d_log,
    sp.sin: _d_sin,
    sp.cos: _d_cos,
    sp.tan: _lift(_iv_tan, lambda u, v: _iv_add(_ONE_IV, _iv_powi(v, 2))),
    sp.atan: _lift(_iv_atan, lambda u, v: _iv_inv(_iv_add(_ONE_IV, _iv_powi(u, 2)))),
    sp.asin: _lift(_iv_asin, _asin_deriv),
    sp.acos: _lift(_iv_acos, lambda u, v: _iv_neg(_asin_deriv(u, v))),
    sp.tanh: _lift(_iv_tanh, _tanh_deriv),
    sp.sinh: _lift(_iv_sinh, lambda u, v: _iv_cosh(u)),
    sp.cosh: _lift(_iv_cosh, lambda u, v: _iv_sinh(u)),
    sp.asinh: _lift(
        _iv_asinh, lambda u, v: _iv_rsqrt(_iv_add(_ONE_IV, _iv_powi(u, 2)))
    ),
    sp.Abs: _d_abs,
    sp.sign: _lift(_iv_sign, _locally_constant),
}


_IV_SIGMA = _iv_logistic_pow(1, 0)
_IV_SIGMA_NEG = _iv_logistic_pow(0, 1)


def _d_logistic_pow(a: int, b: int):
    """u -> sigma(u)^a sigma(-u)^b (:func:`~.primitives._iv_logistic_pow`); its
    derivative is f(u) (a sigma(-u) - b sigma(u))."""
    value = _iv_logistic_pow(a, b)
    ca, cb = _ball_iv(arb(a)), _ball_iv(arb(b))

    def deriv(u, v):
        return _iv_mul(v, _iv_sub(_iv_mul(ca, _IV_SIGMA_NEG(u)), _iv_mul(cb, _IV_SIGMA(u))))

    return _lift(value, deriv)


def _d_powi(n: int):
    if n == 2:
        return _d_sqr
    if n == -1:
        return _d_inv
    nn = (arb(n), arb(n))
    return _lift(lambda a: _iv_powi(a, n), lambda u, v: _iv_mul(nn, _iv_powi(u, n - 1)))


def _d_powq(p: int, q: int):
    if (p, q) == (1, 2):
        return _d_sqrt
    if (p, q) == (-1, 2):
        return _d_rsqrt
    r = _ball_iv(arb(p) / q)

    return _lift(
        lambda a: _iv_powq(a, p, q), lambda u, v: _iv_mul(r, _iv_powq(u, p - q, q))
    )


# --- three-valued conditions (True / False / None = unknown) for Piecewise --
# A condition on a possibly undefined operand is _UNDEF_COND (propagated).

_UNDEF_COND = object()


def _relation(certain, impossible):
    def op(lhs, rhs):
        if lhs[0] is _UNDEF or rhs[0] is _UNDEF:
            return _UNDEF_COND
        d = _iv_sub(lhs[0], rhs[0])
        if certain(d):
            return True
        if impossible(d):
            return False
        return None

    return op


_RELATIONS = {
    sp.StrictLessThan: _relation(lambda d: d[1] < _ZERO, lambda d: d[0] >= _ZERO),
    sp.LessThan: _relation(lambda d: d[1] <= _ZERO, lambda d: d[0] > _ZERO),
    sp.StrictGreaterThan: _relation(lambda d: d[0] > _ZERO, lambda d: d[1] <= _ZERO),
    sp.GreaterThan: _relation(lambda d: d[0] >= _ZERO, lambda d: d[1] < _ZERO),
    sp.Equality: _relation(
        lambda d: d[0] == _ZERO and d[1] == _ZERO, _strictly_nonzero
    ),
    sp.Unequality: _relation(
        _strictly_nonzero, lambda d: d[0] == _ZERO and d[1] == _ZERO
    ),
}


def _c_and(*cs):
    if any(c is _UNDEF_COND for c in cs):
        return _UNDEF_COND
    if any(c is False for c in cs):
        return False
    return True if all(c is True for c in cs) else None


def _c_or(*cs):
    if any(c is _UNDEF_COND for c in cs):
        return _UNDEF_COND
    if any(c is True for c in cs):
        return True
    return False if all(c is False for c in cs) else None


def _c_not(c):
    return c if c is None or c is _UNDEF_COND else not c


def _d_piecewise(exhaustive: bool):
    """Union of the branches whose condition may hold (first-match semantics).

    The gradient is kept only when a single branch is selected on the whole
    box (the function then *is* that branch there).
    """

    def op(*args):
        chosen = []
        settled = False
        for i in range(0, len(args), 2):
            cond = args[i + 1]
            if cond is _UNDEF_COND:
                return _UNDEF_D
            if cond is False:
                continue
            if args[i][0] is _UNDEF:
                return _UNDEF_D
            chosen.append(args[i])
            if cond is True:
                settled = True
                break
        if not settled and not exhaustive:
            return _UNDEF_D  # some point may match no branch: undefined
        if not chosen:
            return _UNDEF_D
        if len(chosen) == 1:
            return chosen[0]
        return (_hull_many([c[0] for c in chosen]), None)

    return op
