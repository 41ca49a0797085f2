"""Proofs per law (issue 12): the claims of Theorem ``theoremswarm`` (single
integrator) and Theorem ``theoremswarmdouble`` re-derived for the closed loop of the
spec's own control law (:class:`symbolic.law.Law`).

Steps that do not involve u_i keep their claim and id (W, Eq. dwswarmdbl's chain rule,
Lemma 3.1 of caoren12, Eq. rondVijrelation, W1, Eq. local2, the limits of V, ...).
The steps that use the closed loop are re-derived with the law's u_i
(:mod:`.law_steps`) under the same ids where the step plays the same role:

* ``T1.Wdot.loop`` (Ẇ along the loop), ``T1.Wdot.bound`` (the printed bound
  Σ‖s_i‖₁(‖φ_i‖₁ − β)), ``T1.Wdot.neg`` (β ≥ ‖φ_i‖₁ ⇒ Ẇ ≤ 0), ``T1.sum`` (Σẋ_j = Σφ_j),
  ``T1.W1dot.loop`` (Ẇ1 = −τ‖Σ∇f_j‖²).  An inequality not refuted on the spec's own costs
  is also checked on the generic model (the class of costs of the theorem, which meets
  as1, the premise and Definition defswarm); a generic counterexample refutes the step.
* boundary layer (paper placement): ``T1.Wdot.bound.eps`` (Ẇ ≤ Σ‖s_i‖₁(‖φ_i‖₁ − β) +
  βNmκε), ``L.smooth`` (y·sm(y/ε) ≥ |y| − κε) and the open step ``T1.W.ub``.
* adaptive (pairwise: a gain per edge β_ij = β_ji, β̇_ij = γ‖∂V_ij/∂x_i‖₁): ``T1.sum``
  with the per-edge gains (β_ij sm(a_ij) + β_ji sm(a_ji) = 0, Eq. rondVijrelation), and
  the augmented function W_a = W + Σ_{i<j}(β_ij − β*)²/(2γ): ``T1.A.Vdot`` (the printed
  bound with β*), ``T1.A.neg`` (β* ≥ ‖φ_i‖₁ ⇒ Ẇ_a ≤ 0) and ``T1.A.bounded`` in place of
  ``T1.Wdot.bound/neg``.
* weighted: ``TW.H.hessian`` (constant SPD A_i), ``TW.sum`` (ΣA_iẋ_i = ΣA_iφ_i),
  ``TW.W1dot`` and ``TW.xvbound`` (the weighted centre (ΣA_i)⁻¹ΣA_ix_i tracks x*) in place
  of the steps that need H_i = H_j.
* extension: the closed loop (x, z) with ẋ_i = z_i, ż_i = Eq. (uswarm) is the
  double-integrator closed loop with v_i := z_i, so Theorem theoremswarmdouble's claims
  are checked verbatim on the spec's costs (φ_i the double-integrator φ).
* a block whose steps are not re-derived (smoothing or adaptive with extension or on a
  double-integrator spec, weighted on a double integrator) adds ``T2.law`` ("not
  established"), a premise of the steps it changes.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from symbolic import guard

from . import double, law_steps, remarks, single  # noqa: F401  (law_steps: builders)
from .claims import NOT_APPLICABLE, NOT_ESTABLISHED, PROVED, REFUTED, CheckResult, Claim
from .factory import Skipped, claim, custom_claim, generic_ctx
from .law_steps import gap_bound, law_variant

T1 = "theoremswarm"
T2 = "theoremswarmdouble"

_W1_STEPS = ("T1.Hequal", "T1.local2", "T1.W1dot.fromsum", "T1.sumx", "T1.xvoptimal",
             "T1.xvbound", "R1.xstar")
_LOOP_STEPS = ("T1.Wdot.loop", "T1.Wdot.bound", "T1.Wdot.bound.inf", "T1.Wdot.neg", "T1.sum",
               "T1.W1dot.loop")


def law_claims(ctx, law, hypotheses) -> list:
    """The claims for the spec's non-default ``law`` (``hypotheses`` is
    :func:`verify.theory.proofs.engine.hypotheses`)."""
    dyn = ctx.derivation.problem.dynamics
    if law.program(dyn).estimator is not None:     # its own theorem (.estimator)
        from . import estimator
        return estimator.claims(ctx, law)
    if law.program(dyn).kernel == "double":
        out = hypotheses(ctx, T2, "T2") + double.claims(ctx)
        return _double_open(ctx, law, out)
    return _single(ctx, law, hypotheses)


def layer_kappa(law, dynamics: str) -> float | None:
    """κ of the boundary-layer step ``T1.Wdot.bound.eps`` (Ẇ ≤ Σ‖s_i‖₁(‖φ_i‖₁ − β) +
    βNmκε; sat 1/4, tanh 1/e) when the checker derives it for ``law`` on ``dynamics``
    (single integrator, the printed sign placement, smoothed, neither weighted nor
    adaptive), else None (no bound derived).  It bounds a residual on Ẇ, not the
    tracking error."""
    prog = law.program(dynamics)
    if prog.kernel != "single" or prog.sign_site != "sum" or prog.smoothing is None \
            or prog.weighted or prog.edge_gains:
        return None
    return float(gap_bound(law.smoothing, sp.S.One))


def _tag(law) -> str:
    return f"[law {law.label}] "


def _double_open(ctx, law, out):
    """Theorem theoremswarmdouble's claims; the blocks they do not re-derive are open."""
    tag = _tag(law)
    prog = law.program(ctx.derivation.problem.dynamics)
    if prog.internal_velocity:
        out = [replace(c, claim=f"{tag}(v_i := the internal velocity z_i = ẋ_i) {c.claim}")
               if c.id.startswith("T2.") and not c.id.startswith("T2.H.") else c for c in out]
    changed, why = [], []
    if law.smoothing:
        changed += ["T2.cl.beta", "T2.dw.total", "T2.gain"]
        why.append(f"sgn replaced by {law.smoothing}(·/ε), ε = {law.epsilon:g}")
    if prog.edge_gains and law.gamma:
        changed += ["T2.cl.beta", "T2.dw.total", "T2.gain"]
        why.append(f"adaptive per-edge gains β_ij = β_ji (γ = {law.gamma:g}, β̇_ij = "
                   "γ‖v_i − v_j‖₁): the sign terms stay antisymmetric, so by hand Σ_iΣ_j "
                   "β_ij v_iᵀsgn(v_i − v_j) = Σ_{i<j}β_ij‖v_i − v_j‖₁ and W + Σ_{i<j}(β_ij − "
                   "β*)²/(2γ) has the fixed-β* derivative, but the checker does not encode "
                   "these steps")
    if prog.weighted:
        changed += ["T2.cl.all", "T2.sumvdot", "T2.gain"]
        why.append("A_i⁻¹-weighted swarm terms")
    if changed:
        out.append(Claim(T2, "law not re-derived",
                         f"{tag}the steps {', '.join(dict.fromkeys(changed))} for this law's "
                         "closed loop", (), NOT_ESTABLISHED,
                         "not established: the checker re-derives Theorem theoremswarmdouble "
                         "for Eq. (uswarm) with sgn and one β only; this law has "
                         + "; ".join(why) + ". No argument for this law is encoded (open).",
                         None, tuple(dict.fromkeys(changed)), id="T2.law"))
    return out


