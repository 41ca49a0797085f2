"""The theorems' conclusions, property-tested on the generated, compiled controllers
(issue 6).  Every run goes through the C harness (verify.testing.properties.run_case).

Compile budget: a controller is compiled once per (costs, gains, N, R, d); the cost
menus below are small and max_examples is kept low for the tests that draw costs,
while initial states (which need no rebuild) vary freely.  A property that fails is
a finding: it is pinned with @example and marked xfail(strict=True) — see
verify.testing.properties.FINDINGS.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, Phase, assume, example, given, note, settings
from hypothesis import strategies as st

from symbolic.spec import parse_spec
from verify.testing import properties as P
from verify.testing import strategies as S

ROOT = Path(__file__).resolve().parents[1]
FINDING = {f.key: f for f in P.FINDINGS}

# settings for tests whose examples compile a controller each.  Under CI a failure
# is reported without shrinking (each shrink step may compile; Hypothesis would
# spend up to 5 minutes); run without CI (dev profile) to shrink it, then pin it.
COMPILING = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                       HealthCheck.filter_too_much])
if os.environ.get("CI"):
    COMPILING["phases"] = (Phase.explicit, Phase.reuse, Phase.generate)

# examples per test scale with the profile: 1x for ci/dev (25 examples), 10x for
# explore (``pytest --hypothesis-profile explore``)
SCALE = min(10.0, settings.default.max_examples / 25)


def examples(k: int) -> int:
    return max(1, round(k * SCALE))


def simple_in_class(m, N):
    """One term per coordinate: keeps derivations, certificates and C small."""
    return S.costs_in_class(m, N, max_terms=1, bases=("1", "sin(t/2)", "exp(-t)", "t/(1 + t)"))


def assert_premises(run):
    """The run tests the theorem: gain condition along it, and a resolving step."""
    gc = run.gain_condition
    assert gc.holds, f"certified gains, yet the gain condition fails on the run: {gc.to_text()}"
    assume(run.resolved)   # strategies.resolving_dt makes this the rule


def assert_holds(result):
    assert result.holds is True, result.to_text()


# ---------------------------------------------------------------------------
# Theorem theoremswarm (single integrator)
# ---------------------------------------------------------------------------


@settings(max_examples=examples(5), **COMPILING)
@given(case=S.problems("single", sizes=S.swarm_sizes(2, 5), dims=S.dimensions((1, 2)),
                       costs=simple_in_class, t_end=3.0))
def test_theorem1_no_collision_connectivity_and_W(case):
    """First half of the proof of Theorem theoremswarm: with β >= ‖φ_i‖₁, W is
    non-increasing, hence no collision and no initial edge lost."""
    note(case.text)
    run = P.run_case(case)
    assert_premises(run)
    for prop in (P.collision_avoidance, P.connectivity_maintained, P.lyapunov_nonincreasing):
        assert_holds(prop(run))


@pytest.mark.xfail(strict=True, reason="finding: single-integrator centre does not track x* "
                                       "for N >= 3 (the sign terms do not sum to zero)")
@example(case=S.SpecCase.from_text(FINDING["single-centre-N3"].case))
@settings(max_examples=examples(2), **COMPILING)
@given(case=S.problems("single", sizes=S.swarm_sizes(3, 4), dims=1, costs=simple_in_class,
                       t_end=3.0))
def test_theorem1_centre_tracks_xstar(case):
    """Second half of the proof of Theorem theoremswarm: W₁ = ½‖Σ∇f_j‖² decays as
    e^{−2τt}, i.e. the centre error obeys the envelope, in the limit h → 0.
    The pinned case (3 agents, f_i = (x − i)², x* = 2, starting centred on x*): the
    centre is pushed 0.117 away from x* in the reaching phase, at every step size."""
    note(case.text)
    result = P.center_tracks_optimum_as_h_to_0(case)
    assert result.premises["gain condition along the run (finest h)"]
    assert_holds(result)


@settings(max_examples=examples(4), **COMPILING)
@given(case=S.problems("single", sizes=2, dims=S.dimensions((1, 2)), costs=simple_in_class,
                       t_end=3.0))
def test_theorem1_centre_tracks_xstar_for_two_agents(case):
    """For N = 2 the step the proof needs holds exactly: s_2 = −s_1, so
    sgn(s_1) + sgn(s_2) = 0 and Σu_i = Σφ_i even in floating point; the centre obeys
    the discrete envelope at the run's own step."""
    note(case.text)
    run = P.run_case(case)
    assert_premises(run)
    assert_holds(P.center_tracks_optimum(run))


