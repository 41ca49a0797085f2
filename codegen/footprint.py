"""Code size and stack of the generated controller on each target (issue 13 item 4):
``tvswarm codegen --report`` and ``make bench`` (bench/footprint.py) both print
:func:`render`.

    from codegen.footprint import footprints, render
    fps = footprints(Path("out/paper_single/paper_single.c"))   # host and Cortex-M4F
    print(render("paper_single (sympy)", fps))

Per target (:mod:`codegen.toolchain`) NAME.c is compiled alone with the target's flags
and the strict warnings, plus ``-fstack-usage -fcallgraph-info=su``:

* sizes: Berkeley ``size`` of the object (``.text`` = code and read-only data);
* stack: for every global function, its own frame (the ``.su`` figure) and the worst
  stack of the function with its callees inside NAME.c (the deepest chain of the call
  graph gcc writes with ``-fcallgraph-info``).  Calls out of NAME.c (libm: sin, sqrt;
  the compiler runtime: __aeabi_dmul ...) are listed, not counted; a recursive chain is
  reported unbounded.  Without a call graph (a compiler that lacks the flag, e.g. clang)
  only the own frame is given;
* the Cortex-M4F object must need nothing beyond libm: every undefined symbol of the
  object is a C99 <math.h> function or an ``__aeabi_*`` compiler-runtime helper (soft
  double arithmetic on the single-precision FPU) but ``__aeabi_mem*`` (newlib's libc),
  and the object links into an image with ``-nostdlib`` against ``-lm -lgcc`` alone.
  newlib's libm wrappers (w_log.c, w_sqrt.c ...) set ``errno`` through ``__errno``, so
  the link adds a one-line ``__errno`` (:data:`ERRNO_STUB`): that is libm's own need,
  not the controller's, and is said in the report.  The image sizes are the controller
  with the libm and libgcc parts it pulls in.
"""

from __future__ import annotations

import platform
import re
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from codegen.toolchain import CORTEX_M4F, HOST, Target

_C99_MATH = ("acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 "
             "expm1 frexp ilogb ldexp log log10 log1p log2 logb modf scalbn scalbln cbrt "
             "fabs hypot pow sqrt erf erfc lgamma tgamma ceil floor nearbyint rint lrint "
             "llrint round lround llround trunc fmod remainder remquo copysign nan nextafter "
             "nexttoward fdim fmax fmin fma").split()
#: the double functions of C99 <math.h> (sin, sqrt, ...)
LIBM_DOUBLE: frozenset[str] = frozenset(_C99_MATH)
#: every C99 <math.h> function, in double, float and long double
LIBM: frozenset[str] = frozenset(n + s for n in _C99_MATH for s in ("", "f", "l"))
ERRNO_STUB = ("static int tvswarm_errno;\nint *__errno(void);\n"
              "int *__errno(void) { return &tvswarm_errno; }\n")


class FootprintError(RuntimeError):
    """The generated C did not build (or link) for a target: a bug, with the tool output."""


@dataclass(frozen=True)
class Sizes:
    text: int
    data: int
    bss: int


@dataclass(frozen=True)
class Stack:
    """One global function: its own frame (bytes, ``-fstack-usage``), gcc's qualifier
    ("static": fixed size; "dynamic" would mean alloca/VLAs), the worst stack with its
    callees inside NAME.c (None: no call graph; -1: recursion, unbounded) and the
    functions outside NAME.c it calls (not counted)."""

    function: str
    own: int
    qualifier: str
    worst: int | None
    external: tuple[str, ...] = ()


@dataclass(frozen=True)
class Footprint:
    target: str
    compiler: str
    object: Sizes | None = None
    stack: tuple[Stack, ...] = ()
    undefined: tuple[str, ...] = ()
    #: with ``link``: the undefined symbols that are neither libm nor compiler runtime
    #: (must be empty; the host's libm has more, e.g. glibc's sincos, and is not checked)
    beyond_libm: tuple[str, ...] = ()
    image: Sizes | None = None
    #: why the target was not built (its toolchain is missing), else ""
    unavailable: str = ""
    notes: tuple[str, ...] = field(default=())


def _run(cmd: list[str], cwd: Path) -> str:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FootprintError(f"{' '.join(cmd)} failed:\n{proc.stdout}{proc.stderr}")
    return proc.stdout


def _sizes(target: Target, path: Path, cwd: Path) -> Sizes:
    out = _run([target.tool("size"), str(path)], cwd).splitlines()
    text, data, bss = (int(v) for v in out[1].split()[:3])
    return Sizes(text, data, bss)


