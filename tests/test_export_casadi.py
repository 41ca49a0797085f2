"""``tvswarm export --to casadi`` (codegen.casadi_export, issue 30): agent i's control as
a CasADi Function printed from the LawProgram.

* every law the blocks compose to, on both dynamics, agrees with the NumPy law
  (symbolic.numeric, which lambdifies the same program over the SymPy derivation);
* the saved ``.casadi`` Function and the compiled ``libNAME_control.so`` (loaded with
  ``casadi.external``) agree with the generated C bound by CompiledController (casadi
  backend: the same φ_i) to 1e-12 relative, on inputs drawn from the project's
  Hypothesis strategies (positions from ``initial_configurations``, velocities from
  ``initial_velocities``);
* CasADi differentiates the loaded Function: ∂u/∂x against central differences, with
  a boundary layer and, away from the sign switches, with sgn;
* what the target cannot print is refused, naming the law.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from codegen import ExportError
from codegen.casadi_export import export_casadi, param_sizes
from codegen.casadi_export.function import control_function
from codegen.compiled import CompiledController
from symbolic.derive import derive
from symbolic.law import every_law
from symbolic.law.program import LawProgram
from symbolic.numeric import NumericTerms
from symbolic.spec import load_spec, parse_spec
from verify.testing.strategies import initial_configurations, initial_velocities

ROOT = Path(__file__).resolve().parents[1]
BASES = {d: load_spec(ROOT / f"examples/paper_{d}.toml") for d in ("single", "double")}


def close(a, b, rel=1e-12):
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= rel * np.maximum(1.0, np.abs(b))))


def call_args(problem, ctl_params, i, t, x, v, z, rel_x, rel_v, initial, nb, alpha, beta):
    """The Function's named inputs: neighbour rows padded to N - 1, the run-time
    parameters as ``ctl_params`` (a NAME_params) holds them, alpha and beta given."""
    N, m = problem.N, problem.m
    n = len(initial)
    pad = N - 1 - n
    sizes = param_sizes(problem)
    kw = {f: (np.array(getattr(ctl_params, f)[:]) if k > 1 else getattr(ctl_params, f))
          for f, k in sizes.items()}
    kw.update(alpha=alpha, beta=beta)
    rows = (lambda a: np.vstack([np.reshape(a, (n, m)), np.zeros((pad, m))]))
    return dict(i=i, t=t, x=x, v=np.zeros(m) if v is None else v, z=z, n=n,
                ids=np.r_[nb, np.zeros(pad)], rel_x=rows(rel_x), rel_v=rows(rel_v),
                initial=np.r_[np.asarray(initial, float), np.zeros(pad)], **kw)


def _law_problem(dynamics, law):
    return dataclasses.replace(BASES[dynamics], law=law)


@pytest.mark.parametrize("dynamics", ["single", "double"])
def test_every_law_agrees_with_the_numpy_law(dynamics):
    rng = np.random.default_rng(30)
    laws = every_law(dynamics)
    assert len(laws) >= (30 if dynamics == "single" else 12)      # the registry, not a list
    for law in laws:
        p = _law_problem(dynamics, law)
        est = law.program(dynamics).estimator
        if est is not None and est.velocity:    # not printed by this target yet: refused
            with pytest.raises(ExportError, match="double integrator's estimator"):
                control_function(p)
            continue
        f = control_function(p)
        ref = NumericTerms(derive(p))
        N, m = p.N, p.m
        for _ in range(3):
            i = int(rng.integers(1, N + 1))
            n = int(rng.integers(0, N))
            nb = [int(j) for j in rng.choice([j for j in range(1, N + 1) if j != i], n,
                                             replace=False)]
            x, v = rng.uniform(-2, 2, m), rng.uniform(-1, 1, m)
            rx, rv = rng.uniform(-2, 2, (n, m)) + 0.3, rng.uniform(-1, 1, (n, m))
            ini = [bool(b) for b in rng.integers(0, 2, n)]
            z = ref.state_init(i, x) + rng.uniform(0.1, 1.0, law.state_dim(m, N))
            vv = v if p.kernel_dynamics == "double" else None
            extra, rows = {}, None
            if est is not None:    # the neighbours' estimates, off the agent's own
                q = est.dim(m)
                rows = ref.estimate(i, 0.7, x, z) + rng.choice([-1, 1], (n, q)) * \
                    rng.uniform(0.01, 0.3, (n, q))
                extra = {"est": np.vstack([rows, np.zeros((N - 1 - n, q))])}
            u, dz = ref.control_law(i, 0.7, x, vv, z, rx, rv, ini, 1.5, 2.5, nb,
                                    **({"est": rows} if est is not None else {}))
            prm = {"R": p.swarm.R, "d": p.swarm.d, "tau": p.gains.tau, "alpha": 1.5, "beta": 2.5,
                   "epsilon": law.epsilon, "gamma": law.gamma}
            out = f(**call_args(p, _Params(prm), i, 0.7, x, v, z, rx, rv, ini, nb, 1.5, 2.5),
                    **extra)
            assert close(out["u"], u, 1e-11), (law.label, np.array(out["u"]).ravel(), u)
            assert close(out["dz"], dz, 1e-11), (law.label, np.array(out["dz"]).ravel(), dz)


class _Params:
    """A stand-in NAME_params of the spec's values (for the NumPy comparison)."""

    def __init__(self, values):
        self.__dict__.update(values)


