"""Control laws as data: the ``[law]`` table of a spec as a frozen :class:`Law`.

A law is a composition of named building blocks (docs/design.md, "Laws as data"):

* sign placement (at most one; default ``paper``)
    - ``paper``      the printed law: single integrator ``-beta sgn(sum_j dV_ij/dx_i)``
                     (Eq. usingleswarm), double ``-beta sum_j sgn(v_i - v_j)`` (Eq. uswarm).
    - ``pairwise``   (single) ``-beta sum_j sgn(dV_ij/dx_i)``: pairwise antisymmetric sign
                     terms, so ``sum_i x_i' = sum_i phi_i`` for every N.
                     Proof needs: the W1 step of Theorem 1 holds (the sign terms cancel
                     in the sum); the W step needs a new bound, since
                     ``sum_i s_i . sum_j sgn(g_ij)`` is not ``||s_i||_1``.
    - ``extension``  (single) the agent keeps an internal velocity z_i, applies
                     ``x_i' = u_i = z_i`` and integrates ``z_i' = Eq. (uswarm)`` with the
                     double-integrator phi_i.  Uses: own x_i, relative positions, and
                     relative internal velocities z_i - z_j, which are the differences of
                     the applied inputs u_i - u_j.  Proof needs: Theorem 2 verbatim for the
                     closed loop (x, z) (it is the double-integrator closed loop).
* smoothing (at most one): ``boundary-*`` blocks, each defined once, symbolically, in
  its own module of this package (:mod:`symbolic.law.blocks`: σ, κ, the gap majorant,
  what the proof needs); e.g. ``boundary-sat`` sgn(a) -> sat(a / epsilon) and
  ``boundary-tanh`` sgn(a) -> tanh(a / epsilon).  Proof needs: the sgn bound (Eq.
  sgnnorm / the beta ||s||_1 step) only outside the boundary layer: ultimate
  boundedness with an O(epsilon) residual instead of asymptotic convergence.
* ``adaptive``      a gain per edge, beta_ij(t) = beta_ji(t), in place of beta in the
                    per-edge sign terms: ``-sum_j beta_ij sgn(v_i - v_j)`` (double,
                    extension; Eq. uswarm) or ``-sum_j beta_ij sgn(dV_ij/dx_i)``
                    (pairwise), adapted from that pair's own data,
                    beta_ij' = gamma ||v_i - v_j||_1 (double, extension) or
                    gamma ||dV_ij/dx_i||_1 (pairwise); beta_ij(0) = gains.beta.  The rate is
                    symmetric in (i, j), so both agents of a pair integrate the same
                    beta_ij from local data and the sign terms stay antisymmetric:
                    beta_ij sgn(a_ij) + beta_ji sgn(a_ji) = 0, hence sum_i x_i' =
                    sum_i phi_i (pairwise) / the centre's equation of Theorem 2 (double)
                    as at fixed beta.  (A per-agent beta_i leaves (beta_i - beta_j) sgn(.)
                    in the sum and the centre drifts; measured 5.98e-4 against 6.52e-7
                    at fixed beta on paper_double, so it is not offered.)  Needs per-edge
                    sign terms: not with the printed single-integrator law, whose
                    sgn(sum_j dV_ij/dx_i) is one term per agent.  State: agent i keeps
                    beta_ij for every j = 1..N (slot j - 1; its own slot stays beta(0)),
                    the neighbours named by their indices in NAME_control_law.
                    Proof needs: W + sum_{i<j} (beta_ij - beta*)^2 / (2 gamma) with the
                    certified beta* in place of beta.
* ``weighted``      for costs with a constant SPD Hessian A_i (gradient A_i x + g_i(t)):
                    u_i = phi_i + A_i^{-1} (swarm terms).  With pairwise antisymmetric swarm
                    terms, sum_i A_i x_i' = sum_i A_i phi_i, so the weighted centre
                    (sum A_i)^{-1} sum A_i x_i should track x*.  Proof needs: the W1 step
                    with sum_i A_i x_i in place of N * centre; the W step with the metric
                    A_i^{-1} (not yet encoded in the checker).

The default (no table, ``blocks = []`` or ``blocks = ["paper"]``) is exactly the paper's
law; :meth:`Law.is_default` says so and every shipped output stays byte-identical.
"""

from __future__ import annotations

import importlib
import math
import pkgutil
from dataclasses import dataclass

from .blocks import Smoothing, smoothing, smoothings

# every module of the package registers its block (symbolic.law.blocks.register)
for _mod in sorted(m.name for m in pkgutil.iter_modules(__path__)):
    if _mod != "blocks":
        importlib.import_module(f"{__name__}.{_mod}")

