"""Checks of the theorems' premises on the user's own costs.

* Assumption (as1): f_i strongly convex in x (checked over the spec's region
  |x_k| <= checks.x_box, t in [0, t_end]) with a lower bound on the modulus;
* the premise of Theorems theoremswarm and theoremswarmdouble: ∇f_i = σ x_i + g_i(t)
  with one σ shared by all agents (then H_i = σ I for every agent);
* Remarks Remarkboundsingle / after theoremswarmdouble: g_i, ġ_i, g̈_i bounded on the horizon;
* Definition (defswarm) on the potential (sampled).

Every verdict says how it was obtained: ``exact`` (constant Hessian, exact
arithmetic), ``certified`` (interval arithmetic, branch and bound), ``sampled``
(numbers at random points, not a proof).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import sympy as sp

from symbolic import guard
from .defswarm import per_spacing, per_spacing_summary
from .derive import Derivation
from .convexity import region_lambda_min, rewrite_hyperbolic, uniform_modulus
from .intervals import Box, maximize
from .reporting import TextAsMarkdown, budget_text

N_SAMPLES = 200
#: own deadline (s) of each guarded step that can only refute (x*-exists, limits): one
#: that runs out forgoes the refutation, the verdict stays "not established"
XSTAR_SECONDS = 1.0

#: in-process caches: as1 per distinct (Hessian, region), g-bounded per distinct (g, horizon)
_AS1_CACHE: dict = {}
_G_CACHE: dict = {}


@dataclass(frozen=True)
class Verdict(TextAsMarkdown):
    label: str            # "as1", "affine-gradient", "shared-sigma", "g-bounded", "defswarm"
    agent: int | None
    holds: bool | None    # None: not decided
    method: str           # exact | certified | sampled
    detail: str

    def to_text(self) -> str:
        who = f"agent {self.agent}" if self.agent is not None else "all agents"
        mark = {True: "holds", False: "FAILS", None: "unknown"}[self.holds]
        return f"  [{mark:>7}] {self.label:<16} {who:<11} ({self.method}) {self.detail}"


SKIPPED_TEXT = ("assumptions: NOT CHECKED (--no-checks): no verdict on Assumption as1, the "
                "premise grad f_i = sigma x_i + g_i(t), g_i or Definition defswarm was computed")


@dataclass(frozen=True)
class AssumptionReport(TextAsMarkdown):
    verdicts: tuple[Verdict, ...]
    sigma: sp.Expr | None
    g: tuple[sp.ImmutableMatrix, ...] | None
    applies: dict = field(default_factory=dict)  # theorem label -> (bool, reasons)
    diagnoses: tuple = ()  # symbolic.diagnostics.Diagnosis: where and why a premise fails
    skipped: bool = False  # --no-checks: nothing was computed, nothing is claimed
    #: e.g. "used the default values of w" (costs with [parameters]: the verdicts are for
    #: the spec's values only, not over the declared ranges)
    notes: tuple[str, ...] = ()

    def to_text(self) -> str:
        if self.skipped:
            return SKIPPED_TEXT
        lines = ["assumptions (region |x_k| <= x_box, t in [0, t_end]):"]
        lines += [f"  note: {n}" for n in self.notes]
        lines += [v.to_text() for v in self.verdicts]
        if self.sigma is not None and self.g is not None:
            lines.append(f"  grad f_i = sigma x_i + g_i(t) with sigma = {self.sigma}:")
            for i, g in enumerate(self.g, start=1):
                lines.append(f"    g_{i}(t) = [{', '.join(str(e) for e in g)}]")
        for thm, (ok, reasons) in self.applies.items():
            lines.append(f"  Theorem {thm}: " + ("premises on the costs hold" if ok else
                         "does NOT apply to these costs: " + "; ".join(reasons)))
        if self.diagnoses:
            lines.append("diagnoses:")
            lines += [f"  {d.to_text()}" for d in self.diagnoses]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        return {
            "skipped": self.skipped,
            "verdicts": [v.__dict__ for v in self.verdicts],
            "sigma": None if self.sigma is None else str(self.sigma),
            "g": None if self.g is None else [[str(e) for e in g] for g in self.g],
            "applies": {k: {"applies": ok, "reasons": r} for k, (ok, r) in self.applies.items()},
            "diagnoses": [d.to_dict() for d in self.diagnoses],
            "notes": list(self.notes),
        }


def _region(der: Derivation):
    p = der.problem
    b = p.checks.x_box
    bounds = {s: (-b, b) for s in der.symbols.x}
    bounds[der.symbols.t] = (0.0, p.simulation.t_end)
    return bounds


def _sample_points(der: Derivation, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    bounds = _region(der)
    syms = list(bounds)
    lo = np.array([bounds[s][0] for s in syms])
    hi = np.array([bounds[s][1] for s in syms])
    pts = lo + (hi - lo) * rng.random((n, len(syms)))
    corners = [lo, hi, (lo + hi) / 2]
    return syms, np.vstack([pts] + corners)


def _depends_on(expr, syms) -> bool:
    return bool(expr.free_symbols & set(syms))


def _strong_convexity(der: Derivation, a) -> Verdict:
    """as1 for one agent; computed once per distinct Hessian and region (in-process)."""
    key = (a.hessian, _region_key(der))
    v = _AS1_CACHE.get(key)
    if v is None:
        v = _kept(_AS1_CACHE, key, lambda: _strong_convexity_uncached(der, a))
    return v if v.agent == a.i else replace(v, agent=a.i)


def _kept(cache: dict, key, compute):
    """``compute()``, kept in ``cache`` unless a guarded step ran out meanwhile
    (:func:`symbolic.guard.unknown_count`): a verdict cut short by one command's budget
    is not the answer for the next call."""
    before = guard.unknown_count()
    v = compute()
    if guard.unknown_count() == before:
        cache[key] = v
    return v


def _strong_convexity_uncached(der: Derivation, a) -> Verdict:
    H = a.hessian
    xs, t = der.symbols.x, der.symbols.t
    if not _depends_on(H, list(xs) + [t]):
        Hn = np.array(H.evalf(30).tolist(), dtype=float)
        eig = np.linalg.eigvalsh(0.5 * (Hn + Hn.T))
        mu = float(eig.min())
        margin = 1e-12 * max(1.0, float(np.abs(eig).max()))
        if mu > margin:
            return Verdict("as1", a.i, True, "exact", f"constant Hessian, modulus = {mu:.6g}")
        return Verdict("as1", a.i, False, "exact",
                       f"constant Hessian with smallest eigenvalue {mu:.6g} (not strongly convex)")
    # the certificates run guarded (symbolic.guard): one that runs out is "not
    # established (budget)", never a modulus; a branch and bound cut short by the
    # command's budget still returns a rigorous (if loose) bound
    uniform = guard.guarded(uniform_modulus, H, (*xs, t), op="uniform modulus")
    uniform, why = (None, budget_text(uniform)) if isinstance(uniform, guard.Unknown) else uniform
    if uniform is not None and uniform.lower > 0:
        return Verdict("as1", a.i, True, "certified",
                       f"uniform modulus >= {uniform.lower:.6g} for all x, t ({uniform.how})")
    lower = guard.guarded(_certified_lambda_min, der, H, op="region bound")
    region_note = ""
    if isinstance(lower, guard.Unknown):
        lower, region_note = None, f"; a certified bound on the region: {budget_text(lower)}"
    no_mu = _uniform_modulus_fails(der, H)
    if no_mu is not None:
        extra = "" if lower is None or lower <= 0 else \
            f" (on the region only, modulus >= {lower:.6g} is certified)"
        return Verdict("as1", a.i, False, "limit", no_mu + extra)
    if lower is not None and lower > 0:
        return Verdict("as1", a.i, None, "certified",
                       f"modulus >= {lower:.6g} on the region (Gershgorin, interval arithmetic); "
                       "a uniform modulus over all x (as Assumption as1 states) is not established"
                       + (f": {why}" if why else ""))
    syms, pts = _sample_points(der, N_SAMPLES, seed=1)   # not per agent: cached per H
    f = sp.lambdify(syms, H, "numpy")
    worst, where = math.inf, None
    for p in pts:
        Hn = np.asarray(f(*p), dtype=float)
        if not np.all(np.isfinite(Hn)):
            return Verdict("as1", a.i, False, "sampled",
                           f"Hessian not finite at {_fmt_point(syms, p)}")
        e = float(np.linalg.eigvalsh(0.5 * (Hn + Hn.T)).min())
        if e < worst:
            worst, where = e, p
    if worst <= 0:
        return Verdict("as1", a.i, False, "sampled",
                       f"Hessian has eigenvalue {worst:.6g} <= 0 at {_fmt_point(syms, where)}")
    note = "" if lower is None else f"; certified Gershgorin bound only {lower:.3g}"
    return Verdict("as1", a.i, None, "sampled",
                   f"smallest eigenvalue {worst:.6g} over {len(pts)} points, not "
                   f"certified{note}{region_note}")


def _fmt_point(syms, p) -> str:
    return "(" + ", ".join(f"{s}={float(v):.6g}" for s, v in zip(syms, p)) + ")"


def _certified_lambda_min(der: Derivation, H) -> float | None:
    bounds = _region(der)
    return region_lambda_min(H, Box(tuple(bounds), tuple(bounds.values())))


def _region_key(der: Derivation) -> tuple:
    p = der.problem
    return (p.checks.x_box, p.simulation.t_end, der.symbols.x, der.symbols.t)


def _affine_form(der: Derivation):
    """σ per agent if H_i = σ_i I is constant, else the term that breaks it (computed once
    per distinct Hessian)."""
    verdicts, sigmas, seen = [], [], {}
    for a in der.agents:
        if a.hessian not in seen:
            seen[a.hessian] = _affine_hessian(der, a.hessian)
        holds, why, sigma = seen[a.hessian]
        if holds:
            verdicts.append(Verdict("affine-gradient", a.i, True, "exact",
                                    f"grad f = {sigma} x + g_{a.i}(t)"))
        else:   # False: the entry that breaks it; None: a guarded step ran out
            verdicts.append(Verdict("affine-gradient", a.i, holds,
                                    "exact" if holds is False else "open", why))
        sigmas.append(sigma)
    return verdicts, sigmas


def _simplified(e):
    """``e`` simplified (exact), or the :class:`~symbolic.guard.Unknown` when the guarded
    simplify ran out; numbers are returned as they are."""
    return e if e.is_Number else guard.simplify(e, fallback=lambda u: u)


def _affine_hessian(der: Derivation, H):
    """(True, "", σ) when H = σI with σ constant; (False, the entry that breaks it,
    None); or (None, what was not established, None) when a guarded simplify that
    decides an entry ran out (:mod:`symbolic.guard`)."""
    xs, t = der.symbols.x, der.symbols.t
    m = len(xs)
    h11 = None
    for r in range(m):
        for c in range(m):
            e = H[r, c]
            dep = _varies_in(e, (*xs, t))
            if dep is None:      # the cheap test could not decide: simplify (slow, exact)
                e = _simplified(e)
                if isinstance(e, guard.Unknown):
                    return None, (f"whether H[{r + 1},{c + 1}] depends on x or t: "
                                  f"{budget_text(e)}"), None
                dep = sorted((s for s in e.free_symbols & (set(xs) | {t})), key=str)
            if dep:
                shown = rewrite_hyperbolic(e)
                return False, (f"H[{r + 1},{c + 1}] = {shown} depends on "
                               f"{', '.join(map(str, dep))}"), None
            e = _simplified(e)
            if isinstance(e, guard.Unknown):
                return None, f"the constant H[{r + 1},{c + 1}]: {budget_text(e)}", None
            if r != c and e != 0:
                return False, f"H[{r + 1},{c + 1}] = {e} (must be 0 for grad = sigma x + g(t))", None
            if r == c:
                h11 = e if h11 is None else h11     # (1, 1) comes first
                if e != h11:
                    return False, f"H[{r + 1},{r + 1}] = {e} differs from H[1,1] = {H[0, 0]}", None
    # σ exact: a rational as it is (nsimplify would round 50000001/50000000 to 1, a
    # different σ); another constant in a simpler exact form if nsimplify finds one
    return True, "", h11 if h11.is_Rational else guard.nsimplify(h11, fallback=h11)


#: two points per variable at which a Hessian entry is compared (exact rationals)
_BASE, _OTHER = sp.Rational(3, 7), sp.Rational(11, 13)


def _varies_in(e, variables):
    """The variables ``e`` provably depends on: two points differing in that variable only
    give values whose 30-digit evaluations differ by far more than their error; [] when
    ``e`` has none of them (constant); None when no variable could be shown to matter
    (simplification must decide)."""
    free = [v for v in variables if v in e.free_symbols]
    if not free:
        return []
    base = {v: _BASE for v in free}
    found = []
    try:
        e0 = sp.N(e.xreplace(base), 30)
        for v in free:
            e1 = sp.N(e.xreplace({**base, v: _OTHER}), 30)
            if e0.is_Number and e1.is_Number and e0.is_finite and e1.is_finite and \
                    abs(e1 - e0) > sp.Float("1e-15", 30) * (1 + abs(e0)):
                found.append(v)
    except (TypeError, ValueError, ArithmeticError):
        return None
    return found or None


def _g_bounded(der: Derivation, i: int, g: sp.ImmutableMatrix, ran_out: bool = False) -> Verdict:
    """Remark Remarkboundsingle's premise for agent i (once per distinct g and horizon).
    ``ran_out``: a guarded simplification of g_i = ∇f_i − σx ran out (:func:`_sigma_g`);
    if x then still shows in g_i, its bound is "not established (budget)"."""
    left = sorted(map(str, g.free_symbols & set(der.symbols.x)))
    if left:           # x cancels in grad f_i - sigma x, but its simplification did not show it
        why = ("not established (budget): its simplification ran out" if ran_out else
               "not established: the simplification did not cancel it")
        return Verdict("g-bounded", i, None, "open",
                       f"g_{i}(t) = grad f_i - sigma x still shows {', '.join(left)}: {why}")
    key = (g, der.symbols.t, der.problem.simulation.t_end)
    got = _G_CACHE.get(key)
    if got is None:
        got = _kept(_G_CACHE, key, lambda: _g_bounded_uncached(der, g))
    holds, method, detail = got
    return Verdict("g-bounded", i, holds, method, detail.replace("{i}", str(i)))


def _g_bounded_uncached(der: Derivation, g: sp.ImmutableMatrix):
    t = der.symbols.t
    T = der.problem.simulation.t_end
    parts = {"g": g, "g'": g.diff(t), "g''": g.diff(t, 2)}
    bounds = {}
    method = "certified"
    partial = False
    for name, expr in parts.items():
        b = _certified_sup_abs(expr, t, T)
        if isinstance(b, tuple):          # a rigorous bound, the search cut by the budget
            b, partial = b[0], True
            if not math.isfinite(b):
                return None, "open", (f"|{name}_{{i}}(t)| over [0, {T:g}]: not established "
                                      "(budget): the branch and bound was cut before a "
                                      "finite bound")
        if b is None:
            method = "sampled"
            ts = np.linspace(0.0, T, 2001)
            f = sp.lambdify(t, expr, "numpy")
            vals = np.array([np.asarray(f(tt), dtype=float).ravel() for tt in ts])
            if not np.all(np.isfinite(vals)):
                bad = ts[np.where(~np.all(np.isfinite(vals), axis=1))[0][0]]
                return False, "sampled", f"{name}_{{i}}(t) is not finite at t = {bad:.6g}"
            b = float(np.abs(vals).max())
        elif not math.isfinite(b):
            return False, "certified", f"no finite bound on |{name}_{{i}}(t)| over [0, {T:g}]"
        bounds[name] = b
    detail = ", ".join(f"max|{k}| <= {v:.4g}" for k, v in bounds.items())
    note = " (rigorous, not tight: the branch and bound was cut by the budget)" if partial else ""
    return True, method, f"{detail} on [0, {T:g}]{note}"


def _certified_sup_abs(expr, t, T):
    """A rigorous upper bound on max |expr| over [0, T] (branch and bound), ``(bound,)``
    when the command's budget cut the search short (still rigorous), or None."""
    try:
        res = maximize(list(expr), Box((t,), ((0.0, T),)), tol=1e-3, max_boxes=4000,
                       combine="max_abs")
    except (TypeError, NotImplementedError, ValueError):
        return None
    return (float(res.upper),) if res.budget else float(res.upper)


