"""``check_proofs``: every step of both proofs (and the Remarks) as checked claims.

>>> claims = check_proofs()                       # generic: N = 2, 3, 4; m = 1, 2
>>> claims = check_proofs(derive(load_spec(...)))  # the user's own costs, gains, potential

Without a derivation every claim is checked on the generic model (undefined g_i(t),
symbolic σ, α, β, τ, an undefined radial potential).  With a derivation the claims of
the theorem that matches the spec's dynamics (and of its Remarks) are checked on the
spec's own costs, gains and potential, for its own N and m; statements about classes
of functions (elementary inequalities, the examples of the Remarks) stay generic and
say so.  Steps that need ∇f_i = σx_i + g_i(t) are "not applicable" when the spec's
costs are not of that form.
"""

from __future__ import annotations

import time
from dataclasses import replace

import sympy as sp

from symbolic import guard

from . import double, remarks, single
from .symbols import DEFAULT_D, DEFAULT_R, RVAR, T
from .matrices import norm1
from .graphs import Graph
from .model import default_potential, _rational
from .points import Point, positive
from .checks import BUILDERS, Built, Ctx, NotApplicable, builder, run_check
from symbolic.defswarm import SAMPLES as _DEF_SAMPLES, items as defswarm_items
from symbolic.defswarm import summary as defswarm_summary
from symbolic.defswarm import MAX_SPACINGS, per_spacing
from symbolic.potential import PotentialTerms, barrier, potential_terms

from .bounded import keep, run_bounded, stopped_text
from .index import premise_by_index
from .claims import (ASSUMED, MIN_SAMPLES, NOT_ESTABLISHED, NUMERICAL, PROVED, REFUTED,
                     CheckResult, Claim)
from .status import propagate


def defswarm_samples() -> int:
    return _DEF_SAMPLES - 1
from .factory import TESTS, assumed_claim, claim, custom_claim, generic_ctx  # noqa: F401  (TESTS: for tests)

# ---------------------------------------------------------------------------
# hypotheses on a user's spec
# ---------------------------------------------------------------------------


#: the scope of Lemma eigvalue's verdict: a general argument resting on a cited theorem
EIGVALUE_SCOPE = "general, citing the spectral theorem (Courant–Fischer)"
EIGVALUE_NOTE = (" | the argument: L is real symmetric with L ⪰ 0 and L1 = 0 (L.laplacian, "
                 "edge by edge, every graph); the spectral theorem for real symmetric matrices "
                 "(cited, not encoded: the Courant–Fischer characterisation, cite eig1) gives "
                 "an orthonormal eigenbasis with u_1 = 1/√N; in it xᵀLx − λ₂xᵀx = "
                 "Σ_{k≥2}(λ_k − λ₂)c_k² ≥ 0 for x ⟂ 1 (checked above, one-index terms, every N), "
                 "with equality at x = u_2")


@builder("hyp.gradzero")
def b_gradzero(model, sign=1, **_):
    """Lemma lem-intro-gradzero applies: the team cost Σf_j(x, t) is strictly convex
    (leading minors of ΣH_j(x, t) > 0), so Σ∇f_j(x*) = 0 characterises the minimiser."""
    H = sign * sum(model.hessian, sp.zeros(model.m, model.m))
    dets = [H[:k, :k].det() for k in range(1, model.m + 1)]
    minors = sp.ImmutableMatrix([guard.factor(d, fallback=keep(d)) for d in dets])
    return Built(sp.S.Zero, minors, "<", symbolic=False)


def _box_proposal(model):
    """Points at the corners of the spec's check region |x_k| ≤ x_box, t ∈ [0, t_end]."""
    box, t_end = model.box

    def prop(rng):
        p = Point()
        for i in range(model.N):
            for k in range(model.m):
                p.sym[model.x[i][k]] = box * rng.choice([-1, 1])
        p.sym[T] = sp.Rational(rng.randint(0, 20), 20) * t_end
        return p
    return prop


