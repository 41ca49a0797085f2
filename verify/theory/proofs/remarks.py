"""The Remarks around the two theorems, and the elementary inequalities the proofs
use (termwise sgn, Cauchy–Schwarz, ‖·‖₁ ≥ ‖·‖₂, Hölder)."""

from __future__ import annotations


import sympy as sp

from symbolic.derive import Symbols, agent_terms

from symbolic import guard

from .bounded import keep
from .symbols import A_COEF, T, TAU
from .matrices import dot, kron, norm1, norm2, norm2sq, Pi, stack
from .model import _explicit
from .points import random_point
from .factory import claim
from .checks import Built, Candidate, NotApplicable, builder
from .graphs import complete_graph

U = sp.Symbol("u", positive=True)


# ----------------------------------------------------------------------------
# elementary inequalities
# ----------------------------------------------------------------------------

@builder("lemma.sgn", general=True)
def b_lemma_sgn(model, rhs="abs", **_):
    """y·sgn(y) = |y| for real y (sgn(0) = 0)."""
    y = model.v[0][0]
    return y * sp.sign(y), (sp.Abs(y) if rhs == "abs" else y)


@builder("lemma.cs", general=True)
def b_lemma_cs(model, sign=1, **_):
    """Lagrange identity ‖a‖²‖b‖² − (aᵀb)² = Σ_{k<l}(a_k b_l − a_l b_k)² (⇒ Cauchy–Schwarz).
    General (any length n), by pairing: the left side is Σ_k Σ_l (a_k²b_l² − a_kb_ka_lb_l),
    whose diagonal terms k = l vanish and whose terms for k and l together are
    a_k²b_l² + a_l²b_k² − 2a_kb_ka_lb_l, the same pair-local polynomial for every pair
    {k, l} up to renaming; the right side is the sum of one square per pair.  The identity
    checked at length 2 (one diagonal pair and one off-diagonal pair) is that pair-local
    identity, so it holds for every length."""
    a = [e for row in model.x for e in row]
    b = [e for row in model.v for e in row]
    lhs = norm2sq(a) * norm2sq(b) - dot(a, b) ** 2
    rhs = sum((a[k] * b[l] - a[l] * b[k]) ** 2 for k in range(len(a)) for l in range(k + 1, len(a)))
    return lhs, sign * rhs


@builder("lemma.l1l2", general=True)
def b_lemma_l1l2(model, factor=2, **_):
    """(Σ|y_k|)² − Σy_k² = 2Σ_{k<l}|y_k||y_l| ≥ 0, so ‖y‖₁ ≥ ‖y‖₂.  General (any length n),
    by pairing: (Σ_k|y_k|)² = Σ_k |y_k|² + Σ_{k≠l}|y_k||y_l|, so the relation is a sum of
    one-index identities |y_k|² − y_k² = 0 and of pair-local ones (|y_k||y_l| + |y_l||y_k|
    = 2|y_k||y_l|), each the same up to renaming; the check at length 2 covers both kinds,
    so it holds for every length."""
    y = [e for row in model.v for e in row]
    lhs = norm1(y) ** 2 - norm2sq(y)
    rhs = factor * sum(sp.Abs(y[k]) * sp.Abs(y[l]) for k in range(len(y)) for l in range(k + 1, len(y)))
    return lhs, rhs


