"""Rendering a :class:`~symbolic.derive.Derivation` as text, LaTeX or JSON."""

from __future__ import annotations

import json
from dataclasses import dataclass

import sympy as sp

from symbolic import guard
from .api import latex
from .derive import AgentTerms, Derivation
from .program import Program, tree_ops
from .spacing import spacing_text

# (attribute, label, LaTeX label, dynamics it belongs to or None for both)
TERMS: tuple[tuple[str, str, str, str | None], ...] = (
    ("f", "f_i", r"f_i", None),
    ("grad", "grad f_i", r"\nabla f_i", None),
    ("hessian", "H_i", r"H_i", None),
    ("grad_t", "d/dt_partial grad f_i", r"\frac{\partial \nabla f_i}{\partial t}", None),
    ("phi_single", "phi_i (Eq. usingleswarm)", r"\phi_i", "single"),
    ("dgrad_dt", "d grad f_i / dt = H v + grad_t", r"\frac{d \nabla f_i}{dt}", "double"),
    ("grad_tt", "partial_t (d grad f_i / dt)", r"\frac{\partial}{\partial t}\frac{d \nabla f_i}{dt}", "double"),
    ("hessian_dot", "dH_i/dt", r"\frac{d H_i}{dt}", "double"),
    ("phi_double", "phi_i (Eq. uswarm)", r"\phi_i", "double"),
    ("S", "S_i (proof of theoremswarmdouble, as printed)", r"S_i", "double"),
)


def _terms_for(dynamics: str):
    return [t for t in TERMS if t[3] in (None, dynamics)]


#: a program is printed written out when that has at most this many operations
SHOWN_OPS = 4000
#: terms with at least this many operations are printed as derived, without pulling out
#: common factors (above it the factoring costs more than it makes readable: 1.2 s of
#: the 2.4 s that printing a 3-agent log-sum-exp + quartic spec took at 400)
TIDY_OPS = 150


def _matrix_or_program(value) -> tuple[sp.Basic | None, Program | None]:
    """A term as a matrix (written out, tidied) or as its program.  A program whose own
    steps already have more than :data:`SHOWN_OPS` operations is printed as a program
    without trying to write it out (the written-out form of a straight-line program is
    about as large or larger: dense m = 24 costs 3000-6000 operations in the program,
    7000-8000 written out, and writing them out took most of ``derive``)."""
    if isinstance(value, Program):
        if value.ops() > SHOWN_OPS:       # sp.count_ops: the scale SHOWN_OPS was set on
            return None, value
        ex = value.explicit(max_ops=SHOWN_OPS)
        if ex is not None:
            return _tidy(ex), None
        return None, value
    return _tidy(value), None


def _tidy(e):
    """A nicer form for printing (common factors pulled out), guarded: ``e`` itself when
    it is large or the factoring runs out (:mod:`symbolic.guard`)."""
    if isinstance(e, sp.MatrixBase):
        return sp.ImmutableMatrix(e.applyfunc(_tidy))
    if e.is_Atom or tree_ops(e, stop=TIDY_OPS) >= TIDY_OPS:
        return e
    return guard.factor_terms(e, fallback=e)


def _factored(e):
    """``factor(e)`` for printing; ``e`` when the guarded factor runs out."""
    return guard.factor(e, fallback=e)


def _str(e) -> str:
    if isinstance(e, sp.MatrixBase):
        if e.cols == 1:
            return "[" + ", ".join(_one(x) for x in e) + "]"
        return "[" + ", ".join("[" + ", ".join(_one(x) for x in e.row(r)) + "]" for r in range(e.rows)) + "]"
    return _one(e)


def _one(e) -> str:
    """``str(e)``; an expression too large to tidy (:data:`TIDY_OPS`) is printed in its
    arguments' canonical order instead of sorted term by term (the same text up to the
    order of terms, deterministic; sorting was most of the printing time of a dense
    m = 24 program)."""
    if isinstance(e, sp.Basic) and not e.is_Atom and tree_ops(e, stop=TIDY_OPS) >= TIDY_OPS:
        return sp.sstr(e, order="none")
    return str(e)


def _program_text(p: Program) -> str:
    lines = [f"    {s} = {_one(e)}" for s, e in p.steps]
    lines.append(f"    out = {_str(p.out)}")
    return "\n".join(lines)


#: past this state dimension the potential gradient is printed as V'(r)/r · rel (written
#: out, each of its m components repeats r = sqrt(rel_1² + ... + rel_m²) several times:
#: at m = 24 printing it took 3 s of the 10 s of ``derive``, for text nobody reads)
GRAD_WRITTEN_OUT_M = 3


