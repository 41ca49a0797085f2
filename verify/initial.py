"""Initial states: explicit from the spec, or drawn at random.

Random positions are uniform in [-b/2, b/2]^m (b = ``simulation.initial_box``) and
redrawn until the neighbour graph (pairs closer than R, Definition defswarm) is
connected — the hypothesis of both theorems — and no two agents are closer than
``MIN_SEPARATION * d`` (collision-free with a margin; V_ij is singular at r = 0).
"""

from __future__ import annotations

import numpy as np

from symbolic.spec import Problem

MIN_SEPARATION = 0.2   # fraction of d
MAX_DRAWS = 2000


class InitialStateError(ValueError):
    """No admissible initial state (names the spec key to change)."""


def _pairs_within(x: np.ndarray, radius: float, chunk: int = 2048):
    """Yield (i, j, r) arrays for i < j with r < radius, in row chunks (O(N^2) work,
    O(N * chunk) memory)."""
    N = x.shape[0]
    for s in range(0, N, chunk):
        blk = x[s:s + chunk]
        d2 = np.sum((blk[:, None, :] - x[None, :, :]) ** 2, axis=-1)
        ii, jj = np.nonzero(d2 < radius * radius)
        keep = jj > ii + s
        yield ii[keep] + s, jj[keep], np.sqrt(d2[ii[keep], jj[keep]])


def check_initial(x: np.ndarray, R: float, min_sep: float) -> str | None:
    """None if ``x`` is connected for radius R with every distance >= min_sep,
    else a sentence naming the agents (1-based)."""
    N = x.shape[0]
    parent = np.arange(N)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for ii, jj, rr in _pairs_within(x, R):
        close = np.nonzero(rr < min_sep)[0]
        if close.size:
            k = close[0]
            return (f"agents {ii[k] + 1} and {jj[k] + 1} start at distance {rr[k]:.3g} "
                    f"< {min_sep:.3g}")
        for a, b in zip(ii, jj):
            ra, rb = find(a), find(b)
            if ra != rb:
                parent[ra] = rb
    roots = {find(a) for a in range(N)}
    if len(roots) > 1:
        lonely = next(a for a in range(N) if find(a) != find(0))
        return (f"the initial neighbour graph (radius R = {R:g}) is disconnected "
                f"({len(roots)} components; agent {lonely + 1} cannot reach agent 1)")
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
