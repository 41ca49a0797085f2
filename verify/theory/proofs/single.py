"""Theorem ``theoremswarm`` (single integrator, Eq. single + Eq. usingleswarm).

Every step of the proof is a builder (the claimed relation for one model) and a
claim (:func:`claims`).  Reading of the printed formulas:

* ∂V_ij/∂x_i ẋ_i is the inner product (∂V_ij/∂x_i)ᵀẋ_i; (Σ_j ∂V_ij/∂x_i)² is ‖s_i‖²
  with s_i = Σ_j ∂V_ij/∂x_i; sums over j ∈ N_i equal sums over all j by Definition
  defswarm item 4 (non-neighbours have ∂V/∂r = 0), as the proof itself writes them.
* u_i = −α s_i − β sgn(s_i) + φ_i (Eq. usingleswarm, sgn of the sum, componentwise),
  φ_i from :func:`symbolic.derive.agent_terms`.
"""

from __future__ import annotations

import sympy as sp

from symbolic import guard

from .bounded import keep
from .symbols import ALPHA, BETA, CONST, DEFAULT_D, DEFAULT_R, RVAR, SIGMA, T, TAU
from .canon import tidy
from .matrices import dot, norm1, norm2sq, sgn_vec, stack
from .model import _cached
from .points import evaluate, Point, random_point, rational_upper
from .factory import claim
from .index import premise_by_index
from .checks import Built, Candidate, NotApplicable, builder

U = sp.Symbol("u", positive=True)


def _need_premise(model):
    if model.source != "generic" and not model.premise:
        raise NotApplicable(f"needs ∇f_i = σ x_i + g_i(t): {model.premise_reason}")


def _need_single(model):
    if model.tau is None:
        raise NotApplicable("needs τ (single-integrator spec)")


def u_single(model, i, beta_form="sgn_of_sum", beta_sign=-1):
    """Eq. (usingleswarm) for agent i (0-based)."""
    return _cached(model, ("u_single", i, beta_form, beta_sign),
                     lambda: _u_single(model, i, beta_form, beta_sign))


def _u_single(model, i, beta_form, beta_sign):
    s = model.s(i)
    if beta_form == "sgn_of_sum":
        sg = sgn_vec(s)
    elif beta_form == "sum_of_sgn":
        sg = sum((sgn_vec(model.gradV(i, j, i)) for j in range(model.N) if j != i),
                 sp.zeros(model.m, 1))
    else:
        raise ValueError(beta_form)
    return sp.ImmutableMatrix(-model.alpha * s + beta_sign * model.beta * sg + model.phi_single[i])


def closed_loop_xdot(model, **kw):
    return tuple(tuple(u_single(model, i, **kw)) for i in range(model.N))


def W_single(model, factor=sp.Rational(1, 2)):
    return factor * sum(model.V(i, j) for i in range(model.N) for j in range(model.N))


def sum_grad(model):
    return sum(model.grad, sp.zeros(model.m, 1))


def W1(model, factor=sp.Rational(1, 2)):
    return factor * norm2sq(sum_grad(model))


# ----------------------------------------------------------------------------
# W and Ẇ
# ----------------------------------------------------------------------------

@builder("single.W_nonneg")
def b_W_nonneg(model, factor=sp.Rational(1, 2), **_):
    """W = ½ΣΣV_ij ≥ 0: W = Σ_{i<j} ½(V_ij + V_ji) + N c/2, a sum of terms ≥ 0."""
    W = W_single(model, factor)
    terms = [(sp.Rational(1, 2) * (model.V(i, j) + model.V(j, i)), "V ≥ 0 (defswarm)")
             for i in range(model.N) for j in range(i + 1, model.N)]
    terms.append((model.N * CONST / 2, "V_ii = c ≥ 0 (defswarm item 3)"))
    return Built(sp.S.Zero, W, "<=", certificate=tuple(terms) if factor > 0 else ())


@builder("single.Wdot_eq1", pairwise=True)
def b_Wdot_eq1(model, factor=sp.Rational(1, 2), W_factor=sp.Rational(1, 2), **_):
    """Ẇ = ½ΣΣ(∂V_ij/∂x_iᵀẋ_i + ∂V_ij/∂x_jᵀẋ_j) (chain rule, ẋ free)."""
    lhs = model.ddt(W_single(model, W_factor))
    N = model.N
    rhs = factor * sum(dot(model.gradV(i, j, i), model.xd[i]) + dot(model.gradV(i, j, j), model.xd[j])
                       for i in range(N) for j in range(N) if i != j)
    return lhs, rhs