def _defswarm(der: Derivation) -> list[Verdict]:
    """Definition (defswarm) item by item for initial and non-initial pairs
    (:func:`symbolic.defswarm.items`, the computation the proof claims use too), for
    each distinct d_ij of a per-pair spacing (:func:`symbolic.defswarm.per_spacing`;
    labels ``defswarm 1 initial d=1.5``, details naming the pairs), and a summary
    verdict ``defswarm`` for the definition as printed (a failure names (i, j, d_ij))."""
    groups = per_spacing(der.problem)
    out = []
    for g in groups:
        tag = "" if not g.pairs else f" d={g.d:g}"
        who = "" if not g.pairs else f", d_ij = {g.d:g} ({g.who})"
        out += [Verdict(f"defswarm {i.item} {i.pair}{tag}" + ("" if i.printed else
                                                                " (not printed)"), None,
                        i.holds, i.method, f"{i.pair} pairs{who}: {i.text}: {i.detail}")
                for i in g.items]
    holds, text = per_spacing_summary(groups)
    its = [i for g in groups for i in g.items if i.printed]
    methods = {i.method for i in its if i.holds is not True}
    method = "open" if "open" in methods else "sampled" if "sampled" in methods else "exact"
    out.append(Verdict("defswarm", None, holds, method, f"{der.potential.kind} potential: {text}"))
    return out


