"""The shared C layer (codegen/c): the control law of Eq. (usingleswarm) / Eq. (uswarm)
exists once in C, both backends emit the same control section, NAME_control is
NAME_control_gains with the compiled-in gains, the run-time gains follow the law as
computed in NumPy from the kernels, the backend contract holds, and the generated C
compiles strictly and deterministically.  The ctypes checks here call the compiled-in
form (generated/<example>/<backend>-compiled, ``--constants compiled``); the run-time
form (NAME_params) is called through codegen.compiled in tests/test_params.py and
tests/test_differential.py."""

from __future__ import annotations

import ctypes
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from codegen.c import BackendConfig, CONTROL_MARKER, control_section
from codegen.c.literals import comment_text, double_literal
from codegen.compiled import arg_structs
from codegen.emit import BACKENDS, backend_config
from codegen.emit import render as emit_render
from codegen.regenerate import targets
from codegen.toolchain import STRICT_CFLAGS, compiler

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ("paper_single", "paper_double")
#: golden folder suffixes: the run-time form (default) and the compiled-in one
VARIANTS = ("", "-compiled")
#: sim.c and the parts it includes (one translation unit)
SIM_SOURCES = sorted((ROOT / "verify" / "sim" / "harness").glob("sim*.c"))

D = ctypes.c_double
P = ctypes.POINTER(ctypes.c_double)
IP = ctypes.POINTER(ctypes.c_int)


def _strip_comments(code: str) -> str:
    return re.sub(r"/\*.*?\*/", " ", code, flags=re.S)


# ---------------------------------------------------------------------------
# the law exists once
# ---------------------------------------------------------------------------


def test_harness_has_no_copy_of_the_law():
    """sim.c (and the parts it includes) never multiplies by alpha and never builds u
    from phi or beta itself: every u it uses comes from NAME_control, NAME_control_gains
    or NAME_control_assemble.  Re-adding a copy of either law (both have an alpha
    term) makes this fail."""
    assert len(SIM_SOURCES) >= 2, SIM_SOURCES
    code = _strip_comments("\n".join(f.read_text() for f in SIM_SOURCES))
    assert not re.search(r"\balpha\s*\*|\*\s*alpha\b", code), "alpha arithmetic in sim.c"
    for stmt in re.findall(r"\b(?:ui|u|w->u)\s*\[[^\]]*\]\s*[-+]?=[^;]*;", code):
        assert "beta" not in stmt and "ph" not in stmt and "alpha" not in stmt, stmt
    for fn in ("control_gains", "control_assemble", "control_sums"):
        assert f"TVS_SYM({fn})" in code


@pytest.mark.parametrize("example", EXAMPLES)
def test_law_written_once_per_generated_file(example):
    for backend in BACKENDS:
        c = _strip_comments((ROOT / "generated" / example / backend / f"{example}.c").read_text())
        assert len(re.findall(r"\balpha\s*\*", c)) == 1, backend  # in NAME_control_assemble
        assert c.count("p->alpha") == 1 and f"{example.upper()}_ALPHA" not in c, \
            backend  # NAME_control
        c = _strip_comments((ROOT / "generated" / example / f"{backend}-compiled"
                             / f"{example}.c").read_text())
        assert len(re.findall(r"\balpha\s*\*", c)) == 1, backend
        assert c.count(f"{example.upper()}_ALPHA") == 1, backend


def test_backend_templates_hold_no_law():
    for backend in BACKENDS:
        folder = backend_config(backend).template_dir()
        for tmpl in folder.iterdir():
            text = _strip_comments(tmpl.read_text())
            assert "ALPHA" not in text and "alpha" not in text and "_sgn" not in text, tmpl
            assert "_control" not in text, tmpl


