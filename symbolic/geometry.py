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
import numpy as np

MIN_SEPARATION = 0.2   # fraction of d: the smallest admissible initial distance


#: up to this many agents :func:`pairs_within` compares all pairs in NumPy; above, a
#: k-d tree (importing scipy.spatial costs about 0.6 s, which a small spec should not pay)
BRUTE_PAIRS_MAX = 1024


def pairs_within(x: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i, j, r) arrays (0-based, i < j, sorted by (i, j)) of the pairs with
    r = ‖x_i − x_j‖ < radius.  Up to ``BRUTE_PAIRS_MAX`` agents every pair is compared
    (O(N²), one (N, N) block); above, the candidates come from a k-d tree
    (``scipy.spatial.cKDTree``, O(N log N + pairs) work and memory) and r is computed
    here, so the test ``r < radius`` is the same rounding either way."""
    x = np.asarray(x, dtype=float)
    N = x.shape[0]
    if N <= BRUTE_PAIRS_MAX:
        d2 = np.sum((x[:, None, :] - x[None, :, :]) ** 2, axis=-1)
        ii, jj = np.nonzero(d2 < radius * radius)
        keep = jj > ii
        ii, jj = ii[keep], jj[keep]
        return ii, jj, np.sqrt(d2[ii, jj])
    from scipy.spatial import cKDTree
    p = cKDTree(x).query_pairs(radius * (1 + 1e-9), output_type="ndarray")
    p = p[np.lexsort((p[:, 1], p[:, 0]))]
    ii, jj = p[:, 0].astype(np.intp), p[:, 1].astype(np.intp)
    d2 = np.sum((x[ii] - x[jj]) ** 2, axis=-1)
    keep = d2 < radius * radius
    return ii[keep], jj[keep], np.sqrt(d2[keep])


def adjacency(x: np.ndarray, R: float) -> np.ndarray:
    """(N, N) boolean adjacency of the neighbour graph ‖x_i − x_j‖ < R (dense)."""
    x = np.asarray(x, dtype=float)
    rel = x[:, None, :] - x[None, :, :]
    A = np.sqrt(np.sum(rel * rel, axis=-1)) < R
    np.fill_diagonal(A, False)
    return A


def neighbour_laplacian(x: np.ndarray, R: float) -> np.ndarray:
    """Unit-weight Laplacian L = D Dᵀ of the neighbour graph (Section II), dense."""
    A = adjacency(x, R).astype(float)
    return np.diag(A.sum(axis=1)) - A


#: up to this many agents λ₂ is the dense ``eigvalsh``; above, the sparse solver
DENSE_LAMBDA2_MAX = 200


def algebraic_connectivity(x: np.ndarray, R: float) -> float:
    """λ₂(L) of the neighbour graph at positions x (Lemma eigvalue); NaN if x is not
    finite, 0 for fewer than two agents.  Up to ``DENSE_LAMBDA2_MAX`` agents the dense
    ``eigvalsh``; above, :func:`sparse_lambda2` on the pairs of :func:`pairs_within`."""
    x = np.asarray(x, dtype=float)
    if x.shape[0] < 2:
        return 0.0
    if not np.all(np.isfinite(x)):
        return float("nan")
    if x.shape[0] <= DENSE_LAMBDA2_MAX:
        return float(np.linalg.eigvalsh(neighbour_laplacian(x, R))[1])
    ii, jj, _ = pairs_within(x, R)
    return sparse_lambda2(x.shape[0], ii, jj)


def _adjacency(N: int, ii, jj):
    """The symmetric unit-weight sparse adjacency (CSR) of the edges (ii[k], jj[k])."""
    import scipy.sparse as sps
    ii, jj = np.asarray(ii, dtype=np.intp), np.asarray(jj, dtype=np.intp)
    w = np.ones(2 * len(ii))
    return sps.coo_matrix((w, (np.r_[ii, jj], np.r_[jj, ii])), shape=(N, N)).tocsr()


def _labels(N: int, ii, jj, A=None) -> np.ndarray:
    """The connected-component label of each vertex (``connected_components``)."""
    from scipy.sparse.csgraph import connected_components
    return connected_components(_adjacency(N, ii, jj) if A is None else A, directed=False)[1]


def sparse_lambda2(N: int, ii: np.ndarray, jj: np.ndarray) -> float:
    """λ₂ of the unit-weight Laplacian of the graph on N vertices with the edges
    (ii[k], jj[k]): exactly 0 when the graph is disconnected (``connected_components``),
    else the second eigenvalue nearest the shift −1/N of ``scipy.sparse.linalg.eigsh``
    in shift-invert mode (L + I/N is positive definite; its sparse LU costs about
    O(N^1.5) on a planar neighbour graph), polished by the Rayleigh quotient of its
    eigenvector projected off the constant vector (the kernel of L)."""
    import scipy.sparse as sps
    from scipy.sparse.linalg import eigsh
    if N < 2:
        return 0.0
    A = _adjacency(N, ii, jj)
    if np.any(_labels(N, ii, jj, A)):      # a vertex outside component 0: disconnected
        return 0.0
    L = (sps.diags(np.asarray(A.sum(axis=1)).ravel()) - A).tocsc()
    if N < 10:          # ARPACK wants a Krylov space wider than k = 2
        return float(np.linalg.eigvalsh(L.toarray())[1])
    vals, vecs = eigsh(L, k=2, sigma=-1.0 / N, which="LM", tol=0)
    v = vecs[:, int(np.argmax(vals))]
    v = v - v.mean()
    return float(v @ (L @ v) / (v @ v))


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
    pairs within R).  With ``stop_at_first`` the scan stops at the
    first close pair (enough to reject a random draw)."""
    x = np.asarray(x, dtype=float)
    N = x.shape[0]
    ii, jj, rr = pairs_within(x, R)
    near = np.nonzero(rr < min_sep)[0]
    if stop_at_first:
        near = near[:1]
    close: list[tuple[float, int, int]] = [(float(rr[k]), int(ii[k]) + 1, int(jj[k]) + 1)
                                           for k in near]
    comps: dict[int, list[int]] = {}
    if not (close and stop_at_first) and N > BRUTE_PAIRS_MAX:     # scipy is loaded: C speed
        labels = _labels(N, ii, jj)
        for a in np.argsort(labels, kind="stable").tolist():
            comps.setdefault(int(labels[a]), []).append(a + 1)
    elif not (close and stop_at_first):
        parent = np.arange(N)
        for a, b in zip(ii.tolist(), jj.tolist()):
            ra, rb = _find(parent, a), _find(parent, b)
            if ra != rb:
                parent[ra] = rb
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
