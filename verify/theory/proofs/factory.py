"""The claim factory: run one step's checker and turn its result into a
:class:`~verify.theory.proofs.claims.Claim`, recording for every claim the variant
where its checker must pass and the one where it must fail (:data:`TESTS`, used by
tests/test_proofs.py).  The per-theorem claim lists (:mod:`.single`, :mod:`.double`,
:mod:`.remarks`) and the hypotheses in :mod:`.engine` are built with it."""

from __future__ import annotations

from dataclasses import dataclass

from symbolic import guard

from .bounded import run_bounded, stopped_text
from .checks import Ctx, run_check, try_corrections
from .claims import ASSUMED, NOT_ESTABLISHED, REFUTED, CheckResult, Claim

# ---------------------------------------------------------------------------
# test metadata: for every claim, the variant where its checker must pass and the
# one where it must fail (used by tests/test_proofs.py)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class TestSpec:
    builder: str
    passing: tuple
    failing: tuple
    cases: tuple          # generic (N, m) cases for the pass / fail runs
    spec_only: bool = False


TESTS: dict[str, TestSpec] = {}
DEFAULT_TEST_CASES = ((2, 1), (3, 1))

_GENERIC_CTX: Ctx | None = None


def generic_ctx() -> Ctx:
    global _GENERIC_CTX
    if _GENERIC_CTX is None:
        _GENERIC_CTX = Ctx()
    return _GENERIC_CTX


def claim(ctx: Ctx, cid: str, theorem: str, step: str, text: str, hyps: tuple, bname: str,
          variant: dict, downstream=(), fail=None, pass_=None, corrections=None,
          fail_cases=None, generic_note: str = "", generic_only: bool = False,
          assumed: bool = False, spec_only: bool = False, reading: str = "",
          standing: bool | None = None, alt=None, index=None) -> Claim:
    """Run one checker and turn its result into a :class:`Claim`.

    ``reading`` names the reading the verdict uses (the one the paper's proof needs);
    ``alt = (label, variant, standing)`` is another reading (e.g. the printed strict one),
    also checked: its outcome is appended to the evidence, never the verdict.
    ``standing`` (refutations): does the counterexample meet the paper's standing
    assumptions (as1, the premise, Definition defswarm)?
    ``index(derivation) -> (CheckResult | None, why)``: on a spec, the check of a
    per-agent statement once with a symbolic agent index (:mod:`.index`); when it does
    not conclude (None) the builder runs on every agent, and the evidence says so (also
    when it is stopped by :mod:`symbolic.guard`: budget or size)."""
    if cid in getattr(ctx, "skip", ()):
        return Skipped(cid)      # re-derived for the spec's law (verify.theory.proofs.laws)
    if getattr(ctx, "catalogue", False):     # the list alone: verify.theory.proofs.engine.catalogue
        return Claim(theorem, step, text, tuple(hyps), NOT_ESTABLISHED, "not checked (catalogue)",
                     None, tuple(downstream), id=cid, checker=bname)
    use = generic_ctx() if (generic_only and not ctx.generic) else ctx
    res = None
    index_note = ""
    if index is not None and not ctx.generic:
        got = ((None, "the time budget (--budget) ran out") if ctx.out_of_time()
               else run_bounded(index, ctx.derivation, op=f"symbolic-i {cid}"))
        res, why = (None, stopped_text(got)) if isinstance(got, guard.Unknown) else got
        if res is None:
            index_note = f" (checked per agent: the symbolic-i check did not conclude: {why})"
    if res is None:
        res = run_check(use, bname, variant)
        if index_note:
            res = CheckResult(res.verdict, res.evidence + index_note, res.counterexample,
                              res.cases, res.scope)
    TESTS[cid] = TestSpec(bname, tuple(sorted((pass_ if pass_ is not None else variant).items())),
                          tuple(sorted((fail if fail is not None else variant).items())),
                          tuple(fail_cases or DEFAULT_TEST_CASES), spec_only)
    evidence = res.evidence
    if generic_only and not ctx.generic:
        evidence += " (a statement about a class of functions: checked generically, it does " \
                    "not depend on the spec)"
    if generic_note and ctx.generic:
        evidence += f"; {generic_note}"
    verdict = res.verdict
    if assumed and ctx.generic and verdict != REFUTED:
        verdict = ASSUMED
        evidence = f"hypothesis of the theorem (assumed); the generic model meets it: {evidence}"
    if alt is not None:
        label, alt_variant, alt_standing = alt
        ra = run_check(use, bname, alt_variant)
        if ra.verdict == REFUTED and ra.counterexample is not None:
            evidence += (f" | under the {label} reading the step is refuted: "
                         f"{ra.counterexample.to_text()} (this counterexample "
                         + ("meets" if alt_standing else "does not meet")
                         + " the paper's standing assumptions; the verdict above uses the "
                           "reading the proof needs)")
        else:
            evidence += f" | under the {label} reading: {ra.verdict}"
    corr = None
    if res.verdict == REFUTED and corrections:
        corr = try_corrections(use, bname, corrections)
    return Claim(theorem, step, text, tuple(hyps), verdict, evidence, corr, tuple(downstream),
                 id=cid, counterexample=res.counterexample, checker=bname,
                 scope=res.scope if verdict == res.verdict else "",
                 reading=reading if verdict == REFUTED or alt is not None else "",
                 standing=standing if verdict == REFUTED else None)


@dataclass(frozen=True)
class Skipped:
    """A printed-law claim not checked because the spec's law re-derives that step
    (``ctx.skip`` holds its id); :mod:`.laws` puts the law's own claim in its place."""

    id: str


def assumed_claim(cid, theorem, step, text, why) -> Claim:
    return Claim(theorem, step, text, (), ASSUMED, why, None, (), id=cid)


def custom_claim(cid, theorem, step, text, res: CheckResult, downstream=(), generic=True,
                 spec_test=None) -> Claim:
    verdict = ASSUMED if generic and res.verdict != REFUTED else res.verdict
    ev = ("hypothesis of the theorem (assumed)" + (f"; {res.evidence}" if res.evidence else "")
          if verdict == ASSUMED else res.evidence)
    return Claim(theorem, step, text, (), verdict, ev, None, tuple(downstream), id=cid,
                 counterexample=res.counterexample, checker=spec_test or "",
                 scope=res.scope if verdict == res.verdict else "")