@builder("hyp.gain_single")
def b_gain_single(model, **_):
    """β ≥ ‖φ_i(x, t)‖₁ for every agent (Theorem theoremswarm)."""
    if model.tau is None:
        raise NotApplicable("single-integrator gain condition")
    norms = sp.ImmutableMatrix([norm for norm in (norm1(model.phi_single[i])
                                                  for i in range(model.N))])
    props = (_box_proposal(model),) if model.box is not None else ()
    return Built(norms, sp.ImmutableMatrix([model.beta] * model.N), "<=", symbolic=False,
                 proposals=props)


def default_potential_terms():
    """The default barrier (docs/design.md) as :class:`symbolic.potential.PotentialTerms`."""
    Vi, dVi, Vo, dVo = barrier(DEFAULT_R, DEFAULT_D, RVAR)
    return PotentialTerms(RVAR, (), DEFAULT_R, DEFAULT_D, Vi, dVi, Vo, dVo, "barrier")


def check_defswarm(potential_terms, V=None, R=None, d=None) -> CheckResult:
    """Definition defswarm, item by item for initial and non-initial pairs: the items of
    :func:`symbolic.defswarm.items`, the same computation as the assumption table.
    Refuted only by an item of the definition *as printed*, read literally: item 1's
    "a unique minimum at d" is the unique global minimum (V(r) > V(d) for r ≠ d; a second,
    higher local minimum is allowed), the stricter "V monotone on each side of d" is
    stated in the item's detail and never refutes; V → ∞ as r → R− (which the
    connectivity step needs) is reported, not required."""
    if potential_terms is None:      # a bare V(r): used for both pair classes
        dV = sp.diff(V, RVAR)
        potential_terms = PotentialTerms(RVAR, (), R, d, V, dV, V, dV, "given")
    its = defswarm_items(potential_terms)
    holds, text = defswarm_summary(its)
    listing = "; ".join(f"{i.pair} {i.item}: {'holds' if i.holds else 'FAILS' if i.holds is False else 'undecided'} "
                        f"({i.method}: {i.detail})" for i in its)
    if holds is False:
        return CheckResult(REFUTED, f"refuted (definition as printed): {text} | items: {listing}")
    if holds is None:
        n = defswarm_samples()
        # sampling decides item 1 only: an item left open (budget) or a limit SymPy
        # could not compute is not established, whatever was sampled
        unsampled = [i for i in its if i.printed and i.holds is None and i.method != "sampled"]
        if unsampled:
            return CheckResult(NOT_ESTABLISHED, f"{text} | items: {listing}")
        if n >= MIN_SAMPLES:
            return CheckResult(NUMERICAL, f"not decided exactly: {text} ({n} exact sample points) "
                                          f"| items: {listing}", scope="sampled")
        return CheckResult(NOT_ESTABLISHED, f"{text} | items: {listing}")
    return CheckResult(PROVED, f"{text} (exact: Sturm root counts and SymPy limits) | items: "
                               f"{listing}", scope="the spec's potential, both pair classes")


def per_spacing_check(derivation, check) -> CheckResult:
    """``check(potential_terms)`` for the spec's potential at each distinct d_ij (V_ij
    depends on the pair only through d_ij; one call for a scalar spacing).  Refuted if
    refuted for one d_ij (naming its pairs); proved only if proved for every d_ij (at
    most :data:`symbolic.defswarm.MAX_SPACINGS` values are checked: more leave it not
    established); otherwise the weakest of the results."""
    p = derivation.problem
    if p.swarm.uniform:
        return check(derivation.potential)
    groups = per_spacing(p, limit=0)
    results = []
    for k, g in enumerate(groups):
        if k >= MAX_SPACINGS:
            n = sum(len(h.pairs) for h in groups[k:])
            return CheckResult(NOT_ESTABLISHED, f"not established: checked the first "
                                                f"{MAX_SPACINGS} distinct d_ij only; "
                                                f"{len(groups) - k} more ({n} pairs, from d_ij "
                                                f"= {g.d:g}) not checked")
        res = check(potential_terms(p, g.d))
        if res.verdict == REFUTED:
            return CheckResult(REFUTED, f"refuted for d_ij = {g.d:g} ({g.who}): {res.evidence}",
                               res.counterexample)
        results.append((g, res))
    order = (PROVED, NUMERICAL, ASSUMED, NOT_ESTABLISHED)
    worst = max((r.verdict for _, r in results),
                key=lambda v: order.index(v) if v in order else len(order))
    text = "; ".join(f"d_ij = {g.d:g} ({g.who}): {r.evidence}" for g, r in results)
    scope = next((r.scope for _, r in results if r.verdict == worst), "")
    return CheckResult(worst, f"each of the {len(results)} distinct d_ij: {text}", scope=scope)


