"""bench/structure.py's peer (issue 15 goal 1): the hand-written φ_i of bench/optimal_phi.c,
from matrices NumPy computes from Q alone, equals the derivation's φ_i for both dynamics
(double integrator, Eq. uswarm; single integrator, Eq. usingleswarm), and the minimal op
count it defines is the count of that routine's arithmetic; its log-cosh and softplus
routines (-DOPT_SMOOTH) equal the derivation's φ_i too."""

import numpy as np
import pytest

from bench import specs, structure
from symbolic.derive import derive
from symbolic.spec import parse_spec


@pytest.mark.parametrize("dynamics", ["double", "single"])
def test_hand_written_phi_equals_the_derivation(dynamics, tmp_path):
    m = 6
    der = derive(parse_spec(specs.dense(m, dynamics=dynamics)))
    exe = structure.optimal_build(m, der.problem.N, tmp_path, dynamics)
    assert structure.optimal_agrees(exe, der) < 1e-12


@pytest.mark.parametrize("kind", sorted(specs.SMOOTH))
@pytest.mark.parametrize("dynamics", ["double", "single"])
def test_hand_written_smooth_phi_equals_the_derivation(kind, dynamics, tmp_path):
    """-DOPT_SMOOTH: the log-cosh / softplus peer of bench.structure's non-quadratic rows."""
    der = derive(parse_spec(specs.smooth(kind, 2, dynamics=dynamics)))
    exe = structure.smooth_build(kind, 2, der.problem.N, tmp_path, dynamics)
    assert structure.optimal_agrees(exe, der) < 1e-12


def test_single_integrator_fused_form_is_phi():
    """φ = −τx − G u (G = τH⁻¹, u_k = s_k + (w_k/τ) c_k) is −H⁻¹(τ∇f + ∂∇f/∂t)
    for ∇f = Hx + s, ∂∇f/∂t = W c, at a random point."""
    m = 5
    rng = np.random.default_rng(2)
    G, q, w = structure.fused_single(m)
    H = 2.0 * specs.dense_matrix(m).astype(float)
    x, s, c = rng.normal(size=m), rng.normal(size=m), rng.normal(size=m)
    tau = structure.TAU
    want = -np.linalg.solve(H, tau * (H @ x + s) + w * c)
    got = -tau * x - G @ (s + q * c)
    assert np.allclose(got, want, rtol=1e-13, atol=1e-13)


def test_minimal_counts():
    """The counts of the module docstring, by hand for m = 2 (w = 1, 2), whose Q is
    diagonal (so are H², H − H⁻¹W², H⁻¹W and G: 2 nonzero entries each)."""
    Q = specs.dense_matrix(2)
    assert Q[0, 1] == Q[1, 0] == 0 and Q[0, 0] and Q[1, 1]
    # double: arguments 1 + 2, sin and cos 4, -v 2, three diagonal matrices 2 * 6
    assert structure.minimal_ops(2, "double") == 3 + 4 + 2 + 12
    # single: arguments 3, sin and cos 4, u_k 1 + 2, -tau x 2, G 2 * 2
    assert structure.minimal_ops(2, "single") == 3 + 4 + 3 + 2 + 4
