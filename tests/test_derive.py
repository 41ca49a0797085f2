"""Derived terms against closed forms derived by hand for the paper's examples,
and the LDL^T programs against explicit inverses."""

import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, strategies as st

from common import spec_text
from symbolic.derive import derive
from symbolic.evaluate import evaluate_agent, evaluate_potential_grad
from symbolic.potential import barrier
from symbolic.spec import load_spec, parse_spec

ROOT = Path(__file__).resolve().parents[1]
SINGLE = derive(load_spec(ROOT / "examples/paper_single.toml"))
DOUBLE = derive(load_spec(ROOT / "examples/paper_double.toml"))

points = st.tuples(st.integers(1, 6), st.floats(0, 60), st.floats(-5, 5), st.floats(-5, 5),
                   st.floats(-3, 3), st.floats(-3, 3))


def close(a, b, tol=1e-12):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.all(np.abs(a - b) <= tol * np.maximum(1.0, np.abs(b))), (a, b)


@given(points)
def test_single_example_by_hand(p):
    """Eq. costfunc1: f_i = (rx - i sin .2t)^2 + (ry - i cos .2t)^2, tau = 1:
    grad = 2(x - g), H = 2I, d_t grad = (-.4 i cos .2t, .4 i sin .2t),
    phi = -(1/2)(grad + d_t grad)."""
    i, t, rx, ry, _, _ = p
    s, c = math.sin(0.2 * t), math.cos(0.2 * t)
    grad = [2 * (rx - i * s), 2 * (ry - i * c)]
    grad_t = [-0.4 * i * c, 0.4 * i * s]
    phi = [-(grad[0] + grad_t[0]) / 2, -(grad[1] + grad_t[1]) / 2]
    got = evaluate_agent(SINGLE, i, t, [rx, ry])
    close(got["grad"], grad)
    close(got["hessian"], [[2, 0], [0, 2]])
    close(got["grad_t"], grad_t)
    close(got["phi_single"], phi)


@given(points)
def test_double_example_by_hand(p):
    """Eq. costfunc3: f_i = (rx + 2i s(t))^2 + (ry + i sin .1t)^2 with
    s = sin(.5t)/(t+1); H = 2I so dH/dt = 0 and
    phi = -(1/2)(d_t(dgrad/dt) + 2v + d_t grad) - 2 grad,  S = (1/2)(d_t grad + grad)."""
    i, t, rx, ry, vx, vy = p
    u = t + 1
    s = math.sin(0.5 * t) / u
    s1 = 0.5 * math.cos(0.5 * t) / u - math.sin(0.5 * t) / u ** 2
    s2 = -0.25 * math.sin(0.5 * t) / u - math.cos(0.5 * t) / u ** 2 + 2 * math.sin(0.5 * t) / u ** 3
    grad = [2 * rx + 4 * i * s, 2 * ry + 2 * i * math.sin(0.1 * t)]
    grad_t = [4 * i * s1, 0.2 * i * math.cos(0.1 * t)]
    grad_tt = [4 * i * s2, -0.02 * i * math.sin(0.1 * t)]
    dgrad = [2 * vx + grad_t[0], 2 * vy + grad_t[1]]
    phi = [-(grad_tt[k] + dgrad[k]) / 2 - 2 * grad[k] for k in range(2)]
    S = [(grad_t[k] + grad[k]) / 2 for k in range(2)]
    got = evaluate_agent(DOUBLE, i, t, [rx, ry], [vx, vy])
    close(got["grad"], grad)
    close(got["grad_t"], grad_t)
    close(got["dgrad_dt"], dgrad)
    close(got["grad_tt"], grad_tt)
    close(got["hessian_dot"], [[0, 0], [0, 0]])
    close(got["phi_double"], phi, 1e-11)
    close(got["S"], S)


def test_default_potential_derivatives_match_design_formulas():
    r, R, d = sp.Symbol("r", positive=True), sp.Rational(5), sp.Rational(1, 2)
    Vi, dVi, Vo, dVo = barrier(R, d, r)
    assert sp.simplify(sp.diff(Vi, r) - dVi) == 0
    assert sp.simplify(sp.diff(Vo, r) - dVo) == 0
    assert Vo.subs(r, d) == 0 and Vi.subs(r, d) == 0
    assert sp.simplify(dVo - (r - d) * (R - r) ** 2 / r ** 2) == 0


