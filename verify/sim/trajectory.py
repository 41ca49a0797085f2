"""`Trajectory`: what one closed-loop run produced (docs/design.md, "Data passed between stages").

Produced by the C harness (`verify.sim.harness.loader.simulate`) and by the independent NumPy
reference (`verify.sim.reference.simulate_reference`); both fill the same fields so the two
can be compared array by array.

Records are taken at t = 0, every `record_every` steps, at the final step and at the step
where a failure was detected (K records in all):

=================  =========  ==============================================================
field              shape      meaning
=================  =========  ==============================================================
t                  (K,)       time
x                  (K, N, m)  positions x_i
v                  (K, N, m)  velocities v_i (double integrator); for the single integrator
                              the commanded velocity u_i = x_i' (NaN at a failure record)
min_distance       (K,)       min ||x_i - x_j|| over neighbour pairs (r < R); +inf if none
edges_lost         (K,)       initial neighbour pairs with r >= R (> 0 only at a failure)
W, W1              (K,)       Lyapunov functions of the proofs of Theorems 1 and 2 (double:
                              W1 with the corrected S_i = -NAME_S, see sim.c)
max_phi_l1         (K,)       max_i ||phi_i||_1           (Theorem 1: beta >= this)
pi_phi_norm        (K,)       ||(Pi (x) I_m) Phi||_2       (Theorem 2: beta sqrt(lambda_2) >= this)
sign_switches      (K,)       sign reversals of the sgn arguments since the previous record
edges              (K,)       number of neighbour pairs (r < R)
=================  =========  ==============================================================

`status` is one of "ok", "collision", "edge_lost", "nonfinite"; on a failure
`failure_time`, `failure_agents` (1-based, as in the paper) and `message` say what
happened, e.g. "run stopped at t=1.234: agents 2 and 5 collided (distance 3e-10)".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from symbolic.geometry import (DENSE_LAMBDA2_MAX, algebraic_connectivity, pairs_within,
                               sparse_lambda2)

STATUS_OK = "ok"
STATUS_COLLISION = "collision"
STATUS_EDGE_LOST = "edge_lost"
STATUS_NONFINITE = "nonfinite"
STATUSES = (STATUS_OK, STATUS_COLLISION, STATUS_EDGE_LOST, STATUS_NONFINITE)

INTEGRATORS = ("euler", "implicit-sgn", "implicit-sgn-coupled")

_ARRAYS = ("t", "x", "v", "min_distance", "edges_lost", "W", "W1", "max_phi_l1",
           "pi_phi_norm", "sign_switches", "edges")


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One simulated run; arrays are read-only.  See the module docstring."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    min_distance: np.ndarray
    edges_lost: np.ndarray
    W: np.ndarray
    W1: np.ndarray
    max_phi_l1: np.ndarray
    pi_phi_norm: np.ndarray
    sign_switches: np.ndarray
    edges: np.ndarray
    status: str = STATUS_OK
    failure_time: float | None = None
    failure_agents: tuple[int, ...] = ()
    message: str = ""
    steps: int = 0
    wall_seconds: float = 0.0
    # run settings, for reports and derived quantities
    dynamics: int = 0            # 1 single, 2 double integrator
    integrator: str = "euler"
    dt: float = math.nan
    R: float = math.nan
    source: str = ""             # "harness:<NAME>" or "reference"
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")
        K = np.shape(self.t)[0]
        for name in _ARRAYS:
            arr = np.asarray(getattr(self, name))
            if arr.shape[:1] != (K,):
                raise ValueError(f"Trajectory.{name} has {arr.shape[:1]} records, t has {K}")
            arr = arr.view()              # read-only view; the producer's buffer is not copied
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.x.ndim != 3 or self.v.shape != self.x.shape:
            raise ValueError(f"x and v must both be (K, N, m), got {self.x.shape} and {self.v.shape}")

    # -- convenience -----------------------------------------------------------------
    @property
    def ok(self) -> bool:
        return self.status == STATUS_OK

    @property
    def n_agents(self) -> int:
        return int(self.x.shape[1])

    def center(self) -> np.ndarray:
        """(K, m): mean position, which the theorems say tracks x*(t)."""
        return self.x.mean(axis=1)

    def switch_rate(self) -> np.ndarray:
        """(K,): sign switches per unit time over each record interval (0 at record 0)."""
        rate = np.zeros(self.t.shape)
        if self.t.size > 1:
            span = np.diff(self.t)
            with np.errstate(divide="ignore", invalid="ignore"):
                rate[1:] = np.where(span > 0, self.sign_switches[1:] / span, 0.0)
        return rate

    def total_switches(self) -> int:
        return int(np.sum(self.sign_switches))

    def lambda2(self) -> np.ndarray:
        """(K,): algebraic connectivity of the neighbour graph (r < R) at each record
        (:func:`symbolic.geometry.algebraic_connectivity`); for more than
        ``DENSE_LAMBDA2_MAX`` agents only at the records :meth:`lambda2_records` names
        (NaN at the others): see :func:`lambda2_method`."""
        if not math.isfinite(self.R):
            raise ValueError("this Trajectory has no neighbour radius R")
        out = np.full(self.t.shape, np.nan)
        if self.n_agents <= DENSE_LAMBDA2_MAX:
            for k in self.lambda2_records():
                out[k] = algebraic_connectivity(self.x[k], self.R)
            return out
        last = None       # (pairs, λ₂) of the previous sampled record: the same graph, the same λ₂
        for k in self.lambda2_records():
            ii, jj, _ = pairs_within(self.x[k], self.R)
            if last is None or not (np.array_equal(ii, last[0]) and np.array_equal(jj, last[1])):
                last = (ii, jj, sparse_lambda2(self.n_agents, ii, jj))
            out[k] = last[2]
        return out

    def lambda2_records(self) -> np.ndarray:
        """The record indices :meth:`lambda2` computes λ₂ at: every record up to
        ``DENSE_LAMBDA2_MAX`` agents; above, ``LAMBDA2_SAMPLES`` records evenly spaced
        over the records with finite positions (first and last included), since one
        sparse λ₂ at N = 10⁴ costs about as much as 100 steps of the C loop."""
        K = self.t.shape[0]
        if self.n_agents <= DENSE_LAMBDA2_MAX:
            return np.arange(K)
        finite = np.flatnonzero(np.all(np.isfinite(self.x.reshape(K, -1)), axis=1))
        if finite.size <= LAMBDA2_SAMPLES:
            return finite
        pick = np.unique(np.round(np.linspace(0, finite.size - 1, LAMBDA2_SAMPLES)).astype(int))
        return finite[pick]


#: records at which λ₂ is computed for more than DENSE_LAMBDA2_MAX agents
LAMBDA2_SAMPLES = 9


def lambda2_method(n_agents: int, n_records: int, n_sampled: int) -> str:
    """How :meth:`Trajectory.lambda2` computed the series (``metrics.json``
    ``lambda2_method``)."""
    if n_agents <= DENSE_LAMBDA2_MAX:
        return "dense eigvalsh at every record"
    return (f"sparse eigsh (shift-invert) at {n_sampled} of {n_records} records, sampled "
            f"(N = {n_agents} > {DENSE_LAMBDA2_MAX}); NaN at the others")


# -- messages shared by the harness and the reference -------------------------------

_WHAT = {0: "position x", 1: "velocity v", 2: "control input u"}


def failure_message(status: str, t: float | None, agents: tuple[int, ...], value: float,
                    *, R: float, tol: float, what: int = 0, steps: int = 0) -> str:
    """One sentence for a report."""
    if status == STATUS_OK:
        return f"run completed: {steps} steps to t={t:.6g}"
    if status == STATUS_COLLISION:
        a, b = agents
        return (f"run stopped at t={t:.6g}: agents {a} and {b} collided "
                f"(distance {value:.3g} <= collision tolerance {tol:.3g})")
    if status == STATUS_EDGE_LOST:
        a, b = agents
        return (f"run stopped at t={t:.6g}: agents {a} and {b}, neighbours at t=0, "
                f"separated to distance {value:.6g} >= R={R:g} (connectivity lost)")
    return f"run stopped at t={t:.6g}: non-finite {_WHAT.get(what, 'value')} of agent {agents[0]}"


def coincident_error(a: int, b: int, r: float, tol: float) -> ValueError:
    return ValueError(
        f"x0: agents {a} and {b} start at distance {r:.3g} (at or below the collision "
        f"tolerance {tol:.3g}); V_ij is singular at r = 0, so start them apart")


def disconnected_error(a: int, b: int, n_components: int, R: float,
                       comps: list[list[int]] | None = None) -> ValueError:
    detail = ""
    if comps:
        detail = "; components: " + " ".join("{" + ", ".join(map(str, c)) + "}" for c in comps)
    return ValueError(
        f"x0: the initial neighbour graph (pairs closer than R={R:g}) is disconnected "
        f"({n_components} components): agent {a} cannot reach agent {b}{detail}. "
        f"Theorems 1 and 2 assume G(0) is connected")


# -- output files (``tvswarm simulate --out DIR``) ------------------------------------

TRAJECTORY_SCHEMA = 1


def trajectory_arrays(traj: Trajectory, opt=None) -> dict[str, np.ndarray]:
    """The arrays written to ``trajectory.npz`` (schema: :func:`write_trajectory`)."""
    out = {"schema": np.array(TRAJECTORY_SCHEMA), "t": np.asarray(traj.t),
           "x": np.asarray(traj.x), "v": np.asarray(traj.v)}
    if traj.dynamics == 1:
        out["u"] = np.asarray(traj.v)      # single integrator: v is the commanded u = x'
    out.update(W=np.asarray(traj.W), W1=np.asarray(traj.W1),
               min_distance=np.asarray(traj.min_distance), edges=np.asarray(traj.edges))
    if opt is not None:
        out["x_star"] = np.asarray(opt.x)
        out["v_star"] = np.asarray(opt.v)
    return out


#: trajectory.csv is written up to this many rows (records x agents): at N = 10^4 and
#: 500 records it would be 1 GB of text and take a minute, for what trajectory.npz holds
CSV_MAX_ROWS = 1_000_000


def csv_rows(traj: Trajectory) -> int:
    """The rows ``trajectory.csv`` would have: one per record and agent."""
    return int(traj.x.shape[0] * traj.x.shape[1])


def write_trajectory(out_dir, traj: Trajectory, state: tuple[str, ...], opt=None) -> tuple:
    """Write ``out_dir/trajectory.npz`` and, up to ``CSV_MAX_ROWS`` rows,
    ``out_dir/trajectory.csv``; returns both paths (the second None when the CSV was not
    written).  The npz is not compressed: positions barely compress (about 6 %), and
    zlib took 14 s on the 160 MB of N = 10^4 agents over 500 records.

    ``trajectory.npz`` (``numpy.load``), K records, N agents, m coordinates:

    ============  =========  ===========================================================
    key           shape      meaning
    ============  =========  ===========================================================
    schema        ()         1
    t             (K,)       time of each record
    x             (K, N, m)  positions x_i (agent i is index i-1)
    v             (K, N, m)  velocities v_i (double) / commanded velocity u_i (single)
    u             (K, N, m)  single integrator only: u_i = x_i' (the same numbers as v)
    W, W1         (K,)       Lyapunov functions of the proofs
    min_distance  (K,)       min ||x_i - x_j|| over neighbour pairs (+inf if none)
    edges         (K,)       number of neighbour pairs
    x_star        (K, m)     x*(t); v_star: its derivative v*(t)
    ============  =========  ===========================================================

    ``trajectory.csv``: one row per record and agent, columns ``record, t, agent`` (1-based),
    ``x_<name>`` per state name, ``v_<name>`` (``u_<name>`` for the single integrator),
    ``W, W1, xstar_<name>``; a non-finite value (the record at a failure) is written as
    ``nan``.  The control input of the double integrator is not recorded."""
    from pathlib import Path
    out_dir = Path(out_dir)
    arrays = trajectory_arrays(traj, opt)
    npz = out_dir / "trajectory.npz"
    with open(npz, "wb") as fh:
        np.savez(fh, **arrays)
    if csv_rows(traj) > CSV_MAX_ROWS:
        return npz, None
    K, N, m = traj.x.shape
    vname = "u" if traj.dynamics == 1 else "v"
    cols = (["record", "t", "agent"] + [f"x_{s}" for s in state] + [f"{vname}_{s}" for s in state]
            + ["W", "W1"] + ([f"xstar_{s}" for s in state] if opt is not None else []))
    rec = np.repeat(np.arange(K), N)
    parts = [rec[:, None], np.repeat(np.asarray(traj.t), N)[:, None],
             np.tile(np.arange(1, N + 1), K)[:, None],
             np.asarray(traj.x).reshape(K * N, m), np.asarray(traj.v).reshape(K * N, m),
             np.repeat(np.asarray(traj.W), N)[:, None], np.repeat(np.asarray(traj.W1), N)[:, None]]
    if opt is not None:
        parts.append(np.repeat(np.asarray(opt.x), N, axis=0))
    table = np.hstack([np.asarray(p, dtype=float) for p in parts])
    fmt = ["%d", "%.17g", "%d"] + ["%.17g"] * (table.shape[1] - 3)
    csv = out_dir / "trajectory.csv"
    np.savetxt(csv, table, delimiter=",", header=",".join(cols), comments="", fmt=fmt)
    return npz, csv
