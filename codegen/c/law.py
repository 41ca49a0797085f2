"""The law blocks of the shared C control layer (symbolic.law): the template fields
that turn the paper's control layer into the spec's law.

Every field is empty (or the paper's exact text) for the default law, so the
generated C of a spec without ``[law]`` is byte-identical to before.  For another law:

* sign placement ``pairwise`` (single): sigma = sum_j sgn(dV_ij/dx_i) in
  ``NAME_control_gains`` instead of sgn(sum_j dV_ij/dx_i) (Eq. usingleswarm);
* smoothing (a ``boundary-*`` block of symbolic.law.blocks): every sgn of the law is
  ``NAME_smooth`` = σ(a/eps), σ printed from the block's SymPy expression;
* ``weighted``: the swarm terms handed to ``NAME_control_assemble`` are premultiplied by
  A_i^{-1} (A_i = ``NAME_hessian``, constant for this law; LDL^T solve in the layer), so
  assemble gives u_i = phi_i + A_i^{-1}(swarm terms) (the sum is linear);
* ``extension`` (single): the double-integrator control layer (Eq. uswarm) runs on the
  internal velocity z_i; ``NAME_control_law`` returns u_i = z_i and dz_i/dt;
* ``adaptive``: per-edge gains beta_ij, z_i[NAME_BETA_OFFSET + j - 1] (one slot per
  agent j; the neighbours are named by ``nb`` in NAME_control_law), dbeta_ij/dt =
  gamma * (l1 norm of edge (i, j)'s sign argument), symmetric in (i, j).

``NAME_control_law`` / ``NAME_state_init`` and ``NAME_LAW_STATE`` exist for every
non-default law (stateless laws: ``NAME_LAW_STATE`` 0, z and dz unused).
"""

from __future__ import annotations

import textwrap

from .literals import DOUBLE, Scalar
from .params import Spelling


def law_defines(problem, real: Scalar = DOUBLE) -> list[tuple[str, str, str]]:
    """Extra ``#define`` rows of a non-default law (constants in the type ``real``)."""
    law = problem.law
    if law.is_default:
        return []
    rows = [("LAW_STATE", str(law.state_dim(problem.m, problem.N)),
             f"{real.ctype}s of per-agent law state z_i (0: stateless law)")]
    if law.adaptive:
        rows.append(("BETA_OFFSET", str(law.beta_offset(problem.m)),
                     "z_i[BETA_OFFSET + j - 1] = beta_ij, the gain of edge (i, j)"))
    if law.epsilon is not None:
        rows.append(("EPSILON", real.literal(law.epsilon), "boundary-layer width epsilon"))
    if law.gamma is not None:
        rows.append(("GAMMA", real.literal(law.gamma), "adaptation rate gamma of beta_ij"))
    return rows


def _sign_fn(problem) -> str:
    return f"{problem.name}_smooth" if problem.law.smoothing else f"{problem.name}_sgn"


def law_text(problem) -> str:
    """A one-paragraph description of the law (header and docs)."""
    law = problem.law
    if law.is_default:
        return ""
    parts = []
    if law.placement == "pairwise":
        parts.append("sign placement pairwise: -beta sum_j sgn(dV_ij/dx_i) in place of "
                     "-beta sgn(sum_j dV_ij/dx_i)")
    if law.placement == "extension":
        parts.append("dynamic extension: the agent keeps an internal velocity z_i, applies "
                     "u_i = z_i and integrates dz_i/dt = Eq. (uswarm) (with the "
                     "double-integrator phi_i); rel_v rows are z_i - z_j, the differences of "
                     "the applied inputs u_i - u_j")
    if law.smoothing_block is not None:
        parts.append(f"boundary layer: sgn(a) -> {law.smoothing_block.formula}, "
                     f"epsilon = {law.epsilon!r}")
    if law.adaptive:
        parts.append(f"adaptive per-edge gains beta_ij = beta_ji (z_i[BETA_OFFSET + j - 1]) "
                     f"in place of beta in the sign term of edge (i, j), dbeta_ij/dt = gamma * "
                     f"(l1 norm of that term's argument, symmetric in i, j), gamma = "
                     f"{law.gamma!r}, beta_ij(0) = gains.beta")
    if law.weighted:
        parts.append("weighted: u_i = phi_i + A_i^{-1} (swarm terms), A_i the constant "
                     "Hessian of f_i")
    return f"Law [{law.label}]: " + "; ".join(parts) + "."


