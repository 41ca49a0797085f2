"""Hostile inputs for the expression parser and the spec loader (issue 8).

Hypothesis (and a bounded atheris run) throw random and adversarial strings and TOML
at ``symbolic.expr.parse`` and ``symbolic.spec.parse_spec``: huge numbers, deep
nesting, unicode look-alikes, NaN/inf literals, duplicate keys, enormous N or m,
expressions whose derivatives explode (exp(exp(exp(x))) chains, nested x**32, long
products), code-execution payloads.  Every input must end in

* a valid Problem whose ``derive`` finishes (in a worker process with an address-space
  limit and a timeout: a hang or a crash is a failure of that input), or
* a clear ``SpecError`` / ``ExprError``;

never in another exception, a dead worker, a hang, or executed code (a payload that
would create a sentinel file).  The counts (valid / rejected per reason) are printed
at the end of the module.
"""

from __future__ import annotations

import json
import os
import re
import select
import subprocess
import sys
import textwrap
import time
from collections import Counter
from pathlib import Path

import pytest
from hypothesis import HealthCheck, example, given, settings, strategies as st

from symbolic.expr import MAX_CONST_BITS, ExprError, parse
from symbolic.spec import MAX_DERIVE_WORK, SpecError, parse_spec, toml_float, toml_string

ROOT = Path(__file__).resolve().parents[1]
MEMORY_LIMIT = 3 << 30          # RLIMIT_AS of the worker (bytes)
PARSE_TIMEOUT = 30.0            # seconds for parse / parse_spec alone: far above normal
DERIVE_TIMEOUT = 180.0          # symbolic.spec.MAX_DERIVE_WORK keeps derive near a minute
NAMES = frozenset({"x", "y", "t", "i"})

# ---------------------------------------------------------------------------
# the worker: parse / load / derive one input per line, in a limited process
# ---------------------------------------------------------------------------

WORKER = textwrap.dedent(r'''
    import json, resource, sys, time, traceback
    limit = int(sys.argv[1])
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    from symbolic.expr import ExprError, parse
    from symbolic.spec import SpecError, parse_spec
    from symbolic.derive import derive
    out = sys.stdout
    out.write("ready\n"); out.flush()
    for line in sys.stdin:
        req = json.loads(line)
        rep = {}
        try:
            if req["op"] == "expr":
                parse(req["text"], frozenset(req["names"]))
                rep["status"] = "valid"
            else:
                p = parse_spec(req["text"])
                rep["status"] = "valid"
                rep["N"], rep["m"] = p.N, p.m
                out.write(json.dumps({"phase": "derive"}) + "\n"); out.flush()
                t0 = time.perf_counter()
                d = derive(p)
                rep["derive_s"] = time.perf_counter() - t0
                assert len(d.agents) == p.N
        except (ExprError, SpecError) as exc:
            rep["status"] = type(exc).__name__
            rep["message"] = str(exc)
            rep["reason"] = getattr(exc, "reason", None)
            rep["key"] = getattr(exc, "key", None)
        except BaseException as exc:  # anything else is a bug in the loader
            rep["status"] = "crash"
            rep["message"] = "".join(traceback.format_exception(exc))[-3000:]
        out.write(json.dumps(rep) + "\n"); out.flush()
''')


