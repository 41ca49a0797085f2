"""``tvswarm fuzz SPEC``: property-test one spec in the C harness (see
:mod:`verify.testing.fuzz`).  Exit 0: no counterexample, 1: counterexamples, 2: bad input
or a spec whose φ_i is undefined.  Properties that were not decided on some runs are
listed as ``skipped: NAME on K of N runs: REASON``."""

from __future__ import annotations

import sys
from pathlib import Path

from symbolic import guard
from symbolic.derive import derive
from symbolic.spec import load_spec
from verify.sim.pipeline import UndefinedControllerError, refuse_undefined
from verify.testing.fuzz import (DEFAULT_DT, DEFAULT_EXAMPLES, DEFAULT_T_END, HORIZON_FACTORS,
                                 fuzz, replay, report)   # Hypothesis (a dependency) is imported lazily

from .options import (COMMAND_HELP, UsageError, add_backend, add_budget, add_horizon, add_spec,
                      budget_seconds, require_positive)

#: default ``--budget`` (seconds) of the symbolic checks the properties rest on
DEFAULT_BUDGET = 60.0


def run(args) -> int:
    path = Path(args.spec)
    problem = load_spec(path)                    # SpecError -> exit 2 with the key
    try:
        refuse_undefined(derive(problem))        # phi_i undefined -> exit 2, the diagnosis
    except UndefinedControllerError as exc:
        raise UsageError(str(exc)) from None
    text = path.read_text(encoding="utf-8")
    require_positive(args, "t_end", "dt")
    if args.examples < 0:
        raise UsageError(f"--examples: must be >= 0, got {args.examples}")
    if not 0 <= args.seed < 2 ** 32:
        raise UsageError(f"--seed: must be in 0 .. 2**32-1, got {args.seed}")
    try:
        if args.replay:
            return replay(text, args.backend, not args.no_limit)
        t_end = DEFAULT_T_END if args.t_end is None else args.t_end
        dt = DEFAULT_DT if args.dt is None else args.dt
        if dt > t_end * min(HORIZON_FACTORS):
            raise UsageError(f"--dt: larger than the shortest horizon {t_end * min(HORIZON_FACTORS):g}")
        log = (lambda m: print(m, file=sys.stderr, flush=True))
        with guard.budget(budget_seconds(args)):
            fz, shrunk = fuzz(text, examples=args.examples, seed=args.seed, t_end=t_end,
                              dt=dt, backend=args.backend, limit=not args.no_limit,
                              progress=log)
    except ValueError as exc:       # e.g. an excluded start (coincident / disconnected)
        if isinstance(exc, UsageError):
            raise
        raise UsageError(str(exc)) from None
    out = Path(args.out) if args.out else Path("out") / "fuzz" / problem.name
    report(fz, shrunk, out)
    for line in skipped(fz):
        print(line)
    return 1 if shrunk else 0


def skipped(fz) -> list[str]:
    """One line per property that was not decided on some runs (``holds is None``, e.g.
    centre tracking for costs outside the theorem's class), with the reason."""
    why: dict[str, dict[str, int]] = {}
    for o in fz.memo.values():
        for name, r in o.results.items():
            if r.holds is None:
                why.setdefault(name, {}).setdefault(r.detail, 0)
                why[name][r.detail] += 1
    n = len(fz.memo)
    return [f"skipped: {name} on {count} of {n} runs: {detail}"
            for name, reasons in sorted(why.items()) for detail, count in reasons.items()]


def add_parser(sub) -> None:
    f = sub.add_parser(
        "fuzz", help=COMMAND_HELP["fuzz"],
        description="Property-test SPEC in the C harness: Hypothesis draws new random starts "
                    "(or jitters explicit positions), initial velocities, small changes of "
                    "beta and alpha (applied at run time) and of the horizon, checks "
                    "collision avoidance, connectivity, the gain condition, W "
                    "non-increasing, the centre envelope and velocity consensus, and prints "
                    "each failing property's shrunk counterexample with commands that "
                    "reproduce it.  Exit 0: none found, 1: counterexamples found, 2: bad input.")
    add_spec(f)
    f.add_argument("--examples", type=int, default=DEFAULT_EXAMPLES, metavar="N",
                   help=f"perturbations to try (default {DEFAULT_EXAMPLES}; each is one run)")
    f.add_argument("--seed", type=int, default=0, metavar="S",
                   help="seed of the search (default 0); the same seed gives the same runs")
    add_horizon(f, t_end_help=f"horizon of each run (default {DEFAULT_T_END:g}, scaled by the "
                              f"horizon perturbation {HORIZON_FACTORS})",
                dt_help=f"time step (default {DEFAULT_DT:g})")
    add_backend(f)
    f.add_argument("--out", default=None, metavar="DIR",
                   help="where counterexample specs are written (default out/fuzz/NAME)")
    f.add_argument("--no-limit", action="store_true",
                   help="skip the step-refinement re-check of a failing single-integrator "
                        "centre envelope (3 extra runs at h, h/4, h/16)")
    f.add_argument("--replay", action="store_true",
                   help="check exactly SPEC (its own start, gains, horizon, step) and exit")
    add_budget(f, DEFAULT_BUDGET, "the symbolic checks the properties rest on (a property "
                                  "whose premise was not established is skipped, with the reason)")
    f.set_defaults(func=run)
