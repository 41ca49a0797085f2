"""Rigorous interval bounds for SymPy expressions, built on python-flint ``arb``.

What this module gives
----------------------
* :func:`compile_interval` / :class:`IntervalEvaluator` -- walk a SymPy tree
  ONCE into a straight-line program (a list of closures chosen from a dispatch
  table keyed by SymPy node class) and run it on boxes.  Every register holds
  an *interval* ``(lo, hi)`` whose endpoints are exact ``arb`` numbers; each
  operation evaluates ``arb`` balls at the endpoints and keeps
  ``ball.lower()`` / ``ball.upper()``, so results are outward rounded at the
  working precision (default 64 bits).  Endpoint intervals (rather than raw
  midpoint-radius balls) keep even powers, ``Abs``, ``cosh`` ... tight:
  ``x**2`` over ``[-1, 2]`` is ``[0, 4]``.
  The same program also runs in *dual* mode: forward-mode automatic
  differentiation in interval arithmetic, which yields an enclosure of the
  (Clarke generalised) gradient over the box.
* :class:`Box` -- an ordered, frozen box ``symbol -> (lo, hi)``.
* :func:`maximize` / :func:`minimize` -- branch and bound with a priority
  queue on the upper bound, natural + mean-value enclosures and monotonicity
  (face) reduction.  :class:`BoundResult` carries a rigorous ``upper`` (for
  ``maximize``) and the value attained at a concrete point.
* :func:`gershgorin_lower` -- rigorous lower bound on ``lambda_min`` of a
  symmetric matrix expression over a box.
* :func:`symmetric_lambda_min_bounds`, :func:`certify_lambda2_lower`,
  :func:`path_graph_lambda2` -- certified eigenvalue bounds for constant
  matrices / graph Laplacians.

Rigour contract
---------------
Rigorous:

* An interval returned by the evaluator contains the exact value of the
  expression at every point of the box, computed with real arithmetic in
  which every subexpression is real and finite.  If some subexpression may
  be undefined somewhere on the box -- a pole (division by an interval
  containing 0, ``tan`` over pi/2 + k*pi, ``log`` of something reaching 0)
  or a non-real value (``log``/``sqrt``/fractional power of a possibly
  negative number, ``asin(2)``, a ``Piecewise`` with no applicable branch) --
  the result is the whole line ``(-inf, inf)``: callers see "unbounded",
  never a wrong finite bound.  (So ``cos(sqrt(x))`` over ``[-1, 1]`` is
  unbounded even though ``cos(sqrt(-1)) = cosh(1)`` is real.)
  NaN balls produced by arb are always widened to infinite endpoints.
* Gradient enclosures (dual mode) contain the Clarke generalised gradient at
  every point of the box whenever all their entries are finite; this holds
  because a finite rule only arises where the node is C^1 on the box, or
  Lipschitz (``Abs``, ``Min``, ``Max``: Clarke chain rule).  ``sign``,
  ``Heaviside`` and ``Piecewise`` give *no* gradient (None) unless they are
  provably constant / a single branch on the whole box.
* ``maximize``: ``upper`` (rounded up to a float) bounds the max from above;
  ``lower`` is a rounded-down enclosure of the value at ``argmax``, hence
  also <= the true max.  Box pruning uses only rigorous enclosures: natural
  interval extension intersected with the mean-value form
  ``f(c) + grad f(X) . (X - c)`` (Lebourg's mean value theorem), and
  monotonicity reduction to a face when a partial derivative has a sign.
* ``gershgorin_lower``/``symmetric_lambda_min_bounds``/
  ``certify_lambda2_lower`` lower bounds (see their docstrings).

Not rigorous (and not needed for rigour): float midpoints used to split
boxes and to pick sample points, the numpy eigen-estimates that the
certificates start from, and ``gap`` (plain float subtraction).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Callable, NamedTuple

import numpy as np
import sympy as sp
from flint import arb, ctx, fmpq, fmpz

__all__ = [
    "Interval",
    "IntervalEvaluator",
    "compile_interval",
    "Box",
    "BoundResult",
    "COMBINATIONS",
    "maximize",
    "minimize",
    "gershgorin_lower",
    "symmetric_lambda_min_bounds",
    "certify_lambda2_lower",
    "path_graph_lambda2",
]

DEFAULT_PREC = 64

# ---------------------------------------------------------------------------
# 1. Interval primitives.  An interval is a plain tuple (lo, hi) of exact arbs
#    (radius 0, possibly +-inf).  Never NaN: NaN balls widen to +-inf.
# ---------------------------------------------------------------------------

_PINF = arb.pos_inf()
_NINF = arb.neg_inf()
_ZERO = arb(0)
_ONE = arb(1)
_MONE = arb(-1)
_TWO = arb(2)

# _UNDEF (the whole line, compared by identity) marks "may be undefined
# somewhere on the box": a pole (1/0, tan(pi/2), log 0) or a non-real value
# (log/sqrt of a negative, asin(2), ...).  Every dual op propagates it, so
# cos(sqrt(x)) over x in [-1, 1] is _UNDEF rather than a finite lie.
_UNDEF = (_NINF, _PINF)
_UNDEF_D = (_UNDEF, None)  # dual version
_ZERO_IV = (_ZERO, _ZERO)
_ONE_IV = (_ONE, _ONE)
_UNIT_IV = (_MONE, _ONE)
_EMPTY: Mapping[int, Any] = MappingProxyType({})  # gradient of a constant


def _dn(b: arb) -> arb:
    """Exact lower endpoint of ball ``b`` (``-inf`` if NaN)."""
    lo = b.lower()
    return lo if lo == lo else _NINF  # an exact arb equals itself unless NaN


def _up(b: arb) -> arb:
    """Exact upper endpoint of ball ``b`` (``+inf`` if NaN)."""
    hi = b.upper()
    return hi if hi == hi else _PINF


def _ball_iv(b: arb) -> tuple:
    return (_dn(b), _up(b))


def _is_finite_iv(a) -> bool:
    return a[0].is_finite() and a[1].is_finite()


def _min2(p: arb, q: arb) -> arb:
    return p if p <= q else q


def _max2(p: arb, q: arb) -> arb:
    return p if p >= q else q


def _intersect(a, b):
    lo, hi = _max2(a[0], b[0]), _min2(a[1], b[1])
    # Two valid enclosures of the same non-empty range always overlap; an
    # empty result could only come from a bug, so fall back to ``a``.
    return (lo, hi) if lo <= hi else a


def _iv_add(a, b):
    return (_dn(a[0] + b[0]), _up(a[1] + b[1]))


def _iv_sub(a, b):
    return (_dn(a[0] - b[1]), _up(a[1] - b[0]))


def _iv_neg(a):
    return (-a[1], -a[0])


def _iv_mul(a, b):
    a0, a1 = a
    b0, b1 = b
    if a0 == a1:
        if b0 == b1:
            p = a0 * b0
            return (_dn(p), _up(p))
        p, q = a0 * b0, a0 * b1
    elif b0 == b1:
        p, q = a0 * b0, a1 * b0
    elif a0 >= _ZERO and b0 >= _ZERO:
        return (_dn(a0 * b0), _up(a1 * b1))
    else:
        p, q, r, t = a0 * b0, a0 * b1, a1 * b0, a1 * b1
        return (
            _min2(_min2(_dn(p), _dn(q)), _min2(_dn(r), _dn(t))),
            _max2(_max2(_up(p), _up(q)), _max2(_up(r), _up(t))),
        )
    return (_min2(_dn(p), _dn(q)), _max2(_up(p), _up(q)))


def _iv_inv(a):
    a0, a1 = a
    if a0 > _ZERO or a1 < _ZERO:
        return (_dn(_ONE / a1), _up(_ONE / a0))
    return _UNDEF  # 0 in the denominator: unbounded


def _iv_abs(a):
    a0, a1 = a
    if a0 >= _ZERO:
        return a
    if a1 <= _ZERO:
        return (-a1, -a0)
    return (_ZERO, _max2(-a0, a1))


def _pow_n(x: arb, n: int) -> arb:
    if x == _ZERO:
        return _ZERO
    return x ** fmpz(n)


def _iv_powi(a, n: int):
    """Integer power with exact even-power handling."""
    if n == 0:
        return _ONE_IV
    if n < 0:
        return _iv_inv(_iv_powi(a, -n))
    if n == 1:
        return a
    if n % 2 == 0:
        m0, m1 = _iv_abs(a)
        return (_max2(_ZERO, _dn(_pow_n(m0, n))), _up(_pow_n(m1, n)))
    return (_dn(_pow_n(a[0], n)), _up(_pow_n(a[1], n)))


def _iv_sqrt(a):
    a0, a1 = a
    if a0 < _ZERO:
        return _UNDEF  # not real somewhere on the box
    return (_max2(_ZERO, _dn(a0.sqrt())), _up(a1.sqrt()))


def _iv_rsqrt(a):
    a0, a1 = a
    if not a0 > _ZERO:
        return _UNDEF
    return (_max2(_ZERO, _dn(a1.rsqrt())), _up(a0.rsqrt()))


def _root_pow(x: arb, p: int, q: int) -> arb:
    """x**(p/q) for exact x >= 0 and p > 0, as a ball."""
    if x == _ZERO:
        return _ZERO
    if not x.is_finite():
        return _PINF
    return x.root(q) ** fmpz(p)


def _iv_powq(a, p: int, q: int):
    """Real power x**(p/q), q > 1 (principal branch: needs x >= 0)."""
    a0, a1 = a
    if a0 < _ZERO:
        return _UNDEF
    if p > 0:
        return (_max2(_ZERO, _dn(_root_pow(a0, p, q))), _up(_root_pow(a1, p, q)))
    pos = (_max2(_ZERO, _dn(_root_pow(a0, -p, q))), _up(_root_pow(a1, -p, q)))
    return _iv_inv(pos)


def _iv_exp(a):
    return (_max2(_ZERO, _dn(a[0].exp())), _up(a[1].exp()))


def _iv_log(a):
    a0, a1 = a
    if a0 > _ZERO:
        return (_dn(a0.log()), _up(a1.log()))
    return _UNDEF  # log of something <= 0 somewhere


def _increasing(fn: Callable[[arb], arb], lo_clip=None, hi_clip=None):
    def op(a):
        lo, hi = _dn(fn(a[0])), _up(fn(a[1]))
        if lo_clip is not None:
            lo, hi = _max2(lo, lo_clip), _max2(hi, lo_clip)
        if hi_clip is not None:
            lo, hi = _min2(lo, hi_clip), _min2(hi, hi_clip)
        return (lo, hi)

    return op


_iv_atan = _increasing(arb.atan)
_iv_tanh = _increasing(arb.tanh, _MONE, _ONE)
_iv_sinh = _increasing(arb.sinh)
_iv_asinh = _increasing(arb.asinh)


def _iv_cosh(a):
    m0, m1 = _iv_abs(a)
    return (_max2(_ONE, _dn(m0.cosh())), _up(m1.cosh()))


_PI_CACHE: dict[int, tuple[arb, arb, arb]] = {}


def _pi_consts() -> tuple[arb, arb, arb]:
    """(pi, pi/2, 2*pi) as balls at the current working precision."""
    prec = ctx.prec
    try:
        return _PI_CACHE[prec]
    except KeyError:
        pi = arb.pi()
        _PI_CACHE[prec] = consts = (pi, pi / 2, 2 * pi)
        return consts


def _multiples_in(a0: arb, a1: arb, unit: arb) -> list[int] | None:
    """Integers k such that k*unit may lie in [a0, a1] (a superset of the
    true set: q0 <= k <= q1 with q0 <= a0/unit, q1 >= a1/unit), or None if
    they cannot be listed cheaply (huge arguments)."""
    q0, q1 = _dn(a0 / unit), _up(a1 / unit)
    f0, f1 = float(q0), float(q1)
    if not (abs(f0) < 2.0**50 and abs(f1) < 2.0**50 and f1 - f0 < 64):
        return None
    return [k for k in range(math.floor(f0) - 1, math.ceil(f1) + 2) if q0 <= k <= q1]


def _clip_unit(lo: arb, hi: arb):
    return (_max2(lo, _MONE), _min2(hi, _ONE))


def _iv_sincos(a):
    """(sin, cos) enclosures: endpoint values plus the extrema k*pi/2 that
    may lie inside (k = 0, 1, 2, 3 mod 4: cos max, sin max, cos min, sin min)."""
    a0, a1 = a
    if not (a0.is_finite() and a1.is_finite()):
        return _UNIT_IV, _UNIT_IV
    s0, c0 = a0.sin_cos()
    if a0 == a1:
        return _clip_unit(_dn(s0), _up(s0)), _clip_unit(_dn(c0), _up(c0))
    pi, half_pi, two_pi = _pi_consts()
    if _up(a1 - a0) >= _dn(two_pi):
        return _UNIT_IV, _UNIT_IV
    ks = _multiples_in(a0, a1, half_pi)
    if ks is None:
        return _UNIT_IV, _UNIT_IV
    s1, c1 = a1.sin_cos()
    s_lo, s_hi = _min2(_dn(s0), _dn(s1)), _max2(_up(s0), _up(s1))
    c_lo, c_hi = _min2(_dn(c0), _dn(c1)), _max2(_up(c0), _up(c1))
    for k in ks:
        r = k % 4
        if r == 0:
            c_hi = _ONE
        elif r == 1:
            s_hi = _ONE
        elif r == 2:
            c_lo = _MONE
        else:
            s_lo = _MONE
    return _clip_unit(s_lo, s_hi), _clip_unit(c_lo, c_hi)


def _iv_sin(a):
    return _iv_sincos(a)[0]


def _iv_cos(a):
    return _iv_sincos(a)[1]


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


def _iv_tan(a):
    a0, a1 = a
    if not (a0.is_finite() and a1.is_finite()):
        return _UNDEF
    if a0 == a1:
        return _ball_iv(a0.tan())
    pi, half_pi, _ = _pi_consts()
    poles = _multiples_in(a0 - half_pi, a1 - half_pi, pi)
    if poles is None or poles:
        return _UNDEF  # a pole may lie inside: unbounded
    return (_dn(a0.tan()), _up(a1.tan()))


def _iv_asin(a):
    if a[0] < _MONE or a[1] > _ONE:
        return _UNDEF
    return (_dn(a[0].asin()), _up(a[1].asin()))


def _iv_acos(a):
    if a[0] < _MONE or a[1] > _ONE:
        return _UNDEF
    return (_max2(_ZERO, _dn(a[1].acos())), _up(a[0].acos()))


def _iv_sign(a):
    a0, a1 = a
    if a0 > _ZERO:
        return _ONE_IV
    if a1 < _ZERO:
        return (_MONE, _MONE)
    return (_MONE if a0 < _ZERO else _ZERO, _ONE if a1 > _ZERO else _ZERO)


def _strictly_nonzero(a) -> bool:
    return a[0] > _ZERO or a[1] < _ZERO


# ---------------------------------------------------------------------------
# 2. Dual intervals: (value interval, gradient) where gradient is a dict
#    {input index: interval} (missing = exactly zero), or None when no valid
#    gradient enclosure is available (value-only runs, discontinuities).
#    Gradient rules are those of the Clarke generalised gradient, e.g.
#    d|u| = [-1, 1] du where u may vanish, so the mean-value theorem of
#    Lebourg applies to the Lipschitz functions this can produce.
# ---------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------
# 3. Compiler: SymPy tree -> straight-line program, via a dispatch table.
# ---------------------------------------------------------------------------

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
    sign, man, exp, bc = x._mpf_
    if man == 0:
        if x.is_zero:
            return _ZERO
        raise TypeError(f"unsupported SymPy node type 'Float' (special value {x})")
    v = arb(fmpz(man)) * (_TWO ** fmpz(exp))  # exact unless man > prec bits
    return -v if sign else v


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
    return c.emit(_d_mul, *[c.reg(a) for a in e.args])


@_handles(sp.Pow)
def _h_pow(c, e):
    base, ex = e.args
    if isinstance(ex, sp.Float):
        ex = sp.Rational(ex)  # exact binary value of the float exponent
    if isinstance(ex, sp.Integer):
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


# ---------------------------------------------------------------------------
# 4. Public evaluator.
# ---------------------------------------------------------------------------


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


# ---------------------------------------------------------------------------
# 5. Boxes and results.
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Box:
    """Ordered axis-aligned box: ``symbols[i]`` ranges over ``bounds[i]``."""

    symbols: tuple
    bounds: tuple

    def __post_init__(self):
        syms = tuple(self.symbols)
        bnds = tuple((float(lo), float(hi)) for lo, hi in self.bounds)
        if len(syms) != len(bnds):
            raise ValueError("symbols and bounds differ in length")
        if len(set(syms)) != len(syms):
            raise ValueError("symbols must be distinct")
        for s, (lo, hi) in zip(syms, bnds):
            if not (math.isfinite(lo) and math.isfinite(hi)) or lo > hi:
                raise ValueError(f"bad bounds for {s}: ({lo}, {hi})")
        object.__setattr__(self, "symbols", syms)
        object.__setattr__(self, "bounds", bnds)

    @classmethod
    def from_mapping(cls, mapping: Mapping) -> "Box":
        return cls(tuple(mapping), tuple(mapping[s] for s in mapping))

    def __getitem__(self, sym) -> tuple[float, float]:
        try:
            return self.bounds[self.symbols.index(sym)]
        except ValueError:
            raise KeyError(sym) from None

    def __len__(self) -> int:
        return len(self.symbols)

    def as_dict(self) -> dict:
        return dict(zip(self.symbols, self.bounds))

    def widths(self) -> tuple[float, ...]:
        return tuple(hi - lo for lo, hi in self.bounds)

    def midpoint(self) -> dict:
        """Float midpoint (a point of the box), as symbol -> float."""
        return dict(zip(self.symbols, _midpoint(self.bounds)))

    def split(self) -> tuple["Box", "Box"]:
        """Bisect along the widest dimension; the halves share the cut face."""
        halves = _split(self.bounds)
        if halves is None:
            raise ValueError("box cannot be split further")
        return tuple(Box(self.symbols, h) for h in halves)


def _midpoint(bounds) -> tuple[float, ...]:
    return tuple(lo if lo == hi else min(max(0.5 * lo + 0.5 * hi, lo), hi) for lo, hi in bounds)


def _split(bounds, j: int | None = None):
    if j is None:
        j = max(range(len(bounds)), key=lambda i: bounds[i][1] - bounds[i][0], default=None)
    if j is None:
        return None
    lo, hi = bounds[j]
    mid = 0.5 * lo + 0.5 * hi
    if not lo < mid < hi:
        return None
    left, right = list(bounds), list(bounds)
    left[j], right[j] = (lo, mid), (mid, hi)
    return tuple(left), tuple(right)


def _as_box(box) -> Box:
    if isinstance(box, Box):
        return box
    if isinstance(box, Mapping):
        return Box.from_mapping(box)
    raise TypeError("box must be a Box or a mapping symbol -> (lo, hi)")


@dataclass(frozen=True)
class BoundResult:
    """Outcome of :func:`maximize` / :func:`minimize`.

    maximize: ``upper`` is a rigorous upper bound on the max (``inf`` if it
    could not be bounded); ``lower`` is a rounded-down value attained at
    ``argmax``.  minimize: ``lower`` is the rigorous bound on the min and
    ``upper`` the value attained at ``argmax`` (which then holds the
    minimiser).  ``gap = upper - lower`` (float arithmetic, informational).
    """

    upper: float
    lower: float
    argmax: dict
    boxes: int
    converged: bool
    gap: float

    @property
    def point(self) -> dict:
        """Alias for ``argmax`` (the minimiser for :func:`minimize`)."""
        return self.argmax


# ---------------------------------------------------------------------------
# 6. Branch and bound.
# ---------------------------------------------------------------------------


def _combine_identity(cs):
    return cs[0]


COMBINATIONS: dict[str, Callable[[list], Any]] = {
    "max": lambda cs: cs[0] if len(cs) == 1 else _d_max(*cs),
    "min": lambda cs: cs[0] if len(cs) == 1 else _d_min(*cs),
    "sum": lambda cs: _d_add(*cs),
    "sum_abs": lambda cs: _d_add(*[_d_abs(c) for c in cs]),
    "max_abs": lambda cs: _d_max(*[_d_abs(c) for c in cs]),
    "l2": lambda cs: _d_sqrt(_d_add(*[_d_sqr(c) for c in cs])),
}
"""Interval (dual) combinations of the component expressions: the objective
of max/min over several expressions, the sum, and the L1 / L-inf / L2 norms."""


def _mean_value(vc, grad, deltas):
    """f(c) + sum_k grad_k * (X_k - c_k), skipping degenerate dimensions."""
    acc = vc
    for k, g in grad.items():
        d = deltas[k]
        if d is not None:
            acc = _iv_add(acc, _iv_mul(g, d))
    return acc


class _Objective:
    """g = combine(components), optionally negated, evaluated on boxes."""

    def __init__(self, evaluator: IntervalEvaluator, combine: Callable, negate: bool):
        self.ev = evaluator
        self.combine = combine
        self.negate = negate
        self.single = len(evaluator) == 1 and combine in (
            COMBINATIONS["max"], COMBINATIONS["min"]
        )

    def _finish(self, d):
        return _d_neg(d) if self.negate else d

    def box_value(self, bounds):
        """(enclosure of g over the box, gradient enclosure, g(mid), mid)."""
        mid = _midpoint(bounds)
        comps = self.ev._run(self.ev._inputs(bounds, True))
        comps_c = self.ev._run([((arb(x), arb(x)), None) for x in mid])
        deltas = [
            None if lo == hi else _iv_sub((arb(lo), arb(hi)), (arb(m), arb(m)))
            for (lo, hi), m in zip(bounds, mid)
        ]
        refined = []
        for (v, g), (vc, _) in zip(comps, comps_c):
            if g is not None:
                v = _intersect(v, _mean_value(vc, g, deltas))
            refined.append((v, g))
        gv, gg = self._finish(self.combine(refined))
        gc = self._finish(self.combine(comps_c))[0]
        if gg is not None and not self.single:
            gv = _intersect(gv, _mean_value(gc, gg, deltas))
        return gv, gg, gc, mid


def _face_reduce(bounds, grad):
    """Shrink to faces where g is monotone (max of g over the box is kept).

    For a dimension whose partial-derivative enclosure is >= 0 (<= 0) the
    maximum over the box is attained on the upper (lower) face, by the mean
    value theorem; a structurally zero partial lets us fix the coordinate.
    """
    new = list(bounds)
    changed = False
    for j, (lo, hi) in enumerate(bounds):
        if lo == hi:
            continue
        gj = grad.get(j)
        if gj is None:
            m = _midpoint(((lo, hi),))[0]
            new[j] = (m, m)
        elif not _is_finite_iv(gj):
            continue
        elif gj[0] >= _ZERO:
            new[j] = (hi, hi)
        elif gj[1] <= _ZERO:
            new[j] = (lo, lo)
        else:
            continue
        changed = True
    return tuple(new) if changed else None


def _split_dim(bounds, grad) -> int | None:
    """Dimension to bisect: max width*|df/dx_j| ("smear") when a finite
    gradient enclosure is known, else the widest one."""
    widths = [hi - lo for lo, hi in bounds]
    if grad is not None:
        smear = []
        for j, w in enumerate(widths):
            gj = grad.get(j, _ZERO_IV)
            if w > 0 and not _is_finite_iv(gj):
                smear = None
                break
            smear.append(w * max(abs(float(gj[0])), abs(float(gj[1]))) if w > 0 else -1.0)
        if smear is not None and max(smear, default=0.0) > 0:
            return max(range(len(smear)), key=smear.__getitem__)
    return max(range(len(widths)), key=widths.__getitem__, default=None)


_GIVE_UP_WIDTH = 2.0**-40  # relative width below which an unbounded box is final


def _branch_and_bound(obj: _Objective, box: Box, tol: float, max_boxes: int) -> BoundResult:
    best = -math.inf
    best_pt: tuple | None = None
    n_boxes = 0
    undefined = False
    heap: list = []
    counter = 0

    def assess(bounds):
        """Evaluate (and face-reduce) a box; returns (ub, bounds)."""
        nonlocal best, best_pt, n_boxes, undefined
        for _ in range(len(bounds) + 1):
            n_boxes += 1
            gv, gg, gc, mid = obj.box_value(bounds)
            if not _is_finite_iv(gc):
                undefined = True  # g is undefined/infinite at a concrete point
            else:
                lb = _float_down(gc[0])
                if lb > best:
                    best, best_pt = lb, mid
            reduced = None if gg is None else _face_reduce(bounds, gg)
            if reduced is None:
                break
            bounds = reduced
        return _float_up(gv[1]), bounds, _split_dim(bounds, gg)

    def push(ub, bounds, dim):
        nonlocal counter
        counter += 1
        heapq.heappush(heap, (-ub, counter, bounds, dim))

    root_widths = box.widths()
    push(*assess(box.bounds))
    converged = False
    while heap and not undefined:
        ub = -heap[0][0]
        if ub - best <= tol * max(1.0, abs(best)):
            converged = True
            break
        if n_boxes >= max_boxes:
            break
        _, _, top, dim = heap[0]
        if not math.isfinite(ub) and all(
            hi - lo <= _GIVE_UP_WIDTH * max(w, 1.0) for (lo, hi), w in zip(top, root_widths)
        ):
            break  # still unbounded on a tiny box: report inf, stop early
        halves = _split(top, dim) or _split(top)
        if halves is None:
            break  # cannot refine the worst box any further
        heapq.heappop(heap)
        for half in halves:
            child = assess(half)
            if child[0] >= best:
                push(*child)
    if undefined:
        upper = math.inf
        converged = False
    else:
        upper = max(-heap[0][0], best) if heap else best
        if not math.isfinite(upper):
            converged = False
    argmax = {} if best_pt is None else dict(zip(box.symbols, best_pt))
    return BoundResult(upper, best, argmax, n_boxes, converged, upper - best)


def _resolve(expr_or_exprs, box: Box, prec: int) -> IntervalEvaluator:
    if isinstance(expr_or_exprs, IntervalEvaluator):
        if expr_or_exprs.symbols != box.symbols:
            raise ValueError("evaluator symbols must match the box symbols (same order)")
        return expr_or_exprs
    exprs, _ = _as_expr_list(expr_or_exprs)
    free = set().union(*(e.free_symbols for e in exprs)) - set(box.symbols)
    if free:
        raise ValueError(f"expression has symbols not in the box: {sorted(map(str, free))}")
    return IntervalEvaluator(exprs, box.symbols, prec)


def _combination(combine: str) -> Callable:
    try:
        return COMBINATIONS[combine]
    except KeyError:
        raise ValueError(f"combine must be one of {sorted(COMBINATIONS)}") from None


def maximize(expr_or_exprs, box, *, tol: float = 1e-6, max_boxes: int = 20000,
             combine: str = "max", prec: int = DEFAULT_PREC) -> BoundResult:
    """Rigorous upper bound on the max over ``box`` of an expression.

    ``expr_or_exprs``: a SymPy expression, a list/Matrix of them (combined by
    ``combine``: "max", "min", "sum", "sum_abs" (L1 norm), "max_abs"
    (L-inf norm), "l2" (Euclidean norm), all in interval arithmetic), or a
    precompiled :class:`IntervalEvaluator` over ``box.symbols`` (its own
    precision is then used).  Stops when ``upper - lower <= tol*max(1, |lower|)`` (``converged``) or
    after ``max_boxes`` box evaluations.  ``upper`` is ``inf`` whenever the
    objective could not be bounded (undefined/singular points included).
    """
    box = _as_box(box)
    ev = _resolve(expr_or_exprs, box, prec)
    with ctx.workprec(ev.prec):
        return _branch_and_bound(_Objective(ev, _combination(combine), False), box, tol, max_boxes)


def minimize(expr_or_exprs, box, *, tol: float = 1e-6, max_boxes: int = 20000,
             combine: str = "max", prec: int = DEFAULT_PREC) -> BoundResult:
    """Rigorous lower bound on the min over ``box`` (maximize the negation).

    Returns ``lower`` = rigorous lower bound (``-inf`` if unbounded),
    ``upper`` = value attained at ``argmax`` (the minimiser).  ``combine``
    is applied before negating, e.g. ``minimize(fs, box)`` bounds
    ``min_x max_i f_i(x)`` and ``combine="min"`` bounds ``min_x min_i f_i``.
    """
    box = _as_box(box)
    ev = _resolve(expr_or_exprs, box, prec)
    with ctx.workprec(ev.prec):
        r = _branch_and_bound(_Objective(ev, _combination(combine), True), box, tol, max_boxes)
    return BoundResult(-r.lower + 0.0, -r.upper + 0.0, r.argmax, r.boxes, r.converged, r.gap)


# ---------------------------------------------------------------------------
# 7. Eigenvalue bounds.
# ---------------------------------------------------------------------------


def _gershgorin_combination(n: int, index: dict) -> Callable:
    def combine(cs):
        rows = []
        for k in range(n):
            terms = [cs[index[k, k]]]
            terms += [_d_neg(_d_abs(cs[index[k, l]])) for l in range(n) if l != k]
            rows.append(_d_add(*terms))
        return rows[0] if n == 1 else _d_min(*rows)

    return combine


def _check_symmetric(H: sp.MatrixBase) -> None:
    if H.rows != H.cols:
        raise ValueError("matrix must be square")
    for k in range(H.rows):
        for l in range(k + 1, H.cols):
            d = H[k, l] - H[l, k]
            if d != 0 and sp.expand(d) != 0 and sp.simplify(d) != 0:
                raise ValueError(f"matrix is not symmetric at ({k}, {l})")


def gershgorin_lower(H, box, *, tol: float = 1e-6, max_boxes: int = 20000,
                     prec: int = DEFAULT_PREC) -> BoundResult:
    """Rigorous lower bound on lambda_min(H(x)) for all x in ``box``.

    Symbolic H: branch and bound on min_x min_k (H_kk - sum_{l!=k} |H_kl|);
    ``lower`` is rigorous, ``upper``/``argmax`` is the Gershgorin value
    attained at a concrete point (NOT an upper bound on lambda_min).
    Constant H (no free symbols): ``lower``/``upper`` are certified bounds on
    lambda_min itself from :func:`symmetric_lambda_min_bounds` (numpy
    eigvalsh estimate + certified margin), ``boxes == 0``.
    """
    H = sp.Matrix(H)
    _check_symmetric(H)
    box = _as_box(box)
    n = H.rows
    pairs = [(k, l) for k in range(n) for l in range(k, n)]
    index = {}
    for i, (k, l) in enumerate(pairs):
        index[k, l] = index[l, k] = i
    entries = [H[k, l] for k, l in pairs]
    if not any(e.free_symbols for e in entries):
        ev = IntervalEvaluator(entries, (), max(prec, 128))
        ivs = ev.evaluate(())
        with ctx.workprec(ev.prec):
            balls = [[ivs[index[k, l]].ball() for l in range(n)] for k in range(n)]
        lo, up = symmetric_lambda_min_bounds(balls, prec=max(prec, 128))
        ok = math.isfinite(lo) and up - lo <= tol * max(1.0, abs(lo))
        return BoundResult(up, lo, {}, 0, ok, up - lo)
    ev = _resolve(entries, box, prec)
    with ctx.workprec(ev.prec):
        r = _branch_and_bound(
            _Objective(ev, _gershgorin_combination(n, index), True), box, tol, max_boxes
        )
    return BoundResult(-r.lower + 0.0, -r.upper + 0.0, r.argmax, r.boxes, r.converged, r.gap)


def _ball_cholesky_pd(A: list, t: arb) -> bool:
    """True only if A - t*I is certainly positive definite.

    Cholesky in ball arithmetic: every computed pivot ball contains the exact
    pivot of the exact matrix, so all pivots certainly > 0 proves A - tI > 0.
    """
    n = len(A)
    L = [[_ZERO] * n for _ in range(n)]
    for j in range(n):
        s = A[j][j] - t
        for k in range(j):
            s -= L[j][k] * L[j][k]
        if not s > 0:
            return False
        d = s.sqrt()
        L[j][j] = d
        for i in range(j + 1, n):
            s = A[i][j]
            for k in range(j):
                s -= L[i][k] * L[j][k]
            L[i][j] = s / d
    return True


def symmetric_lambda_min_bounds(A, *, prec: int = 128) -> tuple[float, float]:
    """Certified (lower, upper) floats around lambda_min of a constant
    symmetric matrix ``A`` (numbers, or arb balls enclosing the entries).

    numpy.linalg.eigh gives an estimate mu and eigenvector v (not rigorous).
    Upper: Rayleigh quotient v^T A v / v^T v in arb (rigorous).  Lower: the
    largest t = mu - delta (delta = 4n*eps*||A|| growing x8) for which
    A - tI passes a ball-arithmetic Cholesky (rigorous), never worse than the
    Gershgorin bound computed in arb.  The "error margin" is therefore
    ``delta``, typically ~1e-13 * ||A||.
    """
    n = len(A)
    if n == 0:
        raise ValueError("empty matrix")
    with ctx.workprec(prec):
        M = [[x if isinstance(x, arb) else _exact_arb(x) for x in row] for row in A]
        if any(len(row) != n for row in M):
            raise ValueError("matrix must be square")
        for k in range(n):
            for l in range(k + 1, n):
                if not M[k][l].overlaps(M[l][k]):
                    raise ValueError("matrix is not symmetric")
        mid = np.array([[float(x.mid()) for x in row] for row in M])
        if not np.all(np.isfinite(mid)):
            return -math.inf, math.inf
        w, V = np.linalg.eigh(0.5 * (mid + mid.T))
        mu, v = float(w[0]), [arb(float(x)) for x in V[:, 0]]
        Av = [sum((M[i][j] * v[j] for j in range(n)), _ZERO) for i in range(n)]
        num = sum((v[i] * Av[i] for i in range(n)), _ZERO)
        den = sum((x * x for x in v), _ZERO)
        upper = _float_up((num / den).upper())
        gersh = min(
            _dn(M[k][k] - sum((abs(M[k][l]) for l in range(n) if l != k), _ZERO))
            for k in range(n)
        )
        lower = _float_down(gersh)
        scale = max(1.0, float(np.max(np.abs(w))))
        delta = 4.0 * n * np.finfo(float).eps * scale
        for _ in range(40):
            t = math.nextafter(mu - delta, -math.inf)
            if t <= lower:
                break
            if _ball_cholesky_pd(M, arb(t)):
                lower = t
                break
            delta *= 8.0
    return lower, upper


def _exact_arb(x) -> arb:
    if isinstance(x, (int, np.integer)):
        return arb(fmpz(int(x)))
    return arb(float(x))


def certify_lambda2_lower(adjacency, *, prec: int = 128) -> float:
    """Rigorous lower bound on lambda_2 (algebraic connectivity) of the
    Laplacian of a simple graph given by a symmetric 0/1 adjacency matrix.

    Uses M = L + J (J = all-ones): M has the eigenvalues of L except that
    the eigenvalue 0 (eigenvector 1) becomes N, and lambda_2 <= N, so
    lambda_min(M) = lambda_2.  M is an exact integer matrix and its
    lambda_min is certified by :func:`symmetric_lambda_min_bounds` (ball
    Cholesky of M - tI).  Returns a float <= lambda_2 (>= 0; ~0 for a
    disconnected graph).
    """
    A = np.asarray(adjacency)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] < 2:
        raise ValueError("adjacency must be a square matrix with N >= 2")
    if not np.all((A == 0) | (A == 1)):
        raise ValueError("adjacency must be 0/1")
    if not np.array_equal(A, A.T) or np.any(np.diag(A) != 0):
        raise ValueError("adjacency must be symmetric with zero diagonal")
    Ai = A.astype(np.int64)
    L = np.diag(Ai.sum(axis=1)) - Ai
    M = (L + 1).tolist()
    lower, _ = symmetric_lambda_min_bounds(M, prec=prec)
    return max(lower, 0.0)


def path_graph_lambda2(N: int, prec: int = DEFAULT_PREC) -> arb:
    """lambda_2 of the path graph P_N, 2(1 - cos(pi/N)) = 4 sin^2(pi/(2N)),
    as an arb ball.  By Fiedler (1973) this is the smallest algebraic
    connectivity over all connected graphs on N nodes."""
    if N < 2:
        raise ValueError("N must be >= 2")
    with ctx.workprec(prec):
        s = arb.sin_pi_fmpq(fmpq(1, 2 * N))
        return 4 * s * s
