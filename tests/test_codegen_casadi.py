"""The CasADi C backend (codegen/casadi): strict C99, exactly the tvswarm API,
agreement with the SymPy derivation, determinism, no heap.

The reference values are the SymPy derivation evaluated in high precision by
``symbolic.evaluate`` (Program.evaluate / ``xreplace`` + 30-digit ``N``), which
shares no code with the CasADi kernels: relative error <= 1e-12 where
|value| > 1e-8 (absolute <= 1e-12 below).
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from codegen import CodegenError
from codegen.casadi import CASADI_OPTIONS, generate, render
from codegen.compiled import CompiledController
from codegen.casadi.postprocess import CasadiOutputError, clean
from symbolic.derive import derive
from symbolic.evaluate import evaluate_agent, evaluate_potential_grad
from symbolic.spec import load_spec, problem_from_dict

ROOT = Path(__file__).resolve().parents[1]
PAPER = {"paper_single": ROOT / "examples" / "paper_single.toml",
         "paper_double": ROOT / "examples" / "paper_double.toml"}
CC = shutil.which("cc") or shutil.which("gcc")
STRICT = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-O2"]
API = ("grad", "hessian", "phi", "S", "potential", "potential_grad", "control",
       "control_sums", "control_assemble", "control_gains", "params_default", "pair_spacing")

assert CC is not None, "tvswarm needs a C compiler (cc) on PATH; none was found"

def _build(derivation, out: Path, build_dir: Path) -> tuple[list[Path], CompiledController]:
    """The generated files in ``out`` and the controller compiled (strict flags) and
    bound by :class:`codegen.compiled.CompiledController` under ``build_dir``."""
    paths = generate(derivation, out)
    return paths, CompiledController(derivation, "casadi", build_dir=build_dir)


@pytest.fixture(scope="module", params=sorted(PAPER))
def built(request, tmp_path_factory):
    der = derive(load_spec(PAPER[request.param]))
    out = tmp_path_factory.mktemp(request.param)
    paths, lib = _build(der, out, tmp_path_factory.mktemp(f"{request.param}-so"))
    return der, out, paths, lib


def assert_close(got, ref, what=""):
    got = np.asarray(got, dtype=float).ravel()
    ref = np.asarray(ref, dtype=float).ravel()
    assert got.shape == ref.shape, what
    for g, r in zip(got, ref):
        if abs(r) > 1e-8:
            assert abs(g - r) <= 1e-12 * abs(r), f"{what}: {g!r} vs {r!r}"
        else:
            assert abs(g - r) <= 1e-12, f"{what}: {g!r} vs {r!r}"


def _points(problem, n, seed):
    rng = np.random.default_rng(seed)
    box = 3.0
    for _ in range(n):
        yield (float(rng.uniform(0, problem.simulation.t_end)),
               rng.uniform(-box, box, problem.m), rng.uniform(-box, box, problem.m))


def _rel(rng, m, lo, hi):
    u = rng.normal(size=m)
    return u / np.linalg.norm(u) * rng.uniform(lo, hi)


def _potential_value(der, rel, initial) -> float:
    p = der.potential
    rho = sp.sqrt(sum(sp.Rational(float(e)) ** 2 for e in rel))
    return float(sp.N(p.value(initial).subs(p.r, rho), 30))


# ---------------------------------------------------------------------------
# files, compilation, symbols
# ---------------------------------------------------------------------------


def test_files_and_strict_compilation(built, tmp_path):
    der, out, paths, _ = built
    name = der.problem.name
    assert [p.name for p in paths] == [f"{name}.h", f"{name}.c", "Makefile"]
    for p in paths[:2]:
        cmd = [CC, *STRICT, "-c", str(p), "-o", str(tmp_path / "x.o")]
        if p.suffix == ".h":
            cmd[1:1] = ["-x", "c"]
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=out)
        assert r.returncode == 0, r.stderr
    # a user translation unit that only sees the header
    user = tmp_path / "user.c"
    N = name.upper()                                          # the macros' prefix
    tau = f" + {N}_TAU" if der.problem.dynamics == "single" else ""   # single only
    user.write_text(
        f'#include "{name}.h"\n'
        f"double use(void) {{ double x[{N}_M] = {{0}}, g[{N}_M];\n"
        f"  {name}_params p = {name}_params_default();\n"
        f"  {name}_grad(&p, 1, 0.0, x, g); return g[0] + {N}_ALPHA + {N}_BETA{tau}"
        f" + {N}_R + {N}_D + {N}_N + {N}_DYNAMICS; }}\n")
    r = subprocess.run([CC, *STRICT, f"-I{out}", "-c", str(user), "-o", str(tmp_path / "u.o")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_makefile_builds_library_with_exactly_the_api(built, tmp_path):
    der, out, _, _ = built
    name = der.problem.name
    assert shutil.which("make") and shutil.which("ar"), "make and ar are required"
    work = tmp_path / "mk"
    shutil.copytree(out, work)
    r = subprocess.run(["make"], cwd=work, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    lib = work / f"lib{name}.a"
    assert lib.exists()
    assert "-std=c99 -O2" in r.stdout
    if shutil.which("nm"):
        nm = subprocess.run(["nm", "-g", "--defined-only", str(lib)], capture_output=True,
                            text=True, check=True).stdout
        syms = sorted(line.split()[-1] for line in nm.splitlines()
                      if re.match(r"^[0-9a-f]+ [A-Z] ", line))
        assert syms == sorted(f"{name}_{k}" for k in API)


def test_header_defines(built):
    der, out, _, _ = built
    p, name = der.problem, der.problem.name
    h = (out / f"{name}.h").read_text()

    def define(key):      # an integer, or the decimal of a NAME_REAL_C(...) literal
        text = re.search(rf"#define {name.upper()}_{key} +(\S+)", h).group(1)
        return re.sub(rf"^{name.upper()}_REAL_C\((.*)\)$", r"\1", text)

    assert int(define("N")) == p.N and int(define("M")) == p.m
    assert int(define("DYNAMICS")) == (1 if p.dynamics == "single" else 2)
    assert float(define("ALPHA")) == p.gains.alpha and float(define("BETA")) == p.gains.beta
    if p.dynamics == "single":
        assert float(define("TAU")) == p.gains.tau
    else:                      # the double integrator has no tau: no macro, no field
        assert f"{name.upper()}_TAU" not in h and "tau" not in h
    assert float(define("R")) == p.swarm.R and float(define("D")) == p.swarm.d
    for k in API:
        assert re.search(rf"\b{name}_{k}\(", h)


def test_no_heap_no_mutable_static_state(built):
    _, out, paths, _ = built
    for p in paths:
        text = p.read_text()
        assert "malloc" not in text and "calloc" not in text
        for line in text.splitlines():
            s = line.strip()
            if s.startswith("static ") and not s.startswith("static const "):
                assert re.match(r"static [\w\s\*]+\(", s), s   # functions only
        assert "CASADI_SYMBOL_EXPORT" not in text


def test_deterministic(built, tmp_path):
    der, out, paths, _ = built
    again = generate(der, tmp_path / "again")
    for a, b in zip(paths, again):
        assert a.read_bytes() == b.read_bytes(), a.name
    # and in a fresh interpreter (no state shared with this process)
    code = ("import sys; from pathlib import Path; from symbolic.spec import load_spec; "
            "from symbolic.derive import derive; from codegen.casadi import generate; "
            f"generate(derive(load_spec({str(PAPER[der.problem.name])!r})), "
            f"Path({str(tmp_path / 'fresh')!r}))")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)
    for a in paths:
        assert (tmp_path / "fresh" / a.name).read_bytes() == a.read_bytes(), a.name
    assert str(out) not in (out / f"{der.problem.name}.c").read_text()


# ---------------------------------------------------------------------------
# values
# ---------------------------------------------------------------------------


def test_terms_match_sympy(built):
    der, _, _, lib = built
    p = der.problem
    phi_term = "phi_single" if p.dynamics == "single" else "phi_double"
    for i in range(1, p.N + 1):
        for t, x, v in _points(p, 3, seed=i):
            ref = evaluate_agent(der, i, t, list(x), list(v),
                                 terms=("grad", "hessian", phi_term, "S"))
            assert_close(lib.grad(i, t, x), ref["grad"], f"grad {i}")
            assert_close(lib.hessian(i, t, x), ref["hessian"], f"hessian {i}")
            assert_close(lib.phi(i, t, x, v), ref[phi_term], f"phi {i}")
            S = lib.S(i, t, x, v)
            if p.dynamics == "single":
                assert np.all(S == 0.0)
                # v unused for the single integrator: NULL is fine
                assert_close(lib.phi(i, t, x, None), ref[phi_term], "phi v=NULL")
            else:
                assert_close(S, ref["S"], f"S {i}")


def test_potential_matches_sympy(built):
    der, _, _, lib = built
    m, R = der.problem.m, der.problem.swarm.R
    rng = np.random.default_rng(5)
    for k in range(12):
        rel = _rel(rng, m, 0.05 * R, 0.97 * R)
        for initial in (True, False):
            assert_close(lib.potential_grad(rel, initial),
                         evaluate_potential_grad(der, list(rel), initial), f"dV {initial}")
            assert_close(lib.potential(rel, initial), _potential_value(der, rel, initial),
                         f"V {initial}")
        far = _rel(rng, m, R, 3 * R)
        assert np.all(lib.potential_grad(far, False) == 0.0)
        assert_close(lib.potential(far, False), _potential_value(der, far, False), "V far")


def _control_ref(der, i, t, x, v, rel_x, rel_v, initial):
    p = der.problem
    phi_term = "phi_single" if p.dynamics == "single" else "phi_double"
    phi = np.array(evaluate_agent(der, i, t, list(x), list(v), terms=(phi_term,))[phi_term])
    s = np.zeros(p.m)
    for r, ini in zip(rel_x, initial):
        s += np.array(evaluate_potential_grad(der, list(r), bool(ini)))
    a, b = p.gains.alpha, p.gains.beta
    if p.dynamics == "single":
        return -a * s - b * np.sign(s) + phi
    rel_v = np.asarray(rel_v)
    return -s - a * rel_v.sum(axis=0) - b * np.sign(rel_v).sum(axis=0) + phi


def test_control_matches_equation(built):
    der, _, _, lib = built
    p = der.problem
    rng = np.random.default_rng(11)
    for i in range(1, p.N + 1):
        t, x, v = next(_points(p, 1, seed=100 + i))
        n = int(rng.integers(1, 5))
        rel_x = np.array([_rel(rng, p.m, 0.1 * p.swarm.R, 0.95 * p.swarm.R) for _ in range(n)])
        rel_v = rng.uniform(-2, 2, (n, p.m))
        rel_v[0, 0] = 0.0                     # sgn(0) = 0
        initial = rng.integers(0, 2, n)
        ref = _control_ref(der, i, t, x, v, rel_x, rel_v, initial)
        got = lib.control(i, t, x, v, rel_x, rel_v if p.dynamics == "double" else None,
                          initial)
        assert_close(got, ref, f"control {i}")


def test_control_without_neighbours_and_sgn_zero(built):
    der, _, _, lib = built
    p = der.problem
    t, x, v = 2.0, np.full(p.m, 0.3), np.full(p.m, -0.2)
    phi = lib.phi(1, t, x, v)
    assert np.array_equal(lib.control(1, t, x, v, None, None, None), phi)
    # two mirrored neighbours: the sums are exactly 0, so sgn(0) = 0 and u = phi
    r = np.linspace(0.5, 1.0, p.m)
    w = np.linspace(-1.0, 2.0, p.m)
    rel_v = np.array([w, -w]) if p.dynamics == "double" else None
    for ini in ([1, 1], [0, 0]):
        assert np.array_equal(lib.control(1, t, x, v, np.array([r, -r]), rel_v, ini), phi)


@settings(deadline=None, max_examples=15)
@given(t=st.floats(0, 60), x=st.lists(st.floats(-5, 5), min_size=2, max_size=2),
       v=st.lists(st.floats(-5, 5), min_size=2, max_size=2), i=st.integers(1, 6),
       rel=st.lists(st.tuples(st.floats(0.3, 3.0), st.floats(-3.0, 3.0), st.booleans()),
                    min_size=0, max_size=3))
def test_control_hypothesis(built, t, x, v, i, rel):
    der, _, _, lib = built
    p = der.problem
    rel_x = np.array([[a, b] for a, b, _ in rel]).reshape(-1, 2)
    initial = [int(c) for _, _, c in rel]
    rel_v = np.array([[b, -a] for a, b, _ in rel]).reshape(-1, 2)
    # a sign argument within round-off of 0 has no sign to agree on: the exact
    # reference and the double C may take sgn(s_k) on either side there (found: rel =
    # (0.5, 5e-324) at r = d, where V'(r) is 0 in double and > 0 exactly)
    s = sum((np.array(evaluate_potential_grad(der, list(r), bool(c))) for r, c in
             zip(rel_x, initial)), np.zeros(p.m))
    assume(not np.any((np.abs(s) < 1e-9) & (s != 0)))
    ref = _control_ref(der, i, t, x, v, rel_x, rel_v, initial)
    got = lib.control(i, t, np.array(x), np.array(v), rel_x if len(rel) else None,
                      (rel_v if len(rel) else None) if p.dynamics == "double" else None,
                      initial if len(rel) else None)
    assert_close(got, ref, f"control {i}")


def test_out_of_range_agent_is_nan(built):
    der, _, _, lib = built
    p = der.problem
    x = np.zeros(p.m)
    lib = lib.unchecked          # the binding would refuse i outside 1..N
    for i in (0, -3, p.N + 1, 10 ** 6):
        assert np.all(np.isnan(lib.grad(i, 1.0, x)))
        assert np.all(np.isnan(lib.hessian(i, 1.0, x)))
        assert np.all(np.isnan(lib.phi(i, 1.0, x, x)))
        assert np.all(np.isnan(lib.S(i, 1.0, x, x)))
        rel = np.ones((1, p.m))
        assert np.all(np.isnan(lib.control(i, 1.0, x, x, rel, rel, [1])))


def test_nonfinite_inputs_propagate(built):
    der, _, _, lib = built
    p = der.problem
    nan, inf = math.nan, math.inf
    x = np.array([nan] + [0.5] * (p.m - 1))
    assert np.isnan(lib.grad(1, 1.0, x)[0])
    assert np.all(np.isnan(lib.phi(1, nan, np.zeros(p.m), np.zeros(p.m))))
    assert not np.all(np.isfinite(lib.grad(2, inf, np.zeros(p.m))))
    rel = np.array([[nan] * p.m])
    assert np.all(np.isnan(lib.potential_grad(rel[0], True)))
    assert np.all(lib.potential_grad(rel[0], False) == 0.0)     # r < R is false for NaN
    u = lib.control(1, 1.0, np.zeros(p.m), np.zeros(p.m), rel, rel, [1])
    assert np.all(np.isnan(u))


# ---------------------------------------------------------------------------
# agents sharing costs, the class table, the post-processor
# ---------------------------------------------------------------------------


def _shared_spec(N: int, overrides: dict[int, str]) -> dict:
    return {"name": "shared_costs", "dynamics": "double", "agents": N, "state": ["a", "b"],
            "cost": "(a - sin(t))**2 + 2*(b + 0.5)**2 + 0.1*a*b",
            "agent": {str(k): {"cost": c} for k, c in overrides.items()},
            "gains": {"alpha": 1.0, "beta": 2.0},
            "swarm": {"radius": 3.0, "spacing": 0.5}}


@pytest.mark.parametrize("N,every", [(5, None), (40, 2)], ids=["one-class", "table"])
def test_shared_costs(tmp_path, N, every):
    other = "(a + cos(t))**2 + (b - 1)**2 + exp(0.1*a)"
    overrides = {} if every is None else {k: other for k in range(2, N + 1, every)}
    der = derive(problem_from_dict(_shared_spec(N, overrides)))
    paths, lib = _build(der, tmp_path / "c", tmp_path / "so")
    src = paths[1].read_text()
    classes = 1 if every is None else 2
    assert len(re.findall(r"^static int casadi_f\d+\(", src, re.M)) == 4 * classes + 4
    assert ("shared_costs_class_table" in src) == (every is not None)
    rng = np.random.default_rng(3)
    for i in sorted({1, 2, 3, N - 1, N}):
        t, x, v = float(rng.uniform(0, 5)), rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 2)
        ref = evaluate_agent(der, i, t, list(x), list(v), terms=("grad", "phi_double", "S"))
        assert_close(lib.grad(i, t, x), ref["grad"], f"grad {i}")
        assert_close(lib.phi(i, t, x, v), ref["phi_double"], f"phi {i}")
        assert_close(lib.S(i, t, x, v), ref["S"], f"S {i}")
    assert np.all(np.isnan(lib.unchecked.grad(N + 1, 0.0, np.zeros(2))))


def test_render_is_pure_and_options_documented():
    der = derive(load_spec(PAPER["paper_double"]))
    a, b = render(der.problem), render(der.problem)
    assert a == b
    assert CASADI_OPTIONS["casadi_int"] == "int" and CASADI_OPTIONS["with_mem"] is False
    assert "paper_double_cas_" in a["paper_double.c"]       # CasADi's prefix option


def test_postprocessor_rejects_unknown_constructs():
    with pytest.raises(CasadiOutputError):
        clean("int mystery(void) {\n  return 1;\n}\n", "x_cas")
    assert issubclass(CasadiOutputError, CodegenError)


def test_generate_verify_flag(tmp_path):
    der = derive(load_spec(PAPER["paper_single"]))
    paths = generate(der, tmp_path, verify=True)
    assert all(p.exists() for p in paths)
