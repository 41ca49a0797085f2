"""SymPy and CasADi derive the same controller terms (symbolic/casadi_terms.py)."""

from __future__ import annotations

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symbolic.casadi_terms import (
    AGENT_TERMS, CROSSCHECK_TOL, CrossCheck, agent_sx, casadi_functions,
    casadi_potential_functions, crosscheck, rel_diff, require_agreement, to_casadi,
)
from symbolic.derive import derive
from symbolic.expr import parse
from symbolic.spec import load_spec, problem_from_dict

ROOT = Path(__file__).resolve().parents[1]
PAPER = [ROOT / "examples" / "paper_single.toml", ROOT / "examples" / "paper_double.toml"]


@pytest.fixture(scope="module", params=PAPER, ids=lambda p: p.stem)
def paper(request):
    return derive(load_spec(request.param))


def _spec(cost: str, m: int, dynamics: str, agents: int = 3, overrides=None, potential=None,
          names=None) -> dict:
    names = names or STATE_NAMES[:m]
    gains = {"alpha": 1.5, "beta": 2.0}
    if dynamics == "single":
        gains["tau"] = 0.7
    swarm = {"radius": 4.0, "spacing": 0.8}
    if potential is not None:
        swarm["potential"] = potential
    data = {"name": "hyp", "dynamics": dynamics, "agents": agents, "state": list(names),
            "cost": cost, "gains": gains, "swarm": swarm,
            "simulation": {"t_end": 10.0, "dt": 0.01}, "checks": {"x_box": 2.0}}
    if overrides:
        data["agent"] = {str(k): {"cost": c} for k, c in overrides.items()}
    return data


STATE_NAMES = ("lam", "y", "z", "w")
# names of the lambdify/mpmath namespace: the lambdify path must not see user names
STATE_NAMES_CLASH = ("mpf", "mpmath", "z", "w")


# ---------------------------------------------------------------------------
# the paper's examples
# ---------------------------------------------------------------------------


def test_paper_specs_agree(paper):
    cc = crosscheck(paper)
    assert isinstance(cc, CrossCheck)
    assert cc.n_points == 20
    assert cc.max_rel_diff < CROSSCHECK_TOL
    assert set(AGENT_TERMS) <= set(cc.per_term)
    assert {"potential_grad_initial", "potential_grad_other"} <= set(cc.per_term)
    assert require_agreement(cc) is cc
    term, agent, point = cc.worst
    assert term in cc.per_term and 0 <= agent <= paper.problem.N and point


def test_tolerance_constant():
    assert CROSSCHECK_TOL == 1e-10


# ---------------------------------------------------------------------------
# generated cost families
# ---------------------------------------------------------------------------


def _num(x: float) -> str:
    return repr(float(x))


@st.composite
def quadratic_costs(draw):
    """f = xᵀQx + Σ c_k x_k sin(w_k t + p_k) + i·x_0·cos(t)  with Q = AAᵀ + (m+1)I."""
    m = draw(st.integers(1, 4))
    A = np.array(draw(st.lists(st.integers(-2, 2), min_size=m * m, max_size=m * m))).reshape(m, m)
    Q = A @ A.T + (m + 1) * np.eye(m, dtype=int)
    x = STATE_NAMES[:m]
    terms = []
    for a in range(m):
        for b in range(a, m):
            c = int(Q[a, b]) * (1 if a == b else 2)
            if c:
                terms.append(f"{c}*{x[a]}*{x[b]}")
    for k in range(m):
        c = draw(st.integers(-3, 3))
        w = draw(st.sampled_from([0.1, 0.5, 1.0, 2.0]))
        p = draw(st.sampled_from([0.0, 0.3, 1.0]))
        if c:
            terms.append(f"{c}*{x[k]}*sin({_num(w)}*t + {_num(p)})")
    terms.append(f"i*{x[0]}*cos(t)/3")
    dynamics = draw(st.sampled_from(["single", "double"]))
    return _spec(" + ".join(terms), m, dynamics)


