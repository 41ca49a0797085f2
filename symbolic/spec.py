"""Spec loading and writing: TOML <-> validated, frozen :class:`Problem`.

Every error is a :class:`SpecError` whose message starts with the dotted key that
is wrong (``gains.beta: must be > 0``), so a user can find it in their file.
:func:`dump_spec` is the one writer: ``parse_spec(dump_spec(p)) == p``.
"""

from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from .expr import FUNCTIONS, CONSTANTS, ExprError, Parsed, derivative_size, parse
from .law import Law, LawError, parse_law_table
from .parameters import parameters_toml, parse_parameters, warn_unused
from .schema import default, keys
from .spacing import SpacingError, parse_spacing, spacing_toml

C_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary".split()
)
MAX_AGENTS = 100_000
MAX_DIM = 64
TIME, INDEX = "t", "i"
POTENTIAL_NAMES = ("r", "d", "R")
INTEGRATORS = ("euler", "implicit-sgn", "implicit-sgn-coupled")
# Static bound on the work of ``symbolic.derive.derive`` (units: estimated expression
# nodes of the 2nd and 3rd derivatives, see :func:`symbolic.expr.derivative_size`, plus
# 4 m^3 for the m^3 entries of dH/dt).  About 20 us of SymPy time per unit on a 2-core
# machine: the limit keeps every accepted spec's derivation under about a minute.
MAX_DERIVE_WORK = 2_000_000
# an agent whose cost uses the index i is instantiated from its template one by one
# (substituting i in every term): measured at about 3 units per unit of the template's
# work plus a fixed 300 per agent (1000 agents of a paper-like cost take about 13 s)
INSTANTIATE_WORK = 3
INSTANTIATE_BASE = 300


class SpecError(ValueError):
    """A spec that cannot be used; the message names the key."""

    def __init__(self, key: str, message: str):
        self.key = key
        shown = key if key.isprintable() else key.encode("unicode_escape").decode("ascii")
        super().__init__(f"{shown}: {message}" if key else message)   # one line, always


@dataclass(frozen=True)
class Gains:
    alpha: float
    beta: float
    tau: float | None  # single integrator only


@dataclass(frozen=True)
class Potential:
    """``kind == "barrier"``: the default of docs/design.md.  ``kind == "user"``: V(r) for
    initial pairs and for other pairs (0 < r < R) as parsed expressions in r, d, R."""

    kind: str
    initial: Parsed | None = None
    other: Parsed | None = None


@dataclass(frozen=True)
class Swarm:
    """Radius R and desired spacings d_ij of Definition defswarm.

    ``d`` is the scalar ``[swarm] spacing``.  ``pairs`` (when not None) is the full
    symmetric N x N table of d_ij (diagonal 0), from a ``spacing`` table or from
    ``formation`` reference positions (``formation`` keeps those, d_ij = |c_i - c_j|);
    then ``d`` is the smallest off-diagonal d_ij (the scale of the minimum separation
    and of the tolerances).  Use :meth:`spacing_matrix` (or :meth:`d_ij`) wherever a
    pair's spacing is needed; :func:`symbolic.spacing.parse_spacing` reads them."""

    R: float
    d: float
    potential: Potential
    pairs: tuple[tuple[float, ...], ...] | None = None
    formation: tuple[tuple[float, ...], ...] | None = None

    @cached_property
    def uniform(self) -> bool:
        """Every pair has the same spacing ``d`` (a scalar, or a table of equal d_ij)."""
        return self.pairs is None or all(v == self.d for k, row in enumerate(self.pairs)
                                         for j, v in enumerate(row) if j != k)

    def d_ij(self, i: int, j: int) -> float:
        """Desired spacing of the pair (i, j), 1-based agent indices, i != j."""
        return self.d if self.pairs is None else self.pairs[i - 1][j - 1]

    def pair_spacings(self, ii, jj) -> tuple[float, ...]:
        """d_ij of the pairs (ii[k], jj[k]), 0-based agent indices (linear in the pairs,
        where :meth:`spacing_matrix` is N x N)."""
        if self.pairs is None:
            return (float(self.d),) * len(ii)
        return tuple(self.pairs[a][b] for a, b in zip(ii, jj))

    def spacing_matrix(self, N: int) -> tuple[tuple[float, ...], ...]:
        """The N x N table of d_ij (diagonal 0), also for a scalar spacing."""
        if self.pairs is not None:
            return self.pairs
        return tuple(tuple(0.0 if a == b else self.d for b in range(N)) for a in range(N))


