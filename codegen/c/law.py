"""The law blocks of the shared C control layer (symbolic.law): the template fields
that turn the paper's control layer into the spec's law.

Every field is empty (or the paper's exact text) for the default law, so the
generated C of a spec without ``[law]`` is byte-identical to before.  For another law:

* sign placement ``pairwise`` (single): sigma = sum_j sgn(dV_ij/dx_i) in
  ``NAME_control_gains`` instead of sgn(sum_j dV_ij/dx_i) (Eq. usingleswarm);
* smoothing ``boundary-sat`` / ``boundary-tanh``: every sgn of the law is
  ``NAME_smooth`` = sat(a/eps) or tanh(a/eps);
* ``weighted``: the swarm terms handed to ``NAME_control_assemble`` are premultiplied by
  A_i^{-1} (A_i = ``NAME_hessian``, constant for this law; LDL^T solve in the layer), so
  assemble gives u_i = phi_i + A_i^{-1}(swarm terms) (the sum is linear);
* ``extension`` (single): the double-integrator control layer (Eq. uswarm) runs on the
  internal velocity z_i; ``NAME_control_law`` returns u_i = z_i and dz_i/dt;
* ``adaptive``: beta_i is the last entry of z_i, dbeta_i/dt = gamma * (l1 norm of the
  sign arguments).

``NAME_control_law`` / ``NAME_state_init`` and ``NAME_LAW_STATE`` exist for every
non-default law (stateless laws: ``NAME_LAW_STATE`` 0, z and dz unused).
"""

from __future__ import annotations

import textwrap

from .literals import double_literal


def law_defines(problem) -> list[tuple[str, str, str]]:
    """Extra ``#define`` rows of a non-default law."""
    law = problem.law
    if law.is_default:
        return []
    rows = [("LAW_STATE", str(law.state_dim(problem.m)),
             "doubles of per-agent law state z_i (0: stateless law)")]
    if law.epsilon is not None:
        rows.append(("EPSILON", double_literal(law.epsilon), "boundary-layer width epsilon"))
    if law.gamma is not None:
        rows.append(("GAMMA", double_literal(law.gamma), "adaptation rate gamma of beta_i"))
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
    if law.smoothing == "sat":
        parts.append(f"boundary layer: sgn(a) -> sat(a/epsilon), epsilon = {law.epsilon!r}")
    if law.smoothing == "tanh":
        parts.append(f"boundary layer: sgn(a) -> tanh(a/epsilon), epsilon = {law.epsilon!r}")
    if law.adaptive:
        parts.append(f"adaptive beta_i (last entry of z_i), dbeta_i/dt = gamma * (l1 norm of "
                     f"the sign arguments), gamma = {law.gamma!r}, beta_i(0) = gains.beta")
    if law.weighted:
        parts.append("weighted: u_i = phi_i + A_i^{-1} (swarm terms), A_i the constant "
                     "Hessian of f_i")
    return f"Law [{law.label}]: " + "; ".join(parts) + "."


