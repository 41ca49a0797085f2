"""Deterministic clean-up of ``CasADi.CodeGenerator.dump()`` output.

CasADi emits, for every added ``Function`` ``F``, a static kernel
``static int casadi_fK(arg, res, iw, w, mem)`` plus a public entry point ``F`` and
about a dozen public meta functions (``F_work``, ``F_n_in``, ``F_sparsity_in`` …),
three public ``<prefix>_casadi_version/int_size/real_size`` functions and public
helpers such as ``casadi_sq``.  tvswarm's C file must expose exactly its own API
and compile with ``-std=c99 -pedantic -Wall -Wextra -Werror``, so this module:

* keeps the kernels and adds ``(void)arg; (void)res; (void)iw; (void)w; (void)mem;``
  as their first statement (after the declarations) (CasADi never uses ``iw``/``mem`` in SX kernels and
  often not ``w``: ``-Wunused-parameter`` under ``-Wextra``);
* keeps the helpers (``casadi_real casadi_sq(...)`` …) but makes them ``static``;
* keeps the ``static const`` sparsity/constant arrays that kept code references
  and drops the others (``-Wunused-const-variable``, part of ``-Wall`` in C);
* drops every entry point and meta function, after reading from them the
  Function -> kernel mapping and the work sizes (``F_work``) that the wrapper
  needs to size its stack arrays;
* refuses (:class:`CasadiOutputError`) any top-level construct it does not
  recognise, so a change in CasADi's output cannot slip through silently.

:func:`to_real` then spells the cleaned code in the spec's real type, so that the one
file serves double and float (:mod:`codegen.c.real`): CasADi's ``casadi_real`` option
(``name_real``) only changes the type, its literals (``2.``,
``5.0000000000000000e-01``) and its math calls (``sin``, ``sqrt``, ``fabs``, ``pow``,
...) are the double ones, which would promote every operand of a float build to
double.  Every literal is reprinted as the spec's literal (``NAME_REAL_C(0.5)``, of
the double CasADi holds), every call of :data:`codegen.c.literals.MATH_FUNCTIONS` is
the spec's macro (``NAME_SIN``), and a real used as a truth value (CasADi's
``(a2?a0:0)``, ``(!a2)``, ``a1&&a2``; clang's ``-Wfloat-conversion`` flags them) is
compared with 0 explicitly (``(a2!=0)?``, ``(a2==0)``), which is the same truth value
for every double and float, NaN included.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from codegen import CodegenError
from codegen.c.literals import MATH_FUNCTIONS
from codegen.c.real import Real


class CasadiOutputError(CodegenError):
    """CasADi produced C that the post-processor does not recognise."""


KERNEL_SIG = ("(const casadi_real** arg, casadi_real** res, casadi_int* iw, "
              "casadi_real* w, int mem)")
_KERNEL = re.compile(r"static int (casadi_f\d+)" + re.escape(KERNEL_SIG) + r" \{\Z")
_ENTRY = re.compile(r"(?:CASADI_SYMBOL_EXPORT )?int (\w+)" + re.escape(KERNEL_SIG) + r"\s*\{\Z")
_ENTRY_CALL = re.compile(r"\s*return (casadi_f\d+)\(arg, res, iw, w, mem\);\Z")
_HELPER = re.compile(r"casadi_real (casadi_\w+)\(")
_CONST = re.compile(r"static const casadi_(?:int|real) (casadi_[a-z]+\d+)\[")
_DEF_NAME = re.compile(r"(?:CASADI_SYMBOL_EXPORT )?[A-Za-z_][\w ]*?[\s*]+(\w+)\(")
_WORK = re.compile(r"\s*if \(sz_(arg|res|iw|w)\) \*sz_\1 = (\d+);\Z")
_META_SUFFIXES = ("checkout", "release", "incref", "decref", "n_in", "n_out", "default_in",
                  "name_in", "name_out", "sparsity_in", "sparsity_out", "work", "work_bytes",
                  "alloc_mem", "init_mem", "free_mem")   # the last three: written by CasADi 3.6.0
_DROP_COMMENTS = ("/* Configuration this file was compiled with */",)


@dataclass(frozen=True)
class Kernel:
    """One CasADi function as it appears in the cleaned code."""

    entry: str      # the ca.Function name
    symbol: str     # the kernel macro, e.g. casadi_f3
    sz_arg: int
    sz_res: int
    sz_iw: int
    sz_w: int


@dataclass(frozen=True)
class Cleaned:
    code: str
    kernels: dict[str, Kernel]   # by entry name


def _is_plain_line(s: str) -> bool:
    """A stripped line that is an item of its own outside any definition: blank, a
    preprocessor line or a one-line comment."""
    return not s or s.startswith("#") or (s.startswith("/*") and s.endswith("*/"))


def _chunks(text: str) -> list[tuple[str, list[str]]]:
    """Split into ("line", [line]) for preprocessor/comment/blank lines outside any
    definition and ("def", lines) for top-level C definitions/declarations.

    A definition runs from its first line until the brace depth is back to 0 on a line
    ending in ``}`` or ``;`` (preprocessor lines inside are not counted).  The body of
    a CasADi kernel is one instruction per indented line with no braces, so runs of
    indented lines without ``{``, ``}`` or ``#`` are taken as a block (the depth
    cannot change inside them); anything else is read line by line."""
    lines = text.split("\n")
    n = len(lines)
    # index of the next line at or after k that is not indented (n if none)
    nxt = [n] * (n + 1)
    for k in range(n - 1, -1, -1):
        nxt[k] = k if lines[k][:1] not in (" ", "\t") else nxt[k + 1]
    out: list[tuple[str, list[str]]] = []
    k = 0
    while k < n:
        line = lines[k]
        if _is_plain_line(line.strip()):
            out.append(("line", [line]))
            k += 1
            continue
        if line[:1].isspace():
            raise CasadiOutputError(f"unexpected indented line outside a definition: {line!r}")
        body, depth = [], 0
        while k < n:
            cur = lines[k]
            if depth > 0 and nxt[k] > k:
                j = nxt[k]
                block = "\n".join(lines[k:j])
                if "{" not in block and "}" not in block and "#" not in block:
                    body.extend(lines[k:j])
                    k = j
                    continue
            body.append(cur)
            k += 1
            if cur.lstrip().startswith("#"):
                continue
            depth += cur.count("{") - cur.count("}")
            if depth < 0:
                raise CasadiOutputError(f"unbalanced braces near {cur!r}")
            if depth == 0 and (cur.rstrip().endswith("}") or cur.rstrip().endswith(";")):
                break
        else:
            if depth:
                raise CasadiOutputError("unterminated definition at end of CasADi output")
        out.append(("def", body))
    return out


#: a symbol of the CasADi runtime (helper, constant array, kernel) in C text, when not
#: preceded by a word character (checked separately: a leading literal lets ``re``
#: skip ahead to each ``casadi_``, a leading ``\b`` would test every position)
_SYMBOL = re.compile(r"casadi_\w+")


def _references(lines: list[str]) -> dict[str, int]:
    """How often each ``casadi_*`` symbol occurs as a whole word in ``lines``."""
    text = "\n".join(lines)
    counts: dict[str, int] = {}
    for m in _SYMBOL.finditer(text):
        at = m.start()
        if at and (text[at - 1].isalnum() or text[at - 1] == "_"):
            continue
        sym = m.group()
        counts[sym] = counts.get(sym, 0) + 1
    return counts


def clean(text: str, prefix: str) -> Cleaned:
    """Clean ``CodeGenerator.dump()`` text generated with ``prefix`` (the
    ``"prefix"`` option, without the trailing underscore CasADi adds)."""
    chunks = _chunks(text)

    # pass 1: entry points and their work sizes
    entries: dict[str, str] = {}
    for kind, body in chunks:
        if kind != "def":
            continue
        m = _ENTRY.match(body[0])
        if m and len(body) == 3 and _ENTRY_CALL.match(body[1]):
            entries[m.group(1)] = _ENTRY_CALL.match(body[1]).group(1)
    work_of = {f"int {name}_work(": name for name in entries}
    work_of.update({f"CASADI_SYMBOL_EXPORT int {name}_work(": name for name in entries})
    sizes: dict[str, dict[str, int]] = {}
    for kind, body in chunks:
        if kind != "def":
            continue
        head = body[0]
        cut = head.find("_work(")
        name = work_of.get(head[:cut + 6]) if cut >= 0 else None
        if name is not None:
            vals = {}
            for line in body[1:]:
                w = _WORK.match(line)
                if w:
                    vals[w.group(1)] = int(w.group(2))
            if set(vals) != {"arg", "res", "iw", "w"}:
                raise CasadiOutputError(f"cannot read the work sizes of {name}")
            sizes[name] = vals
    if set(sizes) != set(entries):
        missing = sorted(set(entries) - set(sizes))
        raise CasadiOutputError(f"no work sizes for {missing}")

    droppable = {f"{prefix}_casadi_version", f"{prefix}_casadi_int_size",
                 f"{prefix}_casadi_real_size"}
    for name in entries:
        droppable.add(name)
        droppable.update(f"{name}_{suffix}" for suffix in _META_SUFFIXES)

    # pass 2: classify
    items: list[tuple[str, str | None, list[str]]] = []   # (kind, symbol, lines)
    for kind, body in chunks:
        if kind == "line":
            if body[0].strip() in _DROP_COMMENTS:
                continue
            items.append(("line", None, body))
            continue
        first = body[0]
        m = _KERNEL.match(first)
        if m:
            # after the kernel's declaration line (if any), so the C stays C89-clean
            at = 2 if len(body) > 1 and body[1].startswith("  casadi_real ") else 1
            items.append(("kernel", m.group(1),
                          [*body[:at], "  (void)arg; (void)res; (void)iw; (void)w; (void)mem;",
                           *body[at:]]))
            continue
        m = _HELPER.match(first)
        if m:
            items.append(("helper", m.group(1), ["static " + first, *body[1:]]))
            continue
        m = _CONST.match(first)
        if m:
            items.append(("const", m.group(1), body))
            continue
        m = _DEF_NAME.match(first)
        if m and m.group(1) in droppable:
            continue
        raise CasadiOutputError(f"unrecognised top-level construct in CasADi output: {first!r}")

    # drop helpers/constants nothing kept refers to (iterate: helpers may use helpers);
    # a symbol is unused when its own definition is its only whole-word occurrence in
    # the kept kernels, helpers and constants
    from_kernels = _references([ln for kind, _, lines in items if kind == "kernel"
                                for ln in lines])
    own = {k: _references(lines) for k, (kind, _, lines) in enumerate(items)
           if kind in ("helper", "const")}
    while True:
        total = dict(from_kernels)
        for counts in own.values():
            for sym, c in counts.items():
                total[sym] = total.get(sym, 0) + c
        unused = [k for k in own if total.get(items[k][1], 0) <= 1]
        if not unused:
            break
        for k in unused:
            del own[k]
    kept = [item for k, item in enumerate(items)
            if item[0] not in ("helper", "const") or k in own]

    code = "\n".join("\n".join(lines) for _, _, lines in kept)
    while "\n\n\n" in code:        # runs of 3 or more newlines -> 2
        code = code.replace("\n\n\n", "\n\n")
    code = code.strip("\n") + "\n"
    kernels = {name: Kernel(name, entries[name], sizes[name]["arg"], sizes[name]["res"],
                            sizes[name]["iw"], sizes[name]["w"]) for name in entries}
    present = {sym for kind, sym, _ in kept if kind == "kernel"}
    for k in kernels.values():
        if k.symbol not in present:
            raise CasadiOutputError(f"kernel {k.symbol} of {k.entry} missing from CasADi output")
    return Cleaned(code, kernels)


#: a C floating literal as CasADi prints it (``2.``, ``1.5e-01``, ``3e+00``), not part
#: of an identifier or of another number
_FLOAT_LIT = re.compile(r"(?<![\w.])(\d+\.\d*(?:[eE][+-]?\d+)?|\.\d+(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)(?![\w.])")
_NOT = re.compile(r"\(!(a\d+)\)")
_COND = re.compile(r"(?<=\()(a\d+)\?")
_LOGIC = re.compile(r"\b(a\d+)(&&|\|\|)(a\d+)\b")
_MATH_CALL = re.compile(r"\b(" + "|".join(MATH_FUNCTIONS) + r")\s*\(")


def to_real(code: str, real: Real) -> str:
    """Cleaned CasADi code in the spec's real type ``real``: the literals and math
    calls of every non-comment, non-preprocessor line rewritten (module docstring).
    Refuses (:class:`CasadiOutputError`) code that still names ``double`` afterwards."""
    out = []
    for line in code.split("\n"):
        s = line.strip()
        if not s or s.startswith("#") or s.startswith("/*") or s.startswith("*"):
            out.append(line)
            continue
        line = _FLOAT_LIT.sub(lambda m: real.literal(float(m.group(1))), line)
        line = _MATH_CALL.sub(lambda m: real.fn(m.group(1)) + "(", line)
        line = _NOT.sub(r"(\1==0)", line)
        line = _COND.sub(r"(\1!=0)?", line)
        line = _LOGIC.sub(lambda m: f"{m.group(1)}!=0{m.group(2)}{m.group(3)}!=0", line)
        if re.search(r"\bdouble\b", line):
            raise CasadiOutputError(f"CasADi output names double, not {real.ctype}: "
                                    f"{line.strip()!r}")
        out.append(line)
    return "\n".join(out)
