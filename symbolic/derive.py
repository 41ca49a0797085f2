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
  derived in the cancelled form of :func:`phi_double_terms`: d∇f_i/dt = H_i v_i + ∂∇f_i/∂t,
  so H_i⁻¹ d∇f_i/dt contains H_i⁻¹H_i v_i = v_i exactly, and the two remaining solves
  share one right-hand side:
  φ_i = −v_i + H_i⁻¹((dH_i/dt) S_i − ∂/∂t(d∇f_i/dt) − ∂∇f_i/∂t) − H_i∇f_i
* ``S``           S_i = H_i⁻¹(∂∇f_i/∂t + ∇f_i)       (proof of Theorem theoremswarmdouble),
  exactly as printed.
* ``newton_drive``  q_i = (dH_i/dt) v_i + ∂/∂t(d∇f_i/dt) + 2 d∇f_i/dt + ∇f_i: the signal of
  the double integrator's estimator law (symbolic.law.estimator); with every agent at one
  (x, v), u = −(Σ H_j)⁻¹ Σ q_j gives g̈ + 2ġ + g = 0 for g = Σ ∇f_j.

Products with H⁻¹ are straight-line :class:`~symbolic.program.Program` objects
(an LDLᵀ solve on common-subexpression symbols), never a symbolic inverse.
Each term is derived when first read and kept (:class:`AgentTerms`), so a consumer
pays only for what it uses; the value does not depend on when or in which order the
terms are read (tests/test_lazy_derive.py).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field, replace
from typing import Callable

import sympy as sp

from symbolic import guard
from .expr import exact_rational, to_sympy
from .potential import PotentialTerms, potential_terms
from .program import Binder, Program, Substitution, ldl_solver, subs_programs
from .spec import Problem, SpecError


@dataclass(frozen=True)
class Symbols:
    """The SymPy symbols shared by all terms of one problem."""

    x: tuple[sp.Symbol, ...]
    v: tuple[sp.Symbol, ...]
    t: sp.Symbol
    #: the cost parameters of ``[parameters]`` (spec order); in agent i's terms a
    #: per-agent parameter's symbol means its i-th entry
    params: tuple[sp.Symbol, ...] = ()

    @staticmethod
    def of(problem: Problem) -> "Symbols":
        return Symbols(
            tuple(sp.Symbol(s, real=True) for s in problem.state),
            tuple(sp.Symbol(s, real=True) for s in problem.velocity),
            sp.Symbol("t", real=True),
            tuple(sp.Symbol(p.name, real=True) for p in problem.parameters),
        )

    @property
    def xvec(self) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(self.x)

    @property
    def vvec(self) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(self.v)


class _Term:
    """A term of :class:`AgentTerms` read from its memo (``AgentTerms._lazy``)."""

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, obj, owner=None):
        return self if obj is None else obj._lazy.get(self.name)


@dataclass(frozen=True, eq=False)
class AgentTerms:
    """The terms of agent ``i`` (module docstring).  Every term is derived on first
    access and kept (``_lazy``, a :class:`_Terms`): a spec reads only what its dynamics
    and backend use, e.g. a single-integrator generate never derives φ_i and S_i of the
    double integrator, and an agent whose C is printed from the shared template (i
    symbolic) never has its own terms substituted.  A term is the same expression
    whenever, and in whichever order, it is read (each is a pure function of the cost
    f_i, or of the template's term and the agent index).  ``dataclasses.replace(a,
    i=...)`` shares the memo, so nothing is derived twice.  Equality compares every term
    (which derives them)."""

    i: int
    _lazy: "_Terms" = field(repr=False)

    f = _Term()             #: sp.Expr the cost f_i
    grad = _Term()          #: sp.ImmutableMatrix ∇f_i
    hessian = _Term()       #: sp.ImmutableMatrix H_i
    grad_t = _Term()        #: sp.ImmutableMatrix ∂∇f_i/∂t
    dgrad_dt = _Term()      #: sp.ImmutableMatrix d∇f_i/dt
    grad_tt = _Term()       #: sp.ImmutableMatrix ∂/∂t (d∇f_i/dt)
    hessian_dot = _Term()   #: sp.ImmutableMatrix dH_i/dt
    phi_single = _Term()    #: Program φ_i (Eq. usingleswarm)
    phi_double = _Term()    #: Program φ_i (Eq. uswarm)
    S = _Term()             #: Program S_i
    newton_drive = _Term()  #: sp.ImmutableMatrix q_i (estimator law, double integrator)

    def phi(self, dynamics: str) -> Program:
        return self.phi_single if dynamics == "single" else self.phi_double

    def derived(self) -> frozenset[str]:
        """The names of the terms derived so far (for tests and profiling)."""
        return self._lazy.derived()

    def __eq__(self, other) -> bool:
        if not isinstance(other, AgentTerms):
            return NotImplemented
        return self.i == other.i and all(getattr(self, k) == getattr(other, k)
                                         for k in TERM_NAMES)

    def __hash__(self) -> int:
        return hash((self.i, self.f))

    def __repr__(self) -> str:
        return f"AgentTerms(i={self.i}, f={self.f})"


