"""The checking engine: builders, identity / inequality checks, counterexample
search and re-check, and the automatic search for small corrections.

A *builder* is a pure function ``build(model, **variant) -> Built`` that returns the
two sides of one claimed relation for one :class:`~verify.theory.proofs.model.Model`
(one N, m).  ``variant`` holds the options that say how the paper's printed
expression is read (a sign, a factor, Π⊗I_m present or not, ...); the defaults are
the printed expression, so calling a builder with another variant is how a
deliberately wrong (or a corrected) claim is checked.  Builders are registered by
name so that a :class:`~verify.theory.proofs.claims.Counterexample` can be rebuilt and
re-evaluated exactly (:func:`recheck`).

A certificate whose terms rest on a premise about the spec's potential (V ≥ 0) counts on
a spec only once the premise is decided (:mod:`.premises`); else refuted or not established.

Every step runs under :mod:`symbolic.guard` (:func:`run_check`): a step whose symbolic
work passes the command's budget (``tvswarm check --budget``, :func:`symbolic.guard.budget`,
in any thread), its size limits (e.g. a polynomial product, :data:`.fast.MAX_TERMS`) or
the memory wall is "not established (budget: ...)" / "not established (size: ...)";
the other steps keep their verdicts.
"""

from __future__ import annotations

import random
import time
from dataclasses import dataclass
from typing import Callable, Iterable

import mpmath
import sympy as sp
from sympy.core.function import AppliedUndef

from symbolic import guard

from .bounded import BUDGET_REASON, keep, run_bounded, stopped_text
from .premises import POTENTIAL_PREMISES, SEARCH_TEXT, V_NONNEG, PremiseCheck, _broken_premise  # noqa: F401
from .symbols import as_expr, T
from .canon import full_equal, is_equal
from .model import generic_model, user_model
from .points import (as_str, evaluate, fast_values, nonzero, Point, positive, random_point, search,
                     spacing_proposals)
from .claims import (CHECKED, MIN_SAMPLES, NOT_APPLICABLE, NOT_ESTABLISHED, NUMERICAL, PROVED,
                     REFUTED, CheckResult, Correction, Counterexample)

BUILDERS: dict[str, Callable] = {}
MODEL_KEYS = ("symmetric", "sigma_per_agent")


def builder(name: str, general: bool = False, pairwise: bool = False):
    """Register a step checker.  ``general``: the relation does not depend on N or m (a
    scalar statement, e.g. a limit of V(r) or a scalar ODE), so a positive check on one
    case is a general argument ("proved"); otherwise a generic positive check covers only
    the (N, m) cases run ("checked for N ≤ 4, m ≤ 2").

    ``pairwise``: both sides are sums over the unordered pairs {i, j} of one pair-local
    relation (its terms involve only x_i, x_j, their derivatives and the pair's own
    undefined V_ij, with coefficients independent of N), the same for every pair up to
    relabelling — so the relation holds for every N once it reduces to 0 exactly for a
    generic pair (N = 2; the builder is called with ``pair=True``, where it must not use
    anything of the other agents, e.g. no centring by the mean).  Only an exact reduction
    counts; anything else falls back to the check at the case's own N."""
    def deco(fn):
        BUILDERS[name] = fn
        fn.builder_name = name
        fn.general = general
        fn.pairwise = pairwise
        return fn
    return deco


def _pair_reduces(ctx, fn, variant, m: int) -> bool:
    """The pair argument of a ``pairwise`` builder: the relation reduces to 0 exactly on
    a generic pair (the model with N = 2, same m, same variant)."""
    key = ("pair", fn.builder_name, tuple(sorted(variant.items())), m)
    hit = ctx.results.get(key)
    if hit is None:
        model = ctx.model(2, m, **{k: variant[k] for k in MODEL_KEYS if k in variant})
        try:
            built = _as_built(fn(model, pair=True, **variant))
            hit = built.rel == "==" and built.symbolic and is_equal(
                _imm(built.lhs), _imm(built.rhs))
        except (NotApplicable, IllTyped):
            hit = False
        ctx.results[key] = hit
    return hit


