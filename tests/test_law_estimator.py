"""Law ``estimator`` / ``estimator-consensus`` (symbolic.law.estimator): the generated C
against the hand-written NumPy oracle (verify.sim.reference_law) and symbolic.numeric,
and the estimator's own properties along a harness run, on costs whose Hessians differ
between agents and vary with x and t (examples/logcosh_estimator.toml).

Tolerances as tests/test_law_reference.py: the trajectories differ by round-off (the
oracle solves with np.linalg.solve, the C by LDL^T), far from a sign flip's 2 beta dt."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from codegen.compiled import CompiledController
from symbolic.derive import derive
from symbolic.law import LawError, make_law
from symbolic.numeric import NumericTerms
from symbolic.spec import parse_spec
from verify.sim.harness.loader import load_harness, simulate
from verify.sim.initial import initial_state
from verify.sim.pipeline import generate_and_build
from verify.sim.reference import simulate_reference

ROOT = Path(__file__).resolve().parents[1]
BASE = (ROOT / "examples/logcosh_estimator.toml").read_text().split("\n[law]")[0]
LAWS = ["estimator", "estimator-consensus", "estimator+boundary-tanh",
        "estimator-consensus+boundary-sat"]


def spec(blocks: str) -> str:
    names = ", ".join(f'"{b}"' for b in blocks.split("+"))
    eps = "epsilon = 0.01\n" if "boundary" in blocks else ""
    return BASE + f"\n[law]\nblocks = [{names}]\n{eps}"


@pytest.fixture(scope="module", params=LAWS)
def law_der(request):
    return derive(parse_spec(spec(request.param)))


def test_harness_and_oracle_agree(law_der, tmp_path):
    p = law_der.problem
    lib = load_harness(generate_and_build(law_der, tmp_path), p.name)
    x0, _ = initial_state(p)
    c = simulate(lib, x0, None, 0.3, 1e-3, 10, "euler")
    terms = NumericTerms(law_der)
    r = simulate_reference(terms.phi, terms.potential_grad, x0, None, 0.3, 1e-3, 10,
                           p.gains.alpha, p.gains.beta, p.swarm.R, p.dynamics,
                           grad=terms.grad, potential=terms.potential, d=p.swarm.d,
                           law=p.law, hessian=terms.hessian)
    assert c.status == r.status == "ok", (c.message, r.message)
    np.testing.assert_allclose(c.x, r.x, rtol=1e-12, atol=1e-9)
    zc, zr = c.extra["law_state"], r.extra["law_state"]
    np.testing.assert_allclose(zc, zr, rtol=1e-12, atol=1e-9)
    # the estimator states sum to 0 over the agents at every record (antisymmetric rates,
    # zeta_i(0) = 0): the estimates' mean is the signals' mean
    assert np.abs(zc.sum(axis=1)).max() < 1e-9
    assert np.abs(zc).max() > 1e-3           # the estimator did move


@settings(max_examples=25, deadline=None)
@given(data=st.data())
def test_c_and_numeric_agree_on_random_points(law_der, data):
    p = law_der.problem
    prog = p.law.program(p.dynamics)
    q, zdim = prog.estimator.dim(p.m), prog.state_dim(p.m, p.N)
    cc, nt = _controllers(law_der)
    fl = st.floats(-3, 3, allow_nan=False)
    i = data.draw(st.integers(1, p.N))
    t = data.draw(st.floats(0, 20))
    x = np.array(data.draw(st.lists(fl, min_size=p.m, max_size=p.m)))
    z = 0.2 * np.array(data.draw(st.lists(fl, min_size=zdim, max_size=zdim)))
    n = data.draw(st.integers(0, p.N - 1))
    rx = np.array(data.draw(st.lists(st.lists(fl, min_size=p.m, max_size=p.m),
                                     min_size=n, max_size=n))).reshape(n, p.m)
    y = nt.estimate(i, t, x, z)
    np.testing.assert_allclose(cc.estimate(i, t, x, z), y, rtol=1e-12, atol=1e-12)
    # neighbours' estimates away from the agent's own by more than round-off (at e = 0
    # the two implementations' sgn may differ by their estimates' last bit)
    off = st.floats(0.01, 0.3).flatmap(lambda a: st.sampled_from([-a, a]))
    est = y + np.array(data.draw(st.lists(off, min_size=n * q, max_size=n * q))).reshape(n, q)
    nb = [j for j in range(1, p.N + 1) if j != i][:n]
    a = nt.control_law(i, t, x, None, z, rx + 0.5, None, [True] * n, 2.0, 5.0, nb=nb, est=est)
    b = cc.control_law(i, t, x, None, z, rx + 0.5, None, [True] * n, 2.0, 5.0, nb=nb, est=est)
    for u, v in zip(a, b):
        np.testing.assert_allclose(v, u, rtol=1e-10, atol=1e-10)


_CC: dict = {}


def _controllers(der):
    key = der.problem.law.label
    if key not in _CC:
        _CC[key] = (CompiledController(der, "sympy"), NumericTerms(der))
    return _CC[key]


def test_estimates_agree_and_track_the_averages(tmp_path):
    """After the estimator's finite-time transient every agent's estimate equals the
    average of the agents' signals (Chen, Cao & Ren 2012), here along a 2 s run."""
    der = derive(parse_spec(spec("estimator")))
    p = der.problem
    lib = load_harness(generate_and_build(der, tmp_path), p.name)
    x0, _ = initial_state(p)
    c = simulate(lib, x0, None, 2.0, 1e-4, 1000, "euler")
    assert c.status == "ok", c.message
    nt = NumericTerms(der)
    k = len(c.t) - 1
    Y = np.array([nt.estimate(i + 1, c.t[k], c.x[k, i], c.extra["law_state"][k, i])
                  for i in range(p.N)])
    assert np.ptp(Y, axis=0).max() < 0.05                 # the estimates agree ...
    mean_x = c.x[k].mean(axis=0)
    np.testing.assert_allclose(Y[:, :p.m].mean(axis=0), mean_x, atol=1e-9)   # exact mean
    assert np.abs(Y[:, :p.m] - mean_x).max() < 0.05       # ... and each is the centre


