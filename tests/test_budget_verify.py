"""The proof checker under symbolic.guard: ``tvswarm check --budget S`` returns its report
within S + 10 s whatever the spec (here: S + 60 s, so that the test fails only when the
bound is lost outright); the steps the budget stopped are "not established (budget:
...)", the finished ones stand; a polynomial product past its size limit is "not
established (size: ...)", never a MemoryError; an Undecided inside a step is "not
established", never "proved".

The slow specs: a 3-agent softplus cost, a double-integrator quartic cost, a double
integrator whose Hessian varies in time (f_i = (1 + sin(t)/2)‖x − a_i(t)‖², H = (2 + sin
t)I).  Without a budget ``tvswarm check`` took 141 s, 39 s and 14 s on them on a loaded
2-core machine; the coupled softplus spec's ``extension`` proof (COUPLED_SOFTPLUS below)
ran out of memory before the polynomial product had a size limit."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import sympy as sp

from symbolic import guard
from symbolic.assumptions import check_assumptions, skipped_report
from symbolic.derive import derive
from symbolic.spec import parse_spec
from verify.theory import check_report
from verify.theory.check_report import run_check
from verify.theory.proofs import bounded, canon, checks, engine, fast
from verify.theory.proofs.claims import NOT_ESTABLISHED, PROVED, REFUTED, VERDICTS

ROOT = Path(__file__).resolve().parents[1]
BUDGET = 3.0
SLACK = 60.0            # the rule is S + 10 s; the test only catches a lost bound

SPEC = """
name = "{name}"
dynamics = "{dyn}"
agents = 3
state = {state}
cost = "{cost}"

[gains]
alpha = 2.0
beta = 5.0
{tau}

[swarm]
radius = 5.0
spacing = 0.5
potential = "barrier"

