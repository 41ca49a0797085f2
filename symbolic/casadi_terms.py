"""The controller terms derived a second time, independently, with CasADi.

The SymPy derivation (:mod:`symbolic.derive`) and this module share nothing but
the parse tree of :mod:`symbolic.expr`: here the cost f_i(x, t) is built directly
from the tree as a CasADi ``SX`` expression (:func:`to_casadi`, a dispatch over
node types; SymPy is never involved) and every term comes from CasADi's own
automatic differentiation and its own symbolic linear solve ``ca.solve``:

* ``grad``         ∇f_i = ``ca.gradient(f, x)``
* ``hessian``      H_i = ``ca.jacobian(grad, x)``
* ``grad_t``       ∂∇f_i/∂t = ``ca.jacobian(grad, t)``
* ``dgrad_dt``     H_i v + ∂∇f_i/∂t
* ``grad_tt``      ``ca.jacobian(dgrad_dt, t)`` with v an independent symbol
                   (= (∂H_i/∂t) v + ∂²∇f_i/∂t²)
* ``hessian_dot``  ∂H_i/∂t + Σ_k (∂H_i/∂x_k) v_k, one forward sweep
                   ``ca.jtimes(vec(H), [x; t], [v; 1])``
* ``phi_single``   −solve(H, τ∇f + ∂∇f/∂t)                           (after Eq. usingleswarm)
* ``phi_double``   −v + solve(H, (dH/dt) S − grad_tt − ∂∇f/∂t) − H∇f  (after Eq. uswarm,
                   in the cancelled form of :func:`symbolic.derive.phi_double_terms`:
                   −solve(H, grad_tt + dgrad_dt) + solve(H, (dH/dt) S) as printed, with
                   solve(H, H v) = v)
* ``S``            solve(H, ∂∇f/∂t + ∇f)            (proof of Theorem theoremswarmdouble)

No inverse is ever formed; the solves of one agent share one factorisation of H_i
(:func:`linear_solver`, ``ca.solve``'s own operations).  For the double-integrator
terms τ is not used; for ``phi_single`` of a double-integrator spec τ = 1 (as in
:mod:`symbolic.derive`).

The potential (docs/design.md "Default potential", or the user's V(r) trees in r, d, R)
is built the same way; V'(r) comes from CasADi AD of V(r) (for the default
"other" branch, AD of its antiderivative), ∂V_ij/∂x_i = V'(r) rel / r, and the
far branch of non-initial pairs (r >= R) is selected with ``ca.if_else``: value
V(R), gradient 0.

:func:`crosscheck` evaluates both derivations at random points and reports the
largest relative difference

    |a − b| / max(1, |a|, |b|)

over all agents, terms, components and points (an absolute difference for values
below 1, a relative one above).  Two non-finite values count as agreeing when they
are identical (both NaN, or the same infinity); a finite value against a
non-finite one counts as an infinite difference.  The SymPy side is evaluated in
40-digit mpmath arithmetic through ``sympy.lambdify(..., modules="mpmath")``; the
straight-line programs (φ_i, S_i) are handed to lambdify as their own
common-subexpression list, so each agent is one generated function and the cost
is linear in the program (``Program.evaluate``, which re-substitutes step by step
in SymPy, is much slower for m ≳ 10).  The expressions are renamed to fixed safe
symbols (``x0 x1 … v0 … t``) before lambdify, so no user-chosen name reaches the
generated Python source.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Mapping

import casadi as ca
import mpmath
import numpy as np
import sympy as sp
from sympy.printing.pycode import MpmathPrinter
from sympy.simplify.cse_main import tree_cse

from .expr import BinOp, Call, Name, Neg, Node, Num
from .spec import Problem

AGENT_TERMS: tuple[str, ...] = (
    "grad", "hessian", "grad_t", "dgrad_dt", "grad_tt", "hessian_dot",
    "phi_single", "phi_double", "S",
)
POTENTIAL_TERMS: tuple[str, ...] = (
    "potential_initial", "potential_other", "potential_grad_initial", "potential_grad_other",
)
CROSSCHECK_TOL = 1e-10
_DIGITS = 40


# ---------------------------------------------------------------------------
# tree -> CasADi SX
# ---------------------------------------------------------------------------

#: the CasADi unary operation of each whitelisted function.  The tree is built with
#: ``SX.unary``/``SX.binary`` (the operations ``ca.sin``, ``a * b``, ... end in), which
#: skip the Python operator dispatch: about 10 µs a node instead of 60-90 µs
_UNARY_OPS: dict[str, int] = {
    "sin": ca.OP_SIN, "cos": ca.OP_COS, "tan": ca.OP_TAN, "exp": ca.OP_EXP,
    "log": ca.OP_LOG, "sqrt": ca.OP_SQRT, "tanh": ca.OP_TANH, "atan": ca.OP_ATAN,
    "sinh": ca.OP_SINH, "cosh": ca.OP_COSH, "abs": ca.OP_FABS,
}
_BINARY_OPS: dict[str, int] = {"+": ca.OP_ADD, "-": ca.OP_SUB, "*": ca.OP_MUL, "/": ca.OP_DIV}
_binary, _unary = ca.SX.binary, ca.SX.unary


def _num(node: Num, env):
    return ca.SX(float(node.value))


def _name(node: Name, env):
    if node.id == "pi":
        return ca.SX(math.pi)
    value = env[node.id]
    return value if isinstance(value, ca.SX) else ca.SX(float(value))


def _neg(node: Neg, env):
    return _unary(ca.OP_NEG, to_casadi(node.arg, env))


def _pow(a, b, right: Node):
    """``a ** b``: an integer exponent (or its negation) is ``ca.constpow``, else
    ``ca.power``."""
    if isinstance(right, Num) and right.value.denominator == 1:
        return _binary(ca.OP_CONSTPOW, a, ca.SX(float(right.value)))
    if isinstance(right, Neg) and isinstance(right.arg, Num) and right.arg.value.denominator == 1:
        return _binary(ca.OP_CONSTPOW, a, ca.SX(-float(right.arg.value)))
    return _binary(ca.OP_POW, a, b)


def _binop(node: BinOp, env):
    a, b = to_casadi(node.left, env), to_casadi(node.right, env)
    if node.op == "**":
        return _pow(a, b, node.right)
    return _binary(_BINARY_OPS[node.op], a, b)


def _call(node: Call, env):
    return _unary(_UNARY_OPS[node.func], to_casadi(node.arg, env))


_DISPATCH: dict[type, Callable] = {Num: _num, Name: _name, Neg: _neg, BinOp: _binop, Call: _call}


def to_casadi(node: Node, env: Mapping[str, object]) -> ca.SX:
    """The CasADi ``SX`` expression of a parsed tree.  ``env`` maps each name to an
    ``SX`` symbol or a number (the agent index ``i``, d, R); ``pi`` is ``math.pi``
    and numbers (exact :class:`~fractions.Fraction`) become the nearest double."""
    return _DISPATCH[type(node)](node, env)


# ---------------------------------------------------------------------------
# agent terms
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class AgentSX:
    """The CasADi symbols and the nine terms of one agent as ``SX`` expressions."""

    t: ca.SX
    x: ca.SX
    v: ca.SX
    terms: dict[str, ca.SX]
    #: run-time form only: [tau, the cost parameters (agent i's values)] as one SX input
    prm: ca.SX | None = None
    #: shared-index form only (``agent_sx(..., index=True)``): the agent index i as a
    #: symbol, an input of the kernels instead of a folded constant
    i: ca.SX | None = None


def agent_key(problem: Problem, i: int, runtime: bool = False, index: bool = False) -> tuple:
    """Agents with the same key have the same cost f_i (same tree and, if the tree
    uses the index ``i``, the same i; compiled-in: the same values of the per-agent
    parameters it uses) and therefore the same terms.  With ``index`` the agent index
    is left out: agents whose costs differ only by i share one set of terms with i a
    symbol (:func:`agent_sx` with ``index=True``)."""
    parsed = problem.costs[i - 1]
    vals = () if runtime else tuple(p.value[i - 1] for p in problem.parameters
                                    if p.per_agent and p.name in parsed.names)
    return (parsed.tree, i if "i" in parsed.names and not index else None, vals)


def linear_solver(H: ca.SX) -> Callable[[ca.SX], ca.SX]:
    """``b -> ca.solve(H, b)``, the same operations as CasADi's symbolic solve (the
    branches of ``Matrix<SXElem>::solve``: triangular substitution; structural zeros
    that are known zeros dropped; a block-triangular (BTF) permutation, then forward
    substitution, the inverse by minors for m <= 3, or a QR factorisation and back
    substitution), but with the factorisation built once and shared by every right-hand
    side.  S_i and the two solves of φ_i (Eq. uswarm) use the same H_i, so the kernels'
    expression graphs hold one factorisation instead of one per solve (no common-
    subexpression pass is needed to merge them).  The values are those of
    ``ca.solve`` bit for bit (tests/test_casadi_terms.py)."""
    if H.is_tril() or H.is_triu():
        return lambda b: ca.solve(H, b)
    if H.has_zeros():
        return linear_solver(ca.sparsify(H))
    _, rowperm, colperm, *_ = H.sparsity().btf()
    A = H[rowperm, colperm]
    if A.is_tril():
        return lambda b: ca.solve(H, b)
    back = [0] * len(colperm)
    for k, c in enumerate(colperm):
        back[c] = k
    if H.size2() <= 3:
        Ainv = ca.inv_minor(A)
        return lambda b: ca.mtimes(Ainv, b[rowperm, :])[back, :]
    if A.is_constant():     # the same template arithmetic on doubles: the same numbers
        Q, R = (ca.SX(F) for F in ca.qr(ca.DM(ca.evalf(A))))
    else:
        Q, R = ca.qr(A)
    Qt = Q.T
    return lambda b: ca.solve(R, ca.mtimes(Qt, b[rowperm, :]))[back, :]


def agent_sx(problem: Problem, i: int, runtime: bool = False, index: bool = False,
             terms: tuple[str, ...] = AGENT_TERMS) -> AgentSX:
    """The controller ``terms`` (default: all of :data:`AGENT_TERMS`; ∇f_i, H_i and
    ∂∇f_i/∂t are always there) of agent ``i`` (1-based) derived with CasADi AD.  The cost
    parameters take agent i's values, or (``runtime``) tau and the parameters are the
    entries of the input ``prm`` = [tau, parameters in spec order].  With ``index`` the
    agent index is the symbol ``AgentSX.i`` (the terms of every agent with the same
    :func:`agent_key`, ``index=True``); else it is the number i.

    The derivatives (∇f, H, ∂∇f/∂t, grad_tt, dH/dt) go through one ``ca.cse`` pool (cheap:
    O(m²) nodes); the solves share one factorisation of H (:func:`linear_solver`)."""
    if not 1 <= i <= problem.N:
        raise ValueError(f"agent: must be in 1..{problem.N}, got {i}")
    m = problem.m
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", m)
    v = ca.SX.sym("v", m)
    env: dict[str, object] = {name: x[k] for k, name in enumerate(problem.state)}
    env["t"] = t
    isym = ca.SX.sym("i") if index else None
    env["i"] = isym if index else float(i)
    prm = None
    if runtime:
        prm = ca.SX.sym("prm", 1 + len(problem.parameters))
        tau = prm[0]
        env.update({p.name: prm[1 + k] for k, p in enumerate(problem.parameters)})
    else:
        tau = problem.gains.tau if problem.gains.tau is not None else 1.0
        env.update({p.name: float(p.value[i - 1] if p.per_agent else p.value)
                    for p in problem.parameters})
    f = to_casadi(problem.costs[i - 1].tree, env)

    unknown = sorted(set(terms) - set(AGENT_TERMS))
    if unknown:
        raise ValueError(f"terms: unknown {unknown}; expected some of {', '.join(AGENT_TERMS)}")
    want = set(terms)
    second = bool(want & {"grad_tt", "hessian_dot", "phi_double"})   # second-order terms

    grad = ca.gradient(f, x)
    H = ca.jacobian(grad, x)
    grad_t = ca.jacobian(grad, t)
    out: dict[str, ca.SX] = {}
    if second:
        grad_tt = ca.jacobian(ca.mtimes(H, v) + grad_t, t)
        hessian_dot = ca.reshape(
            ca.jtimes(ca.vec(H), ca.vertcat(x, t), ca.vertcat(v, ca.SX(1.0))), m, m)
        grad, H, grad_t, grad_tt, hessian_dot = ca.cse([grad, H, grad_t, grad_tt, hessian_dot])
        out.update(grad_tt=grad_tt, hessian_dot=hessian_dot)
    else:
        grad, H, grad_t = ca.cse([grad, H, grad_t])
    out.update(grad=grad, hessian=H, grad_t=grad_t)
    if "dgrad_dt" in want:
        out["dgrad_dt"] = ca.mtimes(H, v) + grad_t
    if want & {"phi_single", "S", "phi_double"}:
        solve = linear_solver(H)
        if "phi_single" in want:
            out["phi_single"] = -solve(tau * grad + grad_t)
        if want & {"S", "phi_double"}:
            S = solve(grad_t + grad)
            out["S"] = S
        if "phi_double" in want:
            out["phi_double"] = (-v + solve(ca.mtimes(hessian_dot, S) - grad_tt - grad_t)
                                 - ca.mtimes(H, grad))
    keep = want | {"grad", "hessian", "grad_t"}
    return AgentSX(t, x, v, {k: ca.densify(out[k]) for k in AGENT_TERMS if k in keep}, prm,
                   isym)


def casadi_functions(problem: Problem, i: int) -> dict[str, ca.Function]:
    """Each term of agent ``i`` as a ``ca.Function`` of (t, x, v) with a dense
    output (an m×m matrix for ``hessian``/``hessian_dot``; ``np.array(out).ravel()``
    is then row-major)."""
    a = agent_sx(problem, i)
    return {name: ca.Function(f"{name}_{i}", [a.t, a.x, a.v], [expr], ["t", "x", "v"], [name])
            for name, expr in a.terms.items()}


# ---------------------------------------------------------------------------
# potential
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class PotentialSX:
    rel: ca.SX
    r: ca.SX                       # ‖rel‖ as an expression of rel
    V_initial: ca.SX
    V_other: ca.SX                 # with the far branch (r >= R): V(R)
    grad_initial: ca.SX            # ∂V_ij/∂x_i, m-vector
    grad_other: ca.SX              # 0 for r >= R
    Rd: ca.SX | None = None        # run-time form only: the input [R, d]


def _barrier_sx(R: float, d: float, r: ca.SX) -> tuple[ca.SX, ca.SX]:
    """docs/design.md's default potential: V for initial pairs and the antiderivative
    whose derivative is (r − d)(R − r)²/r² for the other pairs (V(d) = 0)."""
    Vi = (r - d) ** 2 / (r * (R - r))

    def prim(s):
        return s ** 2 / 2 - (2 * R + d) * s + (R ** 2 + 2 * d * R) * ca.log(s) + d * R ** 2 / s

    Vo = prim(r) - prim(ca.SX(d))
    return Vi, Vo


def potential_sx(problem: Problem, runtime: bool = False) -> PotentialSX:
    """V_ij and ∂V_ij/∂x_i with the spec's R and d, or (``runtime``) with R and d the
    entries of the input ``Rd``."""
    m = problem.m
    Rd = ca.SX.sym("Rd", 2) if runtime else None
    R, d = (Rd[0], Rd[1]) if runtime else (float(problem.swarm.R), float(problem.swarm.d))
    rs = ca.SX.sym("r")
    pot = problem.swarm.potential
    if pot.kind == "barrier":
        Vi, Vo = _barrier_sx(R, d, rs)
    else:
        env = {"r": rs, "d": d, "R": R}
        Vi = to_casadi(pot.initial.tree, env)
        Vo = to_casadi(pot.other.tree, env)
    dVi = ca.gradient(Vi, rs)
    dVo = ca.gradient(Vo, rs)
    Vo_far = (ca.substitute(Vo, rs, R) if runtime else
              float(ca.evalf(ca.substitute(Vo, rs, ca.SX(R)))))
    rel = ca.SX.sym("rel", m)
    r = ca.norm_2(rel)
    if runtime:
        vi, dvi, vo, dvo = ca.substitute([Vi, dVi, Vo, dVo], [rs], [r])
    else:
        vi, dvi, vo, dvo = ca.Function("V", [rs], [Vi, dVi, Vo, dVo])(r)
    inside = r < R
    V_other = ca.if_else(inside, vo, Vo_far)
    grad_initial = dvi * rel / r
    grad_other = ca.if_else(inside, dvo * rel / r, ca.SX.zeros(m))
    return PotentialSX(rel, r, vi, V_other, ca.densify(grad_initial), ca.densify(grad_other),
                       Rd)


def casadi_potential_functions(problem: Problem) -> dict[str, ca.Function]:
    """``potential(rel, initial)`` -> V_ij and ``potential_grad(rel, initial)`` ->
    ∂V_ij/∂x_i (``initial`` nonzero selects the initial-neighbour branch), plus the
    four branches as functions of ``rel`` alone: ``potential_initial``,
    ``potential_other``, ``potential_grad_initial``, ``potential_grad_other``."""
    p = potential_sx(problem)
    flag = ca.SX.sym("initial")
    sel = flag != 0
    return {
        "potential": ca.Function("potential", [p.rel, flag],
                                 [ca.if_else(sel, p.V_initial, p.V_other)],
                                 ["rel", "initial"], ["V"]),
        "potential_grad": ca.Function("potential_grad", [p.rel, flag],
                                      [ca.if_else(sel, p.grad_initial, p.grad_other)],
                                      ["rel", "initial"], ["dV"]),
        "potential_initial": ca.Function("potential_initial", [p.rel], [p.V_initial]),
        "potential_other": ca.Function("potential_other", [p.rel], [p.V_other]),
        "potential_grad_initial": ca.Function("potential_grad_initial", [p.rel], [p.grad_initial]),
        "potential_grad_other": ca.Function("potential_grad_other", [p.rel], [p.grad_other]),
    }


# ---------------------------------------------------------------------------
# SymPy side, evaluated in mpmath
# ---------------------------------------------------------------------------


def _safe_names(symbols) -> tuple[dict, list]:
    """Rename the problem's SymPy symbols to fixed names for lambdify."""
    m = len(symbols.x)
    xs = [sp.Symbol(f"x{k}", real=True) for k in range(m)]
    vs = [sp.Symbol(f"v{k}", real=True) for k in range(m)]
    ts = sp.Symbol("t", real=True)
    ren = dict(zip(symbols.x, xs)) | dict(zip(symbols.v, vs)) | {symbols.t: ts}
    return ren, [ts, *xs, *vs]