def test_estimator_laws_refuse_what_they_cannot_run():
    with pytest.raises(LawError, match="single-integrator law"):
        make_law(["estimator"], dynamics="double")
    with pytest.raises(LawError, match="at most one sign placement"):
        make_law(["estimator", "pairwise"])
    with pytest.raises(LawError, match="adaptive"):
        make_law(["estimator", "adaptive"])


def test_the_gain_hypothesis_is_judged_along_the_run():
    """E.H.gain from a run's metrics: numerical when the sampled requirement stays below β
    over the run's second half, refuted when it does not, not established without a run;
    and the refutation makes the tracking conclusion "not established", naming the step."""
    from verify.theory.proofs import estimator as E
    from verify.theory.proofs.claims import NOT_ESTABLISHED, NUMERICAL, REFUTED
    from verify.theory.proofs.status import conclusions, propagate
    p = parse_spec(spec("estimator"))
    base = E._run("E.H.gain", "gain-estimator", "beta > ...")
    run = {"t": list(range(10)), "status": "ok", "estimator_beta_required": 1.0,
           "estimator_beta_required_all": 9.0, "estimator_gain_holds_from": 0.1}
    assert E.run_claim(base, p, run, "").verdict == NUMERICAL
    low = dict(run, estimator_beta_required=p.gains.beta + 1)
    refuted = E.run_claim(base, p, low, "")
    assert refuted.verdict == REFUTED and "violated" in refuted.evidence
    assert E.run_claim(base, p, None, "--no-simulate").verdict == NOT_ESTABLISHED
    chain = [E._claim("E.sum", "s", "", E._odd_rate(p.law, p.dynamics)),
             E._claim("E.dat", "d", "", E._dat_lemma(samples=50)),
             E._claim("E.finite", "f", "", E._comparison()), refuted]
    finite = next(c for c in propagate(tuple(chain)) if c.id == "E.finite")
    assert finite.status.level == "not established" and "E.H.gain" in finite.status.reason
    assert not conclusions(tuple(chain))      # no conclusion claim in this partial chain


def test_the_estimator_steps_hold_where_they_should():
    from verify.theory.proofs import estimator as E
    from verify.theory.proofs.claims import CHECKED, NUMERICAL, PROVED
    law = make_law(["estimator", "boundary-tanh"], epsilon=0.1)
    assert E._odd_rate(law, "single").verdict == PROVED
    assert E._dat_lemma(samples=100).verdict == NUMERICAL
    assert E._comparison().verdict == PROVED
    assert E._track().verdict == CHECKED
    assert E._rond(True).verdict == CHECKED and E._swarm().verdict == CHECKED


