"""The spec's keys as data: every table of a tvswarm spec (TOML), its keys, their types,
defaults and meaning.

:mod:`symbolic.spec`, :mod:`symbolic.law` and :mod:`symbolic.parameters` validate against
these tables (an unknown key is an error naming the closest allowed one) and take their
defaults from them, and the reference page docs/reference/spec.md is generated from them
(docs/_gen/), so the parser and the documentation cannot drift apart.  What a value must
satisfy beyond its type (0 < d < R, a symmetric table, ...) is checked where the value is
parsed; ``meaning`` says it in words.
"""

from __future__ import annotations

from dataclasses import dataclass


class Required:
    """The default of a key that has none: the spec must give it."""

    def __repr__(self) -> str:
        return "required"


REQUIRED = Required()


@dataclass(frozen=True)
class Key:
    """One key of a spec table."""

    name: str
    kind: str                 # the TOML type, in words
    default: object           # REQUIRED, None (absent means "not used") or the value
    meaning: str


@dataclass(frozen=True)
class Table:
    """One table of a spec: ``name`` as written in TOML ("" for the top level)."""

    name: str
    meaning: str
    keys: tuple[Key, ...]

    def names(self) -> tuple[str, ...]:
        return tuple(k.name for k in self.keys)

    def default(self, key: str):
        return next(k.default for k in self.keys if k.name == key)


TABLES: tuple[Table, ...] = (
    Table("", "the top level", (
        Key("name", "string", REQUIRED, "C identifier prefix of the generated code "
            "(`[A-Za-z_][A-Za-z0-9_]*`, at most 48 characters, not a C keyword)"),
        Key("dynamics", "string", REQUIRED, '"single" (Eq. usingleswarm) or "double" '
            "(Eq. uswarm)"),
        Key("agents", "integer", REQUIRED, "N, the number of agents: 2 ≤ N ≤ 100000"),
        Key("state", "list of strings", REQUIRED, "the names of the m coordinates (1 ≤ m ≤ 64); "
            "not t, i, r, d, R, pi, a function name or a C keyword"),
        Key("cost", "string", REQUIRED, "f_i(x, t), the cost of every agent (an expression; "
            "i is the agent index 1..N)"),
        Key("agent", "table", None, "per-agent overrides: [agent.K] with K in 1..N"),
        Key("gains", "table", REQUIRED, "the controller's gains"),
        Key("swarm", "table", REQUIRED, "neighbourhood, spacing and potential"),
        Key("simulation", "table", None, "horizon, step, start and integrator"),
        Key("checks", "table", None, "the region of the assumption checks"),
        Key("law", "table", None, "the control law as blocks (default: the printed law)"),
        Key("parameters", "table", None, "named constants of the costs, fields of NAME_params "
            "in the generated C"),
    )),
    Table("agent.K", "agent K's own cost, in place of the shared one", (
        Key("cost", "string", REQUIRED, "f_K(x, t)"),
    )),
    Table("gains", "the gains of Eq. usingleswarm / Eq. uswarm", (
        Key("alpha", "number", REQUIRED, "α ≥ 0 (> 0 for the double integrator and for the "
            "extension law)"),
        Key("beta", "number", REQUIRED, "β > 0, the gain of the sign term"),
        Key("tau", "number", None, "τ > 0 of φ_i: required for the single integrator, refused "
            "for the double"),
    )),
    Table("swarm", "Definition defswarm: neighbours, spacing and the potential V_ij", (
        Key("radius", "number", REQUIRED, "R > 0: agents closer than R are neighbours"),
        Key("spacing", "number or N×N table", None, "d_ij: one d for every pair (0 < d < R) "
            "or the symmetric table with a zero diagonal; exclusive with formation"),
        Key("formation", "N lists of m numbers", None, "reference positions c_i: "
            "d_ij = ‖c_i − c_j‖ (rounded to 12 significant digits)"),
        Key("potential", 'string or table', "barrier", '"barrier" (the default potential) or '
            "a table with initial and other"),
    )),
    Table("swarm.potential", "your own potential V(r) (r = ‖x_i − x_j‖; names r, d, R)", (
        Key("initial", "string", REQUIRED, "V(r) for pairs that were neighbours at t = 0"),
        Key("other", "string", REQUIRED, "V(r) for the other pairs, 0 < r < R (constant "
            "beyond R)"),
    )),
    Table("simulation", "what `tvswarm simulate` runs", (
        Key("t_end", "number", 60.0, "the horizon, > 0"),
        Key("dt", "number", 1e-4, "the step, 0 < dt ≤ t_end, at most 1e9 steps"),
        Key("seed", "integer", 0, "the seed of the initial positions, 0 .. 2**63 − 1"),
        Key("initial_box", "number", 3.0, "positions uniform in [−b/2, b/2]^m, redrawn until "
            "connected and collision-free"),
        Key("positions", "N lists of m numbers", None, "explicit initial positions"),
        Key("velocities", "N lists of m numbers", None, "explicit initial velocities (double "
            "integrator; default 0)"),
        Key("integrator", "string", "euler", '"euler", "implicit-sgn" or '
            '"implicit-sgn-coupled" (the implicit ones for the printed law only)'),
        Key("record_every", "integer", 0, "steps between records; 0: about 2000 records"),
    )),
    Table("checks", "where the assumption checks look", (
        Key("x_box", "number", 10.0, "assumptions are checked for |x_k| ≤ x_box, "
            "t ∈ [0, t_end]"),
    )),
    Table("law", "the control law as a composition of blocks (symbolic/law/)", (
        Key("blocks", "list of strings", (), "at most one sign placement (paper, pairwise, "
            "extension), at most one smoothing (boundary-*), optionally adaptive and weighted; "
            "[] is the printed law"),
        Key("epsilon", "number", 0.05, "boundary-layer width ε > 0 (smoothing blocks only)"),
        Key("gamma", "number", 1.0, "adaptation rate γ > 0 (adaptive only)"),
    )),
    Table("parameters.NAME", "a named constant of the costs: a number, a list of N numbers "
          "(per agent) or this table", (
        Key("value", "number or list of N numbers", REQUIRED, "the value (per agent: agent i "
            "reads entry i)"),
        Key("min", "number", None, "the lower end of the declared range"),
        Key("max", "number", None, "the upper end of the declared range"),
    )),
)

_BY_NAME = {t.name: t for t in TABLES}


def table(name: str) -> Table:
    """The table ``name`` ("" for the top level, "agent.K", "parameters.NAME", ...)."""
    return _BY_NAME[name]


def keys(name: str) -> tuple[str, ...]:
    """The keys allowed in table ``name``, in documentation order."""
    return _BY_NAME[name].names()


def default(name: str, key: str):
    """The default of ``key`` in table ``name`` (:data:`REQUIRED` when there is none)."""
    return _BY_NAME[name].default(key)
