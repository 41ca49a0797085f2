"""The spec's law in the shared C control layer: the template fields printed from the
law's LawProgram (symbolic.law.program; no branch on a block's name).

Every field is empty (or the paper's exact text) for the default law, so the
generated C of a spec without ``[law]`` is byte-identical to before.  From the program:

* the sign site: sigma = the sum term of s_i (sign of the sum, Eq. usingleswarm) or
  sum_j the edge term of the edge argument, printed with the kernels' printer (the sign
  placeholder as ``NAME_sgn``, or ``NAME_smooth`` = sigma(a/eps) printed from the
  smoothing block's SymPy expression);
* ``weighted``: the swarm terms handed to ``NAME_control_assemble`` are premultiplied by
  A_i^{-1} (A_i = ``NAME_hessian``, constant; LDL^T solve in the layer), so assemble
  gives u_i = phi_i + A_i^{-1}(swarm terms) (the sum is linear);
* ``internal_velocity``: the double-integrator control layer (Eq. uswarm) runs on the
  internal velocity z_i; ``NAME_control_law`` returns u_i = z_i and dz_i/dt;
* edge gains: beta_ij, z_i[NAME_BETA_OFFSET + j - 1] (one slot per agent j; the
  neighbours are named by ``nb`` in NAME_control_law) are the edge term's gain, and
  dbeta_ij/dt is the program's edge rate of ||a_ij||_1, symmetric in (i, j);
* the state slots: ``NAME_state_init`` writes each slot's initial value.

``NAME_control_law`` / ``NAME_state_init`` and ``NAME_LAW_STATE`` exist for every
non-default law (stateless laws: ``NAME_LAW_STATE`` 0, z and dz unused).
"""

from __future__ import annotations

import textwrap

from sympy import sstr as sp_sstr

from symbolic.law import program as lp
from symbolic.law.blocks import Y

from .estimator import est_decls, est_defines, est_functions
from .paper import cite, cite_text
from .params import Spelling, macro_prefix
from .real import Real


def _program(problem):
    """The spec's law as symbolic data (symbolic.law.program.LawProgram)."""
    return problem.law.program(problem.dynamics)


def _printer(problem, sp: Spelling, names: dict):
    """The kernels' printer for a law expression: ``names`` maps the LawProgram's
    symbols to C, and SGN prints as the law's sign function (NAME_sgn or NAME_smooth,
    with the run-time ε)."""
    from .printer import TvswarmC99Printer
    fn, eps, sgn = _sign_fn(problem), sp.eps_arg, lp.SGN

    class LawPrinter(TvswarmC99Printer):
        def _print_Function(self, e):      # SymPy dispatches an undefined function here
            if e.func == sgn:
                return f"{fn}({self._print(e.args[0])}{eps})"
            return super()._print_Function(e)
    return LawPrinter(names, real=sp.real)


def _c(problem, sp: Spelling, expr, **names) -> str:
    """``expr`` (in the LawProgram's symbols, given by name: ``A="g[k]"``) as C."""
    table = {getattr(lp, k): v for k, v in names.items()}
    return _printer(problem, sp, table).expr(expr)


def law_defines(problem) -> list[tuple[str, str, str]]:
    """Extra ``#define`` rows of a non-default law (constants in the spec's real type)."""
    law = problem.law
    if law.is_default:
        return []
    real = Real(problem.name)
    prog = _program(problem)
    rows = [("LAW_STATE", str(prog.state_dim(problem.m, problem.N)),
             f"{real.ctype}s of per-agent law state z_i (0: stateless law)")]
    if prog.edge_gains:
        rows.append(("BETA_OFFSET", str(prog.offset("beta_edge", problem.m, problem.N)),
                     "z_i[BETA_OFFSET + j - 1] = beta_ij, the gain of edge (i, j)"))
    if law.epsilon is not None:
        rows.append(("EPSILON", real.literal(law.epsilon), "boundary-layer width epsilon"))
    if law.gamma is not None:
        rows.append(("GAMMA", real.literal(law.gamma), "adaptation rate gamma of beta_ij"))
    return rows + est_defines(problem, real)


def _sign_fn(problem) -> str:
    return f"{problem.name}_smooth" if problem.law.smoothing else f"{problem.name}_sgn"


def law_text(problem) -> str:
    """A one-paragraph description of the law (header and docs): the blocks' phrases."""
    law = problem.law
    if law.is_default:
        return ""
    return cite_text(f"Law [{law.label}]: " + "; ".join(_program(problem).texts) + ".")