class Worker:
    """One long-lived Python process; a request that hangs or kills it is reported
    (status "hang" / "died") and the worker is restarted."""

    def __init__(self, cwd: Path):
        self.cwd = cwd
        self.proc = None

    def start(self):
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        self.proc = subprocess.Popen([sys.executable, "-c", WORKER, str(MEMORY_LIMIT)],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, cwd=self.cwd, env=env)
        self.buf = b""
        assert self._readline(120.0) == "ready"

    def _readline(self, timeout: float) -> str | None:
        """One line of the worker's output; None on timeout, "" at EOF."""
        fd = self.proc.stdout.fileno()
        end = time.monotonic() + timeout
        while b"\n" not in self.buf:
            left = end - time.monotonic()
            if left <= 0 or not select.select([fd], [], [], left)[0]:
                return None
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                return ""
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return line.decode()

    def stop(self):
        if self.proc is not None:
            self.proc.kill()
            self.proc.wait()
            self.proc = None

    def ask(self, op: str, text: str, names=NAMES) -> dict:
        if self.proc is None or self.proc.poll() is not None:
            self.start()
        try:
            self.proc.stdin.write((json.dumps({"op": op, "text": text, "names": sorted(names)})
                                   + "\n").encode())
            self.proc.stdin.flush()
        except BrokenPipeError:
            rc = self.proc.wait()
            self.proc = None
            return {"status": "died", "rc": rc}
        timeout = PARSE_TIMEOUT
        while True:
            line = self._readline(timeout)
            if line is None:
                self.stop()
                return {"status": "hang", "phase": "derive" if timeout == DERIVE_TIMEOUT else "parse"}
            if line == "":
                rc = self.proc.wait()
                self.proc = None
                return {"status": "died", "rc": rc}
            rep = json.loads(line)
            if rep.get("phase") == "derive":
                timeout = DERIVE_TIMEOUT
                continue
            return rep


RESULTS: Counter = Counter()
DERIVE_SECONDS: list[float] = []


def _reason(rep: dict) -> str:
    """A short, number-free label of a rejection (for the counts)."""
    if rep["status"] == "ExprError":
        text = rep["reason"] or rep["message"]
    else:
        text = rep["message"]
        key = rep.get("key") or ""
        if key and text.startswith(key + ": "):
            text = text[len(key) + 2:]
        # an ExprError inside a spec: keep its reason, drop token and column
        text = re.sub(r" '.*?'( at column \d+)?$| at column \d+$", "", text)
        key = re.sub(r"\d+", "K", key)
        if key and key not in KNOWN_KEYS:
            key = "<unknown key>"
        text = f"{key}: {text}" if key else text
    text = re.sub(r"'[^']*'|\"[^\"]*\"", "…", text)
    text = re.sub(r"-?\d[\d.e+_-]*", "#", text)
    return f"{rep['status']}: {text[:70]}"


@pytest.fixture(scope="module")
def worker(tmp_path_factory, request):
    cwd = tmp_path_factory.mktemp("hostile")
    w = Worker(cwd)
    w.sentinel = cwd / "PWNED"
    yield w
    w.stop()
    tr = request.config.pluginmanager.get_plugin("terminalreporter")
    ath = {k: n for k, n in RESULTS.items() if k.startswith("atheris")}
    hyp = {k: n for k, n in RESULTS.items() if k not in ath}
    total = sum(hyp.values())
    lines = [f"hostile inputs (Hypothesis): {total} total, {hyp.get('valid', 0)} valid (all "
             f"derived, slowest {max(DERIVE_SECONDS, default=0.0):.2f} s), "
             f"{total - hyp.get('valid', 0)} rejected:"]
    reasons = sorted(((n, k) for k, n in hyp.items() if k != "valid"), key=lambda a: (-a[0], a[1]))
    lines += [f"  {n:6d}  {k}" for n, k in reasons[:40]]
    if len(reasons) > 40:
        lines.append(f"  {sum(n for n, _ in reasons[40:]):6d}  ({len(reasons) - 40} rarer reasons)")
    if ath:
        lines.append("atheris: " + ", ".join(f"{k[8:]} {n}" for k, n in sorted(ath.items())))
    capman = request.config.pluginmanager.getplugin("capturemanager")
    with capman.global_and_fixture_disabled():
        if tr is not None:
            tr.write_line("")
            for line in lines:
                tr.write_line(line)
        else:  # pragma: no cover
            print("\n".join(lines))


