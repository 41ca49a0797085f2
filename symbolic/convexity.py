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
  More generally the terms of H that still depend on x or t are grouped by their
  non-numeric factor q(x, t): H = M + Σ_q q C_q, and each q·C_q with q provably ≥ 0
  and C_q a constant positive semidefinite matrix (exact principal minors) is dropped
  (:func:`_split_psd`): e^{a+b} [[1, 1], [1, 1]] from exp(a + b), 12(a − b)² [[1, −1],
  [−1, 1]] from (a − b)⁴, the log-sum-exp Hessian; the terms of one diagonal entry
  that are not ≥ 0 one by one are first summed and cancelled (guarded), so
  1/√(x²+1) − x²/(x²+1)^{3/2} becomes (x²+1)^{−3/2} ≥ 0.  Products σ(u)^a σ(−u)^b of
  logistic factors (σ(u) = 1/(1 + e^{−u}), :mod:`symbolic.intervals.logistic`) are one
  atom on [0, a^a b^b/(a + b)^(a + b)] (softplus'' ≤ 1/4); where SymPy writes softplus''
  nested, (e^u − e^{2u}/(e^u + 1))/(e^u + 1), the exponentials are written in s = σ(u)
  (:func:`_logistic_substitute`, an atom on [0, 1]).  When Gershgorin and the Weyl split
  do not certify λ_min(M) > 0, a branch and bound over the atoms' box with a ball
  Cholesky of the interval matrix M(B) on each sub-box does
  (:func:`_ball_matrix_lambda_min`).  The splits are tried in turn
  (:data:`_ATTEMPTS`); the first certified μ > 0 is returned.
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
from .intervals import Box, compile_interval, gershgorin_lower, symmetric_lambda_min_bounds
from .intervals.logistic import logistic_groups, one_plus_exp as _one_plus_exp
from .intervals.logistic import peak as logistic_peak
from .intervals.box import _split as _split_bounds    # widest coordinate halved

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

    def _logistic(self, u, a, b):
        """σ(u)^a σ(-u)^b: a power of the atom 1/(1 + e^{∓u}) when a or b is 0 (the
        same atom as the factor alone), else one atom on [0, a^a b^b / (a + b)^(a + b)]."""
        if b == 0:
            return self.atom(("1/(1 + exp)", -u), 0.0, 1.0) ** a
        if a == 0:
            return self.atom(("1/(1 + exp)", u), 0.0, 1.0) ** b
        return self.atom((("sigma", a, b), u), 0.0,
                         math.nextafter(float(logistic_peak(a, b)), math.inf))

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
        if e.is_Mul:      # σ(u)^a σ(-u)^b in [0, a^a b^b / (a + b)^(a + b)] (one atom)
            found = logistic_groups(e)
            if found is not None and all(u.is_extended_real for u, _, _ in found[0]):
                groups, rest = found
                parts = [self._logistic(u, a, b) for u, a, b in groups if a or b]
                return sp.Mul(*parts, *[self.sub(f) for f in rest])
        return e.func(*[self.sub(a) for a in e.args])


def _terms(e):
    """The terms of ``e``, expanded when small.  Any split of an entry into a sum is a
    valid H = M + D (the certificate stays rigorous), so when the guarded expand runs
    out (:mod:`symbolic.guard`) the terms of ``e`` as it is are used: a certificate may
    then be missed, never made up."""
    if sp.count_ops(e) <= MAX_EXPAND_OPS:
        e = guard.expand(e, fallback=e)
    return sp.Add.make_args(e)


#: the largest logistic power e^{±ju} rewritten by :func:`_logistic_substitute`
_MAX_LOGISTIC_POWER = 4
#: own deadline (s) of each guarded cancel of one logistic term
_CANCEL_SECONDS = 2.0


