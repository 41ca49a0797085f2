"""Gain sweeps: ``tvswarm sweep SPEC --grid 'beta=1:40:20,alpha=0:10:5' --seeds 100``.

Every grid point x seed is one closed-loop simulation in the C harness
(:mod:`verify.sim.harness`).  The harness is compiled ONCE per distinct τ and reused by
every run: α and β are given at run time (``tvs_simulate_gains`` in sim.c, which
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
* Runs execute on Dask: a ``distributed.LocalCluster`` (one single-threaded worker
  process per core) or the scheduler at ``--scheduler ADDRESS``.  Seeds are batched
  (``--batch``) so that one task is a few seconds of work.  The driver builds the
  libraries; a worker loads one from its path, so remote workers must see DIR (shared
  file system).
* Resume: rows are appended to runs.csv once per finished batch (one write, then
  fsync; one row per physical line).  Re-running the same command skips every run
  already in runs.csv (keyed by α, β, τ, seed); a partly written last line left by a
  crash is dropped.  ``DIR/sweep.json`` holds the settings that must not change
  between a sweep and its resumption (spec text, t_end, dt, integrator, records).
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
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

from .grid import Axis, SweepError, check_axes, grid_points
from .plots import plot_sweep
from .runner import run_batch, sweep_problem
from .store import STATUS_ERROR, _config_check, append_rows, read_runs, row_key, run_key
from .summary import _write_summary, summarize

DEFAULT_T_END = 20.0
DEFAULT_DT = 1e-3
DEFAULT_SEEDS = 10
RECORDS_PER_RUN = 250
MAX_BATCH = 50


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
           "weaker": None if rep.weaker is None else float(rep.weaker.upper)}
    return out


def _client(scheduler: str | None, n_workers: int | None, processes: bool):
    import logging

    from distributed import Client, LocalCluster
    if scheduler:
        return Client(scheduler), None
    n = n_workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_sweep(spec: str | Path, axes: Sequence[Axis], out: str | Path, *,
              seeds: int = DEFAULT_SEEDS, t_end: float | None = None, dt: float | None = None,
              integrator: str | None = None, scheduler: str | None = None,
              n_workers: int | None = None, processes: bool = True, batch: int | None = None,
              records: int = RECORDS_PER_RUN, region=None, progress: bool | None = None,
              plots: bool = True, log: Callable[[str], None] = lambda m: None) -> SweepResult:
    """Run (or resume) the sweep of ``spec`` over ``axes`` x seeds 0..seeds-1 into ``out``."""
    from symbolic.derive import derive
    from symbolic.spec import load_spec
    from verify.sim.pipeline import generate_and_build

    t0 = time.perf_counter()
    spec = Path(spec)
    base = load_spec(spec)                        # SpecError names the key
    spec_text = spec.read_text(encoding="utf-8")
    check_axes(axes, base)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise SweepError(f"--seeds: must be an integer >= 1, got {seeds!r}")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
        raise SweepError(f"--batch: must be an integer >= 1, got {batch!r}")
    settings = _settings(base, t_end, dt, integrator, records)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    config = {"spec_sha256": hashlib.sha256(spec_text.encode()).hexdigest(), **settings}
    _config_check(out, config)
    points = grid_points(axes, base)
    if base.simulation.positions is not None and seeds > 1:
        log("note: the spec gives simulation.positions, so every seed starts the same")

    # one library (and one gain bound) per distinct tau
    taus = sorted({p["tau"] for p in points}, key=lambda v: -1.0 if v is None else v)
    libs, bounds = {}, {}
    for k, tau in enumerate(taus):
        problem = sweep_problem(spec_text, settings, tau)
        label = "" if tau is None else f" (tau = {tau:g})"
        log(f"[sweep] deriving, generating and compiling {problem.name}{label} ...")
        der = derive(problem)
        libs[tau] = str(generate_and_build(der, out / "build" / f"tau{k}"))
        log(f"[sweep] certifying the gain condition over t in [0, {settings['t_end']:g}]{label} ...")
        bounds[tau] = _bounds(der, region)

    csv_path = out / "runs.csv"
    done = {row_key(r) for r in read_runs(csv_path)}
    wanted = [(p, s) for p in points for s in range(seeds)]
    pending = [(p, s) for p, s in wanted
               if run_key(p["alpha"], p["beta"], p["tau"], s) not in done]
    skipped = len(wanted) - len(pending)
    (out / "sweep.json").write_text(json.dumps(
        {"config": config, "spec": str(spec), "grid": {a.name: list(a.values) for a in axes},
         "seeds": seeds, "bounds": {("" if t is None else repr(t)): b for t, b in bounds.items()},
         "libraries": {("" if t is None else repr(t)): v for t, v in libs.items()}}, indent=1))

    executed, run_wall, workers = 0, 0.0, 0
    if pending:
        executed, run_wall, workers = _execute(pending, spec_text, settings, libs, csv_path,
                                               scheduler, n_workers, processes, batch,
                                               progress, log)
    else:
        log(f"[sweep] all {len(wanted)} runs already in {csv_path}")

    wanted_keys = {run_key(p["alpha"], p["beta"], p["tau"], s) for p, s in wanted}
    rows = [r for r in read_runs(csv_path) if row_key(r) in wanted_keys]
    summary = summarize(rows, axes, points)
    _write_summary(out / "summary.csv", summary, axes)
    figures = plot_sweep(out, axes, summary, bounds, base) if plots else []
    failed = sum(1 for r in rows if r["status"] != "ok")
    return SweepResult(out, csv_path, rows, summary, figures, executed, skipped, failed,
                       time.perf_counter() - t0, run_wall, bounds, workers)


def _batches(pending, batch: int | None, workers: int):
    by_tau: dict = {}
    for p, s in pending:
        by_tau.setdefault(p["tau"], []).append((p["alpha"], p["beta"], s))
    size = batch or max(1, min(MAX_BATCH, math.ceil(len(pending) / (8 * max(1, workers)))))
    for tau, items in by_tau.items():
        for k in range(0, len(items), size):
            yield tau, items[k:k + size]


def _execute(pending, spec_text, settings, libs, csv_path, scheduler, n_workers, processes,
             batch, progress, log):
    from distributed import as_completed
    from tqdm import tqdm

    client, cluster = _client(scheduler, n_workers, processes)
    try:
        workers = len(client.scheduler_info().get("workers", {})) or (n_workers or 1)
        log(f"[sweep] {len(pending)} runs on {workers} Dask worker(s) "
            f"({'scheduler ' + scheduler if scheduler else 'local cluster'}) ...")
        futures = {}
        for tau, items in _batches(pending, batch, workers):
            fut = client.submit(run_batch, spec_text, settings, libs[tau], tau, items, pure=False)
            futures[fut] = (tau, items)
        start = time.perf_counter()
        show = sys.stderr.isatty() if progress is None else progress
        with tqdm(total=len(pending), unit="run", desc="sweep", disable=not show,
                  file=sys.stderr) as bar:
            for fut in as_completed(list(futures)):
                tau, items = futures[fut]
                try:
                    rows = fut.result()
                except Exception as exc:   # the task itself died (e.g. a killed worker)
                    rows = [{"alpha": a, "beta": b, "tau": tau, "seed": s, "status": STATUS_ERROR,
                             "message": "task failed", "error": f"{type(exc).__name__}: {exc}"}
                            for a, b, s in items]
                append_rows(csv_path, rows)
                bar.update(len(rows))
                del futures[fut]
        return len(pending), time.perf_counter() - start, workers
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
