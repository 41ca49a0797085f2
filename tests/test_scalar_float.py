"""``--scalar float``: single-precision C from both backends (issue 13, item 3).

The float output compiles under the strict flags plus ``-Wdouble-promotion
-Wfloat-conversion`` (gcc, and clang when installed) for the shipped examples, every
law, a cost using every function symbolic/expr.py allows, and random specs of the
Hypothesis strategies; its literals are correctly rounded floats; the float φ_i agrees
with double within :data:`verify.sim.precision.TOLERANCE` along a simulated run; the
harness runs the float controller behind its double boundary; the double output is
unchanged (the goldens, tests/test_golden.py, and the explicit ``scalar="double"``
here)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codegen import CodegenError
from codegen.c.literals import MATH_FUNCTIONS, FLOAT, c_literal, float_literal, scalar_of
from codegen.compiled import CompiledController
from codegen.emit import BACKENDS, backend_config, render
from codegen.toolchain import FLOAT_CFLAGS, compiler
from symbolic.derive import derive
from symbolic.spec import load_spec, parse_spec
from verify.sim.pipeline import run_spec, with_overrides
from verify.sim.precision import FLOAT_U, TOLERANCE, phi_precision
from verify.testing import strategies as S

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ("paper_single", "paper_double", "weighted_single", "weighted_params", "hexagon_single")
SINGLE = (ROOT / "examples/paper_single.toml").read_text()
LAWS = [("single", "pairwise+boundary-tanh"), ("single", "pairwise+boundary-sat+adaptive"),
        ("single", "extension+adaptive"), ("single", "pairwise+weighted"),
        ("double", "boundary-tanh+adaptive"), ("double", "boundary-sat+weighted")]
#: every function of symbolic/expr.py, so each float name (sinf, atanf, fabsf ...) is printed
ALL_FUNCTIONS_COST = ("(x - sin(t))**2 + cosh(x)/10 + exp(x/4)/10 + sqrt(1 + x**2) "
                      "+ log(2 + t)*x**2 + x*abs(cos(t)) + x*tanh(t) + x*atan(t) "
                      "+ x*sinh(t/5)/(1 + t) + x*tan(t/10) + x**2.5/(1 + x**2)")


def _compilers() -> list[list[str]]:
    ccs = [compiler()]
    if shutil.which("clang") and "clang" not in " ".join(ccs[0]):
        ccs.append(["clang"])
    return ccs


def _code(text: str) -> str:
    """C without comments and #include lines."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    return "\n".join(ln for ln in text.split("\n") if not ln.lstrip().startswith("#include"))


def _strict_compile(files: dict[str, str], tmp: Path) -> None:
    for fname, text in files.items():
        (tmp / fname).write_text(text)
    src = next(tmp / f for f in files if f.endswith(".c"))
    for cc in _compilers():
        proc = subprocess.run([*cc, *FLOAT_CFLAGS, "-c", str(src), "-o", str(tmp / "out.o")],
                              capture_output=True, text=True)
        assert proc.returncode == 0 and not proc.stderr.strip(), (cc, proc.stderr[:3000])


def _check_single_precision(files: dict[str, str]) -> None:
    """No double, no unsuffixed floating literal and no double math call left."""
    for fname, text in files.items():
        if not fname.endswith((".c", ".h")):
            continue
        code = _code(text)
        assert not re.search(r"\bdouble\b", code), fname
        lits = re.findall(r"(?<![\w.])(\d+\.\d*(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(f?)(?![\w.])", code)
        assert lits and all(f == "f" for _, f in lits), (fname, [l for l, f in lits if not f][:5])
        calls = set(re.findall(r"\b(" + "|".join(MATH_FUNCTIONS) + r")\s*\(", code))
        assert not calls, (fname, calls)


