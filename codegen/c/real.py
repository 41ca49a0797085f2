"""The real type of generated C: one file serves double and float (issue 25 item 5),
after CasADi's ``casadi_real``.

Every scalar of a spec's generated C is the typedef ``name_real``, every floating
literal ``NAME_REAL_C(<decimal>)`` and every <math.h> call a macro of the spec
(``NAME_SQRT(x)``).  The header's scalar block (:func:`scalar_block`) makes them double,
or float when the file is compiled with ``-DNAME_FLOAT`` (the default, 0, is set under
``#ifndef``, so ``#define NAME_FLOAT 1`` before the include works too); the .c defines
the math macros it calls, and only those (:func:`math_block`).  So ``--scalar float`` is
a build choice (:func:`float_define`, the generated Makefile), not another file.

The literal macro is ``NAME_REAL_C``, after C99's ``INT32_C(value)``: ``NAME_R`` is the
neighbour radius R.  The decimal inside reads back as the correctly rounded double and
as the correctly rounded float of the exact constant
(:func:`codegen.c.literals.real_literal`); :func:`float_misfits` lists the literals a
float build cannot have.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from fractions import Fraction

from codegen import CodegenError
from codegen.toolchain import FLOAT_WARNINGS

from .literals import MATH_FUNCTIONS, fits_float, real_literal


def macro_prefix(name: str) -> str:
    """The prefix of the generated macros: the spec's name upper-cased (``NAME_N``,
    as CasADi's upper-case macros beside its lower-case ``casadi_real``); functions
    and types keep the spec's name as is (``name_control``, ``name_params``)."""
    return name.upper()


def float_define(name: str) -> str:
    """The macro that makes spec ``name``'s C single precision (``NAME_FLOAT``): a
    float build passes ``-D`` of it."""
    return f"{macro_prefix(name)}_FLOAT"


def float_cflags(name: str) -> tuple[str, ...]:
    """The flags a float build of spec ``name``'s C adds: ``-DNAME_FLOAT`` and the float
    warnings (:data:`codegen.toolchain.FLOAT_WARNINGS`: no promotion to double)."""
    return (f"-D{float_define(name)}", *FLOAT_WARNINGS)


@dataclass(frozen=True)
class Real:
    """How the C of the spec ``name`` spells its real type, literals and math calls."""

    name: str

    @property
    def ctype(self) -> str:
        """The typedef ``name_real`` (the template field ``${real}``)."""
        return f"{self.name}_real"

    @property
    def literal_macro(self) -> str:
        return f"{macro_prefix(self.name)}_REAL_C"

    def literal(self, value: Fraction | float | int) -> str:
        """``NAME_REAL_C(0.2)`` for ``value`` (``-NAME_REAL_C(1.5)`` below 0, and for -0.0)."""
        neg = value < 0 or (isinstance(value, float) and math.copysign(1.0, value) < 0)
        return ("-" if neg else "") + f"{self.literal_macro}({real_literal(value)})"

    def fn(self, name: str) -> str:
        """The macro of the <math.h> function ``name`` (``sqrt`` -> ``NAME_SQRT``)."""
        if name not in MATH_FUNCTIONS:
            raise CodegenError(f"no C spelling of the math function {name!r}")
        return f"{macro_prefix(self.name)}_{name.upper()}"


def scalar_block(name: str) -> str:
    """The header's definition of ``name_real`` and ``NAME_REAL_C`` (module docstring)."""
    n, F, R = name, float_define(name), Real(name)
    return f"""/* The real type of every scalar and literal: double, or float when compiled with
 * -D{F} (the Conventions above) */
#ifndef {F}
#define {F} 0
#endif
#if {F}
typedef float {n}_real;
#define {R.literal_macro}(x) x##f  /* a literal of {n}_real */
#else
typedef double {n}_real;
#define {R.literal_macro}(x) x
#endif
"""


def _calls(name: str) -> re.Pattern:
    return re.compile(rf"\b{re.escape(macro_prefix(name))}_("
                      + "|".join(f.upper() for f in MATH_FUNCTIONS) + r")\(")


def math_used(name: str, text: str) -> list[str]:
    """The <math.h> functions ``text`` calls through the spec's macros (``NAME_SQRT(``),
    sorted."""
    return sorted({m.group(1).lower() for m in _calls(name).finditer(text)})


def math_block(name: str, functions) -> str:
    """The ``#define``s of the math macros ``functions`` (sorted): the float function
    (``sqrtf``) under ``NAME_FLOAT``, else the double one; "" for none."""
    if not functions:
        return ""
    R, fns = Real(name), sorted(functions)
    w = max(len(R.fn(f)) for f in fns)

    def rows(suffix):
        return "\n".join(f"#define {R.fn(f).ljust(w)} {f}{suffix}" for f in fns)
    return (f"/* the <math.h> functions this file calls, in the real type of {name}.h */\n"
            f"#if {float_define(name)}\n{rows('f')}\n#else\n{rows('')}\n#endif\n")


def with_math_block(name: str, c_text: str) -> str:
    """``c_text`` (a generated ``NAME.c``) with :func:`math_block` of the functions it
    calls inserted after its ``#include "NAME.h"`` (where ``NAME_FLOAT`` is known)."""
    block = math_block(name, math_used(name, c_text))
    if not block:
        return c_text
    inc = f'#include "{name}.h"\n'
    at = c_text.find(inc)
    if at < 0:
        raise CodegenError(f"{name}.c calls math functions but does not include {name}.h")
    at += len(inc)
    return c_text[:at] + "\n" + block + c_text[at:]


def float_misfits(name: str, text: str) -> list[str]:
    """The literals of ``text`` (``NAME_REAL_C(...)``) that have no float
    (:func:`codegen.c.literals.fits_float`): what a float build of it refuses."""
    pat = re.compile(rf"\b{re.escape(Real(name).literal_macro)}\(([0-9][0-9.eE+-]*)\)")
    return sorted({m.group(1) for m in pat.finditer(text) if not fits_float(Fraction(m.group(1)))})
