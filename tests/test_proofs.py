"""Step checks of the proofs of Theorems theoremswarm and theoremswarmdouble
(verify.theory.proofs): every claim's checker passes on a correct variant and fails on a
wrong one, every counterexample re-evaluates exactly, every equation label is covered,
and the paper's own specs get a verdict for every claim."""

from __future__ import annotations

import sympy as sp
import pytest

from symbolic.derive import derive
from symbolic.spec import load_spec, parse_spec
from verify.theory.proofs import VERDICTS, Claim, check_proofs, recheck
from verify.theory.proofs.checks import run_check
from verify.theory.proofs.claims import ASSUMED, CHECKED, NOT_APPLICABLE, PROVED, REFUTED

# a generic check covers N ≤ 4, m ≤ 2 ("checked") unless the statement is general ("proved")
POSITIVE_GENERIC = (PROVED, CHECKED)
from verify.theory.proofs.symbols import RVAR
from verify.theory.proofs.engine import (TESTS, check_defswarm, check_G0, check_neighbour_sums,
                               generic_ctx)
from verify.theory.proofs.checks import Ctx

SPEC = """
name = "{name}"
dynamics = "{dyn}"
agents = {N}
state = {state}
cost = "{cost}"

[gains]
alpha = {alpha}
beta = {beta}
{tau}

[swarm]
radius = 5.0
spacing = 0.5

[simulation]
t_end = 1.0
dt = 0.01
{positions}

[checks]
x_box = {box}
"""


def spec(name="s", dyn="single", N=3, state='["x"]', cost="(x - i*sin(t))**2", alpha=1.0,
         beta=2.0, positions="positions = [[0.0], [1.0], [2.0]]", box=1.0):
    tau = "tau = 1.0" if dyn == "single" else ""
    return derive(parse_spec(SPEC.format(name=name, dyn=dyn, N=N, state=state, cost=cost,
                                         alpha=alpha, beta=beta, tau=tau,
                                         positions=positions, box=box)))


@pytest.fixture(scope="module")
def generic() -> tuple[Claim, ...]:
    return check_proofs()


@pytest.fixture(scope="module")
def paper_single():
    d = derive(load_spec("examples/paper_single.toml"))
    return d, check_proofs(d)


@pytest.fixture(scope="module")
def paper_double():
    d = derive(load_spec("examples/paper_double.toml"))
    return d, check_proofs(d)


def by_id(claims):
    return {c.id: c for c in claims}


# ---------------------------------------------------------------------------
# coverage
# ---------------------------------------------------------------------------

def test_every_step_is_covered(generic):
    steps = {c.step for c in generic}
    for label in ("closeloopswarm", "errorsysswarm", "dwswarmdbl", "sgnnorm", "local2",
                  "rondVijrelation", "xvoptimal", "xvbound", "W", "W1", "Wdot eq1", "Wdot eq2",
                  "Wdot closed loop", "Wdot bound", "Wdot negative", "W1dot eq1", "W1dot",
                  "W1dot eq3", "W1dot eq4", "sum of closed loop", "H_i = H_j",
                  "as1", "premise", "G0-connected", "defswarm"):
        assert label in steps, label
    theorems = {c.theorem for c in generic}
    assert {"theoremswarm", "theoremswarmdouble", "remark-after-theoremswarm",
            "Remarkboundsingle", "Remarksingle2", "remark-after-theoremswarmdouble"} <= theorems
    for thm in ("theoremswarm", "theoremswarmdouble"):
        for lab in ("xvoptimal", "xvbound", "W", "W1"):
            assert any(c.theorem == thm and c.step == lab for c in generic), (thm, lab)
    ids = [c.id for c in generic]
    assert len(ids) == len(set(ids))
    for c in generic:                    # downstream references name existing claims
        for d in c.downstream:
            assert d in ids, (c.id, d)
        if c.correction is not None:
            for d, verdict in c.correction.downstream:
                assert d in ids and verdict in VERDICTS, (c.id, d)