def check(worker: Worker, op: str, text: str, names=NAMES) -> dict:
    """Send one input; fail on anything but a valid result or a clear rejection."""
    rep = worker.ask(op, text, names)
    assert not worker.sentinel.exists(), f"input executed code: {text[:200]!r}"
    status = rep["status"]
    assert status in ("valid", "ExprError", "SpecError"), \
        f"{status} on input {text[:300]!r}: {rep.get('message', rep)}"
    if status == "valid":
        RESULTS["valid"] += 1
        if "derive_s" in rep:
            DERIVE_SECONDS.append(rep["derive_s"])
    else:
        msg = rep["message"]
        assert msg and "\n" not in msg and "Traceback" not in msg, msg
        if op == "spec" and status == "SpecError" and rep.get("key"):
            key = rep["key"]      # shown escaped when it holds a newline or another control
            shown = key if key.isprintable() else key.encode("unicode_escape").decode("ascii")
            assert msg.startswith(shown + ": "), msg
        RESULTS[_reason(rep)] += 1
    return rep


# ---------------------------------------------------------------------------
# strategies
# ---------------------------------------------------------------------------

LOOKALIKES = ["х", "ｘ", "𝑥", "\u2212", "\u00a0", "ⅰ", "𝟙", "\ufeff", "\u200b", "ı", "ᵢ",
              "\u202e", "\x00", "\r", "\n", "\t", "\\", "'", '"', "#", "٣", "½", "∞"]
PAYLOADS = ["__import__('os').system('touch PWNED')", "open('PWNED', 'w')",
            "exec(\"open('PWNED','w')\")", "eval('1')", "getattr(x, 'real')",
            "x.__class__.__bases__", "(lambda: open('PWNED','w'))()", "[c for c in ()]",
            "globals()", "breakpoint()", "f'{x}'", "(x := 1)", "*x", "x if t else y",
            "b'1'", "...", "{1: 2}", "{x}", "(x, y)", "x[0]", "not x", "~x", "x @ y",
            "x // y", "x % y", "x < y", "x and y", "x is y", "__builtins__", "sin.__call__(x)"]
LITERALS = ["1e309", "-1e309", "1e-400", "nan", "inf", "1_000", "0x10", "0o7", "0b1", "1j",
            "1.0000001", "-0.0", "9" * 39, "9" * 41, "1" + "0" * 15, "1" + "0" * 16,
            "0.000000000000001", "1e15", "1e16", "123456789.123456789", "0.5e-300", "00"]