def _imm(e):
    return sp.ImmutableMatrix(e) if isinstance(e, sp.MatrixBase) else e


class BudgetExceeded(guard.Undecided):
    """The time budget of ``tvswarm check --budget`` ran out: the
    :class:`symbolic.guard.Undecided` of the command's budget (raise it from a loop of
    one's own; :func:`symbolic.guard.checkpoint` does the same)."""

    def __init__(self, unknown: guard.Unknown | None = None):
        super().__init__(unknown or guard.Unknown("check", BUDGET_REASON))


class NotApplicable(Exception):
    """The model does not satisfy a premise the step needs."""


class IllTyped(Exception):
    """The printed expression is not defined (shapes do not match)."""


@dataclass
class Built:
    lhs: object
    rhs: object = None
    rel: str = "=="
    hyps: tuple = ()                 # expressions that must be >= 0 at a sample point
    fix: Callable | None = None      # (point, rng) -> point satisfying hyps
    certificate: tuple = ()          # ((term, why), ...): rhs - lhs == Σ term >= 0 (.premises)
    proposals: tuple = ()            # (rng) -> Point, tried first in the search
    symbolic: bool = True            # try the "reduces to 0" test
    note: str = ""
    # (lhs, rhs − Σ certificate) with a sub-expression (e.g. Φ) as free symbols: an identity
    # there holds for every value, so for the instance (checked instead of the instance)
    free: tuple = ()

    def certificate_total(self):
        return sum((t for t, _ in self.certificate), sp.S.Zero)


def _as_built(b) -> Built:
    if isinstance(b, Built):
        return b
    lhs, rhs = b
    return Built(lhs, rhs)


# ---------------------------------------------------------------------------
# context
# ---------------------------------------------------------------------------

GENERIC_CASES = tuple((N, m) for N in (2, 3, 4) for m in (1, 2))


class Ctx:
    """Where checks run: generic (N = 2, 3, 4 and m = 1, 2) or on a user's
    derivation (its own N, m, costs, gains and potential — every agent: there is no
    truncation; a check that cannot be completed is "not established").

    ``deadline`` (``time.monotonic()`` value) makes checks started after it return
    "not established" (``tvswarm check --budget``); the running step is stopped by the
    command's budget (:func:`symbolic.guard.budget`, which
    :func:`verify.theory.proofs.engine.check_proofs` opens for a ``deadline``), and a
    check started once that budget is exhausted is "not established" too.
    ``progress(name)`` is called before each check runs."""

    def __init__(self, derivation=None, cases=None, seed: int = 0, samples: int = 8,
                 deadline: float | None = None, progress=None):
        self.derivation = derivation
        self.seed = seed
        self.samples = samples
        self.deadline = deadline
        self.progress = progress
        if derivation is None:
            self.cases = tuple(cases or GENERIC_CASES)
        else:
            p = derivation.problem
            self.cases = tuple(cases or ((p.N, p.m),))
        self.results: dict = {}

    def out_of_time(self) -> bool:
        return guard.exhausted() or (self.deadline is not None
                                     and time.monotonic() > self.deadline)

    @property
    def generic(self) -> bool:
        return self.derivation is None

    def model(self, N: int, m: int, symmetric: bool = True, sigma_per_agent: bool = False):
        if self.derivation is None:
            return generic_model(N, m, symmetric, sigma_per_agent)
        if sigma_per_agent:
            return generic_model(N, m, symmetric, True)
        return user_model(self.derivation, N, symmetric)

    @property
    def label(self) -> str:
        if self.derivation is None:
            return ("generic: f_i = σ/2‖x‖² + g_i(t)ᵀx with undefined g_i,k(t), symbolic σ>0, "
                    "α, β, τ, undefined radial V_ij(r_ij)")
        p = self.derivation.problem
        N, m = self.cases[0]
        extra = "" if N == p.N else f" (agents 1..{N} of {p.N}: the others are NOT checked)"
        return (f"the spec {p.name!r}: its own costs f_1..f_{N}{extra}, m={m}, gains "
                f"α={p.gains.alpha:g}, β={p.gains.beta:g}"
                + (f", τ={p.gains.tau:g}" if p.gains.tau is not None else "")
                + f", radial V_ij (the spec's {p.swarm.potential.kind} potential, R={p.swarm.R:g}, "
                  + (f"d={p.swarm.d:g}, substituted for evaluation)" if p.swarm.uniform else
                     f"each pair at its own d_ij, substituted for evaluation)"))