def check_G0(problem) -> CheckResult:
    """G(0) connected, from the spec's initial positions (‖x_i − x_j‖ < R)."""
    pos = problem.simulation.positions
    if pos is None:
        return CheckResult(ASSUMED, "the spec gives no initial positions (random ones are drawn "
                                    "by the simulation), so G(0) connectivity is not checked here")
    R = _rational(problem.swarm.R)
    P = [[_rational(c) for c in row] for row in pos]
    edges = tuple((i, j) for i in range(len(P)) for j in range(i + 1, len(P))
                  if sum((a - b) ** 2 for a, b in zip(P[i], P[j])) < R * R)
    G = Graph(len(P), edges)
    if G.connected():
        return CheckResult(PROVED, f"G(0) connected: edges {G.label()} (exact distances < R = {R})")
    return CheckResult(REFUTED, f"G(0) is not connected: edges {G.label()} (R = {R})")


def check_neighbour_sums(potential_terms) -> CheckResult:
    """Σ_{j∈N_i} ∂V_ij/∂x_i = Σ_j ∂V_ij/∂x_i: a pair that is not a neighbour
    (‖x_i − x_j‖ ≥ R) contributes ∂V_ij/∂x_i = 0 — the spec's gradient for non-initial
    pairs must vanish at r = R and beyond (initial pairs stay within R)."""
    pt = potential_terms
    grad = pt.grad(False)
    vals = []
    for dist in (pt.R, 2 * pt.R):
        at = {s: 0 for s in pt.rel}
        at[pt.rel[0]] = dist
        # a decision (= 0 or not): no fallback, Undecided makes the check not established
        vals += [guard.simplify(e.xreplace(at)) for e in grad]
    jump = pt.dV_other.subs(pt.r, pt.R)
    jump = guard.simplify(jump, fallback=keep(jump))          # shown in the evidence only
    if all(v == 0 for v in vals):
        extra = "" if jump == 0 else (f" (but ∂V/∂r → {jump} as r → R−: the potential of "
                                      "non-initial pairs is not differentiable at R, see defswarm)")
        return CheckResult(PROVED, "the spec's gradient for non-initial pairs is 0 at r = R and "
                                   "beyond (exact), so the sum over N_i equals the sum over all j"
                                   + extra)
    return CheckResult(REFUTED, f"the spec's gradient for non-initial pairs at r = R, 2R is {vals}")


def bounded_result(check, *args, op: str) -> CheckResult:
    """``check(*args)`` (a :class:`CheckResult`) under :mod:`symbolic.guard`: "not
    established (budget: ...)" / "(size: ...)" when it is stopped or undecided."""
    if guard.exhausted():
        return CheckResult(NOT_ESTABLISHED, stopped_text(guard.Unknown(op, "command budget "
                                                                          "exhausted"),
                                                         "before this check started"))
    res = run_bounded(check, *args, op=op)
    if isinstance(res, guard.Unknown):
        return CheckResult(NOT_ESTABLISHED, stopped_text(res))
    return res


def as1_result(report) -> CheckResult:
    """Assumption as1 from the assumption table (one computation): proved only with a
    uniform modulus μ > 0 for all x, t (constant Hessians, exact; or certified for all x,
    t by symbolic.convexity.uniform_modulus — the table says "holds" only then); refuted where no
    uniform modulus exists; otherwise not established (a modulus certified on the check
    region only does not give as1, which is stated for all x, t)."""
    vs = [v for v in report.verdicts if v.label == "as1"]
    bad = [v for v in vs if v.holds is False]
    if bad:
        return CheckResult(REFUTED, "; ".join(f"agent {v.agent}: {v.detail}" for v in bad[:3]))
    if vs and all(v.holds is True and v.method in ("exact", "certified") for v in vs):
        const = all(v.method == "exact" for v in vs)
        return CheckResult(PROVED, "every agent (each distinct Hessian once): " + "; ".join(
            sorted({v.detail for v in vs})[:3]),
            scope="all x, t: constant Hessians" if const else "all x, t: uniform modulus")
    open_ = [v for v in vs if v.holds is not True or v.method not in ("exact", "certified")]
    return CheckResult(NOT_ESTABLISHED, "uniform modulus not established: " + "; ".join(
        f"agent {v.agent}: {v.detail}" for v in open_[:3]))


