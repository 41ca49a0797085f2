"""``compose(law, dynamics) -> LawProgram``: a law as plain symbolic data.

Every consumer (the C control layer, :mod:`symbolic.numeric`, the checker's law steps)
reads a :class:`LawProgram` and none of them branches on a block's name: what differs
between laws is in the program's fields, which the blocks fill in
(:mod:`symbolic.law.structural`, :mod:`symbolic.law.blocks`).

The expressions are per component k of the state (the laws act componentwise):

* ``A``   the k-th component of an edge's sign argument a_ij (``edge_arg``: the potential
          gradient ∂V_ij/∂x_i, or the relative velocity v_i − v_j);
* ``S``   the k-th component of s_i = Σ_j ∂V_ij/∂x_i (``sums`` "grad"), or of
          Σ_j (x_i − x_j), the gradient of the consensus potential ½‖x_i − x_j‖² ("rel_x");
* ``W``   the k-th component of w_i = Σ_j (v_i − v_j) (double kernel);
* ``SIG`` the k-th component of the sign term σ_i (``sum_term`` or Σ_j ``edge_term``);
* ``BE``  the edge's gain β_ij: with edge gains (``edge_gains``, law state slot
          ``beta_edge``) the state's β_ij, and the assembly's β is 1 (the gains are inside
          SIG, as in the C); without, 1;
* ``L1``  ‖a_ij‖₁, the l1 norm of an edge's sign argument (in ``edge_rate``);
* ``E``   the k-th component of an estimator difference ŷ_i − ŷ_j (``estimator``);
* ``SGN`` the law's sign function: sgn, or the smoothing block's σ(·/ε), which each
          consumer substitutes (the C prints a call of ``NAME_smooth``, NumPy the
          lambdified σ, the checker σ itself).

``swarm`` is the k-th component of the swarm terms, in S, W, SIG and the gains, as
an ordered tuple of terms summed left to right (the order the C evaluates, so every
consumer that sums them in order gets the same bits); the applied input is
u_i = swarm_i + φ_i, the swarm terms premultiplied by A_i⁻¹ when ``weighted``
(Eq. usingleswarm / Eq. uswarm for the default law).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace

import sympy as sp

from .blocks import Smoothing

A, S, W, SIG, BE, E = sp.symbols("a s w sigma beta_ij e", real=True)
L1 = sp.Symbol("l1_a", nonnegative=True)
ALPHA, BETA, GAMMA = sp.symbols("alpha beta gamma", real=True)
SGN = sp.Function("sgn")


#: the sizes a state slot may have: m, N, or m(m+1)/2 (the upper triangle of an m x m
#: symmetric matrix, row by row)
SLOT_SIZES = ("m", "N", "tri")


@dataclass(frozen=True)
class StateSlot:
    """A block of the per-agent law state z_i: ``size`` (:data:`SLOT_SIZES`) doubles
    starting at ``offset`` (in units resolved by :meth:`LawProgram.offset`), initially
    ``init`` (an expression in BETA, or a number)."""

    name: str
    size: str
    init: sp.Expr
    doc: str

    def __post_init__(self) -> None:
        if self.size not in SLOT_SIZES:
            raise ValueError(f"state slot {self.name!r}: size must be one of {SLOT_SIZES}")

    def doubles(self, m: int, N: int) -> int:
        """How many doubles of z_i the slot takes."""
        return {"m": m, "N": N, "tri": m * (m + 1) // 2}[self.size]


@dataclass(frozen=True)
class Estimator:
    """Distributed average tracking (Chen, Cao & Ren 2012) of the terms of a Newton step
    for Σ_j f_j (block ``estimator``, docs/design.md "Estimator laws").

    Agent i's estimate is ŷ_i = ζ_i + r_i, ζ_i the law state (ζ_i(0) = 0, so Σ_i ζ_i = 0
    for all time: the rate is antisymmetric) and r_i its own signal, in this order:

    * ``centre``: ĉ_i = ζ^c_i + x_i, the estimate of the centre x̄ = (1/N) Σ_j x_j;
    * the upper triangle of H_i(c_i, t) (row by row) and p_i(c_i, t) = τ∇f_i + ∂_t∇f_i =
      −H_i φ_i (the single-integrator φ_i of Eq. usingleswarm), at c_i = ĉ_i with
      ``centre`` and at c_i = x_i without.

    Every component follows dζ_i/dt = Σ_j ``rate`` with E = ŷ_i − ŷ_j (that component),
    and once the estimates agree, ŷ_i = (1/N) Σ_j r_j.  The Newton step
    φ̂_i = −Ĥ_i⁻¹ p̂_i replaces φ_i in u_i = swarm_i + φ̂_i."""

    centre: bool
    rate: sp.Expr              # in E, BETA: −β SGN(E)
    #: double integrator: the signals are H_i and the drive q_i (derivation term
    #: ``newton_drive``) at (c_i, w_i), and with ``centre`` the centre velocity
    #: ŵ_i = ζ^w_i + v_i is tracked too (after ĉ_i)
    velocity: bool = False

    def dim(self, m: int) -> int:
        """Doubles of ŷ_i: m (centre) [+ m (centre velocity)] + m(m+1)/2 + m."""
        return self.offsets(m)[1] + m

    def offsets(self, m: int) -> tuple[int, int]:
        """Where the Hessian's triangle and p̂ (or q̂) start in ŷ_i."""
        h = (m * (2 if self.velocity else 1)) if self.centre else 0
        return h, h + m * (m + 1) // 2