@dataclass(frozen=True)
class Parameter:
    """A named cost constant of the ``[parameters]`` table: a symbol in the derivation,
    a run-time input (a field of ``NAME_params``) in the generated C.

    ``value`` is a float (scalar) or a tuple of N floats (per agent: in agent i's cost
    the name means its i-th entry).  ``min``/``max`` (None: not declared) bound the
    values the checks and the gain certification must cover."""

    name: str
    value: float | tuple[float, ...]
    min: float | None = None
    max: float | None = None

    @property
    def per_agent(self) -> bool:
        return isinstance(self.value, tuple)


@dataclass(frozen=True)
class Simulation:
    t_end: float
    dt: float
    seed: int
    initial_box: float
    positions: tuple[tuple[float, ...], ...] | None
    velocities: tuple[tuple[float, ...], ...] | None
    integrator: str
    record_every: int


@dataclass(frozen=True)
class Checks:
    """Region over which assumptions are checked: |x_k| <= x_box, t in [0, t_end]."""

    x_box: float


@dataclass(frozen=True)
class Problem:
    name: str
    dynamics: str  # "single" | "double"
    N: int
    state: tuple[str, ...]
    costs: tuple[Parsed, ...]  # costs[i-1] is f_i, may use x names, t and i
    gains: Gains
    swarm: Swarm
    simulation: Simulation
    checks: Checks
    source: str = field(default="", compare=False)
    law: Law = field(default_factory=Law)  # the [law] table (symbolic.law); default: the paper's
    parameters: tuple[Parameter, ...] = ()  # the [parameters] table, in spec order

    @property
    def m(self) -> int:
        return len(self.state)

    @property
    def kernel_dynamics(self) -> str:
        """The dynamics whose phi_i and control layer the law runs (``"double"`` for law
        ``extension`` on a single integrator: Eq. uswarm on the internal velocity)."""
        return self.law.kernel_dynamics(self.dynamics)

    @property
    def velocity(self) -> tuple[str, ...]:
        """Names of the velocity coordinates (double integrator): ``v_<state>``."""
        return tuple(f"v_{s}" for s in self.state)


# ---------------------------------------------------------------------------
# small typed readers
# ---------------------------------------------------------------------------


def _check_keys(table: dict, allowed: set[str], prefix: str) -> None:
    """Unknown keys are errors naming the closest allowed key, e.g. ``gains.alpah:
    unknown key; did you mean alpha? (allowed: alpha, beta, tau)``."""
    import difflib
    for k in table:
        if k not in allowed:
            where = f"{prefix}.{k}" if prefix else k
            close = difflib.get_close_matches(str(k), sorted(allowed), n=1, cutoff=0.6)
            if not close:   # case slips (Alpha) and long keys cut short (record)
                close = [a for a in sorted(allowed) if a.lower() == str(k).lower()
                         or (len(str(k)) >= 3 and a.startswith(str(k)))][:1]
            hint = f"; did you mean {close[0]}?" if close else ""
            raise SpecError(where, f"unknown key{hint} (allowed: {', '.join(sorted(allowed))})")


def _number(table: dict, key: str, prefix: str, default: Any = ..., *, positive=False,
            nonneg=False) -> float:
    full = f"{prefix}.{key}" if prefix else key
    if key not in table:
        if default is ...:
            raise SpecError(full, "missing")
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise SpecError(full, f"must be a number, got {type(v).__name__}")
    v = float(v)
    if not math.isfinite(v):
        raise SpecError(full, "must be finite")
    if positive and v <= 0:
        raise SpecError(full, f"must be > 0, got {v:g}")
    if nonneg and v < 0:
        raise SpecError(full, f"must be >= 0, got {v:g}")
    return v


def _integer(table: dict, key: str, prefix: str, default: Any = ...) -> int:
    full = f"{prefix}.{key}" if prefix else key
    if key not in table:
        if default is ...:
            raise SpecError(full, "missing")
        return default
    v = table[key]
    if isinstance(v, bool) or not isinstance(v, int):
        raise SpecError(full, f"must be an integer, got {type(v).__name__}")
    return v


