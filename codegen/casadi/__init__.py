"""CasADi C backend: see :mod:`codegen.casadi.backend`."""

from .backend import CASADI_OPTIONS, CodegenError, generate, render

__all__ = ["CASADI_OPTIONS", "CodegenError", "generate", "render"]
