"""Definition defswarm, item by item, for both pair classes — one computation shared by
the assumption table (:mod:`symbolic.assumptions`) and the proof claims
(:mod:`verify.theory.proofs.engine`).

With r = ‖x_i − x_j‖ and the spec's potential (:class:`symbolic.potential.PotentialTerms`),
for *initial* pairs (‖x_i(0) − x_j(0)‖ < R, V = ``V_initial`` on (0, R)) and for *other*
pairs (V = ``V_other`` on (0, R), constant for r ≥ R), the printed items are

1. V ≥ 0 with a unique minimum at r = d: V'(r)(r − d) > 0 on (0, R), r ≠ d, and V(d) ≥ 0;
2. V → ∞ as r → 0+;
3. V_ii = c (a constant: by construction);
4. initial pairs: ∂V/∂r → ∞ as r → R−; other pairs: ∂V/∂r = 0 for r ≥ R (constant
   beyond R by construction; V differentiable at R needs ∂V/∂r → 0 as r → R−).

Not printed, but what the connectivity step needs (reported separately,
``printed=False``): V → ∞ as r → R− for initial pairs.

Item 1 is decided exactly when V'(r)/(r − d) is a rational function of r (its numerator
and denominator have no root inside (0, R), counted with Sturm sequences, and it is
positive at one point); otherwise it is sampled at exact rational points and says so.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from symbolic import guard
from .reporting import budget_text

SAMPLES = 40


@dataclass(frozen=True)
class DefItem:
    pair: str              # "initial" | "other"
    item: str              # "1", "2", "4", "connectivity"
    text: str
    holds: bool | None     # None: not decided
    method: str            # exact | limit | sampled
    detail: str
    printed: bool = True   # an item of the definition as printed

    def to_text(self) -> str:
        mark = {True: "holds", False: "FAILS", None: "unknown"}[self.holds]
        return f"[{mark}] {self.pair} pairs, item {self.item}: {self.text} ({self.method}: {self.detail})"


def _lim(expr, r, at, side):
    """The one-sided limit of ``expr`` at r = ``at`` (guarded, :mod:`symbolic.guard`):
    a SymPy value, None when SymPy cannot compute it, or the :class:`~symbolic.guard.Unknown`
    when it ran out of time."""
    u = sp.Symbol("u_lim", positive=True)
    e = expr.xreplace({r: at + u if side == "+" else at - u})
    try:
        return guard.guarded(sp.limit, e, u, 0, "+", op="limit")
    except (NotImplementedError, ValueError, TypeError):  # pragma: no cover - exotic V
        return None


def _lim_item(lim, want, what: str) -> tuple[bool | None, str, str]:
    """(holds, method, detail) of an item decided by the limit ``lim`` (from
    :func:`_lim`) being ``want``: None (undecided) when there is no limit, and "open"
    when its computation ran out."""
    if isinstance(lim, guard.Unknown):
        return None, "open", f"{what}: {budget_text(lim)}"
    return (None if lim is None else lim == want), "limit", f"{what} = {lim}"


def _roots_inside(poly_expr, r, R) -> int | None:
    try:
        P = sp.Poly(poly_expr, r)
    except sp.PolynomialError:
        return None
    if P.is_zero:
        return None
    if P.degree() <= 0:
        return 0
    roots = [x for x in P.real_roots() if 0 < x < R]
    return len(roots)


def unique_minimum(V, dV, r, R, d) -> tuple[bool | None, str, str]:
    """Item 1: V'(r)(r − d) > 0 on (0, R) \\ {d} and V(d) ≥ 0.  (holds, method, detail).

    The simplifications run through :mod:`symbolic.guard`: when one that decides V(d)
    or V' ≡ 0 runs out, the item is undecided ("open", "not established (budget)");
    when the one behind the exact (Sturm) test runs out, the item is sampled."""
    Vd = guard.simplify(V.subs(r, d), fallback=lambda u: u)
    if isinstance(Vd, guard.Unknown):
        return None, "open", f"V(d): {budget_text(Vd)}"
    if Vd.is_number and Vd.is_negative:
        return False, "exact", f"V(d) = {Vd} < 0 (V is not nonnegative)"
    zero = guard.simplify(dV, fallback=lambda u: u)
    if isinstance(zero, guard.Unknown):
        return None, "open", f"whether V' ≡ 0: {budget_text(zero)}"
    if zero == 0:
        return False, "exact", "V' ≡ 0: V is constant, its minimum is not unique"
    q = guard.together(dV / (r - d), fallback=lambda u: u)
    if not isinstance(q, guard.Unknown):
        q = guard.cancel(q, fallback=lambda u: u)
    exact_note = ""
    if isinstance(q, guard.Unknown):
        exact_note = f"; the exact test was not run: {budget_text(q)}"
        rn = rd = None
    else:
        num, den = sp.fraction(q)
        rn, rd = _roots_inside(num, r, R), _roots_inside(den, r, R)
    if rn is not None and rd is not None:
        if rn == 0 and rd == 0:
            mid = R / 2 if R / 2 != d else R / 3
            val = q.subs(r, mid)
            if val.is_positive and Vd.is_nonnegative:
                return True, "exact", (f"V'(r)/(r − d) = {sp.sstr(q)} has no zero or pole in "
                                       f"(0, R) (Sturm) and is > 0; V(d) = {Vd}")
            if val.is_negative:
                return False, "exact", f"V'(r)/(r − d) < 0 on (0, R): r = d is a maximum"
        else:
            bad = sorted(x for x in sp.Poly(num, r).real_roots() if 0 < x < R) if rn else []
            if bad:
                return False, "exact", (f"V'(r)(r − d) changes sign in (0, R): V'(r)/(r − d) "
                                        f"vanishes at r = {bad[0]} ≈ {float(bad[0]):.4g}")
    bad = []
    for k in range(1, SAMPLES):
        rv = R * sp.Rational(k, SAMPLES)
        if rv == d:
            continue
        try:
            guard.checkpoint("sampling V'(r)(r − d)")
        except guard.Undecided as exc:
            return None, "open", f"V'(r)(r − d) > 0: {budget_text(exc.unknown)}"
        val = sp.N(dV.subs(r, rv) * (rv - d), 30)
        if not (val.is_number and val > 0):
            bad.append(rv)
    if bad:
        return False, "sampled", f"V'(r)(r − d) ≤ 0 at r = {bad[0]} (exact point)"
    if Vd.is_number and Vd.is_negative:  # pragma: no cover - caught above
        return False, "exact", f"V(d) = {Vd} < 0"
    return None, "sampled", (f"V'(r)(r − d) > 0 at {SAMPLES - 1} exact points of (0, R), "
                             f"V(d) = {Vd}; not decided exactly{exact_note}")


def items(pt) -> tuple[DefItem, ...]:
    """Every item of Definition defswarm for the potential ``pt`` (PotentialTerms)."""
    r, R, d = pt.r, pt.R, pt.d
    out = []
    for pair, V, dV in (("initial", pt.V_initial, pt.dV_initial),
                        ("other", pt.V_other, pt.dV_other)):
        ok, method, detail = unique_minimum(V, dV, r, R, d)
        out.append(DefItem(pair, "1", "V ≥ 0 with a unique minimum at r = d", ok, method, detail))
        out.append(DefItem(pair, "2", "V → ∞ as r → 0+ (no collision)",
                           *_lim_item(_lim(V, r, 0, "+"), sp.oo, "lim_(r→0+) V")))
        if pair == "initial":
            out.append(DefItem(pair, "4", "∂V/∂r → ∞ as r → R−",
                               *_lim_item(_lim(dV, r, R, "-"), sp.oo, "lim_(r→R−) V'")))
            out.append(DefItem(pair, "connectivity", "V → ∞ as r → R− (not printed; needed "
                               "to keep initial neighbours within R from bounded V)",
                               *_lim_item(_lim(V, r, R, "-"), sp.oo, "lim_(r→R−) V"),
                               printed=False))
        else:
            out.append(DefItem(pair, "4", "∂V/∂r = 0 for r ≥ R (constant beyond R; "
                               "differentiable at R: V' → 0 as r → R−)",
                               *_lim_item(_lim(dV, r, R, "-"), 0, "lim_(r→R−) V'")))
    return tuple(out)


def summary(its) -> tuple[bool | None, str]:
    """(holds, text) of the printed definition: False if an item fails, None if one is
    undecided, else True."""
    printed = [i for i in its if i.printed]
    fails = [i for i in printed if i.holds is False]
    unknown = [i for i in printed if i.holds is None]
    if fails:
        return False, "; ".join(f"{i.pair} pairs item {i.item}: {i.detail}" for i in fails)
    if unknown:
        return None, "; ".join(f"{i.pair} pairs item {i.item}: {i.detail}" for i in unknown)
    return True, "every printed item holds for initial and other pairs"


# ---------------------------------------------------------------------------
# per pair: each distinct d_ij (V_ij depends on the pair only through d_ij)
# ---------------------------------------------------------------------------

#: at most this many distinct d_ij are checked; the pairs of the others are reported
#: "not checked" (undecided), never as holding
MAX_SPACINGS = 16


@dataclass(frozen=True)
class SpacingItems:
    """Definition defswarm for the pairs whose desired spacing is ``d``."""

    d: float
    pairs: tuple[tuple[int, int], ...]     # 1-based (i, j), i < j; () for a scalar spacing
    items: tuple[DefItem, ...]             # () if not checked (beyond MAX_SPACINGS)

    @property
    def who(self) -> str:
        from .spacing import pairs_text
        return "every pair" if not self.pairs else f"pairs {pairs_text(self.pairs)}"


def per_spacing(problem, limit: int = MAX_SPACINGS) -> tuple[SpacingItems, ...]:
    """:func:`items` for each distinct d_ij of ``problem`` (a Problem), ascending d;
    a scalar spacing is one entry with ``pairs == ()``."""
    from .potential import potential_terms
    from .spacing import distinct, pairs_of
    sw = problem.swarm
    if sw.pairs is None:
        return (SpacingItems(sw.d, (), items(potential_terms(problem))),)
    out = []
    for k, d in enumerate(distinct(sw.pairs)):
        its = items(potential_terms(problem, d)) if k < limit else ()
        out.append(SpacingItems(d, pairs_of(sw.pairs, d), its))
    return tuple(out)


def per_spacing_summary(groups) -> tuple[bool | None, str]:
    """(holds, text) over every group of :func:`per_spacing`: False if an item fails for
    some d_ij (naming its pairs and value), None if one is undecided or a d_ij was not
    checked, else True."""
    if len(groups) == 1 and not groups[0].pairs:
        return summary(groups[0].items)
    fails, unknown, unchecked = [], [], []
    for g in groups:
        if not g.items:
            unchecked.append(g)
            continue
        holds, text = summary(g.items)
        if holds is False:
            fails.append(f"d_ij = {g.d:g} ({g.who}): {text}")
        elif holds is None:
            unknown.append(f"d_ij = {g.d:g} ({g.who}): {text}")
    if unchecked:
        n = sum(len(g.pairs) for g in unchecked)
        unknown.append(f"{len(unchecked)} more distinct d_ij ({n} pairs, from d_ij = "
                       f"{unchecked[0].d:g}) not checked (limit {MAX_SPACINGS} values)")
    if fails:
        return False, "; ".join(fails + unknown)
    if unknown:
        return None, "; ".join(unknown)
    values = ", ".join(f"{g.d:g}" for g in groups)
    return True, (f"every printed item holds for initial and other pairs, for each of the "
                  f"{len(groups)} distinct d_ij ({values})")