def _law_spec(dyn: str, blocks: str) -> str:
    base = SINGLE if dyn == "single" else (ROOT / "examples/paper_double.toml").read_text()
    names = ", ".join(f'"{b}"' for b in blocks.split("+"))
    eps = "epsilon = 0.3\n" if "boundary" in blocks else ""
    return base + f"\n[law]\nblocks = [{names}]\n{eps}"


# ---------------------------------------------------------------------------
# the literal printer
# ---------------------------------------------------------------------------


def test_float_literal_is_the_correctly_rounded_float_with_suffix():
    assert float_literal(Fraction(1, 5)) == "0.2f" and float_literal(2) == "2.0f"
    assert float_literal(Fraction(1, 3)) == "0.33333334f" and float_literal(-1.5) == "-1.5f"
    # 1 + 2^-24 + 2^-60 is above the midpoint of 1 and 1 + 2^-23, but its double is the
    # midpoint itself: rounding through a double would give 1.0f
    assert float_literal(1 + Fraction(1, 2 ** 24) + Fraction(1, 2 ** 60)) == "1.0000001f"
    assert float_literal(1 + Fraction(1, 2 ** 24)) == "1.0f"          # tie: to even
    for bad in (float("inf"), float("nan"), Fraction(10) ** 39, Fraction(1, 10 ** 50)):
        with pytest.raises(CodegenError):
            float_literal(bad)
    assert c_literal(0.1, "double") == "0.1" and c_literal(0.1, "float") == "0.1f"
    with pytest.raises(ValueError, match="scalar"):
        scalar_of("half")
    with pytest.raises(ValueError, match="scalar"):
        backend_config("sympy", scalar="long double")


@given(st.fractions(min_value=-1e30, max_value=1e30).filter(lambda q: abs(q) > 1e-30 or q == 0))
@settings(max_examples=200)
def test_float_literal_reads_back_as_the_nearest_float(q):
    text = float_literal(q)
    assert text.endswith("f")
    f = np.float32(float(text[:-1]))
    err = abs(Fraction(float(f)) - q)
    for nb in (np.nextafter(f, np.float32(np.inf)), np.nextafter(f, np.float32(-np.inf))):
        assert err <= abs(Fraction(float(nb)) - q)


# ---------------------------------------------------------------------------
# strict compilation
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("example", EXAMPLES)
def test_float_output_compiles_strictly(example, backend, tmp_path, need_golden_casadi):
    der = derive(load_spec(ROOT / "examples" / f"{example}.toml"))
    files = render(der, backend_config(backend, scalar="float"))
    _check_single_precision(files)
    assert "-Wdouble-promotion -Wfloat-conversion" in files["Makefile"]
    _strict_compile(files, tmp_path)
    dbl = render(der, backend_config(backend, scalar="double"))
    assert dbl == render(der, backend_config(backend))       # double stays the default
    golden = ROOT / "generated" / example / backend
    if golden.is_dir():                                      # the goldens: unchanged
        if backend == "casadi":
            need_golden_casadi(golden)
        assert all(dbl[f] == (golden / f).read_text() for f in dbl)


@pytest.mark.parametrize("dyn, blocks", LAWS)
def test_float_output_of_every_law_compiles_strictly(dyn, blocks, tmp_path):
    der = derive(parse_spec(_law_spec(dyn, blocks)))
    for backend in BACKENDS:
        files = render(der, backend_config(backend, scalar="float"))
        _check_single_precision(files)
        sub = tmp_path / backend
        sub.mkdir()
        _strict_compile(files, sub)


