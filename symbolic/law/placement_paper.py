"""Placement ``paper``: the printed law, single Eq. usingleswarm (−β sgn(Σ_j ∂V_ij/∂x_i),
one sign per agent), double Eq. uswarm (−β Σ_j sgn(v_i − v_j))."""

from .blocks import Structural, register_structural

register_structural(Structural(
    name="paper", kind="placement", order=0,
    apply=lambda prog, law: prog,          # the base program is the printed law
    text="",
    proof_needs="Theorems theoremswarm / theoremswarmdouble as printed (the checker's claims).",
    information="own position (and velocity), relative positions x_i - x_j of neighbours "
                "(double integrator: and relative velocities v_i - v_j)",
))