#: the terms of :class:`AgentTerms` (f_i, then the module docstring's order)
TERM_NAMES = ("f", "grad", "hessian", "grad_t", "dgrad_dt", "grad_tt", "hessian_dot",
              "phi_single", "phi_double", "S", "newton_drive")


#: held while a term is derived (re-entrant: a term derives the terms it needs), so
#: that threads reading one derivation (the pipeline compiles the C while the assumption
#: checks run) never derive a term twice into two distinct objects
_DERIVING = threading.RLock()


class _Terms:
    """A memo of terms: ``get(name)`` derives ``name`` on its first call (``_make``,
    which may return several terms derived together) and keeps it."""

    def __init__(self) -> None:
        self._done: dict[str, object] = {}

    def get(self, name: str):
        got = self._done.get(name)
        if got is None:
            with _DERIVING:      # one thread derives a term; the others then read it
                got = self._done.get(name)
                if got is None:
                    self._done.update(self._make(name))
                    got = self._done[name]
        return got

    def _make(self, name: str) -> dict[str, object]:
        raise NotImplementedError

    def derived(self) -> frozenset[str]:
        return frozenset(k for k in self._done if k in TERM_NAMES)


class _Derived(_Terms):
    """The terms of one cost f (:func:`agent_terms`), each from the ones it needs."""

    def __init__(self, f: sp.Expr, symbols: Symbols, tag: int, tau, cancelled: bool):
        super().__init__()
        self._done["f"] = f
        self.f, self.sy, self.tag, self.tau, self.cancelled = f, symbols, tag, tau, cancelled

    def _make(self, name: str) -> dict[str, object]:
        # φ_i and S_i of the double integrator share their steps: derived together
        return getattr(self, "_double" if name in ("phi_double", "S") else "_" + name)()

    def _diff_t(self, M: sp.ImmutableMatrix) -> sp.ImmutableMatrix:
        return M.applyfunc(lambda e: _diff(e, self.sy.t))

    def _grad(self):
        return {"grad": sp.ImmutableMatrix(_jacobian_row(self.f, self.sy.x))}

    def _hessian(self):
        return {"hessian": sp.ImmutableMatrix([_jacobian_row(g, self.sy.x)
                                               for g in self.get("grad")])}

    def _grad_t(self):
        return {"grad_t": self._diff_t(self.get("grad"))}

    def _H_t(self):
        return {"H_t": self._diff_t(self.get("hessian"))}

    def _dgrad_dt(self):
        dgrad_dt = _matvec(self.get("hessian"), self.sy.vvec) + self.get("grad_t")
        return {"dgrad_dt": sp.ImmutableMatrix(dgrad_dt)}

    def _grad_tt(self):
        grad_tt = _matvec(self.get("H_t"), self.sy.vvec) + self._diff_t(self.get("grad_t"))
        return {"grad_tt": sp.ImmutableMatrix(grad_tt)}

    def _hessian_dot(self):
        H, H_t, sy = self.get("hessian"), self.get("H_t"), self.sy
        m = len(sy.x)
        hessian_dot = sp.Matrix(m, m, lambda r, c: H_t[r, c] + sp.Add(
            *[d * vk for d, vk in zip(_jacobian_row(H[r, c], sy.x), sy.v) if d != 0]))
        return {"hessian_dot": sp.ImmutableMatrix(hessian_dot)}

    def _newton_drive(self):
        q = _matvec(self.get("hessian_dot"), self.sy.vvec) + self.get("grad_tt") \
            + 2 * self.get("dgrad_dt") + self.get("grad")
        return {"newton_drive": sp.ImmutableMatrix(q)}

    def _phi_single(self):
        # single integrator: phi = -H^{-1}(tau grad + grad_t)
        tau_r = exact_rational(self.tau) if self.tau is not None else sp.Integer(1)
        steps: list = []
        solve = ldl_solver(self.get("hessian"), Binder(f"s{self.tag}_", steps))
        y = solve(list(tau_r * self.get("grad") + self.get("grad_t")))
        return {"phi_single": Program(tuple(steps), sp.ImmutableMatrix([-yk for yk in y]))}

    def _double(self):
        # double integrator: one factorisation shared by its solves; the gradient is
        # bound to symbols first so that H * grad stays cheap for large m
        H = self.get("hessian")
        steps: list = []
        bind = Binder(f"d{self.tag}_", steps)
        solve = ldl_solver(H, bind)
        g = sp.Matrix([bind(e) for e in self.get("grad")])
        gt = sp.Matrix([bind(e) for e in self.get("grad_t")])
        phi, y2 = phi_double_terms(H, self.sy.vvec, g, gt, sp.Matrix(self.get("grad_tt")),
                                   sp.Matrix(self.get("hessian_dot")), solve, self.cancelled)
        shared = tuple(steps)      # one tuple: substituted once (program.subs_programs)
        return {"phi_double": Program(shared, sp.ImmutableMatrix(phi)),
                "S": Program(shared, sp.ImmutableMatrix(y2))}


