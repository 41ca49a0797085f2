"""``tvswarm check SPEC``: every step of both proofs and the gain condition on β.

Exit codes (docs/reference/errors.md):

* 0 — no failure below (or ``--report-only``);
* 1 — a check failed under ``--fail-on`` (default ``gains,conclusions,steps``): the gain
  condition on β is violated along the simulated run, a theorem conclusion fails, or a
  claim is refuted on the spec's own terms (its counterexample is built from the spec's
  costs, gains or potential, not from the paper's generic setting) and its stated
  correction does not repair it (``corrected`` counts those too);
* 2 — bad input, a start-state error (coincident agents, a disconnected initial
  neighbour graph: the same rule as ``simulate`` and ``compare``), or a spec whose φ_i is
  undefined (ERROR diagnoses: refused up front).

The rule reads only the report's data (``claims[k].verdict``, ``gains.verdict``) through
:func:`verdict_fails`, so a change of the verdict vocabulary is one edit here.
"""

from __future__ import annotations

import json
import sys

from symbolic import guard
from symbolic.assumptions import check_assumptions, skipped_report
from symbolic.derive import derive
from symbolic.spec import load_spec
from verify.sim.initial import InitialStateError, initial_state
from verify.sim.pipeline import UndefinedControllerError, refuse_undefined, stderr_log
from verify.theory.check_report import run_check
from verify.theory.gains import RUN_FACTOR, RunRegion, default_region

from .options import (COMMAND_HELP, CheckFailed, UsageError, add_budget, add_no_checks, add_region,
                      add_spec, budget_seconds, parse_region)

#: seconds after which unfinished proof steps are "not established" (``--budget``)
DEFAULT_BUDGET = 600.0

#: first words of the verdicts that fail `check` (claims: "refuted"; gains: "VIOLATED ...")
FAILING_WORDS = ("refuted", "violated")


def verdict_fails(verdict: str) -> bool:
    """True for a verdict that makes ``check`` exit 1: a claim ``"refuted"`` or a gain
    verdict ``"VIOLATED along the simulated trajectory"`` (case-insensitive, first word).

    >>> [verdict_fails(v) for v in ("refuted", "VIOLATED along the simulated trajectory",
    ...                             "proved", "holds along the simulated trajectory but not "
    ...                             "certified over the region", "not applicable")]
    [True, True, False, False, False]
    """
    words = str(verdict).split()
    return bool(words) and words[0].lower().strip(":,;") in FAILING_WORDS


def on_spec(claim) -> bool:
    """The claim was refuted on the spec's own terms, not in the paper's generic setting
    (its counterexample's ``source`` is not ``"generic"``; no counterexample: not generic)."""
    ce = getattr(claim, "counterexample", None)
    return ce is None or str(getattr(ce, "source", "spec")) != "generic"


#: what ``--fail-on`` can name (docs/how-to/read-proof-report.md, "Use it as a gate")
FAIL_ON = {
    "gains": "the gain condition on beta is VIOLATED along the simulated run",
    "conclusions": "a theorem conclusion FAILS for the spec (its chain has a refuted step "
                   "that no stated correction repairs)",
    "steps": "a step is refuted on the spec's own terms and its stated correction does not "
             "repair it and every step after it",
    "corrected": "also a step refuted as printed that holds under its stated correction "
                 "(the paper's typos: the strictest gate)",
}
#: the default gate: the user's spec fails, the paper's corrected typos do not
DEFAULT_FAIL_ON = ("gains", "conclusions", "steps")


def parse_fail_on(text: str) -> tuple[str, ...]:
    """``--fail-on`` as a tuple of :data:`FAIL_ON` names ("none": nothing fails)."""
    names = [w.strip() for w in str(text).split(",") if w.strip()]
    if names == ["none"]:
        return ()
    bad = [w for w in names if w not in FAIL_ON]
    if bad or not names:
        raise UsageError(f"--fail-on: unknown {', '.join(map(repr, bad)) or 'empty list'}; "
                         f"give a comma-separated list of {', '.join(FAIL_ON)}, or none")
    return tuple(dict.fromkeys(names))


