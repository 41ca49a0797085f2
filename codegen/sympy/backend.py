"""SymPy C backend: the kernels of ``NAME.c``; the header, the control layer and the
Makefile are the shared C layer's (:mod:`codegen.c`).

For every agent function (∇f_i, H_i, φ_i, S_i) agents whose terms are identical
share one static function named after the smallest such agent
(``NAME_phi_agent3``); the public ``NAME_phi(i, ...)`` maps i to it with a switch
and fills NaN for i outside 1..N.  Every static function body is one CSE pool
(:func:`codegen.sympy.body.build_body`).  The control law is not emitted here: the
shared control layer (``codegen/c/templates/control_*.c.tmpl``) calls these kernels.

The output is a pure function of the derivation and the config: everything is
emitted in sorted order, with no timestamps or paths.
"""

from __future__ import annotations

import re
import textwrap
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Sequence

import sympy as sp

from codegen import CodegenError
from codegen.c.layer import render_files, write_files
from codegen.c.literals import comment_text as _comment_text
from codegen.c.literals import double_literal
from codegen.c.paper import cite_text
from codegen.c.params import macro_prefix
from codegen.c.real import Real
from symbolic.derive import AGENT_INDEX, TAU, parameter_values, runtime_phi_single
from symbolic.potential import potential_terms

from .body import Body, build_body
from .config import SympyConfig
from codegen.c.printer import TvswarmC99Printer
from .structure import AffineProgram, constant_hessian, emit_affine


@dataclass(frozen=True)
class _Param:
    ctype: str      # "name_real", "const name_real *", "int", "name_real *"
    name: str
    doc: str


@dataclass(frozen=True)
class _Generated:
    name: str
    text: str
    ops: int


