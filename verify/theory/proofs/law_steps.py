"""Step checkers (builders) for the closed loop of a spec's own control law
(:class:`symbolic.law.Law`), single integrator: Eq. (single) with

    u_i = φ_i + W_i(−α s_i − β_i σ_i),

* σ_i from the law's LawProgram (symbolic.law.program): its ``sum_term`` of s_i (sign
  site ``sum``, the printed Eq. usingleswarm: sign of the sum) or Σ_j of its
  ``edge_term`` of ∂V_ij/∂x_i (site ``edge``, e.g. placement ``pairwise``: a sum of
  signs, antisymmetric by Eq. rondVijrelation);
* sm = sgn, or σ(a/ε) of the law's smoothing block, as the block defines it
  (:mod:`symbolic.law.blocks`; ``smooth`` is its short name, ``sat``, ``tanh``, ...);
* the gain β, or with edge gains (``adaptive``; site ``edge`` only) a gain per edge
  β_ij = β_ji (symbol ``b{i}_{j}``, :func:`.symbols.edge_beta`) as the edge term's BE:
  σ_i = Σ_j β_ij sm(∂V_ij/∂x_i), β̇_ij = γ‖∂V_ij/∂x_i‖₁ (symmetric in i, j);
* W_i = I, or A_i⁻¹ with A_i the constant Hessian (``weighted``).

The law's options are the builders' variant keys (``site``, ``smooth``, ``eps``,
``edge_gains``, ``weighted``, and the program's ``edge_term`` / ``sum_term``) so
counterexamples rebuild exactly
(:func:`verify.theory.proofs.checks.recheck`).  The claims are in :mod:`.laws`.
"""

from __future__ import annotations

import sympy as sp

from symbolic import guard

from symbolic.law.blocks import EPS, Y_NONNEG, smoothing
from symbolic.law.program import A, BE, S, SGN

from .bounded import keep, rational
from .checks import Built, NotApplicable, builder
from .matrices import dot, norm1, norm2sq
from .model import _cached
from .points import evaluate, random_point
from .symbols import ALPHA, BETA, BETA_STAR, GAMMA, SIGMA, edge_beta

KEYS = ("site", "smooth", "eps", "edge_gains", "weighted", "edge_term", "sum_term")


def law_variant(law, dynamics: str = "single") -> dict:
    """The builders' variant for a :class:`symbolic.law.Law` (single integrator), read
    from its LawProgram (no block names)."""
    prog = law.program(dynamics)
    return {"site": prog.sign_site, "smooth": law.smoothing or "sgn",
            "eps": rational(law.epsilon) if law.epsilon else sp.S.Zero,
            "edge_gains": prog.edge_gains, "weighted": prog.weighted,
            "edge_term": prog.edge_term, "sum_term": prog.sum_term}


def sm(a, smooth="sgn", eps=0):
    """sgn(a) or σ(a/ε) of the smoothing block named ``smooth`` (odd in a)."""
    if smooth == "sgn":
        return sp.sign(a)
    return smoothing(smooth).at(a, eps)


def sm_vec(vec, smooth, eps):
    return sp.ImmutableMatrix([sm(e, smooth, eps) for e in vec])


def _opts(v: dict) -> tuple:
    return tuple(v.get(k) for k in KEYS)


def _need_edges(site, edge_gains):
    if edge_gains and site != "edge":
        raise NotApplicable("'adaptive' adapts one gain per edge and needs per-edge sign terms "
                            "(pairwise); the sign of the sum is one term per agent")


def sign_terms(model, i, site="sum", smooth="sgn", eps=0, edge_gains=False,
               edge_term=BE * SGN(A), sum_term=SGN(S), **_):
    """σ_i: the program's sum term of s_i (site ``sum``) or Σ_j its edge term of
    ∂V_ij/∂x_i (site ``edge``; edge gains: BE = β_ij), SGN as sm (the smoothing)."""
    _need_edges(site, edge_gains)

    def term(expr, subs):
        return expr.xreplace(subs).replace(SGN, lambda a: sm(a, smooth, eps))
    if site == "edge":
        return sum((sp.ImmutableMatrix([term(edge_term, {A: g, BE: edge_beta(i, j) if edge_gains
                                                         else sp.S.One})
                                        for g in model.gradV(i, j, i)])
                    for j in range(model.N) if j != i), sp.zeros(model.m, 1))
    return sp.ImmutableMatrix([term(sum_term, {S: c}) for c in model.s(i)])


