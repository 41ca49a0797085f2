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

import csv
import hashlib
import io
import json
import math
import os
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

GRID_NAMES = ("beta", "alpha", "tau")
DEFAULT_T_END = 20.0
DEFAULT_DT = 1e-3
DEFAULT_SEEDS = 10
RECORDS_PER_RUN = 250
MAX_BATCH = 50

KEY_COLUMNS = ("alpha", "beta", "tau", "seed")
STATUS_COLUMNS = ("status", "error", "message")
METRIC_COLUMNS = (
    "schema", "spec", "dynamics", "N", "m", "R", "d", "integrator", "dt",
    "t_end_requested", "t_end_reached", "failure_time", "failure_agents", "xstar_method",
    "center_error_tail_max", "min_distance", "edges_lost", "lambda2_min",
    "sign_switches_total", "wall_seconds", "agent_steps_per_second", "steps",
    "velocity_error_tail_max", "velocity_center_error_tail_max", "gain_ratio_max",
)
DERIVED_COLUMNS = ("max_phi_l1_max", "max_phi_linf_max", "W_tail_max", "W1_tail_max",
                   "W_final", "sign_switch_rate_mean", "run_seconds")
COLUMNS = KEY_COLUMNS + STATUS_COLUMNS + METRIC_COLUMNS + DERIVED_COLUMNS
STATUS_ERROR = "error"


class SweepError(ValueError):
    """Bad sweep input (the message names the option or file); exit 2 from the CLI."""


class GridError(SweepError):
    """A bad --grid token (the message names it)."""


# ---------------------------------------------------------------------------
# grid
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Axis:
    name: str
    values: tuple[float, ...]


def parse_grid(text: str) -> tuple[Axis, ...]:
    """``'beta=1:40:20,alpha=0:10:5'`` → axes; each token is name=start:stop:count with
    ``numpy.linspace(start, stop, count)`` values (stop included).  Raises GridError
    naming the bad token."""
    if not isinstance(text, str) or not text.strip():
        raise GridError("--grid: expected NAME=START:STOP:COUNT[,...], got an empty grid")
    axes: list[Axis] = []
    for raw in text.split(","):
        tok = raw.strip()
        if not tok:
            raise GridError(f"--grid: empty token in {text!r} (stray comma?)")
        name, eq, rng = tok.partition("=")
        name = name.strip()
        if not eq:
            raise GridError(f"--grid: token {tok!r} is not NAME=START:STOP:COUNT")
        if name not in GRID_NAMES:
            raise GridError(f"--grid: token {tok!r}: unknown name {name!r} "
                            f"(sweepable: {', '.join(GRID_NAMES)})")
        if any(a.name == name for a in axes):
            raise GridError(f"--grid: token {tok!r}: {name} appears twice")
        parts = rng.split(":")
        if len(parts) != 3:
            raise GridError(f"--grid: token {tok!r}: expected {name}=START:STOP:COUNT")
        try:
            start, stop = float(parts[0]), float(parts[1])
        except ValueError:
            raise GridError(f"--grid: token {tok!r}: START and STOP must be numbers") from None
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise GridError(f"--grid: token {tok!r}: START and STOP must be finite")
        try:
            count = int(parts[2])
        except ValueError:
            raise GridError(f"--grid: token {tok!r}: COUNT must be an integer >= 1, "
                            f"got {parts[2]!r}") from None
        if count < 1:
            raise GridError(f"--grid: token {tok!r}: COUNT must be an integer >= 1, got {count}")
        if count == 1 and start != stop:
            raise GridError(f"--grid: token {tok!r}: COUNT = 1 needs START = STOP")
        values = tuple(float(v) for v in np.linspace(start, stop, count))
        low = min(values)
        if name == "alpha" and low < 0:
            raise GridError(f"--grid: token {tok!r}: alpha must be >= 0")
        if name in ("beta", "tau") and low <= 0:
            raise GridError(f"--grid: token {tok!r}: {name} must be > 0")
        axes.append(Axis(name, values))
    return tuple(axes)


def check_axes(axes: Sequence[Axis], problem) -> None:
    """Grid names that the spec's dynamics cannot take (names the token's name)."""
    for a in axes:
        if a.name == "tau" and problem.dynamics != "single":
            raise GridError("--grid: tau is only used by the single integrator "
                            f"(spec {problem.name!r} is {problem.dynamics})")
        if a.name == "alpha" and problem.dynamics == "double" and min(a.values) <= 0:
            raise GridError("--grid: alpha must be > 0 for the double integrator (Eq. uswarm)")