@builder("lemma.laplacian", general=True)
def b_lemma_laplacian(model, rhs_sign=-1, **_):
    """Lemma eigvalue, part 1: xᵀLx = Σ_{(a,b) ∈ E}(x_a − x_b)², L1 = 0, L = Lᵀ, for the
    Laplacian L of any undirected graph.  General (every graph, every N), edge by edge:
    L = Σ_{e ∈ E} L_e with L_e = (e_a − e_b)(e_a − e_b)ᵀ (:attr:`graphs.Graph.L` adds
    exactly these), and each identity is linear in L, so it is the sum over the edges of
    the same edge-local identity on the two nodes of the edge (xᵀL_ex = (x_a − x_b)²,
    L_e1 = 0, L_e = L_eᵀ), the same for every edge up to relabelling; the check on K_N
    (N = 2: one edge) is that identity, so it holds for every graph.  Hence L ⪰ 0 and
    1 is an eigenvector for the eigenvalue 0."""
    G = complete_graph(model.N)
    x = sp.Matrix([model.x[i][0] for i in range(model.N)])
    L = sp.Matrix(G.L)
    lhs = [(x.T * L * x)[0, 0]] + list(L * sp.ones(model.N, 1)) + list(L - L.T)
    rhs = [sum((x[a] + rhs_sign * x[b]) ** 2 for a, b in G.edges)] + [0] * (model.N + model.N ** 2)
    return sp.ImmutableMatrix(lhs), sp.ImmutableMatrix(rhs)


@builder("lemma.eigvalue", general=True)
def b_lemma_eigvalue(model, lam="lambda2", **_):
    """Lemma eigvalue, part 2 (Courant–Fischer for λ₂): for x ⟂ 1, xᵀLx ≥ λ₂xᵀx, with
    equality at the Fiedler vector.  L is real symmetric (part 1), so by the spectral
    theorem (cited) L = Σ_k λ_k u_ku_kᵀ with an orthonormal basis u_k and λ_1 ≤ … ≤ λ_N;
    L ⪰ 0 and L1 = 0 (part 1) give λ_1 = 0 with u_1 = 1/√N, so x ⟂ 1 has coordinates
    c_1 = 0, c_k = u_kᵀx, and xᵀLx − λ₂xᵀx = Σ_{k≥2}(λ_k − λ₂)c_k²: one-index terms, each
    ≥ 0 by the ordering, so the check at one length holds for every length N.  Encoded
    with c_k = v_k, λ₂ = x_1² ≥ 0 and λ_k = λ₂ + x_k² (k ≥ 3); ``lam="lambdaN"`` (the
    failing variant) claims λ_N in place of λ₂."""
    c = [model.v[k][0] for k in range(1, model.N)]          # c_2 .. c_N
    l2 = model.x[0][0] ** 2
    lams = [l2] + [l2 + model.x[k][0] ** 2 for k in range(2, model.N)]
    bound = l2 if lam == "lambda2" else lams[-1]
    lhs = bound * sum(ck ** 2 for ck in c)
    rhs = sum(lk * ck ** 2 for lk, ck in zip(lams, c))
    cert = tuple(((lk - l2) * ck ** 2, f"λ_{k + 2} ≥ λ₂ (ascending order)")
                 for k, (lk, ck) in enumerate(zip(lams, c)) if k > 0) if lam == "lambda2" else ()
    if not cert and lam == "lambda2":          # N = 2: the two sides are equal
        return Built(lhs, rhs, "==")
    return Built(lhs, rhs, "<=", certificate=cert)


@builder("lemma.holder", general=True)
def b_lemma_holder(model, q="inf", **_):
    """sᵀφ ≤ ‖s‖₁‖φ‖_∞ (Hölder).  General (any length): rhs − lhs is the sum over k of
    |s_k|(‖φ‖_∞ − |φ_k|) + (|s_kφ_k| − s_kφ_k), each term involving one index k only and
    ≥ 0, so the identity checked for one length holds for every length."""
    s = [e for row in model.x for e in row][:max(2, model.m)]
    p = [e for row in model.v for e in row][:len(s)]
    nrm = sp.Max(*[sp.Abs(e) for e in p]) if q == "inf" else sp.Min(*[sp.Abs(e) for e in p])
    cert = tuple((sp.Abs(s[k]) * (nrm - sp.Abs(p[k])), "‖φ‖_∞ ≥ |φ_k|") for k in range(len(s))) + \
        tuple((sp.Abs(s[k]) * sp.Abs(p[k]) - s[k] * p[k], "|s_kφ_k| ≥ s_kφ_k") for k in range(len(s))) \
        if q == "inf" else ()
    return Built(dot(s, p), norm1(s) * nrm, "<=", certificate=cert)