class _Substituted(_Terms):
    """The terms of ``parent`` with ``mapping`` substituted (the agent index, the cost
    parameters' values), each when first read, through one :class:`Substitution` memo
    (the terms share sub-expressions)."""

    def __init__(self, parent: _Terms, mapping: dict, sub: Substitution):
        super().__init__()
        self.parent, self.mapping, self.sub = parent, mapping, sub

    def _make(self, name: str) -> dict[str, object]:
        parent = self.parent
        if name == "phi_single":
            return {name: subs_programs((parent.get(name),), self.mapping, self.sub)[0]}
        if name in ("phi_double", "S"):
            pd, S = subs_programs((parent.get("phi_double"), parent.get("S")),
                                  self.mapping, self.sub)
            return {"phi_double": pd, "S": S}
        if name == "f":
            return {name: self.sub(parent.get(name))}
        return {name: self.sub.matrix(parent.get(name))}


def _substituted(a: AgentTerms, i: int, mapping: dict) -> AgentTerms:
    """Agent ``i`` of ``a``'s terms with ``mapping`` substituted (when read)."""
    return AgentTerms(i, _Substituted(a._lazy, mapping, Substitution(mapping)))


@dataclass(frozen=True)
class Derivation:
    problem: Problem
    symbols: Symbols
    agents: tuple[AgentTerms, ...]
    potential: PotentialTerms
    #: law ``weighted`` only: the constant SPD Hessians A_i (exact), else None
    weights: tuple[sp.ImmutableMatrix, ...] | None = None
    #: the shared derivations (agent index i the symbol :data:`AGENT_INDEX`) of the
    #: costs that use i, and per agent the position of its template there (None: the
    #: agent's terms are its own).  For the code generator, which may print one body
    #: with i a run-time argument; empty once the agents' terms were rewritten
    #: (:func:`substitute_parameters`)
    templates: tuple[AgentTerms, ...] = ()
    template_of: tuple[int | None, ...] = ()

    @property
    def law(self):
        """The control law (symbolic.law.Law) of the problem, for the checker."""
        return self.problem.law

    def agent(self, i: int) -> AgentTerms:
        """Terms of agent ``i`` (1-based, as in the paper)."""
        if not 1 <= i <= len(self.agents):
            raise ValueError(f"agent: must be in 1..{len(self.agents)}, got {i}")
        return self.agents[i - 1]