def _flat(matrix) -> list:
    """Entries of a SymPy matrix, row-major."""
    return [matrix[r, c] for r in range(matrix.rows) for c in range(matrix.cols)]


def sympy_agent_evaluator(derivation, i: int) -> Callable[[float, np.ndarray, np.ndarray], dict]:
    """A function (t, x, v) -> {term: float array, row-major} for the SymPy terms
    of agent ``i``, evaluated with ``_DIGITS`` digits, then rounded."""
    a = derivation.agent(i)
    ren, args = _safe_names(derivation.symbols)
    sizes, exprs = [], []
    for name in AGENT_TERMS:
        value = getattr(a, name)
        flat = _flat(value.out if hasattr(value, "out") else value)
        sizes.append(len(flat))
        exprs.extend(flat)
    steps = []
    seen = set()
    for prog in (a.phi_single, a.phi_double, a.S):
        for sym, e in prog.steps:
            if sym not in seen:
                seen.add(sym)
                steps.append((sym, _printable(e.xreplace(ren))))
    exprs = [_printable(sp.sympify(e).xreplace(ren)) for e in exprs]
    fn = sp.lambdify(args, exprs, modules=[_EXTRA_FUNCTIONS, "mpmath"], printer=_printer(),
                     cse=lambda es: _with_steps(steps, es))

    def evaluate(t, x, v) -> dict:
        with mpmath.workdps(_DIGITS):
            vals = fn(mpmath.mpf(float(t)), *[mpmath.mpf(float(e)) for e in x],
                      *[mpmath.mpf(float(e)) for e in v])
            out, k = {}, 0
            for name, n in zip(AGENT_TERMS, sizes):
                out[name] = np.array([_to_float(e) for e in vals[k:k + n]])
                k += n
            return out

    return evaluate


