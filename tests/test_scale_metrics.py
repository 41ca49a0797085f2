"""Metrics at scale (issue 28 item 1): the sparse λ₂ against the dense one, the k-d tree
pairs against all pairs, λ₂ sampled at a few records for a large swarm (and named so), the
formation deviation in blocks, and no trajectory.csv beyond CSV_MAX_ROWS."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from symbolic import geometry
from symbolic.geometry import (DENSE_LAMBDA2_MAX, initial_graph, pairs_within,
                               sparse_lambda2)
from verify.sim import metrics, trajectory
from verify.sim.trajectory import (LAMBDA2_SAMPLES, Trajectory, csv_rows, lambda2_method,
                                   write_trajectory)


def _dense_lambda2(N: int, ii, jj) -> float:
    A = np.zeros((N, N))
    A[ii, jj] = A[jj, ii] = 1.0
    return float(np.linalg.eigvalsh(np.diag(A.sum(axis=1)) - A)[1])


@st.composite
def connected_graphs(draw, lo=2, hi=60):
    """A random spanning tree (vertex k joins one of 0..k-1) plus random extra edges."""
    N = draw(st.integers(lo, hi))
    parents = [draw(st.integers(0, k - 1)) for k in range(1, N)]
    edges = {(p, k) for k, p in enumerate(parents, start=1)}
    extra = draw(st.lists(st.tuples(st.integers(0, N - 1), st.integers(0, N - 1)),
                          max_size=3 * N))
    edges |= {(min(a, b), max(a, b)) for a, b in extra if a != b}
    pairs = np.array(sorted(edges), dtype=np.intp).reshape(-1, 2)
    return N, pairs[:, 0], pairs[:, 1]


@settings(max_examples=25, deadline=None)
@given(connected_graphs())
def test_sparse_lambda2_agrees_with_dense_on_connected_graphs(g):
    N, ii, jj = g
    dense = _dense_lambda2(N, ii, jj)
    assert dense > 1e-12                     # connected: λ₂ > 0 (the oracle agrees)
    assert sparse_lambda2(N, ii, jj) == pytest.approx(dense, rel=1e-9, abs=1e-12)


@settings(max_examples=25, deadline=None)
@given(connected_graphs(lo=1, hi=30), connected_graphs(lo=1, hi=30))
def test_sparse_lambda2_is_zero_on_disconnected_graphs(g, h):
    """Two connected graphs side by side: λ₂ is exactly 0."""
    (n1, i1, j1), (n2, i2, j2) = g, h
    N = n1 + n2
    if N < 2:
        return
    ii, jj = np.r_[i1, i2 + n1], np.r_[j1, j2 + n1]
    assert sparse_lambda2(N, ii, jj) == 0.0
    assert abs(_dense_lambda2(N, ii, jj)) < 1e-9


def test_kd_tree_pairs_and_components_match_all_pairs():
    """Above BRUTE_PAIRS_MAX the k-d tree path: the same pairs, distances and components
    as comparing every pair (and as the union-find of the small path)."""
    rng = np.random.default_rng(5)
    N = geometry.BRUTE_PAIRS_MAX + 76
    x = rng.uniform(0.0, 40.0, (N, 2))
    R = 1.3
    ii, jj, r = pairs_within(x, R)
    d = np.sqrt(np.sum((x[:, None, :] - x[None, :, :]) ** 2, axis=-1))
    bi, bj = np.nonzero(np.triu(d < R, 1))
    np.testing.assert_array_equal(ii, bi)
    np.testing.assert_array_equal(jj, bj)
    np.testing.assert_allclose(r, d[bi, bj], rtol=1e-15)
    big = initial_graph(x, R, 0.05)
    small_max, geometry.BRUTE_PAIRS_MAX = geometry.BRUTE_PAIRS_MAX, N   # union-find path
    try:
        small = initial_graph(x, R, 0.05)
    finally:
        geometry.BRUTE_PAIRS_MAX = small_max
    assert len(big.components) > 1 and big.components == small.components
    assert big.close == small.close


def _traj(x: np.ndarray, R: float) -> Trajectory:
    K = x.shape[0]
    z = np.zeros(K)
    return Trajectory(t=np.linspace(0.0, 1.0, K), x=x, v=np.zeros_like(x), min_distance=z,
                      edges_lost=z.astype(int), W=z, W1=z, max_phi_l1=z, pi_phi_norm=z,
                      sign_switches=z.astype(int), edges=z.astype(int), steps=K, dt=0.1,
                      R=R, dynamics=1)


def test_lambda2_of_a_large_swarm_is_sampled_and_says_so():
    """N > DENSE_LAMBDA2_MAX: λ₂ at LAMBDA2_SAMPLES records (first and last included),
    equal there to the dense λ₂ of that record, NaN elsewhere; the method names it."""
    N, K = DENSE_LAMBDA2_MAX + 25, 40
    side = int(np.ceil(np.sqrt(N)))
    grid = np.stack([np.arange(N) % side, np.arange(N) // side], axis=1).astype(float)
    scale = 1.0 + 0.01 * np.arange(K)                     # the lattice spreads out
    x = grid[None] * scale[:, None, None]
    tr = _traj(x, R=1.5)
    lam = tr.lambda2()
    rec = tr.lambda2_records()
    assert len(rec) == LAMBDA2_SAMPLES and rec[0] == 0 and rec[-1] == K - 1
    assert np.isnan(np.delete(lam, rec)).all()
    for k in rec[[0, -1]]:
        ii, jj, _ = pairs_within(x[k], 1.5)
        assert lam[k] == pytest.approx(_dense_lambda2(N, ii, jj), rel=1e-9)
    assert lam[-1] < lam[0]           # diagonals (r = 1.41 scale) leave R = 1.5
    method = lambda2_method(N, K, len(rec))
    assert "sampled" in method and f"{len(rec)} of {K}" in method
    assert "every record" in lambda2_method(DENSE_LAMBDA2_MAX, K, K)


def test_formation_deviation_blocks_agree_with_one_block(monkeypatch):
    rng = np.random.default_rng(2)
    x = rng.normal(size=(7, 9, 3))
    ii, jj = np.triu_indices(9, 1)
    dij = rng.uniform(0.5, 1.5, ii.size)
    whole = metrics.formation_deviation(x, ii, jj, dij)
    monkeypatch.setattr(metrics, "_BLOCK_CELLS", 3 * 7 * 4)      # 4 pairs a block
    blocks = metrics.formation_deviation(x, ii, jj, dij)
    dev = np.abs(np.linalg.norm(x[:, ii] - x[:, jj], axis=2) - dij)
    for got in (whole, blocks):
        np.testing.assert_allclose(got[0], dev.max(axis=1), rtol=1e-14)
        np.testing.assert_allclose(got[1], dev.mean(axis=1), rtol=1e-13)


def test_no_csv_beyond_the_row_limit(tmp_path, monkeypatch):
    x = np.random.default_rng(0).normal(size=(4, 3, 2))
    tr = _traj(x, R=2.0)
    monkeypatch.setattr(trajectory, "CSV_MAX_ROWS", csv_rows(tr) - 1)
    npz, csv = write_trajectory(tmp_path, tr, ("a", "b"))
    assert csv is None and not (tmp_path / "trajectory.csv").exists()
    np.testing.assert_array_equal(np.load(npz)["x"], x)
    monkeypatch.setattr(trajectory, "CSV_MAX_ROWS", csv_rows(tr))
    _, csv = write_trajectory(tmp_path, tr, ("a", "b"))
    assert len(csv.read_text().splitlines()) == 1 + csv_rows(tr)


def test_crowd_figures_draw_one_artist_per_kind_at_a_stride(tmp_path, monkeypatch):
    """N > LEGEND_AGENTS: the paths are one collection (not an artist per agent), drawn
    at every k-th record beyond PLOT_POINTS positions, which the notes say."""
    from types import SimpleNamespace
    from verify.report import plots
    K, N = 30, 25
    x = np.cumsum(np.random.default_rng(1).normal(size=(K, N, 3)), axis=0)
    tr = _traj(x, R=2.0)
    opt = SimpleNamespace(t=tr.t, x=np.zeros((K, 3)))
    monkeypatch.setattr(plots, "PLOT_POINTS", K * N // 3)
    notes: list = []
    t, drawn = plots._drawn_records(tr, notes)
    assert len(t) == drawn.shape[0] == 11 and drawn[-1].tolist() == x[-1].tolist()
    assert "1 record in 3" in notes[0]
    fig, ax = plots.pyplot().subplots()
    plots._pair_panel(ax, drawn, opt, 0, 1, ["a", "b", "c"], plots.pyplot().cm.tab10(
        np.arange(N) % 10))
    assert len(ax.collections) == 3 and len(ax.lines) == 2    # paths, starts, ends; centre, x*
    plots.pyplot().close(fig)
    assert plots.plot_trajectories_3d(tr, opt, "t", tmp_path / "t3.png").stat().st_size > 0
