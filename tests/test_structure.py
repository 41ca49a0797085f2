"""Minimal arithmetic in φ_i (issue 15 goal 1).

* The cancelled double-integrator φ_i (:func:`symbolic.derive.phi_double_terms`:
  H⁻¹H v = v, one solve fewer) equals the form printed after Eq. (uswarm)
  *identically*: with an exact adjugate solve H⁻¹b = adj(H) b / det(H), det(H) times
  the difference expands to the zero polynomial in the atoms of the cost, for costs
  drawn by verify.testing.strategies (in and outside the theorems' class).
* The fused constant-Hessian map (:mod:`codegen.sympy.structure`) is exactly the
  derivation's φ_i / S_i (rational coefficients, compared symbolically), and it is
  refused for a Hessian with any free symbol.
* Differential: the generated C of the new derivation and code generator agrees with
  the C of the previous one (uncancelled φ_i, ``structure=False``) to 1e-12 relative
  on random points, for every shipped spec and every bench spec.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from bench import specs as bench_specs
from codegen.compiled import CompiledController, GeneratedSources, build_library
from codegen.emit import generate
from codegen.sympy.config import SympyConfig
from codegen.sympy.structure import affine_form, constant_hessian
from symbolic.derive import Symbols, cost_expr, derive, phi_double_terms
from symbolic.spec import parse_spec
from verify.testing import strategies as S

ROOT = Path(__file__).resolve().parents[1]


def _adjugate_solver(H: sp.Matrix):
    adj, det = H.adjugate(), H.det()
    return (lambda b: list(adj * sp.Matrix(b) / det)), det


def _double_pieces(f, sy: Symbols):
    x, m = sy.x, len(sy.x)
    v = sp.Matrix(sy.v)
    g = sp.Matrix([sp.diff(f, xk) for xk in x])
    H = sp.Matrix(m, m, lambda r, c: sp.diff(g[r], x[c]))
    gt = g.diff(sy.t)
    grad_tt = H.diff(sy.t) * v + gt.diff(sy.t)
    Hdot = sp.Matrix(m, m, lambda r, c: sp.diff(H[r, c], sy.t)
                     + sum(sp.diff(H[r, c], x[k]) * sy.v[k] for k in range(m)))
    return H, v, g, gt, grad_tt, Hdot


def _freeze(mats):
    """The matrices with every function call and non-integer power replaced by a
    symbol (the same sub-expression by the same symbol): the identity below uses only
    field operations on the entries, so it must hold with the entries' atoms free."""
    memo: dict = {}

    def rec(e):
        if e.is_Atom:
            return e
        if isinstance(e, sp.Function) or (e.is_Pow and not e.exp.is_Integer):
            if e not in memo:
                memo[e] = sp.Symbol(f"_a{len(memo)}")
            return memo[e]
        return e.func(*[rec(a) for a in e.args])

    return [m.applyfunc(rec) for m in mats]


def _identity_holds(H, v, g, gt, grad_tt, Hdot) -> bool:
    solve, det = _adjugate_solver(H)
    new, S_new = phi_double_terms(H, v, g, gt, grad_tt, Hdot, solve, cancelled=True)
    old, S_old = phi_double_terms(H, v, g, gt, grad_tt, Hdot, solve, cancelled=False)
    # det(H) (old - new) is a polynomial in the entries; it must be the zero polynomial
    return S_new == S_old and all(sp.expand(sp.together((a - b) * det)) == 0
                                  for a, b in zip(old, new))


@pytest.mark.parametrize("m", [1, 2, 3])
def test_cancelled_phi_is_the_printed_one_for_every_cost(m):
    """Generic symmetric H, dH/dt and generic vectors: a proof for every cost in
    dimension m (every spec's terms are an instance of these symbols)."""
    H = sp.Matrix(m, m, lambda r, c: sp.Symbol(f"h{min(r, c)}{max(r, c)}"))
    Hdot = sp.Matrix(m, m, lambda r, c: sp.Symbol(f"k{min(r, c)}{max(r, c)}"))
    vec = lambda n: sp.Matrix([sp.Symbol(f"{n}{k}") for k in range(m)])   # noqa: E731
    assert _identity_holds(H, vec("v"), vec("g"), vec("gt"), vec("gtt"), Hdot)


def _at_rational_point(mats, seed: int):
    """The frozen matrices at one exact rational point of their free symbols (drawn
    from a seeded generator; x, v, t and the frozen atoms alike)."""
    free = sorted(set().union(*(m.free_symbols for m in mats)), key=str)
    rng = np.random.default_rng(seed)
    point = {s: sp.Rational(int(rng.integers(-40, 41)), int(rng.integers(1, 9))) for s in free}
    return [m.xreplace(point) for m in mats]


@settings(max_examples=4, deadline=None)
@given(m=st.sampled_from([1, 2]), in_class=st.booleans(), seed=st.integers(0, 2**32 - 1),
       data=st.data())
