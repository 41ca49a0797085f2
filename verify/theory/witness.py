"""The witness of a certified bound: a concrete point where the function is large.

Branch and bound (:func:`symbolic.intervals.maximize`) gives a rigorous upper bound;
the value it attains at a box midpoint can be far below the true maximum when the
bound is assembled from separately bounded pieces.  :func:`optimise_witness`
maximises F = sqrt(Σ_k c_k²) over a box with a real local optimiser (CasADi's
``nlpsol`` with IPOPT, exact derivatives by CasADi's AD) from given starts (the best
boxes' midpoints) and a few seeded random ones, then *evaluates F at the point it
reports* in interval arithmetic (python-flint arb, 170 bits ≈ 50 digits): the
returned value is a rigorous lower bound on F at that point, so ``upper − value`` is
an honest gap.  The optimiser's own objective values are never reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
import sympy as sp
from flint import arb, ctx

from symbolic import guard
from symbolic.intervals import compile_interval

PREC = 170              # bits for the evaluation at the reported point (~ 50 digits)
N_RANDOM = 8            # seeded random starts
MAX_ITER = 300


@dataclass(frozen=True)
class Witness:
    value: float                    # rigorous lower bound on F(point)
    point: dict                     # symbol name -> float (the exact point evaluated)
    components: tuple[float, ...]   # c_k(point), floats (for the report only)
    starts: int                     # optimiser runs


_UNARY = {sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp, sp.log: ca.log,
          sp.sinh: ca.sinh, sp.cosh: ca.cosh, sp.tanh: ca.tanh, sp.atan: ca.atan,
          sp.asin: ca.asin, sp.acos: ca.acos, sp.Abs: ca.fabs, sp.asinh: ca.asinh}


def to_casadi(e: sp.Expr, env: dict):
    """A SymPy expression as CasADi SX (a dispatch over node types; no strings are
    evaluated).  Raises NotImplementedError for a node it does not know."""
    if e in env:
        return env[e]
    if e.is_Number:
        return ca.SX(float(e))
    if e is sp.pi:
        return ca.SX(math.pi)
    if e is sp.E:
        return ca.SX(math.e)
    if isinstance(e, sp.Add):
        out = 0
        for a in e.args:
            out = out + to_casadi(a, env)
        return out
    if isinstance(e, sp.Mul):
        out = 1
        for a in e.args:
            out = out * to_casadi(a, env)
        return out
    if isinstance(e, sp.Pow):
        b, x = e.args
        if x.is_Integer:
            return ca.constpow(to_casadi(b, env), int(x))
        if x == sp.Rational(1, 2):
            return ca.sqrt(to_casadi(b, env))
        return ca.power(to_casadi(b, env), to_casadi(x, env))
    if isinstance(e, (sp.Max, sp.Min)):
        f = ca.fmax if isinstance(e, sp.Max) else ca.fmin
        args = [to_casadi(a, env) for a in e.args]
        out = args[0]
        for a in args[1:]:
            out = f(out, a)
        return out
    fn = _UNARY.get(e.func)
    if fn is not None and len(e.args) == 1:
        return fn(to_casadi(e.args[0], env))
    raise NotImplementedError(f"no CasADi translation for {e.func.__name__}")


def value_at(evaluator, point: tuple[float, ...]) -> tuple[float, tuple[float, ...]]:
    """(rigorous lower bound on sqrt(Σ c_k²) at ``point``, the c_k as floats)."""
    ivs = evaluator.evaluate([(p, p) for p in point])
    ivs = ivs if isinstance(ivs, list) else [ivs]
    with ctx.workprec(evaluator.prec):
        acc = arb(0)
        comps = []
        for iv in ivs:
            if not iv.is_finite:
                return -math.inf, ()
            lo, hi = iv.lo, iv.hi
            mag = lo if lo > 0 else (-hi if hi < 0 else arb(0))   # lower bound on |c_k|
            acc += mag * mag
            comps.append(float((lo + hi) / 2))
        low = acc.sqrt().lower()
        f = float(low)
        if arb(f) > low:
            f = math.nextafter(f, -math.inf)
    return f, tuple(comps)


def optimise_witness(comps, symbols, bounds, starts=(), seed: int = 0,
                     n_random: int = N_RANDOM) -> Witness | None:
    """Maximise sqrt(Σ c_k²) over the box from ``starts`` (sequences in symbol order)
    and ``n_random`` seeded random points; None if an expression has no CasADi
    translation.  Every candidate (starts included) is evaluated in interval
    arithmetic; the best rigorous value wins."""
    symbols = list(symbols)
    lo = np.array([b[0] for b in bounds], float)
    hi = np.array([b[1] for b in bounds], float)
    z = ca.SX.sym("z", len(symbols))
    env = {s: z[k] for k, s in enumerate(symbols)}
    try:
        # the components are SymPy expressions built by gains.double_components (never
        # user text): nothing to convert
        cs = [to_casadi(c, env) for c in comps]
    except NotImplementedError:
        return None
    obj = 0
    for c in cs:
        obj = obj + c * c
    solver = ca.nlpsol("witness", "ipopt", {"x": z, "f": -obj},
                       {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes",
                        "ipopt.max_iter": MAX_ITER, "error_on_fail": False})
    ev = compile_interval(list(comps), symbols, prec=PREC)
    rng = np.random.default_rng(seed)
    x0s = [np.clip(np.asarray(s, float), lo, hi) for s in starts]
    x0s += [lo + (hi - lo) * rng.random(len(symbols)) for _ in range(n_random)]
    best = None
    for x0 in x0s:
        guard.checkpoint("gain witness")          # the command's budget (symbolic.guard)
        cands = [x0]
        try:
            sol = solver(x0=x0, lbx=lo, ubx=hi)
            cands.append(np.clip(np.array(sol["x"]).ravel(), lo, hi))
        except RuntimeError:
            pass
        for x in cands:
            if not np.all(np.isfinite(x)):
                continue
            pt = tuple(float(v) for v in x)
            val, cv = value_at(ev, pt)
            if best is None or val > best[0]:
                best = (val, pt, cv)
    if best is None:
        return None
    return Witness(best[0], {str(s): v for s, v in zip(symbols, best[1])}, best[2], len(x0s))
