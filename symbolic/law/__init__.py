"""Control laws as data: the ``[law]`` table of a spec as a frozen :class:`Law`.

A law is a composition of named building blocks (docs/design.md, "Laws as data"), each
defined once, in its own module of this package, and registered by name
(:mod:`symbolic.law.blocks`):

* a sign placement (at most one; default ``paper``, the printed law Eq. usingleswarm /
  Eq. uswarm): ``placement_paper``, ``placement_pairwise``, ``placement_extension``;
* a smoothing (at most one): ``boundary_sat``, ``boundary_tanh``, ``boundary_atan``;
* modifiers: ``adaptive`` (a gain per edge), ``weighted`` (A_i⁻¹ on the swarm terms).

Each module gives the block's change to the law's :class:`~symbolic.law.program.LawProgram`
(symbolic data every consumer prints or evaluates), its state slots, the dynamics it
accepts, what its proof needs and what the agent uses.  :func:`make_law` validates a
list of names into a canonical :class:`Law`; :meth:`Law.program` composes it.

The default (no table, ``blocks = []`` or ``blocks = ["paper"]``) is exactly the paper's
law; :meth:`Law.is_default` says so and every shipped output stays byte-identical.
"""

from __future__ import annotations

import importlib
import math
import pkgutil
from dataclasses import dataclass

from symbolic.schema import default, keys

from .blocks import Smoothing, smoothing, smoothings, structural, structurals
from .program import LawProgram, compose

# every module of the package registers its block (symbolic.law.blocks.register*)
for _mod in sorted(m.name for m in pkgutil.iter_modules(__path__)):
    if _mod not in ("blocks", "program"):
        importlib.import_module(f"{__name__}.{_mod}")

PLACEMENTS = tuple(b.name for b in structurals("placement"))
SMOOTHINGS = tuple(b.name for b in smoothings())
MODIFIERS = tuple(b.name for b in structurals("modifier"))
#: the canonical order of Law.blocks
BLOCKS = PLACEMENTS + SMOOTHINGS + MODIFIERS
SINGLE_ONLY = tuple(b.name for b in structurals() if b.dynamics == ("single",))
DEFAULT_EPSILON = default("law", "epsilon")     # the [law] table: symbolic.schema
DEFAULT_GAMMA = default("law", "gamma")
LAW_KEYS = keys("law")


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
        """The sign placement block's name (``paper`` when none is given)."""
        for b in PLACEMENTS:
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

    def _slots(self):
        """The law state's slots, from the blocks (in canonical order)."""
        return tuple(slot for b in self.blocks if b not in SMOOTHINGS
                     for slot in structural(b).state)

    @property
    def stateful(self) -> bool:
        return bool(self._slots())

    def state_dim(self, m: int, N: int) -> int:
        """Doubles of per-agent law state, the blocks' slots in order (extension: z_i,
        m; adaptive: beta_i1..beta_iN, one slot per agent j, slot j - 1, the own slot
        unused)."""
        return sum(s.doubles(m, N) for s in self._slots())

    def beta_offset(self, m: int) -> int:
        """Index of beta_i1 in z_i (adaptive)."""
        off = 0
        for s in self._slots():
            if s.name == "beta_edge":
                return off
            if s.size != "m":
                raise ValueError("beta_offset: a slot of size N precedes beta_edge "
                                 "(use LawProgram.offset with N)")
            off += m
        return off

    def program(self, dynamics: str) -> LawProgram:
        """The law as symbolic data (:func:`symbolic.law.program.compose`)."""
        return compose(self, dynamics)

    @property
    def label(self) -> str:
        """A short name: ``paper`` or the blocks joined with ``+``."""
        return "+".join(self.blocks) if self.blocks else "paper"

    def kernel_dynamics(self, dynamics: str) -> str:
        """The dynamics whose phi_i / control layer the law runs: ``extension`` runs the
        double-integrator law (Eq. uswarm) on the internal velocity."""
        return compose(self, dynamics).kernel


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
        if b not in SMOOTHINGS and dynamics not in structural(b).dynamics:
            raise LawError(f"law.blocks[{k}]", f"{b!r} is a {'/'.join(structural(b).dynamics)}"
                                               f"-integrator law; the spec's dynamics is "
                                               f"{dynamics!r}")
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
    elif gamma is not None:
        raise LawError("law.gamma", "only used by adaptive")
    else:
        gam = None
    law = Law(canon, eps, gam)
    if dynamics in ("single", "double"):
        prog = compose(law, dynamics)
        for b in canon:
            if b not in SMOOTHINGS and structural(b).needs_edges and prog.sign_site != "edge":
                edged = [p.name for p in structurals("placement")
                         if dynamics in p.dynamics
                         and compose(Law((p.name,) if p.name != "paper" else ()),
                                     dynamics).sign_site == "edge"]
                hint = " or ".join(repr("+".join(sorted({e, *canon} - {"paper"},
                                                        key=BLOCKS.index)))
                                   for e in edged)
                raise LawError("law.blocks", f"{b!r} {structural(b).needs_edges}: use it with "
                                             f"{' or '.join(repr(e) for e in edged)} on a "
                                             f"{dynamics} integrator, e.g. {hint} (the "
                                             f"printed law's sgn(sum_j dV_ij/dx_i) is one "
                                             f"term per agent)")
    return law