def scope_text(cases) -> str:
    """"N ≤ 4, m ≤ 2" for the generic cases N = 2..4, m = 1..2, else the list."""
    Ns = sorted({N for N, _ in cases})
    ms = sorted({m for _, m in cases})
    def part(name, vals, first):
        if len(vals) > 1 and vals[0] == first and vals == list(range(first, vals[-1] + 1)):
            return f"{name} ≤ {vals[-1]}"
        return f"{name} = {', '.join(map(str, vals))}"
    return f"{part('N', Ns, 2)}, {part('m', ms, 1)}"


def cases_text(cases) -> str:
    Ns = sorted({N for N, _ in cases})
    ms = sorted({m for _, m in cases})
    return f"N={','.join(map(str, Ns))}, m={','.join(map(str, ms))}"


# ---------------------------------------------------------------------------
# running one check
# ---------------------------------------------------------------------------

def _fails(built: Built, lv, rv) -> bool:
    rel = built.rel
    if rel in ("<", "<=") and isinstance(rv, sp.MatrixBase):
        lvs = list(lv) if isinstance(lv, sp.MatrixBase) else [lv] * len(rv)
        return any(_fails(Built(a, b, rel), a, b) for a, b in zip(lvs, rv))
    if rel == "==":
        return nonzero(sp.ImmutableMatrix(lv) - sp.ImmutableMatrix(rv)) \
            if isinstance(lv, sp.MatrixBase) else nonzero(lv - rv)
    if rel == "<=":
        return positive(lv - rv)
    if rel == "<":
        return not positive(rv - lv)
    if rel == "finite":
        return lv in (sp.oo, -sp.oo, sp.zoo)
    if rel == "infinite":
        return lv not in (sp.oo, -sp.oo, sp.zoo)
    raise ValueError(rel)


def _hyps_ok(built: Built, model, point) -> bool:
    for h in built.hyps:
        val = as_expr(evaluate(h, model, point))
        if val.is_Rational:
            if val < 0:
                return False
        elif sp.N(val, 50) < -sp.Float("1e-40", 50):
            return False
    return True


def _eval_sides(built: Built, model, point):
    lv = evaluate(built.lhs, model, point)
    rv = None if built.rhs is None else evaluate(built.rhs, model, point)
    return lv, rv


def _used(built: Built, model, point) -> Point:
    """The part of ``point`` the claimed relation uses (symbols and g-values)."""
    exprs = [built.lhs, built.rhs] + list(built.hyps)
    syms, gs = set(), set()
    for e in exprs:
        if e is None or not isinstance(e, sp.Basic):
            continue
        syms |= e.free_symbols
        for i, row in enumerate(model.g_funcs):
            for k, gf in enumerate(row):
                if e.has(gf):
                    for o in range(4):
                        if o == 0 or e.has(sp.Derivative(gf, (T, o))):
                            gs.add((i, k, o))
    if model.g_funcs:
        syms.discard(T)   # generic g: the values of g and its derivatives are given
    return Point({s: v for s, v in point.sym.items() if s in syms},
                   {key: v for key, v in point.gvals.items() if key in gs})