def _corrected(c) -> bool:
    corr = getattr(c, "correction", None)
    return corr is not None and bool(corr.complete)


def failures(rep, fail_on=DEFAULT_FAIL_ON) -> list[str]:
    """One line per reason for exit code 1 under the gate ``fail_on`` (names of
    :data:`FAIL_ON`; empty list: exit 0)."""
    out = []
    g = rep.gains
    if "gains" in fail_on and g is not None and verdict_fails(g.verdict):
        out.append(f"gains.beta = {g.beta:g}: {g.verdict} (required beta sampled "
                   f"{g.sampled:.6g})" if g.sampled is not None else f"gains.beta: {g.verdict}")
    if "conclusions" in fail_on:
        for k in getattr(rep, "conclusions", ()):
            if k.status.level == "fails":
                out.append(f"{k.theorem}, conclusion {k.name!r}: FAILS ({k.status.reason})")
    for c in rep.claims:
        if not (verdict_fails(c.verdict) and on_spec(c)):
            continue
        if _corrected(c):
            if "corrected" in fail_on:
                out.append(f"{c.theorem}, step {c.step!r}: {c.verdict} as printed on the spec's "
                           f"own terms (holds if corrected: {c.correction.change})")
        elif "steps" in fail_on or "corrected" in fail_on:
            out.append(f"{c.theorem}, step {c.step!r}: {c.verdict} on the spec's own terms")
    return out


def run(args) -> int:
    problem = load_spec(args.spec)
    der = derive(problem)
    region = None
    spec_region = parse_region(args.region, run=True)
    try:
        if spec_region is not None and spec_region[0] == "run":
            if args.no_simulate:
                raise UsageError("--region run: needs the simulated run (drop --no-simulate)")
            if args.v_radius is not None:
                raise UsageError("--v-radius: not with --region run (the run's envelope gives "
                                 "the velocity radius too)")
            if spec_region[1] is not None and spec_region[1] < 1:
                raise UsageError(f"--region run:{spec_region[1]:g}: the factor must be >= 1 "
                                 "(the region must contain the run)")
            region = RunRegion(spec_region[1] or RUN_FACTOR)
        elif spec_region is not None or args.v_radius is not None:
            kind, radius = spec_region if spec_region is not None else ("ball", None)
            region = default_region(der, kind, radius, args.v_radius)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    budget = budget_seconds(args)
    fail_on = parse_fail_on(args.fail_on)
    quiet = args.json or args.no_progress
    log = stderr_log if not args.json else (lambda m: None)
    try:
        refuse_undefined(der)        # cheap: before proofs, simulation and certification
        if not args.no_simulate:
            initial_state(problem)   # a start-state error is bad input (exit 2), as compare
        with guard.budget(budget):   # one wall for the whole check (symbolic.guard)
            assumptions = skipped_report(der) if args.no_checks else check_assumptions(der)
            if not assumptions.skipped:  # the first result, before the proof steps (seconds)
                log(f"[{problem.name}] {assumption_line(assumptions)}")
            rep = run_check(problem, der=der, region=region, simulate=not args.no_simulate,
                            log=log, budget=budget, progress=None if quiet else _progress(),
                            assumptions=assumptions, progress_bar=not quiet)
    except (UndefinedControllerError, InitialStateError) as exc:
        raise UsageError(str(exc)) from None
    fails = failures(rep, fail_on)
    if args.json:
        doc = rep.to_dict()
        doc["failures"] = fails
        doc["fail_on"] = list(fail_on)
        doc["exit_code"] = 0 if args.report_only or not fails else 1
        print(json.dumps(doc, indent=1))
    else:
        print(rep.to_text(verbose=args.verbose))
        if fails:
            print("\ncheck failed (exit code " + ("1" if not args.report_only else
                                              "1, --report-only: 0")
                  + f") under --fail-on {','.join(fail_on)}:")
            print("\n".join(f"  {f}" for f in fails))
    if fails and not args.report_only:
        raise CheckFailed(f"{len(fails)} failure(s): {fails[0]}"
                          + (f" (and {len(fails) - 1} more)" if len(fails) > 1 else ""))
    sys.stdout.flush()
    return 0