def every_law(dynamics: str) -> tuple[Law, ...]:
    """Every law the registered blocks compose to on ``dynamics`` (each placement the
    dynamics accepts, with or without each smoothing, with each set of modifiers, that
    :func:`make_law` accepts), in canonical order, the default first."""
    import itertools
    out: list[Law] = []
    for place in PLACEMENTS:
        for smooth in (None, *SMOOTHINGS):
            for k in range(len(MODIFIERS) + 1):
                for mods in itertools.combinations(MODIFIERS, k):
                    try:
                        law = make_law([place, *([smooth] if smooth else []), *mods],
                                       dynamics=dynamics)
                    except LawError:
                        continue
                    if law not in out:
                        out.append(law)
    return tuple(out)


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
#: until the checker judges laws one by one), from the blocks
PROOF_NEEDS: dict[str, str] = {b: (structural(b).proof_needs if b not in SMOOTHINGS
                                   else smoothing(b).proof_needs) for b in BLOCKS}


#: what each law's agent i uses at run time (the paper's laws: own state and relative
#: positions, plus relative velocities for the double integrator), from the blocks
INFORMATION: dict[str, str] = {b: (structural(b).information if b not in SMOOTHINGS
                                   else smoothing(b).information) for b in BLOCKS}


def information(law: Law) -> str:
    """One sentence: what agent i measures or receives under ``law`` (INFORMATION)."""
    return "; ".join(f"{b}: {INFORMATION[b]}" for b in (law.blocks or ("paper",)))


def proof_needs(law: Law) -> dict[str, str]:
    """PROOF_NEEDS of the law's blocks (``paper`` for the default)."""
    return {b: PROOF_NEEDS[b] for b in (law.blocks or ("paper",))}


@dataclass(frozen=True)
class Target:
    """What a law's own proof concludes about the swarm's centre, and the metric of
    :mod:`verify.sim.metrics` that measures it: the centre (1/N)Σx_i for the unweighted
    laws, the weighted centre (ΣA_i)⁻¹ΣA_i x_i for a ``weighted`` law."""

    name: str           # "centre" | "weighted centre"
    metric: str         # its tail max in the run's metrics
    conclusion: str     # the conclusion of the proof (verify.theory.proofs.status.CONCLUSIONS)


def target(law: Law, dynamics: str) -> Target:
    """The target of ``law`` on ``dynamics`` (from its program, never from block names)."""
    if law.program(dynamics).weighted:
        return Target("weighted centre", "weighted_center_error_tail_max",
                      "weighted centre tracks x*")
    return Target("centre", "center_error_tail_max", "centre tracks x*")


#: the law that tracks x* when the printed law's premise fails only by σ differing
#: between agents whose Hessians A_i are constant (the weighted centre tracks x*:
#: Σ_i A_i ẋ_i = Σ_i A_i φ_i needs antisymmetric per-edge sign terms), by dynamics
WEIGHTED_REMEDY = {"single": ("pairwise", "weighted")}