class _Emitter:
    def __init__(self, derivation, config: SympyConfig):
        self.d = derivation
        self.p = derivation.problem
        self.cfg = config
        self.name = self.p.name
        self.M = self.p.m
        sy = derivation.symbols
        self.state_names: dict[sp.Symbol, str] = {}
        for k, s in enumerate(sy.x):
            self.state_names[s] = f"x[{k}]"
        for k, s in enumerate(sy.v):
            self.state_names[s] = f"v[{k}]"
        self.state_names[sy.t] = "t"
        #: run-time parameters (codegen.c.params): constants are fields of NAME_params
        self.rt = config.constants == "runtime"
        #: run-time parameters are read once into locals (prm_NAME) at the top of a
        #: function: a store through an output pointer could alias *p, so reading
        #: p->tau in the expressions would make the compiler reload it after each store
        self.param_src: dict[str, str] = {}
        if self.rt:
            self.state_names[TAU] = "prm_tau"
            self.param_src["prm_tau"] = "p->tau"
            for sym, par in zip(sy.params, self.p.parameters):
                self.state_names[sym] = f"prm_{par.name}"
                self.param_src[f"prm_{par.name}"] = (f"p->{par.name}[i - 1]" if par.per_agent
                                                     else f"p->{par.name}")
        #: agent -> the template whose terms its kernels are printed from (i symbolic)
        self.source: dict[int, object] = {a.i: a for a in derivation.agents}
        if self.rt and self.p.m >= config.shared_index_min_m and derivation.templates:
            self.state_names[AGENT_INDEX] = "prm_i"
            self.param_src["prm_i"] = f"({Real(self.name).ctype})i"
            for a, k in zip(derivation.agents, derivation.template_of):
                tpl = None if k is None else derivation.templates[k]
                if tpl is not None and AGENT_INDEX not in tpl.hessian.free_symbols:
                    self.source[a.i] = tpl
        pot = potential_terms(self.p, symbolic=True) if self.rt else derivation.potential
        self.pot = pot
        self.pot_names: dict[sp.Symbol, str] = {s: f"rel[{k}]" for k, s in enumerate(pot.rel)}
        self.pot_names[pot.r] = "r"
        if self.rt:
            self.pot_names[pot.R] = "R"
            self.pot_names[pot.d] = "d"
        self._rt_phi: dict[tuple, object] = {}
        self.I = self.cfg.indent
        self.real = Real(self.name)        # the spec's real type (codegen.c.real)
        self.R = self.real.ctype
        self.max_ops: dict[str, int] = {}
        self.shared_arrays: dict[str, str] = {}   # fused coefficient arrays, by content
        self._affine: dict[int, tuple] = {}       # id(steps) -> (steps, AffineProgram)
        self._cost_texts: dict[int, str] = {}     # agent -> printed f_i (for the docs)

    def _cost_text(self, i: int) -> str:
        """f_i as printed in the functions' comments (``sstr`` once per agent: printing
        a large cost costs as much as a kernel); with i symbolic for a shared kernel."""
        text = self._cost_texts.get(i)
        if text is None:
            text = self._cost_texts[i] = _short(sp.sstr(self.source[i].f))
        return text

    # -- printing one body ----------------------------------------------------------

    def _printer(self, body: Body, names: dict[sp.Symbol, str]) -> TvswarmC99Printer:
        full = dict(names)
        for s, _ in body.assignments:
            full[s] = s.name
        return TvswarmC99Printer(full, real=self.real)

    def _body_lines(self, body: Body, names: dict[sp.Symbol, str], targets: Sequence[str]) -> list[str]:
        pr = self._printer(body, names)
        lines = _assignment_lines(pr, body, self.I, self.R)
        for tgt, e in zip(targets, body.outputs):
            lines.append(f"{self.I}{tgt} = {pr.expr(e)};")
        return lines

    def _unused(self, body: Body, params: Sequence[_Param], names: dict[sp.Symbol, str]) -> list[str]:
        used_c = {w for s in body.free_symbols() if s in names
                  for w in re.findall(r"[A-Za-z_]\w*", self.param_src.get(names[s], names[s]))}
        missing = [s for s in body.free_symbols() if s not in names]
        if missing:
            raise CodegenError("free symbols with no C argument: "
                               + ", ".join(sorted(s.name for s in missing)))
        return [f"{self.I}(void){p.name};" for p in params
                if p.ctype != f"{self.R} *" and p.name not in used_c]

    def _param_prologue(self, body: Body) -> list[str]:
        """``const name_real prm_w = p->w[i - 1];`` (in the real type) for each run-time
        parameter the body uses (tau first, then the spec's order)."""
        used = {self.state_names[s] for s in body.free_symbols() if s in self.state_names}
        return [f"{self.I}const {self.R} {local} = {src};"
                for local, src in self.param_src.items() if local in used]

    @staticmethod
    def _signature(ret: str, fname: str, params: Sequence[_Param], static: bool) -> str:
        args = ", ".join(f"{p.ctype}{'' if p.ctype.endswith('*') else ' '}{p.name}" for p in params)
        return f"{'static ' if static else ''}{ret} {fname}({args or 'void'})"

    def _doc(self, title: str, params: Sequence[_Param], ops: int | str, extra: Sequence[str] = ()) -> str:
        width = max((len(p.name) for p in params), default=0)
        lines = ["/*"]
        title, extra = cite_text(title), [cite_text(e) for e in extra]
        for chunk in textwrap.wrap(_comment_text(title), 84) or [""]:
            lines.append(f" * {chunk}")
        for p in params:
            lines.append(f" *   {p.name.ljust(width)}  {_comment_text(cite_text(p.doc))}")
        for e in extra:
            for chunk in textwrap.wrap(_comment_text(e), 84, subsequent_indent="   ") or [""]:
                lines.append(f" * {chunk}")
        lines.append(f" * Total ops: {ops}")
        lines.append(" */")
        return "\n".join(lines)

    # -- agent functions --------------------------------------------------------------

    def _kinds(self):
        """(kind, public array name, array doc, output length, needs v, getter)."""
        M, dyn = self.M, self.p.kernel_dynamics
        st = ", ".join(self.p.state)
        kinds = [
            ("grad", "grad", f"[M] output: grad f_i(x, t), the gradient in ({st})", M, False,
             lambda a: ((), list(a.grad)), "gradient of the cost f_i"),
            ("hessian", "hess", "[M*M] output: H_i(x, t), row-major, hess[r*M + c] = "
             "d^2 f_i / dx_r dx_c", M * M, False,
             lambda a: ((), list(a.hessian)), "Hessian H_i of the cost f_i"),
        ]
        if dyn == "single":
            kinds.append(("phi", "phi", "[M] output: phi_i = -H_i^{-1}(tau grad f_i + d grad f_i/dt)",
                          M, False, lambda a: self._phi_single(a),
                          "phi_i of Eq. (usingleswarm)"))
        else:
            kinds.append(("phi", "phi", "[M] output: phi_i of Eq. (uswarm)", M, True,
                          lambda a: (a.phi_double.steps, list(a.phi_double.out)),
                          "phi_i of Eq. (uswarm)"))
            kinds.append(("S", "S", "[M] output: S_i = H_i^{-1}(d grad f_i/dt + grad f_i)", M, True,
                          lambda a: (a.S.steps, list(a.S.out)),
                          "S_i = H_i^{-1}(partial_t grad f_i + grad f_i) (proof of Theorem "
                          "theoremswarmdouble)"))
            est = None if self.p.law.is_default else \
                self.p.law.program(self.p.dynamics).estimator
            if est is not None and est.velocity:     # the estimator law's signal q_i
                kinds.append(("drive", "q", "[M] output: q_i = (dH_i/dt) v + d/dt(d grad f_i/dt) "
                              "+ 2 d grad f_i/dt + grad f_i", M, True,
                              lambda a: ((), list(a.newton_drive)),
                              "the estimator law's drive q_i (symbolic.derive newton_drive)"))
        return kinds

    def _phi_single(self, a):
        """phi_i (Eq. usingleswarm): tau folded (compiled) or the symbol p->tau (run time,
        one LDL^T solve per distinct Hessian/gradient, shared by the agents of a template)."""
        if not self.rt:
            return a.phi_single.steps, list(a.phi_single.out)
        key = (id(a.hessian), id(a.grad), id(a.grad_t))
        prog = self._rt_phi.get(key)
        if prog is None:
            prog = self._rt_phi[key] = runtime_phi_single(a, "r")
        return prog.steps, list(prog.out)

    def _terms(self, get, a):
        """(steps, outputs) of one kind for agent a; compiled-in: parameters substituted."""
        steps, outs = get(a)
        if self.rt or not self.p.parameters:
            return steps, outs
        env = parameter_values(self.p, self.d.symbols, a.i)
        done, new_steps = dict(env), []
        for sym, e in steps:
            new_steps.append((sym, e.xreplace(done)))
        return tuple(new_steps), [e.xreplace(done) for e in outs]

    def _rt_params(self) -> list[_Param]:
        if not self.rt:
            return []
        return [_Param(f"const {self.name}_params *", "p", f"run-time parameters ({self.name}_params)")]

    def _agent_params(self, with_v: bool, out: str, out_doc: str, v_used: bool = True) -> list[_Param]:
        st = ", ".join(self.p.state)
        R = self.R
        ps = self._rt_params()
        if self.rt:
            ps.append(_Param("int", "i", "agent index (selects per-agent parameters)"))
        ps += [_Param(R, "t", "time"),
              _Param(f"const {R} *", "x", f"[M] position x_i = ({st})")]
        if with_v:
            ps.append(_Param(f"const {R} *", "v", f"[M] velocity v_i" if v_used
                             else "unused (may be NULL)"))
        ps.append(_Param(f"{R} *", out, out_doc))
        return ps

    def agent_functions(self) -> list[str]:
        dyn = self.p.kernel_dynamics
        chunks: list[str] = []
        for kind, arr, arr_doc, length, with_v, get, title in self._kinds():
            groups: dict[object, list[int]] = {}
            for a in self.d.agents:
                key = self._terms(get, self.source[a.i])
                key = (tuple(key[0]), tuple(key[1]))
                groups.setdefault(key, []).append(a.i)
            ordered = sorted(groups.items(), key=lambda kv: min(kv[1]))
            table: list[tuple[str, list[int], int]] = []
            for (steps, outs), members in ordered:
                rep = min(members)
                fname = f"{self.name}_{kind}_agent{rep}"
                params = self._agent_params(with_v, arr, arr_doc)
                extra = [f"f_i = {self._cost_text(rep)}"]
                fused = self._fused(kind, rep, steps, outs, fname, arr)
                if fused is not None:
                    ops = fused.ops
                    lines = [f"{self.I}(void){p.name};" for p in params
                             if p.ctype != f"{self.R} *" and p.name not in fused.used]
                    lines += list(fused.lines)
                    extra.append("Constant Hessian: one affine map of (x, v) and the "
                                 "time terms, H_i^{-1} and the matrix products fused at "
                                 "generation time" + ("; tau at run time: the map's tau^0 "
                                                      "part plus tau times its tau^1 part"
                                                      if "prm_tau" in fused.used else "")
                                 + (" (dense blocks as loops over static "
                                    "arrays)" if fused.loops else "") + ".")
                    if fused.statics:
                        chunks.append(fused.statics)
                else:
                    body = build_body(steps, outs, self.cfg)
                    ops = body.ops
                    lines = self._unused(body, params, self.state_names)
                    lines += self._param_prologue(body)
                    lines += self._body_lines(body, self.state_names,
                                              [f"{arr}[{k}]" for k in range(length)])
                agents = _ranges(members)
                doc = self._doc(f"{fname}: {title} of agent(s) {agents}.", params, ops, extra)
                chunks.append(doc + "\n" + self._signature("void", fname, params, True)
                              + "\n{\n" + "\n".join(lines) + "\n}\n")
                table.append((fname, members, ops))
            self.max_ops[kind] = max(e[2] for e in table)
            chunks.append(self._dispatcher(kind, arr, arr_doc, length, with_v, title, table))
        if dyn == "single":
            chunks.append(self._zero_S())
        return chunks

    def _fused(self, kind, rep, steps, outs, fname, arr):
        """The fused affine kernel of φ_i / S_i for a constant Hessian, else None (H_i
        read from the terms the kernel is printed from: a shared template's H_i is free
        of i, so it is the agent's, and no agent's terms are substituted for it).  With
        run-time constants τ stays a run-time scalar of the map (φ_i of Eq.
        usingleswarm is affine in it: ``structure.affine_form``'s ``scalar``); any other
        run-time parameter makes the kernel generic."""
        if not self.cfg.structure or kind not in ("phi", "S") \
                or not constant_hessian(self.source[rep].hessian):
            return None
        sy = self.d.symbols
        free = set().union(*(sp.sympify(e).free_symbols for _, e in steps),
                           *(sp.sympify(e).free_symbols for e in outs))
        scalar = TAU if self.rt else None
        if any(self.state_names.get(s) in self.param_src for s in free - {AGENT_INDEX, scalar}):
            return None       # a run-time cost parameter: not constant
        # φ_i and S_i of the double integrator share one Program's steps: linearized once
        got = self._affine.get(id(steps))
        if got is None or got[0] is not steps:
            got = self._affine[id(steps)] = (steps, AffineProgram(
                steps, tuple(sy.x) + tuple(sy.v), scalar))
        aff = got[1].map(outs)
        if aff is None:
            return None
        kernel = emit_affine(aff, fname, arr, self.state_names, self.cfg, self.shared_arrays,
                             real=self.real)
        # run-time scalars the map reads (tau; the agent index in the time terms of a
        # shared kernel): each read once into its local, before its first use
        lines, used = list(kernel.lines), set(kernel.used)
        for local, src in self.param_src.items():
            if local not in kernel.used:
                continue
            at = next(k for k, ln in enumerate(lines) if re.search(rf"\b{local}\b", ln))
            lines.insert(at, f"{self.I}const {self.R} {local} = {src};")
            used |= set(re.findall(r"[A-Za-z_]\w*", src)) - {self.R}
        return replace(kernel, lines=tuple(lines), used=frozenset(used))

    def _dispatcher(self, kind, arr, arr_doc, length, with_v, title, table) -> str:
        n = self.name
        N = macro_prefix(n)
        v_used = with_v or kind in ("phi", "S")
        params = self._rt_params() + [_Param("int", "i", f"agent index 1..{N}_N (outside: {arr} "
                                                    f"is all NaN)")]
        params += self._agent_params(v_used, arr, arr_doc, v_used=with_v)[2 if self.rt else 0:]
        call_args = ("p, i, " if self.rt else "") + "t, x, " + ("v, " if with_v else "") + arr
        I = self.I
        lines = []
        if v_used and not with_v:
            lines.append(f"{I}(void)v;")
        lines.append(f"{I}if (i < 1 || i > {N}_N) {{")
        lines.append(f"{I}{I}{n}_fill({arr}, {length}, NAN);")
        lines.append(f"{I}{I}return;")
        lines.append(f"{I}}}")
        # the largest group (if shared by several agents) becomes the default label
        big = max(table, key=lambda e: (len(e[1]), -min(e[1])))
        default = big if len(big[1]) > 1 else None
        if len(table) == 1:
            lines.append(f"{I}{table[0][0]}({call_args});")
            table_ops = table[0][2]
            extra = [f"All agents share {table[0][0]}."]
            doc = self._doc(f"{n}_{kind}: {title} of agent i.", params, table_ops, extra)
            return doc + "\n" + self._signature("void", f"{n}_{kind}", params, False) \
                + "\n{\n" + "\n".join(lines) + "\n}\n"
        lines.append(f"{I}switch (i) {{")
        for fname, members, _ in table:
            if default is not None and fname == default[0]:
                continue
            labels = " ".join(f"case {k}:" for k in members)
            for chunk in textwrap.wrap(labels, 80):
                lines.append(f"{I}{chunk}")
            lines.append(f"{I}{I}{fname}({call_args});")
            lines.append(f"{I}{I}break;")
        lines.append(f"{I}default:")
        if default is not None:
            lines.append(f"{I}{I}{default[0]}({call_args});  /* agents {_ranges(default[1])} */")
        lines.append(f"{I}{I}break;")
        lines.append(f"{I}}}")
        ops = max(e[2] for e in table)
        extra = ["Agents -> functions: " + "; ".join(f"{_ranges(m)} -> {f}" for f, m, _ in table) + "."]
        doc = self._doc(f"{n}_{kind}: {title} of agent i (dispatch on i). The ops count is that "
                        f"of the largest agent function.", params, ops, extra)
        return doc + "\n" + self._signature("void", f"{n}_{kind}", params, False) \
            + "\n{\n" + "\n".join(lines) + "\n}\n"

    def _zero_S(self) -> str:
        n, I = self.name, self.I
        N = macro_prefix(n)
        params = self._rt_params() + [_Param("int", "i", f"agent index 1..{N}_N (outside: S is "
                                                    f"all NaN)")]
        params += self._agent_params(True, "S", "[M] output: zeros (S_i belongs to the double "
                                               "integrator)", v_used=False)[2 if self.rt else 0:]
        body = ([f"{I}(void)p;"] if self.rt else []) + [f"{I}(void)t;", f"{I}(void)x;", f"{I}(void)v;",
                f"{I}{n}_fill(S, {N}_M, (i < 1 || i > {N}_N) ? NAN : {self.real.literal(0)});"]
        doc = self._doc(f"{n}_S: S_i is a term of the double integrator (Theorem "
                        f"theoremswarmdouble); this spec is a single integrator, so S is zero.",
                        params, 0)
        return doc + "\n" + self._signature("void", f"{n}_S", params, False) \
            + "\n{\n" + "\n".join(body) + "\n}\n"

    # -- potential ------------------------------------------------------------------------

    def potential_functions(self) -> tuple[list[str], int]:
        pot = self.pot
        n, I, M = self.name, self.I, self.M
        R = "R" if self.rt else double_literal(_frac(pot.R))   # in a comment
        T = self.R
        rd = [_Param(T, "R", "neighbour radius R"),
              _Param(T, "d", "desired spacing d_ij of the pair")] if self.rt else []
        chunks = []
        rel_doc = f"[M] x_i - x_j, coordinates ({', '.join(self.p.state)})"
        max_grad_ops = 0
        for initial in (True, False):
            tag = "initial" if initial else "other"
            which = ("initial neighbours (|x_i(0) - x_j(0)| < R): barrier, V -> inf as r -> R"
                     if initial else f"other pairs: dV/dr = 0 for r >= R" +
                     ("" if self.rt else f" = {R}"))
            # value V(r)
            body = build_body((), [pot.value(initial)], self.cfg)
            params = [_Param(T, "r", "distance |x_i - x_j| (> 0)")] + rd
            lines = self._unused(body, params, self.pot_names)
            pr = self._printer(body, self.pot_names)
            lines += _assignment_lines(pr, body, I, T)
            lines.append(f"{I}return {pr.expr(body.outputs[0])};")
            doc = self._doc(f"{n}_potential_{tag}: V_ij(r) for {which}.", params, body.ops,
                            [f"V(r) = {_short(sp.sstr(pot.value(initial)))}"])
            chunks.append(doc + "\n" + self._signature(T, f"{n}_potential_{tag}", params, True)
                          + "\n{\n" + "\n".join(lines) + "\n}\n")
            # gradient dV/dx_i
            body = build_body((), list(pot.grad(initial)), self.cfg)
            params = [_Param(f"const {T} *", "rel", rel_doc)] + rd + [
                      _Param(f"{T} *", "out", "[M] output: dV_ij/dx_i = V'(r) rel / r, r = |rel|")]
            lines = self._unused(body, params, self.pot_names)
            lines += self._body_lines(body, self.pot_names, [f"out[{k}]" for k in range(M)])
            doc = self._doc(f"{n}_potential_grad_{tag}: dV_ij/dx_i for {which}.", params, body.ops,
                            [f"V'(r) = {_short(sp.sstr(pot.dV_initial if initial else pot.dV_other))}"])
            chunks.append(doc + "\n" + self._signature("void", f"{n}_potential_grad_{tag}", params, True)
                          + "\n{\n" + "\n".join(lines) + "\n}\n")
            max_grad_ops = max(max_grad_ops, body.ops)

        # public wrappers
        norm = build_body((), [pot.norm()], self.cfg)
        pr = self._printer(norm, self.pot_names)
        norm_lines = _assignment_lines(pr, norm, I, T)
        norm_lines.append(f"{I}const {T} r = {pr.expr(norm.outputs[0])};")
        params = [_Param(f"const {T} *", "rel", rel_doc),
                  _Param("int", "initial", "nonzero: (i, j) were neighbours at t = 0")] + rd
        ra = ", R, d" if self.rt else ""
        doc = self._doc(f"{n}_potential: V_ij at r = |rel| (the default barrier of docs/design.md "
                        f"or the spec's own V). For initial pairs the formula is meant for "
                        f"0 < r < R.", params, f"{norm.ops} + V")
        chunks.append(doc + "\n" + self._signature(T, f"{n}_potential", params, False)
                      + "\n{\n" + "\n".join(norm_lines)
                      + f"\n{I}return initial ? {n}_potential_initial(r{ra}) : {n}_potential_other(r{ra});\n}}\n")
        params = params + [_Param(f"{T} *", "out", "[M] output: dV_ij/dx_i (= -dV_ij/dx_j)")]
        doc = self._doc(f"{n}_potential_grad: dV_ij/dx_i = V'(r) (x_i - x_j) / r, r = |rel|, "
                        f"the term summed in Eq. (usingleswarm) / (uswarm).", params,
                        max_grad_ops)
        chunks.append(doc + "\n" + self._signature("void", f"{n}_potential_grad", params, False)
                      + "\n{\n"
                      + f"{I}if (initial) {{\n{I}{I}{n}_potential_grad_initial(rel{ra}, out);\n{I}}} "
                      + f"else {{\n{I}{I}{n}_potential_grad_other(rel{ra}, out);\n{I}}}\n}}\n")
        return chunks, max_grad_ops

