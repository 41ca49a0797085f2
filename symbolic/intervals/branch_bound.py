"""Branch and bound: :func:`maximize`, :func:`minimize` and the :data:`COMBINATIONS`
of component expressions (section 6 of :mod:`symbolic.intervals`).

A priority queue on the upper bound; boxes are pruned only with rigorous
enclosures: the natural interval extension intersected with the mean-value form
``f(c) + grad f(X) . (X - c)`` (Lebourg's mean value theorem), and monotonicity
reduction to a face when a partial derivative has a sign.

The loop is one of tvswarm's own long loops: it calls :func:`symbolic.guard.checkpoint`
before each split, and when the command's budget (:func:`symbolic.guard.budget`) is
exhausted it stops and returns the sound partial result (the rigorous bound over the
boxes still queued, ``converged`` False, ``budget`` True) instead of raising.
"""

from __future__ import annotations

import heapq
import math
from typing import Any, Callable

from flint import arb, ctx

from symbolic import guard
from .primitives import (
    DEFAULT_PREC,
    _intersect,
    _is_finite_iv,
    _iv_add,
    _iv_mul,
    _iv_sub,
    _ZERO,
    _ZERO_IV,
)
from .dual import _d_abs, _d_add, _d_max, _d_min, _d_neg, _d_sqr, _d_sqrt
from .box import _as_box, BoundResult, Box, _midpoint, _split
from .evaluator import _as_expr_list, _float_down, _float_up, IntervalEvaluator


COMBINATIONS: dict[str, Callable[[list], Any]] = {
    "max": lambda cs: cs[0] if len(cs) == 1 else _d_max(*cs),
    "min": lambda cs: cs[0] if len(cs) == 1 else _d_min(*cs),
    "sum": lambda cs: _d_add(*cs),
    "sum_abs": lambda cs: _d_add(*[_d_abs(c) for c in cs]),
    "max_abs": lambda cs: _d_max(*[_d_abs(c) for c in cs]),
    "l2": lambda cs: _d_sqrt(_d_add(*[_d_sqr(c) for c in cs])),
}
"""Interval (dual) combinations of the component expressions: the objective
of max/min over several expressions, the sum, and the L1 / L-inf / L2 norms."""


def _mean_value(vc, grad, deltas):
    """f(c) + sum_k grad_k * (X_k - c_k), skipping degenerate dimensions."""
    acc = vc
    for k, g in grad.items():
        d = deltas[k]
        if d is not None:
            acc = _iv_add(acc, _iv_mul(g, d))
    return acc


class _Objective:
    """g = combine(components), optionally negated, evaluated on boxes."""

    def __init__(self, evaluator: IntervalEvaluator, combine: Callable, negate: bool):
        self.ev = evaluator
        self.combine = combine
        self.negate = negate
        self.single = len(evaluator) == 1 and combine in (
            COMBINATIONS["max"], COMBINATIONS["min"]
        )

    def _finish(self, d):
        return _d_neg(d) if self.negate else d

    def box_value(self, bounds):
        """(enclosure of g over the box, gradient enclosure, g(mid), mid)."""
        mid = _midpoint(bounds)
        comps = self.ev._run(self.ev._inputs(bounds, True))
        comps_c = self.ev._run([((arb(x), arb(x)), None) for x in mid])
        deltas = [
            None if lo == hi else _iv_sub((arb(lo), arb(hi)), (arb(m), arb(m)))
            for (lo, hi), m in zip(bounds, mid)
        ]
        refined = []
        for (v, g), (vc, _) in zip(comps, comps_c):
            if g is not None:
                v = _intersect(v, _mean_value(vc, g, deltas))
            refined.append((v, g))
        gv, gg = self._finish(self.combine(refined))
        gc = self._finish(self.combine(comps_c))[0]
        if gg is not None and not self.single:
            gv = _intersect(gv, _mean_value(gc, gg, deltas))
        return gv, gg, gc, mid


def _face_reduce(bounds, grad):
    """Shrink to faces where g is monotone (max of g over the box is kept).

    For a dimension whose partial-derivative enclosure is >= 0 (<= 0) the
    maximum over the box is attained on the upper (lower) face, by the mean
    value theorem; a structurally zero partial lets us fix the coordinate.
    """
    new = list(bounds)
    changed = False
    for j, (lo, hi) in enumerate(bounds):
        if lo == hi:
            continue
        gj = grad.get(j)
        if gj is None:
            m = _midpoint(((lo, hi),))[0]
            new[j] = (m, m)
        elif not _is_finite_iv(gj):
            continue
        elif gj[0] >= _ZERO:
            new[j] = (hi, hi)
        elif gj[1] <= _ZERO:
            new[j] = (lo, lo)
        else:
            continue
        changed = True
    return tuple(new) if changed else None


def _split_dim(bounds, grad) -> int | None:
    """Dimension to bisect: max width*|df/dx_j| ("smear") when a finite
    gradient enclosure is known, else the widest one."""
    widths = [hi - lo for lo, hi in bounds]
    if grad is not None:
        smear = []
        for j, w in enumerate(widths):
            gj = grad.get(j, _ZERO_IV)
            if w > 0 and not _is_finite_iv(gj):
                smear = None
                break
            smear.append(w * max(abs(float(gj[0])), abs(float(gj[1]))) if w > 0 else -1.0)
        if smear is not None and max(smear, default=0.0) > 0:
            return max(range(len(smear)), key=smear.__getitem__)
    return max(range(len(widths)), key=widths.__getitem__, default=None)