#: laws compiled for the differential test (each: the C controller and the .so)
COMPILED = [("single", ()), ("double", ("boundary-tanh", "adaptive")),
            ("single", ("pairwise", "boundary-sat", "adaptive", "weighted")),
            ("single", ("extension", "adaptive"))]


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    out = {}
    root = tmp_path_factory.mktemp("casadi_export")
    specs = {f"{d}:{'+'.join(b) or 'paper'}": _law_problem(d, _make(d, b)) for d, b in COMPILED}
    specs["weighted_params"] = load_spec(ROOT / "examples/weighted_params.toml")
    for key, p in specs.items():
        d = root / key.replace(":", "_").replace("+", "_")
        paths = export_casadi(p, d)
        ctl = CompiledController(derive(p), "casadi", build_dir=root / "build")
        out[key] = (p, ctl, ca.Function.load(str(paths[0])),
                    ca.external(f"{p.name}_control", str(paths[-1])))
    return out


def _make(dynamics, blocks):
    from symbolic.law import make_law
    return make_law(list(blocks) or ["paper"], dynamics=dynamics)


@st.composite
def controller_inputs(draw, p):
    """Agent i, t, its state, its neighbours' rows within R (from a configuration of
    ``initial_configurations``), initial flags, the gains and a law state."""
    N, m = p.N, p.m
    X = np.array(draw(initial_configurations(N, m, p.swarm.R, p.swarm.d)))
    V = np.array(draw(initial_velocities(N, m)))
    i = draw(st.integers(1, N))
    r = np.linalg.norm(X[i - 1] - X, axis=1)
    nb = [j + 1 for j in range(N) if j != i - 1 and r[j] < p.swarm.R]
    ini = [draw(st.booleans()) for _ in nb]
    t = draw(st.floats(0.0, 10.0))
    gains = (draw(st.floats(0.1, 5.0)), draw(st.floats(0.1, 5.0)))
    zoff = draw(st.lists(st.floats(0.1, 1.0), min_size=p.law.state_dim(m, N),
                         max_size=p.law.state_dim(m, N)))
    return i, t, X, V, nb, ini, gains, np.array(zoff)


@pytest.mark.parametrize("key", [f"{d}:{'+'.join(b) or 'paper'}" for d, b in COMPILED]
                         + ["weighted_params"])
