"""The lazy derivation (symbolic/derive.py: :class:`AgentTerms` derives each term on first
access) returns exactly what the eager one returned, in whichever order and however late
the terms are read; and generating C derives only the terms the C uses.

The reference :func:`eager_derive` is the eager code that preceded the lazy one, written
out from the same building blocks (differentiation, LDLᵀ solver, φ_i of the double
integrator, substitution of the agent index): every term of every agent and template is
derived at once, in the documented order.  Equality is SymPy's exact ``==`` (a Program's
steps, their symbol names and its output matrix).  The LDLᵀ solver's sums built as one
Add (symbolic/program.py ``_minus_sum``) are checked against the binary-operator
recurrence they replace."""

from __future__ import annotations

import importlib
import random
import sys
from dataclasses import replace
from pathlib import Path

import pytest
import sympy as sp

from bench import specs
from codegen.emit import generate
from symbolic.program import Binder, Program, Substitution, ldl_solver, subs_programs
from symbolic.spec import load_spec, parse_spec

D = importlib.import_module("symbolic.derive")   # the module (symbolic.derive is the function)
ROOT = Path(__file__).resolve().parents[1]
TERMS = D.TERM_NAMES

OVERRIDES = '''name = "overrides"
dynamics = "double"
agents = 4
state = ["rx", "ry"]
cost = "w*(rx - i*sin(t))**2 + (ry + i)**2 + rx**4/(i + 3)"
[parameters]
w = {value = [1.0, 2.0, 3.0, 4.0], min = 0.5, max = 5.0}
[agent.2]
cost = "rx**2 + (ry - cos(t))**2 + exp(rx*ry/4)"
[agent.4]
cost = "rx**2 + (ry - cos(t))**2 + exp(rx*ry/4)"
[gains]
alpha = 1.0
beta = 2.0
[swarm]
radius = 5.0
spacing = 0.5
'''


def _spec_texts() -> dict[str, str]:
    out = {p.stem: p.read_text() for p in sorted((ROOT / "examples").glob("*.toml"))}
    for m in (2, 6):
        for dyn in ("single", "double"):
            for nq in (False, True):
                out[f"dense{m}_{dyn}_{'nq' if nq else 'q'}"] = specs.dense(
                    m, dynamics=dyn, nonquadratic=nq)
    out["overrides"] = OVERRIDES
    return out


SPECS = _spec_texts()


# -- the eager reference ---------------------------------------------------------------

def eager_terms(f, sy, tag, tau, cancelled=True) -> dict:
    """Every term of one cost f, derived at once (the eager ``agent_terms``)."""
    x, v, t = sy.xvec, sy.vvec, sy.t
    m = len(sy.x)
    grad = sp.ImmutableMatrix(D._jacobian_row(f, sy.x))
    H = sp.ImmutableMatrix([D._jacobian_row(g, sy.x) for g in grad])
    grad_t = grad.applyfunc(lambda e: D._diff(e, t))
    H_t = H.applyfunc(lambda e: D._diff(e, t))
    dgrad_dt = D._matvec(H, v) + grad_t
    grad_tt = D._matvec(H_t, v) + grad_t.applyfunc(lambda e: D._diff(e, t))
    hessian_dot = sp.Matrix(m, m, lambda r, c: H_t[r, c] + sp.Add(
        *[d * vk for d, vk in zip(D._jacobian_row(H[r, c], sy.x), sy.v) if d != 0]))
    tau_r = sp.nsimplify(tau, rational=True) if tau is not None else sp.Integer(1)
    steps: list = []
    solve = ldl_solver(H, Binder(f"s{tag}_", steps))
    y = solve(list(tau_r * grad + grad_t))
    phi_single = Program(tuple(steps), sp.ImmutableMatrix([-yk for yk in y]))
    steps = []
    bind = Binder(f"d{tag}_", steps)
    solve = ldl_solver(H, bind)
    g = sp.Matrix([bind(e) for e in grad])
    gt = sp.Matrix([bind(e) for e in grad_t])
    phi, y2 = D.phi_double_terms(H, v, g, gt, sp.Matrix(grad_tt), sp.Matrix(hessian_dot),
                                 solve, cancelled)
    shared = tuple(steps)
    return {"i": tag, "f": f, "grad": grad, "hessian": H, "grad_t": grad_t,
            "dgrad_dt": sp.ImmutableMatrix(dgrad_dt), "grad_tt": sp.ImmutableMatrix(grad_tt),
            "hessian_dot": sp.ImmutableMatrix(hessian_dot),
            "newton_drive": sp.ImmutableMatrix(D._matvec(sp.Matrix(hessian_dot), v)
                                               + sp.Matrix(grad_tt) + 2 * sp.Matrix(dgrad_dt)
                                               + sp.Matrix(grad)),
            "phi_single": phi_single,
            "phi_double": Program(shared, sp.ImmutableMatrix(phi)),
            "S": Program(shared, sp.ImmutableMatrix(y2))}


