"""The SymPy C backend (codegen/sympy): the generated C compiles warning-free as
strict C99 and agrees with exact SymPy evaluation of the derivation.

Each cost family is derived, generated, compiled (``-std=c99 -pedantic -Wall
-Wextra -Werror -O2 -c``) and loaded as a shared library once per session
(:class:`codegen.compiled.CompiledController`, which compiles with the same flags).
Hypothesis draws points; every output is compared with SymPy's exact value
(Program.evaluate / ``.xreplace(...).evalf(30)`` at the same doubles): relative
error <= 1e-12 where |value| > 1e-8.  NAME_control is compared with a direct NumPy
evaluation of Eq. (usingleswarm) / Eq. (uswarm).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from common import spec_text
from codegen import CodegenError
from codegen.compiled import CompiledController
from codegen.emit import generate as emit_generate
from codegen.sympy import SympyConfig, generate
from codegen.sympy.body import build_body
from codegen.c.printer import TvswarmC99Printer, double_literal
from codegen.c.real import Real
from symbolic.derive import derive
from symbolic.spec import load_spec, parse_spec

ROOT = Path(__file__).resolve().parent.parent
CC = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2"]

assert CC is not None, "tvswarm needs a C compiler (cc) on PATH; none was found"

# TVSWARM_CODEGEN_EXAMPLES raises the number of Hypothesis examples for a soak run.
HYP = settings(deadline=None, max_examples=int(os.environ.get("TVSWARM_CODEGEN_EXAMPLES", "25")),
               suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


# ---------------------------------------------------------------------------
# cost families
# ---------------------------------------------------------------------------


def _spec(name: str, dynamics: str, state: list[str], cost: str, agents: int = 3,
          agent_costs: dict[int, str] | None = None, potential: dict | None = None) -> str:
    """A family's spec as TOML (:func:`common.spec_text`, written by symbolic.spec.dump_spec)."""
    return spec_text(name=name, dynamics=dynamics, agents=agents, state=state, cost=cost,
                     agent_costs=agent_costs, alpha=1.5, beta=2.5,
                     tau=0.7 if dynamics == "single" else None, radius=5.0, spacing=0.5,
                     potential=potential or None)


FAMILIES: dict[str, str | Path] = {
    "paper_single": ROOT / "examples" / "paper_single.toml",
    "paper_double": ROOT / "examples" / "paper_double.toml",
    # m = 1, non-quadratic, time-varying, agent-specific through i
    "nq_double_m1": _spec("nq_double_m1", "double", ["p"],
                          "cosh(p - sin(t)) + i*p**2 + exp(p/3) + log(1 + exp(p*t/4))"),
    # m = 2, x**4 + softplus + cosh, agent 2 has its own cost, agents 1 and 3 share one
    "nq_single_m2": _spec("nq_single_m2", "single", ["a", "b"],
                          "a**4 + log(1 + exp(a + b)) + cosh(0.3*b - t) + a**2 + b**2",
                          agent_costs={2: "(a - t)**2 + 2*b**2 + a*b/2 + exp(b/5)"}),
    # m = 2, log-cosh and softplus (codegen.sympy.rewrite: tanh for sinh/cosh, one exp per
    # core, the logistic e/(1 + e) and its square), agent-specific through i
    "smooth_double_m2": _spec("smooth_double_m2", "double", ["a", "b"],
                              "log(cosh(a - sin(t))) + log(1 + exp(b - t)) + exp(2*(b - t))/8"
                              " + i*(a**2 + b**2)/4 + a*b/8"),
    # m = 3, double integrator, every agent different, mixed time dependence
    "nq_double_m3": _spec("nq_double_m3", "double", ["a", "b", "c"],
                          "a**4/4 + b**2 + c**2 + (a + b + c - t)**2 + log(1 + exp(a - b))"
                          " + i*sqrt(1 + c**2) + atan(t)*a"),
    # m = 4, single integrator, a high power (repeated squaring) and a user potential
    "nq_single_m4": _spec("nq_single_m4", "single", ["a", "b", "c", "e"],
                          "a**4 + b**4/4 + log(1 + exp(a + b - c)) + cosh(0.3*c - t) "
                          "+ i*(a**2 + b**2 + c**2 + e**2) + e*a*sin(t)/5 + exp(e/3) "
                          "+ (e/4)**12",
                          potential={"initial": "(r - d)**2/(r*(R - r))", "other": "(r - d)**2/r"}),
}


