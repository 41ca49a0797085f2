"""x*(t) (Eq. xstar1) by Newton's method: the vectorised solve over all record times
(verify/sim/xstar.py) against the time-by-time warm-started solve, and its fallback."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from common import spec_text
from symbolic.derive import derive
from symbolic.spec import load_spec, parse_spec
from verify.sim import xstar

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted(p.name for p in (ROOT / "examples").glob("*.toml"))

NONQUADRATIC = spec_text(
    name="nq", dynamics="single", agents=3, state=["a", "b"],
    cost="log(1 + exp(a - i*sin(t))) + 0.5*(a - i)**2 + b**4 + b**2 + cos(t)*b",
    alpha=1.0, beta=1.0, tau=1.0, radius=5.0, spacing=0.5)


def _team(der):
    """The lambdified F, J and the sequential reference, as optimal_trajectory builds them."""
    import sympy as sp
    m = len(der.symbols.x)
    F = sp.Matrix.zeros(m, 1)
    J = sp.Matrix.zeros(m, m)
    for a in der.agents:
        F += a.grad
        J += a.hessian
    args = (*der.symbols.x, der.symbols.t)
    return xstar._batched(F, args), xstar._batched(J, args), m


@pytest.mark.parametrize("example", EXAMPLES + ["nonquadratic"])
def test_batched_newton_equals_time_by_time_newton(example):
    spec = parse_spec(NONQUADRATIC) if example == "nonquadratic" else \
        load_spec(ROOT / "examples" / example)
    der = xstar._substitute_parameters(derive(spec))
    fF, fJ, m = _team(der)
    times = np.linspace(0.0, 30.0, 301)
    batched = xstar._newton_batched(fF, fJ, times, m)
    assert np.isfinite(batched).all()
    reference = xstar._newton_sequential(fF, fJ, times, m)
    assert np.allclose(batched, reference, rtol=1e-11, atol=1e-11)
    # and it is a root: the team gradient vanishes there
    assert np.abs(fF(*batched.T, times)).max() < 1e-9


def test_rows_that_do_not_converge_fall_back_to_the_warm_started_solve(monkeypatch):
    der = derive(parse_spec(NONQUADRATIC))
    times = np.linspace(0.0, 5.0, 41)
    full = xstar.optimal_trajectory(der, None, times)
    monkeypatch.setattr(xstar, "_ITERATIONS", 2)     # too few for this cost from x = 0
    fF, fJ, m = _team(xstar._substitute_parameters(der))
    assert np.isnan(xstar._newton_batched(fF, fJ, times, m)).any()
    monkeypatch.setattr(xstar, "_ITERATIONS", 50)
    calls = []
    real = xstar._newton_batched

    def starved(*args):
        x = real(*args)
        x[::3] = np.nan            # as if every third time had not converged
        calls.append(int(np.isnan(x[:, 0]).sum()))
        return x
    monkeypatch.setattr(xstar, "_newton_batched", starved)
    again = xstar.optimal_trajectory(der, None, times)
    assert calls == [14]
    assert np.isfinite(again.x).all() and np.isfinite(again.v).all()
    assert np.allclose(again.x, full.x, rtol=1e-11, atol=1e-11)
    assert np.allclose(again.v, full.v, rtol=1e-10, atol=1e-10)


def test_v_star_is_the_time_derivative_of_x_star():
    der = derive(parse_spec(NONQUADRATIC))
    times = np.linspace(1.0, 2.0, 2001)
    opt = xstar.optimal_trajectory(der, None, times)
    dxdt = np.gradient(opt.x, times, axis=0)
    assert np.allclose(opt.v[1:-1], dxdt[1:-1], atol=1e-5)