def _both(ctx, cid, step, text, hyps, bname, v, downstream, reading=""):
    """A law inequality: on the spec, and if not refuted there, on the generic model."""
    c = claim(ctx, cid, T1, step, text, hyps, bname, v, downstream=downstream, reading=reading)
    if c.verdict == REFUTED or ctx.generic:
        return c
    g = claim(generic_ctx(), cid, T1, step, text, hyps, bname, v, downstream=downstream,
              reading=reading)
    if g.verdict != REFUTED:
        return replace(c, evidence=c.evidence + f" | generic model (N ≤ 4, m ≤ 2): {g.verdict}")
    return replace(g, evidence=(f"not refuted on the spec's own costs ({c.verdict}); refuted "
                                f"for the class of costs of Theorem theoremswarm (generic "
                                f"model, which meets as1, the premise and Definition "
                                f"defswarm): {g.evidence}"),
                   reading=(reading + "; " if reading else "") + "generic model",
                   standing=True)


def _single(ctx, law, hypotheses) -> list:
    v = law_variant(law)
    if v["edge_gains"] and not (law.gamma and law.gamma > 0):
        v["edge_gains"] = False          # γ = 0: β_i(t) = β(0) = β, a fixed gain
    tag = _tag(law)
    weighted = v["weighted"]
    skip = set(_LOOP_STEPS) | (set(_W1_STEPS) if weighted else set())
    ctx.skip = skip
    try:
        base = hypotheses(ctx, T1, "T1") + single.claims(ctx) + remarks.claims(ctx, ("single",))
    finally:
        ctx.skip = ()
    rep: dict[str, list] = {k: [] for k in skip}
    rep["T1.Wdot.loop"] = [claim(
        ctx, "T1.Wdot.loop", T1, "Wdot closed loop",
        tag + "Along Eq. (single) with the law: Ẇ = −αΣs_iᵀW_is_i − Σβ_is_iᵀW_iσ_i + Σs_iᵀφ_i "
              "(σ_i the law's sign terms, W_i = I or A_i⁻¹)",
        ("law",), "law.Wdot_closed_loop", v, downstream=("T1.Wdot.bound",))]
    if v["edge_gains"]:
        wa = "W_a = W + Σ_{i<j}(β_ij − β*)²/(2γ) (β̇_ij = γ‖∂V_ij/∂x_i‖₁, β_ij = β_ji)"
        rep["T1.Wdot.bound"] = [_both(
            ctx, "T1.A.Vdot", "adaptive: Wa dot bound",
            tag + wa + ": Ẇ_a = Ẇ + Σ_{i<j}(β_ij − β*)‖∂V_ij/∂x_i‖₁ ≤ Σᵢ‖s_i‖₁(‖φ_i‖₁ − β*) "
                  "(β* a constant, unknown to the agents)",
            ("alpha>=0",), "law.adaptive_Vdot", v, ("T1.A.neg",))]
        rep["T1.Wdot.neg"] = [
            _both(ctx, "T1.A.neg", "adaptive: Wa dot <= 0",
                  tag + "If some β* ≥ ‖φ_i‖₁ for all i along the trajectories, Ẇ_a ≤ 0 "
                        "(" + wa + ")",
                  ("gain: β* exists", "alpha>=0"), "law.adaptive_negative", v,
                  ("T1.A.bounded",), reading="non-strict: Ẇ_a ≤ 0, what the proof uses next"),
            claim(ctx, "T1.A.bounded", T1, "adaptive: W, beta_ij bounded",
                  tag + "W_a − W = Σ_{i<j}(β_ij − β*)²/(2γ) ≥ 0, so with Ẇ_a ≤ 0: W ≤ W_a(0) "
                        "(V_ij ∈ L∞) and every β_ij stays bounded",
                  ("gamma>0",), "law.adaptive_bounded", v, downstream=("T1.W.Linf",))]
    else:
        rep["T1.Wdot.bound"] = [_both(
            ctx, "T1.Wdot.bound", "Wdot bound",
            tag + "The printed bound for this law: Ẇ ≤ Σᵢ‖s_i‖₁(‖φ_i‖₁ − β)", ("alpha>=0",),
            "law.Wdot_bound", v, ("T1.Wdot.neg",))]
        rep["T1.Wdot.neg"] = [_both(
            ctx, "T1.Wdot.neg", "Wdot negative",
            tag + "If β ≥ ‖φ_i‖₁ ∀i then Ẇ ≤ 0 along this law's closed loop",
            ("gain-single", "alpha>=0"), "law.Wdot_negative", v, ("T1.W.Linf",),
            reading="non-strict: Ẇ ≤ 0, what the proof uses next")]
        if layer_kappa(law, "single") is not None:
            rep["T1.Wdot.bound"] += _layer(ctx, law, v, tag)
    if weighted:
        rep["T1.sum"] = [_hessian_claim(ctx),
                         claim(ctx, "TW.sum", T1, "weighted sum of closed loop",
                               tag + "Σ_i A_i ẋ_i = Σ_i A_i φ_i (A_i⁻¹-weighted swarm terms, "
                                     "summed with weights A_i)", ("rondVijrelation",),
                               "law.sum_closed_loop", v, downstream=("TW.W1dot",))]
        rep["T1.W1dot.loop"] = [claim(
            ctx, "TW.W1dot", T1, "W1dot (weighted)",
            tag + "Ẇ1 = (Σ∇f_j)ᵀ(ΣA_jẋ_j + Σ∂∇f_j/∂t) = −τ‖Σ∇f_j‖² along the law "
                  "(no H_i = H_j needed)", ("constant A_i",), "law.W1dot_closed_loop", v,
            downstream=("T1.W1.conv",))]
        rep["T1.xvbound"] = [claim(
            ctx, "TW.xvbound", T1, "weighted centre",
            tag + "On Σ∇f_j = 0: (ΣA_j)⁻¹ΣA_jx_j = x* = −(ΣA_j)⁻¹Σg_j, and Σ∇f_j(x*, t) = 0 "
                  "(the weighted centre tracks x*)", ("constant A_i", "W1 -> 0"),
            "law.weighted_centre", v)]
    else:
        rep["T1.sum"] = [claim(
            ctx, "T1.sum", T1, "sum of closed loop",
            tag + "Summing Eq. (single) with the law over i: Σⱼẋ_j = Σⱼφ_j, i.e. "
                  "Σᵢ(−αs_i − σ_i) = 0 (σ_i the law's β-weighted sign terms; adaptive: "
                  "Σ_j β_ij sm(∂V_ij/∂x_i) with β_ij = β_ji)", ("rondVijrelation",), "law.sum_closed_loop", v,
            downstream=("T1.W1dot.loop", "T1.W1.conv", "T1.xvbound", "R1.xstar"))]
        rep["T1.W1dot.loop"] = [claim(
            ctx, "T1.W1dot.loop", T1, "W1dot",
            tag + "Along Eq. (single) with the law: Ẇ1 = −τ(Σⱼ∇f_j)ᵀ(Σⱼ∇f_j)",
            ("premise", "law"), "law.W1dot_closed_loop", v,
            downstream=("T1.W1.conv", "T1.xvbound"))]
    out = []
    for c in base:
        if isinstance(c, Skipped):
            out += rep.get(c.id, [])
        elif c.id == "T1.H.gain" and v["edge_gains"]:
            out.append(replace(c, claim="there is a constant β* ≥ ‖φ_i(x_i, t)‖₁ for all agents "
                                        "along the trajectories (adaptive: β* need not be known)",
                               step="gain (adaptive: β* exists)"))
        else:
            out.append(c)
    return out


