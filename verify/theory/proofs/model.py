"""Symbolic machinery shared by the proof checks.

A :class:`Model` is N agents with positions ``x[i][k]`` (and velocities ``v[i][k]``)
as real SymPy symbols, the per-agent controller terms obtained from
:func:`symbolic.derive.agent_terms` (never re-derived here), and a generic radial
potential: for every pair an undefined function ``V_i_j`` of
``r_ij = sqrt(sum_k (x_ik - x_jk)^2)``, so that ∂V_ij/∂x_i = V'(r)(x_i − x_j)/r comes
out of SymPy's differentiation.  V_ij and V_ji are the same function (Definition
defswarm item 1) unless a check asks for the asymmetric variant; V_ii = c.

* generic model: f_i = σ/2‖x‖² + g_i(t)ᵀx with undefined g_{i,k}(t), symbolic σ>0,
  α, β, τ — the premise ∇f_i = σx_i + g_i(t) of both theorems.
* user model: the costs, gains and potential of a :class:`symbolic.derive.Derivation`.

Time derivatives are taken by SymPy on x_ik(t), v_ik(t) (chain rule by ``sp.diff``),
then the derivatives are replaced by the dynamics.  "Reduces to 0" (:func:`is_equal`)
first compares both sides as Laurent polynomials over their atoms
(:mod:`verify.theory.proofs.fast`: exact expansion, sgn made odd structurally,
sgn(−y) → −sgn(y), x·x⁻¹ = 1); if they differ, :func:`canon` (Subs of derivatives of V
become named functions, sgn made odd, ``expand``) followed by ``cancel``/``trigsimp``
decides (this path also knows sqrt(P)² = P).  sgn terms are otherwise left symbolic.

:func:`evaluate` substitutes an exact point (rational numbers; a concrete potential
for V) — used to search and confirm counterexamples exactly or with ``evalf(50)``.
"""

from __future__ import annotations

import itertools
import random
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Callable, Iterable

import sympy as sp
from sympy.core.function import AppliedUndef

from symbolic.derive import Symbols, agent_terms

T = sp.Symbol("t", real=True)
SIGMA = sp.Symbol("sigma", positive=True)
ALPHA = sp.Symbol("alpha", nonnegative=True)
BETA = sp.Symbol("beta", positive=True)
TAU = sp.Symbol("tau", positive=True)
CONST = sp.Symbol("c", nonnegative=True)   # V_ii = c (Definition defswarm item 3)
A_COEF = sp.Symbol("a", real=True, nonzero=True)   # Remark Remarksingle2: (a x + g(t))^(2n)

DEFAULT_R = sp.Integer(5)
DEFAULT_D = sp.Rational(1, 2)
RVAR = sp.Symbol("r", positive=True)


# ---------------------------------------------------------------------------
# canonical form
# ---------------------------------------------------------------------------

def as_expr(x) -> sp.Basic:
    """A SymPy object for an internal value (never parses strings)."""
    if isinstance(x, sp.Basic):
        return x
    if isinstance(x, bool):
        raise TypeError("bool is not an expression")
    if isinstance(x, int):
        return sp.Integer(x)
    if isinstance(x, Fraction):
        return sp.Rational(x.numerator, x.denominator)
    if isinstance(x, float):
        return sp.Float(x)
    raise TypeError(f"not an expression: {type(x).__name__}")


_DERIV: dict[str, tuple[str, int]] = {}


def dfun(base: str, k: int) -> sp.FunctionClass:
    """The k-th derivative of the potential function named ``base``, as an undefined
    function ``base__d{k}`` (k = 0 is the function itself)."""
    if k == 0:
        return sp.Function(base)
    name = f"{base}__d{k}"
    _DERIV[name] = (base, k)
    return sp.Function(name)


def base_and_order(name: str) -> tuple[str, int]:
    return _DERIV.get(name, (name, 0))