def edge_rate(model, i, j):
    """β̇_ij/γ of law ``adaptive`` (pairwise): ‖∂V_ij/∂x_i‖₁ = ‖∂V_ji/∂x_j‖₁."""
    return norm1(model.gradV(i, j, i))


def weight_inv(model, i, weighted=False, **_):
    if not weighted:
        return sp.eye(model.m)
    H = model.hessian[i]
    if H.free_symbols - {SIGMA}:
        raise NotApplicable(f"law 'weighted' needs a constant Hessian A_{i + 1}, got {sp.sstr(H)}")
    return H.inv()


def swarm_term(model, i, **v):
    b = 1 if v.get("edge_gains") else model.beta       # adaptive: β_ij inside σ_i
    return sp.ImmutableMatrix(weight_inv(model, i, **v) *
                              (-model.alpha * model.s(i) - b * sign_terms(model, i, **v)))


def u_law(model, i, **v):
    """u_i of the law (module docstring)."""
    return _cached(model, ("u_law", i, _opts(v)),
                   lambda: sp.ImmutableMatrix(swarm_term(model, i, **v) + model.phi_single[i]))


def _need_single(model):
    if model.tau is None:
        raise NotApplicable("needs τ (single-integrator spec)")


def _adaptive_fix(model, v):
    """Values for the adaptive gains β_ij (distinct per edge, symmetric by construction:
    one symbol per edge) and β* (a point's own values are kept)."""
    def fix(p):
        if v.get("edge_gains"):
            base = p.sym.get(BETA, model.beta)
            base = guard.nsimplify(base, fallback=keep(base))
            p.sym.setdefault(BETA_STAR, base)
            for i in range(model.N):
                for j in range(i + 1, model.N):
                    p.sym.setdefault(edge_beta(i, j), base + sp.Rational(i + 2 * j, 4))
        return p
    return fix


@builder("law.sum_closed_loop")
def b_law_sum(model, **v):
    """Σ_i W_i⁻¹ẋ_i = Σ_i W_i⁻¹φ_i (Σẋ_j = Σφ_j; weighted: ΣA_iẋ_i = ΣA_iφ_i): the swarm
    terms cancel in the sum when they are antisymmetric (Eq. rondVijrelation)."""
    _need_single(model)
    A = [sp.eye(model.m) if not v.get("weighted") else model.hessian[i] for i in range(model.N)]
    lhs = sum((A[i] * u_law(model, i, **v) for i in range(model.N)), sp.zeros(model.m, 1))
    rhs = sum((A[i] * model.phi_single[i] for i in range(model.N)), sp.zeros(model.m, 1))
    return Built(sp.ImmutableMatrix(lhs), sp.ImmutableMatrix(rhs), fix=_adaptive_fix(model, v),
                 note="lhs − rhs = Σ_i(−αs_i − β_iσ_i): Σ_i s_i = 0 (rondVijrelation); "
                      "Σ_i β_iσ_i = 0 when σ_i is a sum of odd functions of ∂V_ij/∂x_i = "
                      "−∂V_ji/∂x_j with a shared gain (β, or β_ij = β_ji per edge)")


def sum_grad(model):
    return sum(model.grad, sp.zeros(model.m, 1))


@builder("law.W1dot_closed_loop")
def b_law_W1dot(model, **v):
    """Ẇ1 = −τ‖Σ∇f_j‖² along the law's closed loop (W1 = ½‖Σ∇f_j‖², chain rule)."""
    _need_single(model)
    xdot = tuple(tuple(u_law(model, i, **v)) for i in range(model.N))
    W1 = norm2sq(sum_grad(model)) / 2
    lhs = model.ddt(W1, xdot=xdot)
    return Built(lhs, -model.tau * norm2sq(sum_grad(model)), fix=_adaptive_fix(model, v))