# ----------------------------------------------------------------------------
# Remark after Theorem theoremswarm
# ----------------------------------------------------------------------------

def _chain_proposal(model, spacing_num=49):
    """Agents on a line, consecutive distance (spacing_num/10)·R/5 < R (a path graph)."""
    def prop(rng):
        p = random_point(model, rng)
        step = sp.Rational(spacing_num, 50) * model.potential.R
        for i in range(model.N):
            for k in range(model.m):
                p.sym[model.x[i][k]] = i * step if k == 0 else sp.Integer(0)
        return p
    return prop


@builder("remark.centre")
def b_centre(model, bound="(N-1)R", **_):
    """Connected G ⇒ ‖x_1 − (1/N)Σx_j‖ < (N−1)R; and with x* = centre (Eq. xvbound),
    ‖x* − x_1‖ < NR.  Every sample (all pairs within R, or a chain of spacing < R) is
    connected."""
    N, R = model.N, model.potential.R
    xbar = sum((model.xvec(j) for j in range(N)), sp.zeros(model.m, 1)) / N
    dist = norm2(model.xvec(0) - xbar)
    rhs = {"(N-1)R": (N - 1) * R, "NR": N * R, "(N-1)R/N": sp.Rational(N - 1, N) * R,
           "R/2": R / 2}[bound]
    cert = ()
    if bound in ("(N-1)R", "NR"):
        d = [norm2(model.xvec(0) - model.xvec(j)) for j in range(1, N)]
        cert = tuple((((N - 1) * R - dj) / N, "a path of ≤ N−1 edges, each < R") for dj in d) + \
            ((sp.Rational(N - 1, N) * R, "> 0"),
             (sum(d) / N - dist, "triangle inequality ‖Σⱼ(x_1 − x_j)‖ ≤ Σⱼ‖x_1 − x_j‖")) + \
            (((R, "R > 0"),) if bound == "NR" else ())
    return Built(dist, rhs, "<", certificate=cert, proposals=(_chain_proposal(model),))


# ----------------------------------------------------------------------------
# Remark Remarkboundsingle
# ----------------------------------------------------------------------------

def _m1_terms(f, model):
    x = (model.x[0][0],)
    return agent_terms(f, Symbols(x, (model.v[0][0],), T), 1, TAU)


@builder("remark.phi_bounded")
def b_phi_bounded(model, convexity="none", **_):
    """Bounded ‖∇f_i‖, ‖∂∇f_i/∂t‖ ⇒ bounded ‖φ_i‖₁.

    ``none`` (as printed): f = sqrt(1 + x²) has |∇f| < 1, ∂∇f/∂t = 0, yet
    φ = −τx(1 + x²) → ∞.  ``as1`` (the fix): under H = σI (as1 with μ = σ and the
    premise) ‖φ_i‖₁ ≤ (τ‖∇f_i‖₁ + ‖∂∇f_i/∂t‖₁)/σ, termwise triangle inequality
    (in general ‖φ‖₁ ≤ √m(τ‖∇f‖₂ + ‖∂∇f/∂t‖₂)/μ for H ≥ μI)."""
    if convexity == "none":
        x = model.x[0][0]
        f = sp.sqrt(1 + x ** 2)
        at = _m1_terms(f, model)
        phi = _explicit(at.phi_single)[0]
        phi = guard.simplify(phi, fallback=keep(phi))
        sup_grad = sp.limit(at.grad[0], x, sp.oo)
        lim = sp.limit(sp.Abs(phi).xreplace({x: U}), U, sp.oo)
        return Built(lim, None, "finite",
                     note=f"f = sqrt(1 + x²): ∇f = {sp.sstr(at.grad[0])} (|∇f| < {sup_grad}), "
                          f"∂∇f/∂t = {at.grad_t[0]}, φ = {sp.sstr(phi)}; "
                          f"at x = 10, τ = 1: ∇f = {sp.sstr(at.grad[0].subs(x, 10))}, "
                          f"φ = {phi.subs({x: 10, TAU: 1})}")
    if model.source != "generic" and not model.premise:
        raise NotApplicable(f"needs H_i = σI: {model.premise_reason}")
    if model.tau is None:
        raise NotApplicable("needs τ (single-integrator spec)")
    lhs = sum(norm1(model.phi_single[i]) for i in range(model.N))
    rhs = sum((model.tau * norm1(model.grad[i]) + norm1(model.grad_t[i])) / model.sigma
              for i in range(model.N))
    cert = tuple(((model.tau * sp.Abs(model.grad[i][k]) + sp.Abs(model.grad_t[i][k])
                   - sp.Abs(model.tau * model.grad[i][k] + model.grad_t[i][k])) / model.sigma,
                  "triangle inequality") for i in range(model.N) for k in range(model.m))
    return Built(lhs, rhs, "<=", certificate=cert)


