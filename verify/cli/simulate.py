"""``tvswarm simulate SPEC --out DIR``: the closed loop in C; metrics.json, the recorded
trajectory (trajectory.npz, trajectory.csv) and plots.

Refuses (exit 2) a spec whose φ_i is undefined, with the diagnosis; warns (summary table,
stderr) when a theorem's premise fails or β is below the requirement sampled along the
run (``--certify``: also the certified requirement of ``tvswarm check``)."""

from __future__ import annotations

from pathlib import Path

from codegen.atomic import OutputError, atomic_output
from symbolic.spec import load_spec
from verify.report.markdown import run_warnings, summary_table
from verify.report.plots import plot_result
from verify.sim.initial import InitialStateError
from verify.sim.pipeline import run_spec, stderr_log, with_overrides

from .options import UsageError, add_backend, add_no_checks, add_force, add_horizon, add_integrator, add_spec, require_positive


def _certified(r):
    from verify.theory.gains import gain_report
    return gain_report(r.derivation, r.assumptions, metrics=r.metrics.values,
                       x0=r.trajectory.x[0])


def run(args) -> int:
    problem = load_spec(args.spec)
    require_positive(args, "t_end", "dt")
    problem = with_overrides(problem, t_end=args.t_end, dt=args.dt, integrator=args.integrator)
    gains = None
    try:
        with atomic_output(Path(args.out), force=args.force) as tmp:   # all files or none
            r = plot_result(run_spec(problem, tmp, backend=args.backend, log=stderr_log,
                                      checks=not args.no_checks))
            if args.certify:
                stderr_log(f"[{problem.name}] certifying the gain condition (interval branch "
                           f"and bound) ...")
                gains = _certified(r)
    except OutputError as exc:
        raise UsageError(f"--out: {exc}") from None
    except (InitialStateError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    print(summary_table([r], warnings=False))
    if r.assumptions.skipped:
        print("assumptions: not checked (--no-checks): no verdict on as1 or the theorems' "
              "premises was computed")
    for w in run_warnings(r, gains):
        print(f"warning: {w}")
    if gains is not None:
        print(f"certified: {gains.verdict} (required beta <= "
              f"{gains.certified.upper:.6g} over {gains.region})" if gains.certified else
              f"certified: {gains.verdict}")
    for note in r.plot_notes:
        print(f"not plotted: {note}")
    out = Path(args.out)
    print(f"\nmetrics: {out / 'metrics.json'}")
    print(f"trajectory: {out / 'trajectory.npz'}, {out / 'trajectory.csv'}")
    return 0 if r.trajectory.ok else 1


def add_parser(sub) -> None:
    s = sub.add_parser("simulate", help="simulate the closed loop in C; metrics.json, trajectory and plots",
                       description="Generate the spec's controller in C, compile it with the C "
                                   "simulation loop, run it and write DIR/metrics.json, "
                                   "DIR/trajectory.npz and DIR/trajectory.csv (t, x, v, W, W1, "
                                   "x*) and PNG plots.  A spec whose phi_i is undefined is "
                                   "refused (exit 2); exit 1 when the run fails (collision, lost "
                                   "edge, non-finite value).")
    add_spec(s)
    s.add_argument("--out", required=True, metavar="DIR")
    add_horizon(s)
    add_integrator(s)
    add_backend(s)
    add_force(s)
    add_no_checks(s)
    s.add_argument("--certify", action="store_true",
                   help="also certify the required beta over the region of tvswarm check "
                        "(interval branch and bound; can take a while)")
    s.set_defaults(func=run)