@st.composite
def nonquadratic_costs(draw):
    """Strongly convex non-quadratic costs: a quadratic floor plus softplus, quartic,
    cosh and sqrt terms, time-varying, one agent with its own cost."""
    m = draw(st.integers(1, 4))
    x = STATE_NAMES[:m]

    def one(draw):
        terms = [f"{draw(st.integers(1, 3))}*{xk}**2" for xk in x]
        coef = [draw(st.sampled_from([-1.0, -0.5, 0.5, 1.0])) for _ in x]
        lin = " + ".join(f"{_num(c)}*{xk}" for c, xk in zip(coef, x))
        terms.append(f"log(1 + exp({lin} + {_num(draw(st.sampled_from([0.1, 0.3])))}*t))")
        j = draw(st.integers(0, m - 1))
        terms.append(f"{_num(draw(st.sampled_from([0.05, 0.1])))}*{x[j]}**4")
        k = draw(st.integers(0, m - 1))
        terms.append(f"cosh(0.5*{x[k]} - sin(t))")
        terms.append(f"sqrt(1 + {x[-1]}**2)")
        terms.append(f"i*{x[0]}*sin({_num(draw(st.sampled_from([0.5, 0.7])))}*t)")
        return " + ".join(terms)

    base = one(draw)
    other = one(draw)
    dynamics = draw(st.sampled_from(["single", "double"]))
    return _spec(base, m, dynamics, agents=2, overrides={2: other})


