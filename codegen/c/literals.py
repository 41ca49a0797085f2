"""The one C literal printer and the one C-comment escaper of tvswarm.

Every backend and the shared C layer print constants with :func:`c_literal` (or its
double form :func:`double_literal`) and put user text (cost sources, potential
formulas) into block comments with :func:`comment_text`, so the same value or text
prints the same way everywhere.

The scalar type of generated C (``--scalar``) is a :class:`Scalar`: ``double``
(the default) or ``float`` (single precision: ``f``-suffixed literals and the
``f``-suffixed C99 <math.h> functions ``sinf``, ``fabsf``, ``powf``, ...).  The shared
templates carry it as two fields, ``${real}`` (the C type) and ``${f}`` (the suffix of
literals and math functions: ``0.0${f}``, ``fabs${f}``), so a double controller is
byte-identical to one generated before the option existed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from codegen import CodegenError

#: the <math.h> functions generated C may call (everything symbolic/expr.py allows,
#: their derivatives, and the helpers the printers and templates write); in single
#: precision each is called with the C99 suffix ``f`` (``sin`` -> ``sinf``)
MATH_FUNCTIONS: tuple[str, ...] = (
    "sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "atan", "sinh", "cosh",
    "fabs", "pow", "asin", "acos", "atan2", "fmin", "fmax", "floor", "ceil", "fmod",
    "copysign", "erf", "expm1", "log1p", "cbrt", "hypot", "asinh", "acosh", "atanh",
)


@dataclass(frozen=True)
class Scalar:
    """The floating type of generated C: ``name`` is ``"double"`` or ``"float"``."""

    name: str = "double"

    def __post_init__(self) -> None:
        if self.name not in SCALARS:
            raise ValueError(f"scalar: must be one of {', '.join(SCALARS)}, got {self.name!r}")

    @property
    def ctype(self) -> str:
        """The C type (``double`` / ``float``), the template field ``${real}``."""
        return self.name

    @property
    def suffix(self) -> str:
        """The literal and math-function suffix, the template field ``${f}``."""
        return "f" if self.name == "float" else ""

    def literal(self, value: Fraction | float | int) -> str:
        """:func:`c_literal` of ``value`` in this type."""
        return c_literal(value, self.name)

    def fn(self, name: str) -> str:
        """The C name of the <math.h> function ``name`` in this type (``sinf``)."""
        if name not in MATH_FUNCTIONS:
            raise CodegenError(f"no C spelling of the math function {name!r}")
        return name + self.suffix

    def fields(self) -> dict[str, str]:
        """The template fields ``real`` and ``f``."""
        return {"real": self.ctype, "f": self.suffix}


#: the scalar types of ``--scalar``
SCALARS: tuple[str, ...] = ("double", "float")
DOUBLE = Scalar("double")
FLOAT = Scalar("float")


def scalar_of(value: "Scalar | str") -> Scalar:
    """``value`` as a :class:`Scalar` (``"float"`` -> ``FLOAT``); ValueError naming
    ``scalar`` otherwise."""
    if isinstance(value, Scalar):
        return value
    if not isinstance(value, str):
        raise ValueError(f"scalar: must be one of {', '.join(SCALARS)}, got {value!r}")
    return Scalar(value)


def double_literal(value: Fraction | float | int) -> str:
    """The C literal of the double nearest to ``value`` (correctly rounded), in
    its shortest round-trip form (Python's ``repr``), always with a ``.`` or an
    exponent so C reads it as a double: ``Fraction(1, 5)`` -> ``0.2``, ``2`` ->
    ``2.0``.  Raises :class:`~codegen.CodegenError` for a value that is not a finite
    double (``inf``, ``nan``, or too large)."""
    try:
        f = float(value)
    except OverflowError:
        raise CodegenError(f"constant {value} does not fit in a double") from None
    if not math.isfinite(f):
        raise CodegenError(f"constant {value} is not a finite double")
    text = repr(f)
    if "e" not in text and "." not in text:  # repr(float) always has one; keep it safe
        text += ".0"
    return text


def _nearest_float32(value: Fraction | float | int) -> np.float32:
    """The float nearest to ``value``, correctly rounded from the exact value (ties
    to even), not through a double."""
    exact = Fraction(value) if not isinstance(value, Fraction) else value
    with np.errstate(over="ignore"):
        guess = np.float32(float(exact))
    if not np.isfinite(guess):
        raise CodegenError(f"constant {value} does not fit in a float")
    best = guess
    for cand in (np.nextafter(guess, np.float32(-np.inf)), np.nextafter(guess, np.float32(np.inf))):
        if not np.isfinite(cand):
            continue
        d_best, d_cand = abs(Fraction(float(best)) - exact), abs(Fraction(float(cand)) - exact)
        if d_cand < d_best or (d_cand == d_best and int(cand.view(np.uint32)) % 2 == 0):
            best = cand
    if exact != 0 and best == 0:
        raise CodegenError(f"constant {value} underflows to 0 in a float")
    return best


def float_literal(value: Fraction | float | int) -> str:
    """The C literal of the float nearest to ``value`` (correctly rounded from the
    exact value), in its shortest round-trip form with the suffix ``f``:
    ``Fraction(1, 5)`` -> ``0.2f``, ``2`` -> ``2.0f``, ``1/3`` -> ``0.33333334f``.
    Raises :class:`~codegen.CodegenError` for a value that is not finite, does not
    fit in a float, or is nonzero and rounds to 0."""
    if isinstance(value, float) and not math.isfinite(value):
        raise CodegenError(f"constant {value} is not a finite float")
    try:
        f = _nearest_float32(value)
    except (OverflowError, ValueError):
        raise CodegenError(f"constant {value} is not a finite float") from None
    text = str(f)   # numpy: shortest repr that reads back as this float
    if "e" not in text and "." not in text:
        text += ".0"
    return ("-" if text.startswith("-") else "") + text.lstrip("-") + "f"


def c_literal(value: Fraction | float | int, scalar: str = "double") -> str:
    """The one literal printer: :func:`double_literal` or :func:`float_literal`."""
    if scalar == "double":
        return double_literal(value)
    if scalar == "float":
        return float_literal(value)
    raise ValueError(f"scalar: must be one of {', '.join(SCALARS)}, got {scalar!r}")


def comment_text(text: str) -> str:
    """``text`` made safe inside a C block comment: non-ASCII and non-printable
    characters become ``?``; ``*/`` and ``/*`` are broken up (so the comment neither
    ends nor nests), as are ``??`` (trigraphs) and backslashes (line splices)."""
    text = "".join(ch if (ch.isascii() and ch.isprintable()) else "?" for ch in text)
    for bad, good in (("*/", "* /"), ("/*", "/ *"), ("??", "? ?"), ("\\", "/")):
        while bad in text:
            text = text.replace(bad, good)
    return text