def _uniform_modulus_fails(der: Derivation, H) -> str | None:
    """A reason why no uniform μ > 0 exists over all x (Assumption as1 is "for all x, t"):
    a diagonal entry of H (an upper bound on λ_min) tends to ≤ 0 as one coordinate
    tends to ±∞ with the others at 0, t = 0."""
    xs, t = der.symbols.x, der.symbols.t
    for k in range(H.shape[0]):
        e = H[k, k]
        if sp.count_ops(e) > 200:
            continue
        for x in xs:
            if x not in e.free_symbols:
                continue
            e1 = e.xreplace({y: 0 for y in xs if y != x}).xreplace({t: 0})
            if e1.is_polynomial(x):
                roots = [z for z in sp.Poly(e1, x).real_roots()] if sp.degree(e1, x) > 0 else []
                if roots:
                    return (f"H[{k + 1},{k + 1}] = {e} vanishes at {x} = {roots[0]} (other "
                            "coordinates 0, t = 0): λ_min(H) ≤ 0 there, so no modulus μ > 0")
            for direction in (sp.oo, -sp.oo):
                if not _may_tend_to_nonpositive(e1, x, direction):
                    continue      # sp.limit is slow; skipping it only forgoes a refutation
                try:              # guarded: one that runs out only forgoes a refutation
                    lim = guard.guarded(sp.limit, e1, x, direction, op="limit",
                                        seconds=XSTAR_SECONDS)
                except (NotImplementedError, ValueError, TypeError):
                    continue
                if isinstance(lim, guard.Unknown):
                    continue
                if lim.is_number and lim.is_real and lim <= 0:
                    return (f"H[{k + 1},{k + 1}] = {e} tends to {lim} as {x} → {direction} "
                            f"(other coordinates 0, t = 0): inf λ_min(H) ≤ {lim}, so no uniform "
                            "modulus μ > 0 exists")
    return None


