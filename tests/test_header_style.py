"""The generated C reads like a careful embedded library (issue 25 item 5):

* no macro, field or comment the spec does not have: a double-integrator controller
  (and the internal velocity of law ``extension``) has no ``NAME_TAU``, no ``p->tau``
  and no comment on tau; the law's EPSILON / GAMMA only where the [law] has them;
* comments cite the paper by its printed equation numbers or plain text
  (codegen.c.paper.CITATIONS), never by the LaTeX labels of its source (Eq. uswarm,
  Theorem theoremswarmdouble, Definition defswarm), in the goldens under generated/
  and in a few law variants generated here (run-time and compiled-in constants,
  single precision, both backends);
* the control functions take the agent and its neighbour rows as two structs,
  ``NAME_agent`` and ``NAME_neighbours``, so that ``NAME_control`` has at most 6
  parameters (p, ag, nb, u: 4 at run time, 3 compiled in) in the goldens and the law
  variants;
* every macro is upper case, the spec's name upper-cased as prefix (``PAPER_SINGLE_N``,
  ``NAME_LAW_STATE``), while functions and types keep the name as written
  (``paper_single_control``, ``paper_single_params``), as in CasADi's generated code
  (upper-case macros beside its ``casadi_real``): every ``#define`` of the goldens' and
  the law variants' headers, and every one of their sources outside CasADi's own block;
* one file serves double and float, after CasADi's ``casadi_real``: the header defines
  ``NAME_real`` (double, or float under ``-DNAME_FLOAT``, a default set under
  ``#ifndef``) and the literal macro ``NAME_REAL_C``; no scalar of the generated C is a
  bare ``double`` or ``float``, no floating literal is outside ``NAME_REAL_C(...)`` and
  no <math.h> function is called by its own name (``NAME_SQRT``, defined in the .c for
  the functions it calls, sorted); ``--scalar float`` changes only the Makefile; every
  file compiles warning-free both ways, float with -Wdouble-promotion
  -Wfloat-conversion.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from codegen.c.paper import CITATIONS, LABELS, LAW_FORMULAS, cite_text
from codegen.emit import backend_config
from codegen.emit import render as emit_render
from symbolic.spec import parse_spec

ROOT = Path(__file__).resolve().parent.parent
SEED = Path("/work/shared/seeds/000_c077b10e6d0fb343.txt")   # the paper's LaTeX, if present
GOLDENS = sorted(p for p in (ROOT / "generated").rglob("*") if p.suffix in (".c", ".h"))

#: labels that are also English or C words: only their reference forms are refused
_WORDS = {"single", "double"}
_LABEL_RE = re.compile(
    "|".join([rf"(?<![\w:-]){re.escape(k)}(?![\w:-])" for k in LABELS
              if k not in _WORDS and not k.startswith("sec:")]
             + [rf"(?:Eq\.|Eqs\.|Theorem|Definition)\s*\(?{re.escape(k)}\b" for k in _WORDS]
             + [r"\bsec:\w+", r"\\label\b", r"\\eqref\b", r"\\ref\b"]))

SPEC = """
name = "{name}"
dynamics = "{dynamics}"
agents = 4
state = ["rx", "ry"]
cost = "(rx - i*sin(0.2*t))**2 + (ry - i*cos(0.2*t))**2"

[gains]
alpha = 2.0
beta = 5.0
{tau}

