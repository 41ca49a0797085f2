"""Hypothesis strategies for tvswarm: random problems the theorems are about.

**Property-testing your own controllers.**  `verify.testing.strategies` builds the problems
of Theorems theoremswarm and theoremswarmdouble from small, composable Hypothesis
strategies: `costs_in_class(m, N)` (∇f_i = σx + g_i(t), g_i made of sinusoids,
decaying exponentials and t/(1+t) terms, all with bounded derivatives, the agent index
i in the shared cost plus per-agent overrides), `costs_outside_class(m, N)`
(non-quadratic, agent-specific Hessians), `dimensions()`, `swarm_sizes()`,
`swarm_geometries()` (R, d), `initial_configurations(N, m, R, d)` (connected for
radius R, collision-free), `initial_velocities(N, m)`, `formations(N, m, R)`
(``[swarm] formation`` reference positions, per-pair d_ij), `formation_problems()`,
`gains(...)` (β from the
certified condition of `verify.theory.gains`, or deliberately below it — the returned
`GainChoice` says which) and `problems()`, which assembles them into a `SpecCase`: a
complete TOML spec, explicit start included, that `tvswarm simulate` runs as is.
Every choice lists its simplest option first, so Hypothesis shrinks towards few
agents, m = 1, constant g_i and an evenly spaced chain (each docstring says which way it
shrinks).  Every strategy checks its arguments where it is called and raises
``hypothesis.errors.InvalidArgument`` naming the bad one (``swarm_sizes(1)``:
``min_size=1 must be >= 2``), never later as a SpecError from a drawn spec.  Only costs, gains, N, R and d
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
from hypothesis import reject

from hypothesis.errors import InvalidArgument

from symbolic.spec import INTEGRATORS, MAX_AGENTS, Problem, dump_spec, parse_spec, problem_from_dict
from verify.sim.initial import check_initial

from ._validation import (check_bool, check_choices, check_dynamics, check_geometry, check_int,
                          check_interval, check_real, check_sequence, check_template, check_type,
                          check_value_list_or_strategy, validated)

from ._costs import (BASES, COEFFICIENTS, COUPLING, SHAPES, SIGMAS, STATE_NAMES,  # noqa: F401
                     Coordinate, Costs, Term, _is_product, _num, signal_text, state_names)
from ._formations import formation_problems, formations  # noqa: F401  (re-exported)


# ---------------------------------------------------------------------------
# small strategies
# ---------------------------------------------------------------------------


def _dimension(v, name):
    check_int(v, name, 1, len(STATE_NAMES))


def _size(v, name):
    check_int(v, name, 2, MAX_AGENTS)


def _pair(v, name):
    if isinstance(v, (str, bytes)) or not isinstance(v, (list, tuple)) or len(v) != 2:
        raise InvalidArgument(f"{name}={v!r} must be a pair (R, d)")
    check_geometry(v[0], v[1], f"{name}[0]", f"{name}[1]")


def _menus(coefs, bases, max_terms=None):
    if max_terms is not None:
        check_int(max_terms, "max_terms", 1)
    check_choices(coefs, "coefs", COEFFICIENTS)
    check_choices(bases, "bases", BASES)


def dimensions(choices: Sequence[int] = (1, 2, 3)) -> st.SearchStrategy[int]:
    """State dimension m, one of ``choices`` (each in 1..3); shrinks towards the first
    choice (m = 1 by default)."""
    check_sequence(choices, "choices", _dimension)
    return st.sampled_from(tuple(choices))


def swarm_sizes(min_size: int = 2, max_size: int = 12) -> st.SearchStrategy[int]:
    """N agents, 2 <= min_size <= N <= max_size (at most the loader's MAX_AGENTS);
    shrinks towards ``min_size``."""
    _size(min_size, "min_size")
    _size(max_size, "max_size")
    check_interval(min_size, max_size, "min_size", "max_size")
    return st.integers(min_size, max_size)


def swarm_geometries(choices: Sequence[tuple[float, float]] = ((3.0, 0.5), (5.0, 0.5), (2.0, 0.8))
                     ) -> st.SearchStrategy[tuple[float, float]]:
    """(R, d): communication radius and desired spacing, 0 < d < R, one of ``choices``;
    shrinks towards the first pair."""
    check_sequence(choices, "choices", _pair)
    return st.sampled_from(tuple((float(R), float(d)) for R, d in choices))


def terms(coefs: Sequence[str] = tuple(COEFFICIENTS), bases: Sequence[str] = tuple(BASES)
          ) -> st.SearchStrategy[Term]:
    """``coef * basis`` from the menus (``coefs`` from COEFFICIENTS, ``bases`` from
    BASES); shrinks towards the first of each (by default the constant ``i``)."""
    _menus(coefs, bases)
    return st.builds(Term, st.sampled_from(tuple(coefs)), st.sampled_from(tuple(bases)))


def signals(max_terms: int = 2, coefs: Sequence[str] = tuple(COEFFICIENTS),
            bases: Sequence[str] = tuple(BASES)) -> st.SearchStrategy[tuple[Term, ...]]:
    """c(t) = a sum of 1..max_terms distinct terms; shrinks towards one term, the
    first of the menus (by default the constant ``i``)."""
    _menus(coefs, bases, max_terms)
    return st.lists(terms(coefs, bases), min_size=1, max_size=max_terms,
                    unique=True).map(tuple)


def _check_costs_in_class(m, N, max_terms, coefs, bases, sigmas, max_overrides):
    _dimension(m, "m")
    _size(N, "N")
    _menus(coefs, bases, max_terms)
    check_choices(sigmas, "sigmas", SIGMAS)
    check_int(max_overrides, "max_overrides", 0)


@validated(_check_costs_in_class)
@st.composite
def costs_in_class(draw, m: int, N: int, *, max_terms: int = 2,
                   coefs: Sequence[str] = tuple(COEFFICIENTS),
                   bases: Sequence[str] = tuple(BASES),
                   sigmas: Sequence[float] = tuple(SIGMAS),
                   max_overrides: int = 1) -> Costs:
    """f_i = σ/2 ‖x − c_i(t)‖²: ∇f_i = σx + g_i(t), g_i = −σc_i (the premise of both
    theorems, one σ for all agents).  c_i from :func:`signals` (agent index i in the
    shared cost) plus up to ``max_overrides`` agents with their own c (``[agent.K]``).
    Shrinks towards the first σ (2), one term of the menus' first entries per
    coordinate (by default c_i = i) and no overrides."""
    sigma = draw(st.sampled_from(tuple(sigmas)))
    shape = SIGMAS[sigma]
    sig = signals(max_terms, coefs, bases)
    base = tuple(Coordinate(shape, draw(sig)) for _ in range(m))
    n_over = draw(st.integers(0, min(max_overrides, N)))
    agents = draw(st.lists(st.integers(1, N), min_size=n_over, max_size=n_over, unique=True))
    overrides = tuple(sorted(
        (a, tuple(Coordinate(shape, draw(sig)) for _ in range(m)))
        for a in agents))
    return Costs(state_names(m), N, base, overrides, False, True, sigma)


def _check_costs_outside_class(m, N, max_terms, coefs, bases, shapes):
    _dimension(m, "m")
    _size(N, "N")
    _menus(coefs, bases, max_terms)
    check_sequence(shapes, "shapes",
                   lambda v, name: check_template(v, name, frozenset({"U", "i"}), "U"))


@validated(_check_costs_outside_class)
@st.composite
def costs_outside_class(draw, m: int, N: int, *, max_terms: int = 1,
                        coefs: Sequence[str] = ("1", "2"),
                        bases: Sequence[str] = tuple(BASES),
                        shapes: Sequence[str] = SHAPES) -> Costs:
    """Non-quadratic, strongly convex costs whose Hessian depends on x and on the
    agent (the theorems' premise ∇f_i = σx + g_i(t) fails); for m >= 2 also a
    coupling term (non-diagonal Hessian).  Centres without the index keep x*(t)
    near the origin.  ``shapes`` are templates in ``{U}`` (and ``{i}``).  Shrinks
    towards the first shape, the menus' first term (by default c = 1) and no coupling."""
    sig = signals(max_terms, coefs, bases)
    base = tuple(Coordinate(draw(st.sampled_from(tuple(shapes))),
                            draw(sig)) for _ in range(m))
    coupling = m >= 2 and draw(st.booleans())
    return Costs(state_names(m), N, base, (), coupling, False, None)


def _check_configurations(N, m, R, d, center, min_sep, max_edge, decimals):
    _size(N, "N")
    check_int(m, "m", 1)
    check_geometry(R, d)
    if center is not None:
        c = check_sequence(list(center) if isinstance(center, np.ndarray) else center, "center",
                           lambda v, name: check_real(v, name))
        if len(c) != m:
            raise InvalidArgument(f"center={center!r} must have m={m} coordinates")
    if min_sep is not None:
        check_real(min_sep, "min_sep", lo=0, exclude_lo=True)
    check_real(max_edge, "max_edge", lo=d / R, hi=1.0)
    check_int(decimals, "decimals", 0, 15)


@validated(_check_configurations)
@st.composite
def initial_configurations(draw, N: int, m: int, R: float, d: float,
                           center: Sequence[float] | None = None, *,
                           min_sep: float | None = None, max_edge: float = 0.9,
                           decimals: int = 4) -> tuple[tuple[float, ...], ...]:
    """N positions in R^m, connected for radius R and collision-free.

    Grown as a tree: agent k is placed at distance r in [d, max_edge R] from an
    earlier agent (shrinks to the previous one, along +x, at Hypothesis' simplest r
    in the range: an integer if there is one, e.g. r = 1 for R = 3, d = 0.5, else a
    short fraction; a chain).  Rejected: pairs closer than ``min_sep`` (default d/2, so
    the start is well inside Definition defswarm's collision-free region) and pairs
    in [max_edge R, R), initial edges so close to the barrier at R that an explicit
    step would overshoot it (V' ~ 1/(R - r)^2).  The configuration is translated so
    that its centroid is ``center`` (default the origin), rounded to ``decimals``,
    and validated with :func:`verify.sim.initial.check_initial`.  Needs 0 < d < R and
    d/R <= max_edge <= 1.  Shrinks towards that chain."""
    min_sep = d / 2 if min_sep is None else min_sep
    lo, hi = d, max_edge * R
    pts = [np.zeros(m)]
    angle = st.floats(0.0, 2 * math.pi, exclude_max=True)
    for k in range(1, N):
        for _attempt in range(8):
            back = draw(st.integers(1, k))
            r = draw(st.floats(lo, hi))
            if m == 1:
                u = np.array([-1.0 if draw(st.booleans()) else 1.0])
            elif m == 2:
                a = draw(angle)
                u = np.array([math.cos(a), math.sin(a)])
            else:
                a, b = draw(angle), draw(st.floats(-math.pi / 2, math.pi / 2))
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
    """v_i(0) in [-scale, scale]^m (double integrator), rounded to ``decimals``;
    shrinks towards rest (every component 0)."""
    check_int(N, "N", 1, MAX_AGENTS)
    check_int(m, "m", 1)
    check_real(scale, "scale", lo=0)
    check_int(decimals, "decimals", 0, 15)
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
    """A complete TOML spec (the format of docs/reference/spec.md), written by
    :func:`symbolic.spec.dump_spec` from the validated Problem: a bad part is a
    SpecError naming its key here, and every string is escaped for TOML."""
    return dump_spec(spec_problem(dynamics=dynamics, costs=costs, R=R, d=d, alpha=alpha,
                                  beta=beta, tau=tau, t_end=t_end, dt=dt, positions=positions,
                                  velocities=velocities, integrator=integrator, x_box=x_box,
                                  name=name, shift=shift, cost_texts=cost_texts, seed=seed),
                     comments=comments)


def spec_problem(*, dynamics: str, costs: Costs, R: float, d: float, alpha: float, beta: float,
                 tau: float | None, t_end: float, dt: float | None = None,
                 positions: Sequence[Sequence[float]] | None = None,
                 velocities: Sequence[Sequence[float]] | None = None,
                 integrator: str = "euler", x_box: float | None = None, name: str = "swarm",
                 shift: Sequence[float] | None = None,
                 cost_texts: tuple[str, dict[int, str]] | None = None, seed: int = 0) -> Problem:
    """The validated :class:`Problem` that :func:`spec_text` writes (``velocities`` are
    dropped for the single integrator; omitted options take the loader's defaults)."""
    base, over = cost_texts if cost_texts is not None else costs.spec_costs(shift)
    gains = {"alpha": float(alpha), "beta": float(beta)}
    if dynamics == "single":
        gains["tau"] = float(tau)
    sim: dict = {"t_end": float(t_end), "seed": seed, "integrator": integrator}
    if dt is not None:
        sim["dt"] = float(dt)
    if positions is not None:
        sim["positions"] = [[float(v) for v in row] for row in positions]
    if velocities is not None and dynamics == "double":
        sim["velocities"] = [[float(v) for v in row] for row in velocities]
    data = {"name": name, "dynamics": dynamics, "agents": costs.N, "state": list(costs.state),
            "cost": base, "gains": gains, "swarm": {"radius": float(R), "spacing": float(d)},
            "simulation": sim}
    if over:
        data["agent"] = {str(k): {"cost": text} for k, text in over.items()}
    if x_box is not None:
        data["checks"] = {"x_box": float(x_box)}
    return problem_from_dict(data)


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

    data = {"name": "req", "dynamics": dynamics, "agents": N, "state": list(state),
            "cost": cost_base, "gains": {"alpha": 1.0, "beta": 1.0},
            "swarm": {"radius": R, "spacing": d}, "simulation": {"t_end": t_end},
            "checks": {"x_box": x_box}}
    if tau:
        data["gains"]["tau"] = tau
    if cost_over:
        data["agent"] = {str(agent): {"cost": text} for agent, text in cost_over}
    problem = problem_from_dict(data)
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


def _reals(v, name, **bounds):
    check_sequence(v, name, lambda x, where: check_real(x, where, **bounds))


def _check_gain_menus(dynamics, alphas=None, taus=(1.0,), margins=(2.0,), shortfalls=(0.5,)):
    if alphas is not None:
        _reals(alphas, "alphas", lo=0, exclude_lo=dynamics == "double")
    _reals(taus, "taus", lo=0, exclude_lo=True)
    _reals(margins, "margins", lo=1)
    _reals(shortfalls, "shortfalls", lo=0, hi=1, exclude_lo=True, exclude_hi=True)


def _check_gains(dynamics, costs, R, d, t_end, meets, alphas, taus, margins, shortfalls):
    check_dynamics(dynamics)
    check_type(Costs, costs, "costs")
    check_geometry(R, d)
    check_real(t_end, "t_end", lo=0, exclude_lo=True)
    check_bool(meets, "meets", optional=True)
    _check_gain_menus(dynamics, alphas, taus, margins, shortfalls)


@validated(_check_gains)
@st.composite
def gains(draw, dynamics: str, costs: Costs, R: float, d: float, t_end: float, *,
          meets: bool | None = True, alphas: Sequence[float] | None = None,
          taus: Sequence[float] = (1.0, 2.0, 0.5),
          margins: Sequence[float] = (1.25, 2.0),
          shortfalls: Sequence[float] = (0.5, 0.1)) -> GainChoice:
    """α, τ from small menus; β = (margin or shortfall) × the certified requirement,
    rounded up to 3 significant digits.  ``meets=None`` draws either.  Margins must be
    >= 1 and shortfalls in (0, 1), so ``meets`` is what the choice says; α >= 0 (> 0 for
    the double integrator).  Shrinks towards the first α, τ and factor of each menu
    (α = 1, τ = 1, margin 1.25 or shortfall 0.5) and, with ``meets=None``, to a β that
    misses the condition (``st.booleans()`` shrinks to False)."""
    if alphas is None:
        alphas = (1.0, 0.0, 2.0) if dynamics == "single" else (1.0, 2.0, 10.0)
    alpha = draw(st.sampled_from(tuple(alphas)))
    tau = draw(st.sampled_from(tuple(taus))) if dynamics == "single" else None
    required, region = required_beta(dynamics, costs, R, d, tau, t_end)
    if not math.isfinite(required):
        reject()     # no finite certified bound over the region (e.g. phi_double of
        #              exponential costs over a box): the draw cannot meet the condition
    if meets is None:
        meets = draw(st.booleans())
    factor = draw(st.sampled_from(tuple(margins if meets else shortfalls)))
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


GAIN_OPTIONS = frozenset({"alphas", "taus", "margins", "shortfalls"})


def _check_problems(dynamics, in_class, sizes, dims, geometries, costs, meets, t_end, dt,
                    integrator, moving_start, offset, gain_options, resolve_dt):
    check_value_list_or_strategy(dynamics, "dynamics", check_dynamics)
    check_value_list_or_strategy(sizes, "sizes", _size)
    check_value_list_or_strategy(dims, "dims", _dimension)
    check_value_list_or_strategy(geometries, "geometries", _pair)
    if costs is not None and not callable(costs):
        raise InvalidArgument(f"costs={costs!r} must be a function (m, N) -> strategy of Costs")
    for flag, name in ((in_class, "in_class"), (moving_start, "moving_start"),
                       (offset, "offset"), (resolve_dt, "resolve_dt")):
        check_bool(flag, name)
    check_bool(meets, "meets", optional=True)
    check_real(t_end, "t_end", lo=0, exclude_lo=True)
    check_real(dt, "dt", lo=0, exclude_lo=True)
    if dt > t_end:
        raise InvalidArgument(f"Cannot have dt={dt!r} > t_end={t_end!r}")
    if integrator not in INTEGRATORS:
        raise InvalidArgument(f"integrator={integrator!r} is not one of {', '.join(INTEGRATORS)}")
    if gain_options is not None:
        check_type(dict, gain_options, "gain_options")
        unknown = set(gain_options) - GAIN_OPTIONS
        if unknown:
            raise InvalidArgument(f"gain_options has unknown keys {sorted(unknown)} (allowed: "
                                  f"{', '.join(sorted(GAIN_OPTIONS))})")
        fixed = dynamics if isinstance(dynamics, str) else "single"
        _check_gain_menus(fixed, **gain_options)


@validated(_check_problems)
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
    for large β unless ``resolve_dt=False``.  Shrinks towards the first option of each
    (by default the single integrator, N = 2, m = 1, R = 3, d = 0.5), the simplest
    costs (see the cost strategies), no offset, a chain start and rest."""
    dyn = draw(_strategy(dynamics, st.sampled_from(("single", "double"))))
    m = draw(_strategy(dims, dimensions()))
    N = draw(_strategy(sizes, swarm_sizes()))
    R, d = draw(_strategy(geometries, swarm_geometries()))
    family = costs or (costs_in_class if in_class else costs_outside_class)
    cst = draw(family(m, N))
    g = draw(gains(dyn, cst, R, d, t_end, meets=meets, **(gain_options or {})))
    centre = cst.xstar0()
    if offset:
        off = draw(st.tuples(*[st.floats(-R, R).map(lambda v: round(v, 2) + 0.0)] * m))
        centre = centre + np.array(off)
    x0 = draw(initial_configurations(N, m, R, d, centre))
    if resolve_dt:
        dt = resolving_dt(dyn, g.beta, N, m, d, dt)
    v0 = None
    if dyn == "double" and moving_start:
        v0 = draw(initial_velocities(N, m))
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
