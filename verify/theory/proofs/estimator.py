"""The estimator laws' theorem (symbolic.law.estimator; docs/design.md "Estimator laws"):
its hypotheses and steps as claims, judged with the vocabulary, budget and propagation of
the paper's theorems (:mod:`verify.theory.proofs.status`).  Not in the paper: the
argument is the cascade of distributed average tracking (Chen, Cao & Ren, IEEE TAC 2012)
and a Newton step for Σ_j f_j.

Let y_i = ŷ_i (one component), δ_i = ṙ_i − mean_j ṙ_j, V = ½ Σ_i (y_i − ȳ)².  Steps:

* ``E.sum``: the rate is odd, so Σ_i dζ_i/dt = 0 and Σ_i ŷ_i = Σ_i r_i for all t;
* ``E.dat``: V̇ ≤ −(β − ½ Σ_i |δ_i|)(max y − min y) on a connected graph (sampled
  instances: the Hölder step and the path bound Σ_edges |y_i − y_j| ≥ max y − min y);
* ``E.finite``: with ``E.H.gain`` (β − ½ Σ|δ_i| ≥ k > 0 from some t₀ on), V̇ ≤ −k√(2V/N)
  and V = 0 after t₀ + √(2N V(t₀))/k (the comparison solution, exact);
* ``E.invert``: (1/N) Σ_j H_j ⪰ min_j μ_j I (as1), so φ̂ is defined once the estimates
  agree;
* ``E.rond``: the swarm terms sum to 0 (Eq. rondVijrelation, or Σ_i Σ_j (x_i − x_j) = 0);
* ``E.track``: then dx̄/dt = φ̂ and g = Σ_j ∇f_j(x̄, t) obeys dg/dt = −τ g (exact, for a
  generic symmetric m × m Hessian, m ≤ 2), so ‖x̄ − x*‖ ≤ ‖g‖/(N μ) → 0 (``E.xvbound``);
* swarm variant: ``E.swarm`` (dW/dt = −α Σ_i ‖s_i‖² once the φ̂_i agree), with the
  transient ``E.H.transient`` (φ̂_i bounded until then) W stays finite: ``E.connectivity``,
  ``E.collision``; consensus variant: ``E.consensus`` (the x_i agree, on the graph
  ``E.H.graph``).

``E.H.gain``, ``E.H.transient`` and ``E.H.graph`` are decided along a simulated run
(:func:`verify.theory.check_report.run_check`), never proved.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import sympy as sp

from symbolic import guard

from .claims import CHECKED, NOT_ESTABLISHED, NUMERICAL, PROVED, REFUTED, CheckResult, Claim
from .engine import as1_result, bounded_result, check_G0, check_defswarm, per_spacing_check, \
    xstar_result
from .factory import assumed_claim, custom_claim

THEOREM = "estimator"
#: the hypotheses a simulated run decides (verify.theory.check_report)
RUN_HYPOTHESES = ("E.H.gain", "E.H.transient", "E.H.graph")

from .estimator_graph import CONCLUSIONS, PREMISES  # noqa: E402,F401  (re-exported)


def _odd_rate(law, dynamics) -> CheckResult:
    """E.sum: rate(e) + rate(−e) = 0 for the law's sign function (sgn or σ)."""
    from symbolic.law.program import BETA, E, SGN
    prog = law.program(dynamics)
    block = prog.smoothing
    eps = sp.Symbol("epsilon", positive=True)
    fn = (lambda a: sp.sign(a)) if block is None else (lambda a: block.at(a, eps))
    rate = prog.estimator.rate.replace(SGN, fn)
    total = rate + rate.xreplace({E: -E})
    if total == 0:
        return CheckResult(PROVED, f"rate(e) + rate(-e) = {sp.sstr(total)} identically "
                                   f"(rate = {sp.sstr(rate)}): the sign terms of each edge "
                                   "cancel, so sum_i dzeta_i/dt = 0 and, with zeta_i(0) = 0, "
                                   "sum_i yhat_i = sum_i r_i", scope="general")
    f = sp.lambdify((E, BETA, eps), total, "numpy")
    pts = np.linspace(-5, 5, 41)
    worst = float(np.max(np.abs(f(pts, 1.3, 0.7))))
    return CheckResult(NUMERICAL if worst < 1e-12 else REFUTED,
                       f"rate(e) + rate(-e) at 41 points: max |.| = {worst:.3g}")