[swarm]
radius = 5.0
spacing = 0.5
potential = "barrier"
{law}
"""

#: (name, dynamics, [law] blocks or None)
LAWS = [
    ("hs_single", "single", None),
    ("hs_double", "double", None),
    ("hs_s_adapt", "single", ["pairwise", "boundary-tanh", "adaptive"]),
    ("hs_s_ext", "single", ["extension", "boundary-sat"]),
    ("hs_d_adapt", "double", ["boundary-tanh", "adaptive"]),
]
#: (backend, constants, scalar)
MODES = [("sympy", "runtime", "double"), ("sympy", "compiled", "double"),
         ("sympy", "runtime", "float"), ("casadi", "runtime", "double")]


def _problem(name, dynamics, blocks):
    law = "" if blocks is None else "\n[law]\nblocks = [" + ", ".join(f'"{b}"' for b in blocks) + "]\n"
    return parse_spec(SPEC.format(name=name, dynamics=dynamics, law=law,
                                  tau="tau = 1.0" if dynamics == "single" else ""))


_CACHE: dict = {}


def _files(case, mode) -> dict[str, str]:
    key = (case[0], mode)
    if key not in _CACHE:
        backend, constants, scalar = mode
        import dataclasses
        cfg = dataclasses.replace(backend_config(backend, scalar), constants=constants)
        _CACHE[key] = emit_render(_problem(*case), cfg)
    return _CACHE[key]


def _labels_in(text: str) -> list[str]:
    return sorted({m.group(0) for m in _LABEL_RE.finditer(text)})


def test_labels_are_the_papers():
    """LABELS is every \\label of the paper's source (when the source is at hand)."""
    if not SEED.exists():
        pytest.skip("the paper's LaTeX source is not on this machine")
    found = set(re.findall(r"\\label\{([^}]*)\}", SEED.read_text(encoding="utf-8", errors="replace")))
    assert found == set(LABELS)
    assert set(CITATIONS) <= set(LABELS) and set(LAW_FORMULAS) <= set(CITATIONS)


def test_cite_text_rewrites_references_only():
    assert cite_text("u_i of Eq. (uswarm); Eq. usingleswarm; (uswarm)") == \
        "u_i of Eq. (11); Eq. (5); Eq. (11)"
    assert "theoremswarmdouble" not in cite_text("proof of Theorem theoremswarmdouble")
    assert "defswarm" not in cite_text("(Definition defswarm)")
    assert cite_text("(double)x + (single)") == "(double)x + (single)"   # casts stay


def test_the_label_pattern_finds_labels():
    assert _labels_in("law Eq. (uswarm) and Theorem theoremswarmdouble") == \
        ["theoremswarmdouble", "uswarm"]
    assert _labels_in("(double)x; double integrator; Eq. (11)") == []
    assert _labels_in("Eq. (double)") == ["Eq. (double"]


@pytest.mark.parametrize("path", GOLDENS, ids=lambda p: str(p.relative_to(ROOT / "generated")))
def test_golden_has_no_paper_label(path):
    assert _labels_in(path.read_text(encoding="ascii")) == []


@pytest.mark.parametrize("path", [p for p in GOLDENS if p.suffix == ".h"
                                  and "paper_double" in p.parts],
                         ids=lambda p: str(p.relative_to(ROOT / "generated")))
def test_double_golden_header_has_no_tau(path):
    h = path.read_text(encoding="ascii")
    assert "TAU" not in h and not re.search(r"\btau\b", h)
    c = path.with_suffix(".c").read_text(encoding="ascii")
    assert "TAU" not in c and not re.search(r"\btau\b", c)


def test_single_golden_header_has_tau():
    h = (ROOT / "generated" / "paper_single" / "sympy" / "paper_single.h").read_text()
    assert re.search(r"^#define PAPER_SINGLE_TAU +PAPER_SINGLE_REAL_C\(1\.0\) ", h, re.M)
    assert re.search(r"^  paper_single_real tau; ", h, re.M)


@pytest.mark.parametrize("mode", MODES, ids=lambda m: "-".join(m))
@pytest.mark.parametrize("case", LAWS, ids=lambda c: c[0])
def test_law_variant_style(case, mode):
    name, dynamics, blocks = case
    files = _files(case, mode)
    h, c = files[f"{name}.h"], files[f"{name}.c"]
    for text in (h, c):
        assert _labels_in(text) == []
    has_tau = dynamics == "single" and (blocks is None or "extension" not in blocks)
    # tau: the macro, the field and every mention only where phi_i has it
    assert bool(re.search(rf"^#define {name.upper()}_TAU ", h, re.M)) == has_tau
    if not has_tau:
        assert "TAU" not in h and not re.search(r"\btau\b", h)
        assert "TAU" not in c and not re.search(r"\btau\b", c)
    # the law's constants only where the law has them
    smooth = blocks is not None and any(b.startswith("boundary-") for b in blocks)
    adaptive = blocks is not None and "adaptive" in blocks
    N = name.upper()                                          # the macros' prefix
    assert (f"{N}_EPSILON" in h) == smooth and (f"{N}_GAMMA" in h) == adaptive
    assert bool(re.search(r"\bepsilon\b", h)) == smooth
    assert bool(re.search(r"\bgamma\b", h)) == adaptive
    assert (f"{N}_LAW_STATE" in h) == (blocks is not None)
    assert (f"{N}_BETA_OFFSET" in h) == adaptive
    if mode[1] == "runtime":
        struct = h[h.index("typedef struct {"):h.index(f"}} {name}_params;")]
        assert bool(re.search(r"\btau;", struct)) == has_tau
        assert bool(re.search(r"\bepsilon;", struct)) == smooth
        assert bool(re.search(r"\bgamma;", struct)) == adaptive


