"""The estimator laws (symbolic.law.program.Estimator) in the shared C control layer:
``NAME_estimate`` (the agent's estimate ŷ_i = ζ_i + r_i, which the agent sends to its
neighbours) and ``NAME_control_law`` (u_i = swarm_i + φ̂_i, φ̂_i = −Ĥ_i⁻¹ p̂_i, and
dζ_i/dt = Σ_j rate(ŷ_i − ŷ_j)), printed from the LawProgram: the rate with the kernels'
printer (the sign placeholder as ``NAME_sgn`` or ``NAME_smooth``), the swarm terms by
``NAME_control_assemble``.  The estimate's layout is the law state's (the slots
est_centre, est_hessian, est_drive of symbolic.law.estimator, in that order).
"""

from __future__ import annotations

from sympy import sstr

from .params import Spelling, macro_prefix


def est_defines(problem, real) -> list[tuple[str, str, str]]:
    """The ``#define`` rows of an estimator law (none for other laws)."""
    est = problem.law.program(problem.dynamics).estimator
    if est is None:
        return []
    m = problem.m
    h0, p0 = est.offsets(m)
    rows = [("EST_DIM", str(est.dim(m)), f"{real.ctype}s of an estimate yhat_i "
             "(NAME_estimate; the neighbours' rows of nb->est)".replace("NAME", problem.name))]
    if est.centre:
        rows.append(("EST_CENTRE", "0", "yhat_i[EST_CENTRE + k]: the centre estimate chat_i"))
    rows += [("EST_HESSIAN", str(h0), "yhat_i[EST_HESSIAN + ...]: the averaged Hessian's "
              "upper triangle, row by row"),
             ("EST_DRIVE", str(p0), "yhat_i[EST_DRIVE + k]: the averaged p_j = tau grad f_j "
              "+ d/dt grad f_j")]
    return rows


