"""The cost menu of :mod:`verify.testing.strategies` (re-exported there): terms
``coef*basis`` of t and the agent index i, coordinates ``shape(x_k - c_k(t))`` and
:class:`Costs`, the N cost functions of one problem as structured templates that
render to spec text."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

STATE_NAMES = ("x", "y", "z")

# ---------------------------------------------------------------------------
# the term menu (simplest first)
# ---------------------------------------------------------------------------

#: coefficient text -> value for agent i
COEFFICIENTS: dict[str, object] = {
    "i": lambda i: float(i),
    "1": lambda i: 1.0,
    "2": lambda i: 2.0,
    "-i": lambda i: -float(i),
    "i/2": lambda i: i / 2.0,
    "-1": lambda i: -1.0,
}

#: basis functions of t with bounded derivatives of every order on t >= 0, and their
#: value at t = 0 (simplest, the constant, first)
BASES: dict[str, float] = {
    "1": 1.0,
    "sin(t/2)": 0.0,
    "cos(t/5)": 1.0,
    "exp(-t)": 1.0,
    "t/(1 + t)": 0.0,
    "sin(t)/(1 + t)": 0.0,
    "(t/(1 + t))**2": 0.0,
    "exp(-t/2)*cos(t)": 1.0,
}

#: in-class shapes: (sigma, template in {U}); f = sigma/2 * U**2, grad = sigma*(x - c)
SIGMAS: dict[float, str] = {2.0: "{U}**2", 1.0: "{U}**2/2", 4.0: "2*{U}**2"}

#: outside-class shapes of one coordinate u = x_k - c_k(t): strongly convex, Hessian
#: depending on x and on the agent index {i}
SHAPES: tuple[str, ...] = (
    "{U}**2 + {i}*{U}**4/8",
    "cosh({U}) + {i}*{U}**2/2",
    "log(1 + exp({U})) + {i}*{U}**2",
    "sqrt(1 + {U}**2) + (1 + {i})*{U}**2/2",
)
COUPLING = "({X0} - {X1})**2/4"   # m >= 2, outside the class: a non-diagonal Hessian


def _num(v: float) -> str:
    """A short exact decimal for a float that came from the menus or a rounding."""
    v = float(v)
    if v == int(v) and abs(v) < 1e15:
        return str(int(v))
    return repr(v)


@dataclass(frozen=True)
class Term:
    """``coef * basis``, a function of t and of the agent index i."""

    coef: str
    basis: str

    def text(self, i: int | None = None) -> str:
        """The term in spec syntax; with ``i`` given, the index is written out."""
        c = self.coef
        if i is not None and "i" in c:
            c = _num(COEFFICIENTS[c](i))
        if self.basis == "1":
            return c
        if c == "1":
            return self.basis
        if c == "-1":
            return f"-{self.basis}"
        return f"{c}*{self.basis}"

    def at0(self, i: int) -> float:
        return COEFFICIENTS[self.coef](i) * BASES[self.basis]


def signal_text(terms: Sequence[Term], i: int | None = None) -> str:
    out = ""
    for k, term in enumerate(terms):
        s = term.text(i)
        if k == 0:
            out = s
        elif s.startswith("-"):
            out += " - " + s[1:]
        else:
            out += " + " + s
    return out or "0"


def _is_product(s: str) -> bool:
    """True if ``x - s`` needs no brackets around s (no top-level + or -)."""
    depth = 0
    for k, ch in enumerate(s):
        depth += (ch == "(") - (ch == ")")
        if depth == 0 and ch in "+-" and (k == 0 or s[k - 1] not in "e*/("):
            return False
    return True


@dataclass(frozen=True)
class Coordinate:
    """One coordinate's part of the cost: ``shape(x_k - c_k(t))``."""

    shape: str                 # template in {U} (and {i} outside the class)
    centre: tuple[Term, ...]   # c_k(t)


@dataclass(frozen=True)
class Costs:
    """The N cost functions of one problem, as structured templates.

    ``base`` holds the coordinates of the spec's shared ``cost`` (agent index i
    symbolic); ``overrides`` maps an agent to its own coordinates (``[agent.K]``).
    ``in_class``: ∇f_i = σx + g_i(t) with one σ for every agent (then ``sigma``)."""

    state: tuple[str, ...]
    N: int
    base: tuple[Coordinate, ...]
    overrides: tuple[tuple[int, tuple[Coordinate, ...]], ...] = ()
    coupling: bool = False
    in_class: bool = True
    sigma: float | None = 2.0

    @property
    def m(self) -> int:
        return len(self.state)

    def coordinates(self, agent: int) -> tuple[Coordinate, ...]:
        return dict(self.overrides).get(agent, self.base)

    def _render(self, coords: Sequence[Coordinate], i: int | None,
                shift: Sequence[float] | None) -> str:
        xs = []
        for k, name in enumerate(self.state):
            s = 0.0 if shift is None else float(shift[k])
            xs.append(name if s == 0 else (f"({name} - {_num(s)})" if s > 0
                                           else f"({name} + {_num(-s)})"))
        parts = []
        for k, co in enumerate(coords):
            c = signal_text(co.centre, i)
            x = xs[k][1:-1] if xs[k].startswith("(") else xs[k]
            if _is_product(c):
                U = f"({x} - {c})"
            elif c.startswith("-") and _is_product(c[1:]):
                U = f"({x} + {c[1:]})"
            else:
                U = f"({x} - ({c}))"
            idx = "i" if i is None else _num(i)
            parts.append(co.shape.format(U=U, i=idx))
        if self.coupling and len(xs) >= 2:
            parts.append(COUPLING.format(X0=xs[0], X1=xs[1]))
        return " + ".join(parts)

    def cost_text(self, agent: int | None = None, shift: Sequence[float] | None = None) -> str:
        """``agent=None``: the shared cost with symbolic i; else agent's own cost with
        the index written out.  ``shift`` renders f_i(x - shift, t)."""
        if agent is None:
            return self._render(self.base, None, shift)
        return self._render(self.coordinates(agent), agent, shift)

    def spec_costs(self, shift: Sequence[float] | None = None) -> tuple[str, dict[int, str]]:
        """(shared ``cost``, {agent: override cost}) for a spec."""
        over = {}
        for agent, coords in self.overrides:
            over[agent] = self._render(coords, None, shift)
        return self._render(self.base, None, shift), over

    def permuted_spec_costs(self, perm: Sequence[int]) -> tuple[str, dict[int, str]]:
        """Costs where new agent k (1-based) has the cost of old agent perm[k-1],
        every index written out, as per-agent overrides."""
        texts = [self.cost_text(int(perm[k])) for k in range(self.N)]
        over = {k + 1: texts[k] for k in range(1, self.N) if texts[k] != texts[0]}
        return texts[0], over

    def centres_at0(self) -> np.ndarray:
        """(N, m): c_i(0), each agent's own minimiser at t = 0 (in the class)."""
        out = np.zeros((self.N, self.m))
        for a in range(1, self.N + 1):
            for k, co in enumerate(self.coordinates(a)):
                out[a - 1, k] = sum(term.at0(a) for term in co.centre)
        return out

    def xstar0(self) -> np.ndarray:
        """x*(0) in the class (the mean of the c_i(0)); outside the class the same mean
        is only a nearby point (used to place the swarm)."""
        return self.centres_at0().mean(axis=0)


def state_names(m: int) -> tuple[str, ...]:
    if not 1 <= m <= len(STATE_NAMES):
        raise ValueError(f"m must be in 1..{len(STATE_NAMES)}, got {m}")
    return STATE_NAMES[:m]
