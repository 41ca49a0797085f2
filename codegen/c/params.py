"""Run-time parameters of the shared C layer: the ``NAME_params`` struct,
``NAME_params_default`` and the spelling of every constant in the control layer.

``constants = "runtime"`` (the default of :func:`codegen.emit.generate`): alpha, beta,
tau (single integrator), R, the spacings d_ij, the law's epsilon and gamma and every
cost parameter of ``[parameters]`` are fields of ``NAME_params``; the kernels and the
control functions take ``const NAME_params *p``; the control layer looks up d_ij
with ``NAME_pair_spacing`` from the neighbours' agent indices ``nb->ids`` (1-based j,
one per row of the ``NAME_neighbours`` struct, :mod:`codegen.c.layer`).  ``constants = "compiled"``: today's API, the constants folded
into the code (every field here is then empty or the former text, so that output is
byte-identical to the compiled-in generator).

d is the N x N table ``name_real d[NAME_N * NAME_N]`` (row-major, d[(i-1)*N + j-1] =
d_ij) when the spec has per-pair spacings (``Swarm.pairs``), and the scalar ``name_real d``
(every pair's spacing) for a uniform ``[swarm] spacing``: an N x N copy of one number
would make the struct (and ``NAME_params_default``, which returns it by value) grow as
N^2.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass

from .literals import comment_text
from .paper import cite, law_label
from .real import Real, macro_prefix  # noqa: F401 (macro_prefix re-exported)

CONSTANTS = ("runtime", "compiled")


@dataclass(frozen=True)
class Spelling:
    """How the control layer spells the constants and the run-time arguments."""

    name: str
    runtime: bool
    smoothing: bool = False

    @property
    def real(self) -> Real:
        """The spelling of the real type (``name_real``, literals, math calls)."""
        return Real(self.name)

    @property
    def P(self) -> str:
        """``const NAME_params *p, `` (first parameter of a run-time function)."""
        return f"const {self.name}_params *p, " if self.runtime else ""

    @property
    def PA(self) -> str:
        return "p, " if self.runtime else ""

    @property
    def IA(self) -> str:
        """``ag->i, `` (the agent index NAME_control_sums takes at run time, for d_ij)."""
        return "ag->i, " if self.runtime else ""

    @property
    def SI(self) -> str:
        return "int i, " if self.runtime else ""

    @property
    def AG(self) -> str:
        """The agent and neighbour parameters of NAME_control, _control_gains."""
        return f"const {self.name}_agent *ag, const {self.name}_neighbours *nb"

    @property
    def AG_Z(self) -> str:
        """The agent, law state and neighbour parameters of NAME_control_law."""
        return (f"const {self.name}_agent *ag, const {self.real.ctype} *z, "
                f"const {self.name}_neighbours *nb")

    def potgrad(self, rel: str, initial: str, out: str, j: str, i: str = "i") -> str:
        """A call of NAME_potential_grad for the j-th neighbour row (``nb->ids[j]`` is
        its agent index j, ``i`` the agent's)."""
        if not self.runtime:
            return f"{self.name}_potential_grad({rel}, {initial}, {out});"
        return (f"{self.name}_potential_grad({rel}, {initial}, p->R, "
                f"{self.name}_pair_spacing(p, {i}, nb->ids[{j}]), {out});")

    def const(self, field: str) -> str:
        """A spec constant: ``p->beta`` or ``NAME_BETA``."""
        return f"p->{field}" if self.runtime else f"{macro_prefix(self.name)}_{field.upper()}"

    @property
    def eps_arg(self) -> str:
        """Extra argument of NAME_smooth (its epsilon) at a call site."""
        return ", p->epsilon" if self.runtime and self.smoothing else ""


def _sums(problem) -> str:
    """What the neighbour sum s_i adds up (symbolic.law.program.LawProgram.sums)."""
    return "grad" if problem.law.is_default else problem.law.program(problem.dynamics).sums


def has_tau(problem) -> bool:
    """Whether the controller has tau (``NAME_TAU``, ``p->tau``): only a spec whose
    kernels are the single integrator's (phi_i = -H_i^{-1}(tau grad f_i + d grad f_i/dt));
    the double integrator's phi_i (also the internal velocity of law ``extension``) has
    no tau."""
    return problem.gains.tau is not None and problem.kernel_dynamics == "single"


def spelling(problem, constants: str) -> Spelling:
    if constants not in CONSTANTS:
        raise ValueError(f"constants: must be one of {', '.join(CONSTANTS)}, got {constants!r}")
    return Spelling(problem.name, constants == "runtime", bool(problem.law.smoothing))


def param_rows(problem) -> list[tuple[str, str, str, str]]:
    """(C declaration, field, default initialiser, comment) of every field, in order."""
    n, g, law = problem.name, problem.gains, problem.law
    real = Real(n)
    r, lit = real.ctype, real.literal
    rows = [(f"{r} alpha;", "alpha", lit(g.alpha), f"gain alpha of {cite(law_label(problem))}"),
            (f"{r} beta;", "beta", lit(g.beta), "gain beta (of the sgn terms)")]
    if has_tau(problem):
        rows.append((f"{r} tau;", "tau", lit(g.tau), "tau of phi_i"))
    rows.append((f"{r} R;", "R", lit(problem.swarm.R),
                 "neighbour radius: j in N_i iff |x_i - x_j| < R"))
    if problem.swarm.uniform:
        rows.append((f"{r} d;", "d", lit(problem.swarm.d),
                     "desired spacing d_ij of every pair (i, j)"))
    else:
        rows.append((f"{r} d[{macro_prefix(n)}_N * {macro_prefix(n)}_N];", "d", f"{n}_d_default",
                     "d[(i-1)*N + (j-1)] = d_ij (symmetric, diagonal 0)"))
    if law.epsilon is not None:
        rows.append((f"{r} epsilon;", "epsilon", lit(law.epsilon),
                     "boundary-layer width epsilon of the law"))
    if law.gamma is not None:
        rows.append((f"{r} gamma;", "gamma", lit(law.gamma),
                     "adaptation rate gamma of beta_ij"))
    for par in problem.parameters:
        rng = ""
        if par.min is not None or par.max is not None:
            lo = "-inf" if par.min is None else repr(par.min)
            hi = "inf" if par.max is None else repr(par.max)
            rng = f", declared range [{lo}, {hi}]"
        if par.per_agent:
            rows.append((f"{r} {par.name}[{macro_prefix(n)}_N];", par.name, f"{n}_{par.name}_default",
                         comment_text(f"cost parameter {par.name}: agent i's value is "
                                      f"{par.name}[i-1]{rng}")))
        else:
            rows.append((f"{r} {par.name};", par.name, lit(par.value),
                         comment_text(f"cost parameter {par.name}{rng}")))
    return rows


def _table(name: str, length: str, values, real: Real) -> str:
    vals = [real.literal(v) for v in values]
    lines = [", ".join(vals[k:k + 6]) for k in range(0, len(vals), 6)]
    return (f"static const {real.ctype} {name}[{length}] = {{\n  " + ",\n  ".join(lines)
            + "\n};\n")


def params_fields(problem, sp: Spelling) -> dict[str, str]:
    """The run-time-parameter fields of the shared templates (module docstring)."""
    n, r = problem.name, sp.real.ctype
    fields = {
        "P_": sp.P, "PA": sp.PA, "IA": sp.IA, "SI": sp.SI, "AG": sp.AG,
        "RD": f", {r} R, {r} d" if sp.runtime else "",
        "alpha_arg": sp.const("alpha"), "beta_arg": sp.const("beta"),
        "sums_potgrad": (sp.potgrad("row", "nb->initial[j]", "g", "j")
                         if _sums(problem) == "grad" else
                         ("(void)p;   /* d_ij unused: the consensus potential */\n    (void)i;\n    "
                          if sp.runtime else "")
                         + f"for (k = 0; k < {macro_prefix(n)}_M; ++k) {{\n      g[k] = row[k];"
                         f"   /* the consensus potential |x_i - x_j|^2 / 2 */\n    }}"),
        "ids_used": ", ids (selects d_ij)" if sp.runtime else "; ids unused (may be NULL)",
        "eps_arg": sp.eps_arg,
        "gains_tau": (f"tau is p->tau, read by {n}_phi" if sp.runtime else
                      f"tau is folded into {n}_phi"),
        "gains_src": "the gains p->alpha, p->beta" if sp.runtime else "the compiled-in gains",
        "control_head": (f" * {n}_control: {n}_control_gains with the gains of p, p->alpha,\n"
                         f" * p->beta" if sp.runtime else
                         f" * {n}_control: {n}_control_gains with the compiled-in gains "
                         f"{macro_prefix(n)}_ALPHA,\n * {macro_prefix(n)}_BETA"),
        "doc_p": (f"p        the run-time parameters ({n}_params)\n *   " if sp.runtime else ""),
        "doc_pi": (f"p        the run-time parameters ({n}_params)\n *   i        agent "
                   f"index 1..{macro_prefix(n)}_N of the agent (for d_ij)\n *   " if sp.runtime else ""),
    }
    if not sp.runtime:
        fields.update(params_decls="", params_defs="", constants_doc=compiled_doc(problem))
        return fields
    rows = param_rows(problem)
    w = max(len(r[0]) for r in rows)
    struct = "\n".join(f"  {decl.ljust(w)}  /* {doc} */" for decl, _, _, doc in rows)
    fields["params_decls"] = f"""
/* --- run-time parameters --- */

/* The spec's constants as run-time inputs (the #defines above are their defaults). */
#define {macro_prefix(n)}_PARAMS_RUNTIME 1  /* this controller takes {n}_params at run time */

typedef struct {{
{struct}
}} {n}_params;

/* the spec's values of every field */
{n}_params {n}_params_default(void);

/* d_ij of the pair (i, j) (1-based; NaN for i or j outside 1..{macro_prefix(n)}_N) */
{r} {n}_pair_spacing(const {n}_params *p, int i, int j);
"""
    tables = []
    if not problem.swarm.uniform:
        flat = [v for row in problem.swarm.spacing_matrix(problem.N) for v in row]
        tables.append(_table(f"{n}_d_default", f"{macro_prefix(n)}_N * {macro_prefix(n)}_N", flat, sp.real))
    for par in problem.parameters:
        if par.per_agent:
            tables.append(_table(f"{n}_{par.name}_default", f"{macro_prefix(n)}_N", par.value,
                                 sp.real))
    assign = []
    for decl, field, init, _ in rows:
        if "[" in decl:
            assign.append(f"  for (k = 0; k < (int)(sizeof p.{field} / sizeof p.{field}[0]); ++k) "
                          f"{{\n    p.{field}[k] = {init}[k];\n  }}")
        else:
            assign.append(f"  p.{field} = {init};")
    loops = any("[" in r[0] for r in rows)
    d_expr = ("p->d" if problem.swarm.uniform else f"p->d[(i - 1) * {macro_prefix(n)}_N + (j - 1)]")
    spacing_doc = "\n * ".join(textwrap.wrap(
        f"{n}_pair_spacing: the desired spacing d_ij of the pair (i, j) ({cite('defswarm')}), "
        f"1-based agent indices; NaN for i or j outside 1..{macro_prefix(n)}_N.", 82))
    fields["params_defs"] = f"""
/*
 * {n}_params_default: the spec's values of every field of {n}_params.
 * Total ops: 0 (stores)
 */
{chr(10).join(tables)}
{n}_params {n}_params_default(void)
{{
  {n}_params p;{chr(10) + "  int k;" if loops else ""}
{chr(10).join(assign)}
  return p;
}}

/*
 * {spacing_doc}
 * Total ops: {"0" if problem.swarm.uniform else "4"} (plus the range test)
 */
{r} {n}_pair_spacing(const {n}_params *p, int i, int j)
{{
  if (i < 1 || i > {macro_prefix(n)}_N || j < 1 || j > {macro_prefix(n)}_N) {{
    return NAN;
  }}
  return {d_expr};
}}
"""
    fields["constants_doc"] = runtime_doc(problem)
    return fields


def _and(items: list[str]) -> str:
    """``a``, ``a and b``, ``a, b and c``."""
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _paragraph(title: str, text: str) -> str:
    return f" * {title}\n *   " + "\n *   ".join(textwrap.wrap(text, 78))


def compiled_doc(problem) -> str:
    """The header's paragraph on the compiled-in constants (``--constants compiled``):
    only the constants the spec has."""
    n = problem.name
    folded = (["tau"] if has_tau(problem) else []) + ["R", "d"]
    return _paragraph("Compiled-in constants", (
        f"The #defines below are the spec's values.  {_and(folded)} are folded into the "
        f"kernels (phi, the potential): editing their #define changes nothing.  ALPHA "
        f"and BETA are the gains {n}_control passes to {n}_control_gains (for other "
        f"gains call {n}_control_gains).  For other {', '.join(folded)} or costs edit "
        f"the spec and regenerate:"))


def runtime_doc(problem) -> str:
    """The header's paragraph on the run-time parameters: the fields of ``NAME_params``
    this spec has."""
    n, law = problem.name, problem.law
    names = ["alpha", "beta"] + (["tau"] if has_tau(problem) else []) + ["R"]
    names.append("the spacing d" if problem.swarm.uniform else "the spacings d_ij")
    law_names = [k for k in ("epsilon", "gamma") if getattr(law, k) is not None]
    if law_names:
        names.append(f"the law's {_and(law_names)}")
    if problem.parameters:
        names.append("the cost parameters of the spec's [parameters]")
    return _paragraph("Run-time parameters", (
        f"{_and(names)} are fields of {n}_params: start from p = {n}_params_default() "
        f"(the spec's values; the #defines below are the same defaults), change any "
        f"field (e.g. p.beta = 3.0) and pass &p; nothing is regenerated.  {n}_control "
        f"uses p->alpha, p->beta; {n}_control_gains takes alpha, beta explicitly.  Only "
        f"the costs' form and N, M are compiled in; for other costs edit the spec and "
        f"regenerate (tvswarm codegen --constants compiled gives the former API with "
        f"every constant folded in):"))
