"""Evaluation at exact points, random exact points and counterexample search.

:func:`evaluate` substitutes an exact :class:`Point` (rational numbers; a concrete
potential for V) — used to search and confirm counterexamples exactly or with
``evalf(50)``.  :func:`fast_values` is the 50-digit evaluation used for search and
sampling; a failure found this way is always confirmed with the exact
:func:`evaluate` before it is reported.
"""

from __future__ import annotations

import itertools
import random
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Callable, Iterable

import mpmath
import sympy as sp
from sympy.core.function import AppliedUndef

from symbolic import guard

from .fast import num_eval
from .symbols import (
    A_COEF,
    ALPHA,
    as_expr,
    base_and_order,
    BETA,
    BETA_STAR,
    CONST,
    edge_beta,
    GAMMA,
    RVAR,
    SIGMA,
    T,
    TAU,
)
from .model import Model, Potential


@dataclass
class Point:
    """Exact values: ``sym`` symbol → Rational, ``gvals`` (i, k, order) → Rational
    (values of g_{i,k}(t) and its t-derivatives, generic model), ``t`` value."""

    sym: dict = field(default_factory=dict)
    gvals: dict = field(default_factory=dict)

    def items(self) -> tuple[tuple[str, str], ...]:
        out = [(str(s), str(v)) for s, v in sorted(self.sym.items(), key=lambda p: str(p[0]))]
        primes = {0: "", 1: "'", 2: "''", 3: "'''"}
        for (i, k, o), val in sorted(self.gvals.items()):
            out.append((f"g{i + 1}_{k + 1}{primes.get(o, f'^({o})')}(t)", str(val)))
        return tuple(out)

    @staticmethod
    def from_items(items: Iterable[tuple[str, str]], model: Model) -> "Point":
        """Inverse of :meth:`items` for the symbols of ``model`` (names built by this
        module, never parsed as expressions: values go through ``Fraction``)."""
        by_name = {}
        for row in (model.x, model.v, model.xd, model.vd):
            for r in row:
                for s in r:
                    by_name[str(s)] = s
        for s in (T, SIGMA, ALPHA, BETA, TAU, CONST, A_COEF):
            by_name[str(s)] = s
        for i in range(model.N):
            by_name[f"sigma{i + 1}"] = sp.Symbol(f"sigma{i + 1}", positive=True)
            for j in range(i + 1, model.N):
                by_name[str(edge_beta(i, j))] = edge_beta(i, j)
        for s in (BETA_STAR, GAMMA):
            by_name[str(s)] = s
        p = Point()
        gnames = {}
        for i in range(model.N):
            for k in range(model.m):
                for o, mark in ((0, ""), (1, "'"), (2, "''"), (3, "'''")):
                    gnames[f"g{i + 1}_{k + 1}{mark}(t)"] = (i, k, o)
        for name, val in items:
            q = Fraction(val)
            value = sp.Rational(q.numerator, q.denominator)
            if name in gnames:
                p.gvals[gnames[name]] = value
            elif name in by_name:
                p.sym[by_name[name]] = value
            else:
                raise KeyError(f"unknown point coordinate {name!r}")
        return p


def evaluate(expr, model: Model, point: Point, potential: Potential | None = None):
    """Exact value of ``expr`` at ``point`` (matrices elementwise)."""
    pot = potential or model.potential
    rep = {}
    for (i, k, o), val in point.gvals.items():
        if model.g_funcs:
            gfun = model.g_funcs[i][k]
            rep[sp.Derivative(gfun, (T, o)) if o else gfun] = val
    e = expr
    if rep:
        # highest derivatives first (xreplace matches whole nodes, so order is safe)
        e = e.xreplace(rep)
    e = e.xreplace(point.sym)

    def pot_value(a: AppliedUndef):
        base, k = base_and_order(a.func.__name__)
        arg = a.args[0]
        return pair_scale(base) * pot.derivative(k, base).xreplace({RVAR: arg})

    def is_pot(a):
        return isinstance(a, AppliedUndef) and a.func.__name__.startswith("V") and \
            not a.args[0].free_symbols

    if isinstance(e, sp.MatrixBase):
        return sp.ImmutableMatrix(e.shape[0], e.shape[1],
                                  [_num(x.replace(is_pot, pot_value)) for x in e])
    return _num(e.replace(is_pot, pot_value))


def rational_upper(value, digits: int = 12) -> sp.Rational:
    """A rational number >= ``value`` (``value`` itself when it is rational)."""
    value = as_expr(value)
    if value.is_Rational:
        return value
    scale = 10 ** digits
    return sp.Rational(sp.ceiling(sp.N(value, 50) * scale), scale)


def pair_scale(base: str) -> int:
    """Concrete values for the asymmetric variant (V_ij ≠ V_ji, a deliberately wrong
    potential): V_ji = 2 V_ij for i < j."""
    a, b = base[1:].split("_")
    return 2 if int(a) > int(b) else 1


def _num(e):
    if isinstance(e, sp.Basic) and e.free_symbols:
        raise ValueError(f"point leaves free symbols {e.free_symbols}")
    return e


def nonzero(value) -> bool:
    """Exact (Rational) or 50-digit confirmation that ``value`` is not 0."""
    if isinstance(value, sp.MatrixBase):
        return any(nonzero(v) for v in value)
    value = as_expr(value)
    if value.is_Rational:
        return value != 0
    n = sp.N(value, 50)
    return abs(n) > sp.Float("1e-40", 50)


def positive(value) -> bool:
    value = as_expr(value)
    if value.is_Rational:
        return value > 0
    n = sp.N(value, 50)
    return n > sp.Float("1e-40", 50)


