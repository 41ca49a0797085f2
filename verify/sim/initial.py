"""Initial states: explicit from the spec, or drawn at random.

Random positions are uniform in [-b/2, b/2]^m (b = ``simulation.initial_box``) and
redrawn until the neighbour graph (pairs closer than R, Definition defswarm) is
connected — the hypothesis of both theorems — and no two agents are closer than
``MIN_SEPARATION * d`` (collision-free with a margin; V_ij is singular at r = 0).  With
per-pair spacings d_ij (``[swarm] spacing`` table or ``formation``) d is ``Swarm.d``,
the smallest d_ij: one margin for every pair, the strictest of the per-pair ones
would be larger for the wider pairs, and a start need not resemble the formation.
"""

from __future__ import annotations

import numpy as np

from symbolic.geometry import MIN_SEPARATION, initial_graph
from symbolic.spec import Problem

MAX_DRAWS = 2000


class InitialStateError(ValueError):
    """No admissible initial state (names the spec key to change)."""


def check_initial(x: np.ndarray, R: float, min_sep: float) -> str | None:
    """None if ``x`` is connected for radius R with every distance >= min_sep,
    else a sentence naming the agents (1-based)."""
    g = initial_graph(x, R, min_sep, stop_at_first=True)
    if g.close:
        r, a, b = g.close[0]
        return f"agents {a} and {b} start at distance {r:.3g} < {min_sep:.3g}"
    if not g.connected:
        lonely = g.components[1][0]
        return (f"the initial neighbour graph (radius R = {R:g}) is disconnected "
                f"({len(g.components)} components; agent {lonely} cannot reach agent 1)")
    return None


def initial_state(problem: Problem, seed: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(x0, v0), each (N, m).  Explicit ``simulation.positions`` are validated;
    otherwise positions are drawn with ``seed`` (default ``simulation.seed``)."""
    sim, N, m = problem.simulation, problem.N, problem.m
    R, d = problem.swarm.R, problem.swarm.d
    min_sep = MIN_SEPARATION * d
    v0 = np.zeros((N, m)) if sim.velocities is None else np.array(sim.velocities, float)
    if sim.positions is not None:
        x0 = np.array(sim.positions, float)
        why = check_initial(x0, R, min_sep)
        if why:
            raise InitialStateError(f"simulation.positions: {why}")
        return x0, v0
    rng = np.random.default_rng(sim.seed if seed is None else seed)
    b = sim.initial_box
    for _ in range(MAX_DRAWS):
        x0 = rng.uniform(-b / 2, b / 2, size=(N, m))
        if check_initial(x0, R, min_sep) is None:
            return x0, v0
    raise InitialStateError(
        f"simulation.initial_box: no connected, collision-free start found in {MAX_DRAWS} "
        f"draws of {N} agents in a box of side {b:g} (R = {R:g}, min separation "
        f"{min_sep:.3g}); change initial_box or give simulation.positions")
