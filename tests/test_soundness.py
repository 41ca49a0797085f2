"""Soundness of verdicts (issue 17): "proved" is never said of something false.

One test per finding of the audit (each would have failed before the fix) and a
mutation catalogue: spec mutations that each break one premise, with the verdicts
they must produce.  Proof checks run without simulation and with small N, m.
"""

from __future__ import annotations

import math

import pytest

from symbolic.assumptions import check_assumptions
from symbolic.derive import derive
from symbolic.spec import parse_spec
from verify.theory.check_report import gain_claim
from verify.theory.gains import GainReport
from verify.theory.proofs.claims import (CHECKED, MIN_SAMPLES, NOT_APPLICABLE, NOT_ESTABLISHED,
                                         NUMERICAL, PROVED, REFUTED, Claim)
from verify.theory.proofs.checks import Ctx, _summarise
from verify.theory.proofs.engine import check_proofs
from verify.theory.proofs.status import FAILS, HOLDS, NA, OPEN, conclusions, propagate

BASE = """
name = "mut"
dynamics = "{dyn}"
agents = {N}
state = {state}
cost = "{cost}"
{extra}
[gains]
alpha = 2.0
beta = {beta}
{tau}
[swarm]
radius = {R}
spacing = {d}
{pot}
[simulation]
t_end = 10.0
dt = 1.0e-3
"""

BARRIER = 'potential = "barrier"'


def spec(dyn="single", N=3, state='["x"]', cost="(x - i*sin(t))**2", extra="", beta=5.0,
         d=0.5, R=5.0, pot=BARRIER):
    tau = "tau = 1.0" if dyn == "single" else ""
    return parse_spec(BASE.format(dyn=dyn, N=N, state=state, cost=cost, extra=extra, beta=beta,
                                  tau=tau, d=d, R=R, pot=pot))


def user_pot(initial, other):
    return f'[swarm.potential]\ninitial = "{initial}"\nother = "{other}"'


_CACHE: dict = {}


def claims_of(problem):
    key = id(problem)
    if key not in _CACHE:
        der = derive(problem)
        _CACHE[key] = (check_proofs(der), check_assumptions(der))
    return _CACHE[key][0]


def by_id(claims):
    return {c.id: c for c in claims}


def never_holds_on_bad_premise(claims):
    """The propagation invariant: a claim whose premise fails / is open / not applicable
    is never 'holds'."""
    from verify.theory.proofs.status import premises_of
    ids = by_id(claims)
    pre = premises_of(claims)
    for c in claims:
        for p in pre[c.id]:
            if ids[p].status.level in (FAILS, NA, OPEN):
                assert c.status.level not in (HOLDS,), (c.id, p)


# ---------------------------------------------------------------------------
# the ten findings
# ---------------------------------------------------------------------------

def test_finding1_no_truncation_beyond_eight_agents():
    """N = 10, agent 10 with σ = 6: the premise is refuted and nothing resting on it is
    proved (before: agents 1..8 only, premise/H_i = H_j/sum x/xvbound 'proved')."""
    c = by_id(claims_of(spec(N=10, state='["x"]', cost="(x - i)**2",
                             extra='[agent.10]\ncost = "3*(x - 10)**2"')))
    assert c["T1.H.premise"].verdict == REFUTED
    for k in ("T1.Hequal", "T1.sumx", "T1.xvbound", "T1.xvoptimal"):
        assert c[k].verdict == NOT_APPLICABLE, k
        assert c[k].status.level != HOLDS
    assert "all 10 agents" in c["T1.W"].scope


def test_finding2_exp_cost_has_no_uniform_modulus_and_no_xstar():
    """exp(rx) + ry²: inf e^{rx} = 0 and Σ∂f/∂rx = N e^{rx} > 0 never vanishes."""
    p = spec(N=3, state='["rx", "ry"]', cost="exp(rx) + ry**2")
    rep = check_assumptions(derive(p))
    as1 = [v for v in rep.verdicts if v.label == "as1"]
    assert all(v.holds is False for v in as1)
    xs = next(v for v in rep.verdicts if v.label == "x*-exists")
    assert xs.holds is False
    c = by_id(claims_of(p))
    assert c["T1.H.as1"].verdict == REFUTED
    assert c["T1.H.gradzero"].verdict == REFUTED


