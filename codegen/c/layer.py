"""The shared C layer: renders one controller (``NAME.h``, ``NAME.c``, ``Makefile``)
from a backend's kernels and tvswarm's own templates.

``NAME.c`` is the backend's kernel part followed by the control layer
(``templates/control_single.c.tmpl`` for Eq. (usingleswarm),
``templates/control_double.c.tmpl`` for Eq. (uswarm)); the control layer is the
same text for every backend and is the only C that writes the law's arithmetic
(``NAME_control_assemble``).  It starts at the line :data:`CONTROL_MARKER`.

The output is a pure function of the problem and the backend's fields: no
timestamps, no paths, ASCII only.
"""

from __future__ import annotations

import re
import textwrap
from pathlib import Path
from string import Template
from typing import Mapping

from codegen import CodegenError

from .config import HEADER_FIELDS, BackendConfig
from .law import law_defines, law_fields
from .literals import comment_text
from .paper import LAW_FORMULAS, cite, cite_text, law_label
from .params import has_tau, macro_prefix, params_fields, spelling
from .real import (Real, float_cflags, float_define, float_misfits, math_used, scalar_block,
                   with_math_block)

#: first line of the control layer inside every generated ``NAME.c``
CONTROL_MARKER = "/* The control layer: "


def _template(path: Path) -> Template:
    return Template(path.read_text(encoding="utf-8"))


def _defines(name: str, rows) -> str:
    pre = macro_prefix(name)
    w1 = max(len(f"{pre}_{k}") for k, _, _ in rows)
    w2 = max(len(v) for _, v, _ in rows)
    return "\n".join(f"#define {(pre + '_' + k).ljust(w1)} {v.ljust(w2)}  /* {c} */"
                     for k, v, c in rows)


def _potential_doc(problem) -> str:
    pot = problem.swarm.potential
    if pot.kind == "barrier":
        text = ("the default barrier of docs/design.md: initial pairs V = (r-d)^2/(r(R-r)) for "
                "0 < r < R (the formula is evaluated as is outside); other pairs "
                "V' = (r-d)(R-r)^2/r^2 with V(d) = 0 for r < R and V = V(R) for r >= R.")
    else:
        text = (f"the spec's own: initial pairs V(r) = {pot.initial.source}; other pairs "
                f"V(r) = {pot.other.source} for r < R and V(R) for r >= R.")
    return "\n *   ".join(textwrap.wrap(comment_text(" ".join(text.split())), 80))


def _scalar_note(name: str) -> str:
    """The header's convention line on the real type (:mod:`codegen.c.real`)."""
    F, N = float_define(name), macro_prefix(name)
    text = (f"One file serves double and float.  Every real is a {Real(name).ctype}: double, "
            f"or float when compiled with -D{F} (the Makefile of tvswarm codegen --scalar "
            f"float adds it).  Literals are {N}_REAL_C(...) and <math.h> calls are macros "
            f"of the real type ({N}_SQRT: sqrt or sqrtf), so a float build promotes "
            f"nothing to double (-Wdouble-promotion -Wfloat-conversion).  Build the "
            f"library and its callers with the same {F}.")
    return " *   - " + "\n *     ".join(textwrap.wrap(text, 78, break_on_hyphens=False))


def scalar_fields(name: str, scalar: str = "double") -> dict[str, str]:
    """The real-type fields of every template (:mod:`codegen.c.real`): ``real`` (the
    typedef ``name_real``), ``scalar_block`` (its definition), ``scalar_note`` (the
    header's convention line) and the Makefile's flags of the build type ``scalar``."""
    return {"real": Real(name).ctype, "scalar_block": scalar_block(name),
            "scalar_note": _scalar_note(name),
            "scalar_cflags": " " + " ".join(float_cflags(name)) if scalar == "float" else ""}


