"""The faster casadi backend (issue 15 goals 3, 4: generation <= 3x a plain CasADi script).

* :func:`symbolic.casadi_terms.linear_solver` (one factorisation of H_i shared by the
  solves of φ_i and S_i) performs ``ca.solve``'s operations: the values agree bit for bit
  for dense, triangular, diagonal, block and permuted sparsity patterns.
* Agents whose costs differ only by the index i share one kernel set with i an input
  (m >= SHARED_INDEX_MIN_M), unless i alone makes H_i non-constant (then i stays folded
  in, per agent).
* Differential: the generated C of the new backend agrees with the previous kernels (i
  folded in per agent, one ``ca.solve`` per H⁻¹, ``ca.cse`` on every kernel: the
  backend before this change, evaluated by CasADi's virtual machine) to 1e-12 relative
  on random points, for every shipped example and the bench specs.
* The literal text the parser reads for a number (a line table per parse instead of
  ``ast.get_source_segment``) is the one ``ast.get_source_segment`` returns.
"""

from __future__ import annotations

import ast
import hashlib
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bench import specs as bench_specs
from codegen.casadi.backend import SHARED_INDEX_MIN_M, cost_classes
from codegen.compiled import CompiledController, GeneratedSources, build_library
from codegen.emit import generate
from symbolic.casadi_terms import linear_solver, to_casadi
from symbolic.expr import _Builder
from symbolic.spec import Problem, parse_spec, problem_from_dict

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted(p.stem for p in (ROOT / "examples").glob("*.toml"))


# ---------------------------------------------------------------------------
# the shared factorisation is ca.solve
# ---------------------------------------------------------------------------

def _patterns(m: int, rng) -> list[np.ndarray]:
    dense = np.ones((m, m), bool)
    lower = np.tril(dense)
    diag = np.eye(m, dtype=bool)
    block = np.zeros((m, m), bool)
    h = m // 2
    block[:h, :h] = block[h:, h:] = True
    perm = rng.permutation(m)
    permuted = (block | diag)[perm][:, rng.permutation(m)] | np.eye(m, dtype=bool)[perm]
    arrow = diag.copy()
    arrow[0, :] = arrow[:, 0] = True
    return [dense, lower, lower.T, diag, block | diag, permuted, arrow]


@pytest.mark.parametrize("m", [1, 2, 3, 4, 6])
def test_linear_solver_is_ca_solve_bit_for_bit(m):
    rng = np.random.default_rng(m)
    for pattern in _patterns(m, rng):
        entries = ca.SX.sym("a", int(pattern.sum()))
        H = ca.SX.zeros(m, m)
        k = 0
        for r, c in zip(*np.nonzero(pattern.T)):
            H[c, r] = entries[k]
            k += 1
        H = ca.sparsify(H)
        b1, b2 = ca.SX.sym("b1", m), ca.SX.sym("b2", m)
        solve = linear_solver(H)
        x1 = solve(b1)
        ours = ca.Function("ours", [entries, b1, b2], [x1, solve(b2 + H @ x1)])
        ref = ca.Function("ref", [entries, b1, b2],
                          [ca.solve(H, b1), ca.solve(H, b2 + H @ ca.solve(H, b1))])
        for _ in range(5):
            a = rng.normal(size=k) + 3.0 * (rng.random(k) < 0.5)
            args = [a, rng.normal(size=m), rng.normal(size=m)]
            for got, want in zip(ours(*args), ref(*args)):
                assert np.array_equal(np.asarray(got), np.asarray(want)), pattern


@pytest.mark.parametrize("m", [2, 4, 7])
def test_linear_solver_of_a_constant_matrix_is_ca_solve_bit_for_bit(m):
    """A numeric H_i (every quadratic cost) is factorised in double arithmetic."""
    rng = np.random.default_rng(m)
    A = rng.normal(size=(m, m))
    H = ca.SX(ca.DM(A @ A.T + m * np.eye(m)))
    b = ca.SX.sym("b", m)
    ours = ca.Function("ours", [b], [linear_solver(H)(b)])
    ref = ca.Function("ref", [b], [ca.solve(H, b)])
    assert ours.n_instructions() == ref.n_instructions()
    for _ in range(5):
        x = rng.normal(size=m)
        assert np.array_equal(np.asarray(ours(x)), np.asarray(ref(x)))


