"""The theorems' conclusions as property functions on closed-loop runs of the
generated, compiled controllers (issue 6).

A *run* (:func:`run_case`) is one simulation of a spec in the C harness
(`verify.sim.harness`), recording every step (``record_every = 1``), so that every
tolerance below can be derived per step from the step size h = dt.  Controllers are
generated and compiled once per (costs, gains, N, R, d, backend) by a
:class:`BuildCache`; initial states, horizons and integrators need no rebuild.

Each property function takes a :class:`Run` and returns a :class:`PropertyResult`
(``holds`` True / False, or None when it does not apply or cannot be decided), with
the premises of the theorem as observed on the run.  The theorems are stated for
continuous time; each property says how its discrete tolerance is derived.

Theorem theoremswarm (single integrator, Eq. usingleswarm) and Theorem
theoremswarmdouble (double integrator, Eq. uswarm) share the hypotheses: G(0)
connected (the harness refuses a disconnected start), Assumption as1, ∇f_i = σx_i +
g_i(t) with one σ, and a gain condition (single β >= ‖φ_i‖₁ ∀i, t; double
β >= ‖(Π⊗I_m)Φ‖₂/√λ₂(L)).  Their conclusions: no collision, connectivity maintained,
the centre (1/N)Σx_i tracks x*(t) (double: and the velocities reach consensus on
v*(t)).  The first two are proved from the first Lyapunov function W only, so they
are claimed (and tested) also outside the class of costs.

Findings: a property that fails on a run is a finding; :data:`FINDINGS` lists them
(with the shrunk case and a command that reproduces it).  ``python -m
verify.testing.properties KEY`` re-runs one.
"""

from __future__ import annotations

import ctypes as C
import hashlib
import json
import math
import os
import sys
import tempfile
import threading
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path

import numpy as np
import sympy as sp

from symbolic.assumptions import AssumptionReport, check_assumptions
from symbolic.derive import Derivation, derive
from symbolic.reporting import TextAsMarkdown
from symbolic.spec import Problem, parse_spec
from verify.sim.harness.build import build_harness
from verify.sim.harness.loader import Harness, load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.pipeline import with_overrides
from verify.sim.trajectory import (STATUS_COLLISION, STATUS_EDGE_LOST, STATUS_NONFINITE,
                               Trajectory)
from verify.sim.xstar import OptimalTrajectory, optimal_trajectory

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


# ---------------------------------------------------------------------------
# build cache
# ---------------------------------------------------------------------------


def controller_key(problem: Problem, backend: str = "sympy") -> str:
    """What the generated C depends on: costs, gains, N, state, R, d, potential."""
    pot = problem.swarm.potential
    doc = {
        "name": problem.name, "dynamics": problem.dynamics, "N": problem.N,
        "state": list(problem.state), "costs": [c.source for c in problem.costs],
        "gains": [problem.gains.alpha, problem.gains.beta, problem.gains.tau],
        "R": problem.swarm.R, "d": problem.swarm.d,
        "potential": [pot.kind, pot.initial.source if pot.initial else None,
                      pot.other.source if pot.other else None],
        "backend": backend,
    }
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def _terms_key(problem: Problem) -> str:
    """What the derivation depends on (not α, β)."""
    pot = problem.swarm.potential
    doc = {"dynamics": problem.dynamics, "N": problem.N, "state": list(problem.state),
           "costs": [c.source for c in problem.costs], "tau": problem.gains.tau,
           "R": problem.swarm.R, "d": problem.swarm.d,
           "potential": [pot.kind, pot.initial.source if pot.initial else None,
                         pot.other.source if pot.other else None]}
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def class_form(der: Derivation):
    """(σ, (g_1, ..., g_N)) if every H_i is the same constant σI, σ > 0, so that
    ∇f_i = σx + g_i(t) (the theorems' premise and Eq. xvoptimal); else (None, None).

    The same decision as `check_assumptions`' "affine-gradient"/"shared-sigma"
    verdicts for Hessians whose entries are free of x and t as derived; g_i is
    ∇f_i − σx expanded (check_assumptions simplifies it, which dominates its run time
    and is not needed here).  A Hessian that depends on x or t only until it is
    simplified is treated as outside the class (the centre property then does not
    apply: conservative)."""
    xs = der.symbols.x
    dep = set(xs) | {der.symbols.t}
    m = len(xs)
    sigma = None
    for a in der.agents:
        H = a.hessian
        if any(e.free_symbols & dep for e in H):
            return None, None
        try:
            Hn = np.array([[float(H[r, c]) for c in range(m)] for r in range(m)])
        except TypeError:
            return None, None
        s0 = Hn[0, 0]
        if not np.array_equal(Hn, s0 * np.eye(m)) or s0 <= 0:
            return None, None
        cand = sp.nsimplify(H[0, 0])
        if sigma is None:
            sigma = cand
        elif sp.simplify(cand - sigma) != 0:
            return None, None
    xv = der.symbols.xvec
    g = tuple(sp.ImmutableMatrix((a.grad - sigma * xv).applyfunc(sp.expand)) for a in der.agents)
    if any(e.free_symbols & set(xs) for gi in g for e in gi):
        return None, None
    return sigma, g


@dataclass(frozen=True, eq=False)
class Controller:
    """One generated and compiled controller (inside the simulation harness)."""

    key: str
    problem: Problem          # the first problem built with this key
    derivation: Derivation
    lib: Harness
    gen_dir: Path
    backend: str


