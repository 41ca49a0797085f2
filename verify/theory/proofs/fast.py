"""Fast exact comparison and fast 50-digit evaluation of SymPy expressions.

* :func:`to_poly` maps an expression to a Laurent polynomial over QQ (a dict from
  monomials to Fractions) whose generators are its *atoms*: symbols, applied functions
  (arguments expanded), sgn(·) with its argument made canonical (sgn(−y) = −sgn(y)),
  |·|, max, min (arguments expanded), r_P standing for sqrt(P) (so sqrt(P)^k = r_P^k,
  k ∈ ℤ), and 1/(sum) for negative powers of sums.  Sums, products and integer powers
  are expanded by polynomial arithmetic, x·x⁻¹ cancels.  Equal polynomials mean equal
  expressions (every step is an identity); different polynomials are re-checked by the
  slow path (which also knows r_P² = P).  Results are memoised per node, so the common
  sub-expressions of the many checks are converted once.  A product counts its terms as
  it grows and stops past :data:`MAX_TERMS` (:class:`symbolic.guard.SizeExceeded`,
  which the step's runner reports "not established (size: ...)"); the expansions of
  atom arguments go through :mod:`symbolic.guard` (an argument left unexpanded only
  gives another generator: a comparison then fails to reduce, never a wrong "equal").
* :func:`num_eval` walks the expression DAG once with mpmath at 50 digits (no code
  generation); a failure it finds is always confirmed exactly before it is reported.
"""

from __future__ import annotations

from fractions import Fraction

import mpmath
import sympy as sp
from sympy.core.function import AppliedUndef

from symbolic import guard

from .bounded import attempt
from .symbols import _is_subs_of_derivative, _subs_to_func

#: the most terms a polynomial product may build (a 3-agent softplus spec's
#: ``extension`` proof grew one past 24 GB); past it :class:`symbolic.guard.SizeExceeded`
MAX_TERMS = 200_000

_GEN: dict = {}       # atom -> generator index
_POLY: dict = {}      # node -> polynomial
_ATOM: dict = {}      # node -> canonical atom (or (sign, atom) for sgn)
_TOO_BIG: dict = {}   # node -> (MAX_TERMS, why) its polynomial passed (kept by clear_memos)


def _gen(atom) -> int:
    g = _GEN.get(atom)
    if g is None:
        g = _GEN[atom] = len(_GEN)
    return g


def _mono_mul(a: tuple, b: tuple) -> tuple:
    if not a:
        return b
    if not b:
        return a
    d = dict(a)
    for g, e in b:
        v = d.get(g, 0) + e
        if v:
            d[g] = v
        else:
            del d[g]
    return tuple(sorted(d.items()))


def p_add(p: dict, q: dict) -> dict:
    if len(p) < len(q):
        p, q = q, p
    out = dict(p)
    for m, c in q.items():
        v = out.get(m, 0) + c
        if v:
            out[m] = v
        else:
            out.pop(m, None)
    return out


def p_mul(p: dict, q: dict, limit: int | None = None) -> dict:
    """The product of two polynomials; raises :class:`symbolic.guard.SizeExceeded` as
    soon as it holds more than ``limit`` (default :data:`MAX_TERMS`) terms, and
    :class:`symbolic.guard.Undecided` once the command's budget is exhausted."""
    limit = MAX_TERMS if limit is None else limit
    out: dict = {}
    for row, (m1, c1) in enumerate(p.items()):
        if not row & 63:
            guard.checkpoint("p_mul")         # the command's budget, also in a long product
        for m2, c2 in q.items():
            m = _mono_mul(m1, m2)
            v = out.get(m, 0) + c1 * c2
            if v:
                out[m] = v
            else:
                out.pop(m, None)
        if len(out) > limit:
            raise guard.SizeExceeded(f"a polynomial product (fast.p_mul) passed {limit} "
                                     f"terms ({len(p)} x {len(q)} factors)")
    return out


def p_pow(p: dict, n: int) -> dict:
    out = {(): Fraction(1)}
    base = p
    while n:
        if n & 1:
            out = p_mul(out, base)
        n >>= 1
        if n:
            base = p_mul(base, base)
    return out


def _gen_poly(atom, exp: int = 1) -> dict:
    return {((_gen(atom), exp),): Fraction(1)}


