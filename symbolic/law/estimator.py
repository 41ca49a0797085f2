"""Placements ``estimator`` and ``estimator-consensus`` (single integrator): a Newton step
for Σ_j f_j from distributed estimates of the team's averages, for costs whose Hessians
differ between agents and vary with x and t (docs/design.md, "Estimator laws").

Agent i runs the average-tracking estimator of :class:`~symbolic.law.program.Estimator`
(Chen, Cao & Ren, IEEE TAC 2012): ŷ_i = ζ_i + r_i, dζ_i/dt = −β Σ_j sgn(ŷ_i − ŷ_j)
(componentwise), with r_i the upper triangle of H_i and p_i = τ∇f_i + ∂_t∇f_i.  Once the
estimates agree (in finite time when β exceeds the estimator's requirement, the checker's
step ``E.gain``) every agent holds Ĥ = (1/N) Σ_j H_j and p̂ = (1/N) Σ_j p_j, and applies

    u_i = −α s_i + φ̂_i,   φ̂_i = −Ĥ_i⁻¹ p̂_i.

With every φ̂_i equal and Σ_i s_i = 0 (Eq. rondVijrelation), the centre moves as
dx̄/dt = −(Σ_j H_j)⁻¹ Σ_j (τ∇f_j + ∂_t∇f_j), so g = Σ_j ∇f_j(x̄, t) obeys dg/dt = −τ g and
x̄ → x*(t) exponentially (Eq. xstar1).

* ``estimator`` (swarm tracking): the signals are evaluated at ĉ_i, each agent's estimate
  of the centre x̄ (a third estimator, of the positions), and s_i = Σ_j ∂V_ij/∂x_i is the
  spec's potential: the centre tracks x* while the potential keeps the swarm connected
  and collision-free (dW/dt = −α Σ_i ‖s_i‖² once the φ̂_i agree).
* ``estimator-consensus`` (consensus optimisation, no swarm terms): the signals are
  evaluated at the agent's own x_i and s_i = Σ_j (x_i − x_j): every x_i tracks x*.  On a
  double integrator the signals are H_i and q_i = (dH_i/dt) v_i + ∂_t(d∇f_i/dt) +
  2 d∇f_i/dt + ∇f_i at (x_i, v_i) (the derivation's ``newton_drive``), and
  u_i = −Σ_j (x_i − x_j) − α Σ_j (v_i − v_j) − Ĥ_i⁻¹ q̂_i: with the agents agreed,
  g̈ + 2ġ + g = 0 for g = Σ_j ∇f_j(x̄, t).
"""

from dataclasses import replace

import sympy as sp

from .blocks import Structural, register_structural
from .program import ALPHA, BETA, E, SGN, S, W, Estimator, StateSlot

_RATE = -BETA * SGN(E)

_NEEDS = ("E.gain: beta > (1/2) sup_t sum_i |dr_i/dt - mean_j dr_j/dt| componentwise "
          "(sampled along the run; the estimates then agree in finite time, E.finite); "
          "E.invert: the averaged Hessian (1/N) sum_j H_j is positive definite (strong "
          "convexity of the f_j); E.track: d/dt sum_j grad f_j(xbar) = -tau sum_j grad f_j "
          "(xbar) once the estimates agree")


def _apply(centre: bool, sums: str):
    """The program of the placement: single integrator u_i = −α s_i + φ̂_i; double
    integrator (kernel "double") u_i = −s_i − α w_i + φ̂_i with w_i = Σ_j (v_i − v_j)
    (damped relative motion, no sign term: the φ̂_i agree)."""
    def apply(prog, law):
        dbl = prog.kernel == "double"
        swarm = (-S, -ALPHA * W) if dbl else (-ALPHA * S,)
        return replace(prog, sign_site="sum", edge_arg=None, sum_term=SGN(S), swarm=swarm,
                       estimator=Estimator(centre, _RATE, velocity=dbl), sums=sums)
    return apply


def _slots(centre: bool) -> tuple[StateSlot, ...]:
    tri = StateSlot("est_hessian", "tri", sp.S.Zero,
                    "estimator state of the averaged Hessian (upper triangle, row by row; "
                    "the estimate is this plus the agent's own H_i), initially 0")
    drive = StateSlot("est_drive", "m", sp.S.Zero,
                      "estimator state of the averaged p_j = tau grad f_j + d/dt grad f_j "
                      "(the estimate is this plus the agent's own p_i), initially 0")
    if not centre:
        return (tri, drive)
    return (StateSlot("est_centre", "m", sp.S.Zero,
                      "estimator state of the centre (the estimate is this plus x_i), "
                      "initially 0"), tri, drive)


register_structural(Structural(
    name="estimator", kind="placement", order=3,
    apply=_apply(True, "grad"),
    text="estimator: u_i = -alpha s_i + phihat_i, phihat_i = -Hhat_i^{{-1}} phat_i from "
         "estimates of the averages of H_j and p_j = tau grad f_j + d/dt grad f_j at the "
         "estimated centre chat_i; dzeta_i/dt = -beta sum_j sgn(yhat_i - yhat_j)",
    proof_needs=_NEEDS + "; E.swarm: dW/dt = -alpha sum_i ||s_i||^2 once the estimates agree",
    information="own cost, position and estimator state; relative positions x_i - x_j and "
                "the neighbours' estimates yhat_j (centre, averaged Hessian, averaged drive)",
    dynamics=("single",),
    state=_slots(True),
))

register_structural(Structural(
    name="estimator-consensus", kind="placement", order=4,
    apply=_apply(False, "rel_x"),
    text="estimator-consensus: u_i = -alpha sum_j (x_i - x_j) + phihat_i, phihat_i = "
         "-Hhat_i^{{-1}} phat_i from estimates of the averages of H_j and p_j = tau grad "
         "f_j + d/dt grad f_j at x_i; dzeta_i/dt = -beta sum_j sgn(yhat_i - yhat_j); "
         "no swarm potential",
    proof_needs=_NEEDS + "; E.consensus: the x_i agree (linear consensus with equal phihat_i)",
    information="own cost, position and estimator state; relative positions x_i - x_j and "
                "the neighbours' estimates yhat_j (averaged Hessian, averaged drive)",
    dynamics=("single", "double"),
    state=_slots(False),
))