@builder("single.Wdot_eq2", pairwise=True)
def b_Wdot_eq2(model, factor=1, lhs_factor=sp.Rational(1, 2), **_):
    """½ΣΣ(∂V_ij/∂x_iᵀẋ_i + ∂V_ij/∂x_jᵀẋ_j) = ΣΣ ∂V_ij/∂x_iᵀẋ_i (Lemma 3.1 of caoren12)."""
    N = model.N
    lhs = lhs_factor * sum(dot(model.gradV(i, j, i), model.xd[i]) + dot(model.gradV(i, j, j), model.xd[j])
                           for i in range(N) for j in range(N) if i != j)
    rhs = factor * sum(dot(model.gradV(i, j, i), model.xd[i]) for i in range(N) for j in range(N) if i != j)
    return lhs, rhs


def _printed_Wdot(model, beta_sign=-1):
    N = model.N
    out = sp.S.Zero
    for i in range(N):
        s = model.s(i)
        out += -model.alpha * norm2sq(s) + beta_sign * model.beta * dot(s, sgn_vec(s)) \
            + dot(s, model.phi_single[i])
    return out


@builder("single.Wdot_closed_loop")
def b_Wdot_closed_loop(model, printed_beta_sign=-1, beta_form="sgn_of_sum", **_):
    """ΣΣ ∂V_ij/∂x_iᵀ u_i = −αΣ‖s_i‖² − βΣ s_iᵀsgn(s_i) + Σ s_iᵀφ_i."""
    _need_single(model)
    return _true_Wdot(model, beta_form), _printed_Wdot(model, printed_beta_sign)


def _norm(vec, q):
    if q == "1":
        return norm1(vec)
    if q == "inf":
        return sp.Max(*[sp.Abs(e) for e in vec]) if len(vec) > 1 else sp.Abs(vec[0])
    if q == "min":
        return sp.Min(*[sp.Abs(e) for e in vec]) if len(vec) > 1 else sp.Abs(vec[0])
    raise ValueError(q)


def _true_Wdot(model, beta_form):
    return _cached(model, ("Wdot", beta_form), lambda: sum(
        dot(model.s(i), u_single(model, i, beta_form)) for i in range(model.N)))


def _phi_sgn_proposal(model, beta_form, k=1, alpha0=True):
    """Points where φ_i = k·sgn(s_i) (Hölder tight) and α = 0 (generic model)."""
    def prop(rng):
        p = random_point(model, rng, close=rng.random() < 0.3)
        if model.source != "generic":
            return None
        if rng.random() < 0.6:
            # agents on a line with spacing h in (d/2, d): neighbours repel, the two
            # ends attract, and Σ_j sgn(∂V_ij/∂x_i) can vanish
            d = model.potential.d
            h = d * sp.Rational(rng.choice([9, 8, 7, 6]), 10)
            for i in range(model.N):
                for kk in range(model.m):
                    p.sym[model.x[i][kk]] = i * h if kk == 0 else sp.Integer(0)
        if alpha0:
            p.sym[ALPHA] = sp.Integer(0)
        sig = p.sym[SIGMA]
        for i in range(model.N):
            s_val = evaluate(model.s(i), model, p)
            for kk in range(model.m):
                # φ = −(τ(σx + g) + ġ)/σ with g = −σx  ⇒  φ = −ġ/σ
                p.gvals[(i, kk, 0)] = -sig * p.sym[model.x[i][kk]]
                p.gvals[(i, kk, 1)] = -sig * k * sp.sign(sp.N(s_val[kk], 30))
        return p
    return prop


@builder("single.Wdot_bound")
def b_Wdot_bound(model, q="1", phi_sign=1, beta_form="sgn_of_sum", **_):
    """Ẇ ≤ Σ‖s_i‖₁(‖φ_i‖_q − β) along the closed loop (printed: q = 1)."""
    _need_single(model)
    lhs = _true_Wdot(model, beta_form)
    rhs = sum(norm1(model.s(i)) * (phi_sign * _norm(model.phi_single[i], q) - model.beta)
              for i in range(model.N))
    cert = ()
    if beta_form == "sgn_of_sum" and phi_sign == 1 and q in ("1", "inf"):
        terms = []
        for i in range(model.N):
            s, phi = model.s(i), model.phi_single[i]
            terms.append((model.alpha * norm2sq(s), "α ≥ 0"))
            terms.append((model.beta * (dot(s, sgn_vec(s)) - norm1(s)), "yᵀsgn(y) = ‖y‖₁ termwise (= 0)"))
            terms.append((norm1(s) * _norm(phi, "inf") - dot(s, phi), "Hölder sᵀφ ≤ ‖s‖₁‖φ‖_∞"))
            if q == "1":
                terms.append((norm1(s) * (norm1(phi) - _norm(phi, "inf")), "‖φ‖_∞ ≤ ‖φ‖₁"))
        cert = tuple(terms)
    return Built(lhs, rhs, "<=", certificate=cert,
                 proposals=(_phi_sgn_proposal(model, beta_form),))