class BuildCache:
    """Generated C and compiled harness libraries, content addressed under ``root``.

    ``root`` defaults to ``$TVSWARM_BUILD_CACHE`` or a fresh temporary directory.
    The generated files of a controller go to ``root/gen/NAME-BACKEND-KEY`` (the
    same directory for the same controller, so `build_harness`'s source-hash cache
    is hit), libraries to ``root/build``.  Derivations, assumption reports and loaded
    libraries are memoised in-process."""

    def __init__(self, root: str | Path | None = None):
        env = os.environ.get("TVSWARM_BUILD_CACHE")
        if root is None:
            root = env or tempfile.mkdtemp(prefix="tvswarm-props-")
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)
        self._lock = threading.RLock()
        self._derivations: dict[str, Derivation] = {}
        self._assumptions: dict[tuple, AssumptionReport] = {}
        self._controllers: dict[str, Controller] = {}
        self.builds = 0          # controllers compiled (or found on disk) by this cache

    def derivation(self, problem: Problem) -> Derivation:
        key = _terms_key(problem)
        with self._lock:
            der = self._derivations.get(key)
            if der is None:
                der = self._derivations[key] = derive(problem)
        return der if der.problem is problem else replace(der, problem=problem)

    def assumptions(self, problem: Problem, full: bool = False) -> AssumptionReport:
        """σ and g_i(t) when ∇f_i = σx + g_i(t) (:func:`class_form`), as an
        `AssumptionReport` without verdicts; ``full=True`` runs `check_assumptions`
        (every verdict, on this problem's region and horizon).  Memoised."""
        key = (_terms_key(problem), problem.simulation.t_end, problem.checks.x_box, full)
        with self._lock:
            rep = self._assumptions.get(key)
            if rep is None:
                der = self.derivation(problem)
                if full:
                    rep = check_assumptions(der)
                else:
                    sigma, g = class_form(der)
                    rep = AssumptionReport((), sigma, g, {})
                self._assumptions[key] = rep
        return rep

    def controller(self, problem: Problem, backend: str = "sympy") -> Controller:
        from codegen.emit import generate
        key = controller_key(problem, backend)
        with self._lock:
            ctrl = self._controllers.get(key)
            if ctrl is not None:
                return ctrl
            der = self.derivation(problem)
            gen_dir = self.root / "gen" / f"{problem.name}-{backend}-{key[:20]}"
            if not (gen_dir / ".complete").is_file():
                tmp = Path(tempfile.mkdtemp(prefix=".gen-", dir=self.root))
                generate(der, tmp, backend=backend)
                (tmp / ".complete").write_text(key)
                gen_dir.parent.mkdir(parents=True, exist_ok=True)
                try:
                    os.replace(tmp, gen_dir)
                except OSError:      # another process got there first
                    pass
            so = build_harness(gen_dir, problem.name, self.root / "build")
            lib = load_harness(so, problem.name)
            ctrl = self._controllers[key] = Controller(key, problem, der, lib, gen_dir, backend)
            self.builds += 1
            return ctrl


_DEFAULT: BuildCache | None = None


