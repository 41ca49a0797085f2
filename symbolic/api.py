"""The Python side of tvswarm's symbolic layer: an agent's terms as plain SymPy matrices,
the form with the agent index i kept symbolic, and readable LaTeX.

Terms that need H_i⁻¹ (φ_i, S_i) are kept by :func:`symbolic.derive.derive` as
straight-line :class:`~symbolic.program.Program` objects (an LDLᵀ solve); here they are
expanded into ordinary matrices, which ``sympy.lambdify(..., "math")``, ``subs`` and
``latex`` accept.  For numbers at many points use :class:`symbolic.numeric.NumericTerms`
instead (it evaluates the programs without expanding them).

>>> from symbolic import parse_spec, derive, agent_matrices, symbolic_index_terms, latex
>>> problem = parse_spec('''
... name = "demo"
... dynamics = "single"
... agents = 3
... state = ["px", "py"]
... cost = "(px - i*t)**2 + 2*py**2"
... [gains]
... alpha = 1.0
... beta = 5.0
... tau = 1.0
... [swarm]
... radius = 5.0
... spacing = 1.0
... ''')
>>> T = agent_matrices(derive(problem), 2)
>>> T.grad.T
Matrix([[2*px - 4*t, 4*py]])
>>> T.phi.T                    # phi_i = -H_i^-1 (tau grad f_i + d grad f_i / dt)
Matrix([[-px + 2*t + 2, -py]])
>>> import sympy
>>> f = sympy.lambdify((*T.x, T.t), list(T.phi), "math")   # entries are plain expressions
>>> f(1.0, 0.5, 0.0)
[1.0, -0.5]
>>> T.lambdify("phi")(1.0, 0.5, 0.0)                      # the same, args (*x, t)
[1.0, -0.5]
>>> S = symbolic_index_terms(problem)                # i kept as a symbol
>>> S.phi.T
Matrix([[i*t + i - px, -py]])
>>> latex(5 * S.x[0] + S.x[1])
'5 p_{x} + p_{y}'
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import sympy as sp

from symbolic import guard
from .derive import AGENT_INDEX, AgentTerms, Derivation, Symbols, agent_terms, cost_expr
from .program import Program
from .spec import Problem

__all__ = ["PlainTerms", "agent_matrices", "symbolic_index_terms", "latex", "latex_names",
           "AGENT_INDEX"]

#: operation budget for expanding a Program into a matrix (beyond it: use NumericTerms)
MAX_OPS = 200_000

_FIELDS = ("f", "grad", "hessian", "grad_t", "dgrad_dt", "grad_tt", "hessian_dot",
           "phi_single", "phi_double", "S")


@dataclass(frozen=True)
class PlainTerms:
    """One agent's terms as plain SymPy objects (``f`` a scalar, the rest
    ``ImmutableMatrix``), in the symbols ``x`` (state), ``v`` (velocities) and ``t``.
    ``i`` is the agent index (an int, or the symbol :data:`AGENT_INDEX`).  ``phi`` is
    the φ_i of the spec's dynamics (Eq. usingleswarm or Eq. uswarm); ``S`` is S_i as
    printed in the proof of Theorem theoremswarmdouble."""

    i: int | sp.Symbol
    dynamics: str
    x: tuple[sp.Symbol, ...]
    v: tuple[sp.Symbol, ...]
    t: sp.Symbol
    f: sp.Expr
    grad: sp.ImmutableMatrix
    hessian: sp.ImmutableMatrix
    grad_t: sp.ImmutableMatrix
    dgrad_dt: sp.ImmutableMatrix
    grad_tt: sp.ImmutableMatrix
    hessian_dot: sp.ImmutableMatrix
    phi_single: sp.ImmutableMatrix
    phi_double: sp.ImmutableMatrix
    S: sp.ImmutableMatrix

    @property
    def phi(self) -> sp.ImmutableMatrix:
        return self.phi_single if self.dynamics == "single" else self.phi_double

    def as_dict(self) -> dict[str, sp.Basic]:
        return {k: getattr(self, k) for k in _FIELDS}

    def lambdify(self, name: str, modules="math"):
        """Term ``name`` (a field, or ``"phi"``) as a function of ``(*x, t)`` (single) or
        ``(*x, *v, t)`` (double), plus ``i`` last in the symbolic-i form, returning
        a flat list (column vectors) or nested lists (matrices) of floats."""
        if name != "phi" and name not in _FIELDS:
            raise ValueError(f"name: one of phi, {', '.join(_FIELDS)}; got {name!r}")
        value = getattr(self, name)
        if isinstance(value, sp.MatrixBase):
            value = list(value) if value.cols == 1 else value.tolist()
        args = (*self.x, *(self.v if self.dynamics == "double" else ()), self.t)
        if isinstance(self.i, sp.Symbol):
            args = (*args, self.i)
        return sp.lambdify(args, value, modules)


def _plain(value, what: str, i, max_ops: int):
    if not isinstance(value, Program):
        return value
    ex = value.explicit(max_ops=max_ops)
    if ex is None:
        raise ValueError(f"agent {i}: {what} has more than {max_ops} operations written out "
                         f"(a program of {len(value.steps)} steps); evaluate it with "
                         f"symbolic.numeric.NumericTerms or raise max_ops")
    # a nicer form for the user (guarded: each entry as it is when simplify runs out)
    return sp.ImmutableMatrix(ex.applyfunc(lambda e: guard.simplify(e, fallback=e))
                              if sp.count_ops(ex) < 400 else ex)


def _from_terms(a: AgentTerms, i, dynamics: str, sy: Symbols, max_ops: int) -> PlainTerms:
    vals = {k: _plain(getattr(a, k), k, i, max_ops) for k in _FIELDS}
    return PlainTerms(i, dynamics, sy.x, sy.v, sy.t, **vals)


def agent_matrices(der: Derivation, i: int, *, max_ops: int = MAX_OPS) -> PlainTerms:
    """Agent ``i``'s terms (1-based, as in the paper) as plain SymPy matrices."""
    return _from_terms(der.agent(i), i, der.problem.dynamics, der.symbols, max_ops)


