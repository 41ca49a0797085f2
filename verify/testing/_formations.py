"""Strategies for formation specs (issue 13): ``[swarm] formation`` reference positions,
whose d_ij = ‖c_i − c_j‖ (:mod:`symbolic.spacing`) differ per pair.  Re-exported by
:mod:`verify.testing.strategies`."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st
from hypothesis import reject

from symbolic.spacing import MAX_PAIR_AGENTS
from symbolic.spec import Problem, problem_from_dict

from ._costs import STATE_NAMES
from ._validation import check_dynamics, check_int, check_real, validated


def _check_formations(N, m, R, spread, decimals):
    check_int(N, "N", 2, MAX_PAIR_AGENTS)
    check_int(m, "m", 1, len(STATE_NAMES))
    check_real(R, "R", lo=0, exclude_lo=True)
    check_real(spread, "spread", lo=0, hi=1, exclude_lo=True, exclude_hi=True)
    check_int(decimals, "decimals", 1, 15)


@validated(_check_formations)
@st.composite
def formations(draw, N: int, m: int, R: float, *, spread: float = 0.8,
               decimals: int = 3) -> tuple[tuple[float, ...], ...]:
    """N reference positions in R^m whose pairwise distances d_ij all lie in
    [h/2, spread·R) with h = spread·R/N (a valid ``[swarm] formation`` for radius R):
    an evenly spaced chain along the first axis, each point moved by up to h/4 per
    coordinate, rounded to ``decimals``.  Shrinks towards the even chain (every d_ij a
    multiple of h: few distinct values)."""
    h = spread * R / N
    step = st.floats(-h / 4, h / 4).map(lambda v: round(v, decimals) + 0.0)
    pts = np.zeros((N, m))
    pts[:, 0] = h * np.arange(N)
    for k in range(N):
        for c in range(m):
            pts[k, c] += draw(step)
    pts = np.round(pts - pts.mean(axis=0), decimals) + 0.0
    dist = np.linalg.norm(pts[:, None, :] - pts[None, :, :], axis=-1)
    off = dist[~np.eye(N, dtype=bool)]
    if off.min() < h / 2 or off.max() >= spread * R:
        reject()
    return tuple(tuple(float(v) for v in row) for row in pts)


def _check_formation_problems(dynamics, N, m, R):
    check_dynamics(dynamics)
    check_int(N, "N", 2, MAX_PAIR_AGENTS)
    check_int(m, "m", 1, len(STATE_NAMES))
    check_real(R, "R", lo=0, exclude_lo=True)


@validated(_check_formation_problems)
@st.composite
def formation_problems(draw, dynamics: str = "single", N: int = 4, m: int = 2,
                       R: float = 3.0) -> Problem:
    """A validated Problem flying a drawn :func:`formations` while its centre tracks
    a target moving on a circle (f_i = ‖x − a(t)‖², one cost for all agents), started
    at its formation shrunk by a drawn factor in [0.5, 1] (every pair an initial
    neighbour).  Shrinks towards the even chain, started unshrunk, with a slow target."""
    pos = draw(formations(N, m, R))
    scale = draw(st.sampled_from((1.0, 0.9, 0.75, 0.5)))
    w = draw(st.sampled_from((0.1, 0.2, 0.5)))
    names = list(STATE_NAMES[:m])
    target = [f"sin({w}*t)", f"cos({w}*t)"] + ["0"] * max(m - 2, 0)
    cost = " + ".join(f"({s} - {a})**2" for s, a in zip(names, target))
    gains = {"alpha": 2.0, "beta": 1.0}
    if dynamics == "single":
        gains["tau"] = 1.0
    start = [[round(scale * v, 6) + 0.0 for v in row] for row in pos]
    data = {"name": "formation", "dynamics": dynamics, "agents": N, "state": names,
            "cost": cost, "gains": gains,
            "swarm": {"radius": float(R), "formation": [list(row) for row in pos]},
            "simulation": {"t_end": 1.0, "dt": 1e-3, "positions": start}}
    return problem_from_dict(data)
