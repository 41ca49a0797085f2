"""``tvswarm eval SPEC --agent I --t T --x ...``: one agent's terms at one point, SymPy
against the independent CasADi derivation."""

from __future__ import annotations

import json

import numpy as np

from symbolic.casadi_terms import casadi_functions
from symbolic.derive import derive
from symbolic.evaluate import TERMS, evaluate_agent
from symbolic.spec import load_spec

from .options import COMMAND_HELP, CheckFailed, UsageError, add_spec, floats

TOLERANCE = 1e-10   # largest relative difference |a - b| / max(1, |a|, |b|) accepted


def run(args) -> int:
    problem = load_spec(args.spec)
    if not 1 <= args.agent <= problem.N:
        raise UsageError(f"--agent: must be in 1..{problem.N}, got {args.agent}")
    x = floats(args.x, "--x")
    if len(x) != problem.m:
        raise UsageError(f"--x: expected {problem.m} values ({', '.join(problem.state)}), got {len(x)}")
    v = floats(args.v, "--v") if args.v is not None else None
    if v is not None and len(v) != problem.m:
        raise UsageError(f"--v: expected {problem.m} values, got {len(v)}")
    der = derive(problem)
    try:
        values = evaluate_agent(der, args.agent, args.t, x, v)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    funcs = casadi_functions(problem, args.agent)
    worst = 0.0
    vv = v if v is not None else [0.0] * problem.m
    for name in TERMS:
        ref = np.asarray(values[name], dtype=float).ravel()
        got = np.asarray(funcs[name](args.t, x, vv), dtype=float).ravel()
        diff = np.abs(ref - got) / np.maximum(1.0, np.maximum(np.abs(ref), np.abs(got)))
        worst = max(worst, float(diff.max()) if diff.size else 0.0)
    out = {k: values[k] for k in ("grad", "hessian", "grad_t", "phi_single", "phi_double", "S")}
    out["casadi_max_rel_diff"] = worst
    if args.json:
        print(json.dumps(out))
    else:
        for k, val in out.items():
            print(f"{k:>20}: {val}")
    if worst > TOLERANCE:
        raise CheckFailed(f"SymPy and CasADi disagree at this point (max rel diff {worst:.3e} > {TOLERANCE:g})")
    return 0


def add_parser(sub) -> None:
    e = sub.add_parser("eval", help=COMMAND_HELP["eval"],
                       description="Evaluate the SymPy terms of agent I at (t, x, v) and compare "
                                   "with the independent CasADi derivation.")
    add_spec(e)
    e.add_argument("--agent", type=int, required=True, metavar="I", help="agent index, 1..N")
    e.add_argument("--t", type=float, required=True, metavar="T")
    e.add_argument("--x", required=True, metavar="X1,...,Xm")
    e.add_argument("--v", default=None, metavar="V1,...,Vm", help="velocity (double integrator terms); default 0")
    e.add_argument("--json", action="store_true", help="print one JSON object")
    e.set_defaults(func=run)