#: the most parameters NAME_control may take (issue 25 item 5)
MAX_CONTROL_PARAMS = 6


def _params_of(h: str, fn: str) -> list[str]:
    """The parameters of the prototype of ``fn`` in the header text ``h``."""
    m = re.search(rf"^void {re.escape(fn)}\(([^)]*)\);", h, re.M)
    assert m, f"no prototype of {fn}"
    return [" ".join(a.split()) for a in m.group(1).split(",")]


def _check_control_api(name: str, h: str, runtime: bool, law: bool) -> None:
    real = f"{name}_real"
    ag, nb = f"const {name}_agent *ag", f"const {name}_neighbours *nb"
    p = [f"const {name}_params *p"] if runtime else []
    # the two typedefs, with their fields in this order
    agent = re.search(rf"typedef struct {{([^}}]*)}} {name}_agent;", h)
    rows = re.search(rf"typedef struct {{([^}}]*)}} {name}_neighbours;", h)
    assert agent and rows, "no NAME_agent / NAME_neighbours typedef"
    def fields(body):
        code = re.sub(r"/\*.*?\*/", " ", body, flags=re.S)
        return [" ".join(f.split()) + ";" for f in code.split(";") if f.strip()]
    assert fields(agent.group(1)) == ["int i;", f"{real} t;", f"const {real} *x;",
                                      f"const {real} *v;"]
    assert fields(rows.group(1)) == ["int n;", "const int *ids;", f"const {real} *rel_x;",
                                     f"const {real} *rel_v;", "const int *initial;"]
    control = _params_of(h, f"{name}_control")
    assert len(control) <= MAX_CONTROL_PARAMS, control
    assert control == p + [ag, nb, f"{real} *u"]
    assert _params_of(h, f"{name}_control_gains") == \
        p + [ag, nb, f"{real} alpha", f"{real} beta", f"{real} *u"]
    assert _params_of(h, f"{name}_control_sums") == \
        p + (["int i"] if runtime else []) + [nb, f"{real} *s", f"{real} *w"]
    if law:
        assert _params_of(h, f"{name}_control_law") == \
            p + [ag, f"const {real} *z", nb, f"{real} alpha", f"{real} beta", f"{real} *u",
                 f"{real} *dz"]
    else:
        assert f"{name}_control_law" not in h


@pytest.mark.parametrize("path", [p for p in GOLDENS if p.suffix == ".h"],
                         ids=lambda p: str(p.relative_to(ROOT / "generated")))
def test_golden_control_takes_at_most_six_parameters(path):
    h = path.read_text(encoding="ascii")
    name = path.stem
    _check_control_api(name, h, runtime=not path.parent.name.endswith("-compiled"),
                       law=f"{name}_control_law" in h)


@pytest.mark.parametrize("mode", MODES, ids=lambda m: "-".join(m))
@pytest.mark.parametrize("case", LAWS, ids=lambda c: c[0])
def test_law_variant_control_takes_at_most_six_parameters(case, mode):
    name, _, blocks = case
    h = _files(case, mode)[f"{name}.h"]
    _check_control_api(name, h, runtime=mode[1] == "runtime", law=blocks is not None)


#: a ``#define`` at the start of a line (a comment's "#define" is not one)
_DEFINE_RE = re.compile(r"^\s*#\s*define\s+([A-Za-z_]\w*)", re.M)


def _defines_in(text: str, casadi: bool = False) -> list[str]:
    """The names #define'd in ``text``; with ``casadi`` the names of CasADi's own
    generated block (``casadi_real``, ``casadi_f0``, ``CASADI_PREFIX``) are left out:
    they are CasADi's, not tvswarm's."""
    names = _DEFINE_RE.findall(text)
    if casadi:
        names = [d for d in names if not d.lower().startswith(("casadi_", "_casadi_"))]
    return names


