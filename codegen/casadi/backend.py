"""The CasADi C backend: ``generate(derivation, out_dir)`` writes ``NAME.h``,
``NAME.c`` and a ``Makefile`` building ``libNAME.a``.

The numerical kernels are CasADi's: every term is re-derived from the parsed cost
and potential trees with CasADi AD (:mod:`symbolic.casadi_terms`, whose
derivatives share one common-subexpression pool and whose solves share one
factorisation of H_i; the small potential kernels go through ``ca.cse``) and emitted
by ``ca.CodeGenerator`` with :data:`CASADI_OPTIONS`.  The result is cleaned by
:mod:`codegen.casadi.postprocess` (only static kernels and helpers survive) and
wrapped in the tvswarm kernel API by ``templates/source.c.tmpl``
(``string.Template``).  The header, the control layer (``NAME_control_sums``,
``NAME_control_assemble``, ``NAME_control_gains``, ``NAME_control``) and the
Makefile are the shared C layer's (:mod:`codegen.c`).

Kernels::

    NAME_grad, NAME_hessian, NAME_phi, NAME_S, NAME_potential, NAME_potential_grad

* agents with identical costs share one set of kernels (:class:`CostClass`); agents
  whose costs differ only by the agent index ``i`` share them too, with ``i`` a
  kernel input (the dispatch passes ``(real)i``, as a plain CasADi script would
  make i an input) for m >= ``SHARED_INDEX_MIN_M``, unless ``i`` is all that keeps
  H_i from being constant (then each agent keeps its own kernels with i folded in,
  so H_i's factorisation stays numeric); the agent index is mapped to its cost class by a range test (or, for
  more than 32 runs, a ``static const`` table) and dispatched with a ``switch``; an
  index outside 1..N writes NaN;
* the hessian is emitted row-major (the kernel outputs vec(Hᵀ));
* kernels read NULL input pointers as zeros (CasADi semantics), so ``v`` may be
  NULL wherever it is unused;
* no heap, no mutable static data (checked after generation), every work array is
  a fixed-size local sized from CasADi's own ``*_work`` report;
* the output is byte-for-byte deterministic for a given spec and CasADi version
  (CasADi's dump carries no timestamps or paths; its version only appears in the
  banner comment).
"""

from __future__ import annotations

import string
import textwrap
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from symbolic.casadi_terms import (AgentSX, agent_key, agent_sx, crosscheck, potential_sx,
                                   require_agreement)
from symbolic.spec import Problem

from codegen import CodegenError as _SharedCodegenError
from codegen.c.config import SHARED_INDEX_MIN_M  # the rule both backends share
from codegen.c.layer import render_files, write_files
from codegen.c.params import has_tau, macro_prefix
from codegen.c.real import Real
from codegen.c.literals import comment_text as _comment_text

from .postprocess import Cleaned, clean, to_real

TEMPLATES = Path(__file__).resolve().parent / "templates"

#: Options passed to ``ca.CodeGenerator`` (``prefix`` is set per spec to
#: ``NAME_cas``).  ``with_header`` is off because the public header is tvswarm's
#: own; ``with_export``/``with_mem``/``mex``/``main`` are off so CasADi adds no
#: export macros, memory-object API, MATLAB or ``main`` entry points;
#: ``avoid_stack`` off keeps the kernels' scalars as locals (no ``w`` array).
CASADI_OPTIONS: dict[str, object] = {
    "with_header": False,
    "casadi_int": "int",
    "casadi_real": "double",            # set to the spec's real type, name_real
    "with_export": False,
    "with_mem": False,
    "verbose": False,
    "mex": False,
    "main": False,
    "avoid_stack": False,
    "include_math": True,
}


#: Up to this many runs of consecutive agents with the same class, the class
#: lookup is a chain of range tests; beyond, a static const table.
MAX_RANGE_TESTS = 32


class CodegenError(_SharedCodegenError):
    """The generated C failed one of the backend's own checks."""


@dataclass(frozen=True)
class _Kernel:
    entry: str
    function: ca.Function
    inputs: tuple[str, ...]    # C parameter names
    outputs: tuple[str, ...]
    index: bool = False        # the agent index i is the last input (C: int i)