def test_every_allowed_function_has_its_float_name(tmp_path):
    text = re.sub(r'^cost = .*$', f'cost = "{ALL_FUNCTIONS_COST}"', SINGLE, flags=re.M)
    text = text.replace('state = ["rx", "ry"]', 'state = ["x"]')
    der = derive(parse_spec(text))
    for backend in BACKENDS:
        files = render(der, backend_config(backend, scalar="float"))
        _check_single_precision(files)
        code = _code(files["paper_single.c"])
        for fn in ("sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "sinh", "cosh", "fabs"):
            assert re.search(rf"\b{fn}f\(", code), (backend, fn)
        sub = tmp_path / backend
        sub.mkdir()
        _strict_compile(files, sub)


@st.composite
def _random_specs(draw):
    dyn = draw(st.sampled_from(("single", "double")))
    m = draw(S.dimensions((1, 2)))
    N = draw(S.swarm_sizes(2, 4))
    R, d = draw(S.swarm_geometries())
    costs = draw(st.one_of(S.costs_in_class(m, N), S.costs_outside_class(m, N)))
    return S.spec_text(dynamics=dyn, costs=costs, R=R, d=d, alpha=1.0, beta=3.0,
                       tau=1.0 if dyn == "single" else None, t_end=1.0, dt=1e-3)


@given(text=_random_specs())
@settings(max_examples=6, deadline=None)
def test_float_output_of_random_specs_compiles_strictly(text, tmp_path_factory):
    der = derive(parse_spec(text))
    tmp = tmp_path_factory.mktemp("rand")
    for backend in BACKENDS:
        files = render(der, backend_config(backend, scalar="float"))
        _check_single_precision(files)
        sub = tmp / backend
        sub.mkdir()
        _strict_compile(files, sub)


# ---------------------------------------------------------------------------
# numbers
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def build_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("compiled")


@pytest.mark.parametrize("backend", BACKENDS)
def test_compiled_float_controller_rounds_to_float(backend, build_dir):
    der = derive(load_spec(ROOT / "examples/paper_double.toml"))
    f32 = CompiledController(der, backend, build_dir=build_dir, scalar="float")
    f64 = CompiledController(der, backend, build_dir=build_dir)
    assert f32.scalar == "float" and "scalar='float'" in repr(f32)
    x, v = np.array([0.3, -0.7]), np.array([0.1, 0.2])
    a, b = f32.phi(2, 1.3, x, v), f64.phi(2, 1.3, x, v)
    assert np.all(a.astype(np.float32) == a)              # float results, widened exactly
    assert not np.array_equal(a, b)                       # ... so not the double ones
    assert np.allclose(a, b, rtol=1e-5, atol=0)
    u32 = f32.control(1, 0.5, x, v, [[0.5, 0.2]], [[0.1, 0.1]], [True])
    u64 = f64.control(1, 0.5, x, v, [[0.5, 0.2]], [[0.1, 0.1]], [True])
    assert np.allclose(u32, u64, rtol=1e-5) and np.all(u32.astype(np.float32) == u32)
    with pytest.raises(ValueError, match="scalar"):
        CompiledController(der, backend, build_dir=build_dir, scalar="half")


@pytest.mark.parametrize("example, backend", [("paper_single", "sympy"),
                                              ("paper_double", "sympy"),
                                              ("paper_double", "casadi")])
def test_float_phi_agrees_with_double_along_a_run(example, backend, build_dir, tmp_path):
    """max_qi ||phi_f - phi_d||_inf / (||phi_d||_inf + 1e-3 max ||phi_d||) <= 1e-4 at
    the records of a double run (verify.sim.precision); and the error is a float
    error, not zero (the comparison really evaluates the float C)."""
    p = with_overrides(load_spec(ROOT / "examples" / f"{example}.toml"), t_end=20.0)
    r = run_spec(p, tmp_path, backend=backend, log=lambda m: None, checks=False,
                 write_files=False)
    prec = phi_precision(r.derivation, r.trajectory, backend, build_dir=build_dir)
    assert prec.points == len(r.trajectory.t) * p.N
    assert prec.ok and prec.max_rel <= TOLERANCE, prec.line()
    assert prec.max_rel > FLOAT_U / 2 and prec.max_abs > 0, prec.line()


def test_harness_runs_the_float_controller(build_dir, tmp_path):
    """sim.c -DTVS_FLOAT: the single integrator records the commanded u, which must be
    the float controller's u at x(0), widened exactly (float_shim.h), and the closed loop
    stays close to the double one."""
    p = with_overrides(load_spec(ROOT / "examples/paper_single.toml"), t_end=2.0)
    rf = run_spec(p, tmp_path / "f", log=lambda m: None, checks=False, write_files=False,
                  scalar="float")
    rd = run_spec(p, tmp_path / "d", log=lambda m: None, checks=False, write_files=False)
    assert rf.trajectory.ok and rd.trajectory.ok
    u0 = rf.trajectory.v[0]
    assert np.all(u0.astype(np.float32) == u0)
    f32 = CompiledController(rf.derivation, "sympy", build_dir=build_dir, scalar="float")
    x0 = rf.trajectory.x[0]
    R = p.swarm.R
    for i in range(p.N):
        rel = x0[i] - np.delete(x0, i, axis=0)
        near = np.linalg.norm(rel, axis=1) < R
        u = f32.control(i + 1, 0.0, x0[i], None, rel[near], None, [True] * int(near.sum()))
        assert np.allclose(u, u0[i], rtol=1e-6, atol=1e-6), (i, u, u0[i])
    assert not np.array_equal(rf.trajectory.x, rd.trajectory.x)
    assert np.allclose(rf.trajectory.x, rd.trajectory.x, atol=1e-3)


def test_cli_simulate_and_codegen_scalar_float(tmp_path):
    spec = ROOT / "examples/paper_single.toml"
    env_py = [sys.executable, "-m", "verify.cli"]
    out = tmp_path / "c"
    proc = subprocess.run([*env_py, "codegen", str(spec), "-o", str(out), "--scalar", "float"],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    header = (out / "paper_single.h").read_text()
    assert re.search(r"void paper_single_control\((const paper_single_params \*p, )?"
                     r"const paper_single_agent \*ag, const paper_single_neighbours \*nb, "
                     r"float \*u\);", header), header[-1500:]
    assert re.search(r"^  float t; ", header, re.M)     # NAME_agent's time is a float
    sim = tmp_path / "sim"
    proc = subprocess.run([*env_py, "simulate", str(spec), "--out", str(sim), "--scalar", "float",
                           "--t-end", "1", "--no-checks"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "phi float vs double: max rel error" in proc.stdout
    assert "closed loop, float controller" in proc.stdout
    assert (sim / "precision.json").is_file() and (sim / "metrics.json").is_file()
    assert "float" in (sim / "c" / "paper_single.h").read_text()


@pytest.mark.parametrize("dyn, blocks", [(None, None), ("single", "extension+adaptive"),
                                         ("single", "pairwise"), ("double", "boundary-sat+weighted")])
def test_float_harness_builds_strictly(dyn, blocks, tmp_path):
    """sim.c with float_shim.h (-DTVS_FLOAT, and the law's -D macros) compiles under the
    strict flags, and the built library runs the float loop."""
    from codegen.emit import generate
    from codegen.toolchain import STRICT_CFLAGS
    from verify.sim.harness.build import FLOAT_DEFINES, build_harness
    from verify.sim.harness.loader import law_defines, load_harness
    text = (ROOT / "examples/paper_double.toml").read_text() if dyn is None else _law_spec(dyn, blocks)
    p = with_overrides(parse_spec(text), t_end=0.2)
    der = derive(p)
    generate(der, tmp_path / "c", "sympy", scalar="float")
    so = build_harness(tmp_path / "c", p.name, tmp_path / "build", cflags=STRICT_CFLAGS,
                       defines=law_defines(p) + FLOAT_DEFINES)
    assert load_harness(so, p.name).N == p.N
    r = run_spec(p, tmp_path / "run", log=lambda m: None, checks=False, write_files=False,
                 scalar="float", der=der)
    assert r.trajectory.ok, r.trajectory.message