@builder("law.weighted_centre")
def b_weighted_centre(model, **_):
    """On Σ∇f_j = 0 with ∇f_j = A_j x_j + g_j(t) (A_j constant): (ΣA_j)⁻¹ΣA_j x_j = x*,
    where x* = −(ΣA_j)⁻¹Σg_j solves Σ∇f_j(x*, t) = 0."""
    N, m = model.N, model.m
    A = [model.hessian[i] for i in range(N)]
    if any(a.free_symbols - {SIGMA} for a in A):
        raise NotApplicable("needs constant Hessians A_i")
    # a decision (does ∇f_i − A_i x_i depend on x?): no fallback, Undecided stops the step
    g = [sp.ImmutableMatrix(guard.expand(model.grad[i] - A[i] * model.xvec(i))) for i in range(N)]
    if any(gi.free_symbols & {s for row in model.x for s in row} for gi in g):
        raise NotApplicable("∇f_i − A_i x_i depends on x: the gradient is not A_i x_i + g_i(t)")
    S = sum(A, sp.zeros(m, m))
    xs = -S.inv() * sum(g, sp.zeros(m, 1))
    G = sum_grad(model)
    sol = sp.solve(list(G), list(model.x[0]), dict=True)
    if len(sol) != 1:
        raise NotApplicable("Σ∇f_j = 0 is not uniquely solvable for x_1")
    centre = (S.inv() * sum((A[i] * model.xvec(i) for i in range(N)), sp.zeros(m, 1))).xreplace(sol[0])
    at_xs = sum((model.grad[i].xreplace({model.x[i][k]: xs[k] for k in range(m)})
                 for i in range(N)), sp.zeros(m, 1))
    return sp.ImmutableMatrix(list(centre) + list(at_xs)), sp.ImmutableMatrix(list(xs) + [0] * m)


def true_Wdot(model, **v):
    return _cached(model, ("law_Wdot", _opts(v)), lambda: sum(
        dot(model.s(i), u_law(model, i, **v)) for i in range(model.N)))


@builder("law.Wdot_closed_loop")
def b_law_Wdot_loop(model, **v):
    """Ẇ = ΣᵢΣⱼ∂V_ij/∂x_iᵀ ẋ_i along the law: −αΣs_iᵀW_is_i − Σβ_is_iᵀW_iσ_i + Σs_iᵀφ_i."""
    _need_single(model)
    rhs = sum((dot(model.s(i), swarm_term(model, i, **v)) + dot(model.s(i), model.phi_single[i])
               for i in range(model.N)), sp.S.Zero)
    lhs = sum((dot(model.gradV(i, j, i), u_law(model, i, **v)) for i in range(model.N)
               for j in range(model.N) if j != i), sp.S.Zero)
    return Built(lhs, rhs, fix=_adaptive_fix(model, v))


def _line_proposal(model, v, alpha0=True):
    """Agents on a line with spacing h in (d/2, d) (the pairwise signs cancel), α = 0 and
    φ_i,k = sgn(s_i,k) (Hölder tight), the gain at its bound: generic model only."""
    def prop(rng):
        if model.source != "generic":
            return None
        p = random_point(model, rng)
        d = model.potential.d
        h = d * sp.Rational(rng.choice([9, 8, 7, 6]), 10)
        for i in range(model.N):
            for kk in range(model.m):
                p.sym[model.x[i][kk]] = i * h if kk == 0 else sp.Integer(0)
        if alpha0:
            p.sym[ALPHA] = sp.Integer(0)
        sig = p.sym[SIGMA]
        k = sp.Rational(rng.choice([1, 2, 3]), 2)
        for i in range(model.N):
            s_val = evaluate(model.s(i), model, p)
            for kk in range(model.m):
                p.gvals[(i, kk, 0)] = -sig * p.sym[model.x[i][kk]]
                p.gvals[(i, kk, 1)] = -sig * k * sp.sign(sp.N(s_val[kk], 30))
        p.sym[BETA] = k * model.m
        if v.get("edge_gains"):          # every β_ij at β*: W_a's extra terms vanish
            p.sym[BETA_STAR] = k * model.m
            for i in range(model.N):
                for j in range(i + 1, model.N):
                    p.sym[edge_beta(i, j)] = k * model.m
        return p
    return prop


@builder("law.Wdot_bound")
def b_law_Wdot_bound(model, **v):
    """The printed bound Ẇ ≤ Σ‖s_i‖₁(‖φ_i‖₁ − β) for the law's closed loop."""
    _need_single(model)
    rhs = sum((norm1(model.s(i)) * (norm1(model.phi_single[i]) - model.beta)
               for i in range(model.N)), sp.S.Zero)
    return Built(true_Wdot(model, **v), rhs, "<=", fix=_adaptive_fix(model, v),
                 proposals=(_line_proposal(model, v),))