# ----------------------------------------------------------------------------
# Remark Remarksingle2
# ----------------------------------------------------------------------------

def power_cost(model, n, agent=0):
    x, g = model.x[agent], model.g_funcs[agent]
    return sum((A_COEF * x[k] + g[k]) ** (2 * n) for k in range(model.m))


def _root_proposal(model):
    def prop(rng):
        p = random_point(model, rng)
        a = sp.Rational(rng.choice([1, 2, 3, -1]), rng.choice([1, 2]))
        p.sym[A_COEF] = a
        for k in range(model.m):
            p.sym[model.x[0][k]] = -p.gvals[(0, k, 0)] / a
        return p
    return prop


def _a_proposal(model):
    def prop(rng):
        p = random_point(model, rng)
        p.sym[A_COEF] = sp.Rational(rng.choice([1, 2, 3, -1]), rng.choice([1, 2]))
        return p
    return prop


@builder("remark.power_affine")
def b_power_affine(model, n=1, **_):
    """f = Σ_k(a x_k + g_k(t))^(2n) has ∇f = σx + g̃(t) (∇f affine in x with constant H):
    ∂H/∂x_k = 0 and ∂H/∂t = 0."""
    if not model.g_funcs:
        raise NotApplicable("needs the generic model")
    f = power_cost(model, n)
    at = agent_terms(f, Symbols(model.x[0], model.v[0], T), 1, TAU)
    out = []
    for xk in model.x[0]:
        out += list(sp.diff(at.hessian, xk))
    out += list(sp.diff(at.hessian, T))
    lhs = sp.ImmutableMatrix(out)
    return Built(lhs, sp.zeros(len(out), 1), proposals=(_a_proposal(model),),
                 note=f"∇f = {sp.sstr(at.grad.T)}")


@builder("remark.power_as1")
def b_power_as1(model, n=1, **_):
    """Assumption as1 for f = Σ_k(a x_k + g_k(t))^(2n): the diagonal Hessian entries are
    > 0 for all x, t (a ≠ 0)."""
    if not model.g_funcs:
        raise NotApplicable("needs the generic model")
    f = power_cost(model, n)
    at = agent_terms(f, Symbols(model.x[0], model.v[0], T), 1, TAU)
    diag = sp.ImmutableMatrix([at.hessian[k, k] for k in range(model.m)])
    return Built(sp.S.Zero, diag, "<", symbolic=False, proposals=(_root_proposal(model),),
                 note=f"H = {sp.sstr(at.hessian)}")


