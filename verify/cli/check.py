"""``tvswarm check SPEC``: every step of both proofs and the gain condition on β."""

from __future__ import annotations

import json

from symbolic.derive import derive
from symbolic.spec import load_spec
from verify.sim.pipeline import stderr_log
from verify.theory.check_report import run_check
from verify.theory.gains import default_region

from .options import UsageError, add_region, add_spec, parse_region


def run(args) -> int:
    problem = load_spec(args.spec)
    der = derive(problem)
    region = None
    spec_region = parse_region(args.region)
    try:
        if spec_region is not None or args.v_radius is not None:
            kind, radius = spec_region if spec_region is not None else ("ball", None)
            region = default_region(der, kind, radius, args.v_radius)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.budget is not None and not args.budget > 0:
        raise UsageError(f"--budget: must be a number of seconds > 0, got {args.budget}")
    quiet = args.json or args.no_progress
    rep = run_check(problem, der=der, region=region, simulate=not args.no_simulate,
                    log=stderr_log if not args.json else (lambda m: None),
                    budget=args.budget, progress=None if quiet else _progress())
    print(json.dumps(rep.to_dict(), indent=1) if args.json else rep.to_text())
    return 0


def _progress():
    """One stderr line per step check: "[k] builder name"."""
    import sys
    count = [0]

    def show(name):
        count[0] += 1
        print(f"  check [{count[0]}] {name}", file=sys.stderr, flush=True)
    return show


def add_parser(sub) -> None:
    c = sub.add_parser("check", help="check every step of both proofs and the gain condition",
                       description="Check each claim of the proofs of Theorems theoremswarm and "
                                   "theoremswarmdouble (proved / refuted / numerical / assumed) "
                                   "and report the beta condition, sampled along a simulated run "
                                   "and certified by interval arithmetic over a region.")
    add_spec(c)
    c.add_argument("--json", action="store_true", help="print one JSON object (claims, gains)")
    add_region(c, "state region for the certified bound: ball of radius RADIUS around "
                  "x*(t) (default N*R) or the box |x_k| <= HALF (default checks.x_box)")
    c.add_argument("--v-radius", type=float, default=None, metavar="W",
                   help="double integrator: |v_i - v*(t)| <= W in the region (default R)")
    c.add_argument("--no-simulate", action="store_true",
                   help="skip the simulated run (no sampled gain values)")
    c.add_argument("--budget", type=float, default=None, metavar="SECONDS",
                   help="time budget: checks not finished in time are reported as "
                        "'not established' (partial results)")
    c.add_argument("--no-progress", action="store_true",
                   help="do not print one progress line per step check on stderr")
    c.set_defaults(func=run)