AGENT_INDEX = sp.Symbol("i", integer=True, positive=True)
#: tau of phi_i (Eq. usingleswarm) kept symbolic for the run-time C (:func:`runtime_phi_single`)
TAU = sp.Symbol("tau", positive=True)


def parameter_values(problem: Problem, symbols: Symbols, i: int,
                     values: dict | None = None) -> dict[sp.Symbol, sp.Expr]:
    """{parameter symbol: exact value in agent ``i``'s cost}: the spec's values, or
    ``values`` (name -> float or per-agent sequence) where given."""
    out = {}
    for sym, par in zip(symbols.params, problem.parameters):
        v = par.value if values is None or par.name not in values else values[par.name]
        if not isinstance(v, (int, float)):
            v = list(v)[i - 1]
        out[sym] = exact_rational(v)
    return out


def substitute_parameters(derivation: "Derivation", values: dict | None = None) -> "Derivation":
    """The derivation with every cost parameter replaced by its value (the spec's, or
    ``values``): for the analyses that need numbers (assumption checks, gain bounds),
    which then say they used the default values.  Identity without parameters."""
    problem = derivation.problem
    if not problem.parameters:
        return derivation
    sy = derivation.symbols
    agents = [_substituted(a, a.i, parameter_values(problem, sy, a.i, values))
              for a in derivation.agents]
    return replace(derivation, agents=tuple(agents), templates=(), template_of=())


def defaults_note(problem: Problem) -> str:
    """"used the default values of w, c" (empty without parameters)."""
    if not problem.parameters:
        return ""
    return "used the default values of " + ", ".join(p.name for p in problem.parameters)


def runtime_phi_single(a: AgentTerms, tag: str) -> Program:
    """phi_i = -H_i^{-1}(tau grad f_i + d grad f_i/dt) (after Eq. usingleswarm) with tau
    the symbol :data:`TAU`, for the generated C that takes tau at run time."""
    steps: list = []
    solve = ldl_solver(a.hessian, Binder(f"s{tag}_", steps))
    y = solve(list(TAU * a.grad + a.grad_t))
    return Program(tuple(steps), sp.ImmutableMatrix([-yk for yk in y]))


def cost_expr(problem: Problem, symbols: Symbols, i: int, index: sp.Expr | None = None) -> sp.Expr:
    """f_i(x, t) as a SymPy expression.  The agent index takes the value ``i``,
    or ``index`` if given (e.g. :data:`AGENT_INDEX` for a shared template)."""
    env = {name: sym for name, sym in zip(problem.state, symbols.x)}
    env["t"] = symbols.t
    env["i"] = sp.Integer(i) if index is None else index
    env.update({p.name: sym for p, sym in zip(problem.parameters, symbols.params)})
    return to_sympy(problem.costs[i - 1].tree, env)


def agent_terms(f: sp.Expr, symbols: Symbols, tag: int, tau: float | None,
                cancelled: bool = True) -> AgentTerms:
    """All controller terms of one cost f (a pure function of f).  ``tag`` names
    the program's intermediate symbols; the returned ``i`` is ``tag``.
    ``cancelled=False`` derives φ_i of the double integrator as printed in the paper
    (three solves, H⁻¹H v not cancelled): the reference of the differential tests."""
    return AgentTerms(tag, _Derived(f, symbols, tag, tau, cancelled))


