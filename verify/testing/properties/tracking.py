"""The centre x̄ = (1/N)Σx_i tracks x*(t) (Eq. xvbound): at one step size, and in the
continuous-time limit by step refinement."""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from verify.sim.pipeline import with_overrides

from .closed_loop import ROUNDOFF, ClosedLoopRun, _problem_of, run_case
from .results import PropertyResult, _thm, prop


def _xstar_derivatives(run: ClosedLoopRun, t: np.ndarray, orders=(2, 3)) -> dict[int, np.ndarray]:
    """(K, m) arrays of the derivatives of the closed-form x*(t) = −Σg_i/(Nσ)."""
    a = run.assumptions
    der = run.derivation
    ts = der.symbols.t
    N, m = len(der.agents), len(der.symbols.x)
    G = sp.Matrix.zeros(m, 1)
    for g in a.g:
        G += g
    xs = -G / (N * a.sigma)
    out = {}
    for o in orders:
        rows = sp.lambdify(ts, xs.diff(ts, o).tolist(), "numpy")(t)
        out[o] = np.stack([np.broadcast_to(np.asarray(r[0], dtype=float), t.shape)
                           for r in rows], axis=1)
    return out


def _center_envelope(run: ClosedLoopRun):
    """Centre error and its envelope at the records (any ``record_every``): see
    :func:`center_tracks_optimum`.  Returns (t, err, bound, trans, band, rate, asym)."""
    tr = run.trajectory
    n = run.n_valid
    t = tr.t[:n]
    opt = run.optimal
    xbar = tr.x[:n].mean(axis=1)
    E = xbar - opt.x
    sigma = float(run.assumptions.sigma)
    dt = float(tr.dt)
    der = _xstar_derivatives(run, t)
    A2 = float(np.max(np.linalg.norm(der[2], axis=1))) * 1.001
    A3 = float(np.max(np.linalg.norm(der[3], axis=1))) * 1.001
    scale = 1.0 + float(np.max(np.linalg.norm(opt.x, axis=1))) + float(
        np.max(np.linalg.norm(xbar, axis=1)))
    ro = ROUNDOFF * scale
    # step index of each record; every step has h = dt except a shorter last one
    S = max(int(tr.steps), 1)
    idx = np.minimum(np.rint(t / dt).astype(np.int64), S)
    if tr.ok and n == len(tr.t):
        idx[-1] = S
    h_last = float(tr.t[-1] - (S - 1) * dt) if (tr.ok and n == len(tr.t)) else dt
    if run.dynamics == "single":
        tau = float(run.problem.gains.tau)
        err = np.linalg.norm(E, axis=1)
        q = 1.0 - tau * dt
        nn = np.minimum(idx, S - 1).astype(float)
        trans = q ** nn * err[0]
        band = 0.5 * dt * dt * A2 * (1.0 - q ** nn) / (tau * dt)
        last = idx == S
        if S >= 1 and np.any(last):
            ql = 1.0 - tau * h_last
            trans[last] = ql * q ** (S - 1) * err[0]
            band[last] = ql * band[last] + 0.5 * h_last ** 2 * A2
        rate, asym = tau, dt * A2 / (2 * tau)
    else:
        F = tr.v[:n].mean(axis=1) - opt.v
        err = np.sqrt(np.sum(E * E, axis=1) + np.sum(F * F, axis=1))

        def M_of(hk):
            return np.array([[1 - hk * hk * sigma ** 2, hk * (1 - hk)], [-hk * sigma ** 2, 1 - hk]])

        M = M_of(dt)
        dmax = 0.5 * dt ** 2 * (A2 + dt * A3) + 0.5 * dt ** 2 * A3
        nmax = int(min(idx.max(), S - 1))
        normP = np.empty(nmax + 1)
        cum = np.empty(nmax + 1)          # Σ_{j<n} ‖M^j‖
        P = np.eye(2)
        acc = 0.0
        for k in range(nmax + 1):
            normP[k] = np.linalg.norm(P, 2)
            cum[k] = acc
            acc += normP[k]
            P = M @ P
        nn = np.minimum(idx, nmax)
        trans = normP[nn] * err[0]
        band = cum[nn] * dmax
        last = idx == S
        if np.any(last):
            Ml = M_of(h_last)
            nMl = np.linalg.norm(Ml, 2)
            dl = 0.5 * h_last ** 2 * (A2 + h_last * A3) + 0.5 * h_last ** 2 * A3
            trans[last] = np.linalg.norm(Ml @ np.linalg.matrix_power(M, S - 1), 2) * err[0]
            band[last] = nMl * band[last] + dl
        rate = float(-np.max(np.roots([1.0, 1.0, sigma ** 2]).real))
        asym = float(acc * dmax)
    bound = trans + band + ro
    return t, err, bound, trans, np.maximum(band, ro), rate, asym