def grid_points(axes: Sequence[Axis], problem) -> list[dict]:
    """Cartesian product (first axis slowest) as {alpha, beta, tau} dicts, the spec's
    gains filling the names not in the grid."""
    g = problem.gains
    base = {"alpha": float(g.alpha), "beta": float(g.beta),
            "tau": None if g.tau is None else float(g.tau)}
    pts = [dict(base)]
    for a in axes:
        pts = [{**p, a.name: v} for p in pts for v in a.values]
    return pts


def run_key(alpha, beta, tau, seed) -> tuple:
    return (float(alpha), float(beta), None if tau in (None, "") else float(tau), int(seed))


# ---------------------------------------------------------------------------
# worker side
# ---------------------------------------------------------------------------

_WORKER_CACHE: dict = {}


def sweep_problem(spec_text: str, settings: dict, tau):
    """The spec with the sweep's simulation settings and τ (workers and driver alike)."""
    from symbolic.spec import parse_spec
    from verify.sim.pipeline import with_overrides
    p = with_overrides(parse_spec(spec_text), t_end=settings["t_end"], dt=settings["dt"],
                       integrator=settings["integrator"], record_every=settings["record_every"])
    if tau is not None:
        p = replace(p, gains=replace(p.gains, tau=float(tau)))
    return p


def _context(spec_text: str, settings: dict, so_path: str, tau):
    key = (hashlib.sha256(spec_text.encode()).hexdigest(), json.dumps(settings, sort_keys=True),
           so_path, tau)
    ctx = _WORKER_CACHE.get(key)
    if ctx is None:
        from symbolic.assumptions import check_assumptions
        from symbolic.derive import derive
        from verify.sim.harness.loader import load_harness
        if not Path(so_path).is_file():
            raise FileNotFoundError(
                f"harness library {so_path} not found on this worker: workers load the "
                f"library the driver built, so they must see the sweep's --out directory")
        problem = sweep_problem(spec_text, settings, tau)
        der = derive(problem)     # metrics lambdify its terms once (NumericTerms.of)
        ctx = {"problem": problem, "der": der, "assumptions": check_assumptions(der),
               "lib": load_harness(Path(so_path), problem.name), "opt": {}}
        _WORKER_CACHE[key] = ctx
    return ctx


def _clean(text) -> str:
    """One physical CSV line per row: no newlines inside fields."""
    return " | ".join(str(text).splitlines()) if text is not None else ""


def _tail_max(t: np.ndarray, y: np.ndarray) -> float:
    if t.size == 0:
        return math.nan
    tail = (t >= t[0] + 0.75 * (t[-1] - t[0])) & np.isfinite(y)
    return float(np.max(y[tail])) if tail.any() else math.nan


def simulate_one(ctx: dict, alpha: float, beta: float, seed: int) -> dict:
    """One run: initial state of ``seed``, the C loop with run-time gains, metrics."""
    from verify.sim.harness.loader import simulate
    from verify.sim.initial import initial_state
    from verify.sim.metrics import compute_metrics
    from verify.sim.xstar import optimal_trajectory
    p, der = ctx["problem"], ctx["der"]
    sim = p.simulation
    x0, v0 = initial_state(p, seed)
    traj = simulate(ctx["lib"], x0, v0 if p.dynamics == "double" else None, sim.t_end, sim.dt,
                    sim.record_every, sim.integrator, alpha=alpha, beta=beta)
    tkey = (traj.t.size, traj.t.tobytes())
    opt = ctx["opt"].get(tkey)
    if opt is None:
        opt = optimal_trajectory(der, ctx["assumptions"], traj.t)
        if len(ctx["opt"]) < 64:
            ctx["opt"][tkey] = opt
    vals = compute_metrics(der, traj, opt).values
    row = {k: vals.get(k) for k in METRIC_COLUMNS}
    row["failure_agents"] = " ".join(str(a) for a in vals["failure_agents"])
    row["status"] = vals["status"]
    row["message"] = vals["message"]
    row["error"] = "" if vals["status"] == "ok" else vals["message"]
    with np.errstate(all="ignore"):
        row["max_phi_l1_max"] = float(np.nanmax(vals["max_phi_l1"]))
        row["max_phi_linf_max"] = float(np.nanmax(vals["max_phi_linf"]))
        row["sign_switch_rate_mean"] = float(np.nanmean(vals["sign_switch_rate"])) \
            if np.size(vals["sign_switch_rate"]) else math.nan
    t = np.asarray(vals["t"], float)
    W, W1 = np.asarray(vals["W"], float), np.asarray(vals["W1"], float)
    row["W_tail_max"] = _tail_max(t, W)
    row["W1_tail_max"] = _tail_max(t, W1)
    row["W_final"] = float(W[-1]) if W.size else math.nan
    return row


