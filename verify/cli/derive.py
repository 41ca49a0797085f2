"""``tvswarm derive SPEC``: every controller term per agent, with assumption verdicts."""

from __future__ import annotations

from symbolic.assumptions import check_assumptions, skipped_report
from symbolic.derive import derive
from symbolic.render import render_json, render_latex, render_text
from symbolic.spec import load_spec

from .options import add_no_checks, add_spec

RENDERERS = {"text": render_text, "latex": render_latex, "json": render_json}


def run(args) -> int:
    der = derive(load_spec(args.spec))
    rep = skipped_report(der) if args.no_checks else check_assumptions(der)
    print(RENDERERS[args.format](der, rep))
    return 0


def add_parser(sub) -> None:
    d = sub.add_parser("derive", help="derive every controller term per agent, with assumption verdicts",
                       description="Derive grad f_i, H_i, dgrad/dt, phi_i, S_i and the potential terms "
                                   "with SymPy, and check the theorems' assumptions.")
    add_spec(d)
    d.add_argument("--format", choices=tuple(RENDERERS), default="text")
    add_no_checks(d)
    d.set_defaults(func=run)
