"""The Dask tasks of a sweep (worker side): :func:`run_batch` runs a batch of
(α, β, seed) at one τ in the C harness, :func:`simulate_one` is one run (initial state
of the seed, the C loop with run-time gains, metrics of
:func:`verify.sim.metrics.compute_metrics` plus a few derived scalars).

A task carries the spec text, the settings and the generated C (:class:`.bundle.CBundle`),
never a path: the worker builds the library in its own cache
(:func:`.bundle.worker_library`) and keeps one derived problem and loaded library per
(C digest, spec, settings, τ) in this process.  A worker that cannot be set up (no C
compiler, ...) raises :class:`.bundle.WorkerSetupError` naming itself; a single run never
raises, its exception is recorded in its row.  With ``run_timeout`` each run is stopped
after that many seconds (:mod:`.isolate`).

Fault injection for tests (``TVSWARM_SWEEP_TEST_FAULT``, read by the process that runs
the simulation; unset in normal use, and then nothing happens): a comma-separated list of
``hang_seed=K`` (every run of seed K sleeps forever before simulating -- a hung run for
``--run-timeout``) and ``sleep=S`` (every run first sleeps S seconds -- a sweep slow
enough to be interrupted).  tests/test_sweep_cluster.py sets it on the workers it starts.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import replace

import numpy as np

from .bundle import CBundle, WorkerSetupError, worker_library, worker_name
from .isolate import run_isolated
from .store import METRIC_COLUMNS, STATUS_ERROR

FAULT_ENV = "TVSWARM_SWEEP_TEST_FAULT"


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


def _context(spec_text: str, settings: dict, bundle: CBundle, tau):
    key = (bundle.digest, hashlib.sha256(spec_text.encode()).hexdigest(),
           json.dumps(settings, sort_keys=True), tau)
    ctx = _WORKER_CACHE.get(key)
    if ctx is None:
        from symbolic.assumptions import check_assumptions
        from symbolic.derive import derive
        from verify.sim.harness.loader import load_harness
        so = worker_library(bundle)              # WorkerSetupError names this worker
        try:
            problem = sweep_problem(spec_text, settings, tau)
            der = derive(problem)     # metrics lambdify its terms once (NumericTerms.of)
            ctx = {"problem": problem, "der": der, "assumptions": check_assumptions(der),
                   "lib": load_harness(so, problem.name), "opt": {}, "worker": worker_name()}
        except Exception as exc:
            raise WorkerSetupError(f"worker {worker_name()} cannot prepare the sweep's "
                                   f"problem: {type(exc).__name__}: {exc}") from None
        _WORKER_CACHE[key] = ctx
    return ctx


def _test_fault(seed: int) -> None:
    """The ``TVSWARM_SWEEP_TEST_FAULT`` hook (module docstring); no-op when unset."""
    text = os.environ.get(FAULT_ENV, "").strip()
    if not text:
        return
    for part in text.split(","):
        name, _, value = part.strip().partition("=")
        if name == "sleep":
            time.sleep(float(value))
        elif name == "hang_seed" and int(value) == int(seed):
            while True:
                time.sleep(3600)


def _tail_max(t: np.ndarray, y: np.ndarray) -> float:
    if t.size == 0:
        return math.nan
    tail = (t >= t[0] + 0.75 * (t[-1] - t[0])) & np.isfinite(y)
    return float(np.max(y[tail])) if tail.any() else math.nan


def _warm(ctx: dict) -> None:
    """Before the first fork (:mod:`.isolate`): one two-step run in this process, so the
    lambdified terms the metrics use are made once here, not again in every child."""
    if ctx.get("warm"):
        return
    p = ctx["problem"]
    sim = p.simulation
    short = replace(p, simulation=replace(sim, t_end=2 * sim.dt, record_every=1))
    try:
        simulate_one({**ctx, "problem": short, "opt": {}}, p.gains.alpha, p.gains.beta, 0,
                     fault=False)
    except Exception:      # the real runs will record whatever goes wrong
        pass
    ctx["warm"] = True


def simulate_one(ctx: dict, alpha: float, beta: float, seed: int, *, fault: bool = True) -> dict:
    """One run: initial state of ``seed``, the C loop with run-time gains, metrics."""
    from verify.sim.harness.loader import simulate
    from verify.sim.initial import initial_state
    from verify.sim.metrics import compute_metrics
    from verify.sim.xstar import optimal_trajectory
    p, der = ctx["problem"], ctx["der"]
    sim = p.simulation
    if fault:
        _test_fault(seed)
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


def _failed_row(alpha, beta, tau, seed, status: str, reason: str, seconds: float,
                worker: str) -> dict:
    return {"alpha": float(alpha), "beta": float(beta), "tau": tau, "seed": int(seed),
            "status": status, "error": reason, "message": reason, "run_seconds": seconds,
            "worker": worker}


def run_batch(spec_text: str, settings: dict, bundle: CBundle, tau, items,
              run_timeout: float | None = None) -> list[dict]:
    """Run ``items`` = [(alpha, beta, seed), ...] (all at this τ); one row per item.
    Raises :class:`WorkerSetupError` when this worker cannot run any of them; never
    raises for a single run: its exception is recorded in its row."""
    ctx = _context(spec_text, settings, bundle, tau)
    worker = ctx["worker"]

    def one(alpha, beta, seed):
        start = time.perf_counter()
        try:
            row = simulate_one(ctx, alpha, beta, seed)
        except Exception as exc:
            row = {"status": STATUS_ERROR, "error": f"{type(exc).__name__}: {exc}",
                   "message": "run failed with an exception"}
        row.update({"alpha": float(alpha), "beta": float(beta), "tau": tau, "seed": int(seed),
                    "run_seconds": time.perf_counter() - start, "worker": worker})
        return row

    items = [tuple(it) for it in items]
    if run_timeout is None:
        return [one(*it) for it in items]
    _warm(ctx)
    return run_isolated(items, one, float(run_timeout),
                        lambda it, status, reason, secs: _failed_row(
                            it[0], it[1], tau, it[2], status, reason, secs, worker))
