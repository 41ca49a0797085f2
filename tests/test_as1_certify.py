"""Issue 27, items 4 and 7 (part): Assumption as1 (each f_i strongly convex, one modulus
for all x, t) and x*-exists certified on non-quadratic costs where they hold, and never
where they do not.

The costs are our own (not the audit's): e^x + x², e^{a+b} + a² + b² (a rank-one
Hessian term unbounded off the diagonal), softplus of a time-varying argument (SymPy
writes its second derivative in a nested form) plus a quadratic, sums strongly convex
only jointly ((a − b)² or (a − b)⁴ plus softplus terms plus a small quadratic), and a
cost whose modulus 0.01 needs softplus'' ≤ 1/4 tightly.  Timings are measured with a
generous wall (60 s) so that the test fails only when the certificate is lost outright.
"""

from __future__ import annotations

import math
import random
import time

import numpy as np
import pytest
import sympy as sp

from common import spec_text
from symbolic.assumptions import check_assumptions
from symbolic.convexity import uniform_modulus
from symbolic.derive import derive
from symbolic.intervals import compile_interval
from symbolic.spec import parse_spec

WALL = 60.0

X, AB = ("x",), ("a", "b")

#: (state, cost, smallest modulus the certificate must give): as1 holds for all x, t
HOLDS = {
    "exp_plus_square": (X, "exp(x - i) + x**2", 2.0),
    "exp_rank_one": (AB, "exp(a + b - i*sin(t)) + a**2 + b**2", 2.0),
    "exp_three": (AB, "exp(a) + exp(-b) + exp(a - b) + 0.1*(a**2 + b**2)", 0.2),
    "softplus_time_varying": (AB, "log(1 + exp(a - i*sin(t))) + log(1 + exp(b - i)) "
                                  "+ 0.5*(a**2 + b**2)", 1.0),
    "softplus_coupled": (AB, "log(1 + exp(a + b - sin(t))) + 0.5*(a**2 + b**2) + 0.1*a*b",
                         0.9),
    "joint_difference": (AB, "(a - b)**2 + log(1 + exp(a + b - sin(t))) + log(1 + exp(b)) "
                             "+ 0.01*(a**2 + b**2)", 0.02),
    "joint_ill_conditioned": (AB, "(a - 2*b)**2 + log(1 + exp(a)) + log(1 + exp(b - i)) "
                                  "+ 0.05*(a**2 + b**2)", 0.1),
    "joint_quartic": (AB, "(a - b)**4 + log(1 + exp(a - b)) + 0.1*(a + b)**2 + 0.1*a**2",
                      0.02),
    "log_sum_exp": (AB, "log(exp(a) + exp(b - i)) + 0.5*(a**2 + b**2)", 1.0),
    "pseudo_huber": (X, "sqrt(1 + (x - i)**2) + x**2", 2.0),
    # H = 0.26 - softplus''(x) >= 0.01: needs softplus'' <= 1/4 (tight), item 7
    "softplus_tight": (X, "0.13*x**2 - log(1 + exp(x))", 0.005),
    "softplus_tight_nested": (X, "0.13*x**2 - log(1 + exp(x - sin(t)))", 0.005),
}

#: costs that are NOT strongly convex with one modulus for all x (convex nowhere near,
#: or a modulus that tends to a negative value): as1 must never be "holds"
NOT_AS1 = {
    "double_well": (X, "x**4 - x**2"),
    "cosine": (X, "cos(x)"),
    "softplus_just_too_much": (X, "0.12*x**2 - log(1 + exp(x))"),       # 0.24 - 1/4 < 0
    "softplus_nested_too_much": (X, "0.12*x**2 - log(1 + exp(x - sin(t)))"),
    "exp_rank_one_indefinite": (AB, "exp(a + b) + a**2 + b**2 - 3*a*b"),   # -1 as a+b -> -oo
    "huber_concave_centre": (X, "x**2/2 - 2*sqrt(1 + x**2)"),            # H(0) = -1
    "quartic_difference_saddle": (AB, "(a - b)**4 + a**2 - b**2/2"),
    "softplus_alone": (X, "log(1 + exp(x))"),                            # modulus -> 0
}


def spec(state: tuple[str, ...], cost: str, agents: int = 2):
    return derive(parse_spec(spec_text(name="as1", dynamics="single", agents=agents, state=state,
                                       cost=cost, alpha=1.0, beta=1.0, tau=1.0)))


def as1_verdicts(der):
    t0 = time.monotonic()
    rep = check_assumptions(der, cache=False)
    return rep, [v for v in rep.verdicts if v.label == "as1"], time.monotonic() - t0


@pytest.mark.parametrize("name", sorted(HOLDS))
def test_as1_certified_for_all_x(name):
    state, cost, mu = HOLDS[name]
    der = spec(state, cost)
    rep, as1, elapsed = as1_verdicts(der)
    assert elapsed < WALL, f"{elapsed:.1f} s"
    assert as1 and all(v.holds is True and v.method == "certified" for v in as1), \
        "\n".join(v.to_text() for v in as1)
    for v in as1:
        assert "for all x, t" in v.detail
        got = float(v.detail.split(">=")[1].split()[0])
        assert got >= mu * (1 - 1e-5), v.detail
    xstar = [v for v in rep.verdicts if v.label == "x*-exists"]
    assert xstar and xstar[0].holds is True and xstar[0].method == "certified", xstar