@prop(rank=5)
def center_tracks_optimum(run: ClosedLoopRun) -> PropertyResult:
    """The centre x̄ = (1/N)Σx_i tracks x*(t) = argmin Σf_i (Eq. xvbound).

    Premise: ∇f_i = σx + g_i(t) (one σ; then x* = −Σg_i/(Nσ), Eq. xvoptimal).

    Single, proof of Theorem theoremswarm: summing the closed loop, Σu_i = Σφ_i
    (the α terms cancel by Eq. rondVijrelation and the proof takes the β sgn terms to
    cancel too), hence W₁ = ½‖Σ∇f_j‖² obeys dW₁/dt = −2τW₁: the centre error
    e = x̄ − x* decays as e(0)e^{−τt} (rate τ: the settling time to a level ε is
    ln(e(0)/ε)/τ).  Discretely, with explicit Euler and that cancellation,
    e_{k+1} = (1 − τh)e_k + δ_k with the defect δ_k = x*_k + hẋ*_k − x*_{k+1},
    ‖δ_k‖ <= ½h² max‖ẍ*‖, so
      ‖e_k‖ <= (1 − τh)^k ‖e_0‖ + (h/(2τ)) max‖ẍ*‖ (1 − (1 − τh)^k)
    (computed step by step with the actual h).  At a fixed h the chattering of a
    sliding mode gives the discrete sign sum an O(h) bias even where its
    continuous-time (Filippov) value is 0, and the envelope leaves that out, so a
    failure at one h may be the time step's: :func:`center_tracks_optimum_as_h_to_0`
    decides the continuous-time claim by refinement.

    Double, proof of Theorem theoremswarmdouble: Σv̇_i = Σφ_i (the α, β and potential
    terms cancel pairwise), so with E = x̄ − x*, F = v̄ − v*: Ë + Ė + σ²E = 0, a damped
    oscillator whose decay rate (the settling time's) is the real part of the roots of
    λ² + λ + σ².  Discretely (semi-implicit Euler) z = (E, F) obeys z_{k+1} = M z_k +
    d_k with M = [[1 − h²σ², h(1 − h)], [−hσ², 1 − h]] (per coordinate) and
    ‖d_k‖ <= ½h²(max‖ẍ*‖ + h max‖x*'''‖) + ½h² max‖x*'''‖, so
      ‖z_k‖ <= ‖M^k‖‖z_0‖ + Σ_{j<k}‖M^j‖ max‖d‖.
    The same recurrence holds for the implicit sign integrators (the prox step keeps
    the mean velocity).  Maxima of x*'s derivatives are taken over the recorded times
    (step h) and enlarged by 0.1%; plus round-off ROUNDOFF(1 + max‖x*‖ + max‖x̄‖).
    The property is the envelope at every record; the detail gives the settling time
    (when the transient part falls below the asymptotic band) and the final error."""
    thm = _thm(run)
    if not run.in_class:
        return PropertyResult("center_tracks_optimum", thm, None, math.nan, math.nan,
                              "premise fails: grad f_i is not sigma x + g_i(t) with one sigma "
                              "> 0, the theorem claims nothing about x*", None, run.premises())
    t, err, bound, trans, band, rate, asym = _center_envelope(run)
    excess = err - bound
    k = int(np.argmax(excess))
    holds = bool(excess[k] <= 0)
    settle = np.nonzero(trans <= band)[0]
    t_s = float(t[settle[0]]) if settle.size else math.inf
    what = "|xbar - x*|" if run.dynamics == "single" else "|(xbar - x*, vbar - v*)|"
    detail = (f"{what} = {err[k]:.6g} {'<=' if holds else 'exceeds'} its envelope "
              f"{bound[k]:.6g} (decay rate {rate:.4g}, asymptotic band {asym:.3g}, settling "
              f"time {t_s:.4g}); final error {err[-1]:.6g}")
    return PropertyResult("center_tracks_optimum", thm, holds, float(err[k]), float(bound[k]),
                          detail, float(t[k]), run.premises() if run.record_every == 1 else {})