PLACEMENTS = ("paper", "pairwise", "extension")
SMOOTHINGS = tuple(b.name for b in smoothings())
BLOCKS = PLACEMENTS + SMOOTHINGS + ("adaptive", "weighted")
SINGLE_ONLY = ("pairwise", "extension")
DEFAULT_EPSILON = 0.05
DEFAULT_GAMMA = 1.0
LAW_KEYS = ("blocks", "epsilon", "gamma")


@dataclass(frozen=True)
class Law:
    """A control law as a canonical composition of blocks (module docstring).

    ``blocks`` is canonical: in the order of :data:`BLOCKS`, without ``paper`` (the
    default placement), so equal laws compare equal.  ``epsilon`` is set exactly when
    a smoothing block is present, ``gamma`` exactly when ``adaptive`` is."""

    blocks: tuple[str, ...] = ()
    epsilon: float | None = None
    gamma: float | None = None

    @property
    def placement(self) -> str:
        for b in ("pairwise", "extension"):
            if b in self.blocks:
                return b
        return "paper"

    @property
    def smoothing(self) -> str | None:
        """The smoothing block's short name (``"sat"``, ``"tanh"``, ...) or None (sgn)."""
        block = self.smoothing_block
        return None if block is None else block.short

    @property
    def smoothing_block(self) -> Smoothing | None:
        """The smoothing block (:mod:`symbolic.law.blocks`), or None (sgn)."""
        for b in SMOOTHINGS:
            if b in self.blocks:
                return smoothing(b)
        return None

    @property
    def adaptive(self) -> bool:
        return "adaptive" in self.blocks

    @property
    def weighted(self) -> bool:
        return "weighted" in self.blocks

    @property
    def is_default(self) -> bool:
        return not self.blocks

    @property
    def stateful(self) -> bool:
        return self.placement == "extension" or self.adaptive

    def state_dim(self, m: int, N: int) -> int:
        """Doubles of per-agent law state: z_i (m, extension), then beta_i1..beta_iN
        (adaptive: one slot per agent j, slot j - 1; the own slot is unused)."""
        return (m if self.placement == "extension" else 0) + (N if self.adaptive else 0)

    def beta_offset(self, m: int) -> int:
        """Index of beta_i1 in z_i (adaptive)."""
        return m if self.placement == "extension" else 0

    @property
    def label(self) -> str:
        """A short name: ``paper`` or the blocks joined with ``+``."""
        return "+".join(self.blocks) if self.blocks else "paper"

    def kernel_dynamics(self, dynamics: str) -> str:
        """The dynamics whose phi_i / control layer the law runs: ``extension`` runs the
        double-integrator law (Eq. uswarm) on the internal velocity."""
        return "double" if self.placement == "extension" else dynamics


