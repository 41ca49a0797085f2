"""The C toolchain every build uses: the compiler (``$CC``, which may carry arguments,
e.g. "ccache gcc", else ``cc``) and the flag sets.  DESIGN.md: generated C and the
harness compile warning-free with :data:`STRICT_CFLAGS`."""

from __future__ import annotations

import os
import shlex

DEFAULT_CFLAGS: tuple[str, ...] = ("-std=c99", "-O2")
#: DESIGN.md: generated C (and the harness) must compile cleanly with these.
STRICT_CFLAGS: tuple[str, ...] = ("-std=c99", "-O2", "-pedantic", "-Wall", "-Wextra", "-Werror")
#: single-precision C (``--scalar float``): the strict flags and no implicit
#: float -> double promotion or lossy float conversion
FLOAT_CFLAGS: tuple[str, ...] = STRICT_CFLAGS + ("-Wdouble-promotion", "-Wfloat-conversion")


def compiler() -> list[str]:
    """The C compiler command as a list (``$CC`` split like a shell would, else ``cc``)."""
    return shlex.split(os.environ.get("CC", "").strip() or "cc")
