"""The potential V_ij of Definition (defswarm) and its gradient ∂V_ij/∂x_i.

tvswarm's default ("barrier", see docs/design.md; the paper's own choice, Eqs. (36)-(37)
of Cao & Ren 2012, is not in the paper's source).  With r = ‖x_i − x_j‖, 0 < d < R:

* initial neighbours, 0 < r < R:   V(r) = (r − d)² / (r (R − r))
  V'(r) = (r − d)(R(r + d) − 2dr) / (r² (R − r)²)  → ∞ as r → R (connectivity)
* other pairs: V'(r) = (r − d)(R − r)² / r² for 0 < r < R and 0 for r ≥ R;
  V(r) is its antiderivative with V(d) = 0,
  V(r) = r²/2 − (2R + d) r + (R² + 2dR) log r + dR²/r + C,  constant V(R) for r ≥ R.

Both have a unique minimum 0 at r = d and V → ∞ as r → 0 (collision avoidance).
∂V_ij/∂x_i = V'(r) (x_i − x_j) / r, and ∂V_ij/∂x_j = −∂V_ij/∂x_i (Eq. rondVijrelation).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from symbolic import guard
from .expr import exact_rational, to_sympy
from .spec import Problem


@dataclass(frozen=True)
class PotentialTerms:
    r: sp.Symbol
    rel: tuple[sp.Symbol, ...]        # rel = x_i - x_j
    R: sp.Rational
    d: sp.Rational
    V_initial: sp.Expr                # V(r), 0 < r < R
    dV_initial: sp.Expr               # V'(r)
    V_other: sp.Expr                  # V(r), 0 < r < R (constant V(R) beyond)
    dV_other: sp.Expr                 # V'(r), 0 < r < R (0 beyond)
    kind: str

    @property
    def V_other_far(self) -> sp.Expr:
        """The constant value of V for a non-initial pair at r >= R."""
        far = self.V_other.subs(self.r, self.R)
        # simplify would merge symbolic R, d into log(R**(R*(R + 2*d))/...) (overflows).
        # A nicer form only, of the derivation (the C prints it): exempt from the checks'
        # budget, and the unsimplified value should its own deadline pass
        if far.free_symbols:
            return far
        with guard.exempt():
            return guard.simplify(far, fallback=far)

    def norm(self) -> sp.Expr:
        return sp.sqrt(sum(e ** 2 for e in self.rel))

    def grad(self, initial: bool) -> sp.ImmutableMatrix:
        """∂V_ij/∂x_i as a function of rel (a Piecewise for non-initial pairs)."""
        rho = self.norm()
        rel = sp.ImmutableMatrix(self.rel)
        if initial:
            return rel * (self.dV_initial.subs(self.r, rho) / rho)
        inside = self.dV_other.subs(self.r, rho) / rho
        return rel.applyfunc(lambda e: sp.Piecewise((e * inside, rho < self.R), (0, True)))

    def value(self, initial: bool) -> sp.Expr:
        """V_ij as a function of r."""
        if initial:
            return self.V_initial
        return sp.Piecewise((self.V_other, self.r < self.R), (self.V_other_far, True))


def _rational(x: float) -> sp.Rational:
    return exact_rational(x)


def barrier(R: sp.Rational, d: sp.Rational, r: sp.Symbol) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """The default potential of docs/design.md: (V_initial, V'_initial, V_other, V'_other)."""
    Vi = (r - d) ** 2 / (r * (R - r))
    dVi = (r - d) * (R * (r + d) - 2 * d * r) / (r ** 2 * (R - r) ** 2)
    dVo = (r - d) * (R - r) ** 2 / r ** 2
    prim = r ** 2 / 2 - (2 * R + d) * r + (R ** 2 + 2 * d * R) * sp.log(r) + d * R ** 2 / r
    Vo = prim - prim.subs(r, d)
    return Vi, dVi, Vo, dVo


#: R and d kept symbolic (``potential_terms(problem, symbolic=True)``): the generated C
#: with run-time parameters takes them as arguments of the potential kernels
R_SYMBOL = sp.Symbol("R", positive=True)
D_SYMBOL = sp.Symbol("d", positive=True)


def potential_terms(problem: Problem, d: float | None = None,
                    symbolic: bool = False) -> PotentialTerms:
    """V_ij of the spec for the spacing ``d`` (default ``swarm.d``; a pair's d_ij, see
    :func:`symbolic.defswarm.per_spacing`: V_ij depends on the pair only through d_ij),
    with R and d exact rationals; or (``symbolic``) with R and d the symbols
    :data:`R_SYMBOL`, :data:`D_SYMBOL` (d = the pair's d_ij at run time)."""
    r = sp.Symbol("r", positive=True)
    rel = tuple(sp.Symbol(f"rel_{s}", real=True) for s in problem.state)
    if symbolic:
        R, d = R_SYMBOL, D_SYMBOL
    else:
        R = _rational(problem.swarm.R)
        d = _rational(problem.swarm.d if d is None else d)
    pot = problem.swarm.potential
    if pot.kind == "barrier":
        Vi, dVi, Vo, dVo = barrier(R, d, r)
    else:
        env = {"r": r, "d": d, "R": R}
        Vi = to_sympy(pot.initial.tree, env)
        Vo = to_sympy(pot.other.tree, env)
        dVi, dVo = sp.diff(Vi, r), sp.diff(Vo, r)
    return PotentialTerms(r, rel, R, d, Vi, dVi, Vo, dVo, pot.kind)

