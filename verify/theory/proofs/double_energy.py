"""Theorem ``theoremswarmdouble``, second part: the swarm energy W and Eq. (dwswarmdbl),
the inequalities of Eq. (sgnnorm) (with Lemma eigvalue: λ₂ of the graph Laplacian),
the gain condition β√λ₂(L) ≥ ‖(Π⊗I_m)Φ‖₂ ⇒ Ẇ ≤ 0, boundedness of V_ij and
e_V ∈ L2.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from symbolic import guard

from .bounded import keep
from .symbols import ALPHA, BETA, CONST, SIGMA
from .canon import is_zero, tidy
from .matrices import dot, kron, norm1, norm2, Pi, sgn_vec, stack
from .graphs import all_connected_graphs, Graph, path_graph
from .model import _cached
from .points import evaluate, fast_values, positive, random_point, rational_upper
from .checks import Built, builder
from .double_loop import (
    _beta_term,
    eV,
    gradV_e,
    GRAPH_NOTE,
    graph_of,
    Phi,
    _pot_term,
    S_e,
    vdot_loop,
)


ALPHA_POS = sp.Symbol("alpha", positive=True)


def W_double(model, W_factor=None):
    f = sp.Rational(1, model.N) if W_factor is None else W_factor
    N = model.N
    e = eV(model)
    return f * sum(model.V(i, j) for i in range(N) for j in range(N)) + dot(e, e) / 2


def Wdot_free(model, W_factor=None):
    """d/dt W (ẋ = v, v̇ free symbols), cached."""
    return _cached(model, ("Wdot", W_factor), lambda: model.ddt(
        W_double(model, W_factor), xdot=tuple(tuple(r) for r in model.v)))


def Wdot_loop(model, G, W_factor=None):
    """d/dt W along the closed loop on graph G: v̇ = u substituted into Wdot_free."""
    def make():
        sub = {model.vd[i][k]: u for i, row in enumerate(vdot_loop(model, G))
               for k, u in enumerate(row)}
        return tidy(Wdot_free(model, W_factor).xreplace(sub))
    return _cached(model, ("Wdot_loop", G, W_factor), make)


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
    edot = kron(Pi(model.N), sp.eye(model.m)) * stack(sp.ImmutableMatrix(r) for r in model.vd)
    return lhs, _pair_sum(model, pf) + dot(e, edot)


@builder("double.dw_eq2")
def b_dw_eq2(model, printed_factor=sp.Rational(1, 2), **_):
    """Second line: ½ΣΣ(A_ij + B_ij) = ΣΣ ∂V_ij/∂e_Xiᵀe_Vi (Lemma 3.1 of caoren12)."""
    pf = sp.Rational(1, model.N) if printed_factor == "1/N" else printed_factor
    return _pair_sum(model, pf), _pair_sum(model, 1, both=False)


def final_Wdot(model, G):
    e = eV(model)
    Dm = kron(G.D, sp.eye(model.m))
    return (-model.alpha * dot(e, kron(G.L, sp.eye(model.m)) * e)
            + dot(e, kron(Pi(model.N), sp.eye(model.m)) * Phi(model))
            - model.beta * dot(e, Dm * sgn_vec(Dm.T * e)))


@builder("double.dw_eq3")
def b_dw_eq3(model, pot_sign="-", printed_factor=sp.Rational(1, 2), **_):
    """Third line: ΣΣ∂V_ij/∂e_Xiᵀe_Vi + e_Vᵀė_V (ė_V from errorsysswarm, read with ⊗I_m and
    '−') = −αe_Vᵀ(L⊗I)e_V + e_Vᵀ(Π⊗I)Φ − βe_Vᵀ(D⊗I)sgn((Dᵀ⊗I)e_V)."""
    G = graph_of(model)
    e = eV(model)
    edot = sp.ImmutableMatrix(-model.alpha * kron(G.L, sp.eye(model.m)) * e
                              - model.beta * _beta_term(model, G, e, True)
                              + _pot_term(S_e(model), pot_sign)
                              + kron(Pi(model.N), sp.eye(model.m)) * Phi(model))
    pf = sp.Rational(1, model.N) if printed_factor == "1/N" else printed_factor
    lhs = 2 * pf * _pair_sum(model, 1, both=False) + dot(e, edot)
    return Built(lhs, final_Wdot(model, G), note=GRAPH_NOTE)


def _phi_zero_proposal(model, eps_choices=(sp.Rational(1, 10), sp.Rational(1, 100))):
    """Generic model: g chosen so every φ_i = 0 (then any β > 0 meets the gain condition)
    and v = −ε s (velocities against the potential gradient), agents 1, 2 close."""
    def prop(rng):
        if model.source != "generic":
            return None
        p = random_point(model, rng, close=True)
        sig = p.sym[SIGMA]
        eps = rng.choice(eps_choices)
        for i in range(model.N):
            s_val = evaluate(model.s(i), model, p)
            for k in range(model.m):
                p.sym[model.v[i][k]] = -eps * sp.Rational(round(float(sp.N(s_val[k])) * 100), 100)
        for i in range(model.N):
            for k in range(model.m):
                # φ_i = −(g̈ + σv + ġ)/σ − σ(σx + g) = 0
                p.gvals[(i, k, 0)] = -sig * p.sym[model.x[i][k]]
                p.gvals[(i, k, 1)] = -sig * p.sym[model.v[i][k]]
                p.gvals[(i, k, 2)] = sp.Integer(0)
        p.sym[BETA] = sp.Integer(1)
        p.sym[ALPHA] = sp.Integer(1)
        return p
    return prop


def _close_pair_proposal(model):
    """Any model: agents 1 and 2 at distance 1/400 (huge potential gradients), the rest
    spread within R, velocities v = −ε s, t random."""
    def prop(rng):
        p = random_point(model, rng)
        for k in range(model.m):
            p.sym[model.x[1][k]] = p.sym[model.x[0][k]] + (sp.Rational(1, 400) if k == 0 else 0)
        eps = rng.choice([sp.Rational(1, 100), sp.Rational(1, 1000)])
        for i in range(model.N):
            s_val = fast_values(model.s(i), model, p)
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
        ev = [guard.nsimplify(z, fallback=keep(z)) if z.is_number else z
              for z in G.L.eigenvals(multiple=True)]
        _EIGS[G] = sorted(ev, key=lambda z: float(sp.N(z)))
    return _EIGS[G]


def _expanded(e):
    """e_Vᵀ(M⊗I)e_V expanded (guarded; unexpanded when that overran: the same value)."""
    return guard.expand(e, fallback=keep(e))


def lambda2(G) -> sp.Expr:
    return lap_eigs(G)[1]


def lambdaN(G) -> sp.Expr:
    return lap_eigs(G)[-1]


def eigvalue_min(G, lam) -> sp.Expr:
    """Smallest eigenvalue of L − λΠ: L and Π commute (checked) and share the
    eigenvector 1 (eigenvalue 0 for both), so the spectrum is {0} ∪ {λ_k − λ, k ≥ 2}."""
    if not is_zero(G.L * Pi(G.N) - Pi(G.N) * G.L) or not is_zero(G.L * sp.ones(G.N, 1)):
        raise ValueError("L and Π do not commute")  # pragma: no cover
    return min([sp.S.Zero] + [guard.simplify(z - lam, fallback=keep(z - lam))
                              for z in lap_eigs(G)[1:]],
               key=lambda z: float(sp.N(z)))


def eigvalue_psd(G, lam) -> bool:
    """L − λΠ ⪰ 0 (exact eigenvalues)."""
    return positive(eigvalue_min(G, lam) + sp.Rational(1, 10 ** 60)) and \
        sp.N(eigvalue_min(G, lam), 50) >= 0


def _sgnnorm_parts(model, G):
    return _cached(model, ("sgnnorm_parts", G), lambda: _sgnnorm_parts_(model, G))


def _sgnnorm_parts_(model, G):
    e = eV(model)
    Dm = kron(G.D, sp.eye(model.m))
    y = sp.ImmutableMatrix(Dm.T * e)
    PPhi = kron(Pi(model.N), sp.eye(model.m)) * Phi(model)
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
    q = _expanded(dot(e, kron(G.D * G.D.T, sp.eye(model.m)) * e))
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
    q = _expanded(dot(e, kron(G.L, sp.eye(model.m)) * e))
    lhs = ne * nP - model.beta * sp.sqrt(q)
    rhs = ne * nP - model.beta * sp.sqrt(lv) * ne
    cert = ()
    ortho = is_zero(kron(sp.ones(1, model.N), sp.eye(model.m)) * e)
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
        q = _expanded(dot(e, kron(G.L, sp.eye(model.m)) * e))
        cert = ((model.alpha * q, "α ≥ 0, L ⪰ 0"),
                (ne * nP - dot(e, PPhi), "Cauchy–Schwarz"),
                (model.beta * (dot(e, Dm * sgn_vec(y)) - norm1(y)), "yᵀsgn(y) = ‖y‖₁"),
                (model.beta * (norm1(y) - norm2(y)), "‖y‖₁ ≥ ‖y‖₂"),
                (model.beta * (sp.sqrt(q) - sp.sqrt(lam) * ne), "Lemma eigvalue"),
                (ne * (model.beta * sp.sqrt(lam) - nP), "gain condition"))

    def fix(p):
        if model.source != "generic":
            return p
        val = evaluate(nP / sp.sqrt(lam), model, p)
        if p.sym.get(BETA) is None or positive(val - p.sym[BETA]):
            p.sym[BETA] = rational_upper(val) + sp.Rational(1, 100)
        return p
    return Built(lhs, sp.S.Zero, "<=", hyps=hyps, fix=fix, certificate=cert,
                 proposals=(_phi_zero_proposal(model), _close_pair_proposal(model)),
                 note=GRAPH_NOTE + f", λ₂ = {lam}")


def min_lambda2(N: int, seed: int = 0) -> tuple[float, str]:
    """Smallest λ₂ over the connected graphs on N nodes: all labelled ones for N ≤ 5,
    otherwise 400 random connected graphs (random spanning tree plus random edges)."""
    best = math.inf
    if N <= 5:
        graphs = list(all_connected_graphs(N))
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
            graphs.append(Graph(N, tuple(sorted(edges))))
        graphs.append(path_graph(N))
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