def shared_fields(problem, backend: str, constants: str = "compiled",
                  scalar: str = "double") -> dict[str, str]:
    """The fields of the shared templates that depend on the problem (and on the
    ``constants`` mode, :mod:`codegen.c.params`, and the build type ``scalar``) only."""
    sp = spelling(problem, constants)
    n, m, g = problem.name, problem.m, problem.gains
    lit = sp.real.literal
    dbl = problem.kernel_dynamics == "double"   # law extension: Eq. uswarm on z_i
    eq = law_label(problem)
    # operation counts of the control layer's own arithmetic (the kernels it calls
    # are counted in their own docstrings)
    sum_ops = 2 * m if dbl else m               # per neighbour in NAME_control_sums
    assemble_ops = 6 * m if dbl else 5 * m
    nb_ops = sum_ops + (4 * m if dbl else 0)    # + sgn and its sum (double)
    gains_ops = assemble_ops + (0 if dbl else 3 * m)
    st = ", ".join(problem.state)
    return {
        "name": n,
        "NAME": macro_prefix(n),
        "backend": backend,
        "guard": f"TVSWARM_{macro_prefix(n)}_H",
        "eq_ref": cite(eq),
        "law_formula": _formula_lines(LAW_FORMULAS[eq] + "."),
        "dynamics_text": ("double integrator dx_i/dt = v_i, dv_i/dt = u_i"
                          if problem.dynamics == "double" else
                          "single integrator dx_i/dt = u_i, u_i = z_i with internal velocity z_i"
                          if dbl else "single integrator dx_i/dt = u_i"),
        "state_list": st,
        "potential_doc": _potential_doc(problem),
        "defines": _defines(n, [
            ("N", str(problem.N), "number of agents"),
            ("M", str(m), "dimension m of x_i"),
            ("DYNAMICS", "2" if problem.dynamics == "double" else "1",
             "1 single integrator, 2 double integrator"),
            ("ALPHA", lit(g.alpha), f"gain alpha of {cite(eq)}"),
            ("BETA", lit(g.beta), "gain beta (of the sgn terms)"),
        ] + ([("TAU", lit(g.tau), "tau of phi_i")] if has_tau(problem) else []) + [
            ("R", lit(problem.swarm.R), "neighbour radius: j in N_i iff |x_i - x_j| < R"),
            ("D", lit(problem.swarm.d),
             "desired spacing d_ij of every pair" if problem.swarm.uniform else
             f"smallest desired spacing d_ij (each pair's: {n}_pair_spacing)"
             if sp.runtime else "smallest desired spacing d_ij"),
        ] + law_defines(problem)),
        "phi_doc": ("phi_i of Eq. (uswarm): -H_i^{-1}(d/dt(d grad f_i/dt) + d grad f_i/dt) "
                    "- H_i grad f_i + H_i^{-1} (dH_i/dt) H_i^{-1} (d grad f_i/dt + grad f_i)"
                    if dbl else
                    "phi_i = -H_i^{-1}(tau grad f_i + d grad f_i / dt) of Eq. (usingleswarm); "
                    "v unused (may be NULL)"),
        "S_doc": ("S_i = H_i^{-1}(d grad f_i / dt + grad f_i) (proof of Theorem "
                  "theoremswarmdouble)" if dbl else
                  "zeros (S_i is a double-integrator term); v unused (may be NULL)"),
        "sums_doc": ("s = sum_k dV_ij/dx_i(rel_x[k], initial[k]), w = sum_k rel_v[k] "
                     "(the neighbour sums of Eq. (uswarm))" if dbl else
                     "s = sum_k dV_ij/dx_i(rel_x[k], initial[k]) (the neighbour sum of "
                     "Eq. (usingleswarm)); rel_v and w unused (may be NULL)"),
        "assemble_doc": ("u = -s - alpha w - beta sigma + phi (Eq. (uswarm) from its terms; "
                         "sigma: the summed sign term, sum_k sgn(rel_v[k]) or any selection "
                         "of the set-valued Sgn)" if dbl else
                         "u = -alpha s - beta sigma + phi (Eq. (usingleswarm) from its terms; "
                         "sigma: the sign term, sgn(s) or any selection of the set-valued "
                         "Sgn(s)); w unused (may be NULL)"),
        "gains_doc": ("u_i of Eq. (uswarm) with gains alpha, beta given at run time: "
                      "-sum_k dV/dx_i(rel_x[k], initial[k]) - alpha sum_k rel_v[k] - beta "
                      "sum_k sgn(rel_v[k]) + phi_i" if dbl else
                      "u_i of Eq. (usingleswarm) with gains alpha, beta given at run time: "
                      "-alpha s - beta sgn(s) + phi_i, s = sum_k dV/dx_i(rel_x[k], "
                      "initial[k]); v and rel_v unused (may be NULL)")
                     + ". nb: the rows of the neighbours j in N_i; every row passed is summed."
                     + ((" tau is p->tau (in phi_i);" if has_tau(problem) else "")
                        + f" d_ij = {n}_pair_spacing(p, ag->i, nb->ids[k])." if sp.runtime else
                        " tau is folded into phi_i." if has_tau(problem) else ""),
        "struct_decls": struct_decls(problem, sp),
        "sum_ops": str(sum_ops),
        "assemble_ops": str(assemble_ops),
        "nb_ops": str(nb_ops),
        "gains_ops": str(gains_ops),
        **law_fields(problem, sp),
        **params_fields(problem, sp),
        **scalar_fields(n, scalar),
    }


