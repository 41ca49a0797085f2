"""Smoothing block ``boundary-atan`` (symbolic/law/boundary_atan.py): σ(y) = (2/π)·atan y,
κ = 2/π.  The block is one module; this file holds its hand-written NumPy oracle (the
reference law's σ, independent of the block's SymPy expression) and checks the block
in every consumer: the C layer against the oracle, the checker's steps, and
``compare --epsilon`` beside sat and tanh."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import sympy as sp

from symbolic.derive import derive
from symbolic.law import SMOOTHINGS, make_law
from symbolic.law.blocks import Y, smoothing
from symbolic.numeric import NumericTerms
from symbolic.spec import parse_spec
from verify.sim import reference_law
from verify.sim.harness.loader import load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.pipeline import generate_and_build
from verify.sim.reference import simulate_reference


def oracle(q):
    """σ written by hand: (2/π)·arctan q."""
    return (2.0 / math.pi) * np.arctan(q)


@pytest.fixture
def with_oracle(monkeypatch):
    monkeypatch.setitem(reference_law.ORACLES, "atan", oracle)


def test_block_is_registered_odd_bounded_and_tends_to_sgn():
    b = smoothing("boundary-atan")
    assert "boundary-atan" in SMOOTHINGS and make_law(["boundary-atan"]).smoothing == "atan"
    assert sp.simplify(b.sigma.subs(Y, -Y) + b.sigma) == 0
    assert b.sigma.subs(Y, 0) == 0
    assert sp.limit(b.sigma, Y, sp.oo) == 1
    q = np.linspace(-50, 50, 20001)
    f = sp.lambdify(Y, b.sigma, "numpy")
    assert np.all(np.abs(f(q)) < 1) and np.allclose(f(q), oracle(q), rtol=0, atol=1e-15)


def test_kappa_bounds_the_gap_and_is_approached():
    """|y| − y·σ(y/ε) ≤ κε everywhere; at large y the gap is within 1 % of κε."""
    b = smoothing("atan")
    eps = 0.05
    y = np.concatenate([np.linspace(0, 1, 10001), np.geomspace(1, 1e6, 2001)])
    gap = np.abs(y) - y * oracle(y / eps)
    kap = float(b.kappa) * eps
    assert np.all(gap <= kap * (1 + 1e-12) + 4e-16 * y)    # + the subtraction's rounding
    assert gap[-1] >= 0.99 * kap


SINGLE = """
name = "atan_single"
dynamics = "single"
agents = 3
state = ["x", "y"]
cost = "(x - i*sin(t/2))**2 + (y - cos(t)/i)**2"

[gains]
alpha = 2.0
beta = 4.0
tau = 1.0

[swarm]
radius = 4.0
spacing = 0.5
potential = "barrier"

[simulation]
t_end = 0.5
dt = 1.0e-3
positions = [[0.0, 0.0], [0.7, 0.2], [0.3, 0.8]]

[law]
blocks = {blocks}
epsilon = 0.2
"""
DOUBLE = SINGLE.replace('"single"', '"double"').replace("tau = 1.0\n", "").replace(
    "atan_single", "atan_double")


@pytest.mark.parametrize("spec, blocks", [(SINGLE, '["pairwise", "boundary-atan"]'),
                                          (SINGLE, '["boundary-atan"]'),
                                          (DOUBLE, '["boundary-atan", "adaptive"]')])
def test_generated_c_agrees_with_the_hand_written_oracle(spec, blocks, tmp_path, with_oracle):
    der = derive(parse_spec(spec.format(blocks=blocks)))
    p = der.problem
    lib = load_harness(generate_and_build(der, tmp_path), p.name)
    x0, v0 = initial_state(p)
    v0 = v0 if p.dynamics == "double" else None
    c = simulate(lib, x0, v0, 0.2, 1e-3, 10, "euler")
    terms = NumericTerms(der)
    r = simulate_reference(terms.phi, terms.potential_grad, x0, v0, 0.2, 1e-3, 10,
                           p.gains.alpha, p.gains.beta, p.swarm.R, p.dynamics,
                           grad=terms.grad, S=terms.S if p.dynamics == "double" else None,
                           potential=terms.potential, d=p.swarm.d, law=p.law,
                           hessian=terms.hessian)
    assert c.status == r.status == "ok", (c.message, r.message)
    for key in ("x", "v", "W"):
        np.testing.assert_allclose(getattr(c, key), getattr(r, key), rtol=1e-12, atol=1e-9,
                                   err_msg=key)
    assert np.max(np.abs(c.x[-1] - c.x[0])) > 1e-3
    # the generated C calls atan: σ came from the block, not from a copy
    src = "".join(f.read_text() for f in tmp_path.rglob(f"{p.name}.c"))
    assert f"{p.name.upper()}_ATAN(q)" in src     # the spec's atan macro


def test_checker_derives_the_layer_bound_with_kappa_two_over_pi():
    from verify.theory.proofs import check_proofs
    from verify.theory.proofs.laws import layer_kappa
    p = parse_spec(SINGLE.format(blocks='["boundary-atan"]').replace(
        'state = ["x", "y"]', 'state = ["x"]').replace(
        'cost = "(x - i*sin(t/2))**2 + (y - cos(t)/i)**2"', 'cost = "(x - i*sin(t/2))**2"')
        .replace("[[0.0, 0.0], [0.7, 0.2], [0.3, 0.8]]", "[[0.0], [0.7], [1.4]]"))
    by_id = {c.id: c for c in check_proofs(derive(p))}
    assert by_id["L.smooth"].verdict == "proved"
    assert by_id["T1.Wdot.bound.eps"].verdict == "proved"
    assert layer_kappa(p.law, "single") == pytest.approx(2 / math.pi)


def test_compare_epsilon_shows_atan_beside_sat_and_tanh(tmp_path, capsys, with_oracle):
    from verify.cli import main
    spec = tmp_path / "s.toml"
    spec.write_text(SINGLE.split("\n[law]")[0])
    out = tmp_path / "cmp"
    laws = "pairwise+boundary-sat,pairwise+boundary-tanh,pairwise+boundary-atan"
    assert main(["compare", str(spec), "--laws", laws, "--out", str(out), "--t-end", "0.3",
                 "--epsilon", "0.05,0.2", "--no-proof"]) == 0
    doc = json.loads((out / "compare.json").read_text())
    for base in laws.split(","):
        for e in ("0.05", "0.2"):
            assert doc["laws"][f"{base}@eps={e}"]["status"] == "ok"
    md = (out / "compare.md").read_text()
    assert "| pairwise+boundary-atan | 0.05 |" in md and "(atan)" in md
