"""Pick a C backend by name and write its files.

    from codegen.emit import generate
    paths = generate(derivation, "out/my_spec", backend="sympy")   # or "casadi"

Both backends implement the same C API (documented in the generated header):
``NAME_grad``, ``NAME_hessian``, ``NAME_phi``, ``NAME_S``, ``NAME_potential``,
``NAME_potential_grad`` and ``NAME_control``.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Callable

from codegen import CodegenError

BACKENDS: tuple[str, ...] = ("sympy", "casadi")


class BackendUnavailable(CodegenError):
    """The named backend exists in :data:`BACKENDS` but its package is missing."""


def backend_generator(backend: str) -> Callable:
    """The ``generate(derivation, out_dir)`` function of ``backend`` (imported lazily)."""
    if not isinstance(backend, str) or backend not in BACKENDS:
        raise ValueError(f"backend: must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend == "sympy":
        from codegen.sympy.backend import generate as gen
        return gen
    gen = None
    for modname in ("codegen.casadi", "codegen.casadi.backend"):
        try:
            module = importlib.import_module(modname)
        except ModuleNotFoundError as exc:
            if exc.name in ("codegen.casadi", "codegen.casadi.backend"):
                continue
            raise
        gen = getattr(module, "generate", None)
        if callable(gen):
            return gen
    raise BackendUnavailable(
        "backend 'casadi': codegen/casadi is missing or does not yet define "
        "generate(derivation, out_dir); use backend='sympy'")


def available_backends() -> tuple[str, ...]:
    """Backends whose package can be imported now."""
    out = []
    for b in BACKENDS:
        try:
            backend_generator(b)
        except BackendUnavailable:
            continue
        out.append(b)
    return tuple(out)


def generate(derivation, out_dir: str | Path, backend: str = "sympy") -> list[Path]:
    """Write the C files of ``derivation`` into ``out_dir`` (created if needed) with
    the named backend; return the paths written."""
    gen = backend_generator(backend)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    return [Path(p) for p in gen(derivation, out)]
