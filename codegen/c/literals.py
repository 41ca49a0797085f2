"""The one C literal printer and the one C-comment escaper of tvswarm.

Every backend and the shared C layer print constants with :func:`real_literal`
(inside the spec's literal macro, :class:`codegen.c.real.Real`) and put user text
(cost sources, potential formulas) into block comments with :func:`comment_text`, so
the same value or text prints the same way everywhere.

One generated file serves double and float (``-DNAME_FLOAT``): a literal's decimal is
chosen to read back as the correctly rounded value in both types
(:func:`real_literal`); :func:`fits_float` says whether a float build can have it.
:func:`double_literal` is the double's shortest form, for comments.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from codegen import CodegenError

#: the <math.h> functions generated C may call (everything symbolic/expr.py allows,
#: their derivatives, the other C99 functions SymPy's C printer knows, and the helpers
#: the printers and templates write); each is called through a macro of the spec
#: (``sqrt`` -> ``NAME_SQRT``, :mod:`codegen.c.real`), the float or the double one
MATH_FUNCTIONS: tuple[str, ...] = (
    "sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "atan", "sinh", "cosh",
    "fabs", "pow", "asin", "acos", "atan2", "fmin", "fmax", "floor", "ceil", "fmod",
    "copysign", "erf", "expm1", "log1p", "cbrt", "hypot", "asinh", "acosh", "atanh",
    "log10", "log2", "exp2", "fma", "erfc", "lgamma", "tgamma",
)

#: the build types of generated C (``--scalar``): one file serves both, the build
#: chooses (``-DNAME_FLOAT``, :mod:`codegen.c.real`)
SCALARS: tuple[str, ...] = ("double", "float")


def check_scalar(value) -> str:
    """``value`` if it is one of :data:`SCALARS`; ValueError naming ``scalar`` otherwise."""
    if not isinstance(value, str) or value not in SCALARS:
        raise ValueError(f"scalar: must be one of {', '.join(SCALARS)}, got {value!r}")
    return value


def _exact(value: Fraction | float | int) -> Fraction:
    """``value`` as an exact Fraction; CodegenError for inf or NaN."""
    if isinstance(value, float) and not math.isfinite(value):
        raise CodegenError(f"constant {value} is not a finite double")
    return value if isinstance(value, Fraction) else Fraction(value)


def _nearest_double(exact: Fraction) -> float:
    """The double nearest to ``exact`` (``Fraction.__float__`` rounds correctly, ties to
    even); CodegenError when it does not fit."""
    try:
        f = float(exact)
    except OverflowError:
        raise CodegenError(f"constant {exact} does not fit in a double") from None
    if not math.isfinite(f):
        raise CodegenError(f"constant {exact} is not a finite double")
    return f


def double_literal(value: Fraction | float | int) -> str:
    """The C literal of the double nearest to ``value`` (correctly rounded), in
    its shortest round-trip form (Python's ``repr``), always with a ``.`` or an
    exponent so C reads it as a double: ``Fraction(1, 5)`` -> ``0.2``, ``2`` ->
    ``2.0``.  Raises :class:`~codegen.CodegenError` for a value that is not a finite
    double (``inf``, ``nan``, or too large)."""
    return _c_text(repr(_nearest_double(_exact(value))))


def _c_text(text: str) -> str:
    """A decimal made a C floating literal: a ``.`` or an exponent (``2`` -> ``2.0``)."""
    return text if ("e" in text or "." in text) else text + ".0"


def _nearest_float32(value: Fraction | float | int) -> np.float32:
    """The float nearest to ``value``, correctly rounded from the exact value (ties
    to even), not through a double.  CodegenError when it does not fit in a float or
    a nonzero value rounds to 0."""
    exact = _exact(value)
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


def fits_float(value: Fraction | float | int) -> bool:
    """Whether ``value`` has a finite float that is 0 only for 0 (what a float build
    of the one generated file needs of each literal)."""
    try:
        _nearest_float32(value)
    except (CodegenError, OverflowError):
        return False
    return True


def _digits(exact: Fraction, p: int) -> tuple[int, int, int]:
    """(lower, upper, e): the p-significant-digit decimals ``lower * 10**e`` and
    ``upper * 10**e`` next to ``exact`` > 0 (equal when it has at most p digits)."""
    x = len(str(exact.numerator)) - len(str(exact.denominator))   # floor(log10(exact)),
    while Fraction(10) ** x > exact:                              # give or take one
        x -= 1
    while Fraction(10) ** (x + 1) <= exact:
        x += 1
    e = x - (p - 1)
    scaled = exact / Fraction(10) ** e
    lo = scaled.numerator // scaled.denominator
    return lo, (lo if lo == scaled else lo + 1), e


def _text(mantissa: int, e: int) -> str:
    """``mantissa * 10**e`` in the style of Python's ``repr(float)`` (positional for
    exponents -4 <= x < 16, else ``d.ddde-XX``)."""
    ds = str(mantissa).rstrip("0") or "0"
    e += len(str(mantissa)) - len(ds)
    x = e + len(ds) - 1                  # decimal exponent of the leading digit
    if -4 <= x < 16:
        if e >= 0:
            return ds + "0" * e + ".0"
        point = len(ds) + e
        return (ds[:point] + "." + ds[point:]) if point > 0 else "0." + "0" * -point + ds
    frac = ds[1:]
    return f"{ds[0]}{'.' + frac if frac else ''}e{'-' if x < 0 else '+'}{abs(x):02d}"


def real_literal(value: Fraction | float | int) -> str:
    """The decimal of a literal of the one file that serves double and float
    (``NAME_REAL_C(<this>)``, :mod:`codegen.c.real`): the shortest decimal s that reads
    back as the double nearest to ``value`` AND as the float nearest to it, each
    correctly rounded from the exact ``value`` (not the float of the double).  It is
    Python's ``repr`` of the double when that also reads back as the right float
    (``Fraction(1, 5)`` -> ``0.2``); else the p-digit decimals next to ``value`` for
    p = that length, then more digits (there is one: the exact value lies inside both
    rounding intervals, or is a decimal itself).  Unsigned: the sign is printed outside
    the macro.  A value with no float (:func:`fits_float` False) gets the double's
    ``repr`` (a float build refuses it).  CodegenError for a value that is not a finite
    double."""
    exact = abs(_exact(value))
    d = _nearest_double(exact)
    text = _c_text(repr(d))
    if exact == 0 or not fits_float(exact):
        return text
    f32 = _nearest_float32(exact)
    if _nearest_float32(Fraction(text)) == f32:
        return text
    p = len(repr(d).split("e")[0].replace(".", "").lstrip("0").rstrip("0")) or 1
    while True:
        lo, hi, e = _digits(exact, p)
        for m in sorted({lo, hi}, key=lambda m: (abs(m * Fraction(10) ** e - exact), m)):
            q = m * Fraction(10) ** e
            if float(q) == d and _nearest_float32(q) == f32:
                return _text(m, e)
        p += 1


def comment_text(text: str) -> str:
    """``text`` made safe inside a C block comment: non-ASCII and non-printable
    characters become ``?``; ``*/`` and ``/*`` are broken up (so the comment neither
    ends nor nests), as are ``??`` (trigraphs) and backslashes (line splices)."""
    text = "".join(ch if (ch.isascii() and ch.isprintable()) else "?" for ch in text)
    for bad, good in (("*/", "* /"), ("/*", "/ *"), ("??", "? ?"), ("\\", "/")):
        while bad in text:
            text = text.replace(bad, good)
    return text