[simulation]
t_end = 2.0
dt = 1.0e-3
seed = 0
positions = {positions}
"""

XY = '["rx", "ry"]'
XY0 = "[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]"
SLOW = {
    "softplus": dict(dyn="single", state=XY, tau="tau = 1.0", positions=XY0,
                     cost="log(1 + exp(rx - i*sin(t))) + log(1 + exp(ry - i)) "
                          "+ 0.5*(rx**2 + ry**2)"),
    "quartic_double": dict(dyn="double", state=XY, tau="", positions=XY0,
                           cost="(rx - i*sin(t))**4 + (ry - i*cos(t))**4 + rx**2 + ry**2"),
    "hessian_t_double": dict(dyn="double", state=XY, tau="", positions=XY0,
                             cost="(1 + sin(t)/2)*((rx - i*sin(0.2*t))**2 "
                                  "+ (ry - i*cos(0.2*t))**2)"),
}


def spec_text(name: str) -> str:
    return SPEC.format(name=name, **SLOW[name])


@pytest.fixture(scope="module")
def derivations():
    return {name: derive(parse_spec(spec_text(name))) for name in SLOW}


@pytest.fixture(scope="module")
def assumptions(derivations):
    """Assumption reports: skipped (the proof steps are what the budget cuts here; the
    claims that read the report are "not established", which the tests allow; the
    command-line test runs the whole command), computed for the spec whose verdicts
    are compared with and without a budget."""
    out = {name: skipped_report(der) for name, der in derivations.items()}
    out["hessian_t_double"] = check_assumptions(derivations["hessian_t_double"])
    return out


def budget_cut(c) -> bool:
    return c.verdict == NOT_ESTABLISHED and "not established (budget:" in c.evidence


def assert_partial(rep, elapsed: float, budget: float) -> list:
    """The report came back within the (loose) bound; the steps stopped by the budget
    say so and claim nothing; at least one step was stopped."""
    assert elapsed < budget + SLACK, f"{elapsed:.1f} s for a budget of {budget:g} s"
    assert rep.claims and all(c.verdict in VERDICTS for c in rep.claims)
    cut = [c for c in rep.claims if budget_cut(c)]
    cert = [n for n in rep.notes if "not established (budget" in n]
    assert cut or cert, ("a slow spec under a small budget must leave steps (or the "
                         "interval certificate) not established (budget)")
    for c in rep.claims:
        if "(budget:" in c.evidence and c.verdict in (PROVED, "checked", "numerical"):
            pytest.fail(f"{c.id}: {c.verdict} with a budget stop in its evidence")
    assert any("budget" in n for n in rep.notes), rep.notes
    return cut


# ---------------------------------------------------------------------------
# the slow specs under a small budget
# ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(SLOW))
def test_slow_spec_returns_within_the_budget(derivations, assumptions, name):
    der = derivations[name]
    t0 = time.monotonic()
    rep = run_check(der.problem, der=der, budget=BUDGET, simulate=False,
                    assumptions=assumptions[name])
    assert_partial(rep, time.monotonic() - t0, BUDGET)
    assert "budget" in rep.to_text()


def test_finished_steps_stand(derivations, assumptions):
    """Every step of a budgeted report is either stopped by the budget or has the
    verdict (and counterexample) of the run without a budget."""
    der = derivations["hessian_t_double"]
    kw = dict(der=der, simulate=False, certify=False, assumptions=assumptions["hessian_t_double"])
    full = {c.id: c for c in run_check(der.problem, **kw).claims}
    assert not any(budget_cut(c) for c in full.values())
    rep = run_check(der.problem, budget=2.0, **kw)
    kept = [c for c in rep.claims if not budget_cut(c)]
    assert kept and len(kept) < len(rep.claims)
    for c in kept:
        assert c.verdict == full[c.id].verdict, (c.id, c.verdict, full[c.id].verdict)
        if c.verdict == REFUTED and c.counterexample is not None:
            assert c.counterexample == full[c.id].counterexample, c.id


def test_budget_holds_in_a_worker_thread_for_a_law_proof(derivations):
    """``tvswarm compare`` runs each law's proof in a worker thread: the softplus spec
    under law ``extension`` (whose proof once grew one polynomial product past 24 GB)
    returns a partial proof within the budget there too."""
    from verify.report.compare import law_problem
    problem = law_problem(derivations["softplus"].problem, "extension")
    der = derive(problem)
    out = {}

    def work():
        t0 = time.monotonic()
        out["rep"] = run_check(problem, der=der, budget=BUDGET, simulate=False, certify=False,
                               assumptions=skipped_report(der))
        out["elapsed"] = time.monotonic() - t0
    th = threading.Thread(target=work, daemon=True)
    th.start()
    th.join(BUDGET + SLACK + 60)
    assert not th.is_alive() and "rep" in out, "the law proof did not return"
    cut = assert_partial(out["rep"], out["elapsed"], BUDGET)
    assert any(c.id.startswith("T2.") for c in cut)        # the double-integrator steps


def test_cli_check_returns_within_the_budget(tmp_path):
    spec = tmp_path / "softplus.toml"
    spec.write_text(spec_text("softplus"))
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "verify.cli", "check", str(spec), "--budget",
                        f"{BUDGET:g}", "--no-progress", "--report-only"], cwd=ROOT,
                       capture_output=True, text=True, timeout=BUDGET + SLACK + 120)
    elapsed = time.monotonic() - t0
    assert r.returncode == 0, r.stderr[-3000:]
    assert elapsed < BUDGET + SLACK, f"{elapsed:.1f} s"
    assert "not established (budget" in r.stdout
    assert "Traceback" not in r.stderr and "MemoryError" not in r.stdout + r.stderr


# ---------------------------------------------------------------------------
# the simulation and the certificate honour the same deadline
# ---------------------------------------------------------------------------

def test_simulation_inside_check_honours_the_deadline(derivations, monkeypatch):
    import verify.sim.pipeline as pipeline

    def slow_run(*args, **kwargs):
        time.sleep(60)
        raise AssertionError("not reached in time")
    monkeypatch.setattr(pipeline, "run_spec", slow_run)
    monkeypatch.setattr(check_report, "proof_claims", lambda *a, **k: ())
    der = derivations["hessian_t_double"]
    t0 = time.monotonic()
    rep = run_check(der.problem, der=der, budget=2.0, simulate=True, certify=False,
                    assumptions=skipped_report(der))
    assert time.monotonic() - t0 < 2.0 + 10
    assert any("did not finish within the time budget" in n for n in rep.notes), rep.notes


def test_gain_certificate_honours_the_deadline(derivations, monkeypatch):
    from verify.theory import gains

    def spin(*args, **kwargs):       # a branch and bound that would never end
        while True:
            sum(range(1000))
    monkeypatch.setattr(gains, "maximize", spin)
    monkeypatch.setattr(check_report, "proof_claims", lambda *a, **k: ())
    der = derivations["softplus"]
    t0 = time.monotonic()
    rep = run_check(der.problem, der=der, budget=2.0, simulate=False, certify=True,
                    assumptions=skipped_report(der))
    assert time.monotonic() - t0 < 2.0 + 10
    assert any("gain certificate not established (budget" in n for n in rep.notes), rep.notes
    assert rep.gains is not None and rep.gains.certified is None


# ---------------------------------------------------------------------------
# the size limit of the polynomial product
# ---------------------------------------------------------------------------

def test_p_mul_counts_its_terms_and_stops():
    xs = sp.symbols("a0:40")
    p = fast.to_poly(sp.Add(*xs))
    with pytest.raises(guard.SizeExceeded, match="polynomial product"):
        fast.p_mul(p, p, limit=100)
    assert len(fast.p_mul(p, p)) == 40 * 41 // 2            # within the default limit
    r = guard.guarded(fast.p_mul, p, p, 100, op="p_mul", max_nodes=None)
    assert isinstance(r, guard.Unknown) and r.reason.startswith("size") and not r.budget


def test_a_huge_product_is_a_size_verdict_not_a_memory_error(monkeypatch):
    """(Σ a_k)^8 over 40 atoms has 314 457 495 terms (some 100 GB as dicts): stopped at
    the limit, an Unknown "size", at once."""
    monkeypatch.setattr(fast, "MAX_TERMS", 20_000)
    e = sp.Add(*sp.symbols("b0:40")) ** 8
    t0 = time.monotonic()
    r = guard.guarded(fast.to_poly, e, op="to_poly", max_nodes=None, seconds=120)
    assert isinstance(r, guard.Unknown) and "size: a polynomial product" in r.reason, r
    assert time.monotonic() - t0 < 60


#: the spec whose ``extension`` proof grew one polynomial product past 24 GB (step
#: T2.dw.eq3, double.dw_eq3: before the size limit a MemoryError after 712 s under a
#: 5 GB address-space limit; with it the whole proof takes about a minute)
COUPLED_SOFTPLUS = SPEC.format(name="coupled_softplus", dyn="single", state=XY, tau="tau = 1.0",
                               positions=XY0,
                               cost="log(1 + exp(rx + ry - i)) + 0.5*(rx**2 + ry**2)")


def test_the_product_that_grew_past_24_gb_is_a_size_verdict(monkeypatch):
    from verify.report.compare import law_problem
    der = derive(law_problem(parse_spec(COUPLED_SOFTPLUS), "extension"))
    monkeypatch.setattr(fast, "MAX_TERMS", 20_000)        # the same wall, reached sooner
    fast.clear_memos()
    t0 = time.monotonic()
    res = checks.run_check(checks.Ctx(der), "double.dw_eq3")
    assert res.verdict == NOT_ESTABLISHED, res.evidence
    assert res.evidence.startswith("not established (size: a polynomial product"), res.evidence
    assert time.monotonic() - t0 < 120
    fast.clear_memos()


def test_size_limit_makes_the_step_not_established_and_is_not_memoised(monkeypatch):
    ctx = checks.Ctx(cases=((2, 1),))
    fast.clear_memos()
    canon.clear_memos()
    monkeypatch.setattr(fast, "MAX_TERMS", 2)
    res = checks.run_check(ctx, "single.Wdot_eq1")
    assert res.verdict == NOT_ESTABLISHED
    assert res.evidence.startswith("not established (size: a polynomial product"), res.evidence
    assert not ctx.results                                   # a stopped step is not kept
    monkeypatch.setattr(fast, "MAX_TERMS", 200_000)
    again = checks.run_check(ctx, "single.Wdot_eq1")
    assert again.verdict in ("checked", PROVED), again.evidence


# ---------------------------------------------------------------------------
# Undecided and Unknown never become "proved"
# ---------------------------------------------------------------------------

def test_undecided_inside_a_step_is_not_established(monkeypatch):
    def undecided(*args, **kwargs):
        raise guard.Undecided(guard.Unknown("simplify", "deadline 5 s"))
    monkeypatch.setattr(checks, "is_equal", undecided)
    ctx = checks.Ctx(cases=((2, 1),))
    res = checks.run_check(ctx, "single.Wdot_eq1")
    assert res.verdict == NOT_ESTABLISHED
    assert "not established (budget: deadline 5 s; stopped in simplify" in res.evidence
    assert not ctx.results


def test_an_overrun_reduction_decides_nothing(monkeypatch):
    """A simplification that overran (an Unknown) is "not reduced", never "= 0"; a
    step whose every guarded call overruns is never "proved"."""
    x = sp.Symbol("x")
    e = sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1
    assert canon._scalar_zero(e) is True
    real = guard.guarded
    monkeypatch.setattr(guard, "guarded", lambda fn, *a, op, **k: guard.Unknown(op, "deadline 5 s"))
    assert canon._scalar_zero(e) is False
    monkeypatch.setattr(guard, "guarded", real)


def test_undecided_in_a_hypothesis_check_is_not_established(monkeypatch, derivations,
                                                            assumptions):
    def undecided(*args, **kwargs):
        raise guard.Undecided(guard.Unknown("defswarm", "memory: the process grew"))
    monkeypatch.setattr(engine, "check_defswarm", undecided)
    res = engine.bounded_result(engine.check_defswarm, None, op="defswarm")
    assert res.verdict == NOT_ESTABLISHED and "(budget: memory" in res.evidence
    # in the whole proof: that hypothesis is not established, the others are checked
    der = derivations["softplus"]
    claims = {c.id: c for c in engine.check_proofs(der, assumptions["softplus"],
                                                   deadline=time.monotonic() + 2)}
    assert claims["T1.H.defswarm"].verdict == NOT_ESTABLISHED
    assert "(budget: memory" in claims["T1.H.defswarm"].evidence
    assert claims["T1.H.G0"].verdict == PROVED


def test_fallbacks_keep_the_value_until_the_budget_is_exhausted():
    x = sp.Symbol("x")
    e = (x + 1) ** 2
    unknown = guard.Unknown("expand", "deadline 5 s")
    assert bounded.keep(e)(unknown) is e
    assert bounded.attempt(guard.expand, e) == (x ** 2 + 2 * x + 1, True)
    with guard.budget(0.01):
        time.sleep(0.05)
        with pytest.raises(guard.Undecided):
            bounded.keep(e)(unknown)
        with pytest.raises(guard.Undecided):
            bounded.attempt(guard.expand, e)
        ctx = checks.Ctx(cases=((2, 1),))
        res = checks.run_check(ctx, "single.Wdot_eq1")
        assert res.verdict == NOT_ESTABLISHED and res.evidence == checks.NOT_STARTED
    assert bounded.stopped_text(guard.Unknown("p_mul", "size: too big")) == \
        "not established (size: too big; stopped in p_mul)"