def _is_subs_of_derivative(e: sp.Basic) -> bool:
    return (isinstance(e, sp.Subs) and isinstance(e.expr, sp.Derivative)
            and isinstance(e.expr.expr, AppliedUndef) and len(e.variables) == 1
            and len(e.expr.expr.args) == 1 and e.expr.expr.args[0] == e.variables[0])


def _subs_to_func(e: sp.Subs) -> sp.Expr:
    f = e.expr.expr.func
    order = sum(c for _, c in e.expr.variable_count)
    base, k = base_and_order(f.__name__)
    return dfun(base, k + order)(sp.expand(e.point[0]))


_SIGN: dict = {}


def _canon_sign(e: sp.Expr) -> sp.Expr:
    hit = _SIGN.get(e)
    if hit is not None:
        return hit
    arg = sp.expand(e.args[0])
    out = -sp.sign(sp.expand(-arg)) if arg.could_extract_minus_sign() else sp.sign(arg)
    _SIGN[e] = out
    return out


_CANON: dict = {}


def _fix_signs(out):
    if out.has(sp.sign):
        signs = {a: _canon_sign(a) for a in out.atoms(sp.sign)}
        if any(v != k for k, v in signs.items()):
            out = out.xreplace(signs)
    return out


def tidy(expr):
    """Subs of derivatives of V become named functions and sgn arguments are made
    canonical (sgn(−y) → −sgn(y)); no global expansion."""
    if isinstance(expr, sp.MatrixBase):
        return sp.ImmutableMatrix(expr.shape[0], expr.shape[1], [tidy(e) for e in expr])
    out = as_expr(expr)
    if out.has(sp.Subs):
        out = out.replace(_is_subs_of_derivative, _subs_to_func)
    return _fix_signs(out)


def canon(expr):
    """Canonical form used for 'reduces to 0': :func:`tidy`, then ``expand``."""
    if isinstance(expr, sp.MatrixBase):
        return sp.ImmutableMatrix(expr.shape[0], expr.shape[1], [canon(e) for e in expr])
    expr = as_expr(expr)
    hit = _CANON.get(expr)
    if hit is not None:
        return hit
    out = tidy(expr)
    out = sp.expand(out)
    if out.has(sp.sign):
        out2 = _fix_signs(out)
        if out2 is not out:
            out = sp.expand(out2)
    if len(_CANON) > 200000:   # pragma: no cover - bound the memo
        _CANON.clear()
    _CANON[expr] = out
    return out


def is_zero(expr) -> bool:
    e = canon(expr)
    if isinstance(e, sp.MatrixBase):
        return all(_scalar_zero(x) for x in e)
    return _scalar_zero(e)


def is_equal(lhs, rhs, fast_only: bool = False) -> bool:
    """lhs − rhs reduces to 0 (polynomial view first, then the full canonical form
    unless ``fast_only``)."""
    if isinstance(lhs, sp.MatrixBase):
        if lhs.shape != rhs.shape:
            return False
        return all(is_equal(a, b, fast_only) for a, b in zip(lhs, rhs))
    if _fast_poly_equal(lhs, rhs):
        return True
    return False if fast_only else full_equal(lhs, rhs)


def _fast_poly_equal(lhs, rhs) -> bool:
    from .fast import poly_equal as pe
    return pe(as_expr(lhs), as_expr(rhs))


def full_equal(lhs, rhs) -> bool:
    """The slow path: full canonical forms (sqrt kept, so r² = P is used), then cheap
    rational / trigonometric simplification."""
    if isinstance(lhs, sp.MatrixBase):
        return all(full_equal(a, b) for a, b in zip(lhs, rhs))
    d = canon(lhs) - canon(rhs)
    return _scalar_zero(d) or is_zero(d)