def phi_double_terms(H, v, g, gt, grad_tt, hessian_dot, solve: Callable[[list], list],
                     cancelled: bool = True) -> tuple[sp.Matrix, sp.Matrix]:
    """(φ_i, S_i) of the double integrator (after Eq. uswarm) from the column vectors
    v_i, ∇f_i (``g``), ∂∇f_i/∂t (``gt``), ∂/∂t(d∇f_i/dt) (``grad_tt``), the matrices
    H_i, dH_i/dt (``hessian_dot``) and ``solve(b) = H_i⁻¹ b`` (any exact solver).

    As printed: φ_i = −H⁻¹(grad_tt + H v + gt) − H g + H⁻¹ (dH/dt) S,  S = H⁻¹(gt + g).
    ``cancelled`` (the default): H⁻¹(H v) = v exactly, and H⁻¹a − H⁻¹b = H⁻¹(a − b), so
    φ_i = −v + H⁻¹((dH/dt) S − grad_tt − gt) − H g: two solves instead of three and no
    H v product.  The two forms are the same function (tests/test_structure.py proves
    it symbolically with an adjugate ``solve``)."""
    S = sp.Matrix(solve(list(gt + g)))   # = S_i as printed
    if cancelled:
        y = sp.Matrix(solve(list(_matvec(hessian_dot, S) - grad_tt - gt)))
        return -v + y - _matvec(H, g), S
    y1 = sp.Matrix(solve(list(grad_tt + _matvec(H, v) + gt)))
    y3 = sp.Matrix(solve(list(_matvec(hessian_dot, S))))
    return -y1 - _matvec(H, g) + y3, S


def _diff(e: sp.Expr, s: sp.Symbol) -> sp.Expr:
    """∂e/∂s, the same expression as ``sp.diff(e, s)``, without SymPy's per-node
    ``Derivative`` machinery (its quick-exit tests and a whole-tree ``replace`` at every
    node of the chain rule: 5-20x slower on the dense costs of bench/).  Each node is
    differentiated by SymPy's own rule for its class, in SymPy's construction order
    (``Add``, the Leibniz rule of ``Mul._eval_derivative_n_times``,
    ``Pow._eval_derivative``, ``Function._eval_derivative`` of the parser's
    functions); any other node is left to ``sp.diff``.  tests/test_derive.py checks
    the identity on the shipped and bench costs."""
    return _Differentiator(s)(e)


def _jacobian_row(e: sp.Expr, syms) -> list[sp.Expr]:
    """[∂e/∂s for s in syms] (each as :func:`_diff`), the terms of a sum scanned for
    their free symbols once for all ``syms`` rather than once per symbol."""
    if not e.is_Add:
        free = e.free_symbols        # once, not a has_free walk per symbol (dH/dt: m³)
        return [_diff(e, s) if s in free else sp.S.Zero for s in syms]
    free = [a.free_symbols for a in e.args]
    out = []
    for s in syms:
        d = _Differentiator(s)
        out.append(sp.Add(*[d(a) for a, fs in zip(e.args, free) if s in fs]))
    return out


#: the parser's functions whose derivative is SymPy's generic chain rule
#: ``Function._eval_derivative`` (Abs has its own rule: left to sp.diff)
_CHAIN_RULE = (sp.sin, sp.cos, sp.tan, sp.exp, sp.log, sp.tanh, sp.atan, sp.sinh, sp.cosh)


class _Differentiator:
    """∂/∂s with a memo (the costs are DAGs: shared sub-expressions once)."""

    def __init__(self, s: sp.Symbol):
        self.s = s
        self.memo: dict[sp.Basic, sp.Expr] = {}

    def __call__(self, e: sp.Expr) -> sp.Expr:
        got = self.memo.get(e)
        if got is None:
            got = self.memo[e] = self._d(e)
        return got

    def _d(self, e: sp.Expr) -> sp.Expr:
        s = self.s
        if not e.has_free(s):
            return sp.S.Zero
        if e == s:
            return sp.S.One
        if e.is_Add:
            return sp.Add(*[self(a) for a in e.args if a.has_free(s)])
        if e.is_Mul:
            args = e.args
            terms = []
            for k, a in enumerate(args):
                if a.has_free(s):
                    terms.append(sp.Mul(*args[:k], self(a), *args[k + 1:]))
            return sp.Add(*terms)
        if e.is_Pow:
            b, x = e.args
            return e * (self(x) * sp.log(b) + self(b) * x / b)
        if type(e) in _CHAIN_RULE and len(e.args) == 1:
            da = self(e.args[0])
            if da.is_zero:
                return sp.S.Zero
            return sp.Add(e.fdiff(1) * da)
        return sp.diff(e, s)