def eager_substitute(terms: dict, i: int, env: dict) -> dict:
    """A template's terms with ``env`` substituted (the eager ``_instantiate``)."""
    sub = Substitution(env)
    out = {"i": i, "f": sub(terms["f"])}
    out.update({k: sub.matrix(terms[k]) for k in TERMS[1:7]})
    out.update(zip(("phi_single", "phi_double", "S"), subs_programs(
        (terms["phi_single"], terms["phi_double"], terms["S"]), env, sub)))
    out["newton_drive"] = sub.matrix(terms["newton_drive"])
    return out


def eager_derive(problem, cancelled=True) -> tuple[list[dict], list[dict]]:
    """(agents, templates) of the eager ``derive``, each a dict of every term."""
    sy = D.Symbols.of(problem)
    templates: dict[int, dict] = {}
    indexed: list[int] = []
    agents = []
    for i in range(1, problem.N + 1):
        parsed = problem.costs[i - 1]
        key = id(parsed)
        if key not in templates:
            f = D.cost_expr(problem, sy, i, D.AGENT_INDEX)
            templates[key] = eager_terms(f, sy, len(templates), problem.gains.tau, cancelled)
        uses_index = "i" in parsed.names
        if uses_index and key not in indexed:
            indexed.append(key)
        agents.append(eager_substitute(templates[key], i, {D.AGENT_INDEX: sp.Integer(i)})
                      if uses_index else {**templates[key], "i": i})
    return agents, [templates[k] for k in indexed]


def eager_parameters(problem, agents: list[dict]) -> list[dict]:
    """The eager ``substitute_parameters``: one xreplace per term."""
    sy = D.Symbols.of(problem)
    out = []
    for a in agents:
        env = D.parameter_values(problem, sy, a["i"])
        new = {"i": a["i"], "f": a["f"].xreplace(env)}
        new.update({k: sp.ImmutableMatrix(a[k].xreplace(env)) for k in TERMS[1:7]})
        new.update(zip(("phi_single", "phi_double", "S"), subs_programs(
            (a["phi_single"], a["phi_double"], a["S"]), env)))
        new["newton_drive"] = sp.ImmutableMatrix(a["newton_drive"].xreplace(env))
        out.append(new)
    return out


# -- lazy == eager -----------------------------------------------------------------------

def _orders(n_agents: int, n_templates: int):
    """Reading orders of every (object, term) pair: an object is an agent (0-based) or a
    template (negative, from the end of ``Derivation.templates``)."""
    pairs = [(o, k) for o in range(-n_templates, n_agents) for k in TERMS]
    rng = random.Random(15)
    shuffled = pairs[:]
    rng.shuffle(shuffled)
    return {
        "documented": pairs,
        "reversed": pairs[::-1],
        "agents first, last term first": sorted(pairs, key=lambda p: (p[0] < 0, -TERMS.index(p[1]))),
        "shuffled": shuffled,
    }


def _read(der, o: int, k: str):
    return getattr(der.templates[o] if o < 0 else der.agents[o], k)


def _check(der, agents: list[dict], templates: list[dict], order) -> None:
    assert len(der.agents) == len(agents) and len(der.templates) == len(templates)
    for o, k in order:
        want = (templates[o] if o < 0 else agents[o])[k]
        got = _read(der, o, k)
        assert type(got) is type(want), (o, k)
        assert got == want, (o, k)
    for a, want in zip(der.agents, agents):
        assert a.i == want["i"] and a.derived() == frozenset(TERMS)