def _scalar_zero(e: sp.Expr) -> bool:
    """0 structurally, or after cheap rational / trigonometric simplification (sgn,
    |·|, max terms stay symbolic: only tiny such expressions are simplified)."""
    if e == 0:
        return True
    ops = sp.count_ops(e)
    if e.has(sp.sign, sp.Abs, sp.Max, sp.Min):
        return ops < 30 and sp.simplify(e) == 0
    if e.has(sp.Subs) or ops > 1500:
        return False
    try:
        c = sp.cancel(sp.together(e))
        if c == 0:
            return True
        if c.has(sp.sin, sp.cos, sp.tan, sp.exp, sp.sinh, sp.cosh, sp.tanh) and ops < 600:
            return canon(sp.trigsimp(c)) == 0
    except (sp.PolynomialError, TypeError):  # pragma: no cover
        return False
    return False


# ---------------------------------------------------------------------------
# matrices
# ---------------------------------------------------------------------------

_KRON: dict = {}


def kron(a: sp.MatrixBase, b: sp.MatrixBase) -> sp.ImmutableMatrix:
    """a ⊗ b (cached: the factors are small constant matrices)."""
    key = (sp.ImmutableMatrix(a), sp.ImmutableMatrix(b))
    hit = _KRON.get(key)
    if hit is None:
        A, B = key
        rows = []
        for i in range(A.rows):
            for k in range(B.rows):
                rows.append([A[i, j] * B[k, l] for j in range(A.cols) for l in range(B.cols)])
        hit = _KRON[key] = sp.ImmutableMatrix(rows)
    return hit


def Pi(N: int) -> sp.ImmutableMatrix:
    """Π = I_N − (1/N) 1 1ᵀ."""
    return sp.ImmutableMatrix(sp.eye(N) - sp.ones(N, N) / N)


def stack(vectors: Iterable[sp.MatrixBase]) -> sp.ImmutableMatrix:
    rows = []
    for vec in vectors:
        rows.extend(list(vec))
    return sp.ImmutableMatrix(rows)


def dot(a, b) -> sp.Expr:
    return sum((p * q for p, q in zip(a, b)), sp.S.Zero)


def sgn_vec(vec) -> sp.ImmutableMatrix:
    return sp.ImmutableMatrix([sp.sign(e) for e in vec])


def norm1(vec) -> sp.Expr:
    return sum((sp.Abs(e) for e in vec), sp.S.Zero)


def norm2sq(vec) -> sp.Expr:
    return sum((e ** 2 for e in vec), sp.S.Zero)


def norm2(vec) -> sp.Expr:
    """‖vec‖₂ as sqrt of the expanded sum of squares (one canonical form: SymPy would
    otherwise turn sqrt(y²) into |y| in some places and not in others)."""
    return sp.sqrt(sp.expand(norm2sq(vec)))


# ---------------------------------------------------------------------------
# graphs
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Graph:
    """Undirected unweighted graph on N nodes (0-based edges i < j), oriented
    incidence matrix D (N × |E|, +1 at i, −1 at j) and Laplacian L."""

    N: int
    edges: tuple[tuple[int, int], ...]
    name: str = ""

    def neighbours(self, i: int) -> tuple[int, ...]:
        return tuple(sorted({b for a, b in self.edges if a == i} | {a for a, b in self.edges if b == i}))

    @property
    def D(self) -> sp.ImmutableMatrix:
        M = sp.zeros(self.N, len(self.edges))
        for e, (a, b) in enumerate(self.edges):
            M[a, e], M[b, e] = 1, -1
        return sp.ImmutableMatrix(M)

    @property
    def L(self) -> sp.ImmutableMatrix:
        M = sp.zeros(self.N, self.N)
        for a, b in self.edges:
            M[a, a] += 1
            M[b, b] += 1
            M[a, b] -= 1
            M[b, a] -= 1
        return sp.ImmutableMatrix(M)

    def connected(self) -> bool:
        seen, todo = {0}, [0]
        while todo:
            a = todo.pop()
            for b in self.neighbours(a):
                if b not in seen:
                    seen.add(b)
                    todo.append(b)
        return len(seen) == self.N

    def label(self) -> str:
        return self.name or "{" + ", ".join(f"({a + 1},{b + 1})" for a, b in self.edges) + "}"


