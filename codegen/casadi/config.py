"""The CasADi backend's side of the backend contract
(:class:`codegen.c.config.BackendConfig`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from codegen.c.config import BackendConfig, check_constants


@dataclass(frozen=True)
class CasadiConfig(BackendConfig):
    """Kernels re-derived with CasADi AD and emitted by ``ca.CodeGenerator`` with
    :data:`codegen.casadi.backend.CASADI_OPTIONS` (no options of its own yet)."""

    name: ClassVar[str] = "casadi"
    #: "runtime" (NAME_params, codegen.c.params) or "compiled" (constants folded in)
    constants: str = "runtime"

    def __post_init__(self) -> None:
        super().__post_init__()
        check_constants(self.constants)

    @classmethod
    def template_dir(cls) -> Path:
        return Path(__file__).resolve().parent / "templates"

    def needs_derivation(self, problem) -> bool:
        """Only law ``weighted`` needs the SymPy derivation (its check that every H_i is
        constant and positive definite, ``Derivation.weights``); every kernel is
        re-derived by CasADi from the parsed trees."""
        return problem.law.program(problem.dynamics).weighted

    def kernel_fields(self, derivation) -> dict[str, str]:
        from .backend import kernel_fields
        return kernel_fields(derivation.problem, self.constants)