FUNCS = ["sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "atan", "sinh", "cosh", "abs"]

leaf = st.one_of(
    st.sampled_from(["x", "y", "t", "i", "pi", "z", "r", "os", "self", "e", "sin"]),
    st.integers(-10 ** 42, 10 ** 42).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(LITERALS),
    st.sampled_from(LOOKALIKES),
)


def _grow(children):
    return st.one_of(
        st.tuples(children, st.sampled_from(["+", "-", "*", "/", "**", "//", "%", "@", "<"]),
                  children).map(lambda a: f"({a[0]} {a[1]} {a[2]})"),
        st.tuples(st.sampled_from(FUNCS + ["eval", "__import__", "open", "max"]), children)
        .map(lambda a: f"{a[0]}({a[1]})"),
        st.tuples(st.sampled_from(["-", "+", "~", "not "]), children).map(lambda a: a[0] + a[1]),
        st.tuples(children, st.integers(-40, 40)).map(lambda a: f"({a[0]})**{a[1]}"),
        st.tuples(children, children).map(lambda a: f"sin({a[0]}, {a[1]})"),
    )


def _explosive():
    """Expressions whose derivatives grow fast with a size parameter."""
    k = st.integers(1, 90)
    return st.one_of(
        st.tuples(st.sampled_from(FUNCS), k, st.sampled_from(["x", "x*t", "x + y", "t"]))
        .map(lambda a: f"{a[0]}(" * a[1] + a[2] + ")" * a[1]),
        k.map(lambda n: "(" * n + "x" + "**32)" * n),
        k.map(lambda n: "(" * n + "x" + "**-0.5)" * n),
        k.map(lambda n: "*".join(f"(x + {j})" for j in range(1, n + 1))),
        k.map(lambda n: "*".join(f"exp({j}*x*t)" for j in range(1, n + 1))),
        k.map(lambda n: "(" * n + "1.0000001" + "**32)" * n),
        k.map(lambda n: "(" * n + "2" + "**2)" * n),
        st.integers(1, 6).map(lambda n: "x" + "**x" * n),
        st.integers(100, 6000).map(lambda n: "+".join(["x*y"] * n)),
        st.integers(60, 3000).map(lambda n: "(" * n + "x" + ")" * n),
        st.integers(60, 3000).map(lambda n: "-" * n + "x"),
        st.integers(20000, 25000).map(lambda n: "x" * n),
    )


def _mutate(base):
    """Insert, delete or replace one character (often a look-alike or a payload)."""
    return st.tuples(base, st.integers(0, 10 ** 6), st.integers(0, 3),
                     st.sampled_from(LOOKALIKES + PAYLOADS + ["(", ")", "**", "e", "."])).map(
        lambda a: _apply(*a))


def _apply(s, pos, kind, ins):
    p = pos % (len(s) + 1)
    if kind == 0:
        return s[:p] + ins + s[p:]
    if kind == 1:
        return s[:p] + s[p + 1:]
    if kind == 2:
        return s[:p] + ins + s[p + 1:]
    return s + ins


exprs_grammar = st.recursive(leaf, _grow, max_leaves=12)
hostile_exprs = st.one_of(
    st.text(max_size=200),
    st.text(alphabet=st.characters(codec="ascii"), max_size=200),
    exprs_grammar,
    _explosive(),
    st.sampled_from(PAYLOADS),
    _mutate(st.one_of(exprs_grammar, st.sampled_from(PAYLOADS))),
)

BASE = {
    "name": "fz", "dynamics": "double", "agents": 3, "state": ["x", "y"],
    "cost": "(x - i*sin(t))**2 + (y - cos(t))**2",
    "gains": {"alpha": 1.0, "beta": 2.0},
    "swarm": {"radius": 5.0, "spacing": 0.5},
    "simulation": {"t_end": 1.0, "dt": 0.01},
}

hostile_values = st.one_of(
    st.sampled_from([0, -1, 1, 2, 10 ** 5, 10 ** 5 + 1, 2 ** 63 - 1, 2 ** 63, -2 ** 63, 10 ** 30,
                     float("nan"), float("inf"), float("-inf"), 1e308, 5e-324, -0.0, True,
                     "single", "double", "barrier", "euler", "", "x", "t", "i", "pi", "sin",
                     "v_x", "int", "x y", [], [[]], {}, {"initial": "r", "other": "r"},
                     ["x", "x"], ["x", "t"]]),
    st.integers(), st.floats(), st.text(max_size=30),
    hostile_exprs,
    st.lists(st.sampled_from(["x", "y", "z", "w", "v_x"]), max_size=5),
    st.integers(60, 70).filter(lambda m: m > 64).map(lambda m: [f"q{k}" for k in range(m)]),
    st.integers(1, 8).map(lambda n: [[0.0, 0.0]] * n),
    st.integers(1, 4).map(lambda n: [[float(k) * 4.0, 0.0] for k in range(n)]),
    st.integers(1, 60).map(lambda n: {"k" * n: {"k": 1}}),
)

KEYS = [("name",), ("dynamics",), ("agents",), ("state",), ("cost",), ("gains",),
        ("gains", "alpha"), ("gains", "beta"), ("gains", "tau"), ("swarm", "radius"),
        ("swarm", "spacing"), ("swarm", "potential"), ("simulation", "t_end"),
        ("simulation", "dt"), ("simulation", "seed"), ("simulation", "positions"),
        ("simulation", "velocities"), ("simulation", "integrator"),
        ("simulation", "record_every"), ("simulation", "initial_box"), ("checks", "x_box"),
        ("agent", "2", "cost"), ("agent", "0", "cost"), ("agent", "99", "cost"), ("extra",),
        ("swarm", "potential", "initial"), ("gains", "gamma")]


KNOWN_KEYS = {".".join(k) for k in KEYS} | {
    "agent.K", "agent.K.cost", "state[K]", "simulation.positions[K]",
    "simulation.positions[K][K]", "simulation.velocities[K]", "simulation.velocities[K][K]",
    "swarm.potential.other", "gains", "swarm", "simulation", "checks", "agent"}


# This writer stays (symbolic.spec.dump_spec writes only valid Problems): the hostile
# dicts hold what no Problem can — nan/inf, wrong types (bools, tables where numbers
# go), unknown and quoted keys, empty tables, inline tables.  Its scalars are written
# by the spec writer's own TOML primitives (toml_string, toml_float), so a hostile
# value reaches the validator exactly; only a lone surrogate, which no TOML string
# can hold, falls back to JSON escapes (deliberately unreadable TOML).


def _toml_string(s: str) -> str:
    try:
        return toml_string(s)
    except ValueError:
        return json.dumps(s)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v != v:
            return "nan"
        if v in (float("inf"), float("-inf")):
            return "inf" if v > 0 else "-inf"
        return toml_float(v)
    if isinstance(v, str):
        return _toml_string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_string(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_dumps(d: dict, prefix: str = "") -> str:
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict) and all(not isinstance(x, dict) or x for x in v.values()) and v:
            tables.append((k, v))
        else:
            lines.append(f"{_toml_string(k)} = {_toml_value(v)}")
    out = "\n".join(lines) + "\n"
    for k, v in tables:
        name = f"{prefix}.{_toml_string(k)}" if prefix else _toml_string(k)
        out += f"[{name}]\n" + toml_dumps(v, name)
    return out


@st.composite
def spec_texts(draw):
    d = json.loads(json.dumps(BASE))
    if draw(st.booleans()):
        d["dynamics"] = "single"
        d["gains"]["tau"] = 1.0
    for _ in range(draw(st.integers(0, 3))):
        path = draw(st.sampled_from(KEYS))
        value = draw(hostile_values)
        node = d
        for p in path[:-1]:
            if not isinstance(node.get(p), dict):
                node[p] = {}
            node = node[p]
        node[path[-1]] = value
    text = toml_dumps(d)
    mutation = draw(st.integers(0, 9))
    lines = text.splitlines()
    if mutation == 0 and lines:       # duplicate a line: duplicate key / table
        k = draw(st.integers(0, len(lines) - 1))
        lines.insert(k, lines[k])
    elif mutation == 1 and lines:     # drop a line
        del lines[draw(st.integers(0, len(lines) - 1))]
    elif mutation == 2:               # junk or deep nesting appended
        lines.append(draw(st.sampled_from([
            "deep = " + "[" * 5000 + "]" * 5000, "deep = " + "{a = " * 2000 + "1" + "}" * 2000,
            "x = 1979-05-27T07:32:00Z", "cost = 1", "[gains]", "[[agent]]", "\x00", "\ufeffname = 1",
            "big = 1" + "0" * 5000, "f = 1e99999", "s = '" + "a" * 100000 + "'",
            "a.b.c.d.e.f.g.h = 1", '"name" = "other"'])))
    elif mutation == 3:
        text2 = "\n".join(lines)
        return _apply(text2, draw(st.integers(0, 10 ** 6)), draw(st.integers(0, 3)),
                      draw(st.sampled_from(LOOKALIKES + ["=", "[", "]", '"', "'''"])))
    return "\n".join(lines) + "\n"


FUZZ = settings(max_examples=400, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much])


