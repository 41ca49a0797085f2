"""``tvswarm codegen SPEC -o DIR``: the spec's controllers as C99; with ``--report``, their
code size and stack on the host and a Cortex-M4F (codegen.footprint)."""

from __future__ import annotations

import json
from pathlib import Path

from codegen import CodegenError
from codegen.atomic import OutputError, atomic_output
from codegen.c.real import float_cflags
from codegen.emit import generate
from codegen.footprint import FootprintError, footprints, render, to_json
from symbolic.spec import load_spec

from .options import (COMMAND_HELP, CheckFailed, UsageError, add_backend, add_force, add_scalar,
                      add_spec)


def run(args) -> int:
    problem = load_spec(args.spec)
    out = Path(args.o)
    if out.exists() and not out.is_dir():
        raise UsageError(f"-o: {out} exists and is not a directory")
    report_json = Path(args.report_json) if args.report_json else None
    if report_json is not None and report_json.is_dir():
        raise UsageError(f"--report-json: {report_json} is a directory")
    try:
        with atomic_output(out, force=args.force) as tmp:   # all files or none
            # a Problem: the casadi backend skips the SymPy derivation it does not read
            paths = generate(problem, tmp, backend=args.backend,
                             constants=args.constants, scalar=args.scalar)
    except CodegenError as exc:
        raise UsageError(f"codegen ({args.backend}): {exc}") from None
    except OutputError as exc:
        raise UsageError(f"-o: {exc}") from None
    for p in paths:
        print(out / p.relative_to(tmp))
    if args.report or report_json is not None:
        return report(out / f"{problem.name}.c",
                      f"{problem.name} ({args.backend} backend, {args.scalar})",
                      args.report, report_json,
                      float_cflags(problem.name) if args.scalar == "float" else ())
    return 0


def report(c_file: Path, title: str, show: bool, report_json: Path | None,
           extra_cflags: tuple[str, ...] = ()) -> int:
    """The footprint of the generated ``c_file``: printed (``--report``) and/or written as
    JSON; exit 1 when it does not build for a target or needs more than libm there."""
    try:
        fps = footprints(c_file, extra_cflags=extra_cflags)
    except FootprintError as exc:
        raise CheckFailed(f"--report: {exc}") from None
    if show:
        print()
        print(render(title, fps))
    if report_json is not None:
        report_json.parent.mkdir(parents=True, exist_ok=True)
        report_json.write_text(json.dumps({"title": title, "targets": to_json(fps)}, indent=1) + "\n")
    bad = [f"{f.target}: {', '.join(f.beyond_libm)}" for f in fps if f.beyond_libm]
    if bad:
        raise CheckFailed(f"--report: the controller needs more than libm ({'; '.join(bad)})")
    return 0


def add_parser(sub) -> None:
    g = sub.add_parser("codegen", help=COMMAND_HELP["codegen"],
                       description="Generate the C API (NAME_grad, NAME_hessian, NAME_phi, NAME_S, "
                                   "NAME_potential, NAME_potential_grad, NAME_control) for the spec "
                                   "into DIR, with a Makefile that builds libNAME.a.")
    add_spec(g)
    g.add_argument("-o", required=True, metavar="DIR", help="output directory (created if missing)")
    add_backend(g)
    g.add_argument("--constants", choices=("runtime", "compiled"), default="runtime",
                   help="runtime (default): alpha, beta, tau, R, d_ij, the law's epsilon, "
                        "gamma and the [parameters] are fields of NAME_params, changed at run "
                        "time; compiled: folded into the code (the former API)")
    add_scalar(g)
    add_force(g)
    g.add_argument("--report", action="store_true",
                   help="then compile NAME.c for the host and, when arm-none-eabi-gcc is "
                        "installed, for a Cortex-M4F, and print .text/.data/.bss and the worst "
                        "stack per function (-fstack-usage); exit 1 if it needs more than libm")
    g.add_argument("--report-json", default=None, metavar="FILE",
                   help="write that report as JSON to FILE (replaced if it exists)")
    g.set_defaults(func=run)