@pytest.mark.parametrize("name", sorted(SPECS))
def test_lazy_terms_equal_the_eager_ones_in_any_reading_order(name):
    problem = parse_spec(SPECS[name])
    agents, templates = eager_derive(problem)
    n_t = len(templates)
    for label, order in _orders(len(agents), n_t).items():
        der = D.derive(problem)
        # law weighted checks the constant Hessians A_i in derive(); else nothing but
        # the costs of the templates (agents with i substituted: not even f_i)
        eager = {"grad", "hessian"} if problem.law.weighted else set()
        for a, k in zip(der.agents, der.template_of):
            assert a.derived() <= (eager if k is not None else eager | {"f"}), label
        assert all(t.derived() <= eager | {"f"} for t in der.templates), label
        _check(der, agents, templates, order)


@pytest.mark.parametrize("name", ["weighted_params", "overrides"])
def test_substituted_parameters_equal_the_eager_ones(name):
    problem = parse_spec(SPECS[name])
    agents, _ = eager_derive(problem)
    want = eager_parameters(problem, agents)
    for read_template_first in (False, True):
        der = D.derive(problem)
        if read_template_first:          # the template's terms exist before substitution
            for a in der.agents:
                a.phi_double, a.grad_tt
        sub = D.substitute_parameters(der)
        order = [(o, k) for o in range(len(want)) for k in reversed(TERMS)]
        _check(sub, want, [], order)


def test_cancelled_false_is_the_eager_reference_too():
    problem = parse_spec(SPECS["dense2_double_nq"])
    agents, templates = eager_derive(problem, cancelled=False)
    _check(D.derive(problem, cancelled=False), agents, templates,
           [(o, k) for o in range(len(agents)) for k in TERMS])


def test_replace_shares_what_was_derived():
    der = D.derive(parse_spec(SPECS["overrides"]))
    a = der.agent(2)                     # agent 2's own cost (no i): the template, i = 2
    S = a.S
    b = replace(a, i=7)
    assert b.derived() == a.derived() and b.S is S and b.phi_double is a.phi_double
    assert "S" not in der.agent(4).derived()   # an override of its own (same text)


def test_equality_compares_every_term():
    p = parse_spec(SPECS["dense2_double_nq"])
    a, b = D.derive(p).agent(1), D.derive(p).agent(1)
    assert a == b and hash(a) == hash(b)
    other = D.derive(replace(p, gains=replace(p.gains, tau=0.5))).agent(1)
    assert all(getattr(other, k) == getattr(a, k) for k in TERMS if k != "phi_single")
    assert other != a                    # differs only in φ_i (tau)


# -- the LDLᵀ recurrence: one Add per sum is the binary-operator one ---------------------

def ldl_reference(H, bind):
    """:func:`symbolic.program.ldl_solver`'s symbolic recurrence with binary operators."""
    m = H.rows
    A = [[bind(H[r, c]) for c in range(r + 1)] for r in range(m)]
    L = [[sp.S.Zero] * m for _ in range(m)]
    Dg = [sp.S.Zero] * m
    for j in range(m):
        Dg[j] = bind(A[j][j] - sp.Add(*[L[j][k] ** 2 * Dg[k] for k in range(j)]))
        for r in range(j + 1, m):
            L[r][j] = bind((A[r][j] - sp.Add(*[L[r][k] * L[j][k] * Dg[k]
                                               for k in range(j)])) / Dg[j])

    def solve(b):
        z = []
        for r in range(m):
            z.append(bind(b[r] - sp.Add(*[L[r][k] * z[k] for k in range(r)])))
        y = [bind(z[r] / Dg[r]) for r in range(m)]
        x = [sp.S.Zero] * m
        for r in reversed(range(m)):
            x[r] = bind(y[r] - sp.Add(*[L[k][r] * x[k] for k in range(r + 1, m)]))
        return x

    return solve


