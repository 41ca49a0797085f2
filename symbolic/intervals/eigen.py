"""Certified eigenvalue bounds (section 7 of :mod:`symbolic.intervals`).

:func:`gershgorin_lower` bounds ``lambda_min`` of a symmetric matrix expression
over a box (used for the convexity / Hessian assumptions);
:func:`symmetric_lambda_min_bounds`, :func:`certify_lambda2_lower` and
:func:`path_graph_lambda2` bound eigenvalues of constant matrices and the
algebraic connectivity lambda_2 of graph Laplacians (used by the gain conditions).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import sympy as sp
from flint import arb, ctx, fmpq, fmpz

from symbolic import guard
from ..reporting import budget_text
from .primitives import DEFAULT_PREC, _dn, _ZERO
from .dual import _d_abs, _d_add, _d_min, _d_neg
from .box import _as_box, BoundResult
from .evaluator import _float_down, _float_up, IntervalEvaluator
from .branch_bound import _branch_and_bound, _Objective, _resolve


def _gershgorin_combination(n: int, index: dict) -> Callable:
    def combine(cs):
        rows = []
        for k in range(n):
            terms = [cs[index[k, k]]]
            terms += [_d_neg(_d_abs(cs[index[k, l]])) for l in range(n) if l != k]
            rows.append(_d_add(*terms))
        return rows[0] if n == 1 else _d_min(*rows)

    return combine


def _check_symmetric(H: sp.MatrixBase) -> None:
    """ValueError unless H is (provably) symmetric: also when the guarded expand and
    simplify that decide an entry ran out (:mod:`symbolic.guard`), then the message says
    "not established (budget)" -- no certificate is built on an unproved symmetry."""
    if H.rows != H.cols:
        raise ValueError("matrix must be square")
    for k in range(H.rows):
        for l in range(k + 1, H.cols):
            d = H[k, l] - H[l, k]
            if d == 0 or guard.expand(d, fallback=None) == 0:
                continue
            s = guard.simplify(d, fallback=lambda u: u)
            if isinstance(s, guard.Unknown):
                raise ValueError(f"symmetry of the matrix at ({k}, {l}): {budget_text(s)}")
            if s != 0:
                raise ValueError(f"matrix is not symmetric at ({k}, {l})")


def gershgorin_lower(H, box, *, tol: float = 1e-6, max_boxes: int = 20000,
                     prec: int = DEFAULT_PREC) -> BoundResult:
    """Rigorous lower bound on lambda_min(H(x)) for all x in ``box``.

    Symbolic H: branch and bound on min_x min_k (H_kk - sum_{l!=k} |H_kl|);
    ``lower`` is rigorous, ``upper``/``argmax`` is the Gershgorin value
    attained at a concrete point (NOT an upper bound on lambda_min).
    Constant H (no free symbols): ``lower``/``upper`` are certified bounds on
    lambda_min itself from :func:`symmetric_lambda_min_bounds` (numpy
    eigvalsh estimate + certified margin), ``boxes == 0``.
    """
    H = sp.Matrix(H)
    _check_symmetric(H)
    box = _as_box(box)
    n = H.rows
    pairs = [(k, l) for k in range(n) for l in range(k, n)]
    index = {}
    for i, (k, l) in enumerate(pairs):
        index[k, l] = index[l, k] = i
    entries = [H[k, l] for k, l in pairs]
    if not any(e.free_symbols for e in entries):
        ev = IntervalEvaluator(entries, (), max(prec, 128))
        ivs = ev.evaluate(())
        with ctx.workprec(ev.prec):
            balls = [[ivs[index[k, l]].ball() for l in range(n)] for k in range(n)]
        lo, up = symmetric_lambda_min_bounds(balls, prec=max(prec, 128))
        ok = math.isfinite(lo) and up - lo <= tol * max(1.0, abs(lo))
        return BoundResult(up, lo, {}, 0, ok, up - lo)
    ev = _resolve(entries, box, prec)
    with ctx.workprec(ev.prec):
        r = _branch_and_bound(
            _Objective(ev, _gershgorin_combination(n, index), True), box, tol, max_boxes
        )
    return BoundResult(-r.lower + 0.0, -r.upper + 0.0, r.argmax, r.boxes, r.converged, r.gap,
                       r.budget)


def _ball_cholesky_pd(A: list, t: arb) -> bool:
    """True only if A - t*I is certainly positive definite.

    Cholesky in ball arithmetic: every computed pivot ball contains the exact
    pivot of the exact matrix, so all pivots certainly > 0 proves A - tI > 0.
    """
    n = len(A)
    L = [[_ZERO] * n for _ in range(n)]
    for j in range(n):
        s = A[j][j] - t
        for k in range(j):
            s -= L[j][k] * L[j][k]
        if not s > 0:
            return False
        d = s.sqrt()
        L[j][j] = d
        for i in range(j + 1, n):
            s = A[i][j]
            for k in range(j):
                s -= L[i][k] * L[j][k]
            L[i][j] = s / d
    return True


def symmetric_lambda_min_bounds(A, *, prec: int = 128) -> tuple[float, float]:
    """Certified (lower, upper) floats around lambda_min of a constant
    symmetric matrix ``A`` (numbers, or arb balls enclosing the entries).

    numpy.linalg.eigh gives an estimate mu and eigenvector v (not rigorous).
    Upper: Rayleigh quotient v^T A v / v^T v in arb (rigorous).  Lower: the
    largest t = mu - delta (delta = 4n*eps*||A|| growing x8) for which
    A - tI passes a ball-arithmetic Cholesky (rigorous), never worse than the
    Gershgorin bound computed in arb.  The "error margin" is therefore
    ``delta``, typically ~1e-13 * ||A||.
    """
    n = len(A)
    if n == 0:
        raise ValueError("empty matrix")
    with ctx.workprec(prec):
        M = [[x if isinstance(x, arb) else _exact_arb(x) for x in row] for row in A]
        if any(len(row) != n for row in M):
            raise ValueError("matrix must be square")
        for k in range(n):
            for l in range(k + 1, n):
                if not M[k][l].overlaps(M[l][k]):
                    raise ValueError("matrix is not symmetric")
        mid = np.array([[float(x.mid()) for x in row] for row in M])
        if not np.all(np.isfinite(mid)):
            return -math.inf, math.inf
        w, V = np.linalg.eigh(0.5 * (mid + mid.T))
        mu, v = float(w[0]), [arb(float(x)) for x in V[:, 0]]
        Av = [sum((M[i][j] * v[j] for j in range(n)), _ZERO) for i in range(n)]
        num = sum((v[i] * Av[i] for i in range(n)), _ZERO)
        den = sum((x * x for x in v), _ZERO)
        upper = _float_up((num / den).upper())
        gersh = min(
            _dn(M[k][k] - sum((abs(M[k][l]) for l in range(n) if l != k), _ZERO))
            for k in range(n)
        )
        lower = _float_down(gersh)
        scale = max(1.0, float(np.max(np.abs(w))))
        delta = 4.0 * n * np.finfo(float).eps * scale
        for _ in range(40):
            t = math.nextafter(mu - delta, -math.inf)
            if t <= lower:
                break
            if _ball_cholesky_pd(M, arb(t)):
                lower = t
                break
            delta *= 8.0
    return lower, upper


def _exact_arb(x) -> arb:
    if isinstance(x, (int, np.integer)):
        return arb(fmpz(int(x)))
    return arb(float(x))


def certify_lambda2_lower(adjacency, *, prec: int = 128) -> float:
    """Rigorous lower bound on lambda_2 (algebraic connectivity) of the
    Laplacian of a simple graph given by a symmetric 0/1 adjacency matrix.

    Uses M = L + J (J = all-ones): M has the eigenvalues of L except that
    the eigenvalue 0 (eigenvector 1) becomes N, and lambda_2 <= N, so
    lambda_min(M) = lambda_2.  M is an exact integer matrix and its
    lambda_min is certified by :func:`symmetric_lambda_min_bounds` (ball
    Cholesky of M - tI).  Returns a float <= lambda_2 (>= 0; ~0 for a
    disconnected graph).
    """
    A = np.asarray(adjacency)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or A.shape[0] < 2:
        raise ValueError("adjacency must be a square matrix with N >= 2")
    if not np.all((A == 0) | (A == 1)):
        raise ValueError("adjacency must be 0/1")
    if not np.array_equal(A, A.T) or np.any(np.diag(A) != 0):
        raise ValueError("adjacency must be symmetric with zero diagonal")
    Ai = A.astype(np.int64)
    L = np.diag(Ai.sum(axis=1)) - Ai
    M = (L + 1).tolist()
    lower, _ = symmetric_lambda_min_bounds(M, prec=prec)
    return max(lower, 0.0)


def path_graph_lambda2(N: int, prec: int = DEFAULT_PREC) -> arb:
    """lambda_2 of the path graph P_N, 2(1 - cos(pi/N)) = 4 sin^2(pi/(2N)),
    as an arb ball.  By Fiedler (1973) this is the smallest algebraic
    connectivity over all connected graphs on N nodes."""
    if N < 2:
        raise ValueError("N must be >= 2")
    with ctx.workprec(prec):
        s = arb.sin_pi_fmpq(fmpq(1, 2 * N))
        return 4 * s * s