def _dat_lemma(samples: int = 300, seed: int = 0) -> CheckResult:
    """E.dat on random instances: connected graphs of N ≤ 6 agents, y, δ with Σδ = 0, β:
    V̇ = Σ_i (y_i − ȳ) δ_i − β Σ_i (y_i − ȳ) Σ_{j∈N_i} sgn(y_i − y_j) ≤
    −(β − ½ Σ|δ_i|)(max y − min y), and max y − min y ≥ √(2V/N)."""
    rng = np.random.default_rng(seed)
    worst = -np.inf
    for _ in range(samples):
        N = int(rng.integers(2, 7))
        A = np.zeros((N, N), bool)
        order = rng.permutation(N)
        for k in range(1, N):                      # a random spanning tree, then extra edges
            a, b = order[k], order[int(rng.integers(0, k))]
            A[a, b] = A[b, a] = True
        extra = rng.random((N, N)) < 0.3
        A |= extra | extra.T
        np.fill_diagonal(A, False)
        y = rng.normal(size=N) * rng.choice([1e-3, 1, 10])
        d = rng.normal(size=N)
        d -= d.mean()
        beta = float(rng.uniform(0, 3))
        yb = y - y.mean()
        sg = np.sign(y[:, None] - y[None, :]) * A
        vdot = yb @ d - beta * yb @ sg.sum(axis=1)
        ptp = y.max() - y.min()
        bound = -(beta - 0.5 * np.abs(d).sum()) * ptp
        V = 0.5 * yb @ yb
        worst = max(worst, vdot - bound, np.sqrt(2 * V / N) - ptp)
    ok = worst <= 1e-9
    return CheckResult(NUMERICAL if ok else REFUTED,
                       f"{samples} random instances (connected graphs, N <= 6): max of "
                       f"lhs - rhs = {worst:.3g}" + ("" if ok else " > 0: a counterexample"),
                       scope="sampled, N <= 6")


def _comparison() -> CheckResult:
    """E.finite's comparison solution: w(t) = (√w0 − k t/2)² solves ẇ = −k √w while
    √w0 − k t/2 ≥ 0 (exact, with s = √w0 − k t/2 ≥ 0)."""
    s, k = sp.symbols("s k", positive=True)
    t = sp.Symbol("t", real=True)
    w = (s - k * t / 2) ** 2
    resid = sp.diff(w, t) + k * (s - k * t / 2)      # √w = s − k t / 2 on the interval
    if guard.expand(resid) == 0:
        return CheckResult(PROVED, "d/dt (sqrt(w0) - k t/2)^2 = -k (sqrt(w0) - k t/2) = "
                                   "-k sqrt(w) exactly; by the comparison lemma V(t) <= w(t), "
                                   "so V = 0 for t >= t0 + 2 sqrt(V(t0)) / k", scope="general")
    return CheckResult(REFUTED, f"residual {resid}")


def _track(mmax: int = 2) -> CheckResult:
    """E.track: with H = Σ_j H_j (symmetric, invertible), q = Σ_j ∂_t∇f_j, g = Σ_j ∇f_j and
    ẋ̄ = −H⁻¹(τ g + q), dg/dt = H ẋ̄ + q = −τ g (exact for generic symbolic m ≤ mmax)."""
    tau = sp.Symbol("tau", positive=True)
    for m in range(1, mmax + 1):
        H = sp.Matrix(m, m, lambda a, b: sp.Symbol(f"h{min(a, b)}{max(a, b)}"))
        q = sp.Matrix(m, 1, lambda a, _: sp.Symbol(f"q{a}"))
        g = sp.Matrix(m, 1, lambda a, _: sp.Symbol(f"g{a}"))
        xdot = -H.LUsolve(tau * g + q)
        resid = H * xdot + q + tau * g
        if any(guard.cancel(e) != 0 for e in resid):
            return CheckResult(REFUTED, f"m = {m}: residual {list(resid)}")
    return CheckResult(CHECKED, f"dg/dt + tau g = 0 exactly for a generic symmetric m x m "
                                f"Hessian sum, m <= {mmax}", scope=f"m <= {mmax}")