#: builders whose expression is one concrete V(r) for all pairs, built from the model's
#: single spacing d (single.potential_expr); every other check keeps an undefined V_ij
#: per pair and evaluates each with its own d_ij (model.Potential.pair_V; the builders
#: that read d otherwise only use it to propose search points)
D_BUILDERS = frozenset({"single.no_collision", "single.connectivity"})
NONUNIFORM_TEXT = ("not established for non-uniform spacing: this check uses one concrete "
                   "V(r) for every pair (d = {d:g}, the smallest d_ij), a swarm the spec does "
                   "not describe (Definition defswarm itself is checked for each distinct "
                   "d_ij)")


def _open_nonuniform(ctx) -> CheckResult:
    return CheckResult(NOT_ESTABLISHED, NONUNIFORM_TEXT.format(d=ctx.derivation.problem.swarm.d))


def _nonuniform(ctx) -> bool:
    """A spec's own derivation whose pairs have different d_ij (``[swarm]`` table or
    formation): the D_BUILDERS checks are not established (NONUNIFORM_TEXT)."""
    return ctx.derivation is not None and not ctx.derivation.problem.swarm.uniform


def _uses_potential(built: Built) -> bool:
    for e in (built.lhs, built.rhs, *built.hyps):
        if isinstance(e, sp.Basic) and any(a.func.__name__.startswith("V")
                                           for a in e.atoms(AppliedUndef)):
            return True
    return False


def _sides_str(built: Built, lv, rv) -> tuple[str, str]:
    """Both sides as text; long vectors are shown through their violated entries."""
    if isinstance(lv, sp.MatrixBase) and len(lv) > 6:
        rvs = list(rv) if isinstance(rv, sp.MatrixBase) else [rv] * len(lv)
        bad = [k for k, (a, b) in enumerate(zip(lv, rvs))
               if _fails(Built(a, b, built.rel), a, b)][:3]
        return ("; ".join(f"entry {k}: {as_str(lv[k])}" for k in bad) + f" (of {len(lv)})",
                "; ".join(f"entry {k}: {as_str(rvs[k])}" for k in bad))
    return as_str(lv), "" if rv is None else as_str(rv)


def _make_cx(name, variant, model, built, point, note="") -> Counterexample:
    lv, rv = _eval_sides(built, model, point)
    point = _used(built, model, point)
    ls, rs = _sides_str(built, lv, rv)
    return Counterexample(
        check=name, variant=tuple(sorted(variant.items())), N=model.N, m=model.m,
        values=point.items(), relation=built.rel, lhs=ls,
        rhs=rs, source=model.source,
        note=note or built.note,
        potential=model.potential.name if _uses_potential(built) else "")


def _passed(log) -> str:
    ok = [(N, m) for N, m, s in log if s in ("zero", "certified", "limit", "assumptions", "pair")]
    return f"holds for {cases_text(ok)}; " if ok else ""


#: a step stopped before it started (the budget was exhausted by then)
NOT_STARTED = ("not established (budget: the time budget (--budget) ran out before this "
               "check started)")


def run_check(ctx: Ctx, name: str, variant: dict | None = None, cases=None,
              what: str = "") -> CheckResult:
    """Check builder ``name`` with ``variant`` on every case of ``ctx``, under
    :mod:`symbolic.guard`: a step stopped by the command's budget, a size limit or the
    memory wall (an :class:`~symbolic.guard.Undecided` or
    :class:`~symbolic.guard.SizeExceeded` inside it, or the watchdog's interrupt) is
    "not established (budget: ...)" / "(size: ...)" and not memoised."""
    variant = dict(variant or {})
    key = (name, tuple(sorted(variant.items())), tuple(cases or ctx.cases))
    if key in ctx.results:
        return ctx.results[key]
    if ctx.out_of_time():
        return CheckResult(NOT_ESTABLISHED, NOT_STARTED)
    if ctx.progress is not None:
        ctx.progress(name)
    res = run_bounded(_run, ctx, name, variant, tuple(cases or ctx.cases), what,
                      op=f"step {name}")
    if isinstance(res, guard.Unknown):
        return CheckResult(NOT_ESTABLISHED, stopped_text(res, "during this check"))
    ctx.results[key] = res
    return res