def test_linear_solver_counts_fewer_operations_than_two_solves():
    m = 6
    H = ca.SX.sym("h", m, m)
    b = ca.SX.sym("b", m)
    solve = linear_solver(H)
    shared = ca.Function("s", [H, b], [solve(b) + solve(2 * b)]).n_instructions()
    twice = ca.Function("t", [H, b], [ca.solve(H, b) + ca.solve(H, 2 * b)]).n_instructions()
    assert shared < 0.7 * twice


# ---------------------------------------------------------------------------
# cost classes with i a kernel input
# ---------------------------------------------------------------------------

def _spec(cost: str, N: int = 4, dynamics: str = "double", m: int = 6) -> Problem:
    """``cost`` in x, y plus z_k**2 terms up to dimension m."""
    state = ["x", "y"] + [f"z{k}" for k in range(m - 2)]
    extra = "".join(f" + z{k}**2" for k in range(m - 2))
    return problem_from_dict({
        "name": "classes", "dynamics": dynamics, "agents": N, "state": state,
        "cost": cost + extra,
        "gains": {"alpha": 1.0, "beta": 2.0, **({"tau": 1.0} if dynamics == "single" else {})},
        "swarm": {"radius": 3.0, "spacing": 0.5}})


@pytest.mark.parametrize("cost,n_classes,indexed", [
    ("(x - i*sin(t))**2 + (y - i*cos(t))**2", 1, True),     # the paper's costs
    ("x**2 + exp(0.1*x*y) + y**2", 1, False),               # no i
    ("i*exp(x) + y**2 + x*y", 1, True),                     # H depends on x and i
    ("i*x**2 + y**2", 4, False),                            # i alone makes H vary
])
def test_index_is_a_kernel_input_unless_it_alone_varies_the_hessian(cost, n_classes, indexed):
    for runtime in (False, True):
        classes = cost_classes(_spec(cost), runtime)
        assert len(classes) == n_classes
        assert all(c.indexed == indexed for c in classes)
        assert sorted(i for c in classes for i in c.agents) == [1, 2, 3, 4]


def test_small_dimensions_keep_i_folded_in():
    """Below SHARED_INDEX_MIN_M a product by i stays a constant (fewer operations)."""
    cost = "(x - i*sin(t))**2 + (y - i*cos(t))**2"
    assert len(cost_classes(_spec(cost, m=SHARED_INDEX_MIN_M - 1))) == 4
    assert len(cost_classes(_spec(cost, m=SHARED_INDEX_MIN_M))) == 1


# ---------------------------------------------------------------------------
# differential: new C vs the previous kernels
# ---------------------------------------------------------------------------

def _previous_functions(problem: Problem, i: int) -> dict[str, ca.Function]:
    """The agent kernels as the backend derived them before (i folded in, every H⁻¹ a
    ``ca.solve`` of its own, ``ca.cse`` on each kernel), as functions of (t, x, v)."""
    m = problem.m
    t, x, v = ca.SX.sym("t"), ca.SX.sym("x", m), ca.SX.sym("v", m)
    env: dict[str, object] = {name: x[k] for k, name in enumerate(problem.state)}
    env.update(t=t, i=float(i))
    env.update({p.name: float(p.value[i - 1] if p.per_agent else p.value)
                for p in problem.parameters})
    tau = problem.gains.tau if problem.gains.tau is not None else 1.0
    f = to_casadi(problem.costs[i - 1].tree, env)
    g = ca.gradient(f, x)
    H = ca.jacobian(g, x)
    gt = ca.jacobian(g, t)
    gtt = ca.jacobian(ca.mtimes(H, v) + gt, t)
    Hdot = ca.reshape(ca.jtimes(ca.vec(H), ca.vertcat(x, t), ca.vertcat(v, ca.SX(1.0))), m, m)
    S = ca.solve(H, gt + g)
    out = {"grad": g, "hessian": H, "S": S,
           "phi_single": -ca.solve(H, tau * g + gt),
           "phi_double": (-v + ca.solve(H, ca.mtimes(Hdot, S) - gtt - gt) - ca.mtimes(H, g))}
    return {k: ca.Function(k, [t, x, v], [ca.cse(ca.densify(e))]) for k, e in out.items()}