# ---------------------------------------------------------------------------
# property tests
# ---------------------------------------------------------------------------


@FUZZ
@given(hostile_exprs)
@example("((((1.0000001**32)**32)**32)**32)")        # found: 30 s and GBs in the parser
@example("(((((1.0000001**32)**32)**32)**32)**32)")
@example("__import__('os').system('touch PWNED')")
def test_expression_parser_survives_hostile_text(worker, src):
    check(worker, "expr", src)


def _cost_spec(cost: str, **over) -> str:
    d = json.loads(json.dumps(BASE))
    d["cost"] = cost
    d.update(over)
    return toml_dumps(d)


@settings(FUZZ, max_examples=150)
@given(hostile_exprs)
@example("exp(" * 20 + "x*t" + ")" * 20)               # found: derive > 60 s
@example("exp(" * 60 + "x" + ")" * 60 + " + y**2")      # found: derive > 5 min
@example("*".join(f"(x + {j})" for j in range(1, 41)))  # found: derive > 150 s
def test_costs_derive_or_are_rejected(worker, cost):
    """Every cost the loader accepts derives (bounded); the others are SpecErrors."""
    check(worker, "spec", _cost_spec(cost))


@FUZZ
@given(spec_texts())
@example(toml_dumps(BASE) + "big = 1" + "0" * 5000 + "\n")   # found: ValueError from tomllib
def test_spec_loader_survives_hostile_toml(worker, text):
    check(worker, "spec", text)


