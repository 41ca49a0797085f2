"""Block ``weighted``: for costs with a constant SPD Hessian A_i (gradient A_i x + g_i(t)),
u_i = φ_i + A_i⁻¹ (swarm terms); with antisymmetric swarm terms Σ_i A_i ẋ_i = Σ_i A_i φ_i,
so the weighted centre (Σ A_i)⁻¹ Σ A_i x_i tracks x*."""

from dataclasses import replace

from .blocks import Structural, register_structural

register_structural(Structural(
    name="weighted", kind="modifier", order=11,
    apply=lambda prog, law: replace(prog, weighted=True),
    text="weighted: u_i = phi_i + A_i^{{-1}} (swarm terms), A_i the constant Hessian of f_i",
    proof_needs="W1 step with sum_i A_i x_i' = sum_i A_i phi_i (antisymmetric swarm terms) "
                "and the weighted centre; W step in the metric A_i^{-1}.",
    information="as the sign placement, plus the agent's own constant Hessian A_i",
    needs_edges="needs antisymmetric (per-edge) sign terms, so that sum_i A_i x_i' = "
                "sum_i A_i phi_i and the weighted centre tracks x* (with the sign of the sum "
                "the checker refutes that identity, step TW.sum)",
))