_GIVE_UP_WIDTH = 2.0**-40  # relative width below which an unbounded box is final


def _branch_and_bound(obj: _Objective, box: Box, tol: float, max_boxes: int) -> BoundResult:
    best = -math.inf
    best_pt: tuple | None = None
    n_boxes = 0
    undefined = False
    heap: list = []
    counter = 0

    def assess(bounds):
        """Evaluate (and face-reduce) a box; returns (ub, bounds)."""
        nonlocal best, best_pt, n_boxes, undefined
        for _ in range(len(bounds) + 1):
            n_boxes += 1
            gv, gg, gc, mid = obj.box_value(bounds)
            if not _is_finite_iv(gc):
                undefined = True  # g is undefined/infinite at a concrete point
            else:
                lb = _float_down(gc[0])
                if lb > best:
                    best, best_pt = lb, mid
            reduced = None if gg is None else _face_reduce(bounds, gg)
            if reduced is None:
                break
            bounds = reduced
        return _float_up(gv[1]), bounds, _split_dim(bounds, gg)

    def push(ub, bounds, dim):
        nonlocal counter
        counter += 1
        heapq.heappush(heap, (-ub, counter, bounds, dim))

    root_widths = box.widths()
    push(*assess(box.bounds))
    converged = cut = False
    while heap and not undefined:
        ub = -heap[0][0]
        if ub - best <= tol * max(1.0, abs(best)):
            converged = True
            break
        if n_boxes >= max_boxes:
            break
        try:
            guard.checkpoint("branch and bound")
        except guard.Undecided:
            cut = True       # the command's budget: the queued boxes still bound the rest
            break
        _, _, top, dim = heap[0]
        if not math.isfinite(ub) and all(
            hi - lo <= _GIVE_UP_WIDTH * max(w, 1.0) for (lo, hi), w in zip(top, root_widths)
        ):
            break  # still unbounded on a tiny box: report inf, stop early
        halves = _split(top, dim) or _split(top)
        if halves is None:
            break  # cannot refine the worst box any further
        heapq.heappop(heap)
        for half in halves:
            child = assess(half)
            if child[0] >= best:
                push(*child)
    if undefined:
        upper = math.inf
        converged = False
    else:
        upper = max(-heap[0][0], best) if heap else best
        if not math.isfinite(upper):
            converged = False
    argmax = {} if best_pt is None else dict(zip(box.symbols, best_pt))
    return BoundResult(upper, best, argmax, n_boxes, converged, upper - best, cut)


def _resolve(expr_or_exprs, box: Box, prec: int) -> IntervalEvaluator:
    if isinstance(expr_or_exprs, IntervalEvaluator):
        if expr_or_exprs.symbols != box.symbols:
            raise ValueError("evaluator symbols must match the box symbols (same order)")
        return expr_or_exprs
    exprs, _ = _as_expr_list(expr_or_exprs)
    free = set().union(*(e.free_symbols for e in exprs)) - set(box.symbols)
    if free:
        raise ValueError(f"expression has symbols not in the box: {sorted(map(str, free))}")
    return IntervalEvaluator(exprs, box.symbols, prec)


def _combination(combine: str) -> Callable:
    try:
        return COMBINATIONS[combine]
    except KeyError:
        raise ValueError(f"combine must be one of {sorted(COMBINATIONS)}") from None


def maximize(expr_or_exprs, box, *, tol: float = 1e-6, max_boxes: int = 20000,
             combine: str = "max", prec: int = DEFAULT_PREC) -> BoundResult:
    """Rigorous upper bound on the max over ``box`` of an expression.

    ``expr_or_exprs``: a SymPy expression, a list/Matrix of them (combined by
    ``combine``: "max", "min", "sum", "sum_abs" (L1 norm), "max_abs"
    (L-inf norm), "l2" (Euclidean norm), all in interval arithmetic), or a
    precompiled :class:`IntervalEvaluator` over ``box.symbols`` (its own
    precision is then used).  Stops when ``upper - lower <= tol*max(1, |lower|)`` (``converged``) or
    after ``max_boxes`` box evaluations.  ``upper`` is ``inf`` whenever the
    objective could not be bounded (undefined/singular points included).
    """
    box = _as_box(box)
    ev = _resolve(expr_or_exprs, box, prec)
    with ctx.workprec(ev.prec):
        return _branch_and_bound(_Objective(ev, _combination(combine), False), box, tol, max_boxes)


def minimize(expr_or_exprs, box, *, tol: float = 1e-6, max_boxes: int = 20000,
             combine: str = "max", prec: int = DEFAULT_PREC) -> BoundResult:
    """Rigorous lower bound on the min over ``box`` (maximize the negation).

    Returns ``lower`` = rigorous lower bound (``-inf`` if unbounded),
    ``upper`` = value attained at ``argmax`` (the minimiser).  ``combine``
    is applied before negating, e.g. ``minimize(fs, box)`` bounds
    ``min_x max_i f_i(x)`` and ``combine="min"`` bounds ``min_x min_i f_i``.
    """
    box = _as_box(box)
    ev = _resolve(expr_or_exprs, box, prec)
    with ctx.workprec(ev.prec):
        r = _branch_and_bound(_Objective(ev, _combination(combine), True), box, tol, max_boxes)
    return BoundResult(-r.lower + 0.0, -r.upper + 0.0, r.argmax, r.boxes, r.converged, r.gap,
                       r.budget)
