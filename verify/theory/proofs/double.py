"""Theorem ``theoremswarmdouble`` (double integrator, Eq. double + Eq. uswarm).

Reading of the printed formulas:

* u_i = −Σⱼ∂V_ij/∂x_i − αΣ_{j∈N_i}(v_i − v_j) − βΣ_{j∈N_i} sgn(v_i − v_j) + φ_i
  (Eq. uswarm; φ_i, S_i from :func:`symbolic.derive.agent_terms`); the potential sum
  runs over all j (Definition defswarm item 4), the α, β sums over the graph's edges.
* D is the oriented N × |E| incidence matrix, L = DDᵀ, Π = I_N − (1/N)11ᵀ.
* In Eq. (closeloopswarm) and Eq. (errorsysswarm) no operator joins
  "−βD sgn(DᵀV)" and the column of Σⱼ∂V_ij/∂x_i; the check reads it literally
  (juxtaposed: undefined) and tries '+' and '−'.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from . import model as M
from .checks import Built, Candidate, IllTyped, NotApplicable, builder
from .model import BETA, CONST, SIGMA, T, Pi, dot, kron, norm1, norm2, norm2sq, sgn_vec, stack

ALPHA_POS = sp.Symbol("alpha", positive=True)
GRAPH_NOTE = "graph: complete graph K_N (every pair within R is a neighbour)"


def _need_premise(model):
    if model.source != "generic" and not model.premise:
        raise NotApplicable(f"needs ∇f_i = σ x_i + g_i(t): {model.premise_reason}")


def graph_of(model, graph="complete"):
    if graph == "complete":
        return M.complete_graph(model.N)
    if graph == "path":
        return M.path_graph(model.N)
    raise ValueError(graph)


def graphs_of(model, graph):
    return M.test_graphs(model.N) if graph == "all" else (graph_of(model, graph),)


def u_double(model, i, G, beta_form="sum_of_sgn"):
    """Eq. (uswarm) for agent i (0-based) on graph G."""
    return M._cached(model, ("u_double", i, G, beta_form), lambda: _u_double(model, i, G, beta_form))


def _u_double(model, i, G, beta_form):
    vi = model.vvec(i)
    nb = G.neighbours(i)
    a = sum((vi - model.vvec(j) for j in nb), sp.zeros(model.m, 1))
    if beta_form == "sum_of_sgn":
        b = sum((sgn_vec(vi - model.vvec(j)) for j in nb), sp.zeros(model.m, 1))
    elif beta_form == "sgn_of_sum":
        b = sgn_vec(a)
    else:
        raise ValueError(beta_form)
    return sp.ImmutableMatrix(-model.s(i) - model.alpha * a - model.beta * b + model.phi_double[i])


def vdot_loop(model, G, **kw):
    return tuple(tuple(u_double(model, i, G, **kw)) for i in range(model.N))


def Phi(model):
    return stack(model.phi_double)


def S_stack(model):
    return stack(model.s(i) for i in range(model.N))


def eV(model):
    return M._cached(model, "eV", lambda: sp.ImmutableMatrix(kron(Pi(model.N), sp.eye(model.m))
                                                             * model.Vel()))


def Wdot_free(model, W_factor=None):
    """d/dt W (ẋ = v, v̇ free symbols), cached."""
    return M._cached(model, ("Wdot", W_factor), lambda: model.ddt(
        W_double(model, W_factor), xdot=tuple(tuple(r) for r in model.v)))


def Wdot_loop(model, G, W_factor=None):
    """d/dt W along the closed loop on graph G: v̇ = u substituted into Wdot_free."""
    def make():
        sub = {model.vd[i][k]: u for i, row in enumerate(vdot_loop(model, G))
               for k, u in enumerate(row)}
        return M.tidy(Wdot_free(model, W_factor).xreplace(sub))
    return M._cached(model, ("Wdot_loop", G, W_factor), make)


def Dk(G, m, kron_=True):
    return kron(G.D, sp.eye(m)) if kron_ else G.D


def _beta_term(model, G, vec, kron_=True):
    D = G.D
    if not kron_:
        if model.m != 1:
            raise IllTyped(f"D is {D.shape[0]}×{D.shape[1]} and the stacked vector is "
                           f"{model.N * model.m}×1, so Dᵀ·V is undefined for m = {model.m} "
                           "(⊗I_m missing)")
        return D * sgn_vec(D.T * vec)
    Dm = kron(D, sp.eye(model.m))
    return Dm * sgn_vec(Dm.T * vec)


def _pot_term(column, pot_sign):
    if pot_sign == "juxtaposed":
        raise IllTyped("no operator joins −βD sgn(DᵀV) and the column (Σⱼ∂V_1j/∂x_1, …): "
                       "as a product of two Nm×1 vectors it is undefined")
    return (1 if pot_sign == "+" else -1) * column


def compact_vdot(model, G, kron_=False, pot_sign="juxtaposed", phi_proj=True, vec=None,
                 column=None):
    """The right side of Eq. (closeloopswarm) (or errorsysswarm with ``vec`` = e_V)."""
    m, N = model.m, model.N
    vec = model.Vel() if vec is None else vec
    column = S_stack(model) if column is None else column
    P = kron(Pi(N), sp.eye(m)) if phi_proj else sp.eye(N * m)
    return sp.ImmutableMatrix(-model.alpha * kron(G.L, sp.eye(m)) * vec
                              - model.beta * _beta_term(model, G, vec, kron_)
                              + _pot_term(column, pot_sign) + P * Phi(model))


# ----------------------------------------------------------------------------
# closeloopswarm
# ----------------------------------------------------------------------------

@builder("double.closeloop")
def b_closeloop(model, term="all", kron=False, pot_sign="juxtaposed", phi_proj=True,
                graph="all", scale=1, **_):
    """Eq. (closeloopswarm) against the stacked per-agent closed loop, term by term."""
    lhs, rhs = [], []
    m = model.m
    for G in graphs_of(model, graph):
        if term == "xdot":
            lhs.append(model.Vel())   # Ẋ = V is Eq. (double) stacked
            rhs.append(model.Vel())
        elif term == "alpha":
            lhs.append(stack(-model.alpha * sum((model.vvec(i) - model.vvec(j) for j in G.neighbours(i)),
                                                sp.zeros(m, 1)) for i in range(model.N)))
            rhs.append(-model.alpha * M.kron(G.L, sp.eye(m)) * model.Vel())
        elif term == "beta":
            lhs.append(stack(-model.beta * sum((sgn_vec(model.vvec(i) - model.vvec(j))
                                                for j in G.neighbours(i)), sp.zeros(m, 1))
                             for i in range(model.N)))
            rhs.append(-model.beta * _beta_term(model, G, model.Vel(), kron))
        elif term == "pot":
            lhs.append(stack(-model.s(i) for i in range(model.N)))
            rhs.append(_pot_term(S_stack(model), pot_sign))
        elif term == "phi":
            lhs.append(Phi(model))
            P = M.kron(Pi(model.N), sp.eye(m)) if phi_proj else sp.eye(model.N * m)
            rhs.append(P * Phi(model))
        elif term == "all":
            lhs.append(stack(u_double(model, i, G) for i in range(model.N)))
            rhs.append(compact_vdot(model, G, kron, pot_sign, phi_proj))
        else:
            raise ValueError(term)
    return stack(lhs), scale * stack(rhs)


@builder("double.compact_sum")
def b_compact_sum(model, phi_proj=True, kron=True, pot_sign="-", **_):
    """Summing the rows of Eq. (closeloopswarm) over agents gives Σⱼv̇_j = Σⱼφ_j
    (what the proof later uses)."""
    G = graph_of(model)
    vd = compact_vdot(model, G, kron, pot_sign, phi_proj)
    tot = sum((sp.ImmutableMatrix(vd[i * model.m:(i + 1) * model.m]) for i in range(model.N)),
              sp.zeros(model.m, 1))
    return tot, sum(model.phi_double, sp.zeros(model.m, 1))


# ----------------------------------------------------------------------------
# errorsysswarm
# ----------------------------------------------------------------------------

def gradV_e(model, i, j, wrt):
    """∂V_ij/∂e_X,wrt, differentiated in e-coordinates, then e_X = (Π⊗I_m)X."""
    return M._cached(model, ("gradV_e", i, j, wrt), lambda: _gradV_e(model, i, j, wrt))


def _gradV_e(model, i, j, wrt):
    N, m = model.N, model.m
    E = tuple(tuple(sp.Symbol(f"e{a + 1}_{k + 1}", real=True) for k in range(m)) for a in range(N))
    gvec = model.gradV(i, j, wrt, E)
    mean = [sum(model.x[a][k] for a in range(N)) / N for k in range(m)]
    sub = {E[a][k]: model.x[a][k] - mean[k] for a in range(N) for k in range(m)}
    return M.tidy(gvec.xreplace(sub))


def S_e(model):
    return M._cached(model, "S_e", lambda: _S_e(model))


def _S_e(model):
    return stack(sum((gradV_e(model, i, j, i) for j in range(model.N) if j != i),
                     sp.zeros(model.m, 1)) for i in range(model.N))


@builder("double.errorsys")
def b_errorsys(model, part="v", kron=False, pot_sign="juxtaposed", phi_proj_es=True,
               graph="all", scale=1, **_):
    """Eq. (errorsysswarm) as the projection (Π⊗I_m) of the per-agent closed loop."""
    N, m = model.N, model.m
    P = kron_P = M.kron(Pi(N), sp.eye(m))
    e = eV(model)
    lhs, rhs = [], []
    for G in graphs_of(model, graph):
        if part == "x":
            eX = kron_P * model.X()
            xdot = tuple(tuple(model.v[i]) for i in range(N))
            lhs.append(model.ddt(eX, xdot=xdot))
            rhs.append(e)
        elif part == "v":
            vd = M._cached(model, ("ueV", G), lambda G=G: M.tidy(kron_P * stack(
                u_double(model, i, G) for i in range(model.N))))
            lhs.append(vd)   # d/dt e_V = (Π⊗I_m) V̇, V̇ from Eq. (uswarm)
            Pphi = P * Phi(model) if phi_proj_es else Phi(model)
            rhs.append(sp.ImmutableMatrix(-model.alpha * M.kron(G.L, sp.eye(m)) * e
                                          - model.beta * _beta_term(model, G, e, kron)
                                          + _pot_term(S_e(model), pot_sign) + Pphi))
        elif part == "pot":
            # (Π⊗I)(−s) = −(Σⱼ∂V_ij/∂e_Xi)_i: Σᵢs_i = 0 and ∂/∂x_i = ∂/∂e_Xi
            lhs.append(P * (-S_stack(model)))
            rhs.append(_pot_term(S_e(model), pot_sign))
        elif part == "phi":
            lhs.append(P * Phi(model))
            rhs.append(P * Phi(model) if phi_proj_es else Phi(model))
        else:
            raise ValueError(part)
    return stack(lhs), scale * stack(rhs)


# ----------------------------------------------------------------------------
# W and dwswarmdbl
# ----------------------------------------------------------------------------

def W_double(model, W_factor=None):
    f = sp.Rational(1, model.N) if W_factor is None else W_factor
    N = model.N
    e = eV(model)
    return f * sum(model.V(i, j) for i in range(N) for j in range(N)) + dot(e, e) / 2


@builder("double.W_nonneg")
def b_W_nonneg(model, W_factor=None, **_):
    f = sp.Rational(1, model.N) if W_factor is None else W_factor
    W = W_double(model, f)
    e = eV(model)
    terms = ()
    if f > 0:
        terms = tuple((f * (model.V(i, j) + model.V(j, i)), "V ≥ 0") for i in range(model.N)
                      for j in range(i + 1, model.N)) + \
            ((f * model.N * CONST, "c ≥ 0"),) + tuple((ek ** 2 / 2, "square") for ek in e)
    return Built(sp.S.Zero, W, "<=", certificate=terms)


def _pair_sum(model, factor, both=True):
    N = model.N
    e = eV(model)
    m = model.m

    def ev(i):
        return e[i * m:(i + 1) * m]
    tot = sp.S.Zero
    for i in range(N):
        for j in range(N):
            if i == j:
                continue
            tot += dot(gradV_e(model, i, j, i), ev(i))
            if both:
                tot += dot(gradV_e(model, i, j, j), ev(j))
    return factor * tot


@builder("double.V_bounded")
def b_V_bounded(model, W_factor=None, bound_scale=1, **_):
    """V_12 ≤ W/(2f) − Nc/2 and ½‖e_V‖² ≤ W for W = fΣΣV_ij + ½‖e_V‖² (V ≥ 0)."""
    f = sp.Rational(1, model.N) if W_factor is None else W_factor
    W = W_double(model, f)
    e = eV(model)
    lhs = sp.ImmutableMatrix([model.V(0, 1), dot(e, e) / 2])
    rhs = bound_scale * sp.ImmutableMatrix([W / (2 * f) - model.N * CONST / 2, W])
    if not model.symmetric or bound_scale != 1:
        return Built(lhs[0] + lhs[1], rhs[0] + rhs[1], "<=")
    others = [model.V(i, j) for i in range(model.N) for j in range(i + 1, model.N) if (i, j) != (0, 1)]
    # one certificate for the sum of both inequalities' slacks, each slack a sum of terms ≥ 0
    terms = tuple((v, "V ≥ 0") for v in others) + tuple((ek ** 2 / (4 * f), "square") for ek in e) \
        + tuple((2 * f * model.V(i, j), "V ≥ 0") for i in range(model.N) for j in range(i + 1, model.N)) \
        + ((f * model.N * CONST, "c ≥ 0"),)
    return Built(lhs[0] + lhs[1], rhs[0] + rhs[1], "<=", certificate=terms,
                 note="sum of the two bounds; each slack is a sum of the listed terms")


@builder("double.dw_eq1")
def b_dw_eq1(model, W_factor=None, printed_factor=sp.Rational(1, 2), **_):
    """First line of Eq. (dwswarmdbl): Ẇ = ½ΣΣ(∂V_ij/∂e_Xiᵀe_Vi + ∂V_ij/∂e_Xjᵀe_Vj) + e_Vᵀė_V
    (chain rule on W as printed, ẋ = v, v̇ free)."""
    pf = sp.Rational(1, model.N) if printed_factor == "1/N" else printed_factor
    lhs = Wdot_free(model, W_factor)
    e = eV(model)
    edot = M.kron(Pi(model.N), sp.eye(model.m)) * stack(sp.ImmutableMatrix(r) for r in model.vd)
    return lhs, _pair_sum(model, pf) + dot(e, edot)


@builder("double.dw_eq2")
def b_dw_eq2(model, printed_factor=sp.Rational(1, 2), **_):
    """Second line: ½ΣΣ(A_ij + B_ij) = ΣΣ ∂V_ij/∂e_Xiᵀe_Vi (Lemma 3.1 of caoren12)."""
    pf = sp.Rational(1, model.N) if printed_factor == "1/N" else printed_factor
    return _pair_sum(model, pf), _pair_sum(model, 1, both=False)


def final_Wdot(model, G):
    e = eV(model)
    Dm = M.kron(G.D, sp.eye(model.m))
    return (-model.alpha * dot(e, M.kron(G.L, sp.eye(model.m)) * e)
            + dot(e, M.kron(Pi(model.N), sp.eye(model.m)) * Phi(model))
            - model.beta * dot(e, Dm * sgn_vec(Dm.T * e)))


@builder("double.dw_eq3")
def b_dw_eq3(model, pot_sign="-", printed_factor=sp.Rational(1, 2), **_):
    """Third line: ΣΣ∂V_ij/∂e_Xiᵀe_Vi + e_Vᵀė_V (ė_V from errorsysswarm, read with ⊗I_m and
    '−') = −αe_Vᵀ(L⊗I)e_V + e_Vᵀ(Π⊗I)Φ − βe_Vᵀ(D⊗I)sgn((Dᵀ⊗I)e_V)."""
    G = graph_of(model)
    e = eV(model)
    edot = sp.ImmutableMatrix(-model.alpha * M.kron(G.L, sp.eye(model.m)) * e
                              - model.beta * _beta_term(model, G, e, True)
                              + _pot_term(S_e(model), pot_sign)
                              + M.kron(Pi(model.N), sp.eye(model.m)) * Phi(model))
    pf = sp.Rational(1, model.N) if printed_factor == "1/N" else printed_factor
    lhs = 2 * pf * _pair_sum(model, 1, both=False) + dot(e, edot)
    return Built(lhs, final_Wdot(model, G), note=GRAPH_NOTE)


def _phi_zero_proposal(model, eps_choices=(sp.Rational(1, 10), sp.Rational(1, 100))):
    """Generic model: g chosen so every φ_i = 0 (then any β > 0 meets the gain condition)
    and v = −ε s (velocities against the potential gradient), agents 1, 2 close."""
    def prop(rng):
        if model.source != "generic":
            return None
        p = M.random_point(model, rng, close=True)
        sig = p.sym[SIGMA]
        eps = rng.choice(eps_choices)
        for i in range(model.N):
            s_val = M.evaluate(model.s(i), model, p)
            for k in range(model.m):
                p.sym[model.v[i][k]] = -eps * sp.Rational(round(float(sp.N(s_val[k])) * 100), 100)
        for i in range(model.N):
            for k in range(model.m):
                # φ_i = −(g̈ + σv + ġ)/σ − σ(σx + g) = 0
                p.gvals[(i, k, 0)] = -sig * p.sym[model.x[i][k]]
                p.gvals[(i, k, 1)] = -sig * p.sym[model.v[i][k]]
                p.gvals[(i, k, 2)] = sp.Integer(0)
        p.sym[BETA] = sp.Integer(1)
        p.sym[M.ALPHA] = sp.Integer(1)
        return p
    return prop


def _close_pair_proposal(model):
    """Any model: agents 1 and 2 at distance 1/400 (huge potential gradients), the rest
    spread within R, velocities v = −ε s, t random."""
    def prop(rng):
        p = M.random_point(model, rng)
        for k in range(model.m):
            p.sym[model.x[1][k]] = p.sym[model.x[0][k]] + (sp.Rational(1, 400) if k == 0 else 0)
        eps = rng.choice([sp.Rational(1, 100), sp.Rational(1, 1000)])
        for i in range(model.N):
            s_val = M.fast_values(model.s(i), model, p)
            for k in range(model.m):
                p.sym[model.v[i][k]] = -eps * sp.Rational(int(round(float(s_val[k]) * 100)), 100)
        return p
    return prop


@builder("double.dw_total")
def b_dw_total(model, W_factor=None, **_):
    """Ẇ along the closed loop (W as printed, with 1/N) equals the last line of
    Eq. (dwswarmdbl)."""
    G = graph_of(model)
    return Built(Wdot_loop(model, G, W_factor), final_Wdot(model, G), note=GRAPH_NOTE)


# ----------------------------------------------------------------------------
# sgnnorm
# ----------------------------------------------------------------------------

_EIGS: dict = {}


def lap_eigs(G) -> list:
    """Exact eigenvalues of L, ascending (cached per graph)."""
    if G not in _EIGS:
        ev = [sp.nsimplify(z) if z.is_number else z for z in G.L.eigenvals(multiple=True)]
        _EIGS[G] = sorted(ev, key=lambda z: float(sp.N(z)))
    return _EIGS[G]


def lambda2(G) -> sp.Expr:
    return lap_eigs(G)[1]


def lambdaN(G) -> sp.Expr:
    return lap_eigs(G)[-1]


def eigvalue_min(G, lam) -> sp.Expr:
    """Smallest eigenvalue of L − λΠ: L and Π commute (checked) and share the
    eigenvector 1 (eigenvalue 0 for both), so the spectrum is {0} ∪ {λ_k − λ, k ≥ 2}."""
    if not M.is_zero(G.L * Pi(G.N) - Pi(G.N) * G.L) or not M.is_zero(G.L * sp.ones(G.N, 1)):
        raise ValueError("L and Π do not commute")  # pragma: no cover
    return min([sp.S.Zero] + [sp.simplify(z - lam) for z in lap_eigs(G)[1:]],
               key=lambda z: float(sp.N(z)))


def eigvalue_psd(G, lam) -> bool:
    """L − λΠ ⪰ 0 (exact eigenvalues)."""
    return M.positive(eigvalue_min(G, lam) + sp.Rational(1, 10 ** 60)) and \
        sp.N(eigvalue_min(G, lam), 50) >= 0


def _sgnnorm_parts(model, G):
    return M._cached(model, ("sgnnorm_parts", G), lambda: _sgnnorm_parts_(model, G))


def _sgnnorm_parts_(model, G):
    e = eV(model)
    Dm = M.kron(G.D, sp.eye(model.m))
    y = sp.ImmutableMatrix(Dm.T * e)
    PPhi = M.kron(Pi(model.N), sp.eye(model.m)) * Phi(model)
    ne = norm2(e)
    nP = norm2(PPhi)
    return e, Dm, y, PPhi, ne, nP


@builder("double.sgnnorm1")
def b_sgnnorm1(model, cs_sign=1, graph="path", **_):
    """e_Vᵀ(Π⊗I)Φ − βe_Vᵀ(D⊗I)sgn(y) ≤ ‖e_V‖₂‖(Π⊗I)Φ‖₂ − β‖y‖₁, y = (Dᵀ⊗I)e_V."""
    G = graph_of(model, graph)
    e, Dm, y, PPhi, ne, nP = _sgnnorm_parts(model, G)
    lhs = dot(e, PPhi) - model.beta * dot(e, Dm * sgn_vec(y))
    rhs = cs_sign * ne * nP - model.beta * norm1(y)
    cert = ()
    if cs_sign == 1:
        cert = ((ne * nP - dot(e, PPhi), "Cauchy–Schwarz"),
                (model.beta * (dot(e, Dm * sgn_vec(y)) - norm1(y)),
                 "e_Vᵀ(D⊗I)sgn(y) = yᵀsgn(y) = ‖y‖₁ (termwise, = 0)"))
    return Built(lhs, rhs, "<=", certificate=cert)


@builder("double.sgnnorm2")
def b_sgnnorm2(model, sqrt_form=True, graph="path", **_):
    """−β‖y‖₁ ≤ −β sqrt(e_Vᵀ(DDᵀ⊗I)e_V)  (‖y‖₁ ≥ ‖y‖₂)."""
    G = graph_of(model, graph)
    e, Dm, y, PPhi, ne, nP = _sgnnorm_parts(model, G)
    q = sp.expand(dot(e, M.kron(G.D * G.D.T, sp.eye(model.m)) * e))
    lhs = ne * nP - model.beta * norm1(y)
    rhs = ne * nP - model.beta * (sp.sqrt(q) if sqrt_form else q)
    cert = ((model.beta * (norm1(y) - norm2(y)), "‖y‖₁ ≥ ‖y‖₂"),) if sqrt_form else ()
    return Built(lhs, rhs, "<=", certificate=cert)


@builder("double.sgnnorm3")
def b_sgnnorm3(model, lam="lambda2", graph="path", **_):
    """−β sqrt(e_Vᵀ(L⊗I)e_V) ≤ −β sqrt(λ₂(L)) ‖e_V‖₂ (Lemma eigvalue, e_V ⟂ 1 per coordinate)."""
    G = graph_of(model, graph)
    e, Dm, y, PPhi, ne, nP = _sgnnorm_parts(model, G)
    lv = lambda2(G) if lam == "lambda2" else lambdaN(G)
    q = sp.expand(dot(e, M.kron(G.L, sp.eye(model.m)) * e))
    lhs = ne * nP - model.beta * sp.sqrt(q)
    rhs = ne * nP - model.beta * sp.sqrt(lv) * ne
    cert = ()
    ortho = M.is_zero(M.kron(sp.ones(1, model.N), sp.eye(model.m)) * e)
    if ortho and eigvalue_psd(G, lv):
        cert = ((model.beta * (sp.sqrt(q) - sp.sqrt(lv) * ne),
                 f"(1ᵀ⊗I)e_V = 0 and L − λΠ ⪰ 0 for λ = {lv} (exact eigenvalues) ⇒ "
                 "e_Vᵀ(L⊗I)e_V ≥ λ‖e_V‖²"),)
    return Built(lhs, rhs, "<=", certificate=cert)


@builder("double.gain")
def b_gain(model, W_factor=None, **_):
    """β√λ₂ ≥ ‖(Π⊗I)Φ‖₂ (and α ≥ 0) ⇒ Ẇ ≤ 0 along the closed loop."""
    G = graph_of(model)
    lam = lambda2(G)
    e, Dm, y, PPhi, ne, nP = _sgnnorm_parts(model, G)
    lhs = Wdot_loop(model, G, W_factor)
    hyps = (model.beta * sp.sqrt(lam) - nP, model.alpha)
    f = sp.Rational(1, model.N) if W_factor is None else W_factor
    cert = ()
    if f == sp.Rational(1, 2):
        q = sp.expand(dot(e, M.kron(G.L, sp.eye(model.m)) * e))
        cert = ((model.alpha * q, "α ≥ 0, L ⪰ 0"),
                (ne * nP - dot(e, PPhi), "Cauchy–Schwarz"),
                (model.beta * (dot(e, Dm * sgn_vec(y)) - norm1(y)), "yᵀsgn(y) = ‖y‖₁"),
                (model.beta * (norm1(y) - norm2(y)), "‖y‖₁ ≥ ‖y‖₂"),
                (model.beta * (sp.sqrt(q) - sp.sqrt(lam) * ne), "Lemma eigvalue"),
                (ne * (model.beta * sp.sqrt(lam) - nP), "gain condition"))

    def fix(p):
        if model.source != "generic":
            return p
        val = M.evaluate(nP / sp.sqrt(lam), model, p)
        if p.sym.get(BETA) is None or M.positive(val - p.sym[BETA]):
            p.sym[BETA] = M.rational_upper(val) + sp.Rational(1, 100)
        return p
    return Built(lhs, sp.S.Zero, "<=", hyps=hyps, fix=fix, certificate=cert,
                 proposals=(_phi_zero_proposal(model), _close_pair_proposal(model)),
                 note=GRAPH_NOTE + f", λ₂ = {lam}")


def min_lambda2(N: int, seed: int = 0) -> tuple[float, str]:
    """Smallest λ₂ over the connected graphs on N nodes: all labelled ones for N ≤ 5,
    otherwise 400 random connected graphs (random spanning tree plus random edges)."""
    best = math.inf
    if N <= 5:
        graphs = list(M.all_connected_graphs(N))
        how = f"all {len(graphs)} labelled connected graphs"
    else:
        rng = np.random.default_rng(seed)
        graphs = []
        for _ in range(400):
            order = rng.permutation(N)
            edges = {tuple(sorted((int(order[k]), int(order[rng.integers(0, k)])))) for k in range(1, N)}
            pairs = [(a, b) for a in range(N) for b in range(a + 1, N)]
            for a, b in pairs:
                if rng.random() < rng.random() * 0.5:
                    edges.add((a, b))
            graphs.append(M.Graph(N, tuple(sorted(edges))))
        graphs.append(M.path_graph(N))
        how = "400 random connected graphs and the path (Fiedler 1973: λ₂ ≥ 2(1 − cos(π/N)) for every connected graph)"
    for G in graphs:
        L = np.array(G.L.tolist(), dtype=float)
        best = min(best, float(np.linalg.eigvalsh(L)[1]))
    return best, how


@builder("double.eV_L2")
def b_eV_L2(model, alpha_zero=False, **_):
    """∫‖e_V‖² ≤ W(0)/(α λ_min): needs α > 0 and λ₂(L(t)) ≥ λ_min > 0; over connected
    graphs on N nodes λ₂ ≥ 2(1 − cos(π/N)) (path graph)."""
    lam_path = 2 * (1 - sp.cos(sp.pi / model.N))
    lam_min, how = min_lambda2(model.N)
    if lam_min < float(lam_path) - 1e-9:
        lam_path = sp.Rational(int(lam_min * 1e9), 10 ** 9)
    a = sp.Integer(0) if alpha_zero else (model.alpha if model.source != "generic" else ALPHA_POS)
    return Built(sp.S.Zero, a * lam_path, "<",
                 note=f"min λ₂ over {how} on {model.N} nodes = {lam_min:.12g} "
                      f"≥ 2(1 − cos(π/{model.N}))")


# ----------------------------------------------------------------------------
# W1 (double)
# ----------------------------------------------------------------------------

def sum_grad(model):
    return sum(model.grad, sp.zeros(model.m, 1))


def sum_v(model):
    return sum((model.vvec(i) for i in range(model.N)), sp.zeros(model.m, 1))


def sum_S(model):
    return sum(model.S, sp.zeros(model.m, 1))


def W1_double(model, S_sign=1):
    G = sum_grad(model)
    Z = sum_v(model) - S_sign * sum_S(model)
    return norm2sq(G) / 2 + norm2sq(Z) / 2


def _xv(model):
    return tuple(tuple(r) for r in model.v)


@builder("double.W1_nonneg")
def b_W1_nonneg(model, S_sign=1, factor=1, **_):
    W = factor * W1_double(model, S_sign)
    G = sum_grad(model)
    Z = sum_v(model) - S_sign * sum_S(model)
    terms = tuple((g ** 2 / 2, "square") for g in G) + tuple((z ** 2 / 2, "square") for z in Z)
    return Built(sp.S.Zero, W, "<=", certificate=terms if factor == 1 else ())


@builder("double.W1_eq1")
def b_W1_eq1(model, S_sign=1, with_t=1, **_):
    """Ẇ1 = (Σ∇f)ᵀ(ΣH_jv_j + Σ∂∇f_j/∂t) + (Σv − ΣS)ᵀ(Σv̇ − ΣṠ) (chain rule, v̇ free)."""
    lhs = model.ddt(W1_double(model, S_sign), xdot=_xv(model))
    G = sum_grad(model)
    Hv = sum((model.hessian[j] * model.vvec(j) + with_t * model.grad_t[j] for j in range(model.N)),
             sp.zeros(model.m, 1))
    Z = sum_v(model) - S_sign * sum_S(model)
    Sdot = sum((model.ddt(model.S[j], xdot=_xv(model)) for j in range(model.N)), sp.zeros(model.m, 1))
    vd = sum((sp.ImmutableMatrix(r) for r in model.vd), sp.zeros(model.m, 1))
    return lhs, dot(G, Hv) + dot(Z, vd - S_sign * Sdot)


@builder("double.sum_vdot")
def b_sum_vdot(model, beta_form="sum_of_sgn", graph="all", **_):
    """Summing Eq. (double) with Eq. (uswarm) over agents (with rondVijrelation):
    Σⱼv̇_j = Σⱼφ_j."""
    lhs, rhs = [], []
    for G in graphs_of(model, graph):
        lhs.append(sum((u_double(model, i, G, beta_form) for i in range(model.N)), sp.zeros(model.m, 1)))
        rhs.append(sum(model.phi_double, sp.zeros(model.m, 1)))
    return stack(lhs), stack(rhs)


def _Sdot(model):
    return sum((model.ddt(model.S[j], xdot=_xv(model)) for j in range(model.N)), sp.zeros(model.m, 1))


@builder("double.W1_eq3")
def b_W1_eq3(model, S_sign=1, Sdot_sign=None, **_):
    """Third line: (Σv − ΣS)ᵀ(Σφ − ΣṠ) = −(Σv − ΣS)ᵀ(ΣH_j∇f_j)."""
    sd = S_sign if Sdot_sign is None else Sdot_sign
    Z = sum_v(model) - S_sign * sum_S(model)
    phi = sum(model.phi_double, sp.zeros(model.m, 1))
    lhs = dot(Z, phi - sd * _Sdot(model))
    HG = sum((model.hessian[j] * model.grad[j] for j in range(model.N)), sp.zeros(model.m, 1))
    return lhs, -dot(Z, HG)


@builder("double.W1_Hsub")
def b_W1_Hsub(model, S_sign=1, **_):
    """H_i = H_j ⇒ ΣH_j∇f_j = H_iΣ∇f_j and ΣH_jv_j = H_iΣv_j (first line of the second
    display)."""
    _need_premise(model)
    H = model.hessian[0]
    HG = sum((model.hessian[j] * model.grad[j] for j in range(model.N)), sp.zeros(model.m, 1))
    Hv = sum((model.hessian[j] * model.vvec(j) for j in range(model.N)), sp.zeros(model.m, 1))
    return M.stack([HG, Hv]), M.stack([H * sum_grad(model), H * sum_v(model)])


@builder("double.W1_eq4")
def b_W1_eq4(model, S_sign=1, **_):
    """−(Σv − ΣS)ᵀ(H_iΣ∇f) + (Σ∇f)ᵀ(H_iΣv + Σ∂∇f_j/∂t) = −(Σ∇f)ᵀ(Σ∇f)."""
    _need_premise(model)
    H = model.hessian[0]
    G = sum_grad(model)
    Z = sum_v(model) - S_sign * sum_S(model)
    gt = sum(model.grad_t, sp.zeros(model.m, 1))
    lhs = -dot(Z, H * G) + dot(G, H * sum_v(model) + gt)
    return lhs, -norm2sq(G)


@builder("double.W1_total")
def b_W1_total(model, S_sign=1, **_):
    """Ẇ1 along Eq. (double)+(uswarm) equals −(Σ∇f)ᵀ(Σ∇f)."""
    _need_premise(model)
    G = graph_of(model)
    lhs = model.ddt(W1_double(model, S_sign), xdot=_xv(model), vdot=vdot_loop(model, G))
    return Built(lhs, -norm2sq(sum_grad(model)), note=GRAPH_NOTE)


@builder("double.reduced")
def b_reduced(model, z_sign=1, **_):
    """With G = Σ∇f_j and Z = Σv_j + ΣH_j⁻¹(∂∇f_j/∂t + ∇f_j): along the closed loop
    Ġ = −G + σZ, Ż = −σG (a Hurwitz linear system: λ² + λ + σ² has positive
    coefficients), and σΣx + Σg = G, σΣv + Σġ = Ġ, so Σx → −Σg/σ, Σv → −Σġ/σ."""
    _need_premise(model)
    Gr = graph_of(model)
    sig = model.sigma
    Gs = sum_grad(model)
    Z = sum_v(model) + z_sign * sum_S(model)
    vdot = vdot_loop(model, Gr)
    Gd = model.ddt(Gs, xdot=_xv(model), vdot=vdot)
    Zd = model.ddt(Z, xdot=_xv(model), vdot=vdot)
    X = sum((model.xvec(i) for i in range(model.N)), sp.zeros(model.m, 1))
    g = sum(model.g, sp.zeros(model.m, 1))
    gd = sp.ImmutableMatrix([sp.diff(e, T) for e in g])
    lam = sp.Symbol("lam")
    poly = sp.Poly(sp.Matrix([[-1, sig], [-sig, 0]]).charpoly(lam).as_expr(), lam)
    if not all(c.is_positive for c in poly.all_coeffs()):
        raise ValueError("reduced system not Hurwitz")  # pragma: no cover
    lhs = M.stack([Gd, Zd, sig * X + g, sig * sum_v(model) + gd])
    rhs = M.stack([-Gs + sig * Z, -sig * Gs, Gs, Gd])
    return Built(lhs, rhs, note=f"characteristic polynomial {sp.sstr(poly.as_expr())} has "
                 "positive coefficients (Hurwitz for degree 2), so G, Z → 0 exponentially, and "
                 "σΣv + Σġ = Ġ = σZ − G → 0; graph K_N")


@builder("double.xvoptimal")
def b_xvoptimal(model, factor=None, v_factor=None, **_):
    """Eq. (xvoptimal): x* = −Σg/(Nσ) solves Σ∇f_j(x*) = 0 and v* = −Σġ/(Nσ) = ẋ*."""
    _need_premise(model)
    N = model.N
    f = N if factor is None else factor
    vf = N if v_factor is None else v_factor
    g = sum(model.g, sp.zeros(model.m, 1))
    xs = -g / (f * model.sigma)
    vs = -sp.ImmutableMatrix([sp.diff(e, T) for e in g]) / (vf * model.sigma)
    tot = sp.zeros(model.m, 1)
    for j in range(N):
        tot += model.grad[j].xreplace({model.x[j][k]: xs[k] for k in range(model.m)})
    return M.stack([tot, vs - sp.ImmutableMatrix([sp.diff(e, T) for e in xs])]), \
        sp.zeros(2 * model.m, 1)


@builder("double.xvbound")
def b_xvbound(model, factor=None, **_):
    """Eq. (xvbound): x* = (1/N)Σx_j and v* = (1/N)Σv_j on the limit set Σ∇f_j = 0,
    σΣv_j + Σġ_j = 0."""
    _need_premise(model)
    N = model.N
    f = sp.Rational(1, N) if factor is None else factor
    Gs = sum_grad(model)
    g = sum(model.g, sp.zeros(model.m, 1))
    gd = sp.ImmutableMatrix([sp.diff(e, T) for e in g])
    sol = sp.solve(list(Gs) + list(model.sigma * sum_v(model) + gd),
                   list(model.x[0]) + list(model.v[0]), dict=True)
    if len(sol) != 1:
        raise NotApplicable("limit set not uniquely solvable")
    xs = -g / (N * model.sigma)
    vs = -gd / (N * model.sigma)
    X = sum((model.xvec(i) for i in range(N)), sp.zeros(model.m, 1))
    return M.stack([xs, vs]), M.stack([f * X, f * sum_v(model)]).xreplace(sol[0])


@builder("double.consensus")
def b_consensus(model, factor=None, **_):
    """v_i = e_Vi + (1/N)Σv_j, so e_V → 0 and (1/N)Σv_j → v* give v_i → v*."""
    f = sp.Rational(1, model.N) if factor is None else factor
    e = eV(model)
    lhs = model.Vel()
    rhs = e + stack(f * sum_v(model) for _ in range(model.N))
    return lhs, rhs


# ----------------------------------------------------------------------------
# claims
# ----------------------------------------------------------------------------

T2 = "theoremswarmdouble"
HALF = sp.Rational(1, 2)


def claims(ctx):
    from .engine import claim
    out = []
    add = out.append
    fix_all = {"kron": True, "pot_sign": "-", "phi_proj": False}

    add(claim(ctx, "T2.cl.xdot", T2, "closeloopswarm", "Eq. (closeloopswarm): Ẋ = V",
              ("double",), "double.closeloop", {"term": "xdot"}, downstream=("T2.es.x",),
              fail={"term": "xdot", "scale": 2}))
    add(claim(ctx, "T2.cl.alpha", T2, "closeloopswarm",
              "Eq. (closeloopswarm), α term: stack(−αΣ_{j∈N_i}(v_i − v_j)) = −α(L⊗I_m)V "
              "(L = DDᵀ, graphs K_N, P_N, S_N)", ("uswarm",), "double.closeloop",
              {"term": "alpha"}, downstream=("T2.es.v",),
              fail={"term": "alpha", "scale": -1}))
    add(claim(ctx, "T2.cl.beta", T2, "closeloopswarm",
              "Eq. (closeloopswarm), β term as printed: stack(−βΣ_{j∈N_i}sgn(v_i − v_j)) = "
              "−βD sgn(DᵀV)", ("uswarm",), "double.closeloop", {"term": "beta"},
              downstream=("T2.es.v",), pass_={"term": "beta", "kron": True},
              corrections=[Candidate("insert ⊗I_m: −β(D⊗I_m)sgn((Dᵀ⊗I_m)V), as Eq. (dwswarmdbl) "
                                     "writes it", {"term": "beta", "kron": True}, ())]))
    add(claim(ctx, "T2.cl.pot", T2, "closeloopswarm",
              "Eq. (closeloopswarm), potential column: the stacked −Σⱼ∂V_ij/∂x_i of Eq. (uswarm) "
              "appears after −βD sgn(DᵀV) with no operator", ("uswarm",), "double.closeloop",
              {"term": "pot"}, downstream=("T2.es.v", "T2.dw.eq3"),
              pass_={"term": "pot", "pot_sign": "-"},
              corrections=[Candidate("read the missing operator as '+'", {"term": "pot",
                                     "pot_sign": "+"}, ()),
                           Candidate("insert '−' before the column", {"term": "pot",
                                     "pot_sign": "-"},
                                     (("T2.dw.eq3", "double.dw_eq3", {"pot_sign": "-"}),))]))
    add(claim(ctx, "T2.cl.phi", T2, "closeloopswarm",
              "Eq. (closeloopswarm), Φ term: the stacked +φ_i of Eq. (uswarm) is (Π⊗I_m)Φ",
              ("uswarm",), "double.closeloop", {"term": "phi"},
              downstream=("T2.es.v", "T2.sumvdot"), pass_={"term": "phi", "phi_proj": False},
              corrections=[Candidate("drop Π⊗I_m: the Φ term of Eq. (closeloopswarm) is Φ "
                                     "(Π⊗I_m appears only after projecting, in Eq. errorsysswarm)",
                                     {"term": "phi", "phi_proj": False},
                                     (("T2.cl.sum", "double.compact_sum", {}),
                                      ("T2.es.phi", "double.errorsys", {"part": "phi"})))]))
    add(claim(ctx, "T2.cl.sum", T2, "closeloopswarm",
              "Summing the rows of Eq. (closeloopswarm) (as printed, ⊗I_m and '−' inserted) "
              "gives Σⱼv̇_j = Σⱼφ_j, as the per-agent loop does", ("closeloopswarm",),
              "double.compact_sum", {}, downstream=("T2.sumvdot",),
              pass_={"phi_proj": False},
              corrections=[Candidate("drop Π⊗I_m in the Φ term of Eq. (closeloopswarm)",
                                     {"phi_proj": False}, ())]))
    add(claim(ctx, "T2.cl.all", T2, "closeloopswarm",
              "Eq. (closeloopswarm) with the three repairs (⊗I_m, '−', Φ instead of (Π⊗I_m)Φ) "
              "equals the stacked closed loop Eq. (double)+(uswarm) (graphs K_N, P_N, S_N)",
              ("uswarm",), "double.closeloop", dict(term="all", **fix_all),
              downstream=("T2.es.v",), fail=dict(term="all", kron=True, pot_sign="-",
                                                  phi_proj=True)))

    add(claim(ctx, "T2.es.x", T2, "errorsysswarm", "Eq. (errorsysswarm): ė_X = e_V",
              ("double",), "double.errorsys", {"part": "x"}, downstream=("T2.dw.eq1",),
              fail={"part": "x", "scale": 2}))
    add(claim(ctx, "T2.es.pot", T2, "errorsysswarm",
              "(Π⊗I_m)(−stack Σⱼ∂V_ij/∂x_i) = −stack Σⱼ∂V_ij/∂e_Xi (Σᵢs_i = 0 by "
              "rondVijrelation, ∂V_ij/∂x_i = ∂V_ij/∂e_Xi)", ("rondVijrelation",),
              "double.errorsys", {"part": "pot", "pot_sign": "-"}, downstream=("T2.es.v",),
              fail={"part": "pot", "pot_sign": "+"}))
    add(claim(ctx, "T2.es.phi", T2, "errorsysswarm",
              "The Φ term of Eq. (errorsysswarm), (Π⊗I_m)Φ, is the projection of the closed "
              "loop's Φ", (), "double.errorsys", {"part": "phi"}, downstream=("T2.es.v",),
              fail={"part": "phi", "phi_proj_es": False}))
    add(claim(ctx, "T2.es.v", T2, "errorsysswarm",
              "Eq. (errorsysswarm) as printed: ė_V = −α(L⊗I)e_V − βD sgn(Dᵀe_V) [column of "
              "Σⱼ∂V_ij/∂e_Xi, no operator] + (Π⊗I_m)Φ, with ė_V = (Π⊗I_m)·(closed loop)",
              ("closeloopswarm",), "double.errorsys", {"part": "v"},
              downstream=("T2.dw.eq3",), pass_={"part": "v", "kron": True, "pot_sign": "-"},
              corrections=[Candidate("insert ⊗I_m on D and '−' before the column (same repairs "
                                     "as Eq. closeloopswarm)", {"part": "v", "kron": True,
                                                                "pot_sign": "-"},
                                     (("T2.dw.eq3", "double.dw_eq3", {}),))]))

    add(claim(ctx, "T2.W", T2, "W",
              "W = (1/N)ΣᵢΣⱼV_ij + ½e_Vᵀe_V ≥ 0", ("defswarm",), "double.W_nonneg", {},
              downstream=("T2.Linf",), fail={"W_factor": sp.Rational(-1, 2)}))
    dw_down = (("T2.dw.eq2", "double.dw_eq2", {}), ("T2.dw.eq3", "double.dw_eq3", {}),
               ("T2.dw.total", "double.dw_total", {}), ("T2.gain", "double.gain", {}))
    add(claim(ctx, "T2.dw.eq1", T2, "dwswarmdbl",
              "Eq. (dwswarmdbl) first equality: Ẇ = ½ΣΣ(∂V_ij/∂e_Xiᵀe_Vi + ∂V_ij/∂e_Xjᵀe_Vj) "
              "+ e_Vᵀė_V for W as printed (factor 1/N)", ("errorsysswarm",), "double.dw_eq1",
              {}, downstream=("T2.dw.eq2", "T2.dw.eq3", "T2.dw.total", "T2.gain"),
              pass_={"W_factor": HALF},
              corrections=[Candidate("replace the factor 1/N of W by 1/2: "
                                     "W = ½ΣΣV_ij + ½e_Vᵀe_V", {"W_factor": HALF}, dw_down),
                           Candidate("replace the ½ of the first line by 1/N",
                                     {"printed_factor": "1/N"},
                                     (("T2.dw.eq2", "double.dw_eq2", {}),
                                      ("T2.dw.eq3", "double.dw_eq3", {})))]))
    add(claim(ctx, "T2.dw.eq2", T2, "dwswarmdbl",
              "Eq. (dwswarmdbl) second equality (Lemma 3.1 of caoren12, V_ij = V_ji; the paper "
              "cites it for the first equality, but it is this one that uses it): "
              "½ΣΣ(∂V_ij/∂e_Xiᵀe_Vi + ∂V_ij/∂e_Xjᵀe_Vj) = ΣΣ∂V_ij/∂e_Xiᵀe_Vi",
              ("defswarm-1 (V_ij = V_ji)",), "double.dw_eq2", {},
              downstream=("T2.dw.eq3",), fail={"symmetric": False}))
    add(claim(ctx, "T2.dw.eq3", T2, "dwswarmdbl",
              "Eq. (dwswarmdbl) third equality, ė_V from Eq. (errorsysswarm) read with ⊗I_m and "
              "'−': ΣΣ∂V_ij/∂e_Xiᵀe_Vi + e_Vᵀė_V = −αe_Vᵀ(L⊗I)e_V + e_Vᵀ(Π⊗I)Φ − "
              "βe_Vᵀ(D⊗I)sgn((Dᵀ⊗I)e_V)", ("errorsysswarm",), "double.dw_eq3", {},
              downstream=("T2.sgn1",), fail={"pot_sign": "+"}))
    add(claim(ctx, "T2.dw.total", T2, "dwswarmdbl",
              "Eq. (dwswarmdbl) end to end: the derivative of W as printed (1/N) along Eq. "
              "(double)+(uswarm) equals −αe_Vᵀ(L⊗I)e_V + e_Vᵀ(Π⊗I)Φ − βe_Vᵀ(D⊗I)sgn((Dᵀ⊗I)e_V)",
              ("uswarm",), "double.dw_total", {}, downstream=("T2.gain",),
              pass_={"W_factor": HALF},
              corrections=[Candidate("replace the factor 1/N of W by 1/2", {"W_factor": HALF},
                                     (("T2.gain", "double.gain", {}),))]))
    add(claim(ctx, "T2.sgn1", T2, "sgnnorm",
              "Eq. (sgnnorm) first inequality: e_Vᵀ(Π⊗I)Φ − βe_Vᵀ(D⊗I)sgn((Dᵀ⊗I)e_V) ≤ "
              "‖e_V‖₂‖(Π⊗I)Φ‖₂ − β‖(Dᵀ⊗I)e_V‖₁ (Cauchy–Schwarz; yᵀsgn(y) = ‖y‖₁)",
              ("beta>0",), "double.sgnnorm1", {}, downstream=("T2.sgn2",),
              fail={"cs_sign": -1}))
    add(claim(ctx, "T2.sgn2", T2, "sgnnorm",
              "Eq. (sgnnorm) second inequality: ‖y‖₁ ≥ ‖y‖₂ = sqrt(e_Vᵀ(DDᵀ⊗I)e_V)",
              ("beta>0",), "double.sgnnorm2", {}, downstream=("T2.sgn3",),
              fail={"sqrt_form": False}))
    add(claim(ctx, "T2.sgn3", T2, "sgnnorm",
              "Eq. (sgnnorm) third inequality (Lemma eigvalue, e_V ⟂ 1 in each coordinate): "
              "sqrt(e_Vᵀ(L⊗I)e_V) ≥ sqrt(λ₂(L))‖e_V‖₂", ("eigvalue", "G connected"),
              "double.sgnnorm3", {}, downstream=("T2.gain",), fail={"lam": "lambdaN"},
              fail_cases=((3, 1),)))
    add(claim(ctx, "T2.gain", T2, "gain condition => Wdot <= 0",
              "If β√λ₂(L) ≥ ‖(Π⊗I_m)Φ‖₂ (α > 0) then Ẇ ≤ 0 for W as printed",
              ("gain-double", "dwswarmdbl", "sgnnorm"), "double.gain", {},
              downstream=("T2.Linf", "T2.L2"), pass_={"W_factor": HALF},
              corrections=[Candidate("replace the factor 1/N of W by 1/2", {"W_factor": HALF},
                                     ())]))
    add(claim(ctx, "T2.Linf", T2, "W bounded => V_ij in Linf",
              "W ≥ 0, Ẇ ≤ 0 ⇒ V_ij, e_V ∈ L∞: V_12 ≤ (N/2)W(t) − Nc/2 ≤ (N/2)W(0) − Nc/2 and "
              "½‖e_V‖² ≤ W(0) (W with its factor 1/N)",
              ("defswarm",), "double.V_bounded", {}, downstream=("T2.collision",),
              fail={"bound_scale": sp.Rational(1, 4)}))
    add(claim(ctx, "T2.L2", T2, "e_V in L2",
              "Integrating Ẇ ≤ −αe_Vᵀ(L⊗I)e_V ≤ −αλ₂‖e_V‖² gives e_V ∈ L2: needs α > 0 and "
              "λ₂(L(t)) bounded below (true while G(t) stays connected: λ₂ ≥ 2(1 − cos(π/N)))",
              ("alpha>0", "connectivity"), "double.eV_L2", {}, downstream=("T2.H.barbalat",),
              fail={"alpha_zero": True}))
    add(claim(ctx, "T2.collision", T2, "defswarm item 2 (collision)",
              "V_ij bounded ⇒ no collision (Definition defswarm item 2)", ("defswarm-2",),
              "single.no_collision", {}, downstream=(), fail={"potential": "bounded"}))
    add(claim(ctx, "T2.connectivity", T2, "defswarm item 4 (connectivity)",
              "V_ij bounded ⇒ connectivity maintained (Definition defswarm item 4 as printed: "
              "only ∂V_ij/∂r → ∞ as r → R)", ("defswarm-4",), "single.connectivity", {},
              downstream=("T2.L2",), pass_={"potential": "model"},
              corrections=[Candidate("strengthen item 4 to V_ij → ∞ as r → R for initial "
                                     "neighbours", {"potential": "model"}, ())]))

    add(claim(ctx, "T2.W1", T2, "W1",
              "W1 = ½‖Σ∇f_j‖² + ½‖Σv_j − ΣS_j‖² ≥ 0 with S_i = H_i⁻¹(∂∇f_i/∂t + ∇f_i) as printed "
              "(the printed Σ_{j} v_i, Σ_j S_i read as Σ_j v_j, Σ_j S_j)", (), "double.W1_nonneg",
              {}, downstream=("T2.W1.eq1",), fail={"factor": -1}))
    add(claim(ctx, "T2.W1.eq1", T2, "W1dot eq1",
              "Ẇ1 = (Σ∇f_j)ᵀ(ΣH_jv_j + Σ∂∇f_j/∂t) + (Σv_j − ΣS_j)ᵀ(Σv̇_j − ΣṠ_j) (chain rule)",
              (), "double.W1_eq1", {}, downstream=("T2.W1.eq3",), fail={"with_t": 0}))
    add(claim(ctx, "T2.sumvdot", T2, "W1dot eq2 (sum of closed loop)",
              "Summing Eq. (double) with Eq. (uswarm) over agents (rondVijrelation): Σv̇_j = Σφ_j",
              ("rondVijrelation",), "double.sum_vdot", {}, downstream=("T2.W1.eq3",),
              fail={"beta_form": "sgn_of_sum"}, fail_cases=((3, 1),)))
    s_down = (("T2.W1.eq4", "double.W1_eq4", {}), ("T2.W1.total", "double.W1_total", {}))
    add(claim(ctx, "T2.W1.eq3", T2, "W1dot eq3",
              "Σφ_j − ΣṠ_j can be replaced by −ΣH_j∇f_j: (Σv − ΣS)ᵀ(Σφ − ΣṠ) = "
              "−(Σv − ΣS)ᵀ(ΣH_j∇f_j)", ("uswarm",), "double.W1_eq3", {},
              downstream=("T2.W1.eq4", "T2.W1.total"), pass_={"S_sign": -1},
              corrections=[Candidate("flip the sign of S_i: S_i = −H_i⁻¹(∂∇f_i/∂t + ∇f_i) "
                                     "(W1's second term becomes ½‖Σv_j + ΣH_j⁻¹(∂∇f_j/∂t + ∇f_j)‖²)",
                                     {"S_sign": -1}, s_down),
                           Candidate("flip the sign of ΣṠ_j in the second line only "
                                     "(Σφ_j + ΣṠ_j)", {"Sdot_sign": -1},
                                     (("T2.W1.eq1", "double.W1_eq1", {}),) + s_down)]))
    add(claim(ctx, "T2.Hequal", T2, "H_i = H_j",
              "∇f_i = σx_i + g_i(t) ⇒ H_i = H_j, so ΣH_j∇f_j = H_iΣ∇f_j and ΣH_jv_j = H_iΣv_j",
              ("premise",), "double.W1_Hsub", {}, downstream=("T2.W1.eq4",),
              fail={"sigma_per_agent": True}))
    add(claim(ctx, "T2.W1.eq4", T2, "W1dot eq4",
              "−(Σv − ΣS)ᵀ(H_iΣ∇f_j) + (Σ∇f_j)ᵀ(H_iΣv_j + Σ∂∇f_j/∂t) = −(Σ∇f_j)ᵀ(Σ∇f_j)",
              ("premise",), "double.W1_eq4", {}, downstream=("T2.W1.total",),
              pass_={"S_sign": -1},
              corrections=[Candidate("flip the sign of S_i", {"S_sign": -1}, ())]))
    add(claim(ctx, "T2.W1.total", T2, "W1dot",
              "Along Eq. (double)+(uswarm): Ẇ1 = −(Σ∇f_j)ᵀ(Σ∇f_j)", ("premise", "uswarm"),
              "double.W1_total", {}, downstream=("T2.sums",), pass_={"S_sign": -1},
              corrections=[Candidate("flip the sign of S_i", {"S_sign": -1}, ())]))
    add(claim(ctx, "T2.sums", T2, "sum x, sum v",
              "Σⱼx_j → −Σⱼg_j/σ and Σⱼv_j → −Σⱼġ_j/σ: with G = Σ∇f_j, Z = Σv_j + ΣH_j⁻¹(∂∇f_j/∂t "
              "+ ∇f_j), the closed loop gives Ġ = −G + σZ, Ż = −σG (Hurwitz), σΣx + Σg = G, "
              "σΣv + Σġ = Ġ", ("premise",), "double.reduced", {}, downstream=("T2.xvbound",),
              fail={"z_sign": -1}))
    add(claim(ctx, "T2.xvoptimal", T2, "xvoptimal",
              "Eq. (xvoptimal): x* = −Σg_j/(Nσ), v* = −Σġ_j/(Nσ) (= ẋ*)",
              ("premise", "as1", "lem-intro-gradzero"), "double.xvoptimal", {},
              downstream=("T2.xvbound",), fail={"v_factor": 1}))
    add(claim(ctx, "T2.xvbound", T2, "xvbound",
              "Eq. (xvbound): x* = (1/N)Σx_j, v* = (1/N)Σv_j on the limit set (Σ∇f_j = 0, "
              "σΣv_j + Σġ_j = 0)", ("premise", "sum x, sum v"), "double.xvbound", {},
              downstream=("T2.consensus",), fail={"factor": 1}))
    add(claim(ctx, "T2.consensus", T2, "v_i -> v*",
              "v_i = e_Vi + (1/N)Σv_j, so e_V → 0 and (1/N)Σv_j → v* give v_i → v*",
              ("e_V -> 0", "xvbound"), "double.consensus", {}, downstream=(),
              fail={"factor": 1}))
    return out