def _template(name: str) -> string.Template:
    return string.Template((TEMPLATES / name).read_text(encoding="utf-8"))


def _comment_lines(text: str, indent: str = " *   ", width: int = 92) -> str:
    wrapped = textwrap.wrap(_comment_text(text), width=width - len(indent),
                            break_long_words=True, break_on_hyphens=False) or [""]
    return "\n".join((indent + w).rstrip() for w in wrapped)


@dataclass(frozen=True)
class CostClass:
    """Agents that share one set of kernels: the same :func:`agent_key` and, if
    ``indexed``, costs that differ only by the agent index i, which is then an input
    of the kernels (the C passes ``(real)i``) instead of a folded constant."""

    agents: tuple[int, ...]
    rep: int                 # the representative (first) agent
    sx: AgentSX              # its CasADi terms (i a symbol if indexed)
    indexed: bool


def _index_is_kernel_input(a: AgentSX) -> bool:
    """May the agents of a cost template that uses i share its kernels with i an input?
    Yes unless i is all that keeps H_i from being a constant matrix: a constant H_i's
    factorisation is folded at generation time (a numeric matrix in the solves of φ_i
    and S_i), which a symbolic i would turn into run-time arithmetic."""
    H = a.terms["hessian"]
    if not ca.depends_on(H, a.i):
        return True
    rest = [a.x, a.t] + ([a.prm] if a.prm is not None else [])
    return bool(ca.depends_on(H, ca.vertcat(*rest)))


def _kernel_terms(problem: Problem) -> tuple[str, ...]:
    """The agent terms the kernels of ``problem`` are made of."""
    if problem.kernel_dynamics == "single":
        return ("grad", "hessian", "phi_single")
    return ("grad", "hessian", "phi_double", "S")


def cost_classes(problem: Problem, runtime: bool = False) -> list[CostClass]:
    """The cost classes of ``problem`` numbered 1.. in order of first appearance
    (:class:`CostClass`): agents with the same :func:`agent_key` with the index left
    out share a class with i a kernel input (:func:`_index_is_kernel_input`, and m >=
    :data:`SHARED_INDEX_MIN_M`), else they are split by the old key (i folded in)."""
    groups: dict = {}
    need = _kernel_terms(problem)
    for i in range(1, problem.N + 1):
        groups.setdefault(agent_key(problem, i, runtime, index=True), []).append(i)
    out: list[tuple[int, CostClass]] = []
    for agents in groups.values():
        rep = agents[0]
        if len(agents) == 1 or "i" not in problem.costs[rep - 1].names:
            out.append((rep, CostClass(tuple(agents), rep,
                                       agent_sx(problem, rep, runtime, terms=need), False)))
            continue
        if problem.m >= SHARED_INDEX_MIN_M:
            a = agent_sx(problem, rep, runtime, index=True, terms=need)
            if _index_is_kernel_input(a):
                out.append((rep, CostClass(tuple(agents), rep, a, True)))
                continue
        for j in agents:
            out.append((j, CostClass((j,), j, agent_sx(problem, j, runtime, terms=need),
                                     False)))
    return [c for _, c in sorted(out, key=lambda item: item[0])]


def _class_of_agents(problem: Problem, classes: list[CostClass]) -> list[int]:
    """The class number (1..) of each agent 1..N."""
    of_agent = [0] * problem.N
    for c, cls in enumerate(classes, start=1):
        for i in cls.agents:
            of_agent[i - 1] = c
    return of_agent


def _runs(of_agent: list[int]) -> list[tuple[int, int, int]]:
    runs: list[tuple[int, int, int]] = []
    for i, c in enumerate(of_agent, start=1):
        if runs and runs[-1][2] == c and runs[-1][1] == i - 1:
            runs[-1] = (runs[-1][0], i, c)
        else:
            runs.append((i, i, c))
    return runs