def test_the_catalogue_lists_the_generic_claims_unchecked(generic):
    """engine.catalogue (the docs' claim catalogue) is check_proofs()'s list: the same
    claims in the same order with the same statements, hypotheses and downstream claims,
    none of them checked."""
    from verify.theory.proofs.engine import catalogue
    cat = catalogue()
    assert [(c.id, c.theorem, c.step, c.claim, c.hypotheses, c.downstream) for c in cat] == \
        [(c.id, c.theorem, c.step, c.claim, c.hypotheses, c.downstream) for c in generic]
    checked = {c.id for c in cat if c.evidence != "not checked (catalogue)"}
    assert checked <= {c.id for c in cat if c.checker == "" or c.verdict == "assumed"}, checked


def test_every_claim_has_a_verdict_and_evidence(generic):
    for c in generic:
        assert c.verdict in VERDICTS
        assert c.verdict != NOT_APPLICABLE, c.id      # the generic model meets every premise
        assert c.evidence
        if c.verdict == REFUTED:
            assert c.counterexample is not None, c.id
        for d in c.downstream:
            assert isinstance(d, str)


def test_hypotheses_are_assumed_generically(generic):
    ids = by_id(generic)
    for cid in ("T1.H.as1", "T1.H.premise", "T1.H.G0", "T2.H.as1", "T2.H.premise", "T2.H.G0",
                "T1.H.defswarm", "T2.H.gain"):
        assert ids[cid].verdict == ASSUMED, cid


# ---------------------------------------------------------------------------
# the findings (regressions)
# ---------------------------------------------------------------------------

def test_single_integrator_findings(generic):
    ids = by_id(generic)
    for cid in ("T1.W", "T1.Wdot.eq1", "T1.Wdot.eq2", "T1.Wdot.loop", "T1.Wdot.bound",
                "T1.Wdot.bound.inf", "T1.W.Linf", "T1.W1", "T1.W1dot.eq1", "T1.Hequal",
                "T1.local2", "T1.rond", "T1.W1dot.fromsum", "T1.W1.conv", "T1.sumx",
                "T1.xvoptimal", "T1.xvbound"):
        assert ids[cid].verdict in POSITIVE_GENERIC, (cid, ids[cid].evidence)
    # Σ sgn(s_i) ≠ 0 for N ≥ 3: the sum of the closed loop is not Σφ
    s = ids["T1.sum"]
    assert s.verdict == REFUTED and s.counterexample.N == 3
    assert "N=2" in s.evidence or s.counterexample.N == 3
    assert s.correction is not None and not s.correction.complete
    down = dict(s.correction.downstream)
    assert down["T1.W1dot.loop"] in POSITIVE_GENERIC and down["T1.Wdot.bound"] == REFUTED
    assert ids["T1.W1dot.loop"].verdict == REFUTED
    neg = ids["T1.Wdot.neg"]
    # read as the proof needs it (Ẇ ≤ 0); the strict reading's counterexample is evidence
    assert neg.verdict in POSITIVE_GENERIC and "strict" in neg.evidence
    conn = ids["T1.connectivity"]
    assert conn.verdict == REFUTED and conn.correction.complete


def test_double_integrator_findings(generic):
    ids = by_id(generic)
    for cid in ("T2.cl.xdot", "T2.cl.alpha", "T2.cl.all", "T2.es.x", "T2.es.pot", "T2.es.phi",
                "T2.W", "T2.dw.eq2", "T2.dw.eq3", "T2.sgn1", "T2.sgn2", "T2.sgn3", "T2.Linf",
                "T2.L2", "T2.W1", "T2.W1.eq1", "T2.sumvdot", "T2.Hequal", "T2.sums",
                "T2.xvoptimal", "T2.xvbound", "T2.consensus"):
        assert ids[cid].verdict in POSITIVE_GENERIC, (cid, ids[cid].evidence)
    for cid in ("T2.cl.beta", "T2.cl.pot", "T2.cl.phi", "T2.es.v", "T2.dw.eq1", "T2.dw.total",
                "T2.gain", "T2.W1.eq3", "T2.W1.eq4", "T2.W1.total"):
        c = ids[cid]
        assert c.verdict == REFUTED, cid
        assert c.correction is not None and c.correction.complete, cid
    # W with 1/N: holds for N = 2 only; the fix is 1/2
    eq1 = ids["T2.dw.eq1"]
    assert eq1.counterexample.N == 3 and "1/2" in eq1.correction.change
    assert dict(eq1.correction.downstream)["T2.gain"] in POSITIVE_GENERIC
    # S_i with the wrong sign
    assert "sign of S_i" in ids["T2.W1.eq3"].correction.change