def _run(ctx, name, variant, cases, what) -> CheckResult:
    fn = BUILDERS[name]
    log = []
    sampled = 0
    notes: dict = {}
    for N, m in cases:
        if getattr(fn, "pairwise", False) and N > 2 and _pair_reduces(ctx, fn, variant, m):
            log.append((N, m, "pair"))
            continue
        model = ctx.model(N, m, **{k: variant[k] for k in MODEL_KEYS if k in variant})
        try:
            built = _as_built(fn(model, **variant))
        except NotApplicable as exc:
            return CheckResult(NOT_APPLICABLE, f"not applicable: {exc}")
        except IllTyped as exc:
            cx = Counterexample(name, tuple(sorted(variant.items())), N, m, (), "typed",
                                str(exc), "", model.source)
            return CheckResult(REFUTED, f"refuted at N={N}, m={m}: the printed expression is "
                                        f"not defined: {exc}", cx, tuple(log))
        if _nonuniform(ctx) and ("potential" in variant or name in D_BUILDERS):
            return _open_nonuniform(ctx)
        status = None
        slow = None      # the full symbolic test, run only if no counterexample is found
        broken = None    # a premise of the certificate that the spec's potential breaks
        if built.rel in ("==", "<=", "<") and _constant(built.lhs) and _constant(built.rhs):
            lv, rv = _eval_sides(built, model, Point())
            if _fails(built, lv, rv):
                cx = _make_cx(name, variant, model, built, Point())
                return CheckResult(REFUTED, f"{_passed(log)}refuted at N={N}, m={m}: "
                                            f"{cx.to_text()}", cx, tuple(log))
        if built.rel == "==" and built.symbolic:
            lhs = sp.ImmutableMatrix(built.lhs) if isinstance(built.lhs, sp.MatrixBase) else built.lhs
            rhs = sp.ImmutableMatrix(built.rhs) if isinstance(built.rhs, sp.MatrixBase) else built.rhs
            if is_equal(lhs, rhs, fast_only=True):
                status = "zero"
            else:
                slow = ("zero", lhs, rhs)
        elif built.certificate:
            # a term ≥ 0 only by a premise about the spec's potential (V ≥ 0, ...): the
            # premise is decided for the spec first; the certificate counts only if it holds
            broken = _broken_premise(ctx, model, built)
            if broken is None and built.free and is_equal(built.free[1], built.free[0]):
                status = "certified"
            elif broken is None and is_equal(built.rhs - built.certificate_total(), built.lhs,
                                             fast_only=True):
                status = "certified"
            elif broken is None:
                slow = ("certified", built.rhs - built.certificate_total(), built.lhs)
        elif built.rel in ("<", "<=") and _positive_by_assumptions(built):
            status = "assumptions"
        elif built.rel in ("finite", "infinite"):
            lv, _ = _eval_sides(built, model, Point())
            if not _fails(built, lv, None):
                status = "limit"
            else:
                cx = _make_cx(name, variant, model, built, Point())
                return CheckResult(REFUTED, f"{_passed(log)}refuted at N={N}, m={m}: "
                                            f"{cx.to_text()}", cx, tuple(log))
        if status in ("zero", "limit", "assumptions"):
            log.append((N, m, status))
            if built.note:
                notes[built.note] = None
            continue

        def residual(p, built=built, model=model):
            if built.fix is not None:
                p = built.fix(p)
            if not _fast_ok(built, model, p) or not _fast_fails(built, model, p):
                return False
            # confirm exactly (or to 50 digits) before reporting
            if not _hyps_ok(built, model, p):
                return False
            lv, rv = _eval_sides(built, model, p)
            return _fails(built, lv, rv)

        seed = ctx.seed + 7919 * N + 104729 * m
        point = None
        if status != "certified":
            extra = () if broken is None else spacing_proposals(model, broken.witnesses)
            point = _search(residual, model, built, seed, extra)
        if point is not None:
            if built.fix is not None:
                point = built.fix(point)
            cx = _make_cx(name, variant, model, built, point)
            why = "" if broken is None else f" | {broken.to_text()}"
            return CheckResult(REFUTED, f"{_passed(log)}refuted at N={N}, m={m} (confirmed "
                                        f"exactly / to 50 digits): {cx.to_text()}{why}", cx,
                               tuple(log))
        if broken is not None and broken.holds is False:
            return CheckResult(NOT_ESTABLISHED, f"{_passed(log)}not established at N={N}, m={m}: "
                               f"{broken.to_text()}; no counterexample found ({SEARCH_TEXT})",
                               None, tuple(log))
        if broken is not None:
            notes[f"the certificate was not used: {broken.to_text()}"] = None
        if slow is not None and full_equal(slow[1], slow[2]):
            status = slow[0]
            if status == "zero":
                log.append((N, m, status))
                if built.note:
                    notes[built.note] = None
                continue
        # numeric sampling (all points must satisfy the claim)
        rng = random.Random(seed + 1)
        good = 0
        for n in range(0 if status == "certified" else ctx.samples):
            guard.checkpoint("sampling")                  # the command's budget
            p = random_point(model, rng, close=(n % 3 == 2))
            if built.fix is not None:
                p = built.fix(p)
            try:
                if not _fast_ok(built, model, p):
                    continue
                if _fast_fails(built, model, p) and _hyps_ok(built, model, p):
                    lv, rv = _eval_sides(built, model, p)
                    if _fails(built, lv, rv):
                        cx = _make_cx(name, variant, model, built, p)
                        return CheckResult(REFUTED, f"{_passed(log)}refuted at N={N}, m={m}: "
                                                    f"{cx.to_text()}", cx, tuple(log))
            except (ZeroDivisionError, ValueError, TypeError, KeyError):
                continue
            good += 1
        sampled += good
        log.append((N, m, status or f"numerical:{good}"))
        if built.note:
            notes[built.note] = None
    res = _summarise(ctx, log, what, cases, getattr(fn, "general", False))
    if notes:
        res = CheckResult(res.verdict, res.evidence + " | " + "; ".join(list(notes)[:2]),
                          res.counterexample, res.cases, res.scope)
    return res


