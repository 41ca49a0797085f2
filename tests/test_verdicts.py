"""Verdicts (README "Verdicts"): never a false "proved", a budget that is a wall, a
refutation only of what the paper's statement, read literally, excludes.  Each test
is built from a spec of this file with the defect it guards against."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from symbolic.derive import derive
from symbolic.spec import parse_spec
from verify.theory.check_report import run_check
from verify.theory.proofs.double_energy import lambda2, lambdaN, lap_eigs
from verify.theory.proofs.graphs import complete_graph, path_graph

DOUBLE9 = """
name = "nine_double"
dynamics = "double"
agents = 9
state = ["x"]
cost = "(x - i/3 - sin(t))**2"

[gains]
alpha = 1.0
beta = 3.0

[swarm]
radius = 6.0
spacing = 0.5
potential = "barrier"

[simulation]
t_end = 1.0
dt = 1.0e-3
positions = [[0.0], [0.6], [1.2], [1.8], [2.4], [3.0], [3.6], [4.2], [4.8]]
"""


@pytest.mark.parametrize("N", range(2, 14))
def test_laplacian_eigenvalues_are_exact_real_and_sorted(N):
    """The eigenvalues behind λ₂(L) come from the real roots of the characteristic
    polynomial (N ≥ 5 gave radicals with complex intermediates, and sorting them raised
    "Cannot convert complex to float")."""
    for G in (path_graph(N), complete_graph(N)):
        ev = lap_eigs(G)
        assert len(ev) == N and all(z.is_real for z in ev)
        vals = [float(sp.N(z, 30)) for z in ev]
        assert vals == sorted(vals)
        ref = np.linalg.eigvalsh(np.array(G.L.tolist(), dtype=float))
        assert np.allclose(vals, ref, atol=1e-12)
        assert lambda2(G) == ev[1] and lambdaN(G) == ev[-1]
    # the path graph's λ₂ = 2 − 2cos(π/N), exactly
    assert sp.N(lambda2(path_graph(N)) - (2 - 2 * sp.cos(sp.pi / N)), 40) == 0 or \
        abs(float(sp.N(lambda2(path_graph(N)) - (2 - 2 * sp.cos(sp.pi / N)), 40))) < 1e-30


def test_double_integrator_with_nine_agents_is_checked_without_a_crash():
    """A 9-agent double integrator reaches the sgnnorm steps: a verdict for T2.sgn3, not
    a traceback."""
    p = parse_spec(DOUBLE9)
    rep = run_check(p, der=derive(p), simulate=False, certify=False, budget=120.0)
    by_id = {c.id: c for c in rep.claims}
    assert "T2.sgn3" in by_id
    assert by_id["T2.sgn3"].verdict in ("proved", "checked", "numerical", "not established",
                                        "refuted")
    assert "Cannot convert complex" not in by_id["T2.sgn3"].evidence
