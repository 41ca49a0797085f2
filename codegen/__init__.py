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