def struct_decls(problem, sp) -> str:
    """The header's ``NAME_agent`` and ``NAME_neighbours`` typedefs (in the C type
    ``sp.real``): the arguments of NAME_control, _control_gains and _control_law, so
    that NAME_control takes at most 4 parameters (p, ag, nb, u)."""
    n, r = problem.name, sp.real.ctype
    dbl = problem.kernel_dynamics == "double"
    ext = dbl and problem.dynamics != "double"          # law extension
    prog = None if problem.law.is_default else problem.law.program(problem.dynamics)
    edge = prog is not None and prog.edge_gains
    v_doc = ("[M] velocity v_i" if not ext and dbl else
             "[M] the internal velocity z_i (_control_gains); unused by _control_law "
             "(may be NULL)" if ext else
             "unused by the single integrator (may be NULL)")
    rv_doc = ("[n*M] v_i - v_j" if not ext and dbl else
              "[n*M] z_i - z_j of the internal velocities" if ext else
              "unused by the single integrator (may be NULL)")
    uses = ([f"selects d_ij = {n}_pair_spacing(p, i, ids[k])"] if sp.runtime else []) + \
        ([f"selects beta_ij of _control_law"] if edge else [])
    ids_doc = ("[n] agent index j (1-based) of row k: " + "; ".join(uses) if uses else
               "[n] agent index j (1-based) of row k (unused by this controller: may be "
               "NULL)")
    rows = [("int i;", f"agent index 1..{macro_prefix(n)}_N (outside: every output is NaN)"),
            (f"{r} t;", "time"),
            (f"const {r} *x;", "[M] position x_i"),
            (f"const {r} *v;", v_doc)]
    nrows = [("int n;", "number of neighbour rows (n <= 0: none; the pointers may then "
              "be NULL)"),
             ("const int *ids;", ids_doc),
             (f"const {r} *rel_x;", "[n*M] row k = x_i - x_j"),
             (f"const {r} *rel_v;", rv_doc),
             ("const int *initial;", "[n] nonzero if (i, j) were neighbours at t = 0 "
              "(barrier potential)")]
    if prog is not None and prog.estimator is not None:
        nrows.append((f"const {r} *est;", f"[n*{macro_prefix(n)}_EST_DIM] row k = the "
                      f"estimate yhat_j of neighbour j ({n}_estimate; law "
                      f"{problem.law.label})"))

    def body(items):
        w = max(len(d) for d, _ in items)
        out = []
        for decl, doc in items:
            lines = textwrap.wrap(doc, 76 - w)
            out.append(f"  {decl.ljust(w)}  /* {lines[0]}"
                       + "".join(f"\n  {' ' * w}     {ln}" for ln in lines[1:]) + " */")
        return "\n".join(out)
    return f"""/* agent i at time t: the agent's own arguments of the control functions */
typedef struct {{
{body(rows)}
}} {n}_agent;

/* the neighbour rows of agent i, row k for the k-th neighbour j in N_i */
typedef struct {{
{body(nrows)}
}} {n}_neighbours;
"""


def _formula_lines(formula: str, width: int = 76) -> str:
    """A law formula in the header, broken before its beta term when too long."""
    if len(formula) <= width:
        return formula
    head, tail = formula.split(" - beta ", 1)
    return f"{head}\n *         - beta {tail}"


def _wrap_doc(text: str, width: int = 84) -> str:
    return "\n * ".join(textwrap.wrap(text, width))