_TOL = mpmath.mpf(10) ** -30


def _scale(*vals):
    return 1 + max((abs(v) for v in vals), default=0)


def _fast_ok(built: Built, model, point) -> bool:
    """Hypotheses hold at the point (50-digit arithmetic)."""
    if not built.hyps:
        return True
    vals = fast_values(sp.ImmutableMatrix(list(built.hyps)), model, point)
    return all(mpmath.isfinite(v) and v >= -_TOL * _scale(v) for v in vals)


def _fast_fails(built: Built, model, point) -> bool:
    """The claim looks violated at the point (50-digit arithmetic)."""
    if built.rel in ("finite", "infinite"):
        return True
    lv = fast_values(built.lhs, model, point)
    rv = fast_values(built.rhs, model, point)
    if len(lv) == 1 and len(rv) > 1:
        lv = lv * len(rv)
    if not all(mpmath.isfinite(v) for v in list(lv) + list(rv)):
        return False
    for a, b in zip(lv, rv):
        sc = _scale(a, b)
        if built.rel == "==" and abs(a - b) > _TOL * sc:
            return True
        if built.rel == "<=" and a - b > _TOL * sc:
            return True
        if built.rel == "<" and b - a <= _TOL * sc:
            return True
    return False


def _constant(e) -> bool:
    return e is not None and isinstance(e, sp.Basic) and not e.free_symbols and \
        not e.atoms(AppliedUndef)


