"""CasADi C backend: see :mod:`codegen.casadi.backend`."""

from .backend import CASADI_OPTIONS, CodegenError, generate, render
from .config import CasadiConfig

__all__ = ["CASADI_OPTIONS", "CasadiConfig", "CodegenError", "generate", "render"]