def _track_double(mmax: int = 2) -> CheckResult:
    """E.track on a double integrator: with the agents at one (x, v), H = Σ_j H_j, Ḣ =
    Σ_j dH_j/dt, g = Σ_j ∇f_j, ġ = H v + q_t (q_t = Σ_j ∂_t∇f_j), d/dt q_t = g_tt, and
    u = −H⁻¹(Ḣ v + g_tt + 2 ġ + g): g̈ = Ḣ v + H u + g_tt = −2 ġ − g exactly (generic
    symbolic m ≤ mmax)."""
    for m in range(1, mmax + 1):
        H = sp.Matrix(m, m, lambda a, b: sp.Symbol(f"h{min(a, b)}{max(a, b)}"))
        Hd = sp.Matrix(m, m, lambda a, b: sp.Symbol(f"hd{min(a, b)}{max(a, b)}"))
        v, gt, gtt, g = (sp.Matrix(m, 1, lambda a, _, n=n: sp.Symbol(f"{n}{a}"))
                         for n in ("v", "gt", "gtt", "g"))
        gdot = H * v + gt
        u = -H.LUsolve(Hd * v + gtt + 2 * gdot + g)
        resid = Hd * v + H * u + gtt + 2 * gdot + g
        if any(guard.cancel(e) != 0 for e in resid):
            return CheckResult(REFUTED, f"m = {m}: residual {list(resid)}")
    return CheckResult(CHECKED, f"g'' + 2 g' + g = 0 exactly for generic symmetric m x m "
                                f"Hessian sums and their derivatives, m <= {mmax}: g -> 0 "
                                "exponentially (the roots of s^2 + 2 s + 1)",
                       scope=f"m <= {mmax}")


def _second_order_consensus() -> CheckResult:
    """E.consensus on a double integrator: ẍ = −L x − α L ẋ; per Laplacian eigenvalue
    μ > 0 the characteristic s² + α μ s + μ has both roots in Re s < 0 (α > 0)."""
    s_, a, mu = sp.Symbol("s"), sp.Symbol("alpha", positive=True), sp.Symbol("mu", positive=True)
    roots = sp.solve(s_ ** 2 + a * mu * s_ + mu, s_)
    re_sum = guard.simplify(sum(roots))                  # = −α μ < 0
    re_prod = guard.simplify(roots[0] * roots[1])        # = μ > 0
    if re_sum.is_negative and re_prod.is_positive:
        return CheckResult(PROVED, "s^2 + alpha mu s + mu: sum of the roots -alpha mu < 0 and "
                                   "product mu > 0, so both have negative real part (alpha, "
                                   "mu > 0; mu the nonzero Laplacian eigenvalues of a "
                                   "connected graph)", scope="general")
    return CheckResult(NOT_ESTABLISHED, f"sum {re_sum}, product {re_prod}")


def _rond(centre: bool) -> CheckResult:
    """E.rond: the swarm terms' sum is 0: ∂V(‖x_i − x_j‖)/∂x_i + ∂V(‖x_i − x_j‖)/∂x_j = 0
    for any V (m ≤ 3), or (x_i − x_j) + (x_j − x_i) = 0."""
    if not centre:
        return CheckResult(PROVED, "(x_i - x_j) + (x_j - x_i) = 0 for every edge of the "
                                   "undirected graph", scope="general")
    V = sp.Function("V")
    for m in (1, 2, 3):
        a = sp.symbols(f"a0:{m}", real=True)
        b = sp.symbols(f"b0:{m}", real=True)
        r = sp.sqrt(sum((a[k] - b[k]) ** 2 for k in range(m)))
        if any(guard.expand(sp.diff(V(r), a[k]) + sp.diff(V(r), b[k])) != 0 for k in range(m)):
            return CheckResult(REFUTED, f"m = {m}: the gradients do not cancel")
    return CheckResult(CHECKED, "dV_ij/dx_i = -dV_ij/dx_j for a radial V_ij = V(|x_i - x_j|) "
                                "(Eq. rondVijrelation), exactly for m <= 3", scope="m <= 3")


def _swarm() -> CheckResult:
    """E.swarm: with every φ̂_i = φ and Σ_i s_i = 0, Σ_i s_i·(φ − α s_i) = −α Σ‖s_i‖²."""
    alpha = sp.Symbol("alpha", positive=True)
    for N in (2, 3, 4):
        s = sp.symbols(f"s0:{N - 1}", real=True)
        phi = sp.Symbol("phi", real=True)
        ss = list(s) + [-sum(s)]                        # Σ s_i = 0
        lhs = sum(si * (phi - alpha * si) for si in ss)
        if guard.expand(lhs + alpha * sum(si ** 2 for si in ss)) != 0:
            return CheckResult(REFUTED, f"N = {N}")
    return CheckResult(CHECKED, "sum_i s_i (phi - alpha s_i) = -alpha sum_i s_i^2 exactly with "
                                "sum_i s_i = 0 (componentwise)", scope="N <= 4")