def _phi_norms(model, norm):
    return _cached(model, ("phinorms", norm), lambda: sp.ImmutableMatrix(
        [_norm(model.phi_single[i], norm) for i in range(model.N)]))


def _beta_fix(model, norm="1", slack=0):
    def fix(p):
        if model.source != "generic":
            return p
        vals = evaluate(_phi_norms(model, norm), model, p)   # exact (small expressions)
        p.sym[BETA] = max([rational_upper(v) for v in vals] + [sp.Rational(1, 100)]) + slack
        return p
    return fix


@builder("single.Wdot_negative")
def b_Wdot_negative(model, strict=True, beta_form="sgn_of_sum", **_):
    """If β ≥ ‖φ_i‖₁ ∀i then Ẇ < 0 (printed: 'negative'); corrected: Ẇ ≤ 0."""
    _need_single(model)
    lhs = _true_Wdot(model, beta_form)
    hyps = tuple(model.beta - norm1(model.phi_single[i]) for i in range(model.N)) + (model.alpha,)

    def at_rest(rng):
        p = random_point(model, rng)
        # agent 2 at distance d from agent 1 (N = 2): s_i = 0
        d = model.potential.d
        for k in range(model.m):
            p.sym[model.x[1][k]] = p.sym[model.x[0][k]] + (d if k == 0 else 0)
        if model.N != 2:
            return None
        return p

    cert = ()
    if not strict and beta_form == "sgn_of_sum":
        terms = []
        for i in range(model.N):
            s, phi = model.s(i), model.phi_single[i]
            terms += [(model.alpha * norm2sq(s), "α ≥ 0"),
                      (model.beta * (dot(s, sgn_vec(s)) - norm1(s)), "yᵀsgn(y) = ‖y‖₁ (= 0)"),
                      (norm1(s) * _norm(phi, "inf") - dot(s, phi), "Hölder"),
                      (norm1(s) * (norm1(phi) - _norm(phi, "inf")), "‖φ‖_∞ ≤ ‖φ‖₁"),
                      (norm1(s) * (model.beta - norm1(phi)), "hypothesis β ≥ ‖φ_i‖₁")]
        cert = tuple(terms)
    return Built(lhs, sp.S.Zero, "<" if strict else "<=", hyps=hyps, fix=_beta_fix(model),
                 certificate=cert,
                 proposals=(at_rest, _phi_sgn_proposal(model, beta_form)))


@builder("single.V_bounded")
def b_V_bounded(model, bound_scale=1, **_):
    """W ≥ 0, Ẇ ≤ 0 ⇒ V_12(t) ≤ W(t) − Nc/2 ≤ W(0) − Nc/2 (so V_ij ∈ L∞)."""
    W = W_single(model)
    lhs = model.V(0, 1)
    rhs = bound_scale * (W - model.N * CONST / 2)
    terms = []
    if model.symmetric and bound_scale == 1:
        terms = [(model.V(i, j), "V ≥ 0") for i in range(model.N) for j in range(i + 1, model.N)
                 if (i, j) != (0, 1)]
    return Built(lhs, rhs, "<=", certificate=tuple(terms))


# ----------------------------------------------------------------------------
# Definition defswarm consequences
# ----------------------------------------------------------------------------

def item4_only_potential(R=DEFAULT_R, d=DEFAULT_D):
    """A potential meeting items 1, 2, 4 of Definition defswarm as printed whose value
    stays finite as r → R: V(r) = (r − d)²(1/r + 1 − sqrt(1 − r/R))."""
    r = RVAR
    return (r - d) ** 2 * (1 / r + 1 - sp.sqrt(1 - r / R))


def potential_expr(model, which):
    if which == "model":
        return model.potential.V
    if which == "item4-only":
        return item4_only_potential(model.potential.R, model.potential.d)
    if which == "bounded":
        return (RVAR - model.potential.d) ** 2
    raise ValueError(which)


@builder("single.no_collision", general=True)
def b_no_collision(model, potential="model", **_):
    """V_ij bounded ⇒ ‖x_i − x_j‖ bounded away from 0: needs V → ∞ as r → 0+ (item 2),
    for initial pairs and — with the model's potential — for non-initial pairs too
    (any two agents may meet)."""
    V = potential_expr(model, potential)
    lim = sp.limit(V.xreplace({RVAR: U}), U, 0, "+")
    note = f"lim_(r→0+) V(r) for V = {sp.sstr(V)} (initial pairs)"
    Vo = model.potential.V_other
    if potential == "model" and Vo is not None:
        lo = sp.limit(Vo.xreplace({RVAR: U}), U, 0, "+")
        note += f"; = {lo} for V = {sp.sstr(Vo)} (non-initial pairs)"
        if lo != sp.oo:
            lim = lo
    return Built(lim, None, "infinite", note=note)