def _string(table: dict, key: str, prefix: str, default: Any = ...) -> str:
    full = f"{prefix}.{key}" if prefix else key
    if key not in table:
        if default is ...:
            raise SpecError(full, "missing")
        return default
    v = table[key]
    if not isinstance(v, str):
        raise SpecError(full, f"must be a string, got {type(v).__name__}")
    return v


def _table(table: dict, key: str, prefix: str = "") -> dict:
    full = f"{prefix}.{key}" if prefix else key
    v = table.get(key, {})
    if not isinstance(v, dict):
        raise SpecError(full, f"must be a table, got {type(v).__name__}")
    return v


def _expression(source: str, key: str, names: set[str]) -> Parsed:
    try:
        return parse(source, frozenset(names))
    except ExprError as exc:
        raise SpecError(key, str(exc)) from None


def _matrix(value: Any, key: str, rows: int, cols: int) -> tuple[tuple[float, ...], ...]:
    if not isinstance(value, list) or len(value) != rows:
        raise SpecError(key, f"must be a list of {rows} rows of {cols} numbers")
    out = []
    for r, row in enumerate(value):
        if not isinstance(row, list) or len(row) != cols:
            raise SpecError(f"{key}[{r}]", f"must be a list of {cols} numbers")
        vals = []
        for c, x in enumerate(row):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise SpecError(f"{key}[{r}][{c}]", "must be a finite number")
            vals.append(float(x))
        out.append(tuple(vals))
    return tuple(out)


# ---------------------------------------------------------------------------
# the loader
# ---------------------------------------------------------------------------

TOP_KEYS = set(keys(""))     # every table's keys: symbolic.schema