def _may_tend_to_nonpositive(e, x, direction) -> bool:
    """A cheap (non-rigorous) filter before ``sp.limit``: e at x = ±40 and ±80 is small or
    negative, or not a finite number.  It only decides whether the exact limit is tried."""
    vals = []
    for r in (40, 80):
        try:
            v = sp.N(e.xreplace({x: r if direction is sp.oo else -r}), 15)
        except (TypeError, ValueError, ArithmeticError):
            return True
        if not (v.is_Number and v.is_finite and v.is_real):
            return True
        vals.append(float(v))
    return min(vals) <= 1e-3 or vals[1] < 0.5 * vals[0]


def x_star_exists(der: Derivation, report_verdicts, sigma) -> Verdict:
    """x*(t), the minimiser of Σ_j f_j(x, t) (Lemma lem-intro-gradzero, Eq. xvoptimal),
    exists (and is unique): in closed form under the premise (σ > 0 shared), or from a
    uniform modulus (every H_i ≥ μ_i I > 0 for all x, t — constant, or certified by
    :func:`symbolic.convexity.uniform_modulus`: the team cost is strongly convex, hence
    coercive);
    refuted when a component of Σ_j ∇f_j(x, t) has a fixed sign for all x (it never
    vanishes, as 6 e^{rx} for f = exp(rx) + ry²)."""
    if sigma is not None and sigma.is_positive:
        return Verdict("x*-exists", None, True, "exact",
                       f"x*(t) = -sum_j g_j(t) / (N sigma), sigma = {sigma} (closed form)")
    as1 = [v for v in report_verdicts if v.label == "as1"]
    if as1 and all(v.holds is True for v in as1):      # holds only with a uniform modulus
        exact = all(v.method == "exact" for v in as1)
        return Verdict("x*-exists", None, True, "exact" if exact else "certified",
                       ("every H_i is constant with modulus > 0" if exact else
                        "every H_i has a certified uniform modulus > 0 for all x, t")
                       + ": the team cost is strongly convex (coercive), so a unique minimiser "
                       "exists for every t")
    team = _team_modulus(der)
    if team is not None:
        return Verdict("x*-exists", None, True, "certified",
                       f"the team Hessian sum_j H_j has a certified uniform modulus >= "
                       f"{team.lower:.6g} for all x, t ({team.how}): the team cost is strongly "
                       "convex (coercive), so a unique minimiser exists for every t")
    G = sp.zeros(len(der.symbols.x), 1)
    for a in der.agents:
        G += a.grad
    ran_out = []
    for k in range(G.shape[0]):
        # each step guarded (XSTAR_SECONDS): one that runs out only forgoes a refutation.
        # The sign is SymPy's proof on the simplified component, or on the component as
        # it is when simplify ran out (sound either way, only less often found)
        e = guard.simplify(G[k], fallback=lambda u: u, seconds=XSTAR_SECONDS)
        if isinstance(e, guard.Unknown):
            ran_out.append((k, e))
            e = G[k]
        sign = guard.guarded(_fixed_sign, e, op="sign", seconds=XSTAR_SECONDS)
        if isinstance(sign, guard.Unknown):
            ran_out.append((k, sign))
        elif sign:
            return Verdict("x*-exists", None, False, "exact",
                           f"component {k + 1} of sum_j grad f_j(x, t) = {e} is never 0 "
                           "(sign fixed for all real x, t): no minimiser x*(t) exists")
    why = ""
    if ran_out:
        k, u = ran_out[0]
        why = (f"; whether component {k + 1} of sum_j grad f_j has a fixed sign: "
               f"{budget_text(u)}")
    return Verdict("x*-exists", None, None, "open",
                   "the team cost has no certified uniform modulus and sum_j grad f_j = 0 was "
                   "not solved: existence of x*(t) is not established" + why)