def _dirac_delta(x, k=0):
    """DiracDelta (from differentiating sign(x) = d|x|/dx): 0 away from 0, NaN at 0
    (where CasADi's derivative of sign, 0, is not the distribution either)."""
    return mpmath.mpf(0) if x != 0 else mpmath.nan


def _heaviside(x, h0=None):
    return mpmath.mpf(1) if x > 0 else mpmath.mpf(0) if x < 0 else mpmath.nan


#: Functions SymPy derivatives can produce that mpmath does not define.
_EXTRA_FUNCTIONS = {"DiracDelta": _dirac_delta, "Heaviside": _heaviside}


def _with_steps(steps: list, exprs) -> tuple[list, list]:
    """lambdify's ``cse`` hook: the program's own steps first, then the repeated
    subtrees of everything (which may use the steps).  SymPy's hash-based
    ``tree_cse`` only: ``sympy.cse``'s extra Add/Mul argument matching costs more
    than it saves on large linear sums."""
    subs, reduced = tree_cse(list(exprs), sp.numbered_symbols("_c", real=True),
                             opt_subs={}, order="none")
    return list(steps) + list(subs), list(reduced)


def _printer() -> MpmathPrinter:
    """lambdify's own mpmath printer settings, but printing sums in stored
    order (sorting the terms of large sums dominates the printing time)."""
    return MpmathPrinter({"fully_qualified_modules": False, "inline": True,
                          "allow_unknown_functions": True, "user_functions": {},
                          "order": "none"})


