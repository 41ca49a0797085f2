"""The whitelist parser: valid expressions build the right SymPy objects, hostile
ones are rejected with the token and column, and nothing is ever executed."""

import math
import os
from fractions import Fraction

import pytest
import sympy as sp
from hypothesis import example, given, strategies as st

from symbolic.expr import ExprError, MAX_CONST_EXPONENT, Num, parse, to_sympy, walk

NAMES = frozenset({"rx", "ry", "t", "i"})
rx, ry, t = sp.symbols("rx ry t", real=True)
ENV = {"rx": rx, "ry": ry, "t": t, "i": sp.Integer(3)}


def build(src):
    return to_sympy(parse(src, NAMES).tree, ENV)


def test_paper_cost_builds_exactly():
    f = build("(rx - i*sin(0.2*t))**2 + (ry - i*cos(0.2*t))**2")
    assert sp.simplify(f - ((rx - 3 * sp.sin(t / 5)) ** 2 + (ry - 3 * sp.cos(t / 5)) ** 2)) == 0


def test_decimal_literals_are_exact():
    assert build("0.1") == sp.Rational(1, 10)
    assert build("1e-3") == sp.Rational(1, 1000)
    assert build("2.5e2") == 250


@pytest.mark.parametrize("src, expected", [
    ("sqrt(rx)", sp.sqrt(rx)), ("abs(rx)", sp.Abs(rx)), ("atan(t)", sp.atan(t)),
    ("exp(-t)*log(1 + rx**2)", sp.exp(-t) * sp.log(1 + rx ** 2)),
    ("tanh(rx) + sinh(ry) + cosh(t) + tan(t)", sp.tanh(rx) + sp.sinh(ry) + sp.cosh(t) + sp.tan(t)),
    ("-rx - -ry", -rx + ry), ("+rx", rx), ("rx/2/i", rx / 6), ("pi*t", sp.pi * t),
    ("2**-2", sp.Rational(1, 4)), ("rx**0.5", rx ** sp.Rational(1, 2)),
])
def test_whitelisted_forms(src, expected):
    assert sp.simplify(build(src) - expected) == 0


HOSTILE = [
    ("__import__('os').system('touch /tmp/tvswarm_pwned')", "__import__"),
    ("rx.__class__", "attribute"),
    ("(lambda: 1)()", None),
    ("lambda x: x", "lambda"),
    ("[x for x in (1, 2)]", "listcomp"),
    ("{x: 1 for x in (1,)}", "dictcomp"),
    ("open('/etc/passwd')", "open"),
    ("os", "os"),
    ("rx if t else ry", "ifexp"),
    ("rx[0]", "subscript"),
    ("'abc'", "not a number"),
    ("sin(rx, ry)", "exactly one argument"),
    ("sin(x=rx)", "exactly one argument"),
    ("rx @ ry", "operator"),
    ("rx // 2", "operator"),
    ("rx % 2", "operator"),
    ("rx < ry", "compare"),
    ("rx and ry", "boolop"),
    ("True", "not a number"),
    ("1j", "not a number"),
    ("9**9**9", "exponent"),
    ("rx**100", "exponent"),
    ("(" * 200 + "rx" + ")" * 200, "nested"),
    ("-" * 5000 + "rx", None),
    ("sin(" * 80 + "rx" + ")" * 80, "nested"),
    ("1" * 60, "too long"),
    ("1e999", "too long" if len("1e999") > 40 else "not finite"),
    ("10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15*10**15", "too large"),
    ("rx/0", "division by zero"),
    ("rx/(1-1)", "division by zero"),
    ("0**-1", "division by zero"),
    ("", "empty"),
    ("rx +", "syntax"),
    ("rx\u2212ry", "character"),
    ("ｒx", "character"),
    ("unknown_name * 2", "unknown name"),
    ("sin", "unknown name"),
    ("t.real", "attribute"),
    ("getattr(rx, 'x')", "unknown function"),
    ("rx; import os", "syntax"),
    ("x" * 30000, "longer"),
]


@pytest.mark.parametrize("src, fragment", HOSTILE)
def test_hostile_inputs_are_rejected(src, fragment):
    with pytest.raises(ExprError) as err:
        parse(src, NAMES)
    if fragment is not None:
        assert fragment.lower() in str(err.value).lower()
    assert not os.path.exists("/tmp/tvswarm_pwned")