def _team_modulus(der: Derivation):
    """A certified uniform modulus μ > 0 of the team Hessian Σ_j H_j(x, t) for all x, t
    (:func:`symbolic.convexity.uniform_modulus`, guarded), or None: the team cost may be
    strongly convex when some f_i alone is not (a sum strongly convex only jointly)."""
    xs, t = der.symbols.x, der.symbols.t
    H = sp.zeros(len(xs), len(xs))
    for a in der.agents:
        H += a.hessian
    got = guard.guarded(uniform_modulus, sp.ImmutableMatrix(H), (*xs, t), op="uniform modulus")
    if isinstance(got, guard.Unknown):
        return None
    mod, _why = got
    return mod if mod is not None and mod.lower > 0 else None


def _fixed_sign(e) -> bool:
    """True when SymPy proves ``e`` > 0 or < 0 for all real values of its symbols."""
    return bool(e.is_positive or e.is_negative)


def check_assumptions(der: Derivation, *, cache: bool = True) -> AssumptionReport:
    """Every verdict of the module docstring for ``der``.  With ``cache`` (default) a report
    computed before for the same spec content by the same checking code is reused
    (in-process, and on disk: :mod:`symbolic.check_cache`); the verdicts are the same
    either way (σ and g_i are recomputed from ``der``, never read from the cache)."""
    if not cache:
        return _check_uncached(der)
    from .check_cache import cached_report
    return cached_report(der, _check_uncached, report_payload, revive_report)


