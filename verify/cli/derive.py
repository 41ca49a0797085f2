"""``tvswarm derive SPEC``: every controller term per agent, with assumption verdicts."""

from __future__ import annotations

from symbolic import guard
from symbolic.assumptions import check_assumptions, skipped_report
from symbolic.derive import derive
from symbolic.diagnostics import refuse_unused_state
from symbolic.render import render_json, render_latex, render_text
from symbolic.spec import load_spec

from .options import (COMMAND_HELP, CHECKS_BUDGET, add_budget, add_no_checks, add_spec,
                      budget_seconds)

RENDERERS = {"text": render_text, "latex": render_latex, "json": render_json}


def run(args) -> int:
    budget = budget_seconds(args)
    der = derive(refuse_unused_state(load_spec(args.spec)))   # phi_i undefined: exit 2
    if args.format == "text" and not args.no_checks:
        # the terms are the first result: printed before the checks run (the same text)
        print(render_text(der, None), end="", flush=True)
    if args.no_checks:
        rep = skipped_report(der)
    else:
        with guard.budget(budget):       # the checks only: the terms are printed regardless
            rep = check_assumptions(der)
    if args.format == "text" and not args.no_checks:
        print(rep.to_text())
    else:
        print(RENDERERS[args.format](der, rep))
    return 0


def add_parser(sub) -> None:
    d = sub.add_parser("derive", help=COMMAND_HELP["derive"],
                       description="Derive grad f_i, H_i, dgrad/dt, phi_i, S_i and the potential terms "
                                   "with SymPy, and check the theorems' assumptions.")
    add_spec(d)
    d.add_argument("--format", choices=tuple(RENDERERS), default="text")
    add_no_checks(d)
    add_budget(d, CHECKS_BUDGET, "the assumption checks")
    d.set_defaults(func=run)