def load_spec(path: str | Path) -> Problem:
    """Read and validate a TOML spec file."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise SpecError("", f"spec file not found: {p}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SpecError("", f"cannot read spec {p}: {exc}") from None
    return parse_spec(text)


def parse_spec(text: str) -> Problem:
    """Validate spec TOML text into a :class:`Problem`."""
    if len(text) > 1_000_000:
        raise SpecError("", "spec larger than 1 MB")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SpecError("", f"invalid TOML: {exc}") from None
    except RecursionError:
        raise SpecError("", "invalid TOML: nested too deeply") from None
    except ValueError as exc:  # e.g. an integer of more than 4300 digits (int() limit)
        raise SpecError("", f"invalid TOML: {exc}") from None
    return problem_from_dict(data, source=text)


def _too_complex(work: int) -> str:
    return (f"too complex to differentiate: its derivatives up to order 3 would have about "
            f"{float(work):.2g} terms (limit {float(MAX_DERIVE_WORK):.2g}); simplify the "
            f"expression (fewer nested functions or multiplied factors)")


def _template_work(parsed: Parsed, m: int, variables: set[str] | frozenset[str]) -> int:
    """Estimated derivation work of one cost template (units of MAX_DERIVE_WORK)."""
    z = derivative_size(parsed.tree, variables)
    return z[2] + z[3] + 4 * m ** 3


def _check_derive_work(costs: list[Parsed], m: int, N: int, variables: set[str]) -> None:
    """SpecError if deriving the costs would exceed MAX_DERIVE_WORK (see there)."""
    total, per_template = 0.0, {}
    users: dict[int, list[int]] = {}
    for i, parsed in enumerate(costs, start=1):
        users.setdefault(id(parsed), []).append(i)
        if id(parsed) in per_template:
            continue
        work = _template_work(parsed, m, variables)
        key = "cost" if i == 1 or parsed is costs[0] else f"agent.{i}.cost"
        if work > MAX_DERIVE_WORK:
            raise SpecError(key, _too_complex(work))
        per_template[id(parsed)] = (parsed, work)
    for key_id, (parsed, work) in per_template.items():
        total += work
        if INDEX in parsed.names:
            total += (INSTANTIATE_WORK * work + INSTANTIATE_BASE) * len(users[key_id])
    if total > MAX_DERIVE_WORK:
        n_i = sum(len(users[k]) for k, (p, _) in per_template.items() if INDEX in p.names)
        why = (f"{n_i} agents whose cost uses the agent index i are derived one by one"
               if n_i else f"{len(per_template)} different costs are derived one by one")
        raise SpecError("agents", f"derivation too large: {why} (about {total:.2g} units of "
                                  f"work, limit {float(MAX_DERIVE_WORK):.2g}); use fewer agents, "
                                  f"fewer different costs or simpler ones")


def default_record_every(t_end: float, dt: float) -> int:
    """``simulation.record_every = 0`` (the default): about 2000 records per run."""
    return max(1, int(round(t_end / dt / 2000)))


def problem_from_dict(data: dict, source: str = "") -> Problem:
    """Validate a spec given as the dict ``tomllib`` would read (the same checks and
    messages as :func:`parse_spec`)."""
    _check_keys(data, TOP_KEYS, "")
    name = _string(data, "name", "")
    if not C_IDENT.match(name) or name in C_KEYWORDS or len(name) > 48:
        raise SpecError("name", f"must be a C identifier [A-Za-z_][A-Za-z0-9_]* (at most 48 "
                                f"characters, not a C keyword), got {name!r}")
    dynamics = _string(data, "dynamics", "")
    if dynamics not in ("single", "double"):
        raise SpecError("dynamics", f"must be \"single\" or \"double\", got {dynamics!r}")
    N = _integer(data, "agents", "")
    if N < 2:
        raise SpecError("agents", f"need at least 2 agents, got {N}")
    if N > MAX_AGENTS:
        raise SpecError("agents", f"at most {MAX_AGENTS} agents, got {N}")

    state = data.get("state")
    if not isinstance(state, list) or not state or not all(isinstance(s, str) for s in state):
        raise SpecError("state", "must be a non-empty list of coordinate names")
    if len(state) > MAX_DIM:
        raise SpecError("state", f"at most {MAX_DIM} coordinates, got {len(state)}")
    seen: set[str] = set()
    for k, s in enumerate(state):
        key = f"state[{k}]"
        if not C_IDENT.match(s) or len(s) > 32:
            raise SpecError(key, f"must be an identifier, got {s!r}")
        if s in (TIME, INDEX) or s in FUNCTIONS or s in CONSTANTS or s in POTENTIAL_NAMES:
            raise SpecError(key, f"{s!r} clashes with a reserved name (t, i, r, d, R, pi or a function)")
        if s in C_KEYWORDS:
            raise SpecError(key, f"{s!r} is a C keyword")
        if s in seen:
            raise SpecError(key, f"duplicate coordinate name {s!r}")
        if s.startswith("v_") and s[2:] in state:
            raise SpecError(key, f"{s!r} clashes with the velocity name of coordinate {s[2:]!r}")
        seen.add(s)
    state_t = tuple(state)
    parameters = parse_parameters(data.get("parameters", {}), state_t, N)
    names = set(state_t) | {TIME, INDEX} | {p.name for p in parameters}

    base = _expression(_string(data, "cost", ""), "cost", names)
    costs = [base] * N
    agents = _table(data, "agent")
    for k, sub in agents.items():
        key = f"agent.{k}"
        if not k.isdigit() or not 1 <= int(k) <= N:
            raise SpecError(key, f"agent index must be an integer 1..{N}")
        if not isinstance(sub, dict):
            raise SpecError(key, "must be a table with a cost")
        _check_keys(sub, set(keys("agent.K")), key)
        costs[int(k) - 1] = _expression(_string(sub, "cost", key), f"{key}.cost", names)

    _check_derive_work(costs, len(state_t), N, names - {INDEX} - {p.name for p in parameters})
    warn_unused(parameters, costs)

    g = _table(data, "gains")
    _check_keys(g, set(keys("gains")), "gains")
    alpha = _number(g, "alpha", "gains", nonneg=True)
    if dynamics == "double" and alpha <= 0:
        raise SpecError("gains.alpha", "must be > 0 for the double integrator (Eq. uswarm)")
    beta = _number(g, "beta", "gains", positive=True)
    if dynamics == "single":
        tau = _number(g, "tau", "gains", positive=True)
    else:
        if "tau" in g:
            raise SpecError("gains.tau", "only used by the single integrator")
        tau = None
    gains = Gains(alpha, beta, tau)

    sw = _table(data, "swarm")
    _check_keys(sw, set(keys("swarm")), "swarm")
    R = _number(sw, "radius", "swarm", positive=True)
    try:   # a scalar, an N x N table or formation positions (symbolic.spacing)
        d, pairs, formation = parse_spacing(sw, N, len(state_t), R)
    except SpacingError as exc:
        raise SpecError(exc.key, exc.message) from None
    pot = sw.get("potential", default("swarm", "potential"))
    if isinstance(pot, str):
        if pot != "barrier":
            raise SpecError("swarm.potential", f"must be \"barrier\" or a table with initial and "
                                               f"other, got {pot!r}")
        potential = Potential("barrier")
    elif isinstance(pot, dict):
        _check_keys(pot, set(keys("swarm.potential")), "swarm.potential")
        pn = set(POTENTIAL_NAMES)
        potential = Potential(
            "user",
            _expression(_string(pot, "initial", "swarm.potential"), "swarm.potential.initial", pn),
            _expression(_string(pot, "other", "swarm.potential"), "swarm.potential.other", pn),
        )
        for which, parsed in (("initial", potential.initial), ("other", potential.other)):
            z = derivative_size(parsed.tree, {"r"})
            if z[2] + z[3] > MAX_DERIVE_WORK:
                raise SpecError(f"swarm.potential.{which}", _too_complex(z[2] + z[3]))
    else:
        raise SpecError("swarm.potential", "must be a string or a table")
    swarm = Swarm(R, d, potential, pairs, formation)

    si = _table(data, "simulation")
    _check_keys(si, set(keys("simulation")), "simulation")
    t_end = _number(si, "t_end", "simulation", default("simulation", "t_end"), positive=True)
    dt = _number(si, "dt", "simulation", default("simulation", "dt"), positive=True)
    if dt > t_end:
        raise SpecError("simulation.dt", f"larger than simulation.t_end ({dt:g} > {t_end:g})")
    if t_end / dt > 1e9:
        raise SpecError("simulation.dt", "more than 1e9 steps")
    seed = _integer(si, "seed", "simulation", default("simulation", "seed"))
    if not 0 <= seed < 2**63:
        raise SpecError("simulation.seed", "must be in 0 .. 2**63-1")
    box = _number(si, "initial_box", "simulation", default("simulation", "initial_box"),
                  positive=True)
    positions = None
    if "positions" in si:
        positions = _matrix(si["positions"], "simulation.positions", N, len(state_t))
    velocities = None
    if "velocities" in si:
        if dynamics == "single":
            raise SpecError("simulation.velocities", "only used by the double integrator")
        velocities = _matrix(si["velocities"], "simulation.velocities", N, len(state_t))
    integrator = _string(si, "integrator", "simulation", default("simulation", "integrator"))
    if integrator not in INTEGRATORS:
        raise SpecError("simulation.integrator", f"must be one of {', '.join(INTEGRATORS)}")
    record_every = _integer(si, "record_every", "simulation",
                            default("simulation", "record_every"))
    if record_every < 0:
        raise SpecError("simulation.record_every", "must be >= 0 (0 = about 2000 records)")
    if record_every == 0:
        record_every = default_record_every(t_end, dt)
    simulation = Simulation(t_end, dt, seed, box, positions, velocities, integrator, record_every)

    ch = _table(data, "checks")
    _check_keys(ch, set(keys("checks")), "checks")
    checks = Checks(_number(ch, "x_box", "checks", default("checks", "x_box"), positive=True))

    law = _law(data, dynamics, gains, integrator)
    return Problem(name, dynamics, N, state_t, tuple(costs), gains, swarm, simulation, checks,
                   source, law, parameters)


def _law(data: dict, dynamics: str, gains: Gains, integrator: str) -> Law:
    """The ``[law]`` table (symbolic.law); the checks that need the rest of the spec.
    (``weighted`` on a cost whose Hessian is not constant is refused by
    :func:`symbolic.derive.derive`, which has the Hessian.)"""
    try:
        law = parse_law_table(_table(data, "law"), dynamics)
    except LawError as exc:
        raise SpecError(exc.key, str(exc).split(": ", 1)[1]) from None
    if law.program(dynamics).internal_velocity and gains.alpha <= 0:
        raise SpecError("gains.alpha", f"must be > 0 for law {law.label} (its internal "
                                       "velocity runs Eq. uswarm)")
    if not law.is_default and integrator != "euler":
        raise SpecError("simulation.integrator", f"the implicit sign integrators discretise the "
                                                 f"paper's sgn only; law {law.label!r} needs "
                                                 f"\"euler\"")
    return law


# ---------------------------------------------------------------------------
# the writer
# ---------------------------------------------------------------------------

_TOML_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n",
                 "\f": "\\f", "\r": "\\r"}


def toml_string(s: str) -> str:
    """``s`` as a TOML basic string that reads back as exactly ``s``.  The output is
    printable ASCII: quotes, backslashes and control characters get TOML's short
    escapes or ``\\u00XX``, other non-ASCII characters ``\\uXXXX``/``\\UXXXXXXXX``.  A lone
    surrogate is not a Unicode scalar value, so no TOML string can hold it: ValueError."""
    if not isinstance(s, str):
        raise TypeError(f"expected a string, got {type(s).__name__}")
    out = ['"']
    for ch in s:
        o = ord(ch)
        if ch in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[ch])
        elif 0x20 <= o < 0x7F:
            out.append(ch)
        elif 0xD800 <= o <= 0xDFFF:
            raise ValueError(f"lone surrogate U+{o:04X} cannot be written to TOML")
        elif o <= 0xFFFF:
            out.append(f"\\u{o:04X}")
        else:
            out.append(f"\\U{o:08X}")
    out.append('"')
    return "".join(out)


def toml_float(v: float, key: str = "") -> str:
    """A finite number as a TOML float that reads back exactly (``repr`` round-trips
    every double and is valid TOML float syntax: ``0.1``, ``-0.0``, ``1e-300``, ``1e+16``)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise TypeError(f"{key}: expected a number, got {type(v).__name__}")
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"{key}: cannot write the non-finite number {v!r} (specs are finite)")
    return repr(v)


