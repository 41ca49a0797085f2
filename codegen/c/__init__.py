"""The shared C layer of tvswarm: the API contract (``templates/header.h.tmpl``),
the control laws of Eq. (usingleswarm) and Eq. (uswarm) written once in C
(``templates/control_*.c.tmpl``), the Makefile, the backend contract
(:class:`~codegen.c.config.BackendConfig`), the real type that makes one file serve
double and float (:mod:`codegen.c.real`), and the one literal printer and C-comment
escaper (:mod:`codegen.c.literals`).  Backends (``codegen.sympy``, ``codegen.casadi``)
emit only the kernels; see ``codegen/README.md``."""

from .config import BackendConfig, RenderItem
from .layer import CONTROL_MARKER, control_section, render_files, write_files
from .literals import comment_text, double_literal, real_literal
from .real import Real

__all__ = ["BackendConfig", "RenderItem", "CONTROL_MARKER", "control_section",
           "render_files", "write_files", "comment_text", "double_literal", "real_literal",
           "Real"]