def symbolic_index_terms(problem: Problem, *, max_ops: int = MAX_OPS) -> PlainTerms:
    """The terms with the agent index i kept as the symbol :data:`AGENT_INDEX` (the
    shared ``cost`` of the spec; agents with an ``[agent.K]`` override have their own
    cost and are not covered, which raises ``ValueError`` naming them)."""
    first = problem.costs[0]
    odd = [k + 1 for k, c in enumerate(problem.costs) if c is not first and c != first]
    if odd:
        raise ValueError(f"agent.{odd[0]}: has its own cost; the symbolic-i form covers the "
                         f"shared cost only (use agent_matrices(derive(problem), i))")
    sy = Symbols.of(problem)
    f = cost_expr(problem, sy, 1, AGENT_INDEX)
    return _from_terms(agent_terms(f, sy, 0, problem.gains.tau), AGENT_INDEX,
                       problem.dynamics, sy, max_ops)


_GREEK = set("alpha beta gamma delta epsilon zeta eta theta iota kappa lambda mu nu xi "
             "omicron pi rho sigma tau upsilon phi chi psi omega".split())


def _readable(name: str) -> str:
    """``px`` -> ``p_{x}``, ``v_px`` -> ``v_{p_{x}}``, ``x1`` -> ``x_{1}``, ``theta`` ->
    ``\\theta``: a multi-letter name is never printed as a product of letters."""
    if "_" in name:
        base, sub = name.split("_", 1)
        return f"{_readable(base)}_{{{_readable(sub)}}}" if base else _readable(sub)
    if name.lower() in _GREEK:
        return "\\" + name
    m = re.fullmatch(r"([A-Za-z])([A-Za-z]*?)(\d*)", name)
    if m and len(name) > 1:
        head, letters, digits = m.groups()
        sub = letters + digits
        if letters and letters.lower() in _GREEK:
            sub = "\\" + letters + digits
        return f"{head}_{{{sub}}}"
    return name


def latex_names(symbols) -> dict[sp.Symbol, str]:
    """``symbol_names`` for ``sympy.latex``: readable LaTeX for multi-letter names."""
    return {s: _readable(s.name) for s in symbols if len(s.name) > 1}


def latex(expr, **kwargs) -> str:
    """``sympy.latex`` with readable multi-letter symbol names: ``5 p_{x}``, not ``5 px``."""
    if isinstance(expr, (int, float)) and not isinstance(expr, bool):
        expr = sp.Float(expr) if isinstance(expr, float) else sp.Integer(expr)
    if not isinstance(expr, (sp.Basic, sp.MatrixBase)):
        raise TypeError(f"latex: expected a SymPy expression or matrix, got {type(expr).__name__}")
    names = latex_names(expr.free_symbols)
    names.update(kwargs.pop("symbol_names", {}) or {})
    return sp.latex(expr, symbol_names=names, **kwargs)