def _new_controller(problem: Problem, build: Path, constants: str) -> CompiledController:
    folder = build / "src" / f"{problem.name}_{constants}"
    generate(problem, folder, backend="casadi", constants=constants)
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(folder.iterdir()))).hexdigest()
    lib = build_library(GeneratedSources(folder, problem.name, "casadi", digest), build)
    return CompiledController.from_library(lib, problem, "casadi")


CASES = {
    **{ex: (lambda ex=ex: (ROOT / "examples" / f"{ex}.toml").read_text()) for ex in EXAMPLES},
    "dense6": lambda: bench_specs.dense(6),
    "dense12": lambda: bench_specs.dense(12),
    "dense6_single": lambda: bench_specs.dense(6, dynamics="single"),
    "nq6": lambda: bench_specs.dense(6, nonquadratic=True),
    "nq12": lambda: bench_specs.dense(12, nonquadratic=True),
    "nq6_single": lambda: bench_specs.dense(6, dynamics="single", nonquadratic=True),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_new_c_agrees_with_previous_kernels(case, tmp_path):
    problem = parse_spec(CASES[case]())
    phi = "phi_single" if problem.kernel_dynamics == "single" else "phi_double"
    modes = ("runtime", "compiled") if case in ("paper_single", "paper_double") else ("runtime",)
    rng = np.random.default_rng(15)
    for constants in modes:
        new = _new_controller(problem, tmp_path, constants)
        for i in range(1, problem.N + 1):
            old = _previous_functions(problem, i)
            for _ in range(8):
                t = float(rng.uniform(0, 20))
                x = rng.uniform(-3, 3, problem.m)
                v = rng.uniform(-2, 2, problem.m)
                pairs = [("grad", new.grad(i, t, x), old["grad"](t, x, v)),
                         ("hessian", new.hessian(i, t, x), old["hessian"](t, x, v)),
                         ("phi", new.phi(i, t, x, v), old[phi](t, x, v))]
                if problem.kernel_dynamics == "double":
                    pairs.append(("S", new.S(i, t, x, v), old["S"](t, x, v)))
                for kind, b, a in pairs:
                    a = np.asarray(a, float).reshape(np.shape(b))
                    # tests/test_differential.py's tolerance: 1e-12 relative, plus
                    # 1e-14 (1 + max |value|) for cancellations
                    tol = 1e-12 * np.abs(a) + 1e-14 * (1 + np.max(np.abs(a)))
                    assert np.all(np.abs(a - b) <= tol), (case, constants, kind, i, t, a, b)


# ---------------------------------------------------------------------------
# the parser's literal text
# ---------------------------------------------------------------------------

_PIECES = st.sampled_from(["1", "2.5", "1e3", "0.25", "x", "+", "*", "-", "(", ")", " ",
                           "\t", "\n", "\r", "\r\n", "3_0", "0x1F", "7."])


@settings(max_examples=200, deadline=None)
@given(st.lists(_PIECES, max_size=12))
def test_literal_text_is_ast_get_source_segment(pieces):
    source = "".join(pieces)
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError:
        return
    builder = _Builder(source, frozenset({"x"}))
    for node in ast.walk(tree):
        if isinstance(node, ast.Constant):
            assert builder._segment(node) == ast.get_source_segment(source, node)