def _positive_by_assumptions(built: Built) -> bool:
    rhs = built.rhs
    items = list(rhs) if isinstance(rhs, sp.MatrixBase) else [rhs]
    lhs = built.lhs
    lhss = list(lhs) if isinstance(lhs, sp.MatrixBase) else [lhs] * len(items)
    for a, b in zip(lhss, items):
        d = as_expr(b - a)
        if sp.count_ops(d) > 40:
            return False
        d = guard.factor(d, fallback=keep(d))      # factoring only helps the sign test
        ok = d.is_positive if built.rel == "<" else d.is_nonnegative
        if not ok:
            return False
    return True


def _search(residual, model, built, seed, extra=()):
    return search(residual, model, seed=seed, tries=24, proposals=(*extra, *built.proposals))


def _summarise(ctx, log, what, cases, general=False) -> CheckResult:
    zero = [(N, m) for N, m, s in log if s == "zero"]
    cert = [(N, m) for N, m, s in log if s == "certified"]
    lim = [(N, m) for N, m, s in log if s == "limit"]
    ass = [(N, m) for N, m, s in log if s == "assumptions"]
    pair = [(N, m) for N, m, s in log if s == "pair"]
    num = [(N, m, int(s.split(":")[1])) for N, m, s in log if s.startswith("numerical")]
    parts = []
    if zero:
        parts.append(f"difference reduced to 0 exactly (expanded over its SymPy atoms; SymPy "
                     f"expand/cancel/trigsimp where needed) for {cases_text(zero)}")
    if cert:
        parts.append(f"reduced to known inequalities (rhs − lhs minus a sum of terms that are "
                     f"non-negative by the named inequalities reduced to 0) for {cases_text(cert)}")
    if lim:
        parts.append(f"limit computed by SymPy for {cases_text(lim)}")
    if ass:
        parts.append(f"rhs − lhs is positive by SymPy's sign assumptions (σ > 0, α > 0, ...) "
                     f"for {cases_text(ass)}")
    if pair:
        parts.append(f"pair argument for {cases_text(pair)}: both sides are sums over the "
                     f"pairs {{i, j}} of one pair-local relation, which reduces to 0 exactly "
                     f"for a generic pair (N = 2), so it holds for every N")
    few = [(N, m, n) for N, m, n in num if n < MIN_SAMPLES]
    if num:
        k = sum(n for *_, n in num)
        if not few:
            parts.append(f"not reduced symbolically; holds at {k} sampled rational points "
                         f"meeting the hypotheses (at least {MIN_SAMPLES} per case, 50-digit "
                         f"evaluation) for {cases_text([(N, m) for N, m, _ in num])} (no "
                         "counterexample found)")
        else:
            parts.append("not reduced symbolically and only "
                         + ", ".join(f"{n} sampled point(s) at N={N}, m={m}" for N, m, n in few)
                         + f" met the hypotheses (at least {MIN_SAMPLES} needed): not "
                           "established")
    if few:
        verdict, scope = NOT_ESTABLISHED, ""
    elif num:
        verdict, scope = NUMERICAL, scope_text(cases)
    elif general:
        verdict, scope = PROVED, "general: independent of N and m"
    elif ctx.generic and pair and all(s in ("zero", "pair") for *_, s in log):
        verdict, scope = CHECKED, "every N (pair argument), " + scope_text(cases).split(", ")[1]
    elif ctx.generic:
        verdict, scope = CHECKED, scope_text(cases)
    else:
        p = ctx.derivation.problem
        full = all(N == p.N for N, _ in cases)
        verdict = PROVED if full else CHECKED
        scope = (f"the spec: all {p.N} agents, m={p.m}" if full
                 else f"agents 1..{max(N for N, _ in cases)} of {p.N}")
        if full and pair:
            scope = f"the spec: all {p.N} agents (pair argument), m={p.m}"
    text = "; ".join(parts) + f" [{ctx.label}]"
    if what:
        text = f"{what}: {text}"
    return CheckResult(verdict, text, None, tuple(log), scope)