def _printable(e: sp.Expr) -> sp.Expr:
    """Complex infinity (a division by an exact zero, e.g. a singular constant H)
    has no mpmath spelling; it is evaluated as NaN."""
    return e.xreplace({sp.zoo: sp.nan}) if e.has(sp.zoo) else e


def _to_float(e) -> float:
    """The high-precision value rounded to the nearest double (adds at most
    1.1e-16 relative error); a value with an imaginary part (the real function is
    undefined there, e.g. log of a negative number) is NaN."""
    if isinstance(e, mpmath.mpc):
        if e.imag != 0:
            return math.nan
        e = e.real
    return float(e)


def sympy_potential_evaluator(derivation) -> Callable[[np.ndarray], dict]:
    """A function rel -> {potential term: float array} (``_DIGITS`` digits, rounded)."""
    p = derivation.potential
    m = len(p.rel)
    rs = [sp.Symbol(f"q{k}", real=True) for k in range(m)]
    ren = dict(zip(p.rel, rs))
    rho = sp.sqrt(sum(e ** 2 for e in rs))
    exprs = [
        p.value(True).subs(p.r, rho),
        p.value(False).subs(p.r, rho),
        *[e.xreplace(ren) for e in p.grad(True)],
        *[e.xreplace(ren) for e in p.grad(False)],
    ]
    exprs = [_printable(e) for e in exprs]
    fn = sp.lambdify(rs, exprs, modules=[_EXTRA_FUNCTIONS, "mpmath"], printer=_printer(),
                     cse=lambda es: _with_steps([], es))
    sizes = (1, 1, m, m)

    def evaluate(rel) -> dict:
        with mpmath.workdps(_DIGITS):
            vals = fn(*[mpmath.mpf(float(e)) for e in rel])
            out, k = {}, 0
            for name, n in zip(POTENTIAL_TERMS, sizes):
                out[name] = np.array([_to_float(e) for e in vals[k:k + n]])
                k += n
            return out

    return evaluate


