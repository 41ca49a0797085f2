"""Hypothesis strategies for tvswarm: random problems the theorems are about.

**Property-testing your own controllers.**  `verify.testing.strategies` builds the problems
of Theorems theoremswarm and theoremswarmdouble from small, composable Hypothesis
strategies: `costs_in_class(m, N)` (∇f_i = σx + g_i(t), g_i made of sinusoids,
decaying exponentials and t/(1+t) terms, all with bounded derivatives, the agent index
i in the shared cost plus per-agent overrides), `costs_outside_class(m, N)`
(non-quadratic, agent-specific Hessians), `dimensions()`, `swarm_sizes()`,
`swarm_geometries()` (R, d), `initial_configurations(N, m, R, d)` (connected for
radius R, collision-free), `initial_velocities(N, m)`, `gains(...)` (β from the
certified condition of `verify.theory.gains`, or deliberately below it — the returned
`GainChoice` says which) and `problems()`, which assembles them into a `SpecCase`: a
complete TOML spec, explicit start included, that `tvswarm simulate` runs as is.
Every choice lists its simplest option first, so Hypothesis shrinks towards few
agents, m = 1, constant g_i and a chain at spacing d.  Only costs, gains, N, R and d
change the compiled controller (the C is built once per controller and cached);
starts, horizons and integrators do not, so draw those freely and keep the cost menu
small.  `verify.testing.properties` runs a case in the C harness and checks the theorems'
conclusions on it:

```python
from hypothesis import given, settings
from verify.testing.strategies import costs_in_class, problems, swarm_sizes
from verify.testing import properties as P

@settings(max_examples=5, deadline=None)
@given(case=problems("single", sizes=swarm_sizes(2, 4), t_end=3.0,
                     costs=lambda m, N: costs_in_class(m, N, max_terms=1)))
def test_my_swarm_keeps_its_edges(case):
    run = P.run_case(case)       # generated, compiled (cached), simulated in C
    for result in (P.collision_avoidance(run), P.connectivity_maintained(run)):
        assert result.holds, result.to_text()
```

Design notes.  Costs are built from a small menu of *terms* (``coef*basis``) rather
than free text, so a shrunk counterexample reads like ``(x - i)**2``; the menu also
knows each term's value at t = 0 (for x*(0) and the initial region) and can render
the cost shifted by a constant vector or with the agent index written out (for the
translation and agent-numbering invariance tests).  The certified β requirement is
computed once per (costs, N, R, d, τ, horizon) and cached in-process.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from typing import Sequence

import numpy as np
from hypothesis import strategies as st
from hypothesis.control import reject

from symbolic.spec import Problem, parse_spec
from verify.sim.initial import check_initial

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


# ---------------------------------------------------------------------------
# small strategies
# ---------------------------------------------------------------------------


def dimensions(choices: Sequence[int] = (1, 2, 3)) -> st.SearchStrategy[int]:
    """State dimension m (simplest, 1, first)."""
    return st.sampled_from(tuple(choices))


def swarm_sizes(min_size: int = 2, max_size: int = 12) -> st.SearchStrategy[int]:
    """N agents, shrinking towards ``min_size``."""
    return st.integers(min_size, max_size)


def swarm_geometries(choices: Sequence[tuple[float, float]] = ((3.0, 0.5), (5.0, 0.5), (2.0, 0.8))
                     ) -> st.SearchStrategy[tuple[float, float]]:
    """(R, d): communication radius and desired spacing, 0 < d < R."""
    return st.sampled_from(tuple(choices))


def terms(coefs: Sequence[str] = tuple(COEFFICIENTS), bases: Sequence[str] = tuple(BASES)
          ) -> st.SearchStrategy[Term]:
    return st.builds(Term, st.sampled_from(tuple(coefs)), st.sampled_from(tuple(bases)))


def signals(max_terms: int = 2, coefs: Sequence[str] = tuple(COEFFICIENTS),
            bases: Sequence[str] = tuple(BASES)) -> st.SearchStrategy[tuple[Term, ...]]:
    """c(t) = a sum of 1..max_terms terms; shrinks to the constant ``i``."""
    return st.lists(terms(coefs, bases), min_size=1, max_size=max_terms,
                    unique=True).map(tuple)


@st.composite
def costs_in_class(draw, m: int, N: int, *, max_terms: int = 2,
                   coefs: Sequence[str] = tuple(COEFFICIENTS),
                   bases: Sequence[str] = tuple(BASES),
                   sigmas: Sequence[float] = tuple(SIGMAS),
                   max_overrides: int = 1) -> Costs:
    """f_i = σ/2 ‖x − c_i(t)‖²: ∇f_i = σx + g_i(t), g_i = −σc_i (the premise of both
    theorems, one σ for all agents).  c_i from :func:`signals` (agent index i in the
    shared cost) plus up to ``max_overrides`` agents with their own c (``[agent.K]``)."""
    sigma = draw(st.sampled_from(tuple(sigmas)), label="sigma")
    shape = SIGMAS[sigma]
    sig = signals(max_terms, coefs, bases)
    base = tuple(Coordinate(shape, draw(sig, label=f"c_{k}")) for k in range(m))
    n_over = draw(st.integers(0, min(max_overrides, N)), label="n_overrides")
    agents = draw(st.lists(st.integers(1, N), min_size=n_over, max_size=n_over, unique=True),
                  label="override_agents")
    overrides = tuple(sorted(
        (a, tuple(Coordinate(shape, draw(sig, label=f"c_{a}_{k}")) for k in range(m)))
        for a in agents))
    return Costs(state_names(m), N, base, overrides, False, True, sigma)


@st.composite
def costs_outside_class(draw, m: int, N: int, *, max_terms: int = 1,
                        coefs: Sequence[str] = ("1", "2"),
                        bases: Sequence[str] = tuple(BASES),
                        shapes: Sequence[str] = SHAPES) -> Costs:
    """Non-quadratic, strongly convex costs whose Hessian depends on x and on the
    agent (the theorems' premise ∇f_i = σx + g_i(t) fails); for m >= 2 also a
    coupling term (non-diagonal Hessian).  Centres without the index keep x*(t)
    near the origin."""
    sig = signals(max_terms, coefs, bases)
    base = tuple(Coordinate(draw(st.sampled_from(tuple(shapes)), label=f"shape_{k}"),
                            draw(sig, label=f"c_{k}")) for k in range(m))
    coupling = m >= 2 and draw(st.booleans(), label="coupling")
    return Costs(state_names(m), N, base, (), coupling, False, None)


@st.composite
def initial_configurations(draw, N: int, m: int, R: float, d: float,
                           center: Sequence[float] | None = None, *,
                           min_sep: float | None = None, max_edge: float = 0.9,
                           decimals: int = 4) -> tuple[tuple[float, ...], ...]:
    """N positions in R^m, connected for radius R and collision-free.

    Grown as a tree: agent k is placed at distance r in [d, max_edge R] from an
    earlier agent (shrinks to the previous one, along +x, at r = d: a chain at the
    desired spacing).  Rejected: pairs closer than ``min_sep`` (default d/2, so
    the start is well inside Definition defswarm's collision-free region) and pairs
    in [max_edge R, R), initial edges so close to the barrier at R that an explicit
    step would overshoot it (V' ~ 1/(R - r)^2).  The configuration is translated so
    that its centroid is ``center`` (default the origin), rounded to ``decimals``,
    and validated with :func:`verify.sim.initial.check_initial`."""
    if not (0 < d < R):
        raise ValueError(f"need 0 < d < R, got d={d}, R={R}")
    min_sep = d / 2 if min_sep is None else min_sep
    lo, hi = d, max_edge * R
    pts = [np.zeros(m)]
    angle = st.floats(0.0, 2 * math.pi, exclude_max=True)
    for k in range(1, N):
        for _attempt in range(8):
            back = draw(st.integers(1, k), label="parent")
            r = draw(st.floats(lo, hi), label="distance")
            if m == 1:
                u = np.array([-1.0 if draw(st.booleans(), label="left") else 1.0])
            elif m == 2:
                a = draw(angle, label="angle")
                u = np.array([math.cos(a), math.sin(a)])
            else:
                a, b = draw(angle, label="azimuth"), draw(st.floats(-math.pi / 2, math.pi / 2),
                                                          label="elevation")
                u = np.array([math.cos(a) * math.cos(b), math.sin(a) * math.cos(b), math.sin(b)])
                u = np.concatenate([u, np.zeros(m - 3)])
            p = pts[k - back] + r * u
            dist = np.linalg.norm(np.array(pts) - p, axis=1)
            if np.all(dist >= min_sep) and not np.any((dist >= hi) & (dist < R)):
                pts.append(p)
                break
        else:
            reject()
    x = np.array(pts)
    c = np.zeros(m) if center is None else np.asarray(center, float)
    x = np.round(x - x.mean(axis=0) + c, decimals) + 0.0
    rel = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=-1)
    band = (rel >= hi) & (rel < R)
    if check_initial(x, R, min_sep) is not None or band.any():
        reject()
    return tuple(tuple(float(v) for v in row) for row in x)


def initial_velocities(N: int, m: int, scale: float = 1.0, decimals: int = 3
                       ) -> st.SearchStrategy[tuple[tuple[float, ...], ...]]:
    """v_i(0) in [-scale, scale]^m (double integrator); shrinks to rest."""
    comp = st.floats(-scale, scale).map(lambda v: round(v, decimals) + 0.0)
    row = st.tuples(*[comp] * m)
    return st.tuples(*[row] * N)


# ---------------------------------------------------------------------------
# gains
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class GainChoice:
    """Gains of a drawn problem and how β relates to the certified condition.

    ``required``: certified upper bound of the theorem's right-hand side over
    ``region`` (``verify.theory.gains``): single max ‖φ_i‖₁; double ‖(Π⊗I)Φ‖₂/√λ₂ with the
    path graph's λ₂ (the smallest over connected graphs on N nodes, so the bound
    holds for every connected start).  ``meets``: β >= required."""

    alpha: float
    beta: float
    tau: float | None
    required: float
    region: str
    meets: bool


def _sig3_up(v: float) -> float:
    """v rounded up to 3 significant digits (readable β in a spec)."""
    if not math.isfinite(v) or v <= 0:
        return v
    e = math.floor(math.log10(v)) - 2
    q = 10.0 ** e
    return float(f"{math.ceil(v / q - 1e-9) * q:.6g}")


def spec_text(*, dynamics: str, costs: Costs, R: float, d: float, alpha: float, beta: float,
              tau: float | None, t_end: float, dt: float,
              positions: Sequence[Sequence[float]] | None = None,
              velocities: Sequence[Sequence[float]] | None = None,
              integrator: str = "euler", x_box: float | None = None, name: str = "swarm",
              comments: Sequence[str] = (), shift: Sequence[float] | None = None,
              cost_texts: tuple[str, dict[int, str]] | None = None, seed: int = 0) -> str:
    """A complete TOML spec (the format of README "Spec format")."""
    base, over = cost_texts if cost_texts is not None else costs.spec_costs(shift)
    lines = [f"# {c}" for c in comments]
    lines += [f'name = "{name}"', f'dynamics = "{dynamics}"', f"agents = {costs.N}",
              "state = [" + ", ".join(f'"{s}"' for s in costs.state) + "]",
              f'cost = "{base}"', ""]
    for agent in sorted(over):
        lines += [f"[agent.{agent}]", f'cost = "{over[agent]}"', ""]
    lines += ["[gains]", f"alpha = {float(alpha)!r}", f"beta = {float(beta)!r}"]
    if dynamics == "single":
        lines.append(f"tau = {float(tau)!r}")
    lines += ["", "[swarm]", f"radius = {float(R)!r}", f"spacing = {float(d)!r}", "",
              "[simulation]", f"t_end = {float(t_end)!r}", f"dt = {float(dt)!r}", f"seed = {seed}",
              f'integrator = "{integrator}"']
    if positions is not None:
        lines.append("positions = [" + ", ".join(
            "[" + ", ".join(repr(float(v)) for v in row) + "]" for row in positions) + "]")
    if velocities is not None and dynamics == "double":
        lines.append("velocities = [" + ", ".join(
            "[" + ", ".join(repr(float(v)) for v in row) + "]" for row in velocities) + "]")
    if x_box is not None:
        lines += ["", "[checks]", f"x_box = {float(x_box)!r}"]
    return "\n".join(lines) + "\n"


def _nice_floor(v: float) -> float:
    """The largest of 1, 2, 5 times a power of ten that is <= v."""
    e = math.floor(math.log10(v))
    for mant in (5.0, 2.0, 1.0):
        if mant * 10.0 ** e <= v * (1 + 1e-12):
            return float(f"{mant * 10.0 ** e:.1g}")
    return float(f"{10.0 ** (e - 1):.1g}")


def resolving_dt(dynamics: str, beta: float, N: int, m: int, d: float,
                 dt_max: float = 1e-3) -> float:
    """A step that resolves the sign terms (``verify.testing.properties.MAX_STEP_RATIO``).

    Single: the sign term alone moves a pair by up to 2hβ√m per step (componentwise
    ±β, m components, both agents); ask for 2hβ√m <= d/16 (a sixteenth of the spacing,
    so pairs may come within d/8 of each other and stay resolved).  Double: a sign
    step changes a relative velocity by up to 2hβ(N − 1)√m, which moves the pair by h
    times that in the next step; ask for 2h²β(N − 1)√m <= d/16.  Rounded down to 1,
    2 or 5 times a power of ten, at most ``dt_max``."""
    if dynamics == "single":
        h = d / (32.0 * beta * math.sqrt(m))
    else:
        h = math.sqrt(d / (32.0 * beta * max(N - 1, 1) * math.sqrt(m)))
    return min(float(dt_max), _nice_floor(h))


def default_x_box(costs: Costs, R: float, d: float) -> float:
    """Box |x_k| <= x_box for assumption checks (and for the certified bound outside
    the class): the largest |c_i(0)| plus room for the whole swarm, N d, and R."""
    return float(math.ceil(float(np.abs(costs.centres_at0()).max()) + costs.N * d + R))


#: branch-and-bound budget for the certified requirement: the upper bound is rigorous
#: whether or not it converges, a smaller budget only makes it (and beta) larger
CERT_TOL = 0.02
CERT_MAX_BOXES = 1500


@lru_cache(maxsize=256)
def _required(dynamics: str, cost_base: str, cost_over: tuple, state: tuple, N: int, R: float,
              d: float, tau: float | None, t_end: float, x_box: float) -> tuple[float, str]:
    from verify.theory.gains import certify_double, certify_single, default_region
    from verify.testing.properties import default_cache
    from symbolic.intervals import path_graph_lambda2

    lines = [f'name = "req"', f'dynamics = "{dynamics}"', f"agents = {N}",
             "state = [" + ", ".join(f'"{s}"' for s in state) + "]", f'cost = "{cost_base}"']
    for agent, text in cost_over:
        lines += [f"[agent.{agent}]", f'cost = "{text}"']
    lines += ["[gains]", "alpha = 1.0", "beta = 1.0"] + ([f"tau = {tau!r}"] if tau else [])
    lines += ["[swarm]", f"radius = {R!r}", f"spacing = {d!r}", "[simulation]",
              f"t_end = {t_end!r}", "[checks]", f"x_box = {x_box!r}"]
    problem = parse_spec("\n".join(lines) + "\n")
    cache = default_cache()
    der = cache.derivation(problem)
    assumptions = cache.assumptions(problem)
    region = default_region(der)
    if dynamics == "single":
        bound, _weak, region, _notes = certify_single(der, assumptions, region, tol=CERT_TOL,
                                                      max_boxes=CERT_MAX_BOXES)
        return float(bound.upper), region.describe(N, R)
    num, region, _notes = certify_double(der, assumptions, region, tol=CERT_TOL,
                                         max_boxes=CERT_MAX_BOXES)
    lam = float(path_graph_lambda2(N).lower())
    desc = region.describe(N, R) + f", |v_i - v*(t)|_inf <= {region.v_radius:g}"
    return float(num.upper) / math.sqrt(lam), desc + ", path-graph lambda2"


def required_beta(dynamics: str, costs: Costs, R: float, d: float, tau: float | None,
                  t_end: float, x_box: float | None = None) -> tuple[float, str]:
    """Certified β requirement of the theorem for these costs (cached)."""
    base, over = costs.spec_costs()
    xb = default_x_box(costs, R, d) if x_box is None else float(x_box)
    return _required(dynamics, base, tuple(sorted(over.items())), costs.state, costs.N,
                     float(R), float(d), None if tau is None else float(tau), float(t_end), xb)


@st.composite
def gains(draw, dynamics: str, costs: Costs, R: float, d: float, t_end: float, *,
          meets: bool | None = True, alphas: Sequence[float] | None = None,
          taus: Sequence[float] = (1.0, 2.0, 0.5),
          margins: Sequence[float] = (1.25, 2.0),
          shortfalls: Sequence[float] = (0.5, 0.1)) -> GainChoice:
    """α, τ from small menus; β = (margin or shortfall) × the certified requirement,
    rounded up to 3 significant digits.  ``meets=None`` draws either."""
    if alphas is None:
        alphas = (1.0, 0.0, 2.0) if dynamics == "single" else (1.0, 2.0, 10.0)
    alpha = draw(st.sampled_from(tuple(alphas)), label="alpha")
    tau = draw(st.sampled_from(tuple(taus)), label="tau") if dynamics == "single" else None
    required, region = required_beta(dynamics, costs, R, d, tau, t_end)
    if not math.isfinite(required):
        reject()     # no finite certified bound over the region (e.g. phi_double of
        #              exponential costs over a box): the draw cannot meet the condition
    if meets is None:
        meets = draw(st.booleans(), label="meets")
    factor = draw(st.sampled_from(tuple(margins if meets else shortfalls)), label="factor")
    beta = _sig3_up(required * factor)
    return GainChoice(alpha, beta, tau, required, region, beta >= required)


# ---------------------------------------------------------------------------
# whole problems
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class SpecCase:
    """One drawn problem: a complete spec text plus how it was built (``costs`` and
    ``gains`` are None for a case made from text, e.g. a pinned ``@example``)."""

    text: str
    costs: Costs | None = field(default=None, compare=False, repr=False)
    gains: GainChoice | None = field(default=None, compare=False, repr=False)
    geometry: tuple[float, float] | None = field(default=None, compare=False, repr=False)

    @classmethod
    def from_text(cls, text: str) -> "SpecCase":
        return cls(text)

    @cached_property
    def problem(self) -> Problem:
        return parse_spec(self.text)

    def __repr__(self) -> str:
        return f"SpecCase.from_text({self.text!r})"


def _strategy(x, default):
    if x is None:
        return default
    if isinstance(x, st.SearchStrategy):
        return x
    if isinstance(x, (list, tuple)):
        return st.sampled_from(tuple(x))
    return st.just(x)


@st.composite
def problems(draw, dynamics="single", *, in_class: bool = True, sizes=None, dims=None,
             geometries=None, costs=None, meets: bool | None = True, t_end: float = 5.0,
             dt: float = 1e-3, integrator: str = "euler", moving_start: bool = False,
             offset: bool = True, gain_options: dict | None = None,
             resolve_dt: bool = True) -> SpecCase:
    """A complete problem as a :class:`SpecCase`.

    ``dynamics``, ``sizes``, ``dims``, ``geometries`` accept a value, a list (drawn
    from) or a strategy.  ``costs`` is a function ``(m, N) -> strategy of Costs``
    (default :func:`costs_in_class` / :func:`costs_outside_class` by ``in_class``).
    The swarm starts around x*(0) (plus an offset up to R when ``offset``); double
    integrator agents start at rest unless ``moving_start``.  β follows ``meets``
    (see :func:`gains`); ``dt`` is the largest step, reduced by :func:`resolving_dt`
    for large β unless ``resolve_dt=False``."""
    dyn = draw(_strategy(dynamics, st.sampled_from(("single", "double"))), label="dynamics")
    m = draw(_strategy(dims, dimensions()), label="m")
    N = draw(_strategy(sizes, swarm_sizes()), label="N")
    R, d = draw(_strategy(geometries, swarm_geometries()), label="R, d")
    family = costs or (costs_in_class if in_class else costs_outside_class)
    cst = draw(family(m, N), label="costs")
    g = draw(gains(dyn, cst, R, d, t_end, meets=meets, **(gain_options or {})), label="gains")
    centre = cst.xstar0()
    if offset:
        off = draw(st.tuples(*[st.floats(-R, R).map(lambda v: round(v, 2) + 0.0)] * m),
                   label="offset")
        centre = centre + np.array(off)
    x0 = draw(initial_configurations(N, m, R, d, centre), label="positions")
    if resolve_dt:
        dt = resolving_dt(dyn, g.beta, N, m, d, dt)
    v0 = None
    if dyn == "double" and moving_start:
        v0 = draw(initial_velocities(N, m), label="velocities")
    comments = [f"drawn by verify.testing.strategies.problems: {'in' if cst.in_class else 'outside'} "
                f"the theorems' class of costs",
                f"beta = {g.beta:g} {'meets' if g.meets else 'MISSES'} the certified condition "
                f"(required <= {g.required:.6g} over {g.region})"]
    text = spec_text(dynamics=dyn, costs=cst, R=R, d=d, alpha=g.alpha, beta=g.beta, tau=g.tau,
                     t_end=t_end, dt=dt, positions=x0, velocities=v0, integrator=integrator,
                     x_box=default_x_box(cst, R, d), comments=comments)
    return SpecCase(text, cst, g, (R, d))


def with_positions(case: SpecCase, positions, velocities=None) -> SpecCase:
    """The same controller with other initial states (no recompilation)."""
    if case.costs is None or case.gains is None or case.geometry is None:
        raise ValueError("with_positions needs a case drawn by problems()")
    p = case.problem
    g, (R, d) = case.gains, case.geometry
    text = spec_text(dynamics=p.dynamics, costs=case.costs, R=R, d=d, alpha=g.alpha,
                     beta=g.beta, tau=g.tau, t_end=p.simulation.t_end, dt=p.simulation.dt,
                     positions=positions, velocities=velocities,
                     integrator=p.simulation.integrator, x_box=p.checks.x_box,
                     comments=[ln[2:] for ln in case.text.splitlines() if ln.startswith("# ")])
    return replace(case, text=text)