def test_remark_findings(generic):
    ids = by_id(generic)
    assert ids["R1.centre"].verdict in POSITIVE_GENERIC and ids["R1.xstar"].verdict in POSITIVE_GENERIC
    assert ids["R2.bound"].verdict == REFUTED and ids["R2.bound"].correction.complete
    assert ids["R3.affine.n1"].verdict in POSITIVE_GENERIC and ids["R3.as1.n1"].verdict in POSITIVE_GENERIC
    for n in (2, 3):
        assert ids[f"R3.affine.n{n}"].verdict == REFUTED
        assert ids[f"R3.as1.n{n}"].verdict == REFUTED
    assert ids["R3.gbound"].verdict == REFUTED
    assert ids["R4.weaker"].verdict in POSITIVE_GENERIC and ids["R4.diff"].verdict in POSITIVE_GENERIC
    assert ids["R4.example"].verdict == REFUTED


# ---------------------------------------------------------------------------
# every checker: a passing and a failing variant
# ---------------------------------------------------------------------------

def test_every_checker_passes_and_fails(generic):
    ctx = generic_ctx()
    with_checker = [c for c in generic if c.checker and c.id in TESTS]
    assert with_checker
    # every claim that has a builder is registered
    for c in generic:
        if c.checker and not c.checker.startswith("check_") and c.checker != "hyp.gain_single":
            assert c.id in TESTS, c.id
    problems = []
    for c in with_checker:
        spec_ = TESTS[c.id]
        if spec_.spec_only:
            continue
        good = run_check(ctx, spec_.builder, dict(spec_.passing))
        bad = run_check(ctx, spec_.builder, dict(spec_.failing))
        if not good.holds:
            problems.append(f"{c.id}: passing variant {spec_.passing} gave {good.verdict}: "
                            f"{good.evidence[:200]}")
        if bad.holds or bad.verdict != REFUTED:
            problems.append(f"{c.id}: failing variant {spec_.failing} gave {bad.verdict}")
        elif bad.counterexample is not None:
            lhs, rhs, is_cx = recheck(bad.counterexample)
            if not is_cx:
                problems.append(f"{c.id}: failing variant's counterexample does not re-check")
    assert not problems, "\n".join(problems)


def test_assumption_checkers_on_specs():
    good = spec(name="good", cost="(x - i*sin(t))**2", beta=1000.0, box=1.0)
    bad = spec(name="bad", cost="(x - i*sin(t))**4", beta=0.5, box=1.0)
    g, b = Ctx(good), Ctx(bad)
    assert run_check(g, "hyp.as1", {}).verdict in POSITIVE_GENERIC
    assert run_check(b, "hyp.as1", {}).verdict == REFUTED
    assert run_check(g, "hyp.premise", {}).verdict in POSITIVE_GENERIC
    assert run_check(b, "hyp.premise", {}).verdict == REFUTED
    assert run_check(g, "hyp.gain_single", {}).holds
    r = run_check(b, "hyp.gain_single", {})
    assert r.verdict == REFUTED and recheck(r.counterexample, bad)[2]
    for res, d in ((run_check(b, "hyp.as1", {}), bad), (run_check(b, "hyp.premise", {}), bad)):
        assert recheck(res.counterexample, d)[2]


def test_custom_checkers():
    assert check_G0(spec().problem).verdict == PROVED
    far = spec(positions="positions = [[0.0], [1.0], [20.0]]")
    assert check_G0(far.problem).verdict == REFUTED
    assert check_G0(spec(positions="").problem).verdict == ASSUMED
    d = spec()
    assert check_defswarm(d.potential).holds
    r, R, dd = RVAR, sp.Integer(5), sp.Rational(1, 2)
    assert check_defswarm(None, (r - dd) ** 2, R, dd).verdict == REFUTED        # bounded at 0, R
    assert check_defswarm(None, (r - 1) ** 2 / (r * (R - r)), R, dd).verdict == REFUTED  # min at 1
    assert check_neighbour_sums(d.potential).verdict == PROVED