@settings(FUZZ, max_examples=40)
@given(st.sampled_from([2, 3, 1000, 2000, 10 ** 5, 10 ** 5 + 1, 10 ** 9, 2 ** 63, 10 ** 100]),
       st.sampled_from([1, 2, 3, 8, 65, 70, 10 ** 4]), st.booleans())
@example(10 ** 5, 2, True)     # found: 100000 agents with an i-dependent cost, derive > 20 min
def test_enormous_N_and_m(worker, N, m, uses_i):
    state = [f"q{k}" for k in range(m)]
    cost = " + ".join(f"(q{k} - {'i*' if uses_i else ''}sin(t))**2" for k in range(m))
    rep = check(worker, "spec", _cost_spec(cost, agents=N, state=state))
    if N > 10 ** 5 or m > 64:
        assert rep["status"] == "SpecError"


# ---------------------------------------------------------------------------
# pinned regressions (root causes fixed in symbolic/expr.py and symbolic/spec.py)
# ---------------------------------------------------------------------------


def test_near_one_constant_powers_are_rejected_not_computed():
    """((1.0000001**32)**32)**32 ... computed exact fractions of millions of digits
    before any magnitude check (30 s for four levels, memory exhaustion for five)."""
    for depth in (2, 3, 6, 30):
        src = "(" * depth + "1.0000001" + "**32)" * depth
        with pytest.raises(ExprError) as err:
            parse(src, NAMES)
        assert str(err.value) == (f"constant too large to keep exactly (more than "
                                  f"{MAX_CONST_BITS} bits) '(1.0000001**32)**32' at column "
                                  f"{depth}")
    assert parse("1.0000001**32", NAMES).tree is not None   # one level is fine


@pytest.mark.parametrize("cost, key, fragment", [
    ("exp(" * 20 + "x*t" + ")" * 20, "cost", "too complex to differentiate"),
    ("*".join(f"(x + {j})" for j in range(1, 41)), "cost", "too complex to differentiate"),
    ("exp((" + "+".join(f"q{k}" for k in range(64)) + ")/64)", "cost",
     "too complex to differentiate"),
])
def test_explosive_derivatives_are_spec_errors(cost, key, fragment):
    state = [f"q{k}" for k in range(64)] if "q0" in cost else ["x", "y"]
    with pytest.raises(SpecError) as err:
        parse_spec(_cost_spec(cost, state=state))
    assert err.value.key == key and fragment in str(err.value)
    assert f"(limit {float(MAX_DERIVE_WORK):.2g})" in str(err.value)


def test_many_agents_with_indexed_cost_is_a_spec_error():
    with pytest.raises(SpecError) as err:
        parse_spec(_cost_spec("(x - i*sin(t))**2 + (y - i)**2", agents=100000))
    assert str(err.value).startswith(
        "agents: derivation too large: 100000 agents whose cost uses the agent index i are "
        "derived one by one")
    # the same number of agents sharing a cost without i derives once: accepted
    assert parse_spec(_cost_spec("(x - sin(t))**2 + (y - 1)**2", agents=100000)).N == 100000