def toml_int(v: int, key: str = "") -> str:
    if isinstance(v, bool) or not isinstance(v, int):
        raise TypeError(f"{key}: expected an integer, got {type(v).__name__}")
    return str(v)


def _comment_lines(comments) -> list[str]:
    if isinstance(comments, str):
        comments = (comments,)
    out = []
    for k, c in enumerate(comments):
        if not isinstance(c, str):
            raise TypeError(f"comments[{k}]: expected a string, got {type(c).__name__}")
        for line in c.splitlines() or [""]:
            for ch in line:
                o = ord(ch)
                if (o < 0x20 and ch != "\t") or o == 0x7F or 0xD800 <= o <= 0xDFFF:
                    raise ValueError(f"comments[{k}]: character U+{o:04X} is not allowed in a "
                                     f"TOML comment")
            out.append(("# " + line).rstrip())
    return out


def _split_costs(p: Problem) -> tuple[Parsed, list[tuple[int, Parsed]]]:
    """(shared ``cost``, [(agent, override)]).  The shared cost is the one whose sharing
    saves the most derivation work (the loader derives each override on its own, see
    :func:`_check_derive_work`), so the written spec is never costlier to load than the
    Problem's own; ties go to the most common cost, then to the lowest agent."""
    if len(p.costs) != p.N:
        raise ValueError(f"costs: {len(p.costs)} costs for {p.N} agents")
    groups: dict[Parsed, list[int]] = {}
    for i, parsed in enumerate(p.costs, start=1):
        if not isinstance(parsed, Parsed):
            raise TypeError(f"costs[{i - 1}]: expected a Parsed expression, got "
                            f"{type(parsed).__name__}")
        groups.setdefault(parsed, []).append(i)
    if len(groups) == 1:
        base = p.costs[0]
    else:
        variables = set(p.state) | {TIME}
        order = {parsed: k for k, parsed in enumerate(groups)}
        base = max(groups, key=lambda q: ((len(groups[q]) - 1) * _template_work(q, p.m, variables),
                                          len(groups[q]), -order[q]))
    overrides = [(i, q) for i, q in enumerate(p.costs, start=1) if q != base]
    return base, overrides