def _logistic_substitute(e, atoms: "_Atoms"):
    """``e`` with the softplus family written in s = σ(u) = 1/(1 + e^{-u}) (an atom on
    [0, 1]) wherever 1 + e^u appears: e^{ju} = (s/(1 - s))^j, e^{-ju} = ((1 - s)/s)^j
    (identities for s in (0, 1)), each additive term that then shows s cancelled (a
    guarded ``cancel``).  The nested form SymPy gives the second derivative of
    log(1 + e^{x - a(t)}), (e^u - e^{2u}/(e^u + 1))/(e^u + 1), becomes s(1 - s): bounded
    on [0, 1] whatever u.  A cancel that runs out, or a pole left at s = 0 or 1, only
    makes the interval enclosure unbounded (no certificate, never a false one)."""
    us = []
    for a in e.atoms(sp.Add):
        vk = _one_plus_exp(a ** -1)
        if vk is None or not (vk[0].free_symbols & atoms.vars) or not vk[0].is_extended_real:
            continue
        if vk[0] not in us and -vk[0] not in us:
            us.append(vk[0])
    if not us:
        return e
    sig = {u: atoms.atom(("sigma", u), 0.0, 1.0) for u in us}

    def repl(f):
        w = f.args[0]
        for u, sv in sig.items():
            for j in range(1, _MAX_LOGISTIC_POWER + 1):
                if w == j * u:
                    return (sv / (1 - sv)) ** j
                if w == -j * u:
                    return ((1 - sv) / sv) ** j
        return f

    e2 = e.replace(lambda f: isinstance(f, sp.exp), repl)
    if e2 == e:
        return e
    svals = set(sig.values())
    out, pure = [], []
    for term in sp.Add.make_args(e2):
        if not term.free_symbols & svals:
            out.append(term)
        elif term.free_symbols & atoms.vars:
            out.append(_cancel_factor(term))
        else:                      # a function of the s's only: cancelled as one
            pure.append(term)
    if pure:
        out.append(_cancel_factor(sp.Add(*pure)))
    return sp.Add(*out)


def _cancel_factor(e):
    c = guard.cancel(e, fallback=lambda _u: e, seconds=_CANCEL_SECONDS)
    return guard.factor(c, fallback=lambda _u: c, seconds=_CANCEL_SECONDS)


def _logistic_back(e, atoms: "_Atoms"):
    """``e`` (from :func:`_logistic_substitute`) with each s = σ(u) written back as
    1/(1 + e^{-u}) and each factor 1 - s, s - 1 as ±1/(1 + e^u) (identities), so that
    the interval code sees σ(u)^a σ(-u)^b with u once (:mod:`symbolic.intervals.logistic`)."""
    back, lin = {}, {}
    for (kind, u), sv in atoms.syms.items():
        if kind == "sigma":
            back[sv] = 1 / (1 + sp.exp(-u))
            lin[1 - sv] = 1 / (1 + sp.exp(u))
            lin[sv - 1] = -1 / (1 + sp.exp(u))
    if not back:
        return e
    return e.xreplace(lin).xreplace(back)


def _psd_exact(C: sp.Matrix) -> bool:
    """True when the constant symmetric matrix ``C`` (exact numbers) is positive
    semidefinite: every principal minor >= 0, in exact rational arithmetic."""
    from itertools import combinations
    n = C.rows
    try:
        Q = C.applyfunc(lambda v: sp.Rational(v) if v.is_Float else v)
    except (TypeError, ValueError):
        return False
    if not all(v.is_Rational for v in Q) or Q != Q.T:
        return False
    if n > 8:
        return False
    for k in range(1, n + 1):
        for idx in combinations(range(n), k):
            if Q.extract(list(idx), list(idx)).det(method="bareiss") < 0:
                return False
    return True


def _split_psd(E, atoms: "_Atoms", expand: bool):
    """(M, dropped, reason): E = M + sum_q q(x, t) C_q with each q >= 0 (SymPy proves
    it, finite) and each constant C_q positive semidefinite (exact), so λ_min(E) >=
    λ_min(M); M depends on the atoms only.  A diagonal term q ≥ 0 is the case C_q =
    e_k e_k^T; e^{x+y} [[1, 1], [1, 1]] (exp(x + y)), 12 (x - y)^2 [[1, -1], [-1, 1]]
    ((x - y)^4) are rank-one ones.  ``reason`` (M None) names the term that fits no
    such split."""
    n = E.rows
    M = sp.zeros(n, n)
    groups: dict = {}
    for r in range(n):
        for c in range(n):
            for term in (_terms(E[r, c]) if expand else sp.Add.make_args(E[r, c])):
                if not (term.free_symbols & atoms.vars):
                    M[r, c] += term
                    continue
                coeff, rest = term.as_coeff_Mul()
                g = groups.setdefault(rest, {})
                g[r, c] = g.get((r, c), sp.S.Zero) + coeff
    groups = _merge_diagonal(groups, atoms)
    dropped, reason = _check_groups(groups, n)
    if reason:       # the same q may be written two ways: regroup by cancelled q, once
        again = _merge_diagonal(_regroup_cancelled(groups), atoms)
        if again != groups:
            dropped, reason = _check_groups(again, n)
    return (None, [], reason) if reason else (M, dropped, "")