def _layer(ctx, law, v, tag):
    kap = gap_bound(v["smooth"], v["eps"])
    N, m = ctx.derivation.problem.N, ctx.derivation.problem.m
    gap = claim(ctx, "L.smooth", T1, "boundary-layer gap",
                tag + f"|y| − y·{v['smooth']}(y/ε) ≤ κε for all real y (κε = "
                      f"{sp.sstr(kap)} at ε = {sp.sstr(v['eps'])})", (), "law.smooth_gap",
                {"smooth": v["smooth"], "eps": v["eps"]}, downstream=("T1.Wdot.bound.eps",),
                fail={"smooth": v["smooth"], "eps": v["eps"], "kappa": sp.Rational(1, 100)},
                generic_only=True)
    bound = claim(ctx, "T1.Wdot.bound.eps", T1, "Wdot bound (boundary layer)",
                  tag + "Ẇ ≤ Σᵢ‖s_i‖₁(‖φ_i‖₁ − β) + βNmκε: with β ≥ ‖φ_i‖₁, Ẇ ≤ βNmκε "
                        f"= {sp.sstr(guard.nsimplify(kap * N * m, fallback=kap * N * m))}·β, "
                        "and Ẇ ≤ 0 wherever "
                        "Σ‖s_i‖₁(β − ‖φ_i‖₁) ≥ βNmκε (outside the layer)",
                  ("alpha>=0", "L.smooth"), "law.Wdot_bound_layer", v, downstream=("T1.W.ub",))
    ub = Claim(T1, "ultimate boundedness (boundary layer)",
               tag + "W (hence every V_ij) stays bounded for all t: ultimate boundedness with an "
                     "O(ε) residual", (), NOT_ESTABLISHED,
               "not established (open): the layer bound gives Ẇ ≤ βNmκε only, and the set "
               "{Σ‖s_i‖₁(β − ‖φ_i‖₁) < βNmκε} where Ẇ may be positive is not contained in a "
               "sublevel set of W (s_i = 0 at configurations of every energy level), so it "
               "yields W(t) ≤ W(0) + βNmκε·t on finite horizons only; an ultimate bound needs "
               "a radially unbounded link between W and Σ‖s_i‖₁ that is not available",
               None, ("T1.W.Linf",), id="T1.W.ub")
    return [gap, bound, ub]


def _hessian_claim(ctx):
    w = getattr(ctx.derivation, "weights", None)
    if w is None:
        res = CheckResult(NOT_APPLICABLE, "not applicable: the derivation has no constant "
                                          "Hessians A_i")
    else:
        res = CheckResult(PROVED, "exact: " + "; ".join(
            f"A_{i + 1} = {sp.sstr(a)}" for i, a in enumerate(w)) + " (constant, positive "
            "definite: checked by the derivation, symbolic.derive.constant_hessians)",
            scope=f"the spec: all {ctx.derivation.problem.N} agents")
    return custom_claim("TW.H.hessian", T1, "constant Hessians",
                        "∇f_i = A_i x_i + g_i(t) with A_i constant and positive definite",
                        res, generic=False, spec_test="derive.weights")
