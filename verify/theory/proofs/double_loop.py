"""Theorem ``theoremswarmdouble``, first part: the closed loop Eq. (closeloopswarm) and
the error system Eq. (errorsysswarm) of Eq. double + Eq. uswarm.

* u_i = −Σⱼ∂V_ij/∂x_i − αΣ_{j∈N_i}(v_i − v_j) − βΣ_{j∈N_i} sgn(v_i − v_j) + φ_i
  (Eq. uswarm; φ_i, S_i from :func:`symbolic.derive.agent_terms`); the potential sum
  runs over all j (Definition defswarm item 4), the α, β sums over the graph's edges.
* D is the oriented N × |E| incidence matrix, L = DDᵀ, Π = I_N − (1/N)11ᵀ.
* In Eq. (closeloopswarm) and Eq. (errorsysswarm) no operator joins
  "−βD sgn(DᵀV)" and the column of Σⱼ∂V_ij/∂x_i; the check reads it literally
  (juxtaposed: undefined) and tries '+' and '−'.

Also the shared helpers of the double-integrator checks (u_i, v̇, Φ, e_V, Ẇ along
the loop) used by :mod:`.double_energy` and :mod:`.double_tracking`.
"""

from __future__ import annotations

import sympy as sp

from . import matrices
from .canon import tidy
from .matrices import kron, Pi, sgn_vec, stack
from .graphs import complete_graph, path_graph, test_graphs
from .model import _cached
from .checks import IllTyped, NotApplicable, builder


GRAPH_NOTE = "graph: complete graph K_N (every pair within R is a neighbour)"


def _need_premise(model):
    if model.source != "generic" and not model.premise:
        raise NotApplicable(f"needs ∇f_i = σ x_i + g_i(t): {model.premise_reason}")


def graph_of(model, graph="complete"):
    if graph == "complete":
        return complete_graph(model.N)
    if graph == "path":
        return path_graph(model.N)
    raise ValueError(graph)


def graphs_of(model, graph):
    return test_graphs(model.N) if graph == "all" else (graph_of(model, graph),)


def u_double(model, i, G, beta_form="sum_of_sgn"):
    """Eq. (uswarm) for agent i (0-based) on graph G."""
    return _cached(model, ("u_double", i, G, beta_form), lambda: _u_double(model, i, G, beta_form))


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
    return _cached(model, "eV", lambda: sp.ImmutableMatrix(kron(Pi(model.N), sp.eye(model.m))
                                                             * model.Vel()))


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
            rhs.append(-model.alpha * matrices.kron(G.L, sp.eye(m)) * model.Vel())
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
            P = matrices.kron(Pi(model.N), sp.eye(m)) if phi_proj else sp.eye(model.N * m)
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
    return _cached(model, ("gradV_e", i, j, wrt), lambda: _gradV_e(model, i, j, wrt))


def _gradV_e(model, i, j, wrt):
    N, m = model.N, model.m
    E = tuple(tuple(sp.Symbol(f"e{a + 1}_{k + 1}", real=True) for k in range(m)) for a in range(N))
    gvec = model.gradV(i, j, wrt, E)
    mean = [sum(model.x[a][k] for a in range(N)) / N for k in range(m)]
    sub = {E[a][k]: model.x[a][k] - mean[k] for a in range(N) for k in range(m)}
    return tidy(gvec.xreplace(sub))


def S_e(model):
    return _cached(model, "S_e", lambda: _S_e(model))


def _S_e(model):
    return stack(sum((gradV_e(model, i, j, i) for j in range(model.N) if j != i),
                     sp.zeros(model.m, 1)) for i in range(model.N))


@builder("double.errorsys")
def b_errorsys(model, part="v", kron=False, pot_sign="juxtaposed", phi_proj_es=True,
               graph="all", scale=1, **_):
    """Eq. (errorsysswarm) as the projection (Π⊗I_m) of the per-agent closed loop."""
    N, m = model.N, model.m
    P = kron_P = matrices.kron(Pi(N), sp.eye(m))
    e = eV(model)
    lhs, rhs = [], []
    for G in graphs_of(model, graph):
        if part == "x":
            eX = kron_P * model.X()
            xdot = tuple(tuple(model.v[i]) for i in range(N))
            lhs.append(model.ddt(eX, xdot=xdot))
            rhs.append(e)
        elif part == "v":
            vd = _cached(model, ("ueV", G), lambda G=G: tidy(kron_P * stack(
                u_double(model, i, G) for i in range(model.N))))
            lhs.append(vd)   # d/dt e_V = (Π⊗I_m) V̇, V̇ from Eq. (uswarm)
            Pphi = P * Phi(model) if phi_proj_es else Phi(model)
            rhs.append(sp.ImmutableMatrix(-model.alpha * matrices.kron(G.L, sp.eye(m)) * e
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
