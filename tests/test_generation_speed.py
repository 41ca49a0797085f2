"""The faster SymPy derivation and generation (issue 15 goal 3) compute the same things.

* :func:`symbolic.derive._diff` (SymPy's differentiation rules without the
  ``Derivative`` machinery) returns *the same expression* as ``sp.diff`` (``srepr``
  equal) for the first and second derivatives of every shipped and bench cost, and of
  costs drawn outside the theorems' class.
* The Jacobian rows (one scan of a sum's terms) are ``_diff`` entry by entry.
* The LDLᵀ of a constant Hessian, computed in FLINT rationals, solves H y = b exactly.
* Differential: the shared-index kernels (one C function per cost with the agent index
  i a run-time value, ``SympyConfig.shared_index_min_m``; forced on here, also below its
  default threshold) agree with the former per-agent kernels (i folded in) to 1e-12
  relative on random points, for every shipped spec and the bench specs.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings

from bench import specs as bench_specs
from codegen.compiled import CompiledController, GeneratedSources, build_library
from codegen.emit import generate
from codegen.sympy.config import SympyConfig
from symbolic.derive import AGENT_INDEX, Symbols, _diff, _jacobian_row, cost_expr, derive
from symbolic.program import Binder, ldl_solver
from symbolic.spec import parse_spec
from verify.testing import strategies as S

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p.stem for p in (ROOT / "examples").glob("*.toml"))
BENCH = {
    "dense6": lambda: bench_specs.dense(6),
    "dense6_single": lambda: bench_specs.dense(6, dynamics="single"),
    "dense12": lambda: bench_specs.dense(12),
    "nq6": lambda: bench_specs.dense(6, nonquadratic=True),
    "nq6_single": lambda: bench_specs.dense(6, dynamics="single", nonquadratic=True),
}


def _text(case: str) -> str:
    return BENCH[case]() if case in BENCH else (ROOT / "examples" / f"{case}.toml").read_text()


def _same_as_sympy(f, sy: Symbols) -> list:
    """Pairs (ours, SymPy's) whose srepr differ, over first and second derivatives."""
    bad = []
    vars_ = list(sy.x) + [sy.t]
    for v in vars_:
        d1, want1 = _diff(f, v), sp.diff(f, v)
        if sp.srepr(d1) != sp.srepr(want1):
            bad.append((v, d1, want1))
        for w in vars_:
            d2, want2 = _diff(d1, w), sp.diff(want1, w)
            if sp.srepr(d2) != sp.srepr(want2):
                bad.append((v, w, d2, want2))
    return bad


@pytest.mark.parametrize("case", SHIPPED + ["dense6", "nq6"])
def test_diff_is_sympys_diff_on_shipped_and_bench_costs(case):
    p = parse_spec(_text(case))
    sy = Symbols.of(p)
    f = cost_expr(p, sy, 1, AGENT_INDEX)
    assert _same_as_sympy(f, sy) == []
    grad = _jacobian_row(f, sy.x)
    assert grad == [_diff(f, x) for x in sy.x]
    for g in grad:
        assert _jacobian_row(g, sy.x) == [_diff(g, x) for x in sy.x]


@settings(max_examples=6, deadline=None)
@given(costs=S.costs_outside_class(2, 2))
def test_diff_is_sympys_diff_on_drawn_costs(costs):
    text = S.spec_text(dynamics="double", costs=costs, R=3.0, d=0.5, alpha=1.5, beta=2.5,
                       tau=None, t_end=1.0, dt=1e-3, name="drawn")
    p = parse_spec(text)
    sy = Symbols.of(p)
    assert _same_as_sympy(cost_expr(p, sy, 1), sy) == []


def test_diff_check_can_fail():
    x = sp.Symbol("x", real=True)
    assert sp.srepr(_diff(x ** 3, x)) != sp.srepr(sp.diff(x ** 2, x))


@pytest.mark.parametrize("m", [1, 3, 6])
def test_rational_ldl_solves_exactly(m):
    rng = np.random.default_rng(m)
    A = rng.integers(-4, 5, (m, m))
    H = sp.Matrix(A @ A.T + m * np.eye(m, dtype=int)) / 3
    b = sp.Matrix([sp.Symbol(f"b{k}") for k in range(m)])
    steps: list = []
    solve = ldl_solver(H, Binder("q", steps))
    y = sp.Matrix(solve(list(b)))
    env = dict(steps)
    for _ in steps:      # substitute the bound intermediates back
        y = y.xreplace(env)
    assert sp.expand(H * y - b) == sp.zeros(m, 1)


# ---------------------------------------------------------------------------
# differential: shared-index kernels vs the per-agent kernels
# ---------------------------------------------------------------------------


def _controller(der, build: Path, config: SympyConfig) -> CompiledController:
    folder = build / der.problem.name
    generate(der, folder, backend=config)
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(folder.iterdir()))).hexdigest()
    lib = build_library(GeneratedSources(folder, der.problem.name, "sympy", digest), build)
    return CompiledController.from_library(lib, der)


def test_shared_index_threshold(tmp_path):
    """Below the threshold one function per agent (i folded in), at it one per cost."""
    der = derive(parse_spec(_text("paper_single")))
    for min_m, want in ((SympyConfig().shared_index_min_m, 6), (1, 1)):
        folder = tmp_path / str(min_m)
        generate(der, folder, backend=SympyConfig(shared_index_min_m=min_m))
        text = (folder / "paper_single.c").read_text()
        assert text.count("static void paper_single_phi_agent") == want
        assert ("prm_i = (paper_single_real)i;" in text) == (want == 1)


@pytest.mark.parametrize("case", SHIPPED + sorted(BENCH))
def test_shared_index_c_agrees_with_per_agent_c(case, tmp_path):
    der = derive(parse_spec(_text(case)))
    old = _controller(der, tmp_path / "per_agent", SympyConfig(shared_index_min_m=10 ** 6))
    new = _controller(der, tmp_path / "shared", SympyConfig(shared_index_min_m=1))
    p = der.problem
    rng = np.random.default_rng(15)
    kinds = ["grad", "phi"] + (["S"] if p.dynamics == "double" else [])
    for i in range(1, p.N + 1):
        for _ in range(10):
            t = float(rng.uniform(0, 20))
            x = rng.uniform(-3, 3, p.m)
            v = rng.uniform(-2, 2, p.m)
            for kind in kinds:
                a = getattr(old, kind)(i, t, x, v) if kind != "grad" else old.grad(i, t, x)
                b = getattr(new, kind)(i, t, x, v) if kind != "grad" else new.grad(i, t, x)
                tol = 1e-12 * np.abs(a) + 1e-14 * (1 + np.max(np.abs(a)))
                assert np.all(np.abs(a - b) <= tol), (case, kind, i, t, a, b)
