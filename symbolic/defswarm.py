"""Definition defswarm, item by item, for both pair classes — one computation shared by
the assumption table (:mod:`symbolic.assumptions`) and the proof claims
(:mod:`verify.theory.proofs.engine`).

With r = ‖x_i − x_j‖ and the spec's potential (:class:`symbolic.potential.PotentialTerms`),
for *initial* pairs (‖x_i(0) − x_j(0)‖ < R, V = ``V_initial`` on (0, R)) and for *other*
pairs (V = ``V_other`` on (0, R), constant for r ≥ R), the printed items are

1. V ≥ 0 with a unique minimum at r = d, read literally (the printed "a differentiable
   nonnegative function ... has a unique minimum in ‖x_i − x_j‖ = d_ij"): V(d) ≥ 0 and
   V(r) > V(d) for every r ≠ d in (0, R) (other pairs: and V(R) > V(d), their constant
   value beyond R) — the unique *global* minimum; a second, higher local minimum is
   allowed.  The stricter reading "V monotone on each side of d" (V'(r)(r − d) > 0 on
   (0, R) \\ {d}) is stated in the item's detail, never as a failure of the printed item;
2. V → ∞ as r → 0+;
3. V_ii = c (a constant: by construction);
4. initial pairs: ∂V/∂r → ∞ as r → R−; other pairs: ∂V/∂r = 0 for r ≥ R (constant
   beyond R by construction; V differentiable at R needs ∂V/∂r → 0 as r → R−).

Not printed, but what the connectivity step needs (reported separately,
``printed=False``): V → ∞ as r → R− for initial pairs.

Item 1 is decided exactly when V' is a rational function of r without a pole in (0, R):
its zeros there are isolated exactly (Sturm / real-root isolation), V' has one sign between
them, and V is compared with V(d) at its other local minima (and at 0+ or R− where V
decreases towards them); when V'(r)/(r − d) has no zero or pole in (0, R) (Sturm counts)
the stricter reading holds and the global minimum follows at once.  Otherwise it is
sampled at exact rational points and says so.  :func:`nonnegative` decides V ≥ 0 on its
own the same way (the premise of W ≥ 0 in the proofs).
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


#: item 1 as printed: "has a unique minimum in ‖x_i − x_j‖ = d_ij", read literally
GLOBAL_READING = ("reading: 'a unique minimum at r = d' as the unique global minimum, "
                  "V(r) > V(d) for every r ≠ d (the definition as printed; another, higher "
                  "local minimum is allowed)")
#: a stricter reading, reported in item 1's detail, never a refutation of the printed item
STRICT_READING = "stricter reading (V monotone on each side of d: V'(r)(r − d) > 0, r ≠ d)"

#: |value| below this (50-digit evaluation) is not taken as a sign
_TOL = sp.Float("1e-30", 50)


def _rational_parts(expr, r):
    """(P, Q): ``expr`` = P(r)/Q(r) with P, Q polynomials over QQ; None when it is not a
    rational function of r (log, sqrt, ...); an :class:`~symbolic.guard.Unknown` when the
    guarded ``together``/``cancel`` ran out."""
    q = guard.together(expr, fallback=lambda u: u)
    if isinstance(q, guard.Unknown):
        return q
    q = guard.cancel(q, fallback=lambda u: u)
    if isinstance(q, guard.Unknown):
        return q
    num, den = sp.fraction(q)
    try:
        P, Q = sp.Poly(num, r, domain="QQ"), sp.Poly(den, r, domain="QQ")
    except (sp.PolynomialError, sp.CoercionFailed, sp.GeneratorsNeeded, ValueError, TypeError):
        return None
    if P.is_zero or Q.is_zero:
        return None
    return P, Q


def _roots_between(P, lo, hi):
    """The distinct real roots of the polynomial ``P`` in the open interval (lo, hi),
    ascending (exact: real-root isolation), or an Unknown when that ran out."""
    if P.degree() <= 0:
        return []
    roots = guard.guarded(P.real_roots, op="real-root isolation", max_nodes=None)
    if isinstance(roots, guard.Unknown):
        return roots
    out = []
    for x in roots:
        if lo < x < hi and (not out or x != out[-1]):
            out.append(x)
    return out


def _number(x) -> sp.Expr:
    """``x`` as a SymPy number: SymPy objects as they are, Python ints and floats as
    Integer and Float (what ``sympify`` gives them).  Only numbers reach this module
    (roots, R, d, values of V); a string is refused, never evaluated."""
    if isinstance(x, sp.Basic):
        return x
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise TypeError(f"defswarm: expected a number, got {type(x).__name__}")
    return sp.Integer(x) if isinstance(x, int) else sp.Float(x)


def _approx(x) -> sp.Rational:
    """A rational within 10^-55 of the real algebraic number ``x`` (x itself if rational)."""
    x = _number(x)
    return x if x.is_Rational else sp.Rational(sp.N(x, 60))


def _sign(P, Q, x) -> int:
    """The sign of P(x)/Q(x) at a rational x (exact)."""
    v = P.eval(x) / Q.eval(x)
    return 1 if v > 0 else -1 if v < 0 else 0


def _critical_structure(dV, r, R):
    """(crit, pts, signs, P) of V on (0, R) from V' = P/Q (a rational function without a
    pole in (0, R)): the distinct zeros ``crit`` of V' in (0, R) (exact algebraic
    numbers), ``pts`` = [0, *rational approximations of crit, R], the sign of V' on each
    interval between consecutive points (exact: V' has no zero inside one) and the
    numerator P.  None when V' is not such a rational function; an Unknown when the
    exact work ran out."""
    parts = _rational_parts(dV, r)
    if parts is None or isinstance(parts, guard.Unknown):
        return parts
    P, Q = parts
    poles = _roots_between(Q, 0, R)
    if isinstance(poles, guard.Unknown):
        return poles
    if poles:
        return None
    crit = _roots_between(P, 0, R)
    if isinstance(crit, guard.Unknown):
        return crit
    pts = [sp.S.Zero] + [_approx(c) for c in crit] + [_number(R)]
    signs = [_sign(P, Q, (a + b) / 2) for a, b in zip(pts, pts[1:])]
    return crit, pts, signs, P


def monotone_sides(dV, r, R, d) -> tuple[bool | None, str, str]:
    """The *stricter* reading of item 1 (not the definition as printed): V monotone on
    each side of d, V'(r)(r − d) > 0 on (0, R) \\ {d}.  (holds, method, detail): exact
    when V'(r)/(r − d) is a rational function of r (Sturm root counts), else sampled.
    Reported in item 1's detail, never as a failure of the printed item."""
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
            if val.is_positive:
                return True, "exact", (f"V'(r)/(r − d) = {sp.sstr(q)} has no zero or pole in "
                                       f"(0, R) (Sturm) and is > 0")
            if val.is_negative:
                return False, "exact", "V'(r)/(r − d) < 0 on (0, R): r = d is a maximum"
        else:
            bad = sorted(x for x in sp.Poly(num, r).real_roots() if 0 < x < R) if rn else []
            if bad:
                return False, "exact", (f"V'(r)(r − d) changes sign in (0, R): V'(r)/(r − d) "
                                        f"vanishes at r = {bad[0]} ≈ {float(bad[0]):.4g}")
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
            return False, "sampled", f"V'(r)(r − d) ≤ 0 at r = {rv} (exact point)"
    return None, "sampled", (f"V'(r)(r − d) > 0 at {SAMPLES - 1} exact points of (0, R); "
                             f"not decided exactly{exact_note}")


def _sign_of_number(x) -> tuple[int | None, str]:
    """(sign, how) of a real number: exact when SymPy's assumptions decide it, else from
    a 50-digit value with a margin; (None, ...) when it is within the margin of 0."""
    x = _number(x)
    if x.is_zero:
        return 0, "exact"
    if x.is_positive:
        return 1, "exact"
    if x.is_negative:
        return -1, "exact"
    v = sp.N(x, 50)
    if not (v.is_number and v.is_real):
        return None, "not a real number"
    if v > _TOL:
        return 1, "50 digits"
    if v < -_TOL:
        return -1, "50 digits"
    return None, "within 1e-30 of 0 at 50 digits"


def _global_minimum(V, r, R, d, Vd, far, cs):
    """Item 1 as printed, read literally, from V's critical structure ``cs``
    (:func:`_critical_structure`): r = d is the unique global minimum of V on (0, R)
    (and, for ``far`` — other pairs, constant V(R) for r ≥ R — beyond R).  (holds,
    method, detail), or None when it cannot be decided this way."""
    crit, pts, signs, Pd = cs
    if not 0 < d < R:
        return None
    if Pd.eval(d) != 0:
        return False, "exact", "V'(d) ≠ 0: r = d is not a minimum (not even a local one)"
    k = crit.index(d)
    left, right = signs[k], signs[k + 1]
    if not (left < 0 < right):
        word = {1: "> 0", -1: "< 0", 0: "= 0"}
        return False, "exact", (f"V' {word[left]} just below and {word[right]} just above "
                                f"r = d: r = d is not a minimum")
    F = V - Vd
    Fparts = _rational_parts(F, r)
    if isinstance(Fparts, guard.Unknown):
        Fparts = None
    others = []
    for j, c in enumerate(crit):
        if c == d or not (signs[j] < 0 < signs[j + 1]):
            continue
        guard.checkpoint("comparing local minima of V")
        if Fparts is not None and not _number(c).is_Rational:
            # V(c) = V(d) exactly iff c is a root of gcd(numerator of V − V(d), V')
            G = sp.gcd(Fparts[0], Pd)
            zs = _roots_between(G, 0, R) if G.degree() > 0 else []
            if not isinstance(zs, guard.Unknown) and any(
                    abs(sp.N(z - c, 60)) < sp.Float("1e-50", 60) for z in zs):
                return False, "exact", (f"V(c) = V(d) at the local minimum r = c ≈ "
                                        f"{float(c):.6g}: the minimum at d is not unique")
        s, how = _sign_of_number(F.subs(r, c))
        if s is None:
            return None
        if s <= 0:
            rel = "=" if s == 0 else "<"
            return False, "exact", (f"V(c) {rel} V(d) at the local minimum r = c ≈ "
                                    f"{float(c):.6g} (V(c) − V(d) ≈ "
                                    f"{float(sp.N(F.subs(r, c), 30)):.4g}, {how}): r = d is "
                                    f"not the {'unique ' if s == 0 else ''}global minimum")
        others.append(c)
    ends = []
    if signs[0] > 0:
        ends.append(("0+", _lim(V, r, 0, "+"), False))
    if signs[-1] < 0:
        ends.append(("R−", _lim(V, r, R, "-"), far))
    for at, lim, attained in ends:
        if lim is None or isinstance(lim, guard.Unknown):
            return None
        if lim in (sp.oo,):
            continue
        s, how = _sign_of_number(lim - Vd)
        if s is None or (s == 0 and attained):
            if s == 0:
                return False, "exact", (f"V(r) = V(R) = V(d) for r ≥ R (V decreases to "
                                        f"V(d) as r → R−): the minimum at d is not unique")
            return None
        if s < 0:
            return False, "exact", (f"V → {lim} < V(d) = {Vd} as r → {at}: r = d is not "
                                    f"the global minimum")
    zeros = ", ".join(f"{float(c):.6g}" for c in crit)
    text = (f"V' = 0 in (0, R) only at r ≈ {zeros} (exact real-root isolation, no pole), "
            f"changing from − to + at r = d")
    if others:
        text += ("; the other local minim" + ("a" if len(others) > 1 else "um") + " at r ≈ "
                 + ", ".join(f"{float(c):.6g}" for c in others) + " ha"
                 + ("ve" if len(others) > 1 else "s") + " V(r) > V(d)")
    text += f": r = d is the unique global minimum on (0, R){' and beyond R' if far else ''}"
    return True, "exact", text


def unique_minimum(V, dV, r, R, d, far: bool = False) -> tuple[bool | None, str, str]:
    """Item 1 with the preamble's "nonnegative", read literally (Definition defswarm:
    "V_ij ... nonnegative ... has a unique minimum in ‖x_i − x_j‖ = d_ij"): V(d) ≥ 0
    and V(r) > V(d) for every r in (0, R), r ≠ d — and, for ``far`` (other pairs, V
    constant V(R) for r ≥ R), V(R) > V(d).  A second, higher local minimum does not
    refute it; the stricter reading (V monotone on each side of d, :func:`monotone_sides`)
    is stated in the detail.  (holds, method, detail).

    Exact when V' is a rational function of r without a pole in (0, R): its zeros are
    isolated exactly (Sturm / real-root isolation) and V is compared at its local minima
    (exactly, or to 50 digits with a margin); if V' (r − d) > 0 is shown exactly the
    global minimum follows at once.  Otherwise sampled at exact rational points.

    The simplifications run through :mod:`symbolic.guard`: when one that decides V(d)
    or V' ≡ 0 runs out, the item is undecided ("open", "not established (budget)");
    when the exact work runs out, the item is sampled."""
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
    vd_sign, vd_how = _sign_of_number(Vd)
    if vd_sign is not None and vd_sign < 0:
        return False, "exact", f"V(d) = {Vd} ≈ {float(sp.N(Vd, 30)):.4g} < 0 ({vd_how}): V is not nonnegative"
    strict = monotone_sides(dV, r, R, d)
    strict_text = (f"{STRICT_READING}: {({True: 'holds', False: 'fails', None: 'undecided'})[strict[0]]}"
                   f" ({strict[1]}: {strict[2]})")
    vd_text = f"V(d) = {Vd}"
    if strict[0] is True and strict[1] == "exact" and vd_sign is not None:
        return True, "exact", (f"{strict[2]}, so V(r) > V(d) for r ≠ d; {vd_text}; "
                               f"{GLOBAL_READING}: holds (implied by the stricter reading)")
    cs = _critical_structure(dV, r, R)
    exact_note = ""
    if isinstance(cs, guard.Unknown):
        exact_note = f"; the exact test was not run: {budget_text(cs)}"
    elif cs is not None:
        glob = _global_minimum(V, r, R, d, Vd, far, cs)
        if glob is not None and (glob[0] is False or vd_sign is not None):
            holds, method, detail = glob
            return holds, method, f"{detail}; {vd_text}; {GLOBAL_READING}; {strict_text}"
        exact_note = "; the exact test did not decide"
    bad = None
    for k in range(1, SAMPLES):
        rv = R * sp.Rational(k, SAMPLES)
        if rv == d:
            continue
        try:
            guard.checkpoint("sampling V(r) − V(d)")
        except guard.Undecided as exc:
            return None, "open", f"V(r) > V(d): {budget_text(exc.unknown)}"
        val = sp.N(V.subs(r, rv) - Vd, 50)
        if val.is_number and val.is_real and val < -_TOL:
            bad = (rv, val)
            break
    if bad:
        return False, "sampled", (f"V({bad[0]}) < V(d) at the exact point r = {bad[0]} "
                                  f"(V(r) − V(d) ≈ {float(bad[1]):.4g}, 50 digits): r = d is "
                                  f"not the global minimum; {GLOBAL_READING}; {strict_text}")
    return None, "sampled", (f"V(r) > V(d) at {SAMPLES - 1} exact points of (0, R), {vd_text}; "
                             f"not decided exactly{exact_note}; {GLOBAL_READING}; {strict_text}")


def nonnegative(V, dV, r, R) -> tuple[bool | None, str, str, sp.Rational | None]:
    """V ≥ 0 on (0, R) (the preamble of Definition defswarm, "nonnegative"), on its own —
    what W ≥ 0 and the bounds built on it need (:mod:`verify.theory.proofs.checks`).
    (holds, method, detail, witness): ``witness`` is a rational r in (0, R) with
    V(r) < 0 (near V's most negative local minimum) when it fails, else None.

    Exact as :func:`unique_minimum` (V' rational without a pole in (0, R): V at its
    local minima and its one-sided limits where V decreases towards 0 or R); otherwise
    sampled at exact points (a negative sample is a failure at an exact point)."""
    cs = _critical_structure(dV, r, R)
    note = ""
    if isinstance(cs, guard.Unknown):
        note = f"; the exact test was not run: {budget_text(cs)}"
    elif cs is not None:
        crit, pts, signs, _ = cs
        worst, undecided, limit_fails = None, [], ""
        for j, c in enumerate(crit):
            if not (signs[j] < 0 < signs[j + 1]):
                continue
            guard.checkpoint("V at its local minima")
            val = V.subs(r, c)
            if _number(c).is_Rational:
                val = guard.simplify(val, fallback=lambda u: val)
            s, how = _sign_of_number(val)
            if s is None:
                undecided.append(c)
            elif s < 0:
                v = sp.N(val, 30)
                if worst is None or v < worst[1]:
                    worst = (c, v, how)
        for at, want, side in ((0, signs[0] > 0, "+"), (R, signs[-1] < 0, "-")):
            if not want:
                continue
            lim = _lim(V, r, at, side)
            if lim is None or isinstance(lim, guard.Unknown):
                undecided.append(f"r → {at}{side}")
                continue
            if lim == sp.oo:
                continue
            s, _ = _sign_of_number(lim)
            if s is None:
                undecided.append(f"r → {at}{side}")
            elif s < 0:
                limit_fails = f"V → {lim} < 0 as r → {at}{side}"
        if worst is not None:
            c, v, how = worst
            return False, "exact", (f"V has a local minimum at r ≈ {float(c):.6g} with "
                                    f"V ≈ {float(v):.4g} < 0 ({how}; critical points by exact "
                                    f"real-root isolation)"), _short_rational(V, r, c)
        if limit_fails:
            s_ok, s_method, s_detail, s_witness = _sampled_nonnegative(V, r, R, "")
            return False, "limit", limit_fails + (f"; {s_detail}" if s_ok is False else ""), \
                s_witness
        if not undecided:
            return True, "exact", ("V ≥ 0 at every local minimum of V in (0, R) and where V "
                                   "decreases towards 0 or R (critical points by exact "
                                   "real-root isolation)"), None
        note = "; the exact test did not decide at " + ", ".join(
            f"{float(c):.6g}" if not isinstance(c, str) else c for c in undecided)
    return _sampled_nonnegative(V, r, R, note)


def _short_rational(V, r, c) -> sp.Rational:
    """A short rational near the real number ``c`` where V is still negative (``c``'s own
    60-digit approximation if the short one is not)."""
    for digits in (6, 9, 12):
        q = sp.Rational(round(float(sp.N(c, 30)) * 10 ** digits), 10 ** digits)
        v = sp.N(V.subs(r, q), 30)
        if v.is_number and v.is_real and v < 0:
            return q
    return _approx(c)


def _sampled_nonnegative(V, r, R, note):
    worst = None
    for k in range(1, SAMPLES):
        rv = R * sp.Rational(k, SAMPLES)
        guard.checkpoint("sampling V(r)")
        val = sp.N(V.subs(r, rv), 50)
        if val.is_number and val.is_real and val < -_TOL and (worst is None or val < worst[1]):
            worst = (rv, val)
    if worst is not None:
        return False, "sampled", (f"V({worst[0]}) ≈ {float(worst[1]):.4g} < 0 at an exact "
                                  f"point (50 digits)"), worst[0]
    return None, "sampled", (f"V ≥ 0 at {SAMPLES - 1} exact points of (0, R); not decided "
                             f"exactly{note}"), None


def items(pt) -> tuple[DefItem, ...]:
    """Every item of Definition defswarm for the potential ``pt`` (PotentialTerms)."""
    r, R, d = pt.r, pt.R, pt.d
    out = []
    for pair, V, dV in (("initial", pt.V_initial, pt.dV_initial),
                        ("other", pt.V_other, pt.dV_other)):
        ok, method, detail = unique_minimum(V, dV, r, R, d, far=(pair == "other"))
        out.append(DefItem(pair, "1", "V ≥ 0 with a unique (global) minimum at r = d", ok,
                           method, detail))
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