def cached_assumptions(der: Derivation) -> AssumptionReport | None:
    """The report computed before for ``der``'s spec (in-process or disk cache), or None;
    never computes."""
    from .check_cache import peek
    return peek(der, revive_report)


def skipped_report(der: Derivation) -> AssumptionReport:
    """The report of ``--no-checks``: no verdict computed, none claimed."""
    return AssumptionReport((), None, None, {}, (), skipped=True)


def _sigma_g(der: Derivation, sigmas):
    """(σ, g_i) when every agent has H_i = σI with one σ, else (None, None).  g_i =
    ∇f_i − σx simplified (guarded: expanded, or as it is, when simplify runs out; x then
    cancels only if the expansion shows it, and :func:`_g_bounded` says so)."""
    if any(s is None for s in sigmas) or len(set(sigmas)) != 1:
        return None, None
    sigma, xs = sigmas[0], der.symbols.xvec

    def tidy(e):
        return guard.simplify(e, fallback=lambda u: guard.expand(e, fallback=e))
    return sigma, tuple(sp.ImmutableMatrix((a.grad - sigma * xs).applyfunc(tidy))
                        for a in der.agents)


def report_payload(rep: AssumptionReport) -> dict:
    """The JSON-able part of a report (for the disk cache; σ and g are not stored)."""
    return {"verdicts": [[v.label, v.agent, v.holds, v.method, v.detail] for v in rep.verdicts],
            "applies": {k: [ok, list(r)] for k, (ok, r) in rep.applies.items()},
            "diagnoses": [[d.code, d.severity, list(d.agents), d.message] for d in rep.diagnoses],
            "premise": rep.sigma is not None}


