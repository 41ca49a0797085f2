"""C code generation for the controller terms derived in :mod:`symbolic`.

One sub-package per backend (``codegen.sympy``, ``codegen.casadi``), each a
:class:`codegen.c.config.BackendConfig` subclass that emits the kernels; the shared
C layer (:mod:`codegen.c`) adds the header, the control law and the Makefile.
:func:`codegen.emit.generate` picks a backend by name, and ``python -m
codegen.regenerate`` rewrites the committed C under ``generated/``.  Adding a
backend: ``codegen/README.md``.

Also here: :mod:`codegen.compiled` (the generated C compiled once and called from Python,
like CasADi's ``external``), :mod:`codegen.toolchain` (compiler and flags) and
:mod:`codegen.atomic` (output directories replaced all at once).
"""


class CodegenError(ValueError):
    """A derivation that cannot be printed as C (e.g. an unsupported function)."""


class ExportError(CodegenError):
    """A spec (its law, scalar type, ...) that an export target cannot express; the
    message names the target and what it cannot express (``tvswarm export``)."""


def compile_or_raise(cmd: list[str], what: str) -> None:
    """Run the compiler command ``cmd``; :class:`ExportError` naming ``what`` with the
    command and the compiler's messages when it fails or warns (strict builds)."""
    import shlex
    import subprocess
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError:
        raise ExportError(f"C compiler {cmd[0]!r} not found (set $CC)") from None
    if proc.returncode != 0 or proc.stderr.strip():
        raise ExportError(f"compiling {what} failed (exit {proc.returncode}):\n"
                          f"$ {shlex.join(cmd)}\n{proc.stderr.strip()}")