def test_finding3_non_initial_potential_without_barrier():
    """other = "0": defswarm fails for non-initial pairs (items 1 and 2), in the claims
    and in the assumption table alike, and the collision step is not proved."""
    p = spec(pot=user_pot("(r - d)**2/(r*(R - r))", "0"))
    c = by_id(claims_of(p))
    assert c["T1.H.defswarm"].verdict == REFUTED
    assert c["T1.collision"].verdict == REFUTED
    assert c["T1.collision"].status.level == FAILS
    rep = _CACHE[id(p)][1]
    table = next(v for v in rep.verdicts if v.label == "defswarm")
    assert table.holds is False
    other = [v for v in rep.verdicts if v.label.startswith("defswarm") and "other" in v.label]
    assert {v.label for v in other if v.holds is False} >= {"defswarm 1 other", "defswarm 2 other"}


def test_finding4_verdicts_propagate():
    """W1dot refuted ⇒ 'W1 → 0', xvbound and the Remark's x* bound are not 'holds';
    defswarm refuted (V < 0 near d) ⇒ 'W ≥ 0' is not 'holds'; quartic costs ⇒ not
    applicable premises make 'W1 → 0' and 'x* bound' not hold."""
    c = by_id(claims_of(spec()))
    assert c["T1.W1dot.loop"].verdict == REFUTED
    for k in ("T1.W1.conv", "T1.xvbound", "R1.xstar"):
        assert c[k].status.level == OPEN, k
    neg = by_id(claims_of(spec(pot=user_pot("(r - d)**2/(r*(R - r)) - 1/10",
                                            "(r - d)**2/(r*(R - r)) - 1/10"))))
    assert neg["T1.H.defswarm"].verdict == REFUTED
    # V ≥ 0 fails for the spec: W ≥ 0 is refuted by a configuration (issue 27 item 1),
    # whose counterexample does not meet the standing assumption defswarm
    assert neg["T1.W"].verdict == REFUTED and neg["T1.W"].standing is False
    assert neg["T1.W"].status.level == FAILS
    quart = by_id(claims_of(spec(cost="(x - i)**4 + x**2")))
    assert quart["T1.W1dot.loop"].verdict == NOT_APPLICABLE
    for k in ("T1.W1.conv", "R1.xstar"):
        assert quart[k].status.level != HOLDS, k
    for claims in (c, neg, quart):
        never_holds_on_bad_premise(list(claims.values()))


def test_finding5_numerical_needs_samples_meeting_the_hypotheses():
    ctx = Ctx()
    res = _summarise(ctx, [(2, 1, "numerical:0")], "", ((2, 1),))
    assert res.verdict == NOT_ESTABLISHED
    res = _summarise(ctx, [(2, 1, f"numerical:{MIN_SAMPLES - 1}")], "", ((2, 1),))
    assert res.verdict == NOT_ESTABLISHED
    res = _summarise(ctx, [(2, 1, f"numerical:{MIN_SAMPLES}")], "", ((2, 1),))
    assert res.verdict == NUMERICAL and str(MIN_SAMPLES) in res.evidence


def test_finding6_bounded_checks_are_not_proved():
    ctx = Ctx()
    res = _summarise(ctx, [(N, m, "zero") for N in (2, 3, 4) for m in (1, 2)], "",
                     tuple((N, m) for N in (2, 3, 4) for m in (1, 2)))
    assert res.verdict == CHECKED and res.scope == "N ≤ 4, m ≤ 2"
    c = by_id(claims_of(spec()))
    # a generic-only lemma on a spec run keeps its bounded scope
    assert c["R3.affine.n1"].verdict == CHECKED
    assert c["R3.affine.n1"].verdict_text == "checked for N ≤ 4, m ≤ 2"


def test_finding7_refutations_state_their_reading():
    c = by_id(claims_of(spec()))
    # the proof needs Ẇ ≤ 0; the strict reading is reported, not the verdict
    assert c["T1.Wdot.neg"].verdict == PROVED
    assert "strict" in c["T1.Wdot.neg"].evidence
    r2 = c["R2.bound"]
    assert r2.verdict == REFUTED and r2.standing is False and "as1" in r2.reading
    assert "unbounded x" in c["R3.gbound"].reading
    # the barrier meets the printed definition: defswarm is not refuted
    assert c["T1.H.defswarm"].verdict == PROVED
    # a potential meeting defswarm as printed but bounded at R: defswarm holds, the
    # connectivity step is refuted on it
    p = spec(pot=user_pot("(r - d)**2*(1/r + 1 - sqrt(1 - r/R))", BAR_O))
    cc = by_id(claims_of(p))
    assert cc["T1.H.defswarm"].verdict != REFUTED
    assert cc["T1.connectivity"].verdict == REFUTED