@pytest.mark.parametrize("example", EXAMPLES)
def test_backends_share_the_control_section(example):
    for var in VARIANTS:
        texts = {b: (ROOT / "generated" / example / f"{b}{var}" / f"{example}.c").read_text()
                 for b in BACKENDS}
        sections = {b: control_section(t) for b, t in texts.items()}
        assert all(CONTROL_MARKER in s for s in sections.values())
        assert len(set(sections.values())) == 1, f"control sections differ between backends{var}"
    headers = {b: (ROOT / "generated" / example / b / f"{example}.h").read_text() for b in BACKENDS}
    ag, nb = f"const {example}_agent *ag", f"const {example}_neighbours *nb"
    r = f"{example}_real"
    for h in headers.values():
        assert (f"void {example}_control_gains(const {example}_params *p, {ag}, {nb}, "
                f"{r} alpha, {r} beta, {r} *u);") in h
        assert f"void {example}_control(const {example}_params *p, {ag}, {nb}, {r} *u);" in h
    headers = {b: (ROOT / "generated" / example / f"{b}-compiled" / f"{example}.h").read_text()
               for b in BACKENDS}
    for h in headers.values():
        assert (f"void {example}_control_gains({ag}, {nb}, {r} alpha, {r} beta, "
                f"{r} *u);") in h
        assert f"void {example}_control({ag}, {nb}, {r} *u);" in h


# ---------------------------------------------------------------------------
# the backend contract, literals, determinism
# ---------------------------------------------------------------------------


def test_backend_contract():
    for name in BACKENDS:
        cfg = backend_config(name)
        assert isinstance(cfg, BackendConfig) and cfg.name == name
        assert (cfg.template_dir() / cfg.kernel_template).is_file()
        outs = [item.output for item in cfg.templates_to_render("double")]
        assert outs == ["{name}.h", "{name}.c", "Makefile"]
    with pytest.raises(ValueError, match="backend"):
        backend_config("fortran")
    emit_src = (ROOT / "codegen" / "emit.py").read_text()
    assert not re.search(r"==\s*['\"](sympy|casadi)['\"]", emit_src)


def test_one_literal_and_one_escaper():
    from fractions import Fraction

    from codegen import CodegenError
    assert double_literal(Fraction(1, 5)) == "0.2" and double_literal(2) == "2.0"
    with pytest.raises(CodegenError):
        double_literal(float("inf"))
    assert comment_text("a */ b /* c ??= \\ \u00e9") == "a * / b / * c ? ?= / ?"
    # nobody else defines a literal printer or an escaper
    for path in (ROOT / "codegen").rglob("*.py"):
        if path.parent.name == "c":
            continue
        src = path.read_text()
        assert not re.search(r"^def (double_literal|_double|_c_double|_comment_text)\(", src, re.M), path


@pytest.fixture(scope="module")
def derivations():
    from symbolic.derive import derive
    from symbolic.spec import load_spec
    return {ex: derive(load_spec(ROOT / "examples" / f"{ex}.toml")) for ex in EXAMPLES}


@pytest.mark.parametrize("backend", BACKENDS)
def test_deterministic(derivations, backend):
    for ex, der in derivations.items():
        a = emit_render(der, backend_config(backend))
        b = emit_render(der, backend_config(backend))
        assert a == b
        for text in a.values():
            assert text.isascii()
            assert not re.search(r"\b(malloc|calloc|realloc|free|alloca)\s*\(", text)


# ---------------------------------------------------------------------------
# compiled: strict C99, control == control_gains(ALPHA, BETA), run-time gains
# ---------------------------------------------------------------------------


class _Lib:
    def __init__(self, so: Path, name: str):
        self.name = name
        self.lib = ctypes.CDLL(str(so))
        f = {k: getattr(self.lib, f"{name}_{k}") for k in
             ("phi", "potential_grad", "control", "control_gains", "control_sums",
              "control_assemble")}
        f["phi"].argtypes = [ctypes.c_int, D, P, P, P]
        f["potential_grad"].argtypes = [P, ctypes.c_int, P]
        PA, PN = (ctypes.POINTER(t) for t in arg_structs("double"))
        f["control"].argtypes = [PA, PN, P]
        f["control_gains"].argtypes = [PA, PN, D, D, P]
        f["control_sums"].argtypes = [PN, P, P]
        f["control_assemble"].argtypes = [P, P, P, P, D, D, P]
        for fn in f.values():
            fn.restype = None
        self.f = f

    @staticmethod
    def p(a):
        return np.ascontiguousarray(a, dtype=float).ctypes.data_as(P)


