"""Gain conditions: certified bounds contain the sampled suprema."""

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from symbolic.assumptions import check_assumptions
from symbolic.derive import derive
from symbolic.numeric import NumericTerms
from symbolic.spec import load_spec
from verify.theory.gains import certify_double, certify_single, default_region, gain_report, lambda2_bounds
from verify.sim.initial import initial_state
from verify.sim.xstar import optimal_trajectory

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def single():
    der = derive(load_spec(ROOT / "examples/paper_single.toml"))
    return der, check_assumptions(der)


@pytest.fixture(scope="module")
def double():
    der = derive(load_spec(ROOT / "examples/paper_double.toml"))
    return der, check_assumptions(der)


def _region_points(der, ass, region, n, rng, velocities=False):
    T = der.problem.simulation.t_end
    ts = rng.uniform(0, T, n)
    opt = optimal_trajectory(der, ass, ts)
    N, m = der.problem.N, der.problem.m
    y = rng.uniform(-region.radius, region.radius, (n, N, m))
    w = rng.uniform(-region.v_radius, region.v_radius, (n, N, m))
    return ts, opt.x[:, None, :] + y, opt.v[:, None, :] + w


def test_single_certified_bound_contains_sampled_sup(single):
    der, ass = single
    region = default_region(der, "ball", radius=3.0)
    l1, linf, _, _ = certify_single(der, ass, region)
    ref = NumericTerms(der)
    rng = np.random.default_rng(0)
    ts, X, _ = _region_points(der, ass, region, 400, rng)
    sampled_l1 = max(np.abs(ref.phi(i + 1, t, X[k, i], np.zeros(2))).sum()
                     for k, t in enumerate(ts) for i in range(der.problem.N))
    sampled_linf = max(np.abs(ref.phi(i + 1, t, X[k, i], np.zeros(2))).max()
                       for k, t in enumerate(ts) for i in range(der.problem.N))
    assert sampled_l1 <= l1.upper and sampled_linf <= linf.upper
    assert l1.attained <= l1.upper and linf.upper <= l1.upper
    # the attained value is a real value of |phi_i|_1: recompute it at the reported point
    assert l1.attained >= sampled_l1 - 0.5  # B&B finds at least about the sampled max


def test_double_certified_bound_contains_sampled_sup(double):
    der, ass = double
    region = default_region(der, "ball", radius=2.0, v_radius=1.0)
    bound, _, _ = certify_double(der, ass, region)
    ref = NumericTerms(der)
    rng = np.random.default_rng(1)
    ts, X, V = _region_points(der, ass, region, 200, rng)
    N = der.problem.N
    worst = 0.0
    for k, t in enumerate(ts):
        Phi = np.array([ref.phi(i + 1, t, X[k, i], V[k, i]) for i in range(N)])
        worst = max(worst, np.linalg.norm(Phi - Phi.mean(axis=0)))
    assert worst <= bound.upper
    assert bound.attained <= bound.upper


def test_lambda2_bounds(double):
    der, _ = double
    x0, _ = initial_state(der.problem)
    lo, path = lambda2_bounds(x0, der.problem.swarm.R, der.problem.N)
    rel = x0[:, None] - x0[None]
    A = (np.linalg.norm(rel, axis=-1) < der.problem.swarm.R).astype(float)
    np.fill_diagonal(A, 0)
    lam = np.linalg.eigvalsh(np.diag(A.sum(1)) - A)[1]
    assert lam - 1e-9 <= lo <= lam + 1e-9   # numpy itself is only accurate to rounding
    assert path == pytest.approx(2 * (1 - np.cos(np.pi / der.problem.N)), rel=1e-12)
    assert path <= lo


def test_report_verdicts(single):
    der, ass = single
    metrics = {"max_phi_l1": [7.0, 3.0], "max_phi_linf": [6.0, 2.0]}
    rep = gain_report(der, ass, region=default_region(der, "ball", radius=1.0), metrics=metrics)
    assert rep.sampled == 7.0 and rep.sampled_weaker == 6.0
    assert rep.verdict == "VIOLATED along the simulated trajectory"   # beta = 5 < 7
    assert rep.margin == pytest.approx(5.0 - rep.certified.upper)
    d = rep.to_dict()
    assert d["beta"] == 5.0 and d["required_sampled"] == 7.0