def _claim(cid, step, text, res, checker="") -> Claim:
    """A step's claim; ``res`` a CheckResult or a callable giving one (run under the
    command's budget: a step it stops is "not established (budget: ...)")."""
    if callable(res):
        try:
            res = res()
        except guard.Undecided as exc:
            res = CheckResult(NOT_ESTABLISHED, f"not established ({exc.unknown})")
    return Claim(THEOREM, step, text, (), res.verdict, res.evidence, None, (), id=cid,
                 checker=checker, scope=res.scope)


def _run(cid, step, text) -> Claim:
    return Claim(THEOREM, step, text, (), NOT_ESTABLISHED, "not established without a "
                 "simulated run (decided along one by `tvswarm check`, never proved)", None, (),
                 id=cid, checker="run")


def claims(ctx, law) -> list[Claim]:
    """The estimator theorem's claims for the spec of ``ctx`` under ``law``."""
    prob = ctx.derivation.problem
    est = law.program(prob.dynamics).estimator
    centre, dbl = est.centre, est.velocity
    out = [
        custom_claim("E.H.as1", THEOREM, "as1", "each f_i is mu_i-strongly convex and C^2 in x "
                     "for all x, t (a certified uniform modulus)", as1_result(ctx.assumptions),
                     generic=False, spec_test="assumptions.as1"),
        custom_claim("E.H.gradzero", THEOREM, "x* exists", "the team cost sum_j f_j(., t) has a "
                     "unique minimiser x*(t), sum_j grad f_j(x*, t) = 0",
                     xstar_result(ctx.assumptions), generic=False,
                     spec_test="assumptions.x*-exists"),
        custom_claim("E.H.G0", THEOREM, "G0-connected", "the graph G(0) is connected",
                     bounded_result(check_G0, prob, op="G(0)"), generic=False,
                     spec_test="check_G0"),
        assumed_claim("E.H.solutions", THEOREM, "solutions", "Filippov solutions of the "
                      "discontinuous closed loop exist and the Lyapunov arguments apply",
                      "assumed, as for the paper's theorems"),
        _run("E.H.gain", "gain-estimator", "beta > (1/2) sum_i |dr_iq/dt - mean_j dr_jq/dt| "
             "for every component q, from some time t0 on (the signals after the centre "
             "estimate agrees)"),
        _claim("E.sum", "zero-sum", "sum_i dzeta_i/dt = 0, so sum_i yhat_i = sum_i r_i",
               lambda: _odd_rate(law, prob.dynamics), "estimator.odd_rate"),
        _claim("E.dat", "dat-lemma", "dV/dt <= -(beta - (1/2) sum_i |delta_i|)(max y - min y) "
               "and max y - min y >= sqrt(2V/N) on a connected graph", _dat_lemma,
               "estimator.dat_lemma"),
        _claim("E.finite", "finite-time", "the estimates agree (yhat_i = mean_j r_j) in finite "
               "time after t0", _comparison, "estimator.comparison"),
        _claim("E.invert", "invertible", "(1/N) sum_j H_j >= min_j mu_j I: the Newton step "
               "phihat = -Hhat^{-1} phat is defined once the estimates agree",
               CheckResult(PROVED, "a sum of mu_j-strongly convex functions is (sum_j mu_j)-"
                                   "strongly convex (E.H.as1)", scope="general")),
        _claim("E.rond", "swarm terms sum to 0", "sum_i s_i = 0" if centre else
               "sum_i sum_j (x_i - x_j) = 0", lambda: _rond(centre), "estimator.rond"),
        (_claim("E.track", "Newton step", "d^2xbar/dt^2 = phihat, and g = sum_j grad f_j"
                "(xbar, t) obeys g'' + 2 g' + g = 0", _track_double, "estimator.track")
         if dbl else
         _claim("E.track", "Newton step", "dxbar/dt = phihat, and g = sum_j grad f_j(xbar, t) "
                "obeys dg/dt = -tau g", _track, "estimator.track")),
        _claim("E.xvbound", "tracking", "|xbar - x*| <= |g| / (N mu) -> 0 exponentially",
               CheckResult(PROVED, "strong convexity of sum_j f_j (E.H.as1) and "
                                   "sum_j grad f_j(x*) = 0 (E.H.gradzero)", scope="general")),
    ]
    if centre:
        out += [
            custom_claim("E.H.defswarm", THEOREM, "defswarm", "the potential meets Definition "
                         "defswarm", bounded_result(per_spacing_check, ctx.derivation,
                                                    check_defswarm, op="defswarm"),
                         generic=False, spec_test="check_defswarm"),
            _run("E.H.transient", "transient", "phihat_i stays bounded until the estimates "
                 "agree (Hhat_i invertible), so W stays finite on [0, T]: dW/dt <= "
                 "sum_i |phihat_i - mean phihat|^2 / (4 alpha)"),
            _claim("E.swarm", "dW/dt", "dW/dt = -alpha sum_i |s_i|^2 once the estimates agree",
                   _swarm, "estimator.swarm"),
            _claim("E.W.bounded", "W bounded", "W(t) <= W(T) for t >= T: W stays bounded",
                   CheckResult(PROVED, "W is finite at T (E.H.transient) and non-increasing "
                                       "after it (E.swarm)", scope="general")),
            _claim("E.connectivity", "connectivity", "initial neighbours stay within R",
                   CheckResult(PROVED, "V -> oo as r -> R- for initial pairs and W bounded "
                                       "(as Theorem theoremswarm's step)", scope="general")),
            _claim("E.collision", "collision", "no two agents collide",
                   CheckResult(PROVED, "V -> oo as r -> 0+ and W bounded", scope="general")),
        ]
    else:
        out += [
            _run("E.H.graph", "graph", "the neighbour graph stays connected along the run"),
            (_claim("E.consensus", "consensus", "the x_i and v_i agree: with equal phihat_i "
                    "the relative motion is x'' = -L x - alpha L x' on a connected graph",
                    _second_order_consensus, "estimator.consensus") if dbl else
             _claim("E.consensus", "consensus", "the x_i agree: with equal phihat_i, "
                    "d(x_i - x_j)/dt is linear consensus -alpha L x on a connected graph",
                    CheckResult(PROVED, "the eigenvalues of -alpha L on the complement of 1 "
                                        "are -alpha lambda_k < 0 on a connected graph",
                                scope="general"))),
            _claim("E.agents", "every agent", "every x_i tracks x*",
                   CheckResult(PROVED, "x_i - xbar -> 0 (E.consensus) and xbar -> x* "
                                       "(E.xvbound)", scope="general")),
        ]
    return out


