"""``tvswarm export SPEC --to casadi|fmu -o DIR``: the spec's controller for the tools
control engineers already use (docs/export.md).

* ``casadi``: ``NAME_control.casadi`` (``casadi.Function.load``), CasADi's C of it and
  ``libNAME_control.so`` (``casadi.external("NAME_control", "DIR/libNAME_control.so")``),
  :mod:`codegen.casadi_export`;
* ``fmu``: ``NAME_swarm.fmu``, the closed loop (:mod:`verify.sim.fmu`), and
  ``NAME_controller.fmu``, agent i's controller (:mod:`codegen.fmu.controller`), FMI 3.0
  Co-Simulation.
"""

from __future__ import annotations

from pathlib import Path

from codegen import ExportError
from codegen.atomic import OutputError, atomic_output
from symbolic.spec import load_spec
from verify.sim.initial import InitialStateError
from verify.sim.pipeline import UndefinedControllerError, refuse_undefined

from .options import COMMAND_HELP, UsageError, add_backend, add_force, add_scalar, add_spec

TARGETS = ("casadi", "fmu")


def _write(problem, target: str, tmp: Path, backend: str, scalar: str) -> list[Path]:
    if target == "casadi":
        from codegen.casadi_export import export_casadi
        return export_casadi(problem, tmp, scalar)
    from codegen.fmu.controller import export_controller_fmu
    from symbolic.derive import derive
    from verify.sim.fmu import export_swarm_fmu
    # a Problem: the casadi backend skips the SymPy derivation it does not read
    der = problem if backend == "casadi" else derive(problem)
    if backend != "casadi":
        refuse_undefined(der)
    return [export_swarm_fmu(der, tmp, backend, scalar),
            export_controller_fmu(der, tmp, backend, scalar)]


def run(args) -> int:
    problem = load_spec(args.spec)
    out = Path(args.o)
    if out.exists() and not out.is_dir():
        raise UsageError(f"-o: {out} exists and is not a directory")
    try:
        with atomic_output(out, force=args.force) as tmp:     # all files or none
            paths = _write(problem, args.to, tmp, args.backend, args.scalar)
    except ExportError as exc:
        raise UsageError(f"export --to {args.to}: {exc}") from None
    except OutputError as exc:
        raise UsageError(f"-o: {exc}") from None
    except (UndefinedControllerError, InitialStateError) as exc:
        raise UsageError(f"export --to {args.to}: {exc}") from None
    for p in paths:
        print(out / Path(p).relative_to(tmp))
    return 0


def add_parser(sub) -> None:
    g = sub.add_parser("export", help=COMMAND_HELP["export"],
                       description="casadi: agent i's control u_i (and dz_i/dt) as "
                                   "NAME_control.casadi and libNAME_control.so (CasADi's "
                                   "external-function ABI); fmu: the closed-loop swarm "
                                   "(NAME_swarm.fmu) and agent i's controller "
                                   "(NAME_controller.fmu), FMI 3.0 Co-Simulation.")
    add_spec(g)
    g.add_argument("--to", required=True, choices=TARGETS, help="the target")
    g.add_argument("-o", required=True, metavar="DIR", help="output directory (created if missing)")
    add_backend(g)
    add_scalar(g)
    add_force(g)
    g.set_defaults(func=run)
