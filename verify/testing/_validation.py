"""Argument checks for the strategies of :mod:`verify.testing.strategies`.

As Hypothesis' own strategies do, a strategy checks its arguments and raises
:class:`hypothesis.errors.InvalidArgument` naming the argument (``swarm_sizes(min_size=1)``
-> ``min_size=1 must be >= 2 ...``).  Unlike Hypothesis, which defers the check to the
strategy's first use, tvswarm's strategies check where they are called, so a bad
argument is reported at its line and never later as a SpecError from a drawn spec.
"""

from __future__ import annotations

import functools
import inspect
import math
import string
from numbers import Real
from typing import Callable, Iterable

from hypothesis.errors import InvalidArgument
from hypothesis.strategies import SearchStrategy

DYNAMICS = ("single", "double")


def check_type(typ, value, name: str) -> None:
    if isinstance(value, bool) and bool not in (typ if isinstance(typ, tuple) else (typ,)):
        ok = False
    else:
        ok = isinstance(value, typ)
    if not ok:
        names = (" or ".join(t.__name__ for t in typ) if isinstance(typ, tuple) else typ.__name__)
        raise InvalidArgument(f"Expected {names} but got {name}={value!r} "
                              f"(type={type(value).__name__})")


def check_bool(value, name: str, *, optional: bool = False) -> None:
    if optional and value is None:
        return
    if not isinstance(value, bool):
        raise InvalidArgument(f"{name}={value!r} must be True or False"
                              + (" or None" if optional else ""))


def check_int(value, name: str, lo: int | None = None, hi: int | None = None) -> None:
    check_type(int, value, name)
    if lo is not None and value < lo:
        raise InvalidArgument(f"{name}={value!r} must be >= {lo}")
    if hi is not None and value > hi:
        raise InvalidArgument(f"{name}={value!r} must be <= {hi}")


def check_real(value, name: str, *, lo: float | None = None, hi: float | None = None,
               exclude_lo: bool = False, exclude_hi: bool = False) -> None:
    """A finite real number (not a bool) in the given range."""
    if isinstance(value, bool) or not isinstance(value, Real):
        raise InvalidArgument(f"Expected a real number but got {name}={value!r} "
                              f"(type={type(value).__name__})")
    if not math.isfinite(value):
        raise InvalidArgument(f"{name}={value!r} must be finite")
    if lo is not None and (value < lo or (exclude_lo and value == lo)):
        raise InvalidArgument(f"{name}={value!r} must be {'>' if exclude_lo else '>='} {lo}")
    if hi is not None and (value > hi or (exclude_hi and value == hi)):
        raise InvalidArgument(f"{name}={value!r} must be {'<' if exclude_hi else '<='} {hi}")


def check_interval(lo, hi, lo_name: str, hi_name: str) -> None:
    if hi < lo:
        raise InvalidArgument(f"Cannot have {hi_name}={hi!r} < {lo_name}={lo!r}")


def check_sequence(value, name: str, each: Callable[[object, str], None] | None = None,
                   *, allow_empty: bool = False) -> tuple:
    """A list or tuple (not a string); ``each(item, "name[k]")`` checks its items."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
        raise InvalidArgument(f"Expected a list or tuple but got {name}={value!r} "
                              f"(type={type(value).__name__})")
    if not value and not allow_empty:
        raise InvalidArgument(f"{name}={value!r} must not be empty")
    if each is not None:
        for k, item in enumerate(value):
            each(item, f"{name}[{k}]")
    return tuple(value)


def check_choices(value, name: str, allowed: Iterable) -> tuple:
    """A non-empty list of items of ``allowed``."""
    allowed = tuple(allowed)

    def one(item, where):
        if isinstance(item, bool) or item not in allowed:
            raise InvalidArgument(f"{where}={item!r} is not one of {', '.join(map(repr, allowed))}")
    return check_sequence(value, name, one)


def check_dynamics(value, name: str = "dynamics") -> None:
    if not isinstance(value, str) or value not in DYNAMICS:
        raise InvalidArgument(f"{name}={value!r} must be \"single\" or \"double\"")


def check_geometry(R, d, R_name: str = "R", d_name: str = "d") -> None:
    """0 < d < R, both finite (Definition 1: the spacing is below the radius)."""
    check_real(R, R_name, lo=0, exclude_lo=True)
    check_real(d, d_name, lo=0, exclude_lo=True)
    if not d < R:
        raise InvalidArgument(f"Cannot have {d_name}={d!r} >= {R_name}={R!r} (need 0 < d < R)")


def check_template(value, name: str, fields: frozenset[str], required: str) -> None:
    """A ``str.format`` template using only ``fields`` and at least ``required``."""
    check_type(str, value, name)
    try:
        used = {f for _, f, _, _ in string.Formatter().parse(value) if f is not None}
    except ValueError as exc:
        raise InvalidArgument(f"{name}={value!r} is not a format template: {exc}") from None
    if not used <= fields:
        raise InvalidArgument(f"{name}={value!r} uses {sorted(used - fields)}; only "
                              f"{{{'}, {'.join(sorted(fields))}}} are filled in")
    if required not in used:
        raise InvalidArgument(f"{name}={value!r} must contain {{{required}}}")


def check_value_list_or_strategy(value, name: str, each: Callable[[object, str], None]) -> None:
    """A problems() option: None, a strategy, a list/tuple of values or one value."""
    if value is None or isinstance(value, SearchStrategy):
        return
    if isinstance(value, (list, tuple)):
        check_sequence(value, name, each)   # a list of values (a geometry is [(R, d)])
        return
    each(value, name)


def validated(checker: Callable[..., None]):
    """Decorator: the strategy function calls ``checker`` with its bound arguments
    (defaults applied) before it builds the strategy."""
    def deco(fn):
        sig = inspect.signature(fn)

        @functools.wraps(fn)
        def call(*args, **kwargs):
            try:
                bound = sig.bind(*args, **kwargs)
            except TypeError as exc:
                raise InvalidArgument(f"{fn.__name__}: {exc}") from None
            bound.apply_defaults()
            checker(**bound.arguments)
            return fn(*args, **kwargs)
        return call
    return deco
