"""``tvswarm compare SPEC --laws paper,pairwise,extension --out DIR``: the same start
under each control law (symbolic.law); DIR/compare.json, DIR/compare.md, figures."""

from __future__ import annotations

import math
from pathlib import Path

from codegen.atomic import OutputError, atomic_output
from symbolic import guard
from symbolic.spec import load_spec
from verify.report.compare import compare_laws
from verify.sim.initial import InitialStateError
from verify.sim.pipeline import stderr_log, with_overrides

from .options import (COMMAND_HELP, LAW_BLOCKS, LAW_SMOOTHINGS, UsageError, add_backend,
                      add_budget, add_force, add_horizon, add_spec, budget_seconds, floats,
                      require_positive)

#: default ``--budget`` (seconds) shared by the per-law proofs: with the runs beside
#: them and the report after them, 3 laws end within a minute (bench/latency.py)
DEFAULT_BUDGET = 40.0


def run(args) -> int:
    problem = load_spec(args.spec)
    require_positive(args, "t_end", "dt")
    problem = with_overrides(problem, t_end=args.t_end, dt=args.dt)
    laws = [s.strip() for s in args.laws.split(",") if s.strip()]
    if not laws:
        raise UsageError("--laws: give at least one law, e.g. paper,pairwise")
    epsilons = None
    if args.epsilon is not None:
        epsilons = floats(args.epsilon, "--epsilon")
        bad = [e for e in epsilons if not (0 < e < math.inf)]
        if bad:
            raise UsageError(f"--epsilon: each boundary-layer width must be a finite number "
                             f"> 0, got {bad[0]:g}")
        if len(set(epsilons)) != len(epsilons):
            raise UsageError("--epsilon: a width is given twice")
    budget = budget_seconds(args)
    try:
        with atomic_output(Path(args.out), force=args.force) as tmp, guard.budget(budget):
            doc = compare_laws(problem, laws, tmp, backend=args.backend, log=stderr_log,
                               proofs=not args.no_proof, epsilons=epsilons)
    except OutputError as exc:
        raise UsageError(f"--out: {exc}") from None
    except (InitialStateError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    for name, e in doc["laws"].items():          # each law's own target first
        t, m = e["target"], e["metrics"]
        err = "—" if t["value"] is None else f"{t['value']:.3g}"
        print(f"{name:32s} {e['status']:8s} {t['name'] + ' error':>21s} {err:>9s}  "
              f"conclusion: {t['conclusion']:17s} min distance {m['min_distance']:.3g}  "
              f"switches/s {m.get('sign_switches_per_second', float('nan')):.3g}")
    print(f"\n{doc['recommendation']['line']}")
    print(f"compare: {Path(args.out) / 'compare.md'}")
    return 0


def add_parser(sub) -> None:
    s = sub.add_parser("compare", help=COMMAND_HELP["compare"],
                       description="Run the spec from its own start under each law of --laws "
                                   "(blocks joined by '+', e.g. pairwise+boundary-tanh) and "
                                   "write DIR/compare.json, DIR/compare.md and figures.")
    add_spec(s)
    s.add_argument("--laws", required=True, metavar="LAWS",
                   help=f"comma-separated laws: {', '.join(LAW_BLOCKS)} and '+' combinations")
    s.add_argument("--out", required=True, metavar="DIR")
    add_horizon(s)
    add_backend(s)
    add_force(s)
    s.add_argument("--epsilon", metavar="E1,E2,...",
                   help=f"run every law with a boundary block ({', '.join(LAW_SMOOTHINGS)}) at "
                        "each boundary-layer width ε (named LAW@eps=E in compare.json); "
                        "compare.md gets the tracking error against ε")
    s.add_argument("--no-proof", action="store_true",
                   help="skip the per-law proof check (compare.json 'proof' says so)")
    add_budget(s, DEFAULT_BUDGET, "the per-law proofs (they run beside the simulations, "
                                  "which always finish)")
    s.set_defaults(func=run)