def _grad_text(pt, initial: bool) -> str:
    """∂V_ij/∂x_i = V'(r) (x_i − x_j)/r, written out for small m (the convention of
    docs/design.md; :meth:`symbolic.potential.Potential.grad`)."""
    if len(pt.rel) <= GRAD_WRITTEN_OUT_M:
        return _str(pt.grad(initial))
    which = "initial" if initial else "other"
    far = "" if initial else f" for r < R, 0 for r >= R"
    return (f"V'(r)/r * rel{far}, r = |rel| (V' of the {which} pairs above; "
            f"m = {len(pt.rel)}: not written out component by component)")


def term_strings(terms: AgentTerms, dynamics: str) -> dict[str, str]:
    out = {}
    for attr, _, _, _ in _terms_for(dynamics):
        ex, prog = _matrix_or_program(getattr(terms, attr))
        out[attr] = _str(ex) if ex is not None else "program:\n" + _program_text(prog)
    return out


def render_text(der: Derivation, assumptions=None) -> str:
    p = der.problem
    lines = [f"# {p.name}: {p.dynamics} integrator, N = {p.N}, m = {p.m}, state = ({', '.join(p.state)})",
             f"# gains: alpha = {p.gains.alpha:g}, beta = {p.gains.beta:g}"
             + (f", tau = {p.gains.tau:g}" if p.gains.tau is not None else "")
             + f"; R = {p.swarm.R:g}, {spacing_text(p.swarm, p.N)}, "
               f"potential = {p.swarm.potential.kind}", ""]
    for a in der.agents:
        lines.append(f"agent {a.i}:")
        strs = term_strings(a, p.dynamics)
        for attr, label, _, _ in _terms_for(p.dynamics):
            lines.append(f"  {label}:")
            lines.append(f"    {strs[attr]}" if not strs[attr].startswith("program:") else "  " + strs[attr])
        lines.append("")
    pt = der.potential
    lines += ["potential (r = |x_i - x_j|, rel = x_i - x_j):",
              f"  V initial pairs, 0<r<R:   {pt.V_initial}",
              f"  V' initial pairs:         {_factored(pt.dV_initial)}",
              f"  V other pairs, 0<r<R:     {pt.V_other}   (constant {pt.V_other_far} for r >= R)",
              f"  V' other pairs, 0<r<R:    {_factored(pt.dV_other)}   (0 for r >= R)",
              f"  dV_ij/dx_i initial:       {_grad_text(pt, True)}",
              f"  dV_ij/dx_i other:         {_grad_text(pt, False)}", ""]
    if assumptions is not None:
        lines.append(assumptions.to_text())
    return "\n".join(lines)


def render_latex(der: Derivation, assumptions=None) -> str:
    """Every term in an ``align*`` block; multi-letter names are subscripted (``5 p_{x}``,
    not ``5 px``, which reads as a product)."""
    p = der.problem
    out = [f"% {p.name}: {p.dynamics} integrator, N = {p.N}", r"\begin{align*}"]
    for a in der.agents:
        for attr, _, tex, _ in _terms_for(p.dynamics):
            ex, prog = _matrix_or_program(getattr(a, attr))
            body = latex(ex) if ex is not None else r"\text{(LDL}^T\text{ program, " + \
                f"{len(prog.steps)} steps)}}"
            out.append(rf"{tex}\big|_{{i={a.i}}} &= {body} \\")
    pt = der.potential
    out.append(rf"V_{{\text{{init}}}}(r) &= {latex(pt.V_initial)} \\")
    out.append(rf"V_{{\text{{other}}}}(r) &= {latex(pt.V_other)} \quad (r<R)")
    out.append(r"\end{align*}")
    if assumptions is not None:
        out.append("% " + assumptions.to_text().replace("\n", "\n% "))
    return "\n".join(out)


def render_json(der: Derivation, assumptions=None) -> str:
    p = der.problem
    pt = der.potential
    doc = {
        "name": p.name, "dynamics": p.dynamics, "N": p.N, "state": list(p.state),
        "agents": [{"i": a.i, **term_strings(a, p.dynamics)} for a in der.agents],
        "potential": {"kind": pt.kind, "V_initial": str(pt.V_initial), "dV_initial": str(pt.dV_initial),
                      "V_other": str(pt.V_other), "dV_other": str(pt.dV_other),
                      "V_other_far": str(pt.V_other_far)},
    }
    if assumptions is not None:
        doc["assumptions"] = assumptions.to_dict()
    return json.dumps(doc, indent=2)