def _helpers(problem, sp: Spelling) -> str:
    law, n, M = problem.law, problem.name, f"{macro_prefix(problem.name)}_M"
    out = []
    r = sp.real.ctype
    block = law.smoothing_block
    if block is not None:
        out.append(_smooth_helper(problem, block, sp))
    if _program(problem).weighted or _program(problem).estimator is not None:
        out.append(f"""/*
 * {n}_ldl_factor: in place LDL^T factorisation of the SPD matrix A (M x M, row-major):
 * afterwards A[r*M + c] (c < r) holds L and A[r*M + r] holds D (laws weighted,
 * estimator).
 */
static void {n}_ldl_factor({r} *A)
{{
  int r, c, k;
  for (c = 0; c < {M}; ++c) {{
    {r} d = A[c * {M} + c];
    for (k = 0; k < c; ++k) {{
      d -= A[c * {M} + k] * A[c * {M} + k] * A[k * {M} + k];
    }}
    A[c * {M} + c] = d;
    for (r = c + 1; r < {M}; ++r) {{
      {r} e = A[r * {M} + c];
      for (k = 0; k < c; ++k) {{
        e -= A[r * {M} + k] * A[c * {M} + k] * A[k * {M} + k];
      }}
      A[r * {M} + c] = e / d;
    }}
  }}
}}

/*
 * {n}_ldl_solve: b <- A^{{-1}} b with the factors F of {n}_ldl_factor (laws weighted,
 * estimator).
 */
static void {n}_ldl_solve(const {r} *F, {r} *b)
{{
  int r, k;
  for (r = 0; r < {M}; ++r) {{
    for (k = 0; k < r; ++k) {{
      b[r] -= F[r * {M} + k] * b[k];
    }}
  }}
  for (r = 0; r < {M}; ++r) {{
    b[r] /= F[r * {M} + r];
  }}
  for (r = {M} - 1; r >= 0; --r) {{
    for (k = r + 1; k < {M}; ++k) {{
      b[r] -= F[k * {M} + r] * b[k];
    }}
  }}
}}""")
    return "\n" + "\n\n".join(out) + "\n" if out else ""


def _smooth_helper(problem, block, sp: Spelling) -> str:
    """``NAME_smooth(a)`` = σ(a/ε) of the smoothing block (symbolic.law.blocks), σ printed
    by the kernels' printer in the C type ``sp.real``; NaN gives 0, as sgn(NaN)."""
    n, r = problem.name, sp.real.ctype
    eps = "eps" if sp.runtime else f"{macro_prefix(n)}_EPSILON"
    arg = f"{r} a, {r} eps" if sp.runtime else f"{r} a"
    body = _printer(problem, sp, {Y: "q"}).expr(block.sigma)
    return f"""/*
 * {n}_smooth: {block.formula.replace("epsilon", eps)}, the boundary layer
 * that replaces sgn (law {block.name}); NaN gives 0, as sgn(NaN).
 */
static {r} {n}_smooth({arg})
{{
  {r} q = a / {eps};
  return q == q ? {body} : {n}_sgn(q);
}}"""


def _gains_sigma(problem, sp: Spelling) -> str:
    """The sign term of the single-integrator NAME_control_gains."""
    M = f"{macro_prefix(problem.name)}_M"
    zero = sp.real.literal(0)
    prog = _program(problem)
    if prog.sign_site == "edge":         # Σ_j edge term of a_ij = ∂V_ij/∂x_i (fixed gains)
        term = _c(problem, sp, prog.edge_term.subs(lp.BE, 1), A="g[k]")
        return f"""  for (k = 0; k < {M}; ++k) {{
    sigma[k] = {zero};
  }}
  for (j = 0; j < nb->n; ++j, row += {M}) {{
    {sp.potgrad("row", "nb->initial[j]", "g", "j", i="ag->i")}
    for (k = 0; k < {M}; ++k) {{
      sigma[k] += {term};
    }}
  }}"""
    return f"""  for (k = 0; k < {M}; ++k) {{
    sigma[k] = {_c(problem, sp, prog.sum_term, S="s[k]")};
  }}"""


def _assemble(problem, sp: Spelling) -> str:
    """The right-hand side of ``u[k] = ...`` in NAME_control_assemble: the program's
    swarm terms in their order, then phi[k] (C evaluates left to right, as the
    LawProgram and symbolic.numeric sum them)."""
    out = ""
    for term in _program(problem).swarm:
        text = _c(problem, sp, term, S="s[k]", W="w[k]", SIG="sigma[k]", ALPHA="alpha",
                  BETA="beta")
        if not out:
            out = text
        elif text.startswith("-"):
            out += " - " + text[1:]
        else:
            out += " + " + text
    return out + " + phi[k]"