def _helpers(problem) -> str:
    law, n, M = problem.law, problem.name, f"{problem.name}_M"
    out = []
    if law.smoothing == "sat":
        out.append(f"""/*
 * {n}_smooth: sat(a / {n}_EPSILON) = clip(a / epsilon, -1, 1), the boundary layer
 * that replaces sgn (law boundary-sat); NaN gives 0, as sgn(NaN).
 * Total ops: 3
 */
static double {n}_smooth(double a)
{{
  double q = a / {n}_EPSILON;
  return fabs(q) < 1.0 ? q : {n}_sgn(q);
}}""")
    if law.smoothing == "tanh":
        out.append(f"""/*
 * {n}_smooth: tanh(a / {n}_EPSILON), the boundary layer that replaces sgn
 * (law boundary-tanh); NaN gives 0, as sgn(NaN).
 * Total ops: 3
 */
static double {n}_smooth(double a)
{{
  double q = a / {n}_EPSILON;
  return q == q ? tanh(q) : {n}_sgn(q);
}}""")
    if law.weighted:
        out.append(f"""/*
 * {n}_ldl_factor: in place LDL^T factorisation of the SPD matrix A (M x M, row-major):
 * afterwards A[r*M + c] (c < r) holds L and A[r*M + r] holds D (law weighted).
 */
static void {n}_ldl_factor(double *A)
{{
  int r, c, k;
  for (c = 0; c < {M}; ++c) {{
    double d = A[c * {M} + c];
    for (k = 0; k < c; ++k) {{
      d -= A[c * {M} + k] * A[c * {M} + k] * A[k * {M} + k];
    }}
    A[c * {M} + c] = d;
    for (r = c + 1; r < {M}; ++r) {{
      double e = A[r * {M} + c];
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
static void {n}_ldl_solve(const double *F, double *b)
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


def _gains_sigma(problem) -> str:
    """The sign term of the single-integrator NAME_control_gains."""
    n, M, f = problem.name, f"{problem.name}_M", _sign_fn(problem)
    if problem.law.placement == "pairwise":
        return f"""  for (k = 0; k < {M}; ++k) {{
    sigma[k] = 0.0;
  }}
  for (j = 0; j < n; ++j, row += {M}) {{
    {n}_potential_grad(row, initial[j], g);
    for (k = 0; k < {M}; ++k) {{
      sigma[k] += {f}(g[k]);
    }}
  }}"""
    return f"""  for (k = 0; k < {M}; ++k) {{
    sigma[k] = {f}(s[k]);
  }}"""


def _weight(problem, dbl: bool) -> str:
    if not problem.law.weighted:
        return ""
    n = problem.name
    solves = "".join(f"\n  {n}_ldl_solve(A, {a});" for a in (("s", "w", "sigma") if dbl
                                                             else ("s", "sigma")))
    return (f"\n  {n}_hessian(i, t, x, A);   /* A_i, constant (law weighted) */"
            f"\n  {n}_ldl_factor(A);{solves}")


def law_fields(problem) -> dict[str, str]:
    """The law fields of the shared templates (module docstring)."""
    law, n, M = problem.law, problem.name, f"{problem.name}_M"
    dbl = problem.kernel_dynamics == "double"
    locals_ = ""
    if law.placement == "pairwise":
        locals_ += f"\n  double g[{M}];\n  const double *row = rel_x;\n  int j;"
    if law.weighted:
        locals_ += f"\n  double A[{M} * {M}];"
    fields = {
        "law_helpers": _helpers(problem),
        "gains_locals": locals_,
        "gains_sigma": _gains_sigma(problem),
        "sign_fn": _sign_fn(problem),
        "gains_weight": _weight(problem, dbl),
        "law_functions": law_functions(problem),
        "law_decls": law_decls(problem),
        "law_doc": ("\n *\n * " + "\n * ".join(textwrap.wrap(law_text(problem), 80))
                    if not law.is_default else ""),
    }
    if law.is_default:
        fields["gains_law_doc"] = ""
    else:
        fields["gains_law_doc"] = "\n * " + "\n *   ".join(textwrap.wrap(law_text(problem), 78))
    return fields


def _rate(problem) -> str:
    """C statements adding agent i's adaptation rate (l1 norm of its sign arguments)
    to ``rate``."""
    n, M = problem.name, f"{problem.name}_M"
    if problem.kernel_dynamics == "double":
        return f"""  for (j = 0; j < n; ++j) {{
    for (k = 0; k < {M}; ++k) {{
      rate += fabs(rel_v[j * {M} + k]);
    }}
  }}"""
    if problem.law.placement == "pairwise":
        return f"""  for (j = 0; j < n; ++j) {{
    {n}_potential_grad(&rel_x[j * {M}], initial[j], g);
    for (k = 0; k < {M}; ++k) {{
      rate += fabs(g[k]);
    }}
  }}"""
    return f"""  {n}_control_sums(n, rel_x, rel_v, initial, g, 0);
  for (k = 0; k < {M}; ++k) {{
    rate += fabs(g[k]);
  }}"""


def law_functions(problem) -> str:
    """NAME_state_init and NAME_control_law (empty for the default law)."""
    law, n, M = problem.law, problem.name, f"{problem.name}_M"
    if law.is_default:
        return ""
    ext = law.placement == "extension"
    Z = law.state_dim(problem.m)
    zb = Z - 1
    init = []
    if ext:
        init.append(f"  for (k = 0; k < {M}; ++k) {{\n    z[k] = bad ? NAN : 0.0;\n  }}")
    if law.adaptive:
        init.append(f"  z[{zb}] = bad ? NAN : {n}_BETA;")
    init_body = ("\n".join(init) if init else "  (void)bad;\n  (void)z;")
    state_doc = []
    if ext:
        state_doc.append(f" *   z[0..{n}_M-1]  internal velocity z_i (initially 0)")
    if law.adaptive:
        state_doc.append(f" *   z[{zb}]  beta_i (initially {n}_BETA = gains.beta)")
    if not state_doc:
        state_doc.append(" *   (none: this law is stateless, NAME_LAW_STATE is 0)".replace("NAME", n))
    beta = f"z[{zb}]" if law.adaptive else "beta"
    vel = "z" if ext else "v"
    out_u = "dz" if ext else "u"
    body = [f"  {n}_control_gains(i, t, x, {vel}, n, rel_x, rel_v, initial, alpha, {beta}, {out_u});"]
    if ext:
        body.append(f"  for (k = 0; k < {M}; ++k) {{\n    u[k] = z[k];\n  }}")
    decl = []
    if law.adaptive:
        decl = [f"  double g[{M}];", "  double rate = 0.0;"]
        if problem.kernel_dynamics == "double" or law.placement == "pairwise":
            decl.append("  int j;")
        body.append(_rate(problem))
        body.append(f"  dz[{zb}] = {n}_GAMMA * rate;")
    if ext or law.adaptive:
        decl.append("  int k;")
    voids = []
    if not law.stateful:
        voids = ["  (void)z;", "  (void)dz;"]
    if ext:
        voids.append("  (void)v;")
    if law.adaptive:
        voids.append("  (void)beta;")
    if law.adaptive and problem.kernel_dynamics == "double":
        voids.append("  (void)g;")
    kdoc = ("dz[0..M-1] = Eq. (uswarm) at (x_i, z_i) (NAME_control_gains of the internal "
            "velocity), u_i = z_i" if ext else "u_i as NAME_control_gains")
    if law.adaptive:
        kdoc += f", beta_i = z[{zb}] in place of beta, dz[{zb}] = gamma * (l1 norm of the sign arguments)"
    kdoc = "\n *   ".join(textwrap.wrap(kdoc.replace("NAME", n), 78))
    return f"""
/*
 * {n}_state_init: the initial law state z_i of agent i ({n}_LAW_STATE doubles):
{chr(10).join(state_doc)}
 *   i  agent index 1..{n}_N (outside: z is NaN)
 *   x  [M] x_i(0) (unused by the shipped blocks)
 */
void {n}_state_init(int i, const double *x, double *z)
{{
  int bad = i < 1 || i > {n}_N;
{"  int k;" + chr(10) if ext else ""}  (void)x;
{init_body}
}}

/*
 * {n}_control_law: the law [{law.label}] in continuous time, u_i and dz_i/dt:
 *   {kdoc}
 *   i, t, x, n, rel_x, initial, alpha, beta   as {n}_control_gains
 *   v      double integrator: v_i; single integrator: unused (may be NULL)
 *   z      [{n}_LAW_STATE] the agent's law state ({n}_state_init; unused if 0)
 *   rel_v  [n*M] v_i - v_j{" of the internal velocities z (= u_i - u_j)" if ext else ""}
 *   u      [M] output: the applied input u_i
 *   dz     [{n}_LAW_STATE] output: dz_i/dt (unused if {n}_LAW_STATE is 0)
 */
void {n}_control_law(int i, double t, const double *x, const double *v, const double *z,
    int n, const double *rel_x, const double *rel_v, const int *initial, double alpha,
    double beta, double *u, double *dz)
{{
{chr(10).join(decl + voids + body)}
}}
"""


def law_decls(problem) -> str:
    law, n = problem.law, problem.name
    if law.is_default:
        return ""
    return f"""
/* --- law [{law.label}] (shared C; symbolic.law) --- */

/* initial law state z_i of agent i: {n}_LAW_STATE doubles (see {n}.c) */
void {n}_state_init(int i, const double *x, double *z);

/* the law in continuous time: the applied input u_i and the state derivative dz_i/dt
 * from the agent's state z_i (z, dz unused when {n}_LAW_STATE is 0); the other
 * arguments as {n}_control_gains (single with extension: rel_v = z_i - z_j) */
void {n}_control_law(int i, double t, const double *x, const double *v, const double *z,
    int n, const double *rel_x, const double *rel_v, const int *initial, double alpha,
    double beta, double *u, double *dz);
"""