@dataclass(frozen=True)
class LawProgram:
    """One law as data (module docstring)."""

    label: str
    kernel: str                     # "single" | "double": the φ_i and swarm assembly
    sign_site: str                  # "sum": SIG = sum_term (one per agent); "edge": Σ_j edge_term
    edge_arg: str | None            # "grad" | "rel_v": what an edge term reads as A
    sum_term: sp.Expr               # in S
    edge_term: sp.Expr              # in A, BE (BE: module docstring)
    swarm: tuple[sp.Expr, ...]      # terms in S, W, SIG, ALPHA, BETA, summed in order
    edge_rate: sp.Expr | None       # dβ_ij/dt in L1, GAMMA (adaptive), else None
    weighted: bool                  # u_i = φ_i + A_i⁻¹ swarm_i
    internal_velocity: bool         # extension: ẋ_i = u_i = z_i, ż_i = the kernel's law
    state: tuple[StateSlot, ...]
    smoothing: Smoothing | None
    texts: tuple[str, ...]          # one phrase per block, for comments and reports
    estimator: Estimator | None = None   # Newton step from estimated averages, else phi_i
    sums: str = "grad"              # S is sum_j dV_ij/dx_i ("grad") or sum_j (x_i - x_j) ("rel_x")

    @property
    def edge_gains(self) -> bool:
        """Whether each edge has its own gain β_ij in the law state (then BE is that
        gain and the assembly's β is 1)."""
        return any(s.name == "beta_edge" for s in self.state)

    def state_dim(self, m: int, N: int) -> int:
        return sum(s.doubles(m, N) for s in self.state)

    def offset(self, name: str, m: int, N: int) -> int:
        """Index of the first double of state slot ``name`` in z_i."""
        off = 0
        for s in self.state:
            if s.name == name:
                return off
            off += s.doubles(m, N)
        raise KeyError(name)


def base_program(dynamics: str) -> LawProgram:
    """The printed law of ``dynamics`` (placement ``paper``): single, Eq. usingleswarm,
    u_i = φ_i − α s_i − β sgn(s_i); double, Eq. uswarm, u_i = φ_i − s_i − α w_i −
    β Σ_j sgn(v_i − v_j)."""
    if dynamics == "single":
        return LawProgram("paper", "single", "sum", None, SGN(S), BE * SGN(A),
                          (-ALPHA * S, -BETA * SIG), None, False, False, (), None, ())
    return LawProgram("paper", "double", "edge", "rel_v", SGN(S), BE * SGN(A),
                      (-S, -ALPHA * W, -BETA * SIG), None, False, False, (), None, ())


@functools.lru_cache(maxsize=256)
def compose(law, dynamics: str) -> LawProgram:
    """The :class:`LawProgram` of ``law`` (a :class:`symbolic.law.Law`) on ``dynamics``:
    the printed law of the dynamics, then each block of ``law.blocks`` in canonical order
    (placement, smoothing, modifiers) applied to it; the blocks' state slots in that
    order."""
    from .blocks import _SMOOTHING, structural
    prog = base_program(dynamics)
    texts: list[str] = []
    for name in law.blocks:
        if name in _SMOOTHING:
            block = _SMOOTHING[name]
            prog = replace(prog, smoothing=block)
            texts.append(f"boundary layer: sgn(a) -> {block.formula}, epsilon = {law.epsilon!r}")
            continue
        b = structural(name)
        prog = b.apply(prog, law)
        prog = replace(prog, state=prog.state + tuple(b.state))
        if b.text:
            texts.append(b.text.format(epsilon=law.epsilon, gamma=law.gamma))
    return replace(prog, label=law.label, texts=tuple(texts))