def _assemble_voids(prog) -> str:
    """``(void)`` casts of NAME_control_assemble's parameters sigma and beta when the
    program's swarm terms do not read them (law estimator)."""
    used = set().union(*(t.free_symbols for t in prog.swarm))
    return "".join(f"\n  (void){name};" for sym, name in ((lp.SIG, "sigma"), (lp.BETA, "beta"))
                   if sym not in used)


def _weight(problem, dbl: bool, sp: Spelling) -> str:
    if not _program(problem).weighted:
        return ""
    n = problem.name
    solves = "".join(f"\n  {n}_ldl_solve(A, {a});" for a in (("s", "w", "sigma") if dbl
                                                             else ("s", "sigma")))
    return (f"\n  {n}_hessian({sp.PA}ag->i, ag->t, ag->x, A);   /* A_i, constant (law weighted) */"
            f"\n  {n}_ldl_factor(A);{solves}")


def law_fields(problem, sp: Spelling) -> dict[str, str]:
    """The law fields of the shared templates (module docstring), in the C type
    ``sp.real``."""
    law, n, M = problem.law, problem.name, f"{macro_prefix(problem.name)}_M"
    r = sp.real.ctype
    prog = _program(problem)
    dbl = prog.kernel == "double"
    locals_ = ""
    if prog.sign_site == "edge" and prog.edge_arg == "grad":
        locals_ += f"\n  {r} g[{M}];\n  const {r} *row = nb->rel_x;\n  int j;"
    if prog.weighted:
        locals_ += f"\n  {r} A[{M} * {M}];"
    fields = {
        "law_helpers": _helpers(problem, sp),
        "gains_locals": locals_,
        "gains_sigma": _gains_sigma(problem, sp),
        "sign_fn": _sign_fn(problem),
        "edge_term": _c(problem, sp, prog.edge_term.subs(lp.BE, 1), A="vrow[k]"),
        "assemble": _assemble(problem, sp),
        "assemble_voids": _assemble_voids(prog),
        "gains_weight": _weight(problem, dbl, sp),
        "law_functions": law_functions(problem, sp),
        "law_decls": law_decls(problem, sp),
        "law_doc": ("\n *\n * " + "\n * ".join(textwrap.wrap(law_text(problem), 80))
                    if not law.is_default else ""),
    }
    if law.is_default:
        fields["gains_law_doc"] = ""
    else:
        fields["gains_law_doc"] = "\n * " + "\n *   ".join(textwrap.wrap(law_text(problem), 78))
    return fields


def _edge_gains_decl_body(problem, sp: Spelling) -> tuple[list[str], list[str]]:
    """Locals and statements of NAME_control_law for a law with edge gains (the
    LawProgram's state slot ``beta_edge``): the per-edge gains beta_ij = z[OFF + j - 1]
    are the edge term's BE, assembled by NAME_control_assemble with beta = 1 and
    sigma = sum_j edge_term(a_ij), and dz[OFF + j - 1] = edge_rate(||a_ij||_1) (a_ij the
    program's edge argument: v_i - v_j, or dV_ij/dx_i)."""
    n, M = problem.name, f"{macro_prefix(problem.name)}_M"
    r, zero = sp.real.ctype, sp.real.literal(0)
    prog = _program(problem)
    ext = prog.internal_velocity
    dbl = prog.kernel == "double"
    off = f"{macro_prefix(n)}_BETA_OFFSET"
    zo = _z_offset(problem)
    decl = [f"  {r} s[{M}];"] + ([f"  {r} w[{M}];"] if dbl else []) + \
        [f"  {r} sigma[{M}];", f"  {r} phi[{M}];"] + \
        ([] if prog.edge_arg == "rel_v" else [f"  {r} g[{M}];"]) + \
        ([f"  {r} A[{M} * {M}];"] if prog.weighted else []) + \
        ["  int j, k;", "  (void)beta;   /* the gains are beta_ij of z */"]
    arg = (f"    const {r} *a = &nb->rel_v[j * {M}];" if prog.edge_arg == "rel_v" else
           f"    const {r} *a = g;\n    "
           f"{sp.potgrad(f'&nb->rel_x[j * {M}]', 'nb->initial[j]', 'g', 'j', i='ag->i')}")
    term = _c(problem, sp, prog.edge_term, A="a[k]", BE="b")
    rate = _c(problem, sp, prog.edge_rate, L1="rate", GAMMA=sp.const("gamma"))
    body = [f"""  {n}_control_sums({sp.PA}{sp.IA}nb, s, {"w" if dbl else "0"});
  for (k = 0; k < {M}; ++k) {{
    sigma[k] = {zero};
  }}
  for (j = 0; j < {macro_prefix(n)}_N; ++j) {{
    dz[{off} + j] = {zero};
  }}
  for (j = 0; j < nb->n; ++j) {{
    int q = nb->ids != 0 ? nb->ids[j] - 1 : -1;
    {r} b = q >= 0 && q < {macro_prefix(n)}_N ? z[{off} + q] : NAN;
    {r} rate = {zero};
{arg}
    for (k = 0; k < {M}; ++k) {{
      sigma[k] += {term};
      rate += {sp.real.fn("fabs")}(a[k]);
    }}
    if (q >= 0 && q < {macro_prefix(n)}_N) {{
      dz[{off} + q] = {rate};
    }}
  }}
  {n}_phi({sp.PA}ag->i, ag->t, ag->x, {f"&z[{zo}]" if ext and zo else ("z" if ext else "ag->v")}, phi);{_weight(problem, dbl, sp)}
  {n}_control_assemble(s, {"w" if dbl else "0"}, sigma, phi, alpha, {sp.real.literal(1)}, {_dz(problem)});"""]
    if ext:
        body.append(_applied_is_z(problem))
    return decl, body


