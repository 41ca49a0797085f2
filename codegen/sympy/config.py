"""The SymPy backend's config: its printer options and its side of the backend
contract (:class:`codegen.c.config.BackendConfig`), as in SymForce's
``symforce/codegen/backends/*/…_config.py``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from codegen.c.config import SHARED_INDEX_MIN_M, BackendConfig, check_constants


@dataclass(frozen=True)
class SympyConfig(BackendConfig):
    """Options of :mod:`codegen.sympy` (kernels printed from the SymPy derivation by
    :class:`~codegen.c.printer.TvswarmC99Printer`, one CSE pool per function).

    ``max_chain_power``
        Integer powers ``b**n`` with ``2 <= |n| <= max_chain_power`` print as a chain of
        multiplications (``b*b*b``); larger ones are built by repeated squaring into
        temporaries (``p2 = b*b; p4 = p2*p2; ...``).  ``pow`` is never used for an
        integer exponent.
    ``cse``
        Run one joint ``sympy.cse`` pass per generated function (over the Program
        steps and all outputs).  Off only for debugging.
    ``rewrite``
        Apply :mod:`codegen.sympy.rewrite` before CSE (``tanh`` for sinh/cosh
        quotients, one ``exp`` per core and the logistic e/(1 + e)).  Off: SymPy's
        forms as derived (the benchmarks' "before").
    ``temp_prefix``
        Name stem of the temporaries (``tmp0``, ``tmp1``, ...); they are numbered in
        the order they are assigned, so the output is deterministic.  Arguments are
        ``i t x v rel r initial`` and output arrays, none of which has the form
        ``<prefix><digits>``.
    ``indent``
        Indentation of generated C.
    ``constants``
        ``"runtime"`` (alpha, beta, tau, R, d_ij, epsilon, gamma and the cost parameters
        are fields of ``NAME_params``, :mod:`codegen.c.params`) or ``"compiled"``
        (folded into the code, the former API).
    ``structure``
        Detect a constant Hessian and emit φ_i and S_i as one fused affine map
        (:mod:`codegen.sympy.structure`: H⁻¹ and the matrix products folded at
        generation time).  Off: the generic CSE path for every cost.
    ``loop_min_m``
        With ``structure``, state dimensions M >= this apply the dense blocks of the
        fused map by loops over ``static const name_real`` arrays; smaller M unrolls.
    ``shared_index_min_m``
        With run-time constants and M >= this: the agents of one cost that uses the
        agent index i share one static function per kernel, printed from the
        derivation's template with i a run-time value (``const name_real prm_i =
        (name_real)i;``): one CSE (or fused map) per cost instead of one per agent, which is
        most of the generation time of a large artifact.  Below it (the paper examples,
        M = 2) each agent's kernels have i folded in: a product by i is then a constant
        (paper_single φ_i: 19 ops instead of 24).  Never when H_i itself depends on i.
        1: always; a huge value: never (the former per-agent functions).
    ``constant_digits``
        Working precision (decimal digits) used to fold constant sub-expressions
        such as ``log(2)`` or ``pi`` to one double literal (correctly rounded from
        this precision).
    """

    name: ClassVar[str] = "sympy"

    max_chain_power: int = 8
    cse: bool = True
    rewrite: bool = True
    temp_prefix: str = "tmp"
    indent: str = "  "
    constant_digits: int = 40
    constants: str = "runtime"
    structure: bool = True
    loop_min_m: int = 6
    shared_index_min_m: int = SHARED_INDEX_MIN_M

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.max_chain_power < 2:
            raise ValueError("max_chain_power: must be >= 2")
        if not self.temp_prefix.isidentifier() or self.temp_prefix in ("i", "t", "x", "v", "r"):
            raise ValueError("temp_prefix: must be an identifier other than an argument name")
        if self.loop_min_m < 1:
            raise ValueError("loop_min_m: must be >= 1")
        if self.shared_index_min_m < 1:
            raise ValueError("shared_index_min_m: must be >= 1")
        if self.constant_digits < 20:
            raise ValueError("constant_digits: must be >= 20")
        check_constants(self.constants)

    @classmethod
    def template_dir(cls) -> Path:
        return Path(__file__).resolve().parent / "templates"

    def kernel_fields(self, derivation) -> dict[str, str]:
        from .backend import kernel_fields
        return kernel_fields(derivation, self)