def _gains(dyn, beta, sampled, upper=None):
    from verify.theory.gains import Bound
    cert = None if upper is None else Bound(upper, upper / 2, 1, 0.0, True)
    return GainReport(dyn, beta, "cond", "region", cert, None, sampled, None, None, 1.0, None)


def test_finding8_double_gain_condition_gets_a_verdict_from_the_run():
    p = spec(dyn="double", beta=20.0)
    base = Claim("theoremswarmdouble", "gain-double", "…", (), NOT_ESTABLISHED, "", None, (),
                 id="T2.H.gain")
    metrics = {"t": list(range(100))}
    bad = gain_claim(base, p, _gains("double", 20.0, 28.9, 301.27), metrics)
    assert bad.verdict == REFUTED and "28.9" in bad.evidence
    ok = gain_claim(base, p, _gains("double", 20.0, 12.0), metrics)
    assert ok.verdict == NUMERICAL
    none = gain_claim(base, p, None, None)
    assert none.verdict == NOT_ESTABLISHED
    single = gain_claim(base, spec(beta=5.0), _gains("single", 5.0, 7.7), metrics)
    assert single.verdict == REFUTED


def test_finding9_lambda2_and_region_cite_their_premises():
    """The certified double bound is not used as an argument for the gain hypothesis
    on its own: the region rests on the tracking steps (cited in the evidence)."""
    p = spec(dyn="double", beta=20.0)
    base = Claim("theoremswarmdouble", "gain-double", "…", (), NOT_ESTABLISHED, "", None, (),
                 id="T2.H.gain")
    c = gain_claim(base, p, _gains("double", 20.0, None, 10.0), None)
    assert c.verdict == NOT_ESTABLISHED and "rests on the tracking" in c.evidence


def test_finding9_lemma_eigvalue_is_proved_for_every_graph_citing_courant_fischer():
    """Lemma eigvalue: L.laplacian (edge-local identities) is proved for every graph, and
    T2.H.eigvalue rests on it and on the cited spectral theorem, named in its scope; the
    connectivity chain given the gain hypothesis then no longer stops at a bounded check,
    so the certificate may divide by λ₂(G(0))."""
    from verify.theory.check_report import connectivity_given_gain
    from verify.theory.proofs.checks import run_check as check
    from verify.theory.proofs.factory import generic_ctx
    from verify.theory.proofs.status import premises_of
    claims = claims_of(spec(dyn="double", N=4, beta=20.0))
    c = by_id(claims)
    assert c["L.laplacian"].verdict == PROVED and c["L.laplacian"].status.level == HOLDS
    lem = c["T2.H.eigvalue"]
    assert lem.verdict == PROVED and "citing the spectral theorem" in lem.scope
    assert "Courant–Fischer" in lem.verdict_text and "L.laplacian" in lem.evidence
    assert "L.laplacian" in premises_of(claims)["T2.H.eigvalue"]
    assert lem.status.level == HOLDS
    # the wrong readings are refuted: (x_i + x_j)², and λ_N in place of λ₂
    assert check(generic_ctx(), "lemma.laplacian", {"rhs_sign": 1}).verdict == REFUTED
    bad = check(generic_ctx(), "lemma.eigvalue", {"lam": "lambdaN"}, cases=((3, 1),))
    assert bad.verdict == REFUTED and bad.counterexample is not None
    cid, level, _ = connectivity_given_gain(claims)
    assert cid.startswith("T2.connectivity")
    steps = {s for s in by_id(propagate(claims))["T2.connectivity"].status.chain}
    assert "T2.H.eigvalue" in steps and "L.laplacian" in steps
    assert level != "checked"


def test_finding10_failed_xstar_solve_is_reported_not_raised():
    from verify.theory.check_report import run_check
    p = spec(state='["rx", "ry"]', cost="exp(rx) + ry**2")
    rep = run_check(p, simulate=True)     # the x* Newton solve fails inside the run
    assert any("simulation failed" in n for n in rep.notes) or rep.gains is not None
    d = rep.to_dict()
    assert d["conclusions"] and all(k["status"] != HOLDS for k in d["conclusions"])


def test_budget_gives_partial_results_marked_not_established():
    from verify.theory.check_report import run_check
    rep = run_check(spec(N=4, state='["x", "y"]', cost="(x - i)**2 + y**2"), simulate=False,
                    budget=0.5)
    assert any(c.verdict == NOT_ESTABLISHED and "budget" in c.evidence for c in rep.claims)
    assert any("budget" in n for n in rep.notes)
    for k in rep.conclusions:
        assert k.status.level != HOLDS


