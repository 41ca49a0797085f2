"""Placement ``pairwise`` (single integrator): −β Σ_j sgn(∂V_ij/∂x_i), a sign per edge, so
the sign terms are antisymmetric (Eq. rondVijrelation) and Σ_i ẋ_i = Σ_i φ_i for every N."""

from dataclasses import replace

from .blocks import Structural, register_structural

register_structural(Structural(
    name="pairwise", kind="placement", order=1,
    apply=lambda prog, law: replace(prog, sign_site="edge", edge_arg="grad"),
    text="sign placement pairwise: -beta sum_j sgn(dV_ij/dx_i) in place of "
         "-beta sgn(sum_j dV_ij/dx_i)",
    proof_needs="W1 step: sum_i x_i' = sum_i phi_i holds (sign terms antisymmetric); W step: "
                "needs a new bound, sum_i s_i . sum_j sgn(dV_ij/dx_i) is not ||s_i||_1.",
    information="as paper: own position and relative positions x_i - x_j",
    dynamics=("single",),
))