class Built:
    def __init__(self, family: str, derivation, folder: Path, lib: CompiledController,
                 files: list[Path]):
        self.family = family
        self.d = derivation
        self.p = derivation.problem
        self.folder = folder
        self.lib = lib
        self.files = files


def _compile_strict(c_file: Path) -> None:
    obj = c_file.with_suffix(".o")
    r = subprocess.run([CC, *STRICT, "-c", str(c_file), "-o", str(obj)],
                       capture_output=True, text=True)
    assert r.returncode == 0, f"{c_file.name} does not compile cleanly:\n{r.stderr}"
    assert r.stderr == "", r.stderr


@pytest.fixture(scope="session")
def build(tmp_path_factory):
    cache: dict[str, Built] = {}

    def get(family: str) -> Built:
        if family in cache:
            return cache[family]
        src = FAMILIES[family]
        problem = load_spec(src) if isinstance(src, Path) else parse_spec(src)
        der = derive(problem)
        folder = tmp_path_factory.mktemp(family)
        files = generate(der, folder)
        c_file = folder / f"{problem.name}.c"
        _compile_strict(c_file)
        lib = CompiledController(der, "sympy",
                                 build_dir=tmp_path_factory.mktemp(f"{family}-so"))
        cache[family] = Built(family, der, folder, lib, files)
        return cache[family]

    return get


# ---------------------------------------------------------------------------
# exact references
# ---------------------------------------------------------------------------


def _q(x: float) -> sp.Rational:
    return sp.Rational(Fraction(x))  # the exact value of the double


def _env(b: Built, t, x, v):
    sy = b.d.symbols
    env = {sy.t: _q(t)}
    env.update({s: _q(val) for s, val in zip(sy.x, x)})
    env.update({s: _q(val) for s, val in zip(sy.v, v)})
    return env


def _exact(matrix, env) -> np.ndarray:
    return np.array([float(sp.N(e.xreplace(env), 30)) for e in matrix])


def _program(prog, env) -> np.ndarray:
    return np.array([float(e) for e in prog.evaluate(env, 30)])


def assert_close(got, want, what: str) -> None:
    """Relative error <= 1e-12 where |value| > 1e-8.  Values that come out of a
    cancellation (e.g. 2(a + b - t) at a + b ~ t, or the non-initial potential
    near its minimum, a sum of O(10) terms) carry an absolute rounding error of a
    few ulps of the *terms*, so every component is also allowed an absolute
    1e-14 (1 + max_k |value_k|): eleven orders of magnitude below any printing or
    CSE mistake, which shows up as an O(1) relative error."""
    got, want = np.asarray(got, float).ravel(), np.asarray(want, float).ravel()
    assert got.shape == want.shape, what
    floor = 1e-14 * (1.0 + (float(np.max(np.abs(want))) if want.size else 0.0))
    for k, (g, w) in enumerate(zip(got, want)):
        assert math.isfinite(g), f"{what}[{k}]: C gave {g}, exact {w}"
        if abs(w) > 1e-8:
            assert abs(g - w) <= 1e-12 * abs(w) + floor, \
                f"{what}[{k}]: C {g!r} vs exact {w!r} (rel err {abs(g - w) / abs(w):.3e})"
        else:
            assert abs(g - w) <= 1e-12, f"{what}[{k}]: C {g!r} vs exact {w!r}"


def coords(m: int, lo: float = -3.0, hi: float = 3.0):
    return st.lists(st.floats(lo, hi, allow_nan=False, allow_infinity=False), min_size=m, max_size=m)


def vectors_at_radius(m: int, r_lo: float, r_hi: float):
    """rel with |rel| in [r_lo, r_hi]."""
    def make(args):
        direction, radius = args
        u = np.array(direction)
        n = float(np.linalg.norm(u))
        return [float(c) for c in u / n * radius]
    return st.tuples(
        st.lists(st.floats(-1, 1, allow_nan=False), min_size=m, max_size=m).filter(
            lambda u: float(np.linalg.norm(u)) > 0.1),
        st.floats(r_lo, r_hi),
    ).map(make)


