"""``tvswarm simulate SPEC --out DIR``: the closed loop in C; metrics.json, the recorded
trajectory (trajectory.npz, trajectory.csv) and plots.

Refuses (exit 2) a spec whose φ_i is undefined, with the diagnosis; warns (summary table,
stderr) when a theorem's premise fails or β is below the requirement sampled along the
run (``--certify``: also the certified requirement of ``tvswarm check``).

``--scalar float``: the closed loop runs the single-precision C controller (plant,
integrator and metrics in double; ``verify/sim/harness/float_shim.h``); DIR holds that
run's files, and DIR/precision.json the comparison of φ_i float vs double at the
records of a double run of the same spec (:mod:`verify.sim.precision`) with the double
run's metrics."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

from codegen.atomic import OutputError, atomic_output
from symbolic import guard
from symbolic.spec import load_spec
from verify.report.hints import law_line, run_hints
from verify.report.markdown import run_warnings, summary_table
from verify.report.plots import plot_result
from verify.sim.initial import InitialStateError
from verify.sim.pipeline import run_spec, stderr_log, with_overrides
from verify.sim.trajectory import CSV_MAX_ROWS, csv_rows

from .options import (COMMAND_HELP, UsageError, add_backend, add_budget, add_force, add_horizon,
                      add_integrator, add_no_checks, add_scalar, add_spec, budget_seconds,
                      require_positive)


def _certified(r):
    from verify.theory.gains import gain_report, run_envelope
    tr = r.trajectory
    return gain_report(r.derivation, r.assumptions, metrics=r.metrics.values, x0=tr.x[0],
                       envelope=run_envelope(r.derivation, r.assumptions, tr.t, tr.x, tr.v))


def _float_reference(r, backend: str, out: Path):
    """The double run of the same spec and the φ_i comparison (module docstring);
    writes ``out/precision.json``.  Returns (double run, PhiPrecision or None, note)."""
    from verify.sim.precision import phi_precision
    with tempfile.TemporaryDirectory(prefix="tvswarm-double-") as tmp:
        rd = run_spec(r.problem, Path(tmp), backend=backend, log=stderr_log, der=r.derivation,
                      assumptions=r.assumptions, write_files=False,
                      allow_undefined=True, checks=not r.assumptions.skipped)
    stderr_log(f"[{r.problem.name}] comparing phi_i float vs double at "
               f"{len(rd.trajectory.t)} records of the double run ...")
    try:
        prec, note = phi_precision(r.derivation, rd.trajectory, backend), ""
    except ValueError as exc:
        prec, note = None, str(exc)
    (out / "precision.json").write_text(json.dumps(
        {"phi": prec.to_dict() if prec else {"not_compared": note},
         "double_metrics": rd.metrics.to_dict()}, indent=1))
    return rd, prec, note


#: default ``--budget`` (seconds) of simulate's assumption checks: they run beside the C
#: compilation (about as long, cold) and the run, and the summary table reads their
#: verdicts, so they bound the first result (bench/latency.py)
SIMULATE_BUDGET = 3.0
#: seconds for the proof of a non-default [law] on the run, checked beside the plots
#: (as one law of ``tvswarm compare``; cached by law, spec and run)
LAW_PROOF_BUDGET = 40.0


def _plots_and_law_proof(r):
    """The plots, and for a non-default law its own proof on this run beside them
    (:mod:`verify.report.law_proofs`); returns (run with plots, proof entry or None)."""
    if r.problem.law.is_default:
        return plot_result(r), None
    from verify.report.law_proofs import ProofRunner
    with guard.budget(LAW_PROOF_BUDGET), ProofRunner(stderr_log) as prover:
        prover.submit("law", r)
        with guard.exempt():
            r = plot_result(r)
        return r, prover.result("law")


def run(args) -> int:
    budget = budget_seconds(args)
    problem = load_spec(args.spec)
    require_positive(args, "t_end", "dt")
    problem = with_overrides(problem, t_end=args.t_end, dt=args.dt, integrator=args.integrator)
    gains = None
    flt = args.scalar == "float"
    try:
        with atomic_output(Path(args.out), force=args.force) as tmp:   # all files or none
            r = run_spec(problem, tmp, backend=args.backend, log=stderr_log,
                         checks=not args.no_checks, scalar=args.scalar,
                         checks_budget=budget)
            # the result first: the metrics table does not wait for the plots (seconds)
            if flt:
                print("closed loop, float controller (this run's files):")
            print(summary_table([r], warnings=False), flush=True)
            stderr_log(f"[{problem.name}] drawing the plots ...")
            r, proof = _plots_and_law_proof(r)
            if args.animate:
                from verify.report.animation import animate
                stderr_log(f"[{problem.name}] drawing the animation ...")
                animate(r, tmp / "animation.gif")
            if flt:
                rd, prec, note = _float_reference(r, args.backend, tmp)
            if args.certify:
                stderr_log(f"[{problem.name}] certifying the gain condition (interval branch "
                           f"and bound) ...")
                gains = _certified(r)
    except OutputError as exc:
        raise UsageError(f"--out: {exc}") from None
    except (InitialStateError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    if flt:
        print("\nclosed loop, double controller (reference; precision.json):")
        print(summary_table([rd], warnings=False))
        print("\n" + (prec.line() if prec else f"phi float vs double: not compared ({note})"))
    if r.assumptions.skipped:
        print("assumptions: not checked (--no-checks): no verdict on as1 or the theorems' "
              "premises was computed")
    if not r.problem.law.is_default:
        print(law_line(r, proof))
    for w in run_warnings(r, gains):
        print(f"warning: {w}")
    for h in run_hints(r):
        print(h)
    if gains is not None:
        print(f"certified: {gains.verdict} (required beta <= "
              f"{gains.certified.upper:.6g} over {gains.region})" if gains.certified else
              f"certified: {gains.verdict}")
    for note in r.plot_notes:
        print(f"not plotted: {note}")
    out = Path(args.out)
    print(f"\nmetrics: {out / 'metrics.json'}")
    if csv_rows(r.trajectory) <= CSV_MAX_ROWS:
        print(f"trajectory: {out / 'trajectory.npz'}, {out / 'trajectory.csv'}")
    else:
        print(f"trajectory: {out / 'trajectory.npz'} (trajectory.csv not written: "
              f"{csv_rows(r.trajectory)} rows of records x agents > {CSV_MAX_ROWS})")
    if args.animate:
        print(f"animation: {out / 'animation.gif'}")
    if flt:
        print(f"precision: {out / 'precision.json'}")
    return 0 if r.trajectory.ok else 1


def add_parser(sub) -> None:
    s = sub.add_parser("simulate", help=COMMAND_HELP["simulate"],
                       description="Generate the spec's controller in C, compile it with the C "
                                   "simulation loop, run it and write DIR/metrics.json, "
                                   "DIR/trajectory.npz and DIR/trajectory.csv (t, x, v, W, W1, "
                                   "x*; the CSV up to 10^6 rows of records x agents) and PNG "
                                   "plots.  A spec whose phi_i is undefined is refused (exit 2); "
                                   "exit 1 when the run fails (collision, lost edge, non-finite "
                                   "value).")
    add_spec(s)
    s.add_argument("--out", required=True, metavar="DIR")
    add_horizon(s)
    add_integrator(s)
    add_backend(s)
    add_scalar(s)
    add_force(s)
    add_no_checks(s)
    add_budget(s, SIMULATE_BUDGET, "the assumption checks beside the C generation and the run ("
                                 "which does not wait for them)")
    s.add_argument("--animate", action="store_true",
                   help="also write DIR/animation.gif: the agents, their centre and x*(t) "
                        "(matplotlib's Pillow writer)")
    s.add_argument("--certify", action="store_true",
                   help="also certify the required beta over the region of tvswarm check "
                        "(interval branch and bound; can take a while)")
    s.set_defaults(func=run)
