"""The ``tvswarm`` command line.

Exit codes: 0 success, 1 a check failed (e.g. SymPy and CasADi disagree, a golden
file differs), 2 bad input (one-line error naming the key, agent or token).
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path
from typing import Sequence

from symbolic.expr import ExprError
from symbolic.spec import SpecError, load_spec


class UsageError(ValueError):
    """Bad command-line input (exit code 2)."""


class CheckFailed(RuntimeError):
    """A check that ran and failed (exit code 1)."""


def _floats(text: str, name: str) -> list[float]:
    try:
        vals = [float(s) for s in text.split(",") if s.strip() != ""]
    except ValueError:
        raise UsageError(f"{name}: expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise UsageError(f"{name}: expected comma-separated numbers, got {text!r}")
    return vals


# ---------------------------------------------------------------------------
# commands
# ---------------------------------------------------------------------------


def cmd_derive(args) -> int:
    from symbolic.assumptions import check_assumptions
    from symbolic.derive import derive
    from symbolic.render import render_json, render_latex, render_text

    problem = load_spec(args.spec)
    der = derive(problem)
    report = check_assumptions(der)
    render = {"text": render_text, "latex": render_latex, "json": render_json}[args.format]
    print(render(der, report))
    return 0


def cmd_eval(args) -> int:
    from symbolic.casadi_terms import casadi_functions
    from symbolic.derive import derive
    from symbolic.evaluate import TERMS, evaluate_agent

    problem = load_spec(args.spec)
    if not 1 <= args.agent <= problem.N:
        raise UsageError(f"--agent: must be in 1..{problem.N}, got {args.agent}")
    x = _floats(args.x, "--x")
    if len(x) != problem.m:
        raise UsageError(f"--x: expected {problem.m} values ({', '.join(problem.state)}), got {len(x)}")
    v = _floats(args.v, "--v") if args.v is not None else None
    if v is not None and len(v) != problem.m:
        raise UsageError(f"--v: expected {problem.m} values, got {len(v)}")
    der = derive(problem)
    try:
        values = evaluate_agent(der, args.agent, args.t, x, v)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    funcs = casadi_functions(problem, args.agent)
    import numpy as np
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
    if worst > 1e-10:
        raise CheckFailed(f"SymPy and CasADi disagree at this point (max rel diff {worst:.3e} > 1e-10)")
    return 0


def cmd_codegen(args) -> int:
    from codegen import CodegenError
    from codegen.emit import generate
    from symbolic.derive import derive
    from verify.atomic import OutputError, atomic_output

    problem = load_spec(args.spec)
    out = Path(args.o)
    if out.exists() and not out.is_dir():
        raise UsageError(f"-o: {out} exists and is not a directory")
    try:
        with atomic_output(out, force=args.force) as tmp:   # all files or none
            paths = generate(derive(problem), tmp, backend=args.backend)
    except CodegenError as exc:
        raise UsageError(f"codegen ({args.backend}): {exc}") from None
    except OutputError as exc:
        raise UsageError(f"-o: {exc}") from None
    for p in paths:
        print(out / p.relative_to(tmp))
    return 0


def cmd_simulate(args) -> int:
    from verify.initial import InitialStateError
    from verify.pipeline import run_spec, stderr_log, with_overrides
    from verify.report import summary_table

    problem = load_spec(args.spec)
    for name in ("t_end", "dt"):
        val = getattr(args, name)
        if val is not None and not (val > 0 and val < float("inf")):
            raise UsageError(f"--{name.replace('_', '-')}: must be a finite number > 0, got {val}")
    problem = with_overrides(problem, t_end=args.t_end, dt=args.dt, integrator=args.integrator)
    from verify.atomic import OutputError, atomic_output
    try:
        with atomic_output(Path(args.out), force=args.force) as tmp:   # all files or none
            r = run_spec(problem, tmp, backend=args.backend, log=stderr_log)
    except OutputError as exc:
        raise UsageError(f"--out: {exc}") from None
    except (InitialStateError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    print(summary_table([r]))
    print(f"\nmetrics: {Path(args.out) / 'metrics.json'}")
    return 0 if r.trajectory.ok else 1


def _region(args):
    from verify.gains import Region
    if args.region is None:
        return None
    kind, _, value = args.region.partition(":")
    if kind not in ("ball", "box"):
        raise UsageError(f"--region: expected ball[:RADIUS] or box[:HALF_WIDTH], got {args.region!r}")
    try:
        radius = float(value) if value else None
    except ValueError:
        raise UsageError(f"--region: {value!r} is not a number") from None
    return kind, radius


def cmd_check(args) -> int:
    from verify.check import report_json, run_check
    from verify.gains import default_region
    from symbolic.derive import derive

    problem = load_spec(args.spec)
    der = derive(problem)
    region = None
    spec_region = _region(args)
    try:
        if spec_region is not None or args.v_radius is not None:
            kind, radius = spec_region if spec_region is not None else ("ball", None)
            region = default_region(der, kind, radius, args.v_radius)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    from verify.pipeline import stderr_log
    rep = run_check(problem, der=der, region=region, simulate=not args.no_simulate,
                    log=stderr_log if not args.json else (lambda m: None))
    print(report_json(rep) if args.json else rep.render_text())
    return 0


def cmd_paper(args) -> int:
    from verify.atomic import OutputError
    from verify.paper import run_paper
    try:
        return run_paper(Path(args.out), quick=args.quick, force=args.force)
    except OutputError as exc:
        raise UsageError(f"--out: {exc}") from None


# ---------------------------------------------------------------------------
# parser
# ---------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="tvswarm",
        description="Symbolic verification and C code generation for distributed convex "
                    "optimization with swarm tracking (Rahili, Ren, Ghapani).")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    d = sub.add_parser("derive", help="derive every controller term per agent, with assumption verdicts",
                       description="Derive grad f_i, H_i, dgrad/dt, phi_i, S_i and the potential terms "
                                   "with SymPy, and check the theorems' assumptions.")
    d.add_argument("spec", help="TOML spec file")
    d.add_argument("--format", choices=("text", "latex", "json"), default="text")
    d.set_defaults(func=cmd_derive)

    e = sub.add_parser("eval", help="numeric values of the terms of one agent at one point",
                       description="Evaluate the SymPy terms of agent I at (t, x, v) and compare "
                                   "with the independent CasADi derivation.")
    e.add_argument("spec")
    e.add_argument("--agent", type=int, required=True, metavar="I", help="agent index, 1..N")
    e.add_argument("--t", type=float, required=True, metavar="T")
    e.add_argument("--x", required=True, metavar="X1,...,Xm")
    e.add_argument("--v", default=None, metavar="V1,...,Vm", help="velocity (double integrator terms); default 0")
    e.add_argument("--json", action="store_true", help="print one JSON object")
    e.set_defaults(func=cmd_eval)

    g = sub.add_parser("codegen", help="write the spec's controllers as C99 (NAME.h, NAME.c, Makefile)",
                       description="Generate the C API (NAME_grad, NAME_hessian, NAME_phi, NAME_S, "
                                   "NAME_potential, NAME_potential_grad, NAME_control) for the spec "
                                   "into DIR, with a Makefile that builds libNAME.a.")
    g.add_argument("spec")
    g.add_argument("-o", required=True, metavar="DIR", help="output directory (created if missing)")
    g.add_argument("--backend", choices=("sympy", "casadi"), default="sympy")
    g.add_argument("--force", action="store_true",
                   help="replace DIR if it exists and is not empty (build caches never need it)")
    g.set_defaults(func=cmd_codegen)

    s = sub.add_parser("simulate", help="simulate the closed loop in C; metrics.json and plots",
                       description="Generate the spec's controller in C, compile it with the C "
                                   "simulation loop, run it and write DIR/metrics.json and PNG plots.")
    s.add_argument("spec")
    s.add_argument("--out", required=True, metavar="DIR")
    s.add_argument("--t-end", type=float, default=None, metavar="T", help="override simulation.t_end")
    s.add_argument("--dt", type=float, default=None, metavar="DT", help="override simulation.dt")
    s.add_argument("--integrator", choices=("euler", "implicit-sgn", "implicit-sgn-coupled"),
                   default=None, help="override simulation.integrator")
    s.add_argument("--backend", choices=("sympy", "casadi"), default="sympy",
                   help="C backend for the controller (default sympy)")
    s.add_argument("--force", action="store_true",
                   help="replace DIR if it exists and is not empty (build caches never need it)")
    s.set_defaults(func=cmd_simulate)

    c = sub.add_parser("check", help="check every step of both proofs and the gain condition",
                       description="Check each claim of the proofs of Theorems theoremswarm and "
                                   "theoremswarmdouble (proved / refuted / numerical / assumed) "
                                   "and report the beta condition, sampled along a simulated run "
                                   "and certified by interval arithmetic over a region.")
    c.add_argument("spec")
    c.add_argument("--json", action="store_true", help="print one JSON object (claims, gains)")
    c.add_argument("--region", default=None, metavar="ball[:RADIUS]|box[:HALF]",
                   help="state region for the certified bound: ball of radius RADIUS around "
                        "x*(t) (default N*R) or the box |x_k| <= HALF (default checks.x_box)")
    c.add_argument("--v-radius", type=float, default=None, metavar="W",
                   help="double integrator: |v_i - v*(t)| <= W in the region (default R)")
    c.add_argument("--no-simulate", action="store_true",
                   help="skip the simulated run (no sampled gain values)")
    c.set_defaults(func=cmd_check)

    pp = sub.add_parser("paper", help="both examples of the paper's Section V end to end",
                        description="Derive, generate, compile, simulate and check both examples "
                                    "of Section V and write a report with figures.")
    pp.add_argument("--out", default="out/paper", help="output directory (default out/paper)")
    pp.add_argument("--quick", action="store_true", help="short horizon (for smoke tests)")
    pp.add_argument("--force", action="store_true",
                    help="replace the output directory if it exists and is not empty "
                         "(build caches never need it)")
    pp.set_defaults(func=cmd_paper)

    for module in _COMMAND_MODULES:
        importlib.import_module(module).add_parser(sub)
    return p


# Modules that add a sub-command with ``add_parser(subparsers)``; each sets
# ``func`` on its parser, which returns an exit code.
_COMMAND_MODULES: tuple[str, ...] = (
    "verify.sweep",
    "verify.fuzz",
)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (SpecError, ExprError, UsageError) as exc:
        print(f"tvswarm: error: {exc}", file=sys.stderr)
        return 2
    except CheckFailed as exc:
        print(f"tvswarm: check failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("tvswarm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