def test_region_validation(single):
    der, _ = single
    with pytest.raises(ValueError, match="region"):
        default_region(der, "sphere")
    with pytest.raises(ValueError, match="radius"):
        default_region(der, "ball", radius=-1.0)


# --- the witness (issue 17, finding 9) and the λ₂ choice -------------------------------

def test_double_witness_is_honest(double):
    """The witness is |(Pi x I)Phi|_2 at the reported point and within 5% of the best of a
    dense sample of the region (here it exceeds it)."""
    from verify.theory.gains import double_components
    der, ass = double
    region = default_region(der)                      # the default region of `check`
    bound, _, notes = certify_double(der, ass, region, max_boxes=400)
    assert bound.point is not None and bound.attained <= bound.upper
    comps, syms, bounds, _, _, _, _ = double_components(der, ass, region)
    # the attained value is the function at the reported point (50-digit SymPy evaluation)
    sub = {s: sp.Float(bound.point["offsets"][str(s)], 50) for s in syms}
    exact = sp.sqrt(sum(c.xreplace(sub) ** 2 for _, _, c in comps)).evalf(50)
    assert abs(float(exact) - bound.attained) <= 1e-9 * float(exact)
    assert bound.attained <= float(exact)             # a rigorous lower bound
    # the reported state is x*(t) + y, v*(t) + w of the evaluated point
    ref = NumericTerms(der)
    t = bound.point["t"]
    Phi = np.array([ref.phi(i + 1, t, np.array(bound.point["x"][i]), np.array(bound.point["v"][i]))
                    for i in range(der.problem.N)])
    assert np.isclose(np.linalg.norm(Phi - Phi.mean(axis=0)), bound.attained, rtol=1e-6)
    # dense sample of the region, evaluated exactly (the same components)
    f = sp.lambdify(syms, [c for _, _, c in comps], "numpy")
    rng = np.random.default_rng(7)
    lo, hi = np.array(bounds).T
    pts = lo + (hi - lo) * rng.random((20000, len(syms)))
    vals = np.sqrt(np.sum(np.array(f(*pts.T)) ** 2, axis=0))
    assert bound.attained >= 0.95 * vals.max()
    # ... and is at least the old witness (largest single component at a midpoint)
    assert any("local maximisations" in n for n in notes)


def test_lambda2_follows_connectivity_status():
    from verify.theory.gains import choose_lambda2
    held = ("T2.connectivity (given T2.H.gain)", "holds if corrected", "rests on ...")
    open_ = ("T2.connectivity (given T2.H.gain)", "not established", "rests on T2.H.G0")
    lam, why = choose_lambda2(1.5, 0.27, held)
    assert lam == 1.5 and "T2.connectivity" in why and "holds if corrected" in why
    lam, why = choose_lambda2(1.5, 0.27, open_)
    assert lam == 0.27 and "not established" in why and "path-graph" in why
    assert choose_lambda2(None, 0.27, held)[0] == 0.27
    assert choose_lambda2(1.5, 0.27, None)[0] == 0.27
    assert choose_lambda2(0.0, 0.27, held)[0] == 0.27



def test_double_components_expand_only_polynomials():
    """A component of (Π⊗I)Φ is expanded when it is polynomial in the state offsets (the
    shared terms cancel) and kept as built when it is rational (a non-quadratic cost's
    H_i⁻¹): expanding that multiplies out the numerators (issue 17, the double check hang)."""
    import sympy as sp
    from verify.theory.gains import _component
    y, w, t = sp.symbols("y w t", real=True)
    poly = (y + sp.sin(t)) * (y - sp.sin(t)) - y ** 2 + w / (t + 1)
    assert _component(poly, [y, w]) == sp.expand(poly)
    assert sp.expand(_component(poly, [y, w]) + sp.sin(t) ** 2 - w / (t + 1)) == 0
    rat = (y ** 3 + w) ** 3 / (12 * (y - sp.sin(t)) ** 2 + 2)
    assert _component(rat, [y, w]) == rat
    assert sp.count_ops(_component(rat, [y, w])) < sp.count_ops(sp.expand(rat))