def revive_report(der: Derivation, payload: dict) -> AssumptionReport:
    """Inverse of :func:`report_payload` for ``der``; raises (KeyError, TypeError,
    ValueError) on a payload of the wrong shape.  σ and g are recomputed from ``der``."""
    from .diagnostics import Diagnosis
    der, notes = _with_defaults(der)

    def _s(x):
        if not isinstance(x, str):
            raise TypeError("expected a string")
        return x
    verdicts = tuple(Verdict(_s(lab), None if ag is None else int(ag),
                             None if h is None else bool(h), _s(m), _s(d))
                     for lab, ag, h, m, d in payload["verdicts"])
    applies = {_s(k): (bool(ok), [_s(x) for x in r]) for k, (ok, r) in payload["applies"].items()}
    diags = tuple(Diagnosis(_s(c), _s(sev), tuple(int(a) for a in ags), _s(msg))
                  for c, sev, ags, msg in payload["diagnoses"])
    sigma = g = None
    if payload["premise"] is True:
        sigma, g = _sigma_g(der, _affine_form(der)[1])
        if sigma is None:
            raise ValueError("cached premise does not match the derivation")
    return AssumptionReport(verdicts, sigma, g, applies, diags, notes=notes)


def _with_defaults(der: Derivation) -> tuple[Derivation, tuple[str, ...]]:
    """``der`` with the cost parameters at the spec's values, and the note saying so
    (the checks are numeric: they do not cover a parameter's declared range)."""
    from .derive import defaults_note, substitute_parameters
    note = defaults_note(der.problem)
    if not note:
        return der, ()
    ranged = [p.name for p in der.problem.parameters if p.min is not None or p.max is not None]
    if ranged:
        note += f" (the declared ranges of {', '.join(ranged)} are not covered)"
    return substitute_parameters(der), (note,)


