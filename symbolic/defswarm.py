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
    u = sp.Symbol("u_lim", positive=True)
    e = expr.xreplace({r: at + u if side == "+" else at - u})
    try:
        return sp.limit(e, u, 0, "+")
    except (NotImplementedError, ValueError, TypeError):  # pragma: no cover - exotic V
        return None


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
    """Item 1: V'(r)(r − d) > 0 on (0, R) \\ {d} and V(d) ≥ 0.  (holds, method, detail)."""
    Vd = sp.simplify(V.subs(r, d))
    if Vd.is_number and Vd.is_negative:
        return False, "exact", f"V(d) = {Vd} < 0 (V is not nonnegative)"
    if sp.simplify(dV) == 0:
        return False, "exact", "V' ≡ 0: V is constant, its minimum is not unique"
    q = sp.cancel(sp.together(dV / (r - d)))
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
        val = sp.N(dV.subs(r, rv) * (rv - d), 30)
        if not (val.is_number and val > 0):
            bad.append(rv)
    if bad:
        return False, "sampled", f"V'(r)(r − d) ≤ 0 at r = {bad[0]} (exact point)"
    if Vd.is_number and Vd.is_negative:  # pragma: no cover - caught above
        return False, "exact", f"V(d) = {Vd} < 0"
    return None, "sampled", (f"V'(r)(r − d) > 0 at {SAMPLES - 1} exact points of (0, R), "
                             f"V(d) = {Vd}; not decided exactly")


def items(pt) -> tuple[DefItem, ...]:
    """Every item of Definition defswarm for the potential ``pt`` (PotentialTerms)."""
    r, R, d = pt.r, pt.R, pt.d
    out = []
    for pair, V, dV in (("initial", pt.V_initial, pt.dV_initial),
                        ("other", pt.V_other, pt.dV_other)):
        ok, method, detail = unique_minimum(V, dV, r, R, d)
        out.append(DefItem(pair, "1", "V ≥ 0 with a unique minimum at r = d", ok, method, detail))
        lim0 = _lim(V, r, 0, "+")
        out.append(DefItem(pair, "2", "V → ∞ as r → 0+ (no collision)",
                           None if lim0 is None else lim0 == sp.oo, "limit",
                           f"lim_(r→0+) V = {lim0}"))
        if pair == "initial":
            limd = _lim(dV, r, R, "-")
            out.append(DefItem(pair, "4", "∂V/∂r → ∞ as r → R−",
                               None if limd is None else limd == sp.oo, "limit",
                               f"lim_(r→R−) V' = {limd}"))
            limR = _lim(V, r, R, "-")
            out.append(DefItem(pair, "connectivity", "V → ∞ as r → R− (not printed; needed "
                               "to keep initial neighbours within R from bounded V)",
                               None if limR is None else limR == sp.oo, "limit",
                               f"lim_(r→R−) V = {limR}", printed=False))
        else:
            limd = _lim(dV, r, R, "-")
            out.append(DefItem(pair, "4", "∂V/∂r = 0 for r ≥ R (constant beyond R; "
                               "differentiable at R: V' → 0 as r → R−)",
                               None if limd is None else limd == 0, "limit",
                               f"lim_(r→R−) V' = {limd}"))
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
