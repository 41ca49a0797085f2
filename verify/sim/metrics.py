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
* ``lambda2``            λ₂ of the neighbour graph's Laplacian: dense at every record up to
  200 agents, else sparse (``scipy.sparse.linalg.eigsh``) at a few sampled records and
  NaN at the others; ``lambda2_method`` says which, ``lambda2_records`` how many records
  have it, and ``lambda2_min`` (and ``gain_ratio_max``) are over those records
* ``max_phi_l1``         per agent, max over time of ‖φ_i‖₁ (Theorem theoremswarm: β ≥ ‖φ_i‖₁),
  also ``max_phi_linf`` (the weaker condition the proof's inequality needs)
* ``gain_ratio``         double and law ``extension``: ‖(Π⊗I)Φ‖₂ / √λ₂ over time (Theorem
  theoremswarmdouble; extension: Φ of the double-integrator φ_i at the internal velocity)
* ``W``, ``W1``           the Lyapunov functions of the proofs; for the double integrator W1
  uses the corrected S_i = −H_i⁻¹(∂∇f_i/∂t + ∇f_i) (the printed + sign is refuted by
  ``tvswarm check``; the printed S_i stays ``AgentTerms.S`` / ``NAME_S``)
* ``sign_switch_rate``   sign switches of the sgn arguments per unit time (chattering);
  ``sign_switches_per_second`` the run's total over the simulated time
* ``law``                the control law's label (symbolic.law: ``paper`` or its blocks)
* ``weighted_center_error``  ‖(ΣA_i)⁻¹ΣA_i x_i − x*(t)‖ when every Hessian is a constant
  A_i (gradient A_i x + g_i(t)), whatever the law; ``weighted_center_error_tail_max``.
  With law ``weighted`` and antisymmetric swarm terms Σ A_i ẋ_i = Σ A_i φ_i (symbolic.law)
* ``formation_error``    over time, max over the initial pairs (r < R at t = 0) of
  |r_ij − d_ij| (``formation_error_mean``: their mean; ``formation_pairs``: how many);
  ``formation_error_tail_max``.  d_ij is the pair's desired spacing
  (``Swarm.spacing_matrix``: the scalar d, a ``[swarm] spacing`` table or a
  ``formation``; ``d_ij_values`` lists the distinct ones, ``spacing_uniform`` says if
  there is one).  (With a scalar d and N > m + 1 not every pair can sit at d: the
  potentials' equilibrium is the target, so this says how far the formation is from the
  spacing, not a pass/fail; a ``formation`` is realisable by construction.)
* ``formation_reached``  was the formation reached (:func:`formation_verdict`): True when
  the initial pairs' mean |r_ij − d_ij| (``formation_error_mean``) ends at or below
  ``formation_tol`` = FORMATION_TOL · d (d: the smallest d_ij); ``formation_verdict`` says it in words ("reached
  at t ≈ T", "froze away from d_ij at t ≈ T", "not reached by t_end (still decreasing)"),
  with ``formation_reached_at`` / ``formation_frozen_at`` (None if not)
* ``beta_max``           law ``adaptive``: the largest per-edge gain β_ij(t) reached
  (``beta_series``: max_ij β_ij per record); other laws: the fixed gain β
"""

from __future__ import annotations

from symbolic.derive import substitute_parameters as _substitute_parameters

import math
from dataclasses import dataclass

import numpy as np

from symbolic.derive import Derivation
from symbolic.geometry import pairs_within
from symbolic.numeric import NumericTerms
from symbolic.spacing import distinct
from verify.sim.trajectory import Trajectory, lambda2_method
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
    dyn = der.problem.kernel_dynamics
    # agents whose φ_i is one program (a cost without i, no [parameters]) in one call
    groups: dict = {}
    for i in range(1, N + 1):
        key = id(der.agent(i).phi(dyn)) if not der.problem.parameters else i
        groups.setdefault(key, []).append(i - 1)
    for idx in groups.values():
        idx = slice(0, N) if len(idx) == N else np.asarray(idx)
        first = 1 if isinstance(idx, slice) else int(idx[0]) + 1
        # law extension: phi_i is the double integrator's, at the internal velocity z_i,
        # which the single-integrator records hold as the applied u_i = z_i
        v = traj.v[:, idx, :] if dyn == "double" else None
        out[:, idx, :] = terms.phi(first, traj.t[:, None], traj.x[:, idx, :], v)
    return out


def _tail(t: np.ndarray) -> np.ndarray:
    if t.size == 0:
        return np.zeros(0, bool)
    return t >= t[0] + 0.75 * (t[-1] - t[0])


def compute_metrics(der: Derivation, traj: Trajectory, opt: OptimalTrajectory) -> Metrics:
    der = _substitute_parameters(der)   # [parameters] at the spec's values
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
        "R": p.swarm.R, "d": p.swarm.d, "spacing_uniform": p.swarm.uniform,
        "d_ij_values": list(distinct(p.swarm.spacing_matrix(p.N))) if not p.swarm.uniform
        else [p.swarm.d],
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
        "lambda2_method": lambda2_method(p.N, len(t), len(traj.lambda2_records())),
        "lambda2_records": len(traj.lambda2_records()),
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
    vals.update(law_metrics(der, traj, opt, tail))
    if p.kernel_dynamics == "double":
        mean_v = traj.v.mean(axis=1)
        verr = np.linalg.norm(mean_v - opt.v, axis=1)
        spread = np.linalg.norm(traj.v - opt.v[:, None, :], axis=2).max(axis=1)
        pi_phi = traj.pi_phi_norm
        if p.dynamics == "single":
            # law extension: ‖(Π⊗I_m)Φ‖₂ of the double-integrator φ_i at the internal
            # velocity (phi_along), the quantity of Theorem theoremswarmdouble's gain
            # condition for the closed loop (x, z)
            with np.errstate(invalid="ignore"):
                pi_phi = np.linalg.norm((phi - phi.mean(axis=1, keepdims=True))
                                        .reshape(len(t), -1), axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = pi_phi / np.sqrt(lam2)
        vals.update({
            "velocity_error": verr,
            "velocity_spread": spread,
            "velocity_error_tail_max": float(np.nanmax(spread[tail])) if tail.any() else math.nan,
            "velocity_center_error_tail_max": float(np.nanmax(verr[tail])) if tail.any() else math.nan,
            "pi_phi_norm": pi_phi,
            "gain_ratio": ratio,
            "gain_ratio_max": float(np.nanmax(ratio)),
        })
    return Metrics(vals)


def constant_weights(der: Derivation) -> list[np.ndarray] | None:
    """The constant Hessians A_i as float arrays, or None if some H_i is not constant."""
    der = _substitute_parameters(der)   # [parameters] at the spec's values
    from symbolic.derive import constant_hessians
    from symbolic.spec import SpecError
    A = der.weights
    if A is None:
        try:
            A = constant_hessians(der.problem, der.symbols, der.agents)
        except SpecError:
            return None
    floats: dict[int, np.ndarray] = {}     # agents sharing A_i: converted once
    for a in A:
        if id(a) not in floats:
            floats[id(a)] = np.array(a.tolist(), dtype=float)
    return [floats[id(a)] for a in A]


def weighted_center(A: list[np.ndarray], x: np.ndarray) -> np.ndarray:
    """(K, m): (Σ_i A_i)⁻¹ Σ_i A_i x_i at every record of x (K, N, m)."""
    A = np.asarray(A)
    Ax = np.tensordot(x, A, axes=([1, 2], [0, 2]))      # Σ_i A_i x_i: (K, m)
    return np.linalg.solve(A.sum(axis=0), Ax.T).T


#: the formation counts as reached when the initial pairs' mean |r_ij - d| <= FORMATION_TOL * d
FORMATION_TOL = 0.05
#: "froze": over the last FREEZE_WINDOW of the horizon the mean deviation fell by at most
#: FREEZE_FRACTION of its remaining gap to the tolerance
FREEZE_WINDOW, FREEZE_FRACTION = 0.25, 0.1


def formation_verdict(t, e, d: float) -> dict:
    """Was the formation reached?  ``e`` (K,) is the initial pairs' mean |r_ij − d_ij| over
    the records ``t`` (non-finite records, e.g. a failure record, are dropped); tol =
    FORMATION_TOL · d, e_end = the last value, gap = e_end − tol.

    * reached: e_end ≤ tol; ``formation_reached_at`` is the first time from which e stays
      ≤ tol;
    * froze away from d_ij at t ≈ T: e_end > tol and over the last FREEZE_WINDOW of the
      horizon e fell by at most FREEZE_FRACTION · gap (it stopped decreasing, up to a
      creep that would need more than 1/FREEZE_FRACTION such windows to close the gap);
      T (``formation_frozen_at``) is the earliest record time t_k after which e falls by
      at most FREEZE_FRACTION · gap more: e_k − min_{j ≥ k} e_j ≤ FREEZE_FRACTION · gap;
    * not reached by t_end (still decreasing): otherwise.

    With N > m + 1 the pairs cannot all sit at d, and the costs' pull (φ_i) can hold a
    formation compressed, so "froze" says that the spacing stopped approaching d, not why
    (the sgn term locking relative velocities, or an equilibrium of potential and costs)."""
    t, e = np.asarray(t, float), np.asarray(e, float)
    ok = np.isfinite(e) & np.isfinite(t)
    t, e = t[ok], e[ok]
    tol = FORMATION_TOL * d
    out = {"formation_tol": tol, "formation_reached": False, "formation_reached_at": None,
           "formation_frozen_at": None}
    if not e.size:
        out["formation_verdict"] = "no finite record"
        return out
    e_end = float(e[-1])
    if e_end <= tol:
        above = np.nonzero(e > tol)[0]
        k = 0 if not above.size else int(above[-1]) + 1
        out.update(formation_reached=True, formation_reached_at=float(t[k]),
                   formation_verdict=f"reached at t ≈ {t[k]:.3g} (mean |r_ij − d_ij| = "
                                     f"{e_end:.3g} ≤ {tol:.3g})")
        return out
    gap = e_end - tol
    span = float(t[-1] - t[0])
    w = t >= t[-1] - FREEZE_WINDOW * span
    if span > 0 and float(np.max(e[w])) - e_end <= FREEZE_FRACTION * gap:
        tail_min = np.minimum.accumulate(e[::-1])[::-1]
        k = int(np.nonzero(e - tail_min <= FREEZE_FRACTION * gap)[0][0])
        out.update(formation_frozen_at=float(t[k]),
                   formation_verdict=f"froze away from d_ij at t ≈ {t[k]:.3g} (mean |r_ij − d_ij| "
                                     f"= {e_end:.3g} > {tol:.3g})")
    else:
        out["formation_verdict"] = (f"not reached by t_end (still decreasing: mean "
                                    f"|r_ij − d_ij| = {e_end:.3g} > {tol:.3g})")
    return out


#: cells (pairs x m x records) per block of :func:`formation_deviation`: its memory
_BLOCK_CELLS = 1 << 22


def formation_deviation(x: np.ndarray, ii: np.ndarray, jj: np.ndarray,
                        dij: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(max, mean), each (K,): over the pairs (ii[k], jj[k]) (0-based) whose desired
    spacings are dij (P,) (Definition defswarm's d_ij), the max and the mean of
    |r_ij − d_ij| at every record of x (K, N, m).  The agents' paths are gathered whole
    ((N, m, K): each pair reads two contiguous rows), a block of pairs at a time."""
    K, _, m = x.shape
    P = len(ii)
    xt = np.ascontiguousarray(np.moveaxis(x, 0, -1))          # (N, m, K)
    dmax, dsum = np.full(K, -np.inf), np.zeros(K)
    step = max(1, _BLOCK_CELLS // max(1, m * K))
    for s in range(0, P, step):
        rel = xt[ii[s:s + step]] - xt[jj[s:s + step]]          # (block, m, K)
        dev = np.abs(np.sqrt(np.einsum("pmk,pmk->pk", rel, rel)) - dij[s:s + step, None])
        dmax = np.maximum(dmax, dev.max(axis=0))
        dsum += dev.sum(axis=0)
    return dmax, dsum / P


def law_metrics(der: Derivation, traj: Trajectory, opt: OptimalTrajectory,
                tail: np.ndarray) -> dict:
    """The metrics that compare laws (module docstring): weighted centre, formation,
    switches per second, β reached."""
    der = _substitute_parameters(der)   # [parameters] at the spec's values
    p = der.problem
    t = traj.t
    out: dict = {"law": p.law.label}
    span = float(t[-1] - t[0]) if t.size else 0.0
    out["sign_switches_per_second"] = traj.total_switches() / span if span > 0 else math.nan
    A = constant_weights(der)
    if A is not None:
        with np.errstate(invalid="ignore"):
            err = np.linalg.norm(weighted_center(A, traj.x) - opt.x, axis=1)
        out["weighted_center_error"] = err
        out["weighted_center_error_tail_max"] = (float(np.nanmax(err[tail])) if tail.any()
                                                 else math.nan)
    ii, jj, _ = pairs_within(traj.x[0], p.swarm.R)
    out["formation_pairs"] = int(ii.size)
    if ii.size:
        dij = np.asarray(p.swarm.pair_spacings(ii.tolist(), jj.tolist()), dtype=float)
        dmax, dmean = formation_deviation(traj.x, ii, jj, dij)
        out["formation_error"] = dmax
        out["formation_error_mean"] = dmean
        out["formation_error_tail_max"] = (float(np.nanmax(dmax[tail])) if tail.any()
                                           else math.nan)
        out.update(formation_verdict(t, out["formation_error_mean"], p.swarm.d))
    else:
        out.update(formation_reached=None, formation_verdict="no initial pairs",
                   formation_tol=FORMATION_TOL * p.swarm.d, formation_reached_at=None,
                   formation_frozen_at=None)
    z = traj.extra.get("law_state")
    prog = p.law.program(p.dynamics)
    if prog.edge_gains and z is not None and z.size:
        off = prog.offset("beta_edge", p.m, p.N)
        beta = z[..., off:off + p.N]              # beta_ij, (K, N, N)
        out["beta_series"] = beta.max(axis=(1, 2))
        out["beta_max"] = float(np.nanmax(beta))
    else:
        out["beta_max"] = p.gains.beta
    if prog.estimator is not None and z is not None and z.size:
        out.update(estimator_metrics(der, traj, opt, tail))
    return out


def estimator_signals(der: Derivation, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """(r, yhat), each (K, N, q): every agent's own signal r_i and estimate ŷ_i = ζ_i + r_i
    at every record (law estimator), from :meth:`symbolic.numeric.NumericTerms.signals`
    in a batch per agent."""
    from symbolic.numeric import NumericTerms
    terms = NumericTerms.of(der)
    z = traj.extra["law_state"]
    r = np.zeros_like(z)
    with np.errstate(all="ignore"):
        for i in range(traj.x.shape[1]):
            v = traj.v[:, i] if der.problem.kernel_dynamics == "double" else None
            r[:, i] = terms.signals(i + 1, traj.t, traj.x[:, i], z[:, i], v)
    return r, z + r


def estimator_metrics(der: Derivation, traj: Trajectory, opt: OptimalTrajectory,
                      tail: np.ndarray) -> dict:
    """The estimator's metrics (law estimator): its spread max_q (max_i ŷ_iq − min_i ŷ_iq)
    per record, every agent's error max_i ‖x_i − x*‖ (the consensus goal), and the gain
    the estimator needs, sampled: β > ½ Σ_i |ṙ_iq − mean_j ṙ_jq| (componentwise; the
    checker's step E.H.gain), with ṙ by finite differences of the records (so a sampled,
    noisy estimate, never a bound), over the run's second half, and since when it holds."""
    p = der.problem
    est = p.law.program(p.dynamics).estimator
    r, y = estimator_signals(der, traj)
    t = traj.t
    m = p.m
    c = m if est.centre else 0          # the centre estimate's components come first
    agreed_at = None
    with np.errstate(all="ignore"):
        spread = np.nanmax(np.ptp(y, axis=1), axis=1)
        agent_err = np.linalg.norm(traj.x - opt.x[:, None, :], axis=2).max(axis=1)
        dt = np.diff(t)
        need = math.nan
        if dt.size and np.all(dt > 0):
            rd = np.diff(r, axis=0) / dt[:, None, None]
            dev = np.abs(rd - rd.mean(axis=1, keepdims=True)).sum(axis=1) / 2.0   # (K-1, q)
            rest = np.ones(len(dev), bool)
            if c:
                # the cascade: the Hessian and drive signals are evaluated at the centre
                # estimates, which move at up to beta * (N - 1) until they agree; their
                # requirement counts from then on (the centre's own from t = 0)
                floor = 10.0 * p.gains.beta * traj.dt * p.N
                ok = np.nanmax(np.ptp(y[:, :, :c], axis=1), axis=1) <= floor
                first = int(np.argmax(ok)) if ok.any() else len(t)
                agreed_at = float(t[first]) if first < len(t) else None
                rest = np.arange(len(dev)) >= first
            dev[~rest, c:] = 0.0
            series = np.nanmax(dev, axis=1)                 # per record interval
            half = t[:-1] >= t[0] + 0.5 * (t[-1] - t[0])
            need = float(np.nanmax(series[half])) if half.any() else math.nan
            bad = np.nonzero(series > p.gains.beta)[0]
            holds_from = float(t[bad[-1] + 1]) if bad.size else float(t[0])
            need_all = float(np.nanmax(series))
    return {
        "estimator_centre_agreed_at": agreed_at,
        # the estimator's argument needs the condition only from some time t0 on (its
        # Lyapunov function is finite at t0); the report's requirement is the second
        # half's, and holds_from the time after the last recorded violation
        "estimator_beta_required_all": need_all if dt.size else math.nan,
        "estimator_gain_holds_from": holds_from if dt.size else math.nan,
        "estimator_spread": spread,
        "estimator_spread_tail_max": float(np.nanmax(spread[tail])) if tail.any() else math.nan,
        "agent_error": agent_err,
        "agent_error_tail_max": float(np.nanmax(agent_err[tail])) if tail.any() else math.nan,
        "estimator_beta_required": need,
    }
