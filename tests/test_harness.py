"""The C closed-loop harness (verify/harness) against the NumPy reference (verify/reference).

Controllers are the HAND-WRITTEN fixtures in tests/data/handwritten (paper_single,
paper_double: the paper's Section V examples; swarm3d: a 294-agent 3-D swarm for the
cell-grid neighbour search).  The Python callables below are independent NumPy/`math`
transcriptions of the same hand derivations.

Agreement tolerance.  Harness and reference run the same scheme with the same operation
order (neighbours in ascending j, sums from 0, the same update formulas) and `math.sin`
is the C library's sin, so for "euler" and "implicit-sgn" the trajectories are expected
to agree bit for bit (they do: max |dx| = 0 here).  Rounding differences could only
matter where an argument of sgn crosses 0 differently in the two codes: a flip there
changes u by 2 beta in one step, i.e. x by 2 beta dt^2 (double) / v by 2 beta dt.
We assert 1e-9, far below that jump (2*20*1e-4 = 4e-3 in v) and far above accumulated
round-off of a bit-different evaluation (~1e-13 over 5000 steps).  For
"implicit-sgn-coupled" the two codes use different solvers for the implicit sign step
(Gauss-Seidel in C, FISTA here); both stop at ~1e-12..1e-14 of the unique solution, so
1e-9 holds as well (observed ~1e-15).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from verify.sim.harness import (STRICT_CFLAGS, HarnessBuildError, build_harness, load_harness,
                            simulate)
from verify.sim.reference import simulate_reference
from verify.sim.trajectory import Trajectory

HAND = Path(__file__).parent / "data" / "handwritten"
TOL = 1e-9
N3D = 125          # swarm3d built with -DSWARM3D_N=125: a 5x5x5 lattice


# ---------------------------------------------------------------------------------
# independent Python transcriptions of the fixtures
# ---------------------------------------------------------------------------------

def make_potential(R: float, d: float):
    def prim(r):
        return r * r / 2.0 - (2.0 * R + d) * r + (R * R + 2.0 * d * R) * math.log(r) + d * R * R / r

    def norm(rel):
        s = 0.0
        for c in rel:
            s += c * c
        return math.sqrt(s)

    def potential_grad(rel, initial):
        r = norm(rel)
        if initial:
            dv = (r - d) * (R * (r + d) - 2.0 * d * r) / (r * r * (R - r) * (R - r))
        elif r < R:
            dv = (r - d) * (R - r) * (R - r) / (r * r)
        else:
            dv = 0.0
        return np.array([dv * c / r for c in rel])

    def potential(rel, initial):
        r = norm(rel)
        if initial:
            return math.inf if r >= R else (r - d) * (r - d) / (r * (R - r))
        return prim(min(r, R)) - prim(d)

    return potential_grad, potential


# paper_single: f_i = (rx - i sin 0.2t)^2 + (ry - i cos 0.2t)^2, tau = 1
def single_phi(i, t, x, v):
    s, c = math.sin(0.2 * t), math.cos(0.2 * t)
    return np.array([-1.0 * (x[0] - i * s) + 0.2 * i * c, -1.0 * (x[1] - i * c) - 0.2 * i * s])


def single_grad(i, t, x):
    return np.array([2.0 * (x[0] - i * math.sin(0.2 * t)), 2.0 * (x[1] - i * math.cos(0.2 * t))])


# paper_double: f_i = (rx + 2i sin(0.5t)/(t+1))^2 + (ry + i sin 0.1t)^2
def double_g(i, t):
    s5, c5, s1, c1 = math.sin(0.5 * t), math.cos(0.5 * t), math.sin(0.1 * t), math.cos(0.1 * t)
    b = t + 1.0
    g = np.array([2.0 * i * s5 / b, i * s1])
    g1 = np.array([2.0 * i * (0.5 * c5 / b - s5 / (b * b)), 0.1 * i * c1])
    g2 = np.array([2.0 * i * (-0.25 * s5 / b - c5 / (b * b) + 2.0 * s5 / (b * b * b)),
                   -0.01 * i * s1])
    return g, g1, g2


def double_phi(i, t, x, v):
    g, g1, g2 = double_g(i, t)
    return -(g2 + v + g1) - 4.0 * (x + g)


def double_grad(i, t, x):
    return 2.0 * (x + double_g(i, t)[0])


def double_S(i, t, x, v):          # literally the paper's S_i = H^-1 (d/dt grad f + grad f)
    g, g1, _ = double_g(i, t)
    return g1 + x + g


# swarm3d: f_i = ||x - c_i(t)||^2
def swarm_c(i, t):
    c = np.array([0.5 * math.sin(t) + 0.001 * i, 0.5 * math.cos(t), 0.1 * math.sin(2.0 * t)])
    c1 = np.array([0.5 * math.cos(t), -0.5 * math.sin(t), 0.2 * math.cos(2.0 * t)])
    c2 = np.array([-0.5 * math.sin(t), -0.5 * math.cos(t), -0.4 * math.sin(2.0 * t)])
    return c, c1, c2


def swarm_phi_single(i, t, x, v):
    c, c1, _ = swarm_c(i, t)
    return -1.0 * (x - c) + c1


def swarm_phi_double(i, t, x, v):
    c, c1, c2 = swarm_c(i, t)
    return c2 - v + c1 - 4.0 * (x - c)


PAPER = {
    # name: (phi, grad, S, alpha, beta, R, d, dynamics)
    "paper_single": (single_phi, single_grad, None, 2.0, 5.0, 5.0, 0.5, 1),
    "paper_double": (double_phi, double_grad, double_S, 10.0, 20.0, 5.0, 0.5, 2),
}


# ---------------------------------------------------------------------------------
# fixtures
# ---------------------------------------------------------------------------------

@pytest.fixture(scope="session")
def build_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("tvsim")


@pytest.fixture(scope="session")
def libs(build_dir):
    """Every handwritten controller, compiled with the strict flags of docs/design.md."""
    out = {}
    for name in ("paper_single", "paper_double"):
        out[name] = load_harness(build_harness(HAND, name, build_dir, cflags=STRICT_CFLAGS), name)
    for dyn in (1, 2):
        so = build_harness(HAND, "swarm3d", build_dir, cflags=STRICT_CFLAGS,
                           defines=[f"SWARM3D_DYNAMICS={dyn}", f"SWARM3D_N={N3D}"])
        out[f"swarm3d_{dyn}"] = load_harness(so, "swarm3d")
    return out


def paper_start(seed: int, n: int = 6, box: float = 3.0, min_sep: float = 0.3) -> np.ndarray:
    """Seeded start in a box x box square: connected (diagonal < R = 5), no close pair."""
    rng = np.random.default_rng(seed)
    while True:
        x = rng.uniform(0.0, box, (n, 2))
        r = np.linalg.norm(x[:, None] - x[None], axis=-1) + np.eye(n) * 1e9
        if r.min() >= min_sep:
            return x


def lattice_start(seed: int, a: float = 0.6, jitter: float = 0.01) -> np.ndarray:
    """Jittered 5x5x5 lattice for swarm3d (R = 1, 4x4x4 cells): initial pairs at
    r <= 0.89, and the body diagonals (r >= 1.004) just outside R, free to enter."""
    rng = np.random.default_rng(seed)
    g = np.array([(i, j, k) for i in range(5) for j in range(5) for k in range(5)], float)
    return g * a + rng.uniform(-jitter, jitter, (N3D, 3))


def reference_for(name: str, x0, v0, t_end, dt, record_every, integrator):
    phi, grad, S, alpha, beta, R, d, dyn = PAPER[name]
    pg, pot = make_potential(R, d)
    return simulate_reference(phi, pg, x0, v0, t_end, dt, record_every, alpha, beta, R, dyn,
                              grad=grad, S=S, potential=pot, integrator=integrator, d=d)


def reference_for_tol(name: str, x0, v0, t_end, dt, record_every, tol):
    phi, grad, S, alpha, beta, R, d, dyn = PAPER[name]
    pg, _ = make_potential(R, d)
    return simulate_reference(phi, pg, x0, v0, t_end, dt, record_every, alpha, beta, R, dyn,
                              collision_tol=tol)


def assert_same(c: Trajectory, r: Trajectory, *, tol: float = TOL, exact_counts: bool = True):
    assert c.status == r.status, (c.message, r.message)
    assert c.t.shape == r.t.shape and c.x.shape == r.x.shape
    np.testing.assert_array_equal(c.t, r.t)
    np.testing.assert_allclose(c.x, r.x, rtol=0, atol=tol)
    np.testing.assert_allclose(c.v, r.v, rtol=0, atol=tol)
    np.testing.assert_allclose(c.min_distance, r.min_distance, rtol=0, atol=tol)
    np.testing.assert_array_equal(c.edges_lost, r.edges_lost)
    np.testing.assert_array_equal(c.edges, r.edges)
    np.testing.assert_allclose(c.max_phi_l1, r.max_phi_l1, rtol=1e-12, atol=tol)
    np.testing.assert_allclose(c.pi_phi_norm, r.pi_phi_norm, rtol=1e-12, atol=tol)
    if exact_counts:
        np.testing.assert_array_equal(c.sign_switches, r.sign_switches)
    assert c.failure_agents == r.failure_agents
    assert c.steps == r.steps


def test_handwritten_terms_match_a_sympy_derivation():
    """The fixtures were derived by hand; check them against the paper's formulas
    (Eq. usingleswarm: phi; Eq. uswarm: phi, S) evaluated with SymPy."""
    import sympy as sp
    t, rx, ry, vx, vy, i = sp.symbols("t rx ry vx vy i", real=True)
    X, Vv = sp.Matrix([rx, ry]), sp.Matrix([vx, vy])
    costs = {
        "paper_single": (rx - i * sp.sin(sp.Rational(1, 5) * t)) ** 2
                        + (ry - i * sp.cos(sp.Rational(1, 5) * t)) ** 2,
        "paper_double": (rx + 2 * i * sp.sin(t / 2) / (t + 1)) ** 2 + (ry + i * sp.sin(t / 10)) ** 2,
    }
    rng = np.random.default_rng(0)
    for name, f in costs.items():
        grad = sp.Matrix([f]).jacobian(X).T
        H = grad.jacobian(X)
        Hi = H.inv()
        gt = grad.diff(t)
        if name == "paper_single":
            phi = -Hi * (1 * grad + gt)
            S = None
        else:
            dgrad = H * Vv + gt                       # d grad f / dt
            dH = H.diff(t) + sum((H.diff(X[k]) * Vv[k] for k in range(2)), sp.zeros(2, 2))
            phi = -Hi * (dgrad.diff(t) + dgrad) - H * grad + Hi * dH * Hi * (gt + grad)
            S = Hi * (gt + grad)
        args = (i, t, rx, ry, vx, vy)
        fphi, fgrad = sp.lambdify(args, phi), sp.lambdify(args, grad)
        fS = sp.lambdify(args, S) if S is not None else None
        hand_phi, hand_grad, hand_S = PAPER[name][0], PAPER[name][1], PAPER[name][2]
        for _ in range(20):
            k, tt = int(rng.integers(1, 7)), float(rng.uniform(0, 60))
            x, v = rng.normal(0, 3, 2), rng.normal(0, 3, 2)
            a = (k, tt, x[0], x[1], v[0], v[1])
            vv = v if name == "paper_double" else np.zeros(2)
            np.testing.assert_allclose(hand_phi(k, tt, x, vv), np.ravel(fphi(*a)), rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(hand_grad(k, tt, x), np.ravel(fgrad(*a)), rtol=1e-12, atol=1e-12)
            if fS is not None:
                np.testing.assert_allclose(hand_S(k, tt, x, v), np.ravel(fS(*a)), rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------------------------
# build
# ---------------------------------------------------------------------------------

def test_strict_build_and_compiled_constants(libs):
    s, d = libs["paper_single"], libs["paper_double"]
    assert (s.N, s.m, s.dynamics, s.alpha, s.beta, s.R, s.d) == (6, 2, 1, 2.0, 5.0, 5.0, 0.5)
    assert (d.N, d.m, d.dynamics, d.alpha, d.beta, d.R, d.d) == (6, 2, 2, 10.0, 20.0, 5.0, 0.5)
    assert libs["swarm3d_1"].dynamics == 1 and libs["swarm3d_2"].dynamics == 2
    assert libs["swarm3d_1"].path != libs["swarm3d_2"].path      # flags are part of the hash


def test_build_is_cached_and_tracks_sources(build_dir, tmp_path):
    so = build_harness(HAND, "paper_single", build_dir, cflags=STRICT_CFLAGS)
    mtime = so.stat().st_mtime_ns
    assert build_harness(HAND, "paper_single", build_dir, cflags=STRICT_CFLAGS) == so
    assert so.stat().st_mtime_ns == mtime
    gen = tmp_path / "gen"
    gen.mkdir()
    for ext in ("h", "c"):
        (gen / f"paper_single.{ext}").write_text((HAND / f"paper_single.{ext}").read_text())
    first = build_harness(gen, "paper_single", tmp_path / "b")
    (gen / "paper_single.c").write_text((HAND / "paper_single.c").read_text() + "\n/* edit */\n")
    assert build_harness(gen, "paper_single", tmp_path / "b") != first


def test_build_error_carries_compiler_stderr(tmp_path):
    (tmp_path / "broken.h").write_text((HAND / "paper_single.h").read_text()
                                       .replace("paper_single", "broken"))
    (tmp_path / "broken.c").write_text('#include "broken.h"\nvoid broken_grad(int i) { return 1; }\n')
    with pytest.raises(HarnessBuildError) as info:
        build_harness(tmp_path, "broken", tmp_path / "b", cflags=STRICT_CFLAGS)
    assert "'broken' failed" in str(info.value) and "error" in info.value.stderr
    with pytest.raises(ValueError, match="C identifier"):
        build_harness(tmp_path, "bad-name", tmp_path / "b")
    with pytest.raises(FileNotFoundError):
        build_harness(tmp_path, "missing", tmp_path / "b")


def test_load_checks_the_name(libs):
    with pytest.raises(ValueError, match="built for controller 'paper_single'"):
        load_harness(libs["paper_single"].path, "paper_double")


# ---------------------------------------------------------------------------------
# harness == reference
# ---------------------------------------------------------------------------------

@pytest.mark.parametrize("name,integrator,t_end,seed,random_v0", [
    ("paper_single", "euler", 0.5, 0, False),
    ("paper_double", "euler", 0.5, 1, False),
    ("paper_double", "euler", 0.1, 2, True),
    ("paper_single", "implicit-sgn", 0.05, 3, False),
    ("paper_double", "implicit-sgn", 0.1, 4, True),
    ("paper_double", "implicit-sgn-coupled", 0.02, 5, True),
])
def test_paper_examples_match_reference(libs, name, integrator, t_end, seed, random_v0):
    x0 = paper_start(seed)
    v0 = np.random.default_rng(100 + seed).normal(0.0, 1.0, x0.shape) if random_v0 else None
    c = simulate(libs[name], x0, v0, t_end, 1e-4, 50, integrator)
    r = reference_for(name, x0, v0, t_end, 1e-4, 50, integrator)
    assert c.ok, c.message
    assert_same(c, r)
    # W, W1 use NAME_potential, NAME_grad, NAME_S: checks those C functions too
    np.testing.assert_allclose(c.W, r.W, rtol=1e-12)
    np.testing.assert_allclose(c.W1, r.W1, rtol=1e-12)
    assert c.t[-1] == t_end and c.steps == round(t_end / 1e-4)
    assert np.all(c.edges == 15) and np.all(c.edges_lost == 0)   # 3x3 box, R = 5: complete


@pytest.mark.parametrize("dyn,integrator", [(1, "euler"), (2, "euler"), (2, "implicit-sgn")])
def test_cell_grid_matches_all_pairs_in_3d(libs, dyn, integrator):
    """125 agents, m = 3 (3-D cell grid); for the double integrator the random initial
    velocities make pairs enter and leave the neighbour set during the run."""
    x0 = lattice_start(7)
    v0 = np.random.default_rng(8).normal(0.0, 3.0, x0.shape) if dyn == 2 else None
    c = simulate(libs[f"swarm3d_{dyn}"], x0, v0, 30 * 2e-4, 2e-4, 5, integrator)
    pg, _ = make_potential(1.0, 0.3)
    phi = swarm_phi_single if dyn == 1 else swarm_phi_double
    r = simulate_reference(phi, pg, x0, v0, 30 * 2e-4, 2e-4, 5, 1.0, 0.5, 1.0, dyn,
                           integrator=integrator, d=0.3)
    assert c.ok, c.message
    assert_same(c, r)
    if dyn == 2:
        assert len(set(c.edges.tolist())) > 1, "neighbour set should change in this run"


def test_spread_out_chain_uses_coarser_cells(libs):
    """A diagonal chain needs ~10^6 cells of size R; the grid grows its cells instead."""
    n = N3D
    x0 = np.outer(np.arange(n) * 0.7, np.ones(3) / math.sqrt(3.0))
    x0 += np.random.default_rng(3).uniform(-0.01, 0.01, x0.shape)
    c = simulate(libs["swarm3d_1"], x0, None, 0.002, 2e-4, 5)
    pg, _ = make_potential(1.0, 0.3)
    r = simulate_reference(swarm_phi_single, pg, x0, None, 0.002, 2e-4, 5, 1.0, 0.5, 1.0, 1, d=0.3)
    assert_same(c, r)
    assert c.edges[0] == n - 1 and c.extra["n_initial_edges"] == n - 1


def test_dense_start_long_neighbour_rows(libs):
    """Spacing 0.25 << R = 1: ~100 neighbours per agent (rows sorted by heapsort)."""
    x0 = lattice_start(5, a=0.25)
    c = simulate(libs["swarm3d_1"], x0, None, 3e-6, 1e-6, 1)
    pg, _ = make_potential(1.0, 0.3)
    r = simulate_reference(swarm_phi_single, pg, x0, None, 3e-6, 1e-6, 1, 1.0, 0.5, 1.0, 1, d=0.3)
    assert_same(c, r)
    assert c.edges[0] > 40 * N3D


def test_edge_capacity_retry_gives_the_same_run(libs):
    x0 = paper_start(11)
    a = simulate(libs["paper_double"], x0, None, 0.05, 1e-3, 5)
    b = simulate(libs["paper_double"], x0, None, 0.05, 1e-3, 5, edge_capacity=1)
    np.testing.assert_array_equal(a.x, b.x)
    assert b.extra["edge_capacity"] >= 15


# ---------------------------------------------------------------------------------
# records
# ---------------------------------------------------------------------------------

def test_record_layout(libs):
    tr = simulate(libs["paper_double"], paper_start(0), None, 0.1, 0.01, 3)
    # steps 0..10; records at 0, 3, 6, 9 and the final step 10
    np.testing.assert_allclose(tr.t, [0.0, 0.03, 0.06, 0.09, 0.1], rtol=0, atol=1e-15)
    assert tr.x.shape == tr.v.shape == (5, 6, 2)
    for name in ("min_distance", "edges_lost", "W", "W1", "max_phi_l1", "pi_phi_norm",
                 "sign_switches", "edges"):
        assert getattr(tr, name).shape == (5,), name
    assert tr.edges.dtype == np.int64 and tr.sign_switches[0] == 0
    assert tr.steps == 10 and tr.status == "ok" and tr.failure_time is None
    assert "10 steps" in tr.message
    np.testing.assert_allclose(tr.lambda2(), 6.0)           # complete graph K6
    assert np.all(tr.switch_rate()[1:] >= 0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        tr.status = "collision"  # type: ignore[misc]
    with pytest.raises(ValueError):
        tr.x[0, 0, 0] = 1.0                                  # read-only arrays
    # single integrator: v holds the commanded velocity u = x'
    ts = simulate(libs["paper_single"], paper_start(0), None, 0.002, 1e-3, 1)
    np.testing.assert_allclose(ts.x[1], ts.x[0] + 1e-3 * ts.v[0], rtol=0, atol=1e-15)


def test_last_step_is_shortened_to_hit_t_end(libs):
    tr = simulate(libs["paper_single"], paper_start(0), None, 0.0105, 1e-3, 4)
    assert tr.steps == 11 and tr.t[-1] == 0.0105 and tr.t[-2] == 0.008


# ---------------------------------------------------------------------------------
# rejected starts and failing runs
# ---------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["paper_single", "paper_double"])
def test_coincident_start_is_rejected(libs, name):
    x0 = paper_start(0)
    x0[3] = x0[1]
    with pytest.raises(ValueError, match=r"agents 2 and 4 start at distance 0\b"):
        simulate(libs[name], x0, None, 0.1, 1e-3)
    with pytest.raises(ValueError, match=r"agents 2 and 4 start at distance 0\b"):
        reference_for(name, x0, None, 0.1, 1e-3, 1, "euler")


@pytest.mark.parametrize("name", ["paper_single", "paper_double"])
def test_disconnected_start_is_rejected(libs, name):
    x0 = paper_start(0)
    x0[[1, 3, 5]] += 20.0                       # agents 2, 4, 6 far away
    msg = r"disconnected \(2 components\): agent 1 cannot reach agent 2; components: \{1, 3, 5\} \{2, 4, 6\}"
    with pytest.raises(ValueError, match=msg):
        simulate(libs[name], x0, None, 0.1, 1e-3)
    with pytest.raises(ValueError, match=msg):
        reference_for(name, x0, None, 0.1, 1e-3, 1, "euler")


@pytest.mark.parametrize("name,dt", [("paper_single", 0.5), ("paper_double", 0.3)])
def test_blow_up_is_reported_not_raised(libs, name, dt):
    x0 = paper_start(0)
    c = simulate(libs[name], x0, None, 50.0, dt, 1)
    r = reference_for(name, x0, None, 50.0, dt, 1, "euler")
    assert c.status in ("collision", "edge_lost", "nonfinite")
    assert c.message.startswith(f"run stopped at t={c.failure_time:.6g}: ")
    assert c.failure_time == c.t[-1] and c.failure_time < 50.0
    assert len(c.failure_agents) == (1 if c.status == "nonfinite" else 2)
    assert all(1 <= a <= 6 for a in c.failure_agents)
    assert (c.status, c.failure_time, c.failure_agents, c.message) == \
        (r.status, r.failure_time, r.failure_agents, r.message)
    np.testing.assert_array_equal(c.x, r.x)
    if c.status == "edge_lost":
        assert c.edges_lost[-1] >= 1 and "connectivity lost" in c.message


def test_collision_is_reported_with_time_and_agents(libs):
    """Agents 1 and 2 start 0.3 apart and fly at each other; collision_tol = 0.25."""
    for seed in range(100):
        x0 = paper_start(seed)
        x0[1] = x0[0] + [0.3, 0.0]
        r = np.linalg.norm(x0[:, None] - x0[None], axis=-1) + np.eye(6) * 9
        if r.min() > 0.29:
            break
    v0 = np.zeros((6, 2))
    v0[0], v0[1] = [50.0, 0.0], [-50.0, 0.0]
    c = simulate(libs["paper_double"], x0, v0, 1.0, 1e-3, 10, collision_tol=0.25)
    ref = reference_for_tol("paper_double", x0, v0, 1.0, 1e-3, 10, 0.25)
    assert c.status == "collision" and c.failure_agents == (1, 2)
    assert c.failure_time == pytest.approx(1e-3) and c.t[-1] == c.failure_time
    assert c.message.startswith("run stopped at t=0.001: agents 1 and 2 collided (distance 0.2")
    assert c.min_distance[-1] <= 0.25 and c.x.shape == (2, 6, 2)
    assert (c.status, c.failure_agents, c.message) == (ref.status, ref.failure_agents, ref.message)
    np.testing.assert_array_equal(c.x, ref.x)


def test_nonfinite_control_is_reported(libs):
    """v0 = 1e307 for agent 3: its -alpha sum_j (v_3 - v_j) overflows to -inf at t = 0."""
    x0 = paper_start(0)
    v0 = np.zeros((6, 2))
    v0[2, 0] = 1e307
    c = simulate(libs["paper_double"], x0, v0, 1.0, 1e-3, 10)
    assert c.status == "nonfinite" and c.failure_agents == (3,) and c.failure_time == 0.0
    assert c.message == "run stopped at t=0: non-finite control input u of agent 3"
    assert c.steps == 0 and c.t.shape == (1,)
    ref = reference_for("paper_double", x0, v0, 1.0, 1e-3, 10, "euler")
    assert (ref.status, ref.failure_agents, ref.message) == (c.status, c.failure_agents, c.message)


def test_argument_validation(libs):
    lib = libs["paper_double"]
    x0 = paper_start(0)
    for kwargs, word in [
        (dict(x0=x0[:5]), "x0 must have shape"),
        (dict(x0=np.where(np.arange(12).reshape(6, 2) == 7, np.nan, x0)), "x0 is not finite for agent 4"),
        (dict(v0=np.zeros((6, 3))), "v0 must have shape"),
        (dict(dt=0.0), "dt must be"),
        (dict(dt=math.inf), "dt must be"),
        (dict(t_end=-1.0), "t_end must be"),
        (dict(record_every=0), "record_every must be"),
        (dict(record_every=1.5), "record_every must be"),
        (dict(integrator="rk4"), "integrator must be one of"),
        (dict(R=4.0), "differs from the R=5.0 compiled"),
        (dict(dynamics="single"), "generated for the double integrator"),
        (dict(collision_tol=-1.0), "collision_tol"),
    ]:
        args = dict(x0=x0, v0=None, t_end=0.1, dt=1e-3, record_every=1)
        args.update(kwargs)
        with pytest.raises(ValueError, match=word):
            simulate(lib, **args)
    with pytest.raises(ValueError, match="v0 must be None for the single"):
        simulate(libs["paper_single"], x0, np.zeros((6, 2)), 0.1, 1e-3)


# ---------------------------------------------------------------------------------
# sliding-mode-aware integrators
# ---------------------------------------------------------------------------------

def test_implicit_sign_reduces_chattering(libs):
    """Measured, 5 s at dt = 1e-4, seed 0 (numbers in the comments are from this run).

    single, implicit-sgn (decoupled, kappa_i):  ~444k -> ~22 switches: asserted.
    double, implicit-sgn-coupled:               ~1.39M -> 0 (stays in the sliding mode
        v_i = v_j from v0 = 0): asserted.
    double, implicit-sgn (decoupled per pair):  ~1.39M -> ~1.26M here, and over seeds /
        horizons it is sometimes ABOVE Euler: each pair's y = v_i - v_j is also driven by
        the sign terms of its 2(deg-1) = 8 adjacent pairs, which the decoupled form keeps
        explicit.  Not asserted (reported instead); only checked to still chatter.
    """
    x0 = paper_start(0)
    s_eu = simulate(libs["paper_single"], x0, None, 5.0, 1e-4, 1000, "euler")
    s_im = simulate(libs["paper_single"], x0, None, 5.0, 1e-4, 1000, "implicit-sgn")
    assert s_im.total_switches() * 100 < s_eu.total_switches()
    d_eu = simulate(libs["paper_double"], x0, None, 5.0, 1e-4, 1000, "euler")
    d_dec = simulate(libs["paper_double"], x0, None, 5.0, 1e-4, 1000, "implicit-sgn")
    d_cp = simulate(libs["paper_double"], x0, None, 5.0, 1e-4, 1000, "implicit-sgn-coupled")
    assert d_cp.total_switches() * 100 < d_eu.total_switches()
    assert d_cp.extra["gauss_seidel_capped_steps"] == 0
    assert d_dec.total_switches() > d_eu.total_switches() / 2     # the reported finding
    for tr in (s_im, d_dec, d_cp):
        assert tr.ok
    # the sliding-mode schemes track the same centre as Euler (O(dt) apart)
    np.testing.assert_allclose(s_im.center()[-1], s_eu.center()[-1], atol=0.5)
    np.testing.assert_allclose(d_cp.center()[-1], d_eu.center()[-1], atol=1e-3)


def test_paper_double_W1_uses_the_corrected_S(libs):
    """Issue 14, item 3: the recorded W1 of Theorem theoremswarmdouble's proof uses the
    corrected S_i = -H^-1 (d/dt grad f_i + grad f_i) = -NAME_S (NAME_S, like double_S
    here, stays the printed S_i), so on the paper's double example, where the centre
    tracks, it is non-increasing up to integration tolerance (with the printed S_i it
    climbed).  The NumPy reference, given the printed S, records the same W1."""
    x0 = paper_start(0)
    v0 = np.random.default_rng(0).normal(0.0, 1.0, x0.shape)
    tr = simulate(libs["paper_double"], x0, v0, 5.0, 1e-4, 100)
    W1_corr = []
    for t, x, v in zip(tr.t, tr.x, tr.v):
        G = sum(double_grad(i, t, x[i - 1]) for i in range(1, 7))
        Q = v.sum(axis=0) + sum(double_S(i, t, x[i - 1], v[i - 1]) for i in range(1, 7))
        W1_corr.append(0.5 * G @ G + 0.5 * Q @ Q)
    assert tr.ok
    np.testing.assert_allclose(tr.W1, W1_corr, rtol=1e-12)
    assert np.max(np.diff(tr.W1)) <= 1e-9                  # corrected S: non-increasing
    assert tr.W1[-1] < tr.W1[0]
    r = reference_for("paper_double", x0, v0, 0.05, 1e-4, 100, "euler")
    c = simulate(libs["paper_double"], x0, v0, 0.05, 1e-4, 100)
    np.testing.assert_allclose(c.W1, r.W1, rtol=1e-12)
    np.testing.assert_allclose(r.W1, W1_corr[:len(r.W1)], rtol=1e-12)