def _class_of_body(name: str, of_agent: list[int]) -> tuple[str, str]:
    """(function body of NAME_class_of, extra static const table or "")."""
    runs = _runs(of_agent)
    n = len(of_agent)
    if len(runs) <= MAX_RANGE_TESTS:
        lines = [f"    if (i >= {a} && i <= {b}) return {c};" for a, b, c in runs]
        lines.append("    return 0;")
        return "\n".join(lines), ""
    top = max(of_agent)
    ctype = "unsigned char" if top <= 255 else "unsigned short" if top <= 65535 else "long"
    values = [str(c) for c in of_agent]
    rows = [", ".join(values[k:k + 16]) for k in range(0, n, 16)]
    table = (f"static const {ctype} {name}_class_table[{n}] = {{\n    "
             + ",\n    ".join(rows) + "\n};\n\n")
    body = (f"    if (i < 1 || i > {n}) return 0;\n"
            f"    return (int){name}_class_table[i - 1];")
    return body, table


def _kernels(problem: Problem, classes: list[CostClass], runtime: bool = False
             ) -> tuple[list[_Kernel], dict[str, str]]:
    """The CasADi functions to generate, and the potential entry names (run-time form:
    the agent kernels take the input ``prm`` = [tau, cost parameters of agent i], the
    potential kernels ``rd`` = [R, d_ij]; an indexed class's kernels take i last).

    The agent kernels are emitted as derived (:func:`symbolic.casadi_terms.agent_sx`
    already shares the derivatives and the factorisation of H_i); only the small
    potential kernels go through ``ca.cse`` (one pool for the four)."""
    m = problem.m
    kernels: list[_Kernel] = []

    def fn(entry, args, outs, in_names, out_names, index=False):
        outs = [ca.densify(o) for o in outs]
        kernels.append(_Kernel(entry, ca.Function(entry, args, outs), in_names, out_names,
                               index))

    for c, cls in enumerate(classes, start=1):
        a = cls.sx
        T = a.terms
        ex, en = ([a.prm], ("prm",)) if runtime else ([], ())
        if cls.indexed:
            ex = [*ex, a.i]
        k = cls.indexed
        fn(f"g{c}", [a.t, a.x, *ex], [T["grad"]], ("t", "x", *en), ("grad",), k)
        fn(f"h{c}", [a.t, a.x, *ex], [ca.reshape(T["hessian"].T, m * m, 1)],
           ("t", "x", *en), ("hess",), k)
        if problem.kernel_dynamics == "single":
            fn(f"p{c}", [a.t, a.x, *ex], [T["phi_single"]], ("t", "x", *en), ("phi",), k)
        else:
            fn(f"p{c}", [a.t, a.x, a.v, *ex], [T["phi_double"]], ("t", "x", "v", *en),
               ("phi",), k)
            fn(f"s{c}", [a.t, a.x, a.v, *ex], [T["S"]], ("t", "x", "v", *en), ("S",), k)
    p = potential_sx(problem, runtime)
    ex, en = ([p.Rd], ("rd",)) if runtime else ([], ())
    # one cse pool for the four (each ca.cse call costs about a millisecond)
    vi, vo, dvi, dvo = ca.cse([ca.densify(e) for e in (p.V_initial, p.V_other,
                                                        p.grad_initial, p.grad_other)])
    fn("vi", [p.rel, *ex], [vi], ("rel", *en), ("value",))
    fn("vo", [p.rel, *ex], [vo], ("rel", *en), ("value",))
    fn("dvi", [p.rel, *ex], [dvi], ("rel", *en), ("out",))
    fn("dvo", [p.rel, *ex], [dvo], ("rel", *en), ("out",))
    pot = {"pot_initial": "vi", "pot_other": "vo", "dpot_initial": "dvi", "dpot_other": "dvo"}
    return kernels, pot


