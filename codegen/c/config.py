"""The backend contract (modelled on SymForce's ``CodegenConfig``).

A C backend is a sub-package of :mod:`codegen` with one subclass of
:class:`BackendConfig`.  The subclass says

* ``name``                      the backend's name (``codegen.emit.generate(..., backend=name)``);
* :meth:`template_dir`          the folder of its own templates;
* ``kernel_template``           the template of its part of ``NAME.c`` (the kernels);
* :meth:`kernel_fields`         its kernel emitter: derivation -> the fields of
                                ``kernel_template`` plus the backend's header fields
                                (:data:`HEADER_FIELDS`);
* ``scalar``                    (inherited field) the build type, ``"double"`` or
                                ``"float"``: the generated Makefile's flags.  The
                                sources are the same for both: the kernels print
                                their types, literals and math calls through the
                                spec's real type (:class:`codegen.c.real.Real`);

and inherits :meth:`templates_to_render`, which pairs its kernel template with the
shared templates of :mod:`codegen.c` (header, control layer, Makefile).  The shared
layer (:mod:`codegen.c.layer`) renders them; nothing outside the backend's own
package knows what a backend does inside.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar, Mapping

from .literals import check_scalar

#: Where the shared templates live.
SHARED_TEMPLATES = Path(__file__).resolve().parent / "templates"

#: Fields every backend's :meth:`BackendConfig.kernel_fields` must return for the
#: shared header: ``cost_lines`` (comment lines `` *   ...`` describing f_i) and
#: ``backend_notes`` (extra convention lines `` *   - ...``, or "").
HEADER_FIELDS: tuple[str, ...] = ("cost_lines", "backend_notes")


#: The state dimension from which both backends print the agents of a cost that uses the
#: agent index i as one kernel set with i a run-time value (one CSE / CasADi graph per
#: cost instead of one per agent); below it each agent keeps its kernels with i folded
#: in, where a product by i is a constant (the paper examples, m = 2: paper_single φ_i
#: 19 ops instead of 24).  ``SympyConfig.shared_index_min_m`` defaults to it.
SHARED_INDEX_MIN_M = 6


def check_constants(constants: str) -> None:
    """ValueError unless ``constants`` is ``"runtime"`` or ``"compiled"`` (the option every
    backend config carries, :mod:`codegen.c.params`)."""
    from .params import CONSTANTS
    if constants not in CONSTANTS:
        raise ValueError(f"constants: must be one of {', '.join(CONSTANTS)}, got {constants!r}")


@dataclass(frozen=True)
class RenderItem:
    """One output file: ``output`` (``{name}`` is the spec name) is the concatenation
    of ``templates`` rendered with the same fields."""

    output: str
    templates: tuple[Path, ...]


@dataclass(frozen=True)
class BackendConfig(abc.ABC):
    """Base class of a backend's configuration (subclasses are frozen dataclasses
    holding the backend's printer options).  ``scalar`` (keyword only, every
    backend): ``"double"`` (default) or ``"float"``, the type the generated Makefile
    builds (:mod:`codegen.c.real`: the .h and .c serve both)."""

    scalar: str = field(default="double", kw_only=True)

    def __post_init__(self) -> None:
        check_scalar(self.scalar)          # ValueError naming ``scalar``

    #: the backend's name, unique among :data:`codegen.emit.BACKENDS`
    name: ClassVar[str]
    #: file name of the kernel template inside :meth:`template_dir`
    kernel_template: ClassVar[str] = "source.c.tmpl"

    @classmethod
    @abc.abstractmethod
    def template_dir(cls) -> Path:
        """The folder holding this backend's own templates."""

    def needs_derivation(self, problem) -> bool:
        """Whether :meth:`kernel_fields` reads the SymPy derivation
        (:func:`symbolic.derive.derive`) or only ``derivation.problem``: a backend that
        re-derives its own terms (CasADi) says False, and :func:`codegen.emit.generate`
        then skips the SymPy derivation when given a bare Problem (issue 15)."""
        return True

    @abc.abstractmethod
    def kernel_fields(self, derivation) -> Mapping[str, str]:
        """The kernel emitter: the fields of :attr:`kernel_template` (which must
        produce the six kernels ``NAME_grad``, ``NAME_hessian``, ``NAME_phi``,
        ``NAME_S``, ``NAME_potential``, ``NAME_potential_grad`` and no control law)
        and the :data:`HEADER_FIELDS`."""

    def templates_to_render(self, dynamics: str) -> tuple[RenderItem, ...]:
        """The files of one generated controller and the templates that make them:
        the shared header, the backend's kernels followed by the shared control
        layer of ``dynamics`` (``"single"`` or ``"double"``), the shared Makefile."""
        return (
            RenderItem("{name}.h", (SHARED_TEMPLATES / "header.h.tmpl",)),
            RenderItem("{name}.c", (self.template_dir() / self.kernel_template,
                                    SHARED_TEMPLATES / f"control_{dynamics}.c.tmpl")),
            RenderItem("Makefile", (SHARED_TEMPLATES / "Makefile.tmpl",)),
        )
