"""The spec's potential V_ij at each pair's own spacing d_ij, evaluated with NumPy.

:class:`symbolic.numeric.NumericTerms` evaluates the derivation's potential, which has
one d (``Swarm.d``, the smallest d_ij of a per-pair spacing).  V_ij depends on the pair
only through d_ij (Definition defswarm), so :class:`PairTerms` keeps one NumericTerms
per distinct d_ij, each on the derivation with that d's potential
(:func:`symbolic.potential.potential_terms`), and answers
``potential_grad(rel, initial, d)`` / ``potential(rel, initial, d)`` — the form
:func:`verify.sim.reference.simulate_reference` calls with ``spacing=``.

(Note for the run-time-parameter work: once NumericTerms takes d per call, this
class reduces to passing d through.)
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from symbolic.derive import Derivation
from symbolic.numeric import NumericTerms
from symbolic.potential import potential_terms


class PairTerms:
    """``phi``, ``grad``, ``S``, ``hessian`` of the derivation (NumericTerms) and the
    potential at a given d_ij."""

    def __init__(self, derivation: Derivation):
        self.derivation = derivation
        self.terms = NumericTerms.of(derivation)
        self._by_d: dict[float, tuple[Derivation, NumericTerms]] = {}
        self.spacing = np.asarray(derivation.problem.swarm.spacing_matrix(derivation.problem.N),
                                  dtype=float)

    def __getattr__(self, name):       # phi, grad, S, hessian, ...: the derivation's
        terms = self.__dict__.get("terms")
        if terms is None:
            raise AttributeError(name)
        return getattr(terms, name)

    def at(self, d: float) -> NumericTerms:
        """The numeric terms whose potential has spacing ``d``."""
        d = float(d)
        if d == self.derivation.problem.swarm.d:
            return self.terms
        hit = self._by_d.get(d)
        if hit is None:
            der = replace(self.derivation,
                          potential=potential_terms(self.derivation.problem, d))
            hit = self._by_d[d] = (der, NumericTerms(der))  # der kept alive with its terms
        return hit[1]

    def potential_grad(self, rel, initial, d: float) -> np.ndarray:
        """∂V_ij/∂x_i at rel = x_i − x_j for a pair whose spacing is ``d``."""
        return self.at(d).potential_grad(rel, initial)

    def potential(self, rel, initial, d: float) -> np.ndarray:
        """V_ij at r = ‖rel‖ for a pair whose spacing is ``d``."""
        return self.at(d).potential(rel, initial)


def simulate_pairs_reference(derivation: Derivation, x0, v0=None, *, t_end: float | None = None,
                             dt: float | None = None, record_every: int | None = None):
    """The NumPy reference closed loop (:func:`verify.sim.reference.simulate_reference`)
    of the spec's default law with each pair's own d_ij (the spec's simulation settings
    unless overridden): a Trajectory that :func:`verify.sim.metrics.compute_metrics`
    takes like the C harness's."""
    from verify.sim.reference import simulate_reference
    p = derivation.problem
    if not p.law.is_default:
        raise ValueError("simulate_pairs_reference runs the paper's law only (no [law] table)")
    sim = p.simulation
    terms = PairTerms(derivation)
    dbl = p.dynamics == "double"
    return simulate_reference(
        terms.phi, terms.potential_grad, x0, v0 if dbl else None,
        sim.t_end if t_end is None else t_end, sim.dt if dt is None else dt,
        sim.record_every if record_every is None else record_every, p.gains.alpha,
        p.gains.beta, p.swarm.R, p.dynamics, terms.grad, terms.S if dbl else None,
        terms.potential, integrator=sim.integrator, d=p.swarm.d, spacing=terms.spacing)