# ---------------------------------------------------------------------------
# counterexamples re-evaluate exactly
# ---------------------------------------------------------------------------

def _recheck_all(claims, derivation=None):
    n = 0
    for c in claims:
        if c.counterexample is None:
            continue
        src = None if c.counterexample.source == "generic" else derivation
        lhs, rhs, is_cx = recheck(c.counterexample, src)
        assert is_cx, (c.id, c.counterexample.to_text(), lhs, rhs)
        n += 1
    return n


def test_generic_counterexamples_recheck(generic):
    assert _recheck_all(generic) >= 15
    # a counterexample is plain numbers
    cx = by_id(generic)["T1.sum"].counterexample
    assert cx.values and all(isinstance(v, str) for _, v in cx.values)
    assert "x1_1" in dict(cx.values)


def test_counterexample_tamper_is_detected(generic):
    """Changing the numbers of a counterexample for an identity that is only false at
    N ≥ 3 to an N = 2 point makes it stop being one."""
    from dataclasses import replace
    cx = by_id(generic)["T2.dw.eq1"].counterexample
    assert recheck(cx)[2]
    flipped = replace(cx, variant=(("W_factor", sp.Rational(1, 2)),))
    assert not recheck(flipped)[2]


# ---------------------------------------------------------------------------
# the user's own specs
# ---------------------------------------------------------------------------

def test_paper_single_spec(paper_single, generic):
    d, claims = paper_single
    assert claims and all(c.verdict in VERDICTS for c in claims)
    assert {c.theorem for c in claims} >= {"theoremswarm", "Remarksingle2"}
    ids = by_id(claims)
    assert ids["T1.H.premise"].verdict == PROVED and ids["T1.H.as1"].verdict == PROVED
    assert "paper_single" in ids["T1.local2"].evidence
    assert ids["T1.local2"].verdict == PROVED and ids["T1.xvoptimal"].verdict == PROVED
    assert ids["T1.sum"].verdict == REFUTED          # with the spec's own N = 6, costs, gains
    assert ids["T1.sum"].counterexample.source == "spec paper_single"
    _recheck_all(claims, d)


def test_paper_double_spec(paper_double, generic):
    d, claims = paper_double
    assert claims and all(c.verdict in VERDICTS for c in claims)
    ids = by_id(claims)
    assert ids["T2.H.premise"].verdict == PROVED
    assert ids["T2.W1.eq3"].verdict == REFUTED and ids["T2.W1.eq3"].correction.complete
    assert ids["T2.dw.eq1"].verdict == REFUTED
    assert ids["T2.gain"].verdict == REFUTED          # printed W, the spec's own gains
    assert "paper_double" in ids["T2.sums"].evidence
    _recheck_all(claims, d)


def test_costs_without_the_premise_are_not_applicable():
    d = spec(name="quartic", cost="(x - i*sin(t))**4", beta=2.0, box=1.0)
    claims = by_id(check_proofs(d))
    assert claims["T1.H.premise"].verdict == REFUTED
    for cid in ("T1.Hequal", "T1.local2", "T1.W1dot.fromsum", "T1.W1dot.loop", "T1.sumx",
                "T1.xvoptimal", "T1.xvbound"):
        assert claims[cid].verdict == NOT_APPLICABLE, cid
        assert "σ x" in claims[cid].evidence
    # steps that do not need the premise are still checked on the spec
    assert claims["T1.Wdot.loop"].verdict == PROVED
    assert claims["T1.W1dot.eq1"].verdict == PROVED


def test_check_step_api_and_table(generic):
    from verify.theory.proofs import check_step, render_table
    assert check_step("double.dw_eq1", W_factor=sp.Rational(1, 2)).verdict in POSITIVE_GENERIC
    assert check_step("single.Wdot_eq1", factor=1).verdict == REFUTED
    with pytest.raises(KeyError):
        check_step("no.such.step")
    table = render_table(generic)
    assert table.count("\n") == len(generic) + 1 and "T2.dw.eq1" in table
    w1 = by_id(generic)["T1.W1dot.loop"]
    assert w1.correction is not None and not w1.correction.complete