def test_error_names_token_and_column():
    with pytest.raises(ExprError) as err:
        parse("rx + foo*2", NAMES)
    assert err.value.token == "foo" and err.value.col == 6
    assert "'foo' at column 6" in str(err.value)


def test_nothing_is_executed(monkeypatch):
    import builtins
    calls = []
    monkeypatch.setattr(builtins, "__import__", lambda *a, **k: calls.append(a) or None)
    with pytest.raises(ExprError):
        parse("__import__('os')", NAMES)
    assert calls == []


def test_long_sum_stays_shallow():
    src = " + ".join(f"{k}*rx*ry" for k in range(1, 400))
    tree = parse(src, NAMES).tree
    depth = _depth(tree)
    assert depth <= 12
    assert sp.expand(to_sympy(tree, ENV) - sum(range(1, 400)) * rx * ry) == 0


def _depth(node):
    best, stack = 0, [(node, 1)]
    while stack:
        n, d = stack.pop()
        best = max(best, d)
        for f in ("arg", "left", "right"):
            if hasattr(n, f):
                stack.append((getattr(n, f), d + 1))
    return best


def test_constant_exponent_bound_is_inclusive():
    assert build(f"rx**{MAX_CONST_EXPONENT}") == rx ** MAX_CONST_EXPONENT
    with pytest.raises(ExprError):
        parse(f"rx**{MAX_CONST_EXPONENT + 1}", NAMES)


# Round trip: print a random expression tree as Python source, parse it back.
leaf = st.one_of(st.sampled_from(["rx", "ry", "t", "i"]),
                 st.integers(0, 50).map(str),
                 st.fractions(min_value=0, max_value=10, max_denominator=8).map(
                     lambda q: f"({q.numerator}/{q.denominator})"))


def _combine(children):
    bin_ = st.tuples(children, st.sampled_from(["+", "-", "*"]), children).map(
        lambda a: f"({a[0]} {a[1]} {a[2]})")
    fn = st.tuples(st.sampled_from(["sin", "cos", "exp", "atan", "tanh"]), children).map(
        lambda a: f"{a[0]}({a[1]})")
    pw = st.tuples(children, st.integers(0, 4)).map(lambda a: f"({a[0]})**{a[1]}")
    return st.one_of(bin_, fn, pw)


exprs = st.recursive(leaf, _combine, max_leaves=8)


@example("exp((6)**4)")      # beyond double range: skipped, never an OverflowError
@example("sin(exp(19))")   # a double oracle was 1.3e-8 off here (ill-conditioned sin)
@given(exprs)
def test_round_trip_matches_python_semantics(src):
    """Oracle: CPython's own arithmetic on the same (test-generated, trusted)
    source text, with math functions.  The SymPy tree must give the same value."""
    import mpmath
    from hypothesis import assume
    # CPython's operators on mpmath numbers at 40 digits: Python's semantics (precedence,
    # associativity, ** on negatives) without the double rounding that ill-conditioned
    # compositions amplify (sin(exp(19)): a double reference is off by 1e-8)
    with mpmath.workdps(40):
        py_env = {"__builtins__": {}, "rx": mpmath.mpf(3) / 7, "ry": mpmath.mpf(-2) / 5,
                  "t": mpmath.mpf(1) / 3, "i": 3,
                  **{f: getattr(mpmath, f) for f in ("sin", "cos", "exp", "atan", "tanh")}}
        try:
            ref = complex(eval(src, py_env))  # noqa: S307 - trusted, generated by the test
        except (OverflowError, ZeroDivisionError, ValueError):
            assume(False)
    # beyond double range (exp(6**4)): complex() gives inf, and |num - ref| overflows
    assume(all(math.isfinite(v) and abs(v) < 1e300 for v in (ref.real, ref.imag)))
    got = build(src)
    vals = {rx: sp.Rational(3, 7), ry: sp.Rational(-2, 5), t: sp.Rational(1, 3)}
    num = complex(got.xreplace(vals).evalf(30))
    assert abs(num - ref) <= 1e-9 * max(1.0, abs(ref))


def test_walk_visits_every_node():
    tree = parse("sin(rx) + 2*ry", NAMES).tree
    kinds = [type(n).__name__ for n in walk(tree)]
    assert kinds.count("Name") == 2 and "Call" in kinds and kinds.count("Num") == 1
    assert isinstance(parse("2", NAMES).tree, Num) and parse("2", NAMES).tree.value == Fraction(2)