def run_batch(spec_text: str, settings: dict, so_path: str, tau, items) -> list[dict]:
    """Run ``items`` = [(alpha, beta, seed), ...] (all at this τ); one row per item.
    Never raises for a single run: its exception is recorded in the row."""
    rows = []
    try:
        ctx = _context(spec_text, settings, so_path, tau)
        ctx_error = None
    except Exception as exc:   # the whole batch cannot run (library missing, ...)
        ctx, ctx_error = None, exc
    for alpha, beta, seed in items:
        start = time.perf_counter()
        try:
            if ctx_error is not None:
                raise ctx_error
            row = simulate_one(ctx, alpha, beta, seed)
        except Exception as exc:
            row = {"status": STATUS_ERROR, "error": f"{type(exc).__name__}: {exc}",
                   "message": "run failed with an exception"}
        row.update({"alpha": float(alpha), "beta": float(beta), "tau": tau, "seed": int(seed),
                    "run_seconds": time.perf_counter() - start})
        rows.append(row)
    return rows


# ---------------------------------------------------------------------------
# runs.csv
# ---------------------------------------------------------------------------


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return _clean(v)


def rows_to_text(rows: Sequence[dict]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for r in rows:
        w.writerow([_fmt(r.get(c)) for c in COLUMNS])
    return buf.getvalue()


def append_rows(path: Path, rows: Sequence[dict]) -> None:
    """Append one batch: a single write of complete lines, then fsync."""
    text = rows_to_text(rows)
    new = not path.exists() or path.stat().st_size == 0
    if new:
        head = io.StringIO()
        csv.writer(head, lineterminator="\n").writerow(COLUMNS)
        text = head.getvalue() + text
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        data = text.encode()
        while data:
            n = os.write(fd, data)
            data = data[n:]
        os.fsync(fd)
    finally:
        os.close(fd)


def read_runs(path: Path) -> list[dict]:
    """Rows of runs.csv as dicts of strings.  A last line without its newline (a write
    cut short) is removed from the file; rows with the wrong field count are ignored."""
    if not path.exists():
        return []
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):
        cut = data.rfind(b"\n") + 1
        with open(path, "r+b") as f:
            f.truncate(cut)
        data = data[:cut]
    reader = csv.reader(io.StringIO(data.decode()))
    header = next(reader, None)
    if header is None:
        return []
    if tuple(header) != COLUMNS:
        raise SweepError(f"{path}: columns differ from this version of tvswarm sweep; "
                         f"use a new --out directory")
    return [dict(zip(header, r)) for r in reader if len(r) == len(header)]


def _float(s) -> float:
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def row_key(r: dict) -> tuple:
    return run_key(r["alpha"], r["beta"], r["tau"], r["seed"])


# ---------------------------------------------------------------------------
# driver
# ---------------------------------------------------------------------------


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


def _config_check(out: Path, config: dict) -> None:
    f = out / "sweep.json"
    if f.exists():
        old = json.loads(f.read_text()).get("config")
        if old is not None and old != config:
            diff = sorted(k for k in set(old) | set(config) if old.get(k) != config.get(k))
            raise SweepError(f"{out} holds a sweep with other settings ({', '.join(diff)}); "
                             f"use a new --out directory or the same settings to resume")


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
        raise UsageError(f"--seeds: must be an integer >= 1, got {seeds!r}")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 1):
        raise UsageError(f"--batch: must be an integer >= 1, got {batch!r}")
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


# ---------------------------------------------------------------------------
# summary and figures
# ---------------------------------------------------------------------------

#: (column, title, kind) of each figure; kind: share | log | lin
FIGURES = (
    ("share_ok", "share of runs with status ok", "share"),
    ("share_connected", "share of runs that kept every initial edge", "share"),
    ("share_collision_free", "share of runs without collision", "share"),
    ("center_error_tail_median", "median tail max centre error |x_bar - x*|", "log"),
    ("center_error_tail_max", "max tail max centre error |x_bar - x*|", "log"),
    ("W_tail_median", "median tail max of W (potential: formation)", "log"),
    ("W1_tail_median", "median tail max of W1 (tracking: 1/2|sum grad f_j|^2)", "log"),
    ("min_distance_min", "min distance over runs", "lin"),
    ("switch_rate_median", "median sign switches per unit time", "log"),
    ("velocity_error_tail_median", "median tail max velocity error max_i |v_i - v*|", "log"),
)