class LawError(ValueError):
    """A bad ``[law]`` table; ``key`` is the dotted key (``law.blocks``)."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(f"{key}: {message}")


def make_law(blocks, epsilon=None, gamma=None, dynamics: str = "single") -> Law:
    """Validate the parts of a law into a canonical :class:`Law` (LawError naming the
    key).  ``blocks`` is a list of names, or one name (``"paper"``)."""
    if isinstance(blocks, str):
        blocks = [blocks]
    if not isinstance(blocks, (list, tuple)):
        raise LawError("law.blocks", f"must be a list of block names, got {type(blocks).__name__}")
    seen: list[str] = []
    for k, b in enumerate(blocks):
        if not isinstance(b, str):
            raise LawError(f"law.blocks[{k}]", f"must be a string, got {type(b).__name__}")
        if b not in BLOCKS:
            raise LawError(f"law.blocks[{k}]", f"unknown block {b!r} (known: {', '.join(BLOCKS)})")
        if b in seen:
            raise LawError(f"law.blocks[{k}]", f"block {b!r} given twice")
        if b in SINGLE_ONLY and dynamics != "single":
            raise LawError(f"law.blocks[{k}]", f"{b!r} is a single-integrator law; the spec's "
                                               f"dynamics is {dynamics!r}")
        seen.append(b)
    placed = [b for b in seen if b in PLACEMENTS]
    if len(placed) > 1:
        raise LawError("law.blocks", f"at most one sign placement ({', '.join(PLACEMENTS)}), "
                                     f"got {', '.join(placed)}")
    smooth = [b for b in seen if b in SMOOTHINGS]
    if len(smooth) > 1:
        raise LawError("law.blocks", f"at most one smoothing, got {', '.join(smooth)}")
    canon = tuple(b for b in BLOCKS if b in seen and b != "paper")
    if smooth:
        eps = DEFAULT_EPSILON if epsilon is None else _num("law.epsilon", epsilon)
        if not eps > 0:
            raise LawError("law.epsilon", f"must be > 0 (boundary-layer width), got {eps:g}")
    elif epsilon is not None:
        raise LawError("law.epsilon", f"only used by a smoothing block ({', '.join(SMOOTHINGS)})")
    else:
        eps = None
    if "adaptive" in canon:
        gam = DEFAULT_GAMMA if gamma is None else _num("law.gamma", gamma)
        if not gam > 0:
            raise LawError("law.gamma", f"must be > 0 (adaptation rate), got {gam:g}"
                           + ("; with gamma = 0 the gains never adapt: drop 'adaptive' from "
                              "law.blocks for fixed gains" if gam == 0 else ""))
        if dynamics == "single" and not ({"pairwise", "extension"} & set(canon)):
            raise LawError("law.blocks", "'adaptive' adapts one gain per edge beta_ij and needs "
                                         "per-edge sign terms: use it with 'pairwise' or "
                                         "'extension' on a single integrator (the printed "
                                         "law's sgn(sum_j dV_ij/dx_i) is one term per agent)")
    elif gamma is not None:
        raise LawError("law.gamma", "only used by adaptive")
    else:
        gam = None
    return Law(canon, eps, gam)


def _num(key: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise LawError(key, f"must be a number, got {type(v).__name__}")
    v = float(v)
    if not math.isfinite(v):
        raise LawError(key, "must be finite")
    return v


def parse_law_table(table, dynamics: str) -> Law:
    """The ``[law]`` table (a dict as ``tomllib`` reads it) as a :class:`Law`."""
    if not isinstance(table, dict):
        raise LawError("law", f"must be a table, got {type(table).__name__}")
    for k in table:
        if k not in LAW_KEYS:
            raise LawError(f"law.{k}", f"unknown key (allowed: {', '.join(LAW_KEYS)})")
    return make_law(table.get("blocks", []), table.get("epsilon"), table.get("gamma"), dynamics)


def law_from_names(names: str, dynamics: str, epsilon=None, gamma=None) -> Law:
    """A law from ``"pairwise+boundary-tanh"`` (blocks joined by ``+``), as
    ``tvswarm compare --laws`` names them."""
    return make_law([b for b in names.split("+") if b], epsilon, gamma, dynamics)


#: what each block's proof needs (for the checker, and reported by ``tvswarm compare``
#: until the checker judges laws one by one)
PROOF_NEEDS: dict[str, str] = {
    "paper": "Theorems theoremswarm / theoremswarmdouble as printed (the checker's claims).",
    "pairwise": "W1 step: sum_i x_i' = sum_i phi_i holds (sign terms antisymmetric); W step: "
                "needs a new bound, sum_i s_i . sum_j sgn(dV_ij/dx_i) is not ||s_i||_1.",
    "extension": "Theorem theoremswarmdouble for the closed loop (x, z): the same claims "
                 "with the internal velocity z in place of v.",
    **{b.name: b.proof_needs for b in smoothings()},
    "adaptive": "W + sum_{i<j} (beta_ij - beta*)^2 / (2 gamma) with a constant beta*; the W1 "
                "step as at fixed beta (beta_ij = beta_ji keeps the sign terms antisymmetric: "
                "checked, T1.sum). With pairwise the augmented W does not decrease (cross "
                "terms, T1.A.neg refuted); with extension / double the steps are not encoded.",
    "weighted": "W1 step with sum_i A_i x_i' = sum_i A_i phi_i (antisymmetric swarm terms) "
                "and the weighted centre; W step in the metric A_i^{-1}.",
}


#: what each law's agent i uses at run time (the paper's laws: own state and relative
#: positions, plus relative velocities for the double integrator)
INFORMATION: dict[str, str] = {
    "paper": "own position (and velocity), relative positions x_i - x_j of neighbours "
             "(double integrator: and relative velocities v_i - v_j)",
    "pairwise": "as paper: own position and relative positions x_i - x_j",
    "extension": "own position, relative positions x_i - x_j, and the relative internal "
                 "velocities z_i - z_j, which are differences of the applied inputs "
                 "u_i - u_j (neighbours' applied inputs, or their measured velocities)",
    **{b.name: b.information for b in smoothings()},
    "adaptive": "as the sign placement, plus the edge's own gain beta_ij, which both agents "
                "integrate from the same pair data (no extra communication)",
    "weighted": "as the sign placement, plus the agent's own constant Hessian A_i",
}


def information(law: Law) -> str:
    """One sentence: what agent i measures or receives under ``law`` (INFORMATION)."""
    return "; ".join(f"{b}: {INFORMATION[b]}" for b in (law.blocks or ("paper",)))


def proof_needs(law: Law) -> dict[str, str]:
    """PROOF_NEEDS of the law's blocks (``paper`` for the default)."""
    return {b: PROOF_NEEDS[b] for b in (law.blocks or ("paper",))}
