"""``tvswarm codegen SPEC -o DIR``: the spec's controllers as C99."""

from __future__ import annotations

from pathlib import Path

from codegen import CodegenError
from codegen.atomic import OutputError, atomic_output
from codegen.emit import generate
from symbolic.derive import derive
from symbolic.spec import load_spec

from .options import UsageError, add_backend, add_force, add_scalar, add_spec


def run(args) -> int:
    problem = load_spec(args.spec)
    out = Path(args.o)
    if out.exists() and not out.is_dir():
        raise UsageError(f"-o: {out} exists and is not a directory")
    try:
        with atomic_output(out, force=args.force) as tmp:   # all files or none
            paths = generate(derive(problem), tmp, backend=args.backend,
                             scalar=args.scalar)
    except CodegenError as exc:
        raise UsageError(f"codegen ({args.backend}): {exc}") from None
    except OutputError as exc:
        raise UsageError(f"-o: {exc}") from None
    for p in paths:
        print(out / p.relative_to(tmp))
    return 0


def add_parser(sub) -> None:
    g = sub.add_parser("codegen", help="write the spec's controllers as C99 (NAME.h, NAME.c, Makefile)",
                       description="Generate the C API (NAME_grad, NAME_hessian, NAME_phi, NAME_S, "
                                   "NAME_potential, NAME_potential_grad, NAME_control) for the spec "
                                   "into DIR, with a Makefile that builds libNAME.a.")
    add_spec(g)
    g.add_argument("-o", required=True, metavar="DIR", help="output directory (created if missing)")
    add_backend(g)
    add_scalar(g)
    add_force(g)
    g.set_defaults(func=run)
