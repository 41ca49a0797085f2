"""Certified moduli of strong convexity for Assumption (as1): λ_min(H_i(x, t)) ≥ μ.

Two certificates, both rigorous (SymPy's assumption system and interval arithmetic
with python-flint, :mod:`symbolic.intervals`):

* :func:`uniform_modulus` — a modulus valid for **all** real x and t (as Assumption as1 is
  stated).  The Hessian is first rewritten by identities (sinh u = tanh u · cosh u, so
  sinh²u / cosh²u becomes tanh²u); then every sub-expression with a range that holds for
  every real argument (sin, cos, tanh, erf: [-1, 1]; atan: [-π/2, π/2]; sech u and
  cosh(u)^-k: (0, 1]; e^u with u ≤ 0: (0, 1]; (1 + e^u)^-k: (0, 1], after the
  derivatives of softplus are rewritten so, :func:`rewrite_logistic`) is replaced by a
  fresh variable on that range ("bounded atoms"; atoms are treated as independent, which
  only loosens the bound).  Terms of a *diagonal* entry that still depend on x or t are
  dropped when SymPy proves them finite and ≥ 0 (x², e^x, sech² ...): H = M + D with D
  diagonal ≥ 0, so λ_min(H) ≥ λ_min(M).  What is left, M, depends on the atoms only,
  which range over a bounded box, so a lower bound on λ_min(M) over that box (Gershgorin
  in interval arithmetic, and the split M = C + (M − C) with C = M at the box centre,
  constant: λ_min(M) ≥ λ_min(C) + λ_min(M − C), Weyl) holds for every x and t.  For
  log(cosh(x − a(t))) + 0.25 x²: H = 3/2 − tanh²(·) ≥ 1/2, uniformly.
* :func:`region_lambda_min` — a lower bound on the check region only (branch and bound on
  the Gershgorin bound of the rewritten Hessian).  A region-only bound is not as1.

Nothing here samples; a certificate that cannot be built returns ``None`` (with a reason)
and the caller reports "not established".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

from symbolic import guard
from .intervals import Box, gershgorin_lower

#: functions whose value lies in a fixed interval for every real argument
_RANGES = {sp.sin: (-1.0, 1.0), sp.cos: (-1.0, 1.0), sp.tanh: (-1.0, 1.0),
           sp.erf: (-1.0, 1.0), sp.atan: (-1.5707963267948968, 1.5707963267948968),
           sp.sech: (0.0, 1.0)}
MAX_EXPAND_OPS = 400


@dataclass(frozen=True)
class Modulus:
    """A certified lower bound ``lower`` on λ_min(H) and how it was obtained."""
    lower: float
    how: str


def rewrite_hyperbolic(expr):
    """sinh u → tanh u · cosh u (an identity), so sinh²u / cosh²u becomes tanh²u."""
    return expr.replace(sp.sinh, lambda u: sp.tanh(u) * sp.cosh(u))


def _one_plus_exp(f):
    """(u, k) when ``f`` is (1 + e^u)^-k with k a positive integer, else None."""
    if f.is_Pow and f.exp.is_Integer and f.exp < 0 and f.base.is_Add \
            and len(f.base.args) == 2 and sp.S.One in f.base.args:
        other = f.base.args[0] if f.base.args[1] is sp.S.One else f.base.args[1]
        if isinstance(other, sp.exp):
            return other.args[0], int(-f.exp)
    return None


def _logistic_mul(m):
    """``m`` with each e^{ju} (1 + e^u)^-k pair rewritten (:func:`rewrite_logistic`)."""
    dens = {}
    for f in m.args:
        uk = _one_plus_exp(f)
        if uk is not None:
            dens[uk[0]] = (uk[1], f)
    if not dens:
        return m
    args = list(m.args)
    for f in m.args:
        if not isinstance(f, sp.exp) or f not in args:
            continue
        for u, (k, den) in dens.items():
            j = next((j for j in range(1, k + 1) if f.args[0] == j * u), None)
            if j is not None and den in args:
                args.remove(f)
                args.remove(den)
                args += [(1 + sp.exp(-u)) ** -j, (1 + sp.exp(u)) ** (j - k)]
                break
    return sp.Mul(*args)


def rewrite_logistic(expr):
    """e^{ju} (1 + e^u)^-k → (1 + e^{-u})^-j (1 + e^u)^{j-k} for integers 0 < j ≤ k (an
    identity): the derivatives of softplus log(1 + e^u), e.g. e^u/(1 + e^u) and
    e^{2u}/(1 + e^u)², become products of factors in (0, 1] for every real u, instead of
    quotients of unbounded e^u (whose interval enclosures do not cancel)."""
    if not expr.has(sp.exp):
        return expr
    return expr.replace(lambda e: e.is_Mul, _logistic_mul)


class _Atoms:
    def __init__(self, variables):
        self.vars = frozenset(variables)
        self.syms: dict = {}      # key -> Dummy
        self.ranges: dict = {}    # Dummy -> (lo, hi)

    def atom(self, key, lo, hi):
        if key not in self.syms:
            d = sp.Dummy(f"a{len(self.syms)}", real=True, nonnegative=lo >= 0)
            self.syms[key], self.ranges[d] = d, (lo, hi)
        return self.syms[key]

    def sub(self, e):
        """``e`` with every bounded sub-expression of x, t replaced by an atom."""
        if not (e.free_symbols & self.vars) or e.is_Atom:
            return e
        if isinstance(e, sp.Pow) and isinstance(e.base, sp.cosh) and e.exp.is_integer \
                and e.exp.is_negative and e.base.args[0].is_extended_real:
            return self.atom(("sech", e.base.args[0]), 0.0, 1.0) ** (-e.exp)
        if isinstance(e, sp.exp) and e.args[0].is_extended_real and e.args[0].is_nonpositive:
            return self.atom(("exp", e.args[0]), 0.0, 1.0)
        uk = _one_plus_exp(e)
        if uk is not None and uk[0].is_extended_real:      # (1 + e^u)^-k, in (0, 1]
            return self.atom(("1/(1 + exp)", uk[0]), 0.0, 1.0) ** uk[1]
        rng = _RANGES.get(e.func)
        if rng is not None and e.args[0].is_extended_real:
            return self.atom((e.func, e.args[0]), *rng)
        return e.func(*[self.sub(a) for a in e.args])


def _terms(e):
    """The terms of ``e``, expanded when small.  Any split of an entry into a sum is a
    valid H = M + D (the certificate stays rigorous), so when the guarded expand runs
    out (:mod:`symbolic.guard`) the terms of ``e`` as it is are used: a certificate may
    then be missed, never made up."""
    if sp.count_ops(e) <= MAX_EXPAND_OPS:
        e = guard.expand(e, fallback=e)
    return sp.Add.make_args(e)


def uniform_modulus(H, variables) -> tuple[Modulus | None, str]:
    """A modulus μ with λ_min(H(x, t)) ≥ μ for all real values of ``variables`` (the state
    symbols and t), or ``(None, reason)``.  See the module docstring for the argument."""
    H = sp.Matrix(H)
    n = H.rows
    atoms = _Atoms(variables)
    M = sp.zeros(n, n)
    dropped = []
    for r in range(n):
        for c in range(n):
            e = atoms.sub(rewrite_logistic(rewrite_hyperbolic(H[r, c])))
            keep = []
            for term in _terms(e):
                if not (term.free_symbols & atoms.vars):
                    keep.append(term)
                elif r == c and term.is_nonnegative is True and term.is_finite is True:
                    dropped.append(term)
                elif r == c:
                    return None, (f"H[{r + 1},{c + 1}] has the term {term}, unbounded in x or t "
                                  "and not provably >= 0")
                else:
                    return None, (f"H[{r + 1},{c + 1}] = {H[r, c]} is off-diagonal and "
                                  "unbounded in x or t")
            M[r, c] = sp.Add(*keep)
    syms = tuple(atoms.ranges)
    box = Box(syms, tuple(atoms.ranges[s] for s in syms)) if syms else Box((), ())
    try:
        lower = float(gershgorin_lower(M, box, tol=1e-9, max_boxes=4000).lower)
        if syms:
            C = M.xreplace({s: sp.Rational(lo + hi) / 2 for s, (lo, hi) in atoms.ranges.items()})
            lc = float(gershgorin_lower(C, Box((), ())).lower)
            lr = float(gershgorin_lower(M - C, box, tol=1e-9, max_boxes=4000).lower)
            if math.isfinite(lc + lr):
                lower = max(lower, math.nextafter(lc + lr, -math.inf))
    except (TypeError, NotImplementedError, ValueError) as exc:
        return None, f"no interval enclosure ({type(exc).__name__}: {exc})"
    if not math.isfinite(lower):
        return None, "the bounded-atom enclosure is unbounded"
    how = ["H = M + D"]
    if dropped:
        how.append(f"D = diag of terms proved >= 0 ({', '.join(map(str, dropped[:3]))}"
                   + (", ..." if len(dropped) > 3 else "") + ")")
    if syms:
        how.append(f"M over {len(syms)} bounded atom(s) ("
                   + ", ".join(_atom_text(k) for k in list(atoms.syms)[:3])
                   + (", ..." if len(syms) > 3 else "") + ") in interval arithmetic")
    else:
        how.append("M constant")
    return Modulus(lower, "; ".join(how)), ""


def _atom_text(key) -> str:
    f, u = key
    name = f if isinstance(f, str) else f.__name__
    if name == "1/(1 + exp)":
        return f"1/(1 + exp({u}))"
    return f"{name}({u})"


def region_lambda_min(H, box: Box, max_boxes: int = 4000) -> float | None:
    """Certified lower bound on λ_min(H) over ``box`` (Gershgorin, branch and bound on the
    rewritten Hessian; the better of that and λ_min(C) + Gershgorin(H − C) with C the
    constant part of each entry); ``None`` if nothing finite was certified."""
    H = sp.Matrix(H).applyfunc(lambda e: rewrite_logistic(rewrite_hyperbolic(e)))
    best = -math.inf
    try:
        best = float(gershgorin_lower(H, box, tol=1e-4, max_boxes=max_boxes).lower)
        const = H.applyfunc(lambda e: sp.Add(*[t for t in sp.Add.make_args(e)
                                               if not (t.free_symbols & set(box.symbols))]))
        if any(e != 0 for e in const) and const != H:
            lc = float(gershgorin_lower(const, Box((), ())).lower)
            lr = float(gershgorin_lower(H - const, box, tol=1e-4, max_boxes=max_boxes).lower)
            if math.isfinite(lc + lr):
                best = max(best, math.nextafter(lc + lr, -math.inf))
    except (TypeError, NotImplementedError, ValueError):
        pass
    return best if math.isfinite(best) else None