def is_libm_or_runtime(symbol: str) -> bool:
    """A C99 <math.h> function or a compiler-runtime helper (``__aeabi_*`` but the
    ``__aeabi_mem*`` family, which newlib implements in libc)."""
    return symbol in LIBM or (symbol.startswith("__aeabi_") and not symbol.startswith("__aeabi_mem"))


_NODE = re.compile(r'node: \{ title: "([^"]*)" label: "([^"\\]*)(?:\\n[^"]*?)?(?:\\n(\d+) bytes \(([^)]*)\))?"')
_EDGE = re.compile(r'edge: \{ sourcename: "([^"]*)" targetname: "([^"]*)"')


def _callgraph(ci: str) -> tuple[dict[str, tuple[str, int, str]], dict[str, list[str]]]:
    """gcc's ``-fcallgraph-info=su`` (VCG text): {title: (name, own bytes, qualifier)} of
    the functions defined here and {title: [callee titles]}."""
    nodes, edges = {}, {}
    for m in _NODE.finditer(ci):
        if m.group(3) is not None:
            nodes[m.group(1)] = (m.group(2), int(m.group(3)), m.group(4))
    for m in _EDGE.finditer(ci):
        edges.setdefault(m.group(1), []).append(m.group(2))
    return nodes, edges


def _worst(title: str, nodes, edges, active: frozenset = frozenset()) -> int:
    """Own frame + the deepest chain of callees defined here; -1 if a chain recurses."""
    if title in active:
        return -1
    deepest = 0
    for callee in set(edges.get(title, ())):
        if callee in nodes:
            w = _worst(callee, nodes, edges, active | {title})
            if w < 0:
                return -1
            deepest = max(deepest, w)
    return nodes[title][1] + deepest


def _su(text: str) -> dict[str, tuple[int, str]]:
    out = {}
    for line in text.splitlines():
        loc, nbytes, qual = line.rsplit("\t", 2)
        out[loc.rsplit(":", 1)[-1]] = (int(nbytes), qual)
    return out


def _compile(target: Target, c_file: Path, obj: Path, work: Path, extra: tuple[str, ...]) -> bool:
    """Compile with the stack flags; True when a call graph was written too."""
    base = [*target.cc(), *target.cflags_strict(), *extra, "-fstack-usage"]
    tail = ["-c", str(c_file), "-o", str(obj)]
    try:
        _run([*base, "-fcallgraph-info=su", *tail], work)
        return True
    except FootprintError:
        _run([*base, *tail], work)      # a compiler without -fcallgraph-info (clang)
        return False


def measure(c_file: Path, target: Target, work: Path, *, link: bool = False,
            extra_cflags: tuple[str, ...] = ()) -> Footprint:
    """Build ``c_file`` (the generated NAME.c, next to its NAME.h) for ``target`` in
    ``work``, with ``extra_cflags`` after the target's (e.g. the float warnings); with
    ``link``, also link it against libm and libgcc alone (see the module docstring)."""
    c_file = Path(c_file).resolve()
    obj = work / f"{c_file.stem}-{target.name}.o"
    graph = _compile(target, c_file, obj, work, tuple(extra_cflags))
    defined = [ln.split()[-1] for ln in _run([target.tool("nm"), "--defined-only", str(obj)], work)
               .splitlines() if ln.split()[-2:-1] == ["T"]]
    undefined = tuple(sorted(ln.split()[-1] for ln in
                             _run([target.tool("nm"), "-u", str(obj)], work).splitlines() if ln.strip()))
    stack = []
    if graph:
        nodes, edges = _callgraph(obj.with_suffix(".ci").read_text())
        by_name = {name: title for title, (name, _, _) in nodes.items()}
        for fn in defined:
            title = by_name[fn]
            ext = sorted({c for c in edges.get(title, ()) if c not in nodes})
            stack.append(Stack(fn, nodes[title][1], nodes[title][2], _worst(title, nodes, edges),
                               tuple(ext)))
    else:
        su = _su(obj.with_suffix(".su").read_text())
        stack = [Stack(fn, *su[fn], None) for fn in defined]
    beyond = tuple(s for s in undefined if not is_libm_or_runtime(s)) if link else ()
    image, notes = None, []
    if link and not beyond:         # (with more than libm the link would fail: say which)
        stub = work / "tvswarm_errno.c"
        stub.write_text(ERRNO_STUB)
        elf = obj.with_suffix(".elf")
        flags = [*target.cc(), *target.cflags_strict()]
        _run([*flags, "-c", str(stub), "-o", str(stub.with_suffix(".o"))], work)
        _run([*flags, "-nostdlib", "-nostartfiles", f"-Wl,-e,{defined[0]}", str(obj),
              str(stub.with_suffix(".o")), "-lm", "-lgcc", "-o", str(elf)], work)
        image = _sizes(target, elf, work)
        notes.append("image: the object linked with -nostdlib against -lm -lgcc and a one-line "
                     "__errno for newlib's libm wrappers")
    return Footprint(target.name, " ".join([target.describe(), *extra_cflags]), _sizes(target, obj, work), tuple(stack),
                     undefined, beyond, image, notes=tuple(notes))


