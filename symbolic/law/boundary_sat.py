"""Block ``boundary-sat``: sgn(a) → sat(a/ε) = clip(a/ε, −1, 1)."""

import sympy as sp

from .blocks import EPS, Y, Y_NONNEG, Smoothing, register

register(Smoothing(
    name="boundary-sat",
    short="sat",
    # |y| < 1 ? y : sgn(y): exact in floating point (clip), sgn(0) = 0
    sigma=sp.Piecewise((Y, sp.Abs(Y) < 1), (sp.sign(Y), True)),
    kappa=sp.Rational(1, 4),
    gap_majorant=sp.Piecewise((Y_NONNEG - Y_NONNEG ** 2 / EPS, Y_NONNEG < EPS), (0, True)),
    majorant_reason="the gap itself: y - y*(y/eps) on [0, eps), 0 beyond (maximum eps/4 at "
                    "y = eps/2)",
    formula="sat(a/epsilon) = clip(a/epsilon, -1, 1)",
    proof_needs="the beta ||.||_1 bound (Eq. sgnnorm) only outside the layer |a| > "
                "epsilon: ultimate boundedness with an O(epsilon) residual.",
))
