"""The ``[parameters]`` table of a spec: named cost constants that stay symbols in the
derivation and become run-time inputs (fields of ``NAME_params``) in the generated C.

    [parameters]
    w = 2.0                                        # scalar
    c = [1.0, 2.0, 3.0]                            # per agent (N entries): in agent i's
                                                   # cost, c means c[i]
    k = {value = [0.5, 1.0, 2.0], min = 0.5, max = 4}   # with a declared range

Every error is a :class:`symbolic.spec.SpecError` naming ``parameters.NAME``; a declared
parameter no cost uses is a warning (:class:`UnusedParameterWarning`), not an error.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

from .expr import CONSTANTS, FUNCTIONS
from .schema import keys

#: names a parameter may not take besides the state names, v_<state>, C keywords and
#: the functions/constants of symbolic.expr: the cost's own names (t, i), the
#: potential's (r, d, R), the gains and the law constants (the other NAME_params fields)
RESERVED_NAMES = frozenset({"t", "i", "r", "d", "R", "alpha", "beta", "tau", "epsilon",
                            "gamma"})


class UnusedParameterWarning(UserWarning):
    """A ``[parameters]`` entry that no cost uses."""


def _error(key: str, msg: str):
    from .spec import SpecError   # spec imports this module: import at call time
    return SpecError(key, msg)


def _finite(v: Any, key: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _error(key, f"must be a number, got {type(v).__name__}")
    v = float(v)
    if not math.isfinite(v):
        raise _error(key, "must be finite")
    return v


def _value(v: Any, key: str, N: int) -> float | tuple[float, ...]:
    if isinstance(v, list):
        if len(v) != N:
            raise _error(key, f"a per-agent parameter needs one value per agent: {N} "
                              f"entries, got {len(v)}")
        return tuple(_finite(x, f"{key}[{k}]") for k, x in enumerate(v))
    return _finite(v, key)


def reserved_reason(name: str, state: tuple[str, ...]) -> str | None:
    """Why ``name`` cannot be a parameter name (None: it can)."""
    from .spec import C_IDENT, C_KEYWORDS
    if not isinstance(name, str) or not C_IDENT.match(name) or len(name) > 32:
        return "must be an identifier [A-Za-z_][A-Za-z0-9_]* of at most 32 characters"
    if name in state:
        return f"{name!r} clashes with a state name"
    if name.startswith("v_") and name[2:] in state:
        return f"{name!r} clashes with the velocity name of coordinate {name[2:]!r}"
    if name in FUNCTIONS or name in CONSTANTS:
        return f"{name!r} clashes with a function or constant of the expression language"
    if name in C_KEYWORDS:
        return f"{name!r} is a C keyword"
    if name in RESERVED_NAMES:
        return (f"{name!r} is reserved (t, i, r, d, R, the gains alpha, beta, tau and the "
                f"law's epsilon, gamma: fields of NAME_params)")
    return None


def parse_parameters(table: Any, state: tuple[str, ...], N: int):
    """The ``[parameters]`` table as a tuple of :class:`symbolic.spec.Parameter`, in
    spec order."""
    from .spec import Parameter
    if not isinstance(table, dict):
        raise _error("parameters", f"must be a table, got {type(table).__name__}")
    out = []
    for name, raw in table.items():
        key = f"parameters.{name}"
        why = reserved_reason(name, state)
        if why:
            raise _error(key, why)
        lo = hi = None
        if isinstance(raw, dict):
            allowed = keys("parameters.NAME")          # symbolic.schema
            unknown = sorted(set(raw) - set(allowed))
            if unknown:
                raise _error(f"{key}.{unknown[0]}",
                             f"unknown key (allowed: {', '.join(sorted(allowed))})")
            if "value" not in raw:
                raise _error(f"{key}.value", "missing")
            value = _value(raw["value"], f"{key}.value", N)
            lo = _finite(raw["min"], f"{key}.min") if "min" in raw else None
            hi = _finite(raw["max"], f"{key}.max") if "max" in raw else None
        else:
            value = _value(raw, key, N)
        if lo is not None and hi is not None and lo > hi:
            raise _error(key, f"min > max ({lo!r} > {hi!r})")
        values = value if isinstance(value, tuple) else (value,)
        for k, x in enumerate(values):
            where = f"{key}.value" + (f"[{k}]" if isinstance(value, tuple) else "")
            if (lo is not None and x < lo) or (hi is not None and x > hi):
                raise _error(where, f"{x!r} outside [min, max] = [{lo!r}, {hi!r}]")
        out.append(Parameter(name, value, lo, hi))
    return tuple(out)


def warn_unused(parameters, costs) -> None:
    """Warn (:class:`UnusedParameterWarning`) about each parameter no cost uses."""
    used = set()
    for c in costs:
        used |= c.names
    for p in parameters:
        if p.name not in used:
            warnings.warn(f"parameters.{p.name}: declared but no cost uses it (it is still a "
                          f"field of NAME_params)", UnusedParameterWarning, stacklevel=3)


def _toml_value(v, key: str) -> str:
    from .spec import toml_float
    if isinstance(v, tuple):
        return "[" + ", ".join(toml_float(x, f"{key}[{k}]") for k, x in enumerate(v)) + "]"
    return toml_float(v, key)


def parameters_toml(parameters) -> list[str]:
    """The ``[parameters]`` table (nothing when there are none)."""
    from .spec import Parameter, toml_float
    if not parameters:
        return []
    out = ["", "[parameters]"]
    for p in parameters:
        if not isinstance(p, Parameter):
            raise TypeError(f"parameters: expected symbolic.spec.Parameter, got "
                            f"{type(p).__name__}")
        key = f"parameters.{p.name}"
        if p.min is None and p.max is None:
            out.append(f"{p.name} = {_toml_value(p.value, key)}")
            continue
        parts = [f"value = {_toml_value(p.value, key)}"]
        if p.min is not None:
            parts.append(f"min = {toml_float(p.min, key + '.min')}")
        if p.max is not None:
            parts.append(f"max = {toml_float(p.max, key + '.max')}")
        out.append(f"{p.name} = {{{', '.join(parts)}}}")
    return out


def value_of(parameter, i: int) -> float:
    """The value of ``parameter`` in agent ``i``'s cost (1-based)."""
    return parameter.value[i - 1] if parameter.per_agent else parameter.value
