"""Neighbour-graph geometry shared by every layer (a leaf: imports nothing of tvswarm).

Neighbours, per Definition defswarm: agents i, j with ‖x_i − x_j‖ < R.  The initial
graph G(0) must be connected (hypothesis of Theorems theoremswarm and
theoremswarmdouble) and no two agents may start closer than the minimum separation
``MIN_SEPARATION · d`` (V_ij is singular at r = 0).  The simulator (verify.sim), the
diagnoses (symbolic.diagnostics), the gain certificate and the strategies all use
these functions, so they agree on what a valid start is.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import numpy as np

MIN_SEPARATION = 0.2   # fraction of d: the smallest admissible initial distance


def pairs_within(x: np.ndarray, radius: float, chunk: int = 2048
                 ) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Yield (i, j, r) arrays (0-based, i < j) of the pairs with r = ‖x_i − x_j‖ < radius,
    in row chunks: O(N²) work, O(N · chunk) memory."""
    x = np.asarray(x, dtype=float)
    N = x.shape[0]
    for s in range(0, N, chunk):
        blk = x[s:s + chunk]
        d2 = np.sum((blk[:, None, :] - x[None, :, :]) ** 2, axis=-1)
        ii, jj = np.nonzero(d2 < radius * radius)
        keep = jj > ii + s
        yield ii[keep] + s, jj[keep], np.sqrt(d2[ii[keep], jj[keep]])


def adjacency(x: np.ndarray, R: float) -> np.ndarray:
    """(N, N) boolean adjacency of the neighbour graph ‖x_i − x_j‖ < R (dense)."""
    x = np.asarray(x, dtype=float)
    rel = x[:, None, :] - x[None, :, :]
    A = np.sqrt(np.sum(rel * rel, axis=-1)) < R
    np.fill_diagonal(A, False)
    return A


def neighbour_laplacian(x: np.ndarray, R: float) -> np.ndarray:
    """Unit-weight Laplacian L = D Dᵀ of the neighbour graph (Section II)."""
    A = adjacency(x, R).astype(float)
    return np.diag(A.sum(axis=1)) - A


def algebraic_connectivity(x: np.ndarray, R: float) -> float:
    """λ₂(L) of the neighbour graph at positions x (Lemma eigvalue); NaN if x is not
    finite, 0 for fewer than two agents."""
    x = np.asarray(x, dtype=float)
    if x.shape[0] < 2:
        return 0.0
    if not np.all(np.isfinite(x)):
        return float("nan")
    return float(np.linalg.eigvalsh(neighbour_laplacian(x, R))[1])


def components(adjacency_matrix: np.ndarray) -> list[list[int]]:
    """Connected components (sorted 1-based agent lists, ordered by their first agent)
    of a boolean adjacency matrix."""
    A = np.asarray(adjacency_matrix, dtype=bool)
    n = A.shape[0]
    seen = np.zeros(n, dtype=bool)
    out: list[list[int]] = []
    for s in range(n):
        if seen[s]:
            continue
        comp, stack = [], [s]
        seen[s] = True
        while stack:
            a = stack.pop()
            comp.append(a)
            for b in np.nonzero(A[a] & ~seen)[0]:
                seen[b] = True
                stack.append(int(b))
        out.append(sorted(c + 1 for c in comp))
    return out


@dataclass(frozen=True)
class InitialGraph:
    """What is wrong (if anything) with a start: pairs closer than ``min_sep``
    (``close``: (distance, a, b) with 1-based a < b, sorted by agents) and the connected
    components of the neighbour graph (``components``: 1-based lists)."""

    R: float
    min_sep: float
    close: tuple[tuple[float, int, int], ...]
    components: tuple[tuple[int, ...], ...]

    @property
    def connected(self) -> bool:
        return len(self.components) <= 1

    @property
    def ok(self) -> bool:
        return self.connected and not self.close


def _find(parent: np.ndarray, a: int) -> int:
    while parent[a] != a:
        parent[a] = parent[parent[a]]
        a = int(parent[a])
    return a


def initial_graph(x: np.ndarray, R: float, min_sep: float, *, stop_at_first: bool = False
                  ) -> InitialGraph:
    """Close pairs and components of the neighbour graph at ``x`` (union-find over the
    pairs within R, linear memory in N).  With ``stop_at_first`` the scan stops at the
    first close pair (enough to reject a random draw)."""
    x = np.asarray(x, dtype=float)
    N = x.shape[0]
    parent = np.arange(N)
    close: list[tuple[float, int, int]] = []
    for ii, jj, rr in pairs_within(x, R):
        near = np.nonzero(rr < min_sep)[0]
        close += [(float(rr[k]), int(ii[k]) + 1, int(jj[k]) + 1) for k in near]
        if close and stop_at_first:
            break
        for a, b in zip(ii, jj):
            ra, rb = _find(parent, int(a)), _find(parent, int(b))
            if ra != rb:
                parent[ra] = rb
    comps: dict[int, list[int]] = {}
    if not (close and stop_at_first):
        for a in range(N):
            comps.setdefault(_find(parent, a), []).append(a + 1)
    ordered = tuple(tuple(c) for c in sorted(comps.values(), key=lambda c: c[0]))
    close.sort(key=lambda c: (c[1], c[2]))
    return InitialGraph(float(R), float(min_sep), tuple(close), ordered)


def closest_between(x: np.ndarray, group_a, group_b, chunk: int = 1024) -> tuple[float, int, int]:
    """(distance, a, b): the closest pair with a in ``group_a``, b in ``group_b``
    (1-based agent lists)."""
    x = np.asarray(x, dtype=float)
    a_idx = np.asarray(list(group_a)) - 1
    b_idx = np.asarray(list(group_b)) - 1
    best = (float("inf"), 0, 0)
    for s in range(0, len(a_idx), chunk):
        blk = a_idx[s:s + chunk]
        dd = np.sqrt(np.sum((x[blk][:, None, :] - x[b_idx][None, :, :]) ** 2, axis=-1))
        k = np.unravel_index(np.argmin(dd), dd.shape)
        if dd[k] < best[0]:
            best = (float(dd[k]), int(blk[k[0]]) + 1, int(b_idx[k[1]]) + 1)
    return best


def min_separation(x: np.ndarray) -> float:
    """The smallest pairwise distance min_{i<j} ‖x_i − x_j‖ (inf for fewer than two)."""
    x = np.asarray(x, dtype=float)
    if x.shape[0] < 2:
        return float("inf")
    rel = x[:, None, :] - x[None, :, :]
    r = np.sqrt(np.sum(rel * rel, axis=-1))
    np.fill_diagonal(r, np.inf)
    return float(r.min())