def _check_macros(name: str, files: dict[str, str]) -> None:
    pre = name.upper() + "_"
    texts = {f: t for f, t in files.items() if f.endswith((".c", ".h"))}
    seen = set()
    for fname, text in texts.items():
        for d in _defines_in(text, casadi=True):
            seen.add(d)
            assert d == d.upper(), f"{fname}: macro {d} is not upper case"
            assert d.startswith(pre) or d == f"TVSWARM_{pre}H", f"{fname}: macro {d}"
    assert {f"{pre}N", f"{pre}M", f"{pre}DYNAMICS", f"TVSWARM_{pre}H"} <= seen
    # no macro is used (code or comment) under the spec's name as written
    for d in seen - {f"TVSWARM_{pre}H"}:
        old = name + "_" + d[len(pre):]
        if old != d:
            for fname, text in texts.items():
                assert not re.search(rf"\b{re.escape(old)}\b", text), f"{fname}: {old}"


def test_define_pattern():
    text = " * editing their #define changes nothing\n#define A_B 1\n  #  define C_D\n"
    assert _defines_in(text) == ["A_B", "C_D"]
    assert _defines_in("#define casadi_real double\n#define CASADI_PREFIX(ID) x\n"
                       "#define X_N 1\n", casadi=True) == ["X_N"]


@pytest.mark.parametrize("folder", sorted({p.parent for p in GOLDENS}),
                         ids=lambda p: str(p.relative_to(ROOT / "generated")))
def test_golden_macros_and_real_type(folder):
    name = folder.parent.name
    files = {p.name: p.read_text(encoding="ascii") for p in folder.iterdir()}
    _check_macros(name, files)
    _check_real_type(name, files)


@pytest.mark.parametrize("mode", MODES, ids=lambda m: "-".join(m))
@pytest.mark.parametrize("case", LAWS, ids=lambda c: c[0])
def test_law_variant_macros_and_real_type(case, mode):
    name, _, blocks = case
    files = _files(case, mode)
    _check_macros(name, files)
    _check_real_type(name, files)
    _check_float_build(case, mode, files)
    h = files[f"{name}.h"]
    if blocks is not None:
        assert re.search(rf"^#define {name.upper()}_LAW_STATE ", h, re.M)