@builder("remark.power_gbound")
def b_power_gbound(model, bound_x=False, **_):
    """n = 1: bounded g_i, ġ_i ⇒ bounded ‖φ_i‖₁ (as printed).  φ_i = −τx_i − (τg_i + ġ_i)/a
    depends on x_i: with g ≡ ġ ≡ 0, lim_(x→∞)‖φ‖₁ = ∞.  With ``bound_x`` (the fix):
    ‖φ_i‖₁ ≤ τ‖x_i‖₁ + (τ‖g_i‖₁ + ‖ġ_i‖₁)/|a| (triangle inequality)."""
    if not model.g_funcs:
        raise NotApplicable("needs the generic model")
    f = power_cost(model, 1)
    at = agent_terms(f, Symbols(model.x[0], model.v[0], T), 1, TAU)
    phi = _explicit(at.phi_single)
    if not bound_x:
        zero = {}
        for gk in model.g_funcs[0]:
            zero[sp.Derivative(gk, T)] = 0
            zero[gk] = 0
        ph = phi.xreplace(zero)
        lim = sp.limit(norm1(ph).xreplace({model.x[0][0]: U}).xreplace(
            {xk: 0 for xk in model.x[0][1:]}).subs(A_COEF, 1), U, sp.oo)
        return Built(lim, None, "finite",
                     note=f"φ_1 = {sp.sstr(guard.simplify(phi.T, fallback=keep(phi.T)))}; "
                          f"with g ≡ ġ ≡ 0, a = 1: "
                          f"φ_1 = {sp.sstr(ph.subs(A_COEF, 1).T)}")
    g = model.g_funcs[0]
    gd = [sp.diff(e, T) for e in g]
    x = model.x[0]
    lhs = norm1(phi)
    rhs = sum(TAU * sp.Abs(x[k]) + (TAU * sp.Abs(g[k]) + sp.Abs(gd[k])) / sp.Abs(A_COEF)
              for k in range(model.m))
    cert = tuple((TAU * sp.Abs(x[k]) + (TAU * sp.Abs(g[k]) + sp.Abs(gd[k])) / sp.Abs(A_COEF)
                  - sp.Abs(phi[k]), "triangle inequality") for k in range(model.m))
    return Built(lhs, rhs, "<=", certificate=cert, proposals=(_a_proposal(model),))


# ----------------------------------------------------------------------------
# Remark after Theorem theoremswarmdouble
# ----------------------------------------------------------------------------

@builder("remark.projection")
def b_projection(model, proj="Pi", **_):
    """‖(Π⊗I_m)Φ‖₂ ≤ ‖Φ‖₂: Π is symmetric and idempotent, ‖Φ‖² − ‖ΠΦ‖² = ‖(I − Π)Φ‖²."""
    N, m = model.N, model.m
    P = Pi(N) if proj == "Pi" else sp.ImmutableMatrix(sp.eye(N) + sp.ones(N, N) / N)
    Pk = kron(P, sp.eye(m))
    Phi = stack(model.phi_double)
    lhs = norm2sq(Pk * Phi)
    rhs = norm2sq(Phi)
    rest = kron(sp.eye(N) - Pi(N), sp.eye(m)) * Phi
    cert = tuple((e ** 2, "square") for e in rest)
    # the certificate as an identity in a free vector z (for every Φ): cheap for any cost
    z = sp.ImmutableMatrix([sp.Symbol(f"z{k + 1}", real=True) for k in range(N * m)])
    zrest = kron(sp.eye(N) - Pi(N), sp.eye(m)) * z
    free = (norm2sq(Pk * z), norm2sq(z) - sum((e ** 2 for e in zrest), sp.S.Zero))
    return Built(lhs, rhs, "<=", certificate=cert, free=free)


