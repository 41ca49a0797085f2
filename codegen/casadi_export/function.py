"""Agent i's whole control law as one CasADi ``Function`` named ``NAME_control``.

The law is printed from the spec's :class:`~symbolic.law.program.LawProgram` (its sign
site, edge argument, edge and sum terms, swarm assembly, edge rate, Hessian weighting,
internal velocity and state slots) with :class:`~codegen.casadi_export.printer.
CasadiPrinter`; φ_i, H_i and ∂V_ij/∂x_i are the CasADi derivation of the same spec
(:func:`symbolic.casadi_terms.agent_sx` / :func:`~symbolic.casadi_terms.potential_sx`,
grouped into the cost classes of the CasADi C backend).  Nothing here names a law block.

Inputs (dense column vectors unless said; ``nmax = N - 1`` padded neighbour rows):

=========  ============  ===========================================================
``i``      1             agent index 1..N (outside: u is NaN)
``t``      1             time
``x``      m             x_i
``v``      m             v_i (double integrator; unused otherwise)
``z``      Z             the law state z_i (Z = the law's state size, 0 for a
                         stateless law; ``NAME_state_init`` of the C gives z_i(0))
``n``      1             number of valid neighbour rows (rows n.. are ignored)
``ids``    nmax          agent index j of each row (selects d_ij and β_ij)
``rel_x``  nmax × m      row k: x_i − x_j
``rel_v``  nmax × m      row k: v_i − v_j (law with an internal velocity: z_i − z_j)
``initial`` nmax         1 where the pair were neighbours at t = 0, else 0
``est``    nmax × q      estimator laws only: row k = the k-th neighbour's estimate ŷ_j
                         (q = NAME_EST_DIM; ``NAME_estimate`` of agent j)
params     as NAME_params  every field of the run-time C's ``NAME_params`` under its
                         own name and size (alpha, beta, tau, R, d (1, or N·N
                         row-major), epsilon, gamma, the cost parameters (1 or N))
=========  ============  ===========================================================

Outputs: ``u`` (m), the applied input u_i (Eq. usingleswarm / Eq. uswarm for the
paper's law), and ``dz`` (Z), dz_i/dt.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import casadi as ca
import sympy as sp

from codegen import ExportError
from codegen.casadi.backend import cost_classes
from codegen.compiled import params_struct
from symbolic.casadi_terms import potential_sx
from symbolic.law import program as lp
from symbolic.law.blocks import Y
from symbolic.spec import Problem

from .printer import CasadiPrinter

#: the agent's and the neighbours' inputs, in order (the parameters follow)
AGENT_INPUTS = ("i", "t", "x", "v", "z")
NEIGHBOUR_INPUTS = ("n", "ids", "rel_x", "rel_v", "initial")
OUTPUTS = ("u", "dz")

#: the LawProgram fields this target prints; a program with another field set (a block
#: this printer does not know yet) is refused, naming the law and the field
PRINTED_FIELDS = frozenset({"label", "kernel", "sign_site", "edge_arg", "sum_term",
                            "edge_term", "swarm", "edge_rate", "weighted",
                            "internal_velocity", "state", "smoothing", "texts",
                            "estimator", "sums"})
#: the state slots whose rates this target writes
PRINTED_SLOTS = ("z", "beta_edge", "est_centre", "est_hessian", "est_drive")


def param_sizes(problem: Problem) -> dict[str, int]:
    """Each field of the run-time ``NAME_params`` and its number of doubles (the
    ctypes mirror of the struct, :func:`codegen.compiled.params_struct`)."""
    return {f: getattr(t, "_length_", 1) for f, t in params_struct(problem)._fields_}


def _refuse_unprinted(prog: lp.LawProgram, problem: Problem) -> None:
    what = f"law [{prog.label}] of {problem.name!r}"
    for f in dataclasses.fields(prog):
        value = getattr(prog, f.name)
        if f.name not in PRINTED_FIELDS and value not in (None, False, (), 0) \
                and not (f.default is not dataclasses.MISSING and value == f.default):
            raise ExportError(f"{what}: the CasADi target does not print the law's "
                              f"{f.name!r} yet (LawProgram.{f.name})")
    for slot in prog.state:
        if slot.name not in PRINTED_SLOTS:
            raise ExportError(f"{what}: the CasADi target has no rate for the law state "
                              f"slot {slot.name!r}")
    if prog.estimator is not None and prog.estimator.velocity:
        raise ExportError(f"{what}: the CasADi target does not print the double "
                          f"integrator's estimator (its drive q_i) yet")
    if prog.sign_site == "edge" and prog.edge_arg not in ("grad", "rel_v"):
        raise ExportError(f"{what}: the CasADi target cannot read the edge argument "
                          f"{prog.edge_arg!r}")


def _select(i: ca.SX, values: ca.SX, n: int, start: int = 0, stride: int = 1) -> ca.SX:
    """values[start + (i − 1)·stride] for a symbolic 1-based index i (0 outside 1..n)."""
    acc = ca.SX(0.0)
    for q in range(n):
        acc = acc + ca.if_else(i == q + 1, values[start + q * stride], 0.0)
    return acc


def control_function(problem: Problem) -> ca.Function:
    """``NAME_control`` of ``problem`` (module docstring)."""
    prog = problem.law.program(problem.dynamics)
    _refuse_unprinted(prog, problem)
    N, m = problem.N, problem.m
    nmax = max(N - 1, 1)
    Z = prog.state_dim(m, N)
    sizes = param_sizes(problem)
    clash = sorted(set(sizes) & set(AGENT_INPUTS + NEIGHBOUR_INPUTS))
    if clash:
        raise ExportError(f"parameters: {', '.join(clash)} would shadow an input of "
                          f"{problem.name}_control of the same name; rename "
                          f"{'it' if len(clash) == 1 else 'them'} in [parameters]")
    i, t = ca.SX.sym("i"), ca.SX.sym("t")
    x, v, z = ca.SX.sym("x", m), ca.SX.sym("v", m), ca.SX.sym("z", Z)
    n, ids, initial = ca.SX.sym("n"), ca.SX.sym("ids", nmax), ca.SX.sym("initial", nmax)
    rel_x, rel_v = ca.SX.sym("rel_x", nmax, m), ca.SX.sym("rel_v", nmax, m)
    P = {f: ca.SX.sym(f, k) for f, k in sizes.items()}

    what = f"law [{prog.label}] of {problem.name!r}"
    printer = functools.partial(_printer, prog, P, what)
    zo = prog.offset("z", m, N) if prog.internal_velocity else 0
    vel = z[zo:zo + m] if prog.internal_velocity else v
    phi, H = _phi_hessian(problem, prog, P, i, t, x, vel)

    est = prog.estimator
    if est is not None:            # the Newton step from the estimates replaces φ_i
        q = est.dim(m)
        est_rows = ca.SX.sym("est", nmax, q)
        yhat, phi = _estimate(problem, prog, P, i, t, x, z)
    pot = potential_sx(problem, runtime=True)
    flag = ca.SX.sym("initial")
    dV = ca.Function("dV", [pot.rel, pot.Rd, flag],
                     [ca.if_else(flag != 0, pot.grad_initial, pot.grad_other)])
    valid = [n > k for k in range(nmax)]
    grads = []
    for k in range(nmax):
        d_k = (P["d"] if sizes["d"] == 1 else
               sum((ca.if_else(ids[k] == j + 1, _select(i, P["d"], N, j, N), 0.0)
                    for j in range(N)), ca.SX(0.0)))
        g_k = (rel_x[k, :].T if prog.sums == "rel_x" else       # the consensus potential
               dV(rel_x[k, :].T, ca.vertcat(P["R"], d_k), initial[k]))
        grads.append(ca.if_else(valid[k], g_k, ca.SX.zeros(m)))
    s = sum(grads[1:], grads[0])
    w = sum((ca.if_else(valid[k], rel_v[k, :].T, ca.SX.zeros(m)) for k in range(nmax)),
            ca.SX.zeros(m))

    gains = [ca.SX(1.0)] * nmax
    if prog.edge_gains:            # β_ij = z[OFF + j − 1], j the row's agent index
        off = prog.offset("beta_edge", m, N)
        gains = [_select(ids[k], z, N, off) for k in range(nmax)]
    args = (grads if prog.edge_arg == "grad" else [rel_v[k, :].T for k in range(nmax)])
    sig = []
    for c in range(m):
        if prog.sign_site == "sum":
            sig.append(printer({lp.S: s[c]})(prog.sum_term))
        else:
            sig.append(sum((ca.if_else(valid[k], printer({lp.A: args[k][c], lp.BE: gains[k]})(
                prog.edge_term), 0.0) for k in range(nmax)), ca.SX(0.0)))
    beta = ca.SX(1.0) if prog.edge_gains else P["beta"]
    swarm = ca.vertcat(*[functools.reduce(
        lambda acc, term: acc + term,
        [printer({lp.S: s[c], lp.W: w[c], lp.SIG: sig[c], lp.ALPHA: P["alpha"],
                  lp.BETA: beta})(term) for term in prog.swarm]) for c in range(m)])
    if prog.weighted:              # u_i = φ_i + A_i⁻¹ (swarm terms)
        swarm = ca.solve(H, swarm)
    law_u = swarm + phi

    dz = [ca.SX(0.0)] * Z
    if prog.edge_gains:            # dβ_ij/dt = edge_rate(‖a_ij‖₁)
        for k in range(nmax):
            rate = printer({lp.L1: ca.sum1(ca.fabs(args[k])), lp.GAMMA: P["gamma"]})(
                prog.edge_rate)
            for q in range(N):
                dz[off + q] = dz[off + q] + ca.if_else(
                    ca.logic_and(valid[k], ids[k] == q + 1), rate, 0.0)
    if est is not None:            # dζ_i/dt = Σ_k rate(ŷ_i − ŷ_k)
        for c in range(q):
            dz[c] = sum((ca.if_else(valid[k], printer({lp.E: yhat[c] - est_rows[k, c],
                                                       lp.BETA: P["beta"]})(est.rate), 0.0)
                         for k in range(nmax)), ca.SX(0.0))
    if prog.internal_velocity:     # ẋ_i = u_i = z_i, ż_i = the kernel's law
        for c in range(m):
            dz[zo + c] = law_u[c]
        u = vel
    else:
        u = law_u
    extra = [est_rows] if est is not None else []
    inputs = [i, t, x, v, z, n, ids, rel_x, rel_v, initial, *extra, *P.values()]
    names = [*AGENT_INPUTS, *NEIGHBOUR_INPUTS, *(["est"] if extra else []), *P]
    return ca.Function(f"{problem.name}_control", inputs,
                       [ca.densify(u), ca.densify(ca.vertcat(*dz) if Z else ca.SX(0, 1))],
                       names, list(OUTPUTS))


def _printer(prog: lp.LawProgram, P: dict, what: str, names: dict) -> CasadiPrinter:
    """The law printer with ``names`` bound and SGN the program's sign function: sgn,
    or the smoothing block's σ(a/ε) with ε the run-time ``epsilon``."""
    block = prog.smoothing
    if block is None:
        sign = ca.sign
    else:
        def sign(a):
            return CasadiPrinter({Y: a / P["epsilon"]}, ca.sign, lp.SGN, what)(block.sigma)
    return CasadiPrinter(names, sign, lp.SGN, what)


