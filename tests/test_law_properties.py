"""Property tests of the control laws (symbolic.law, issue 12) on small drawn problems,
through the C harness: collision avoidance and connectivity under each law, and the
law's own invariant Σ_i A_i q̇_i = Σ_i A_i φ_i (A_i = I, or the constant Hessians for
``weighted``; verify.testing.properties.laws), checked numerically at every step.

Compile budget (the suite's < 60 s share): each example compiles one controller, so a
handful of examples per test, short horizons (t_end = 1, dt = 1e-3), N <= 4, m <= 2.
"""

from __future__ import annotations

import os
from pathlib import Path

from hypothesis import HealthCheck, Phase, given, note, settings
from hypothesis import strategies as st

from verify.testing import properties as P
from verify.testing import strategies as S

ROOT = Path(__file__).resolve().parents[1]
COMPILING = dict(deadline=None, max_examples=3,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
if os.environ.get("CI"):
    COMPILING["phases"] = (Phase.explicit, Phase.reuse, Phase.generate)

SINGLE_LAWS = ("pairwise", "pairwise+adaptive", "pairwise+boundary-tanh", "pairwise+weighted",
               "extension", "pairwise+weighted+boundary-sat+adaptive")
DOUBLE_LAWS = ("adaptive", "boundary-sat", "weighted+boundary-tanh+adaptive")


def simple(m, N):
    return S.costs_in_class(m, N, max_terms=1, bases=("1", "sin(t/2)", "t/(1 + t)"))


def _check(case, blocks):
    law_case = P.with_law(case, blocks, epsilon=0.1 if "boundary" in blocks else None,
                          gamma=2.0 if "adaptive" in blocks else None)
    note(law_case.text)
    run = P.run_case(law_case)
    for prop in (P.collision_avoidance, P.connectivity_maintained, P.centre_invariant):
        res = prop(run)
        assert res.holds is True, res.to_text()
    return run


@settings(**COMPILING)
@given(case=S.problems("single", sizes=S.swarm_sizes(3, 4), dims=S.dimensions((1, 2)),
                       costs=simple, t_end=1.0, gain_options={"alphas": (1.0, 2.0)}),
       blocks=st.sampled_from(SINGLE_LAWS))
def test_single_laws_avoid_collisions_keep_edges_and_the_centre_equation(case, blocks):
    """Σ_i ẋ_i = Σ_i φ_i (pairwise; with weighted Σ A_i ẋ_i = Σ A_i φ_i; extension
    Σ ż_i = Σ φ_i) at every step, no collision, no initial edge lost."""
    _check(case, blocks)


@settings(**COMPILING)
@given(case=S.problems("double", sizes=S.swarm_sizes(3, 4), dims=S.dimensions((1, 2)),
                       costs=simple, t_end=1.0),
       blocks=st.sampled_from(DOUBLE_LAWS))
def test_double_laws_avoid_collisions_keep_edges_and_the_centre_equation(case, blocks):
    """Σ_i v̇_i = Σ_i φ_i (weighted: Σ A_i v̇_i = Σ A_i φ_i; adaptive with β_ij = β_ji)
    at every step, no collision, no initial edge lost."""
    _check(case, blocks)


def test_the_printed_single_law_has_no_centre_invariant():
    """n/a, not a pass: sgn(Σ_j ∂V_ij/∂x_i) is not antisymmetric (Σẋ ≠ Σφ for N >= 3)."""
    run = P.run_case(ROOT.joinpath("examples/paper_single.toml").read_text(), t_end=0.01)
    assert P.centre_invariant(run).holds is None
