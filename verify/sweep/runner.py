"""The Dask tasks of a sweep (worker side): :func:`run_batch` runs a batch of
(α, β, seed) at one τ in the C harness, :func:`simulate_one` is one run (initial state
of the seed, the C loop with run-time gains, metrics of
:func:`verify.sim.metrics.compute_metrics` plus a few derived scalars).  A worker keeps
one derived problem and loaded library per (spec, settings, library, τ).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from .store import METRIC_COLUMNS, STATUS_ERROR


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
