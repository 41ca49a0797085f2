"""The symbolic model the proof checks work on.

A :class:`Model` is N agents with positions ``x[i][k]`` (and velocities ``v[i][k]``)
as real SymPy symbols, the per-agent controller terms obtained from
:func:`symbolic.derive.agent_terms` (never re-derived here), and a generic radial
potential: for every pair an undefined function ``V_i_j`` of
``r_ij = sqrt(sum_k (x_ik - x_jk)^2)``, so that ∂V_ij/∂x_i = V'(r)(x_i − x_j)/r comes
out of SymPy's differentiation.  V_ij and V_ji are the same function (Definition
defswarm item 1) unless a check asks for the asymmetric variant; V_ii = c.

* generic model (:func:`generic_model`): f_i = σ/2‖x‖² + g_i(t)ᵀx with undefined
  g_{i,k}(t), symbolic σ>0, α, β, τ — the premise ∇f_i = σx_i + g_i(t) of both theorems.
* user model (:func:`user_model`): the costs, gains and potential of a
  :class:`symbolic.derive.Derivation`.

Time derivatives (:meth:`Model.ddt`) are taken by SymPy on x_ik(t), v_ik(t) (chain
rule by ``sp.diff``), then the derivatives are replaced by the dynamics.
:class:`Potential` is a concrete radial potential used when evaluating at points
(:mod:`verify.theory.proofs.points`).
"""

from __future__ import annotations

from symbolic.derive import substitute_parameters as _substitute_parameters

from dataclasses import dataclass

import sympy as sp

from symbolic.derive import Symbols, agent_terms

from .symbols import (
    ALPHA,
    as_expr,
    BETA,
    CONST,
    DEFAULT_D,
    DEFAULT_R,
    RVAR,
    SIGMA,
    T,
    TAU,
)
from symbolic import guard

from .bounded import keep, rational
from .canon import tidy
from .matrices import stack


_POT_DERIV: dict = {}


@dataclass(frozen=True)
class Potential:
    """A concrete radial potential used to evaluate V and its derivatives at points
    (``V`` is V(r) for pairs that are initial neighbours, 0 < r < R)."""

    V: sp.Expr
    R: sp.Rational
    d: sp.Rational
    name: str
    V_other: sp.Expr | None = None     # V(r) of non-initial pairs on (0, R)
    #: per-pair spacings d_ij: ((a, b), V of that pair), 1-based a < b; () = ``V`` for all
    pairs: tuple = ()

    def pair_V(self, base: str | None = None) -> sp.Expr:
        """V of the pair named ``base`` (``V2_5``; its own d_ij), else ``V``."""
        if not self.pairs or base is None:
            return self.V
        a, b = sorted(int(k) for k in base[1:].split("_"))
        return dict(self.pairs)[(a, b)]

    def derivative(self, k: int, base: str | None = None) -> sp.Expr:
        """V^(k)(r) (of the pair ``base`` when the spacings are per pair)."""
        key = (self, k, base if self.pairs else None)
        if key not in _POT_DERIV:
            V = self.pair_V(base)
            _POT_DERIV[key] = sp.diff(V, RVAR, k) if k else V
        return _POT_DERIV[key]


def default_potential() -> Potential:
    """docs/design.md's default barrier for initial neighbours, R = 5, d = 1/2."""
    from symbolic.potential import barrier
    R, d, r = DEFAULT_R, DEFAULT_D, RVAR
    return Potential((r - d) ** 2 / (r * (R - r)), R, d,
                     "default barrier V(r) = (r - d)^2/(r (R - r)), R = 5, d = 1/2, "
                     "every pair an initial neighbour", barrier(R, d, r)[2])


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
        sq = sum((c[i][k] - c[j][k]) ** 2 for k in range(self.m))
        return guard.expand(sq, fallback=keep(sq))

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


def _expanded(e):
    """``e`` expanded (guarded; as it is when that overran: the same value)."""
    return guard.expand(e, fallback=keep(e))


def _rational(x) -> sp.Rational:
    return rational(x)


def user_model(derivation, N: int | None = None, symmetric: bool = True) -> Model:
    """The model of a user's :class:`symbolic.derive.Derivation` (agents 1..N)."""
    derivation = _substitute_parameters(derivation)   # [parameters] at the spec's values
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
                    f"R = {pt.R}, d = {pt.d}" + ("" if prob.swarm.uniform else
                                                 " for d = the smallest d_ij; each pair is "
                                                 "evaluated at its own d_ij")
                    + ", every pair an initial neighbour",
                    pt.V_other.xreplace({pt.r: RVAR}), _pair_potentials(prob, N))
    gains = prob.gains
    model = Model(N, m, x, v, xd, vd, sigma, _rational(gains.alpha), _rational(gains.beta),
                  None if gains.tau is None else _rational(gains.tau),
                  **{k: tuple(vals) for k, vals in cols.items()}, g=g, premise=premise,
                  premise_reason=reason, potential=pot, source=f"spec {prob.name}",
                  symmetric=symmetric,
                  box=(_rational(prob.checks.x_box), _rational(prob.simulation.t_end)))
    _GENERIC[key] = (derivation, model)   # keep the derivation alive while cached
    return model


def _pair_potentials(problem, N: int) -> tuple:
    """((a, b), V_initial at d_ab) for the pairs a < b <= N of a per-pair spacing (the
    concrete V_ij each pair is evaluated with, :meth:`Potential.pair_V`); () if uniform."""
    if problem.swarm.uniform:
        return ()
    from symbolic.potential import potential_terms
    by_d: dict = {}
    out = []
    for a in range(1, N + 1):
        for b in range(a + 1, N + 1):
            d = problem.swarm.d_ij(a, b)
            if d not in by_d:
                pt = potential_terms(problem, d)
                by_d[d] = pt.V_initial.xreplace({pt.r: RVAR})
            out.append(((a, b), by_d[d]))
    return tuple(out)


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
    g = tuple(sp.ImmutableMatrix(_expanded(G - sigma * sp.ImmutableMatrix(x[i])))
              for i, G in enumerate(grads))
    return True, f"∇f_i = {sigma} x_i + g_i(t) with H_i = {sigma} I for every agent", sigma, g