# ---------------------------------------------------------------------------
# compile + agreement with exact SymPy
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_compiles_strict_and_makefile(build, family):
    b = build(family)
    names = sorted(p.name for p in b.files)
    assert names == sorted(["Makefile", f"{b.p.name}.c", f"{b.p.name}.h"])
    # the header compiles on its own (C99, pedantic)
    probe = b.folder / "probe.c"
    probe.write_text(f'#include "{b.p.name}.h"\n'
                     f'int probe(void) {{ return {b.p.name.upper()}_N; }}\n')
    _compile_strict(probe)


def test_makefile_builds_static_library(build, tmp_path):
    make = shutil.which("make")
    assert make is not None, "make is required (the generated Makefile is part of the API)"
    b = build("paper_double")
    folder = tmp_path / "lib"
    shutil.copytree(b.folder, folder, ignore=shutil.ignore_patterns("*.o", "*.so", "probe.*"))
    r = subprocess.run([make, "-C", str(folder)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert (folder / "libpaper_double.a").exists()
    assert "warning" not in (r.stdout + r.stderr)


def check_agent_terms(b: Built, i: int, t: float, x, v) -> None:
    env = _env(b, t, x, v)
    a = b.d.agent(i)
    assert_close(b.lib.grad(i, t, x), _exact(a.grad, env), "grad")
    assert_close(b.lib.hessian(i, t, x), _exact(a.hessian, env), "hessian")
    assert_close(b.lib.phi(i, t, x, v), _program(a.phi(b.p.dynamics), env), "phi")
    if b.p.dynamics == "double":
        assert_close(b.lib.S(i, t, x, v), _program(a.S, env), "S")
    else:
        assert list(b.lib.S(i, t, x, v)) == [0.0] * b.p.m


def check_potential(b: Built, rel, initial: bool) -> None:
    pot = b.d.potential
    qrel = {s: _q(c) for s, c in zip(pot.rel, rel)}
    r_exact = sp.sqrt(sum(q ** 2 for q in qrel.values()))
    want_v = float(sp.N(pot.value(initial).xreplace({pot.r: r_exact}), 30))
    assert_close([b.lib.potential(rel, initial)], [want_v], "potential")
    assert_close(b.lib.potential_grad(rel, initial), _exact(pot.grad(initial), qrel),
                 "potential_grad")


@pytest.mark.parametrize("family", sorted(FAMILIES))
@HYP
@given(data=st.data())
def test_agent_terms_match_exact(build, family, data):
    b = build(family)
    m, N = b.p.m, b.p.N
    i = data.draw(st.integers(1, N), label="i")
    t = data.draw(st.floats(0.0, 10.0), label="t")
    x = data.draw(coords(m), label="x")
    v = data.draw(coords(m, -2.0, 2.0), label="v")
    check_agent_terms(b, i, t, x, v)


@pytest.mark.parametrize("family", sorted(FAMILIES))
@HYP
@given(data=st.data())
def test_potential_matches_exact(build, family, data):
    b = build(family)
    R = float(b.d.potential.R)
    initial = data.draw(st.booleans(), label="initial")
    rel = data.draw(vectors_at_radius(b.p.m, 0.1, 0.95 * R if initial else 2.0 * R), label="rel")
    # other pairs: V is cut off at r = R, where a spec's own V may have a kink (dV/dr
    # jumps to 0); within rounding of |rel| the C and the exact side may sit on either
    # side of it (found by Hypothesis: rel = [0, 0, 5, 1e-59] at R = 5)
    assume(initial or abs(float(np.linalg.norm(rel)) - R) > 1e-9 * R)
    check_potential(b, rel, initial)


# Counterexamples Hypothesis found (draws through st.data() cannot be pinned with
# @example, so they are replayed here).  Both are cancellations, covered by the
# absolute floor of assert_close.
def test_pinned_counterexamples(build):
    # 2(a + b + c - t) at a + b = t + 1e-4
    check_agent_terms(build("nq_double_m3"), 1, 3.0, [0.0001, 3.0, 0.0], [0.0, 0.0, 0.0])
    # non-initial potential near its minimum r = d, a sum of O(10) terms
    check_potential(build("nq_single_m2"), [0.0, 0.50390625], False)
    # -a/b**2 printed as -a/b*b (fixed: product powers are always bracketed)
    check_agent_terms(build("nq_double_m1"), 1, 1.0, [0.0], [0.0])


def _dV_numpy(rel: np.ndarray, initial: bool, R: float, d: float) -> np.ndarray:
    """∂V_ij/∂x_i of docs/design.md's default barrier, straight from its formulas."""
    r = float(np.linalg.norm(rel))
    if initial:
        dv = (r - d) * (R * (r + d) - 2 * d * r) / (r ** 2 * (R - r) ** 2)
    else:
        dv = (r - d) * (R - r) ** 2 / r ** 2 if r < R else 0.0
    return dv * rel / r


BARRIER_FAMILIES = sorted(k for k in FAMILIES if k != "nq_single_m4")


@pytest.mark.parametrize("family", BARRIER_FAMILIES)
@HYP
@given(data=st.data())
def test_control_matches_numpy(build, family, data):
    b = build(family)
    p, m = b.p, b.p.m
    R, d = p.swarm.R, p.swarm.d
    alpha, beta = p.gains.alpha, p.gains.beta
    i = data.draw(st.integers(1, p.N), label="i")
    t = data.draw(st.floats(0.0, 10.0), label="t")
    x = data.draw(coords(m), label="x")
    v = data.draw(coords(m, -2.0, 2.0), label="v")
    n = data.draw(st.integers(0, 5), label="n")
    initial = data.draw(st.lists(st.booleans(), min_size=n, max_size=n), label="initial")
    rel_x = [data.draw(vectors_at_radius(m, 0.2, 0.9 * R if ini else 1.6 * R), label="rel_x")
             for ini in initial]
    rel_v = [data.draw(st.lists(st.sampled_from([0.0, 0.5, -1.25]) | st.floats(-2, 2),
                                min_size=m, max_size=m), label="rel_v") for _ in initial]
    got = b.lib.control(i, t, x, v, rel_x, rel_v, initial)

    phi = _program(b.d.agent(i).phi(p.dynamics), _env(b, t, x, v))
    terms = [_dV_numpy(np.array(r), ini, R, d) for r, ini in zip(rel_x, initial)]
    s = np.sum(terms, axis=0) if terms else np.zeros(m)
    scale = 1.0 + np.abs(phi) + (np.sum(np.abs(terms), axis=0) if terms else 0.0)
    if p.dynamics == "single":
        # sgn(s) is ill-posed where s vanishes up to rounding: skip those draws
        assume(all(sk == 0.0 or abs(sk) > 1e-9 * sc for sk, sc in zip(s, scale)))
        want = -alpha * s - beta * np.sign(s) + phi
        scale = scale * (1 + alpha) + beta
    else:
        w = np.sum(rel_v, axis=0) if n else np.zeros(m)
        z = np.sum(np.sign(rel_v), axis=0) if n else np.zeros(m)
        want = -s - alpha * w - beta * z + phi
        scale = scale + alpha * (np.sum(np.abs(rel_v), axis=0) if n else 0.0) + beta * n
    assert np.all(np.abs(got - want) <= 1e-11 * scale), (got, want)


@pytest.mark.parametrize("family", ["paper_single", "paper_double"])
def test_control_without_neighbours_is_phi(build, family):
    """n = 0: the sums vanish and sgn(0) = 0, so u_i = phi_i exactly."""
    b = build(family)
    x, v = [0.3, -1.2], [0.5, 0.25]
    for i in range(1, b.p.N + 1):
        assert list(b.lib.control(i, 1.5, x, v, [], [], [])) == list(b.lib.phi(i, 1.5, x, v))


@pytest.mark.parametrize("family", ["paper_double", "nq_single_m2"])
def test_agent_out_of_range_is_nan(build, family):
    b = build(family)
    m, N = b.p.m, b.p.N
    x, v = [0.1] * m, [0.2] * m
    for i in (0, -1, N + 1, 10 ** 6):
        c = b.lib.unchecked          # the binding would refuse i outside 1..N
        for out in (c.grad(i, 0.5, x), c.hessian(i, 0.5, x), c.phi(i, 0.5, x, v),
                    c.S(i, 0.5, x, v), c.control(i, 0.5, x, v, [[1.0] * m], [[0.0] * m],
                                                 [True])):
            assert np.all(np.isnan(out)), (i, out)


@pytest.mark.parametrize("family", ["paper_single", "nq_double_m3"])
def test_non_finite_input_propagates_without_crash(build, family):
    b = build(family)
    m = b.p.m
    nan, inf = float("nan"), float("inf")
    assert np.all(np.isnan(b.lib.grad(1, 0.5, [nan] * m)))
    assert np.all(np.isnan(b.lib.phi(1, nan, [0.0] * m, [0.0] * m)))
    assert np.all(np.isnan(b.lib.potential_grad([nan] * m, True)))
    assert math.isnan(b.lib.potential([nan] * m, True))
    # documented exception: a comparison with NaN takes the last Piecewise branch
    assert list(b.lib.potential_grad([nan] * m, False)) == [0.0] * m
    b.lib.hessian(1, inf, [inf] * m)
    b.lib.control(1, inf, [inf] * m, [nan] * m, [[nan] * m], [[inf] * m], [False])


# ---------------------------------------------------------------------------
# shape of the generated code
# ---------------------------------------------------------------------------

INT_POW = re.compile(r"\bpow\s*\((?:[^()]|\([^()]*\))*,\s*[-+]?\(?\s*\d+(?:\.0*)?\s*\)?\s*\)")


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_code_shape(build, family):
    b = build(family)
    n = b.p.name
    c = (b.folder / f"{n}.c").read_text()
    h = (b.folder / f"{n}.h").read_text()
    for text in (c, h):
        assert not re.search(r"\b(malloc|calloc|realloc|free|alloca)\s*\(", text)
        assert not INT_POW.search(text), INT_POW.search(text).group(0)
        assert "M_PI" not in text
        assert text.isascii()
    assert re.findall(r"#include\s*[<\"]([^>\"]+)[>\"]", c) == ["math.h", f"{n}.h"]
    assert re.findall(r"#include", h) == []
    # no file-scope variables: every top-level line is a comment, preprocessor line,
    # function header or brace
    for line in c.splitlines():
        if line and not line[0].isspace() and not line.startswith(("/*", " *", "#", "{", "}")):
            assert "(" in line and not line.rstrip().endswith(";"), line
    # every function has a docstring with its ops count just above it
    defs = [mo.start() for mo in re.finditer(rf"^(?:static )?(?:void|{n}_real) \w+\(", c, re.M)]
    assert defs
    for pos in defs:
        before = c[:pos].rstrip()
        assert before.endswith("*/"), c[pos:pos + 80]
        doc = before[before.rfind("/*"):]
        assert re.search(r"Total ops: \d+", doc), doc
    # the public API, exactly
    P = f"const {n}_params *p, "     # the run-time form (codegen.c.params)
    for proto in (f"void {n}_grad({P}int i, double t, const double *x, double *grad);",
                  f"void {n}_hessian({P}int i, double t, const double *x, double *hess);",
                  f"void {n}_phi({P}int i, double t, const double *x, const double *v, double *phi);",
                  f"void {n}_S({P}int i, double t, const double *x, const double *v, double *S);",
                  f"double {n}_potential(const double *rel, int initial, double R, double d);",
                  f"void {n}_potential_grad(const double *rel, int initial, double R, double d, "
                  f"double *out);",
                  f"{n}_params {n}_params_default(void);"):
        proto = re.sub(r"\bdouble\b", f"{n}_real", proto)     # the spec's real type
        assert proto in h, proto
    assert (f"void {n}_control({P}const {n}_agent *ag, const {n}_neighbours *nb, "
            f"{n}_real *u);") in h
    for macro in ("N", "M", "DYNAMICS", "ALPHA", "BETA", "R", "D"):
        assert re.search(rf"^#define {n.upper()}_{macro} ", h, re.M), macro
    # tau only where phi_i has it (single integrator)
    assert bool(re.search(rf"^#define {n.upper()}_TAU ", h, re.M)) == (b.p.dynamics == "single")


def test_shared_agents_share_one_function(build):
    b = build("nq_single_m2")  # agents 1 and 3 have the same cost, agent 2 its own
    c = (b.folder / "nq_single_m2.c").read_text()
    assert "static void nq_single_m2_phi_agent1(" in c
    assert "static void nq_single_m2_phi_agent2(" in c
    assert "nq_single_m2_phi_agent3(" not in c
    x = [0.4, -0.7]
    assert list(b.lib.phi(1, 0.3, x, x)) == list(b.lib.phi(3, 0.3, x, x))
    assert list(b.lib.phi(1, 0.3, x, x)) != list(b.lib.phi(2, 0.3, x, x))


def test_high_power_uses_repeated_squaring(build):
    b = build("nq_single_m4")  # (e/4)**12 -> Hessian term with e**10
    c = (b.folder / "nq_single_m4.c").read_text()
    assert "pow(" not in c
    assert not re.search(r"(\w+(?:\[\d\])?)(\*\1){8,}", c)  # never 9+ equal factors in a row


# ---------------------------------------------------------------------------
# determinism
# ---------------------------------------------------------------------------


def _gen_bytes(family: str, folder: Path) -> dict[str, bytes]:
    src = FAMILIES[family]
    problem = load_spec(src) if isinstance(src, Path) else parse_spec(src)
    generate(derive(problem), folder)
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_deterministic_in_process(tmp_path):
    for fam in ("nq_double_m3", "nq_single_m2"):
        a = _gen_bytes(fam, tmp_path / f"{fam}_a")
        b = _gen_bytes(fam, tmp_path / f"{fam}_b")
        assert a == b


def test_deterministic_across_hash_seeds(tmp_path):
    script = ("import sys; from pathlib import Path; from symbolic.spec import load_spec; "
              "from symbolic.derive import derive; from codegen.sympy import generate; "
              "generate(derive(load_spec(sys.argv[1])), Path(sys.argv[2]))")
    outs = []
    for seed in ("1", "12345"):
        folder = tmp_path / f"seed{seed}"
        env = dict(os.environ, PYTHONHASHSEED=seed)
        env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
        r = subprocess.run([sys.executable, "-c", script,
                            str(ROOT / "examples" / "paper_double.toml"), str(folder)],
                           env=env, capture_output=True, text=True, cwd=ROOT)
        assert r.returncode == 0, r.stderr
        outs.append({p.name: p.read_bytes() for p in sorted(folder.iterdir())})
    assert outs[0] == outs[1]
    assert outs[0] == _gen_bytes("paper_double", tmp_path / "here")


# ---------------------------------------------------------------------------
# large m
# ---------------------------------------------------------------------------


def test_dense_m24_quadratic_generates_and_compiles(tmp_path):
    names = [f"q{k}" for k in range(24)]
    s1 = " + ".join(f"{k % 3 + 1}*{nm}" for k, nm in enumerate(names))
    s2 = " + ".join(nm if k % 2 else f"-{nm}" for k, nm in enumerate(names))
    s3 = " + ".join(f"{nm}**2" for nm in names)
    text = _spec("dense24", "double", names, f"({s1})**2 + ({s2} + sin(t))**2 + {s3}", agents=2)
    der = derive(parse_spec(text))
    files = emit_generate(der, tmp_path / "dense24", backend="sympy")
    c_file = [p for p in files if p.suffix == ".c"][0]
    _compile_strict(c_file)
    assert "pow(" not in c_file.read_text()


# ---------------------------------------------------------------------------
# printer and body builder units
# ---------------------------------------------------------------------------

X, Y = sp.symbols("X Y", real=True)


def _p(e, **extra) -> str:
    """``e`` printed for a spec named ``t`` (real type ``t_real``, literals ``T_REAL_C``)."""
    names = {X: "x[0]", Y: "x[1]"}
    names.update(extra)
    return TvswarmC99Printer(names, real=Real("t")).expr(e)


def _num(text: str) -> float:
    """The value of a printed literal ``T_REAL_C(0.2)`` / ``-T_REAL_C(0.2)``."""
    m = re.fullmatch(r"(-?)T_REAL_C\(([0-9.e+-]+)\)", text)
    assert m, text
    return float(m.group(1) + m.group(2))


def test_printer_powers():
    assert _p(X ** 2) == "x[0]*x[0]"
    assert _p(X ** 3) == "x[0]*x[0]*x[0]"
    assert _p(X ** -2) == "T_REAL_C(1.0)/(x[0]*x[0])"
    assert _p(X ** -1) == "T_REAL_C(1.0)/x[0]"
    assert _p(sp.sqrt(X)) == "T_SQRT(x[0])"
    assert _p(1 / sp.sqrt(X)) == "T_REAL_C(1.0)/T_SQRT(x[0])"
    assert _p(X ** sp.Rational(3, 2)) == "x[0]*T_SQRT(x[0])"
    assert _p(Y / X ** 2) == "x[1]/(x[0]*x[0])"
    assert _p(X ** sp.Rational(1, 3)) == "T_POW(x[0], T_REAL_C(0.3333333333333333))"
    assert _p(X ** Y) == "T_POW(x[0], x[1])"


def test_printer_numbers_exact_to_the_double():
    assert _p(sp.Rational(1, 5) * X) == "T_REAL_C(0.2)*x[0]"
    assert _p(-sp.Rational(1, 5) * X) == "-T_REAL_C(0.2)*x[0]"
    assert _p(sp.Rational(25, 2) / X) == "T_REAL_C(12.5)/x[0]"
    assert _p(2 * X) == "T_REAL_C(2.0)*x[0]"
    big = sp.Rational(2 ** 70 + 1, 3)
    assert _num(_p(big)) == float(Fraction(2 ** 70 + 1, 3))
    for q in (sp.Rational(1, 3), sp.Rational(-7, 11), sp.Rational(10 ** 20, 7)):
        assert _num(_p(q)) == float(Fraction(int(q.p), int(q.q)))
    assert double_literal(Fraction(1, 10)) == "0.1"


def test_printer_sign_abs_piecewise():
    assert _p(sp.sign(X)) == "((t_real)((x[0] > 0) - (x[0] < 0)))"
    assert _p(sp.Abs(X)) == "T_FABS(x[0])"
    assert _p(sp.Piecewise((X, X < 1), (0, True))) == \
        "((x[0] < T_REAL_C(1.0)) ? (x[0]) : (T_REAL_C(0.0)))"
    assert _p(sp.Max(X, Y, 1)) == "T_FMAX(T_REAL_C(1.0), T_FMAX(x[0], x[1]))"
    assert _p(sp.sin(X) + sp.atan2(X, Y)) == "T_ATAN2(x[0], x[1]) + T_SIN(x[0])"


def test_printer_rejects_what_would_not_compile():
    with pytest.raises(CodegenError, match="no C name"):
        _p(sp.Symbol("stray") + X)
    with pytest.raises(CodegenError, match="DiracDelta"):
        _p(sp.DiracDelta(X))
    with pytest.raises(CodegenError):
        _p(sp.zoo)


def test_body_builder_folds_constants_and_squares():
    body = build_body((), [sp.log(2) * X + sp.pi, X ** 20, sp.sign(X + Y)], SympyConfig())
    names = {X: "x[0]", Y: "x[1]"}
    names.update({s: s.name for s, _ in body.assignments})
    pr = TvswarmC99Printer(names, real=Real("t"))
    text = "\n".join([pr.expr(e) for _, e in body.assignments] + [pr.expr(e) for e in body.outputs])
    assert "LOG(2" not in text and "T_REAL_C(3.14159" in text
    assert "POW" not in text
    assert body.ops > 0


def test_body_builder_treats_steps_as_given_assignments():
    s0, s1 = sp.symbols("_k0 _k1", real=True)
    steps = ((s0, sp.sin(X) + Y), (s1, s0 ** 2 + sp.sin(X)))
    body = build_body(steps, [s1 + s0, s1 * sp.sin(X)], SympyConfig())
    env = {X: sp.Rational(1, 3), Y: sp.Rational(2, 7)}
    vals = dict(env)
    for s, e in body.assignments:
        vals[s] = e.xreplace(vals)
    got = [sp.N(e.xreplace(vals), 30) for e in body.outputs]
    e0 = sp.sin(env[X]) + env[Y]
    e1 = e0 ** 2 + sp.sin(env[X])
    want = [sp.N(e1 + e0, 30), sp.N(e1 * sp.sin(env[X]), 30)]
    assert all(abs(g - w) < 1e-25 for g, w in zip(got, want))
    assert all(s.name.startswith("tmp") for s, _ in body.assignments)
    # sin(X) is computed once
    assert sum(1 for _, e in body.assignments if e.has(sp.sin)) == 1


SMOOTH_FORMS = [sp.sinh(X) / sp.cosh(X), 1 - sp.sinh(X) ** 2 / sp.cosh(X) ** 2,
                sp.sinh(X + Y) ** 3 / sp.cosh(X + Y),
                sp.exp(X - Y) / (1 + sp.exp(X - Y)),
                sp.exp(2 * X - 2 * Y) / (1 + sp.exp(X - Y)) ** 2 + sp.exp(Y - X),
                sp.exp(X / 2) + sp.exp(3 * X / 2)]


def _body_text(body) -> str:
    names = {X: "x[0]", Y: "x[1]"}
    names.update({s: s.name for s, _ in body.assignments})
    pr = TvswarmC99Printer(names, real=Real("t"))     # math calls as T_SINH(...) etc.
    return "\n".join([pr.expr(e) for _, e in body.assignments] + [pr.expr(e) for e in body.outputs])


def test_rewrite_rules_print_tanh_one_exp_and_the_logistic():
    """codegen.sympy.rewrite: one tanh per argument for the sinh/cosh quotients, one
    exp per core (exp(2u), exp(-u) and exp(3u/2) are powers of exp(u) or exp(u/2)),
    e^2/(1 + e)^2 as the square of the logistic e/(1 + e); off, SymPy's forms."""
    text = _body_text(build_body((), SMOOTH_FORMS, SympyConfig()))
    assert "T_COSH(" not in text
    assert text.count("T_SINH(") == 1                      # sinh³/cosh = tanh sinh²
    assert text.count("T_TANH(") == 2                      # tanh(X), tanh(X + Y)
    assert text.count("T_EXP(") == 2                       # exp(X - Y), exp(X/2)
    assert text.count("/(T_REAL_C(1.0) + ") == 1           # the logistic, once
    before = _body_text(build_body((), SMOOTH_FORMS, SympyConfig(rewrite=False)))
    assert before.count("T_EXP(") == 5 and "T_SINH(" in before and "T_TANH" not in before


@settings(max_examples=40, deadline=None)
@given(st.floats(-30, 30), st.floats(-30, 30))
def test_rewrite_rules_keep_the_value(x, y):
    """The rewritten body is the same function as SymPy's forms (exact at 30 digits,
    evaluated from the doubles x, y)."""
    body = build_body((), SMOOTH_FORMS, SympyConfig())
    env = {X: _q(x), Y: _q(y)}
    vals = dict(env)
    for s, e in body.assignments:
        vals[s] = sp.N(e.xreplace(vals), 40)
    for got, form in zip(body.outputs, SMOOTH_FORMS):
        g, w = sp.N(got.xreplace(vals), 30), sp.N(form.xreplace(env), 30)
        assert abs(g - w) <= 1e-25 * (1 + abs(w)), (form, g, w)


def test_emit_validates_backend(tmp_path):
    der = derive(load_spec(ROOT / "examples" / "paper_single.toml"))
    with pytest.raises(ValueError, match="backend: must be one of sympy, casadi"):
        emit_generate(der, tmp_path / "x", backend="fortran")
    paths = emit_generate(der, tmp_path / "new" / "dir", backend="sympy")
    assert all(p.exists() for p in paths)