@given(st.floats(-4, 4), st.floats(-4, 4), st.booleans())
def test_potential_gradient_is_radial(a, b, initial):
    r = math.hypot(a, b)
    if not 1e-3 < r < 4.99:
        return
    R, d = 5.0, 0.5
    if initial:
        dV = (r - d) * (R * (r + d) - 2 * d * r) / (r ** 2 * (R - r) ** 2)
    else:
        dV = (r - d) * (R - r) ** 2 / r ** 2
    close(evaluate_potential_grad(SINGLE, [a, b], initial), [dV * a / r, dV * b / r], 1e-10)


def test_far_non_initial_pairs_have_zero_gradient():
    assert evaluate_potential_grad(SINGLE, [5.0, 0.1], False) == [0.0, 0.0]
    assert evaluate_potential_grad(SINGLE, [3.0, 4.0], False) == [0.0, 0.0]


NONQUAD_KEYS = dict(
    name="nq", dynamics="double", agents=2, state=["a", "b", "c"],
    cost="a**4 + log(1 + exp(a + b)) + cosh(c - t) + (1 + i)*(a**2 + b**2 + c**2) "
         "+ a*b*sin(t)/4 + exp(0.1*c*t)",
    alpha=1.0, beta=1.0, radius=5.0, spacing=0.5)
NONQUAD = spec_text(**NONQUAD_KEYS)


@given(st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2), st.floats(0, 5), st.floats(-1, 1),
       st.floats(-1, 1), st.floats(-1, 1))
def test_ldl_programs_match_explicit_inverse(a, b, c, t, va, vb, vc):
    """m = 3 non-quadratic cost: phi and S from the LDL^T program equal the
    formulas written with an explicit inverse H^{-1}."""
    der = derive(parse_spec(NONQUAD))
    A = der.agent(2)
    sy = der.symbols
    pt = dict(zip(sy.x, (a, b, c))) | dict(zip(sy.v, (va, vb, vc))) | {sy.t: t}
    H = np.array(A.hessian.xreplace(pt).evalf(20).tolist(), float)
    Hi = np.linalg.inv(H)
    ev = lambda m: np.array(m.xreplace(pt).evalf(20).tolist(), float).ravel()
    grad, gt, gtt, dg = ev(A.grad), ev(A.grad_t), ev(A.grad_tt), ev(A.dgrad_dt)
    Hd = np.array(A.hessian_dot.xreplace(pt).evalf(20).tolist(), float)
    S = Hi @ (gt + grad)
    phi = -Hi @ (gtt + dg) - H @ grad + Hi @ Hd @ Hi @ (gt + grad)
    got = evaluate_agent(der, 2, t, [a, b, c], [va, vb, vc])
    close(got["S"], S, 1e-9)
    close(got["phi_double"], phi, 1e-9)


def test_dense_24_dimensional_quadratic_derives():
    m = 24
    rng = np.random.default_rng(0)
    A = rng.integers(-2, 3, (m, m))
    Q = A @ A.T + m * np.eye(m, dtype=int)
    names = [f"x{k}" for k in range(m)]
    terms = [f"{Q[a, b] * (1 if a == b else 2)}*{names[a]}*{names[b]}"
             for a in range(m) for b in range(a, m) if Q[a, b]]
    terms += [f"{names[k]}*sin({k + 1}*t + i)" for k in range(m)]
    text = spec_text(**(NONQUAD_KEYS | dict(state=names, cost=" + ".join(terms))))
    der = derive(parse_spec(text))
    x = rng.normal(size=m)
    got = evaluate_agent(der, 1, 0.7, list(x), [0.0] * m, terms=("grad", "S"))
    H = 2 * Q  # f = x^T Q x + ...
    grad = H @ x + np.array([math.sin((k + 1) * 0.7 + 1) for k in range(m)])
    grad_t = np.array([(k + 1) * math.cos((k + 1) * 0.7 + 1) for k in range(m)])
    close(got["grad"], grad, 1e-10)
    close(got["S"], np.linalg.solve(H, grad_t + grad), 1e-9)


def test_agents_with_index_free_costs_share_terms():
    der = derive(parse_spec(spec_text(
        **(NONQUAD_KEYS | dict(cost=NONQUAD_KEYS["cost"].replace("(1 + i)", "2"))))))
    assert der.agent(1).phi_double == der.agent(2).phi_double
    assert der.agent(2).i == 2


def test_agent_out_of_range():
    with pytest.raises(ValueError, match="agent"):
        SINGLE.agent(7)
