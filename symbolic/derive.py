"""Exact SymPy derivation of every controller term of the paper.

Per agent i (Section III and IV):

* ``grad``      ∇f_i(x, t)
* ``hessian``   H_i(x, t)
* ``grad_t``    ∂∇f_i/∂t
* ``dgrad_dt``  d∇f_i/dt along the double-integrator dynamics ẋ_i = v_i:  H_i v_i + ∂∇f_i/∂t
* ``grad_tt``   ∂/∂t (d∇f_i/dt) with v_i held fixed:  (∂H_i/∂t) v_i + ∂²∇f_i/∂t².
  This equals the total derivative d/dt(∂∇f_i/∂t) along ẋ_i = v_i, because
  ∂/∂x(∂∇f/∂t) = ∂H/∂t (mixed partials commute): both readings of the paper's
  "∂/∂t d∇f_i/dt" give the same term.
* ``hessian_dot``  dH_i/dt along ẋ_i = v_i:  ∂H_i/∂t + Σ_k (∂H_i/∂x_k) v_k
* ``phi_single``  φ_i = −H_i⁻¹(τ∇f_i + ∂∇f_i/∂t)                       (after Eq. usingleswarm)
* ``phi_double``  φ_i = −H_i⁻¹(∂/∂t(d∇f_i/dt) + d∇f_i/dt) − H_i∇f_i
                        + H_i⁻¹ (dH_i/dt) H_i⁻¹ (∂∇f_i/∂t + ∇f_i)          (after Eq. uswarm)
* ``S``           S_i = H_i⁻¹(∂∇f_i/∂t + ∇f_i)       (proof of Theorem theoremswarmdouble),
  exactly as printed.

Products with H⁻¹ are straight-line :class:`~symbolic.program.Program` objects
(an LDLᵀ solve on common-subexpression symbols), never a symbolic inverse.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import sympy as sp

from .expr import to_sympy
from .potential import PotentialTerms, potential_terms
from .program import Program, ldl_solver
from .spec import Problem


@dataclass(frozen=True)
class Symbols:
    """The SymPy symbols shared by all terms of one problem."""

    x: tuple[sp.Symbol, ...]
    v: tuple[sp.Symbol, ...]
    t: sp.Symbol

    @staticmethod
    def of(problem: Problem) -> "Symbols":
        return Symbols(
            tuple(sp.Symbol(s, real=True) for s in problem.state),
            tuple(sp.Symbol(s, real=True) for s in problem.velocity),
            sp.Symbol("t", real=True),
        )

    @property
    def xvec(self) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(self.x)

    @property
    def vvec(self) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(self.v)


@dataclass(frozen=True)
class AgentTerms:
    i: int
    f: sp.Expr
    grad: sp.ImmutableMatrix
    hessian: sp.ImmutableMatrix
    grad_t: sp.ImmutableMatrix
    dgrad_dt: sp.ImmutableMatrix
    grad_tt: sp.ImmutableMatrix
    hessian_dot: sp.ImmutableMatrix
    phi_single: Program
    phi_double: Program
    S: Program

    def phi(self, dynamics: str) -> Program:
        return self.phi_single if dynamics == "single" else self.phi_double


@dataclass(frozen=True)
class Derivation:
    problem: Problem
    symbols: Symbols
    agents: tuple[AgentTerms, ...]
    potential: PotentialTerms

    def agent(self, i: int) -> AgentTerms:
        """Terms of agent ``i`` (1-based, as in the paper)."""
        if not 1 <= i <= len(self.agents):
            raise ValueError(f"agent: must be in 1..{len(self.agents)}, got {i}")
        return self.agents[i - 1]


def cost_expr(problem: Problem, symbols: Symbols, i: int) -> sp.Expr:
    """f_i(x, t) as a SymPy expression, with the agent index substituted."""
    env = {name: sym for name, sym in zip(problem.state, symbols.x)}
    env["t"] = symbols.t
    env["i"] = sp.Integer(i)
    return to_sympy(problem.costs[i - 1].tree, env)


def agent_terms(f: sp.Expr, symbols: Symbols, i: int, tau: float | None) -> AgentTerms:
    """All controller terms of one agent (a pure function of f_i)."""
    x, v, t = symbols.xvec, symbols.vvec, symbols.t
    m = len(symbols.x)
    grad = sp.ImmutableMatrix([sp.diff(f, xk) for xk in symbols.x])
    H = sp.ImmutableMatrix(m, m, lambda r, c: sp.diff(grad[r], symbols.x[c]))
    grad_t = grad.diff(t)
    dgrad_dt = H * v + grad_t
    grad_tt = H.diff(t) * v + grad_t.diff(t)
    hessian_dot = H.diff(t) + sum((H.diff(symbols.x[k]) * symbols.v[k] for k in range(m)),
                                  sp.zeros(m, m))

    # single integrator: phi = -H^{-1}(tau grad + grad_t)
    tau_r = sp.nsimplify(tau, rational=True) if tau is not None else sp.Integer(1)
    steps: list = []
    solve = ldl_solver(H, f"s{i}_", steps)
    y = solve(list(tau_r * grad + grad_t))
    phi_single = Program(tuple(steps), sp.ImmutableMatrix([-yk for yk in y]))

    # double integrator (shares one factorisation for its three solves)
    steps = []
    solve = ldl_solver(H, f"d{i}_", steps)
    y1 = sp.Matrix(solve(list(grad_tt + dgrad_dt)))
    y2 = sp.Matrix(solve(list(grad_t + grad)))   # = S_i as printed
    y3 = sp.Matrix(solve(list(sp.Matrix(hessian_dot) * y2)))
    phi_double = Program(tuple(steps), sp.ImmutableMatrix(-y1 - H * grad + y3))
    S = Program(tuple(steps), sp.ImmutableMatrix(y2))

    return AgentTerms(i, f, grad, H, grad_t, sp.ImmutableMatrix(dgrad_dt),
                      sp.ImmutableMatrix(grad_tt), sp.ImmutableMatrix(hessian_dot),
                      phi_single, phi_double, S)


def derive(problem: Problem) -> Derivation:
    """Derive every term of every agent and of the potential."""
    symbols = Symbols.of(problem)
    cache: dict[sp.Expr, AgentTerms] = {}
    agents = []
    for i in range(1, problem.N + 1):
        f = cost_expr(problem, symbols, i)
        if f not in cache:
            cache[f] = agent_terms(f, symbols, i, problem.gains.tau)
        terms = cache[f]
        agents.append(terms if terms.i == i else _renumber(terms, i))
    return Derivation(problem, symbols, tuple(agents), potential_terms(problem))


def _renumber(terms: AgentTerms, i: int) -> AgentTerms:
    """Agents with identical costs share their terms (only the index differs)."""
    return replace(terms, i=i)
