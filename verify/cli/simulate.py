"""``tvswarm simulate SPEC --out DIR``: the closed loop in C; metrics.json and plots."""

from __future__ import annotations

from pathlib import Path

from codegen.atomic import OutputError, atomic_output
from symbolic.spec import load_spec
from verify.report.markdown import summary_table
from verify.report.plots import plot_result
from verify.sim.initial import InitialStateError
from verify.sim.pipeline import run_spec, stderr_log, with_overrides

from .options import UsageError, add_backend, add_force, add_horizon, add_integrator, add_spec, require_positive


def run(args) -> int:
    problem = load_spec(args.spec)
    require_positive(args, "t_end", "dt")
    problem = with_overrides(problem, t_end=args.t_end, dt=args.dt, integrator=args.integrator)
    try:
        with atomic_output(Path(args.out), force=args.force) as tmp:   # all files or none
            r = plot_result(run_spec(problem, tmp, backend=args.backend, log=stderr_log))
    except OutputError as exc:
        raise UsageError(f"--out: {exc}") from None
    except (InitialStateError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    print(summary_table([r]))
    print(f"\nmetrics: {Path(args.out) / 'metrics.json'}")
    return 0 if r.trajectory.ok else 1


def add_parser(sub) -> None:
    s = sub.add_parser("simulate", help="simulate the closed loop in C; metrics.json and plots",
                       description="Generate the spec's controller in C, compile it with the C "
                                   "simulation loop, run it and write DIR/metrics.json and PNG plots.")
    add_spec(s)
    s.add_argument("--out", required=True, metavar="DIR")
    add_horizon(s)
    add_integrator(s)
    add_backend(s)
    add_force(s)
    s.set_defaults(func=run)