@builder("law.Wdot_negative")
def b_law_Wdot_negative(model, **v):
    """β ≥ ‖φ_i‖₁ ∀i and α ≥ 0 ⇒ Ẇ ≤ 0 along the law's closed loop."""
    _need_single(model)
    hyps = tuple(model.beta - norm1(model.phi_single[i]) for i in range(model.N)) + (model.alpha,)
    return Built(true_Wdot(model, **v), sp.S.Zero, "<=", hyps=hyps,
                 fix=_adaptive_fix(model, v), proposals=(_line_proposal(model, v),))


def gap_bound(smooth, eps):
    """κε with |y| − y·sm(y/ε) ≤ κε for all real y, κ the smoothing block's (sat 1/4,
    tanh 1/e; see :func:`b_smooth_gap`)."""
    return smoothing(smooth).kappa * eps


@builder("law.smooth_gap", general=True)
def b_smooth_gap(model, smooth="sat", eps=sp.Rational(1, 20), kappa=None, **_):
    """|y| − y·sm(y/ε) ≤ κε for all y (even in y, so y ≥ 0): the block's gap majorant
    f(y) ≥ y − y·σ(y/ε) (its ``majorant_reason``), whose sup over y ≥ 0 — critical
    points and ends of each piece, and the limit y → ∞ — is compared with κε."""
    block = smoothing(smooth)
    y = Y_NONNEG
    kap = gap_bound(smooth, eps) if kappa is None else kappa * eps
    f = block.gap_majorant.xreplace({EPS: eps})
    top, crit = _sup_nonneg(f, y)
    top = _simplified(top)          # a constant: the relation is evaluated exactly either way
    return Built(top, kap, "<=", note=f"{block.majorant_reason}; sup over y ≥ 0 of the "
                 f"majorant {sp.sstr(f)} is {sp.sstr(top)} (candidates {crit})")


def _sup_nonneg(f, y):
    """(sup of f over y ≥ 0, the candidate points): for each piece of a Piecewise (an
    interval of y given by its condition and the earlier ones), its critical points
    inside, its ends, and the limit at ∞ of the last piece."""
    pieces = f.args if isinstance(f, sp.Piecewise) else ((f, sp.true),)
    vals, cands, lo = [], [], sp.S.Zero
    for expr, cond in pieces:
        hi = sp.oo
        if cond != sp.true:
            rel = cond if isinstance(cond, sp.core.relational.Relational) else None
            if rel is None or rel.lhs != y or not rel.rhs.is_number:
                raise ValueError(f"gap majorant piece condition {cond} is not y < c")
            hi = rel.rhs
        crit = [c for c in sp.solve(sp.diff(expr, y), y) if c.is_real and lo <= c <= hi]
        ends = [lo] + ([hi] if hi != sp.oo else [])
        for c in crit + ends:
            vals.append(expr.subs(y, c))
            cands.append(c)
        if hi == sp.oo:
            vals.append(sp.limit(expr, y, sp.oo))
            cands.append(sp.oo)
            break
        lo = hi
    return sp.Max(*vals), cands


def _simplified(e):
    return guard.simplify(e, fallback=keep(e))


@builder("law.Wdot_bound_layer")
def b_law_Wdot_bound_layer(model, **v):
    """Boundary layer, paper placement: Ẇ ≤ Σ‖s_i‖₁(‖φ_i‖₁ − β) + βNmκε (termwise
    y·sm(y/ε) ≥ |y| − κε, Hölder): Ẇ ≤ 0 outside the layer only."""
    _need_single(model)
    smooth, eps = v["smooth"], v["eps"]
    kap = gap_bound(smooth, eps)
    N, m = model.N, model.m
    rhs = sum((norm1(model.s(i)) * (norm1(model.phi_single[i]) - model.beta) for i in range(N)),
              sp.S.Zero) + model.beta * N * m * kap
    terms = []
    if v.get("site") == "sum" and not v.get("weighted") and not v.get("edge_gains"):
        for i in range(N):
            s, phi = model.s(i), model.phi_single[i]
            terms.append((model.alpha * norm2sq(s), "α ≥ 0"))
            for k in range(m):
                terms.append((model.beta * (s[k] * sm(s[k], smooth, eps) - sp.Abs(s[k]) + kap),
                              "y·sm(y/ε) ≥ |y| − κε (law.smooth_gap), β ≥ 0"))
            terms.append((norm1(s) * sp.Max(*[sp.Abs(e) for e in phi]) - dot(s, phi)
                          if m > 1 else norm1(s) * sp.Abs(phi[0]) - dot(s, phi),
                          "Hölder sᵀφ ≤ ‖s‖₁‖φ‖_∞"))
            if m > 1:
                terms.append((norm1(s) * (norm1(phi) - sp.Max(*[sp.Abs(e) for e in phi])),
                              "‖φ‖_∞ ≤ ‖φ‖₁"))
    return Built(true_Wdot(model, **v), rhs, "<=", certificate=tuple(terms),
                 proposals=(_line_proposal(model, v),))