def _ldl_cases():
    a = sp.symbols("a0:16", real=True)
    yield "symbolic 4x4", sp.Matrix(4, 4, lambda r, c: a[4 * min(r, c) + max(r, c)]), \
        [a[0] - 2 * a[5], sp.sin(a[1]) + 3, sp.Rational(1, 3), a[2] * a[3] + 1]
    yield "zero pivot", sp.Matrix([[a[0], 1], [1, 0]]), [a[1], 2]
    for name in ("dense6_double_nq", "dense6_single_nq", "paper_double", "overrides"):
        der = D.derive(parse_spec(SPECS[name]))
        for t in der.templates or der.agents[:1]:
            yield name, t.hessian, list(t.grad + t.grad_t)


@pytest.mark.parametrize("case", list(_ldl_cases()), ids=lambda c: c[0])
def test_ldl_solver_is_the_binary_operator_recurrence(case):
    _, H, b = case
    s1, s2 = [], []
    want = ldl_reference(H, Binder("q", s1))(b)
    got = ldl_solver(H, Binder("q", s2))(b)
    assert got == want and s1 == s2


# -- what generating C derives --------------------------------------------------------------

SINGLE_SPECS = ["paper_single", "hexagon_single", "weighted_single", "weighted_params",
                "dense2_single_nq", "dense6_single_q", "dense6_single_nq"]
DOUBLE_SPECS = ["paper_double", "dense2_double_nq", "dense6_double_q", "dense6_double_nq"]


@pytest.fixture
def counted(monkeypatch):
    """Calls of the double integrator's φ_i / S_i derivation (phi_double_terms)."""
    calls = []
    real = D.phi_double_terms

    def spy(*args, **kw):
        calls.append(args)
        return real(*args, **kw)

    monkeypatch.setattr(D, "phi_double_terms", spy)
    return calls


def _derived(der) -> frozenset[str]:
    return frozenset().union(*(a.derived() for a in (*der.agents, *der.templates)))


@pytest.mark.parametrize("name", SINGLE_SPECS)
def test_single_integrator_generate_never_derives_the_double_terms(name, counted, tmp_path):
    der = D.derive(parse_spec(SPECS[name]))
    generate(der, tmp_path / "out", backend="sympy")
    assert counted == []
    assert not _derived(der) & {"phi_double", "S", "grad_tt", "hessian_dot", "dgrad_dt"}
    # the check can fail: reading φ_i of the double integrator calls it
    der.agent(1).phi_double
    assert len(counted) == 1 and "S" in der.agent(1).derived()


@pytest.mark.parametrize("name", DOUBLE_SPECS)
def test_double_integrator_generate_never_derives_the_single_phi(name, counted, tmp_path):
    der = D.derive(parse_spec(SPECS[name]))
    generate(der, tmp_path / "out", backend="sympy")
    assert "phi_single" not in _derived(der)
    # one derivation of φ_i and S_i per distinct cost (the template), none per agent
    assert len(counted) == len({id(c) for c in der.problem.costs})


@pytest.mark.parametrize("name", ["paper_single", "paper_double", "dense6_double_nq"])
def test_casadi_generate_derives_no_sympy_term(name, tmp_path):
    der = D.derive(parse_spec(SPECS[name]))
    generate(der, tmp_path / "out", backend="casadi")
    assert _derived(der) <= {"f"}        # the templates' costs, given to derive()
    assert all(not a.derived() for a, k in zip(der.agents, der.template_of) if k is not None)


def test_shipped_examples_load_through_load_spec():
    """SPECS reads the examples as text; the file loader gives the same derivation."""
    p = ROOT / "examples" / "paper_double.toml"
    assert D.derive(load_spec(p)).agent(3) == D.derive(parse_spec(p.read_text())).agent(3)


def test_threads_reading_one_derivation_get_the_same_objects():
    """The pipeline reads one Derivation from two threads (C generation beside the
    assumption checks): each term is derived once, so both see the same object."""
    import threading
    der = D.derive(load_spec(ROOT / "examples" / "paper_double.toml"))
    got: dict[int, list] = {0: [], 1: []}
    start = threading.Barrier(2)

    def read(k):
        start.wait()
        for a in der.agents:
            got[k].append((a.hessian, a.phi_double, a.S))

    threads = [threading.Thread(target=read, args=(k,)) for k in (0, 1)]
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)         # switch threads often: a race would show
    try:
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        sys.setswitchinterval(interval)
    assert all(x is y for row0, row1 in zip(got[0], got[1]) for x, y in zip(row0, row1))
