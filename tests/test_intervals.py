"""Tests for symbolic.intervals: rigorous interval enclosures, branch and
bound, Gershgorin and Laplacian eigenvalue certificates.

Reference values come from SymPy ``evalf`` at 50 digits (mpmath), exact
formulas, or numpy -- never from the module under test.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp
from flint import arb
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from symbolic.intervals import (
    Box,
    BoundResult,
    Interval,
    IntervalEvaluator,
    certify_lambda2_lower,
    compile_interval,
    gershgorin_lower,
    maximize,
    minimize,
    path_graph_lambda2,
    symmetric_lambda_min_bounds,
)

X, Y = sp.symbols("x y", real=True)
T = sp.Symbol("t", real=True)
SYMS = (X, Y)

# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def exact_rational(a: arb) -> sp.Rational | None:
    """Exact value of a finite exact arb endpoint as a SymPy Rational."""
    if not a.is_finite():
        return None
    m, e = a.man_exp()
    m, e = int(m), int(e)
    return sp.Rational(m) * (sp.Integer(2) ** e)


def reference_value(expr, subs) -> sp.Float | None:
    """50-digit real value of expr at subs, or None if not real and finite."""
    try:
        val = expr.evalf(50, subs=subs)
    except (TypeError, ValueError):  # e.g. comparing or Heaviside of a non-real value
        return None
    if not val.is_number or val.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
        return None
    re_, im_ = val.as_real_imag()
    if re_.has(sp.nan, sp.zoo, sp.oo, -sp.oo) or not re_.is_number:
        return None
    if abs(im_) > sp.Float("1e-30") * (1 + abs(re_)):
        return None
    return sp.Float(re_, 50)


def assert_encloses(iv: Interval, expr, subs, what=""):
    """If the interval is finite, the exact value must be real and inside."""
    if not iv.is_finite:
        return  # "unbounded": allowed for any value (also undefined ones)
    ref = reference_value(expr, subs)
    assert ref is not None, f"finite interval {iv} for undefined value of {expr} at {subs} {what}"
    lo, hi = exact_rational(iv.lo), exact_rational(iv.hi)
    slack = sp.Float("1e-30") * (1 + abs(ref))
    assert lo - slack <= ref <= hi + slack, f"{expr} at {subs}: {ref} not in {iv} {what}"


def point_in(lo: float, hi: float, t: float) -> float:
    return min(max(lo + t * (hi - lo), lo), hi)


# ---------------------------------------------------------------------------
# expression strategy over the supported node types
# ---------------------------------------------------------------------------

UNARY = [
    sp.sin, sp.cos, sp.tan, sp.exp, sp.log, sp.sqrt, sp.tanh, sp.atan,
    sp.sinh, sp.cosh, sp.Abs, sp.sign, sp.Heaviside, sp.asin, sp.acos,
]
POWERS = [2, 3, 4, -1, -2, sp.Rational(1, 2), sp.Rational(-1, 2), sp.Rational(3, 2), sp.Rational(1, 3)]
# Floats carry 60 digits so that evalf(50) references are really 50-digit
# accurate (a 15-digit Float would cap evalf's accuracy).
CONSTANTS = [sp.pi, sp.E, sp.Float(0.25, 60), sp.Float("0.1", 60), sp.Rational(2, 7)]
BAD = (sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I)

leaves = st.one_of(
    st.sampled_from(SYMS),
    st.integers(-3, 3).map(sp.Integer),
    st.sampled_from(CONSTANTS),
)


def _safe(build):
    """Apply a node constructor; SymPy may refuse (e.g. Heaviside(asin(pi)),
    comparisons of non-real values) -- such draws are dropped."""

    def make(t):
        try:
            return build(*t)
        except (TypeError, ValueError, ZeroDivisionError):
            return None

    return make


def extend(children):
    pair = st.tuples(children, children)
    return st.one_of(
        st.tuples(st.sampled_from(UNARY), children).map(_safe(lambda f, a: f(a))),
        pair.map(_safe(lambda a, b: a + b)),
        pair.map(_safe(lambda a, b: a * b)),
        pair.map(_safe(lambda a, b: a - b)),
        pair.map(_safe(lambda a, b: a / b)),
        st.tuples(children, st.sampled_from(POWERS)).map(_safe(lambda a, p: a**p)),
        st.tuples(children, children, children).map(
            _safe(lambda a, c, b: sp.Piecewise((a, c < 0), (b, True)))
        ),
    ).filter(lambda e: e is not None)


expressions = st.recursive(leaves, extend, max_leaves=6).filter(lambda e: not e.has(*BAD))

coords = st.floats(-3, 3, allow_nan=False)
widths = st.floats(0, 2.5, allow_nan=False)
fracs = st.floats(0, 1, allow_nan=False)


@st.composite
def boxes_and_points(draw, n_points=3):
    bounds = []
    for _ in SYMS:
        lo = draw(coords)
        bounds.append((lo, lo + draw(widths)))
    pts = [
        tuple(point_in(lo, hi, draw(fracs)) for lo, hi in bounds) for _ in range(n_points)
    ]
    return tuple(bounds), pts


def compile_or_reject(expr, syms=SYMS):
    try:
        return compile_interval(expr, syms)
    except TypeError:
        # auto-evaluation produced a node outside the supported set
        assume(False)


# ---------------------------------------------------------------------------
# enclosure properties
# ---------------------------------------------------------------------------


@settings(deadline=None, max_examples=150, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(expressions, boxes_and_points())
def test_enclosure_random_expressions(expr, bp):
    bounds, pts = bp
    ev = compile_or_reject(expr)
    iv = ev.evaluate(bounds)
    for p in pts:
        subs = {s: sp.Rational(v) for s, v in zip(SYMS, p)}
        assert_encloses(iv, expr, subs, "(box)")
        assert_encloses(ev.evaluate([(v, v) for v in p]), expr, subs, "(point)")


@settings(deadline=None, max_examples=60, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(expressions, boxes_and_points(n_points=2))
def test_gradient_enclosure(expr, bp):
    """Where a finite gradient enclosure is reported, it contains the exact
    partial derivatives (sympy.diff, evaluated at 50 digits)."""
    bounds, pts = bp
    ev = compile_or_reject(expr)
    iv, grad = ev.evaluate_with_gradient(bounds)
    if grad is None:
        return
    for j, s in enumerate(SYMS):
        if not grad[j].is_finite:
            continue
        d = sp.diff(expr, s)
        if d.has(sp.Derivative):
            continue  # sympy could not differentiate (e.g. sign(log(x))): no reference
        for p in pts:
            subs = {q: sp.Rational(v) for q, v in zip(SYMS, p)}
            assert_encloses(grad[j], d, subs, f"(d/d{s})")


@settings(deadline=None, max_examples=100)
@given(st.floats(-5, 5), st.floats(0.01, 5), st.integers(1, 4), st.floats(-3, 3))
def test_even_powers_are_nonnegative(lo, width, k, shift):
    hi = lo + width
    e = (X - sp.Rational(shift)) ** (2 * k)   # exact (SymPy 1.13 rewrites a Float base c^n (x/c - 1)^n)
    iv = compile_interval(e, [X]).evaluate([(lo, hi)])
    assert iv.lo >= 0
    if lo <= shift <= hi:  # straddles the root: the lower endpoint is exactly 0
        assert iv.lo == 0
    true_hi = max(abs(lo - shift), abs(hi - shift)) ** (2 * k)
    assert float(iv.hi) == pytest.approx(true_hi, rel=1e-12)


def test_x_squared_exact_range():
    iv = compile_interval(X**2, [X]).evaluate([(-1.0, 2.0)])
    assert iv.lo == 0 and iv.hi == 4
    assert iv.lower_float() == 0.0 and iv.upper_float() == 4.0


def test_sin_cos_ranges_include_interior_extrema():
    ev = compile_interval([sp.sin(X), sp.cos(X)], [X])
    s, c = ev.evaluate([(1.0, 2.0)])  # contains pi/2
    sin1, cos1, cos2 = (sp.N(v, 50) for v in (sp.sin(1), sp.cos(1), sp.cos(2)))
    assert s.hi == 1 and exact_rational(s.lo) <= sin1 < exact_rational(s.lo) + 1e-15
    assert exact_rational(c.lo) <= cos2 < exact_rational(c.lo) + 1e-15
    assert exact_rational(c.hi) - 1e-15 < cos1 <= exact_rational(c.hi)
    s, c = ev.evaluate([(3.0, 3.2)])  # contains pi
    assert c.lo == -1 and s.lo < 0 < s.hi


def test_singular_and_domain_errors_are_unbounded():
    box = [(-1.0, 1.0)]
    for e in [1 / X, X**-2, sp.log(X), sp.sqrt(X), 1 / sp.sqrt(X), sp.tan(2 * X),
              sp.asin(2 * X), sp.cos(sp.sqrt(X)), sp.sin(sp.log(X)), sp.atan(1 / X),
              sp.Piecewise((X, X > sp.Rational(1, 2)))]:
        iv = compile_interval(e, [X]).evaluate(box)
        assert not iv.is_finite, e
        assert math.isinf(iv.upper_float())
    # ... but fine away from the singularity
    assert compile_interval(sp.log(X), [X]).evaluate([(0.5, 1.0)]).is_finite


def test_unknown_node_type_raises_type_error():
    with pytest.raises(TypeError, match="gamma"):
        compile_interval(sp.gamma(X), [X])
    with pytest.raises(TypeError, match="f"):
        compile_interval(sp.Function("f")(X), [X])
    with pytest.raises(ValueError):
        compile_interval(X + Y, [X])


def test_every_strategy_node_type_compiles():
    for fn in UNARY:
        compile_interval(fn(X + 2), [X])
    for p in POWERS:
        compile_interval((X + 2) ** p, [X])
    compile_interval(sp.Piecewise((X, X < 0), (Y, True)) + sum(CONSTANTS), SYMS)
    compile_interval(sp.Min(X, Y) * sp.Max(X, 1) + X**Y + 2**X + sp.Heaviside(X, 0), SYMS)


def test_piecewise_and_heaviside():
    pw = sp.Piecewise((X, X < 0), (X**2 + 1, True))
    ev = compile_interval(pw, [X])
    assert tuple(map(float, ev.evaluate([(-2.0, -1.0)]))) == (-2.0, -1.0)
    assert tuple(map(float, ev.evaluate([(1.0, 2.0)]))) == (2.0, 5.0)
    assert tuple(map(float, ev.evaluate([(-1.0, 2.0)]))) == (-1.0, 5.0)  # union
    h = compile_interval(sp.Heaviside(X), [X])
    assert tuple(map(float, h.evaluate([(-1.0, 1.0)]))) == (0.0, 1.0)
    assert tuple(map(float, h.evaluate([(0.0, 0.0)]))) == (0.5, 0.5)
    sg = compile_interval(sp.sign(X), [X])
    assert tuple(map(float, sg.evaluate([(-1.0, 1.0)]))) == (-1.0, 1.0)
    assert tuple(map(float, sg.evaluate([(0.5, 1.0)]))) == (1.0, 1.0)


def test_precision_parameter_tightens_enclosures():
    e = sp.pi * X + sp.exp(X) / 3
    w = []
    for prec in (32, 64, 200):
        iv = compile_interval(e, [X], prec=prec).evaluate([(1.0, 1.0)])
        w.append(exact_rational(iv.hi) - exact_rational(iv.lo))
    assert w[0] > w[1] > w[2] >= 0
    assert w[2] < sp.Rational(1, 10**50)


def test_evaluate_ball_and_mapping_boxes():
    ev = IntervalEvaluator([sp.sin(X) * Y, X + Y], SYMS)
    balls = ev.evaluate_ball({X: (0.0, 1.0), Y: (2.0, 2.0)})
    assert all(isinstance(b, arb) for b in balls)
    assert balls[0].contains(arb(2 * math.sin(0.5))) and balls[1].contains(arb(2.5))
    same = ev.evaluate(Box((Y, X), ((2.0, 2.0), (0.0, 1.0))))  # reordered box
    assert same == ev.evaluate([(0.0, 1.0), (2.0, 2.0)])


# ---------------------------------------------------------------------------
# Box
# ---------------------------------------------------------------------------


def test_box_split_and_midpoint():
    b = Box.from_mapping({X: (0.0, 1.0), Y: (-4.0, 4.0)})
    assert b.midpoint() == {X: 0.5, Y: 0.0}
    left, right = b.split()
    assert left[Y] == (-4.0, 0.0) and right[Y] == (0.0, 4.0)
    assert left[X] == right[X] == (0.0, 1.0)
    with pytest.raises(ValueError):
        Box((X,), ((1.0, 0.0),))
    with pytest.raises(ValueError):
        Box((X,), ((0.0, math.inf),))
    with pytest.raises(ValueError):
        Box((X,), ((2.0, 2.0),)).split()
    with pytest.raises(Exception):
        b.bounds = ()  # frozen


# ---------------------------------------------------------------------------
# branch and bound
# ---------------------------------------------------------------------------


def check_max(res: BoundResult, true_max: float, tol: float):
    assert res.converged
    assert res.upper >= true_max >= res.lower
    assert res.upper - true_max <= tol * max(1.0, abs(true_max)) + 1e-15


def test_maximize_known_functions():
    tol = 1e-6
    r = maximize(sp.sin(X) + sp.cos(Y), {X: (0.0, math.pi), Y: (0.0, math.pi)}, tol=tol)
    check_max(r, 2.0, tol)
    assert r.argmax[X] == pytest.approx(math.pi / 2, abs=1e-3) and r.argmax[Y] == pytest.approx(0.0, abs=1e-3)
    r = maximize((X - 1) ** 2, {X: (-3.0, 2.0)}, tol=tol)
    check_max(r, 16.0, tol)
    assert r.argmax[X] == -3.0
    r = maximize([sp.sin(T), sp.cos(T)], {T: (0.0, 2 * math.pi)}, combine="sum_abs", tol=tol)
    check_max(r, math.sqrt(2), tol)
    r = maximize([sp.sin(T), 2 * sp.cos(T)], {T: (0.0, 2 * math.pi)}, combine="max_abs", tol=tol)
    check_max(r, 2.0, tol)
    r = maximize([X, Y], {X: (-1.0, 2.0), Y: (-1.0, 1.0)}, combine="l2", tol=tol)
    check_max(r, math.sqrt(5), tol)
    r = maximize([X - Y, Y - X**2], {X: (-1.0, 1.0), Y: (-1.0, 1.0)}, combine="max", tol=tol)
    check_max(r, 2.0, tol)


def test_minimize_quartic():
    f = X**4 - 3 * X**2 + X
    crit = [r for r in sp.Poly(sp.diff(f, X), X).nroots(n=30) if abs(sp.im(r)) < 1e-20]
    true_min = min(float(f.subs(X, sp.re(r))) for r in crit)
    r = minimize(f, {X: (-2.0, 2.0)}, tol=1e-8)
    assert r.converged
    assert r.lower <= true_min <= r.upper
    assert true_min - r.lower <= 1e-8 * max(1, abs(true_min)) + 1e-15


def test_unbounded_objectives_give_inf():
    r = maximize(1 / X, {X: (-1.0, 1.0)})
    assert r.upper == math.inf and not r.converged
    r = maximize(1 / X, {X: (-1.0, 2.0)}, max_boxes=500)  # midpoint defined
    assert r.upper == math.inf and not r.converged
    r = minimize(sp.log(X), {X: (0.0, 1.0)})
    assert r.lower == -math.inf and not r.converged
    r = maximize(sp.sqrt(X - 1), {X: (0.0, 2.0)})
    assert r.upper == math.inf and not r.converged


def test_budget_exhaustion_is_not_converged_but_still_rigorous():
    f = sum(sp.sin(k * X) / k for k in range(1, 8))
    r = maximize(f, {X: (0.0, 6.0)}, tol=1e-12, max_boxes=20)
    assert not r.converged and r.boxes >= 20
    full = maximize(f, {X: (0.0, 6.0)}, tol=1e-9)
    assert full.converged
    assert r.upper >= full.lower and r.lower <= full.upper


@settings(deadline=None, max_examples=25)
@given(
    st.floats(-3, 3), st.floats(-3, 3), st.floats(-1, 1), st.integers(1, 4),
    st.floats(-4, 3), st.floats(0.1, 3),
)
def test_maximize_bounds_sampled_values(a, b, c, k, lo, width):
    f = a * sp.sin(k * X) + b * sp.cos(X) + c * X**2
    box = {X: (lo, lo + width)}
    tol = 1e-6
    r = maximize(f, box, tol=tol)
    m = minimize(f, box, tol=tol)
    assert r.converged and m.converged
    assert r.upper - r.lower <= tol * max(1, abs(r.lower)) + 1e-15
    assert lo <= r.argmax[X] <= lo + width
    at_arg = reference_value(f, {X: sp.Rational(r.argmax[X])})
    assert r.lower <= at_arg + 1e-30
    for i in range(13):
        v = reference_value(f, {X: sp.Rational(point_in(lo, lo + width, i / 12))})
        assert m.lower <= v <= r.upper


@settings(deadline=None, max_examples=40, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(expressions, boxes_and_points(n_points=4), st.sampled_from(["max", "sum_abs", "l2"]))
def test_branch_and_bound_bounds_random_expressions(expr, bp, combine):
    """upper (maximize) / lower (minimize) bound every real sampled value,
    also with mean-value forms, face reduction and norm combinations."""
    bounds, pts = bp
    compile_or_reject(expr)
    exprs = [expr] if combine == "max" else [expr, sp.sin(X) - Y]
    box = Box(SYMS, bounds)
    hi = maximize(exprs, box, combine=combine, tol=1e-4, max_boxes=150)
    lo = minimize(exprs, box, combine=combine, tol=1e-4, max_boxes=150)
    assert hi.upper >= hi.lower and lo.upper >= lo.lower
    for p in pts:
        subs = {s: sp.Rational(v) for s, v in zip(SYMS, p)}
        vals = [reference_value(e, subs) for e in exprs]
        if any(v is None for v in vals):
            continue
        if combine == "max":
            g = vals[0]
        elif combine == "sum_abs":
            g = sum(abs(v) for v in vals)
        else:
            g = sp.sqrt(sum(v**2 for v in vals))
        slack = 1e-12 * (1 + abs(g))
        assert g <= hi.upper + slack
        assert g >= lo.lower - slack


def test_ten_term_trig_2d_converges_within_budget():
    """Speed is measured in bench/, not asserted here: this checks convergence
    within the default box budget."""
    f = sum(sp.sin(k * X + Y) / k for k in range(1, 6)) + sum(
        sp.cos(k * X - Y) / k**2 for k in range(1, 6)
    )
    r = maximize(f, {X: (-2.0, 2.0), Y: (-2.0, 2.0)}, tol=1e-6)
    assert r.converged and r.upper - r.lower <= 1e-6 * max(1, abs(r.lower))
    # the attained value is what evalf says at the reported point
    v = reference_value(f, {s: sp.Rational(r.argmax[s]) for s in SYMS})
    assert abs(v - r.lower) < 1e-12


def test_maximize_accepts_precompiled_evaluator():
    ev = compile_interval(sp.sin(X) * sp.cos(Y), SYMS)
    box = Box.from_mapping({X: (0.0, 3.0), Y: (-1.0, 1.0)})
    r = maximize(ev, box)
    check_max(r, 1.0, 1e-6)
    with pytest.raises(ValueError):
        maximize(ev, Box.from_mapping({Y: (0.0, 1.0), X: (0.0, 1.0)}))


# ---------------------------------------------------------------------------
# eigenvalue bounds
# ---------------------------------------------------------------------------


def test_gershgorin_lower_symbolic():
    H = sp.Matrix([[2 + X**2, sp.sin(Y)], [sp.sin(Y), 3 - Y]])
    box = {X: (-1.0, 1.0), Y: (0.0, 1.0)}
    r = gershgorin_lower(H, box, tol=1e-9)
    exact = 2 - math.sin(1.0)  # both rows attain it at x=0, y=1
    assert r.converged
    assert r.lower <= exact <= r.lower + 1e-8
    rng = np.random.default_rng(0)
    for _ in range(20):
        xv, yv = rng.uniform(-1, 1), rng.uniform(0, 1)
        Hn = np.array(H.subs({X: xv, Y: yv}).evalf(), dtype=float)
        assert r.lower <= np.linalg.eigvalsh(Hn)[0] + 1e-12


def test_gershgorin_constant_matrix_and_errors():
    r = gershgorin_lower(sp.Matrix([[2, 1], [1, 2]]), {})
    assert r.lower <= 1.0 <= r.upper and r.upper - r.lower < 1e-12
    A = sp.Matrix([[4, sp.sqrt(2), 0], [sp.sqrt(2), 3, 1], [0, 1, 5]])
    exact = min(float(sp.re(sp.N(v, 30))) for v in A.eigenvals(multiple=True))
    r = gershgorin_lower(A, {})
    assert r.lower <= exact <= r.upper and r.upper - r.lower < 1e-10
    with pytest.raises(ValueError):
        gershgorin_lower(sp.Matrix([[1, X], [2 * X, 1]]), {X: (0.0, 1.0)})


def test_symmetric_lambda_min_bounds_random():
    rng = np.random.default_rng(1)
    for n in (1, 3, 8):
        B = rng.normal(size=(n, n))
        A = (B + B.T) / 2
        lo, up = symmetric_lambda_min_bounds(A.tolist())
        mu = np.linalg.eigvalsh(A)[0]
        assert lo <= mu + 1e-12 and up >= mu - 1e-12 and up - lo < 1e-10


def laplacian_lambda2(A):
    L = np.diag(A.sum(axis=1)) - A
    return np.linalg.eigvalsh(L.astype(float))[1]


def path(n):
    A = np.zeros((n, n), dtype=int)
    for i in range(n - 1):
        A[i, i + 1] = A[i + 1, i] = 1
    return A


def cycle(n):
    A = path(n)
    A[0, n - 1] = A[n - 1, 0] = 1
    return A


@pytest.mark.parametrize("n", [2, 3, 4, 7, 12, 25])
def test_lambda2_known_graphs(n):
    for A, exact in [
        (path(n), 2 * (1 - math.cos(math.pi / n))),
        (np.ones((n, n), dtype=int) - np.eye(n, dtype=int), float(n)),
    ] + ([(cycle(n), 2 * (1 - math.cos(2 * math.pi / n)))] if n >= 3 else []):
        lb = certify_lambda2_lower(A)
        num = laplacian_lambda2(A)
        assert lb <= num + 1e-12 and lb <= exact + 1e-12
        assert num - lb < 1e-9
    ball = path_graph_lambda2(n)
    assert ball.contains(arb(2) * (1 - (arb.pi() / n).cos())) or ball.overlaps(
        arb(2) * (1 - (arb.pi() / n).cos())
    )
    assert abs(float(ball.mid()) - laplacian_lambda2(path(n))) < 1e-12


@st.composite
def connected_graphs(draw):
    n = draw(st.integers(2, 12))
    A = np.zeros((n, n), dtype=int)
    for i in range(1, n):  # random spanning tree keeps it connected
        j = draw(st.integers(0, i - 1))
        A[i, j] = A[j, i] = 1
    for i in range(n):
        for j in range(i + 1, n):
            if draw(st.booleans()) and draw(st.booleans()):
                A[i, j] = A[j, i] = 1
    return A


@settings(deadline=None, max_examples=40)
@given(connected_graphs())
def test_lambda2_random_connected_graphs(A):
    lb = certify_lambda2_lower(A)
    num = laplacian_lambda2(A)
    assert lb <= num + 1e-12
    assert num - lb < 1e-8
    # Fiedler: the path minimises algebraic connectivity among connected graphs
    n = A.shape[0]
    assert lb >= float(path_graph_lambda2(n).lower()) - 1e-9


def test_lambda2_input_validation():
    with pytest.raises(ValueError):
        certify_lambda2_lower(np.array([[0, 2], [2, 0]]))
    with pytest.raises(ValueError):
        certify_lambda2_lower(np.array([[0, 1], [0, 0]]))
    with pytest.raises(ValueError):
        certify_lambda2_lower(np.array([[1, 1], [1, 0]]))
    disconnected = np.zeros((4, 4), dtype=int)
    disconnected[0, 1] = disconnected[1, 0] = disconnected[2, 3] = disconnected[3, 2] = 1
    assert certify_lambda2_lower(disconnected) == 0.0
    with pytest.raises(ValueError):
        path_graph_lambda2(1)