def _assignment_lines(pr: TvswarmC99Printer, body: Body, indent: str,
                      real: str) -> list[str]:
    """``const name_real tmpK = ...;`` (``real`` is the real type; ``const int`` for a
    comparison CSE pulled out)."""
    out = []
    for s, e in body.assignments:
        ctype = real if isinstance(e, sp.Expr) else "int"
        out.append(f"{indent}const {ctype} {s.name} = {pr.expr(e)};")
    return out


def _frac(q: sp.Rational):
    from fractions import Fraction
    return Fraction(int(q.p), int(q.q))


def _short(text: str, limit: int = 400) -> str:
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _ranges(members: Sequence[int]) -> str:
    """``[1, 2, 3, 5]`` -> ``"1-3, 5"``."""
    ms = sorted(members)
    parts = []
    start = prev = ms[0]
    for k in ms[1:] + [None]:
        if k is not None and k == prev + 1:
            prev = k
            continue
        parts.append(str(start) if start == prev else f"{start}-{prev}")
        if k is not None:
            start = prev = k
    return ", ".join(parts)


def kernel_fields(derivation, config: SympyConfig) -> dict[str, str]:
    """The kernel emitter of this backend (:meth:`SympyConfig.kernel_fields`): the
    fields of ``templates/source.c.tmpl`` and the shared header's backend fields."""
    em = _Emitter(derivation, config)
    p = derivation.problem
    functions = em.agent_functions()
    pot_chunks, _ = em.potential_functions()
    functions = pot_chunks + functions  # potential first, then agent terms

    cost_lines = [(a.i, p.costs[a.i - 1].source) for a in derivation.agents]
    if len({s for _, s in cost_lines}) == 1:
        text = [f" *   f_i(x, t) = {_comment_text(_short(cost_lines[0][1]))}   (i = 1..{p.N})"]
    else:
        groups: dict[str, list[int]] = {}
        for i, s in cost_lines:
            groups.setdefault(s, []).append(i)
        text = [f" *   agents {_ranges(m)}: f_i(x, t) = {_comment_text(_short(s))}"
                for s, m in sorted(groups.items(), key=lambda kv: min(kv[1]))]
    return {
        "functions": "\n".join(functions),
        "cost_lines": "\n".join(text),
        "backend_notes": "",
    }


def generate(derivation, out_dir: Path, config: SympyConfig = SympyConfig()) -> list[Path]:
    """Write ``NAME.h``, ``NAME.c`` and a ``Makefile`` into ``out_dir``; return
    their paths."""
    files = render_files(derivation.problem, config, config.kernel_fields(derivation))
    return write_files(files, out_dir)