@builder("single.connectivity", general=True)
def b_connectivity(model, potential="item4-only", **_):
    """V_ij bounded ⇒ ‖x_i − x_j‖ stays < R for initial neighbours: needs V → ∞ as
    r → R−.  The printed item 4 only asks ∂V/∂r → ∞."""
    V = potential_expr(model, potential)
    R = model.potential.R
    lim = sp.limit(V.xreplace({RVAR: R - U}), U, 0, "+")
    note = f"lim_(r→R−) V(r) for V = {sp.sstr(V)}, R = {R}"
    if potential == "item4-only":
        dV = sp.diff(V, RVAR)
        items = (sp.limit(V.xreplace({RVAR: U}), U, 0, "+"),
                 sp.limit(dV.xreplace({RVAR: R - U}), U, 0, "+"),
                 V.xreplace({RVAR: model.potential.d}))
        note += (f"; this V meets defswarm as printed: V(d) = {items[2]}, V ≥ 0, "
                 f"V' = (r − d)·B(r) with B > 0, V → {items[0]} as r → 0+, "
                 f"V' → {items[1]} as r → R−")
    return Built(lim, None, "infinite", note=note)


# ----------------------------------------------------------------------------
# W1 and Ẇ1
# ----------------------------------------------------------------------------

@builder("single.W1_nonneg")
def b_W1_nonneg(model, factor=sp.Rational(1, 2), **_):
    G = sum_grad(model)
    terms = tuple((sp.Rational(1, 2) * G[k] ** 2, "square") for k in range(model.m)) if factor > 0 else ()
    return Built(sp.S.Zero, W1(model, factor), "<=", certificate=terms)


@builder("single.W1dot_eq1")
def b_W1dot_eq1(model, with_t=1, **_):
    """Ẇ1 = (Σ∇f_j)ᵀ(ΣH_j ẋ_j + Σ∂∇f_j/∂t) (chain rule)."""
    lhs = model.ddt(W1(model))
    inner = sum((model.hessian[j] * sp.ImmutableMatrix(model.xd[j]) + with_t * model.grad_t[j]
                 for j in range(model.N)), sp.zeros(model.m, 1))
    return lhs, dot(sum_grad(model), inner)


@builder("single.H_equal")
def b_H_equal(model, **_):
    """∇f_i = σx_i + g_i(t) ⇒ H_i = H_j for all i, j."""
    _need_premise(model)
    lhs = stack(model.hessian[i] - model.hessian[0] for i in range(1, model.N))
    return lhs, sp.zeros(lhs.shape[0], lhs.shape[1])


@builder("single.local2")
def b_local2(model, inv=True, agent=0, **_):
    """Eq. (local2): Ẇ1 = (Σ∇f)ᵀ H_i (Σẋ_j + H_i⁻¹ Σ ∂∇f_j/∂t)."""
    _need_premise(model)
    G = sum_grad(model)
    xs = sum((sp.ImmutableMatrix(model.xd[j]) for j in range(model.N)), sp.zeros(model.m, 1))
    gt = sum(model.grad_t, sp.zeros(model.m, 1))
    lhs = dot(G, sum((model.hessian[j] * sp.ImmutableMatrix(model.xd[j]) for j in range(model.N)),
                     sp.zeros(model.m, 1)) + gt)
    H = model.hessian[agent]
    Hinv = H.inv() if inv else sp.eye(model.m)
    rhs = dot(G, H * (xs + Hinv * gt))
    return lhs, rhs


@builder("single.rondVij", pairwise=True)
def b_rondVij(model, sign=-1, coords="e", pair=False, **_):
    """Eq. (rondVijrelation): ∂V_ij/∂e_Xi = ∂V_ji/∂e_Xi = −∂V_ij/∂e_Xj (``pair``: on free
    e_X, without the centring e_X = (Π⊗I_m)X, which involves every agent)."""
    N, m = model.N, model.m
    E = tuple(tuple(sp.Symbol(f"e{i + 1}_{k + 1}", real=True) for k in range(m)) for i in range(N))
    c = E if coords == "e" else model.x
    lhs, rhs = [], []
    for i in range(N):
        for j in range(N):
            if i == j:
                continue
            a = model.gradV(i, j, i, c)
            b = model.gradV(j, i, i, c)
            cc = model.gradV(i, j, j, c)
            lhs += list(a) + list(a)
            rhs += list(b) + list(sign * cc)
    if coords == "e" and not pair:
        # evaluate on e_X = (Π ⊗ I_m) X so counterexamples are plain positions
        mean = [sum(model.x[i][k] for i in range(N)) / N for k in range(m)]
        sub = {E[i][k]: model.x[i][k] - mean[k] for i in range(N) for k in range(m)}
        lhs = [tidy(e.xreplace(sub)) for e in lhs]
        rhs = [tidy(e.xreplace(sub)) for e in rhs]
    return sp.ImmutableMatrix(lhs), sp.ImmutableMatrix(rhs)


