"""The generated controller on ARM (issue 13 item 4).

* Cortex-M4F: both shipped examples, both backends, built with arm-none-eabi-gcc and
  codegen.toolchain.CORTEX_M4F_CFLAGS plus the strict warnings; the object needs nothing
  beyond libm (its undefined symbols are C99 <math.h> functions and __aeabi_* runtime
  helpers) and links with -nostdlib against -lm -lgcc alone (codegen.footprint).
* 32-bit ARM Linux: the C user example (examples/c_user) cross-compiled with
  arm-linux-gnueabihf-gcc -static, run under qemu-arm-static (or qemu-arm), prints what
  the host build prints, number for number within :data:`TOL` (double).
* codegen.footprint's stack figures on a hand-written call chain, and the
  ``tvswarm codegen --report`` output.

Missing toolchains: a skip with the reason locally, a failure under CI (conftest
``require_toolchain``).  Every case runs in double and in float: the same generated
file (and the same examples/c_user source) built with ``-DNAME_FLOAT``, the generated
file also with codegen.toolchain.FLOAT_WARNINGS (codegen.c.real.float_cflags); float
within :data:`TOL`.
"""

from __future__ import annotations

import functools
import json
import re
import subprocess
from pathlib import Path

import pytest

from codegen.c.real import float_cflags, float_define
from codegen.emit import generate
from codegen.footprint import LIBM_DOUBLE, footprints, is_libm_or_runtime, measure, render
from codegen.toolchain import ARM_LINUX, CORTEX_M4F, HOST, STRICT_CFLAGS, Target, compiler
from symbolic.derive import derive
from symbolic.spec import load_spec
from verify.cli import CheckFailed, main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ("paper_single", "paper_double", "logcosh_estimator")
BACKENDS = ("sympy", "casadi")
#: |arm - host| <= TOL * max(1, |arm|, |host|): relative for |x| > 1, absolute below
TOL = {"double": 1e-12, "float": 1e-5}
SCALARS = ["double", "float"]


@functools.lru_cache(maxsize=None)
def _derivation(example: str):
    return derive(load_spec(ROOT / "examples" / f"{example}.toml"))


def _generate(example: str, backend: str, scalar: str, out: Path) -> Path:
    """Generate ``example`` into ``out``; the path of NAME.c."""
    kw = {} if scalar == "double" else {"scalar": scalar}
    generate(_derivation(example), out, backend=backend, **kw)
    return out / f"{example}.c"


def test_require_toolchain_fails_under_ci_and_skips_elsewhere(monkeypatch):
    from conftest import require_toolchain
    absent = Target("nowhere", "tvswarm-no-such-toolchain-", (), package="nothing")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="tvswarm-no-such-toolchain-gcc"):
        require_toolchain(absent)
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception, match="apt-get install nothing"):
        require_toolchain(absent)
    require_toolchain(HOST)              # installed: returns


@pytest.mark.parametrize("scalar", SCALARS)
@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("example", EXAMPLES)
def test_cortex_m4f_build_needs_nothing_beyond_libm(tmp_path, need_toolchain, example, backend,
                                                    scalar):
    need_toolchain(CORTEX_M4F)
    c_file = _generate(example, backend, scalar, tmp_path / "gen")
    # issue 13 item 3: single-precision C is also warning-free with the float warnings
    extra = float_cflags(example) if scalar == "float" else ()
    fp = measure(c_file, CORTEX_M4F, tmp_path, link=True, extra_cflags=extra)
    assert fp.undefined, "the controller calls libm (sin, sqrt ...)"
    assert fp.beyond_libm == (), fp.undefined
    assert all(is_libm_or_runtime(s) for s in fp.undefined)
    assert fp.image is not None and fp.image.text > fp.object.text     # libm got linked in
    # allocation-free and stateless: no writable globals, fixed-size frames
    assert (fp.object.data, fp.object.bss) == (0, 0)
    names = {s.function for s in fp.stack}
    assert f"{example}_control" in names and f"{example}_phi" in names
    for s in fp.stack:
        assert s.qualifier == "static", s
        assert s.worst is not None and s.worst >= s.own >= 0, s
    if scalar == "float":   # single precision on a single-precision FPU: no soft double
        assert not [s for s in fp.undefined if s.startswith("__aeabi_d")], fp.undefined
        assert not LIBM_DOUBLE & set(fp.undefined), fp.undefined


