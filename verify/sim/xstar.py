"""The optimal trajectory x*(t) = argmin_x Σ f_i(x, t) (Eq. xstar1), computed
independently of the controller.

* closed form when ∇f_i = σ x + g_i(t) for all i (Eq. xvoptimal):
  x* = −Σ g_i / (N σ),  v* = −Σ ġ_i / (N σ);
* otherwise Newton's method on F(x, t) = Σ_i ∇f_i(x, t) = 0, at all record times at
  once (vectorised, from x = 0); a time where that does not converge is solved again
  time by time, warm-started from the previous time.  v* = dx*/dt = −(Σ H_i)⁻¹ Σ ∂∇f_i/∂t
  (implicit function theorem).
"""

from __future__ import annotations

from symbolic.derive import substitute_parameters as _substitute_parameters

from dataclasses import dataclass

import numpy as np
import sympy as sp

from symbolic.assumptions import AssumptionReport
from symbolic.derive import Derivation


@dataclass(frozen=True)
class OptimalTrajectory:
    t: np.ndarray       # (K,)
    x: np.ndarray       # (K, m)
    v: np.ndarray       # (K, m)
    method: str         # "closed form" | "newton"


def _vec(f, *args, m):
    out = np.asarray(f(*args), dtype=float).reshape(-1)
    return out if out.size == m else np.broadcast_to(out, (m,)).copy()


def optimal_trajectory(der: Derivation, assumptions: AssumptionReport | None,
                       times: np.ndarray) -> OptimalTrajectory:
    der = _substitute_parameters(der)   # [parameters] at the spec's values
    times = np.asarray(times, dtype=float)
    t = der.symbols.t
    m, N = len(der.symbols.x), len(der.agents)
    if assumptions is not None and assumptions.sigma is not None and assumptions.g is not None:
        xs = -team_sum(assumptions.g, (m, 1)) / (N * assumptions.sigma)
        fx = sp.lambdify(t, xs, "numpy")
        fv = sp.lambdify(t, xs.diff(t), "numpy")
        X = np.array([_vec(fx, tk, m=m) for tk in times])
        V = np.array([_vec(fv, tk, m=m) for tk in times])
        return OptimalTrajectory(times, X, V, "closed form")
    F = team_sum([a.grad for a in der.agents], (m, 1))
    J = team_sum([a.hessian for a in der.agents], (m, m))
    Ft = team_sum([a.grad_t for a in der.agents], (m, 1))
    args = (*der.symbols.x, t)
    fF, fJ, fFt = (_batched(E, args) for E in (F, J, Ft))
    X = _newton_batched(fF, fJ, times, m)
    lost = ~np.isfinite(X).all(axis=1)
    if lost.any():
        X[lost] = _newton_sequential(fF, fJ, times[lost], m)
    cols = (*X.T, times)
    Jk = fJ(*cols).reshape(-1, m, m)
    V = -np.linalg.solve(Jk, fFt(*cols)[..., None])[..., 0]
    return OptimalTrajectory(times, X, V, "newton")


def team_sum(terms, shape: tuple[int, int]) -> sp.Matrix:
    """Σ_i of the agents' matrices ``terms``: a matrix object shared by several agents
    (their cost has no i, so :func:`symbolic.derive.derive` derived it once) is added
    once, times its count, so N = 10⁴ such agents cost one addition, not 10⁴."""
    groups: dict[int, list] = {}
    for e in terms:
        groups.setdefault(id(e), [e, 0])[1] += 1
    total = sp.Matrix.zeros(*shape)
    for e, count in groups.values():
        total += e if count == 1 else count * e
    return total


#: Newton stops when the step is below this, relative to max(1, |x|)
_TOL = 1e-13
_ITERATIONS = 50


def _batched(E: sp.MatrixBase, args):
    """``f(*columns) -> (K, len(E))`` for columns of K values each: E's entries
    lambdified once, constant entries broadcast to K rows."""
    f = sp.lambdify(args, list(E), "numpy")

    def call(*cols):
        k = np.shape(cols[-1])
        return np.stack([np.broadcast_to(np.asarray(v, dtype=float), k) for v in f(*cols)],
                        axis=-1)
    return call


def _newton_batched(fF, fJ, times: np.ndarray, m: int) -> np.ndarray:
    """Newton's method on Σ ∇f_i(x, t) = 0 at every time at once, from x = 0.  Rows
    that do not meet the stopping test within the iteration budget (or whose iterate is
    not finite) come back as NaN, for :func:`_newton_sequential`: the team cost is
    strongly convex, so its root is unique and any converged start finds the same x*."""
    K = times.size
    x = np.zeros((K, m))
    done = np.zeros(K, dtype=bool)
    with np.errstate(all="ignore"):
        for _ in range(_ITERATIONS):
            live = ~done
            if not live.any():
                break
            cols = (*x[live].T, times[live])
            Jk = fJ(*cols).reshape(-1, m, m)
            Fk = fF(*cols)
            try:
                step = np.linalg.solve(Jk, Fk[..., None])[..., 0]
            except np.linalg.LinAlgError:     # a singular row: leave all to the fallback
                break
            xl = x[live] - step
            x[live] = xl
            ok = (np.linalg.norm(step, axis=1)
                  <= _TOL * np.maximum(1.0, np.linalg.norm(xl, axis=1)))
            ok &= np.isfinite(xl).all(axis=1)
            done[np.flatnonzero(live)[ok]] = True
    x[~done] = np.nan
    return x


def _newton_sequential(fF, fJ, times: np.ndarray, m: int) -> np.ndarray:
    """Newton's method time by time, warm-started from the previous time's x*."""
    x = np.zeros(m)
    X = []
    for tk in times:
        for _ in range(_ITERATIONS):
            cols = (*x[:, None], np.array([tk]))
            step = np.linalg.solve(fJ(*cols).reshape(m, m), fF(*cols)[0])
            x = x - step
            if np.linalg.norm(step) <= _TOL * max(1.0, np.linalg.norm(x)):
                break
        else:
            raise RuntimeError(f"x*(t): Newton did not converge at t = {tk:.6g} "
                               f"(is the team cost strongly convex there?)")
        X.append(x.copy())
    return np.array(X)