def _matvec(A: sp.MatrixBase, b: sp.MatrixBase) -> sp.Matrix:
    """A b skipping structural zeros (SymPy's dense product is slow on big entries)."""
    return sp.Matrix([sp.Add(*[A[r, c] * b[c] for c in range(A.cols) if A[r, c] != 0])
                      for r in range(A.rows)])


def derive(problem: Problem, cancelled: bool = True) -> Derivation:
    """Every term of every agent and the potential (``cancelled``: see
    :func:`phi_double_terms`; False only for the differential tests' reference).  The
    agents' terms are derived when first read (:class:`AgentTerms`): here only the costs
    are built (and, for law ``weighted``, the Hessians checked).

    Agents whose cost comes from the same expression (the spec's ``cost`` or one
    ``[agent.K]`` override) share one derivation with the agent index ``i`` kept
    symbolic, which is then substituted: differentiating once instead of N times
    matters for large m and N."""
    symbols = Symbols.of(problem)
    templates: dict[int, AgentTerms] = {}
    indexed: list[int] = []          # keys of the templates that use i, in order
    agents, template_of = [], []
    for i in range(1, problem.N + 1):
        parsed = problem.costs[i - 1]
        key = id(parsed)
        if key not in templates:
            f = cost_expr(problem, symbols, i, AGENT_INDEX)
            templates[key] = agent_terms(f, symbols, len(templates), problem.gains.tau,
                                          cancelled)
        uses_index = "i" in parsed.names
        if uses_index and key not in indexed:
            indexed.append(key)
        template_of.append(indexed.index(key) if uses_index else None)
        agents.append(_instantiate(templates[key], i, uses_index))
    weights = (constant_hessians(problem, symbols, agents)
               if problem.law.program(problem.dynamics).weighted else None)
    return Derivation(problem, symbols, tuple(agents), potential_terms(problem), weights,
                      tuple(templates[k] for k in indexed), tuple(template_of))


def constant_hessians(problem: Problem, symbols: Symbols, agents) -> tuple[sp.ImmutableMatrix, ...]:
    """A_i = H_i for law ``weighted`` (cost parameters at the spec's values): SpecError
    (key ``law.blocks``) unless every H_i is constant (no x, no t: gradient A_i x +
    g_i(t)) and symmetric positive definite (exact Sylvester test on the leading
    minors)."""
    live = set(symbols.x) | {symbols.t}
    out = []
    done: dict = {}     # agents sharing H_i (a cost without i) and the parameter values: once
    for a in agents:
        # cost parameters: A_i at the spec's values (the C takes A_i = NAME_hessian with
        # the run-time values; the law needs only that it is constant in x and t)
        values = parameter_values(problem, symbols, a.i)
        key = (id(a.hessian), tuple(values.items()))
        if key in done:
            out.append(done[key])
            continue
        H = a.hessian.xreplace(values)
        dep = sorted(str(s) for s in H.free_symbols & live)
        if dep or H.free_symbols:
            names = ", ".join(dep or sorted(str(s) for s in H.free_symbols))
            raise SpecError("law.blocks", f"'weighted' needs a constant Hessian A_i (gradient "
                                          f"A_i x + g_i(t)); agent {a.i}'s Hessian depends on "
                                          f"{names}")
        for k in range(1, H.rows + 1):
            minor = H[:k, :k].det()
            if not minor.is_Rational:      # e.g. pi: a simpler exact form if one is found
                with guard.exempt():       # part of the derivation, not of a check
                    minor = guard.nsimplify(minor, fallback=minor)
            if not minor > 0:
                raise SpecError("law.blocks", f"'weighted' needs a positive definite A_i; "
                                              f"agent {a.i}'s Hessian has leading minor "
                                              f"{k} = {minor}")
        done[key] = sp.ImmutableMatrix(H)
        out.append(done[key])
    return tuple(out)


def _instantiate(template: AgentTerms, i: int, uses_index: bool) -> AgentTerms:
    """The terms of agent ``i`` from a template derived with symbolic index (each
    substituted when first read)."""
    if not uses_index:
        return replace(template, i=i)
    return _substituted(template, i, {AGENT_INDEX: sp.Integer(i)})
