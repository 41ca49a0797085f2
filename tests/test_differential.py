"""Differential and robustness properties of the generated controllers (issue 6).

* the implementations of the controller terms (the SymPy derivation evaluated with
  NumPy, the SymPy and CasADi C backends compiled and called through ctypes) agree
  with SymPy's exact evaluation on every method of the C API (one loop over
  implementations and methods);
* regenerating gives identical bytes (both backends, fresh derivations);
* the C harness and the NumPy reference (driven by NumericTerms) agree on short runs;
* renumbering the agents (costs moved with them as per-agent overrides) renumbers the
  trajectories;
* shifting the costs and the initial positions by a constant vector c shifts the
  trajectories by c.

Agreement tolerances.  Values: relative 1e-12 where |value| > 1e-8, plus an absolute
1e-14 (1 + max |value|) for cancellations (the tolerance of tests/test_codegen_sympy.py:
two double evaluations of the same formula differ by a few ulps of its terms).
Trajectories (explicit Euler, 0.5 s): the two computations differ by round-off in
each evaluation (another order of the neighbour sums, another expression of the same
term); the Euler map of these closed loops contracts such differences (measured:
1e-14 stays 1e-14 over 1 s), so positions agree to 1e-9 (1 + max |x|) — far above
the accumulated round-off (~1e-14), far below a modelling error (a wrong or missing
term changes x by O(h) = 1e-3 per step).  The only way round-off could matter is a
sign decided differently where its argument is within rounding of 0, see
test_harness_matches_numpy_reference.  The harness's decoupled implicit-sgn scheme
for the single integrator does NOT contract round-off (a finding, below).
"""

from __future__ import annotations

import math
import os
import tempfile
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, Phase, assume, given, note, settings
from hypothesis import strategies as st

import common as C
from codegen.compiled import CompiledController
from codegen.emit import generate
from symbolic.derive import derive
from symbolic.numeric import METHODS, NumericTerms
from symbolic.spec import parse_spec
from verify.testing import properties as P
from verify.testing import strategies as S
from verify.sim.reference import simulate_reference

ROOT = Path(__file__).resolve().parents[1]
PAPER_SINGLE = (ROOT / "examples/paper_single.toml").read_text()
PAPER_DOUBLE = (ROOT / "examples/paper_double.toml").read_text()
COMPILING = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow])
if os.environ.get("CI"):      # see tests/test_properties.py: no compiling shrink under CI
    COMPILING["phases"] = (Phase.explicit, Phase.reuse, Phase.generate)

SCALE = min(10.0, settings.default.max_examples / 25)   # as in tests/test_properties.py


def examples(k: int) -> int:
    return max(1, round(k * SCALE))


def _outside(dynamics: str, m: int, N: int) -> str:
    shapes = ("cosh({U}) + {i}*{U}**2/2", "{U}**2 + {i}*{U}**4/8")
    costs = S.Costs(S.state_names(m), N,
                    tuple(S.Coordinate(shapes[k % 2], (S.Term("1", ("sin(t/2)", "exp(-t)")[k % 2]),))
                          for k in range(m)), (), m >= 2, False, None)
    return S.spec_text(dynamics=dynamics, costs=costs, R=3.0, d=0.5, alpha=1.5, beta=2.5,
                       tau=0.7 if dynamics == "single" else None, t_end=1.0, dt=1e-3,
                       name=f"nq_{dynamics}_m{m}")


def _params_spec(dynamics: str) -> str:
    """A spec with cost parameters (issue 13): a per-agent weight w (with a range) and
    scalars c, k; non-quadratic, coupled, agent-specific H."""
    state, cost = ((["x1", "x2"], "w*(x1 - c*sin(t))**2 + w*cosh(x2 - i*t/3) + k*x1*x2/10")
                   if dynamics == "single" else (["y"], "w*(y - c*t)**2 + exp(y)/10 + k*y"))
    return C.spec_text(name=f"params_{dynamics}", dynamics=dynamics, agents=3, state=state,
                       cost=cost, parameters={"w": {"value": [1.0, 2.0, 0.5], "min": 0.5,
                                                    "max": 4.0}, "c": 1.5, "k": 0.5},
                       alpha=1.5, beta=2.5, tau=0.7 if dynamics == "single" else None,
                       radius=3.0, spacing=0.5, t_end=1.0, dt=1e-3)