def _check_uncached(der: Derivation) -> AssumptionReport:
    der, notes = _with_defaults(der)
    # Definition defswarm reads the potential only (cheap, the same for every cost):
    # decided first, so the agents' certificates cannot spend its share of the budget
    defswarm = _defswarm(der)
    seen: dict = {}
    verdicts = []
    distinct = list(dict.fromkeys(a.hessian for a in der.agents))
    for a in der.agents:      # agents with the same Hessian are checked once
        key = a.hessian
        if key not in seen:
            # each distinct Hessian gets its share of what is left of the budget
            left = guard.remaining()
            share = None if left is None else left / max(len(distinct) - len(seen), 1)
            with guard.budget(share if share is None else max(share, 1e-3)):
                seen[key] = _strong_convexity(der, a)
        v = seen[key]
        verdicts.append(v if v.agent == a.i else replace(
            v, agent=a.i, detail=v.detail + f" (same Hessian as agent {v.agent})"))
    affine, sigmas = _affine_form(der)
    verdicts += affine
    sigma, g = None, None
    reasons = []
    if any(v.holds is False for v in verdicts if v.label == "as1"):
        reasons.append("Assumption as1 fails for agent(s) " +
                       ", ".join(str(v.agent) for v in verdicts if v.label == "as1" and v.holds is False))
    broken = [v for v in affine if not v.holds]
    if broken:
        reasons += [f"agent {v.agent}: {v.detail}" for v in broken]
    else:
        distinct = sorted(set(sigmas), key=lambda s: float(s))
        if len(distinct) > 1:
            first = sigmas[0]
            odd = next(k for k, s in enumerate(sigmas, start=1) if s != first)
            msg = f"agent {odd} has sigma = {sigmas[odd - 1]}, agent 1 has sigma = {first}"
            verdicts.append(Verdict("shared-sigma", odd, False, "exact", msg))
            reasons.append(msg)
        else:
            before = guard.unknown_count()
            sigma, g = _sigma_g(der, sigmas)
            ran_out = guard.unknown_count() != before
            verdicts.append(Verdict("shared-sigma", None, True, "exact", f"sigma = {sigma}"))
            for i, gi in enumerate(g, start=1):
                verdicts.append(_g_bounded(der, i, gi, ran_out))
            if sigma <= 0:
                reasons.append(f"sigma = {sigma} is not positive")
    verdicts += defswarm
    verdicts.append(x_star_exists(der, verdicts, sigma))
    if any(v.label == "defswarm" and v.holds is False for v in verdicts):
        reasons.append("the potential violates Definition defswarm")
    ok = not reasons
    thm = "theoremswarm" if der.problem.dynamics == "single" else "theoremswarmdouble"
    report = AssumptionReport(tuple(verdicts), sigma, g, {thm: (ok, reasons)}, notes=notes)
    from .diagnostics import diagnose
    return replace(report, diagnoses=diagnose(der, report))