def xstar_result(report) -> CheckResult:
    """x* exists (Lemma lem-intro-gradzero), from the assumption table."""
    v = next((v for v in report.verdicts if v.label == "x*-exists"), None)
    if v is None:
        return CheckResult(NOT_ESTABLISHED, "existence of x* not checked")
    verdict = {True: PROVED, False: REFUTED, None: NOT_ESTABLISHED}[v.holds]
    return CheckResult(verdict, f"{v.method}: {v.detail}",
                       scope="all t" if v.holds else "")


# ---------------------------------------------------------------------------
# hypotheses block
# ---------------------------------------------------------------------------

def hypotheses(ctx: Ctx, theorem: str, prefix: str) -> list[Claim]:
    out = []
    gen = ctx.generic
    if gen:
        out.append(claim(ctx, f"{prefix}.H.as1", theorem, "as1",
                         "Assumption as1: each f_i is strongly convex and C² in x (H_i ≥ μI)", (),
                         "hyp.as1", {}, assumed=True, spec_only=True))
    else:
        out.append(custom_claim(f"{prefix}.H.as1", theorem, "as1",
                                "Assumption as1: each f_i is μ-strongly convex and C² in x for all "
                                "x, t (a certified uniform modulus μ > 0)",
                                as1_result(ctx.assumptions), generic=False,
                                spec_test="assumptions.as1"))
    out.append(claim(ctx, f"{prefix}.H.premise", theorem, "premise",
                     "∇f_i(x_i, t) = σx_i + g_i(t) for every agent (one σ > 0)", (),
                     "hyp.premise", {}, assumed=True, fail={"sigma_per_agent": True},
                     index=premise_by_index))
    if gen:
        out.append(claim(ctx, f"{prefix}.H.gradzero", theorem, "lem-intro-gradzero",
                         "Lemma lem-intro-gradzero applies to the team cost Σf_j (strictly convex: "
                         "ΣH_j > 0), so x* is the unique point with Σ∇f_j(x*, t) = 0", ("as1",),
                         "hyp.gradzero", {}, assumed=True, fail={"sign": -1}))
    else:
        out.append(custom_claim(f"{prefix}.H.gradzero", theorem, "lem-intro-gradzero",
                                "x*(t) exists: the team cost Σf_j(·, t) has a (unique) minimiser, "
                                "characterised by Σ∇f_j(x*, t) = 0 (Lemma lem-intro-gradzero)",
                                xstar_result(ctx.assumptions), generic=False,
                                spec_test="assumptions.x*-exists"))
    prob = None if gen else ctx.derivation.problem
    out.append(custom_claim(f"{prefix}.H.G0", theorem, "G0-connected",
                            "The graph G(0) is connected",
                            CheckResult(ASSUMED, "") if gen
                            else bounded_result(check_G0, prob, op="G(0)"), generic=gen,
                            spec_test="check_G0"))
    out.append(custom_claim(
        f"{prefix}.H.defswarm", theorem, "defswarm",
        "The potential meets Definition defswarm (V ≥ 0, V_ij = V_ji radial with a unique "
        "(global) minimum at d, V → ∞ as r → 0, V_ii = c, item 4)",
        bounded_result(check_defswarm, default_potential_terms(), op="defswarm") if gen
        else bounded_result(per_spacing_check, ctx.derivation, check_defswarm, op="defswarm"),
        generic=gen,
        spec_test="check_defswarm"))
    out.append(custom_claim(
        f"{prefix}.H.nbrsums", theorem, "defswarm item 4 (sums over N_i)",
        "Σ_{j∈N_i} ∂V_ij/∂x_i = Σ_{j=1}^N ∂V_ij/∂x_i (the proof's sums over all j)",
        CheckResult(ASSUMED, "follows from Definition defswarm item 4") if gen
        else bounded_result(per_spacing_check, ctx.derivation, check_neighbour_sums,
                            op="neighbour sums"), generic=gen,
        spec_test="check_neighbour_sums"))
    out.append(assumed_claim(f"{prefix}.H.solutions", theorem, "solutions",
                             "Solutions of the discontinuous (sgn) closed loop exist and the "
                             "Lyapunov arguments apply to them (e.g. Filippov solutions)",
                             "not discussed in the paper; assumed"))
    if theorem == "theoremswarm":
        if gen:
            out.append(custom_claim(f"{prefix}.H.gain", theorem, "gain-single",
                                    "α ≥ 0 and β ≥ ‖φ_i‖₁ for all i (along the trajectories)",
                                    CheckResult(ASSUMED, ""), generic=True,
                                    spec_test="hyp.gain_single"))
        else:
            res = run_check(ctx, "hyp.gain_single", {})
            box = (f"over the box |x_k| ≤ {prob.checks.x_box:g}, 0 ≤ t ≤ "
                   f"{prob.simulation.t_end:g}: {res.verdict}"
                   + (f" ({res.counterexample.to_text()})" if res.counterexample else ""))
            out.append(Claim(theorem, "gain-single",
                             "α ≥ 0 and β ≥ ‖φ_i(x, t)‖₁ for all agents along the trajectories",
                             (), NOT_ESTABLISHED,
                             "not established without a simulated run or a certificate over "
                             "a region the trajectories provably stay in; " + box, None, (),
                             id=f"{prefix}.H.gain", checker="hyp.gain_single"))
    else:
        if gen:
            out.append(assumed_claim(f"{prefix}.H.gain", theorem, "gain-double",
                                     "α > 0 and β ≥ ‖(Π⊗I_m)Φ‖₂/√λ₂(L) (along the trajectories)",
                                     "hypothesis of the theorem"))
        else:
            out.append(Claim(theorem, "gain-double",
                             "α > 0 and β ≥ ‖(Π⊗I_m)Φ‖₂/√λ₂(L) along the trajectories", (),
                             NOT_ESTABLISHED, "not established without a simulated run or a "
                             "certificate (see the gain report)", None, (), id=f"{prefix}.H.gain",
                             checker="gains"))
        out.append(claim(ctx, "L.laplacian", theorem, "eigvalue (Laplacian)",
                         "xᵀLx = Σ_{(i,j) ∈ E}(x_i − x_j)², L1 = 0, L = Lᵀ for the Laplacian of "
                         "any graph (so L ⪰ 0, eigenvalue 0 at 1)", (), "lemma.laplacian", {},
                         fail={"rhs_sign": 1},
                         generic_only=True))
        lem = claim(ctx, f"{prefix}.H.eigvalue", theorem, "eigvalue",
                    "Lemma eigvalue: λ₂ = min over x ⟂ 1 of xᵀLx/xᵀx (xᵀLx ≥ λ₂xᵀx for x ⟂ 1, "
                    "equality at the Fiedler vector)", ("L.laplacian",), "lemma.eigvalue", {},
                    fail={"lam": "lambdaN"}, fail_cases=((3, 1),), generic_only=True)
        if lem.verdict == PROVED:
            lem = replace(lem, scope=EIGVALUE_SCOPE, evidence=lem.evidence + EIGVALUE_NOTE)
        out.append(lem)
        out.append(assumed_claim(f"{prefix}.H.barbalat", theorem, "Barbalat",
                                 "Barbalat's lemma gives e_V → 0 (needs ė_V bounded: Φ bounded and "
                                 "∂V_ij/∂x_i bounded along the trajectory, i.e. r_ij in a compact "
                                 "subset of (0, R) — which needs V → ∞ at r → R, see connectivity)",
                                 "assumed (uniform continuity of ‖e_V‖² is not shown in the paper)"))
    return out