def run_claim(c: Claim, problem, metrics: dict | None, no_run: str) -> Claim:
    """The verdict of a run hypothesis (:data:`RUN_HYPOTHESES`) from the simulated run's
    metrics (verify.sim.metrics.estimator_metrics): numerical when it holds at the
    recorded samples (at least MIN_SAMPLES), refuted when the run violates it, else not
    established; never proved."""
    from .claims import MIN_SAMPLES
    if c.id not in RUN_HYPOTHESES:
        return c
    if metrics is None or "estimator_beta_required" not in metrics:
        return replace(c, evidence=f"not established: no simulated run ({no_run})")
    n = len(metrics.get("t", ()))
    if n < MIN_SAMPLES:
        return replace(c, evidence=f"not established: {n} recorded samples")
    beta = problem.gains.beta
    ok_run = metrics.get("status") == "ok"
    if c.id == "E.H.gain":
        need, since = metrics["estimator_beta_required"], metrics["estimator_gain_holds_from"]
        if not np.isfinite(need):
            return replace(c, evidence="not established: no finite sampled requirement")
        if need >= beta:
            return replace(c, verdict=REFUTED, reading="along the simulated trajectory", evidence=(
                f"violated along the simulated run: the required beta reaches {need:.6g} "
                f">= beta = {beta:g} in the run's second half (finite differences of the "
                f"records)"))
        return replace(c, verdict=NUMERICAL, evidence=(
            f"holds at the recorded samples from t0 = {since:.4g} on (required beta <= "
            f"{need:.6g} < beta = {beta:g} over the second half; "
            f"{metrics['estimator_beta_required_all']:.6g} over the whole run); sampled, "
            f"not proved"))
    if c.id == "E.H.transient":
        if not ok_run:
            return replace(c, verdict=REFUTED, evidence=f"the run failed: {metrics.get('message')}")
        return replace(c, verdict=NUMERICAL, evidence=(
            "the run stayed finite (every phihat_i finite, no collision, no edge lost); "
            "sampled, not proved"))
    lost = metrics.get("edges_lost", 0)
    lam = metrics.get("lambda2_min", float("nan"))
    if not ok_run or lost or not lam > 0:
        return replace(c, verdict=REFUTED, evidence=f"along the run: status "
                       f"{metrics.get('status')}, {lost} edges lost, min lambda2 = {lam:.3g}")
    return replace(c, verdict=NUMERICAL, evidence=f"connected at every record (min lambda2 = "
                   f"{lam:.3g}); sampled, not proved")