def _phi_hessian(problem: Problem, prog: lp.LawProgram, P: dict, i, t, x, vel):
    """φ_i (the kernel's: after Eq. usingleswarm or Eq. uswarm) and H_i at agent index
    i, chained over the cost classes (NaN for an index outside 1..N); the class
    expressions take [tau, agent i's cost parameters] from the inputs."""
    m, N = problem.m, problem.N
    cost = [(_select(i, P[p.name], N) if p.per_agent else P[p.name])
            for p in problem.parameters]
    tau = P.get("tau", ca.SX(1.0))
    phi = ca.SX.ones(m) * math.nan
    H = ca.SX.ones(m, m) * math.nan
    key = f"phi_{prog.kernel}"
    for cls in reversed(cost_classes(problem, runtime=True)):
        a = cls.sx
        old, new = [a.t, a.x, a.v, a.prm], [t, x, vel, ca.vertcat(tau, *cost)]
        if cls.indexed:
            old, new = old + [a.i], new + [i]
        p_c, H_c = ca.substitute([a.terms[key], a.terms["hessian"]], old, new)
        member = functools.reduce(ca.logic_or, [i == j for j in cls.agents])
        phi = ca.if_else(member, p_c, phi)
        H = ca.if_else(member, H_c, H)
    return phi, H