def footprints(c_file: Path, targets: tuple[Target, ...] = (HOST, CORTEX_M4F),
               extra_cflags: tuple[str, ...] = ()) -> tuple[Footprint, ...]:
    """:func:`measure` for each target whose toolchain is installed (the Cortex-M4F also
    linked); a target without one gets a :class:`Footprint` that says what is missing."""
    out = []
    with tempfile.TemporaryDirectory(prefix="tvswarm-footprint-") as tmp:
        for t in targets:
            miss = t.missing()
            if miss:
                out.append(Footprint(t.name, t.describe(), unavailable=f"not built: {', '.join(miss)} "
                                     f"not installed" + (f" (Debian: {t.package})" if t.package else "")))
                continue
            out.append(measure(Path(c_file), t, Path(tmp), link=t is CORTEX_M4F,
                               extra_cflags=extra_cflags))
    return tuple(out)


def _stack_cell(s: Stack | None) -> str:
    if s is None:
        return "-"
    if s.worst is None:
        text = f"{s.own} (own frame; no call graph)"
    elif s.worst < 0:
        text = f"unbounded (recursion; own {s.own})"
    else:
        text = f"{s.worst}" + (f" (own {s.own})" if s.worst != s.own else "")
    return text + ("" if s.qualifier == "static" else f" [{s.qualifier}]")


def _x86_64_host(fps) -> bool:
    return any(f.target == HOST.name for f in fps) and platform.machine().lower() in ("x86_64", "amd64")


def render(title: str, fps: tuple[Footprint, ...]) -> str:
    """The size table and the worst-stack table of ``fps`` (Markdown)."""
    lines = [f"footprint of {title}: bytes (Berkeley `size`: .text = code + read-only data); "
             "NAME.c compiled alone with -std=c99 -pedantic -Wall -Wextra -Werror and the flags "
             "shown", "",
             "| target | compiler and flags | .text | .data | .bss |", "|---|---|---|---|---|"]
    for f in fps:
        if f.unavailable:
            lines.append(f"| {f.target} | {f.unavailable} | - | - | - |")
            continue
        o = f.object
        lines.append(f"| {f.target} | `{f.compiler}` | {o.text} | {o.data} | {o.bss} |")
        if f.image is not None:
            i = f.image
            lines.append(f"| {f.target} image | + libm + libgcc, `-nostdlib -lm -lgcc` | "
                         f"{i.text} | {i.data} | {i.bss} |")
    built = [f for f in fps if not f.unavailable]
    for f in built:
        if f.beyond_libm:
            lines.append(f"\n{f.target}: NEEDS MORE THAN LIBM: {', '.join(f.beyond_libm)}")
        elif f.image is not None:
            lines.append(f"\n{f.target}: needs nothing beyond libm and the compiler runtime "
                         f"(undefined: {', '.join(f.undefined) or 'none'}); "
                         f"{'; '.join(f.notes)}")
    if built:
        lines += ["", "worst stack per function, bytes: own frame (-fstack-usage) + the deepest "
                  "chain of callees inside the file; calls to libm and the compiler runtime are "
                  "not counted" + ("; on the x86-64 host a leaf function may also use up to 128 "
                                   "bytes of red zone below its frame" if _x86_64_host(built) else ""),
                  "",
                  "| function | " + " | ".join(f.target for f in built) + " |",
                  "|---" * (len(built) + 1) + "|"]
        names = list(dict.fromkeys(s.function for f in built for s in f.stack))
        for n in names:
            cells = [_stack_cell(next((s for s in f.stack if s.function == n), None)) for f in built]
            lines.append(f"| {n} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def to_json(fps: tuple[Footprint, ...]) -> list[dict]:
    """``fps`` as JSON-ready dicts (``--report-json``, the bench)."""
    def sizes(s):
        return None if s is None else {"text": s.text, "data": s.data, "bss": s.bss}
    return [{"target": f.target, "compiler": f.compiler, "built": not f.unavailable,
             "unavailable": f.unavailable or None, "object": sizes(f.object),
             "image": sizes(f.image), "undefined": list(f.undefined),
             "beyond_libm": list(f.beyond_libm), "notes": list(f.notes),
             "stack": [{"function": s.function, "own": s.own, "qualifier": s.qualifier,
                        "worst": None if s.worst is None or s.worst < 0 else s.worst,
                        "unbounded": s.worst is not None and s.worst < 0,
                        "external_calls": list(s.external)} for s in f.stack]}
            for f in fps]