def _runner(name: str, k: _Kernel, cleaned: Cleaned, real: str) -> str:
    info = cleaned.kernels[k.entry]
    n_in, n_out = k.function.n_in(), k.function.n_out()
    if info.sz_arg < n_in or info.sz_res < n_out:
        raise CodegenError(f"CasADi work sizes of {k.entry} smaller than its arity")
    inputs = [*k.inputs, "&ri"] if k.index else list(k.inputs)
    params = ([f"const {real} *{p}" for p in k.inputs] + (["int i"] if k.index else [])
              + [f"{real} *{p}" for p in k.outputs])
    lines = [f"static void {name}_run_{k.entry}({', '.join(params)})", "{",
             f"    const casadi_real *arg[{info.sz_arg}];",
             f"    casadi_real *res[{info.sz_res}];",
             f"    casadi_int iw[{max(1, info.sz_iw)}];",
             f"    casadi_real w[{max(1, info.sz_w)}];"]
    if k.index:
        lines.append("    casadi_real ri = (casadi_real)i;   /* the agent index, an input */")
    for j in range(info.sz_arg):
        lines.append(f"    arg[{j}] = {inputs[j] if j < n_in else '0'};")
    for j in range(info.sz_res):
        lines.append(f"    res[{j}] = {k.outputs[j] if j < n_out else '0'};")
    lines.append(f"    {info.symbol}(arg, res, iw, w, 0);")
    lines.append("}")
    return "\n".join(lines) + "\n"


def _cases(kind: str, name: str, classes: list[CostClass], dynamics: str,
           runtime: bool = False) -> str:
    out = []
    q = "prm, " if runtime else ""
    for c, cls in enumerate(classes, start=1):
        qi = q + ("i, " if cls.indexed else "")
        if kind == "grad":
            call = f"{name}_run_g{c}(&t, x, {qi}grad);"
        elif kind == "hessian":
            call = f"{name}_run_h{c}(&t, x, {qi}hess);"
        elif kind == "phi":
            call = (f"{name}_run_p{c}(&t, x, {qi}phi);" if dynamics == "single"
                    else f"{name}_run_p{c}(&t, x, v, {qi}phi);")
        else:
            call = (f"{name}_fill(S, {macro_prefix(name)}_M, {Real(name).literal(0)});"
                    if dynamics == "single"
                    else f"{name}_run_s{c}(&t, x, v, {qi}S);")
        out.append(f"    case {c}: {call} return;")
    return "\n".join(out)


def _class_doc(problem: Problem, classes: list[CostClass]) -> str:
    lines = []
    for c, cls in enumerate(classes, start=1):
        members = set(cls.agents)
        runs = _runs([1 if i in members else 0 for i in range(1, problem.N + 1)])
        span = ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b, k in runs if k == 1)
        parsed = problem.costs[cls.rep - 1]
        idx = ("" if "i" not in parsed.names else
               " with i the agent index (a kernel input)" if cls.indexed else
               f" with i = {cls.rep}")
        n = len(cls.agents)
        text = f"class {c} ({n} agent{'s' if n != 1 else ''}: {span}): " \
               f"f = {parsed.source.strip()}{idx}"
        lines.append(_comment_lines(text))
    return "\n".join(lines)


#: convention lines of this backend in the shared header
_NOTES = ("\n *   - Kernels read a NULL input pointer as zeros (CasADi semantics), so v may be"
          "\n *     NULL wherever it is unused.  A NaN in x, v, t or rel_v (double) or in an"
          "\n *     initial pair's rel makes u NaN; a NaN rel of a non-initial pair gives"
          "\n *     potential gradient 0 and value V(R)."
          "\n *   - Every H_i^{-1} in phi_i and S_i is a linear solve (CasADi's symbolic"
          "\n *     ca.solve, its factorisation of H_i built once per kernel); no inverse"
          "\n *     is formed.")