@builder("single.sum_closed_loop")
def b_sum_closed_loop(model, beta_form="sgn_of_sum", beta_sign=-1, **_):
    """Summing Eq. (single) with Eq. (usingleswarm) over agents: Σẋ_j = Σφ_j."""
    _need_single(model)
    lhs = sum((u_single(model, i, beta_form, beta_sign) for i in range(model.N)),
              sp.zeros(model.m, 1))
    rhs = sum(model.phi_single, sp.zeros(model.m, 1))
    return Built(lhs, rhs, note="lhs − rhs = −αΣᵢs_i − βΣᵢ sgn(s_i): Σᵢs_i = 0 by "
                 "rondVijrelation, Σᵢ sgn(s_i) = 0 only when the signs cancel (always for N = 2)")


@builder("single.W1dot_given_sum")
def b_W1dot_given_sum(model, tau_sign=-1, **_):
    """(local2) with Σẋ_j = Σφ_j gives Ẇ1 = −τ‖Σ∇f‖²."""
    _need_premise(model)
    _need_single(model)
    G = sum_grad(model)
    H = model.hessian[0]
    gt = sum(model.grad_t, sp.zeros(model.m, 1))
    lhs = dot(G, H * (sum(model.phi_single, sp.zeros(model.m, 1)) + H.inv() * gt))
    return lhs, tau_sign * model.tau * norm2sq(G)


@builder("single.W1dot_closed_loop")
def b_W1dot_closed_loop(model, beta_form="sgn_of_sum", **_):
    """Ẇ1 along Eq. (single)+(usingleswarm) equals −τ‖Σ∇f_j‖²."""
    _need_premise(model)
    _need_single(model)
    lhs = model.ddt(W1(model), xdot=closed_loop_xdot(model, beta_form=beta_form))
    return lhs, -model.tau * norm2sq(sum_grad(model))


@builder("single.W1_convergence", general=True)
def b_W1_convergence(model, tau_sign=1, **_):
    """Ẇ1 = −2τW1 ⇒ W1(t) = W1(0)e^(−2τt) → 0 (so Σ∇f_j → 0)."""
    tau = model.tau if model.tau is not None else TAU
    t, w0 = sp.Symbol("t", positive=True), sp.Symbol("W1_0", positive=True)
    sol = w0 * sp.exp(-2 * tau_sign * tau * t)
    ode = sp.diff(sol, t) + 2 * tau_sign * tau * sol
    lim = sp.limit(sol, t, sp.oo)
    return sp.ImmutableMatrix([ode, lim]), sp.ImmutableMatrix([0, 0])


def _solve_first(model):
    """Positions on the set Σ∇f_j(x_j, t) = 0, solved for x_1 (premise: linear)."""
    G = sum_grad(model)
    sol = sp.solve(list(G), list(model.x[0]), dict=True)
    if len(sol) != 1:
        raise NotApplicable("Σ∇f_j = 0 is not uniquely solvable for x_1")
    return sol[0]


@builder("single.sum_x")
def b_sum_x(model, factor=1, **_):
    """∇f_i = σx_i + g_i and Σ∇f_j = 0 ⇒ Σx_j = −Σg_j/σ."""
    _need_premise(model)
    sol = _solve_first(model)
    X = sum((sp.ImmutableMatrix(model.x[j]) for j in range(model.N)), sp.zeros(model.m, 1))
    g = sum(model.g, sp.zeros(model.m, 1))
    return X.xreplace(sol), -g / (factor * model.sigma)


def x_star(model, factor=None):
    factor = model.N if factor is None else factor
    return -sum(model.g, sp.zeros(model.m, 1)) / (factor * model.sigma)


@builder("single.xvoptimal")
def b_xvoptimal(model, factor=None, **_):
    """Eq. (xvoptimal): Σ_j ∇f_j(x*, t) = 0 at x* = −Σg_j/(Nσ)."""
    _need_premise(model)
    xs = x_star(model, factor)
    total = sp.zeros(model.m, 1)
    for j in range(model.N):
        total += model.grad[j].xreplace({model.x[j][k]: xs[k] for k in range(model.m)})
    return total, sp.zeros(model.m, 1)


@builder("single.xvbound")
def b_xvbound(model, factor=None, **_):
    """Eq. (xvbound): x* = (1/N)Σx_j on Σ∇f_j = 0."""
    _need_premise(model)
    factor = sp.Rational(1, model.N) if factor is None else factor
    sol = _solve_first(model)
    X = sum((sp.ImmutableMatrix(model.x[j]) for j in range(model.N)), sp.zeros(model.m, 1))
    return x_star(model), (factor * X).xreplace(sol)