def complete_graph(N: int) -> Graph:
    return Graph(N, tuple(itertools.combinations(range(N), 2)), f"K{N}")


def path_graph(N: int) -> Graph:
    return Graph(N, tuple((i, i + 1) for i in range(N - 1)), f"P{N}")


def star_graph(N: int) -> Graph:
    return Graph(N, tuple((0, i) for i in range(1, N)), f"S{N}")


def test_graphs(N: int) -> tuple[Graph, ...]:
    """The graphs the compact-form identities are checked on."""
    out = [complete_graph(N)]
    if N >= 3:
        out.append(path_graph(N))
    if N >= 4:
        out.append(star_graph(N))
    return tuple(out)


def all_connected_graphs(N: int) -> Iterable[Graph]:
    pairs = list(itertools.combinations(range(N), 2))
    for mask in range(1, 2 ** len(pairs)):
        g = Graph(N, tuple(p for b, p in enumerate(pairs) if mask >> b & 1))
        if g.connected():
            yield g


# ---------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------

_POT_DERIV: dict = {}


@dataclass(frozen=True)
class Potential:
    """A concrete radial potential used to evaluate V and its derivatives at points
    (``V`` is V(r) for pairs that are initial neighbours, 0 < r < R)."""

    V: sp.Expr
    R: sp.Rational
    d: sp.Rational
    name: str

    def derivative(self, k: int) -> sp.Expr:
        key = (self, k)
        if key not in _POT_DERIV:
            _POT_DERIV[key] = sp.diff(self.V, RVAR, k) if k else self.V
        return _POT_DERIV[key]


def default_potential() -> Potential:
    """DESIGN.md's default barrier for initial neighbours, R = 5, d = 1/2."""
    R, d, r = DEFAULT_R, DEFAULT_D, RVAR
    return Potential((r - d) ** 2 / (r * (R - r)), R, d,
                     "default barrier V(r) = (r - d)^2/(r (R - r)), R = 5, d = 1/2, "
                     "every pair an initial neighbour")


