"""Block ``boundary-tanh``: sgn(a) → tanh(a/ε)."""

import sympy as sp

from .blocks import EPS, Y, Y_NONNEG, Smoothing, register

register(Smoothing(
    name="boundary-tanh",
    short="tanh",
    sigma=sp.tanh(Y),
    kappa=1 / sp.E,
    gap_majorant=2 * Y_NONNEG * sp.exp(-2 * Y_NONNEG / EPS),
    majorant_reason="y(1 - tanh(y/eps)) = 2y/(e^(2y/eps) + 1) <= 2y e^(-2y/eps), since "
                    "e^(2y/eps) + 1 >= e^(2y/eps) (maximum eps/e at y = eps/2)",
    formula="tanh(a/epsilon)",
    proof_needs="as boundary-sat, with tanh(a/eps) a >= |a| - eps/e.",
))