def test_upper_case_spec_name(tmp_path):
    """A spec whose name is already upper case: the macros and the functions share the
    prefix, and the controller still compiles warning-free."""
    import dataclasses
    import shutil
    import subprocess
    files = emit_render(_problem("HS_UP", "single", ["pairwise", "boundary-tanh", "adaptive"]),
                        dataclasses.replace(backend_config("sympy", "double"),
                                            constants="runtime"))
    h = files["HS_UP.h"]
    assert re.search(r"^#define HS_UP_N +4 ", h, re.M)
    assert re.search(r"^#define HS_UP_EPSILON ", h, re.M)
    assert "void HS_UP_control(" in h and "} HS_UP_params;" in h
    assert _defines_in(h) == [d.upper() for d in _defines_in(h)]
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc is not None, "tvswarm needs a C compiler (cc) on PATH; none was found"
    for fname, text in files.items():
        (tmp_path / fname).write_text(text)
    r = subprocess.run([cc, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror", "-c",
                        "HS_UP.c", "-o", "HS_UP.o"], cwd=tmp_path, capture_output=True,
                       text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr


# ---------------------------------------------------------------------------
# one file for double and float (NAME_real, NAME_REAL_C, the math macros)
# ---------------------------------------------------------------------------

#: a floating literal of C (``2.``, ``0.5``, ``1e-07``, ``.5f``), not inside a name
_FLOAT_LIT = re.compile(r"(?<![\w.])(?:\d+\.\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?"
                        r"|\d+[eE][+-]?\d+)[fFlL]?(?![\w.])")


def _code(text: str) -> str:
    """C without its comments and preprocessor lines."""
    text = re.sub(r"/\*.*?\*/", " ", text, flags=re.S)
    return "\n".join(ln for ln in text.split("\n") if not ln.lstrip().startswith("#"))


def _check_real_type(name: str, files: dict[str, str]) -> None:
    from codegen.c.literals import MATH_FUNCTIONS
    N, h, c = name.upper(), files[f"{name}.h"], files[f"{name}.c"]
    # the header's block: the #ifndef'd default, then the two typedefs and literal macros
    block = re.search(
        rf"^#ifndef {N}_FLOAT\n#define {N}_FLOAT 0\n#endif\n#if {N}_FLOAT\n"
        rf"typedef float {name}_real;\n#define {N}_REAL_C\(x\) x##f\b.*\n#else\n"
        rf"typedef double {name}_real;\n#define {N}_REAL_C\(x\) x\n#endif$", h, re.M)
    assert block, "no overridable NAME_real block"
    assert f"-D{N}_FLOAT" in h[:block.start()]          # the header says how to get float
    assert h.index(block.group(0)) < h.index(f"#define {N}_N ")
    for fname, text in ((f"{name}.h", h.replace(block.group(0), "")), (f"{name}.c", c)):
        code = _code(text)
        if "casadi" in code:    # CasADi's own configuration lines are preprocessor lines
            assert f"#define casadi_real {name}_real" in text
        assert not re.search(r"\b(double|float)\b", code), (fname, re.findall(
            r".*\b(?:double|float)\b.*", code)[:3])
        bare = [m.group(0) for m in _FLOAT_LIT.finditer(code)
                if not code[:m.start()].endswith(f"{N}_REAL_C(")]
        assert not bare, (fname, bare[:5])
        calls = re.findall(r"\b(" + "|".join(MATH_FUNCTIONS) + r")f?\s*\(", code)
        assert not calls, (fname, sorted(set(calls)))
    # the math macros: in the .c, exactly the functions it calls, sorted, float and double
    used = sorted({m.lower() for m in re.findall(
        rf"\b{N}_({'|'.join(f.upper() for f in MATH_FUNCTIONS)})\(", _code(c))})
    if used:
        w = max(len(f"{N}_{f.upper()}") for f in used)
        rows = [f"#define {(N + '_' + f.upper()).ljust(w)} {f}" for f in used]
        assert (f"#if {N}_FLOAT\n" + "\n".join(r + "f" for r in rows) + "\n#else\n"
                + "\n".join(rows) + "\n#endif\n") in c
    else:
        assert f"#if {N}_FLOAT" not in c
    assert not re.search(rf"#define {N}_(SQRT|FABS|SIN)\b", h)
    # the math macros never collide with the spec's other macros
    assert not {f"{N}_{f.upper()}" for f in MATH_FUNCTIONS} & set(_defines_in(h))


def _check_float_build(case, mode, files: dict[str, str]) -> None:
    """--scalar float: the same sources as double, another Makefile."""
    name = case[0]
    if mode[2] == "float":
        other = _files(case, (mode[0], mode[1], "double"))
        assert {f: t for f, t in files.items() if f != "Makefile"} == \
            {f: t for f, t in other.items() if f != "Makefile"}
        assert f"-D{name.upper()}_FLOAT -Wdouble-promotion -Wfloat-conversion" in files["Makefile"]
        assert "FLOAT" not in other["Makefile"]


def _compile(cc: str, folder: Path, name: str, flags: list[str]) -> None:
    import subprocess
    from codegen.toolchain import STRICT_CFLAGS
    r = subprocess.run([cc, *STRICT_CFLAGS, *flags, "-c", f"{name}.c", "-o", f"{name}.o"],
                       cwd=folder, capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", (flags, r.stderr[:2000])


@pytest.mark.parametrize("case", [LAWS[0], LAWS[2], LAWS[4]], ids=lambda c: c[0])
@pytest.mark.parametrize("backend", ["sympy", "casadi"])
def test_one_file_compiles_as_double_and_as_float(case, backend, tmp_path):
    """The same .h/.c compile warning-free in double and, with -DNAME_FLOAT, in float
    under -Wdouble-promotion -Wfloat-conversion; the objects differ (float code)."""
    import shutil
    from codegen.c.real import float_cflags
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc is not None, "tvswarm needs a C compiler (cc) on PATH; none was found"
    name = case[0]
    files = _files(case, (backend, "runtime", "double"))
    objs = []
    for sub, flags in (("d", []), ("f", list(float_cflags(name)))):
        d = tmp_path / sub
        d.mkdir()
        for fname, text in files.items():
            (d / fname).write_text(text)
        _compile(cc, d, name, flags)
        objs.append((d / f"{name}.o").read_bytes())
    assert objs[0] != objs[1]