def _matrix_toml(rows, key: str) -> list[str]:
    out = [f"{key} = ["]
    for r, row in enumerate(rows):
        out.append("    [" + ", ".join(toml_float(v, f"simulation.{key}[{r}]") for v in row) + "],")
    return out + ["]"]


def dump_spec(problem: Problem, *, comments=()) -> str:
    """The TOML text of ``problem``: ``parse_spec(dump_spec(p)) == p`` for every Problem
    the loader produces.

    Every key is written, defaults included (``record_every`` as the loader resolved
    it), in a fixed order, so the output is deterministic.  Costs and potentials are
    written as their source text (a :class:`~symbolic.expr.Parsed` keeps it, and the
    parse of that text is the tree), as TOML basic strings with every special character
    escaped; numbers as ``repr`` (exact).  Agents whose cost differs from the shared
    ``cost`` get an ``[agent.K]`` table.  ``comments`` (strings, may span lines) are
    written first as ``#`` lines."""
    if not isinstance(problem, Problem):
        raise TypeError(f"dump_spec needs a Problem, got {type(problem).__name__}")
    p = problem
    base, overrides = _split_costs(p)
    lines = _comment_lines(comments)
    lines += [f"name = {toml_string(p.name)}", f"dynamics = {toml_string(p.dynamics)}",
              f"agents = {toml_int(p.N, 'agents')}",
              "state = [" + ", ".join(toml_string(s) for s in p.state) + "]",
              f"cost = {toml_string(base.source)}"]
    for i, parsed in overrides:
        lines += ["", f"[agent.{i}]", f"cost = {toml_string(parsed.source)}"]
    g = p.gains
    lines += ["", "[gains]", f"alpha = {toml_float(g.alpha, 'gains.alpha')}",
              f"beta = {toml_float(g.beta, 'gains.beta')}"]
    if g.tau is not None:
        lines.append(f"tau = {toml_float(g.tau, 'gains.tau')}")
    sw = p.swarm
    lines += ["", "[swarm]", f"radius = {toml_float(sw.R, 'swarm.radius')}"]
    lines += spacing_toml(sw, toml_float)
    pot = sw.potential
    if pot.kind == "barrier":
        lines.append('potential = "barrier"')
    elif pot.kind == "user" and pot.initial is not None and pot.other is not None:
        lines += ["", "[swarm.potential]", f"initial = {toml_string(pot.initial.source)}",
                  f"other = {toml_string(pot.other.source)}"]
    else:
        raise ValueError(f"swarm.potential: cannot write a potential of kind {pot.kind!r}")
    si = p.simulation
    lines += ["", "[simulation]", f"t_end = {toml_float(si.t_end, 'simulation.t_end')}",
              f"dt = {toml_float(si.dt, 'simulation.dt')}",
              f"seed = {toml_int(si.seed, 'simulation.seed')}",
              f"initial_box = {toml_float(si.initial_box, 'simulation.initial_box')}",
              f"integrator = {toml_string(si.integrator)}",
              f"record_every = {toml_int(si.record_every, 'simulation.record_every')}"]
    if si.positions is not None:
        lines += _matrix_toml(si.positions, "positions")
    if si.velocities is not None:
        lines += _matrix_toml(si.velocities, "velocities")
    lines += ["", "[checks]", f"x_box = {toml_float(p.checks.x_box, 'checks.x_box')}"]
    lines += _law_toml(p.law)
    lines += parameters_toml(p.parameters)
    return "\n".join(lines) + "\n"


def _law_toml(law: Law) -> list[str]:
    """The ``[law]`` table; nothing for the default law (its absence means the paper's
    law, so default specs dump as before)."""
    if not isinstance(law, Law):
        raise TypeError(f"law: expected a symbolic.law.Law, got {type(law).__name__}")
    if law.is_default:
        return []
    out = ["", "[law]", "blocks = [" + ", ".join(toml_string(b) for b in law.blocks) + "]"]
    if law.epsilon is not None:
        out.append(f"epsilon = {toml_float(law.epsilon, 'law.epsilon')}")
    if law.gamma is not None:
        out.append(f"gamma = {toml_float(law.gamma, 'law.gamma')}")
    return out