# ---------------------------------------------------------------------------
# adaptive (pairwise, a gain per edge): W_a = W + Σ_{i<j}(β_ij − β*)²/(2γ)
# ---------------------------------------------------------------------------

def adaptive_Wa_dot(model, **v):
    """d/dt[W + Σ_{i<j}(β_ij − β*)²/(2γ)] with β̇_ij = γ‖∂V_ij/∂x_i‖₁:
    Ẇ + Σ_{i<j}(β_ij − β*)‖∂V_ij/∂x_i‖₁ (γ cancels)."""
    _need_edges(v.get("site"), True)
    return true_Wdot(model, **v) + sum(
        ((edge_beta(i, j) - BETA_STAR) * edge_rate(model, i, j)
         for i in range(model.N) for j in range(i + 1, model.N)), sp.S.Zero)


@builder("law.adaptive_Vdot")
def b_adaptive_Vdot(model, **v):
    """The printed bound with β* for W_a: Ẇ_a ≤ Σ‖s_i‖₁(‖φ_i‖₁ − β*).  The diagonal terms
    −Σ_iΣ_j β_ij ∂V_ijᵀsgn(∂V_ij) = −2Σ_{i<j}β_ij‖∂V_ij‖₁ dominate the adaptation terms,
    but the cross terms −β_ij ∂V_ikᵀsgn(∂V_ij), k ≠ j, of s_iᵀσ_i are not signed (as
    at fixed β, law.Wdot_bound)."""
    _need_single(model)
    if not v.get("edge_gains"):
        raise NotApplicable("the augmented function is for law 'adaptive'")
    rhs = sum((norm1(model.s(i)) * (norm1(model.phi_single[i]) - BETA_STAR)
               for i in range(model.N)), sp.S.Zero)
    return Built(adaptive_Wa_dot(model, **v), rhs, "<=", fix=_adaptive_fix(model, v),
                 proposals=(_line_proposal(model, v),))


@builder("law.adaptive_negative")
def b_adaptive_negative(model, **v):
    """β* ≥ ‖φ_i‖₁ ∀i and α ≥ 0 ⇒ Ẇ_a ≤ 0 along the law's closed loop (the step the
    augmented argument needs; checked directly, not through the bound)."""
    _need_single(model)
    if not v.get("edge_gains"):
        raise NotApplicable("the augmented function is for law 'adaptive'")
    hyps = tuple(BETA_STAR - norm1(model.phi_single[i]) for i in range(model.N)) + (model.alpha,)
    return Built(adaptive_Wa_dot(model, **v), sp.S.Zero, "<=", hyps=hyps,
                 fix=_adaptive_fix(model, v), proposals=(_line_proposal(model, v),))


@builder("law.adaptive_bounded")
def b_adaptive_bounded(model, **v):
    """W_a − W = Σ_{i<j}(β_ij − β*)²/(2γ) ≥ 0: with W ≥ 0 and Ẇ_a ≤ 0, W ≤ W_a(0) (so
    V_ij ∈ L∞ as in Theorem theoremswarm) and (β_ij − β*)² ≤ 2γW_a(0) (every β_ij
    bounded)."""
    pairs = [(i, j) for i in range(model.N) for j in range(i + 1, model.N)]
    extra = sum(((edge_beta(i, j) - BETA_STAR) ** 2 / (2 * GAMMA) for i, j in pairs), sp.S.Zero)
    terms = tuple(((edge_beta(i, j) - BETA_STAR) ** 2 / (2 * GAMMA), "square / (2γ), γ > 0")
                  for i, j in pairs)
    return Built(sp.S.Zero, extra, "<=", certificate=terms)