# ----------------------------------------------------------------------------
# hypotheses (checked on a user's spec)
# ----------------------------------------------------------------------------

@builder("hyp.premise")
def b_premise(model, **_):
    """∇f_i = σx_i + g_i(t) with one σ: H_i − H_1 = 0, ∂H_i/∂x = 0, ∂H_i/∂t = 0 and H_1
    is a multiple of I."""
    out = []
    H1 = model.hessian[0]
    for i in range(model.N):
        H = model.hessian[i]
        out += list(H - H1)
        for xs in model.x[i]:
            out += list(sp.diff(H, xs))
        out += list(sp.diff(H, T))
    out += [H1[r, c] for r in range(model.m) for c in range(model.m) if r != c]
    out += [H1[k, k] - H1[0, 0] for k in range(model.m)]
    return Built(sp.ImmutableMatrix(out), sp.zeros(len(out), 1),
                 note="entries: H_i − H_1, ∂H_i/∂x, ∂H_i/∂t, off-diagonal of H_1, H_1[k,k] − "
                      f"H_1[0,0]; {model.premise_reason}")


@builder("hyp.as1")
def b_as1(model, **_):
    """Assumption as1: H_i ≥ μI (leading principal minors of H_i > 0)."""
    minors = []
    for H in model.hessian:
        for k in range(1, model.m + 1):
            det = H[:k, :k].det()
            minors.append(guard.factor(det, fallback=keep(det)))
    return Built(sp.S.Zero, sp.ImmutableMatrix(minors), "<", symbolic=False,
                 note="leading principal minors of H_i must be > 0",
                 proposals=(_minor_root_proposal(model),))


def _minor_root_proposal(model):
    """Points where H_i[0, 0] vanishes: t = 0, every coordinate 0 except x_i,1, which is
    a rational root (SymPy solve) of H_i[0, 0]."""
    roots = []
    for i, H in enumerate(model.hessian):
        e = H[0, 0].xreplace({T: 0})
        e = e.xreplace({s: 0 for row in model.x for s in row if s != model.x[i][0]})
        if e.free_symbols == {model.x[i][0]}:
            try:
                sols = sp.solve(e, model.x[i][0])
            except NotImplementedError:  # pragma: no cover
                sols = []
            roots += [(i, r) for r in sols if r.is_Rational]

    def prop(rng):
        if not roots:
            return None
        i, r = rng.choice(roots)
        p = Point()
        for row in model.x:
            for s_ in row:
                p.sym[s_] = sp.Integer(0)
        p.sym[model.x[i][0]] = r
        p.sym[T] = sp.Integer(0)
        return p
    return prop


# ----------------------------------------------------------------------------
# claims
# ----------------------------------------------------------------------------

T1 = "theoremswarm"