# ---------------------------------------------------------------------------
# the entry point
# ---------------------------------------------------------------------------

def check_proofs(derivation=None, assumptions=None, deadline: float | None = None,
                 progress=None) -> tuple[Claim, ...]:
    """Every step of Theorems theoremswarm and theoremswarmdouble and of the Remarks, as
    checked :class:`~verify.theory.proofs.claims.Claim` objects in proof order, each with
    its propagated ``status`` (:func:`verify.theory.proofs.status.propagate`).

    ``assumptions``: the spec's :class:`symbolic.assumptions.AssumptionReport` (computed
    if not given) — as1, x* and Definition defswarm come from it, one computation.
    ``deadline`` (time.monotonic()): the command's budget (:func:`symbolic.guard.budget`)
    ends then, in every thread: the running step is stopped and the steps not finished
    by then are "not established (budget: ...)"; the others keep their verdicts."""
    if deadline is None:
        return _check_proofs(derivation, assumptions, None, progress)
    with guard.budget(max(deadline - time.monotonic(), 1e-6)):
        return _check_proofs(derivation, assumptions, deadline, progress)


def _check_proofs(derivation, assumptions, deadline, progress) -> tuple[Claim, ...]:
    if derivation is None:
        ctx = generic_ctx()
        out = hypotheses(ctx, "theoremswarm", "T1") + single.claims(ctx) + \
            remarks.claims(ctx, ("single",)) + hypotheses(ctx, "theoremswarmdouble", "T2") + \
            double.claims(ctx) + remarks.claims(ctx, ("double",))
        return propagate(tuple(out))
    if assumptions is None:
        from symbolic.assumptions import check_assumptions
        assumptions = check_assumptions(derivation)
    ctx = Ctx(derivation, deadline=deadline, progress=progress)
    ctx.assumptions = assumptions
    law = derivation.problem.law
    if not law.is_default:
        # issue 12, "Proofs per law": the steps re-derived for the law's closed loop
        from .laws import law_claims
        return propagate(tuple(law_claims(ctx, law, hypotheses)))
    if derivation.problem.dynamics == "single":
        out = hypotheses(ctx, "theoremswarm", "T1") + single.claims(ctx) + \
            remarks.claims(ctx, ("single",))
    else:
        out = hypotheses(ctx, "theoremswarmdouble", "T2") + double.claims(ctx) + \
            remarks.claims(ctx, ("double",))
    return propagate(tuple(out))


