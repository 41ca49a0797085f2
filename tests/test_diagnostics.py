"""Mathematically bad specs get a precise diagnosis (issue 8): each class with its exact
message, the point where it happens and the agents it concerns; the diagnoses appear in
`tvswarm derive` output (text and JSON)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import common
from symbolic.assumptions import check_assumptions
from symbolic.derive import derive
from symbolic.diagnostics import (Diagnosis, agents_text, diagnose, gain_warning,
                                  initial_diagnoses)
from symbolic.spec import SpecError, load_spec, parse_spec, problem_from_dict
from verify.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _keys(cost, state=("x", "y"), N=3, dynamics="single", positions=None, t_end=10.0,
          radius=5.0, spacing=0.5) -> dict:
    return dict(name="dg", dynamics=dynamics, agents=N, state=state, cost=cost, alpha=1.0,
                beta=2.0, tau=1.0 if dynamics == "single" else None, radius=radius,
                spacing=spacing, t_end=t_end, positions=positions)


def spec_data(cost, **kw) -> dict:
    """The spec as a dict (:func:`common.spec_data`), for a spec that must fail validation."""
    return common.spec_data(**_keys(cost, **kw))


def spec_text(cost, **kw) -> str:
    """The spec as TOML (:func:`common.spec_text`, written by symbolic.spec.dump_spec)."""
    return common.spec_text(**_keys(cost, **kw))


def diagnoses(cost, **kw) -> list[Diagnosis]:
    der = derive(parse_spec(spec_text(cost, **kw)))
    return list(check_assumptions(der).diagnoses)


def messages(cost, **kw) -> list[str]:
    return [d.message for d in diagnoses(cost, **kw)]


# ---------------------------------------------------------------------------
# the Hessian
# ---------------------------------------------------------------------------


def test_nonconvex_constant_hessian():
    assert messages("x**2 - y**2") == [
        "agents 1-3: the cost is not convex: the constant Hessian H_i = [[2, 0], [0, -2]] has "
        "eigenvalue -2 < 0"]


def test_nonconvex_with_point_and_the_singular_point_in_between():
    ds = diagnoses("x**3 + y**2")
    assert [d.code for d in ds] == ["nonconvex", "singular-hessian"]
    assert [d.message for d in ds] == [
        "agents 1-3: the cost is not convex: H_i has eigenvalue -60 < 0 at (x=-10)",
        "agents 1-3: H_i is singular at (x=0) (det H_i = 0): phi_i needs H_i^-1, so the "
        "controller is undefined there and the generated C returns inf/NaN"]
    assert all(d.severity == "error" and d.agents == (1, 2, 3) for d in ds)


def test_convex_but_not_strongly_convex_x4():
    """x**4: H = 12 x² is positive semidefinite and vanishes at x = 0."""
    assert messages("x**4", state=("x",)) == [
        "agents 1-3: the cost is convex but not strongly convex: the smallest eigenvalue of "
        "H_i = [[12*x**2]] is 0 at (x=0) (Assumption as1 needs a positive lower bound on the "
        "region)",
        "agents 1-3: H_i is singular at (x=0) (det H_i = 0): phi_i needs H_i^-1, so the "
        "controller is undefined there and the generated C returns inf/NaN"]


def test_constant_singular_hessian():
    assert messages("x**2") == [
        "agents 1-3: the cost is convex but not strongly convex: the constant Hessian H_i = "
        "[[2, 0], [0, 0]] has eigenvalue 0 (Assumption as1 needs a positive lower bound)",
        "agents 1-3: H_i = [[2, 0], [0, 0]] is singular everywhere (det H_i = 0): phi_i needs "
        "H_i^-1, so the controller is undefined and the generated C returns inf/NaN"]


def test_singular_hessian_in_time_with_exact_point():
    ds = diagnoses("x**2 + y**2 + 2*x*y*sin(t)")
    assert ds[1].message == (
        "agents 1-3: H_i is singular at (t=3*pi/2 ≈ 4.71239) (det H_i = 0): phi_i needs H_i^-1, "
        "so the controller is undefined there and the generated C returns inf/NaN")
    assert ds[0].code == "not-strongly-convex"


def test_per_agent_points_when_the_cost_uses_i():
    ds = diagnoses("(x - i)**4 + y**2", N=2, dynamics="double")
    assert [d.message for d in ds if d.code == "singular-hessian"] == [
        f"agent {i}: H_{i} is singular at (x={i}) (det H_{i} = 0): phi_{i} needs H_{i}^-1, so "
        f"the controller is undefined there and the generated C returns inf/NaN" for i in (1, 2)]
    assert [d.agents for d in ds if d.code == "not-strongly-convex"] == [(1,), (2,)]


def test_hessian_not_finite():
    ds = diagnoses("log(x) + y**2")
    assert ds[0].message == ("agents 1-3: H_i is not finite at (x=0): the cost is not twice "
                             "differentiable on the region")
    assert ds[1].message == "agents 1-3: the cost is not convex: H_i has eigenvalue -4 < 0 at (x=-1/2)"


def test_many_agents_are_summarised():
    ds = [d for d in diagnoses("(x - i)**4 + y**2", N=9, dynamics="double")
          if d.code == "singular-hessian"]
    assert len(ds) == 7
    assert ds[-1].message == "agents 7-9: the same (singular-hessian) at their own points"


# ---------------------------------------------------------------------------
# the horizon
# ---------------------------------------------------------------------------


def test_g_with_a_pole_inside_the_horizon():
    assert messages("(x - 1/(t - 5))**2 + y**2") == [
        "agents 1-3: g_i(t) = [-2/(t - 5), 0] is unbounded on the horizon [0, 10]: g_i(t) has a "
        "pole at t = 5 (the theorems need g_i, g_i', g_i'' bounded; shorten simulation.t_end or "
        "change the cost)"]
    # the same cost on a horizon that stops before the pole is fine
    assert messages("(x - 1/(t - 5))**2 + y**2", t_end=4.0) == []


def test_tan_crossing_its_poles():
    assert messages("(x - tan(t))**2 + (y - sin(t))**2") == [
        "agents 1-3: g_i(t) = [-2*tan(t), -2*sin(t)] is unbounded on the horizon [0, 10]: "
        "g_i(t) has poles at t = pi/2 ≈ 1.5708, 3*pi/2 ≈ 4.71239, 5*pi/2 ≈ 7.85398 (the theorems "
        "need g_i, g_i', g_i'' bounded; shorten simulation.t_end or change the cost)"]


# ---------------------------------------------------------------------------
# initial configuration, spacing
# ---------------------------------------------------------------------------


def test_colliding_initial_positions_name_the_agents():
    p = parse_spec(spec_text("(x - i)**2 + y**2", N=4,
                             positions=[[0.0, 0.0], [0.0, 0.0], [0.05, 0.0], [1.0, 0.0]]))
    assert [d.message for d in initial_diagnoses(p)] == [
        "simulation.positions: agents 1 and 2 start at the same position; agents 1 and 3 start "
        "at distance 0.05; agents 2 and 3 start at distance 0.05: closer than the minimum "
        "separation 0.1 (= 0.2 d); V_ij is singular at r = 0"]
    assert initial_diagnoses(p)[0].agents == (1, 2, 3)


def test_disconnected_initial_positions_list_the_components():
    p = parse_spec(spec_text("(x - i)**2 + y**2", N=5,
                             positions=[[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [8.0, 0.0], [9.0, 1.0]]))
    (d,) = initial_diagnoses(p)
    assert d.code == "initial-disconnected" and d.agents == (4, 5)
    assert d.message == (
        "simulation.positions: the initial neighbour graph (pairs closer than R = 5) is "
        "disconnected: 2 components {1, 2, 3}, {4, 5}; the closest agents of different "
        "components are 3 and 4 at distance 6 >= R (the theorems need a connected initial graph)")
    # and it is part of the derive report
    assert d in check_assumptions(derive(p)).diagnoses


def test_spacing_not_below_radius_is_a_spec_error():
    # an invalid spec cannot be written by dump_spec: validate the dict, as parse_spec does
    with pytest.raises(SpecError) as err:
        problem_from_dict(spec_data("x**2 + y**2", spacing=5.0))
    assert str(err.value) == "swarm.spacing: must be smaller than swarm.radius (d=5 >= R=5)"
    assert err.value.key == "swarm.spacing"
    with pytest.raises(SpecError) as err:
        problem_from_dict(spec_data("x**2 + y**2", spacing=7.5, radius=2.5))
    assert str(err.value) == "swarm.spacing: must be smaller than swarm.radius (d=7.5 >= R=2.5)"


# ---------------------------------------------------------------------------
# beta (a warning, from verify.theory.gains)
# ---------------------------------------------------------------------------


def test_beta_below_certified_bound_is_a_warning_with_the_margin():
    from verify.theory.gains import Bound, GainReport
    rep = GainReport("single", 5.0, "cond", "|x_k| <= 10", Bound(8.25, 7.5, 2, 1.0, True), None,
                     4.0, None, None, 0.5, None)
    w = gain_warning(rep)
    assert w.severity == "warning" and w.code == "beta-below-bound"
    assert w.to_text() == (
        "WARNING: gains.beta = 5 is below the certified bound 8.25 on the required beta over "
        "|x_k| <= 10 (margin -3.25): the gain condition of Theorem theoremswarm is not certified "
        "there; along the simulated run the required beta was 4 (met there); it is a bound, not "
        "a counterexample — raise gains.beta to 8.25 to be sure")
    ok = GainReport("single", 9.0, "cond", "r", Bound(8.25, 7.5, 2, 1.0, True), None, None,
                    None, None, 0.5, None)
    assert gain_warning(ok) is None


def test_beta_warning_from_the_real_gain_report():
    from verify.theory.gains import gain_report
    der = derive(load_spec(ROOT / "examples" / "paper_single.toml"))
    a = check_assumptions(der)
    g = gain_report(der, a)
    w = gain_warning(g)
    assert w is not None and g.margin < 0
    assert w.message.startswith(f"gains.beta = 5 is below the certified bound "
                                f"{g.certified.upper:.6g} on the required beta over {g.region} "
                                f"(margin {g.margin:.6g}): the gain condition of Theorem "
                                f"theoremswarm is not certified there")
    assert w in diagnose(der, a, g) and not any(d.severity == "error" for d in diagnose(der, a, g))


# ---------------------------------------------------------------------------
# surfaced by `tvswarm derive`
# ---------------------------------------------------------------------------


def test_paper_examples_have_no_diagnoses():
    for f in ("paper_single.toml", "paper_double.toml"):
        assert check_assumptions(derive(load_spec(ROOT / "examples" / f))).diagnoses == ()


def test_derive_prints_the_diagnoses(tmp_path, capsys):
    spec = tmp_path / "x4.toml"
    spec.write_text(spec_text("x**4", state=("x",)))
    assert main(["derive", str(spec)]) == 0
    out = capsys.readouterr().out
    tail = out[out.index("diagnoses:"):].splitlines()
    assert tail == [
        "diagnoses:",
        "  ERROR: agents 1-3: the cost is convex but not strongly convex: the smallest eigenvalue "
        "of H_i = [[12*x**2]] is 0 at (x=0) (Assumption as1 needs a positive lower bound on the "
        "region)",
        "  ERROR: agents 1-3: H_i is singular at (x=0) (det H_i = 0): phi_i needs H_i^-1, so the "
        "controller is undefined there and the generated C returns inf/NaN"]
    assert main(["derive", str(spec), "--format", "json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [d["code"] for d in doc["assumptions"]["diagnoses"]] == ["not-strongly-convex",
                                                                    "singular-hessian"]
    assert doc["assumptions"]["diagnoses"][0]["agents"] == [1, 2, 3]


def test_agents_text():
    assert agents_text([3]) == "agent 3"
    assert agents_text([1, 2, 3, 5, 7, 8]) == "agents 1-3, 5, 7-8"