def _z_offset(problem) -> int:
    """Offset of the internal velocity's slot in z_i (0 when the program has none)."""
    prog = _program(problem)
    return prog.offset("z", problem.m, problem.N) if prog.internal_velocity else 0


def _dz(problem) -> str:
    """Where the kernel's law goes: dz of the internal velocity, or u."""
    zo = _z_offset(problem)
    return (f"&dz[{zo}]" if zo else "dz") if _program(problem).internal_velocity else "u"


def _applied_is_z(problem) -> str:
    """u_i = z_i (the internal velocity is the applied input)."""
    M, zo = f"{macro_prefix(problem.name)}_M", _z_offset(problem)
    return f"  for (k = 0; k < {M}; ++k) {{\n    u[k] = z[{f'{zo} + ' if zo else ''}k];\n  }}"


def law_functions(problem, sp: Spelling) -> str:
    """NAME_state_init and NAME_control_law (empty for the default law), from the
    LawProgram: its state slots, edge gains, internal velocity."""
    law, n, M = problem.law, problem.name, f"{macro_prefix(problem.name)}_M"
    r = sp.real.ctype
    if law.is_default:
        return ""
    prog = _program(problem)
    ext = prog.internal_velocity
    off = f"{macro_prefix(n)}_BETA_OFFSET"
    init, state_doc = [], []
    uses_p = False
    for slot in prog.state:
        o = prog.offset(slot.name, problem.m, problem.N)
        size = {"m": M, "N": f"{macro_prefix(n)}_N",
                "tri": f"{M} * ({M} + 1) / 2"}[slot.size]
        at = off if slot.name == "beta_edge" else (str(o) if o else "")
        idx = f"{at} + k" if at else "k"
        val = _c(problem, sp, slot.init, BETA=sp.const("beta"))
        uses_p |= lp.BETA in slot.init.free_symbols
        init.append(f"  for (k = 0; k < {size}; ++k) {{\n    z[{idx}] = bad ? NAN : {val};\n  }}")
        where = (f"z[{at + ' + ' if at else ''}j - 1], j = 1..{macro_prefix(n)}_N" if slot.size == "N"
                 else f"z[{at + ' + ' if at else ''}0..{size}-1]" if slot.size == "tri"
                 else f"z[{at + ' + ' if at else ''}0..{macro_prefix(n)}_M-1]")
        state_doc.append(" *   " + "\n *     ".join(textwrap.wrap(f"{where}:  {slot.doc}", 76)))
    init_body = ("\n".join(init) if init else "  (void)bad;\n  (void)z;")
    if not state_doc:
        state_doc.append(f" *   (none: this law is stateless, {macro_prefix(n)}_LAW_STATE is 0)")
    if prog.edge_gains:
        decl, body = _edge_gains_decl_body(problem, sp)
        voids = []
    else:
        zo = _z_offset(problem)
        vel = (f"&z[{zo}]" if zo else "z") if ext else "v"
        out_u = _dz(problem)
        if ext:    # NAME_control_gains of the internal velocity: the agent with v = z_i
            body = [f"  za.v = {vel};",
                    f"  {n}_control_gains({sp.PA}&za, nb, alpha, beta, {out_u});",
                    _applied_is_z(problem)]
            decl = [f"  {n}_agent za = *ag;", "  int k;"]
        else:
            body = [f"  {n}_control_gains({sp.PA}ag, nb, alpha, beta, {out_u});"]
            decl = []
        voids = [] if prog.state else ["  (void)z;", "  (void)dz;"]
    kdoc = (f"dz = {cite('uswarm')} at (x_i, z_i) (NAME_control_gains of the internal "
            "velocity), u_i = z_i" if ext else "u_i as NAME_control_gains")
    if prog.edge_gains:
        kdoc += (f", with the per-edge gains beta_ij = z[{off} + nb->ids[k] - 1] in place of "
                 f"beta in the k-th sign term, and dz[{off} + nb->ids[k] - 1] = "
                 f"{sp_sstr(prog.edge_rate)} with l1_a = ||a_k||_1 (a_k the k-th sign "
                 f"argument, {'rel_v row k' if prog.edge_arg == 'rel_v' else 'dV_ij/dx_i'}"
                 f"; symmetric in i, j, so both ends keep equal copies of beta_ij); the "
                 f"other slots of dz are 0")
    kdoc = "\n *   ".join(textwrap.wrap(kdoc.replace("NAME", n), 78))
    nb_doc = ("ids: agent index j (1..N) of row k, selects beta_ij (NULL or out of "
              "range: NaN)" if prog.edge_gains else "ids as there")
    if ext:
        nb_doc += "; rel_v: z_i - z_j of the internal velocities (= u_i - u_j)"
    init_locals = "  int k;\n" if prog.state else ""
    void_p = "\n  (void)p;" if sp.runtime and not uses_p else ""
    control_law = (est_functions(problem, sp, lambda e, **kw: _c(problem, sp, e, **kw))
                   if prog.estimator is not None else None)
    return f"""
/*
 * {n}_state_init: the initial law state z_i of agent i ({macro_prefix(n)}_LAW_STATE {r}s):
{chr(10).join(state_doc)}
 *   i  agent index 1..{macro_prefix(n)}_N (outside: z is NaN)
 *   x  [M] x_i(0) (unused by the shipped blocks)
 */
void {n}_state_init({sp.P}int i, const {r} *x, {r} *z)
{{
  int bad = i < 1 || i > {macro_prefix(n)}_N;
{init_locals}  (void)x;{void_p}
{init_body}
}}
""" + (control_law or f"""
/*
 * {n}_control_law: the law [{law.label}] in continuous time, u_i and dz_i/dt:
 *   {kdoc}
 *   ag     the agent (i, t, x as {n}_control_gains; v: double integrator v_i,
 *          single integrator unused, may be NULL)
 *   z      [{macro_prefix(n)}_LAW_STATE] the agent's law state ({n}_state_init; unused if 0)
 *   nb     the neighbour rows as {n}_control_gains;
 *          {nb_doc}
 *   alpha, beta   as {n}_control_gains
 *   u      [M] output: the applied input u_i
 *   dz     [{macro_prefix(n)}_LAW_STATE] output: dz_i/dt (unused if {macro_prefix(n)}_LAW_STATE is 0)
 * Allocation-free: the state lives in the caller's z (no static data).
 */
void {n}_control_law({sp.P}{sp.AG_Z}, {r} alpha, {r} beta,
    {r} *u, {r} *dz)
{{
{chr(10).join(decl + voids + body)}
}}
""")