def _regroup_cancelled(groups: dict) -> dict:
    """``groups`` keyed by the cancelled q (guarded; a numeric factor moves into the
    coefficients): q C + q' C' with q' = q up to form is one group q (C + C')."""
    out: dict = {}
    for rest, entries in groups.items():
        c = guard.cancel(rest, fallback=lambda _u, rest=rest: rest, seconds=_CANCEL_SECONDS)
        k, q = c.as_coeff_Mul()
        g = out.setdefault(q, {})
        for rc, v in entries.items():
            g[rc] = g.get(rc, sp.S.Zero) + k * v
    return out


def _check_groups(groups: dict, n: int):
    """(the dropped terms, "") when every group is q >= 0 times a PSD constant matrix,
    else ([], the term that is not)."""
    dropped = []
    for rest, entries in groups.items():
        C = sp.zeros(n, n)
        for (r, c), v in entries.items():
            C[r, c] = v
        if all(v == 0 for v in C):
            continue
        diagonal = all(r == c for r, c in entries)
        where = "H[{},{}]".format(*(k + 1 for k in next(iter(entries))))
        if not _certainly_nonnegative(rest):
            return [], (f"{where} has the term {rest} (times {C[next(iter(entries))]}), "
                        "unbounded in x or t and not provably >= 0" if diagonal else
                        f"{where} has the term {rest}, unbounded in x or t, whose "
                        "coefficient matrix is off-diagonal and not provably >= 0")
        if not _psd_exact(C):
            return [], (f"{where} has the term {rest}, unbounded in x or t, with a "
                        "coefficient matrix not positive semidefinite")
        dropped.append(sp.Mul(C[next(iter(entries))], rest) if diagonal and len(entries) == 1
                       else rest)
    return dropped, ""


def _certainly_nonnegative(q) -> bool:
    """SymPy proves q >= 0 and finite (for real symbols), also after each univariate
    quadratic a x^2 + b x + c in it is written as a (x + b/2a)^2 + (c - b^2/4a) (an
    identity: 1/sqrt(x^2 - 2x + 2) is positive because (x - 1)^2 + 1 is)."""
    if q.is_nonnegative is True and q.is_finite is True:
        return True
    r = q.replace(lambda e: e.is_Add, _completed_square)
    return r != q and r.is_nonnegative is True and r.is_finite is True


def _completed_square(e):
    free = [v for v in e.free_symbols if v.is_extended_real]
    if len(free) != 1 or len(e.free_symbols) != 1:
        return e
    x = free[0]
    try:
        p = sp.Poly(e, x)
    except sp.PolynomialError:
        return e
    if p.degree() != 2 or not all(c.is_Rational for c in p.all_coeffs()):
        return e
    a, b, c = p.all_coeffs()
    return a * (x + b / (2 * a)) ** 2 + (c - b ** 2 / (4 * a))


def _merge_diagonal(groups: dict, atoms: "_Atoms") -> dict:
    """``groups`` with, per diagonal entry k, the terms that are not provably >= 0 one by
    one (e.g. 1/sqrt(x^2 + 1) - x^2/(x^2 + 1)^(3/2) from sqrt(1 + x^2)) summed and
    cancelled (guarded) into one term, kept when SymPy proves that sum >= 0."""
    single: dict = {}
    bad = set()
    for rest, entries in groups.items():
        if len(entries) == 1:
            (r, c), v = next(iter(entries.items()))
            if r == c:
                single.setdefault(r, []).append(rest)
                if not (_certainly_nonnegative(rest) and v >= 0):
                    bad.add(r)
    if not bad:
        return groups
    out = dict(groups)
    for k in sorted(bad):
        rests = single[k]
        if len(rests) < 2:
            continue
        total = sp.Add(*[groups[q][k, k] * q for q in rests])
        for op in (guard.cancel, guard.factor):
            merged = op(total, fallback=lambda _u: None, seconds=_CANCEL_SECONDS)
            if merged is not None and (merged.free_symbols & atoms.vars) \
                    and _certainly_nonnegative(merged):
                for q in rests:
                    del out[q]
                g = dict(out.get(merged, {}))
                g[k, k] = g.get((k, k), sp.S.Zero) + 1
                out[merged] = g
                break
    return out


