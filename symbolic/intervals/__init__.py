"""Rigorous interval bounds for SymPy expressions, built on python-flint ``arb``.

This package is the public front: it re-exports the names below from one
internal module per concept (import from ``symbolic.intervals``, not from the
internal modules):

* :mod:`.primitives` -- interval arithmetic on exact ``arb`` endpoint tuples;
* :mod:`.dual` -- dual intervals (value + Clarke-gradient enclosure), and the
  three-valued conditions of ``Piecewise``;
* :mod:`.compiler` -- SymPy tree -> straight-line program (dispatch table);
* :mod:`.box` -- :class:`Box` and :class:`BoundResult`;
* :mod:`.evaluator` -- :class:`Interval`, :class:`IntervalEvaluator`,
  :func:`compile_interval`;
* :mod:`.branch_bound` -- :func:`maximize`, :func:`minimize`,
  :data:`COMBINATIONS`;
* :mod:`.eigen` -- certified eigenvalue bounds.

What this package gives
-----------------------
* :func:`compile_interval` / :class:`IntervalEvaluator` -- walk a SymPy tree
  ONCE into a straight-line program (a list of closures chosen from a dispatch
  table keyed by SymPy node class) and run it on boxes.  Every register holds
  an *interval* ``(lo, hi)`` whose endpoints are exact ``arb`` numbers; each
  operation evaluates ``arb`` balls at the endpoints and keeps
  ``ball.lower()`` / ``ball.upper()``, so results are outward rounded at the
  working precision (default 64 bits).  Endpoint intervals (rather than raw
  midpoint-radius balls) keep even powers, ``Abs``, ``cosh`` ... tight:
  ``x**2`` over ``[-1, 2]`` is ``[0, 4]``.
  The same program also runs in *dual* mode: forward-mode automatic
  differentiation in interval arithmetic, which yields an enclosure of the
  (Clarke generalised) gradient over the box.
* :class:`Box` -- an ordered, frozen box ``symbol -> (lo, hi)``.
* :func:`maximize` / :func:`minimize` -- branch and bound with a priority
  queue on the upper bound, natural + mean-value enclosures and monotonicity
  (face) reduction.  :class:`BoundResult` carries a rigorous ``upper`` (for
  ``maximize``) and the value attained at a concrete point.
* :func:`gershgorin_lower` -- rigorous lower bound on ``lambda_min`` of a
  symmetric matrix expression over a box.
* :func:`symmetric_lambda_min_bounds`, :func:`certify_lambda2_lower`,
  :func:`path_graph_lambda2` -- certified eigenvalue bounds for constant
  matrices / graph Laplacians.

Rigour contract
---------------
Rigorous:

* An interval returned by the evaluator contains the exact value of the
  expression at every point of the box, computed with real arithmetic in
  which every subexpression is real and finite.  If some subexpression may
  be undefined somewhere on the box -- a pole (division by an interval
  containing 0, ``tan`` over pi/2 + k*pi, ``log`` of something reaching 0)
  or a non-real value (``log``/``sqrt``/fractional power of a possibly
  negative number, ``asin(2)``, a ``Piecewise`` with no applicable branch) --
  the result is the whole line ``(-inf, inf)``: callers see "unbounded",
  never a wrong finite bound.  (So ``cos(sqrt(x))`` over ``[-1, 1]`` is
  unbounded even though ``cos(sqrt(-1)) = cosh(1)`` is real.)
  NaN balls produced by arb are always widened to infinite endpoints.
* Gradient enclosures (dual mode) contain the Clarke generalised gradient at
  every point of the box whenever all their entries are finite; this holds
  because a finite rule only arises where the node is C^1 on the box, or
  Lipschitz (``Abs``, ``Min``, ``Max``: Clarke chain rule).  ``sign``,
  ``Heaviside`` and ``Piecewise`` give *no* gradient (None) unless they are
  provably constant / a single branch on the whole box.
* ``maximize``: ``upper`` (rounded up to a float) bounds the max from above;
  ``lower`` is a rounded-down enclosure of the value at ``argmax``, hence
  also <= the true max.  Box pruning uses only rigorous enclosures: natural
  interval extension intersected with the mean-value form
  ``f(c) + grad f(X) . (X - c)`` (Lebourg's mean value theorem), and
  monotonicity reduction to a face when a partial derivative has a sign.
* ``gershgorin_lower``/``symmetric_lambda_min_bounds``/
  ``certify_lambda2_lower`` lower bounds (see their docstrings).

Not rigorous (and not needed for rigour): float midpoints used to split
boxes and to pick sample points, the numpy eigen-estimates that the
certificates start from, and ``gap`` (plain float subtraction).
"""

from .box import BoundResult, Box
from .branch_bound import COMBINATIONS, maximize, minimize
from .eigen import (
    certify_lambda2_lower,
    gershgorin_lower,
    path_graph_lambda2,
    symmetric_lambda_min_bounds,
)
from .evaluator import Interval, IntervalEvaluator, compile_interval
from .primitives import DEFAULT_PREC  # noqa: F401  (importable, as before the split)

__all__ = [
    "Interval",
    "IntervalEvaluator",
    "compile_interval",
    "Box",
    "BoundResult",
    "COMBINATIONS",
    "maximize",
    "minimize",
    "gershgorin_lower",
    "symmetric_lambda_min_bounds",
    "certify_lambda2_lower",
    "path_graph_lambda2",
]