def _expanded(args) -> tuple[list, bool]:
    """The arguments expanded (guarded; one left as it is when its expansion overran:
    ``False``, so the atom is not memoised)."""
    out, done = [], True
    for x in args:
        v, ok = attempt(guard.expand, x)
        out.append(v)
        done &= ok
    return out, done


def _canon_atom(e):
    """(coefficient sign, canonical atom) for a non-arithmetic node."""
    hit = _ATOM.get(e)
    if hit is not None:
        return hit
    s, done = 1, True
    if isinstance(e, sp.Subs):
        if _is_subs_of_derivative(e):
            a = _subs_to_func(e)
            args, done = _expanded(a.args)
            out = (1, a.func(*args))
        else:
            out = (1, e)
    elif isinstance(e, sp.sign):
        (arg,), done = _expanded(e.args)
        if arg.could_extract_minus_sign():
            (arg,), ok = _expanded([-arg])
            s, done = -1, done and ok
        out = (s, sp.sign(arg))
    elif isinstance(e, (sp.Abs, sp.Max, sp.Min)) or isinstance(e, sp.Function) or \
            isinstance(e, AppliedUndef):
        args, done = _expanded(e.args)
        out = (1, e.func(*args))
    else:
        out = (1, e)
    if done:
        _ATOM[e] = out
    return out


def to_poly(e) -> dict:
    """The Laurent-polynomial view of ``e`` (memoised; a node whose polynomial passed
    the size limit fails again at once under the same or a smaller limit)."""
    hit = _POLY.get(e)
    if hit is not None:
        return hit
    over = _TOO_BIG.get(e)
    if over is not None and MAX_TERMS <= over[0]:
        raise guard.SizeExceeded(over[1])
    if len(_POLY) > 400000:   # pragma: no cover - bound the memo
        _POLY.clear()
    try:
        val = _to_poly(e)
    except guard.SizeExceeded as exc:
        if len(_TOO_BIG) > 10000:   # pragma: no cover - bound the memo
            _TOO_BIG.clear()
        _TOO_BIG[e] = (MAX_TERMS, str(exc))
        raise
    _POLY[e] = val
    return val


def _to_poly(e) -> dict:
    if e.is_Rational:
        val = {(): Fraction(int(e.p), int(e.q))} if e != 0 else {}
    elif e.is_Add:
        val = {}
        for a in e.args:
            val = p_add(val, to_poly(a))
    elif e.is_Mul:
        val = {(): Fraction(1)}
        for a in e.args:
            val = p_mul(val, to_poly(a))
            if not val:
                break
    elif e.is_Pow and e.exp.is_Integer:
        n = int(e.exp)
        base = e.base
        if n > 0:
            val = p_pow(to_poly(base), n)
        elif base.is_Add:
            val = _inv_poly(base, -n)
        elif base.is_Mul:
            # (b_1 ⋯ b_k)^n = b_1^n ⋯ b_k^n (commutative): each factor's inverse on its own,
            # so 1/(12 (x + a)²) and 1/(x + a)² share the generator of 1/(x + a)
            val = {(): Fraction(1)}
            for b in base.args:
                val = p_mul(val, to_poly(b ** n))
        else:
            bp = to_poly(base)
            if len(bp) == 1:
                (mono, c), = bp.items()
                val = {tuple((g, ex * n) for g, ex in mono): Fraction(1) / c ** (-n)}
            else:   # pragma: no cover - a non-monomial non-sum base
                val = _gen_poly(("inv", _expanded([base])[0][0]), -n)
    elif e.is_Pow and e.exp.is_Rational and e.exp.q == 2 and not e.base.is_number:
        val = _gen_poly(("sqrt", _sqrt_key(e.base)), int(2 * e.exp))
    elif e.is_Symbol:
        val = _gen_poly(e)
    else:
        s, atom = _canon_atom(e)
        val = _gen_poly(atom)
        if s < 0:
            val = {m: -c for m, c in val.items()}
    return val


