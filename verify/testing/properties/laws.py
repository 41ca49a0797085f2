"""Law properties (symbolic.law, issue 12) on closed-loop runs of a law's compiled
controller: a drawn case with a ``[law]`` table (:func:`with_law`), and the law's own
invariant (:func:`centre_invariant`).  Collision avoidance and connectivity are the
properties of :mod:`.safety`, run unchanged on a law's run.

The invariant.  With pairwise-antisymmetric swarm terms (a_ij = −a_ji: ``pairwise``
sign terms on the single integrator, every double-integrator / ``extension`` term of
Eq. uswarm, per-edge gains β_ij = β_ji of ``adaptive``) the terms cancel in the sum,
so Σ_i q̇_i = Σ_i φ_i, q = x (single), v (double) or z (extension) — the W1 step of
Theorems theoremswarm / theoremswarmdouble; with ``weighted`` (u_i = φ_i +
A_i⁻¹·swarm_i) it is Σ_i A_i q̇_i = Σ_i A_i φ_i.  The printed single law (sgn of the
sum) has no such invariant (for N >= 3): n/a there.
"""

from __future__ import annotations

import math

import numpy as np

from symbolic.numeric import NumericTerms
from verify.sim.metrics import constant_weights

from .closed_loop import ClosedLoopRun
from .results import PropertyResult, _thm

#: relative round-off allowance of the invariant: the sums cancel pairwise to a few
#: ulps of the largest term; (q_{k+1} − q_k)/h adds eps |q| / h (1e-13 at h = 1e-3)
INVARIANT_TOL = 1e-9


def with_law(case, blocks: str, epsilon: float | None = None, gamma: float | None = None):
    """``case`` (a strategies.SpecCase) with the ``[law]`` table of ``blocks`` (names
    joined by ``+``, as ``tvswarm compare --laws``)."""
    from verify.testing.strategies import SpecCase
    names = ", ".join(f'"{b}"' for b in blocks.split("+") if b)
    extra = "" if epsilon is None else f"epsilon = {float(epsilon)!r}\n"
    extra += "" if gamma is None else f"gamma = {float(gamma)!r}\n"
    return SpecCase(case.text + f"\n[law]\nblocks = [{names}]\n{extra}", case.costs,
                    case.gains, case.geometry)


def centre_invariant(run: ClosedLoopRun) -> PropertyResult:
    """Σ_i A_i q̇_i = Σ_i A_i φ_i at every step (module docstring; A_i = I unless the law
    is ``weighted``), with q̇_i the applied Euler rate at step k: u_i (single, records
    of v), (v_{k+1} − v_k)/h (double), (z_{k+1} − z_k)/h (extension) and φ_i at
    (t_k, x_k, q_k) from the SymPy terms.  value = max_k |residual| / (1 + Σ_i |A_i q̇_i|
    + Σ_i |A_i φ_i|), bound INVARIANT_TOL."""
    p, tr, n = run.problem, run.trajectory, run.n_valid
    prog = p.law.program(p.dynamics)
    name = "centre_invariant"
    if prog.kernel == "single" and prog.sign_site != "edge":
        return PropertyResult(name, _thm(run), None, math.nan, INVARIANT_TOL,
                              "n/a: the printed single law's sgn(sum) is not antisymmetric")
    terms = NumericTerms.of(run.derivation)
    A = constant_weights(run.derivation) if prog.weighted else None
    x = tr.x[:n]
    if p.kernel_dynamics == "single":
        q, rate, K = None, tr.v[:n], n
    else:
        zo = prog.offset("z", p.m, p.N) if prog.internal_velocity else 0
        q = tr.extra["law_state"][:n, :, zo:zo + p.m] if prog.internal_velocity else tr.v[:n]
        rate, K = np.diff(q, axis=0) / np.diff(tr.t[:n])[:, None, None], n - 1
    if K < 1:
        return PropertyResult(name, _thm(run), None, math.nan, INVARIANT_TOL, "n/a: no step")
    lhs = np.zeros((K, p.m))
    rhs = np.zeros((K, p.m))
    scale = np.ones(K)
    for i in range(p.N):
        ph = terms.phi(i + 1, tr.t[:K], x[:K, i], None if q is None else q[:K, i])
        a_q, a_ph = rate[:K, i], ph
        if A is not None:
            a_q, a_ph = a_q @ A[i].T, ph @ A[i].T
        lhs += a_q
        rhs += a_ph
        scale += np.abs(a_q).sum(axis=1) + np.abs(a_ph).sum(axis=1)
    res = np.abs(lhs - rhs).max(axis=1) / scale
    k = int(np.nanargmax(res))
    value = float(res[k])
    holds = bool(value <= INVARIANT_TOL)
    what = "sum_i A_i q_i' = sum_i A_i phi_i" if A is not None else "sum_i q_i' = sum_i phi_i"
    return PropertyResult(name, _thm(run), holds, value, INVARIANT_TOL,
                          f"law {p.law.label}: {what} to relative {value:.3g} over {K} steps",
                          float(tr.t[k]), run.premises())