class _Catalogue(Ctx):
    """A generic context whose claims are listed, not checked (:func:`catalogue`)."""

    catalogue = True


def catalogue() -> tuple[Claim, ...]:
    """Every claim of Theorems theoremswarm and theoremswarmdouble and of their Remarks,
    in proof order, as :func:`check_proofs` lists them on the generic model, but none
    checked: ids, statements, hypotheses and the claims each rests on (``downstream``
    of its premises).  The claims catalogue of the docs (docs/reference/claims.md) is
    generated from it."""
    ctx = _Catalogue()
    return tuple(hypotheses(ctx, "theoremswarm", "T1") + single.claims(ctx) +
                 remarks.claims(ctx, ("single",)) + hypotheses(ctx, "theoremswarmdouble", "T2") +
                 double.claims(ctx) + remarks.claims(ctx, ("double",)))


def check_step(builder_name: str, derivation=None, **variant) -> CheckResult:
    """Run one step's checker (a builder of :mod:`verify.theory.proofs.checks`) with a variant of
    the printed expression, e.g. ``check_step("double.dw_eq1", W_factor=Rational(1, 2))``
    or a deliberately wrong ``check_step("single.Wdot_eq1", factor=1)``."""
    if builder_name not in BUILDERS:
        raise KeyError(f"unknown step checker {builder_name!r}; known: {', '.join(sorted(BUILDERS))}")
    ctx = generic_ctx() if derivation is None else Ctx(derivation)
    return run_check(ctx, builder_name, variant)


def render_table(claims) -> str:
    """The claims as a Markdown table (id, theorem, step, verdict, correction)."""
    rows = ["| id | theorem | step | verdict | correction |", "|---|---|---|---|---|"]
    for c in claims:
        corr = ""
        if c.correction is not None:
            corr = (f"{c.correction.change} → {c.correction.verdict}"
                    + ("" if c.correction.complete else " (downstream still broken)"))
        rows.append(f"| {c.id} | {c.theorem} | {c.step} | {c.verdict} | {corr} |")
    return "\n".join(rows)

