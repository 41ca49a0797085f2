"""Double integrator: the velocities reach consensus (Theorem theoremswarmdouble)."""

from __future__ import annotations

import math

import numpy as np

from .closed_loop import ROUNDOFF, ClosedLoopRun
from .results import PropertyResult, _steps, prop


@prop(rank=6, applies=lambda run: run.dynamics == "double")
def velocity_consensus(run: ClosedLoopRun) -> PropertyResult:
    """Double integrator: the velocities reach consensus, e_V = (Π⊗I)V → 0 (and with
    the centre property v_i → v*), Theorem theoremswarmdouble.

    The proof gets e_V → 0 from e_V ∈ L₂ (Barbalat), with no rate.  A rate follows
    from the same inequality (Eq. sgnnorm): with μ = β√λ₂ − ‖(Π⊗I)Φ‖₂ − ‖s‖₂ (s the
    stacked Σ_j∂V_ij/∂x_i), e_Vᵀė_V <= −μ‖e_V‖, i.e. finite-time consensus when μ > 0.
    Discrete envelopes, evaluated with the recorded states at every step:

    * euler: e⁺ = e + hΠu, so ‖e⁺‖² <= ‖e‖² − 2hμ_k‖e‖ + h²U_k² with U_k = ‖Πu_k‖;
      env_{k+1} = max(hU_k, sqrt(max(env_k² − 2hμ_k env_k + h²U_k², 0))) (the
      monotone hull of the right-hand side), whose fixed point is the chattering band
      hU²/(2μ);
    * implicit-sgn-coupled: v⁺ = prox of hβ‖(Dᵀ⊗I)·‖₁ at z = v + hu_smooth; the prox
      inequality with the consensus point (1-strong convexity of the prox objective)
      gives ½‖e⁺‖² + hβ√λ₂‖e⁺‖ <= ½‖e_z‖², ‖e_z‖ <= ‖e‖ + hQ_k (Q = ‖s‖ +
      ‖(Π⊗I)Φ‖, needs hαλ_max(L) <= 2), so env_{k+1} = sqrt(c² + (env_k + hQ_k)²) − c,
      c = hβ√λ₂(L_k), with fixed point hQ²/(2(β√λ₂ − Q)) (the band); the
      Gauss-Seidel solve stops when σ changes by less than 1e-12, taken as an error
      of hβ·2(N − 1)·1e-12·√(Nm) in v per step (summed: an estimate).

    holds: ‖e_V(t_k)‖ <= env_k (+ round-off) at every record AND the envelope has
    reached its band (the tail quarter of the horizon lies inside it), i.e.
    consensus is verified within the horizon; None if the envelope never settles
    (μ <= 0 somewhere or the horizon is too short) or for other integrators."""
    tr, n, h = _steps(run)
    thm = "theoremswarmdouble"
    if run.dynamics != "double":
        return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                              "double integrator only", None, {})
    integ = tr.integrator
    if run.record_every != 1:
        return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                              "needs every step recorded (record_every = 1)", None, {})
    if integ not in ("euler", "implicit-sgn-coupled") or n < 2:
        return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                              f"no envelope derived for the {integ} integrator", None,
                              run.premises())
    pt = run.pair_terms
    v = tr.v[:n]
    e = v - v.mean(axis=1, keepdims=True)
    en = np.sqrt(np.einsum("knm,knm->k", e, e))
    beta, alpha = run.beta, run.alpha
    sq = np.sqrt(np.maximum(pt.lam2, 0.0))
    Q = np.sqrt(np.einsum("knm,knm->k", pt.s, pt.s)) + tr.pi_phi_norm[:n]
    env = np.empty(n)
    env[0] = en[0]
    vscale = 1.0 + float(np.max(np.abs(v)))
    if integ == "euler":
        mu = beta * sq - Q
        de = e[1:] - e[:-1]
        U = np.sqrt(np.einsum("knm,knm->k", de, de)) / h
        for k in range(n - 1):
            y = env[k]
            rhs = y * y - 2 * h[k] * mu[k] * y + (h[k] * U[k]) ** 2
            env[k + 1] = max(h[k] * U[k], math.sqrt(max(rhs, 0.0)))
        with np.errstate(over="ignore", divide="ignore"):
            band = float(np.max(h * U ** 2 / (2 * np.maximum(mu[:-1], 1e-300))))
        band = max(band, float(np.max(h * U)))
        margin_ok = bool(np.all(mu > 0))
        solver = np.zeros(n)
    else:
        if int(tr.extra.get("gauss_seidel_capped_steps", 0)) > 0:
            return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                                  "the implicit sign solve hit its sweep cap on some steps",
                                  None, run.premises())
        if np.any(h * alpha * pt.lam_max[:-1] > 2.0):
            return PropertyResult("velocity_consensus", thm, None, math.nan, math.nan,
                                  "h alpha lambda_max(L) > 2: the damping step is not "
                                  "contractive, no envelope", None, run.premises())
        for k in range(n - 1):
            c = h[k] * beta * sq[k]
            env[k + 1] = math.sqrt(c * c + (env[k] + h[k] * Q[k]) ** 2) - c
        N = v.shape[1]
        solver = np.concatenate([[0.0], np.cumsum(h * beta * 2 * (N - 1) * 1e-12
                                                  * math.sqrt(v.shape[1] * v.shape[2]))])
        margin = beta * sq - Q
        margin_ok = bool(np.all(margin > 0))
        # fixed point of the recursion: y = h Q^2 / (2 (beta sqrt(lambda2) - Q))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            fix = np.where(margin[:-1] > 0, h * Q[:-1] ** 2 / (2 * margin[:-1]), np.inf)
        # the envelope lags its (slowly moving) fixed point: compare the last quarter
        # with the largest fixed point of the last half
        band = float(np.max(fix[int(0.5 * (n - 1)):])) if n > 1 else 0.0
        band = band + float(solver[-1])
    bound = env + solver + ROUNDOFF * vscale
    excess = en - bound
    k = int(np.argmax(excess))
    ineq = bool(excess[k] <= 0)
    tail = slice(int(0.75 * n), n)
    settled = margin_ok and bool(np.all(env[tail] <= band * (1 + 1e-9) + ROUNDOFF * vscale))
    inside = np.nonzero(env <= band * (1 + 1e-9) + ROUNDOFF * vscale)[0]
    t_s = float(tr.t[inside[0]]) if inside.size else math.inf
    opt = run.optimal if run.in_class else None
    track = ""
    if opt is not None:
        dev = np.linalg.norm(v - opt.v[:, None, :], axis=2).max(axis=1)
        track = f"; tail max_i |v_i - v*| = {float(np.max(dev[tail])):.3g}"
    if not ineq:
        holds = False
        detail = (f"|e_V| = {en[k]:.6g} exceeds its envelope {bound[k]:.6g}")
    elif not settled:
        holds = None
        detail = (f"|e_V| stays within its envelope, but the envelope does not settle within "
                  f"the horizon (margin beta sqrt(lambda2) - Q {'> 0' if margin_ok else '<= 0 somewhere'}"
                  f"); final |e_V| = {en[-1]:.3g}")
    else:
        holds = True
        detail = (f"|e_V| <= envelope everywhere; consensus within band {band:.3g} from "
                  f"t = {t_s:.4g}; final |e_V| = {en[-1]:.3g}{track}")
    return PropertyResult("velocity_consensus", thm, holds, float(en[k]), float(bound[k]),
                          detail, float(tr.t[k]), run.premises())