def render_files(problem, config: BackendConfig, kernel_fields: Mapping[str, str]) -> dict[str, str]:
    """The generated files ``{file name: text}`` of ``problem`` with the backend
    ``config`` whose kernel emitter returned ``kernel_fields`` (no I/O)."""
    missing = [k for k in HEADER_FIELDS if k not in kernel_fields]
    if missing:
        raise CodegenError(f"backend {config.name!r} did not provide {', '.join(missing)}")
    fields = shared_fields(problem, config.name, getattr(config, "constants", "compiled"),
                           config.scalar)
    for key in ("phi_doc", "S_doc", "sums_doc", "assemble_doc", "gains_doc"):
        fields[key] = _wrap_doc(cite_text(fields[key]))
    clash = sorted(set(fields) & set(kernel_fields))
    if clash:
        raise CodegenError(f"backend {config.name!r} redefines shared fields {clash}")
    fields.update(kernel_fields)
    out: dict[str, str] = {}
    for item in config.templates_to_render(problem.kernel_dynamics):
        text = "\n".join(_template(p).substitute(fields) for p in item.templates)
        out[item.output.format(name=problem.name)] = tidy(text)
    n = problem.name
    if math_used(n, out[f"{n}.h"]):
        raise CodegenError(f"{n}.h calls math functions; their macros are defined in {n}.c")
    out[f"{n}.c"] = with_math_block(n, out[f"{n}.c"])
    if config.scalar == "float":
        check_float(n, out)
    for fname, text in out.items():
        check_output(fname, text)
    return out


def check_float(name: str, files: Mapping[str, str]) -> None:
    """Refuse a float build (``--scalar float``) of files with a constant no float
    holds (too large, or nonzero and rounding to 0): CodegenError naming them."""
    bad = sorted({v for text in files.values() for v in float_misfits(name, text)})
    if bad:
        raise CodegenError(f"constant {bad[0]} does not fit in a float"
                           + (f" (nor {', '.join(bad[1:])})" if bad[1:] else "")
                           + "; build this controller in double")


_FORBIDDEN = re.compile(r"\b(malloc|calloc|realloc|free|alloca)\b\s*\(|\b(malloc|calloc)")
#: where _FORBIDDEN can start (a leading literal lets ``re`` skip ahead; _FORBIDDEN's
#: leading ``\b`` makes a plain search test every position of the text)
_FORBIDDEN_START = re.compile(r"malloc|calloc|realloc|free|alloca")
_STATIC = re.compile(r"static\b")
_STATIC_FN = re.compile(r"static [\w\s\*]+\(")


def check_output(fname: str, code: str) -> None:
    """Refuse generated C that allocates or keeps mutable static state (every
    backend's output passes here)."""
    hit = next((h for h in (_FORBIDDEN.match(code, m.start())
                            for m in _FORBIDDEN_START.finditer(code)) if h), None)
    if hit:
        raise CodegenError(f"{fname}: generated C contains {hit.group(0)!r}")
    for line in code.split("\n"):
        s = line.strip()
        if s.startswith("static") and _STATIC.match(s) and not s.startswith("static const ") \
                and not _STATIC_FN.match(s):
            raise CodegenError(f"{fname}: generated C has mutable static state: {s!r}")


def write_files(files: Mapping[str, str], out_dir: str | Path) -> list[Path]:
    """Write ``files`` into ``out_dir`` (created if needed) as ASCII; unchanged
    files are not rewritten.  Returns the paths in ``files`` order."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for fname, text in files.items():
        path = out / fname
        try:
            data = text.encode("ascii")
        except UnicodeEncodeError as exc:
            raise CodegenError(f"{fname}: generated text is not ASCII ({exc})") from None
        if not (path.exists() and path.read_bytes() == data):
            path.write_bytes(data)
        paths.append(path)
    return paths


def tidy(text: str) -> str:
    """Strip trailing blanks, keep at most one blank line in a row, end with one
    newline."""
    lines = [ln.rstrip() for ln in text.splitlines()]
    while lines and not lines[-1]:
        lines.pop()
    out: list[str] = []
    for ln in lines:
        if not ln and out and not out[-1]:
            continue
        out.append(ln)
    return "\n".join(out) + "\n"


def control_section(c_text: str) -> str:
    """The control layer of a generated ``NAME.c`` (from the line before
    :data:`CONTROL_MARKER` to the end)."""
    at = c_text.find(CONTROL_MARKER)
    if at < 0:
        raise ValueError("no control layer in this C text")
    start = c_text.rfind("\n", 0, c_text.rfind("\n", 0, at)) + 1
    return c_text[start:]