def _modulus_of(M, atoms: "_Atoms") -> float:
    """A certified lower bound on λ_min(M) over the atoms' box (Gershgorin, and the
    split M = C + (M - C) with C = M at the box centre, Weyl); -inf if none."""
    syms = tuple(atoms.ranges)
    box = Box(syms, tuple(atoms.ranges[s] for s in syms)) if syms else Box((), ())
    used = set().union(*(e.free_symbols for e in M)) if M.rows else set()
    if used - set(syms):
        return -math.inf
    lower = float(gershgorin_lower(M, box, tol=1e-9, max_boxes=4000).lower)
    if syms:
        C = M.xreplace({s: sp.Rational(lo + hi) / 2 for s, (lo, hi) in atoms.ranges.items()})
        lc = float(gershgorin_lower(C, Box((), ())).lower)
        lr = float(gershgorin_lower(M - C, box, tol=1e-9, max_boxes=4000).lower)
        if math.isfinite(lc + lr):
            lower = max(lower, math.nextafter(lc + lr, -math.inf))
        if lower <= 0:
            lower = max(lower, _ball_matrix_lambda_min(M, box))
    return lower if math.isfinite(lower) else -math.inf


#: boxes of the atoms' box that :func:`_ball_matrix_lambda_min` may evaluate
BALL_BOXES = 600


def _ball_matrix_lambda_min(M, box: Box, max_boxes: int = BALL_BOXES) -> float:
    """A certified lower bound on λ_min(M(a)) over the atoms' ``box``: branch and bound
    in which each sub-box B gets the lower bound of
    :func:`~symbolic.intervals.symmetric_lambda_min_bounds` on the interval matrix
    M(B) (a ball Cholesky of M(B) - τI: every pivot ball contains the pivot of every
    matrix in M(B), so all pivots > 0 prove λ_min > τ on all of B); the worst box is
    split first.  Tighter than Gershgorin when an atom enters several entries, e.g.
    q(a) [[1, -1], [-1, 1]] + C.  -inf when nothing finite is certified."""
    import heapq

    from flint import ctx
    n = M.rows
    pairs = [(k, l) for k in range(n) for l in range(k, n)]
    try:
        ev = compile_interval([M[k, l] for k, l in pairs], box.symbols, prec=96)
    except (TypeError, ValueError, NotImplementedError):
        return -math.inf

    def bound(bounds):
        ivs = ev.evaluate(bounds)
        if not all(iv.is_finite for iv in ivs):
            return -math.inf
        with ctx.workprec(ev.prec):
            balls = {kl: iv.ball() for kl, iv in zip(pairs, ivs)}
            A = [[balls[min(k, l), max(k, l)] for l in range(n)] for k in range(n)]
        lo, _ = symmetric_lambda_min_bounds(A, prec=ev.prec)
        return lo

    heap = [(bound(box.bounds), 0, box.bounds)]
    count = 1
    while count < max_boxes:
        worst, _, b = heap[0]
        if worst > 0 and count >= 64:      # certified; a few more splits tighten it
            break
        try:
            guard.checkpoint("ball matrix bound")
        except guard.Undecided:
            break
        halves = _split_bounds(b)
        if halves is None:
            break
        heapq.heappop(heap)
        for h in halves:
            count += 1
            heapq.heappush(heap, (bound(h), count, h))
    return heap[0][0]


#: the splits :func:`uniform_modulus` tries, in order: the softplus family as products
#: of logistic factors or in s = σ(u); the entries' terms expanded or as they are
_ATTEMPTS = (("products", True), ("products", False), ("sigma", False), ("sigma", True))


