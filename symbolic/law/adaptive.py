"""Block ``adaptive``: a gain per edge β_ij(t) = β_ji(t) in place of β in that edge's sign
term, β̇_ij = γ‖a_ij‖₁ from the pair's own data (a_ij the edge's sign argument), β_ij(0) =
gains.beta.  The rate is symmetric in (i, j), so both ends keep equal copies and the sign
terms stay antisymmetric: β_ij sgn(a_ij) + β_ji sgn(a_ji) = 0."""

from dataclasses import replace

from .blocks import Structural, register_structural
from .program import BETA, GAMMA, L1, StateSlot

register_structural(Structural(
    name="adaptive", kind="modifier", order=10,
    apply=lambda prog, law: replace(prog, edge_rate=GAMMA * L1),
    text="adaptive per-edge gains beta_ij = beta_ji (z_i[BETA_OFFSET + j - 1]) in place of "
         "beta in the sign term of edge (i, j), dbeta_ij/dt = gamma * (l1 norm of that "
         "term's argument, symmetric in i, j), gamma = {gamma!r}, beta_ij(0) = gains.beta",
    proof_needs="W + sum_{i<j} (beta_ij - beta*)^2 / (2 gamma) with a constant beta*; the W1 "
                "step as at fixed beta (beta_ij = beta_ji keeps the sign terms antisymmetric: "
                "checked, T1.sum). With pairwise the augmented W does not decrease (cross "
                "terms, T1.A.neg refuted); with extension / double the steps are not encoded.",
    information="as the sign placement, plus the edge's own gain beta_ij, which both agents "
                "integrate from the same pair data (no extra communication)",
    state=(StateSlot("beta_edge", "N", BETA,
                     "the gain beta_ij of edge (i, j), initially gains.beta; the own slot "
                     "j = i is unused"),),
    needs_edges="adapts one gain per edge beta_ij and needs per-edge sign terms",
))
