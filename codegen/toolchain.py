"""The C toolchains every build uses, and their flags: the host compiler (``$CC``, which
may carry arguments, e.g. "ccache gcc", else ``cc``) and the cross targets of issue 13
item 4, a Cortex-M4F microcontroller (arm-none-eabi-gcc, Debian gcc-arm-none-eabi) and
32-bit ARM Linux (arm-linux-gnueabihf-gcc, run under qemu-arm-static from Debian's
qemu-user-static, or qemu-arm).
docs/design.md: generated C and the harness compile warning-free with :data:`STRICT_CFLAGS`,
on every target (the cross builds add :data:`WARNING_CFLAGS` to their own flags)."""

from __future__ import annotations

import os
import shlex
import shutil
from dataclasses import dataclass

DEFAULT_CFLAGS: tuple[str, ...] = ("-std=c99", "-O2")
#: docs/design.md: generated C (and the harness) must compile cleanly with these.
STRICT_CFLAGS: tuple[str, ...] = ("-std=c99", "-O2", "-pedantic", "-Wall", "-Wextra", "-Werror")
#: STRICT_CFLAGS without the optimisation level (each target brings its own).
WARNING_CFLAGS: tuple[str, ...] = tuple(f for f in STRICT_CFLAGS if not f.startswith("-O"))
#: a Cortex-M4 with its single-precision FPU, hard-float calling convention, optimised
#: for size (issue 13 item 4)
CORTEX_M4F_CFLAGS: tuple[str, ...] = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard",
                                      "-mfpu=fpv4-sp-d16", "-Os")
#: the two float warnings alone: no implicit float -> double promotion or lossy float
#: conversion (a float build adds them and -DNAME_FLOAT, codegen.c.real.float_cflags)
FLOAT_WARNINGS: tuple[str, ...] = ("-Wdouble-promotion", "-Wfloat-conversion")
#: single-precision C (``--scalar float``): the strict flags and the float warnings
FLOAT_CFLAGS: tuple[str, ...] = STRICT_CFLAGS + FLOAT_WARNINGS


def compiler() -> list[str]:
    """The C compiler command as a list (``$CC`` split like a shell would, else ``cc``)."""
    return shlex.split(os.environ.get("CC", "").strip() or "cc")


@dataclass(frozen=True)
class Target:
    """One place the generated C is built for.  ``prefix`` names the binutils/gcc of a
    cross toolchain ("" = the host's ``$CC`` and its ``size``/``nm``); ``cflags`` are the
    target's machine and optimisation flags (the warnings are :data:`WARNING_CFLAGS`);
    ``runners`` are alternative programs that run the target's executables here (an
    emulator), empty when they run natively or not at all; ``package`` is the Debian
    package(s) that provide the toolchain (what ``.ci/run`` installs)."""

    name: str
    prefix: str
    cflags: tuple[str, ...]
    ldflags: tuple[str, ...] = ()
    runners: tuple[str, ...] = ()
    package: str = ""

    def cc(self) -> list[str]:
        return compiler() if not self.prefix else [self.prefix + "gcc"]

    def tool(self, name: str) -> str:
        """A binutils program of the target: ``size``, ``nm``."""
        return self.prefix + name

    def cflags_strict(self) -> tuple[str, ...]:
        return WARNING_CFLAGS + self.cflags

    def runner(self) -> list[str]:
        """The command prefix that runs the target's executables ([] = natively)."""
        for r in self.runners:
            if shutil.which(r):
                return [r]
        return []

    def missing(self) -> list[str]:
        """The programs this target needs that are not on PATH (empty: all there)."""
        need = [self.cc()[0], self.tool("size"), self.tool("nm")]
        out = [p for p in need if shutil.which(p) is None]
        if self.runners and not self.runner():
            out.append(" or ".join(self.runners))
        return out

    def describe(self) -> str:
        return " ".join([*self.cc(), *self.cflags])


HOST = Target("host", "", ("-O2",))
CORTEX_M4F = Target("cortex-m4f", "arm-none-eabi-", CORTEX_M4F_CFLAGS,
                    package="gcc-arm-none-eabi libnewlib-arm-none-eabi")
#: static: the executable runs without an ARM sysroot under qemu-arm-static (what Debian's
#: qemu-user-static installs; qemu-arm, from qemu-user, works too)
ARM_LINUX = Target("arm-linux-gnueabihf", "arm-linux-gnueabihf-", ("-O2",), ldflags=("-static",),
                   runners=("qemu-arm", "qemu-arm-static"),
                   package="gcc-arm-linux-gnueabihf libc6-dev-armhf-cross qemu-user-static")
TARGETS: dict[str, Target] = {t.name: t for t in (HOST, CORTEX_M4F, ARM_LINUX)}