def draw_params(data, problem) -> dict:
    """Values of the cost parameters other than the spec's (w within its range)."""
    out = {}
    for par in problem.parameters:
        if par.per_agent:
            out[par.name] = data.draw(st.lists(st.floats(par.min, par.max), min_size=problem.N,
                                               max_size=problem.N), label=par.name)
        else:
            out[par.name] = data.draw(st.floats(-2.0, 2.0), label=par.name)
    return out


SPECS = {
    "paper_single": PAPER_SINGLE,
    "paper_double": PAPER_DOUBLE,
    "params_single": _params_spec("single"),   # [parameters], at drawn values
    "params_double": _params_spec("double"),
    "nq_single_m2": _outside("single", 2, 3),    # non-quadratic, coupled, agent-specific H
    "nq_double_m1": _outside("double", 1, 3),
}


def _q(x: float) -> sp.Rational:
    return sp.Rational(Fraction(x))


def assert_close(got, want, what: str) -> None:
    got, want = np.asarray(got, float).ravel(), np.asarray(want, float).ravel()
    assert got.shape == want.shape, what
    floor = 1e-14 * (1.0 + (float(np.max(np.abs(want))) if want.size else 0.0))
    for k, (g, w) in enumerate(zip(got, want)):
        assert math.isfinite(g), f"{what}[{k}]: {g} vs exact {w}"
        tol = (1e-12 * abs(w) if abs(w) > 1e-8 else 1e-12) + floor
        assert abs(g - w) <= tol, f"{what}[{k}]: {g!r} vs exact {w!r} (diff {abs(g - w):.3e})"


def coords(m: int, lo: float, hi: float):
    return st.lists(st.floats(lo, hi), min_size=m, max_size=m)


def rel_vector(m: int, r_lo: float, r_hi: float):
    """rel with |rel| in [r_lo, r_hi]."""
    def make(args):
        u, r = args
        u = np.array(u, float)
        return [float(c) for c in u / np.linalg.norm(u) * r]
    return st.tuples(st.lists(st.floats(-1, 1), min_size=m, max_size=m).filter(
        lambda u: float(np.linalg.norm(u)) > 0.1), st.floats(r_lo, r_hi)).map(make)


# ---------------------------------------------------------------------------
# backends against each other and against exact SymPy
# ---------------------------------------------------------------------------


def implementations(problem) -> dict:
    """Every implementation of the controller terms' interface
    (:class:`symbolic.numeric.ControllerTerms`): the SymPy derivation evaluated with
    NumPy, and the C of both backends compiled and called through ctypes."""
    cache = P.default_cache()
    impls = {"numeric": NumericTerms.of(cache.derivation(problem))}
    for b in ("sympy", "casadi"):
        impls[b] = cache.controller(problem, b).api
    assert isinstance(impls["sympy"], CompiledController)
    return impls