def assumption_line(rep) -> str:
    """The assumption verdicts in one line (the report prints them in full).

    >>> from symbolic.assumptions import AssumptionReport, Verdict
    >>> assumption_line(AssumptionReport((Verdict("as1", None, True, "exact", ""),
    ...     Verdict("premise", 2, False, "exact", ""), Verdict("premise", 3, False, "exact", ""),
    ...     Verdict("defswarm", None, False, "exact", "")), None, None,
    ...     applies={"theoremswarm": (False, ["premise"])}))
    'assumptions: 1 hold, 3 FAIL (premise agents 2, 3; defswarm), 0 unknown; Theorem theoremswarm does NOT apply'
    """
    vs = rep.verdicts
    failed: dict = {}
    for v in vs:
        if v.holds is False:
            failed.setdefault(v.label, []).append(v.agent)
    shown = "; ".join(label + ("" if agents == [None] else " agent" + "s" * (len(agents) > 1)
                               + " " + ", ".join(str(a) for a in agents if a is not None))
                      for label, agents in failed.items())
    nfail = sum(map(len, failed.values()))
    text = (f"assumptions: {sum(v.holds is True for v in vs)} hold, {nfail} FAIL"
            + (f" ({shown})" if failed else "") + f", {sum(v.holds is None for v in vs)} unknown")
    return "; ".join([text] + [f"Theorem {thm} " + ("applies" if ok else "does NOT apply")
                               for thm, (ok, _) in rep.applies.items()])


def _progress():
    """One stderr line per step check: "[k] builder name"."""
    import sys
    count = [0]

    def show(name):
        count[0] += 1
        print(f"  check [{count[0]}] {name}", file=sys.stderr, flush=True)
    return show


def add_parser(sub) -> None:
    c = sub.add_parser("check", help=COMMAND_HELP["check"],
                       description="Check each claim of the proofs of Theorems theoremswarm and "
                                   "theoremswarmdouble (proved / refuted / numerical / assumed) "
                                   "and report the beta condition, sampled along a simulated run "
                                   "and certified by interval arithmetic over a region.  Exit 1 "
                                   "when beta is VIOLATED along the run or a claim is refuted on "
                                   "the spec's own terms (--report-only: exit 0); exit 2 for bad "
                                   "input or a spec whose phi_i is undefined.")
    add_spec(c)
    c.add_argument("--json", action="store_true",
                   help="print one JSON object (claims, gains, failures, exit_code)")
    add_region(c, "state region for the certified bound: ball of radius RADIUS around "
                  "x*(t) (default N*R), the box |x_k| <= HALF (default checks.x_box), or "
                  "run: FACTOR (default 1.25) x the envelope of the simulated run (positions "
                  "and velocities; a region the run stays in, not one a theorem makes "
                  "invariant). When the certified beta is over 10 x the sampled one, the "
                  "report says why and certifies it over the run's envelope as well",
               run=True)
    c.add_argument("--v-radius", type=float, default=None, metavar="W",
                   help="double integrator: |v_i - v*(t)| <= W in the region (default R)")
    c.add_argument("--no-simulate", action="store_true",
                   help="skip the simulated run (no sampled gain values)")
    add_budget(c, DEFAULT_BUDGET, "the whole check (assumptions, proof steps, the simulated "
                                  "run and the certificate)")
    c.add_argument("--no-progress", action="store_true",
                   help="do not print one progress line per step check on stderr")
    add_no_checks(c)
    c.add_argument("--verbose", action="store_true",
                   help="print counterexamples, evidence and the conclusions' chains in full "
                        "(default: shortened, with a note saying so)")
    c.add_argument("--fail-on", default=",".join(DEFAULT_FAIL_ON), metavar="WHAT",
                   help="what makes check exit 1, comma-separated (default "
                        f"{','.join(DEFAULT_FAIL_ON)}; none: never): "
                        + "; ".join(f"{k}: {v}" for k, v in FAIL_ON.items()))
    c.add_argument("--report-only", action="store_true",
                   help="exit 0 even when a check fails, the same as --fail-on none (the "
                        "report still lists what failed)")
    c.set_defaults(func=run)