@builder("remark.phidiff")
def b_phidiff(model, coef=1, **_):
    """Premise: φ_i − φ_j = −(Δ∂²∇f/∂t² + Δd∇f/dt)/σ − σΔ∇f, so bounded differences of
    ∇f, d∇f/dt, ∂²∇f/∂t² bound ‖(Π⊗I)Φ‖ ((Π⊗I)Φ)_i = (1/N)Σⱼ(φ_i − φ_j))."""
    if model.source != "generic" and not model.premise:
        raise NotApplicable(f"needs ∇f_i = σ x_i + g_i(t): {model.premise_reason}")
    if model.sigma is None:
        raise NotApplicable("needs a common σ")
    lhs, rhs = [], []
    for i in range(model.N):
        for j in range(i + 1, model.N):
            lhs.append(model.phi_double[i] - model.phi_double[j])
            tt = model.grad_t[i].diff(T) - model.grad_t[j].diff(T)
            dd = model.dgrad_dt[i] - model.dgrad_dt[j]
            rhs.append(-(tt + dd) / model.sigma - coef * model.sigma * (model.grad[i] - model.grad[j]))
    return stack(lhs), stack(rhs)


@builder("remark.double_example")
def b_double_example(model, bounded_states=False, **_):
    """f_i = Σ_k(a x_k + g_i,k(t))² with bounded g-differences (here g ≡ 0): as printed the
    g-bounds alone should bound ‖(Π⊗I)Φ‖; but φ_i depends on v_i, so v_1 → ∞ at fixed
    positions makes it unbounded.  With ``bounded_states`` (the fix): φ_1 − φ_2 is the
    linear combination −(Δg̈ + aΔv + Δġ)/a·(1) − 2a²(2a²Δx + 2aΔg)... (checked), bounded
    when Δx, Δv and the g-differences are."""
    if not model.g_funcs:
        raise NotApplicable("needs the generic model")
    terms = []
    for i in range(2):
        f = power_cost(model, 1, agent=i)
        at = agent_terms(f, Symbols(model.x[i], model.v[i], T), i + 1, TAU)
        terms.append(at)
    phi = [_explicit(at.phi_double) for at in terms]
    if not bounded_states:
        zero = {}
        for i in range(2):
            for gk in model.g_funcs[i]:
                for o in (2, 1):
                    zero[sp.Derivative(gk, (T, o))] = 0
                zero[gk] = 0
        sub = {A_COEF: 1}
        for i in range(2):
            for k in range(model.m):
                sub[model.x[i][k]] = 0
                sub[model.v[i][k]] = U if (i, k) == (0, 0) else 0
        d = (phi[0] - phi[1]).xreplace(zero).xreplace(sub)
        lim = sp.limit(norm2sq(d) / 2, U, sp.oo)   # ‖ΠΦ‖² = ½‖φ_1 − φ_2‖² for N = 2
        return Built(lim, None, "finite",
                     note=f"g ≡ 0 (all g-differences bounded), x = 0, v_1 = (u, 0…), v_2 = 0: "
                          f"φ_1 − φ_2 = {sp.sstr(d.T)}, ‖(Π⊗I)Φ‖² = ½‖φ_1 − φ_2‖² → ∞ as u → ∞")
    a = A_COEF
    sig = 2 * a ** 2
    g = [sp.ImmutableMatrix([2 * a * e for e in model.g_funcs[i]]) for i in range(2)]
    dx = model.xvec(0) - model.xvec(1)
    dv = model.vvec(0) - model.vvec(1)
    dg = g[0] - g[1]
    dgd = dg.diff(T)
    dgdd = dgd.diff(T)
    rhs = -(dgdd + sig * dv + dgd) / sig - sig * (sig * dx + dg)
    return Built(phi[0] - phi[1], rhs, proposals=(_a_proposal(model),))


# ----------------------------------------------------------------------------
# claims
# ----------------------------------------------------------------------------