def _helpers(problem, sp: Spelling) -> str:
    law, n, M = problem.law, problem.name, f"{problem.name}_M"
    out = []
    eps = "eps" if sp.runtime else f"{n}_EPSILON"
    r, fs = sp.real.ctype, sp.real.suffix
    arg = f"{r} a, {r} eps" if sp.runtime else f"{r} a"
    block = law.smoothing_block
    if block is not None:
        out.append(_smooth_helper(problem, block, sp))
    if law.weighted:
        out.append(f"""/*
 * {n}_ldl_factor: in place LDL^T factorisation of the SPD matrix A (M x M, row-major):
 * afterwards A[r*M + c] (c < r) holds L and A[r*M + r] holds D (law weighted).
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
 * {n}_ldl_solve: b <- A^{{-1}} b with the factors F of {n}_ldl_factor (law weighted).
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
    from .printer import TvswarmC99Printer
    from symbolic.law.blocks import Y
    n, r, fs = problem.name, sp.real.ctype, sp.real.suffix
    eps = "eps" if sp.runtime else f"{n}_EPSILON"
    arg = f"{r} a, {r} eps" if sp.runtime else f"{r} a"
    body = TvswarmC99Printer({Y: "q"}, real=sp.real).expr(block.sigma)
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
    n, M, f = problem.name, f"{problem.name}_M", _sign_fn(problem)
    e = sp.eps_arg
    fs = sp.real.suffix
    if problem.law.placement == "pairwise":
        return f"""  for (k = 0; k < {M}; ++k) {{
    sigma[k] = 0.0{fs};
  }}
  for (j = 0; j < n; ++j, row += {M}) {{
    {sp.potgrad("row", "initial[j]", "g", "j")}
    for (k = 0; k < {M}; ++k) {{
      sigma[k] += {f}(g[k]{e});
    }}
  }}"""
    return f"""  for (k = 0; k < {M}; ++k) {{
    sigma[k] = {f}(s[k]{e});
  }}"""


def _weight(problem, dbl: bool, sp: Spelling) -> str:
    if not problem.law.weighted:
        return ""
    n = problem.name
    solves = "".join(f"\n  {n}_ldl_solve(A, {a});" for a in (("s", "w", "sigma") if dbl
                                                             else ("s", "sigma")))
    return (f"\n  {n}_hessian({sp.PA}i, t, x, A);   /* A_i, constant (law weighted) */"
            f"\n  {n}_ldl_factor(A);{solves}")


def law_fields(problem, sp: Spelling) -> dict[str, str]:
    """The law fields of the shared templates (module docstring), in the C type
    ``sp.real``."""
    law, n, M = problem.law, problem.name, f"{problem.name}_M"
    r = sp.real.ctype
    dbl = problem.kernel_dynamics == "double"
    locals_ = ""
    if law.placement == "pairwise":
        locals_ += f"\n  {r} g[{M}];\n  const {r} *row = rel_x;\n  int j;"
    if law.weighted:
        locals_ += f"\n  {r} A[{M} * {M}];"
    fields = {
        "law_helpers": _helpers(problem, sp),
        "gains_locals": locals_,
        "gains_sigma": _gains_sigma(problem, sp),
        "sign_fn": _sign_fn(problem),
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


def _adaptive_decl_body(problem, sp: Spelling) -> tuple[list[str], list[str]]:
    """Locals and statements of NAME_control_law for law adaptive (symbolic.law): the
    per-edge gains beta_ij = z[OFF + j - 1] weight the per-edge sign terms, assembled by
    NAME_control_assemble with beta = 1 and sigma = sum_j beta_ij sgn(a_ij), and
    dz[OFF + j - 1] = gamma ||a_ij||_1 (a_ij = v_i - v_j, or dV_ij/dx_i for pairwise)."""
    law, n, M = problem.law, problem.name, f"{problem.name}_M"
    r, fs = sp.real.ctype, sp.real.suffix
    ext = law.placement == "extension"
    dbl = problem.kernel_dynamics == "double"
    off = f"{n}_BETA_OFFSET"
    f = _sign_fn(problem)
    decl = [f"  {r} s[{M}];"] + ([f"  {r} w[{M}];"] if dbl else []) + \
        [f"  {r} sigma[{M}];", f"  {r} phi[{M}];"] + \
        ([] if dbl else [f"  {r} g[{M}];"]) + \
        ([f"  {r} A[{M} * {M}];"] if law.weighted else []) + \
        ["  int j, k;", "  (void)beta;   /* the gains are beta_ij of z */"] + \
        (["  (void)v;"] if ext else [])
    arg = (f"    const {r} *a = &rel_v[j * {M}];" if dbl else
           f"    const {r} *a = g;\n    "
           f"{sp.potgrad(f'&rel_x[j * {M}]', 'initial[j]', 'g', 'j', nbr='nb')}")
    body = [f"""  {n}_control_sums({sp.PA}{sp.IA}n, {sp.nbr_arg("nb")}rel_x, rel_v, initial, s, {"w" if dbl else "0"});
  for (k = 0; k < {M}; ++k) {{
    sigma[k] = 0.0{fs};
  }}
  for (j = 0; j < {n}_N; ++j) {{
    dz[{off} + j] = 0.0{fs};
  }}
  for (j = 0; j < n; ++j) {{
    int q = nb != 0 ? nb[j] - 1 : -1;
    {r} b = q >= 0 && q < {n}_N ? z[{off} + q] : NAN;
    {r} rate = 0.0{fs};
{arg}
    for (k = 0; k < {M}; ++k) {{
      sigma[k] += b * {f}(a[k]{sp.eps_arg});
      rate += fabs{fs}(a[k]);
    }}
    if (q >= 0 && q < {n}_N) {{
      dz[{off} + q] = {sp.const('gamma')} * rate;
    }}
  }}
  {n}_phi({sp.PA}i, t, x, {"z" if ext else "v"}, phi);{_weight(problem, dbl, sp)}
  {n}_control_assemble(s, {"w" if dbl else "0"}, sigma, phi, alpha, 1.0{fs}, {"dz" if ext else "u"});"""]
    if ext:
        body.append(f"  for (k = 0; k < {M}; ++k) {{\n    u[k] = z[k];\n  }}")
    return decl, body


def law_functions(problem, sp: Spelling) -> str:
    """NAME_state_init and NAME_control_law (empty for the default law)."""
    law, n, M = problem.law, problem.name, f"{problem.name}_M"
    r, fs = sp.real.ctype, sp.real.suffix
    if law.is_default:
        return ""
    ext = law.placement == "extension"
    off = f"{n}_BETA_OFFSET"
    init = []
    if ext:
        init.append(f"  for (k = 0; k < {M}; ++k) {{\n    z[k] = bad ? NAN : 0.0{fs};\n  }}")
    if law.adaptive:
        init.append(f"  for (k = 0; k < {n}_N; ++k) {{\n    z[{off} + k] = bad ? NAN : {sp.const('beta')};\n  }}")
    init_body = ("\n".join(init) if init else "  (void)bad;\n  (void)z;")
    state_doc = []
    if ext:
        state_doc.append(f" *   z[0..{n}_M-1]  internal velocity z_i (initially 0)")
    if law.adaptive:
        state_doc.append(f" *   z[{off} + j - 1]  beta_ij, j = 1..{n}_N: the gain of edge (i, j), "
                         f"initially {n}_BETA\n *     (= gains.beta); the own slot j = i is unused")
    if not state_doc:
        state_doc.append(f" *   (none: this law is stateless, {n}_LAW_STATE is 0)")
    if law.adaptive:
        decl, body = _adaptive_decl_body(problem, sp)
        voids = []
    else:
        vel = "z" if ext else "v"
        out_u = "dz" if ext else "u"
        body = [f"  {n}_control_gains({sp.PA}i, t, x, {vel}, n, {sp.nbr_arg('nb')}rel_x, rel_v, "
                f"initial, alpha, beta, {out_u});" if sp.runtime else
                f"  {n}_control_gains(i, t, x, {vel}, n, rel_x, rel_v, initial, alpha, beta, {out_u});"]
        if ext:
            body.append(f"  for (k = 0; k < {M}; ++k) {{\n    u[k] = z[k];\n  }}")
        decl = ["  int k;"] if ext else []
        voids = ([] if sp.runtime else ["  (void)nb;"]) + ([] if law.stateful else ["  (void)z;", "  (void)dz;"]) + \
            (["  (void)v;"] if ext else [])
    kdoc = ("dz[0..M-1] = Eq. (uswarm) at (x_i, z_i) (NAME_control_gains of the internal "
            "velocity), u_i = z_i" if ext else "u_i as NAME_control_gains")
    if law.adaptive:
        kdoc += (f", with the per-edge gains beta_ij = z[{off} + nb[k] - 1] in place of beta "
                 f"in the k-th sign term, and dz[{off} + nb[k] - 1] = gamma * ||a_k||_1 (a_k "
                 f"the k-th sign argument, {'rel_v row k' if problem.kernel_dynamics == 'double' else 'dV_ij/dx_i'}"
                 f"; symmetric in i, j, so both ends keep equal copies of beta_ij); the "
                 f"other slots of dz are 0")
    kdoc = "\n *   ".join(textwrap.wrap(kdoc.replace("NAME", n), 78))
    nb_doc = ("[n] agent index j (1..N) of the k-th neighbour: selects beta_ij (NULL or "
              "out of range: NaN)" if law.adaptive else "[n] agent index j of the k-th "
              "neighbour (unused by this law; may be NULL)")
    return f"""
/*
 * {n}_state_init: the initial law state z_i of agent i ({n}_LAW_STATE {r}s):
{chr(10).join(state_doc)}
 *   i  agent index 1..{n}_N (outside: z is NaN)
 *   x  [M] x_i(0) (unused by the shipped blocks)
 */
void {n}_state_init({sp.P}int i, const {r} *x, {r} *z)
{{
  int bad = i < 1 || i > {n}_N;
{"  int k;" + chr(10) if ext or law.adaptive else ""}  (void)x;{chr(10) + "  (void)p;" if sp.runtime and not law.adaptive else ""}
{init_body}
}}

/*
 * {n}_control_law: the law [{law.label}] in continuous time, u_i and dz_i/dt:
 *   {kdoc}
 *   i, t, x, n, rel_x, initial, alpha, beta   as {n}_control_gains
 *   v      double integrator: v_i; single integrator: unused (may be NULL)
 *   z      [{n}_LAW_STATE] the agent's law state ({n}_state_init; unused if 0)
 *   rel_v  [n*M] v_i - v_j{" of the internal velocities z (= u_i - u_j)" if ext else ""}
 *   nb     {nb_doc}
 *   u      [M] output: the applied input u_i
 *   dz     [{n}_LAW_STATE] output: dz_i/dt (unused if {n}_LAW_STATE is 0)
 * Allocation-free: the state lives in the caller's z (no static data).
 */
void {n}_control_law({sp.P}int i, {r} t, const {r} *x, const {r} *v, const {r} *z,
    int n, const {r} *rel_x, const {r} *rel_v, const int *initial, const int *nb,
    {r} alpha, {r} beta, {r} *u, {r} *dz)
{{
{chr(10).join(decl + voids + body)}
}}
"""


def law_decls(problem, sp: Spelling) -> str:
    law, n = problem.law, problem.name
    r = sp.real.ctype
    if law.is_default:
        return ""
    return f"""
/* --- law [{law.label}] (shared C; symbolic.law) --- */

/* initial law state z_i of agent i: {n}_LAW_STATE {r}s (see {n}.c) */
void {n}_state_init({sp.P}int i, const {r} *x, {r} *z);

/* the law in continuous time: the applied input u_i and the state derivative dz_i/dt
 * from the agent's state z_i (z, dz unused when {n}_LAW_STATE is 0); nb[k] = agent
 * index j (1..N) of the k-th neighbour row (law adaptive: selects the edge gain
 * beta_ij = z[{n}_BETA_OFFSET + j - 1]; other laws: unused, may be NULL); the other
 * arguments as {n}_control_gains (single with extension: rel_v = z_i - z_j) */
void {n}_control_law({sp.P}int i, {r} t, const {r} *x, const {r} *v, const {r} *z,
    int n, const {r} *rel_x, const {r} *rel_v, const int *initial, const int *nb,
    {r} alpha, {r} beta, {r} *u, {r} *dz);
"""