@dataclass(frozen=True)
class Model:
    N: int
    m: int
    x: tuple[tuple[sp.Symbol, ...], ...]
    v: tuple[tuple[sp.Symbol, ...], ...]
    xd: tuple[tuple[sp.Symbol, ...], ...]    # ẋ_i as free symbols (single integrator)
    vd: tuple[tuple[sp.Symbol, ...], ...]    # v̇_i as free symbols (double integrator)
    sigma: sp.Expr | None
    alpha: sp.Expr
    beta: sp.Expr
    tau: sp.Expr | None
    f: tuple[sp.Expr, ...]
    grad: tuple[sp.ImmutableMatrix, ...]
    hessian: tuple[sp.ImmutableMatrix, ...]
    grad_t: tuple[sp.ImmutableMatrix, ...]
    grad_tt: tuple[sp.ImmutableMatrix, ...]
    dgrad_dt: tuple[sp.ImmutableMatrix, ...]
    phi_single: tuple[sp.ImmutableMatrix, ...]
    phi_double: tuple[sp.ImmutableMatrix, ...]
    S: tuple[sp.ImmutableMatrix, ...]
    g: tuple[sp.ImmutableMatrix, ...] | None     # ∇f_i − σ x_i when the premise holds
    premise: bool
    premise_reason: str
    potential: Potential
    source: str                                   # "generic" or "spec <name>"
    symmetric: bool = True
    g_funcs: tuple[tuple[sp.Expr, ...], ...] = ()  # undefined g_{i,k}(t) (generic)
    box: tuple | None = None      # (x_box, t_end) of a spec's check region

    # -- symbols -----------------------------------------------------------
    def X(self) -> sp.ImmutableMatrix:
        return stack(sp.ImmutableMatrix(row) for row in self.x)

    def Vel(self) -> sp.ImmutableMatrix:
        return stack(sp.ImmutableMatrix(row) for row in self.v)

    def xvec(self, i: int) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(self.x[i])

    def vvec(self, i: int) -> sp.ImmutableMatrix:
        return sp.ImmutableMatrix(self.v[i])

    # -- potential -----------------------------------------------------------
    def pair_name(self, i: int, j: int) -> str:
        if self.symmetric:
            a, b = min(i, j), max(i, j)
            return f"V{a + 1}_{b + 1}"
        return f"V{i + 1}_{j + 1}"

    def sqdist(self, i: int, j: int, coords=None) -> sp.Expr:
        c = coords if coords is not None else self.x
        return sp.expand(sum((c[i][k] - c[j][k]) ** 2 for k in range(self.m)))

    def V(self, i: int, j: int, coords=None) -> sp.Expr:
        """V_ij as a function of the positions (or of ``coords``, e.g. e_X)."""
        if i == j:
            return CONST
        return sp.Function(self.pair_name(i, j))(sp.sqrt(self.sqdist(i, j, coords)))

    def gradV(self, i: int, j: int, wrt: int, coords=None) -> sp.ImmutableMatrix:
        """∂V_ij/∂x_wrt (column), by differentiation."""
        c = coords if coords is not None else self.x

        def make():
            e = self.V(i, j, coords)
            return tidy(sp.ImmutableMatrix([sp.diff(e, c[wrt][k]) for k in range(self.m)]))
        return _cached(self, ("gradV", i, j, wrt, None if coords is None else c[0][0].name), make)

    def s(self, i: int) -> sp.ImmutableMatrix:
        """s_i = Σ_j ∂V_ij/∂x_i (the sum over N_i equals the sum over all j by
        Definition defswarm item 4)."""
        return _cached(self, ("s", i), lambda: tidy(sum(
            (self.gradV(i, j, i) for j in range(self.N) if j != i), sp.zeros(self.m, 1))))

    # -- time derivatives ---------------------------------------------------
    def ddt(self, expr, xdot=None, vdot=None):
        """d/dt by SymPy's chain rule on x_ik(t), v_ik(t); ẋ replaced by ``xdot``
        (default: the free symbols xd), v̇ by ``vdot`` (default: free symbols vd)."""
        xdot = xdot if xdot is not None else self.xd
        vdot = vdot if vdot is not None else self.vd
        fx = [[sp.Function(f"X{i + 1}_{k + 1}")(T) for k in range(self.m)] for i in range(self.N)]
        fv = [[sp.Function(f"W{i + 1}_{k + 1}")(T) for k in range(self.m)] for i in range(self.N)]
        to_f = {}
        back = {}
        for i in range(self.N):
            for k in range(self.m):
                to_f[self.x[i][k]] = fx[i][k]
                to_f[self.v[i][k]] = fv[i][k]
                back[sp.Derivative(fx[i][k], T)] = xdot[i][k]
                back[sp.Derivative(fv[i][k], T)] = vdot[i][k]
        for i in range(self.N):
            for k in range(self.m):
                back[fx[i][k]] = self.x[i][k]
                back[fv[i][k]] = self.v[i][k]

        def one(e):
            d = sp.diff(as_expr(e).xreplace(to_f), T)
            return d.xreplace(back)

        if isinstance(expr, sp.MatrixBase):
            return tidy(expr.applyfunc(one))
        return tidy(one(expr))


_CACHE: dict = {}


def _cached(model: Model, key, fn):
    k = (id(model), key)
    if k not in _CACHE:
        _CACHE[k] = fn()
    return _CACHE[k]


def _syms(prefix: str, N: int, m: int) -> tuple[tuple[sp.Symbol, ...], ...]:
    return tuple(tuple(sp.Symbol(f"{prefix}{i + 1}_{k + 1}", real=True) for k in range(m))
                 for i in range(N))


