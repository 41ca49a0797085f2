"""The C harness running a law (sim.c with -DTVS_LAW: u and dz from the generated
NAME_control_law) against the NumPy reference running the same law
(verify.sim.reference_law: the blocks assembled in Python from NumericTerms' lambdified
SymPy terms), on short horizons, for every law block and the combinations allowed.

Tolerance (as tests/test_harness.py, whose fixtures are bit-identical transcriptions):
here the reference's terms are lambdified SymPy, not the generated C, so the two differ
by round-off (~1e-16 relative per step) and the trajectories agree to ~1e-13 over the
horizon.  A sign argument crossing 0 differently would jump u by 2 beta (1e-2 in x at
dt = 1e-3); 1e-9 sits far between the two.  Sign-switch counts are compared exactly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from symbolic.derive import derive
from symbolic.numeric import NumericTerms
from symbolic.spec import parse_spec
from verify.sim.harness.loader import load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.pipeline import generate_and_build
from verify.sim.reference import simulate_reference

ROOT = Path(__file__).resolve().parents[1]
SPECS = {"single": (ROOT / "examples/paper_single.toml").read_text(),
         "double": (ROOT / "examples/paper_double.toml").read_text(),
         "weighted": (ROOT / "examples/weighted_single.toml").read_text().split("\n[law]")[0]}
TOL = 1e-9

#: every block, and the combinations symbolic.law allows that change the C path
LAWS = [("single", "pairwise"), ("single", "extension"), ("single", "boundary-sat"),
        ("single", "boundary-tanh"), ("single", "pairwise+adaptive"),
        ("single", "pairwise+boundary-tanh+adaptive"), ("single", "extension+boundary-sat"),
        ("single", "extension+adaptive"), ("weighted", "pairwise+weighted"),
        ("weighted", "pairwise+weighted+boundary-tanh"), ("double", "adaptive"),
        ("double", "boundary-sat"), ("double", "boundary-tanh+adaptive"),
        ("double", "weighted+boundary-sat")]


def law_spec(spec: str, blocks: str) -> str:
    names = ", ".join(f'"{b}"' for b in blocks.split("+"))
    eps = "epsilon = 0.2\n" if "boundary" in blocks else ""
    gam = "gamma = 5.0\n" if "adaptive" in blocks else ""
    return SPECS[spec] + f"\n[law]\nblocks = [{names}]\n{eps}{gam}"


@pytest.mark.parametrize("spec, blocks", LAWS)
def test_harness_and_reference_agree_for_each_law(spec, blocks, tmp_path):
    der = derive(parse_spec(law_spec(spec, blocks)))
    p = der.problem
    lib = load_harness(generate_and_build(der, tmp_path), p.name)
    x0, v0 = initial_state(p)
    v0 = v0 if p.dynamics == "double" else None
    t_end, dt, every = 0.2, 1e-3, 10
    c = simulate(lib, x0, v0, t_end, dt, every, "euler")
    terms = NumericTerms(der)
    r = simulate_reference(terms.phi, terms.potential_grad, x0, v0, t_end, dt, every,
                           p.gains.alpha, p.gains.beta, p.swarm.R, p.dynamics,
                           grad=terms.grad, S=terms.S if p.dynamics == "double" else None,
                           potential=terms.potential, d=p.swarm.d, law=p.law,
                           hessian=terms.hessian)
    assert c.status == r.status == "ok", (c.message, r.message)
    np.testing.assert_array_equal(c.t, r.t)
    for key in ("x", "v", "min_distance", "W", "W1", "max_phi_l1", "pi_phi_norm"):
        a, b = getattr(c, key), getattr(r, key)
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=TOL, err_msg=key)
    np.testing.assert_array_equal(c.edges, r.edges)
    np.testing.assert_array_equal(c.edges_lost, r.edges_lost)
    np.testing.assert_array_equal(c.sign_switches, r.sign_switches)
    zc, zr = c.extra["law_state"], r.extra["law_state"]
    assert zc.shape == zr.shape == (len(c.t), p.N, p.law.state_dim(p.m, p.N))
    np.testing.assert_allclose(zc, zr, rtol=1e-12, atol=TOL)
    # the run is not trivial: the agents moved, and an adaptive gain grew
    assert np.max(np.abs(c.x[-1] - c.x[0])) > 1e-3
    if p.law.adaptive:
        assert zc[-1, :, p.law.beta_offset(p.m):].max() > p.gains.beta


@pytest.mark.parametrize("blocks", ["pairwise", "pairwise+boundary-tanh"])
def test_pairwise_switches_count_the_per_pair_sign_arguments(blocks, tmp_path):
    """For ``pairwise`` the harness and the reference count switches of the law's own sign
    arguments sgn(dV_ij/dx_i), per unordered pair i < j (neighbours at both steps) and
    component, not of s_i = sum_j dV_ij/dx_i: recomputed here from every step's x."""
    der = derive(parse_spec(law_spec("single", blocks)))
    p = der.problem
    lib = load_harness(generate_and_build(der, tmp_path), p.name)
    x0, _ = initial_state(p)
    t_end, dt = 0.2, 1e-3
    c = simulate(lib, x0, None, t_end, dt, 1, "euler")
    terms = NumericTerms(der)
    r = simulate_reference(terms.phi, terms.potential_grad, x0, None, t_end, dt, 1,
                           p.gains.alpha, p.gains.beta, p.swarm.R, p.dynamics,
                           grad=terms.grad, potential=terms.potential, d=p.swarm.d, law=p.law)
    assert c.status == r.status == "ok", (c.message, r.message)
    np.testing.assert_array_equal(c.sign_switches, r.sign_switches)
    init = np.linalg.norm(x0[:, None] - x0[None], axis=2) < p.swarm.R
    pair_sw = s_sw = 0
    prev = prev_s = prev_near = None
    for x in c.x:
        rel = x[:, None] - x[None]
        near = (np.linalg.norm(rel, axis=2) < p.swarm.R) & ~np.eye(p.N, dtype=bool)
        g = np.zeros((p.N, p.N, p.m))
        for i, j in zip(*np.nonzero(near)):
            g[i, j] = terms.potential_grad(rel[i, j], bool(init[i, j]))
        sg = np.where(np.abs(g) > 1e-9 * np.abs(g).sum(2, keepdims=True), np.sign(g), 0)
        s = g.sum(1)
        ss = np.where(np.abs(s) > 1e-9 * np.abs(g).sum(1), np.sign(s), 0)
        if prev is not None:
            both = np.triu(near & prev_near, 1)[..., None]
            pair_sw += int(np.sum(both & (sg * prev < 0)))
            s_sw += int(np.sum(ss * prev_s < 0))
        prev, prev_s, prev_near = sg, ss, near
    assert int(c.sign_switches.sum()) == pair_sw
    assert pair_sw != s_sw          # the two counts differ on this run: the test can tell