def _estimate(problem: Problem, prog: lp.LawProgram, P: dict, i, t, x, z):
    """(ŷ_i, φ̂_i) of an estimator law (symbolic.law.program.Estimator): ŷ_i = ζ_i + r_i
    with r_i = (ĉ_i if centre, H_i(c_i) upper triangle, −H_i(c_i) φ_i(c_i)), and the
    Newton step φ̂_i = −Ĥ_i⁻¹ p̂_i from ŷ_i."""
    m, est = problem.m, prog.estimator
    h0, p0 = est.offsets(m)
    c = x + z[:m] if est.centre else x
    phi_c, H_c = _phi_hessian(problem, prog, P, i, t, c, ca.SX.zeros(m))
    parts = ([c] if est.centre else []) + \
        [ca.vertcat(*[z[h0 + k] + H_c[a, b] for k, (a, b) in enumerate(
            (a, b) for a in range(m) for b in range(a, m))])] + [z[p0:p0 + m] - H_c @ phi_c]
    yhat = ca.vertcat(*parts)
    Hh = ca.SX.zeros(m, m)
    k = h0
    for a in range(m):
        for b in range(a, m):
            Hh[a, b] = yhat[k]
            Hh[b, a] = yhat[k]
            k += 1
    return yhat, ca.solve(Hh, -yhat[p0:p0 + m])
