"""``--scalar float``: single-precision C from both backends (issue 13, item 3), now
the same .h/.c as double built with ``-DNAME_FLOAT`` (issue 25 item 5, codegen.c.real).

Compiled with -DNAME_FLOAT, the one file is single precision: its preprocessed text has
no ``double``, only ``f`` literals and float math calls, and it compiles under the
strict flags plus ``-Wdouble-promotion -Wfloat-conversion`` (gcc, and clang when
installed) for the shipped examples, every law, a cost using every function
symbolic/expr.py allows, and random specs of the Hypothesis strategies.  Its literals
read back as the correctly rounded double and float of the exact constant
(:func:`codegen.c.literals.real_literal`); the float φ_i agrees with double within
:data:`verify.sim.precision.TOLERANCE` along a simulated run; the harness runs the
float controller behind its double boundary; ``--scalar float`` changes the Makefile
only (the .h/.c are the goldens, tests/test_golden.py)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from decimal import ROUND_CEILING, ROUND_FLOOR, Decimal, localcontext
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from codegen import CodegenError
from codegen.c.literals import MATH_FUNCTIONS, check_scalar, double_literal, fits_float, real_literal
from codegen.c.real import Real, float_cflags
from codegen.compiled import CompiledController
from codegen.emit import BACKENDS, backend_config, render
from codegen.toolchain import STRICT_CFLAGS, compiler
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


def _name(files: dict[str, str]) -> str:
    return next(f[:-2] for f in files if f.endswith(".c"))


def _write(files: dict[str, str], tmp: Path) -> Path:
    for fname, text in files.items():
        (tmp / fname).write_text(text)
    return tmp / f"{_name(files)}.c"


def _strict_compile(files: dict[str, str], tmp: Path) -> None:
    """The one file compiles warning-free in float (-DNAME_FLOAT and the float
    warnings) with every compiler at hand."""
    src = _write(files, tmp)
    for cc in _compilers():
        proc = subprocess.run([*cc, *STRICT_CFLAGS, *float_cflags(_name(files)),
                               "-c", str(src), "-o", str(tmp / "out.o")],
                              capture_output=True, text=True)
        assert proc.returncode == 0 and not proc.stderr.strip(), (cc, proc.stderr[:3000])


def _float_code(files: dict[str, str], tmp: Path) -> str:
    """The generated files' own lines of the preprocessed float build (``cc -E``
    -DNAME_FLOAT; <math.h>'s declarations left out)."""
    src = _write(files, tmp)
    out = subprocess.run([*compiler(), "-std=c99", *float_cflags(_name(files))[:1], "-E",
                          f"-I{tmp}", str(src)], capture_output=True, text=True, check=True).stdout
    keep, mine = [], False
    for line in out.split("\n"):
        m = re.match(r'# \d+ "([^"]*)"', line)
        if m:
            mine = Path(m.group(1)).resolve().parent == tmp.resolve()
        elif mine:
            keep.append(line)
    return "\n".join(keep)


def _check_single_precision(files: dict[str, str], tmp: Path) -> str:
    """In the float build: no double, no unsuffixed floating literal and no double math
    call left.  Returns the preprocessed code."""
    code = _float_code(files, tmp)
    assert not re.search(r"\bdouble\b", code)
    lits = re.findall(r"(?<![\w.])(\d+\.\d*(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(f?)(?![\w.])", code)
    assert lits and all(f == "f" for _, f in lits), [l for l, f in lits if not f][:5]
    calls = set(re.findall(r"\b(" + "|".join(MATH_FUNCTIONS) + r")\s*\(", code))
    assert not calls, calls
    return code


def _law_spec(dyn: str, blocks: str) -> str:
    base = SINGLE if dyn == "single" else (ROOT / "examples/paper_double.toml").read_text()
    names = ", ".join(f'"{b}"' for b in blocks.split("+"))
    eps = "epsilon = 0.3\n" if "boundary" in blocks else ""
    return base + f"\n[law]\nblocks = [{names}]\n{eps}"


# ---------------------------------------------------------------------------
# the literal printer
# ---------------------------------------------------------------------------


def _nearest_f32(q: Fraction) -> np.float32:
    """The float nearest to q (ties to even) by brute force over the two floats next to
    the float of q's double."""
    g = np.float32(float(q))
    cands = [g, np.nextafter(g, np.float32(np.inf)), np.nextafter(g, np.float32(-np.inf))]
    return min(cands, key=lambda f: (abs(Fraction(float(f)) - q), int(f.view(np.uint32)) % 2))


def _reads_back(text: str, q: Fraction) -> None:
    """``text`` (unsigned) is a C floating literal whose double is the double nearest
    to |q| and whose float (the literal with suffix f, as C reads it: correctly
    rounded from the decimal) is the float nearest to |q|."""
    assert re.fullmatch(r"\d+\.\d*(e[+-]\d+)?|\d+e[+-]\d+", text), text
    exact = Fraction(text)
    assert float(exact) == float(abs(q))                       # Fraction -> double: exact
    assert _nearest_f32(exact) == _nearest_f32(abs(q))


