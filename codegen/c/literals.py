"""The one C double-literal printer and the one C-comment escaper of tvswarm.

Every backend and the shared C layer print constants with :func:`double_literal`
and put user text (cost sources, potential formulas) into block comments with
:func:`comment_text`, so the same value or text prints the same way everywhere.
"""

from __future__ import annotations

import math
from fractions import Fraction

from codegen import CodegenError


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


def comment_text(text: str) -> str:
    """``text`` made safe inside a C block comment: non-ASCII and non-printable
    characters become ``?``; ``*/`` and ``/*`` are broken up (so the comment neither
    ends nor nests), as are ``??`` (trigraphs) and backslashes (line splices)."""
    text = "".join(ch if (ch.isascii() and ch.isprintable()) else "?" for ch in text)
    for bad, good in (("*/", "* /"), ("/*", "/ *"), ("??", "? ?"), ("\\", "/")):
        while bad in text:
            text = text.replace(bad, good)
    return text
