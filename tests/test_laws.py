"""Control laws as data (symbolic.law, issue 12): every law's control agrees across
its implementations — the SymPy derivation evaluated with NumPy (NumericTerms, which
assembles the law in Python), and the SymPy and CasADi C backends (the shared control
layer's NAME_control_law, bound by CompiledController) — and the harness integrates
the law state.  Tolerance as tests/test_differential.py: relative 1e-12 plus an
absolute 1e-14 (1 + max |value|).  Boundary-layer and weighted laws have no sign
decided at a point within rounding of 0 here (random points), so the comparison is
of values, not of sign selections.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from codegen.compiled import CompiledController
from symbolic.derive import derive
from symbolic.numeric import NumericTerms
from symbolic.spec import parse_spec
from verify.sim.pipeline import run_spec, with_overrides

ROOT = Path(__file__).resolve().parents[1]
SINGLE = (ROOT / "examples/paper_single.toml").read_text()
DOUBLE = (ROOT / "examples/paper_double.toml").read_text()

LAWS = [("single", "pairwise"), ("single", "pairwise+boundary-tanh"),
        ("single", "pairwise+boundary-sat+adaptive"), ("single", "extension+adaptive"),
        ("single", "pairwise+weighted"), ("double", "boundary-tanh+adaptive"),
        ("double", "boundary-sat+weighted")]


def law_spec(dyn: str, blocks: str, extra: str = "") -> str:
    base = SINGLE if dyn == "single" else DOUBLE
    names = ", ".join(f'"{b}"' for b in blocks.split("+"))
    return base + f"\n[law]\nblocks = [{names}]\nepsilon = 0.3\n{extra}" \
        if "boundary" in blocks else base + f"\n[law]\nblocks = [{names}]\n{extra}"


def close(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    tol = 1e-12 * np.abs(a) + 1e-14 * (1 + np.max(np.abs(a), initial=0.0))
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= tol))


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("laws")


@pytest.mark.parametrize("dyn, blocks", LAWS)
def test_law_agrees_across_numpy_sympy_c_and_casadi_c(dyn, blocks, build_dir):
    der = derive(parse_spec(law_spec(dyn, blocks)))
    p = der.problem
    impls = [NumericTerms(der)] + [CompiledController(der, be, build_dir=build_dir)
                                   for be in ("sympy", "casadi")]
    rng = np.random.default_rng(12)
    zdim = p.law.state_dim(p.m, p.N)
    for trial in range(6):
        i = int(rng.integers(1, p.N + 1))
        t = float(rng.uniform(0, 10))
        x = rng.uniform(-2, 2, p.m)
        n = int(rng.integers(0, 4))
        rel_x = rng.uniform(-2, 2, (n, p.m)) + 0.3
        rel_v = rng.uniform(-1, 1, (n, p.m))
        initial = [bool(b) for b in rng.integers(0, 2, n)]
        nb = [int(j) for j in rng.choice([j for j in range(1, p.N + 1) if j != i], n,
                                         replace=False)]
        v = rng.uniform(-1, 1, p.m) if p.kernel_dynamics == "double" else None
        z = impls[0].state_init(i, x)
        assert z.shape == (zdim,)
        z = z + rng.uniform(0.1, 1.0, zdim)          # a state away from the start
        outs = [impl.control_law(i, t, x, v, z, rel_x, rel_v, initial, 1.5, 2.5, nb)
                for impl in impls]
        for impl, (u, dz) in zip(impls[1:], outs[1:]):
            assert close(outs[0][0], u), (blocks, impl, outs[0][0], u)
            assert close(outs[0][1], dz), (blocks, impl, outs[0][1], dz)
        for impl in impls[1:]:
            assert close(impls[0].state_init(i, x), impl.state_init(i, x))
        if p.law.placement == "extension":
            assert np.array_equal(outs[0][0], z[:p.m])   # u_i = z_i
        if p.law.adaptive:                                # beta_ij never decreases; only
            off = p.law.beta_offset(p.m)                  # the neighbours' slots move
            dzb = outs[0][1][off:]
            assert np.all(dzb >= 0)
            assert np.all(dzb[[j - 1 for j in range(1, p.N + 1) if j not in nb]] == 0)


def test_weighted_premultiplies_the_swarm_terms_by_the_inverse_hessian(build_dir):
    text = law_spec("single", "pairwise+weighted").replace('cost = "(', 'cost = "3*(', 1)
    der = derive(parse_spec(text))
    paper = derive(parse_spec(law_spec("single", "pairwise").replace('cost = "(', 'cost = "3*(', 1)))
    a, b = NumericTerms(der), NumericTerms(paper)
    rel_x, initial = [[0.7, -0.2], [-1.1, 0.4]], [True, False]
    x = [0.3, 0.1]
    phi = b.phi(2, 1.0, x)
    u_w = a.control_gains(2, 1.0, x, None, rel_x, None, initial, 2.0, 5.0)
    u_p = b.control_gains(2, 1.0, x, None, rel_x, None, initial, 2.0, 5.0)
    # f_i = 3 (rx - ..)^2 + (ry - ..)^2: A_i = diag(6, 2)
    assert np.allclose(u_w - phi, (u_p - phi) / [6.0, 2.0], rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("dyn, blocks", [("single", "extension+adaptive"),
                                         ("double", "boundary-tanh+adaptive")])
def test_harness_integrates_the_law_state(dyn, blocks, tmp_path):
    p = with_overrides(parse_spec(law_spec(dyn, blocks)), t_end=0.5)
    r = run_spec(p, tmp_path, log=lambda m: None)
    z = r.trajectory.extra["law_state"]
    assert r.trajectory.status == "ok"
    assert z.shape == (len(r.trajectory.t), p.N, p.law.state_dim(p.m, p.N))
    beta = z[..., p.law.beta_offset(p.m):]                # beta_ij, (K, N, N)
    assert np.all(beta[0] == p.gains.beta) and np.all(np.diff(beta, axis=0) >= 0)
    # both ends of a pair keep the same gain: beta_ij = beta_ji, bit for bit
    assert np.array_equal(beta, np.swapaxes(beta, 1, 2))
    assert beta.max() > p.gains.beta
    assert r.metrics.to_dict()["beta_max"] == pytest.approx(float(beta.max()))
    if p.law.placement == "extension":    # the records of u are the internal velocity
        assert np.array_equal(r.trajectory.v[1:], z[1:, :, :p.m])


def test_extension_states_what_information_it_uses():
    """Issue 12: the report states what extension uses — relative velocities of the
    internal state are differences of the applied inputs."""
    from symbolic.law import information, law_from_names
    text = information(law_from_names("extension", "single"))
    assert "differences of the applied inputs" in text and "z_i - z_j" in text
    assert "relative velocities" in information(law_from_names("paper", "double"))