def _right(cand: Fraction, q: Fraction) -> bool:
    return float(cand) == float(abs(q)) and _nearest_f32(cand) == _nearest_f32(abs(q))


def _shortest(text: str, q: Fraction) -> None:
    """No decimal with fewer significant digits reads back right in both types: the
    right ones form an interval around |q|, so it is enough that the p-digit decimals
    just below and just above |q| (decimal's correctly rounded division, rounding
    down and up) are wrong for every shorter p."""
    a = abs(q)
    digits = len(re.sub(r"e.*", "", text).replace(".", "").strip("0"))
    for p in range(1, digits):
        for rnd in (ROUND_FLOOR, ROUND_CEILING):
            with localcontext() as ctx:
                ctx.prec, ctx.rounding = p, rnd
                cand = Fraction(Decimal(a.numerator) / Decimal(a.denominator))
            assert not _right(cand, q), (text, cand)


def test_real_literal_reads_back_in_double_and_in_float():
    assert real_literal(Fraction(1, 5)) == "0.2" and real_literal(2) == "2.0"
    assert real_literal(-1.5) == "1.5" and real_literal(0) == "0.0"           # unsigned
    assert real_literal(Fraction(1, 3)) == "0.3333333333333333"     # repr: also the float
    # 1 + 2^-24 - 2^-60 is below the midpoint m = 1 + 2^-24 of 1 and 1 + 2^-23 (its
    # float is 1), but its double is m itself, whose repr 1.0000000596046448 is above m
    # (a float 1 + 2^-23): one more digit, below m and still m's double
    q = 1 + Fraction(1, 2 ** 24) - Fraction(1, 2 ** 60)
    assert repr(float(q)) == "1.0000000596046448" and not _right(Fraction("1.0000000596046448"), q)
    assert real_literal(q) == "1.0000000596046447"
    _reads_back(real_literal(q), q)
    assert real_literal(1 + Fraction(1, 2 ** 24)) == "1.0000000596046447"  # m: ties to even
    assert real_literal(1 + Fraction(1, 2 ** 24) + Fraction(1, 2 ** 60)) == "1.0000000596046448"
    assert Real("n").literal(Fraction(-1, 5)) == "-N_REAL_C(0.2)"
    assert Real("n").literal(-0.0) == "-N_REAL_C(0.0)"                       # -0.0 kept
    assert real_literal(1e300) == "1e+300" and not fits_float(1e300)         # double only
    assert not fits_float(Fraction(1, 10 ** 50)) and fits_float(1e-40)     # subnormal: fits
    for bad in (float("inf"), float("nan"), Fraction(10) ** 400):
        with pytest.raises(CodegenError):
            real_literal(bad)
    assert check_scalar("float") == "float"
    with pytest.raises(ValueError, match="scalar"):
        check_scalar("half")
    with pytest.raises(ValueError, match="scalar"):
        backend_config("sympy", scalar="long double")


#: fractions near a float's rounding midpoint: (f + k * ulp/2) * (1 + tiny), with the
#: tiny offset below, at or above the double's resolution
@st.composite
def _near_float_midpoints(draw):
    f = draw(st.floats(min_value=2.0 ** -100, max_value=2.0 ** 100, width=32))
    ulp = Fraction(float(np.spacing(np.float32(f))))
    mid = Fraction(float(f)) + ulp / 2
    tiny = Fraction(draw(st.integers(-3, 3)), 2 ** draw(st.integers(40, 80)))
    return mid * (1 + tiny) * draw(st.sampled_from((1, -1)))


@given(st.one_of(st.fractions(min_value=-1e30, max_value=1e30).filter(
                     lambda q: abs(q) > 1e-30 or q == 0),
                 _near_float_midpoints()))
@settings(max_examples=300, deadline=None)
def test_real_literal_is_shortest_and_right_in_both_types(q):
    text = real_literal(q)
    _reads_back(text, q)
    _shortest(text, q)
    if _right(Fraction(repr(float(abs(q)))), q):        # the double's repr, when right
        assert text == double_literal(abs(q))