def test_a_float_controller_runs_the_estimator_in_the_harness(tmp_path):
    """The single-precision controller (-DNAME_FLOAT, the harness's float shim with the
    neighbours' estimates) follows the double one to float accuracy."""
    der = derive(parse_spec(spec("estimator")))
    p = der.problem
    x0, _ = initial_state(p)
    runs = {}
    for scalar in ("double", "float"):
        lib = load_harness(generate_and_build(der, tmp_path / scalar, scalar=scalar), p.name)
        runs[scalar] = simulate(lib, x0, None, 0.5, 1e-3, 50, "euler")
        assert runs[scalar].status == "ok", runs[scalar].message
    d, f = runs["double"], runs["float"]
    gap = np.abs(d.x - f.x).max()
    assert 0 < gap < 1e-3, gap              # float is not double, and close to it
    zc = f.extra["law_state"]
    assert np.abs(zc.sum(axis=1)).max() < 1e-4    # Σ ζ_i = 0 up to float round-off



DOUBLE = BASE.replace('dynamics = "single"', 'dynamics = "double"').replace("tau = 1.0\n", "")


def test_double_integrator_harness_oracle_and_c_agree(tmp_path):
    """estimator-consensus on a double integrator: the signal q_i (the derivation's
    newton_drive, NAME_drive) at (x_i, v_i); the harness equals the hand-written oracle
    and the C equals symbolic.numeric; the sympy backend prints it, casadi refuses."""
    from codegen.casadi.backend import CodegenError, render
    der = derive(parse_spec(DOUBLE + '\n[law]\nblocks = ["estimator-consensus"]\n'))
    p = der.problem
    lib = load_harness(generate_and_build(der, tmp_path), p.name)
    x0, v0 = initial_state(p)
    c = simulate(lib, x0, v0, 0.3, 1e-3, 10, "euler")
    nt = NumericTerms(der)
    r = simulate_reference(nt.phi, nt.potential_grad, x0, v0, 0.3, 1e-3, 10, p.gains.alpha,
                           p.gains.beta, p.swarm.R, p.dynamics, grad=nt.grad, S=nt.S,
                           potential=nt.potential, d=p.swarm.d, law=p.law,
                           hessian=nt.hessian, drive=nt.drive)
    assert c.status == r.status == "ok", (c.message, r.message)
    np.testing.assert_allclose(c.x, r.x, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(c.v, r.v, rtol=1e-12, atol=1e-9)
    zc = c.extra["law_state"]
    np.testing.assert_allclose(zc, r.extra["law_state"], rtol=1e-12, atol=1e-9)
    assert np.abs(zc.sum(axis=1)).max() < 1e-9 and np.abs(zc).max() > 1e-3
    cc = CompiledController(der, "sympy")
    rng = np.random.default_rng(7)
    q = p.law.program(p.dynamics).estimator.dim(p.m)
    for _ in range(10):
        i, x, v = int(rng.integers(1, p.N + 1)), rng.normal(size=p.m), rng.normal(size=p.m)
        z = 0.1 * rng.normal(size=q)
        y = nt.estimate(i, 1.3, x, z, v)
        np.testing.assert_allclose(cc.estimate(i, 1.3, x, z, v), y, rtol=1e-12, atol=1e-12)
        rows = y + rng.choice([-1, 1], (2, q)) * rng.uniform(0.01, 0.3, (2, q))
        rx, rv = rng.normal(size=(2, p.m)), rng.normal(size=(2, p.m))
        nb = [j for j in range(1, p.N + 1) if j != i][:2]
        for a, b in zip(nt.control_law(i, 1.3, x, v, z, rx, rv, [True, True], 2.0, 5.0,
                                       nb=nb, est=rows),
                        cc.control_law(i, 1.3, x, v, z, rx, rv, [True, True], 2.0, 5.0,
                                       nb=nb, est=rows)):
            np.testing.assert_allclose(b, a, rtol=1e-10, atol=1e-10)
    with pytest.raises(CodegenError, match="use --backend sympy"):
        render(p)