def _inv_poly(base, k: int) -> dict:
    """1/base^k for a sum: the generator of 1/P with P the expanded sum over a common
    denominator D (1/(P/D) = D/P, where D ≠ 0 already) made primitive (integer content
    and sign taken out), so 1/(2x + 2) = ½·1/(x + 1) and 1/(x + s/(t + 1)) =
    (t + 1)·1/(x t + x + s)."""
    e, _ = attempt(guard.expand, base)     # kept as it is: another generator, still 1/P
    if not e.is_Add:
        return to_poly(e ** -k)
    num, den = sp.fraction(attempt(guard.together, e)[0])
    if den != 1:
        num = attempt(guard.expand, num)[0]
        return p_mul(to_poly(attempt(guard.expand, den ** k)[0]),
                     to_poly(num ** -k) if not num.is_Add else _inv_poly(num, k))
    c, prim = e.primitive()
    if not c.is_Rational:
        c, prim = sp.Integer(1), e
    if prim.could_extract_minus_sign():
        c, prim = -c, -prim
    val = p_pow(_gen_poly(("inv", prim)), k)
    if c != 1:
        f = Fraction(int(c.q), int(c.p)) ** k
        val = {mono: v * f for mono, v in val.items()}
    return val


def _sqrt_key(base):
    """The generator key of sqrt(base): the expanded base, or for a large base (see
    :data:`verify.theory.proofs.matrices.EXPAND_OPS`) the base itself — two spellings of
    one large radicand then get two generators, which only sends the comparison to the
    slow path (never a wrong "equal")."""
    from .matrices import EXPAND_OPS
    if base.is_Add and sp.count_ops(base) > EXPAND_OPS:
        return base
    return attempt(guard.expand, base)[0]


def clear_memos() -> None:
    """Forget the memoised polynomials and atoms (generators stay: they are small)."""
    _POLY.clear()
    _ATOM.clear()


def poly_equal(lhs, rhs) -> bool:
    try:
        return to_poly(lhs) == to_poly(rhs)
    except (TypeError, ValueError, ZeroDivisionError):  # pragma: no cover
        return False


# ---------------------------------------------------------------------------
# numeric evaluation
# ---------------------------------------------------------------------------

_MP_FUNCS = {
    "sin": mpmath.sin, "cos": mpmath.cos, "tan": mpmath.tan, "exp": mpmath.exp,
    "log": mpmath.log, "sinh": mpmath.sinh, "cosh": mpmath.cosh, "tanh": mpmath.tanh,
    "atan": mpmath.atan, "asin": mpmath.asin, "acos": mpmath.acos,
}


def num_eval(exprs, env: dict, funcs) -> list:
    """50-digit values of ``exprs``; ``env`` maps symbols and whole nodes (e.g.
    derivatives of g) to mpmath numbers, ``funcs(name)`` gives the callable of a
    potential function (or of one of its derivatives)."""
    memo: dict = {}

    def ev(a):
        hit = memo.get(a)
        if hit is not None:
            return hit
        if a in env:
            v = env[a]
        elif a.is_Rational:
            v = mpmath.mpf(int(a.p)) / int(a.q)
        elif a.is_Add:
            v = mpmath.mpf(0)
            for x in a.args:
                v += ev(x)
        elif a.is_Mul:
            v = mpmath.mpf(1)
            for x in a.args:
                v *= ev(x)
        elif a.is_Pow:
            b = ev(a.base)
            ex = a.exp
            if ex.is_Integer:
                v = b ** int(ex)
            elif ex.is_Rational and ex.q == 2:
                v = mpmath.sqrt(b) ** int(ex.p)
            else:
                v = b ** ev(ex)
        elif isinstance(a, sp.sign):
            v = mpmath.sign(ev(a.args[0]))
        elif isinstance(a, sp.Abs):
            v = abs(ev(a.args[0]))
        elif isinstance(a, sp.Max):
            v = max(ev(x) for x in a.args)
        elif isinstance(a, sp.Min):
            v = min(ev(x) for x in a.args)
        elif isinstance(a, sp.Subs):
            if not _is_subs_of_derivative(a):
                raise ValueError("cannot evaluate Subs")
            v = ev(_subs_to_func(a))
        elif isinstance(a, AppliedUndef):
            f = funcs(a.func.__name__)
            if f is None:
                raise KeyError(a.func.__name__)
            v = f(ev(a.args[0]))
        elif isinstance(a, sp.Function) and a.func.__name__ in _MP_FUNCS:
            v = _MP_FUNCS[a.func.__name__](ev(a.args[0]))
        elif a.is_number:
            v = mpmath.mpf(sp.N(a, 60))
        else:
            raise KeyError(str(a))
        memo[a] = v
        return v

    with mpmath.workdps(50):
        return [ev(e) for e in exprs]
