"""Precise diagnoses of mathematically bad specs.

:func:`symbolic.assumptions.check_assumptions` says *whether* the theorems' premises
hold; this module says *where and why* they fail, in one sentence a user can act on:

* ``nonconvex``            H_i has a negative eigenvalue at a point of the region;
* ``not-strongly-convex``  H_i is positive semidefinite but its smallest eigenvalue is 0
                           somewhere (x**4 at x = 0): Assumption as1 needs a positive bound;
* ``singular-hessian``     det H_i = 0 at a point of the region: φ_i needs H_i⁻¹, so the
                           controller (and the generated C) is undefined there;
* ``hessian-not-finite``   H_i is not finite at a point of the region (e.g. log(x) at x = 0);
* ``initial-collision``    explicit initial positions closer than the minimum separation;
* ``initial-disconnected`` explicit initial positions whose neighbour graph is disconnected
                           (the components are listed);
* ``g-unbounded``          g_i(t) (of ∇f_i = σx + g_i(t)) or a derivative has a pole on the
                           horizon [0, t_end] (e.g. 1/(t - 5) on [0, 10], tan(t) at π/2);
* ``beta-below-bound``     a WARNING: β is below the certified bound on the required β
                           (:mod:`verify.theory.gains`), with the margin — not an error, the bound
                           is an over-approximation.

A point is found by sampling the region (|x_k| <= checks.x_box, t in [0, t_end]) and
refining the smallest eigenvalue with a pattern search; it is then snapped to a nearby
simple number (0, an integer, a small fraction, a multiple of π) when that keeps the
finding exact (det H = 0 exactly at the snapped point, or a negative eigenvalue).
The region, the sampling and the snapping are deterministic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable

import numpy as np
import sympy as sp

from symbolic import guard
from .geometry import MIN_SEPARATION, closest_between, initial_graph
from .derive import AGENT_INDEX, Derivation, Symbols, cost_expr

GRID_PER_AXIS = {1: 41, 2: 17, 3: 9}   # full grid for up to 3 variables
N_RANDOM = 600           # random points for more variables
SEARCH_EVALS = 600       # pattern-search budget (evaluations) per finding
MAX_AGENTS_LISTED = 6    # agents named per diagnosis before "... and K more"


@dataclass(frozen=True)
class Diagnosis:
    code: str                    # see the module docstring
    severity: str                # "error" (a premise fails) | "warning"
    agents: tuple[int, ...]      # agents concerned (empty: the whole spec)
    message: str

    def to_text(self) -> str:
        return f"{self.severity.upper()}: {self.message}"

    def to_markdown(self) -> str:
        return f"**{self.severity.upper()}**: {self.message}"

    def to_dict(self) -> dict:
        return {"code": self.code, "severity": self.severity, "agents": list(self.agents),
                "message": self.message}


# ---------------------------------------------------------------------------
# formatting
# ---------------------------------------------------------------------------


def agents_text(agents: Iterable[int]) -> str:
    """"agent 3", "agents 1-6", "agents 1, 3, 5" (1-based, as in the paper)."""
    a = sorted(agents)
    if len(a) == 1:
        return f"agent {a[0]}"
    runs, start = [], a[0]
    for prev, cur in zip(a, a[1:] + [None]):
        if cur != prev + 1:
            runs.append(f"{start}" if start == prev else f"{start}-{prev}")
            start = cur
    return "agents " + ", ".join(runs)


def _num(v) -> str:
    if isinstance(v, sp.Basic):
        if v.is_Rational or v.is_Integer:
            return str(v)
        f = float(v)
        return f"{v} ≈ {f:.6g}"
    v = float(v)
    if v == 0:
        return "0"
    return f"{v:.6g}"


def _point(syms, values) -> str:
    return "(" + ", ".join(f"{s}={_num(v)}" for s, v in zip(syms, values)) + ")"


def _matrix_text(H: sp.MatrixBase) -> str:
    if H.shape == (1, 1):
        return f"[[{H[0, 0]}]]"
    return "[" + ", ".join("[" + ", ".join(str(e) for e in H.row(r)) + "]"
                           for r in range(H.rows)) + "]"


def _who(agents, i_dependent: bool) -> tuple[str, str]:
    """(subject, Hessian name): ("agent 2", "H_2") or ("agents 1-6", "H_i")."""
    if len(agents) == 1:
        return f"agent {agents[0]}", f"H_{agents[0]}"
    return agents_text(agents), "H_i"


# ---------------------------------------------------------------------------
# Hessian: convexity, strong convexity, singularity
# ---------------------------------------------------------------------------


def _region(der: Derivation, syms) -> tuple[np.ndarray, np.ndarray]:
    b = der.problem.checks.x_box
    T = der.problem.simulation.t_end
    lo = np.array([0.0 if s == der.symbols.t else -b for s in syms])
    hi = np.array([T if s == der.symbols.t else b for s in syms])
    return lo, hi


def _samples(lo, hi, seed: int) -> np.ndarray:
    k = len(lo)
    if k <= 3:
        axes = [np.unique(np.concatenate([np.linspace(l, h, GRID_PER_AXIS[k]),
                                          [0.0] if l < 0 < h else []]))
                for l, h in zip(lo, hi)]
        return np.array(np.meshgrid(*axes, indexing="ij")).reshape(k, -1).T
    rng = np.random.default_rng(seed)
    pts = lo + (hi - lo) * rng.random((N_RANDOM, k))
    centre = np.where((lo < 0) & (hi > 0), 0.0, (lo + hi) / 2)
    return np.vstack([centre, lo, hi, pts])


class _HessianFn:
    """λ_min of H(p) at many points at once (NaN where H is not finite)."""

    def __init__(self, H: sp.MatrixBase, syms, extra=()):
        self.m = H.rows
        self.f = sp.lambdify(list(syms) + list(extra), list(H), "numpy")  # a flat list

    def evaluate(self, pts: np.ndarray, extra=(), det: bool = False):
        with np.errstate(all="ignore"):
            raw = self.f(*pts.T, *extra)
            n = pts.shape[0]
            H = np.empty((n, self.m, self.m))
            for r in range(self.m):
                for c in range(self.m):
                    H[:, r, c] = np.broadcast_to(np.asarray(raw[r * self.m + c], dtype=float), (n,))
            finite = np.all(np.isfinite(H), axis=(1, 2))
            lam = np.full(n, np.nan)
            dets = np.full(n, np.nan)
            if finite.any():
                Hs = 0.5 * (H[finite] + np.swapaxes(H[finite], 1, 2))
                lam[finite] = np.linalg.eigvalsh(Hs)[:, 0]
                if det:
                    dets[finite] = np.linalg.det(Hs)
        return (lam, finite, dets) if det else (lam, finite)

    def one(self, p, extra=(), what: str = "lam") -> float:
        lam, _, det = self.evaluate(np.asarray(p, dtype=float)[None, :], extra, det=True)
        return float({"lam": lam, "det": det, "abslam": np.abs(lam)}[what][0])


def _search(fn: _HessianFn, P0: np.ndarray, lo, hi, I=None, what="lam"):
    """Pattern search in the box, one start per row of ``P0`` (agent indices ``I`` for
    an i-dependent Hessian), minimising λ_min (``what``: "lam"), det H ("det": smooth
    where λ_min has a plateau, e.g. diag(12(x-1)², 2)) or |λ_min| ("abslam").  All rows
    and their 2k neighbours are evaluated in one call per step.  Returns the points and
    λ_min there."""
    def costs(P, Ir):
        lam, _, det = fn.evaluate(P, () if Ir is None else (Ir,), det=True)
        v = {"lam": lam, "det": det, "abslam": np.abs(lam)}[what]
        return np.where(np.isfinite(v), v, np.inf)

    P = np.array(P0, dtype=float)
    A, k = P.shape
    best = costs(P, I)
    step = np.tile((hi - lo) / 8, (A, 1))
    floor = 1e-12 * np.maximum(1.0, np.abs(hi - lo))
    moves = np.concatenate([np.eye(k), -np.eye(k)])            # (2k, k)
    Irep = None if I is None else np.repeat(np.asarray(I, dtype=float), 2 * k)
    rows = np.arange(A)
    for _ in range(SEARCH_EVALS // (2 * k) + 1):
        active = ~np.all(step <= floor, axis=1)
        if not active.any():
            break
        cand = np.clip(P[:, None, :] + step[:, None, :] * moves[None, :, :], lo, hi)
        c = costs(cand.reshape(-1, k), Irep).reshape(A, 2 * k)
        j = np.argmin(c, axis=1)
        cj = c[rows, j]
        imp = active & (cj < best)
        P[imp] = cand[imp, j[imp]]
        best[imp] = cj[imp]
        step[active & ~imp] /= 2
    lam = fn.evaluate(P, () if I is None else (np.asarray(I, dtype=float),))[0]
    return P, lam


def _nice(v: float, lo: float, hi: float, is_t: bool) -> list:
    """Simple exact numbers near v (tried in this order), inside [lo, hi].  (The
    rationals are SymPy's ``nsimplify(v, tolerance=tol, rational=True)``, which is
    ``Rational(v).limit_denominator(ceil(1/tol))``, written out: exact and cheap.)"""
    cands = []
    for c in (0, round(v), round(2 * v) / 2):
        cands.append(sp.Rational(c))      # integers and halves: exact
    try:
        q = sp.Rational(float(v)).limit_denominator(10**6)
        if q.q <= 100:
            cands.append(q)
    except (ValueError, TypeError):  # pragma: no cover
        pass
    if is_t or abs(v) > 0.1:
        k = sp.Rational(float(v / math.pi)).limit_denominator(10**7)
        if k.q <= 12:
            cands.append(k * sp.pi)
    out = []
    for c in cands:
        if abs(float(c) - v) <= 1e-5 * max(1.0, abs(v)) and lo <= float(c) <= hi and c not in out:
            out.append(c)
    return out


def _snap(H, syms, p, lo, hi, t, want) -> tuple[list, bool]:
    """A point near p with exact coordinates where ``want`` holds exactly: "singular"
    (det H = 0) or "negative" (an eigenvalue < 0); else p itself (floats), False."""
    choices = [_nice(float(v), float(l), float(h), s == t) for v, l, h, s in zip(p, lo, hi, syms)]
    if all(choices):
        # the first candidate of each coordinate, then coordinate by coordinate alternatives
        trial = [c[0] for c in choices]
        tries = [list(trial)]
        for k, c in enumerate(choices):
            for alt in c[1:]:
                q = list(trial)
                q[k] = alt
                tries.append(q)
        for q in tries[:20]:
            Hs = sp.Matrix(H.xreplace(dict(zip(syms, q))))
            try:
                if want == "singular":       # exactly singular (else: the next point)
                    det = Hs.det()
                    if det == 0 or guard.simplify(det, fallback=None) == 0:
                        return q, True
                else:
                    ev = np.linalg.eigvalsh(np.array(Hs.evalf(30).tolist(), dtype=float))
                    if ev[0] < 0:
                        return q, True
            except (TypeError, ValueError):
                continue
    return [float(v) for v in p], False


def _lam_text(lam: float) -> str:
    return f"{lam:.6g}"


def _hessian_groups(der: Derivation):
    """(agents, H with AGENT_INDEX, uses_i) per distinct cost template."""
    from .derive import parameter_values
    p = der.problem
    groups: dict[tuple, list[int]] = {}
    for i in range(1, p.N + 1):   # cost parameters at their values: per agent ones split
        used = p.costs[i - 1].names
        vals = tuple(q.value[i - 1] for q in p.parameters if q.per_agent and q.name in used)
        groups.setdefault((id(p.costs[i - 1]), vals), []).append(i)
    sy: Symbols = der.symbols
    for agents in groups.values():
        first = agents[0]
        uses_i = "i" in p.costs[first - 1].names
        if uses_i:
            f = cost_expr(p, sy, first, AGENT_INDEX).xreplace(parameter_values(p, sy, first))
            grad = [sp.diff(f, xk) for xk in sy.x]
            H = sp.Matrix(len(sy.x), len(sy.x), lambda r, c: sp.diff(grad[r], sy.x[c]))
        else:
            H = sp.Matrix(der.agents[first - 1].hessian)
        yield agents, H, uses_i


def hessian_diagnoses(der: Derivation) -> list[Diagnosis]:
    """Where H_i is singular, indefinite or not strongly convex (cost parameters at the
    spec's values, symbolic.derive.substitute_parameters)."""
    from .derive import substitute_parameters
    der = substitute_parameters(der)
    out: list[Diagnosis] = []
    t = der.symbols.t
    for agents, H, uses_i in _hessian_groups(der):
        syms = sorted(H.free_symbols & (set(der.symbols.x) | {t}),
                      key=lambda s: (s == t, list(der.symbols.x).index(s) if s != t else 0))
        who = [[i] for i in agents] if uses_i else [agents]

        def Hof(w, H=H, uses_i=uses_i):
            return sp.Matrix(H.xreplace({AGENT_INDEX: sp.Integer(w[0])})) if uses_i else H

        if not syms:
            found = {}
            for w in who:
                for d in _constant_hessian(w, Hof(w), uses_i):
                    found.setdefault(d.code, []).append(d)
        else:
            found = _nonconstant_group(der, H, Hof, who, syms, uses_i)
        for code, ds in found.items():
            out += ds[:MAX_AGENTS_LISTED]
            if len(ds) > MAX_AGENTS_LISTED:
                rest = [a for w in ds[MAX_AGENTS_LISTED:] for a in (w if isinstance(w, list) else w.agents)]
                out.append(Diagnosis(code, "error", tuple(rest),
                                     f"{agents_text(rest)}: the same ({code}) at their own points"))
    return out


def _exactly_singular(H) -> bool | None:
    """Whether det H = 0 exactly, for a constant H (exact entries).  A rational H: its
    det is exact as computed (no simplification needed).  Otherwise the guarded
    simplify of the det decides; None when it runs out (:mod:`symbolic.guard`): then H
    is not claimed singular, and only an eigenvalue clearly < 0 is reported."""
    d = H.det()
    if d == 0 or all(e.is_Rational for e in H):
        return d == 0
    s = guard.simplify(d, fallback=None)
    return None if s is None else s == 0


def _constant_hessian(who, H, uses_i) -> list[Diagnosis]:
    subject, name = _who(who, uses_i)
    Hn = np.array(H.evalf(30).tolist(), dtype=float)
    if not np.all(np.isfinite(Hn)):   # pragma: no cover - constants are finite by the parser
        return []
    if H.rows <= 3:
        ev = sorted(H.eigenvals(multiple=True), key=lambda e: float(sp.re(e)))
        lam, lam_f = ev[0], float(sp.re(ev[0]))
    else:
        lam_f = float(np.linalg.eigvalsh(0.5 * (Hn + Hn.T))[0])
        lam = lam_f
    exact_zero = _exactly_singular(H)
    out = []
    lam_s = _num(lam) if isinstance(lam, sp.Basic) else _lam_text(lam_f)
    if lam_f < 0 and exact_zero is False or (lam_f < 0 and lam_f < -1e-12 * float(np.abs(Hn).max())):
        out.append(Diagnosis("nonconvex", "error", tuple(who),
                             f"{subject}: the cost is not convex: the constant Hessian {name} = "
                             f"{_matrix_text(H)} has eigenvalue {lam_s} < 0"))
    if exact_zero:
        if lam_f >= 0:
            out.append(Diagnosis("not-strongly-convex", "error", tuple(who),
                                 f"{subject}: the cost is convex but not strongly convex: the "
                                 f"constant Hessian {name} = {_matrix_text(H)} has eigenvalue 0 "
                                 f"(Assumption as1 needs a positive lower bound)"))
        out.append(Diagnosis("singular-hessian", "error", tuple(who),
                             f"{subject}: {name} = {_matrix_text(H)} is singular everywhere "
                             f"(det {name} = 0): {name.replace('H', 'phi')} needs {name}^-1, so the controller is "
                             f"undefined and the generated C returns inf/NaN"))
    return out


def _nonconstant_group(der, H, Hof, who, syms, uses_i) -> dict[str, list]:
    """code -> diagnoses (the first MAX_AGENTS_LISTED) then bare agent lists (the rest)."""
    t = der.symbols.t
    lo, hi = _region(der, syms)
    pts = _samples(lo, hi, seed=who[0][0])
    fn = _HessianFn(H, syms, [AGENT_INDEX] if uses_i else [])
    grids = []
    for w in who:   # one vectorised call per agent on the sample points
        grids.append(fn.evaluate(pts, (float(w[0]),) if uses_i else (), det=True))
    ok = [g[1].any() for g in grids]
    I = np.array([float(w[0]) for w in who]) if uses_i else None
    k_lam = np.array([int(np.nanargmin(g[0])) if o else 0 for g, o in zip(grids, ok)])
    k_det = np.array([int(np.nanargmin(g[2])) if o and np.isfinite(g[2]).any() else 0
                      for g, o in zip(grids, ok)])
    P1, L1 = _search(fn, pts[k_lam], lo, hi, I, "lam")
    P2, L2 = _search(fn, pts[k_det], lo, hi, I, "det")
    found: dict[str, list] = {}

    def add(code, make):   # build (and snap) only the diagnoses that are listed
        lst = found.setdefault(code, [])
        lst.append(make() if len(lst) < MAX_AGENTS_LISTED else list(w))

    for a, w in enumerate(who):
        lam, finite, dets = grids[a]
        subject, name = _who(w, uses_i)
        extra = (float(w[0]),) if uses_i else ()
        if not finite.all():
            kbad = int(np.nonzero(~finite)[0][0])
            add("hessian-not-finite", lambda: Diagnosis(
                "hessian-not-finite", "error", tuple(w),
                f"{subject}: {name} is not finite at {_point(syms, pts[kbad])}: the cost is not "
                f"twice differentiable on the region"))
        if not ok[a]:
            continue
        tol = 1e-9 * max(1.0, float(np.nanmax(np.abs(lam))))
        k0 = k_lam[a]
        p_min, lam_min = pts[k0], float(lam[k0])
        for P, L in ((P1, L1), (P2, L2)):
            if np.isfinite(L[a]) and L[a] < lam_min:
                p_min, lam_min = P[a], float(L[a])
        if lam_min < -tol:
            if lam[k0] < -tol:      # a grid point is simpler to read than a refined one
                p_min, lam_min = pts[k0], float(lam[k0])
            add("nonconvex", lambda: _nonconvex(fn, Hof(w), syms, p_min, lam_min, lo, hi, t,
                                                extra, subject, name, w))
            pos = np.nonzero(lam > tol)[0]
            if pos.size:   # λ_min changes sign inside the region: H is singular in between
                add("singular-hessian", lambda: _sign_change(
                    fn, Hof(w), syms, pts[pos[np.argmin(np.abs(lam[pos]))]], p_min, lo, hi, t,
                    I if I is None else I[a:a + 1], subject, name, w))
        elif lam_min <= tol:
            add("not-strongly-convex", lambda: Diagnosis(
                "not-strongly-convex", "error", tuple(w),
                f"{subject}: the cost is convex but not strongly convex: the smallest eigenvalue "
                f"of {name} = {_matrix_text(Hof(w))} is 0 at "
                f"{_point(syms, _snap(Hof(w), syms, p_min, lo, hi, t, 'singular')[0])} "
                f"(Assumption as1 needs a positive lower bound on the region)"))
            add("singular-hessian", lambda: _singular(Hof(w), syms, p_min, lo, hi, t, subject,
                                                      name, w))
    return found


def _nonconvex(fn, H, syms, p_min, lam_min, lo, hi, t, extra, subject, name, who) -> Diagnosis:
    q, exact = _snap(H, syms, p_min, lo, hi, t, "negative")
    lam_q = fn.one(np.array([float(v) for v in q]), extra) if exact else lam_min
    return Diagnosis("nonconvex", "error", tuple(who),
                     f"{subject}: the cost is not convex: {name} has eigenvalue "
                     f"{_lam_text(lam_q)} < 0 at {_point(syms, q)}")


def _sign_change(fn, H, syms, p_pos, p_neg, lo, hi, t, I, subject, name, who) -> Diagnosis:
    a, b = np.array(p_pos, dtype=float), np.array(p_neg, dtype=float)
    extra = () if I is None else (float(I[0]),)
    for _ in range(80):
        mid = (a + b) / 2
        if fn.one(mid, extra) > 0:
            a = mid
        else:
            b = mid
    P, _ = _search(fn, ((a + b) / 2)[None, :], lo, hi, I, "abslam")
    return _singular(H, syms, P[0], lo, hi, t, subject, name, who)


def _singular(H, syms, p, lo, hi, t, subject, name, who) -> Diagnosis:
    q, exact = _snap(H, syms, p, lo, hi, t, "singular")
    where = _point(syms, q) if exact else "about " + _point(syms, q)
    return Diagnosis("singular-hessian", "error", tuple(who),
                     f"{subject}: {name} is singular at {where} (det {name} = 0): {name.replace('H', 'phi')} needs "
                     f"{name}^-1, so the controller is undefined there and the generated C "
                     f"returns inf/NaN")


# ---------------------------------------------------------------------------
# a state no cost uses (H_i has a zero row and column: singular everywhere)
# ---------------------------------------------------------------------------


def unused_state(problem) -> tuple[str, ...]:
    """State names that no agent's cost uses (H_i then has a zero row: singular, and
    φ_i = −H_i⁻¹(…) of Eqs. usingleswarm / uswarm is undefined).  From the parse only:
    instant, before anything is derived."""
    used = set().union(*(c.names for c in problem.costs))
    return tuple(s for s in problem.state if s not in used)


def unused_state_message(problem) -> str | None:
    """The one sentence every command gives for :func:`unused_state` (``state: y is used
    by no cost, ...``), or None when every state is used."""
    unused = unused_state(problem)
    if not unused:
        return None
    names = ", ".join(unused)
    one = len(unused) == 1
    return (f"state: {names} {'is' if one else 'are'} used by no cost, so H_i is singular and "
            f"phi_i = -H_i^-1(...) is undefined; drop {names} from state or use "
            f"{'it' if one else 'them'} in a cost")


def refuse_unused_state(problem):
    """``problem`` itself, or :class:`symbolic.spec.SpecError` (key ``state``; exit code
    2 on the command line) with :func:`unused_state_message` when a state is used by no
    cost: the controller is undefined, so there is nothing to derive, check or generate."""
    msg = unused_state_message(problem)
    if msg is not None:
        from .spec import SpecError
        raise SpecError("state", msg.removeprefix("state: "))
    return problem


# ---------------------------------------------------------------------------
# g_i(t) on the horizon
# ---------------------------------------------------------------------------


def horizon_diagnoses(der: Derivation, report) -> list[Diagnosis]:
    """Poles of g_i, g_i', g_i'' on [0, t_end] for agents whose g-bounded check failed."""
    if report.g is None:
        return []
    t = der.symbols.t
    T = der.problem.simulation.t_end
    failing = [v.agent for v in report.verdicts if v.label == "g-bounded" and v.holds is not True]
    groups: dict[sp.Basic, list[int]] = {}
    for i in failing:
        groups.setdefault(sp.ImmutableMatrix(report.g[i - 1]), []).append(i)
    out = []
    for g, agents in groups.items():
        poles, which = set(), None
        for label, expr in (("g", g), ("g'", g.diff(t)), ("g''", g.diff(t, 2))):
            found = set()
            for e in expr:
                try:
                    s = sp.singularities(e, t, sp.Interval(0, T))
                except (NotImplementedError, ValueError, TypeError):
                    continue
                if isinstance(s, sp.FiniteSet):
                    found |= set(s)
            if found and which is None:
                which = label
            poles |= found
        subject = agents_text(agents)
        gname = f"g_{agents[0]}" if len(agents) == 1 else "g_i"
        vec = "[" + ", ".join(str(e) for e in g) + "]"
        if poles:
            ps = ", ".join(_num(p) for p in sorted(poles, key=float))
            what = {"g": f"{gname}(t)", "g'": f"{gname}'(t)", "g''": f"{gname}''(t)"}[which]
            poles_word = "a pole" if len(poles) == 1 else "poles"
            msg = (f"{subject}: {gname}(t) = {vec} is unbounded on the horizon [0, {T:g}]: "
                   f"{what} has {poles_word} at t = {ps} (the theorems need {gname}, {gname}', "
                   f"{gname}'' bounded; shorten simulation.t_end or change the cost)")
        else:
            detail = next(v.detail for v in report.verdicts
                          if v.label == "g-bounded" and v.agent == agents[0])
            msg = (f"{subject}: {gname}(t) = {vec} is not bounded on the horizon [0, {T:g}]: "
                   f"{detail}")
        out.append(Diagnosis("g-unbounded", "error", tuple(agents), msg))
    return out


# ---------------------------------------------------------------------------
# explicit initial positions
# ---------------------------------------------------------------------------


def initial_diagnoses(problem, min_sep: float | None = None) -> list[Diagnosis]:
    """Collisions and disconnection of ``simulation.positions`` (if given).  ``min_sep``
    defaults to the separation the simulator demands (symbolic.geometry.MIN_SEPARATION d)."""
    pos = problem.simulation.positions
    if pos is None:
        return []
    d, R = problem.swarm.d, problem.swarm.R
    frac = MIN_SEPARATION if min_sep is None else min_sep / d
    sep = frac * d
    x = np.asarray(pos, dtype=float)
    g = initial_graph(x, R, sep)
    out = []
    if g.close:
        parts = [f"agents {a} and {b} start at the same position" if r == 0 else
                 f"agents {a} and {b} start at distance {r:.3g}" for r, a, b in g.close[:5]]
        more = f" (and {len(g.close) - 5} more pairs)" if len(g.close) > 5 else ""
        out.append(Diagnosis(
            "initial-collision", "error", tuple(sorted({a for _, a, _ in g.close} | {b for *_, b in g.close})),
            f"simulation.positions: {'; '.join(parts)}{more}: closer than the minimum "
            f"separation {sep:.3g} (= {frac:g} d); V_ij is singular at r = 0"))
    if not g.connected:
        cs = g.components
        shown = ", ".join("{" + ", ".join(map(str, c[:8])) + (", ..." if len(c) > 8 else "") + "}"
                          for c in cs[:6]) + (", ..." if len(cs) > 6 else "")
        # closest pair between agent 1's component and the rest
        best = closest_between(x, cs[0], [a for c in cs[1:] for a in c])
        out.append(Diagnosis(
            "initial-disconnected", "error", tuple(a for c in cs[1:] for a in c),
            f"simulation.positions: the initial neighbour graph (pairs closer than R = {R:g}) is "
            f"disconnected: {len(cs)} components {shown}; the closest agents of different "
            f"components are {best[1]} and {best[2]} at distance {best[0]:.3g} >= R (the "
            f"theorems need a connected initial graph)"))
    return out


# ---------------------------------------------------------------------------
# the gain condition (from verify.theory.gains)
# ---------------------------------------------------------------------------


def gain_warning(gain_report) -> Diagnosis | None:
    """WARNING if β is below the certified bound on the required β (a
    :class:`verify.theory.gains.GainReport`); None if β meets it or nothing was certified."""
    c = getattr(gain_report, "certified", None)
    if c is None or not math.isfinite(c.upper) or gain_report.beta >= c.upper:
        return None
    thm = "theoremswarm" if gain_report.dynamics == "single" else "theoremswarmdouble"
    sampled = ""
    if gain_report.sampled is not None:
        sampled = (f"; along the simulated run the required beta was {gain_report.sampled:.6g}"
                   + (" (violated there too)" if gain_report.beta < gain_report.sampled else
                      " (met there)"))
    return Diagnosis(
        "beta-below-bound", "warning", (),
        f"gains.beta = {gain_report.beta:g} is below the certified bound {c.upper:.6g} on the "
        f"required beta over {gain_report.region} (margin {gain_report.margin:.6g}): the gain "
        f"condition of Theorem {thm} is not certified there{sampled}; it is a bound, not a "
        f"counterexample — raise gains.beta to {c.upper:.6g} to be sure")


# ---------------------------------------------------------------------------
# all of them
# ---------------------------------------------------------------------------


def diagnose(der: Derivation, report=None, gains=None) -> tuple[Diagnosis, ...]:
    """Every diagnosis for ``der`` (``report``: its AssumptionReport, for g_i; ``gains``:
    a verify.theory.gains.GainReport, for the β warning)."""
    out = hessian_diagnoses(der)
    if report is not None:
        out += horizon_diagnoses(der, report)
    out += initial_diagnoses(der.problem)
    if gains is not None:
        w = gain_warning(gains)
        if w is not None:
            out.append(w)
    return tuple(out)