def test_paper_and_large_legitimate_specs_stay_accepted():
    for f in ("paper_single.toml", "paper_double.toml"):
        parse_spec((ROOT / "examples" / f).read_text())
    m = 24
    quad = " + ".join(f"{(a + b) % 5 + 1}*q{a}*q{b}" for a in range(m) for b in range(a, m))
    parse_spec(_cost_spec(quad, state=[f"q{k}" for k in range(m)]))  # docs/explanation/derivation.md: dense 24-dim
    parse_spec(_cost_spec("exp(exp(exp(x*t))) + y**2"))
    parse_spec(_cost_spec("(x + y)**2 + (x - sin(t))**4 + log(1 + exp(y))", agents=1000))


# ---------------------------------------------------------------------------
# atheris (coverage-guided, bounded run in a subprocess: libFuzzer exits the process)
# ---------------------------------------------------------------------------

ATHERIS = textwrap.dedent(r'''
    import json, os, sys
    import atheris
    import sympy, tomllib  # imported before instrumentation: only symbolic/ is instrumented
    with atheris.instrument_imports(include=["symbolic"]):
        from symbolic.expr import ExprError, parse
        from symbolic.spec import SpecError, parse_spec, toml_string
    COUNTS = {"valid": 0, "ExprError": 0, "SpecError": 0, "runs": 0}
    BASE = open(sys.argv[1]).read()
    STATS = sys.argv[2]

    def one(data):
        fdp = atheris.FuzzedDataProvider(data)
        mode = fdp.ConsumeIntInRange(0, 2)
        text = fdp.ConsumeUnicodeNoSurrogates(4000)
        COUNTS["runs"] += 1
        try:
            if mode == 0:
                parse(text, frozenset({"x", "y", "t", "i"}))
            elif mode == 1:
                parse_spec(text)
            else:  # the text replaces the cost of a valid spec
                parse_spec(BASE.replace("COST", toml_string(text)))
            COUNTS["valid"] += 1
        except ExprError:
            COUNTS["ExprError"] += 1
        except SpecError:
            COUNTS["SpecError"] += 1
        if os.path.exists("PWNED"):
            raise RuntimeError("input executed code")
        if COUNTS["runs"] % 250 == 0:
            with open(STATS, "w") as f:
                json.dump(COUNTS, f)

    atheris.Setup([sys.argv[0], *sys.argv[3:]], one)
    atheris.Fuzz()
''')


def test_atheris_bounded_run(tmp_path):
    base = tmp_path / "base.toml"
    base.write_text(toml_dumps(dict(BASE, cost="COST")).replace('"COST"', "COST"))
    corpus = tmp_path / "corpus"
    corpus.mkdir()
    for k, s in enumerate(["(x - i*sin(0.2*t))**2 + y**2", "exp(exp(x))", "x**32",
                           (ROOT / "examples/paper_double.toml").read_text()]):
        (corpus / f"seed{k}").write_bytes(b"\x00\x00" + s.encode())
    stats = tmp_path / "stats.json"
    runs = 10000
    proc = subprocess.run(
        [sys.executable, "-c", ATHERIS, str(base), str(stats), f"-runs={runs}", "-seed=8",
         "-max_len=4096", "-timeout=30", "-rss_limit_mb=3072", str(corpus)],
        cwd=tmp_path, capture_output=True, text=True, timeout=900,
        env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert proc.returncode == 0, proc.stderr[-4000:]
    assert f"Done {runs} runs" in proc.stderr
    assert not (tmp_path / "PWNED").exists()
    counts = json.loads(stats.read_text())
    assert counts["runs"] >= runs - 250
    RESULTS["atheris valid"] += counts["valid"]
    RESULTS["atheris ExprError"] += counts["ExprError"]
    RESULTS["atheris SpecError"] += counts["SpecError"]
