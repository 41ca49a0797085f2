"""Block ``boundary-atan``: sgn(a) → (2/π)·atan(a/ε)."""

import sympy as sp

from .blocks import EPS, Y, Smoothing, register

register(Smoothing(
    name="boundary-atan",
    short="atan",
    sigma=2 * sp.atan(Y) / sp.pi,
    kappa=2 / sp.pi,
    gap_majorant=2 * EPS / sp.pi,
    majorant_reason="y(1 - (2/pi) atan(y/eps)) = (2/pi) y atan(eps/y) <= (2/pi) y (eps/y) "
                    "= 2 eps/pi for y > 0 (atan(u) + atan(1/u) = pi/2, atan u <= u); the "
                    "sup 2 eps/pi is approached as y -> oo, never attained",
    formula="(2/pi) atan(a/epsilon)",
    proof_needs="as boundary-sat, with (2/pi) atan(a/eps) a >= |a| - 2 eps/pi; sigma "
                "reaches +-1 only as |a| -> oo, so the layer never ends: the residual "
                "stays for every state.",
))