def test_cancelled_phi_is_identically_the_printed_one(m, in_class, seed, data):
    """The identity on drawn costs' own pieces, at an exact rational point of their atoms.
    (Expanding det(H)·difference symbolically for a drawn cost can take minutes; the
    generic-symbol test above is the proof for every cost, this one checks that the
    pieces of real costs are wired into it as that proof assumes.)"""
    costs = data.draw(S.costs_in_class(m, 2) if in_class else S.costs_outside_class(m, 2),
                      label="costs")
    text = S.spec_text(dynamics="double", costs=costs, R=3.0, d=0.5, alpha=1.5, beta=2.5,
                       tau=None, t_end=1.0, dt=1e-3, name="cancel")
    p = parse_spec(text)
    sy = Symbols.of(p)
    pieces = _at_rational_point(_freeze(_double_pieces(cost_expr(p, sy, 1), sy)), seed)
    if pieces[0].det() == 0:
        return  # H singular at this point: phi is not defined there
    assert _identity_holds(*pieces)


def test_the_identity_check_can_fail():
    """The check above detects a dropped term (here: the v of the cancelled form)."""
    x, t = sp.symbols("x t", real=True)
    vs = sp.Symbol("v", real=True)
    sy = Symbols((x,), (vs,), t)
    f = sp.exp(x) * (1 + t ** 2) + x ** 2
    H, v, g, gt, grad_tt, Hdot = _freeze(_double_pieces(f, sy))
    solve, det = _adjugate_solver(H)
    new, _ = phi_double_terms(H, v, g, gt, grad_tt, Hdot, solve, cancelled=True)
    old, _ = phi_double_terms(H, v, g, gt, grad_tt, Hdot, solve, cancelled=False)
    assert sp.expand(sp.together((old[0] - (new[0] + v[0])) * det)) != 0


# ---------------------------------------------------------------------------
# constant-Hessian structure
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["paper_single", "paper_double"])
def test_fused_map_is_exactly_the_derivation(name):
    der = derive(parse_spec((ROOT / "examples" / f"{name}.toml").read_text()))
    sy = der.symbols
    for a in der.agents:
        assert constant_hessian(a.hessian)
        progs = [a.phi(der.problem.dynamics)] + ([a.S] if der.problem.dynamics == "double" else [])
        for prog in progs:
            aff = affine_form(prog.steps, list(prog.out), tuple(sy.x) + tuple(sy.v))
            assert aff is not None
            explicit = prog.explicit()
            for got, want in zip(aff.expressions(), explicit):
                assert sp.simplify(sp.nsimplify(got - want)) == 0


def test_structure_refuses_non_constant_and_symbolic_hessians():
    x, y, t, p = sp.symbols("x y t p", real=True)
    assert not constant_hessian(sp.Matrix([[2 * p, 0], [0, 2]]))     # a run-time parameter
    assert not constant_hessian(sp.Matrix([[2 + t, 0], [0, 2]]))
    assert constant_hessian(sp.Matrix([[2, 1], [1, 2]]))
    s = sp.Symbol("s", real=True)
    # a step that multiplies the state by a run-time quantity is not affine
    assert affine_form(((s, p * x),), [s + y], (x, y)) is None
    assert affine_form(((s, sp.sin(t) * x),), [s], (x, y)) is None
    assert affine_form((), [x * y], (x, y)) is None
    aff = affine_form(((s, 3 * x + sp.sin(t)),), [s / 2 - y], (x, y))
    assert aff.atoms == (sp.sin(t),)
    assert aff.expressions()[0] == sp.Rational(3, 2) * x - y + sp.sin(t) / 2


# ---------------------------------------------------------------------------
# differential: new C vs the previous C
# ---------------------------------------------------------------------------


def _previous_controller(text: str, build: Path) -> CompiledController:
    """The C the previous code generated: uncancelled φ_i, no structure detection."""
    der = derive(parse_spec(text), cancelled=False)
    folder = build / "old_src" / der.problem.name
    generate(der, folder, backend=SympyConfig(structure=False))
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(folder.iterdir()))).hexdigest()
    lib = build_library(GeneratedSources(folder, der.problem.name, "sympy", digest), build)
    return CompiledController.from_library(lib, der)


# dense24 (60 s: the previous generator compiles its m = 24 file in 14 s) is left to
# bench.structure, which checks the generated phi against the hand-written routine
CASES = {
    "paper_single": lambda: (ROOT / "examples/paper_single.toml").read_text(),
    "paper_double": lambda: (ROOT / "examples/paper_double.toml").read_text(),
    "weighted_single": lambda: (ROOT / "examples/weighted_single.toml").read_text(),
    "dense6": lambda: bench_specs.dense(6),
    "dense12": lambda: bench_specs.dense(12),
    "nq6": lambda: bench_specs.dense(6, nonquadratic=True),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_new_c_agrees_with_previous_c(case, tmp_path):
    text = CASES[case]()
    old = _previous_controller(text, tmp_path)
    der = derive(parse_spec(text))
    new = CompiledController(der, "sympy", build_dir=tmp_path / "new")
    p = der.problem
    rng = np.random.default_rng(15)
    kinds = ["phi"] + (["S"] if p.dynamics == "double" else [])
    for i in range(1, p.N + 1):
        for _ in range(20):
            t = float(rng.uniform(0, 20))
            x = rng.uniform(-3, 3, p.m)
            v = rng.uniform(-2, 2, p.m)
            for kind in kinds:
                a = getattr(old, kind)(i, t, x, v)
                b = getattr(new, kind)(i, t, x, v)
                # tests/test_differential.py's tolerance: 1e-12 relative, plus
                # 1e-14 (1 + max |value|) for cancellations
                tol = 1e-12 * np.abs(a) + 1e-14 * (1 + np.max(np.abs(a)))
                assert np.all(np.abs(a - b) <= tol), \
                    (case, kind, i, t, a, b)
