"""``tvswarm sweep SPEC --grid ... --out DIR``: gains over a grid × seeds on Dask."""

from __future__ import annotations

from verify.sim.pipeline import stderr_log
from verify.sweep import DEFAULT_DT, DEFAULT_SEEDS, DEFAULT_T_END, MAX_BATCH, parse_grid, run_sweep

from .options import (COMMAND_HELP, UsageError, add_horizon, add_integrator, add_region, add_spec,
                      parse_region)


def run(args) -> int:
    try:
        axes = parse_grid(args.grid)
        if args.workers is not None and args.workers < 1:
            raise UsageError(f"--workers: must be >= 1, got {args.workers}")
        res = run_sweep(args.spec, axes, args.out, seeds=args.seeds, t_end=args.t_end,
                        dt=args.dt, integrator=args.integrator, scheduler=args.scheduler,
                        n_workers=args.workers, batch=args.batch, region=parse_region(args.region),
                        run_timeout=args.run_timeout, log=stderr_log)
    except ValueError as exc:
        if isinstance(exc, UsageError):
            raise
        raise UsageError(str(exc)) from None
    total = len(res.rows)
    print(f"{total} runs ({res.executed} executed, {res.skipped} resumed from runs.csv, "
          f"{res.failed} not ok) in {res.wall_seconds:.1f} s "
          f"(Dask part {res.run_wall_seconds:.1f} s on {res.workers} worker(s))")
    for tau, b in res.bounds.items():
        lab = "" if tau is None else f" (tau = {tau:g})"
        print(f"certified beta bound{lab}: {b['certified']}" +
              (f"; weaker |phi|_inf bound {b['weaker']}" if b.get("weaker") is not None else "")
              + (f" (with lambda2 of the {b['lambda2']}; tvswarm check uses the certified "
                 f"lambda2 of the spec's own start)" if b.get("lambda2") else ""))
    print(f"runs: {res.csv}")
    print(f"summary: {res.out / 'summary.csv'}")
    for f in res.figures:
        print(f"figure: {f}")
    return 0


def add_parser(sub) -> None:
    s = sub.add_parser(
        "sweep", help=COMMAND_HELP["sweep"],
        description="Simulate the spec's closed loop in C at every grid point x seed (one "
                    "library per tau, alpha and beta given at run time) on a Dask cluster; "
                    "write DIR/runs.csv (one row per run, resumable) and heat maps of the "
                    "outcomes with the certified beta bound.")
    add_spec(s)
    s.add_argument("--grid", required=True, metavar="NAME=START:STOP:COUNT[,...]",
                   help="names among beta, alpha, tau; values numpy.linspace(START, STOP, COUNT)")
    s.add_argument("--seeds", type=int, default=DEFAULT_SEEDS, metavar="S",
                   help=f"initial states drawn with seeds 0..S-1 (default {DEFAULT_SEEDS})")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler address, e.g. tcp://10.0.0.5:8786 (default: a local "
                        "cluster, one worker per core); workers need a C compiler, not --out")
    s.add_argument("--workers", type=int, default=None, metavar="W",
                   help="local cluster size (default os.cpu_count())")
    s.add_argument("--batch", type=int, default=None, metavar="B",
                   help=f"runs per Dask task (default: about 8 tasks per worker, at most {MAX_BATCH})")
    s.add_argument("--run-timeout", type=float, default=None, metavar="SECONDS",
                   help="stop a run after SECONDS and record it with status timeout "
                        "(each run then goes in a forked child process; default: no limit)")
    add_horizon(s, t_end_help=f"horizon of each run (default {DEFAULT_T_END:g}, not the spec's)",
                dt_help=f"step of each run (default {DEFAULT_DT:g}, not the spec's)")
    add_integrator(s)
    add_region(s, "state region of the certified beta bound (as tvswarm check)")
    s.add_argument("--out", required=True, metavar="DIR")
    s.set_defaults(func=run)