def _exact_cases(data, problem, der, values=None) -> list:
    """(method, args, check) triples: the arguments of each method of the interface at
    a drawn point (cost parameters at ``values``), and a check of a result against
    SymPy's exact value there."""
    from symbolic.derive import parameter_values
    sy = der.symbols
    m, N = problem.m, problem.N
    i = data.draw(st.integers(1, N), label="i")
    t = data.draw(st.floats(0.0, 10.0), label="t")
    x = data.draw(coords(m, -3.0, 3.0), label="x")
    v = data.draw(coords(m, -2.0, 2.0), label="v")
    env = {sy.t: _q(t), **{s: _q(c) for s, c in zip(sy.x, x)},
           **{s: _q(c) for s, c in zip(sy.v, v)}}
    env.update({s: _q(float(q)) for s, q in parameter_values(problem, sy, i, values).items()})
    a = der.agent(i)

    def exact(matrix):
        return np.array([float(sp.N(e.xreplace(env), 30)) for e in matrix])

    def program(prog):
        return np.array([float(e) for e in prog.evaluate(env, 30)])

    def close(want):
        return lambda got, what: assert_close(got, want, what)

    phi_exact = program(a.phi(problem.dynamics))
    S_exact = program(a.S) if problem.dynamics == "double" else np.zeros(m)
    cases = [("grad", (i, t, x), close(exact(a.grad))),
             ("hessian", (i, t, x), close(exact(a.hessian))),
             ("phi", (i, t, x, v), close(phi_exact)),
             ("S", (i, t, x, v), close(S_exact))]

    # the potential and its gradient at a drawn rel
    R = problem.swarm.R
    pt = der.potential
    ini = data.draw(st.booleans(), label="initial (potential)")
    rel = data.draw(rel_vector(m, 0.2, 0.9 * R if ini else 1.6 * R), label="rel")
    qrel = {s: _q(c) for s, c in zip(pt.rel, rel)}
    r_exact = sp.sqrt(sum(q ** 2 for q in qrel.values()))
    cases += [("potential", (rel, ini),
               close([float(sp.N(pt.value(ini).xreplace({pt.r: r_exact}), 30))])),
              ("potential_grad", (rel, ini),
               close([float(sp.N(e.xreplace(qrel), 30)) for e in pt.grad(ini)]))]

    # NAME_control against Eq. (usingleswarm) / Eq. (uswarm) from exact terms
    n = data.draw(st.integers(0, 4), label="n")
    initial = data.draw(st.lists(st.booleans(), min_size=n, max_size=n), label="initial")
    rel_x = [data.draw(rel_vector(m, 0.2, 0.9 * R if ini else 1.6 * R), label="rel_x")
             for ini in initial]
    rel_v = [data.draw(coords(m, -2.0, 2.0), label="rel_v") for _ in initial]
    terms = []
    for rx, ini in zip(rel_x, initial):
        q = {s: _q(c) for s, c in zip(pt.rel, rx)}
        terms.append(np.array([float(sp.N(e.xreplace(q), 30)) for e in pt.grad(ini)]))
    s = np.sum(terms, axis=0) if terms else np.zeros(m)
    alpha, beta = problem.gains.alpha, problem.gains.beta
    scale = 1.0 + np.abs(phi_exact) + (np.sum(np.abs(terms), axis=0) if terms else 0.0)
    if problem.dynamics == "single":
        # sgn(s) is ill-posed where s vanishes up to rounding: not a disagreement
        assume(all(sk == 0.0 or abs(sk) > 1e-9 * sc for sk, sc in zip(s, scale)))
        want = -alpha * s - beta * np.sign(s) + phi_exact
        scale = scale * (1 + alpha) + beta
    else:
        w = np.sum(rel_v, axis=0) if n else np.zeros(m)
        z = np.sum(np.sign(rel_v), axis=0) if n else np.zeros(m)
        want = -s - alpha * w - beta * z + phi_exact
        scale = scale + alpha * (np.sum(np.abs(rel_v), axis=0) if n else 0.0) + beta * n

    def control_close(got, what):
        assert np.all(np.abs(got - want) <= 1e-11 * scale), (what, got, want)

    cases.append(("control", (i, t, x, v, rel_x, rel_v, initial), control_close))

    # NAME_control_gains at other gains than the spec's
    a2 = data.draw(st.floats(0.0, 20.0), label="alpha (run time)")
    b2 = data.draw(st.floats(0.0, 40.0), label="beta (run time)")
    if problem.dynamics == "single":
        want2 = -a2 * s - b2 * np.sign(s) + phi_exact
        scale2 = (1.0 + np.abs(phi_exact) + (np.sum(np.abs(terms), axis=0) if terms else 0.0)) \
            * (1 + a2) + b2
    else:
        want2 = -s - a2 * w - b2 * z + phi_exact
        scale2 = 1.0 + np.abs(phi_exact) + (np.sum(np.abs(terms), axis=0) if terms else 0.0) \
            + a2 * (np.sum(np.abs(rel_v), axis=0) if n else 0.0) + b2 * n

    def gains_close(got, what):
        assert np.all(np.abs(got - want2) <= 1e-11 * scale2), (what, got, want2)

    cases.append(("control_gains", (i, t, x, v, rel_x, rel_v, initial, a2, b2), gains_close))
    return cases


@pytest.mark.parametrize("name", sorted(SPECS))
@settings(max_examples=examples(15), **COMPILING)
@given(data=st.data())
def test_implementations_agree_with_exact_sympy(name, data):
    """One loop over the implementations of the interface (NumPy terms, C of both
    backends) and over its methods, each against exact SymPy at a drawn point."""
    problem = parse_spec(SPECS[name])
    impls = implementations(problem)
    values = draw_params(data, problem)
    if values:   # run-time values of the cost parameters, the same for every implementation
        impls = {k: impl.with_params(**values) for k, impl in impls.items()}
    cases = _exact_cases(data, problem, P.default_cache().derivation(problem), values)
    assert sorted(c[0] for c in cases) == sorted(METHODS)
    for impl_name, impl in impls.items():
        for method, args, check in cases:
            check(getattr(impl, method)(*args), f"{impl_name} {name}.{method}")


# ---------------------------------------------------------------------------
# regeneration is deterministic
# ---------------------------------------------------------------------------