# ---------------------------------------------------------------------------
# strict compilation
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("example", EXAMPLES)
def test_float_output_compiles_strictly(example, backend, tmp_path, need_golden_casadi):
    der = derive(load_spec(ROOT / "examples" / f"{example}.toml"))
    files = render(der, backend_config(backend, scalar="float"))
    _check_single_precision(files, tmp_path)
    N = example.upper()
    assert f"-D{N}_FLOAT -Wdouble-promotion -Wfloat-conversion" in files["Makefile"]
    _strict_compile(files, tmp_path)
    dbl = render(der, backend_config(backend, scalar="double"))
    assert dbl == render(der, backend_config(backend))       # double stays the default
    assert "FLOAT" not in dbl["Makefile"]
    assert {f: t for f, t in files.items() if f != "Makefile"} == \
        {f: t for f, t in dbl.items() if f != "Makefile"}     # one .h/.c for both
    golden = ROOT / "generated" / example / backend
    if golden.is_dir():                                      # the goldens
        if backend == "casadi":
            need_golden_casadi(golden)
        assert all(dbl[f] == (golden / f).read_text() for f in dbl)


@pytest.mark.parametrize("dyn, blocks", LAWS)
def test_float_output_of_every_law_compiles_strictly(dyn, blocks, tmp_path):
    der = derive(parse_spec(_law_spec(dyn, blocks)))
    for backend in BACKENDS:
        files = render(der, backend_config(backend, scalar="float"))
        sub = tmp_path / backend
        sub.mkdir()
        _check_single_precision(files, sub)
        _strict_compile(files, sub)


def test_every_allowed_function_has_its_float_name(tmp_path):
    text = re.sub(r'^cost = .*$', f'cost = "{ALL_FUNCTIONS_COST}"', SINGLE, flags=re.M)
    text = text.replace('state = ["rx", "ry"]', 'state = ["x"]')
    der = derive(parse_spec(text))
    for backend in BACKENDS:
        files = render(der, backend_config(backend, scalar="float"))
        sub = tmp_path / backend
        sub.mkdir()
        code = _check_single_precision(files, sub)
        for fn in ("sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "sinh", "cosh", "fabs"):
            assert re.search(rf"\b{fn}f\(", code), (backend, fn)
            assert f"#define PAPER_SINGLE_{fn.upper()} " in files["paper_single.c"]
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
        sub = tmp / backend
        sub.mkdir()
        _check_single_precision(files, sub)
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
    """sim.c with a float controller: the single integrator records the commanded u, which must be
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
                     r"paper_single_real \*u\);", header), header[-1500:]
    assert re.search(r"^  paper_single_real t; ", header, re.M)     # NAME_agent's time
    assert header == (ROOT / "generated/paper_single/sympy/paper_single.h").read_text()
    assert "-DPAPER_SINGLE_FLOAT" in (out / "Makefile").read_text()
    sim = tmp_path / "sim"
    proc = subprocess.run([*env_py, "simulate", str(spec), "--out", str(sim), "--scalar", "float",
                           "--t-end", "1", "--no-checks"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "phi float vs double: max rel error" in proc.stdout
    assert "closed loop, float controller" in proc.stdout
    assert (sim / "precision.json").is_file() and (sim / "metrics.json").is_file()
    assert "-DPAPER_SINGLE_FLOAT" in (sim / "c" / "Makefile").read_text()


@pytest.mark.parametrize("dyn, blocks", [(None, None), ("single", "extension+adaptive"),
                                         ("single", "pairwise"), ("double", "boundary-sat+weighted")])
def test_float_harness_builds_strictly(dyn, blocks, tmp_path):
    """sim.c with float_shim.h (-DNAME_FLOAT, which sets TVS_FLOAT, and the law's -D
    macros) compiles under the strict flags, and the built library runs the float loop."""
    from codegen.emit import generate
    from verify.sim.harness.build import build_harness, float_defines
    from verify.sim.harness.loader import law_defines, load_harness
    text = (ROOT / "examples/paper_double.toml").read_text() if dyn is None else _law_spec(dyn, blocks)
    p = with_overrides(parse_spec(text), t_end=0.2)
    der = derive(p)
    generate(der, tmp_path / "c", "sympy", scalar="float")
    so = build_harness(tmp_path / "c", p.name, tmp_path / "build", cflags=STRICT_CFLAGS,
                       defines=law_defines(p) + float_defines(p.name))
    assert load_harness(so, p.name).N == p.N
    r = run_spec(p, tmp_path / "run", log=lambda m: None, checks=False, write_files=False,
                 scalar="float", der=der)
    assert r.trajectory.ok, r.trajectory.message


def test_a_constant_no_float_holds_is_refused_for_a_float_build_only():
    """One file serves both types, so a constant outside float's range still prints
    for double; ``--scalar float`` refuses it, naming it (instead of a compiler error)."""
    der = derive(parse_spec(SINGLE.replace("beta = 5.0", "beta = 1e300")))
    files = render(der, backend_config("sympy"))
    assert re.search(r"^#define PAPER_SINGLE_BETA +PAPER_SINGLE_REAL_C\(1e\+300\) ",
                     files["paper_single.h"], re.M)
    with pytest.raises(CodegenError, match=r"constant 1e\+300 does not fit in a float"):
        render(der, backend_config("sympy", scalar="float"))