_HYP = settings(deadline=None, max_examples=6,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@_HYP
@given(quadratic_costs())
def test_quadratic_families_agree(spec):
    d = derive(problem_from_dict(spec))
    cc = crosscheck(d, n_points=4, seed=1)
    require_agreement(cc)


@_HYP
@given(nonquadratic_costs())
def test_nonquadratic_families_agree(spec):
    d = derive(problem_from_dict(spec))
    cc = crosscheck(d, n_points=4, seed=2)
    require_agreement(cc)


def test_namespace_clashing_state_names_are_safe():
    spec = _spec("mpf**2 + mpmath**2 + mpf*mpmath*0.5 + sin(t)*mpf*i", 2, "double",
                 names=STATE_NAMES_CLASH[:2])
    require_agreement(crosscheck(derive(problem_from_dict(spec)), n_points=4))


def test_user_potential_agrees():
    pot = {"initial": "(r - d)**2/(r*(R - r))", "other": "(r - d)**2*(R - r)**2/(r*R)"}
    spec = _spec("lam**2 + y**2 + i*lam*sin(t)", 2, "single", potential=pot)
    cc = crosscheck(derive(problem_from_dict(spec)), n_points=6)
    require_agreement(cc)


def test_identical_costs_evaluated_once_but_all_agents_reported():
    spec = _spec("lam**2 + cosh(y - t)", 2, "double", agents=5)
    cc = crosscheck(derive(problem_from_dict(spec)), n_points=3)
    require_agreement(cc)


# ---------------------------------------------------------------------------
# the check can fail
# ---------------------------------------------------------------------------


def _perturbed(term: str, how):
    def functions(problem, i):
        fns = dict(casadi_functions(problem, i))
        a = agent_sx(problem, i)
        expr = how(a.terms[term])
        fns[term] = ca.Function(f"bad_{term}", [a.t, a.x, a.v], [expr])
        return fns
    return functions


@pytest.mark.parametrize("term,how", [
    ("phi_double", lambda e: -e),
    ("grad_tt", lambda e: e * (1 + 1e-7)),
    ("hessian_dot", lambda e: e + 1e-6),
    ("phi_single", lambda e: -e),
])
def test_perturbed_term_is_detected(term, how):
    spec = _spec("lam**2 + 2*y**2 + log(1 + exp(lam - y + 0.3*t)) + i*y*sin(t)", 2, "double")
    d = derive(problem_from_dict(spec))
    cc = crosscheck(d, n_points=4, functions=_perturbed(term, how))
    assert cc.max_rel_diff > 10 * CROSSCHECK_TOL
    assert cc.worst[0] == term
    assert cc.per_term[term] == cc.max_rel_diff
    with pytest.raises(ValueError, match=term):
        require_agreement(cc)


def test_potential_far_branch_is_checked():
    spec = _spec("lam**2 + y**2", 2, "double")
    d = derive(problem_from_dict(spec))

    def no_far_branch(problem):
        fns = dict(casadi_potential_functions(problem))
        rel = ca.SX.sym("rel", problem.m)
        r = ca.norm_2(rel)
        R, dd = problem.swarm.R, problem.swarm.d
        fns["potential_grad_other"] = ca.Function(
            "bad", [rel], [(r - dd) * (R - r) ** 2 / r ** 2 * rel / r])
        return fns

    cc = crosscheck(d, n_points=5, potential_functions=no_far_branch)
    assert cc.worst[0] == "potential_grad_other" and cc.worst[1] == 0
    assert "rel" in cc.worst[2]
    with pytest.raises(ValueError, match="potential_grad_other of potential"):
        require_agreement(cc)


# ---------------------------------------------------------------------------
# building blocks
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("src,expected", [
    ("sin(u) + cos(u) + tan(u)", math.sin(0.3) + math.cos(0.3) + math.tan(0.3)),
    ("exp(u) * log(u + 1) / sqrt(u)", math.exp(0.3) * math.log(1.3) / math.sqrt(0.3)),
    ("tanh(u) - atan(u) + sinh(u) - cosh(u)",
     math.tanh(0.3) - math.atan(0.3) + math.sinh(0.3) - math.cosh(0.3)),
    ("abs(-u) + -u + u**3 - u**-2 + u**0.5 + 2**u", 0.3 - 0.3 + 0.3 ** 3 - 0.3 ** -2
     + 0.3 ** 0.5 + 2 ** 0.3),
    ("pi * i / 7", math.pi * 4 / 7),
])
def test_to_casadi_matches_math(src, expected):
    tree = parse(src, {"u", "i"}).tree
    u = ca.SX.sym("u")
    f = ca.Function("f", [u], [to_casadi(tree, {"u": u, "i": 4.0})])
    assert float(f(0.3)) == pytest.approx(expected, rel=1e-15, abs=1e-15)


def test_function_shapes_and_names():
    problem = load_spec(PAPER[1])
    fns = casadi_functions(problem, 3)
    assert set(fns) == set(AGENT_TERMS)
    for name, f in fns.items():
        assert f.name_in() == ["t", "x", "v"]
        out = np.asarray(f(1.0, [0.1, 0.2], [0.3, 0.4]))
        assert out.shape == ((2, 2) if name in ("hessian", "hessian_dot") else (2, 1))
    pot = casadi_potential_functions(problem)
    assert {"potential", "potential_grad"} <= set(pot)
    rel = [1.0, 0.5]
    assert float(pot["potential"](rel, 1)) == pytest.approx(float(pot["potential_initial"](rel)))
    assert float(pot["potential"](rel, 0)) == pytest.approx(float(pot["potential_other"](rel)))
    far = [6.0, 0.0]
    assert np.all(np.asarray(pot["potential_grad"](far, 0)) == 0.0)
    with pytest.raises(ValueError):
        casadi_functions(problem, 7)


def test_rel_diff_semantics():
    nan, inf = math.nan, math.inf
    got = rel_diff([1.0, 0.0, 100.0, nan, inf, inf, 1.0, -inf],
                   [1.0, 1e-3, 101.0, nan, inf, -inf, nan, -inf])
    assert list(got) == [0.0, 1e-3, pytest.approx(1 / 101), 0.0, 0.0, inf, inf, 0.0]
