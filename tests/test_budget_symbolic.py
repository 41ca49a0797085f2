"""Bounded symbolic work in symbolic/ and codegen/ (symbolic.guard): every decision that
ran through a guarded call answers "not established (budget)" when the call runs out,
never a success; the specs that hung or ran for minutes answer in seconds.

* a 6-agent 3-D spec of softplus-plus-quadratic costs (x*-exists hung in simplify): its
  checks finish, every as1 is certified uniformly (softplus' derivatives rewritten into
  factors in (0, 1], symbolic.convexity.rewrite_logistic), and x* exists;
* a spec with a state no cost uses: derive and codegen refuse it at once with the
  message simulate gives (exit 2);
* a dense m = 24 quadratic cost: derive with checks finishes;
* under an exhausted budget, each converted decision site says "(budget)".
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from common import spec_text
from symbolic import assumptions as A
from symbolic import guard
from symbolic.check_cache import clear_memory
from symbolic.derive import derive
from symbolic.spec import SpecError, parse_spec

ROOT = Path(__file__).resolve().parents[1]

SOFTPLUS = spec_text(
    name="softplus3d", dynamics="single", agents=6, state=["px", "py", "pz"],
    cost="log(1 + exp(px - sin(0.3*t))) + 0.5*px**2 + 0.7*py**2 + 0.9*pz**2 + 0.2*px*py",
    agent_costs={
        2: "log(1 + exp(py - cos(0.2*t))) + 1.1*px**2 + 0.6*py**2 + 0.8*pz**2 + 0.3*py*pz",
        3: "log(1 + exp(pz + px - t/10)) + 0.9*px**2 + 1.3*py**2 + 0.5*pz**2 - 0.1*px*pz",
        4: "log(1 + exp(2*px - py)) + 0.4*px**2 + 0.4*py**2 + 1.2*pz**2 + 0.1*px*py",
        5: "log(1 + exp(pz - sin(t))) + 1.5*px**2 + 0.7*py**2 + 0.6*pz**2",
        6: "log(1 + exp(px + py + pz)) + 0.8*px**2 + 0.9*py**2 + 1.0*pz**2 + 0.25*py*pz"},
    alpha=2.0, beta=5.0, tau=1.0, radius=5.0, spacing=0.5, t_end=20.0, dt=1.0e-3)


def simple(cost: str, state=("x", "y"), N=3) -> str:
    return spec_text(name="b", dynamics="single", agents=N, state=state, cost=cost, alpha=2.0,
                     beta=5.0, tau=1.0, radius=5.0, spacing=0.5, t_end=10.0)


@pytest.fixture(autouse=True)
def _fresh():
    clear_memory()
    yield
    clear_memory()


@contextlib.contextmanager
def spent():
    """A command budget that is already exhausted: every guarded call returns an
    Unknown at once (deterministic, unlike a short deadline)."""
    with guard.budget(0.001):
        time.sleep(0.01)
        assert guard.exhausted()
        yield


def cli(*args, timeout=60.0):
    env = {**os.environ, "TVSWARM_CACHE": "off"}
    return subprocess.run([sys.executable, "-m", "verify.cli", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout, env=env)


def verdict(rep, label, agent=None):
    return next(v for v in rep.verdicts if v.label == label and v.agent == agent)


# ---------------------------------------------------------------------------
# task 3: the softplus 3-D spec
# ---------------------------------------------------------------------------


def test_softplus_3d_checks_answer_within_the_budget():
    der = derive(parse_spec(SOFTPLUS))
    t0 = time.monotonic()
    with guard.budget(5):
        rep = A.check_assumptions(der, cache=False)
    assert time.monotonic() - t0 < 60
    as1 = [v for v in rep.verdicts if v.label == "as1"]
    assert len(as1) == 6 and all(v.holds is True and v.method == "certified" for v in as1)
    xs = verdict(rep, "x*-exists")
    assert xs.holds is True and xs.method == "certified"
    # the certified moduli are below the smallest eigenvalue sampled on the region
    syms, pts = A._sample_points(der, 50, seed=3)
    for a, v in zip(der.agents, as1):
        mu = float(v.detail.split(">= ")[1].split()[0])
        f = sp.lambdify(syms, a.hessian, "numpy")
        assert 0 < mu <= min(np.linalg.eigvalsh(np.asarray(f(*p), dtype=float)).min() for p in pts)


def test_softplus_3d_derive_command_finishes(tmp_path):
    spec = tmp_path / "softplus3d.toml"
    spec.write_text(SOFTPLUS)
    r = cli("derive", spec, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.count("] as1 ") == 6 and "x*-exists" in r.stdout


def test_x_star_under_an_exhausted_budget_is_open_with_the_reason():
    der = derive(parse_spec(simple("exp(x) + y**2")))
    assert A.x_star_exists(der, [], None).holds is False        # refuted: 3 e^x > 0
    with spent():
        v = A.x_star_exists(der, [], None)
    assert v.holds is None and v.method == "open"
    assert "(budget)" in v.detail and "ran out" in v.detail


# ---------------------------------------------------------------------------
# task 4: a state no cost uses
# ---------------------------------------------------------------------------


def _unused(dyn="single", cost="(x - i*sin(0.2*t))**2"):
    return spec_text(name="unused_y", dynamics=dyn, agents=4, state=["x", "y"], cost=cost,
                     alpha=2.0, beta=5.0, tau=1.0 if dyn == "single" else None, radius=5.0,
                     spacing=0.5)


def _simulate_message(text: str) -> str:
    from verify.sim.pipeline import UndefinedControllerError, refuse_undefined
    with pytest.raises(UndefinedControllerError) as err:
        refuse_undefined(derive(parse_spec(text)))
    return str(err.value)


@pytest.mark.parametrize("dyn, cost", [("single", "(x - i*sin(0.2*t))**2"),
                                       ("double", "log(cosh(x - sin(t))) + x**2")])
def test_unused_state_is_refused_at_once_with_the_simulate_message(dyn, cost):
    from codegen.emit import backend_config, render
    from symbolic.diagnostics import refuse_unused_state
    text = _unused(dyn, cost)
    want = _simulate_message(text)
    problem = parse_spec(text)
    for call in (lambda: refuse_unused_state(problem),
                 lambda: render(problem, backend_config("sympy")),
                 lambda: render(derive(problem), backend_config("casadi"))):
        t0 = time.monotonic()
        with pytest.raises(SpecError) as err:
            call()
        assert time.monotonic() - t0 < 2.0
        assert str(err.value) == want and err.value.key == "state"


def test_unused_state_derive_and_codegen_commands_exit_2(tmp_path):
    spec = tmp_path / "unused.toml"
    spec.write_text(_unused("single", "log(cosh(x - sin(t))) + x**2"))
    want = "tvswarm: error: " + _simulate_message(spec.read_text())
    for args in (["derive", spec], ["derive", spec, "--no-checks"],
                 ["codegen", spec, "-o", tmp_path / "c1"],
                 ["codegen", spec, "-o", tmp_path / "c2", "--backend", "casadi"]):
        r = cli(*args, timeout=60)
        assert r.returncode == 2, (args, r.stderr)
        assert r.stderr.strip().splitlines()[-1] == want, args
        assert r.stdout == "" and "Traceback" not in r.stderr
    assert not (tmp_path / "c1").exists() and not (tmp_path / "c2").exists()


# ---------------------------------------------------------------------------
# task 5: dense m = 24
# ---------------------------------------------------------------------------


def test_dense_m24_derive_with_checks_finishes():
    from bench.specs import dense
    from symbolic.render import render_text
    t0 = time.monotonic()
    der = derive(parse_spec(dense(24)))
    rep = A.check_assumptions(der, cache=False)
    text = render_text(der, rep)
    assert time.monotonic() - t0 < 180
    assert all(v.holds is True and v.method == "exact"
               for v in rep.verdicts if v.label in ("as1", "x*-exists"))
    assert all(v.holds is False for v in rep.verdicts if v.label == "affine-gradient")
    assert text.count("program:") == 6                 # phi_i and S_i of 3 agents


def test_explicit_is_the_step_by_step_substitution():
    """Program.explicit writes each step out once (linear), not step by step into the
    output (quadratic): the same expression, and the same None above max_ops."""
    from bench.specs import dense

    def old(prog, max_ops):
        out = prog.out
        for sym, expr in reversed(prog.steps):
            out = out.xreplace({sym: expr})
            if sp.count_ops(out) > max_ops:
                return None
        return sp.ImmutableMatrix(out)
    for text in (dense(4), dense(3, nonquadratic=True), dense(3, dynamics="single")):
        a = derive(parse_spec(text)).agents[1]
        for prog in (a.phi_single, a.phi_double, a.S):
            for max_ops in (100, 4000, 200000):
                assert prog.explicit(max_ops) == old(prog, max_ops)


# ---------------------------------------------------------------------------
# every converted decision site: non-success under an exhausted budget
# ---------------------------------------------------------------------------


def test_affine_hessian_undecided_when_simplify_runs_out():
    der = derive(parse_spec(simple("x**2", state=("x",))))
    x = der.symbols.x[0]
    H = sp.ImmutableMatrix([[2 + sp.sin(x) ** 2 + sp.cos(x) ** 2]])  # constant 3, not plainly
    assert A._affine_hessian(der, H) == (True, "", 3)
    with spent():
        holds, why, sigma = A._affine_hessian(der, H)
    assert holds is None and sigma is None and "(budget)" in why and "simplify" in why


def test_as1_and_g_and_report_never_hold_from_an_overrun():
    der = derive(parse_spec(SOFTPLUS))
    with spent():
        v = A._strong_convexity_uncached(der, der.agents[0])
        rep = A.check_assumptions(der, cache=False)
    assert v.holds is not True and "(budget)" in v.detail
    assert not any(v.holds is True for v in rep.verdicts if v.label in ("as1", "x*-exists"))
    assert A._AS1_CACHE == {}                         # a cut verdict is not kept
    # g_i whose simplification ran out (x still shows): not established
    t, x = der.symbols.t, der.symbols.x[0]
    assert A._g_bounded(der, 1, sp.ImmutableMatrix([sp.sin(t)])).holds is True
    v = A._g_bounded(der, 1, sp.ImmutableMatrix([sp.sin(t) + x]), ran_out=True)
    assert v.holds is None and v.method == "open" and "(budget)" in v.detail


def test_sigma_is_exact():
    """σ of H = σI is the exact rational (nsimplify would have rounded it to 1)."""
    der = derive(parse_spec(simple("0.500000005*x**2 + 0.500000005*y**2 + sin(t)*x")))
    rep = A.check_assumptions(der, cache=False)
    assert rep.sigma == sp.Rational(100000001, 100000000)
    assert all(v.holds is True for v in rep.verdicts if v.label == "g-bounded")


def test_defswarm_items_are_open_under_an_exhausted_budget():
    from symbolic.defswarm import items, summary
    from symbolic.potential import potential_terms
    pt = potential_terms(parse_spec(simple("x**2 + y**2")))
    assert summary(items(pt))[0] is True
    with spent():
        its = items(pt)
    assert all(i.holds is None and i.method == "open" and "(budget)" in i.detail for i in its)
    assert summary(its)[0] is None


def test_branch_and_bound_returns_the_sound_partial_bound_when_the_budget_ends():
    from symbolic.intervals import Box, maximize
    X, Y = sp.symbols("x y", real=True)
    f = sp.sin(3 * X) * sp.cos(2 * Y) + X * Y / 4
    box = Box((X, Y), ((-2.0, 2.0), (-2.0, 2.0)))
    full = maximize(f, box, tol=1e-9, max_boxes=3000)
    with spent():
        cut = maximize(f, box, tol=1e-9, max_boxes=3000)
    assert cut.budget and not cut.converged and not full.budget
    assert cut.upper >= full.upper - 1e-12 >= full.lower   # still an upper bound on the max
    assert cut.boxes < full.boxes


def test_symmetry_not_established_raises_under_an_exhausted_budget():
    from symbolic.intervals import Box, gershgorin_lower
    X = sp.Symbol("x", real=True)
    H = sp.Matrix([[2, 1], [sp.sin(X) ** 2 + sp.cos(X) ** 2, 2]])
    box = Box((X,), ((-1.0, 1.0),))
    assert gershgorin_lower(H, box).lower == pytest.approx(1.0, abs=1e-6)
    with spent():
        with pytest.raises(ValueError, match=r"not established \(budget\)"):
            gershgorin_lower(H, box)


def test_constant_singularity_undecided_is_not_claimed():
    from symbolic.diagnostics import _exactly_singular
    H = sp.Matrix([[sp.sin(1) ** 2 + sp.cos(1) ** 2, 1], [1, 1]])       # det = 0, not plainly
    assert _exactly_singular(H) is True
    assert _exactly_singular(sp.Matrix([[2, 0], [0, 0]])) is True       # rational: exact det
    with spent():
        assert _exactly_singular(H) is None
        assert _exactly_singular(sp.Matrix([[2, 0], [0, 0]])) is True


def test_uniform_modulus_stays_sound_when_expand_runs_out():
    from symbolic.convexity import uniform_modulus
    rx, ry, t = sp.symbols("rx ry t", real=True)
    H = sp.hessian(sp.exp(rx) + rx ** 2 + ry ** 2, (rx, ry))
    with spent():
        m, _ = uniform_modulus(H, (rx, ry, t))
    assert m is None or m.lower <= 2.0


def test_derivation_numbers_and_cosmetics_do_not_depend_on_the_budget():
    from symbolic.expr import exact_rational
    from symbolic.potential import potential_terms
    from symbolic.render import render_text
    vals = [0.5, 1.7320508075688772, 1 / 3, 5.0, 0.1]
    problem = parse_spec(simple("(x - sin(t))**2 + y**2"))
    want = [sp.nsimplify(v, rational=True) for v in vals]
    far = potential_terms(problem).V_other_far
    der = derive(problem)
    with spent():
        assert [exact_rational(v) for v in vals] == want            # exempt: the derivation
        assert potential_terms(problem).V_other_far == far
        text = render_text(der)                                     # cosmetic: falls back
    assert "phi_i" in text


def test_snapped_point_is_exact_only_when_decided():
    from symbolic.diagnostics import _snap
    x, t = sp.symbols("x t", real=True)
    lo, hi = np.array([-1.0, 0.0]), np.array([1.0, 2.0])
    H = sp.Matrix([[x + sp.sin(t) ** 2 + sp.cos(t) ** 2 - 1]])      # det = x, not plainly
    assert _snap(H, [x, t], [1e-9, 1.0], lo, hi, t, "singular") == ([0, 1], True)
    with spent():
        q, exact = _snap(H, [x, t], [1e-9, 1.0], lo, hi, t, "singular")
        assert not exact and q == [1e-9, 1.0]                       # "about (x=..., t=...)"
        assert _snap(sp.Matrix([[x]]), [x], [1e-9], lo[:1], hi[:1], t, "singular")[1]