def claims(ctx, which=("single", "double")):
    out = []
    add = out.append
    if "single" in which:
        add(claim(ctx, "L.holder", "theoremswarm", "Wdot bound (Hölder)",
                  "sᵀφ ≤ ‖s‖₁‖φ‖_∞ ≤ ‖s‖₁‖φ‖₁ (Hölder), used for the bound of Ẇ", (),
                  "lemma.holder", {}, downstream=("T1.Wdot.bound",), fail={"q": "min"},
                  generic_only=True, fail_cases=((2, 2),)))
        R1 = "remark-after-theoremswarm"
        add(claim(ctx, "R1.centre", R1, "centre bound",
                  "Connectivity ⇒ ‖x_i − (1/N)Σⱼx_j‖ < (N−1)R (path of ≤ N−1 edges < R, triangle "
                  "inequality; in fact < (N−1)²R/N)", ("connectivity",), "remark.centre", {},
                  downstream=("R1.xstar",), fail={"bound": "(N-1)R/N"}, fail_cases=((3, 1),)))
        add(claim(ctx, "R1.xstar", R1, "x* bound",
                  "With x* = (1/N)Σx_j (Eq. xvbound): ‖x*(t) − x_i(t)‖ < NR (holds as a bound "
                  "on the centre; it inherits the status of Eq. xvbound)",
                  ("xvbound", "connectivity"), "remark.centre", {"bound": "NR"}, downstream=(),
                  fail={"bound": "R/2"}, fail_cases=((3, 1),)))
        R2 = "Remarkboundsingle"
        add(claim(ctx, "R2.bound", R2, "Remarkboundsingle",
                  "Bounded ‖∇f_i‖ and ‖∂∇f_i/∂t‖ ⇒ bounded ‖φ_i‖₁ (as a statement on cost "
                  "functions)", (), "remark.phi_bounded", {}, downstream=("T1.H.gain",),
                  pass_={"convexity": "as1"}, generic_only=True, standing=False,
                  reading=("as printed, for any cost; the counterexample f = sqrt(1 + x²) "
                           "violates the paper's standing Assumption as1 (f'' → 0, no uniform "
                           "modulus) — under as1 the remark holds (correction)"),
                  corrections=[Candidate("add Assumption as1 with a uniform μ (H_i ≥ μI for all "
                                         "x, t): ‖φ_i‖₁ ≤ √m(τ‖∇f_i‖₂ + ‖∂∇f_i/∂t‖₂)/μ; checked "
                                         "for H_i = σI: ‖φ_i‖₁ ≤ (τ‖∇f_i‖₁ + ‖∂∇f_i/∂t‖₁)/σ",
                                         {"convexity": "as1"}, ())]))
        R3 = "Remarksingle2"
        for n in (1, 2, 3):
            add(claim(ctx, f"R3.affine.n{n}", R3, f"Remarksingle2 (n={n}) gradient form",
                      f"f_i = (a x_i + g_i(t))^{2 * n} has ∇f_i = σx_i + g̃_i(t)", (),
                      "remark.power_affine", {"n": n}, downstream=(),
                      fail={"n": 2} if n == 1 else None, pass_={"n": 1} if n > 1 else None,
                      generic_only=True, fail_cases=((2, 1),),
                      corrections=[Candidate("restrict the example to n = 1 (quadratic costs)",
                                             {"n": 1}, ())] if n > 1 else None))
            add(claim(ctx, f"R3.as1.n{n}", R3, f"Remarksingle2 (n={n}) Assumption as1",
                      f"f_i = (a x_i + g_i(t))^{2 * n} satisfies Assumption as1 (H ≥ μI > 0, a ≠ 0)",
                      (), "remark.power_as1", {"n": n}, downstream=(),
                      fail={"n": 2} if n == 1 else None, pass_={"n": 1} if n > 1 else None,
                      generic_only=True, fail_cases=((2, 1),),
                      corrections=[Candidate("restrict the example to n = 1",
                                             {"n": 1}, ())] if n > 1 else None))
        add(claim(ctx, "R3.gbound", R3, "Remarksingle2 (bounded g)",
                  "For f_i = (a x_i + g_i(t))² a bound on ‖g_i‖ and ‖ġ_i‖ suffices for "
                  "β > ‖φ_i‖₁", (), "remark.power_gbound", {}, downstream=("T1.H.gain",),
                  pass_={"bound_x": True}, generic_only=True, standing=True,
                  reading=("as printed (a bound on g alone); it fails only through unbounded "
                           "x_i (φ_i = −τx_i − (τg_i + ġ_i)/a): on any bounded set of x_i it "
                           "holds (correction)"),
                  corrections=[Candidate("also bound ‖x_i‖ (equivalently ‖∇f_i‖, as in Remark "
                                         "Remarkboundsingle): ‖φ_i‖₁ ≤ τ‖x_i‖₁ + (τ‖g_i‖₁ + "
                                         "‖ġ_i‖₁)/|a|", {"bound_x": True}, ())]))
    if "double" in which:
        for cid, bname, text, fail in (
                ("L.sgn", "lemma.sgn", "yᵀsgn(y) = ‖y‖₁ (termwise y·sgn(y) = |y|, sgn(0) = 0)",
                 {"rhs": "y"}),
                ("L.cs", "lemma.cs", "Cauchy–Schwarz via the Lagrange identity "
                 "‖a‖²‖b‖² − (aᵀb)² = Σ_{k<l}(a_kb_l − a_lb_k)²", {"sign": -1}),
                ("L.l1l2", "lemma.l1l2", "‖y‖₁ ≥ ‖y‖₂: (Σ|y_k|)² − Σy_k² = 2Σ_{k<l}|y_k||y_l|",
                 {"factor": 1})):
            add(claim(ctx, cid, "theoremswarmdouble", "sgnnorm", text, (), bname, {},
                      downstream=("T2.sgn1", "T2.sgn2"), fail=fail, generic_only=True))
        R4 = "remark-after-theoremswarmdouble"
        add(claim(ctx, "R4.weaker", R4, "remark: weaker condition",
                  "‖(Π⊗I_m)Φ‖₂ ≤ ‖Φ‖₂ (Π symmetric idempotent), so the gain condition is weaker "
                  "than a bound on the φ_i (strictly: Φ = 1⊗c gives (Π⊗I)Φ = 0)", (),
                  "remark.projection", {}, downstream=(), fail={"proj": "I+11/N"}))
        add(claim(ctx, "R4.diff", R4, "remark: bounded differences",
                  "Bounded ‖∇f_j − ∇f_i‖, ‖d∇f_j/dt − d∇f_i/dt‖, ‖∂²∇f_j/∂t² − ∂²∇f_i/∂t²‖ ⇒ "
                  "bounded ‖(Π⊗I)Φ‖₂: under ∇f = σx + g, φ_i − φ_j = −(Δ∂²∇f/∂t² + Δd∇f/dt)/σ − "
                  "σΔ∇f", ("premise",), "remark.phidiff", {}, downstream=(), fail={"coef": -1}))
        add(claim(ctx, "R4.example", R4, "remark: example (ax+g)^2n",
                  "f_i = (a x_i + g_i(t))^{2n} meets these conditions if ‖g_i − g_j‖, "
                  "‖ġ_i − ġ_j‖, ‖g̈_i − g̈_j‖ are bounded", (), "remark.double_example", {},
                  downstream=("T2.H.gain",), pass_={"bounded_states": True}, generic_only=True,
                  standing=True,
                  reading=("as printed (bounds on g-differences alone); it fails only through "
                           "unbounded relative velocities v_i − v_j (φ_i depends on v_i)"),
                  corrections=[Candidate("n = 1 only, and also bound the relative positions "
                                         "x_i − x_j and velocities v_i − v_j (d∇f_i/dt − d∇f_j/dt "
                                         "contains 2a²(v_i − v_j))", {"bounded_states": True},
                                         ())]))
    return out