@st.composite
def small_specs(draw):
    m = draw(S.dimensions((1, 2)))
    N = draw(S.swarm_sizes(2, 4))
    dyn = draw(st.sampled_from(("single", "double")))
    inside = draw(st.booleans())
    costs = draw((S.costs_in_class if inside else S.costs_outside_class)(m, N))
    return S.spec_text(dynamics=dyn, costs=costs, R=3.0, d=0.5, alpha=1.0, beta=3.0,
                       tau=1.0 if dyn == "single" else None, t_end=1.0, dt=1e-3)


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


@settings(max_examples=examples(4), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(text=small_specs())
def test_regeneration_is_byte_identical(text):
    note(text)
    with tempfile.TemporaryDirectory() as tmp:
        for backend in ("sympy", "casadi"):
            out = []
            for k in range(2):   # a fresh parse and derivation each time
                folder = Path(tmp) / f"{backend}{k}"
                generate(derive(parse_spec(text)), folder, backend=backend)
                out.append(_files(folder))
            assert out[0].keys() == out[1].keys() and out[0], backend
            for fname in out[0]:
                assert out[0][fname] == out[1][fname], f"{backend}: {fname} differs"


# ---------------------------------------------------------------------------
# C harness against the NumPy reference
# ---------------------------------------------------------------------------

REFERENCE_RUNS = [("paper_single", "euler"), ("paper_double", "euler"),
                  ("paper_double", "implicit-sgn-coupled"), ("nq_single_m2", "euler"),
                  ("nq_double_m1", "implicit-sgn")]


def _reference(run, x0, v0, t_end, integrator):
    p = run.problem
    ref = NumericTerms.of(run.derivation)
    return simulate_reference(ref.phi, ref.potential_grad, x0, v0, t_end, 1e-3, 1, p.gains.alpha,
                              p.gains.beta, p.swarm.R, p.dynamics, integrator=integrator,
                              d=p.swarm.d)


@pytest.mark.parametrize("name, integrator", REFERENCE_RUNS)
@settings(max_examples=examples(2), **COMPILING)
@given(data=st.data())
def test_harness_matches_numpy_reference(name, integrator, data):
    """The compiled controller in the C loop and the lambdified SymPy terms in the
    NumPy loop, same scheme, 0.5 s.  With explicit Euler a sign could only be decided
    differently by the two codes where its argument is within rounding of 0: at exact
    symmetries both compute exact zeros (e.g. a component of every x_i - x_j is 0),
    otherwise the chattering keeps the arguments O(hβκ) away from 0."""
    problem = parse_spec(SPECS[name])
    R, d = problem.swarm.R, problem.swarm.d
    x0 = np.array(data.draw(S.initial_configurations(problem.N, problem.m, R, d), label="x0"))
    v0 = None
    if problem.dynamics == "double" and integrator != "implicit-sgn-coupled":
        v0 = np.array(data.draw(S.initial_velocities(problem.N, problem.m), label="v0"))
    # the reference's dual solver for the coupled sign step (FISTA, up to 2e5 iterations
    # a step) is slow: from moving starts one draw in eight took 440 s for 200 steps
    # (measured), so the coupled comparison starts at rest and runs 0.2 s
    T = 0.2 if integrator == "implicit-sgn-coupled" else 0.5
    run = P.run_case(problem, integrator=integrator, t_end=T, dt=1e-3, x0=x0, v0=v0)
    c, r = run.trajectory, _reference(run, x0, v0, T, integrator)
    assert c.status == r.status, (c.message, r.message)
    assert c.x.shape == r.x.shape
    tol = 1e-9 * (1.0 + float(np.max(np.abs(r.x))))
    assert float(np.max(np.abs(c.x - r.x))) <= tol
    assert float(np.max(np.abs(c.v - r.v))) <= tol * (1.0 + problem.gains.beta)


@pytest.mark.xfail(strict=True, reason="finding: the harness's decoupled implicit-sgn scheme "
                                       "(single integrator) amplifies round-off exponentially")
def test_implicit_sgn_single_is_reproducible_over_one_second():
    """Same start, same scheme, two codes (C harness, NumPy reference) — and, the same
    code with the start moved by 1e-14: both differences grow from 1e-14 to O(0.1)
    within 1 s (about x30 per 0.1 s), while explicit Euler stays at 1e-14."""
    case = P.FINDINGS_BY_KEY["implicit-sgn-single-sensitive"].case
    run = P.run_case(case)
    problem = run.problem
    x0 = np.array(problem.simulation.positions)
    r = _reference(run, x0, None, problem.simulation.t_end, "implicit-sgn")
    c = run.trajectory
    assert c.status == r.status == "ok"
    tol = 1e-9 * (1.0 + float(np.max(np.abs(r.x))))
    assert float(np.max(np.abs(c.x - r.x))) <= tol


def test_euler_is_reproducible_where_implicit_sgn_is_not():
    """The companion of the finding above: the same case with explicit Euler."""
    case = P.FINDINGS_BY_KEY["implicit-sgn-single-sensitive"].case
    run = P.run_case(case, integrator="euler")
    x0 = np.array(run.problem.simulation.positions)
    r = _reference(run, x0, None, run.problem.simulation.t_end, "euler")
    assert float(np.max(np.abs(run.trajectory.x - r.x))) <= 1e-9 * (1 + float(np.max(np.abs(r.x))))


# ---------------------------------------------------------------------------
# invariances
# ---------------------------------------------------------------------------

#: agent-specific costs (through i and one override) in the class, m = 2, N = 4
BASE_COSTS = S.Costs(("x", "y"), 4,
                     (S.Coordinate("{U}**2", (S.Term("i", "sin(t/2)"),)),
                      S.Coordinate("{U}**2", (S.Term("i/2", "1"),))),
                     ((3, (S.Coordinate("{U}**2", (S.Term("2", "exp(-t)"),)),
                           S.Coordinate("{U}**2", (S.Term("-i", "1"),)))),))


def _base_text(dynamics: str, cost_texts=None, shift=None, positions=None, velocities=None):
    return S.spec_text(dynamics=dynamics, costs=BASE_COSTS, R=3.0, d=0.5, alpha=1.0,
                       beta=40.0 if dynamics == "single" else 60.0,
                       tau=1.0 if dynamics == "single" else None, t_end=0.5, dt=1e-3,
                       positions=positions, velocities=velocities,
                       integrator="euler", cost_texts=cost_texts, shift=shift)


def _start(data, dynamics, centre):
    x0 = np.array(data.draw(S.initial_configurations(4, 2, 3.0, 0.5, centre), label="x0"))
    v0 = (np.array(data.draw(S.initial_velocities(4, 2), label="v0"))
          if dynamics == "double" else None)
    return x0, v0


def _agree(a, b, what):
    tol = 1e-9 * (1.0 + float(np.max(np.abs(a))))
    err = float(np.max(np.abs(a - b)))
    assert err <= tol, f"{what}: max difference {err:.3e} > {tol:.3e}"


@pytest.mark.parametrize("dynamics", ["single", "double"])
@settings(max_examples=examples(2), **COMPILING)
@given(perm=st.permutations(range(4)), data=st.data())
def test_agent_numbering_invariance(dynamics, perm, data):
    """New agent k is old agent perm[k] (its cost written out as an override, its
    start moved along): x_new[:, k] = x_old[:, perm[k]]."""
    assume(list(perm) != [0, 1, 2, 3])
    x0, v0 = _start(data, dynamics, BASE_COSTS.xstar0())
    old = P.run_case(_base_text(dynamics), x0=x0, v0=v0)
    pm = [p + 1 for p in perm]
    new_text = _base_text(dynamics, cost_texts=BASE_COSTS.permuted_spec_costs(pm))
    note(new_text)
    new = P.run_case(new_text, x0=x0[list(perm)], v0=None if v0 is None else v0[list(perm)])
    a, b = old.trajectory, new.trajectory
    assert a.status == b.status == "ok", (a.message, b.message)
    _agree(a.x[:, list(perm)], b.x, "positions")
    _agree(a.v[:, list(perm)], b.v, "velocities")
    np.testing.assert_allclose(a.W, b.W, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("dynamics", ["single", "double"])
@settings(max_examples=examples(2), **COMPILING)
@given(shift=st.tuples(st.sampled_from([0.5, -1.25, 2.0, 3.75]),
                       st.sampled_from([-0.5, 1.5, -2.25])), data=st.data())
def test_rigid_translation_invariance(dynamics, shift, data):
    """f_i(x − c, t) and x_i(0) + c: every trajectory moves by c, x* by c."""
    c = np.array(shift)
    x0, v0 = _start(data, dynamics, BASE_COSTS.xstar0())
    base = P.run_case(_base_text(dynamics), x0=x0, v0=v0)
    text = _base_text(dynamics, shift=c)
    note(text)
    moved = P.run_case(text, x0=x0 + c, v0=v0)
    a, b = base.trajectory, moved.trajectory
    assert a.status == b.status == "ok", (a.message, b.message)
    _agree(a.x + c, b.x, "positions")
    _agree(a.v, b.v, "velocities")
    _agree(base.optimal.x + c, moved.optimal.x, "x*")