def default_cache() -> BuildCache:
    """The process-wide cache (shared by the strategies, the tests and `tvswarm fuzz`)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = BuildCache()
    return _DEFAULT


# ---------------------------------------------------------------------------
# runs
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class PairTerms:
    """Potential terms along a run, from the SymPy potential of the derivation
    (lambdified), at every record k (the harness computes the same terms in C)."""

    s: np.ndarray           # (K, N, m) s_i = Σ_j ∂V_ij/∂x_i over neighbours
    G: np.ndarray           # (K,) Gershgorin bound on λ_max(∇²_x Σ_pairs V)
    lam2: np.ndarray        # (K,) λ₂ of the neighbour graph (unit weights)
    lam_max: np.ndarray     # (K,) upper bound 2 max degree on λ_max(L)
    init_ratio: np.ndarray  # (K,) max over initial pairs of r_ij / R
    step_ratio: np.ndarray  # (K-1,) max over pairs of |Δ(x_i - x_j)| / gap_ij in one step


def _lambdify_r(expr, r):
    f = sp.lambdify(r, expr, "numpy")
    return lambda a: np.broadcast_to(np.asarray(f(a), dtype=float), np.shape(a))


@dataclass(frozen=True, eq=False)
class Run:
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
        pt = self.derivation.potential
        r = pt.r
        R = float(pt.R)
        dVi, dVo = _lambdify_r(pt.dV_initial, r), _lambdify_r(pt.dV_other, r)
        d2Vi = _lambdify_r(sp.diff(pt.dV_initial, r), r)
        d2Vo = _lambdify_r(sp.diff(pt.dV_other, r), r)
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
             beta: float | None = None, record_every: int = 1) -> Run:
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
    return Run(problem, ctrl, assumptions, traj, x0, v0, a_run, b_run, int(record_every))


# ---------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class PropertyResult(TextAsMarkdown):
    """Outcome of one property on one run.  ``value`` is the measured quantity at
    its worst record (time ``worst_t``), ``bound`` what it was compared against."""

    name: str
    theorem: str
    holds: bool | None
    value: float
    bound: float
    detail: str
    worst_t: float | None = None
    premises: dict = field(default_factory=dict)

    def to_text(self) -> str:
        mark = {True: "holds", False: "FAILS", None: "n/a"}[self.holds]
        at = "" if self.worst_t is None else f" at t={self.worst_t:.6g}"
        return f"[{mark:>5}] {self.name}: {self.detail}{at}"

    def to_dict(self) -> dict:
        return {"name": self.name, "theorem": self.theorem, "holds": self.holds,
                "value": _num(self.value), "bound": _num(self.bound), "detail": self.detail,
                "worst_t": self.worst_t, "premises": self.premises}


def _num(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _thm(run: Run) -> str:
    return "theoremswarm" if run.dynamics == "single" else "theoremswarmdouble"


# ---------------------------------------------------------------------------
# the properties
# ---------------------------------------------------------------------------


def collision_avoidance(run: Run) -> PropertyResult:
    """No inter-agent collision: min_{i≠j, t} ‖x_i − x_j‖ > 0.

    Theorem theoremswarm / theoremswarmdouble: with G(0) connected and the gain
    condition, W (proofs of both theorems) is non-increasing, so every V_ij stays
    bounded and, V_ij → ∞ as r → 0 (Definition defswarm item 2), no pair reaches
    r = 0.  Proved from W alone, so it is claimed for any convex costs meeting the gain
    condition.  Discrete test: the harness checks every step; a pair at r <= its
    collision tolerance 1e-9 d, a non-finite state, or a recorded neighbour distance
    <= that tolerance fails."""
    tr = run.trajectory
    tol = float(tr.extra.get("collision_tol", 0.0))
    md = tr.min_distance[:run.n_valid]
    md = md[np.isfinite(md)]
    value = float(md.min()) if md.size else math.inf
    k = int(np.argmin(tr.min_distance[:run.n_valid])) if md.size else None
    bad_status = tr.status in (STATUS_COLLISION, STATUS_NONFINITE)
    holds = (not bad_status) and value > tol
    detail = (f"min neighbour distance {value:.6g} > collision tolerance {tol:.3g}" if holds else
              (tr.message if bad_status else f"min neighbour distance {value:.6g} <= {tol:.3g}"))
    if tr.status == STATUS_EDGE_LOST:
        detail += f" (run stopped early: {tr.message})"
    return PropertyResult("collision_avoidance", _thm(run), holds, value, tol, detail,
                          tr.failure_time if bad_status else
                          (None if k is None else float(tr.t[k])), run.premises())


def connectivity_maintained(run: Run) -> PropertyResult:
    """No initial edge is lost: every pair with ‖x_i(0) − x_j(0)‖ < R stays closer than
    R, so G(t) ⊇ G(0) stays connected.

    Theorems theoremswarm / theoremswarmdouble: W bounded and the barrier
    ∂V_ij/∂r → ∞ as r → R for initial pairs (Definition defswarm item 4).  Proved
    from W alone.  Discrete test: the harness stops a run at the first step where an
    initial pair has r >= R; value = max over records and initial pairs of r/R."""
    tr = run.trajectory
    ratio = run.pair_terms.init_ratio
    value = float(ratio.max()) if ratio.size else 0.0
    lost = tr.status == STATUS_EDGE_LOST or int(np.max(tr.edges_lost)) > 0
    holds = not lost and value < 1.0
    detail = (f"initial edges stay below R: max r/R = {value:.6g}" if holds else
              (tr.message if lost else f"an initial edge reached r/R = {value:.6g}"))
    t_at = tr.failure_time if lost else (float(tr.t[int(np.argmax(ratio))]) if ratio.size else None)
    return PropertyResult("connectivity_maintained", _thm(run), holds, value, 1.0, detail, t_at,
                          run.premises())


def gain_condition_along_run(run: Run) -> PropertyResult:
    """The gain hypothesis, sampled at every step of the run.

    Theorem theoremswarm: β >= ‖φ_i‖₁ for all i and t (the proof only needs
    β >= ‖φ_i‖_∞, reported too).  Theorem theoremswarmdouble:
    β >= ‖(Π⊗I_m)Φ‖₂/√λ₂(L(t)) with L the unit-weight Laplacian of the current
    neighbour graph.  ‖φ_i‖₁ and ‖(Π⊗I)Φ‖₂ come from the harness (NAME_phi in C);
    λ₂ from the recorded positions.  This is a premise, not a conclusion: a False here
    means the run does not test the theorem."""
    tr = run.trajectory
    n = run.n_valid
    beta = run.beta
    if run.dynamics == "single":
        req = tr.max_phi_l1[:n]
        what = "max_i |phi_i|_1"
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            req = tr.pi_phi_norm[:n] / np.sqrt(run.pair_terms.lam2)
        what = "|(Pi x I)Phi|_2 / sqrt(lambda2)"
    req = np.where(np.isfinite(req), req, np.inf)
    k = int(np.argmax(req)) if req.size else 0
    value = float(req[k]) if req.size else 0.0
    holds = bool(value <= beta)
    extra = ""
    if run.dynamics == "single":
        from verify.sim.metrics import phi_along
        if not holds:
            phi = phi_along(run.derivation, _prefix(tr, n))
            linf = float(np.nanmax(np.abs(phi).max(axis=2)))
            extra = f"; the weaker |phi_i|_inf the proof uses reaches {linf:.6g}"
    return PropertyResult("gain_condition_along_run", _thm(run), holds, value, beta,
                          f"{what} reaches {value:.6g} {'<=' if holds else '>'} beta = {beta:g}"
                          + extra, float(tr.t[k]) if req.size else None, {})


def _prefix(tr: Trajectory, n: int) -> Trajectory:
    return replace(tr, **{k: getattr(tr, k)[:n] for k in (
        "t", "x", "v", "min_distance", "edges_lost", "W", "W1", "max_phi_l1", "pi_phi_norm",
        "sign_switches", "edges")})


def _steps(run: Run):
    tr = run.trajectory
    n = run.n_valid
    h = np.diff(tr.t[:n])
    return tr, n, h


def lyapunov_nonincreasing(run: Run) -> PropertyResult:
    """W (the first Lyapunov function of each proof) is non-increasing.

    Single, proof of Theorem theoremswarm: W = ½ΣΣV_ij, dW/dt = Σ_i s_iᵀu_i =
    −α‖s‖² − β‖s‖₁ + Σ s_iᵀφ_i <= 0 when β >= ‖φ_i‖_∞ (s_i = Σ_j ∂V_ij/∂x_i).
    Double, proof of Theorem theoremswarmdouble (W with tvswarm's ½ in front of the
    double sum, whose derivative is Eq. dwswarmdbl): W = ½ΣΣV_ij + ½‖e_V‖², dW/dt =
    −αe_Vᵀ(L⊗I)e_V − β‖(Dᵀ⊗I)e_V‖₁ + e_Vᵀ(Π⊗I)Φ <= 0 when β√λ₂ >= ‖(Π⊗I)Φ‖₂.

    Discrete tolerance (explicit Euler, h = t_{k+1} − t_k).  With P = Σ_{pairs} V_ij,
    Taylor's theorem gives, exactly,
      single:  W_{k+1} − W_k = h·dW/dt(x_k) + ½h² uᵀ∇²P(ξ)u,
      double (v⁺ = v + hu, x⁺ = x + hv⁺):
               W_{k+1} − W_k = h·dW/dt(x_k, v_k) + h²(s·u + ½‖Πu‖²) + ½h² e⁺ᵀ∇²P(ξ)e⁺,
    where dW/dt <= 0 under the premise and P is translation invariant (so only Πu,
    e⁺ = Πv⁺ enter).  λ_max(∇²P) <= G = max_i 2Σ_j max(|V''(r_ij)|, |V'(r_ij)|/r_ij)
    (block Gershgorin over neighbour pairs); G at the segment's interior point ξ is
    estimated by twice the larger endpoint value.  So the allowed increase per step is
      single: tol_k = h² G_k ‖Πu_k‖²,
      double: tol_k = h² (max(s_k·u_k, 0) + ½‖Πu_k‖² + G_k ‖e_{k+1}‖²),
    plus round-off ROUNDOFF·(1 + |W_k| + n_pairs·|V(R)|).  The sgn jump enters through
    ‖u‖ (up to β per neighbour and component).  u_k is the recorded commanded
    velocity (single) or (v_{k+1} − v_k)/h (double).  Only for the Euler integrator."""
    tr, n, h = _steps(run)
    thm = _thm(run)
    if run.record_every != 1:
        return PropertyResult("lyapunov_nonincreasing", thm, None, math.nan, math.nan,
                              "needs every step recorded (record_every = 1)", None, {})
    if tr.integrator != "euler":
        return PropertyResult("lyapunov_nonincreasing", thm, None, math.nan, math.nan,
                              f"tolerance derived for the euler integrator only, run used "
                              f"{tr.integrator}", None, run.premises())
    if n < 2:
        return PropertyResult("lyapunov_nonincreasing", thm, None, math.nan, math.nan,
                              "fewer than two valid records", None, run.premises())
    pt = run.pair_terms
    W = tr.W[:n]
    Gk = np.maximum(pt.G[:-1], pt.G[1:])
    N = tr.x.shape[1]
    V_far = float(sp.N(run.derivation.potential.V_other_far)) if run.derivation.potential.kind \
        == "barrier" else float(np.nanmax(np.abs(W)))
    roundoff = ROUNDOFF * (1.0 + np.abs(W[:-1]) + N * (N - 1) / 2 * abs(V_far))
    if run.dynamics == "single":
        u = tr.v[:n - 1]
        Pu = u - u.mean(axis=1, keepdims=True)
        first = np.einsum("knm,knm->k", pt.s[:-1], u)
        tol = h * h * Gk * np.einsum("knm,knm->k", Pu, Pu)
    else:
        v = tr.v[:n]
        u = (v[1:] - v[:-1]) / h[:, None, None]
        Pu = u - u.mean(axis=1, keepdims=True)
        e = v - v.mean(axis=1, keepdims=True)
        su = np.einsum("knm,knm->k", pt.s[:-1], u)
        first = np.einsum("knm,knm->k", pt.s[:-1], e[:-1]) + np.einsum("knm,knm->k", e[:-1], u)
        tol = h * h * (np.maximum(su, 0.0) + 0.5 * np.einsum("knm,knm->k", Pu, Pu)
                       + Gk * np.einsum("knm,knm->k", e[1:], e[1:]))
    dW = np.diff(W)
    if tr.status in (STATUS_COLLISION, STATUS_EDGE_LOST):
        dW[-1] = math.inf       # V_ij -> inf at r -> 0 and (initial pairs) r -> R
    excess = dW - (tol + roundoff)
    k = int(np.argmax(excess))
    holds = bool(excess[k] <= 0)
    fmax = float(np.max(first))
    detail = (f"max step increase of W minus its allowance = {excess[k]:.3g} "
              f"(dW = {dW[k]:.3g}, allowance {tol[k] + roundoff[k]:.3g}); "
              f"W {W[0]:.6g} -> {W[-1]:.6g}; max dW/dt at a step {fmax:.3g}")
    return PropertyResult("lyapunov_nonincreasing", thm, holds, float(dW[k]),
                          float(tol[k] + roundoff[k]), detail, float(tr.t[k]), run.premises())


def _xstar_derivatives(run: Run, t: np.ndarray, orders=(2, 3)) -> dict[int, np.ndarray]:
    """(K, m) arrays of the derivatives of the closed-form x*(t) = −Σg_i/(Nσ)."""
    a = run.assumptions
    der = run.derivation
    ts = der.symbols.t
    N, m = len(der.agents), len(der.symbols.x)
    G = sp.Matrix.zeros(m, 1)
    for g in a.g:
        G += g
    xs = -G / (N * a.sigma)
    out = {}
    for o in orders:
        rows = sp.lambdify(ts, xs.diff(ts, o).tolist(), "numpy")(t)
        out[o] = np.stack([np.broadcast_to(np.asarray(r[0], dtype=float), t.shape)
                           for r in rows], axis=1)
    return out


def _center_envelope(run: Run):
    """Centre error and its envelope at the records (any ``record_every``): see
    :func:`center_tracks_optimum`.  Returns (t, err, bound, trans, band, rate, asym)."""
    tr = run.trajectory
    n = run.n_valid
    t = tr.t[:n]
    opt = run.optimal
    xbar = tr.x[:n].mean(axis=1)
    E = xbar - opt.x
    sigma = float(run.assumptions.sigma)
    dt = float(tr.dt)
    der = _xstar_derivatives(run, t)
    A2 = float(np.max(np.linalg.norm(der[2], axis=1))) * 1.001
    A3 = float(np.max(np.linalg.norm(der[3], axis=1))) * 1.001
    scale = 1.0 + float(np.max(np.linalg.norm(opt.x, axis=1))) + float(
        np.max(np.linalg.norm(xbar, axis=1)))
    ro = ROUNDOFF * scale
    # step index of each record; every step has h = dt except a shorter last one
    S = max(int(tr.steps), 1)
    idx = np.minimum(np.rint(t / dt).astype(np.int64), S)
    if tr.ok and n == len(tr.t):
        idx[-1] = S
    h_last = float(tr.t[-1] - (S - 1) * dt) if (tr.ok and n == len(tr.t)) else dt
    if run.dynamics == "single":
        tau = float(run.problem.gains.tau)
        err = np.linalg.norm(E, axis=1)
        q = 1.0 - tau * dt
        nn = np.minimum(idx, S - 1).astype(float)
        trans = q ** nn * err[0]
        band = 0.5 * dt * dt * A2 * (1.0 - q ** nn) / (tau * dt)
        last = idx == S
        if S >= 1 and np.any(last):
            ql = 1.0 - tau * h_last
            trans[last] = ql * q ** (S - 1) * err[0]
            band[last] = ql * band[last] + 0.5 * h_last ** 2 * A2
        rate, asym = tau, dt * A2 / (2 * tau)
    else:
        F = tr.v[:n].mean(axis=1) - opt.v
        err = np.sqrt(np.sum(E * E, axis=1) + np.sum(F * F, axis=1))

        def M_of(hk):
            return np.array([[1 - hk * hk * sigma ** 2, hk * (1 - hk)], [-hk * sigma ** 2, 1 - hk]])

        M = M_of(dt)
        dmax = 0.5 * dt ** 2 * (A2 + dt * A3) + 0.5 * dt ** 2 * A3
        nmax = int(min(idx.max(), S - 1))
        normP = np.empty(nmax + 1)
        cum = np.empty(nmax + 1)          # Σ_{j<n} ‖M^j‖
        P = np.eye(2)
        acc = 0.0
        for k in range(nmax + 1):
            normP[k] = np.linalg.norm(P, 2)
            cum[k] = acc
            acc += normP[k]
            P = M @ P
        nn = np.minimum(idx, nmax)
        trans = normP[nn] * err[0]
        band = cum[nn] * dmax
        last = idx == S
        if np.any(last):
            Ml = M_of(h_last)
            nMl = np.linalg.norm(Ml, 2)
            dl = 0.5 * h_last ** 2 * (A2 + h_last * A3) + 0.5 * h_last ** 2 * A3
            trans[last] = np.linalg.norm(Ml @ np.linalg.matrix_power(M, S - 1), 2) * err[0]
            band[last] = nMl * band[last] + dl
        rate = float(-np.max(np.roots([1.0, 1.0, sigma ** 2]).real))
        asym = float(acc * dmax)
    bound = trans + band + ro
    return t, err, bound, trans, np.maximum(band, ro), rate, asym


def center_tracks_optimum(run: Run) -> PropertyResult:
    """The centre x̄ = (1/N)Σx_i tracks x*(t) = argmin Σf_i (Eq. xvbound).

    Premise: ∇f_i = σx + g_i(t) (one σ; then x* = −Σg_i/(Nσ), Eq. xvoptimal).

    Single, proof of Theorem theoremswarm: summing the closed loop, Σu_i = Σφ_i
    (the α terms cancel by Eq. rondVijrelation and the proof takes the β sgn terms to
    cancel too), hence W₁ = ½‖Σ∇f_j‖² obeys dW₁/dt = −2τW₁: the centre error
    e = x̄ − x* decays as e(0)e^{−τt} (rate τ: the settling time to a level ε is
    ln(e(0)/ε)/τ).  Discretely, with explicit Euler and that cancellation,
    e_{k+1} = (1 − τh)e_k + δ_k with the defect δ_k = x*_k + hẋ*_k − x*_{k+1},
    ‖δ_k‖ <= ½h² max‖ẍ*‖, so
      ‖e_k‖ <= (1 − τh)^k ‖e_0‖ + (h/(2τ)) max‖ẍ*‖ (1 − (1 − τh)^k)
    (computed step by step with the actual h).  At a fixed h the chattering of a
    sliding mode gives the discrete sign sum an O(h) bias even where its
    continuous-time (Filippov) value is 0, and the envelope leaves that out, so a
    failure at one h may be the time step's: :func:`center_tracks_optimum_as_h_to_0`
    decides the continuous-time claim by refinement.

    Double, proof of Theorem theoremswarmdouble: Σv̇_i = Σφ_i (the α, β and potential
    terms cancel pairwise), so with E = x̄ − x*, F = v̄ − v*: Ë + Ė + σ²E = 0, a damped
    oscillator whose decay rate (the settling time's) is the real part of the roots of
    λ² + λ + σ².  Discretely (semi-implicit Euler) z = (E, F) obeys z_{k+1} = M z_k +
    d_k with M = [[1 − h²σ², h(1 − h)], [−hσ², 1 − h]] (per coordinate) and
    ‖d_k‖ <= ½h²(max‖ẍ*‖ + h max‖x*'''‖) + ½h² max‖x*'''‖, so
      ‖z_k‖ <= ‖M^k‖‖z_0‖ + Σ_{j<k}‖M^j‖ max‖d‖.
    The same recurrence holds for the implicit sign integrators (the prox step keeps
    the mean velocity).  Maxima of x*'s derivatives are taken over the recorded times
    (step h) and enlarged by 0.1%; plus round-off ROUNDOFF(1 + max‖x*‖ + max‖x̄‖).
    The property is the envelope at every record; the detail gives the settling time
    (when the transient part falls below the asymptotic band) and the final error."""
    thm = _thm(run)
    if not run.in_class:
        return PropertyResult("center_tracks_optimum", thm, None, math.nan, math.nan,
                              "premise fails: grad f_i is not sigma x + g_i(t) with one sigma "
                              "> 0, the theorem claims nothing about x*", None, run.premises())
    t, err, bound, trans, band, rate, asym = _center_envelope(run)
    excess = err - bound
    k = int(np.argmax(excess))
    holds = bool(excess[k] <= 0)
    settle = np.nonzero(trans <= band)[0]
    t_s = float(t[settle[0]]) if settle.size else math.inf
    what = "|xbar - x*|" if run.dynamics == "single" else "|(xbar - x*, vbar - v*)|"
    detail = (f"{what} = {err[k]:.6g} {'<=' if holds else 'exceeds'} its envelope "
              f"{bound[k]:.6g} (decay rate {rate:.4g}, asymptotic band {asym:.3g}, settling "
              f"time {t_s:.4g}); final error {err[-1]:.6g}")
    return PropertyResult("center_tracks_optimum", thm, holds, float(err[k]), float(bound[k]),
                          detail, float(t[k]), run.premises() if run.record_every == 1 else {})


#: step refinement of :func:`center_tracks_optimum_as_h_to_0`
REFINE = 4


def center_tracks_optimum_as_h_to_0(case, *, levels: int = 3, cache=None,
                                    t_end: float | None = None, records: int = 4000,
                                    alpha: float | None = None, beta: float | None = None,
                                    backend: str = "sympy") -> PropertyResult:
    """The centre claim of the theorem in the continuous-time limit, by step refinement.

    :func:`center_tracks_optimum` tests the discrete scheme at one h; its envelope
    leaves out what the sign terms do to the centre: the proof of Theorem theoremswarm
    uses Σ_i sgn(Σ_j ∂V_ij/∂x_i) = 0, and if that holds in the continuous-time limit
    the discrete sign sum still chatters with an O(h) bias (explicit Euler of a
    sliding mode).  So the case is run at h, h/4, ..., h/4^(levels−1) and the excess
    ε(h) = max_k (‖x̄ − x*‖ − envelope)⁺ is compared: an O(h) (or O(h^½)) error of the
    scheme shrinks at least by 4^(−½) = ½ per refinement, an error of the limit does
    not.  holds: ε at the finest h is 0, or shrinks by a factor <= ½ at every
    refinement; fails: ε shrinks by less than a factor ¾ per refinement on average
    (order p < 0.21 in ε ~ h^p) — the error persists as h → 0; otherwise undecided.
    Records are kept every few steps (about ``records`` per run); ``alpha``/``beta``
    are run-time gains as in :func:`run_case`."""
    problem = _problem_of(case)
    if t_end is not None:
        problem = with_overrides(problem, t_end=t_end)
    dt0 = problem.simulation.dt
    T = problem.simulation.t_end
    ex, runs = [], []
    for lvl in range(levels):
        dt = dt0 / REFINE ** lvl
        every = max(1, int(round(T / dt / records)))
        run = run_case(problem, dt=dt, cache=cache, record_every=every, alpha=alpha,
                       beta=beta, backend=backend)
        if not run.in_class:
            return PropertyResult("center_tracks_optimum_as_h_to_0", _thm(run), None, math.nan,
                                  math.nan, "premise fails: costs outside the class", None, {})
        t, err, bound, *_ = _center_envelope(run)
        ex.append(float(max(0.0, np.max(err - bound))))
        runs.append(run)
    thm = _thm(runs[0])
    ratios = [b / a if a > 0 else 0.0 for a, b in zip(ex[:-1], ex[1:])]
    p = (math.log(ex[0] / ex[-1]) / math.log(REFINE ** (levels - 1))
         if ex[-1] > 0 and ex[0] > 0 else math.inf)
    hs = ", ".join(f"h={dt0 / REFINE ** j:.3g}: {e:.4g}" for j, e in enumerate(ex))
    if ex[-1] == 0.0 or all(r <= 0.5 for r in ratios):
        holds = True
        detail = f"excess over the envelope vanishes with h ({hs}; order {p:.2f})"
    elif p < math.log(4 / 3) / math.log(REFINE):
        holds = False
        detail = (f"excess over the envelope does not vanish as h -> 0 ({hs}; order {p:.2f}): "
                  f"an error of the continuous-time closed loop, not of the time step")
    else:
        holds = None
        detail = f"undecided: excess shrinks slowly ({hs}; order {p:.2f})"
    fine = runs[-1]
    return PropertyResult("center_tracks_optimum_as_h_to_0", thm, holds, ex[-1], 0.0, detail,
                          None, {"gain condition along the run (finest h)":
                                 fine.gain_condition.holds,
                                 "costs in the class (grad f_i = sigma x + g_i(t))": True})


def velocity_consensus(run: Run) -> PropertyResult:
    """Double integrator: the velocities reach consensus, e_V = (Π⊗I)V → 0 (and with
    the centre property v_i → v*), Theorem theoremswarmdouble.

    The proof gets e_V → 0 from e_V ∈ L₂ (Barbalat), with no rate.  A rate follows
    from the same inequality (Eq. sgnnorm): with μ = β√λ₂ − ‖(Π⊗I)Φ‖₂ − ‖s‖₂ (s the
    stacked Σ_j∂V_ij/∂x_i), e_Vᵀė_V <= −μ‖e_V‖, i.e. finite-time consensus when μ > 0.
    Discrete envelopes, evaluated with the recorded states at every step:

    * euler: e⁺ = e + hΠu, so ‖e⁺‖² <= ‖e‖² − 2hμ_k‖e‖ + h²U_k² with U_k = ‖Πu_k‖;
      env_{k+1} = max(hU_k, sqrt(max(env_k² − 2hμ_k env_k + h²U_k², 0))) (the
      monotone hull of the right-hand side), whose fixed point is the chattering band
      hU²/(2μ);
    * implicit-sgn-coupled: v⁺ = prox of hβ‖(Dᵀ⊗I)·‖₁ at z = v + hu_smooth; the prox
      inequality with the consensus point (1-strong convexity of the prox objective)
      gives ½‖e⁺‖² + hβ√λ₂‖e⁺‖ <= ½‖e_z‖², ‖e_z‖ <= ‖e‖ + hQ_k (Q = ‖s‖ +
      ‖(Π⊗I)Φ‖, needs hαλ_max(L) <= 2), so env_{k+1} = sqrt(c² + (env_k + hQ_k)²) − c,
      c = hβ√λ₂(L_k), with fixed point hQ²/(2(β√λ₂ − Q)) (the band); the
      Gauss-Seidel solve stops when σ changes by less than 1e-12, taken as an error
      of hβ·2(N − 1)·1e-12·√(Nm) in v per step (summed: an estimate).

    holds: ‖e_V(t_k)‖ <= env_k (+ round-off) at every record AND the envelope has
    reached its band (the tail quarter of the horizon lies inside it), i.e.
    consensus is verified within the horizon; None if the envelope never settles
    (μ <= 0 somewhere or the horizon is too short) or for other integrators."""
    tr, n, h = _steps(run)
    thm = "theoremswarmdouble"
    if run.dynamics != "double":
        return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                              "double integrator only", None, {})
    integ = tr.integrator
    if run.record_every != 1:
        return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                              "needs every step recorded (record_every = 1)", None, {})
    if integ not in ("euler", "implicit-sgn-coupled") or n < 2:
        return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                              f"no envelope derived for the {integ} integrator", None,
                              run.premises())
    pt = run.pair_terms
    v = tr.v[:n]
    e = v - v.mean(axis=1, keepdims=True)
    en = np.sqrt(np.einsum("knm,knm->k", e, e))
    beta, alpha = run.beta, run.alpha
    sq = np.sqrt(np.maximum(pt.lam2, 0.0))
    Q = np.sqrt(np.einsum("knm,knm->k", pt.s, pt.s)) + tr.pi_phi_norm[:n]
    env = np.empty(n)
    env[0] = en[0]
    vscale = 1.0 + float(np.max(np.abs(v)))
    if integ == "euler":
        mu = beta * sq - Q
        de = e[1:] - e[:-1]
        U = np.sqrt(np.einsum("knm,knm->k", de, de)) / h
        for k in range(n - 1):
            y = env[k]
            rhs = y * y - 2 * h[k] * mu[k] * y + (h[k] * U[k]) ** 2
            env[k + 1] = max(h[k] * U[k], math.sqrt(max(rhs, 0.0)))
        with np.errstate(over="ignore", divide="ignore"):
            band = float(np.max(h * U ** 2 / (2 * np.maximum(mu[:-1], 1e-300))))
        band = max(band, float(np.max(h * U)))
        margin_ok = bool(np.all(mu > 0))
        solver = np.zeros(n)
    else:
        if int(tr.extra.get("gauss_seidel_capped_steps", 0)) > 0:
            return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                                  "the implicit sign solve hit its sweep cap on some steps",
                                  None, run.premises())
        if np.any(h * alpha * pt.lam_max[:-1] > 2.0):
            return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                                  "h alpha lambda_max(L) > 2: the damping step is not "
                                  "contractive, no envelope", None, run.premises())
        for k in range(n - 1):
            c = h[k] * beta * sq[k]
            env[k + 1] = math.sqrt(c * c + (env[k] + h[k] * Q[k]) ** 2) - c
        N = v.shape[1]
        solver = np.concatenate([[0.0], np.cumsum(h * beta * 2 * (N - 1) * 1e-12
                                                  * math.sqrt(v.shape[1] * v.shape[2]))])
        margin = beta * sq - Q
        margin_ok = bool(np.all(margin > 0))
        # fixed point of the recursion: y = h Q^2 / (2 (beta sqrt(lambda2) - Q))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            fix = np.where(margin[:-1] > 0, h * Q[:-1] ** 2 / (2 * margin[:-1]), np.inf)
        # the envelope lags its (slowly moving) fixed point: compare the last quarter
        # with the largest fixed point of the last half
        band = float(np.max(fix[int(0.5 * (n - 1)):])) if n > 1 else 0.0
        band = band + float(solver[-1])
    bound = env + solver + ROUNDOFF * vscale
    excess = en - bound
    k = int(np.argmax(excess))
    ineq = bool(excess[k] <= 0)
    tail = slice(int(0.75 * n), n)
    settled = margin_ok and bool(np.all(env[tail] <= band * (1 + 1e-9) + ROUNDOFF * vscale))
    inside = np.nonzero(env <= band * (1 + 1e-9) + ROUNDOFF * vscale)[0]
    t_s = float(tr.t[inside[0]]) if inside.size else math.inf
    opt = run.optimal if run.in_class else None
    track = ""
    if opt is not None:
        dev = np.linalg.norm(v - opt.v[:, None, :], axis=2).max(axis=1)
        track = f"; tail max_i |v_i - v*| = {float(np.max(dev[tail])):.3g}"
    if not ineq:
        holds = False
        detail = (f"|e_V| = {en[k]:.6g} exceeds its envelope {bound[k]:.6g}")
    elif not settled:
        holds = None
        detail = (f"|e_V| stays within its envelope, but the envelope does not settle within "
                  f"the horizon (margin beta sqrt(lambda2) - Q {'> 0' if margin_ok else '<= 0 somewhere'}"
                  f"); final |e_V| = {en[-1]:.3g}")
    else:
        holds = True
        detail = (f"|e_V| <= envelope everywhere; consensus within band {band:.3g} from "
                  f"t = {t_s:.4g}; final |e_V| = {en[-1]:.3g}{track}")
    return PropertyResult("velocity_consensus", thm, holds, float(en[k]), float(bound[k]),
                          detail, float(tr.t[k]), run.premises())


#: every property, in report order
PROPERTIES = (collision_avoidance, connectivity_maintained, gain_condition_along_run,
              lyapunov_nonincreasing, center_tracks_optimum, velocity_consensus)


def check_run(run: Run, properties=PROPERTIES) -> list[PropertyResult]:
    """All applicable properties of one run (velocity consensus only for double)."""
    out = []
    for prop in properties:
        if prop is velocity_consensus and run.dynamics != "double":
            continue
        out.append(prop(run))
    return out


# ---------------------------------------------------------------------------
# the C API of a compiled controller (differential tests)
# ---------------------------------------------------------------------------


class ControllerAPI:
    """ctypes view of NAME_phi, NAME_control, NAME_grad, NAME_potential_grad in a
    compiled harness library (the generated controller is linked into it)."""

    def __init__(self, ctrl: Controller):
        self.name = ctrl.problem.name
        self.m = ctrl.problem.m
        dll = ctrl.lib.lib
        D, I = C.c_double, C.c_int
        P, PI = C.POINTER(C.c_double), C.POINTER(C.c_int)
        sig = {"grad": ([I, D, P, P], None), "phi": ([I, D, P, P, P], None),
               "S": ([I, D, P, P, P], None), "potential_grad": ([P, I, P], None),
               "control": ([I, D, P, P, I, P, P, PI, P], None)}
        self.f = {}
        for k, (args, res) in sig.items():
            fn = getattr(dll, f"{self.name}_{k}")
            fn.argtypes, fn.restype = args, res
            self.f[k] = fn

    @staticmethod
    def _arr(values, ctype=C.c_double):
        values = [float(v) if ctype is C.c_double else int(v) for v in values]
        return (ctype * max(1, len(values)))(*values)

    def phi(self, i, t, x, v):
        out = (C.c_double * self.m)()
        self.f["phi"](i, t, self._arr(x), self._arr(v), out)
        return np.array(out[:])

    def grad(self, i, t, x):
        out = (C.c_double * self.m)()
        self.f["grad"](i, t, self._arr(x), out)
        return np.array(out[:])

    def potential_grad(self, rel, initial):
        out = (C.c_double * self.m)()
        self.f["potential_grad"](self._arr(rel), int(initial), out)
        return np.array(out[:])

    def control(self, i, t, x, v, rel_x, rel_v, initial):
        out = (C.c_double * self.m)()
        n = len(initial)
        self.f["control"](i, t, self._arr(x), self._arr(v), n, self._arr(np.ravel(rel_x)),
                          self._arr(np.ravel(rel_v)), self._arr(initial, C.c_int), out)
        return np.array(out[:])


# ---------------------------------------------------------------------------
# findings
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Finding:
    key: str
    property: str
    theorem: str
    case: str            # spec text (runs as is with `tvswarm simulate`)
    shows: str
    reproduce: str

    def to_dict(self) -> dict:
        return dict(self.__dict__)


_F1_CASE = """\
# finding single-centre-N3: f_i = (x - i)^2, so x* = 2 for all t; the swarm starts
# centred on x* (mean of 1, 2.25, 2.75 is 2).  beta = 12.5 = 1.25 x the certified
# max_i |phi_i|_1 <= 10 over |x_i - x*|_inf <= N R = 9 (verify.theory.gains.certify_single)
name = "swarm"
dynamics = "single"
agents = 3
state = ["x"]
cost = "(x - i)**2"

[gains]
alpha = 1.0
beta = 12.5
tau = 1.0

[swarm]
radius = 3.0
spacing = 0.5

[simulation]
t_end = 3.0
dt = 0.001
seed = 0
integrator = "euler"
positions = [[1.0], [2.25], [2.75]]

[checks]
x_box = 8.0
"""

_F2_CASE = """\
# finding paper-single-gain: examples/paper_single.toml (Section V, Eq. costfunc1,
# alpha = 2, beta = 5, tau = 1) with its seed-0 start written out (rounded to 1e-3)
# and a 10 s horizon at dt = 1e-3
name = "paper_single"
dynamics = "single"
agents = 6
state = ["rx", "ry"]
cost = "(rx - i*sin(0.2*t))**2 + (ry - i*cos(0.2*t))**2"

[gains]
alpha = 2.0
beta = 5.0
tau = 1.0

[swarm]
radius = 5.0
spacing = 0.5
potential = "barrier"

[simulation]
t_end = 10.0
dt = 0.001
seed = 0
initial_box = 3.0
positions = [[0.411, -0.691], [-1.377, -1.45], [0.94, 1.238], [0.32, 0.688], [0.131, 1.305], [0.948, -1.492]]
"""

_F3_CASE = """\
# finding euler-step-certified-beta: 6 agents, each starting at its own minimiser
# (f_i = (x - i)^2, positions 1..6); beta = 65 = 2 x the certified requirement 32.5
# over |x_i - x*|_inf <= N R = 30; the spec's dt = 1e-3 (a 1 kHz control loop)
name = "swarm"
dynamics = "single"
agents = 6
state = ["x"]
cost = "(x - i)**2"

[gains]
alpha = 1.0
beta = 65.0
tau = 1.0

[swarm]
radius = 5.0
spacing = 0.5

[simulation]
t_end = 1.0
dt = 0.001
seed = 0
integrator = "euler"
positions = [[1.0], [2.0], [3.0], [4.0], [5.0], [6.0]]

[checks]
x_box = 14.0
"""

_F4_CASE = """\
# finding implicit-sgn-single-sensitive: examples/paper_single.toml from a chain start
# on the x axis, integrated with the harness's decoupled implicit-sgn scheme for 1 s
name = "paper_single"
dynamics = "single"
agents = 6
state = ["rx", "ry"]
cost = "(rx - i*sin(0.2*t))**2 + (ry - i*cos(0.2*t))**2"

[gains]
alpha = 2.0
beta = 5.0
tau = 1.0

[swarm]
radius = 5.0
spacing = 0.5
potential = "barrier"

[simulation]
t_end = 1.0
dt = 0.001
seed = 0
integrator = "implicit-sgn"
positions = [[-2.5, 0.0], [-1.5, 0.0], [-0.5, 0.0], [0.5, 0.0], [1.5, 0.0], [2.5, 0.0]]
"""

FINDINGS: list[Finding] = [
    Finding(
        key="single-centre-N3",
        property="center_tracks_optimum_as_h_to_0",
        theorem="theoremswarm (second half of the proof: sum of the closed loop, W1)",
        case=_F1_CASE,
        shows=("The proof's step 'summing the closed loop, sum_j xdot_j = sum_j phi_j' needs "
               "sum_i sgn(sum_j dV_ij/dx_i) = 0, which holds for N = 2 (s_2 = -s_1) but not "
               "for N >= 3.  Here, with the gain condition met (max |phi_i|_1 = 0.73 along "
               "the run, beta = 12.5), the centre starts on x* = 2 and is pushed to "
               "xbar - x* = -0.114 at t = 0.05 while the three s_i have signs summing to a "
               "non-zero value; the excess over the proof's envelope e(0)e^{-tau t} is "
               "0.121, 0.117, 0.117 at h = 1e-3, 2.5e-4, 6.25e-5: it does not vanish as "
               "h -> 0, so it is the continuous-time closed loop, not the time step.  "
               "(This static example returns to x* once all s_i slide at 0; on the paper's "
               "own example, rotating targets, the centre error stays about 0.40 for "
               "t in [5, 60] at every step size down to 6e-6 — there beta = 5 also misses "
               "the gain condition for t < 1.5, see paper-single-gain.)"),
        reproduce=("python -m verify.testing.properties single-centre-N3 --spec-out f1.toml && "
                   "tvswarm simulate f1.toml --out out/f1 ; "
                   "pytest tests/test_properties.py -k test_theorem1_centre_tracks_xstar -q"),
    ),
    Finding(
        key="paper-single-gain",
        property="gain_condition_along_run",
        theorem="theoremswarm (hypothesis beta >= |phi_i|_1), Section V first example",
        case=_F2_CASE,
        shows=("The paper's own gains for its single-integrator example do not meet its "
               "theorem's hypothesis from a start in the spec's box [-1.5, 1.5]^2: agent "
               "6's minimiser starts at (0, 6), so |phi_6(0)|_1 = |1.2 - x| + |6 - y| > 5; "
               "along this run max_i |phi_i|_1 = 7.74 > beta = 5 at t = 0 (the weaker "
               "|phi_i|_inf the proof actually uses reaches 7.49) and stays above 5 until "
               "t ~ 1.5; afterwards it stays below 4.4.  (The double-integrator example's "
               "beta = 20 meets its condition: the sampled ratio stays near 8-9.)"),
        reproduce=("python -m verify.testing.properties paper-single-gain ; "
                   "tvswarm fuzz examples/paper_single.toml --examples 3 --seed 0"),
    ),
    Finding(
        key="euler-step-certified-beta",
        property="connectivity_maintained (and the step-resolution premise)",
        theorem="none (discretisation of Eq. usingleswarm); Theorem theoremswarm holds here",
        case=_F3_CASE,
        shows=("With beta from the certified condition (65 here) a 1 kHz explicit Euler "
               "loop does not resolve the closed loop: at t = 0.034 a step throws agents 1 "
               "and 2, neighbours at t = 0, to distance 5.09 >= R = 5 (step ratio "
               "|d(x_i - x_j)| / gap = 1.1e3 >> 0.5) and W jumps.  At dt = 5e-4 the run "
               "survives but is still unresolved (ratio 0.89); at dt = 2e-4 "
               "(strategies.resolving_dt) it is resolved, keeps every edge and W decreases.  "
               "The theorem is continuous-time; an embedded agent needs h beta small "
               "against the spacing d (here 2 h beta <= d/16)."),
        reproduce=("python -m verify.testing.properties euler-step-certified-beta ; "
                   "pytest tests/test_properties.py -k kilohertz -q"),
    ),
    Finding(
        key="implicit-sgn-single-sensitive",
        property="harness vs NumPy reference agreement (differential)",
        theorem="none (verify/harness integrator implicit-sgn, single integrator)",
        case=_F4_CASE,
        shows=("The decoupled implicit sign step of the harness (sgn(s_i) -> proj(s_i / "
               "(beta h kappa_i))) does not contract perturbations in the sliding regime: "
               "the C harness and the NumPy reference, same scheme, differ by 3e-14 at "
               "t = 0.05, 2e-12 at 0.3, 4e-9 at 0.5, 6e-5 at 0.75 and 0.34 at t = 1; the "
               "harness alone, start moved by 1e-14, diverges the same way (0.18 at t = 1).  "
               "Explicit Euler stays at 1e-14 over the same second, and the double "
               "integrator's implicit schemes at 1e-15.  Runs with implicit-sgn (single) "
               "are reproducible only for a few tenths of a second."),
        reproduce=("pytest tests/test_differential.py -k implicit_sgn_single -q --runxfail"),
    ),
]

FINDINGS_BY_KEY: dict[str, Finding] = {f.key: f for f in FINDINGS}


def reproduce_finding(key: str, out=None, spec_out: str | None = None
                      ) -> list[PropertyResult]:
    """Run a finding's case and print every property (and the limit property of the
    centre for single-integrator cases in the class); ``spec_out`` writes the spec."""
    out = out or sys.stdout
    f = next((f for f in FINDINGS if f.key == key), None)
    if f is None:
        raise KeyError(f"no finding {key!r}; known: {', '.join(x.key for x in FINDINGS)}")
    if spec_out:
        Path(spec_out).write_text(f.case)
        print(f"wrote {spec_out}", file=out)
    run = run_case(f.case)
    results = check_run(run)
    if run.dynamics == "single" and run.in_class:
        results.append(center_tracks_optimum_as_h_to_0(f.case))
    print(f"{f.key}: {f.property} ({f.theorem})\n{f.shows}\n", file=out)
    print(f"  run: {run.trajectory.message}; step ratio {run.step_ratio:.3g}", file=out)
    for r in results:
        print("  " + r.to_text(), file=out)
    return results


if __name__ == "__main__":   # python -m verify.testing.properties KEY [--spec-out PATH]
    import argparse
    ap = argparse.ArgumentParser(prog="python -m verify.testing.properties",
                                 description="Re-run one of verify.testing.properties.FINDINGS.")
    ap.add_argument("key", choices=[f.key for f in FINDINGS])
    ap.add_argument("--spec-out", default=None, metavar="PATH",
                    help="also write the finding's spec (for tvswarm simulate)")
    a = ap.parse_args()
    reproduce_finding(a.key, spec_out=a.spec_out)
