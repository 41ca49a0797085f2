"""Interval primitives on endpoint tuples (section 1 of :mod:`symbolic.intervals`).

An interval is a plain tuple ``(lo, hi)`` of exact ``arb`` numbers (radius 0,
possibly +-inf).  Never NaN: NaN balls widen to +-inf.  Each operation evaluates
``arb`` balls at the endpoints and keeps ``ball.lower()`` / ``ball.upper()``, so
results are outward rounded at the working precision.  ``_UNDEF`` (the whole
line, compared by identity) marks "may be undefined somewhere on the box".
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, Callable

from flint import arb, ctx, fmpq, fmpz

DEFAULT_PREC = 64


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


# --- the logistic family: sigma(u)^a sigma(-u)^b, sigma(u) = 1/(1 + e^-u) ------------
# e^u/(1 + e^u) = sigma(u), e^u/(1 + e^u)^2 = sigma(u) sigma(-u) = sigma'(u) (the second
# derivative of softplus log(1 + e^u)), 1/(1 + e^u)^k = sigma(-u)^k: with u entering
# ONCE the enclosure is tight, as tanh's is (the quotient e^u/(1 + e^u)^2 evaluated
# factor by factor over u in [-10, 10] is [~0, ~1], not [~0, 1/4]).

def _sigma(x: arb) -> arb:
    """sigma(x) = 1/(1 + e^-x) as a ball, for an exact x (possibly +-inf)."""
    if not x.is_finite():
        return _ONE if x > _ZERO else _ZERO
    if x >= _ZERO:
        return _ONE / (_ONE + (-x).exp())
    e = x.exp()                           # no overflow of e^-x for very negative x
    return e / (_ONE + e)


def _logistic_pow_at(x: arb, a: int, b: int) -> arb:
    p = _sigma(x)
    q = _sigma(-x)
    out = _ONE
    if a:
        out = out * p ** fmpz(a)
    if b:
        out = out * q ** fmpz(b)
    return out


def _logistic_peak(a: int, b: int) -> arb:
    """max over u of sigma(u)^a sigma(-u)^b (a, b > 0): a^a b^b / (a + b)^(a + b), at
    u* = log(a/b) (log-concave, so unimodal)."""
    return arb(fmpq(a ** a * b ** b, (a + b) ** (a + b)))


def _iv_logistic_pow(a_: int, b_: int):
    """Interval op for u -> sigma(u)^a sigma(-u)^b (integers a, b >= 0, not both 0):
    increasing (b = 0), decreasing (a = 0), else unimodal with its peak at
    u* = log(a/b); values in [0, 1] always (clipped)."""
    if a_ < 0 or b_ < 0 or a_ + b_ == 0:
        raise ValueError("logistic powers must be >= 0 and not both 0")

    def op(iv):
        lo, hi = iv
        f_lo, f_hi = _logistic_pow_at(lo, a_, b_), _logistic_pow_at(hi, a_, b_)
        if b_ == 0:
            out_lo, out_hi = _dn(f_lo), _up(f_hi)
        elif a_ == 0:
            out_lo, out_hi = _dn(f_hi), _up(f_lo)
        else:
            peak = (arb(a_) / arb(b_)).log()          # a ball around u*
            if _up(peak) < lo:                        # u* left of the box: decreasing
                out_lo, out_hi = _dn(f_hi), _up(f_lo)
            elif _dn(peak) > hi:                      # right of it: increasing
                out_lo, out_hi = _dn(f_lo), _up(f_hi)
            else:                                     # u* may lie inside
                out_lo = _min2(_dn(f_lo), _dn(f_hi))
                out_hi = _up(_logistic_peak(a_, b_))
        out_lo = _min2(_max2(out_lo, _ZERO), _ONE)
        out_hi = _min2(_max2(out_hi, _ZERO), _ONE)
        return (out_lo, out_hi)

    return op
