"""Closed-loop runs: one simulation of a spec in the C harness (`verify.sim.harness`),
recording every step (``record_every = 1``), so that every tolerance of the properties
can be derived per step from the step size h = dt (:func:`run_case`,
:class:`ClosedLoopRun`)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from symbolic.assumptions import AssumptionReport
from symbolic.derive import Derivation
from symbolic.numeric import NumericTerms
from symbolic.spec import Problem, parse_spec
from verify.sim.harness.loader import simulate
from verify.sim.initial import initial_state
from verify.sim.pipeline import with_overrides
from verify.sim.trajectory import Trajectory
from verify.sim.xstar import OptimalTrajectory, optimal_trajectory

from .build import BuildCache, Controller, default_cache

if TYPE_CHECKING:
    from .results import PropertyResult

#: A step resolves the closed loop if no pair moves, relative to each other, by more
#: than half its gap to a singularity of V (r = 0 for every pair, r = R for initial
#: pairs).  Then every Euler segment stays inside the domain where V is smooth, so the
#: Taylor allowances below apply, and no pair can jump across a singularity (past
#: each other, or across the barrier at R) between two checks of the harness.  A
#: run that is not resolved says nothing about the continuous-time theorems.
MAX_STEP_RATIO = 0.5
#: round-off allowance, used as ROUNDOFF * (1 + magnitude): W is a sum of N(N-1)/2
#: terms (error <= N^2/2 eps |V|, 1e-12 |V| for N = 100) and a position is updated K
#: times (error <= K eps |x|, 3.5e-11 |x| for the K = 1.6e5 steps of a refined run)
ROUNDOFF = 1e-10


@dataclass(frozen=True)
class PairTerms:
    """Potential terms along a run, from the SymPy potential of the derivation
    (:class:`symbolic.numeric.NumericTerms`), at every record k (the harness computes
    the same terms in C)."""

    s: np.ndarray           # (K, N, m) s_i = Σ_j ∂V_ij/∂x_i over neighbours
    G: np.ndarray           # (K,) Gershgorin bound on λ_max(∇²_x Σ_pairs V)
    lam2: np.ndarray        # (K,) λ₂ of the neighbour graph (unit weights)
    lam_max: np.ndarray     # (K,) upper bound 2 max degree on λ_max(L)
    init_ratio: np.ndarray  # (K,) max over initial pairs of r_ij / R
    step_ratio: np.ndarray  # (K-1,) max over pairs of |Δ(x_i - x_j)| / gap_ij in one step



@dataclass(frozen=True, eq=False)
class ClosedLoopRun:
    """One closed-loop run of a compiled controller, every step recorded."""

    problem: Problem
    controller: Controller
    assumptions: AssumptionReport
    trajectory: Trajectory
    x0: np.ndarray
    v0: np.ndarray | None
    alpha: float
    beta: float
    record_every: int = 1

    @property
    def derivation(self) -> Derivation:
        return self.controller.derivation

    @property
    def dynamics(self) -> str:
        return self.problem.dynamics

    @property
    def in_class(self) -> bool:
        """∇f_i = σx + g_i(t) with one σ > 0 (the theorems' premise on the costs)."""
        a = self.assumptions
        return a.sigma is not None and a.g is not None and float(a.sigma) > 0

    @cached_property
    def valid(self) -> np.ndarray:
        """Records whose positions (and velocities) are finite."""
        tr = self.trajectory
        K = len(tr.t)
        ok = np.all(np.isfinite(tr.x.reshape(K, -1)), axis=1)
        if self.dynamics == "double":
            ok &= np.all(np.isfinite(tr.v.reshape(K, -1)), axis=1)
        return ok

    @cached_property
    def n_valid(self) -> int:
        """Number of leading valid records (a failure record is the last one)."""
        bad = np.nonzero(~self.valid)[0]
        return int(bad[0]) if bad.size else int(self.valid.size)

    @cached_property
    def optimal(self) -> OptimalTrajectory:
        return optimal_trajectory(self.derivation, self.assumptions if self.in_class else None,
                                  self.trajectory.t[:self.n_valid])

    @cached_property
    def pair_terms(self) -> PairTerms:
        terms = NumericTerms.of(self.derivation)
        R = float(self.derivation.potential.R)

        def dVi(r):
            return terms.potential_r(r, True, 1)

        def dVo(r):
            return terms.potential_r(r, False, 1)

        def d2Vi(r):
            return terms.potential_r(r, True, 2)

        def d2Vo(r):
            return terms.potential_r(r, False, 2)

        x = self.trajectory.x[:self.n_valid]
        K, N, m = x.shape
        eye = np.eye(N, dtype=bool)
        r0 = np.linalg.norm(self.x0[:, None, :] - self.x0[None, :, :], axis=-1)
        init = (r0 < R) & ~eye
        s = np.zeros((K, N, m))
        G = np.zeros(K)
        lam2 = np.zeros(K)
        lam_max = np.zeros(K)
        ratio = np.zeros(K)
        step = np.zeros(max(K - 1, 0))
        chunk = max(1, int(2e6 // max(1, N * N * m)))
        with np.errstate(all="ignore"):
            for a in range(0, K, chunk):
                xb = x[a:a + chunk]
                rel = xb[:, :, None, :] - xb[:, None, :, :]
                rr = np.sqrt(np.sum(rel * rel, axis=-1))
                nb = (rr < R) & ~eye
                rs = np.where(nb, rr, 1.0)
                dv = np.where(init, dVi(rs), dVo(rs))
                d2 = np.where(init, d2Vi(rs), d2Vo(rs))
                dv = np.where(nb, dv, 0.0)
                kap = np.where(nb, np.maximum(np.abs(d2), np.abs(dv) / rs), 0.0)
                s[a:a + chunk] = np.sum((dv / rs)[..., None] * rel, axis=2)
                G[a:a + chunk] = 2.0 * kap.sum(axis=2).max(axis=1)
                A = nb.astype(float)
                deg = A.sum(axis=2)
                L = -A
                idx = np.arange(N)
                L[:, idx, idx] = deg
                ev = np.linalg.eigvalsh(L)
                lam2[a:a + chunk] = ev[:, 1] if N > 1 else 0.0
                lam_max[a:a + chunk] = 2.0 * deg.max(axis=1)
                ratio[a:a + chunk] = (np.where(init, rr, 0.0).max(axis=(1, 2)) / R
                                      if init.any() else 0.0)
                if a + 1 < K:           # steps a .. a + chunk - 1 (records a .. a + chunk)
                    xn = x[a + 1:a + chunk + 1]
                    c = xn.shape[0]
                    dx = xn - xb[:c]
                    drel = np.sqrt(np.sum((dx[:, :, None, :] - dx[:, None, :, :]) ** 2, axis=-1))
                    gap = np.where(init, np.minimum(rr[:c], R - rr[:c]), rr[:c])
                    gap = np.where(eye, np.inf, gap)
                    step[a:a + c] = np.max(drel / np.maximum(gap, 1e-300), axis=(1, 2))
        return PairTerms(s, G, lam2, lam_max, ratio, step)

    @cached_property
    def gain_condition(self) -> "PropertyResult":
        from .safety import gain_condition_along_run
        return gain_condition_along_run(self)

    @cached_property
    def step_ratio(self) -> float:
        """max over steps and pairs of ‖Δ(x_i − x_j)‖ / gap_ij, gap = r_ij (distance to
        the collision singularity), for initial pairs min(r_ij, R − r_ij) (also to the
        barrier).  See :data:`MAX_STEP_RATIO`.  With ``record_every > 1`` the
        displacement between records (several steps) is used: conservative."""
        sr = self.pair_terms.step_ratio
        return float(np.max(sr)) if sr.size else 0.0

    @property
    def resolved(self) -> bool:
        """The time step resolves the continuous closed loop (:data:`MAX_STEP_RATIO`)."""
        return self.step_ratio <= MAX_STEP_RATIO

    def premises(self) -> dict:
        """The theorem's hypotheses as observed on this run, plus the step resolution a
        discrete run needs to say anything about the continuous-time theorem."""
        return {"G(0) connected": True,
                "costs in the class (grad f_i = sigma x + g_i(t))": self.in_class,
                "gain condition along the run": self.gain_condition.holds,
                "step resolves the singularities of V": self.resolved}


def _problem_of(case) -> Problem:
    if isinstance(case, Problem):
        return case
    if isinstance(case, str):
        return parse_spec(case)
    prob = getattr(case, "problem", None)
    if isinstance(prob, Problem):
        return prob
    raise TypeError(f"expected a Problem, spec text or SpecCase, got {type(case).__name__}")


def run_case(case, *, integrator: str | None = None, t_end: float | None = None,
             dt: float | None = None, cache: BuildCache | None = None,
             backend: str = "sympy", x0=None, v0=None, alpha: float | None = None,
             beta: float | None = None, record_every: int = 1) -> ClosedLoopRun:
    """Simulate ``case`` (a `Problem`, spec text or `SpecCase`) in the C harness,
    recording every step.  ``x0``/``v0`` default to the spec's (explicit positions, or
    drawn with its seed).  ``alpha``/``beta`` other than the compiled gains use the
    harness's run-time gains (no recompilation; Euler assembles u from NAME_phi and
    NAME_potential_grad exactly as NAME_control does).  Properties that need every
    step (W, velocity consensus, step resolution) require ``record_every = 1``."""
    problem = _problem_of(case)
    problem = with_overrides(problem, t_end=t_end, dt=dt, integrator=integrator)
    cache = cache or default_cache()
    ctrl = cache.controller(problem, backend)
    assumptions = cache.assumptions(problem)
    if x0 is None:
        x0, _ = initial_state(problem)
    x0 = np.asarray(x0, float)
    if problem.dynamics != "double":
        v0 = None
    elif v0 is None:
        vs = problem.simulation.velocities
        v0 = np.zeros_like(x0) if vs is None else np.array(vs, float)
    else:
        v0 = np.asarray(v0, float)
    sim = problem.simulation
    kwargs = {}
    a_run = problem.gains.alpha if alpha is None else float(alpha)
    b_run = problem.gains.beta if beta is None else float(beta)
    if a_run != problem.gains.alpha or b_run != problem.gains.beta:
        kwargs = {"alpha": a_run, "beta": b_run}
    traj = simulate(ctrl.lib, x0, v0, sim.t_end, sim.dt, int(record_every), sim.integrator,
                    **kwargs)
    return ClosedLoopRun(problem, ctrl, assumptions, traj, x0, v0, a_run, b_run, int(record_every))