# ---------------------------------------------------------------------------
# re-check a counterexample
# ---------------------------------------------------------------------------

def recheck(cx: Counterexample, derivation=None) -> tuple[str, str, bool]:
    """Rebuild the claimed relation and evaluate it at the counterexample's numbers.
    Returns (lhs, rhs, is_counterexample)."""
    variant = dict(cx.variant)
    mk = {k: variant[k] for k in MODEL_KEYS if k in variant}
    if cx.source == "generic" or mk.get("sigma_per_agent"):
        model = generic_model(cx.N, cx.m, mk.get("symmetric", True),
                                mk.get("sigma_per_agent", False))
    else:
        if derivation is None:
            raise ValueError("this counterexample needs the spec's derivation")
        model = user_model(derivation, cx.N, mk.get("symmetric", True))
    try:
        built = _as_built(BUILDERS[cx.check](model, **variant))
    except IllTyped as exc:
        return str(exc), "", cx.relation == "typed"
    point = Point.from_items(cx.values, model)
    if built.fix is not None:
        point = built.fix(point)
    if not _hyps_ok(built, model, point):
        return "hypotheses not met", "", False
    lv, rv = _eval_sides(built, model, point)
    return as_str(lv), "" if rv is None else as_str(rv), _fails(built, lv, rv)


# ---------------------------------------------------------------------------
# corrections
# ---------------------------------------------------------------------------

@dataclass
class Candidate:
    change: str
    variant: dict
    # downstream: (claim id, builder name, extra variant) re-checked with the change
    downstream: tuple = ()
    # the change does not depend on the spec: on a spec, also re-check downstream steps
    # generically (a generic counterexample breaks the correction)
    generic_downstream: bool = False


def try_corrections(ctx: Ctx, step: str, candidates: Iterable[Candidate],
                    cases=None) -> Correction | None:
    """Try each candidate; return the first that makes the step and its downstream
    checks hold, else the best partial one (``complete=False``)."""
    tried = []
    best = None
    for cand in candidates:
        res = run_check(ctx, step, cand.variant, cases)
        down = []
        for cid, bname, extra in cand.downstream:
            v = dict(cand.variant)
            v.update(extra)
            r = run_check(ctx, bname, v, cases)
            if cand.generic_downstream and not ctx.generic and r.holds:
                from .engine import generic_ctx
                rg = run_check(generic_ctx(), bname, v)
                if not rg.holds:
                    r = CheckResult(rg.verdict, "generic check: " + rg.evidence, rg.counterexample)
            down.append((cid, r.verdict, r))
        ok = res.holds and all(r.holds for _, _, r in down)
        score = (res.holds, sum(r.holds for _, _, r in down))
        outcome = (f"step {res.verdict}; " + ", ".join(f"{c}: {v}" for c, v, _ in down)) \
            if down else f"step {res.verdict}"
        tried.append((cand.change, outcome))
        broken = [f"{c}: {r.counterexample.to_text()}" for c, _, r in down
                  if r.counterexample is not None]
        corr = Correction(
            change=cand.change, verdict=res.verdict,
            downstream=tuple((c, v) for c, v, _ in down), complete=ok,
            evidence=res.evidence + (" | downstream counterexample: " + "; ".join(broken)
                                     if broken else ""),
            tried=())
        if ok:
            return Correction(corr.change, corr.verdict, corr.downstream, True, corr.evidence,
                              tuple(t for t in tried if t[0] != cand.change))
        if best is None or score > best[0]:
            best = (score, corr)
    if best is None:
        return None
    c = best[1]
    return Correction(c.change, c.verdict, c.downstream, False, c.evidence,
                      tuple(t for t in tried if t[0] != c.change))
