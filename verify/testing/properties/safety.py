"""The conclusions Theorems theoremswarm / theoremswarmdouble prove from the first
Lyapunov function W alone (collision avoidance, connectivity, W non-increasing), and
the gain hypothesis sampled along a run."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import sympy as sp

from verify.sim.trajectory import (STATUS_COLLISION, STATUS_EDGE_LOST, STATUS_NONFINITE,
                                   Trajectory)

from .closed_loop import ROUNDOFF, ClosedLoopRun
from .results import PropertyResult, _steps, _thm, prop


@prop(rank=1)
def collision_avoidance(run: ClosedLoopRun) -> PropertyResult:
    """No inter-agent collision: min_{i≠j, t} ‖x_i − x_j‖ > 0.

    Theorem theoremswarm / theoremswarmdouble: with G(0) connected and the gain
    condition, W (proofs of both theorems) is non-increasing, so every V_ij stays
    bounded and, V_ij → ∞ as r → 0 (Definition defswarm item 2), no pair reaches
    r = 0.  Proved from W alone, so it is claimed for any convex costs meeting the gain
    condition.  Discrete test: the harness checks every step; a pair at r <= its
    collision tolerance 1e-9 d, a non-finite state, or a recorded neighbour distance
    <= that tolerance fails."""
    tr = run.trajectory
    tol = float(tr.extra.get("collision_tol", 0.0))
    md = tr.min_distance[:run.n_valid]
    md = md[np.isfinite(md)]
    value = float(md.min()) if md.size else math.inf
    k = int(np.argmin(tr.min_distance[:run.n_valid])) if md.size else None
    bad_status = tr.status in (STATUS_COLLISION, STATUS_NONFINITE)
    holds = (not bad_status) and value > tol
    detail = (f"min neighbour distance {value:.6g} > collision tolerance {tol:.3g}" if holds else
              (tr.message if bad_status else f"min neighbour distance {value:.6g} <= {tol:.3g}"))
    if tr.status == STATUS_EDGE_LOST:
        detail += f" (run stopped early: {tr.message})"
    return PropertyResult("collision_avoidance", _thm(run), holds, value, tol, detail,
                          tr.failure_time if bad_status else
                          (None if k is None else float(tr.t[k])), run.premises())


@prop(rank=2)
def connectivity_maintained(run: ClosedLoopRun) -> PropertyResult:
    """No initial edge is lost: every pair with ‖x_i(0) − x_j(0)‖ < R stays closer than
    R, so G(t) ⊇ G(0) stays connected.

    Theorems theoremswarm / theoremswarmdouble: W bounded and the barrier
    ∂V_ij/∂r → ∞ as r → R for initial pairs (Definition defswarm item 4).  Proved
    from W alone.  Discrete test: the harness stops a run at the first step where an
    initial pair has r >= R; value = max over records and initial pairs of r/R."""
    tr = run.trajectory
    ratio = run.pair_terms.init_ratio
    value = float(ratio.max()) if ratio.size else 0.0
    lost = tr.status == STATUS_EDGE_LOST or int(np.max(tr.edges_lost)) > 0
    holds = not lost and value < 1.0
    detail = (f"initial edges stay below R: max r/R = {value:.6g}" if holds else
              (tr.message if lost else f"an initial edge reached r/R = {value:.6g}"))
    t_at = tr.failure_time if lost else (float(tr.t[int(np.argmax(ratio))]) if ratio.size else None)
    return PropertyResult("connectivity_maintained", _thm(run), holds, value, 1.0, detail, t_at,
                          run.premises())


@prop(rank=3)
def gain_condition_along_run(run: ClosedLoopRun) -> PropertyResult:
    """The gain hypothesis, sampled at every step of the run.

    Theorem theoremswarm: β >= ‖φ_i‖₁ for all i and t (the proof only needs
    β >= ‖φ_i‖_∞, reported too).  Theorem theoremswarmdouble:
    β >= ‖(Π⊗I_m)Φ‖₂/√λ₂(L(t)) with L the unit-weight Laplacian of the current
    neighbour graph.  ‖φ_i‖₁ and ‖(Π⊗I)Φ‖₂ come from the harness (NAME_phi in C);
    λ₂ from the recorded positions.  This is a premise, not a conclusion: a False here
    means the run does not test the theorem."""
    tr = run.trajectory
    n = run.n_valid
    beta = run.beta
    if run.dynamics == "single":
        req = tr.max_phi_l1[:n]
        what = "max_i |phi_i|_1"
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            req = tr.pi_phi_norm[:n] / np.sqrt(run.pair_terms.lam2)
        what = "|(Pi x I)Phi|_2 / sqrt(lambda2)"
    req = np.where(np.isfinite(req), req, np.inf)
    k = int(np.argmax(req)) if req.size else 0
    value = float(req[k]) if req.size else 0.0
    holds = bool(value <= beta)
    extra = ""
    if run.dynamics == "single":
        from verify.sim.metrics import phi_along
        if not holds:
            phi = phi_along(run.derivation, _prefix(tr, n))
            linf = float(np.nanmax(np.abs(phi).max(axis=2)))
            extra = f"; the weaker |phi_i|_inf the proof uses reaches {linf:.6g}"
    return PropertyResult("gain_condition_along_run", _thm(run), holds, value, beta,
                          f"{what} reaches {value:.6g} {'<=' if holds else '>'} beta = {beta:g}"
                          + extra, float(tr.t[k]) if req.size else None, {})


def _prefix(tr: Trajectory, n: int) -> Trajectory:
    return replace(tr, **{k: getattr(tr, k)[:n] for k in (
        "t", "x", "v", "min_distance", "edges_lost", "W", "W1", "max_phi_l1", "pi_phi_norm",
        "sign_switches", "edges")})


@prop(rank=4)
def lyapunov_nonincreasing(run: ClosedLoopRun) -> PropertyResult:
    """W (the first Lyapunov function of each proof) is non-increasing.

    Single, proof of Theorem theoremswarm: W = ½ΣΣV_ij, dW/dt = Σ_i s_iᵀu_i =
    −α‖s‖² − β‖s‖₁ + Σ s_iᵀφ_i <= 0 when β >= ‖φ_i‖_∞ (s_i = Σ_j ∂V_ij/∂x_i).
    Double, proof of Theorem theoremswarmdouble (W with tvswarm's ½ in front of the
    double sum, whose derivative is Eq. dwswarmdbl): W = ½ΣΣV_ij + ½‖e_V‖², dW/dt =
    −αe_Vᵀ(L⊗I)e_V − β‖(Dᵀ⊗I)e_V‖₁ + e_Vᵀ(Π⊗I)Φ <= 0 when β√λ₂ >= ‖(Π⊗I)Φ‖₂.

    Discrete tolerance (explicit Euler, h = t_{k+1} − t_k).  With P = Σ_{pairs} V_ij,
    Taylor's theorem gives, exactly,
      single:  W_{k+1} − W_k = h·dW/dt(x_k) + ½h² uᵀ∇²P(ξ)u,
      double (v⁺ = v + hu, x⁺ = x + hv⁺):
               W_{k+1} − W_k = h·dW/dt(x_k, v_k) + h²(s·u + ½‖Πu‖²) + ½h² e⁺ᵀ∇²P(ξ)e⁺,
    where dW/dt <= 0 under the premise and P is translation invariant (so only Πu,
    e⁺ = Πv⁺ enter).  λ_max(∇²P) <= G = max_i 2Σ_j max(|V''(r_ij)|, |V'(r_ij)|/r_ij)
    (block Gershgorin over neighbour pairs); G at the segment's interior point ξ is
    estimated by twice the larger endpoint value.  So the allowed increase per step is
      single: tol_k = h² G_k ‖Πu_k‖²,
      double: tol_k = h² (max(s_k·u_k, 0) + ½‖Πu_k‖² + G_k ‖e_{k+1}‖²),
    plus round-off ROUNDOFF·(1 + |W_k| + n_pairs·|V(R)|).  The sgn jump enters through
    ‖u‖ (up to β per neighbour and component).  u_k is the recorded commanded
    velocity (single) or (v_{k+1} − v_k)/h (double).  Only for the Euler integrator."""
    tr, n, h = _steps(run)
    thm = _thm(run)
    if run.record_every != 1:
        return PropertyResult("lyapunov_nonincreasing", thm, None, math.nan, math.nan,
                              "needs every step recorded (record_every = 1)", None, {})
    if tr.integrator != "euler":
        return PropertyResult("lyapunov_nonincreasing", thm, None, math.nan, math.nan,
                              f"tolerance derived for the euler integrator only, run used "
                              f"{tr.integrator}", None, run.premises())
    if n < 2:
        return PropertyResult("lyapunov_nonincreasing", thm, None, math.nan, math.nan,
                              "fewer than two valid records", None, run.premises())
    pt = run.pair_terms
    W = tr.W[:n]
    Gk = np.maximum(pt.G[:-1], pt.G[1:])
    N = tr.x.shape[1]
    V_far = float(sp.N(run.derivation.potential.V_other_far)) if run.derivation.potential.kind \
        == "barrier" else float(np.nanmax(np.abs(W)))
    roundoff = ROUNDOFF * (1.0 + np.abs(W[:-1]) + N * (N - 1) / 2 * abs(V_far))
    if run.dynamics == "single":
        u = tr.v[:n - 1]
        Pu = u - u.mean(axis=1, keepdims=True)
        first = np.einsum("knm,knm->k", pt.s[:-1], u)
        tol = h * h * Gk * np.einsum("knm,knm->k", Pu, Pu)
    else:
        v = tr.v[:n]
        u = (v[1:] - v[:-1]) / h[:, None, None]
        Pu = u - u.mean(axis=1, keepdims=True)
        e = v - v.mean(axis=1, keepdims=True)
        su = np.einsum("knm,knm->k", pt.s[:-1], u)
        first = np.einsum("knm,knm->k", pt.s[:-1], e[:-1]) + np.einsum("knm,knm->k", e[:-1], u)
        tol = h * h * (np.maximum(su, 0.0) + 0.5 * np.einsum("knm,knm->k", Pu, Pu)
                       + Gk * np.einsum("knm,knm->k", e[1:], e[1:]))
    dW = np.diff(W)
    if tr.status in (STATUS_COLLISION, STATUS_EDGE_LOST):
        dW[-1] = math.inf       # V_ij -> inf at r -> 0 and (initial pairs) r -> R
    excess = dW - (tol + roundoff)
    k = int(np.argmax(excess))
    holds = bool(excess[k] <= 0)
    fmax = float(np.max(first))
    detail = (f"max step increase of W minus its allowance = {excess[k]:.3g} "
              f"(dW = {dW[k]:.3g}, allowance {tol[k] + roundoff[k]:.3g}); "
              f"W {W[0]:.6g} -> {W[-1]:.6g}; max dW/dt at a step {fmax:.3g}")
    return PropertyResult("lyapunov_nonincreasing", thm, holds, float(dW[k]),
                          float(tol[k] + roundoff[k]), detail, float(tr.t[k]), run.premises())