# ---------------------------------------------------------------------------
# Theorem theoremswarmdouble (double integrator)
# ---------------------------------------------------------------------------


@settings(max_examples=examples(4), **COMPILING)
@given(case=S.problems("double", sizes=S.swarm_sizes(2, 4), dims=S.dimensions((1, 2)),
                       geometries=[(3.0, 0.5), (2.0, 0.8)], costs=simple_in_class, t_end=3.0,
                       moving_start=True))
def test_theorem2_all_conclusions(case):
    """Theorem theoremswarmdouble: no collision, connectivity, W non-increasing and the
    centre tracks (x*, v*) on the Euler run; velocity consensus (finite time, from the
    sliding-mode inequality) on the coupled implicit-sign run of the same controller."""
    note(case.text)
    run = P.run_case(case)
    assert_premises(run)
    for prop in (P.collision_avoidance, P.connectivity_maintained, P.lyapunov_nonincreasing,
                 P.center_tracks_optimum):
        assert_holds(prop(run))
    coupled = P.run_case(case, integrator="implicit-sgn-coupled")
    assert coupled.gain_condition.holds, coupled.gain_condition.to_text()
    for prop in (P.collision_avoidance, P.connectivity_maintained, P.center_tracks_optimum):
        assert_holds(prop(coupled))
    consensus = P.velocity_consensus(coupled)
    # undecided (holds is None): the sliding-mode envelope does not settle within this
    # horizon, so the finite-time claim cannot be judged on this draw; discard it
    assume(consensus.holds is not None)
    assert_holds(consensus)


# ---------------------------------------------------------------------------
# outside the class of costs: only the W half of the proofs applies
# ---------------------------------------------------------------------------


@settings(max_examples=examples(3), **COMPILING)
@given(case=S.problems("single", sizes=S.swarm_sizes(2, 4), dims=1, in_class=False,
                       costs=lambda m, N: S.costs_outside_class(m, N, bases=("1", "sin(t/2)")),
                       t_end=3.0))
def test_safety_outside_the_class(case):
    """Non-quadratic, agent-specific Hessians: the centre claim does not apply, but the
    proof of collision avoidance and connectivity uses only W and β >= ‖φ_i‖₁."""
    note(case.text)
    run = P.run_case(case)
    assert not run.in_class
    assert P.center_tracks_optimum(run).holds is None
    assert_premises(run)
    for prop in (P.collision_avoidance, P.connectivity_maintained, P.lyapunov_nonincreasing):
        assert_holds(prop(run))


# ---------------------------------------------------------------------------
# the paper's own examples (Section V)
# ---------------------------------------------------------------------------

PAPER_SINGLE = (ROOT / "examples/paper_single.toml").read_text()
PAPER_DOUBLE = (ROOT / "examples/paper_double.toml").read_text()


def paper_case(text: str, seed: int, t_end: float = 10.0, dt: float = 1e-3):
    """The paper's spec with another seed for its random start (no recompilation)."""
    p = parse_spec(text)
    from dataclasses import replace
    from verify.sim.pipeline import with_overrides
    p = with_overrides(p, t_end=t_end, dt=dt)
    return replace(p, simulation=replace(p.simulation, seed=seed))


@pytest.mark.xfail(strict=True, reason="finding: the paper's single-integrator example gains "
                                       "(beta = 5) violate beta >= |phi_i|_1 from its start box")
