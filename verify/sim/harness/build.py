"""Compile sim.c together with one generated controller into a shared library.

    cc <cflags> -fPIC -shared -DTVS_NAME=NAME -DTVS_HEADER='"NAME.h"' -I<gen_dir>
       sim.c <gen_dir>/NAME.c -o <build_dir>/libtvsim_NAME-<hash>.so -lm

The compiler is `$CC` (may contain arguments, e.g. "ccache gcc") or `cc`.  Builds are
cached by a SHA-256 of the command line and of the sources (sim.c, sim.h, NAME.c and
every *.h in gen_dir): an unchanged build returns the existing library without running
the compiler.  The hash is part of the file name because a process cannot reload a
changed library from the same path (dlopen returns the already-loaded one), so two
builds with different flags or sources never share a path.
"""

from __future__ import annotations

import hashlib
import os
import re
import shlex
import subprocess
from pathlib import Path
from typing import Sequence

from codegen.toolchain import DEFAULT_CFLAGS, STRICT_CFLAGS, compiler  # noqa: F401 (re-exported)

HARNESS_DIR = Path(__file__).resolve().parent
SIM_C = HARNESS_DIR / "sim.c"
SIM_H = HARNESS_DIR / "sim.h"
#: the double boundary of a float controller (sim.c includes it under -DTVS_FLOAT)
FLOAT_SHIM = HARNESS_DIR / "float_shim.h"
FLOAT_DEFINES: tuple[str, ...] = ("TVS_FLOAT",)

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


class HarnessBuildError(RuntimeError):
    """The compiler failed (or is missing); `stderr` and `command` say why."""

    def __init__(self, message: str, command: Sequence[str] = (), stderr: str = ""):
        super().__init__(message)
        self.command = list(command)
        self.stderr = stderr


def build_command(gen_dir: Path, name: str, out: Path, cflags: Sequence[str] = DEFAULT_CFLAGS,
                  defines: Sequence[str] = ()) -> list[str]:
    return [*compiler(), *cflags, "-fPIC", "-shared",
            f"-DTVS_NAME={name}", f'-DTVS_HEADER="{name}.h"',
            *(f"-D{d}" for d in defines),
            f"-I{gen_dir}", str(SIM_C), str(gen_dir / f"{name}.c"), "-o", str(out), "-lm"]


def build_harness(gen_dir: Path, name: str, build_dir: Path, *,
                  cflags: Sequence[str] = DEFAULT_CFLAGS, defines: Sequence[str] = ()) -> Path:
    """Compile (or reuse) libtvsim_<name>-<hash>.so in build_dir and return its path.

    gen_dir must hold <name>.h and <name>.c implementing the NAME_* controller API.
    `defines` are extra -D macros ("KEY=VALUE" or "KEY"); a single-precision
    controller (``--scalar float``) needs :data:`FLOAT_DEFINES`.  Raises HarnessBuildError with
    the compiler's stderr when compilation fails.
    """
    gen_dir = Path(gen_dir).resolve()
    build_dir = Path(build_dir).resolve()
    if not _IDENT.match(name):
        raise ValueError(f"name must be a C identifier (the generated prefix), got {name!r}")
    for f in (gen_dir / f"{name}.h", gen_dir / f"{name}.c"):
        if not f.is_file():
            raise FileNotFoundError(f"generated controller file {f} does not exist")
    for d in defines:
        if not re.match(r"[A-Za-z_][A-Za-z0-9_]*(=[^\s]*)?\Z", d):
            raise ValueError(f"defines: {d!r} is not KEY or KEY=VALUE")

    digest = hashlib.sha256()
    digest.update("\0".join(build_command(gen_dir, name, Path("OUT"), cflags, defines)).encode())
    sources = [SIM_C, SIM_H, FLOAT_SHIM, gen_dir / f"{name}.c", *sorted(gen_dir.glob("*.h"))]
    for f in sources:
        digest.update(b"\0" + f.name.encode() + b"\0" + f.read_bytes())
    out = build_dir / f"libtvsim_{name}-{digest.hexdigest()[:16]}.so"
    if out.is_file():
        return out

    build_dir.mkdir(parents=True, exist_ok=True)
    tmp = build_dir / f".{out.name}.{os.getpid()}.tmp"
    cmd = build_command(gen_dir, name, tmp, cflags, defines)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError as exc:
        raise HarnessBuildError(f"C compiler {cmd[0]!r} not found (set $CC)", cmd) from exc
    if proc.returncode != 0:
        tmp.unlink(missing_ok=True)
        raise HarnessBuildError(
            f"compiling the simulation harness for {name!r} failed "
            f"(exit {proc.returncode}):\n$ {shlex.join(cmd)}\n{proc.stderr.strip()}",
            cmd, proc.stderr)
    os.replace(tmp, out)  # atomic: concurrent builders never see a half-written library
    return out
