"""The optimal trajectory x*(t) = argmin_x Σ f_i(x, t) (Eq. xstar1), computed
independently of the controller.

* closed form when ∇f_i = σ x + g_i(t) for all i (Eq. xvoptimal):
  x* = −Σ g_i / (N σ),  v* = −Σ ġ_i / (N σ);
* otherwise Newton's method on F(x, t) = Σ_i ∇f_i(x, t) = 0 at each time, warm-started
  from the previous time, with v* = dx*/dt = −(Σ H_i)⁻¹ Σ ∂∇f_i/∂t (implicit function
  theorem).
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
        G = sp.Matrix.zeros(m, 1)
        for g in assumptions.g:
            G += g
        xs = -G / (N * assumptions.sigma)
        fx = sp.lambdify(t, xs, "numpy")
        fv = sp.lambdify(t, xs.diff(t), "numpy")
        X = np.array([_vec(fx, tk, m=m) for tk in times])
        V = np.array([_vec(fv, tk, m=m) for tk in times])
        return OptimalTrajectory(times, X, V, "closed form")
    F = sp.Matrix.zeros(m, 1)
    J = sp.Matrix.zeros(m, m)
    Ft = sp.Matrix.zeros(m, 1)
    for a in der.agents:
        F += a.grad
        J += a.hessian
        Ft += a.grad_t
    args = (*der.symbols.x, t)
    fF = sp.lambdify(args, F, "numpy")
    fJ = sp.lambdify(args, J, "numpy")
    fFt = sp.lambdify(args, Ft, "numpy")
    x = np.zeros(m)
    X, V = [], []
    for tk in times:
        for _ in range(50):
            Fk = _vec(fF, *x, tk, m=m)
            Jk = np.asarray(fJ(*x, tk), dtype=float).reshape(m, m)
            step = np.linalg.solve(Jk, Fk)
            x = x - step
            if np.linalg.norm(step) <= 1e-13 * max(1.0, np.linalg.norm(x)):
                break
        else:
            raise RuntimeError(f"x*(t): Newton did not converge at t = {tk:.6g} "
                               f"(is the team cost strongly convex there?)")
        Jk = np.asarray(fJ(*x, tk), dtype=float).reshape(m, m)
        X.append(x.copy())
        V.append(-np.linalg.solve(Jk, _vec(fFt, *x, tk, m=m)))
    return OptimalTrajectory(times, np.array(X), np.array(V), "newton")
