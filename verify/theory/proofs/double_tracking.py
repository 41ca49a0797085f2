"""Theorem ``theoremswarmdouble``, third part: tracking of the optimum.  W1 and its
derivative along the closed loop (Ẇ1 = −‖Σ∇f_j‖²), the reduced system of the sums
Σx_j, Σv_j, Eq. (xvoptimal), Eq. (xvbound) and velocity consensus v_i → v*.
"""

from __future__ import annotations

import sympy as sp

from .symbols import T
from .matrices import dot, norm2sq, stack
from .checks import Built, NotApplicable, builder
from .double_loop import (
    eV,
    GRAPH_NOTE,
    graph_of,
    graphs_of,
    _need_premise,
    u_double,
    vdot_loop,
)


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
    return stack([HG, Hv]), stack([H * sum_grad(model), H * sum_v(model)])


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
    lhs = stack([Gd, Zd, sig * X + g, sig * sum_v(model) + gd])
    rhs = stack([-Gs + sig * Z, -sig * Gs, Gs, Gd])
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
    return stack([tot, vs - sp.ImmutableMatrix([sp.diff(e, T) for e in xs])]), \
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
    return stack([xs, vs]), stack([f * X, f * sum_v(model)]).xreplace(sol[0])


@builder("double.consensus")
def b_consensus(model, factor=None, **_):
    """v_i = e_Vi + (1/N)Σv_j, so e_V → 0 and (1/N)Σv_j → v* give v_i → v*."""
    f = sp.Rational(1, model.N) if factor is None else factor
    e = eV(model)
    lhs = model.Vel()
    rhs = e + stack(f * sum_v(model) for _ in range(model.N))
    return lhs, rhs
