"""Gain sweeps: ``tvswarm sweep SPEC --grid 'beta=1:40:20,alpha=0:10:5' --seeds 100``.

Every grid point x seed is one closed-loop simulation in the C harness
(:mod:`verify.sim.harness`).  The harness is compiled ONCE per distinct τ and reused by
every run: α and β are given at run time (``tvs_run_args.gains`` in sim.c, which
assembles u of Eq. (usingleswarm) / Eq. (uswarm) from NAME_phi and NAME_potential_grad
exactly as NAME_control does); τ is folded into φ_i (Eq. usingleswarm), so each τ value
of the grid gets its own generated controller and library.

* Initial positions of seed k are ``verify.sim.initial.initial_state(problem, k)``,
  k = 0 .. seeds-1 (a spec with explicit ``simulation.positions`` ignores the seed).
* Each run's scalar metrics (:func:`verify.sim.metrics.compute_metrics`) plus a few
  scalars derived from its series (``W_tail_max``, ``W1_tail_max``, ``W_final``,
  ``max_phi_l1_max``, ``max_phi_linf_max``, ``sign_switch_rate_mean``) go to one row
  of ``DIR/runs.csv`` with ``status``, ``message`` and ``error``.  A run that raises is
  recorded with status ``error`` and the exception in ``error``; a run whose status is
  not ``ok`` (collision, edge_lost, nonfinite) has its message in ``error``.  Neither
  stops the sweep.
* Runs execute on Dask (:mod:`.cluster`): a ``distributed.LocalCluster`` (one
  single-threaded worker process per core) or the scheduler at ``--scheduler ADDRESS``,
  whose workers may be on other machines.  Seeds are batched (``--batch``) so that one
  task is a few seconds of work.  Nothing is shared but the network: the client
  generates the C once per τ and ships it with the tasks (:mod:`.bundle`); each worker
  compiles it once into its own temp dir and loads it; rows return to the client, and
  only the client writes DIR.  The client itself needs no C compiler.
* Faults: a worker that dies mid-sweep costs nothing (its batches run elsewhere); a run
  that hangs is stopped by ``--run-timeout SECONDS`` (:mod:`.isolate`) and recorded with
  status ``timeout``; a worker that cannot build the harness stops the sweep with an
  error naming it.
* Resume: rows are appended to runs.csv once per finished batch (one write, then
  fsync; one row per physical line).  Re-running the same command skips every run
  already in runs.csv (keyed by α, β, τ, seed); a partly written last line left by a
  crash (even SIGKILL of the client) is dropped, and no key is written twice.
  ``DIR/sweep.json`` holds the settings that must not change between a sweep and its
  resumption (spec text, t_end, dt, integrator, records); ``DIR/.sweep.lock`` keeps a
  second sweep from writing the same DIR at the same time.
* Figures: per metric one heat map over the grid (``heatmap_<metric>.png``; a curve
  ``curve_<metric>.png`` for a 1-D grid; a third axis gives one figure per value),
  with the β bound of the gain condition (:func:`verify.theory.gains.gain_report`, certified
  once per τ by interval arithmetic over the default region of Theorem theoremswarm's
  Remark) drawn as a line, and the β required along the simulated runs (max of
  ``max_phi_l1_max`` single, ``gain_ratio_max`` double, over the runs) dashed.

Defaults for sweeps: ``t_end = 20``, ``dt = 1e-3`` and about 250 records per run
(``record_every = steps / 250``) — long enough that the formation (W) and the tracking
(W1, centre error) settle on the paper's examples, short enough that a 20 x 5 x 100 run
sweep of examples/paper_single.toml takes minutes on two cores (bench/results.md).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

from .bundle import make_bundle
from .cluster import MAX_BATCH, connect, execute  # noqa: F401 (MAX_BATCH re-exported)
from .grid import Axis, SweepError, check_axes, grid_points
from .plots import plot_sweep
from .runner import sweep_problem
from .store import _config_check, read_runs, row_key, run_key, sweep_lock
from .summary import _write_summary, summarize

DEFAULT_T_END = 20.0
DEFAULT_DT = 1e-3
DEFAULT_SEEDS = 10
RECORDS_PER_RUN = 250


@dataclass(frozen=True)
class SweepResult:
    out: Path
    csv: Path
    rows: list             # rows (dicts of strings) of this grid x seeds
    summary: list          # one dict per grid point
    figures: list          # PNG paths
    executed: int          # runs executed by this call
    skipped: int           # runs found in runs.csv and skipped
    failed: int            # rows of this grid x seeds with status != ok
    wall_seconds: float    # whole call
    run_wall_seconds: float  # Dask part (submitting to last result)
    bounds: dict           # tau -> gain bounds
    workers: int


def _settings(problem, t_end, dt, integrator, records) -> dict:
    t_end = DEFAULT_T_END if t_end is None else float(t_end)
    dt = DEFAULT_DT if dt is None else float(dt)
    for name, v in (("--t-end", t_end), ("--dt", dt)):
        if not (math.isfinite(v) and v > 0):
            raise SweepError(f"{name}: must be a finite number > 0, got {v}")
    steps = math.ceil(t_end / dt - 1e-9)
    return {"t_end": t_end, "dt": dt,
            "integrator": integrator or problem.simulation.integrator,
            "record_every": max(1, int(round(steps / records)))}


def _bounds(der, region_arg) -> dict:
    from symbolic.assumptions import check_assumptions
    from verify.theory.gains import default_region, gain_report
    region = None
    if region_arg is not None:
        kind, radius = region_arg
        region = default_region(der, kind, radius)
    rep = gain_report(der, check_assumptions(der), region=region)
    out = {"condition": rep.condition, "region": rep.region,
           "certified": None if rep.certified is None else float(rep.certified.upper),
           "weaker": None if rep.weaker is None else float(rep.weaker.upper),
           # the seeds start from different graphs: the bound divides by the λ₂ every
           # connected graph on N nodes has (the path graph), not one start's λ₂
           "lambda2": None if der.problem.dynamics == "single" else
           f"path graph (worst connected graph on N nodes) = {rep.lambda2_path:.6g}"}
    return out


def run_sweep(spec: str | Path, axes: Sequence[Axis], out: str | Path, *,
              seeds: int = DEFAULT_SEEDS, t_end: float | None = None, dt: float | None = None,
              integrator: str | None = None, scheduler: str | None = None,
              n_workers: int | None = None, processes: bool = True, batch: int | None = None,
              records: int = RECORDS_PER_RUN, region=None, progress: bool | None = None,
              plots: bool = True, run_timeout: float | None = None,
              log: Callable[[str], None] = lambda m: None) -> SweepResult:
    """Run (or resume) the sweep of ``spec`` over ``axes`` x seeds 0..seeds-1 into ``out``."""
    from symbolic.spec import load_spec
    t0 = time.perf_counter()
    spec = Path(spec)
    base = load_spec(spec)                        # SpecError names the key
    spec_text = spec.read_text(encoding="utf-8")
    if not base.law.is_default:
        raise SweepError(f"law.blocks: tvswarm sweep runs the printed law only (run-time gains "
                         f"of Eq. usingleswarm / Eq. uswarm); this spec's law is "
                         f"{base.law.label!r} — compare laws with tvswarm compare")
    if not base.swarm.uniform:
        key = "swarm.formation" if base.swarm.formation is not None else "swarm.spacing"
        raise SweepError(f"{key}: tvswarm sweep assembles the control from the compiled "
                         f"potential, which has one spacing d; per-pair spacings d_ij are not "
                         f"swept (simulate them with tvswarm simulate)")
    check_axes(axes, base)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise SweepError(f"--seeds: must be an integer >= 1, got {seeds!r}")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
        raise SweepError(f"--batch: must be an integer >= 1, got {batch!r}")
    if run_timeout is not None:
        try:
            run_timeout = float(run_timeout)
        except (TypeError, ValueError):
            raise SweepError(f"--run-timeout: must be a number of seconds, got {run_timeout!r}") from None
        if not (math.isfinite(run_timeout) and run_timeout > 0):
            raise SweepError(f"--run-timeout: must be a finite number of seconds > 0, "
                             f"got {run_timeout!r}")
    settings = _settings(base, t_end, dt, integrator, records)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    client = cluster = None
    if scheduler:                # fail fast (exit 2 naming the address) before deriving
        client, cluster = connect(scheduler, n_workers, processes)
    try:
        with sweep_lock(out):
            return _run_locked(t0, spec, base, spec_text, axes, out, seeds, settings, scheduler,
                               n_workers, processes, batch, region, progress, plots,
                               run_timeout, log, client)
    finally:
        if client is not None:
            client.close()


def _run_locked(t0, spec, base, spec_text, axes, out, seeds, settings, scheduler, n_workers,
                processes, batch, region, progress, plots, run_timeout, log, client):
    from codegen.emit import generate
    from symbolic.derive import derive

    config = {"spec_sha256": hashlib.sha256(spec_text.encode()).hexdigest(), **settings}
    _config_check(out, config)
    points = grid_points(axes, base)
    if base.simulation.positions is not None and seeds > 1:
        log("note: the spec gives simulation.positions, so every seed starts the same")

    # one generated controller (and one gain bound) per distinct tau
    taus = sorted({p["tau"] for p in points}, key=lambda v: -1.0 if v is None else v)
    bundles, bounds = {}, {}
    for k, tau in enumerate(taus):
        problem = sweep_problem(spec_text, settings, tau)
        label = "" if tau is None else f" (tau = {tau:g})"
        log(f"[sweep] deriving and generating C for {problem.name}{label} ...")
        der = derive(problem)
        gen_dir = out / "build" / f"tau{k}" / "c"
        generate(der, gen_dir)
        bundles[tau] = make_bundle(gen_dir, problem.name)
        log(f"[sweep] certifying the gain condition over t in [0, {settings['t_end']:g}]{label} ...")
        bounds[tau] = _bounds(der, region)

    csv_path = out / "runs.csv"
    done = {row_key(r) for r in read_runs(csv_path)}
    wanted = [(p, s) for p in points for s in range(seeds)]
    pending = [(p, s) for p, s in wanted
               if run_key(p["alpha"], p["beta"], p["tau"], s) not in done]
    skipped = len(wanted) - len(pending)
    key = lambda t: "" if t is None else repr(t)  # noqa: E731
    (out / "sweep.json").write_text(json.dumps(
        {"config": config, "spec": str(spec), "grid": {a.name: list(a.values) for a in axes},
         "seeds": seeds, "bounds": {key(t): b for t, b in bounds.items()},
         "sources": {key(t): {"dir": str(out / "build" / f"tau{k}" / "c"),
                              "sha256": bundles[t].digest, "bytes": bundles[t].size}
                     for k, t in enumerate(taus)},
         "scheduler": scheduler, "run_timeout": run_timeout}, indent=1))

    executed, run_wall, workers = 0, 0.0, 0
    if pending:
        local = None
        if client is None:
            client, local = connect(None, n_workers, processes)
        try:
            executed, run_wall, workers = execute(
                client, pending, spec_text, settings, bundles, csv_path, done, batch,
                run_timeout, progress, log,
                f"scheduler {scheduler}" if scheduler else "local cluster")
        finally:
            if local is not None:
                client.close()
                local.close()
    else:
        log(f"[sweep] all {len(wanted)} runs already in {csv_path}")

    wanted_keys = {run_key(p["alpha"], p["beta"], p["tau"], s) for p, s in wanted}
    rows = [r for r in read_runs(csv_path) if row_key(r) in wanted_keys]
    summary = summarize(rows, axes, points, base.dynamics)
    _write_summary(out / "summary.csv", summary, axes)
    figures = plot_sweep(out, axes, summary, bounds, base) if plots else []
    failed = sum(1 for r in rows if r["status"] != "ok")
    return SweepResult(out, csv_path, rows, summary, figures, executed, skipped, failed,
                       time.perf_counter() - t0, run_wall, bounds, workers)