_GENERIC: dict = {}


def generic_model(N: int, m: int, symmetric: bool = True,
                  sigma_per_agent: bool = False) -> Model:
    """f_i = σ/2‖x‖² + g_i(t)ᵀx, undefined g_{i,k}(t), symbolic σ, α, β, τ.

    ``sigma_per_agent`` (a deliberately wrong variant): f_i uses its own σ_i, so the
    premise with a common σ fails."""
    key = (N, m, symmetric, sigma_per_agent)
    if key in _GENERIC:
        return _GENERIC[key]
    x, v, xd, vd = _syms("x", N, m), _syms("v", N, m), _syms("xd", N, m), _syms("vd", N, m)
    gf = tuple(tuple(sp.Function(f"g{i + 1}_{k + 1}")(T) for k in range(m)) for i in range(N))
    cols = {name: [] for name in ("f", "grad", "hessian", "grad_t", "grad_tt", "dgrad_dt",
                                  "phi_single", "phi_double", "S")}
    for i in range(N):
        sig = sp.Symbol(f"sigma{i + 1}", positive=True) if sigma_per_agent else SIGMA
        f = sig / 2 * sum(xk ** 2 for xk in x[i]) + sum(gk * xk for gk, xk in zip(gf[i], x[i]))
        at = agent_terms(f, Symbols(x[i], v[i], T), i + 1, TAU)
        cols["f"].append(f)
        for name in ("grad", "hessian", "grad_t", "grad_tt", "dgrad_dt"):
            cols[name].append(getattr(at, name))
        cols["phi_single"].append(_explicit(at.phi_single))
        cols["phi_double"].append(_explicit(at.phi_double))
        cols["S"].append(_explicit(at.S))
    g = None if sigma_per_agent else tuple(sp.ImmutableMatrix(row) for row in gf)
    model = Model(N, m, x, v, xd, vd, None if sigma_per_agent else SIGMA, ALPHA, BETA, TAU,
                  **{k: tuple(vals) for k, vals in cols.items()}, g=g,
                  premise=not sigma_per_agent,
                  premise_reason=("∇f_i = σ x_i + g_i(t) by construction" if not sigma_per_agent
                                  else "each agent has its own σ_i (deliberately wrong variant)"),
                  potential=default_potential(), source="generic", symmetric=symmetric,
                  g_funcs=gf)
    _GENERIC[key] = model
    return model


def _explicit(program) -> sp.ImmutableMatrix:
    out = program.explicit(max_ops=200000)
    if out is None:  # pragma: no cover - only for very large user costs
        raise ValueError("term too large to make explicit")
    return sp.ImmutableMatrix(out)


def _rational(x) -> sp.Rational:
    return sp.nsimplify(x, rational=True)