def test_function_and_library_agree_with_the_compiled_controller(compiled, key):
    p, ctl, fn, ext = compiled[key]

    @settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
    @given(controller_inputs(p))
    def check(case):
        i, t, X, V, nb, ini, (alpha, beta), zoff = case
        x, v = X[i - 1], V[i - 1]
        rx, rv = X[i - 1] - X[[j - 1 for j in nb]], V[i - 1] - V[[j - 1 for j in nb]]
        z = ctl.state_init(i, x) + zoff
        vv = v if p.kernel_dynamics == "double" else None
        u, dz = ctl.control_law(i, t, x, vv, z, rx, rv, ini, alpha, beta, nb=nb)
        kw = call_args(p, ctl.params, i, t, x, v, z, rx, rv, ini, nb, alpha, beta)
        for impl in (fn, ext):
            out = impl(**kw)
            assert close(out["u"], u), (impl, np.array(out["u"]).ravel(), u)
            assert close(out["dz"], dz), (impl, np.array(out["dz"]).ravel(), dz)
    check()


def _jacobian_check(p, ctl, fn, kw, m):
    X = ca.MX.sym("x", m)
    J = ca.Function("J", [X], [ca.jacobian(fn(**{**kw, "x": X})["u"], X)])
    x0 = np.asarray(kw["x"], float)
    Jad = np.array(J(x0))
    h = 1e-6
    Jfd = np.column_stack([(np.array(fn(**{**kw, "x": x0 + h * e})["u"]).ravel()
                            - np.array(fn(**{**kw, "x": x0 - h * e})["u"]).ravel()) / (2 * h)
                           for e in np.eye(m)])
    assert np.all(np.abs(Jad - Jfd) <= 1e-6 * (1 + np.abs(Jad))), (Jad, Jfd)
    assert np.any(np.abs(Jad) > 1e-3)          # the check sees a real derivative


@pytest.mark.parametrize("key", ["double:boundary-tanh+adaptive", "single:paper"])
def test_casadi_differentiates_the_saved_function(compiled, key):
    """∂u_i/∂x_i by CasADi's AD of the loaded .casadi Function, against central
    differences: with the boundary layer anywhere, with sgn where no sgn argument is
    within 1e-3 of a switch (the difference step is 1e-6)."""
    p, ctl, fn, _ = compiled[key]
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 5:
        i, m, N = 2, p.m, p.N
        x = rng.uniform(-1, 1, m)
        rx, rv = rng.uniform(0.8, 1.5, (2, m)) * rng.choice([-1, 1], (2, m)), rng.uniform(-1, 1, (2, m))
        s = ctl.potential_grad(rx[0], True) + ctl.potential_grad(rx[1], False)
        if p.law.smoothing is None and np.min(np.abs(s)) < 1e-3:
            continue
        z = ctl.state_init(i, x) + 0.5
        kw = call_args(p, ctl.params, i, 0.3, x, rng.uniform(-1, 1, m), z, rx, rv,
                       [True, False], [1, 3], 1.5, 2.5)
        _jacobian_check(p, ctl, fn, kw, m)
        checked += 1


def test_a_program_field_the_target_does_not_print_is_refused_naming_the_law():
    from codegen.casadi_export import function as cf
    Extended = dataclasses.make_dataclass("Extended", [("observer", object, None)],
                                          bases=(LawProgram,), frozen=True)
    p = BASES["single"]
    prog = p.law.program("single")
    ext = Extended(**{f.name: getattr(prog, f.name) for f in dataclasses.fields(prog)},
                   observer="luenberger")
    with pytest.raises(ExportError, match=r"law \[paper\].*'observer'"):
        cf._refuse_unprinted(ext, p)
    cf._refuse_unprinted(prog, p)                      # the printed fields pass


def test_float_is_refused_and_a_clashing_parameter_named(tmp_path):
    with pytest.raises(ExportError, match="double precision"):
        export_casadi(BASES["single"], tmp_path, scalar="float")
    text = (ROOT / "examples/paper_single.toml").read_text().replace(
        'cost = "(rx - i*sin(0.2*t))**2', 'cost = "n*(rx - i*sin(0.2*t))**2') + \
        "\n[parameters]\nn = 1.0\n"
    with pytest.raises(ExportError, match="parameters: n would shadow"):
        control_function(parse_spec(text))