@pytest.mark.parametrize("name", sorted(NOT_AS1))
def test_as1_never_certified_where_it_fails(name):
    state, cost = NOT_AS1[name]
    der = spec(state, cost)
    _, as1, elapsed = as1_verdicts(der)
    assert elapsed < WALL, f"{elapsed:.1f} s"
    assert as1 and all(v.holds is not True for v in as1), \
        "\n".join(v.to_text() for v in as1)
    xs, t = der.symbols.x, der.symbols.t
    for a in der.agents:
        mod, _ = uniform_modulus(a.hessian, (*xs, t))
        assert mod is None or mod.lower <= 0, mod


def test_x_star_from_the_team_hessian_when_one_agent_is_not_strongly_convex():
    """f_2 = (a - b)^2 + softplus terms alone has no uniform modulus (its modulus tends
    to 0 as a, b -> +oo), but the team cost sum_j f_j does: x* exists (certified)."""
    cost = ("(a - b)**2 + log(1 + exp(a - i)) + log(1 + exp(b)) "
            "+ 0.1*i*(i - 2)**2*(a**2 + b**2)")
    der = spec(AB, cost, agents=3)
    rep, as1, elapsed = as1_verdicts(der)
    assert elapsed < WALL
    assert as1[1].holds is not True                      # agent 2: no quadratic floor
    assert as1[0].holds is True and as1[2].holds is True
    xstar = [v for v in rep.verdicts if v.label == "x*-exists"][0]
    assert xstar.holds is True and xstar.method == "certified", xstar
    assert "team Hessian" in xstar.detail


# ---------------------------------------------------------------------------
# the interval primitive: sigma(u)^a sigma(-u)^b with u entering once (item 7)
# ---------------------------------------------------------------------------

x, t = sp.symbols("x t", real=True)
SOFTPLUS_D2 = [
    sp.exp(x) / (1 + sp.exp(x)) ** 2,
    sp.exp(-2 * x) / (1 + sp.exp(-2 * x)) ** 2,
    sp.exp(2 * x) / (1 + sp.exp(x)) ** 3,           # sigma(x)^2 sigma(-x): peak 4/27
    sp.exp(x) / (1 + sp.exp(x)),
    1 / (1 + sp.exp(x - sp.sin(t))) ** 2,
]


@pytest.mark.parametrize("k", range(len(SOFTPLUS_D2)))
def test_logistic_enclosures_are_tight_and_contain_the_values(k):
    import mpmath
    e = SOFTPLUS_D2[k]
    ev = compile_interval(e, (x, t))
    f = sp.lambdify((x, t), e, "mpmath")
    whole = ev.evaluate(((-10.0, 10.0), (0.0, 1.0)))
    peak = {0: 0.25, 1: 0.25, 2: 4 / 27}.get(k, 1.0)
    assert whole.upper_float() <= peak * (1 + 1e-12)
    rng = random.Random(k)
    with mpmath.workdps(60):
        for _ in range(200):
            lo = rng.uniform(-40, 40)
            hi = lo + rng.choice([0.0, 1e-6, 0.1, 3.0, 30.0])
            tl = rng.uniform(0, 3)
            iv = ev.evaluate(((lo, hi), (tl, tl)))
            down, up = mpmath.mpf(iv.lower_float()), mpmath.mpf(iv.upper_float())
            for xv in np.linspace(lo, hi, 7):
                v = f(mpmath.mpf(float(xv)), mpmath.mpf(tl))      # 60 digits
                assert down <= v <= up, (e, lo, hi, v, iv)
            if hi == lo:    # tight: a point box encloses in a few ulps
                v = f(mpmath.mpf(lo), mpmath.mpf(tl))
                assert up - down <= mpmath.mpf(1e-12) * abs(v) + mpmath.mpf(1e-300)


# ---------------------------------------------------------------------------
# the region bound (as1 "on the region only" and the fallback when no uniform
# modulus exists) reads softplus'' in SymPy's nested form tightly too
# ---------------------------------------------------------------------------

def test_region_bound_on_nested_softplus_is_tight_and_sound():
    from symbolic.convexity import region_lambda_min
    from symbolic.intervals import Box
    a, b = sp.symbols("a b", real=True)
    f = sp.log(1 + sp.exp(a - sp.sin(t))) + sp.log(1 + sp.exp(b)) + (a ** 2 + b ** 2) / 2
    H = sp.hessian(f, (a, b))
    box = Box((a, b, t), ((-10.0, 10.0), (-10.0, 10.0), (0.0, 30.0)))
    t0 = time.monotonic()
    lo = region_lambda_min(H, box)
    assert time.monotonic() - t0 < WALL
    # the true minimum is 1 + softplus''(11) = 1.0000167 (a - sin t = -11 or 11)
    true_min = 1 + math.exp(-11) / (1 + math.exp(-11)) ** 2
    assert lo is not None and 1.0 <= lo <= true_min, lo
    # and a non-convex cost keeps a bound below its sampled minimum
    g = sp.log(1 + sp.exp(a + b - sp.sin(t))) - sp.cos(a) + (a ** 2 + b ** 2) / 4
    Hg = sp.hessian(g, (a, b))
    small = Box((a, b, t), ((-3.0, 3.0), (-3.0, 3.0), (0.0, 2.0)))
    lo = region_lambda_min(Hg, small, max_boxes=1500)
    fn = sp.lambdify((a, b, t), Hg, "numpy")
    pts = np.random.default_rng(0).uniform([-3, -3, 0], [3, 3, 2], (2000, 3))
    worst = min(np.linalg.eigvalsh(np.array(fn(*p), dtype=float)).min() for p in pts)
    assert lo is None or lo <= worst + 1e-12, (lo, worst)