def _build(tmp: Path, folder: Path, name: str) -> _Lib:
    so = tmp / f"lib{name}_{folder.name}.so"
    cmd = [*compiler(), *STRICT_CFLAGS, "-fPIC", "-shared", str(folder / f"{name}.c"),
           "-o", str(so), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return _Lib(so, name)


@pytest.fixture(scope="module")
def libs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("clayer")
    return {(ex, b): _build(tmp, ROOT / "generated" / ex / f"{b}-compiled", ex)
            for ex in EXAMPLES for b in BACKENDS}


@pytest.mark.parametrize("target", targets(), ids=lambda t: f"{t.example}/{t.folder.name}")
def test_strict_compile_of_header_and_source(tmp_path, target):
    """Every golden folder: both forms (run-time, compiled-in) of both backends."""
    folder, example = target.folder, target.example
    for src, lang in ((folder / f"{example}.c", []), (folder / f"{example}.h", ["-x", "c"])):
        r = subprocess.run([*compiler(), *lang, *STRICT_CFLAGS, "-c", str(src), "-o",
                            str(tmp_path / "x.o")], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr


def _hdr(example, backend, key):
    """The value of ``#define NAME_KEY``: an integer, or the decimal of NAME_REAL_C(...)."""
    h = (ROOT / "generated" / example / f"{backend}-compiled" / f"{example}.h").read_text()
    text = re.search(rf"^#define {example.upper()}_{key} +(\S+)", h, re.M).group(1)
    return re.sub(rf"^{example.upper()}_REAL_C\((.*)\)$", r"\1", text)


def _inputs(rng, m, n):
    x = rng.uniform(-2, 2, m)
    v = rng.uniform(-1, 1, m)
    rel_x = rng.uniform(-0.6, 0.6, (n, m))
    rel_x[np.linalg.norm(rel_x, axis=1) < 0.1] += 0.3
    rel_v = rng.uniform(-1, 1, (n, m))
    if n:
        rel_v[0, 0] = 0.0  # sgn(0) = 0
    initial = rng.integers(0, 2, n).astype(np.intc)
    return x, v, rel_x, rel_v, initial


def _rows(lib, rel_x, rel_v, initial):
    """The NAME_neighbours of the rows (no ids: the compiled-in controllers ignore them);
    the arrays are kept alive on the struct."""
    keep = [np.ascontiguousarray(a, dtype=float) for a in (rel_x, rel_v)]
    nb = arg_structs("double")[1](len(rel_x), None, *(a.ctypes.data_as(P) for a in keep),
                                  initial.ctypes.data_as(IP))
    nb._keep = (keep, initial)
    return nb


def _call(lib, which, i, t, x, v, rel_x, rel_v, initial, m, *gains):
    u = np.empty(m)
    xx, vv = (np.ascontiguousarray(a, dtype=float) for a in (x, v))
    ag = arg_structs("double")[0](i, t, xx.ctypes.data_as(P), vv.ctypes.data_as(P))
    lib.f[which](ctypes.byref(ag), ctypes.byref(_rows(lib, rel_x, rel_v, initial)), *gains,
                 lib.p(u))
    return u


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("example", EXAMPLES)
def test_control_is_control_gains_with_compiled_gains(libs, example, backend):
    lib = libs[(example, backend)]
    alpha, beta = float(_hdr(example, backend, "ALPHA")), float(_hdr(example, backend, "BETA"))
    m, N = int(_hdr(example, backend, "M")), int(_hdr(example, backend, "N"))
    rng = np.random.default_rng(7)
    for trial in range(60):
        args = _inputs(rng, m, int(rng.integers(0, 5)))
        i, t = int(rng.integers(1, N + 1)), float(rng.uniform(0, 5))
        a = _call(lib, "control", i, t, *args, m)
        b = _call(lib, "control_gains", i, t, *args, m, alpha, beta)
        assert a.tobytes() == b.tobytes(), (trial, a, b)


def _law(lib, dynamics, i, t, x, v, rel_x, rel_v, initial, m, alpha, beta):
    """Eq. (usingleswarm) / Eq. (uswarm) in NumPy from the kernels phi and
    potential_grad (sgn(0) = 0)."""
    phi = np.empty(m)
    lib.f["phi"](i, t, lib.p(x), lib.p(v), lib.p(phi))
    s = np.zeros(m)
    for row, ini in zip(rel_x, initial):
        g = np.empty(m)
        lib.f["potential_grad"](lib.p(row), int(ini), lib.p(g))
        s += g
    if dynamics == 1:
        return -alpha * s - beta * np.sign(s) + phi
    return -s - alpha * rel_v.sum(axis=0) - beta * np.sign(rel_v).sum(axis=0) + phi


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("example", EXAMPLES)
def test_control_gains_follows_the_law(libs, example, backend):
    lib = libs[(example, backend)]
    m, N = int(_hdr(example, backend, "M")), int(_hdr(example, backend, "N"))
    dyn = int(_hdr(example, backend, "DYNAMICS"))
    rng = np.random.default_rng(11)
    for trial in range(60):
        args = _inputs(rng, m, int(rng.integers(0, 5)))
        i, t = int(rng.integers(1, N + 1)), float(rng.uniform(0, 5))
        alpha, beta = float(rng.uniform(0, 20)), float(rng.uniform(0, 20))
        got = _call(lib, "control_gains", i, t, *args, m, alpha, beta)
        ref = _law(lib, dyn, i, t, *args, m, alpha, beta)
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12 * (1 + np.abs(ref).max()),
                                   err_msg=f"trial {trial}")


@pytest.mark.parametrize("example", EXAMPLES)
def test_assemble_with_a_supplied_sign_vector(libs, example):
    """The implicit integrators pass their own selection sigma of the set-valued
    sign: u = assemble(sums, sigma, phi) follows the law with sgn replaced by sigma,
    and sigma = sgn(...) gives control_gains bit for bit."""
    lib = libs[(example, "sympy")]
    m, dyn = int(_hdr(example, "sympy", "M")), int(_hdr(example, "sympy", "DYNAMICS"))
    rng = np.random.default_rng(3)
    for _ in range(30):
        x, v, rel_x, rel_v, initial = _inputs(rng, m, 3)
        alpha, beta = float(rng.uniform(0, 5)), float(rng.uniform(0, 5))
        s, w, phi, u = np.empty(m), np.empty(m), np.empty(m), np.empty(m)
        nb = _rows(lib, rel_x, rel_v, initial)
        lib.f["control_sums"](ctypes.byref(nb), lib.p(s), lib.p(w))
        lib.f["phi"](1, 0.5, lib.p(x), lib.p(v), lib.p(phi))
        sigma = rng.uniform(-1, 1, m) * (3 if dyn == 2 else 1)
        lib.f["control_assemble"](lib.p(s), lib.p(w), lib.p(sigma), lib.p(phi), alpha, beta,
                                  lib.p(u))
        ref = (-alpha * s - beta * sigma + phi) if dyn == 1 else \
            (-s - alpha * rel_v.sum(axis=0) - beta * sigma + phi)
        np.testing.assert_allclose(u, ref, rtol=1e-13, atol=1e-13)
        sg = np.sign(s) if dyn == 1 else np.sign(rel_v).sum(axis=0)
        lib.f["control_assemble"](lib.p(s), lib.p(w), lib.p(sg), lib.p(phi), alpha, beta, lib.p(u))
        gains = _call(lib, "control_gains", 1, 0.5, x, v, rel_x, rel_v, initial, m, alpha, beta)
        assert u.tobytes() == gains.tobytes()


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("example", EXAMPLES)
def test_control_gains_nan_and_no_neighbours(libs, example, backend):
    lib = libs[(example, backend)]
    m, N = int(_hdr(example, backend, "M")), int(_hdr(example, backend, "N"))
    x, v = np.full(m, 0.3), np.full(m, -0.2)
    empty, no = np.zeros((0, m)), np.zeros(0, dtype=np.intc)
    for i in (0, N + 1):  # agent index outside 1..N: u is NaN
        assert np.all(np.isnan(_call(lib, "control_gains", i, 1.0, x, v, empty, empty, no, m,
                                     2.0, 3.0)))
    phi = np.empty(m)
    lib.f["phi"](1, 1.0, lib.p(x), lib.p(v), lib.p(phi))
    u = _call(lib, "control_gains", 1, 1.0, x, v, empty, empty, no, m, 2.0, 3.0)
    assert u.tobytes() == phi.tobytes()  # no neighbours: s = w = sgn terms = 0
