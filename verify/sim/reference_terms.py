"""NumPy callables of the SymPy terms, for the NumPy reference simulator.

The harness runs the generated C; the reference runs these lambdified SymPy terms —
two code paths from the same derivation, compared on short horizons."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import sympy as sp

from symbolic.derive import Derivation


@dataclass(frozen=True)
class ReferenceTerms:
    phi: Callable          # phi(i, t, x_i, v_i) -> (m,)
    potential_grad: Callable  # (rel, initial) -> (m,)
    potential: Callable    # (rel, initial) -> float
    grad: Callable         # (i, t, x_i) -> (m,)
    S: Callable | None     # (i, t, x_i, v_i) -> (m,), double integrator


def reference_terms(der: Derivation) -> ReferenceTerms:
    p, sy, pt = der.problem, der.symbols, der.potential
    args = (*sy.x, *sy.v, sy.t)
    cache: dict = {}

    def program_fn(prog):
        key = id(prog)
        if key not in cache:
            cache[key] = prog.lambdify(args)
        return cache[key]

    phis = [program_fn(a.phi(p.dynamics)) for a in der.agents]
    Ss = [program_fn(a.S) for a in der.agents] if p.dynamics == "double" else None
    grads = [sp.lambdify((*sy.x, sy.t), a.grad.tolist(), "numpy") for a in der.agents]
    m = p.m

    def vec(rows):
        return np.array([float(np.asarray(r[0], float)) for r in rows])

    def phi(i, t, x, v):
        return vec(phis[i - 1](*x, *v, t))

    def S(i, t, x, v):
        return vec(Ss[i - 1](*x, *v, t))

    def grad(i, t, x):
        return vec(grads[i - 1](*x, t))

    g_init = sp.lambdify(pt.rel, pt.grad(True).tolist(), "numpy")
    g_other = sp.lambdify(pt.rel, pt.grad(False).tolist(), "numpy")
    r = pt.r
    V_init = sp.lambdify(r, pt.value(True), "numpy")
    V_other = sp.lambdify(r, pt.value(False), "numpy")

    def potential_grad(rel, initial):
        return vec((g_init if initial else g_other)(*rel))

    def potential(rel, initial):
        rho = float(np.sqrt(np.dot(rel, rel)))
        return float((V_init if initial else V_other)(rho))

    assert len(phis) == p.N and m == len(sy.x)
    return ReferenceTerms(phi, potential_grad, potential, grad, S if Ss else None)
