"""``tvswarm paper``: both examples of the paper's Section V end to end, with a report."""

from __future__ import annotations

from pathlib import Path

from codegen.atomic import OutputError
from symbolic import guard
from verify.report.paper import run_paper

from .options import COMMAND_HELP, UsageError, add_budget, add_force, budget_seconds

#: default ``--budget`` (seconds) of the checks and proofs of both examples
DEFAULT_BUDGET = 300.0


def run(args) -> int:
    budget = budget_seconds(args)
    try:
        with guard.budget(budget):
            return run_paper(Path(args.out), quick=args.quick, force=args.force)
    except OutputError as exc:
        raise UsageError(f"--out: {exc}") from None


def add_parser(sub) -> None:
    pp = sub.add_parser("paper", help=COMMAND_HELP["paper"],
                        description="Derive, generate, compile, simulate and check both examples "
                                    "of Section V and write a report with figures.")
    pp.add_argument("--out", default="out/paper", help="output directory (default out/paper)")
    pp.add_argument("--quick", action="store_true", help="short horizon (for smoke tests)")
    add_force(pp, "the output directory")
    add_budget(pp, DEFAULT_BUDGET, "the checks and proofs of both examples (the runs, figures "
                                   "and report are always produced)")
    pp.set_defaults(func=run)
