"""Metrics of one closed-loop run (what `metrics.json` holds).

Series are sampled at the run's records.  The "tail" is the last 25% of the
horizon that was actually simulated.

* ``center_error``       ‖(1/N)Σx_i − x*(t)‖ (Theorems theoremswarm/theoremswarmdouble, Eq. xvbound)
* ``velocity_error``     double: ‖(1/N)Σv_i − v*(t)‖;  ``velocity_spread``: max_i ‖v_i − v*(t)‖
  ``velocity_error_tail_max`` is the tail maximum of ``velocity_spread`` (every agent's
  velocity against v*, the theorem's claim "v_i approaches v*"), and
  ``velocity_center_error_tail_max`` that of ``velocity_error``
* ``min_distance``       over neighbour pairs and records (collision avoidance)
* ``edges_lost``         initial edges that reached R (connectivity maintenance)
* ``lambda2``            λ₂ of the neighbour graph's Laplacian
* ``max_phi_l1``         per agent, max over time of ‖φ_i‖₁ (Theorem theoremswarm: β ≥ ‖φ_i‖₁),
  also ``max_phi_linf`` (the weaker condition the proof's inequality needs)
* ``gain_ratio``         double: ‖(Π⊗I)Φ‖₂ / √λ₂ over time (Theorem theoremswarmdouble)
* ``W``, ``W1``           the Lyapunov functions of the proofs
* ``sign_switch_rate``   sign switches of the sgn arguments per unit time (chattering)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from symbolic.derive import Derivation
from symbolic.numeric import NumericTerms
from verify.sim.trajectory import Trajectory
from verify.sim.xstar import OptimalTrajectory

SCHEMA_VERSION = 1


@dataclass(frozen=True)
class Metrics:
    values: dict

    def to_dict(self) -> dict:
        return _jsonable(self.values)


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return f if math.isfinite(f) else (None if math.isnan(f) else ("inf" if f > 0 else "-inf"))
    if isinstance(obj, (np.integer,)):
        return int(obj)
    return obj


def phi_along(der: Derivation, traj: Trajectory) -> np.ndarray:
    """(K, N, m): φ_i at every record, evaluated from the SymPy programs
    (:class:`symbolic.numeric.NumericTerms`, lambdified once per derivation)."""
    terms = NumericTerms.of(der)
    K, N, m = traj.x.shape
    out = np.full((K, N, m), np.nan)
    for i in range(1, N + 1):
        v = traj.v[:, i - 1, :] if der.problem.dynamics == "double" else None
        out[:, i - 1, :] = terms.phi(i, traj.t, traj.x[:, i - 1, :], v)
    return out


def _tail(t: np.ndarray) -> np.ndarray:
    if t.size == 0:
        return np.zeros(0, bool)
    return t >= t[0] + 0.75 * (t[-1] - t[0])


def compute_metrics(der: Derivation, traj: Trajectory, opt: OptimalTrajectory) -> Metrics:
    p = der.problem
    t = traj.t
    ok = np.all(np.isfinite(traj.x.reshape(len(t), -1)), axis=1)
    tail = _tail(t) & ok
    center = traj.center()
    center_error = np.linalg.norm(center - opt.x, axis=1)
    lam2 = traj.lambda2()
    phi = phi_along(der, traj)
    with np.errstate(invalid="ignore"):
        phi_l1 = np.abs(phi).sum(axis=2)          # (K, N)
        phi_linf = np.abs(phi).max(axis=2)
    vals: dict = {
        "schema": SCHEMA_VERSION,
        "spec": p.name, "dynamics": p.dynamics, "N": p.N, "m": p.m,
        "alpha": p.gains.alpha, "beta": p.gains.beta, "tau": p.gains.tau,
        "R": p.swarm.R, "d": p.swarm.d,
        "integrator": traj.integrator, "dt": traj.dt,
        "t_end_requested": p.simulation.t_end, "t_end_reached": float(t[-1]),
        "status": traj.status, "message": traj.message,
        "failure_time": traj.failure_time, "failure_agents": list(traj.failure_agents),
        "xstar_method": opt.method,
        "t": t,
        "center_error": center_error,
        "center_error_tail_max": float(np.nanmax(center_error[tail])) if tail.any() else math.nan,
        "min_distance": float(np.nanmin(traj.min_distance)),
        "min_distance_series": traj.min_distance,
        "edges_lost": int(np.nanmax(traj.edges_lost)),
        "lambda2": lam2,
        "lambda2_min": float(np.nanmin(lam2)),
        "max_phi_l1": [float(np.nanmax(phi_l1[:, k])) for k in range(p.N)],
        "max_phi_linf": [float(np.nanmax(phi_linf[:, k])) for k in range(p.N)],
        "max_phi_l1_series": np.nanmax(phi_l1, axis=1),
        "W": traj.W, "W1": traj.W1,
        "sign_switch_rate": traj.switch_rate(),
        "sign_switches_total": traj.total_switches(),
        "wall_seconds": traj.wall_seconds,
        "agent_steps_per_second": (p.N * traj.steps / traj.wall_seconds
                                   if traj.wall_seconds > 0 else math.nan),
        "steps": traj.steps,
    }
    if p.dynamics == "double":
        mean_v = traj.v.mean(axis=1)
        verr = np.linalg.norm(mean_v - opt.v, axis=1)
        spread = np.linalg.norm(traj.v - opt.v[:, None, :], axis=2).max(axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = traj.pi_phi_norm / np.sqrt(lam2)
        vals.update({
            "velocity_error": verr,
            "velocity_spread": spread,
            "velocity_error_tail_max": float(np.nanmax(spread[tail])) if tail.any() else math.nan,
            "velocity_center_error_tail_max": float(np.nanmax(verr[tail])) if tail.any() else math.nan,
            "pi_phi_norm": traj.pi_phi_norm,
            "gain_ratio": ratio,
            "gain_ratio_max": float(np.nanmax(ratio)),
        })
    return Metrics(vals)