def summarize(rows: Sequence[dict], axes: Sequence[Axis], points: Sequence[dict]) -> list[dict]:
    groups: dict = {}
    for r in rows:
        groups.setdefault(row_key(r)[:3], []).append(r)
    out = []
    for p in points:
        rs = groups.get(run_key(p["alpha"], p["beta"], p["tau"], 0)[:3], [])
        sims = [r for r in rs if r["status"] != STATUS_ERROR]

        def col(name, rr=rs):
            v = np.array([_float(r[name]) for r in rr], float)
            return v[np.isfinite(v)]

        def stat(fn, name):
            v = col(name)
            return float(fn(v)) if v.size else math.nan

        s = {"alpha": p["alpha"], "beta": p["beta"], "tau": p["tau"], "runs": len(rs),
             "errors": len(rs) - len(sims),
             "share_ok": (sum(r["status"] == "ok" for r in rs) / len(rs)) if rs else math.nan,
             "share_connected": (sum(r["status"] != "edge_lost" and _float(r["edges_lost"]) == 0
                                     for r in sims) / len(sims)) if sims else math.nan,
             "share_collision_free": (sum(r["status"] != "collision" for r in sims) / len(sims))
             if sims else math.nan,
             "center_error_tail_median": stat(np.median, "center_error_tail_max"),
             "center_error_tail_max": stat(np.max, "center_error_tail_max"),
             "W_tail_median": stat(np.median, "W_tail_max"),
             "W1_tail_median": stat(np.median, "W1_tail_max"),
             "min_distance_min": stat(np.min, "min_distance"),
             "switch_rate_median": stat(np.median, "sign_switch_rate_mean"),
             "velocity_error_tail_median": stat(np.median, "velocity_error_tail_max"),
             "required_beta_sampled": stat(np.max, "max_phi_l1_max"),
             "gain_ratio_max": stat(np.max, "gain_ratio_max"),
             "run_seconds_median": stat(np.median, "run_seconds")}
        out.append(s)
    return out


def _write_summary(path: Path, summary: Sequence[dict], axes) -> None:
    if not summary:
        return
    cols = list(summary[0])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for s in summary:
        w.writerow([_fmt(s[c]) for c in cols])
    tmp = path.with_suffix(".tmp")
    tmp.write_text(buf.getvalue())
    os.replace(tmp, path)


def _edges(vals: np.ndarray) -> np.ndarray:
    if vals.size == 1:
        h = 0.5 * max(abs(vals[0]), 1.0)
        return np.array([vals[0] - h, vals[0] + h])
    mid = 0.5 * (vals[1:] + vals[:-1])
    return np.concatenate([[2 * vals[0] - mid[0]], mid, [2 * vals[-1] - mid[-1]]])


def _sampled_required(summary, dynamics) -> float:
    key = "required_beta_sampled" if dynamics == "single" else "gain_ratio_max"
    v = np.array([s[key] for s in summary], float)
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else math.nan