def _numbers(text: str) -> list[tuple[str, list[float]]]:
    """Each printed line as (its words, its numbers)."""
    num = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^[-+]?(inf|nan)$", re.I)
    out = []
    for line in text.strip().splitlines():
        toks = line.split()
        out.append((" ".join(t for t in toks if not num.match(t)),
                    [float(t) for t in toks if num.match(t)]))
    return out


def _build_user_example(cc: list[str], flags: list[str], sources: list[Path], gen: Path,
                        exe: Path) -> None:
    cmd = [*cc, *flags, f"-I{gen}", *map(str, sources), *map(str, sorted(gen.glob("*.c"))),
           "-lm", "-o", str(exe)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, f"{' '.join(cmd)}:\n{proc.stderr}"


@pytest.mark.parametrize("scalar", SCALARS)
@pytest.mark.parametrize("backend", BACKENDS)
def test_c_user_example_on_arm_linux_equals_host(tmp_path, need_toolchain, backend, scalar):
    need_toolchain(ARM_LINUX)
    gen = tmp_path / "gen"
    _generate("paper_single", backend, scalar, gen)
    host_exe, arm_exe = tmp_path / "agent-host", tmp_path / "agent-arm"
    sources = sorted((ROOT / "examples" / "c_user").glob("*.c"))   # paper_single_real
    real = [f"-D{float_define('paper_single')}"] if scalar == "float" else []
    _build_user_example(compiler(), [*STRICT_CFLAGS, *real], sources, gen, host_exe)
    _build_user_example(ARM_LINUX.cc(), [*ARM_LINUX.cflags_strict(), *real, *ARM_LINUX.ldflags],
                        sources, gen, arm_exe)
    head = arm_exe.read_bytes()[:20]
    assert head[:4] == b"\x7fELF" and head[4] == 1 and int.from_bytes(head[18:20], "little") == 40, \
        "a 32-bit ARM executable"
    host = subprocess.run([str(host_exe)], check=True, capture_output=True, text=True).stdout
    arm = subprocess.run([*ARM_LINUX.runner(), str(arm_exe)], check=True, capture_output=True,
                         text=True).stdout
    h, a = _numbers(host), _numbers(arm)
    assert [w for w, _ in a] == [w for w, _ in h] and all(n for _, n in h), (host, arm)
    tol = TOL[scalar]
    for (words, hn), (_, an) in zip(h, a):
        assert len(an) == len(hn), (host, arm)
        for x, y in zip(hn, an):
            assert abs(x - y) <= tol * max(1.0, abs(x), abs(y)), f"{words}: host {x!r}, arm {y!r}"


def test_worst_stack_follows_the_call_chain_and_flags_recursion(tmp_path):
    """(the host compiler must be gcc, as in CI: -fcallgraph-info is gcc's)"""
    c = tmp_path / "chain.c"
    c.write_text("""
double leaf(const double *v, int n);
double mid(const double *v, int n);
double top(const double *v, int n);
double rec(int n);
__attribute__((noinline)) double leaf(const double *v, int n) { volatile double buf[64]; int k; double s = 0;
    for (k = 0; k < 64; ++k) buf[k] = v[k % n];
    for (k = 0; k < 64; ++k) s += buf[k];
    return s; }
__attribute__((noinline)) double mid(const double *v, int n) { volatile double buf[8]; int k;
    for (k = 0; k < 8; ++k) buf[k] = leaf(v, n) * k;
    return buf[n % 8] + leaf(v + 1, n); }
double top(const double *v, int n) { volatile double buf[4]; buf[0] = mid(v, n);
    buf[1] = leaf(v, n); return buf[0] + buf[1] + buf[n % 4]; }
double rec(int n) { volatile double buf[4]; buf[0] = n; return n > 0 ? rec(n - 1) + buf[0] : 0; }
""")
    fp = measure(c, HOST, tmp_path)
    st = {s.function: s for s in fp.stack}
    assert set(st) == {"leaf", "mid", "top", "rec"}
    # 512 bytes of locals; on x86-64 a leaf may keep 128 of them in the red zone
    assert st["leaf"].worst == st["leaf"].own >= 512 - 128
    assert st["mid"].worst == st["mid"].own + st["leaf"].own
    assert st["top"].worst == st["top"].own + st["mid"].worst
    assert st["rec"].worst == -1
    assert "unbounded" in render("chain", (fp,))


def test_codegen_report_prints_and_writes_the_footprint(tmp_path, capsys, need_toolchain):
    need_toolchain(CORTEX_M4F)
    out, js = tmp_path / "gen", tmp_path / "report.json"
    assert main(["codegen", str(ROOT / "examples/paper_single.toml"), "-o", str(out),
                 "--backend", "casadi", "--report", "--report-json", str(js)]) == 0
    text = capsys.readouterr().out
    assert "| cortex-m4f |" in text and "| paper_single_control |" in text
    doc = json.loads(js.read_text())
    assert doc["title"] == "paper_single (casadi backend, double)"
    by = {t["target"]: t for t in doc["targets"]}
    assert set(by) == {"host", "cortex-m4f"} and all(t["built"] for t in by.values())
    # the same numbers as a direct measurement of the written file (deterministic build)
    direct = footprints(out / "paper_single.c")
    for f in direct:
        assert by[f.target]["object"] == {"text": f.object.text, "data": f.object.data,
                                          "bss": f.object.bss}
        assert [s["worst"] for s in by[f.target]["stack"]] == [s.worst for s in f.stack]
    assert by["cortex-m4f"]["image"]["text"] > by["cortex-m4f"]["object"]["text"]


def test_report_names_a_missing_toolchain(tmp_path):
    c = tmp_path / "x.c"
    c.write_text("double twice(double a);\ndouble twice(double a) { return 2 * a; }\n")
    absent = Target("cortex-m4f", "tvswarm-no-such-toolchain-", CORTEX_M4F.cflags,
                    package="gcc-arm-none-eabi")
    fps = footprints(c, (HOST, absent))
    assert fps[0].object is not None and fps[1].object is None
    text = render("x", fps)
    assert "not built: tvswarm-no-such-toolchain-gcc" in text and "gcc-arm-none-eabi" in text
    assert "| twice |" in text


def test_libm_check_names_what_is_beyond_libm(tmp_path, need_toolchain):
    """The check can fail: C that calls libc (malloc, memcpy via a struct copy) and libm."""
    need_toolchain(CORTEX_M4F)
    c = tmp_path / "leaky.c"
    c.write_text("#include <math.h>\n#include <stdlib.h>\n#include <string.h>\n"
                 "double leaky(double a, double *b, int n);\n"
                 "double leaky(double a, double *b, int n) {\n"
                 "    double *w = malloc(sizeof(double) * (size_t)n);\n"
                 "    if (!w) return sqrt(a);\n"
                 "    memcpy(w, b, sizeof(double) * (size_t)n);\n"
                 "    a += w[n - 1]; free(w); return sin(a); }\n")
    fp = measure(c, CORTEX_M4F, tmp_path, link=True)
    assert {"malloc", "free", "memcpy"} <= set(fp.beyond_libm)
    assert not {"sin", "sqrt"} & set(fp.beyond_libm) and {"sin", "sqrt"} <= set(fp.undefined)
    assert fp.image is None
    assert "NEEDS MORE THAN LIBM: " in render("leaky", (fp,))
    from verify.cli.codegen import report       # `codegen --report`: exit 1, naming them
    with pytest.raises(CheckFailed, match="cortex-m4f: .*malloc"):
        report(c, "leaky", False, None)
