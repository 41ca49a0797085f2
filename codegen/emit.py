"""Pick a C backend by name and write its files.

    from codegen.emit import generate
    paths = generate(derivation, "out/my_spec", backend="sympy")   # or "casadi"
    paths = generate(derivation, "out/my_spec_f32", scalar="float")  # a float Makefile

Every backend is a :class:`codegen.c.config.BackendConfig` subclass registered in
:data:`BACKENDS`; it emits the kernels (``NAME_grad``, ``NAME_hessian``,
``NAME_phi``, ``NAME_S``, ``NAME_potential``, ``NAME_potential_grad``) and the shared
C layer (:mod:`codegen.c`) adds the header, the control layer (``NAME_control_sums``,
``NAME_control_assemble``, ``NAME_control_gains``, ``NAME_control``) and the Makefile.
Adding a backend: ``codegen/README.md``.
"""

from __future__ import annotations

import dataclasses
import importlib
from pathlib import Path

from codegen.c.config import BackendConfig
from codegen.c.layer import render_files, write_files
from symbolic.spec import Problem

#: backend name -> "module:ConfigClass" (imported on first use, so a backend's
#: dependencies, e.g. casadi, load only when it is used)
REGISTRY: dict[str, str] = {
    "sympy": "codegen.sympy.config:SympyConfig",
    "casadi": "codegen.casadi.config:CasadiConfig",
}
BACKENDS: tuple[str, ...] = tuple(REGISTRY)


def backend_config(backend: str, scalar: str = "double") -> BackendConfig:
    """The default config of the backend named ``backend`` with the build type
    ``scalar`` (``"double"`` or ``"float"``: the Makefile's flags)."""
    if not isinstance(backend, str) or backend not in REGISTRY:
        raise ValueError(f"backend: must be one of {', '.join(BACKENDS)}, got {backend!r}")
    modname, _, clsname = REGISTRY[backend].partition(":")
    cls = getattr(importlib.import_module(modname), clsname)
    if not (isinstance(cls, type) and issubclass(cls, BackendConfig)) or cls.name != backend:
        raise TypeError(f"{REGISTRY[backend]} is not the BackendConfig of {backend!r}")
    return cls(scalar=scalar)


def _source(source, config: BackendConfig):
    """A :class:`~symbolic.derive.Derivation`, or a bare :class:`~symbolic.spec.Problem`
    for a backend that does not read the derivation (``config.needs_derivation``):
    then the SymPy derivation is skipped, else derived here."""
    if isinstance(source, Problem):
        if config.needs_derivation(source):
            from symbolic.derive import derive
            return derive(source)
        return _ProblemOnly(source)
    return source


@dataclasses.dataclass(frozen=True)
class _ProblemOnly:
    """What a backend that re-derives its own terms reads of a derivation."""

    problem: Problem


def render(source, config: BackendConfig) -> dict[str, str]:
    """The files ``config``'s backend generates for ``source`` (a Derivation, or a
    Problem, see :func:`generate`): {name: text}.  A spec with a state no cost uses is
    refused first (:class:`~symbolic.spec.SpecError`, the message of
    :func:`symbolic.diagnostics.refuse_unused_state`): its φ_i is undefined, and the C
    would only return inf/NaN."""
    from symbolic.diagnostics import refuse_unused_state
    refuse_unused_state(source if isinstance(source, Problem) else source.problem)
    derivation = _source(source, config)
    return render_files(derivation.problem, config, config.kernel_fields(derivation))


def generate(derivation, out_dir: str | Path, backend: str | BackendConfig = "sympy",
             constants: str | None = None, scalar: str | None = None) -> list[Path]:
    """Write the C files of ``derivation`` (a :class:`~symbolic.derive.Derivation`, or a
    :class:`~symbolic.spec.Problem`: derived here only if the backend needs the SymPy
    derivation, which ``casadi`` does not) into ``out_dir`` (created if needed) with
    the named backend (or a config instance, for non-default options); return the
    paths written.  ``constants``: ``"runtime"`` (the default: the spec's constants are
    fields of ``NAME_params``) or ``"compiled"`` (folded in; :mod:`codegen.c.params`).
    ``scalar`` (``"double"``, the default, or ``"float"``) overrides the config's build
    type: the .h and .c serve both (``NAME_real``, :mod:`codegen.c.real`); a float
    build's Makefile adds ``-DNAME_FLOAT`` and the float warnings, and a constant no float
    holds is refused."""
    config = backend if isinstance(backend, BackendConfig) else backend_config(backend)
    if constants is not None:
        config = dataclasses.replace(config, constants=constants)
    if scalar is not None and scalar != config.scalar:
        config = dataclasses.replace(config, scalar=scalar)
    return write_files(render(derivation, config), out_dir)