# ---------------------------------------------------------------------------
# the cross-check
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class CrossCheck:
    """Result of :func:`crosscheck`.  ``worst`` is (term, agent, point); agent 0
    denotes a potential term, whose point is ``{"rel": ...}``; agent terms have
    points ``{"t": ..., "x": ..., "v": ...}``."""

    max_rel_diff: float
    per_term: dict[str, float]
    worst: tuple[str, int, dict]
    n_points: int


def rel_diff(a, b) -> np.ndarray:
    """Elementwise |a − b| / max(1, |a|, |b|) of two float arrays; identical
    non-finite values (both NaN, or the same infinity) agree (0), a finite value
    against a non-finite one is an infinite difference."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    fin = np.isfinite(a) & np.isfinite(b)
    with np.errstate(invalid="ignore", over="ignore"):
        scale = np.maximum(1.0, np.maximum(np.abs(a), np.abs(b)))
        out = np.where(fin, np.abs(a - b) / np.where(fin, scale, 1.0), np.inf)
    same = (~fin) & ((np.isnan(a) & np.isnan(b)) | (a == b))
    return np.where(same, 0.0, out)


def _dm_flat(value) -> np.ndarray:
    """A CasADi output as a float array, row-major."""
    return np.asarray(ca.DM(value).full(), dtype=float).ravel()


def crosscheck(derivation, n_points: int = 20, seed: int = 0,
               functions: Callable[[Problem, int], Mapping[str, ca.Function]] | None = None,
               potential_functions: Callable[[Problem], Mapping[str, ca.Function]] | None = None,
               ) -> CrossCheck:
    """Compare the SymPy derivation with the CasADi one at ``n_points`` random
    points per agent: x, v uniform in [−x_box, x_box]^m, t uniform in [0, t_end]
    (``problem.checks`` and ``problem.simulation``), the same points for every
    agent; and the potential at ``n_points`` random rel with 0 < r < R (both
    branches) plus ``n_points`` with R <= r < 2R (non-initial branch only, where
    the value is V(R) and the gradient 0).  Agents with identical costs are
    evaluated once.  ``functions``/``potential_functions`` replace
    :func:`casadi_functions`/:func:`casadi_potential_functions` (used by tests to
    show that a wrong term is caught)."""
    from .derive import substitute_parameters
    derivation = substitute_parameters(derivation)   # the spec's parameter values
    problem = derivation.problem
    functions = functions or casadi_functions
    potential_functions = potential_functions or casadi_potential_functions
    m = problem.m
    rng = np.random.default_rng(seed)
    box, t_end = problem.checks.x_box, problem.simulation.t_end
    ts = rng.uniform(0.0, t_end, n_points)
    xs = rng.uniform(-box, box, (n_points, m))
    vs = rng.uniform(-box, box, (n_points, m))

    per_term: dict[str, float] = {}
    worst: tuple[str, int, dict] = ("", 0, {})
    best = -1.0

    def record(term, agent, point, a_vals, b_vals):
        nonlocal worst, best
        if len(a_vals) != len(b_vals):
            diff = math.inf
        else:
            diff = float(np.max(rel_diff(a_vals, b_vals), initial=0.0))
        per_term[term] = max(per_term.get(term, 0.0), diff)
        if diff > best:
            best = diff
            worst = (term, agent, point)

    done: set = set()
    for i in range(1, problem.N + 1):
        key = (derivation.agent(i).f, agent_key(problem, i))
        if key in done:
            continue
        done.add(key)
        ref = sympy_agent_evaluator(derivation, i)
        fns = functions(problem, i)
        names = list(AGENT_TERMS)
        for p in range(n_points):
            t, x, v = float(ts[p]), xs[p], vs[p]
            a_all = ref(t, x, v)
            point = {"t": t, "x": tuple(float(e) for e in x), "v": tuple(float(e) for e in v)}
            for name in names:
                b = _dm_flat(fns[name](t, ca.DM(x), ca.DM(v)))
                record(name, i, point, a_all[name], b)

    pref = sympy_potential_evaluator(derivation)
    pfns = potential_functions(problem)
    R = float(problem.swarm.R)
    for p in range(2 * n_points):
        u = rng.normal(size=m)
        u /= np.linalg.norm(u) or 1.0
        if p < n_points:
            r = rng.uniform(0.02 * R, 0.98 * R)
            names = POTENTIAL_TERMS
        else:
            r = rng.uniform(1.0 * R, 2.0 * R)
            names = ("potential_other", "potential_grad_other")
        rel = u * r
        a_all = pref(rel)
        point = {"rel": tuple(float(e) for e in rel)}
        for name in names:
            b = _dm_flat(pfns[name](ca.DM(rel)))
            record(name, 0, point, a_all[name], b)

    return CrossCheck(float(best), per_term, worst, n_points)


def require_agreement(cc: CrossCheck, tol: float = CROSSCHECK_TOL) -> CrossCheck:
    """Raise ``ValueError`` naming the worst term, agent and point if the two
    derivations differ by more than ``tol``; return ``cc`` otherwise."""
    if not cc.max_rel_diff <= tol:
        term, agent, point = cc.worst
        who = "potential" if agent == 0 else f"agent {agent}"
        raise ValueError(
            f"SymPy and CasADi derivations disagree: {term} of {who} differs by "
            f"{cc.max_rel_diff:.3g} (> {tol:g}) at {point}")
    return cc