#: step refinement of :func:`center_tracks_optimum_as_h_to_0`
REFINE = 4


def center_tracks_optimum_as_h_to_0(case, *, levels: int = 3, cache=None,
                                    t_end: float | None = None, records: int = 4000,
                                    alpha: float | None = None, beta: float | None = None,
                                    backend: str = "sympy") -> PropertyResult:
    """The centre claim of the theorem in the continuous-time limit, by step refinement.

    :func:`center_tracks_optimum` tests the discrete scheme at one h; its envelope
    leaves out what the sign terms do to the centre: the proof of Theorem theoremswarm
    uses Σ_i sgn(Σ_j ∂V_ij/∂x_i) = 0, and if that holds in the continuous-time limit
    the discrete sign sum still chatters with an O(h) bias (explicit Euler of a
    sliding mode).  So the case is run at h, h/4, ..., h/4^(levels−1) and the excess
    ε(h) = max_k (‖x̄ − x*‖ − envelope)⁺ is compared: an O(h) (or O(h^½)) error of the
    scheme shrinks at least by 4^(−½) = ½ per refinement, an error of the limit does
    not.  holds: ε at the finest h is 0, or shrinks by a factor <= ½ at every
    refinement; fails: ε shrinks by less than a factor ¾ per refinement on average
    (order p < 0.21 in ε ~ h^p) — the error persists as h → 0; otherwise undecided.
    Records are kept every few steps (about ``records`` per run); ``alpha``/``beta``
    are run-time gains as in :func:`run_case`."""
    problem = _problem_of(case)
    if t_end is not None:
        problem = with_overrides(problem, t_end=t_end)
    dt0 = problem.simulation.dt
    T = problem.simulation.t_end
    ex, runs = [], []
    for lvl in range(levels):
        dt = dt0 / REFINE ** lvl
        every = max(1, int(round(T / dt / records)))
        run = run_case(problem, dt=dt, cache=cache, record_every=every, alpha=alpha,
                       beta=beta, backend=backend)
        if not run.in_class:
            return PropertyResult("center_tracks_optimum_as_h_to_0", _thm(run), None, math.nan,
                                  math.nan, "premise fails: costs outside the class", None, {})
        t, err, bound, *_ = _center_envelope(run)
        ex.append(float(max(0.0, np.max(err - bound))))
        runs.append(run)
    thm = _thm(runs[0])
    ratios = [b / a if a > 0 else 0.0 for a, b in zip(ex[:-1], ex[1:])]
    p = (math.log(ex[0] / ex[-1]) / math.log(REFINE ** (levels - 1))
         if ex[-1] > 0 and ex[0] > 0 else math.inf)
    hs = ", ".join(f"h={dt0 / REFINE ** j:.3g}: {e:.4g}" for j, e in enumerate(ex))
    if ex[-1] == 0.0 or all(r <= 0.5 for r in ratios):
        holds = True
        detail = f"excess over the envelope vanishes with h ({hs}; order {p:.2f})"
    elif p < math.log(4 / 3) / math.log(REFINE):
        holds = False
        detail = (f"excess over the envelope does not vanish as h -> 0 ({hs}; order {p:.2f}): "
                  f"an error of the continuous-time closed loop, not of the time step")
    else:
        holds = None
        detail = f"undecided: excess shrinks slowly ({hs}; order {p:.2f})"
    fine = runs[-1]
    return PropertyResult("center_tracks_optimum_as_h_to_0", thm, holds, ex[-1], 0.0, detail,
                          None, {"gain condition along the run (finest h)":
                                 fine.gain_condition.holds,
                                 "costs in the class (grad f_i = sigma x + g_i(t))": True})
