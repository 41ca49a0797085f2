"""Run-time parameters (issue 13, items 1 and 5): the ``[parameters]`` table of a spec,
``NAME_params`` / ``NAME_params_default`` in the generated C of both backends, the
control taking ``const NAME_params *``, the Python binding's ``with_params`` and the
harness's ``params``."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from codegen.compiled import CompiledController
from symbolic.derive import derive, parameter_values, substitute_parameters
from symbolic.numeric import NumericTerms
from symbolic.parameters import UnusedParameterWarning
from symbolic.spec import SpecError, dump_spec, load_spec, parse_spec
from verify.cli import main

ROOT = Path(__file__).resolve().parents[1]
WEIGHTED = ROOT / "examples" / "weighted_params.toml"

BASE = """name = "pp"
dynamics = "single"
agents = 3
state = ["px", "py"]
cost = "w*(px - c*t)**2 + (py - i)**2"
[gains]
alpha = 1.0
beta = 5.0
tau = 1.0
[swarm]
radius = 5.0
spacing = 1.0
"""


def spec(parameters: str, base: str = BASE) -> str:
    return base + "[parameters]\n" + parameters + "\n"


# ---------------------------------------------------------------------------
# the spec
# ---------------------------------------------------------------------------


def test_parameters_parse_and_round_trip():
    p = parse_spec(spec('w = {value = [1.0, 2.0, 0.5], min = 0.5, max = 4}\nc = 2.0'))
    w, c = p.parameters
    assert (w.name, w.value, w.min, w.max, w.per_agent) == ("w", (1.0, 2.0, 0.5), 0.5, 4.0, True)
    assert (c.name, c.value, c.min, c.max, c.per_agent) == ("c", 2.0, None, None, False)
    assert parse_spec(dump_spec(p)) == p
    q = parse_spec(spec('w = {value = 3.0, max = 4}\nc = [1, 2, 3]'))
    assert q.parameters[0].min is None and q.parameters[1].value == (1.0, 2.0, 3.0)
    assert parse_spec(dump_spec(q)) == q


@pytest.mark.parametrize("text, key", [
    ("px = 1.0", "parameters.px"),                      # a state name
    ("v_px = 1.0", "parameters.v_px"),                  # a velocity name
    ("t = 1.0", "parameters.t"),
    ("i = 1.0", "parameters.i"),
    ("r = 1.0", "parameters.r"),
    ("d = 1.0", "parameters.d"),
    ("R = 1.0", "parameters.R"),
    ("beta = 1.0", "parameters.beta"),                  # a gain
    ("tau = 1.0", "parameters.tau"),
    ("sin = 1.0", "parameters.sin"),                    # a function
    ("pi = 1.0", "parameters.pi"),                      # a constant
    ("double = 1.0", "parameters.double"),              # a C keyword
    ("w = [1.0, 2.0]", "parameters.w"),                 # 2 entries for 3 agents
    ("w = inf", "parameters.w"),
    ("w = nan", "parameters.w"),
    ("w = [1.0, nan, 2.0]", "parameters.w[1]"),
    ('w = "2"', "parameters.w"),
    ("w = {value = 1.0, min = 3, max = 2}", "parameters.w"),
    ("w = {value = 5.0, min = 0.5, max = 4}", "parameters.w.value"),
    ("w = {value = [1.0, 0.1, 2.0], min = 0.5}", "parameters.w.value[1]"),
    ("w = {min = 0.5}", "parameters.w.value"),
    ("w = {value = 1.0, low = 0.5}", "parameters.w.low"),
])
def test_bad_parameters_name_the_key(text, key, tmp_path):
    with pytest.raises(SpecError) as err:
        parse_spec(spec(text + ("\nc = 1.0" if not text.startswith("c ") else "")))
    assert err.value.key == key, str(err.value)
    f = tmp_path / "bad.toml"
    f.write_text(spec(text + "\nc = 1.0"))
    assert main(["codegen", str(f), "-o", str(tmp_path / "out")]) == 2


def test_cost_names_undeclared_parameter_is_an_error():
    with pytest.raises(SpecError, match="cost"):
        parse_spec(BASE)             # w and c are not declared


def test_unused_parameter_is_a_warning(tmp_path, capsys):
    text = spec("w = 1.0\nc = 1.0\nk = 2.0")
    with pytest.warns(UnusedParameterWarning, match="parameters.k"):
        p = parse_spec(text)
    assert [q.name for q in p.parameters] == ["w", "c", "k"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnusedParameterWarning)
        parse_spec(spec("w = 1.0\nc = 1.0"))    # all used: no warning
    f = tmp_path / "unused.toml"
    f.write_text(text)
    assert main(["codegen", str(f), "-o", str(tmp_path / "out")]) == 0
    assert "warning: parameters.k" in capsys.readouterr().err


def test_parameters_stay_symbols_in_the_derivation():
    p = parse_spec(spec("w = [1.0, 2.0, 3.0]\nc = 0.5"))
    der = derive(p)
    w, c = der.symbols.params
    for a in der.agents:
        assert {w, c} <= a.grad.free_symbols
    sub = substitute_parameters(der)
    for a in sub.agents:
        assert not (set(der.symbols.params) & a.grad.free_symbols)
    assert parameter_values(p, der.symbols, 2)[w] == 2


# ---------------------------------------------------------------------------
# the generated C (both backends, strict flags: CompiledController compiles with them)
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def weighted():
    return derive(load_spec(WEIGHTED))


@pytest.fixture(scope="module", params=["sympy", "casadi"])
def controller(request, weighted):
    return CompiledController(weighted, request.param)


def test_params_default_equals_the_spec(controller):
    p = controller.problem
    d = controller.params_default()
    assert (d.alpha, d.beta, d.tau, d.R, d.d) == (p.gains.alpha, p.gains.beta, p.gains.tau,
                                                  p.swarm.R, p.swarm.d)
    w, omega = p.parameters
    assert list(d.w) == list(w.value) and d.omega == omega.value


def test_cost_parameters_at_run_time(controller, weighted):
    """grad f_i = w_i * (...): doubling w_i doubles the gradient; every value agrees with
    the SymPy derivation evaluated at the same parameter values."""
    t, x = 1.3, [0.4, -0.7]
    w = np.array(weighted.problem.parameters[0].value)
    other = controller.with_params(w=2 * w, omega=0.3)
    ref = NumericTerms(weighted).with_params(w=2 * w, omega=0.3)
    for i in range(1, weighted.problem.N + 1):
        g1 = controller.with_params(omega=0.3).grad(i, t, x)
        g2 = other.grad(i, t, x)
        assert np.allclose(g2, 2 * g1, rtol=1e-15, atol=0)
        assert np.allclose(g2, ref.grad(i, t, x), rtol=1e-13, atol=1e-13)
        assert np.allclose(other.phi(i, t, x), ref.phi(i, t, x), rtol=1e-13, atol=1e-13)
    assert np.array_equal(controller.grad(1, t, x), controller.with_params().grad(1, t, x))


def test_beta_at_run_time_moves_u_by_minus_beta_sgn_s(controller):
    """Eq. (usingleswarm): u = -alpha s - beta sgn(s) + phi, so changing beta in
    NAME_params changes NAME_control by exactly -(beta' - beta) sgn(s)."""
    t, x = 0.7, [0.2, -1.0]
    rel_x, initial = [[1.0, 0.5], [-2.0, 0.3]], [True, False]
    s = sum(controller.potential_grad(r, b) for r, b in zip(rel_x, initial))
    assert np.all(s != 0)
    u0 = controller.control(2, t, x, None, rel_x, None, initial)
    for beta in (0.0, 3.0, 12.5):
        u = controller.with_params(beta=beta).control(2, t, x, None, rel_x, None, initial)
        assert np.allclose(u - u0, -(beta - 5.0) * np.sign(s), rtol=0, atol=1e-13)


def test_tau_at_run_time(controller):
    """phi_i = -H_i^{-1}(tau grad f_i + d grad f_i/dt): linear in tau."""
    t, x = 2.0, [1.0, 0.5]
    g = controller.grad(3, t, x)
    H = controller.hessian(3, t, x)
    p1 = controller.phi(3, t, x)
    p2 = controller.with_params(tau=2.5).phi(3, t, x)
    assert np.allclose(p2 - p1, -1.5 * np.linalg.solve(H, g), rtol=1e-13, atol=1e-13)


def test_with_params_validates(controller):
    with pytest.raises(ValueError, match="w: expected 6 values"):
        controller.with_params(w=[1.0, 2.0])
    with pytest.raises(ValueError, match="gamma: not a field"):
        controller.with_params(gamma=1.0)
    with pytest.raises(ValueError, match="beta: expected a number"):
        controller.with_params(beta="3")


def test_batched_form_equals_the_pointwise_calls(controller):
    rng = np.random.default_rng(1)
    X = rng.uniform(-2, 2, (controller.N, controller.m))
    P = controller.phi_batch(0.9, X)
    for i in range(1, controller.N + 1):
        assert np.array_equal(P[i - 1], controller.phi(i, 0.9, X[i - 1]))
    U = controller.control_batch(0.9, X)
    R = controller.problem.swarm.R
    for i in range(1, controller.N + 1):
        rel = [X[i - 1] - X[j] for j in range(controller.N)
               if j != i - 1 and np.linalg.norm(X[i - 1] - X[j]) < R]
        u = controller.control(i, 0.9, X[i - 1], None, rel or None, None, [True] * len(rel))
        assert np.array_equal(U[i - 1], u)


def test_compiled_in_form_agrees_with_the_run_time_form():
    der = derive(load_spec(ROOT / "examples" / "paper_double.toml"))
    rt = CompiledController(der, "sympy")
    ci = CompiledController(der, "sympy", constants="compiled")
    assert rt.runtime and not ci.runtime
    rng = np.random.default_rng(0)
    for _ in range(5):
        i, t = int(rng.integers(1, der.problem.N + 1)), float(rng.uniform(0, 5))
        x, v = rng.uniform(-2, 2, 2), rng.uniform(-1, 1, 2)
        rel_x, rel_v = rng.uniform(-2, 2, (3, 2)), rng.uniform(-1, 1, (3, 2))
        for a, b in ((rt.phi(i, t, x, v), ci.phi(i, t, x, v)),
                     (rt.control(i, t, x, v, rel_x, rel_v, [1, 0, 1]),
                      ci.control(i, t, x, v, rel_x, rel_v, [1, 0, 1]))):
            assert np.allclose(a, b, rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------------------
# the harness
# ---------------------------------------------------------------------------


def test_harness_takes_the_params_struct(tmp_path, weighted):
    from verify.sim.harness.loader import load_harness, simulate
    from verify.sim.pipeline import generate_and_build
    so = generate_and_build(weighted, tmp_path)
    h = load_harness(so, weighted.problem.name)
    ctl = CompiledController(weighted, "sympy")
    x0 = np.array([[0.0, 0.0], [0.6, 0.0], [1.2, 0.0], [0.0, 0.6], [0.6, 0.6], [1.2, 0.6]])
    base = simulate(h, x0, None, 0.05, 1e-3)
    same = simulate(h, x0, None, 0.05, 1e-3, params=ctl.params)
    assert np.array_equal(base.x, same.x)           # the defaults, bit for bit
    tuned = simulate(h, x0, None, 0.05, 1e-3, params=ctl.with_params(beta=1.0).params)
    gains = simulate(h, x0, None, 0.05, 1e-3, beta=1.0)   # the same via run-time gains
    assert np.array_equal(tuned.x, gains.x)
    assert not np.array_equal(tuned.x, base.x)
    heavy = simulate(h, x0, None, 0.05, 1e-3, params=ctl.with_params(w=[4.0] * 6).params)
    assert not np.array_equal(heavy.x, base.x) and np.all(np.isfinite(heavy.x))
    with pytest.raises(ValueError, match="not both"):
        simulate(h, x0, None, 0.05, 1e-3, params=ctl.params, beta=2.0)
    assert math.isfinite(float(base.x[-1, 0, 0]))


def test_harness_flies_per_pair_spacings_as_the_numpy_reference(tmp_path):
    """A formation spec (per-pair d_ij, double d[N * N] in NAME_params): the C harness
    (NAME_pair_spacing per neighbour row) and the NumPy reference with each pair's own
    d_ij (verify.sim.pair_terms) agree step for step, and W uses V(R; d_ij) per pair."""
    from verify.sim.harness.loader import load_harness, simulate
    from verify.sim.initial import initial_state
    from verify.sim.pair_terms import simulate_pairs_reference
    from verify.sim.pipeline import generate_and_build
    der = derive(load_spec(ROOT / "examples" / "hexagon_single.toml"))
    p = der.problem
    assert not p.swarm.uniform
    so = generate_and_build(der, tmp_path)
    h = load_harness(so, p.name)
    ctl = CompiledController(der, "sympy")
    table = np.array(p.swarm.spacing_matrix(p.N)).ravel()
    assert list(ctl.params.d) == list(table)
    x0, _ = initial_state(p)
    # off the formation: at r = d_ij exactly V'(r) = 0 and sgn(s_i) is decided by rounding
    x0 = x0 + np.random.default_rng(5).uniform(-0.08, 0.08, x0.shape)
    c = simulate(h, x0, None, 0.2, 1e-3, record_every=10)
    ref = simulate_pairs_reference(der, x0, t_end=0.2, dt=1e-3, record_every=10)
    assert c.x.shape == ref.x.shape
    assert np.max(np.abs(c.x - ref.x)) <= 1e-12 * (1 + np.max(np.abs(ref.x)))
    assert np.allclose(c.W, ref.W, rtol=1e-10, atol=1e-12)


def test_cli_constants_compiled_is_the_former_api(tmp_path, need_golden_casadi):
    """``tvswarm codegen --constants compiled`` writes the compiled-in form, byte for
    byte the committed generated/paper_single/<backend>-compiled/ (the golden files of
    before run-time parameters); the default writes the run-time form."""
    for backend in ("sympy", "casadi"):
        out = tmp_path / backend
        assert main(["codegen", str(ROOT / "examples/paper_single.toml"), "-o", str(out),
                     "--backend", backend, "--constants", "compiled"]) == 0
        gold = ROOT / "generated" / "paper_single" / f"{backend}-compiled"
        if backend == "casadi":
            need_golden_casadi(gold)
        for f in gold.iterdir():
            assert (out / f.name).read_bytes() == f.read_bytes(), f.name
        rt = tmp_path / f"{backend}-rt"
        assert main(["codegen", str(ROOT / "examples/paper_single.toml"), "-o", str(rt),
                     "--backend", backend]) == 0
        assert "paper_single_params_default" in (rt / "paper_single.h").read_text()
        assert "paper_single_params" not in (out / "paper_single.h").read_text()


def test_harness_builds_and_runs_the_compiled_in_form(tmp_path):
    """sim.c against a compiled-in controller (no NAME_params): the same run as the
    run-time form to rounding; params= is refused there."""
    from verify.sim.harness.build import STRICT_CFLAGS, build_harness
    from verify.sim.harness.loader import load_harness, simulate
    from verify.sim.pipeline import generate_and_build
    der = derive(load_spec(ROOT / "examples" / "paper_single.toml"))
    gold = ROOT / "generated" / "paper_single" / "sympy-compiled"
    ci = load_harness(build_harness(gold, "paper_single", tmp_path / "ci", cflags=STRICT_CFLAGS),
                      "paper_single")
    rt = load_harness(generate_and_build(der, tmp_path / "rt"), "paper_single")
    x0 = np.array([[0.0, 0.0], [0.7, 0.1], [1.4, -0.2], [0.1, 0.8], [0.9, 0.9], [1.6, 0.6]])
    a = simulate(ci, x0, None, 0.05, 1e-3)
    b = simulate(rt, x0, None, 0.05, 1e-3)
    assert np.allclose(a.x, b.x, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="compiled in"):
        simulate(ci, x0, None, 0.05, 1e-3, params=CompiledController(der, "sympy").params)


def test_weighted_law_with_run_time_weights():
    """law weighted (u_i = phi_i + A_i^{-1}(swarm terms)) on a cost whose constant Hessian
    holds a per-agent weight: the derivation checks A_i at the spec's values; the C uses
    the run-time weights, as NumericTerms at the same values."""
    p = parse_spec(spec("w = {value = [1.0, 2.0, 3.0], min = 0.5, max = 4}\nc = 0.5",
                        BASE.replace('cost = "w*(px - c*t)**2 + (py - i)**2"',
                                     'cost = "w*((px - c*t)**2 + (py - i)**2)"'))
                   + '[law]\nblocks = ["pairwise", "weighted"]\n')
    der = derive(p)
    assert np.array_equal(np.array(der.weights[1], dtype=float), 4 * np.eye(2))  # 2 w_2
    args = (2, 0.5, [0.1, 0.2], None, [[1.0, 0.3], [-0.4, 0.9]], None, [True, False])
    for backend in ("sympy", "casadi"):
        c = CompiledController(der, backend)
        for values in ({}, {"w": [1.0, 4.0, 3.0], "c": -1.0}):
            want = NumericTerms(der).with_params(**values).control(*args)
            got = (c.with_params(**values) if values else c).control(*args)
            assert np.allclose(got, want, rtol=1e-12, atol=1e-12), (backend, values)


def test_out_of_range_agent_is_nan_in_the_run_time_form(controller):
    """i outside 1..N: every output NaN, also where the run-time form reads per-agent
    parameters (w[i-1]) or d_ij (NAME_pair_spacing is NaN there); never a read out of
    bounds (tests/test_sanitizers.py runs such calls under ASan)."""
    u = controller.unchecked
    x, rel = [0.1, 0.2], [[1.0, 0.5]]
    for i in (0, 7, -3):
        assert np.all(np.isnan(u.grad(i, 0.5, x)))
        assert np.all(np.isnan(u.phi(i, 0.5, x)))
        assert np.all(np.isnan(u.control(i, 0.5, x, None, rel, None, [True])))