def law_decls(problem, sp: Spelling) -> str:
    law, n = problem.law, problem.name
    r = sp.real.ctype
    if law.is_default:
        return ""
    prog = _program(problem)
    text = ("the law in continuous time: the applied input u_i and the state derivative "
            "dz_i/dt from the agent's state z_i"
            + ("" if prog.state else f" (z, dz unused: {macro_prefix(n)}_LAW_STATE is 0)")
            + "; nb->ids[k] = agent index j (1..N) of the k-th neighbour row"
            + (f" (selects the edge gain beta_ij = z[{macro_prefix(n)}_BETA_OFFSET + j - 1])"
               if prog.edge_gains else " (selects d_ij)" if sp.runtime else
               " (unused by this law, may be NULL)")
            + f"; the other arguments as {n}_control_gains"
            + (" (rel_v = z_i - z_j, the internal velocities)" if prog.internal_velocity
               else ""))
    decl_doc = "\n * ".join(textwrap.wrap(text, 82))
    return est_decls(problem, sp) + f"""
/* --- law [{law.label}] (shared C; symbolic.law) --- */

/* initial law state z_i of agent i: {macro_prefix(n)}_LAW_STATE {r}s (see {n}.c) */
void {n}_state_init({sp.P}int i, const {r} *x, {r} *z);

/* {decl_doc} */
void {n}_control_law({sp.P}{sp.AG_Z}, {r} alpha, {r} beta,
    {r} *u, {r} *dz);
"""
