"""Placement ``extension`` (single integrator): the agent keeps an internal velocity z_i,
applies ẋ_i = u_i = z_i and integrates ż_i = Eq. (uswarm) with the double-integrator φ_i;
z_i − z_j are the differences of the applied inputs u_i − u_j."""

from dataclasses import replace

import sympy as sp

from .blocks import Structural, register_structural
from .program import StateSlot, base_program

register_structural(Structural(
    name="extension", kind="placement", order=2,
    apply=lambda prog, law: replace(base_program("double"), internal_velocity=True,
                                    state=prog.state),
    text="dynamic extension: the agent keeps an internal velocity z_i, applies u_i = z_i "
         "and integrates dz_i/dt = Eq. (uswarm) (with the double-integrator phi_i); rel_v "
         "rows are z_i - z_j, the differences of the applied inputs u_i - u_j",
    proof_needs="Theorem theoremswarmdouble for the closed loop (x, z): the same claims "
                "with the internal velocity z in place of v.",
    information="own position, relative positions x_i - x_j, and the relative internal "
                "velocities z_i - z_j, which are differences of the applied inputs "
                "u_i - u_j (neighbours' applied inputs, or their measured velocities)",
    dynamics=("single",),
    state=(StateSlot("z", "m", sp.S.Zero, "internal velocity z_i (initially 0)"),),
))