# ---------------------------------------------------------------------------
# mutation catalogue: each mutation breaks one premise
# ---------------------------------------------------------------------------

BAR_I = "(r - d)**2/(r*(R - r))"
# the default barrier's non-initial potential: V' = (r − d)(R − r)²/r², V(d) = 0
_PRIM = "{r}**2/2 - (2*R + d)*{r} + (R**2 + 2*d*R)*log({r}) + d*R**2/{r}"
BAR_O = _PRIM.format(r="r") + " - (" + _PRIM.format(r="d") + ")"

#: name → (spec kwargs, {claim id: expected verdict}, {claim id: expected status})
CATALOGUE = {
    "baseline": ({}, {"T1.H.defswarm": PROVED, "T1.H.premise": PROVED, "T1.H.as1": PROVED}, {}),
    "initial V(d) < 0": ({"pot": user_pot(BAR_I + " - 1/10", BAR_O)},
                         {"T1.H.defswarm": REFUTED, "T1.W": REFUTED}, {"T1.W": FAILS}),
    "other V(d) < 0": ({"pot": user_pot(BAR_I, BAR_O + " - 1/10")},
                       {"T1.H.defswarm": REFUTED, "T1.W": NOT_ESTABLISHED}, {"T1.W": OPEN}),
    "initial min not at d": ({"pot": user_pot("(r - 1)**2/(r*(R - r))", BAR_O)},
                             {"T1.H.defswarm": REFUTED}, {"T1.collision": OPEN}),
    "other min not at d": ({"pot": user_pot(BAR_I, "(r - 1)**2/r")},
                           {"T1.H.defswarm": REFUTED}, {}),
    "initial no barrier at 0": ({"pot": user_pot("(r - d)**2/(R - r)", BAR_O)},
                                {"T1.H.defswarm": REFUTED, "T1.collision": REFUTED}, {}),
    "other no barrier at 0": ({"pot": user_pot(BAR_I, "(r - d)**2*(R - r)**3")},
                              {"T1.H.defswarm": REFUTED, "T1.collision": REFUTED}, {}),
    "other = 0": ({"pot": user_pot(BAR_I, "0")}, {"T1.H.defswarm": REFUTED}, {}),
    "initial V' bounded at R": ({"pot": user_pot("(r - d)**2/r", BAR_O)},
                                {"T1.H.defswarm": REFUTED, "T1.connectivity": REFUTED}, {}),
    "other V' nonzero at R": ({"pot": user_pot(BAR_I, "(r - d)**2/r")},
                              {"T1.H.defswarm": REFUTED}, {}),
    "V bounded at R (printed item 4 only)": (
        {"pot": user_pot("(r - d)**2*(1/r + 1 - sqrt(1 - r/R))", BAR_O)},
        {"T1.connectivity": REFUTED}, {"T1.connectivity": FAILS}),
    "quartic cost (not strongly convex)": ({"cost": "(x - i)**4"},
                                           {"T1.H.as1": REFUTED, "T1.H.premise": REFUTED},
                                           {"T1.xvbound": NA}),
    "exp cost (no x*)": ({"state": '["rx", "ry"]', "cost": "exp(rx) + ry**2"},
                         {"T1.H.as1": REFUTED, "T1.H.gradzero": REFUTED}, {}),
    "cost with x-dependent Hessian": ({"cost": "(x - i)**2 + x**4"},
                                      {"T1.H.premise": REFUTED, "T1.W1dot.loop": NOT_APPLICABLE},
                                      {"T1.xvbound": NA}),
    "per-agent sigma": ({"extra": '[agent.3]\ncost = "3*(x - 3)**2"'},
                        {"T1.H.premise": REFUTED, "T1.Hequal": NOT_APPLICABLE}, {}),
    "N = 9 with per-agent sigma on agent 9": (
        {"N": 9, "extra": '[agent.9]\ncost = "3*(x - 9)**2"'},
        {"T1.H.premise": REFUTED, "T1.sumx": NOT_APPLICABLE}, {"T1.xvbound": NA}),
    "tiny beta": ({"beta": 0.01}, {"T1.Wdot.neg": PROVED}, {}),
    "d >= R": ({"d": 6.0, "R": 5.0}, {"T1.H.defswarm": REFUTED}, {}),
    "double: other = 0": ({"dyn": "double", "pot": user_pot(BAR_I, "0")},
                          {"T2.H.defswarm": REFUTED, "T2.collision": REFUTED},
                          {"T2.collision": FAILS}),
    "double: per-agent sigma": ({"dyn": "double", "extra": '[agent.3]\ncost = "3*(x - 3)**2"'},
                                {"T2.H.premise": REFUTED}, {"T2.xvbound": NA}),
}