def as_str(value) -> str:
    value = as_expr(value)
    if isinstance(value, sp.MatrixBase):
        return "[" + ", ".join(as_str(v) for v in value) + "]"
    if value.is_Rational:
        return str(value)
    return f"{sp.sstr(value)} ≈ {sp.N(value, 20)}"


def random_positions(model: Model, rng: random.Random, spread: Fraction | None = None,
                     close: bool = False, line: bool = False) -> dict:
    """Positions with every pairwise distance in (0, R), rational coordinates.
    ``close`` puts two agents very near each other (large potential gradients);
    ``line`` puts every agent on the first axis (rational distances: exact arithmetic)."""
    R = model.potential.R
    out = {}
    m_eff = 1 if line else max(1, model.m)
    for _ in range(200):
        pts = []
        box = spread if spread is not None else Fraction(int(R * 10) * 4, 10 * 10 * m_eff)
        for i in range(model.N):
            if close and i == 1:
                base = pts[0]
                eps = Fraction(rng.choice([1, 2, 3]), rng.choice([20, 40]))
                pts.append(tuple(b + (eps if k == 0 else 0) for k, b in enumerate(base)))
                continue
            pts.append(tuple(Fraction(rng.randint(0, int(box * 20)), 20) if (k == 0 or not line)
                             else Fraction(0) for k in range(model.m)))
        ok = True
        for a, b in itertools.combinations(pts, 2):
            d2 = sum((p - q) ** 2 for p, q in zip(a, b))
            if d2 == 0 or d2 >= (R * R):
                ok = False
        if ok:
            for i in range(model.N):
                for k in range(model.m):
                    out[model.x[i][k]] = sp.Rational(pts[i][k].numerator, pts[i][k].denominator)
            return out
    raise RuntimeError("could not place agents")  # pragma: no cover


def small_rational(rng: random.Random, lo: int = -3, hi: int = 3, den=(1, 2, 3, 4)) -> sp.Rational:
    return sp.Rational(rng.randint(lo * 4, hi * 4), 4) if den is None else \
        sp.Rational(rng.randint(lo * 12, hi * 12), rng.choice(den) * 3)


def random_point(model: Model, rng: random.Random, close: bool = False,
                 line: bool = False) -> Point:
    """Exact random point for every symbol and g-value a model uses."""
    p = Point()
    p.sym.update(random_positions(model, rng, close=close, line=line))
    for rows in (model.v, model.xd, model.vd):
        for r in rows:
            for s in r:
                p.sym[s] = small_rational(rng)
    p.sym[T] = sp.Rational(rng.randint(0, 40), 4)
    if model.source == "generic":
        p.sym[SIGMA] = sp.Rational(rng.randint(1, 12), rng.choice([2, 3, 4]))
        p.sym[ALPHA] = sp.Rational(rng.randint(0, 8), 2)
        p.sym[BETA] = sp.Rational(rng.randint(1, 12), 2)
        p.sym[TAU] = sp.Rational(rng.randint(1, 8), 2)
        p.sym[CONST] = sp.Rational(rng.randint(0, 4), 2)
        p.sym[A_COEF] = sp.Rational(rng.choice([-3, -2, -1, 1, 2, 3]), rng.choice([1, 2]))
        for i in range(model.N):
            p.sym[sp.Symbol(f"sigma{i + 1}", positive=True)] = sp.Rational(rng.randint(1, 12), 2)
            for k in range(model.m):
                for o in range(3):
                    p.gvals[(i, k, o)] = small_rational(rng)
    else:
        p.sym[CONST] = sp.Integer(0)
    return p


def search(residual: Callable[[Point], bool], model: Model, seed: int = 0, tries: int = 40,
           proposals: Iterable[Callable[[random.Random], Point]] = ()) -> Point | None:
    """First point (from ``proposals`` then random ones) where ``residual`` says the
    claim fails (the callable does the exact confirmation)."""
    rng = random.Random(seed)
    for prop in proposals:
        for _ in range(6):
            guard.checkpoint("counterexample search")     # the command's budget
            try:
                p = prop(rng)
            except (ValueError, ZeroDivisionError, RuntimeError):
                continue
            if p is not None and _safe(residual, p):
                return p
    for n in range(tries):
        guard.checkpoint("counterexample search")
        p = random_point(model, rng, close=(n % 3 == 2), line=(n % 2 == 0))
        if _safe(residual, p):
            return p
    return None


def _safe(fn, p) -> bool:
    try:
        return bool(fn(p))
    except (ZeroDivisionError, ValueError, TypeError, KeyError):
        return False


_POT_FN: dict = {}


def _pot_callable(pot: Potential, name: str):
    key = (pot, name)
    if key not in _POT_FN:
        base, k = base_and_order(name)
        scale = pair_scale(base)
        f = sp.lambdify([RVAR], pot.derivative(k, base), modules="mpmath")
        _POT_FN[key] = lambda r, f=f, scale=scale: scale * f(r)
    return _POT_FN[key]


def fast_values(expr, model, point, potential=None):
    """50-digit values of the entries of ``expr`` at ``point`` (no code generation)."""
    pot = potential or model.potential
    env = {}
    for s_, v in point.sym.items():
        env[s_] = mpmath.mpf(int(v.p)) / int(v.q)
    for (i, k, o), v in point.gvals.items():
        if model.g_funcs:
            gf = model.g_funcs[i][k]
            env[sp.Derivative(gf, (T, o)) if o else gf] = mpmath.mpf(int(v.p)) / int(v.q)

    def funcs(name):
        return _pot_callable(pot, name) if name.startswith("V") else None
    items = list(expr) if isinstance(expr, sp.MatrixBase) else [as_expr(expr)]
    return num_eval(items, env, funcs)