def kernel_fields(problem: Problem, constants: str = "runtime") -> dict[str, str]:
    """The kernel emitter of this backend (:meth:`CasadiConfig.kernel_fields`): the
    fields of ``templates/source.c.tmpl`` and the shared header's backend fields,
    in the spec's real type (CasADi's ``casadi_real`` is ``name_real``, then
    :func:`~codegen.casadi.postprocess.to_real` spells its literals and math calls)."""
    est = None if problem.law.is_default else problem.law.program(problem.dynamics).estimator
    if est is not None and est.velocity:
        raise CodegenError(f"law [{problem.law.label}] on a double integrator: the casadi "
                           "backend does not print the estimator's drive kernel (NAME_drive) "
                           "yet; use --backend sympy")
    name = problem.name
    real = Real(name)
    rt = constants == "runtime"
    classes = cost_classes(problem, rt)
    of_agent = _class_of_agents(problem, classes)
    kernels, pot = _kernels(problem, classes, rt)

    opts = dict(CASADI_OPTIONS, prefix=f"{name}_cas", casadi_real=real.ctype)
    cg = ca.CodeGenerator("tvswarm_cas", opts)
    for k in kernels:
        cg.add(k.function)
    cleaned = clean(cg.dump(), f"{name}_cas")
    code = to_real(cleaned.code, real)

    class_body, class_table = _class_of_body(name, of_agent)
    runners = "\n".join(_runner(name, k, cleaned, real.ctype) for k in kernels)
    doc = _class_doc(problem, classes)
    fields = {
        "casadi_version": ca.__version__,
        "class_doc": doc,
        "cost_lines": doc,
        "backend_notes": _NOTES,
        "total_ops": str(sum(k.function.n_instructions() for k in kernels)),
        "casadi_code": code,
        "runners": runners + ("\n" + class_table.rstrip("\n") + "\n" if class_table else ""),
        "class_of": class_body,
        "grad_cases": _cases("grad", name, classes, problem.kernel_dynamics, rt),
        "hessian_cases": _cases("hessian", name, classes, problem.kernel_dynamics, rt),
        "phi_cases": _cases("phi", name, classes, problem.kernel_dynamics, rt),
        "S_cases": _cases("S", name, classes, problem.kernel_dynamics, rt),
        **pot,
        **_runtime_fields(problem, rt, real),
    }
    return fields


def _runtime_fields(problem: Problem, rt: bool, real: Real) -> dict[str, str]:
    """The run-time-parameter pieces of ``templates/source.c.tmpl``: ``NAME_prm`` packs
    [tau, agent i's cost parameters] for the agent kernels; the potential kernels get
    [R, d]."""
    n, r = problem.name, real.ctype
    if not rt:
        return {"prm_fn": "", "prm_setup": "", "prm_setup_S": "", "rd_setup": "",
                "rd_arg": ""}
    K = 1 + len(problem.parameters)
    tau = has_tau(problem)
    lines = [f"    prm[0] = {'p->tau' if tau else real.literal(0)};"]
    if not tau and not problem.parameters:
        lines.insert(0, "    (void)p;")
    for k, par in enumerate(problem.parameters, start=1):
        val = f"(ok ? p->{par.name}[i - 1] : NAN)" if par.per_agent else f"p->{par.name}"
        lines.append(f"    prm[{k}] = {val};")
    ok = any(par.per_agent for par in problem.parameters)
    head = "tau" if tau else "0 (an unused slot)"
    fn = (f"/* prm = [{head}, the cost parameters of agent i] (NaN entries for i outside\n"
          f" * 1..{macro_prefix(n)}_N), the run-time input of the agent kernels */\n"
          f"static void {n}_prm(const {n}_params *p, int i, {r} *prm)\n{{\n"
          + (f"    int ok = i >= 1 && i <= {macro_prefix(n)}_N;\n" if ok else "    (void)i;\n")
          + "\n".join(lines) + "\n}\n")
    setup = f"\n    {r} prm[{K}];\n    {n}_prm(p, i, prm);"
    return {"prm_fn": fn, "prm_setup": setup, "prm_setup_S": setup,
            "rd_setup": f"\n    {r} rd[2];\n    rd[0] = R;\n    rd[1] = d;",
            "rd_arg": "rd, "}


def render(problem: Problem, constants: str = "runtime", scalar: str = "double") -> dict[str, str]:
    """The generated files as {file name: text} (no I/O); ``constants`` and ``scalar``
    as :class:`~codegen.casadi.config.CasadiConfig`."""
    from .config import CasadiConfig
    config = CasadiConfig(constants, scalar=scalar)
    return render_files(problem, config, kernel_fields(problem, constants))


def generate(derivation, out_dir: Path, *, verify: bool = False) -> list[Path]:
    """Write ``NAME.h``, ``NAME.c`` and ``Makefile`` for ``derivation.problem`` into
    ``out_dir`` (created if needed) and return their paths.  With ``verify`` the
    SymPy/CasADi cross-check (:func:`symbolic.casadi_terms.crosscheck`) must pass
    first (``ValueError`` otherwise)."""
    if verify:
        require_agreement(crosscheck(derivation))
    return write_files(render(derivation.problem), out_dir)