def claims(ctx):
    out = []
    add = out.append

    add(claim(ctx, "T1.W", T1, "W", "W = ½ ΣᵢΣⱼ V_ij is positive semi-definite (W ≥ 0)",
              ("defswarm",), "single.W_nonneg", {}, downstream=("T1.W.Linf",),
              fail={"factor": sp.Rational(-1, 2)}))
    add(claim(ctx, "T1.Wdot.eq1", T1, "Wdot eq1",
              "Ẇ = ½ΣΣ(∂V_ij/∂x_iᵀ ẋ_i + ∂V_ij/∂x_jᵀ ẋ_j) (chain rule)",
              ("defswarm",), "single.Wdot_eq1", {}, downstream=("T1.Wdot.eq2",),
              fail={"factor": 1}))
    add(claim(ctx, "T1.Wdot.eq2", T1, "Wdot eq2",
              "½ΣΣ(∂V_ij/∂x_iᵀẋ_i + ∂V_ij/∂x_jᵀẋ_j) = ΣΣ ∂V_ij/∂x_iᵀẋ_i "
              "(Lemma 3.1 of caoren12: V_ij = V_ji)",
              ("defswarm-1 (V_ij = V_ji)",), "single.Wdot_eq2", {},
              downstream=("T1.Wdot.loop",), fail={"symmetric": False}))
    add(claim(ctx, "T1.Wdot.loop", T1, "Wdot closed loop",
              "Along Eq. (single)+(usingleswarm): Ẇ = −αΣ‖Σⱼ∂V_ij/∂x_i‖² − βΣ s_iᵀsgn(s_i) + Σ s_iᵀφ_i",
              ("usingleswarm",), "single.Wdot_closed_loop", {},
              downstream=("T1.Wdot.bound",), fail={"printed_beta_sign": 1}))
    add(claim(ctx, "T1.Wdot.bound", T1, "Wdot bound",
              "Ẇ ≤ Σᵢ ‖s_i‖₁(‖φ_i‖₁ − β), s_i = Σⱼ∂V_ij/∂x_i",
              ("alpha>=0",), "single.Wdot_bound", {}, downstream=("T1.Wdot.neg",),
              fail={"phi_sign": -1}))
    add(claim(ctx, "T1.Wdot.bound.inf", T1, "Wdot bound (inf-norm)",
              "The inequality only needs ‖φ_i‖_∞: Ẇ ≤ Σᵢ ‖s_i‖₁(‖φ_i‖_∞ − β), so β ≥ ‖φ_i‖_∞ "
              "(weaker than β ≥ ‖φ_i‖₁ for m ≥ 2, e.g. φ_i = (1, 1): ‖φ‖_∞ = 1 < ‖φ‖₁ = 2) "
              "already gives Ẇ ≤ 0",
              ("alpha>=0",), "single.Wdot_bound", {"q": "inf"}, downstream=(),
              fail={"q": "min"}, fail_cases=((2, 2),)))
    add(claim(ctx, "T1.Wdot.neg", T1, "Wdot negative",
              "If β ≥ ‖φ_i‖₁ ∀i then Ẇ is negative, read as the proof uses it: Ẇ ≤ 0 "
              "(negative semi-definite)",
              ("gain-single", "alpha>=0"), "single.Wdot_negative", {"strict": False},
              downstream=("T1.W.Linf",), fail={"strict": True},
              reading="non-strict: Ẇ ≤ 0, what the proof uses next",
              alt=("strict (Ẇ < 0, the printed 'negative')", {"strict": True}, True)))
    add(claim(ctx, "T1.W.Linf", T1, "W bounded => V_ij in Linf",
              "W ≥ 0 and Ẇ ≤ 0 ⇒ V_ij(t) ≤ W(0) − Nc/2 (V_ij ∈ L∞)",
              ("defswarm",), "single.V_bounded", {},
              downstream=("T1.collision", "T1.connectivity"),
              fail={"bound_scale": sp.Rational(1, 4)}))
    add(claim(ctx, "T1.collision", T1, "defswarm item 2 (collision)",
              "V_ij bounded and Definition defswarm item 2 (V → ∞ as r → 0) ⇒ no inter-agent "
              "collision", ("defswarm-2",), "single.no_collision", {}, downstream=(),
              fail={"potential": "bounded"}, generic_note="generic V: item 2 is the "
              "hypothesis; checked on the default barrier potential"))
    add(claim(ctx, "T1.connectivity", T1, "defswarm item 4 (connectivity)",
              "V_ij bounded and Definition defswarm item 4 (∂V_ij/∂r → ∞ as r → R for initial "
              "neighbours) ⇒ initial neighbours stay within R (connectivity maintained)",
              ("defswarm-4",), "single.connectivity",
              {} if ctx.generic else {"potential": "model"},
              downstream=("R1.centre", "R1.xstar"),
              pass_={"potential": "model"}, fail={"potential": "item4-only"},
              reading=("Definition defswarm as printed (item 4 asks only ∂V/∂r → ∞ at R); the "
                       "counterexample V meets every printed item" if ctx.generic else
                       "the spec's own potential"),
              standing=True,
              alt=None if ctx.generic else
              ("printed-definition (any V meeting item 4 as printed)", {}, True),
              corrections=[Candidate("strengthen item 4 to V_ij → ∞ as ‖x_i − x_j‖ → R for "
                                     "initial neighbours (the default barrier and Cao–Ren's "
                                     "potentials do this)", {"potential": "model"}, ())]))

    add(claim(ctx, "T1.W1", T1, "W1", "W1 = ½(Σⱼ∇f_j)ᵀ(Σⱼ∇f_j) is positive semi-definite",
              (), "single.W1_nonneg", {}, downstream=("T1.W1.conv",),
              fail={"factor": sp.Rational(-1, 2)}))
    add(claim(ctx, "T1.W1dot.eq1", T1, "W1dot eq1",
              "Ẇ1 = (Σ∇f_j)ᵀ(ΣH_j ẋ_j + Σ ∂∇f_j/∂t) (chain rule)", (), "single.W1dot_eq1",
              {}, downstream=("T1.local2",), fail={"with_t": 0}))
    add(claim(ctx, "T1.Hequal", T1, "H_i = H_j",
              "∇f_i = σx_i + g_i(t) ⇒ H_i(x_i, t) = H_j(x_j, t)", ("premise",),
              "single.H_equal", {}, index=premise_by_index, downstream=("T1.local2",),
              fail={"sigma_per_agent": True}))
    add(claim(ctx, "T1.local2", T1, "local2",
              "Eq. (local2): Ẇ1 = (Σ∇f_j)ᵀ H_i (Σẋ_j + H_i⁻¹ Σ∂∇f_j/∂t)", ("premise",),
              "single.local2", {}, downstream=("T1.W1dot.fromsum",), fail={"inv": False}))
    add(claim(ctx, "T1.rond", T1, "rondVijrelation",
              "Eq. (rondVijrelation): ∂V_ij/∂e_Xi = ∂V_ji/∂e_Xi = −∂V_ij/∂e_Xj",
              ("defswarm-1 (V_ij = V_ji, radial)",), "single.rondVij", {},
              downstream=("T1.sum", "T2.es.pot", "T2.sumvdot"), fail={"sign": 1}))
    add(claim(ctx, "T1.sum", T1, "sum of closed loop",
              "Summing Eq. (single) with Eq. (usingleswarm) over i (using rondVijrelation): "
              "Σⱼ ẋ_j = Σⱼ φ_j, i.e. −αΣᵢs_i − βΣᵢ sgn(s_i) = 0",
              ("rondVijrelation",), "single.sum_closed_loop", {},
              downstream=("T1.W1dot.loop", "T1.W1.conv", "T1.xvbound", "R1.xstar"),
              pass_={"beta_form": "sum_of_sgn"},
              corrections=[
                  Candidate("replace sgn of a sum by a sum of sgns in Eq. (usingleswarm): "
                            "u_i = −αΣⱼ∂V_ij/∂x_i − βΣⱼ sgn(∂V_ij/∂x_i) + φ_i",
                            {"beta_form": "sum_of_sgn"},
                            (("T1.W1dot.loop", "single.W1dot_closed_loop", {}),
                             ("T1.Wdot.bound", "single.Wdot_bound", {}),
                             ("T1.Wdot.neg", "single.Wdot_negative", {"strict": False})),
                            generic_downstream=True),
                  Candidate("flip the sign of the β term of Eq. (usingleswarm)",
                            {"beta_form": "sgn_of_sum", "beta_sign": 1}, ()),
              ]))
    add(claim(ctx, "T1.W1dot.fromsum", T1, "W1dot from local2",
              "Eq. (local2) with Σẋ_j replaced by Σφ_j equals −τ(Σ∇f_j)ᵀ(Σ∇f_j)",
              ("premise",), "single.W1dot_given_sum", {}, downstream=("T1.W1dot.loop",),
              fail={"tau_sign": 1}))
    add(claim(ctx, "T1.W1dot.loop", T1, "W1dot",
              "Along Eq. (single)+(usingleswarm): Ẇ1 = −τ(Σⱼ∇f_j)ᵀ(Σⱼ∇f_j)",
              ("premise", "usingleswarm"), "single.W1dot_closed_loop", {},
              downstream=("T1.W1.conv", "T1.xvbound"), pass_={"beta_form": "sum_of_sgn"},
              corrections=[Candidate("replace sgn of a sum by a sum of sgns in Eq. "
                                     "(usingleswarm) (see 'sum of closed loop')",
                                     {"beta_form": "sum_of_sgn"},
                                     (("T1.Wdot.bound", "single.Wdot_bound", {}),
                                      ("T1.Wdot.neg", "single.Wdot_negative", {"strict": False})),
                                     generic_downstream=True)]))
    add(claim(ctx, "T1.W1.conv", T1, "W1 -> 0",
              "Ẇ1 = −τ‖Σ∇f_j‖² = −2τW1 ⇒ W1(t) = W1(0)e^(−2τt) → 0, so Σ∇f_j → 0 "
              "(implication; its premise is the step 'W1dot')",
              ("W1dot", "tau>0"), "single.W1_convergence", {}, downstream=("T1.sumx",),
              fail={"tau_sign": -1}))
    add(claim(ctx, "T1.sumx", T1, "sum x",
              "∇f_i = σx_i + g_i(t) and Σ∇f_j = 0 ⇒ Σⱼ x_j = −Σⱼ g_j/σ", ("premise",),
              "single.sum_x", {}, downstream=("T1.xvbound",), fail={"factor": 2}))
    add(claim(ctx, "T1.xvoptimal", T1, "xvoptimal",
              "Eq. (xvoptimal): x* = −Σⱼ g_j/(Nσ) (Σⱼ∇f_j(x*, t) = 0, Lemma lem-intro-gradzero)",
              ("premise", "as1", "lem-intro-gradzero"), "single.xvoptimal", {},
              downstream=("T1.xvbound",), fail={"factor": 1}))
    add(claim(ctx, "T1.xvbound", T1, "xvbound",
              "Eq. (xvbound): x* = (1/N)Σⱼ x_j wherever Σ∇f_j(x_j, t) = 0 (i.e. in the limit "
              "Σ∇f_j → 0 the centre tracks x*)", ("premise", "W1 -> 0"), "single.xvbound",
              {}, downstream=("R1.xstar",), fail={"factor": 1}))
    return out