def plot_sweep(out: Path, axes: Sequence[Axis], summary: Sequence[dict], bounds: dict,
               problem) -> list[Path]:
    """Heat maps (2-D grid; a third axis: one figure per value) or curves (1-D grid) of
    each summary metric, with the certified β bound as a line where β is an axis."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    names = [a.name for a in axes]
    order = (["beta"] if "beta" in names else []) + [n for n in names if n != "beta"]
    ax_of = {a.name: a for a in axes}
    xname = order[0]
    yname = order[1] if len(order) > 1 else None
    facet = order[2] if len(order) > 2 else None
    figs: list[Path] = []
    sampled = _sampled_required(summary, problem.dynamics)
    index = {(s["alpha"], s["beta"], s["tau"]): s for s in summary}

    def lookup(vals: dict):
        p = {"alpha": float(problem.gains.alpha), "beta": float(problem.gains.beta),
             "tau": None if problem.gains.tau is None else float(problem.gains.tau)}
        p.update(vals)
        return index.get((p["alpha"], p["beta"], p["tau"]))

    def bound_at(tau):
        b = bounds.get(tau)
        if b is None and len(bounds) == 1:
            b = next(iter(bounds.values()))
        return b or {}

    def draw_beta_lines(ax, xs, ys_tau=None, spec_tau=None, vertical=True):
        xmax = max(ax_of["beta"].values)
        handles = []
        if ys_tau is not None:     # y axis is tau: bound per tau as a polyline
            cert = [bound_at(t).get("certified") for t in ys_tau]
            if all(c is not None for c in cert):
                handles += ax.plot(cert, ys_tau, "r-", lw=2, label="certified beta bound")
            return handles, [c for c in cert if c is not None]
        b = bound_at(spec_tau)
        shown, off = [], 0
        for key, style, label in (("certified", "r-", "certified beta bound"),
                                  ("weaker", "r:", "certified |phi|_inf bound")):
            v = b.get(key)
            if v is None or not math.isfinite(v):
                continue
            shown.append(v)
            if v <= 2 * xmax:
                handles.append(ax.axvline(v, color="r", ls=style[1:], lw=2, label=f"{label} {v:.3g}"))
            else:
                ax.annotate(f"{label} {v:.3g} (off the chart) ->", xy=(0.99, 0.03 + 0.06 * off),
                            xycoords="axes fraction", ha="right", fontsize=8, color="r",
                            bbox={"boxstyle": "round", "fc": "white", "alpha": 0.8})
                off += 1
        if math.isfinite(sampled):
            handles.append(ax.axvline(sampled, color="k", ls="--", lw=1.5,
                                      label=f"required beta along the runs {sampled:.3g}"))
        return handles, shown

    facets = [None] if facet is None else list(ax_of[facet].values)
    for col, title, kind in FIGURES:
        vals_all = np.array([s[col] for s in summary], float)
        if not np.isfinite(vals_all).any():
            continue
        for fv in facets:
            fixed = {} if fv is None else {facet: fv}
            suffix = "" if fv is None else f"_{facet}={fv:g}"
            fig, ax = plt.subplots(figsize=(7.5, 5.0))
            xs = np.array(ax_of[xname].values)
            tau_here = fixed.get("tau", problem.gains.tau)
            if yname is None:
                ys = np.array([(lookup({xname: x}) or {}).get(col, math.nan) for x in xs], float)
                ax.plot(xs, ys, "o-", label=col)
                ax.set_xlabel(xname)
                ax.set_ylabel(col)
                if kind == "log" and np.nanmin(np.where(ys > 0, ys, np.nan)) > 0 \
                        and np.all(ys[np.isfinite(ys)] > 0):
                    ax.set_yscale("log")
                if kind == "share":
                    ax.set_ylim(-0.05, 1.05)
                if xname == "beta":
                    draw_beta_lines(ax, xs, spec_tau=tau_here)
                ax.legend(fontsize=8, loc="best")
                name = f"curve_{col}{suffix}.png"
            else:
                ys_ax = np.array(ax_of[yname].values)
                Z = np.full((ys_ax.size, xs.size), np.nan)
                for i, y in enumerate(ys_ax):
                    for j, x in enumerate(xs):
                        s = lookup({xname: x, yname: y, **fixed})
                        if s is not None:
                            Z[i, j] = s[col]
                norm = None
                pos = Z[np.isfinite(Z) & (Z > 0)]
                if kind == "log" and pos.size and np.all(Z[np.isfinite(Z)] > 0) \
                        and pos.max() > 10 * pos.min():
                    norm = LogNorm(vmin=pos.min(), vmax=pos.max())
                kw = {"vmin": 0.0, "vmax": 1.0, "cmap": "RdYlGn"} if kind == "share" else \
                     {"cmap": "viridis", "norm": norm}
                mesh = ax.pcolormesh(_edges(xs), _edges(ys_ax), np.ma.masked_invalid(Z),
                                     shading="flat", **kw)
                fig.colorbar(mesh, ax=ax, label=col)
                if ys_ax.size <= 12:
                    ax.set_yticks(ys_ax)
                ax.set_xlabel(xname)
                ax.set_ylabel(yname)
                if xname == "beta":
                    handles, shown = draw_beta_lines(
                        ax, xs, ys_tau=ys_ax if yname == "tau" else None, spec_tau=tau_here)
                    lo, hi = _edges(xs)[[0, -1]]
                    extra = [v for v in shown if hi < v <= 2 * xs.max()]
                    if extra:
                        ax.set_xlim(lo, max(extra) * 1.04)
                    if handles:
                        ax.legend(fontsize=8, loc="upper right", framealpha=0.85)
                name = f"heatmap_{col}{suffix}.png"
            b = bound_at(tau_here)
            sub = f"{problem.name}, {len(summary)} grid points"
            if xname != "beta" and b.get("certified") is not None:
                sub += f"; certified beta bound {b['certified']:.3g} (spec beta {problem.gains.beta:g})"
            ax.set_title(f"{title}{'' if fv is None else f' ({facet} = {fv:g})'}\n{sub}", fontsize=9)
            fig.tight_layout()
            path = out / name
            fig.savefig(path, dpi=110)
            plt.close(fig)
            figs.append(path)
    return figs