def user_model(derivation, N: int | None = None, symmetric: bool = True) -> Model:
    """The model of a user's :class:`symbolic.derive.Derivation` (agents 1..N)."""
    prob = derivation.problem
    N = prob.N if N is None else N
    m = prob.m
    key = (id(derivation), N, symmetric)
    if key in _GENERIC:
        return _GENERIC[key][1]
    x, v, xd, vd = _syms("x", N, m), _syms("v", N, m), _syms("xd", N, m), _syms("vd", N, m)
    sy = derivation.symbols
    cols = {name: [] for name in ("f", "grad", "hessian", "grad_t", "grad_tt", "dgrad_dt",
                                  "phi_single", "phi_double", "S")}
    for i in range(N):
        at = derivation.agent(i + 1)
        mp = {sy.t: T}
        for k in range(m):
            mp[sy.x[k]] = x[i][k]
            mp[sy.v[k]] = v[i][k]
        cols["f"].append(at.f.xreplace(mp))
        for name in ("grad", "hessian", "grad_t", "grad_tt", "dgrad_dt"):
            cols[name].append(sp.ImmutableMatrix(getattr(at, name).xreplace(mp)))
        for name in ("phi_single", "phi_double", "S"):
            cols[name].append(sp.ImmutableMatrix(_explicit(getattr(at, name)).xreplace(mp)))
    premise, reason, sigma, g = _premise(cols["grad"], cols["hessian"], x, m)
    pt = derivation.potential
    pot = Potential(pt.V_initial.xreplace({pt.r: RVAR}), pt.R, pt.d,
                    f"the spec's potential ({pt.kind}) V(r) = {sp.sstr(pt.V_initial)}, "
                    f"R = {pt.R}, d = {pt.d}, every pair an initial neighbour")
    gains = prob.gains
    model = Model(N, m, x, v, xd, vd, sigma, _rational(gains.alpha), _rational(gains.beta),
                  None if gains.tau is None else _rational(gains.tau),
                  **{k: tuple(vals) for k, vals in cols.items()}, g=g, premise=premise,
                  premise_reason=reason, potential=pot, source=f"spec {prob.name}",
                  symmetric=symmetric,
                  box=(_rational(prob.checks.x_box), _rational(prob.simulation.t_end)))
    _GENERIC[key] = (derivation, model)   # keep the derivation alive while cached
    return model


def _premise(grads, hessians, x, m):
    """Is ∇f_i = σ x_i + g_i(t) with one σ > 0 for all agents?"""
    sigma = None
    for i, H in enumerate(hessians):
        if H.free_symbols:
            return False, (f"H_{i + 1} = {sp.sstr(H)} depends on "
                           f"{', '.join(sorted(map(str, H.free_symbols)))}: ∇f_{i + 1} is not "
                           "σ x + g(t)"), None, None
        if H != H[0, 0] * sp.eye(m):
            return False, f"H_{i + 1} = {sp.sstr(H)} is not a multiple of the identity", None, None
        if sigma is None:
            sigma = H[0, 0]
        elif H[0, 0] != sigma:
            return False, (f"H_{i + 1} = {H[0, 0]}·I differs from H_1 = {sigma}·I: no common σ"), \
                None, None
    if not (sigma.is_positive):
        return False, f"σ = {sigma} is not positive", None, None
    g = tuple(sp.ImmutableMatrix(sp.expand(G - sigma * sp.ImmutableMatrix(x[i])))
              for i, G in enumerate(grads))
    return True, f"∇f_i = {sigma} x_i + g_i(t) with H_i = {sigma} I for every agent", sigma, g


# ---------------------------------------------------------------------------
# evaluation at exact points
# ---------------------------------------------------------------------------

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
        return pair_scale(base) * pot.derivative(k).xreplace({RVAR: arg})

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


# ---------------------------------------------------------------------------
# random exact points
# ---------------------------------------------------------------------------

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
            try:
                p = prop(rng)
            except (ValueError, ZeroDivisionError, RuntimeError):
                continue
            if p is not None and _safe(residual, p):
                return p
    for n in range(tries):
        p = random_point(model, rng, close=(n % 3 == 2), line=(n % 2 == 0))
        if _safe(residual, p):
            return p
    return None


def _safe(fn, p) -> bool:
    try:
        return bool(fn(p))
    except (ZeroDivisionError, ValueError, TypeError, KeyError):
        return False


# ---------------------------------------------------------------------------
# fast 50-digit evaluation (search and sampling; a failure found this way is
# always confirmed with the exact :func:`evaluate` before it is reported)
# ---------------------------------------------------------------------------

import mpmath  # noqa: E402

from . import fast as _fast  # noqa: E402

_POT_FN: dict = {}


def _pot_callable(pot: Potential, name: str):
    key = (pot, name)
    if key not in _POT_FN:
        base, k = base_and_order(name)
        scale = pair_scale(base)
        f = sp.lambdify([RVAR], pot.derivative(k), modules="mpmath")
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
    return _fast.num_eval(items, env, funcs)
