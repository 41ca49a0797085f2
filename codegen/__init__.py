"""C code generation for the controller terms derived in :mod:`symbolic`.

One sub-package per backend (``codegen.sympy``, ``codegen.casadi``); each exposes
``generate(derivation, out_dir) -> list[Path]``.  :func:`codegen.emit.generate`
picks a backend by name, and ``python -m codegen.regenerate`` rewrites the
committed C under ``generated/``.
"""


class CodegenError(ValueError):
    """A derivation that cannot be printed as C (e.g. an unsupported function)."""