def est_functions(problem, sp: Spelling, c) -> str:
    """``NAME_estimate`` and ``NAME_control_law`` of an estimator law; ``c`` prints a
    LawProgram expression (codegen.c.law._c)."""
    prog = problem.law.program(problem.dynamics)
    est = prog.estimator
    n, r = problem.name, sp.real.ctype
    zero = sp.real.literal(0)
    U = macro_prefix(n)
    M, Q = f"{U}_M", f"{U}_EST_DIM"
    h0, p0 = est.offsets(problem.m)
    rate = c(est.rate, E="e", BETA="beta")
    at = "c" if est.centre else "ag->x"
    centre = (f"""  for (k = 0; k < {M}; ++k) {{
    c[k] = z[{U}_EST_CENTRE + k] + ag->x[k];
    yhat[{U}_EST_CENTRE + k] = c[k];
  }}
""" if est.centre else "")
    c_decl = f"  {r} c[{M}];\n" if est.centre else ""
    if est.velocity:       # double integrator: q_i of the derivation (NAME_drive) at (x, v)
        signal = f"  {n}_drive({sp.PA}ag->i, ag->t, {at}, ag->v, phi);"
        drive = f"""  for (r = 0; r < {M}; ++r) {{
    yhat[{U}_EST_DRIVE + r] = z[{U}_EST_DRIVE + r] + phi[r];
  }}"""
        what = "q_i = (dH_i/dt) v + d/dt(d grad f_i/dt) + 2 d grad f_i/dt + grad f_i (NAME_drive)"
    else:                  # single integrator: p_i = -H_i phi_i
        signal = f"  {n}_phi({sp.PA}ag->i, ag->t, {at}, 0, phi);"
        drive = f"""  for (r = 0; r < {M}; ++r) {{
    {r} a = {zero};
    for (k = 0; k < {M}; ++k) {{
      a -= H[r * {M} + k] * phi[k];
    }}
    yhat[{U}_EST_DRIVE + r] = z[{U}_EST_DRIVE + r] + a;
  }}"""
        what = "p_i = tau grad f_i + d/dt grad f_i = -H_i phi_i"
    what = what.replace("NAME", n)
    return f"""
/*
 * {n}_estimate: agent i's estimate yhat_i = zeta_i + r_i ({Q} {r}s), which it
 * sends to its neighbours (their nb->est rows):
 *   {"chat_i = z[EST_CENTRE..] + x_i, the centre estimate; " if est.centre else ""}the upper triangle of
 *   H_i and {what} at {"chat_i" if est.centre else "x_i"}, each plus its
 *   estimator state z[EST_HESSIAN..], z[EST_DRIVE..]
 *   ag    the agent (i, t, x{", v" if est.velocity else "; v unused, may be NULL"})
 *   z     [{U}_LAW_STATE] the law state zeta_i ({n}_state_init: 0)
 *   yhat  [{Q}] output
 */
void {n}_estimate({sp.P}const {n}_agent *ag, const {r} *z, {r} *yhat)
{{
{c_decl}  {r} H[{M} * {M}];
  {r} phi[{M}];
  int r, k, q;
{centre}  {n}_hessian({sp.PA}ag->i, ag->t, {at}, H);
{signal}
  q = {U}_EST_HESSIAN;
  for (r = 0; r < {M}; ++r) {{
    for (k = r; k < {M}; ++k, ++q) {{
      yhat[q] = z[q] + H[r * {M} + k];
    }}
  }}
{drive}
}}

/*
 * {n}_control_law: the law [{problem.law.label}] in continuous time, u_i and dz_i/dt:
 *   yhat_i = {n}_estimate(ag, z); dz[q] = sum_k {sstr(est.rate)} with
 *   e = yhat_i[q] - nb->est[k * {Q} + q]; phihat = -Hhat^{{-1}} phat from yhat_i (LDL^T);
 *   u = {n}_control_assemble(s, sigma = 0, phihat), s = {n}_control_sums
 *   ag     the agent (i, t, x as {n}_control_gains; v unused, may be NULL)
 *   z      [{U}_LAW_STATE] the agent's law state ({n}_state_init)
 *   nb     the neighbour rows as {n}_control_gains, and est: [n*{Q}] row k = the k-th
 *          neighbour's estimate yhat_j ({n}_estimate of agent j)
 *   alpha, beta   gains (beta: the estimator's sign gain)
 *   u      [M] output: the applied input u_i
 *   dz     [{U}_LAW_STATE] output: dz_i/dt
 * Allocation-free: the state lives in the caller's z (no static data).
 */
void {n}_control_law({sp.P}{sp.AG_Z}, {r} alpha, {r} beta,
    {r} *u, {r} *dz)
{{
  {r} y[{Q}];
  {r} Hh[{M} * {M}];
  {r} phat[{M}];
  {r} s[{M}];{f"{chr(10)}  {r} w[{M}];" if est.velocity else ""}
  {r} sig[{M}];
  int j, k, r, q;
  {n}_estimate({sp.PA}ag, z, y);
  for (q = 0; q < {Q}; ++q) {{     /* component by component, the rows in order */
    {r} acc = {zero};
    for (j = 0; j < nb->n; ++j) {{
      {r} e = y[q] - nb->est[j * {Q} + q];
      acc += {rate};
    }}
    dz[q] = acc;
  }}
  q = {U}_EST_HESSIAN;
  for (r = 0; r < {M}; ++r) {{
    for (k = r; k < {M}; ++k, ++q) {{
      Hh[r * {M} + k] = y[q];
      Hh[k * {M} + r] = y[q];
    }}
  }}
  for (k = 0; k < {M}; ++k) {{
    phat[k] = -y[{U}_EST_DRIVE + k];
    sig[k] = {zero};
  }}
  {n}_ldl_factor(Hh);
  {n}_ldl_solve(Hh, phat);
  {n}_control_sums({sp.PA}{sp.IA}nb, s, {"w" if est.velocity else "0"});
  {n}_control_assemble(s, {"w" if est.velocity else "0"}, sig, phat, alpha, beta, u);
}}
"""


def est_decls(problem, sp: Spelling) -> str:
    """The header's declarations of ``NAME_estimate`` and, on a double integrator, of the
    kernel ``NAME_drive`` (empty for other laws)."""
    est = problem.law.program(problem.dynamics).estimator
    if est is None:
        return ""
    n, r = problem.name, sp.real.ctype
    drive = (f"""
/* the estimator's signal q_i = (dH_i/dt) v + d/dt(d grad f_i/dt) + 2 d grad f_i/dt +
 * grad f_i at (x, v) (a kernel of the backend) */
void {n}_drive({sp.P}int i, {r} t, const {r} *x, const {r} *v, {r} *q);
""" if est.velocity else "")
    return drive + f"""
/* the agent's estimate yhat_i = zeta_i + r_i ({macro_prefix(n)}_EST_DIM {r}s), sent to the
 * neighbours (their nb->est rows; see {n}.c) */
void {n}_estimate({sp.P}const {n}_agent *ag, const {r} *z, {r} *yhat);
"""