def uniform_modulus(H, variables) -> tuple[Modulus | None, str]:
    """A modulus μ with λ_min(H(x, t)) ≥ μ for all real values of ``variables`` (the state
    symbols and t), or ``(None, reason)``.  See the module docstring for the argument.
    Several rigorous splits are tried (the softplus family as products of logistic
    factors, :func:`rewrite_logistic`, or in s = σ(u), :func:`_logistic_substitute`;
    terms as they are or expanded); the best certified bound is returned."""
    H = sp.Matrix(H)
    best, best_how, first_reason = -math.inf, "", ""
    prepared: dict = {}
    for logistic, expand in _ATTEMPTS:
        if logistic == "sigma" and not H.has(sp.exp):
            continue
        if logistic not in prepared:
            atoms = _Atoms(variables)
            if logistic == "products":
                E = H.applyfunc(lambda e: atoms.sub(rewrite_logistic(rewrite_hyperbolic(e))))
            else:
                E = H.applyfunc(lambda e: atoms.sub(
                    _logistic_substitute(rewrite_hyperbolic(e), atoms)))
            prepared[logistic] = atoms, E
        atoms, E = prepared[logistic]
        M, dropped, reason = _split_psd(E, atoms, expand)
        if M is None:
            first_reason = first_reason or reason
            continue
        try:
            lower = _modulus_of(M, atoms)
        except (TypeError, NotImplementedError, ValueError) as exc:
            first_reason = first_reason or f"no interval enclosure ({type(exc).__name__}: {exc})"
            continue
        if not math.isfinite(lower):
            first_reason = first_reason or "the bounded-atom enclosure is unbounded"
            continue
        if lower > best:
            best, best_how = lower, _how(dropped, atoms)
        if best > 0:
            break           # the first certified modulus > 0 stands (the splits cost time)
    if not math.isfinite(best):
        return None, first_reason or "no certified bound"
    return Modulus(best, best_how), ""


def _how(dropped, atoms: "_Atoms") -> str:
    how = ["H = M + D"]
    if dropped:
        how.append(f"D = terms q >= 0 times constant PSD matrices ("
                   f"{', '.join(map(str, dropped[:3]))}" + (", ..." if len(dropped) > 3 else "")
                   + ")")
    syms = tuple(atoms.ranges)
    if syms:
        how.append(f"M over {len(syms)} bounded atom(s) ("
                   + ", ".join(_atom_text(k) for k in list(atoms.syms)[:3])
                   + (", ..." if len(syms) > 3 else "") + ") in interval arithmetic")
    else:
        how.append("M constant")
    return "; ".join(how)


def _atom_text(key) -> str:
    f, u = key
    if isinstance(f, tuple):          # ("sigma", a, b): σ(u)^a σ(-u)^b
        return f"sigma({u})^{f[1]} sigma({-u})^{f[2]}"
    name = f if isinstance(f, str) else f.__name__
    if name == "1/(1 + exp)":
        return f"1/(1 + exp({u}))"
    if name == "sigma":
        return f"1/(1 + exp({-u}))"
    return f"{name}({u})"


def region_lambda_min(H, box: Box, max_boxes: int = 4000) -> float | None:
    """Certified lower bound on λ_min(H) over ``box`` (Gershgorin, branch and bound on the
    rewritten Hessian; the better of that and λ_min(C) + Gershgorin(H − C) with C the
    constant part of each entry); ``None`` if nothing finite was certified.  With
    exponentials, the softplus family is first written as σ(u)^a σ(−u)^b whatever form
    SymPy gave it (:func:`_logistic_substitute`, :func:`_logistic_back`); the other form
    is tried too unless that one certifies a bound > 0."""
    H = sp.Matrix(H).applyfunc(rewrite_hyperbolic)
    forms = []
    if H.has(sp.exp):
        atoms = _Atoms(box.symbols)
        L = H.applyfunc(lambda e: _logistic_back(_logistic_substitute(e, atoms), atoms))
        if L != H:
            forms.append(L.applyfunc(rewrite_logistic))
    forms.append(H.applyfunc(rewrite_logistic))
    best = -math.inf
    for F in forms:
        best = max(best, _region_bound(F, box, max_boxes))
        if best > 0:
            break
    return best if math.isfinite(best) else None


def _region_bound(H, box: Box, max_boxes: int) -> float:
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
    return best