@pytest.mark.parametrize("name", list(CATALOGUE))
def test_mutation_catalogue(name):
    kw, verdicts, statuses = CATALOGUE[name]
    try:
        p = spec(**kw)
    except Exception as exc:    # a spec the loader rejects is also a sound outcome
        assert name == "d >= R", f"{name}: {exc}"
        return
    claims = claims_of(p)
    c = by_id(claims)
    for k, v in verdicts.items():
        assert c[k].verdict == v, (name, k, c[k].verdict, c[k].evidence[:300])
    for k, s in statuses.items():
        assert c[k].status.level == s, (name, k, c[k].status)
    never_holds_on_bad_premise(claims)
    for k in conclusions(claims):
        if any(c[i].verdict in (REFUTED, NOT_APPLICABLE) for i in k.status.chain
               if c[i].correction is None):
            assert k.status.level != HOLDS, (name, k.name)


# ---------------------------------------------------------------------------
# shared costs checked once with a symbolic i; the pair argument; the fast path
# ---------------------------------------------------------------------------

def test_shared_cost_is_checked_once_with_a_symbolic_index():
    """The premise for agents sharing the spec's cost: one check with i symbolic, the
    evidence says so; an agent with its own cost is expanded and can still refute it."""
    from verify.theory.proofs.index import cost_classes, premise_by_index
    der = derive(spec(N=7, cost="(x - i*sin(t))**2"))
    res, why = premise_by_index(der)
    assert res.verdict == PROVED and why == ""
    assert "symbolic" in res.evidence and "all 7 agents" in res.scope
    odd = derive(spec(N=5, cost="(x - i)**2", extra='[agent.4]\ncost = "3*(x - 4)**2"'))
    assert cost_classes(odd.problem) == ((1, 2, 3, 5), (4,))
    res, why = premise_by_index(odd)
    assert res is None and "agent 4" in why
    c = by_id(claims_of(odd.problem))
    assert c["T1.H.premise"].verdict == REFUTED
    assert "checked per agent" in c["T1.H.premise"].evidence


def test_symbolic_index_that_needs_a_bound_on_i_falls_back_per_agent():
    """H(i) = 2|i − 3/2|: not constant in i as an expression (it would need i ≥ 2), so
    the symbolic-i check does not conclude and the per-agent check decides (refuted:
    agent 1 has H = 1, agent 2 has H = 1, agent 3 has H = 3)."""
    from verify.theory.proofs.index import premise_by_index
    from verify.theory.proofs.engine import check_step
    der = derive(spec(N=3, cost="abs(i - 1.5)*(x - i)**2"))
    res, why = premise_by_index(der)
    assert res is None and "does not reduce" in why
    assert check_step("hyp.premise", der).verdict == REFUTED


def test_pair_argument_covers_every_n_and_breaks_with_asymmetric_potentials():
    """Ẇ's chain rule and Lemma 3.1 of caoren12 are sums of one pair-local identity: on
    the spec they are proved by the pair argument for every agent; with V_ij ≠ V_ji the
    pair check fails and the full check refutes."""
    from verify.theory.proofs.engine import check_step
    der = derive(spec(N=9, cost="(x - i*sin(t))**2"))
    for name in ("single.Wdot_eq1", "single.Wdot_eq2", "single.rondVij"):
        r = check_step(name, der)
        assert r.verdict == PROVED and "pair argument" in r.scope, name
    assert check_step("single.Wdot_eq2", derive(spec(N=3)), symmetric=False).verdict == REFUTED
    g = Ctx()
    from verify.theory.proofs.checks import run_check
    r = run_check(g, "single.Wdot_eq1", {})
    assert r.verdict == CHECKED and r.scope.startswith("every N (pair argument)")


def test_fast_path_clears_nested_denominators():
    """1/(x + s/(t + 1)) = (t + 1)/(x t + x + s) and 1/(2x + 2) = ½/(x + 1) in the
    polynomial view; different denominators stay different."""
    import sympy as sp
    from verify.theory.proofs.fast import poly_equal
    x, s, t = sp.symbols("x s t", real=True)
    assert poly_equal(1 / (x + s / (t + 1)), (t + 1) / (x * t + x + s))
    assert poly_equal(1 / (2 * x + 2), sp.Rational(1, 2) / (x + 1))
    assert poly_equal(1 / (-x - 1), -1 / (x + 1))
    assert not poly_equal(1 / (x + 1), 1 / (x + 2))