@example(seed=0)
@settings(max_examples=examples(3), deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_paper_single_meets_its_gain_condition(seed):
    """Theorem theoremswarm's hypothesis on the paper's first example: agent 6's
    minimiser starts at (0, 6), so ‖φ_6(0)‖₁ = |1.2 − x| + |6 − y| > 5 for most
    starts in [−1.5, 1.5]²; from the spec's seed-0 start it is 7.74."""
    run = P.run_case(paper_case(PAPER_SINGLE, seed))
    assert_holds(P.gain_condition_along_run(run))


@settings(max_examples=examples(2), deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_paper_double_meets_its_gain_condition_and_conclusions(seed):
    """The paper's second example: β = 20 meets the condition along the run (the
    sampled ratio stays near 8-9) and every conclusion of Theorem theoremswarmdouble
    holds."""
    case = paper_case(PAPER_DOUBLE, seed)
    run = P.run_case(case)
    assert_holds(P.gain_condition_along_run(run))
    assert run.resolved
    for prop in (P.collision_avoidance, P.connectivity_maintained, P.lyapunov_nonincreasing,
                 P.center_tracks_optimum):
        assert_holds(prop(run))
    coupled = P.run_case(case, integrator="implicit-sgn-coupled")
    assert_holds(P.velocity_consensus(coupled))


# ---------------------------------------------------------------------------
# the discrete controller
# ---------------------------------------------------------------------------


@pytest.mark.xfail(strict=True, reason="finding: with the certified beta a 1 kHz explicit Euler "
                                       "loop does not resolve the closed loop and loses an "
                                       "initial edge (a time-step effect, not the theorem)")
def test_certified_gains_at_one_kilohertz_keep_connectivity():
    run = P.run_case(FINDING["euler-step-certified-beta"].case)
    assert run.resolved, f"step ratio {run.step_ratio:.3g} > {P.MAX_STEP_RATIO}"
    assert_holds(P.connectivity_maintained(run))


def test_the_same_start_keeps_connectivity_at_a_resolving_step():
    """The companion of the finding above: at the step of strategies.resolving_dt the
    same controller and start keep every edge (the theorem is not at fault)."""
    case = FINDING["euler-step-certified-beta"].case
    p = parse_spec(case)
    dt = S.resolving_dt("single", p.gains.beta, p.N, p.m, p.swarm.d)
    run = P.run_case(case, dt=dt, t_end=1.0)
    assert run.resolved
    for prop in (P.collision_avoidance, P.connectivity_maintained, P.lyapunov_nonincreasing):
        assert_holds(prop(run))


def test_lyapunov_property_detects_an_increase():
    """The W check is not vacuous: two agents at the potential's minimum r = d pulled
    apart by their costs with β far below the condition must raise W above 0."""
    costs = S.Costs(("x",), 2, (S.Coordinate("{U}**2", (S.Term("2", "1"),)),),
                    ((2, (S.Coordinate("{U}**2", (S.Term("-1", "1"),)),)),))
    text = S.spec_text(dynamics="single", costs=costs, R=3.0, d=0.5, alpha=1.0, beta=0.01,
                       tau=1.0, t_end=1.0, dt=1e-3, positions=[[0.25], [-0.25]])
    run = P.run_case(text)
    assert P.gain_condition_along_run(run).holds is False
    result = P.lyapunov_nonincreasing(run)
    assert result.holds is False, result.to_text()


def test_findings_are_complete_and_their_cases_parse():
    assert len({f.key for f in P.FINDINGS}) == len(P.FINDINGS) >= 3
    for f in P.FINDINGS:
        problem = parse_spec(f.case)
        assert problem.simulation.positions is not None, f.key
        assert f.property and f.theorem and f.shows and f.reproduce, f.key
        assert "tvswarm" in f.reproduce or "pytest" in f.reproduce, f.key


# ---------------------------------------------------------------------------
# tvswarm fuzz
# ---------------------------------------------------------------------------


def test_fuzz_finds_reports_and_reproduces_counterexamples(tmp_path, capsys):
    from verify.cli import main
    out = tmp_path / "fz"
    code = main(["fuzz", str(ROOT / "examples/paper_single.toml"), "--examples", "2",
                 "--t-end", "2", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 1, captured.out + captured.err
    assert "counterexample 1:" in captured.out and "gain_condition_along_run" in captured.out
    assert "[fuzz 1]" in captured.err                      # a progress line per example
    files = sorted(out.glob("counterexample-*.toml"))
    assert files and all(parse_spec(f.read_text()).simulation.positions for f in files)
    gain = next(f for f in files if "gain_condition" in f.name)
    assert f"tvswarm fuzz {gain} --replay" in captured.out
    assert main(["fuzz", str(gain), "--replay", "--no-limit"]) == 1
    assert "[FAILS] gain_condition_along_run" in capsys.readouterr().out


def test_fuzz_exit_codes(tmp_path, capsys):
    from verify.cli import main
    assert main(["fuzz", str(ROOT / "examples/paper_double.toml"), "--examples", "1",
                 "--t-end", "2", "--out", str(tmp_path / "o")]) == 0
    assert "no counterexample found" in capsys.readouterr().out
    bad = tmp_path / "bad.toml"
    bad.write_text(PAPER_SINGLE.replace("beta = 5.0", "beta = -5.0"))
    assert main(["fuzz", str(bad)]) == 2
    assert "gains.beta" in capsys.readouterr().err
    assert main(["fuzz", str(ROOT / "examples/paper_single.toml"), "--dt", "0"]) == 2
