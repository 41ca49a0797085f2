"""High-precision numeric evaluation of the SymPy terms at one point.

Inputs are converted to exact rationals (the exact binary value of each double),
programs are evaluated step by step with 30 significant digits, and results are
rounded to doubles only at the end.  This is the reference the generated C and
the CasADi derivation are compared against.
"""

from __future__ import annotations

import math
from typing import Sequence

import sympy as sp

from .derive import Derivation
from .program import Program

DIGITS = 30


def _point(der: Derivation, t: float, x: Sequence[float], v: Sequence[float] | None) -> dict:
    m = len(der.symbols.x)
    if len(x) != m:
        raise ValueError(f"x: expected {m} values ({', '.join(der.problem.state)}), got {len(x)}")
    if v is None:
        v = [0.0] * m
    if len(v) != m:
        raise ValueError(f"v: expected {m} values, got {len(v)}")
    for name, vals in (("t", [t]), ("x", x), ("v", v)):
        for val in vals:
            if not math.isfinite(val):
                raise ValueError(f"{name}: values must be finite, got {val}")
    pt = {der.symbols.t: sp.Rational(t)}
    pt.update({s: sp.Rational(val) for s, val in zip(der.symbols.x, x)})
    pt.update({s: sp.Rational(val) for s, val in zip(der.symbols.v, v)})
    return pt


def _num(e: sp.Expr) -> float:
    val = complex(sp.N(e, DIGITS))
    if abs(val.imag) > 1e-25 * max(1.0, abs(val.real)):
        raise ValueError(f"term is not real at this point: {val}")
    return float(val.real)


def _matrix(value, pt: dict) -> list:
    if isinstance(value, Program):
        mat = value.evaluate(pt, DIGITS)
    else:
        mat = value.xreplace(pt)
    rows = [[_num(mat[r, c]) for c in range(mat.cols)] for r in range(mat.rows)]
    return [r[0] for r in rows] if mat.cols == 1 else rows


TERMS = ("grad", "hessian", "grad_t", "dgrad_dt", "grad_tt", "hessian_dot",
         "phi_single", "phi_double", "S")


def evaluate_agent(der: Derivation, i: int, t: float, x: Sequence[float],
                   v: Sequence[float] | None = None, terms: Sequence[str] = TERMS) -> dict[str, list]:
    """Values of the terms of agent ``i`` at (t, x, v) as nested lists of floats."""
    a = der.agent(i)
    pt = _point(der, t, x, v)
    return {name: _matrix(getattr(a, name), pt) for name in terms}


def evaluate_potential_grad(der: Derivation, rel: Sequence[float], initial: bool) -> list[float]:
    pot = der.potential
    pt = {s: sp.Rational(val) for s, val in zip(pot.rel, rel)}
    return _matrix(pot.grad(initial), pt)
